"""The run report shows the closed-form solution of small chains (issue: symbolic solutions)."""

import math

import pytest

import markovsys as ms
from markovsys.reports.run_report import closed_form, html_report, markdown
from markovsys.run import run

SPEC = """
markovsys: 1
name: two-pumps
components:
  - {name: pump_a, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: pump_b, modes: [{name: failed, rate: 2.0e-3}]}
mission: {times: [10, 1000]}
behavior:
  model: table
  options:
    default: {flow: 0.0}
    states:
      nominal: {flow: 2.0}
      pump_a.failed: {flow: 1.0}
      pump_b.failed: {flow: 1.0}
classes:
  - {name: loss, when: {metric: flow, below: 0.5}}
  - {name: ok}
"""


@pytest.fixture
def result(tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(SPEC)
    return run(path, out_dir=tmp_path / "out", executor="serial", cache=tmp_path / "c.sqlite",
               progress=False)


class TestClosedForm:
    def test_markdown_and_html_carry_the_formulas(self, result):
        md = markdown(result)
        assert "## Closed form" in md
        assert "P[loss](t)" in md
        page = html_report(result)
        assert "<h2>Closed form</h2>" in page
        assert "lambda_pump_a_failed" in page

    def test_formula_matches_the_numbers(self, result):
        sol = ms.solve_symbolic(result.chain)
        loss = sol.class_probabilities(result.state_classes)["loss"]
        for i, t in enumerate(result.times):
            assert sol.evaluate(loss, t) == pytest.approx(
                result.class_probabilities["loss"][i], rel=1e-12)
        # both pumps failed: (1 - e^{-a t})(1 - e^{-b t})
        t = 1000.0
        exact = (1 - math.exp(-1e-3 * t)) * (1 - math.exp(-2e-3 * t))
        assert result.class_probabilities["loss"][1] == pytest.approx(exact, rel=1e-12)

    def test_large_chains_get_none(self, result, monkeypatch):
        import markovsys.reports.run_report as report

        monkeypatch.setattr(report, "CLOSED_FORM_MAX_STATES", 2)
        assert closed_form(result) is None
