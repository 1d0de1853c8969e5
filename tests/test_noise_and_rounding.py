"""Noise and rounding in every report (issue 13, item 4).

- A sensitivity or difference below the accuracy of its quantity is ``< noise``, never a
  number with a sign (the accuracy: :mod:`markovsys.assessment.accuracy`).
- Ties (equal within the accuracy) share a rank; noise decides no order.
- Every probability shows its distance from 0 and 1 (``1 − 2.000e-09``), never ``1.000000``.
- Numeric columns are right-aligned; ``e+`` exponents read as numbers.
- ``markovsys uncertainty --strict`` exits 1 when an evaluation failed, as ``run`` does.

The layout in a browser is checked in ``test_report_layout.py``.
"""

import math

import pytest

import markovsys as ms
from markovsys.assessment.accuracy import (ACCURACY, competition_ranks, expectation_accuracy,
                                           is_noise)
from markovsys.assessment.sensitivity import (ModeImportance, RateSensitivity,
                                              importance_ranking, shared_ranks)
from markovsys.cli import main
from markovsys.reports import formatting, run_report, study_report
from markovsys.reports.formatting import (NBSP, NOISE_TEXT, change_text, html_table,
                                          markdown_table, near_one_text, plain,
                                          probability_text, text_table)
from markovsys.solvers.numeric import STEADY_STATE_TOLERANCE
from markovsys.workflows.run import run
from markovsys.workflows.study import study
from markovsys.reports.uncertainty_report import summary_text as uncertainty_summary
from markovsys.workflows.uncertainty import uncertainty

#: G = 100 - 50 (failed units) + 10 x; with the option ``noisy`` the design changes G by
#: 1e-13 x only (EG(high) - EG(low) ~ 2e-14, far below the accuracy of EG, 1e-12 x 100).
MODEL = '''
class Small:
    name = "small"
    version = "1"
    reacts_to = None

    def evaluate(self, failed_modes, design, options):
        x = float(design["x"])
        n = sum(failed_modes.values())
        g = 100.0 - 50.0 * n + (1e-13 * x if options.get("noisy") else 10.0 * x)
        return {"g": g, "lost": 1.0 if n >= 2 else 0.0}
'''

#: Two real modes, and two (``c``, ``d``) whose rates are so small that every change
#: they make is below the accuracy, like the King Air's ``ailerons.stuck`` at 8 h.
SPEC = """
markovsys: 1
name: noisy
components:
  - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: b, modes: [{name: failed, rate: 5.0e-4}]}
  - {name: c, modes: [{name: stuck, rate: 1.0e-15}]}
  - {name: d, modes: [{name: stuck, rate: 1.0e-15}]}
state_space: {max_events: 2}
mission:
  times: [10, 1000]
  intervals: [{duration: 10, metric: g, at_least: 80}]
behavior: {model: small_model:Small, design: {x: 1.0}, options: {noisy: NOISY}}
classes:
  - {name: system_loss, when: {metric: lost, at_least: 1}}
  - {name: degraded, when: {metric: g, below: 90}}
  - {name: operational}
study:
  metric: g
  periods: [10, 1000]
  loss_class: system_loss
  variables:
    x: {low: 0.9, baseline: 1.0, high: 1.1}
"""

#: One unit that fails once in 5e8 h and is repaired in 1 h: P(ok) is 1 - 2e-9 (λ/(λ + μ)
#: after the first hours), EA over the first 10 h 1 - 1.8e-9.
NEAR_ONE = """
markovsys: 1
name: near-one
components:
  - {name: unit, modes: [{name: failed, rate: 2.0e-9, repair_rate: 1.0, error_factor: 3}]}
mission:
  times: [10, 1000]
  intervals: [{duration: 10, metric: flow, at_least: 0.5}]
behavior:
  model: table
  options: {default: {flow: 0.0}, states: {nominal: {flow: 1.0}}}
classes:
  - {name: loss, when: {metric: flow, below: 0.5}}
  - {name: ok}
"""


def _write(tmp_path, noisy: bool):
    (tmp_path / "small_model.py").write_text(MODEL)
    path = tmp_path / "noisy.yaml"
    path.write_text(SPEC.replace("NOISY", "true" if noisy else "false"))
    return path


