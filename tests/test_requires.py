"""Functional dependencies (``requires``, ``dormant_factor``): the state space keeps the
root causes, the effective view adds ``<component>.inoperative``, and an inoperative
unit fails at ``rate x dormant_factor``."""

import copy

import numpy as np
import pytest
from needs import require
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import markovsys as ms
from markovsys.chain.statespace import enumerate_states
from markovsys.labels import INOPERATIVE, inoperative_key
from markovsys.solvers.numeric import expm_generator
from specgen import spec_mappings

SETTINGS = dict(deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

LAMBDA_BUS, MU_BUS = 0.02, 0.5
LAMBDA_PUMP, MU_PUMP = 0.1, 0.25
DORMANT = 0.5

BUS_PUMP = f"""
markovsys: 1
name: bus-pump
components:
  - {{name: bus, modes: [{{name: failed, rate: {LAMBDA_BUS}, repair_rate: {MU_BUS}}}]}}
  - name: pump
    requires: [bus]
    modes: [{{name: failed, rate: {LAMBDA_PUMP}, repair_rate: {MU_PUMP},
              dormant_factor: {DORMANT}}}]
"""


def chain_of(text, **kw):
    return ms.build_chain(ms.loads_spec(text), **kw)


def without_requires(mapping):
    """The same spec mapping with every ``requires`` and ``dormant_factor`` removed."""
    out = copy.deepcopy(mapping)
    for c in out["components"]:
        c.pop("requires", None)
        for m in c["modes"]:
            m.pop("dormant_factor", None)
    return out


def off_diagonal(space):
    n = space.counts.shape[0]
    rows, cols, rates, _, _ = space.all_transitions()  # with the flow into 'truncated'
    return sp.coo_matrix((rates, (rows, cols)), shape=(n, n)).toarray()


@st.composite
def requires_mappings(draw, dormant=True, **kw):
    """A random spec (tests/specgen.py) with random acyclic ``requires`` (component i may
    need only components before it) and, with ``dormant``, random dormant factors
    (0, 1 and values between) on the modes of the dependents."""
    mapping = draw(spec_mappings(**kw))
    comps = mapping["components"]
    for i, c in enumerate(comps[1:], start=1):
        needs = draw(st.lists(st.sampled_from([d["name"] for d in comps[:i]]), unique=True,
                              max_size=2))
        if needs:
            c["requires"] = needs
            for m in c["modes"]:
                if dormant and draw(st.booleans()):
                    m["dormant_factor"] = draw(st.sampled_from([0.0, 0.25, 0.5, 1.0]))
    return mapping


class TestHandBuiltChain:
    """bus + one pump, both repairable; the pump requires the bus and fails at half its
    rate while stopped. The generator, written out by hand from the semantics."""

    def hand_generator(self):
        lb, mb, lp, mp, f = LAMBDA_BUS, MU_BUS, LAMBDA_PUMP, MU_PUMP, DORMANT
        # states: nominal, bus.failed, pump.failed, bus.failed+pump.failed
        q = np.array([
            [0.0, lb, lp, 0.0],       # nominal: the bus fails, or the (running) pump fails
            [mb, 0.0, 0.0, f * lp],   # bus down: the bus is repaired (pump back at once),
                                      # or the stopped pump fails at f x its rate
            [mp, 0.0, 0.0, lb],       # pump failed: it is repaired, or the bus fails
            [0.0, mp, mb, 0.0],       # both: the pump is repaired (still stopped), or the bus
        ])
        np.fill_diagonal(q, -q.sum(axis=1))
        return q

    @pytest.mark.parametrize("method", ["reference", "vectorized"])
    def test_generator_is_the_hand_built_one(self, method):
        chain = chain_of(BUS_PUMP, enumeration=method)
        order = [chain.index(k) for k in ("nominal", "bus.failed", "pump.failed",
                                          "bus.failed+pump.failed")]
        q = chain.generator.toarray()[np.ix_(order, order)]
        np.testing.assert_allclose(q, self.hand_generator(), rtol=1e-15, atol=0)

    def test_transient_probabilities(self):
        chain = chain_of(BUS_PUMP)
        order = [chain.index(k) for k in ("nominal", "bus.failed", "pump.failed",
                                          "bus.failed+pump.failed")]
        p0 = np.array([1.0, 0, 0, 0])
        ours = ms.solve(chain, [3.0, 40.0]).probabilities[:, order]
        for row, t in zip(ours, [3.0, 40.0]):
            np.testing.assert_allclose(row, p0 @ expm_generator(self.hand_generator(), t),
                                       rtol=1e-12, atol=1e-15)

    def test_bus_marginal_is_unchanged_by_the_pump(self):
        # the bus needs nothing: its own two-state chain, whatever the pump does
        chain = chain_of(BUS_PUMP)
        t = 7.0
        p = ms.solve(chain, [t]).at(t)
        down = p["bus.failed"] + p["bus.failed+pump.failed"]
        s = LAMBDA_BUS + MU_BUS
        assert down == pytest.approx(LAMBDA_BUS / s * (1 - np.exp(-s * t)), rel=1e-12)

    def test_effective_view(self):
        chain = chain_of(BUS_PUMP)
        view = {chain.labels[i]: chain.state(i).effective for i in range(chain.n_states)}
        assert view == {"nominal": {},
                        "bus.failed": {"bus.failed": 1, "pump.inoperative": 1},
                        "pump.failed": {"pump.failed": 1},
                        # a failed pump is failed, not inoperative
                        "bus.failed+pump.failed": {"bus.failed": 1, "pump.failed": 1}}
        for i in range(chain.n_states):
            assert chain.effective(i) == chain.state(i).effective


class TestDormantFactorOne:
    @settings(max_examples=60, **SETTINGS)
    @given(requires_mappings(dormant=False))
    def test_generator_is_identical_to_the_spec_without_requires(self, mapping):
        for m in mapping["components"][-1]["modes"]:
            if mapping["components"][-1].get("requires"):
                m["dormant_factor"] = 1.0  # spelt out or left out: the same
        plain = ms.build_chain(ms.spec_from_mapping(without_requires(mapping)))
        req = ms.build_chain(ms.spec_from_mapping(mapping))
        assert req.labels == plain.labels
        assert (req.generator != plain.generator).nnz == 0
        times = [0.7, 15.0]
        diff = ms.solve(req, times).probabilities - ms.solve(plain, times).probabilities
        assert np.abs(diff).max() <= 1e-15
        # only the view changes
        assert req.state(0).effective == {}
        np.testing.assert_array_equal(req.effective_counts[:, :len(req.mode_keys)],
                                      plain.space.counts)

    @settings(max_examples=30, **SETTINGS)
    @given(spec_mappings())
    def test_without_requires_the_view_is_the_failed_modes(self, mapping):
        chain = ms.build_chain(ms.spec_from_mapping(mapping))
        assert chain.inoperative_keys == ()
        assert chain.effective_counts is chain.space.counts
        for i in range(chain.n_states):
            assert chain.state(i).effective == chain.state(i).failed


class TestDormantFactors:
    @settings(max_examples=120, **SETTINGS)
    @given(requires_mappings(order="aggregated"))
    def test_vectorized_equals_reference(self, mapping):
        spec = ms.spec_from_mapping(mapping)
        ref = enumerate_states(spec, method="reference")
        vec = enumerate_states(spec, method="vectorized")
        assert vec.counts.shape == ref.counts.shape
        where = {tuple(r): i for i, r in enumerate(ref.counts)}
        perm = np.array([where[tuple(r)] for r in vec.counts])
        np.testing.assert_array_equal(ref.events[perm], vec.events)
        np.testing.assert_allclose(off_diagonal(vec), off_diagonal(ref)[np.ix_(perm, perm)],
                                   rtol=1e-15, atol=0)

    @settings(max_examples=80, **SETTINGS)
    @given(requires_mappings(order="aggregated", cascades=False))
    def test_every_failure_rate_follows_the_semantics(self, mapping):
        """Oracle written from the definition, not from the enumerator: without cascades
        each failure adds one unit of its mode at working x rate x (dormant factor if
        some unit of a component the dependent needs, transitively, is failed)."""
        spec = ms.spec_from_mapping(mapping)
        chain = ms.build_chain(spec)
        s = chain.space
        keys = chain.mode_keys
        comp_of = {m.key: m.component for m in spec.modes}

        def needs(name):
            out = set()
            for r in spec.component(name).requires:
                out |= {r} | needs(r)
            return out

        for i, j, rate, kind, m in zip(s.rows, s.cols, s.rates, s.kinds, s.mode_of):
            if kind:
                continue
            mode = spec.modes[m]
            counts = dict(zip(keys, s.counts[i]))
            comp = spec.component(mode.component)
            working = comp.count - sum(counts[x.key] for x in comp.modes)
            down = any(counts[k] > 0 for k in keys if comp_of[k] in needs(comp.name))
            want = working * mode.rate_per_time_unit * (mode.dormant_factor if down else 1.0)
            assert rate == pytest.approx(want, rel=1e-15)

    @settings(max_examples=30, **SETTINGS)
    @given(requires_mappings(order="sequence", max_components=3))
    def test_sequence_states_sum_to_aggregated_states(self, mapping):
        seq = ms.build_chain(ms.spec_from_mapping(mapping))
        agg_map = dict(mapping, state_space=dict(mapping["state_space"], order="aggregated"))
        agg = ms.build_chain(ms.spec_from_mapping(agg_map))
        times = [0.4, 6.0]
        ps, pa = ms.solve(seq, times).probabilities, ms.solve(agg, times).probabilities
        lumped = np.zeros_like(pa)
        index = {tuple(r): i for i, r in enumerate(agg.space.counts)}
        for i, row in enumerate(seq.space.counts):
            lumped[:, index[tuple(row)]] += ps[:, i]
        assert np.abs(lumped - pa).max() <= 1e-10

    @settings(max_examples=40, **SETTINGS)
    @given(requires_mappings())
    def test_requires_adds_no_states(self, mapping):
        plain = ms.build_chain(ms.spec_from_mapping(without_requires(mapping)))
        req = ms.build_chain(ms.spec_from_mapping(mapping))
        assert req.labels == plain.labels
        np.testing.assert_array_equal(req.space.events, plain.space.events)

    def test_zero_dormant_factor_stops_failures_while_inoperative(self):
        chain = chain_of(BUS_PUMP.replace(f"dormant_factor: {DORMANT}", "dormant_factor: 0"))
        q = chain.generator.toarray()
        assert q[chain.index("bus.failed"), chain.index("bus.failed+pump.failed")] == 0.0
        # the state still exists: the pump may fail first
        assert q[chain.index("pump.failed"), chain.index("bus.failed+pump.failed")] == LAMBDA_BUS


    @pytest.mark.parametrize("order", ["aggregated", "sequence"])
    @pytest.mark.parametrize("method", ["reference", "vectorized"])
    def test_a_zero_rate_beyond_max_events_makes_no_truncated_state(self, method, order):
        # found by hypothesis: c1 cannot fail while c0 is down, and that zero-rate
        # failure was the only way past max_events (the reference made 'truncated' for it)
        chain = chain_of(f"""
markovsys: 1
name: t
components:
  - {{name: c0, modes: [{{name: m0, rate: 1.0}}, {{name: m1, rate: 1.0}}]}}
  - {{name: c1, requires: [c0], modes: [{{name: m0, rate: 1.0, dormant_factor: 0}}]}}
cascades:
  - {{on: c1.m0, then: [c0.m0]}}
  - {{on: c0.m0, then: [c0.m1]}}
state_space: {{max_events: 1, order: {order}}}
""", enumeration=method)
        assert chain.truncated is None
        assert len(chain.labels) == (4 if order == "aggregated" else 5)


class TestRestoration:
    SPEC = """
markovsys: 1
name: station
components:
  - {name: bus, modes: [{name: failed, rate: 1.0e-3, repair_rate: 0.5}]}
  - name: pump
    count: 3
    REQUIRES
    modes: [{name: failed, rate: 1.0e-2, repair_rate: 0.1}]
CASCADES
"""

    def test_repairing_the_bus_restores_the_pumps_at_once(self):
        chain = chain_of(self.SPEC.replace("REQUIRES", "requires: [bus]")
                         .replace("CASCADES", ""))
        q = chain.generator.toarray()
        down = chain.index("bus.failed")
        assert chain.effective(down) == {"bus.failed": 1, "pump.inoperative": 3}
        assert q[down, chain.index("nominal")] == 0.5  # one repair: all pumps back
        assert chain.effective(chain.index("nominal")) == {}
        # a pump that failed under the dead bus is still failed once the bus is back
        both = chain.index("bus.failed+pump.failed")
        assert chain.effective(both) == {"bus.failed": 1, "pump.failed": 1,
                                         "pump.inoperative": 2}
        assert q[both, chain.index("pump.failed")] == 0.5

    def test_a_cascade_is_an_event_not_a_dependency(self):
        """The same station with the old cascade: repairing the bus leaves the pumps
        failed, each waiting for its own repair; with requires they run again."""
        cascade = chain_of(self.SPEC.replace("REQUIRES", "").replace(
            "CASCADES", "cascades: [{on: bus.failed, then: ['pump.failed*all']}]"))
        req = chain_of(self.SPEC.replace("REQUIRES", "requires: [bus]")
                       .replace("CASCADES", ""))

        def pumps_running(chain, t):
            p = ms.solve(chain, [t]).probabilities[0]
            eff = chain.effective_counts
            keys = chain.effective_keys
            stopped = eff[:, keys.index("pump.failed")]
            if "pump.inoperative" in keys:
                stopped = stopped + eff[:, keys.index("pump.inoperative")]
            return float(p @ (3 - stopped))

        # a bus outage lasts 2 h; after the cascade each pump needs 10 h of repair
        assert pumps_running(req, 200.0) > pumps_running(cascade, 200.0)
        q = cascade.generator.toarray()
        assert q[cascade.index("bus.failed+pump.failed*3"), cascade.index("pump.failed*3")] \
            == 0.5


class TestTransitivity:
    SPEC = """
markovsys: 1
name: chain3
components:
  - {name: c, modes: [{name: failed, rate: 0.01, repair_rate: 1.0}]}
  - {name: b, requires: [c], modes: [{name: failed, rate: 0.02, dormant_factor: 0.5}]}
  - name: a
    count: 2
    requires: [b]
    modes: [{name: failed, rate: 0.04, dormant_factor: 0.25}, {name: worn, rate: 0.001}]
"""

    def test_inoperative_through_a_chain_of_requirements(self):
        chain = chain_of(self.SPEC)
        assert chain.inoperative_keys == ("b.inoperative", "a.inoperative")
        assert chain.effective(chain.index("c.failed")) == {
            "c.failed": 1, "b.inoperative": 1, "a.inoperative": 2}
        # b failed: a is inoperative, b itself is failed (not inoperative)
        assert chain.effective(chain.index("b.failed")) == {"b.failed": 1, "a.inoperative": 2}
        assert chain.effective(chain.index("a.failed+a.worn")) == {"a.failed": 1, "a.worn": 1}
        assert chain.effective(chain.index("a.failed+c.failed")) == {
            "a.failed": 1, "c.failed": 1, "b.inoperative": 1, "a.inoperative": 1}

    def test_dormant_rates_through_a_chain_of_requirements(self):
        chain = chain_of(self.SPEC)
        q = chain.generator.toarray()

        def rate(a, b):
            return q[chain.index(a), chain.index(b)]

        # c down: b (needs c) and a (needs b, so c) are both dormant, though b works
        assert rate("c.failed", "b.failed+c.failed") == pytest.approx(0.02 * 0.5, rel=1e-15)
        assert rate("c.failed", "a.failed+c.failed") == pytest.approx(2 * 0.04 * 0.25,
                                                                      rel=1e-15)
        assert rate("c.failed", "a.worn+c.failed") == pytest.approx(2 * 0.001, rel=1e-15)
        assert rate("b.failed", "a.failed+b.failed") == pytest.approx(2 * 0.04 * 0.25,
                                                                      rel=1e-15)
        assert rate("nominal", "a.failed") == pytest.approx(2 * 0.04, rel=1e-15)
        # c repaired: everything runs again
        assert rate("c.failed", "nominal") == 1.0

    def test_spec_helpers(self):
        spec = ms.loads_spec(self.SPEC)
        assert spec.requirements("a") == ("c", "b")
        assert spec.requirements("c") == ()
        assert spec.dependents == ("b", "a")
        assert set(spec.rate_couplings()) == {("b", "c"), ("a", "c"), ("a", "b")}


class TestViewAndLabels:
    def test_a_required_component_with_several_units_is_down_with_one_failed(self):
        chain = chain_of("""
markovsys: 1
name: t
components:
  - {name: bus, count: 2, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: pump, count: 2, requires: [bus], modes: [{name: failed, rate: 1.0e-2}]}
""")
        assert chain.effective(chain.index("bus.failed")) == {"bus.failed": 1,
                                                              "pump.inoperative": 2}

    def test_all_listed_requirements_are_needed(self):
        chain = chain_of("""
markovsys: 1
name: t
components:
  - {name: power, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: control, modes: [{name: lost, rate: 1.0e-3}]}
  - {name: pump, requires: [power, control], modes: [{name: failed, rate: 1.0e-2}]}
""")
        for label in ("power.failed", "control.lost", "control.lost+power.failed"):
            assert chain.effective(chain.index(label))["pump.inoperative"] == 1
        assert "pump.inoperative" not in chain.effective(chain.index("pump.failed"))

    def test_labels_name_root_causes_and_the_view_has_one_array(self):
        chain = chain_of(BUS_PUMP.replace("requires: [bus]", "count: 3\n    requires: [bus]")
                         + "state_space: {max_events: 2}\n")
        assert not any(INOPERATIVE in lab for lab in chain.labels)
        assert chain.effective_keys == ("bus.failed", "pump.failed", inoperative_key("pump"))
        assert chain.effective_counts.shape == (chain.n_states, 3)
        t = chain.truncated
        assert t is not None and chain.effective(t) == {} and chain.state(t).effective == {}
        assert chain.inoperative[t].tolist() == [0]
        for i in range(chain.n_states):
            if i != t:
                st_ = chain.state(i)
                assert {k: v for k, v in st_.effective.items()
                        if not k.endswith(".inoperative")} == st_.failed
                bus = st_.failed.get("bus.failed", 0)
                want = 3 - st_.failed.get("pump.failed", 0) if bus else 0
                assert st_.effective.get("pump.inoperative", 0) == want

    def test_graph_and_graphml_carry_the_view(self):
        from markovsys.reports.export import to_graphml

        chain = chain_of(BUS_PUMP)
        assert chain.graph.nodes["bus.failed"]["inoperative"] == {"pump.inoperative": 1}
        assert chain.graph.nodes["pump.failed"]["inoperative"] == {}
        text = to_graphml(chain)
        assert "pump.inoperative*1" in text and 'attr.name="inoperative"' in text
        # without requires the GraphML stays as it was
        plain = chain_of(BUS_PUMP.replace("requires: [bus]", "").replace(
            f", dormant_factor: {DORMANT}", "").replace(f",\n              dormant_factor: "
                                                         f"{DORMANT}", ""))
        assert 'attr.name="inoperative"' not in to_graphml(plain)

    def test_a_spec_part_without_a_needed_component_is_refused(self):
        # the product form cuts a spec into parts: one that loses a component whose
        # state a dormant factor depends on must not give a (wrong) generator
        import dataclasses

        spec = ms.loads_spec(BUS_PUMP)
        part = dataclasses.replace(spec, components=(spec.component("pump"),))
        with pytest.raises(ms.ChainError, match="requires 'bus', which is not in the spec"):
            ms.build_chain(part)
        # with dormant factor 1 the requirement does not touch the generator
        plain = dataclasses.replace(part, components=(dataclasses.replace(
            spec.component("pump"), modes=tuple(dataclasses.replace(m, dormant_factor=1.0)
                                                for m in spec.component("pump").modes)),))
        assert ms.build_chain(plain).n_states == 2


class TestSpecErrors:
    def test_cycle_of_three_is_named(self):
        with pytest.raises(ms.SpecError) as info:
            ms.loads_spec("""
markovsys: 1
name: t
components:
  - {name: a, requires: [c], modes: [{name: f, rate: 1}]}
  - {name: b, requires: [a], modes: [{name: f, rate: 1}]}
  - {name: c, requires: [b], modes: [{name: f, rate: 1}]}
""", source="cyc.yaml")
        err = info.value
        assert err.file == "cyc.yaml" and err.line == 6
        assert err.key_path == "components[1].requires[0]"
        assert "a requires c requires b requires a" in str(err)

    def test_requiring_a_component_twice_through_two_paths_is_fine(self):
        spec = ms.loads_spec("""
markovsys: 1
name: t
components:
  - {name: gen, modes: [{name: f, rate: 1}]}
  - {name: bus, requires: [gen], modes: [{name: f, rate: 1}]}
  - {name: pump, requires: [bus, gen], modes: [{name: f, rate: 1}]}
""")
        assert spec.requirements("pump") == ("gen", "bus")


class TestSolvers:
    """The product form and the closed forms split a chain into independent groups of
    components; a dormant factor couples a dependent to what it needs."""

    COUPLED = BUS_PUMP.replace("repair_rate: 0.5", "repair_rate: 0.5}]}\n  - {name: valve, "
                               "modes: [{name: stuck, rate: 0.01")

    def test_product_form_equals_dense(self):
        chain = chain_of(self.COUPLED)
        times = [2.0, 30.0]
        dense = ms.solve(chain, times, method="dense").probabilities
        product = ms.solve(chain, times, method="product").probabilities
        assert np.abs(product - dense).max() <= 1e-13

    def test_parts_that_differ_only_in_dormant_factors_have_their_own_marginals(self):
        chain = chain_of("""
markovsys: 1
name: twins
components:
  - {name: bus1, modes: [{name: failed, rate: 0.1, repair_rate: 0.5}]}
  - {name: pump1, requires: [bus1], modes: [{name: failed, rate: 0.2, dormant_factor: 0.5}]}
  - {name: bus2, modes: [{name: failed, rate: 0.1, repair_rate: 0.5}]}
  - {name: pump2, requires: [bus2], modes: [{name: failed, rate: 0.2, dormant_factor: 0.1}]}
""")
        dense = ms.solve(chain, [5.0], method="dense").probabilities
        product = ms.solve(chain, [5.0], method="product").probabilities
        assert np.abs(product - dense).max() <= 1e-13

    def test_product_form_with_dormant_factor_one(self):
        chain = chain_of(self.COUPLED.replace(f"dormant_factor: {DORMANT}",
                                              "dormant_factor: 1"))
        times = [2.0, 30.0]
        dense = ms.solve(chain, times, method="dense").probabilities
        product = ms.solve(chain, times, method="product").probabilities
        assert np.abs(product - dense).max() <= 1e-13


class TestStorm:
    SPEC = """
markovsys: 1
name: storm-requires
components:
  - {name: gen, modes: [{name: failed, rate: 0.05, repair_rate: 0.5}]}
  - {name: bus, requires: [gen], modes: [{name: failed, rate: 0.1, repair_rate: 1.0,
                                          dormant_factor: 0.3}]}
  - name: pump
    count: 3
    requires: [bus]
    modes: [{name: failed, rate: 0.2, repair_rate: 0.4, dormant_factor: 0.5},
            {name: leak, rate: 0.01, dormant_factor: 0}]
state_space: {max_events: 3}
"""
    TIMES = [0.5, 3.0, 10.0]

    @pytest.mark.parametrize("form", ["structured", "explicit"])
    def test_transient_probabilities_equal_storms(self, form):
        require("stormpy")
        from storm_peer import storm_transient

        chain = chain_of(self.SPEC)
        ours = ms.solve(chain, self.TIMES).probabilities
        theirs = storm_transient(chain, self.TIMES, form=form)
        assert np.abs(ours - theirs).max() <= 1e-9

    @pytest.mark.parametrize("form", ["structured", "explicit"])
    def test_inoperative_labels_equal_ours(self, form):
        require("stormpy")
        from storm_peer import storm_label_probability

        chain = chain_of(self.SPEC)
        ours = ms.solve(chain, self.TIMES).probabilities
        for j, name in enumerate(chain.spec.dependents):
            want = ours[:, chain.inoperative[:, j] > 0].sum(axis=1)
            got = storm_label_probability(chain, f"inoperative_{name}", self.TIMES, form=form)
            assert np.abs(got - want).max() <= 1e-9
