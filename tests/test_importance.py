"""Importance measures on the chain against their fault-tree closed forms (issue 13, item 2).

For independent one-mode components, the chain's Birnbaum, Fussell-Vesely, RAW, RRW and
criticality reduce to ``∂P/∂q_i``, ``P(i failed, system failed)/P``, ``P(1_i)/P``,
``P/P(0_i)`` and ``I_B q_i / P`` with ``P`` the structure polynomial in the ``q_i``.
"""

import numpy as np
import pytest

import markovsys as ms
from markovsys.assessment.importance import importance_measures, loss_class_of

L1, L2 = 2.0e-3, 5.0e-4
TIMES = [10.0, 500.0, 3000.0]


def _chain(repair=""):
    spec = ms.loads_spec(f"""
markovsys: 1
name: pair
components:
  - {{name: a, modes: [{{name: failed, rate: {L1}{repair}}}]}}
  - {{name: b, modes: [{{name: failed, rate: {L2}{repair}}}]}}
""")
    return ms.build_chain(spec)


def _by(rows):
    return {(r.mode, r.time): r for r in rows}


def _q(lam, t, mu=0.0):
    t = np.asarray(t)
    return lam / (lam + mu) * -np.expm1(-(lam + mu) * t)


@pytest.mark.parametrize("mu", [0.0, 0.01])
def test_series_reduces_to_the_fault_tree(mu):
    chain = _chain(f", repair_rate: {mu}" if mu else "")
    classes = ["ok" if lab == "nominal" else "loss" for lab in chain.labels]
    rows = _by(importance_measures(chain, classes, "loss", TIMES))
    for t in TIMES:
        q1, q2 = _q(L1, t, mu), _q(L2, t, mu)
        p = 1 - (1 - q1) * (1 - q2)
        for mode, qi, qj in (("a.failed", q1, q2), ("b.failed", q2, q1)):
            r = rows[(mode, t)]
            assert r.loss_probability == pytest.approx(p, rel=1e-11)
            assert r.unit_unavailability == pytest.approx(qi, rel=1e-12)
            assert r.birnbaum == pytest.approx(1 - qj, rel=1e-10)
            assert r.fussell_vesely == pytest.approx(qi / p, rel=1e-10)
            assert r.raw == pytest.approx(1 / p, rel=1e-10)
            assert r.rrw == pytest.approx(p / qj, rel=1e-10)
            assert r.criticality == pytest.approx((1 - qj) * qi / p, rel=1e-10)


@pytest.mark.parametrize("mu", [0.0, 0.01])
def test_parallel_reduces_to_the_fault_tree(mu):
    chain = _chain(f", repair_rate: {mu}" if mu else "")
    classes = ["loss" if lab == "a.failed+b.failed" else "ok" for lab in chain.labels]
    rows = _by(importance_measures(chain, classes, "loss", TIMES))
    for t in TIMES:
        q1, q2 = _q(L1, t, mu), _q(L2, t, mu)
        p = q1 * q2
        if p < 1e-12:  # 10 h: P is below the accuracy, so every ratio is None
            assert rows[("a.failed", t)].fussell_vesely is None
            assert rows[("a.failed", t)].raw is None
            continue
        for mode, qi, qj in (("a.failed", q1, q2), ("b.failed", q2, q1)):
            r = rows[(mode, t)]
            assert r.birnbaum == pytest.approx(qj, rel=1e-9)
            assert r.fussell_vesely == pytest.approx(1.0, rel=1e-10)
            assert r.raw == pytest.approx(1 / qi, rel=1e-9)
            assert r.rrw is None  # infinite: without the mode there is no loss
            assert r.rrw_at_least == pytest.approx(p / 1e-12, rel=1e-9)
            assert r.criticality == pytest.approx(1.0, rel=1e-9)


def test_below_the_accuracy_is_none_not_noise():
    chain = _chain()
    classes = ["loss" if lab == "a.failed+b.failed" else "ok" for lab in chain.labels]
    (r, _) = importance_measures(chain, classes, "loss", [1e-4])
    # P = q1 q2 ~ 1e-14 < 1e-12
    assert r.loss_probability < 1e-12
    assert (r.birnbaum, r.fussell_vesely, r.raw, r.rrw, r.criticality) == (None,) * 5
    (r0, _) = importance_measures(chain, classes, "loss", [0.0])
    assert r0.birnbaum is None and r0.criticality is None


def test_cascades_enter_raw_through_the_event():
    spec = ms.loads_spec(f"""
markovsys: 1
name: casc
components:
  - {{name: a, modes: [{{name: failed, rate: {L1}}}]}}
  - {{name: b, modes: [{{name: failed, rate: {L2}}}]}}
cascades: [{{on: a.failed, then: [b.failed], probability: 0.25}}]
""")
    chain = ms.build_chain(spec)
    classes = ["loss" if lab == "a.failed+b.failed" else "ok" for lab in chain.labels]
    t = 100.0
    rows = _by(importance_measures(chain, classes, "loss", [t]))
    # forced a: with 0.25 both failed at once, else b fails later with q2
    q2 = _q(L2, t)
    p = ms.solve(chain, [t]).probabilities[0, classes.index("loss")]
    assert rows[("a.failed", t)].raw == pytest.approx((0.25 + 0.75 * q2) / p, rel=1e-10)


def test_loss_class_default_and_study():
    spec = ms.loads_spec("""
markovsys: 1
name: s
components: [{name: a, modes: [{name: failed, rate: 0.01}]}]
behavior: {model: table, options: {states: {}, default: {g: 0}}}
classes: [{name: worst, when: {metric: g, below: 1}}, {name: system_loss, when: {metric: g,
          below: 2}}, {name: ok}]
""")
    assert loss_class_of(spec) == "worst"
    spec2 = ms.loads_spec("""
markovsys: 1
name: s
components: [{name: a, modes: [{name: failed, rate: 0.01}]}]
behavior: {model: table, options: {states: {}, default: {g: 0}}}
classes: [{name: worst, when: {metric: g, below: 1}}, {name: system_loss, when: {metric: g,
          below: 2}}, {name: ok}]
study: {metric: g, periods: [1], loss_class: system_loss}
""")
    assert loss_class_of(spec2) == "system_loss"