@pytest.fixture(scope="module")
def noisy_study(tmp_path_factory):
    root = tmp_path_factory.mktemp("noisy")
    return study(_write(root, noisy=True),
                 execution=ms.Execution(executor="inprocess", progress=False))


def _table(tables, title):
    return next(t for t in tables if t.title.startswith(title))


# ------------------------------------------------------------------ the accuracy
class TestAccuracy:
    def test_the_accuracy_is_the_solvers_stated_bound(self):
        assert ACCURACY == STEADY_STATE_TOLERANCE == 1e-12

    def test_the_accuracy_of_eg_scales_with_the_metric(self):
        assert expectation_accuracy([100.0, -1000.0, float("nan")]) == pytest.approx(1e-9)
        assert expectation_accuracy([float("nan")]) == 0.0

    def test_noise_is_below_the_accuracy_and_not_zero(self):
        # the issue's ailerons.stuck: dEA/dλ = -9.1e-16 exact, +1.67e-09 by forward
        # difference, λ = 2e-6, step +10 %: the changes are 1.8e-21 and 3.3e-16
        lam = 2.0e-6
        assert is_noise(-9.1e-16 * lam, ACCURACY)
        assert is_noise(1.67e-9 * 0.1 * lam, ACCURACY)
        assert not is_noise(0.0, ACCURACY) and not is_noise(2e-12, ACCURACY)
        assert not is_noise(None, ACCURACY)


class TestTies:
    def test_equal_within_the_accuracy_share_a_rank(self):
        assert competition_ranks([(3.277e-15,), (3.276e-15,), (1e-9,), (1e-9,), (1e-10,)],
                                 (1e-12,)) == (1, 1, 3, 3, 5)

    def test_a_difference_above_the_accuracy_is_not_a_tie(self):
        assert competition_ranks([(5e-12,), (3e-12,)], (1e-12,)) == (1, 2)

    def _ranking(self, rows):
        return [ModeImportance(i + 1, m, 8.0, 0.1, "loss", 1e-13, dp, 0.0, deg, 0.0)
                for i, (m, dp, deg) in enumerate(rows)]

    def test_the_issues_8_h_table(self):
        # ΔP 3.276e-15 and 3.277e-15 are both noise: ΔEG ranks them; where ΔEG is noise
        # too they tie
        rows = self._ranking([("left_engine.failed", 3.276e-15, -0.02408),
                              ("ailerons.stuck", 3.277e-15, -1.137e-05),
                              ("rudder.stuck", 3.277e-15, 8.565e-07)])
        assert shared_ranks(rows, eg_accuracy=1e-9) == (1, 2, 3)
        tied = self._ranking([("a", 3.276e-15, 2e-16), ("b", 3.277e-15, -1e-16)])
        assert shared_ranks(tied, eg_accuracy=1e-9) == (1, 1)

    def _sensitivity(self, name, dp, deg):
        return RateSensitivity(name, "failure", 1e-6, 8.0, 0.0, 0.0, 0.0, 0.1, deg, 0.0,
                               {"loss": 1e-13}, {"loss": 0.0}, {"loss": dp})

    def test_noise_decides_no_order(self):
        # both ΔP are noise (b's is larger): the change of EG orders them
        sens = [self._sensitivity("a", 3.2e-15, -0.5), self._sensitivity("b", 3.5e-15, -0.1)]
        ranking = importance_ranking(sens, "loss")[8.0]
        assert [m.parameter for m in ranking] == ["a", "b"]
        assert [m.rank for m in ranking] == [1, 2]

    def test_ties_share_a_rank_in_the_ranking(self):
        sens = [self._sensitivity("a", 3.2e-15, 1e-17), self._sensitivity("b", 3.5e-15, 2e-17),
                self._sensitivity("c", 4e-3, 1.0)]
        ranking = importance_ranking(sens, "loss", eg_accuracy=1e-10)[8.0]
        # both changes are noise: tied, in the order of their names
        assert [(m.parameter, m.rank) for m in ranking] == [("c", 1), ("a", 2), ("b", 2)]


