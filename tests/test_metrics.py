"""Tests of markovsys.assessment.metrics against hand-computed values."""

import numpy as np
import pytest

import markovsys as ms


@pytest.fixture
def chain():
    return ms.build_chain(ms.loads_spec("""
markovsys: 1
name: m
components:
  - {name: a, modes: [{name: f, rate: 1.0e-3}]}
  - {name: b, modes: [{name: f, rate: 2.0e-3}]}
"""))


class TestPerformanceVector:
    def test_default_and_unknown_label(self, chain):
        g = ms.performance_vector(chain, {"nominal": 3.0, "a.f": 1.0}, default=0.0)
        assert g.tolist() == [3.0, 1.0, 0.0, 0.0]
        with pytest.raises(ms.MetricsError, match="did you mean"):
            ms.performance_vector(chain, {"a.fx": 1.0})


class TestExpectations:
    def test_eg_by_hand(self, chain):
        p = np.array([[0.7, 0.1, 0.15, 0.05]])
        g = np.array([100.0, 50.0, 20.0, -10.0])
        assert ms.expected_performance(p, g)[0] == pytest.approx(70 + 5 + 3 - 0.5)

    def test_eg_unknown_excluded_and_reported(self):
        p = [0.7, 0.3]
        g = [10.0, float("nan")]
        assert ms.expected_performance(p, g) == pytest.approx(7.0)
        assert ms.unknown_probability(p, g) == pytest.approx(0.3)
        with pytest.raises(ms.MetricsError):
            ms.expected_performance(p, g, unknown="error")

    def test_ea_by_hand(self):
        # two intervals: 2 h needing G >= 50 (A = 0.9), then 6 h needing G >= 10 (A = 0.7);
        # weighted by duration, not averaged (0.8)
        p = [[0.9, 0.08, 0.02], [0.5, 0.2, 0.3]]
        g = [100.0, 20.0, 0.0]
        ea = ms.expected_availability(p, [2.0, 6.0], g, [50.0, 10.0])
        assert ea == pytest.approx((0.9 * 2 + 0.7 * 6) / 8, rel=1e-15)

    def test_ea_shape_errors(self):
        with pytest.raises(ms.MetricsError):
            ms.expected_availability([[1.0]], [1.0, 2.0], [1.0], [0.0])

    def test_class_probabilities_and_reliability(self):
        p = np.array([[0.5, 0.3, 0.2], [0.2, 0.3, 0.5]])
        cls = ["operational", "mission_loss", "system_loss"]
        cp = ms.class_probabilities(p, cls, ["system_loss", "mission_loss", "operational", "x"])
        assert list(cp) == ["system_loss", "mission_loss", "operational", "x"]
        np.testing.assert_allclose(cp["system_loss"], [0.2, 0.5])
        np.testing.assert_allclose(cp["x"], [0.0, 0.0])
        np.testing.assert_allclose(ms.reliability(p, cls, up=["operational", "mission_loss"]),
                                   [0.8, 0.5])
