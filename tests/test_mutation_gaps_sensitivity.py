"""Gaps in the tests of markovsys.solvers.sensitivity and markovsys.assessment.sensitivity
found by mutation testing (``benchmarks/mutation.py``)."""

import numpy as np

import markovsys as ms
from markovsys.solvers.sensitivity import interval_average_sensitivity

ONE = "markovsys: 1\nname: one\ncomponents: [{name: a, modes: [{name: failed, rate: 1.0}]}]\n"


def test_interval_averages_without_parameters():
    # no rate to differentiate: still the interval averages, here in closed form
    # (1/T) int_0^T e^{-t} dt = (1 - e^{-T}) / T on [0, 1], (e^{-1} - e^{-3}) / 2 on [1, 3]
    chain = ms.build_chain(ms.loads_spec(ONE))
    for method in ("block", "frechet", "sparse"):
        s = interval_average_sensitivity(chain, [1.0, 2.0], parameters=[], method=method)
        assert s.derivatives.shape == (0, 2, 2) and s.parameters == ()
        nominal = s.probabilities[:, chain.index("nominal")]
        np.testing.assert_allclose(nominal, [1 - np.exp(-1.0), (np.exp(-1.0) - np.exp(-3.0)) / 2],
                                   rtol=1e-13)
        np.testing.assert_allclose(s.probabilities.sum(axis=1), 1.0, rtol=1e-13)