# ------------------------------------------------------------------ formatting
class TestProbabilityText:
    @pytest.mark.parametrize("p", [1 - 2e-9, 1 - 1e-11, 0.9999995, 0.9995])
    def test_the_distance_from_one_is_visible(self, p):
        text = plain(probability_text(p))
        assert text.startswith("1 − ") and "1.000000" not in text
        assert float(text.split("− ")[1]) == pytest.approx(1 - p, rel=1e-3)

    def test_exact_values_and_the_middle(self):
        assert probability_text(1.0) == "1" and probability_text(0.0) == "0"
        assert probability_text(0.25) == "0.250000" and probability_text(2.5e-9) == "2.500e-09"
        assert probability_text(0.98285222123, decimals=9) == "0.982852221"

    def test_a_given_complement_is_used(self):
        assert plain(probability_text(1.0, complement=2e-17)) == "1 − 2.000e-17"

    def test_a_rounded_sum_is_not_a_distance(self):
        # 1 - (sum of every probability) = 2.2e-16 is rounding, far below the accuracy
        assert plain(probability_text(1 - 2.2e-16)) == f"1 − {NOISE_TEXT}"

    def test_no_break_spaces_hold_the_number_together(self):
        assert " " not in probability_text(1 - 2e-9)
        assert probability_text(1 - 2e-9) == f"1{NBSP}−{NBSP}2.000e-09"
        assert " " not in near_one_text(1 - 2e-9, 2e-9).split("(")[0].strip()

    def test_plain_text_and_markdown_have_plain_spaces(self):
        cell = probability_text(1 - 2e-9)
        assert NBSP not in text_table(["p"], [[cell]])
        assert NBSP not in markdown_table(["p"], [[cell]])
        assert NBSP in html_table(["p"], [[cell]], numeric_columns=[0])


class TestChangeText:
    def test_below_the_accuracy_is_noise_whatever_its_sign(self):
        assert change_text(-9.1e-16, 1e-12) == change_text(1.67e-16, 1e-12) == NOISE_TEXT

    def test_above_it_and_zero_are_numbers(self):
        assert change_text(-2.5e-9, 1e-12, 3) == "-2.5e-09"
        assert change_text(0.0, 1e-12) == change_text(-0.0, 1e-12) == "0"


class TestTables:
    def test_numeric_columns_are_right_aligned_in_text(self):
        lines = text_table(["state", "p"], [["nominal", "0.25"], ["b", "2.5e-07"]],
                           numeric_columns=[1]).splitlines()
        assert lines[2].endswith("   0.25") and lines[3].endswith("2.5e-07")

    @pytest.mark.parametrize("text", ["1e+08", "-2.5e+10", "3.1E+05", "2.5e-07", "-0.25", "7"])
    def test_numbers_with_exponents_are_numbers(self, text):
        assert formatting._is_number(text)
        assert '<td class="n">' in html_table(["x"], [[text]])

    @pytest.mark.parametrize("text", ["a.failed", "1-2", "e+08", "", "t=8 h"])
    def test_words_are_not_numbers(self, text):
        assert not formatting._is_number(text)

    def test_the_page_keeps_numbers_on_one_line(self):
        css = formatting.page_css(75, 0.9, "")
        assert "td.n{text-align:right;white-space:nowrap" in css
        assert "pre{white-space:pre-wrap" in css and "overflow-x:auto" in css

    def test_the_run_report_has_one_copy_of_the_numeric_css(self):
        assert run_report._CSS.count("td.n{") == study_report._CSS.count("td.n{") == 1


