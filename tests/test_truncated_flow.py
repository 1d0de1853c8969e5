"""The flow into 'truncated' per (source state, mode) (markovsys.chain.space.TruncatedFlow).

Checked against references written here: a brute-force enumeration of the transitions
into 'truncated' one target at a time (the old stored form), and closed forms of a chain
of single-unit components truncated at one event, with their derivatives with respect to
each rate (the same derivatives by central finite differences of the solved chain).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import markovsys as ms
from markovsys.chain.statespace import enumerate_states
from markovsys.solvers.sensitivity import probability_sensitivity
from specgen import spec_mappings


def wide(rates, max_events=1, repair=None):
    comps = [{"name": f"c{i}", "modes": [{"name": "f", "rate": r} | (
        {"repair_rate": repair} if repair else {})]} for i, r in enumerate(rates)]
    return ms.spec_from_mapping({"markovsys": 1, "name": "wide", "components": comps,
                                 "state_space": {"max_events": max_events}})


def brute_force_pruned(spec):
    """Every failure into a count vector that is not a state, one target at a time, summed
    per (source, mode): single-unit components and no cascades only (the test's specs),
    written from the semantics (working units x rate), not from the enumerator."""
    space = enumerate_states(spec)
    n = space.counts.shape[0] - (space.truncated is not None)
    states = {tuple(int(x) for x in row): i for i, row in enumerate(space.counts[:n])}
    out = {}
    for row, i in states.items():
        for m, mode in enumerate(spec.modes):
            if row[m] == 0:
                target = list(row)
                target[m] += 1
                if tuple(target) not in states:
                    out[(i, m)] = out.get((i, m), 0.0) + mode.rate_per_time_unit
    return space, out


class TestPrunedMass:
    @pytest.mark.parametrize("k", [0, 1, 2, 3])
    def test_equals_the_per_target_sum_of_a_brute_force_enumeration(self, k):
        spec = wide([1e-3, 2e-3, 5e-4, 3e-3, 7e-4], max_events=k)
        space, want = brute_force_pruned(spec)
        s, m, kind, r = space.truncated_flow.entries(space.counts)
        got = {(int(a), int(b)): float(x) for a, b, x in zip(s, m, r)}
        assert not kind.any()
        assert got.keys() == want.keys()
        for key, x in want.items():
            assert math.isclose(got[key], x, rel_tol=1e-15)
        n = space.counts.shape[0]
        total = np.zeros(n)
        for (i, _), x in want.items():
            total[i] += x
        np.testing.assert_allclose(space.truncated_exit_rate, total, rtol=1e-15, atol=0.0)

    def test_no_stored_transition_per_truncated_target(self):
        """n components, one event: n (n - 1) failures leave the space; the state space
        stores none of them (issue 28, item 11: memory linear in n)."""
        n = 300
        spec = wide([1e-4 * (1 + i % 7) for i in range(n)])
        space = enumerate_states(spec)
        assert space.rows.size == n  # nominal -> each single failure
        assert space.truncated_flow.sources.size == 0  # all implicit
        exit_rate = space.truncated_exit_rate
        lam = np.array([m.rate_per_time_unit for m in spec.modes])
        # state of component i failed: every other component's failure is pruned
        np.testing.assert_allclose(exit_rate[1:n + 1], lam.sum() - lam, rtol=1e-12)

    @settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
    @given(spec_mappings(max_components=4, order="sequence"))
    def test_sequence_order_lumps_to_the_aggregated_flow(self, mapping):
        """Every sequence state loses to 'truncated', mode by mode, what the aggregated
        state of its set of failed modes loses (strong lumpability)."""
        mapping = dict(mapping)
        mapping["state_space"] = dict(mapping.get("state_space", {}), max_events=1)
        seq = enumerate_states(ms.spec_from_mapping(mapping))
        mapping["state_space"]["order"] = "aggregated"
        agg = enumerate_states(ms.spec_from_mapping(mapping))
        index = {tuple(int(x) for x in row): i for i, row in enumerate(agg.counts)}

        def per_mode(space):
            s, m, k, r = space.truncated_flow.entries(space.counts)
            out: dict = {}
            for a, b, c, x in zip(s, m, k, r):
                out.setdefault(int(a), {})[(int(b), int(c))] = float(x)
            return out

        got, want = per_mode(seq), per_mode(agg)
        for i in range(seq.counts.shape[0] - (seq.truncated is not None)):
            mine = got.get(i, {})
            theirs = want.get(index[tuple(int(x) for x in seq.counts[i])], {})
            assert mine.keys() == theirs.keys()
            assert all(math.isclose(mine[k], theirs[k], rel_tol=1e-12) for k in mine)


def closed_form(lam, t):
    """p(t) of n single-unit components truncated at one event, and dp/dlambda_j.

    nominal: exp(-L t); state i (only i failed): exp(-(L - l_i) t) (1 - exp(-l_i t)),
    it loses every other failure to 'truncated'; truncated: the rest (L = sum of l)."""
    lam = np.asarray(lam, dtype=float)
    big = lam.sum()
    n = lam.size
    p = np.empty(n + 2)
    p[0] = math.exp(-big * t)
    p[1:n + 1] = np.exp(-(big - lam) * t) - math.exp(-big * t)
    p[n + 1] = 1.0 - p[:n + 1].sum()
    d = np.empty((n, n + 2))
    for j in range(n):
        d[j, 0] = -t * p[0]
        # d/dl_j of exp(-(L - l_i) t) - exp(-L t): for i != j, -t exp(-(L - l_i) t) + t exp(-L t)
        d[j, 1:n + 1] = -t * np.exp(-(big - lam) * t) + t * p[0]
        d[j, 1 + j] = t * p[0]  # L - l_j does not depend on l_j
        d[j, n + 1] = -d[j, :n + 1].sum()
    return p, d


class TestDerivatives:
    LAM = [2e-3, 5e-4, 1e-3, 4e-3]

    @pytest.mark.parametrize("method", ["block", "sparse"])
    def test_against_the_closed_form(self, method):
        chain = ms.build_chain(wide(self.LAM))
        assert chain.truncated == len(self.LAM) + 1
        t = 300.0
        sens = probability_sensitivity(chain, [t], method=method)
        p, d = closed_form(self.LAM, t)
        np.testing.assert_allclose(sens.probabilities[0], p, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(sens.derivatives[:, 0, :], d, rtol=1e-8, atol=1e-12)

    def test_partial_is_the_finite_difference_of_at_rates(self):
        chain = ms.build_chain(wide(self.LAM, max_events=2, repair=0.05))
        for key in chain.structure.keys:
            v = float(chain.rate_values[chain.structure.index(key)])
            h = 1e-3 * v
            fd = (chain.at_rates({key: v + h}).generator
                  - chain.at_rates({key: v - h}).generator) / (2 * h)
            np.testing.assert_allclose(chain.partial(key).toarray(), fd.toarray(), rtol=1e-7,
                                       atol=1e-12)

    def test_at_rates_equals_the_chain_built_at_those_rates(self):
        lam = [3e-3, 1e-3, 2e-3, 6e-4]
        got = ms.build_chain(wide(self.LAM)).at_rates(
            {f"c{i}.f": x for i, x in enumerate(lam)})
        want = ms.build_chain(wide(lam))
        np.testing.assert_allclose(got.generator.toarray(), want.generator.toarray(),
                                   rtol=1e-14, atol=0.0)
        np.testing.assert_allclose(got.space.truncated_exit_rate,
                                   want.space.truncated_exit_rate, rtol=1e-14)


@pytest.mark.parametrize("k", [1, 2])
def test_orders_of_enumeration_keep_the_same_flow(k):
    """The reference (Python) enumeration keeps every entry explicitly, the vectorized
    one most implicitly: the same flow, permuted."""
    spec = wide([1e-3, 2e-3, 5e-4, 3e-3], max_events=k, repair=0.1)
    ref = enumerate_states(spec, method="reference")
    vec = enumerate_states(spec, method="vectorized")
    key = lambda s, i: tuple(int(x) for x in s.counts[i])  # noqa: E731

    def flow(space):
        s, m, kind, r = space.truncated_flow.entries(space.counts)
        return {(key(space, int(a)), int(b), int(c)): float(x)
                for a, b, c, x in zip(s, m, kind, r)}

    assert flow(ref) == flow(vec)
    assert list(itertools.chain(*ref.truncated_flow.entries(ref.counts)[:1]))  # not empty


class TestImportanceUnderTruncation:
    """The RRW needs to know whether the loss can be reached without a mode; here the
    loss is 'truncated' alone, so only the flow into it answers (closed form above)."""

    @pytest.mark.parametrize("lam", [[1e-2, 2e-2, 5e-3], [1e-2, 2e-2]])
    def test_rrw_against_the_closed_form(self, lam):
        from markovsys.assessment.importance import importance_measures

        chain = ms.build_chain(wide(lam))
        classes = ["ok"] * (chain.n_states - 1) + ["truncated"]
        t = 100.0
        rows = importance_measures(chain, classes, "loss", [t])
        p = closed_form(lam, t)[0][-1]
        for j, r in enumerate(rows):
            without = closed_form([0.0 if i == j else x for i, x in enumerate(lam)], t)[0][-1]
            assert math.isclose(r.loss_probability, p, rel_tol=1e-9)
            if len(lam) == 2:  # both must fail: the loss needs every mode
                assert r.rrw_infinite and r.rrw is None
            else:
                assert not r.rrw_infinite
                assert math.isclose(r.rrw, p / without, rel_tol=1e-8)


UNCERTAIN = """
markovsys: 1
name: pruned
components:
  - {name: a, count: 2, modes: [{name: failed, rate: 1.0e-3, error_factor: 3}]}
  - {name: b, modes: [{name: failed, rate: 2.0e-3, error_factor: 10}]}
  - {name: c, modes: [{name: failed, rate: 5.0e-4, distribution: {uniform: {low: 0, high: 1.0e-3}}}]}
behavior: {model: table, options: {states: {nominal: {flow: 10}}, default: {flow: 0}}}
classes: [{name: loss, when: {metric: flow, below: 5}}, {name: ok}]
mission: {times: [0, 8, 1000]}
state_space: {max_events: 1}
"""


def test_uncertainty_samples_are_the_truncated_chains_enumerated_again():
    """Each sample's P(truncated) is that of the chain enumerated at the sampled rates
    (tests/rebuild.py), not of the flow at the nominal rates."""
    from markovsys.workflows.uncertainty import uncertainty
    from rebuild import rebuilt

    spec = ms.loads_spec(UNCERTAIN)
    u = uncertainty(spec, samples=6, seed=5,
                    execution=ms.Execution(executor="inprocess", progress=False))
    chain = ms.build_chain(spec)
    assert chain.truncated is not None
    for i, lam in enumerate(u.rate_samples):
        c = rebuilt(chain, {r.key: x for r, x in zip(u.rates, lam)})
        want = ms.solve(c, u.times).probabilities[:, c.truncated]
        np.testing.assert_allclose(u.values["P(truncated)"][i], want, rtol=1e-10, atol=1e-16)


@pytest.mark.parametrize("radix", [[2] * 70, [2, 4, 8, 2, 16] * 15, [2, 3] * 40])
def test_decoding_python_integer_codes_by_bits_equals_division(radix):
    """Codes beyond 2**62 (many components) are Python integers; with power-of-two radices
    they are decoded from their bits, otherwise digit by digit by division."""
    from markovsys.chain._index import _Codec

    rng = np.random.default_rng(7)
    codec = _Codec(radix)
    assert codec.dtype is object
    counts = np.column_stack([rng.integers(0, r, 40) for r in radix])
    codes = codec.encode(counts)
    assert (codec.decode(codes) == counts).all()
    assert (codec.decode(codes, np.int16) == counts).all()
