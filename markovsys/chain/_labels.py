"""State labels in bulk, and the state of one label without building every label.

:func:`aggregated_labels` writes the labels of all states of the ``aggregated``
order at once, equal to :func:`markovsys.labels.aggregated_label` row by row
(the terms of each mode and count written once, the keys sorted once).
:class:`LabelLookup` finds the state of one label by parsing it
(:func:`markovsys.labels.parse_label`) and searching its count vector among
the states' (a mixed-radix code, sorted once): a lookup costs microseconds and
no label of another state is written. It accepts exactly the labels the chain
writes: the state found must write the label it was given.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..labels import AND, NOMINAL, TRUNCATED, aggregated_label, mode_term, parse_label

__all__ = ["aggregated_labels", "LabelLookup"]


def aggregated_labels(counts: np.ndarray, keys: Sequence[str],
                      truncated: int | None = None) -> list[str]:
    """The aggregated label of every row of ``counts`` (``truncated`` for that row).

    Parameters
    ----------
    counts : ndarray of int, shape (n_states, len(keys))
        Failed units per mode of each state.
    keys : sequence of str
        Mode keys, the columns of ``counts``.
    truncated : int or None
        The row of the ``truncated`` state, if any.

    Examples
    --------
    >>> aggregated_labels(np.array([[0, 0], [2, 1], [-1, -1]]), ["pump.failed", "bus.failed"], 2)
    ['nominal', 'bus.failed+pump.failed*2', 'truncated']
    """
    order = sorted(range(len(keys)), key=lambda m: keys[m])
    top = int(counts.max()) if counts.size else 0
    terms = [[""] + [mode_term(keys[m], n) for n in range(1, top + 1)] for m in order]
    out = []
    for row in counts[:, order].tolist():
        out.append(AND.join([t[n] for t, n in zip(terms, row) if n > 0]) or NOMINAL)
    if truncated is not None:
        out[truncated] = TRUNCATED
    return out


class LabelLookup:
    """The state index of an aggregated label, found from the label's counts.

    Parameters
    ----------
    counts : ndarray of int, shape (n_states, len(keys))
        Failed units per mode of each state of the ``aggregated`` order.
    keys : sequence of str
        Mode keys, the columns of ``counts``.
    truncated : int or None
        The row of the ``truncated`` state, if any (not coded).

    Examples
    --------
    >>> look = LabelLookup(np.array([[0, 0], [1, 0], [0, 2]]), ["a.x", "b.y"], None)
    >>> look.find("b.y*2"), look.find("a.x"), look.find("b.y*3"), look.find("a.x*1")
    (2, 1, None, None)
    """

    def __init__(self, counts: np.ndarray, keys: Sequence[str], truncated: int | None):
        self.keys = tuple(keys)
        self.counts = counts
        self.truncated = truncated
        self.column = {k: m for m, k in enumerate(self.keys)}
        rows = np.ones(counts.shape[0], dtype=bool)
        if truncated is not None:
            rows[truncated] = False
        self.states = np.flatnonzero(rows)
        coded = counts[self.states].astype(np.int64)
        self.radix = (coded.max(axis=0) + 1 if coded.size else np.ones(len(self.keys), np.int64))
        self.by_label: dict[str, int] | None = None
        if not _fits_int64(self.radix):  # codes would overflow: a dict of every label
            self.by_label = {lab: i for i, lab in enumerate(
                aggregated_labels(counts, self.keys, truncated))}
            return
        self.strides = np.cumprod(np.concatenate(([1], self.radix[:-1]))).astype(np.int64)
        codes = coded @ self.strides
        self.order = np.argsort(codes, kind="stable")
        self.codes = codes[self.order]

    def find(self, label: str) -> int | None:
        """The index of the state labelled ``label``, or ``None`` if there is none."""
        if label == TRUNCATED:
            return self.truncated
        if self.by_label is not None:
            return self.by_label.get(label)
        try:
            failed = parse_label(label)
        except (ValueError, TypeError):
            return None
        vector = np.zeros(len(self.keys), dtype=np.int64)
        for key, n in failed.items():
            m = self.column.get(key)
            if m is None or n >= self.radix[m]:
                return None
            vector[m] = n
        code = int(vector @ self.strides)
        at = int(np.searchsorted(self.codes, code))
        if at == self.codes.size or int(self.codes[at]) != code:
            return None
        i = int(self.states[self.order[at]])
        # parse_label accepts spellings the chain never writes (unsorted terms, '*1')
        return i if aggregated_label(self.counts[i], self.keys) == label else None


def _fits_int64(radix: np.ndarray) -> bool:
    """Whether the mixed-radix codes of ``radix`` fit in int64."""
    size = 1
    for r in radix.tolist():
        size *= int(r)
    return size < 2**62
