"""Tests of markovsys.workflows.study and markovsys.reports.study_report: the study section, designs, design
sensitivities, the study command end to end on a tiny user model (numbers checked against
closed forms), cache reuse and resumption, failures, a reduced King Air study, and the
HTML report rendered in headless Chromium."""

import json
import math
import os
import shutil
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import markovsys as ms
from markovsys.evaluation.cache import ResultCache
from rebuild import rebuilt
from markovsys.cli import main
from markovsys.errors import AllEvaluationsFailed, SpecError
from markovsys.workflows.study import (DesignVariable, design_sensitivities, study, study_config,
                             study_designs)
from browser import page_problems
from needs import chromium

REPO = Path(__file__).resolve().parents[1]

MODEL = '''
class Tiny:
    """G = 100 x - 20 y (number of failed modes) - 30 x^2 when b has failed."""
    name = "tiny"
    version = "1"
    reacts_to = None

    def evaluate(self, failed_modes, design, options):
        x, y = float(design["x"]), float(design["y"])
        if design.get("fail_on_b") and "b.failed" in failed_modes:
            raise RuntimeError("b cannot be flown")
        n = sum(failed_modes.values())
        g = 100.0 * x - 20.0 * n * y - (30.0 * x * x if "b.failed" in failed_modes else 0.0)
        m = {"g": g, "bank_deg": 15.0 - 3.0 * n, "lost": 1.0 if g < 0 else 0.0}
        if options.get("series"):
            from markovsys.evaluation.plugins import Evaluation
            t = [0.1 * i for i in range(50)]
            return Evaluation(m, {"time_s": t, "beta_deg": [0.1 * n * v for v in t],
                                  "phi_deg": [15.0 - n * v for v in t]})
        return m
'''

SPEC = """
markovsys: 1
name: tiny-study
components:
  - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: b, modes: [{name: failed, rate: 5.0e-4, repair_rate: 0.01}]}
mission:
  times: [10, 1000]
  intervals:
    - {duration: 10, metric: g, at_least: 50}
    - {duration: 990, metric: g, at_least: 20}
behavior:
  model: tiny_model:Tiny
  design: {fail_on_b: false}
classes:
  - {name: system_loss, when: {metric: lost, at_least: 1}}
  - {name: degraded, when: {metric: g, below: 90}}
  - {name: operational}
study:
  metric: g
  periods: [10, 1000]
  rate_perturbation: 0.1
  variables:
    x: {low: 0.9, baseline: 1.0, high: 1.1, label: "x [-]"}
    y: {low: 1.8, baseline: 2.0, high: 2.2}
  plots:
    scatter_x: bank_deg
    series:
      states: [nominal, b.failed]
      designs: [baseline, x-high]
      x: time_s
      y: [beta_deg, phi_deg]
      options: {series: true}
"""


def g_of(label, x, y):
    n = 0 if label == "nominal" else len(label.split("+"))
    return 100.0 * x - 20.0 * n * y - (30.0 * x * x if "b.failed" in label else 0.0)


@pytest.fixture
def project(tmp_path):
    (tmp_path / "tiny_model.py").write_text(MODEL)
    spec = tmp_path / "tiny.yaml"
    spec.write_text(SPEC)
    return tmp_path, spec


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """One study run through the CLI, shared by the checks of its results."""
    root = tmp_path_factory.mktemp("study")
    (root / "tiny_model.py").write_text(MODEL)
    spec = root / "tiny.yaml"
    spec.write_text(SPEC)
    code = main(["study", str(spec), "--out", str(root / "out"), "--cache",
                 str(root / "c.sqlite"), "--jobs", "2", "-q"])
    assert code == 0
    result = study(spec, out=root / "out2",
                   execution=ms.Execution(executor="inprocess", cache=root / "c.sqlite"))
    return root, spec, result


def spec_with(study_section, extra=""):
    text = SPEC.split("study:")[0] + extra + "study:\n" + textwrap.indent(
        textwrap.dedent(study_section).strip("\n"), "  ") + "\n"
    return ms.loads_spec(text, source="test.yaml")


