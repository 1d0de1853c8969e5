"""A read-only ``{state label: probability}`` view of one row of a solution.

:meth:`Solution.at <markovsys.solvers.numeric.Solution.at>` returns a
:class:`StateProbabilities`: it holds the chain and the row and writes no label
until one is needed. Looking a state up by label parses the label
(:meth:`Chain.find <markovsys.chain.generator.Chain.find>`); iterating, comparing
and ``repr`` write :attr:`Chain.labels <markovsys.chain.generator.Chain.labels>`
(once per chain); ``len`` and :attr:`StateProbabilities.array` write none. It equals the dict the eager ``at()`` built (same keys
in the same order, the same Python floats) and compares equal to it.
"""

from __future__ import annotations

from collections.abc import ItemsView, Iterator, Mapping, ValuesView
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..chain.generator import Chain

__all__ = ["StateProbabilities"]


class _Values(ValuesView):
    _mapping: "StateProbabilities"

    def __iter__(self) -> Iterator[float]:
        return iter(self._mapping.array.tolist())


class _Items(ItemsView):
    _mapping: "StateProbabilities"

    def __iter__(self) -> Iterator[tuple[str, float]]:
        m = self._mapping
        return zip(m.chain.labels, m.array.tolist())


class StateProbabilities(Mapping[str, float]):
    """``{state label: probability}`` of one time, by state index, read-only and lazy.

    Parameters
    ----------
    chain : Chain
        The chain solved (its labels are the keys).
    row : ndarray, shape (n_states,)
        The probabilities, by state index.

    Examples
    --------
    >>> import markovsys as ms
    >>> chain = ms.build_chain(ms.loads_spec('''
    ... markovsys: 1
    ... name: one
    ... components: [{name: a, modes: [{name: failed, rate: 1.0}]}]
    ... '''))
    >>> p = ms.solve(chain, [1.0]).at(1.0)
    >>> round(p["a.failed"], 6), "nominal" in p, len(p)
    (0.632121, True, 2)
    >>> p == {"nominal": p["nominal"], "a.failed": p["a.failed"]}
    True
    """

    __slots__ = ("chain", "_row")

    def __init__(self, chain: "Chain", row: np.ndarray):
        self.chain = chain
        self._row = row

    @property
    def array(self) -> np.ndarray:
        """The probabilities by state index (a read-only view, no copy)."""
        view = self._row.view()
        view.flags.writeable = False
        return view

    def __getitem__(self, label: str) -> float:
        hash(label)  # an unhashable key is a TypeError, as in a dict
        i = self.chain.find(label)
        if i is None:
            raise KeyError(label)
        return float(self._row[i])

    def __contains__(self, label: object) -> bool:
        return isinstance(label, str) and self.chain.find(label) is not None

    def __iter__(self) -> Iterator[str]:
        return iter(self.chain.labels)

    def __len__(self) -> int:
        return int(self._row.shape[0])

    def values(self) -> _Values:
        return _Values(self)

    def items(self) -> _Items:
        return _Items(self)

    def to_dict(self) -> dict[str, float]:
        """The eager ``{state label: probability}`` dict (every label written)."""
        return dict(zip(self.chain.labels, self._row.tolist()))

    def __eq__(self, other: Any) -> bool:
        if isinstance(other, StateProbabilities):
            return self.to_dict() == other.to_dict()
        if isinstance(other, Mapping):
            return self.to_dict() == dict(other.items())
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]  # like a dict

    def __repr__(self) -> str:
        return repr(self.to_dict())
