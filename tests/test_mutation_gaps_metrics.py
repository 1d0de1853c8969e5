"""Gaps in the tests of markovsys.assessment.metrics found by mutation testing
(``benchmarks/mutation.py``): the argument checks, each of which a mutant could remove
without any other test noticing."""

import numpy as np
import pytest

from markovsys.assessment.metrics import class_probabilities, expected_performance, reliability
from markovsys.errors import MetricsError


def test_three_dimensional_probabilities_are_refused():
    with pytest.raises(MetricsError, match="1-D or 2-D"):
        reliability(np.full((2, 2, 2), 0.25), ["ok", "loss"], up=["ok"])


def test_one_class_per_state():
    with pytest.raises(MetricsError, match="2 classes given for 3 states"):
        class_probabilities([0.5, 0.3, 0.2], ["ok", "loss"])


def test_one_performance_per_state():
    with pytest.raises(MetricsError, match=r"performance has shape \(3,\), expected \(2,\)"):
        expected_performance([0.9, 0.1], [1.0, 2.0, 3.0])


def test_unknown_policy_is_checked():
    # without the check an unknown policy would silently act as "exclude"
    with pytest.raises(MetricsError, match="'exclude' or 'error'"):
        expected_performance([0.9, 0.1], [2.0, float("nan")], unknown="ignore")