# ------------------------------------------------------------------ the reports
class TestStudyReport:
    def test_rate_sensitivities_of_tiny_rates_are_noise(self, noisy_study):
        table = _table(study_report.tables(noisy_study), "Failure-rate sensitivities")
        rows = {(r[0], r[1]): r for r in table.rows}
        for t in ("10", "1000"):
            row = rows[(f"{t}{NBSP}h", "c.stuck")]
            assert row[3:] == [NOISE_TEXT] * 6  # exact, forward, ΔEG x2, dP/dλ, ΔP
            real = rows[(f"{t}{NBSP}h", "a.failed")]
            assert NOISE_TEXT not in real and real[3].startswith("-")

    def test_availability_sensitivities_of_tiny_rates_are_noise(self, noisy_study):
        s = next(s for s in noisy_study.availability_sensitivities if s.parameter == "c.stuck")
        assert s.dea_drate != 0  # a number with a sign in the data...
        table = _table(study_report.tables(noisy_study), "Expected availability sens")
        row = next(r for r in table.rows if r[0] == "c.stuck")
        assert row[2:] == [NOISE_TEXT] * 3  # ...and noise in the report

    def test_design_sensitivities_below_the_accuracy_of_eg_are_noise(self, noisy_study):
        s = next(s for s in noisy_study.design_sensitivities if s.period == 10)
        assert 0 < abs(s.deg_range) < study_report.eg_accuracy(noisy_study)
        table = _table(study_report.tables(noisy_study), "Design sensitivities")
        for row in table.rows:
            assert row[2:5] == [NOISE_TEXT] * 3 and row[7] == NOISE_TEXT
            assert row[5] != NOISE_TEXT  # the nominal state's change is the model's own

    def test_the_accuracy_used_is_stated(self, noisy_study):
        text = study_report.summary_text(noisy_study)
        assert "accuracy: 1e-12 on a probability, EA or a change of one, 1.0e-10 on EG" in text
        assert "'< noise': below the accuracy stated at the top" in text

    def test_modes_that_tie_share_a_rank(self, noisy_study):
        table = _table(study_report.tables(noisy_study), "Importance of the failure modes")
        ranks = {(r[0], r[2]): r[1] for r in table.rows}
        for t in ("10", "1000"):
            assert ranks[(f"{t}{NBSP}h", "c.stuck")] == ranks[(f"{t}{NBSP}h", "d.stuck")] == "3"
            assert {ranks[(f"{t}{NBSP}h", m)] for m in ("a.failed", "b.failed")} == {"1", "2"}
        rows = [r for r in table.rows if r[2] in ("c.stuck", "d.stuck")]
        assert all(r[4] == r[5] == NOISE_TEXT for r in rows)

    def test_the_tornado_draws_noise_at_zero_in_name_order(self, noisy_study):
        rows = study_report._tornado_rows(noisy_study, 10.0)
        noise = [r for r in rows if r[0].endswith(f"({NOISE_TEXT})")]
        assert [r[0] for r in noise][::-1] == sorted(r[0] for r in noise)
        assert {r[0] for r in noise} == {f"rate c.stuck ({NOISE_TEXT})",
                                         f"rate d.stuck ({NOISE_TEXT})", f"x ({NOISE_TEXT})"}
        assert all(r[1] == 0.0 for r in noise)

    def test_numeric_columns_are_right_aligned(self, noisy_study):
        md = study_report.markdown(noisy_study)
        assert "| state | p (10 h) | p (1000 h) |\n|---|---:|---:|" in md
        page = study_report.html_report(noisy_study, plots=[])
        assert '<td class="n">10&nbsp;h</td>' in page or f'<td class="n">10{NBSP}h</td>' in page

    def test_the_json_keeps_its_keys_and_numbers(self, noisy_study):
        doc = study_report.to_dict(noisy_study)
        assert list(doc["probabilities"]) == ["10 h", "1000 h"]
        c = next(r for r in doc["rate_sensitivities"] if r["parameter"] == "c.stuck")
        assert c["deg_drate"] != 0 and isinstance(c["deg_drate"], float)


@pytest.fixture(scope="module")
def near_one(tmp_path_factory):
    path = tmp_path_factory.mktemp("near") / "near.yaml"
    path.write_text(NEAR_ONE)
    return run(path, execution=ms.Execution(executor="inprocess", progress=False))