class TestStudyConfig:
    def test_defaults(self):
        cfg = study_config(spec_with("metric: g\nperiods: [8]"))
        assert (cfg.metric, cfg.periods, cfg.variables) == ("g", (8.0,), ())
        assert (cfg.probabilities, cfg.rate_perturbation, cfg.rates) == ("end", 0.1, None)
        assert cfg.loss_class == "system_loss"
        assert cfg.series is None

    def test_loss_class_defaults_to_the_first_class(self):
        text = SPEC.replace("system_loss", "crash").split("study:")[0] + (
            "study: {metric: g, periods: [8]}\n")
        assert study_config(ms.loads_spec(text)).loss_class == "crash"

    def test_full_section(self, project):
        cfg = study_config(ms.load_spec(project[1]))
        assert [v.name for v in cfg.variables] == ["x", "y"]
        assert cfg.variables[0] == DesignVariable("x", 0.9, 1.0, 1.1, "x [-]")
        assert cfg.series.designs == ("baseline", "x-high")
        assert cfg.series.options == {"series": True}

    @pytest.mark.parametrize("section, path, message", [
        ("periods: [8]", "study", "'metric' is required"),
        ("metric: g\nperiods: []", "study.periods", "non-empty list"),
        ("metric: g\nperiods: [8, -1]", "study.periods[1]", "must be > 0"),
        ("metric: g\nperiods: [8, 8]", "study.periods", "distinct"),
        ("metric: g\nperiods: [x]", "study.periods[0]", "finite number"),
        ("metric: g\nperiods: [8]\nbogus: 1", "study.bogus", "unknown key 'bogus'"),
        ("metric: g\nperiods: [8]\nprobabilities: mean", "study.probabilities", "'end'"),
        ("metric: g\nperiods: [8]\nrate_perturbation: 0", "study.rate_perturbation",
         "non-zero"),
        ("metric: g\nperiods: [8]\nrates: [a.broken]", "study.rates[0]", "valid: a.failed"),
        ("metric: g\nperiods: [8]\nloss_class: crash", "study.loss_class", "no class 'crash'"),
        ("metric: g\nperiods: [8]\nvariables: {x: {low: 2, baseline: 2, high: 1}}",
         "study.variables.x.high", "must be greater than low"),
        ("metric: g\nperiods: [8]\nvariables: {x: {low: 1, baseline: 3, high: 2}}",
         "study.variables.x.baseline", "between low"),
        ("metric: g\nperiods: [8]\nvariables: {x: {low: 1, high: 2}}",
         "study.variables.x", "'baseline' is required"),
        ("metric: g\nperiods: [8]\nvariables: {x: {low: 1, baseline: 1.5, high: 2, mid: 3}}",
         "study.variables.x.mid", "unknown key 'mid'"),
        ("metric: g\nperiods: [8]\nplots: {series: {states: [nominal], designs: [x-low]}}",
         "study.plots.series.designs[0]", "no design 'x-low'"),
    ])
    def test_errors_name_the_line(self, section, path, message):
        # the spec layer validates the section as it loads the spec
        with pytest.raises(SpecError, match=message) as err:
            spec_with(section)
        assert err.value.key_path == path
        assert err.value.line is not None and err.value.file == "test.yaml"

    def test_no_study_section(self):
        with pytest.raises(SpecError, match="no 'study' section"):
            study_config(ms.loads_spec(SPEC.split("study:")[0]))


class TestStudyDesigns:
    def test_names_and_values(self, project):
        spec = ms.load_spec(project[1])
        designs = study_designs(spec, study_config(spec))
        assert [d.name for d in designs] == ["baseline", "x-low", "x-high", "y-low", "y-high"]
        assert designs[0].design == {"fail_on_b": False, "x": 1.0, "y": 2.0}
        assert designs[2].design == {"fail_on_b": False, "x": 1.1, "y": 2.0}
        assert (designs[3].variable, designs[3].level, designs[3].value) == ("y", "low", 1.8)


