"""``tree`` and ``import``: a spec's fault tree analysed, a Galileo tree read into a spec.

:func:`analyze_tree_spec` builds the tree's CTMC
(:func:`markovsys.chain.faulttree.build_tree_chain`) and computes the
unreliability and the class probabilities at the report times and the MTTF
(:func:`markovsys.solvers.faulttree.analyze_tree`); :func:`import_galileo`
writes the readable YAML spec of a ``.dft`` file
(:mod:`markovsys.spec.galileo`), checked as every spec is.

Examples
--------
>>> import markovsys as ms
>>> spec = ms.loads_spec('''
... markovsys: 1
... name: duplex
... fault_tree:
...   top: system
...   events: [{name: a, rate: 1.0e-3}, {name: b, rate: 1.0e-3}]
...   gates: [{name: system, type: and, inputs: [a, b]}]
... mission: {times: [1000]}
... ''')
>>> result = analyze_tree_spec(spec)
>>> round(result.mttf, 6), round(result.unreliability[0], 6)  # 1.5/lambda, (1 - e^-1)^2
(1500.0, 0.399576)
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..chain.faulttree import build_tree_chain
from ..solvers.faulttree import TreeResult, analyze_tree
from ..spec.galileo import galileo_mapping, spec_yaml
from ..spec.load import Spec, loads_spec, spec_from_mapping
from ..spec.source import read_text

__all__ = ["TreeReport", "analyze_tree_spec", "import_galileo"]


@dataclass(frozen=True)
class TreeReport:
    """A :class:`~markovsys.solvers.faulttree.TreeResult` with the spec it is of."""

    spec: Spec
    result: TreeResult
    states: tuple[tuple[str, str, tuple[str, ...]], ...] = ()

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name == "result":
            raise AttributeError(name)
        return getattr(self.result, name)

    def to_dict(self) -> dict[str, Any]:
        """The results as plain data (``mttf`` ``null`` when infinite)."""
        r = self.result
        return {"name": self.spec.name, "time_unit": self.spec.time_unit,
                "n_states": r.n_states, "n_transitions": r.n_transitions,
                "times": list(r.times), "unreliability": list(r.unreliability),
                "class_probabilities": {k: list(v) for k, v in r.class_probabilities.items()},
                "mttf": None if math.isinf(r.mttf) else r.mttf,
                **({"states": [{"label": label, "class": cls, "failed_gates": list(gates)}
                               for label, cls, gates in self.states]} if self.states else {})}

    def text(self) -> str:
        """A plain-text summary."""
        r, unit = self.result, self.spec.time_unit
        lines = [f"{self.spec.name}: {r.n_states} states, {r.n_transitions} transitions",
                 f"MTTF: {r.mttf:.10g} {unit}" if math.isfinite(r.mttf)
                 else "MTTF: inf (the top event may never fail)"]
        names = list(r.class_probabilities)
        lines.append("t [" + unit + "]  unreliability  " + "  ".join(names))
        for i, t in enumerate(r.times):
            lines.append(f"{t:g}  {r.unreliability[i]:.10g}  " + "  ".join(
                f"{r.class_probabilities[k][i]:.10g}" for k in names))
        if self.states:
            lines.append("state  class  failed gates")
            lines += [f"{label}  {cls}  {', '.join(gates) or '-'}"
                      for label, cls, gates in self.states]
        return "\n".join(lines) + "\n"


def analyze_tree_spec(spec: Spec, times: Sequence[float] | None = None, *,
                      prune: bool = True, states: bool = False) -> TreeReport:
    """Unreliability, class probabilities and MTTF of the spec's fault tree.

    Parameters
    ----------
    spec : Spec
        A spec with a ``fault_tree``.
    times : sequence of float, optional
        Report times (default ``mission.times``).
    prune : bool
        Leave out don't-care events (exact).
    states : bool
        Also keep every state's label, class and failed gates (``TreeReport.states``).

    Raises
    ------
    SpecError
        If the spec has no ``fault_tree`` or no report times.
    ChainError
        If the tree is refused (see :func:`~markovsys.chain.faulttree.build_tree_chain`).
    """
    if spec.fault_tree is None:
        raise spec.error("", "the spec has no 'fault_tree'")
    if spec.state_space.max_events is not None or spec.state_space.order != "aggregated":
        key = "max_events" if spec.state_space.max_events is not None else "order"
        raise spec.error(f"state_space.{key}", "a fault tree's chain is not truncated nor "
                                               "ordered by state_space (only max_states "
                                               "applies): not supported yet")
    t = spec.mission.times if times is None else tuple(float(x) for x in times)
    if not t:
        raise spec.error("mission", "give report times: set mission.times (or --times)")
    chain = build_tree_chain(spec.fault_tree, prune=prune,
                             max_states=spec.state_space.max_states)
    listed: tuple[tuple[str, str, tuple[str, ...]], ...] = ()
    if states:
        gates = {g.name for g in spec.fault_tree.gates}
        listed = tuple((label, cls, tuple(x for x in failed if x in gates))
                       for label, cls, failed in zip(chain.labels, chain.classes, chain.failed))
    return TreeReport(spec, analyze_tree(chain, t), listed)


def import_galileo(path: str | os.PathLike, time_unit: str = "h") -> str:
    """The YAML spec of a Galileo file, validated.

    Raises
    ------
    SpecError
        Naming the line of what cannot be read or is not supported.
    """
    path = os.fspath(path)
    stem = os.path.splitext(os.path.basename(path))[0]
    name = "".join(c if c.isalnum() or c in "_.-" else "_" for c in stem) or "tree"
    if not name[0].isalnum():
        name = "tree" + name
    marks: dict[str, tuple[int, int]] = {}
    data = galileo_mapping(read_text(path), path, name, time_unit, marks)
    spec_from_mapping(data, source=path, _marks=marks)  # every rule, at the .dft's lines
    text = spec_yaml(data)
    loads_spec(text, source=path)  # what is written reads back
    return text
