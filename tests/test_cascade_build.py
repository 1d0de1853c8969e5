"""The vectorised state-space build with cascades against a small, independent enumerator.

The reference below is written from the semantics of :mod:`markovsys.chain.statespace`
(its module docstring), one state and one transition at a time in plain Python: the
states in the documented order (by events; within a level the failure targets by
mixed-radix code, then each round of repair-only states by code), every transition with
its rate computed with the same floating-point operations (working units x rate, the
dormant factor, then the branch probabilities in the order the cascades are drawn). The
build must give the same states in the same order and the same transitions with the
same rates, bit for bit, and the generator those transitions make.
"""

from __future__ import annotations

import pathlib
import sys
from collections import Counter

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings

import markovsys as ms
from markovsys.chain.statespace import enumerate_states
from specgen import spec_mappings

ROOT = pathlib.Path(__file__).resolve().parent.parent


class Reference:
    """Breadth-first enumeration of the aggregated space of a spec (see the module docstring)."""

    def __init__(self, spec):
        self.spec = spec
        self.keys = [m.key for m in spec.modes]
        self.comp = [m.component for m in spec.modes]
        self.size = {c.name: c.count for c in spec.components}
        self.radix = [self.size[c] + 1 for c in self.comp]
        self.cascades = [(k.on, k.probability, [(t.mode, t.units) for t in k.then])
                         for k in spec.cascades]
        self.needs = {}
        for m in spec.modes:
            if m.dormant_factor != 1.0:
                self.needs[m.key] = {x.key for r in spec.requirements(m.component)
                                     for x in spec.component(r).modes}

    def code(self, counts):
        code, stride = 0, 1
        for c, r in zip(counts, self.radix):
            code += c * stride
            stride *= r
        return code

    def working(self, counts, comp):
        return self.size[comp] - sum(n for n, c in zip(counts, self.comp) if c == comp)

    def branches(self, counts, queue, fired, prob):
        """(probability, counts after) of every way the cascades of ``queue`` can go."""
        counts, queue = list(counts), list(queue)
        while queue:
            on = self.keys[queue[0]]
            todo = [i for i, k in enumerate(self.cascades) if k[0] == on and i not in fired]
            if not todo:
                queue.pop(0)
                continue
            i = todo[0]
            _, p, then = self.cascades[i]
            fired = fired | {i}
            if p < 1.0:
                yield from self.branches(counts, queue, fired, prob * (1.0 - p))
            if p <= 0.0:
                return
            for key, units in then:
                tm = self.keys.index(key)
                w = self.working(counts, self.comp[tm])
                n = w if units is None else min(units, w)
                if n > 0:
                    counts[tm] += n
                    queue.append(tm)
            prob *= p
        yield prob, tuple(counts)

    def failures(self, s):
        """(target, rate, mode) of every failure out of ``s``."""
        for m, key in enumerate(self.keys):
            w = self.working(s, self.comp[m])
            if w <= 0:
                continue
            base = w * self.spec.modes[m].rate_per_time_unit
            if key in self.needs and any(s[self.keys.index(x)] > 0 for x in self.needs[key]):
                base = base * self.spec.modes[m].dormant_factor
            start = list(s)
            start[m] += 1
            for p, t in self.branches(start, [m], frozenset(), 1.0):
                yield t, base * p, m

    def repairs(self, s):
        for m in range(len(self.keys)):
            mu = self.spec.modes[m].repair_rate_per_time_unit
            if s[m] > 0 and mu:
                t = list(s)
                t[m] -= 1
                yield tuple(t), s[m] * mu, m

    def enumerate(self):
        kmax = self.spec.state_space.max_events
        nominal = (0,) * len(self.keys)
        states, events, index = [nominal], [0], {nominal: 0}
        level, d = [nominal], 0
        while level:
            rnd = level
            while rnd:  # close the level under repairs, round by round
                new = sorted({t for s in rnd for t, _, _ in self.repairs(s) if t not in index},
                             key=self.code)
                for t in new:
                    index[t] = len(states)
                    states.append(t)
                    events.append(d)
                level, rnd = level + new, new
            if kmax is not None and d + 1 > kmax:
                break
            new = sorted({t for s in level for t, _, _ in self.failures(s) if t not in index},
                         key=self.code)
            for t in new:
                index[t] = len(states)
                states.append(t)
                events.append(d + 1)
            level, d = new, d + 1
        n = len(states)
        trans = [(index[s], index.get(t, n), r, kind, m) for s in states
                 for kind, moves in ((0, self.failures(s)), (1, self.repairs(s)))
                 for t, r, m in moves if r > 0]
        return states, events, trans


