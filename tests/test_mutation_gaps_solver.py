"""Gaps in the tests of markovsys.solvers (numeric, _kernel) found by mutation testing
(``benchmarks/mutation.py``)."""

import numpy as np
import pytest

from markovsys.solvers._kernel import stochastic


def test_stochastic_divide_projects_rows_onto_sum_one():
    e = np.array([[1.0, 3.0], [-1e-17, 2.0], [2.0, 2.0]])
    out = stochastic(e.copy(), divide=True)
    clipped = np.clip(e, 0.0, None)
    np.testing.assert_allclose(out, clipped / clipped.sum(axis=1)[:, None], rtol=0, atol=1e-16)
    assert out.min() >= 0.0


def test_stochastic_divide_refuses_another_row_sum():
    with pytest.raises(ValueError, match="row sums of 1"):
        stochastic(np.ones((1, 2)), row_sum=0.5, divide=True)


def test_poisson_weights_of_rate_zero():
    # e^{-0} 0^k / k! is 1 at k = 0 and 0 beyond
    from markovsys.solvers.numeric import poisson_weights

    left, w = poisson_weights(0.0)
    assert left == 0 and w.tolist() == [1.0]


def test_interval_averages_compare_by_identity():
    # the result holds arrays: a field-wise == would raise (ambiguous truth value of an
    # array), so it compares and hashes by identity
    import markovsys as ms

    chain = ms.build_chain(ms.loads_spec(
        "markovsys: 1\nname: one\ncomponents: [{name: a, modes: [{name: failed, rate: 1.0}]}]\n"))
    a, b = ms.interval_averages(chain, [1.0]), ms.interval_averages(chain, [1.0])
    assert a == a and a != b and len({a, b}) == 2


TWO = ("markovsys: 1\nname: two\ncomponents:\n"
       "  - {name: a, modes: [{name: failed, rate: 1.0}]}\n"
       "  - {name: b, modes: [{name: failed, rate: 2.0}]}\n")


def test_a_chain_started_elsewhere_is_not_solved_in_product_form():
    # product form multiplies marginals that start in 'nominal'; another start couples them
    from dataclasses import replace

    import markovsys as ms
    from markovsys.errors import SolverError
    from markovsys.solvers.numeric import product_obstacle

    chain = ms.build_chain(ms.loads_spec(TWO))
    assert product_obstacle(chain) is None
    start = np.zeros(chain.n_states)
    start[chain.index("a.failed")] = 1.0
    moved = replace(chain, initial=start, _cache={})
    assert "nominal" in product_obstacle(moved)
    with pytest.raises(SolverError, match="nominal"):
        ms.solve(moved, [1.0], method="product")


def test_a_negative_probability_beyond_rounding_is_an_error():
    # a solver that lost accuracy must say so, not clip the mass away
    from markovsys.errors import SolverError
    from markovsys.solvers.numeric import _NEGATIVE_TOLERANCE, _clean

    with pytest.raises(SolverError, match="lost accuracy"):
        _clean(np.array([[1.0 + 1e-3, -1e-3]]), "transient distribution")
    ok = _clean(np.array([[1.0, -_NEGATIVE_TOLERANCE / 2]]), "transient distribution")
    assert ok.min() >= 0.0
