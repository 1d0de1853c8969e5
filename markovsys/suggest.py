"""Suggestions for misspelt names: one owner for "did you mean ...?" in every message.

Keys, classes, state labels, failure modes and metric names that a user types
are checked against the valid names; when one is unknown the error names the
closest valid ones. A base module: it imports nothing of markovsys.

Examples
--------
>>> closest("rat", ["rate", "repair", "count"])
['rate']
>>> did_you_mean("left_engine.faild", ["left_engine.failed", "right_engine.failed"])
'; did you mean left_engine.failed?'
>>> closest("a.failed:repair", ["a.failed", "b.failed"])
['a.failed']
>>> did_you_mean("zzz", ["rate"])
''
"""

from __future__ import annotations

import difflib
from typing import Iterable

__all__ = ["closest", "did_you_mean"]

#: Suggestions are the names whose similarity ratio is within this of the best one's.
SPREAD = 0.05


def closest(name: str, candidates: Iterable[str], n: int = 3, cutoff: float = 0.7) -> list[str]:
    """The valid names closest to `name`, best first.

    Parameters
    ----------
    name : str
        The name the user wrote.
    candidates : iterable of str
        The valid names.
    n : int, optional
        At most this many suggestions.
    cutoff : float, optional
        Similarity ratio (:class:`difflib.SequenceMatcher`) below which a name is not suggested.

    Returns
    -------
    list of str
        Up to `n` names with similarity at least `cutoff` and within :data:`SPREAD` of the
        best, best first; empty when none is close. A case-only difference, and a valid
        name followed by a ``:`` qualifier, always match (first).
    """
    name = str(name)
    pool = list(dict.fromkeys(str(c) for c in candidates))
    low = name.lower()
    # a case-only difference, or a valid name with a qualifier (``a.failed:repair``)
    folded = [c for c in pool if c != name and (
        c.lower() == low or low.startswith(c.lower() + ":"))]
    scored = []
    for c in pool:
        m = difflib.SequenceMatcher(None, name, c)
        if m.real_quick_ratio() >= cutoff and m.quick_ratio() >= cutoff:
            scored.append((m.ratio(), c))
    scored = sorted((s for s in scored if s[0] >= cutoff), key=lambda s: -s[0])
    # only the names about as close as the best: "faild" suggests "failed", not every mode
    near = [c for r, c in scored if r >= scored[0][0] - SPREAD] if scored else []
    return list(dict.fromkeys(folded + near))[:n]


def did_you_mean(name: str, candidates: Iterable[str], n: int = 3) -> str:
    """A message tail ``"; did you mean a, b?"`` naming the closest valid names, or ``""``.

    Parameters
    ----------
    name : str
        The name the user wrote.
    candidates : iterable of str
        The valid names.
    n : int, optional
        At most this many suggestions.

    Returns
    -------
    str
        The tail to append to an error message; empty when no name is close.
    """
    near = closest(name, candidates, n=n)
    return f"; did you mean {', '.join(near)}?" if near else ""
