"""The vocabulary of state labels: one owner for how states and failed modes are written.

A failure mode is written ``component.mode``; ``n > 1`` failed units of one mode
``component.mode*n``. An aggregated state is ``nominal`` or its failed modes,
sorted and joined with ``+``; a state of the ``sequence`` order joins the modes
with ``>`` in order of occurrence. The absorbing state beyond ``max_events`` is
``truncated``; states whose evaluation failed are class ``unknown``.

Labels name root causes only. What a behavioural model sees (the *effective*
view) adds ``component.inoperative`` (:data:`INOPERATIVE`) for the working
units of a component that ``requires`` one that is down
(:func:`inoperative_key`); it never appears in a label.

Every module that writes or reads these forms calls this one, so the format
is defined once (a base module: it imports nothing of markovsys).

Examples
--------
>>> format_failed({"pump.failed": 2, "bus.failed": 1})
'bus.failed+pump.failed*2'
>>> parse_label("bus.failed+pump.failed*2")
{'bus.failed': 1, 'pump.failed': 2}
"""

from __future__ import annotations

import re
from typing import Iterable, Mapping, Sequence

__all__ = ["NOMINAL", "TRUNCATED", "UNKNOWN", "AND", "THEN", "INOPERATIVE", "inoperative_key",
           "mode_term", "failed_terms", "format_failed", "aggregated_label", "sequence_label",
           "parse_label"]

#: The state with nothing failed.
NOMINAL = "nominal"
#: The absorbing state (and class) of the transitions beyond ``state_space.max_events``.
TRUNCATED = "truncated"
#: The class of states whose evaluation failed or lacks a metric a rule tests.
UNKNOWN = "unknown"
#: Joins the failed modes of an aggregated state.
AND = "+"
#: Joins the failed modes of a sequence state, in order of occurrence.
THEN = ">"
#: The pseudo-mode of the effective view: working units of a component made
#: inoperative by a required component that is down (a reserved mode name).
INOPERATIVE = "inoperative"

_TERM = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_]*)(?:\*([1-9][0-9]*))?$")


def inoperative_key(component: str) -> str:
    """The effective-view key of a component's inoperative units, ``component.inoperative``.

    >>> inoperative_key("pump")
    'pump.inoperative'
    """
    return f"{component}.{INOPERATIVE}"


def mode_term(key: str, count: int) -> str:
    """``key`` for one failed unit, ``key*count`` for more.

    >>> mode_term("pump.failed", 1), mode_term("pump.failed", 3)
    ('pump.failed', 'pump.failed*3')
    """
    return key if count == 1 else f"{key}*{count}"


def failed_terms(failed: Mapping[str, int] | Iterable[tuple[str, int]]) -> list[str]:
    """The terms of the modes with failed units, sorted by mode key.

    >>> failed_terms({"b.y": 2, "a.x": 1, "c.z": 0})
    ['a.x', 'b.y*2']
    """
    items = failed.items() if isinstance(failed, Mapping) else failed
    return [mode_term(k, n) for k, n in sorted(items) if n > 0]


def format_failed(failed: Mapping[str, int] | Iterable[tuple[str, int]]) -> str:
    """The aggregated label of a mapping of mode keys to failed units (``nominal`` if none)."""
    return AND.join(failed_terms(failed)) or NOMINAL


def aggregated_label(counts: Sequence[int], keys: Sequence[str]) -> str:
    """Label of an aggregated state from its counts, in the order of ``keys``.

    Examples
    --------
    >>> aggregated_label([0, 2, 1], ["a.x", "pump.failed", "bus.failed"])
    'bus.failed+pump.failed*2'
    >>> aggregated_label([0, 0], ["a.x", "b.y"])
    'nominal'
    """
    return format_failed(zip(keys, (int(n) for n in counts)))


def sequence_label(sequence: Sequence[int], keys: Sequence[str]) -> str:
    """Label of a sequence state: the modes (indices into ``keys``) in order of occurrence.

    >>> sequence_label([1, 0], ["a.x", "b.y"])
    'b.y>a.x'
    """
    return THEN.join(keys[i] for i in sequence) if len(sequence) else NOMINAL


def parse_label(label: str) -> dict[str, int]:
    """The failed modes of an aggregated state label.

    Parameters
    ----------
    label : str
        ``nominal`` or ``comp.mode[*N]`` terms joined by ``+``.

    Returns
    -------
    dict of str to int
        Failed units per mode key, sorted by key.

    Raises
    ------
    ValueError
        If the label is not of that form (the message says why).

    Examples
    --------
    >>> parse_label("pump.failed*2+bus.failed")
    {'bus.failed': 1, 'pump.failed': 2}
    >>> parse_label("nominal")
    {}
    """
    text = str(label).strip()
    if text == NOMINAL:
        return {}
    if text == TRUNCATED:
        raise ValueError("'truncated' is never evaluated; it cannot have a row")
    if THEN in text:
        raise ValueError(f"{text!r} is a sequence label; the table is keyed by the set of failed "
                         "modes, e.g. 'a.failed+b.failed'")
    out: dict[str, int] = {}
    for part in text.split(AND):
        m = _TERM.match(part.strip())
        if not m:
            raise ValueError(f"{part.strip()!r} in {text!r} is not 'component.mode' or "
                             "'component.mode*N'")
        key, n = m.group(1), int(m.group(2) or 1)
        if key in out:
            raise ValueError(f"{key!r} appears twice in {text!r}")
        out[key] = n
    return dict(sorted(out.items()))