class TestDesignSensitivities:
    def test_asymmetric_table_is_a_secant(self):
        v = DesignVariable("sweep", 0.0, 4.0, 15.0)
        eg = {"baseline": [5.0, 4.0], "sweep-low": [6.0, 5.0], "sweep-high": [0.0, 1.0]}
        gn = {"baseline": 5.0, "sweep-low": 5.0, "sweep-high": 5.0}
        cls = {n: {"loss": np.array([0.1, 0.2]) * (1 + k)} for k, n in enumerate(eg)}
        s8, s20 = design_sensitivities([v], [8.0, 20.0], eg, gn, cls)
        assert s8.deg_dx == pytest.approx(-6.0 / 15.0)
        assert s8.deg_per_10pct == pytest.approx(-6.0 / 15.0 * 0.4)
        assert s20.deg_range == pytest.approx(-4.0)
        assert s8.dclass_range["loss"] == pytest.approx(0.1 * 3 - 0.1 * 2)
        assert math.isinf(s8.expectation_ratio)

    def test_empty(self):
        assert design_sensitivities([], [8.0], {}, {}) == ()


class TestStudyEndToEnd:
    def test_files(self, done):
        root = done[0]
        names = sorted(os.listdir(root / "out"))
        for f in ("study.json", "runs.csv", "probabilities.csv", "designs.csv",
                  "design_sensitivities.csv", "rate_sensitivities.csv",
                  "availability_sensitivities.csv", "importance.csv", "scatter.png",
                  "series.png", "tornado-10h.png", "tornado-1000h.png", "report.md",
                  "report.html"):
            assert f in names
            assert (root / "out" / f).stat().st_size > 100
        data = json.loads((root / "out" / "study.json").read_text())
        assert data["runs"]["pairs"] == 20 and data["runs"]["jobs"] == 24
        assert len(data["designs"]) == 5
        html = (root / "out" / "report.html").read_text()
        assert html.count("data:image/png;base64,") == 4
        md = (root / "out" / "report.md").read_text()
        assert "![" in md and "tornado-10h.png" in md

    def test_second_run_is_all_cached(self, done):
        result = done[2]
        assert result.runs.n_evaluated == 0 and result.runs.n_cached == 24
        assert result.runs.n_failed == 0 and result.warnings == ()

    def test_expected_performance_against_closed_form(self, done):
        _, spec, result = done
        chain = ms.build_chain(ms.load_spec(spec))
        p = ms.solve(chain, [10.0, 1000.0]).probabilities
        for d in result.designs:
            g = np.array([g_of(lab, d.design["x"], d.design["y"]) for lab in chain.labels])
            np.testing.assert_allclose(result.expected_performance[d.name], p @ g, rtol=1e-12)

    def test_design_sensitivity_against_closed_form(self, done):
        _, spec, result = done
        chain = ms.build_chain(ms.load_spec(spec))
        p = ms.solve(chain, [10.0, 1000.0]).probabilities
        has_b = np.array(["b.failed" in lab for lab in chain.labels])
        n = np.array([0 if lab == "nominal" else len(lab.split("+")) for lab in chain.labels])
        for s in result.design_sensitivities:
            i = result.periods.index(s.period)
            if s.variable == "x":  # EG = 100 x - 40 E[n] - 30 x^2 P(b): central diff. exact
                exact = 100.0 - 60.0 * 1.0 * p[i, has_b].sum()
                assert s.dgn_dx == pytest.approx(100.0)
            else:  # EG linear in y: -20 E[n]
                exact = -20.0 * (p[i] @ n)
                assert s.dgn_dx == pytest.approx(0.0)
            assert s.deg_dx == pytest.approx(exact, rel=1e-9)
            assert s.deg_per_10pct == pytest.approx(exact * 0.1 * s.x_baseline, rel=1e-9)

    def test_rate_sensitivities_and_importance(self, done):
        _, spec, result = done
        chain = ms.build_chain(ms.load_spec(spec))
        g = np.array([g_of(lab, 1.0, 2.0) for lab in chain.labels])
        h = 1e-5
        for s in result.rate_sensitivities:
            def eg(factor, s=s):
                c = rebuilt(chain, {s.parameter: s.rate_per_time_unit * factor})
                return float(ms.solve(c, [s.time]).probabilities[0] @ g)
            fd = (eg(1 + h) - eg(1 - h)) / (2 * h * s.rate_per_time_unit)
            assert s.deg_drate == pytest.approx(fd, rel=1e-6)
            # the study's forward difference is the chain enumerated again at the step
            assert s.delta_eg_fd == pytest.approx(eg(1 + s.perturbation) - eg(1), rel=1e-9)
        ranking = result.importance[1000.0]
        assert [m.rank for m in ranking] == [1, 2]
        assert abs(ranking[0].delta_loss_probability) >= abs(ranking[1].delta_loss_probability)
        assert {m.parameter for m in ranking} == {"a.failed", "b.failed"}
        assert len(result.availability_sensitivities) == 2

    def test_baseline_has_the_reliability_measures_of_a_run(self, done):
        # issue 13: MTTF and the importance measures in the study report too, for the
        # baseline, the same numbers assess() gives a run of that design
        root, _, result = done
        base = result.assessments["baseline"]
        again = ms.assess(result.chain, result.solution, result.evaluations["baseline"],
                          reliability=True, importance=True)
        assert base.mean_time_to and base.mean_time_to == again.mean_time_to
        assert [m.birnbaum for m in base.importance] == [m.birnbaum for m in again.importance]
        assert all(not a.mean_time_to for n, a in result.assessments.items() if n != "baseline")
        md = (root / "out" / "report.md").read_text()
        assert "## Baseline design: mean time to each class (MTTF)" in md
        assert "## Baseline design: importance of the failure modes for" in md

    def test_classes_and_series(self, done):
        result = done[2]
        assert result.state_classes["baseline"] == ("operational", "degraded", "degraded",
                                                    "system_loss")
        assert [(s.design, s.state, s.status) for s in result.series] == [
            ("baseline", "nominal", "ok"), ("baseline", "b.failed", "ok"),
            ("x-high", "nominal", "ok"), ("x-high", "b.failed", "ok")]
        assert len(result.series[1].series["beta_deg"]) == 50

    def test_resume_runs_only_what_is_missing(self, done, tmp_path):
        root, spec, _ = done
        cache = tmp_path / "c.sqlite"
        shutil.copy(root / "c.sqlite", cache)
        with ResultCache(cache) as db:
            keys = db.keys()
            db.delete(keys[:5])
        r = study(spec, execution=ms.Execution(executor="inprocess", cache=cache))
        assert (r.runs.n_evaluated, r.runs.n_cached) == (5, 19)

    def test_failures_are_unknown_and_strict_exits_1(self, project):
        root, spec = project
        spec.write_text(SPEC.replace("fail_on_b: false", "fail_on_b: true"))
        r = study(spec, execution="inprocess")
        assert r.runs.n_failed > 0
        assert r.state_classes["baseline"][2] == "unknown"
        assert any("failed to evaluate" in w for w in r.warnings)
        # unknown: every state with b failed, i.e. P(b failed) of the repairable b at 1000 h
        lam, mu = 5.0e-4, 0.01
        assert r.unknown_probability["baseline"][1] == pytest.approx(
            lam / (lam + mu) * (1 - math.exp(-(lam + mu) * 1000.0)), rel=1e-9)
        code = main(["study", str(spec), "--no-cache", "--executor", "serial", "--out",
                     str(root / "o"), "--strict", "-q"])
        assert code == 1

    def test_period_averages_and_no_classes(self, project):
        root, spec = project
        text = SPEC.replace("  rate_perturbation: 0.1\n", "  rate_perturbation: 0.1\n"
                            "  probabilities: average\n  rates: [b.failed, b.failed:repair]\n")
        text = text.split("classes:")[0] + "study:" + text.split("study:")[1]
        spec.write_text(text)
        r = study(spec, execution="inprocess")
        chain = ms.build_chain(ms.load_spec(spec))
        avg = np.vstack([ms.interval_averages(chain, [T]).probabilities[0] for T in (10.0, 1000.0)])
        np.testing.assert_allclose(r.probabilities, avg, rtol=1e-12)
        g = np.array([g_of(lab, 1.0, 2.0) for lab in chain.labels])
        np.testing.assert_allclose(r.expected_performance["baseline"], avg @ g, rtol=1e-12)
        assert r.config.loss_class is None
        assert {s.parameter for s in r.rate_sensitivities} == {"b.failed", "b.failed:repair"}
        for s in r.rate_sensitivities:  # EG rises with repair, falls with failures
            assert (s.deg_drate > 0) == (s.kind == "repair")
        ranking = r.importance[1000.0]
        assert math.isnan(ranking[0].loss_probability)
        assert abs(ranking[0].delta_eg) >= abs(ranking[1].delta_eg)

    def test_every_run_failing_is_an_error(self, project):
        root, spec = project
        spec.write_text(SPEC.replace("    x: {low", "    z: {low").replace(
            "designs: [baseline, x-high]", "designs: [baseline]"))
        # the CLI's exit 1 (tests/test_all_failed.py); 20 runs of the designs and the 2 of
        # the series plot; no out: no log to name
        with pytest.raises(AllEvaluationsFailed, match=r"every evaluation failed \(22 of 22\); "
                           r"the first, state .* of design baseline: .*KeyError: 'x'"):
            study(spec, execution="inprocess")

    def test_metric_not_returned(self, project):
        root, spec = project
        spec.write_text(SPEC.replace("  metric: g\n  periods", "  metric: flow\n  periods"))
        with pytest.raises(SpecError, match="metric 'flow' is not returned"):
            study(spec, execution="inprocess")

    def test_unknown_series_state(self, project, capsys):
        root, spec = project
        spec.write_text(SPEC.replace("states: [nominal, b.failed]", "states: [c.failed]"))
        assert main(["study", str(spec), "--no-cache", "--out", str(root / "o")]) == 2
        assert "no state labelled 'c.failed'" in capsys.readouterr().err

    def test_no_behavior_section(self, tmp_path):
        spec = tmp_path / "s.yaml"
        spec.write_text("markovsys: 1\nname: s\ncomponents: [{name: a, modes: [{name: f, rate: "
                        "1}]}]\nstudy: {metric: g, periods: [1]}\n")
        with pytest.raises(SpecError, match="needs a 'behavior' section"):
            study(spec, execution=ms.Execution())


