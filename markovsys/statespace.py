"""Enumeration of the Markov state space of a spec.

A state of the ``aggregated`` order is the number of failed units in each mode
(a vector of counts, one entry per mode in spec order); a state of the
``sequence`` order is the sequence of failed modes in order of occurrence
[Agte2010]_. From every state, each working unit can fail in each mode of its
component (rate ``rate_per_time_unit``), a failure may set off cascades, and
each failed unit of a repairable mode is repaired at ``repair_rate``.

Truncation
----------
The *events* of a state are the fewest failure events that lead to it from
``nominal`` (a cascade belongs to the event that triggers it; repairs are not
events). With ``max_events = K`` the enumerated states are those of at most K
events; in the ``sequence`` order, the sequences whose set of failed modes has
at most K events. Every transition into a state that is not enumerated goes to
the absorbing state ``truncated``. Because both orders truncate the same
aggregated states, summing sequence states over their set of failed modes gives
exactly the aggregated chain (strong lumpability).

Cascades
--------
When a mode occurs (spontaneously or caused), each cascade whose ``on`` is that
mode fires once per event: with its probability, its ``then`` modes occur at
the same instant on units still working (``*N`` for N units, ``*all`` for all
working units), and may set off further cascades. A cascade fires at most once
per event, so cycles end.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .errors import ChainError
from .spec import Spec

__all__ = ["StateSpace", "enumerate_states", "aggregated_label", "sequence_label",
           "NOMINAL", "TRUNCATED"]

NOMINAL = "nominal"
TRUNCATED = "truncated"


@dataclass(frozen=True)
class StateSpace:
    """Enumerated states and transitions (before assembly into a generator).

    Attributes
    ----------
    counts : ndarray of int, shape (n_states, n_modes)
        Failed units per mode of each enumerated state (the truncated state,
        if any, is the last row and holds -1).
    sequences : tuple of tuple of int, or None
        For the ``sequence`` order, the mode indices in order of occurrence.
    events : ndarray of int, shape (n_states,)
        Events of each state (-1 for ``truncated``).
    rows, cols : ndarray of int
        Source and target of each transition.
    rates : ndarray of float
        Rate of each transition (per spec time unit).
    kinds : ndarray of int8
        0 for a failure, 1 for a repair.
    mode_of : ndarray of int
        The mode whose failure or repair the transition is.
    truncated : int or None
        Index of the ``truncated`` state, if any transition leads there.
    """

    counts: np.ndarray
    sequences: tuple | None
    events: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    rates: np.ndarray
    kinds: np.ndarray
    mode_of: np.ndarray
    truncated: int | None


class _Model:
    """Spec facts as index arrays, for the enumerators."""

    def __init__(self, spec: Spec):
        self.modes = spec.modes
        self.keys = [m.key for m in self.modes]
        index = {k: i for i, k in enumerate(self.keys)}
        comp_index = {c.name: i for i, c in enumerate(spec.components)}
        self.comp_of = [comp_index[m.component] for m in self.modes]
        self.comp_count = [c.count for c in spec.components]
        self.comp_modes = [[index[m.key] for m in c.modes] for c in spec.components]
        self.rate = [m.rate_per_time_unit for m in self.modes]
        self.repair = [m.repair_rate_per_time_unit for m in self.modes]
        self.cascades_on: dict[int, list[tuple[int, float, list[tuple[int, int | None]]]]] = {}
        for ci, k in enumerate(spec.cascades):
            targets = [(index[t.mode], t.units) for t in k.then]
            self.cascades_on.setdefault(index[k.on], []).append((ci, k.probability, targets))

    def working(self, counts, comp):
        return self.comp_count[comp] - sum(counts[m] for m in self.comp_modes[comp])

    def outcomes(self, counts, mode):
        """Distribution of what one spontaneous failure in ``mode`` adds.

        Returns a list of (probability, added) where ``added`` is the tuple of
        mode indices that fail, in order (the spontaneous one first).
        """
        counts = list(counts)
        counts[mode] += 1
        results = []
        self._expand(counts, [mode], deque([mode]), frozenset(), 1.0, results)
        return results

    def _expand(self, counts, added, queue, fired, prob, results):
        while queue:
            trig = queue.popleft()
            pending = [c for c in self.cascades_on.get(trig, ()) if c[0] not in fired]
            if not pending:
                continue
            ci, p, targets = pending[0]
            fired = fired | {ci}
            # re-queue the trigger: its other cascades fire after this one
            queue.appendleft(trig)
            if p < 1.0:
                self._expand(list(counts), list(added), deque(queue), fired, prob * (1.0 - p),
                             results)
            if p > 0.0:
                for tm, units in targets:
                    w = self.working(counts, self.comp_of[tm])
                    n = w if units is None else min(units, w)
                    if n > 0:
                        counts[tm] += n
                        added.extend([tm] * n)
                        queue.append(tm)
                prob *= p
            else:
                return
        results.append((prob, tuple(added)))


def aggregated_label(counts, keys) -> str:
    """Label of an aggregated state: ``nominal`` or sorted ``comp.mode[*n]`` joined by ``+``.

    Examples
    --------
    >>> aggregated_label([0, 2, 1], ["a.x", "pump.failed", "bus.failed"])
    'bus.failed+pump.failed*2'
    >>> aggregated_label([0, 0], ["a.x", "b.y"])
    'nominal'
    """
    parts = sorted(k if n == 1 else f"{k}*{n}" for k, n in zip(keys, counts) if n > 0)
    return "+".join(parts) if parts else NOMINAL


def sequence_label(sequence, keys) -> str:
    """Label of a sequence state: the failed modes joined by ``>`` in order of occurrence.

    Examples
    --------
    >>> sequence_label([1, 0], ["a.x", "b.y"])
    'b.y>a.x'
    """
    return ">".join(keys[i] for i in sequence) if len(sequence) else NOMINAL


def enumerate_states(spec: Spec) -> StateSpace:
    """Enumerate the states and transitions of ``spec``.

    Parameters
    ----------
    spec : Spec

    Returns
    -------
    StateSpace

    Raises
    ------
    ChainError
        If more than ``spec.state_space.max_states`` states would be enumerated.
    """
    model = _Model(spec)
    agg = _enumerate_aggregated(spec, model)
    if spec.state_space.order == "aggregated":
        return agg
    return _enumerate_sequences(spec, model, agg)


def _too_many(spec, n):
    raise ChainError(
        f"the state space of {spec.name!r} exceeds max_states = {spec.state_space.max_states} "
        f"(reached {n} states); lower state_space.max_events or raise state_space.max_states"
    )


def _enumerate_aggregated(spec: Spec, model: _Model) -> StateSpace:
    nm = len(model.keys)
    kmax = spec.state_space.max_events
    limit = spec.state_space.max_states
    start = (0,) * nm
    index = {start: 0}
    states = [start]
    events = [0]
    pending = []  # (src, target counts, rate, kind, mode)
    head = 0
    while head < len(states):
        s = states[head]
        d = events[head]
        for m in range(nm):
            w = model.working(s, model.comp_of[m])
            if w > 0:
                base = w * model.rate[m]
                for p, added in model.outcomes(s, m):
                    t = list(s)
                    for a in added:
                        t[a] += 1
                    t = tuple(t)
                    pending.append((head, t, base * p, 0, m))
                    if t not in index and (kmax is None or d + 1 <= kmax):
                        index[t] = len(states)
                        states.append(t)
                        events.append(d + 1)
                        if len(states) > limit:
                            _too_many(spec, len(states))
            if s[m] > 0 and model.repair[m]:
                t = list(s)
                t[m] -= 1
                pending.append((head, tuple(t), s[m] * model.repair[m], 1, m))
        head += 1
    return _assemble(states, None, events, pending, index, nm)


def _enumerate_sequences(spec: Spec, model: _Model, agg: StateSpace) -> StateSpace:
    nm = len(model.keys)
    allowed = {tuple(int(v) for v in row)
               for row, e in zip(agg.counts, agg.events) if e >= 0}
    agg_events = {tuple(int(v) for v in row): int(e)
                  for row, e in zip(agg.counts, agg.events) if e >= 0}
    limit = spec.state_space.max_states

    def counts_of(seq):
        c = [0] * nm
        for a in seq:
            c[a] += 1
        return tuple(c)

    start = ()
    index = {start: 0}
    seqs = [start]
    pending = []
    head = 0
    while head < len(seqs):
        s = seqs[head]
        c = counts_of(s)
        targets = []
        for m in range(nm):
            w = model.working(c, model.comp_of[m])
            if w > 0:
                base = w * model.rate[m]
                for p, added in model.outcomes(c, m):
                    t = s + added
                    targets.append((t, base * p, 0, m))
        if any(model.repair):
            for pos, m in enumerate(s):
                if model.repair[m]:
                    targets.append((s[:pos] + s[pos + 1:], model.repair[m], 1, m))
        for t, rate, kind, m in targets:
            pending.append((head, t, rate, kind, m))
            if t not in index and counts_of(t) in allowed:
                index[t] = len(seqs)
                seqs.append(t)
                if len(seqs) > limit:
                    _too_many(spec, len(seqs))
        head += 1
    counts = [counts_of(s) for s in seqs]
    events = [agg_events[c] for c in counts]
    return _assemble(counts, tuple(seqs), events, pending, index, nm, keys=seqs)


def _assemble(counts, sequences, events, pending, index, nm, keys=None):
    n = len(counts)
    rows = np.fromiter((p[0] for p in pending), dtype=np.int64, count=len(pending))
    cols = np.empty(len(pending), dtype=np.int64)
    truncated = None
    for i, p in enumerate(pending):
        j = index.get(p[1])
        if j is None:
            if truncated is None:
                truncated = n
            j = truncated
        cols[i] = j
    rates = np.fromiter((p[2] for p in pending), dtype=np.float64, count=len(pending))
    kinds = np.fromiter((p[3] for p in pending), dtype=np.int8, count=len(pending))
    mode_of = np.fromiter((p[4] for p in pending), dtype=np.int64, count=len(pending))
    keep = rates > 0
    counts_arr = np.array(counts, dtype=np.int64).reshape(n, nm)
    events_arr = np.array(events, dtype=np.int64)
    if truncated is not None:
        counts_arr = np.vstack([counts_arr, -np.ones((1, nm), dtype=np.int64)])
        events_arr = np.append(events_arr, -1)
        if sequences is not None:
            sequences = sequences + (None,)
    return StateSpace(counts_arr, sequences, events_arr, rows[keep], cols[keep], rates[keep],
                      kinds[keep], mode_of[keep], truncated)
