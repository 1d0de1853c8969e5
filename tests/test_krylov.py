"""The Krylov transient solver (method "krylov", Sidje 1998) against independent references:
dense ``scipy.linalg.expm`` on small stiff chains, uniformization on moderate chains and
Storm on one chain."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

import markovsys as ms
from markovsys.solvers import numeric
from markovsys.solvers.numeric import KRYLOV_TOLERANCE, expm_generator, krylov_transient


def stiff_generator(n, seed):
    """A random generator with rates spanning 1e-5 .. 1e2 (about 10 % of the pairs linked)."""
    rng = np.random.default_rng(seed)
    q = np.where(rng.random((n, n)) < 0.15, 10.0 ** rng.uniform(-5, 2, (n, n)), 0.0)
    np.fill_diagonal(q, 0.0)
    return q - np.diag(q.sum(axis=1))


@pytest.mark.parametrize("seed, t", [(1, 0.3), (1, 1e2), (1, 1e4), (1, 1e6), (3, 0.3),
                                     (3, 1e2), (3, 1e4)])
def test_small_stiff_chains_match_dense_expm(seed, t):
    """``||Q|| t`` up to 1e8; the reference is the dense scaling and squaring of scipy's
    ``expm`` with every square projected onto the stochastic matrices
    (:func:`expm_generator`; plain ``expm`` of ``Q t`` loses 1e-11 here)."""
    q = stiff_generator(40, seed)
    p0 = np.zeros(40)
    p0[0] = 1.0
    exact = p0 @ expm_generator(q, t)
    got = krylov_transient(sp.csr_matrix(q.T), p0, np.array([t]))[0]
    assert abs(got.sum() - 1.0) < 1e-14
    assert got.min() >= 0.0
    assert np.abs(got - exact).sum() <= 20 * KRYLOV_TOLERANCE + 1e-12


def test_several_times_in_any_order():
    q = stiff_generator(30, 3)
    p0 = np.full(30, 1.0 / 30)
    times = np.array([50.0, 0.0, 5.0, 500.0])
    got = krylov_transient(sp.csr_matrix(q.T), p0, times)
    for row, t in zip(got, times):
        np.testing.assert_allclose(row, p0 @ sla.expm(q * t), atol=1e-9, rtol=0)


REPAIRABLE = """
markovsys: 1
name: repairable
time_unit: h
components:
  - {name: a, count: 3, modes: [{name: failed, rate: 1.0e-3, repair_rate: 2.0}, {name: worn, rate: 1.0e-4}]}
  - {name: b, count: 2, modes: [{name: failed, rate: 5.0e-3, repair_rate: 0.5}]}
  - {name: c, count: 4, modes: [{name: failed, rate: 2.0e-4, repair_rate: 1.0e-2}]}
  - {name: d, modes: [{name: failed, rate: 1.0e-5, repair_rate: 50.0}]}
cascades:
  - {on: b.failed, then: ['c.failed*2'], probability: 0.3}
  - {on: d.failed, then: [a.worn], probability: 0.5}