class TestRunReport:
    def test_class_probabilities_show_their_distance_from_one(self, near_one):
        text = run_report.summary_text(near_one)
        ok = next(line for line in text.splitlines() if line.startswith("ok "))
        assert ok.split()[1:] == ["1", "−", "2.000e-09"] * 2 and "1.000000" not in text
        p_ok = near_one.class_probabilities["ok"][1]
        assert 0 < 1 - p_ok == pytest.approx(2e-9, rel=1e-6)

    def test_ea_and_its_intervals_show_their_distance_from_one(self, near_one):
        text = run_report.summary_text(near_one)
        ea = near_one.expected_availability
        assert 1 - ea == pytest.approx(2e-9 * (1 - (1 - math.exp(-10)) / 10), rel=1e-5)
        assert "Expected availability EA (eq. 1) = 1 − 1.80e-09 (8.7 nines)" in text
        row = next(line for line in text.splitlines() if line.startswith("interval 1 "))
        assert "1 − 1.800e-09" in row

    def test_the_accuracy_is_stated(self, near_one):
        assert "accuracy: 1e-12 on a probability" in run_report.summary_text(near_one)

    def test_every_table_right_aligns_its_numbers(self, near_one):
        md = run_report.markdown(near_one)
        assert "| class | t=10 h | t=1000 h |\n|---|---:|---:|" in md
        assert "| state | class | p(t=10 h) | p(t=1000 h) | flow |\n|---|---|---:|---:|---:|" in md
        page = run_report.html_report(near_one)
        assert page.count("td.n{") == 1

    def test_the_input_rates_are_a_table(self, near_one):
        table = run_report.rates_table(near_one)
        assert table.headers[:4] == ["mode", "units", "failure rate [1/h]", "MTBF [h]"]
        assert table.rows == [["unit.failed", "1", "2e-09", "5e+08", "1", "1",
                               "lognormal EF 3"]]
        assert "Failure and repair rates" in run_report.summary_text(near_one)

    def test_the_main_metric_of_every_state_is_drawn(self, near_one):
        assert run_report.plot_state_metric(near_one)[:4] == b"\x89PNG"
        assert "<h2>Main metric of every state, by class</h2><img" in \
            run_report.html_report(near_one)


# pure-Python models, and the tests read text: the command line's jobs run in process and
# the PNGs are not drawn (tests/quick.py)
@pytest.mark.usefixtures("jobs_in_process", "undrawn_figures")
class TestUncertainty:
    def test_values_near_one_show_their_distance(self, tmp_path):
        u = uncertainty(ms.loads_spec(NEAR_ONE), samples=50, execution="inprocess")
        text = uncertainty_summary(u)
        line = next(x for x in text.splitlines() if "P(ok) at 10 h" in x)
        assert line.count("1 − ") == 5  # mean, p05, p50, p95, nominal
        assert "mean 1," not in line and "nominal 1;" not in line
        q = u.quantity("P(ok)", 10.0)
        assert f"1 − {1 - q.mean:.3e}" in line
        assert "EA: mean 1 − " in text

    FLAKY = '''
class Flaky:
    name = "flaky"
    version = "1"
    reacts_to = None

    def evaluate(self, failed_modes, design, options):
        if failed_modes:
            raise RuntimeError("cannot run a failed state")
        return {"flow": 1.0}
'''

    def test_strict_exits_1_when_an_evaluation_failed(self, tmp_path, capsys):
        (tmp_path / "flaky.py").write_text(self.FLAKY)
        spec = tmp_path / "flaky.yaml"
        spec.write_text(NEAR_ONE.replace("model: table", "model: flaky:Flaky"))
        args = ["uncertainty", str(spec), "--samples", "20", "--executor", "serial",
                "--no-cache", "--no-progress", "--out", str(tmp_path / "u")]
        assert main(args) == 0
        assert "WARNING: 1 evaluation(s) failed" in capsys.readouterr().out
        assert main(args + ["--strict"]) == 1
        assert main(args + ["--strict", "-q"]) == 1

    def test_strict_passes_when_nothing_failed(self, tmp_path):
        spec = tmp_path / "near.yaml"
        spec.write_text(NEAR_ONE)
        assert main(["uncertainty", str(spec), "--samples", "20", "--executor", "serial",
                     "--no-cache", "--no-progress", "--out", str(tmp_path / "u"), "--strict",
                     "-q"]) == 0


@pytest.mark.usefixtures("undrawn_figures")  # the text is read, not the PNGs
def test_no_probability_in_a_report_reads_as_one(tmp_path):
    """Regression (the issue's ``operational 1.000000`` at 8 h): nothing in the text, the
    Markdown or the HTML is ``1.000000`` where the probability is below 1."""
    path = tmp_path / "near.yaml"
    path.write_text(NEAR_ONE)
    res = run(path, out=tmp_path / "o",
              execution=ms.Execution(executor="inprocess", progress=False))
    for name in ("report.md", "report.html"):
        assert "1.000000" not in (tmp_path / "o" / name).read_text()
    assert "1.000000" not in run_report.summary_text(res)
    assert 0 < 1 - res.expected_availability < 1e-8