def _transitions(space):
    return Counter(zip(space.rows.tolist(), space.cols.tolist(), space.rates.tolist(),
                       space.kinds.tolist(), space.mode_of.tolist()))


def pruned_mass(trans, n):
    """The reference's transitions into ``truncated`` (index ``n``) summed per (source,
    mode, kind) in the order they come: the flow the state space keeps in their place."""
    out: dict = {}
    for i, j, r, k, m in trans:
        if j == n:
            out[(i, m, k)] = out.get((i, m, k), 0.0) + r
    return out


def flow_entries(space):
    s, m, k, r = space.truncated_flow.entries(space.counts)
    return {(int(a), int(b), int(c)): float(x) for a, b, c, x in zip(s, m, k, r)}


def assert_same_as_reference(spec):
    states, events, trans = Reference(spec).enumerate()
    space = enumerate_states(spec)
    n = len(states)
    truncated = n if any(col == n for _, col, _, _, _ in trans) else None
    assert space.truncated == truncated
    body = space.counts[:n] if truncated is None else space.counts[:-1]
    assert body.tolist() == [list(s) for s in states]
    assert space.events[:n].tolist() == events
    # floats compared exactly (the same operations give the same bits)
    assert _transitions(space) == Counter((i, j, r, k, m) for i, j, r, k, m in trans if j != n)
    # the pruned mass: one entry per (source, mode, kind), the sum of the reference's
    # transitions into 'truncated' (summed in the same order: the same bits)
    assert flow_entries(space) == pruned_mass(trans, n)
    exit_rate = np.zeros(n + 1)
    for (i, _, _), r in pruned_mass(trans, n).items():
        exit_rate[i] += r
    np.testing.assert_allclose(space.truncated_exit_rate[:n], exit_rate[:n], rtol=1e-15,
                               atol=0.0)
    chain = ms.build_chain(spec)
    size = n + (truncated is not None)
    rows = [i for i, _, _, _, _ in trans]
    cols = [j for _, j, _, _, _ in trans]
    rates = [r for _, _, r, _, _ in trans]
    off = sp.coo_matrix((rates, (rows, cols)), shape=(size, size)).toarray()
    np.fill_diagonal(off, 0.0)
    np.testing.assert_allclose(chain.generator.toarray(), off - np.diag(off.sum(axis=1)),
                               rtol=1e-15, atol=0.0)

@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(spec_mappings(max_components=5, order="aggregated"))
def test_random_specs_match_the_reference(mapping):
    assert_same_as_reference(ms.spec_from_mapping(mapping))


CHAINED = """
markovsys: 1
name: chained
components:
  - {name: bus, modes: [{name: failed, rate: 0.02, repair_rate: 0.5}, {name: short, rate: 0.01}]}
  - {name: gen, count: 2, modes: [{name: failed, rate: 0.05}, {name: hot, rate: 0.03}]}
  - {name: pump, count: 3, requires: [bus],
     modes: [{name: failed, rate: 0.1, dormant_factor: 0.5, repair_rate: 1.0},
             {name: leak, rate: 0.04, dormant_factor: 0.0}]}
  - {name: valve, count: 2, requires: [pump], modes: [{name: stuck, rate: 0.07}]}
cascades:
  - {on: gen.hot, then: [bus.short, 'gen.failed*all'], probability: 0.3}
  - {on: bus.short, then: ['pump.failed*2', valve.stuck], probability: 0.5}
  - {on: bus.short, then: ['pump.leak*all'], probability: 0.25}
  - {on: pump.leak, then: [gen.hot], probability: 0.75}
  - {on: valve.stuck, then: [bus.failed], probability: 1.0}
state_space: {max_events: %d, order: aggregated}
"""


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_chained_cascades_with_requires_match_the_reference(k):
    """Several targets per cascade, several cascades per trigger, cycles, ``*N`` and
    ``*all``, repairs and dormant factors (0 drops a transition) together."""
    assert_same_as_reference(ms.loads_spec(CHAINED % k))


def test_benchmark_cascade_model_matches_the_reference():
    """``cascade30-2`` of ``benchmarks/ctmc_vs_storm.py`` (its code space of 7e9 codes
    takes the hash index)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from ctmc_vs_storm import model_spec
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    spec, _ = model_spec("cascade30-2")
    assert_same_as_reference(spec)