state_space: {max_events: 5, order: aggregated}
"""


def test_moderate_chain_matches_uniformization():
    chain = ms.build_chain(ms.loads_spec(REPAIRABLE))
    assert chain.n_states > 250
    times = [1.0, 100.0, 5000.0]
    ours = ms.solve(chain, times, method="krylov")
    ref = ms.solve(chain, times, method="uniformization")
    assert ours.method == "krylov"
    np.testing.assert_allclose(ours.probabilities, ref.probabilities, atol=1e-9, rtol=0)


def test_matches_storm():
    pytest.importorskip("stormpy")
    from storm_peer import storm_build_drn, storm_transient_all

    chain = ms.build_chain(ms.loads_spec(REPAIRABLE))
    model, ours_index, _ = storm_build_drn(chain)
    times = [10.0, 2000.0]
    storm, _ = storm_transient_all(model, ours_index, times)
    ours = ms.solve(chain, times, method="krylov").probabilities
    assert np.abs(ours - storm).max() <= 1e-9


def test_auto_picks_krylov_only_by_the_documented_rule(monkeypatch):
    chain = ms.build_chain(ms.loads_spec(REPAIRABLE))
    monkeypatch.setattr(numeric, "DENSE_MAX_STATES", 10)
    monkeypatch.setattr(numeric, "KRYLOV_MIN_STATES", 10)
    lam = float(-chain.generator.diagonal().min())
    limit = numeric.KRYLOV_MIN_RATE_TIME
    assert ms.solve(chain, [0.5 * limit / lam]).method == "uniformization"
    assert ms.solve(chain, [2.0 * limit / lam]).method == "krylov"
    monkeypatch.setattr(numeric, "KRYLOV_MIN_STATES", chain.n_states + 1)
    assert ms.solve(chain, [2.0 * limit / lam]).method == "uniformization"


def test_zero_time_and_no_transitions():
    p0 = np.array([0.25, 0.75])
    assert krylov_transient(sp.csr_matrix((2, 2)), p0, np.array([3.0])).tolist() == [p0.tolist()]
    q = sp.csr_matrix(np.array([[-1.0, 1.0], [0.0, 0.0]]))
    assert krylov_transient(q.T.tocsr(), p0, np.array([0.0])).tolist() == [p0.tolist()]


@pytest.mark.parametrize("t", [1e14, 1e17, 1e20])
def test_an_invariant_space_over_an_overflowing_step(t):
    # four states, so the first Arnoldi basis is invariant (a happy breakdown) and the step
    # is the whole interval: exp(1e20 H) overflows in scipy's squarings. That trial has no
    # candidate and must be rejected (accepting it crashed in _round_up_2_digits with a
    # math domain error); the halved steps reach the binomial steady state
    q = ms.build_chain(ms.loads_spec(
        "markovsys: 1\nname: x\ncomponents: [{name: u, count: 3, modes: [{name: failed, "
        "rate: 1.0e3, repair_rate: 5.0e2}]}]\n"))
    with np.errstate(all="ignore"):
        got = krylov_transient(q.generator.T.tocsr(), q.initial, np.array([t]))[0]
    a = 1e3 / 1.5e3
    exact = [math.comb(3, k) * a**k * (1 - a) ** (3 - k) for k in range(4)]
    np.testing.assert_allclose(got, exact, rtol=0, atol=1e-12)


def test_a_settled_chain_below_the_limit():
    # 256 states, rates 1e-5 .. 1e2 per h and cascades (no product form), at Λ t = 3e10,
    # below KRYLOV_MAX_RATE_TIME: settled long before, so p(t) is the steady state,
    # here from a sparse LU solve of π Q = 0 (at 3e11 the same chain took 24 s, at 9e11
    # it did not end: the limit)
    fail, repair = (1e-5, 1e-4, 1e-3, 3e-5), (1e2, 1.0, 1e-1, 10.0)
    comps = [{"name": f"u{i}", "modes": [{"name": "failed", "rate": fail[i % 4],
                                          "repair_rate": repair[i % 4]}]} for i in range(8)]
    cascades = [{"on": f"u{i}.failed", "then": [f"u{i + 1}.failed"], "probability": 0.05}
                for i in range(7)]
    chain = ms.build_chain(ms.spec_from_mapping({"markovsys": 1, "name": "stiff",
                                                 "components": comps, "cascades": cascades}))
    lam = float(-chain.generator.diagonal().min())
    assert 3e10 < numeric.KRYLOV_MAX_RATE_TIME
    got = ms.solve(chain, [3e10 / lam], method="krylov").probabilities[0]
    pi = np.array([ms.steady_state(chain)[label] for label in chain.labels])
    assert np.abs(got - pi).sum() <= 1e-12
