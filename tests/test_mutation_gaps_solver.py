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


@pytest.mark.parametrize("method", ["dense", "sparse", "uniformization", "product"])
def test_an_explicit_method_is_used(method):
    import markovsys as ms

    chain = ms.build_chain(ms.loads_spec(TWO))
    res = ms.solve(chain, [0.5], method=method)
    assert res.method == method
    # P(nominal) = e^{-3t} whatever the method
    assert abs(res.probabilities[0, chain.index("nominal")] - np.exp(-1.5)) < 1e-12


def test_the_threaded_matrix_vector_product():
    # the row blocks run on threads must give the plain CSR product (checked against a dense one)
    import scipy.sparse as sp

    from markovsys.solvers.numeric import _MatVec

    rng = np.random.default_rng(7)
    a = sp.random(40, 40, density=0.2, random_state=rng, format="csr")
    x = rng.random(40)
    mv = _MatVec(a, min_nnz_per_block=30, max_blocks=3)
    try:
        assert len(mv.blocks) == 3
        np.testing.assert_allclose(mv(x), a.toarray() @ x, rtol=1e-14, atol=1e-15)
    finally:
        mv.close()
    one = _MatVec(a, min_nnz_per_block=10 ** 6)
    assert len(one.blocks) == 1 and one.pool is None
    np.testing.assert_allclose(one(x), a.toarray() @ x, rtol=1e-14, atol=1e-15)