class TestReducedKingAir:
    def test_wing_sweep_only(self, tmp_path):
        """The King Air spec with one Table 1 variable: 3 designs x 8 states."""
        data = yaml.safe_load((REPO / "specs" / "king-air-200.yaml").read_text())
        data["study"]["variables"] = {"wing_sweep_deg": data["study"]["variables"][
            "wing_sweep_deg"]}
        data["study"]["plots"]["series"]["designs"] = ["baseline"]
        data["study"]["plots"]["series"]["states"] = ["left_engine.failed"]
        data.pop("optimize")  # it names variables this reduced study no longer has
        spec = tmp_path / "ka.yaml"
        spec.write_text(yaml.safe_dump(data))
        t0 = time.monotonic()
        r = study(spec, out=tmp_path / "out",
                  execution=ms.Execution(workers=2, cache=tmp_path / "c.sqlite"))
        assert time.monotonic() - t0 < 120
        assert r.runs.n_pairs == 24 and r.runs.n_failed == 0
        nominal = r.performance["baseline"][0]
        assert nominal > 0  # the baseline climbs in the turn
        # over an 8 h sortie p_nominal = exp(-2e-5 * 8): EG is almost the nominal Ps
        eg8 = r.expected_performance["baseline"][0]
        assert eg8 == pytest.approx(nominal, rel=1e-2)
        for s in r.rate_sensitivities:
            assert s.deg_drate_fd == pytest.approx(s.deg_drate, rel=0.05)
        assert [m.parameter for m in r.importance[8.0]][0] in {m.key for m in r.spec.modes}
        assert (tmp_path / "out" / "series.png").stat().st_size > 1000


class TestHtmlInBrowser:
    def test_in_headless_chromium(self, done, tmp_path):
        page = done[0] / "out" / "report.html"
        assert page.read_text().count("<img ") >= 3  # the plots the probe must see loaded
        # every plot loaded, nothing off the page, no NaN or inf in the text
        # (tests/browser.py); y does not move G_nominal, so its EG/G_nominal ratio, inf
        # (DesignSensitivity.expectation_ratio), reads "only in EG"
        problems = page_problems(chromium(), page, 1200, tmp_path)
        assert problems == []
        assert page.read_text().count("<td class=\"n\">only in EG</td>") == 2
