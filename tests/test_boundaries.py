"""Availability at its boundary ``G = W`` and EA's duration weighting, against closed forms
(issue 17, item 1).

A state is available when ``G >= W`` (eq. 1 of [Agte2010]); with integer metrics ties are
common, and the ``>=`` is written in three places: ``assessment.metrics`` (EA),
``assessment.sensitivity`` (dEA/dλ) and ``solvers.symbolic`` (EA in closed form). Each is
checked here on two independent non-repairable units ``a`` (rate α) and ``b`` (rate β)
with ``G`` = the number of working units (2, 1, 1, 0) and requirements equal to a value
of ``G``:

- interval 1, ``[0, 2]`` h, ``W = 1``: all but "both failed" (``G = 1 = W`` for one
  failure), ``A_1 = 1 - avg (1 - e^{-α t})(1 - e^{-β t})``;
- interval 2, ``[2, 8]`` h, ``W = 2``: only ``nominal`` (``G = 2 = W``) is available,
  ``A_2 = avg e^{-(α+β) t}``;

so ``EA = (2 A_1 + 6 A_2) / 8``, with two different availabilities over intervals of
different lengths (a wrong weighting shows). The averages are integrated by sympy from
the transient closed forms, independently of the code.
"""

import numpy as np
import pytest
import sympy

import markovsys as ms
from markovsys.assessment.sensitivity import availability_sensitivities

ALPHA, BETA = 0.3, 0.1
DURATIONS = [2.0, 6.0]
AT_LEAST = [1.0, 2.0]
SPEC = f"""
markovsys: 1
name: ties
components:
  - {{name: a, modes: [{{name: f, rate: {ALPHA}}}]}}
  - {{name: b, modes: [{{name: f, rate: {BETA}}}]}}
"""


def closed_form():
    """EA of the module docstring and its derivatives in α and β, as sympy expressions."""
    a, b, t = sympy.symbols("alpha beta t", positive=True)
    nominal = sympy.exp(-(a + b) * t)
    both = (1 - sympy.exp(-a * t)) * (1 - sympy.exp(-b * t))
    a1 = 1 - sympy.integrate(both, (t, 0, 2)) / 2
    a2 = sympy.integrate(nominal, (t, 2, 8)) / 6
    ea = (2 * a1 + 6 * a2) / 8
    at = {a: ALPHA, b: BETA}
    return (float(ea.subs(at)), float(sympy.diff(ea, a).subs(at)),
            float(sympy.diff(ea, b).subs(at)), float(a1.subs(at)), float(a2.subs(at)))


EA, DEA_DALPHA, DEA_DBETA, A1, A2 = closed_form()


@pytest.fixture(scope="module")
def chain():
    return ms.build_chain(ms.loads_spec(SPEC))


@pytest.fixture(scope="module")
def g(chain):
    return np.array([2.0 - st.events for st in chain.states])


def test_the_case_has_ties_and_unequal_intervals(g):
    # what the tests below rely on: every requirement is some state's G exactly, and the
    # two intervals differ in both availability and length
    assert set(AT_LEAST) <= set(g.tolist()) and sorted(g.tolist()) == [0.0, 1.0, 1.0, 2.0]
    assert abs(A1 - A2) > 0.5 and DURATIONS[0] != DURATIONS[1]


def test_availability_counts_a_tie(chain, g):
    p = ms.solve(chain, [8.0]).probabilities[0]
    both = (1 - np.exp(-ALPHA * 8)) * (1 - np.exp(-BETA * 8))
    assert ms.availability(p, g, 1.0) == pytest.approx(1 - both, rel=1e-12)
    assert ms.availability(p, g, 2.0) == pytest.approx(np.exp(-(ALPHA + BETA) * 8), rel=1e-12)


def test_expected_availability(chain, g):
    avg = ms.interval_averages(chain, DURATIONS).probabilities
    assert ms.expected_availability(avg, DURATIONS, g, AT_LEAST) == pytest.approx(EA, rel=1e-12)


def test_expected_availability_weights_by_duration():
    # the same per-interval availabilities, computed by hand, weighted 2 : 6 (not 1 : 1)
    p = [[0.25, 0.75], [0.5, 0.5]]
    g, w = [3.0, 1.0], [3.0, 3.0]
    assert ms.expected_availability(p, [2.0, 6.0], g, w) == 0.25 * 2 / 8 + 0.5 * 6 / 8
    assert ms.expected_availability(p, [6.0, 2.0], g, w) == 0.25 * 6 / 8 + 0.5 * 2 / 8


def test_availability_sensitivities(chain, g):
    sens = {s.parameter: s for s in availability_sensitivities(chain, DURATIONS, g, AT_LEAST)}
    assert sens["a.f"].expected_availability == pytest.approx(EA, rel=1e-12)
    assert sens["a.f"].dea_drate == pytest.approx(DEA_DALPHA, rel=1e-9)
    assert sens["b.f"].dea_drate == pytest.approx(DEA_DBETA, rel=1e-9)


def test_symbolic_expected_availability(chain, g):
    sol = ms.solve_symbolic(chain)
    ea = sol.expected_availability(DURATIONS, list(g), AT_LEAST)
    assert float(sol.evaluate(ea)) == pytest.approx(EA, rel=1e-12)
