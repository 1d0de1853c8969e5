"""``run --tolerance``: probability-ordered evaluation with bounds (issue 15, item 1).

The reference is always the full evaluation of the same spec: the bounds of a
run with a tolerance must contain it, and the stopping rule is re-derived here
from the state probabilities, not from the selection's own numbers.
"""

import json
import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import markovsys as ms
from markovsys.assessment.assess import assess
from markovsys.cli import main
from markovsys.evaluation.executors import InProcessExecutor
from markovsys.evaluation.runner import UNEVALUATED, evaluate, evaluate_within
from markovsys.reports.run_report import markdown, to_dict
from markovsys.workflows.run import UnboundedMetricWarning, run
from specgen import spec_mappings

MODELS = pathlib.Path(__file__).parent / "models"
# the models here are pure Python and no test looks at a figure: the command line's jobs
# run in process, and the reports' PNGs are not drawn (tests/quick.py)
pytestmark = pytest.mark.usefixtures("jobs_in_process", "undrawn_figures")
CLASSES = [{"name": "loss", "when": {"metric": "flow", "below": 8}},
           {"name": "degraded", "when": {"metric": "g", "below": 50}}, {"name": "ok"}]


@pytest.fixture(scope="module", autouse=True)
def models_on_path():
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(MODELS))
        yield


@pytest.fixture(scope="module")
def serial():
    with InProcessExecutor() as ex:  # no worker process: the models here cannot crash
        yield ex


def _within(value, lower, upper):
    slack = 1e-12 * (1.0 + np.abs(value))
    return bool(np.all(lower - slack <= value) and np.all(value <= upper + slack))


@settings(max_examples=20, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=spec_mappings(max_components=3, cascades=True),
       tolerance=st.sampled_from([0.0, 1e-6, 1e-3, 0.05, 1.0, 50.0]),
       times=st.sampled_from([[0.1], [0.5, 3.0]]))
def test_the_bounds_contain_the_full_evaluation(data, tolerance, times, serial):
    data.update(mission={"times": times, "intervals": [
        {"duration": 1.0, "metric": "flow", "at_least": 9}, {"duration": 2.0, "metric": "g",
                                                            "at_least": 40}]},
                behavior={"model": "bounded:Bounded"}, classes=CLASSES)
    spec = ms.spec_from_mapping(data)
    chain = ms.build_chain(spec)
    sol = ms.solve(chain, times)
    averages = ms.interval_averages(chain, [1.0, 2.0])
    weights = np.vstack([sol.probabilities, averages.probabilities])
    full = assess(chain, sol,
                  evaluate(chain, execution=ms.Execution(executor=serial, progress=False)))
    ev = evaluate_within(chain, weights, tolerance,
                         execution=ms.Execution(executor=serial, progress=False))
    part = assess(chain, sol, ev)
    b = part.bounds
    for name in full.class_names:
        assert _within(full.class_probabilities[name], b.classes[name].lower,
                       b.classes[name].upper), name
    for m in ("g", "flow"):
        bound = b.expected_performance[m]
        assert _within(full.expected_performance[m], bound.lower, bound.upper), m
        assert _within(bound.value, bound.lower, bound.upper)
    ea = b.expected_availability
    assert _within(full.expected_availability, ea.lower, ea.upper)
    # the stopping rule, from the probabilities: what is left, times the largest range (100)
    skipped = np.array([s.status == UNEVALUATED for s in ev.states])
    assert np.all(weights[:, skipped].sum(axis=1) * 100.0 <= tolerance * (1 + 1e-9))
    assert np.allclose(b.unevaluated_probability, sol.probabilities[:, skipped].sum(axis=1),
                       rtol=1e-12, atol=0)
    # ... and by decreasing probability: nothing skipped is above anything evaluated
    peak = weights.max(axis=0)
    done = np.array([s.ok for s in ev.states])
    if skipped.any() and done.any():
        job_peak = {}
        for s in ev.states:
            if s.job is not None:
                job_peak[s.job] = max(job_peak.get(s.job, 0.0), peak[s.index])
        evaluated = {s.job for s in ev.states if s.ok}
        assert max(job_peak[j] for j in set(job_peak) - evaluated) <= min(
            job_peak[j] for j in evaluated)
        # and no shorter prefix would do: the last job evaluated was needed
        last = min(evaluated, key=lambda j: job_peak[j])
        with_last = skipped | np.array([s.job == last for s in ev.states])
        assert weights[:, with_last].sum(axis=1).max() * 100.0 > tolerance


def _spec(n_modes, max_events, tolerance=None, log=None):
    """``n_modes`` one-mode components (rates 1e-5 to 7e-5 per hour), a 10 h mission."""
    comps = [{"name": f"c{i}", "modes": [{"name": "failed", "rate": 1e-5 * (1 + i % 7)}]}
             for i in range(n_modes)]
    data = {"markovsys": 1, "name": f"modes{n_modes}", "components": comps,
            "state_space": {"max_events": max_events}, "mission": {"times": [10.0]},
            "behavior": {"model": "bounded:Bounded", "options": {"log": str(log)} if log else {}},
            "classes": CLASSES}
    if tolerance is not None:
        data["evaluation"] = {"tolerance": tolerance}
    return ms.spec_from_mapping(data)


def _assessed(chain, sol, tolerance, cache, serial):
    ev = evaluate_within(chain, sol.probabilities, tolerance,
                         execution=ms.Execution(executor=serial, cache=cache, progress=False))
    return ev, assess(chain, sol, ev)


def test_thirty_modes_run_a_small_fraction(tmp_path, serial, capsys):
    log, cache = tmp_path / "calls.log", tmp_path / "cache.sqlite"
    chain = ms.build_chain(_spec(30, 3, log=log))
    sol = ms.solve(chain, [10.0])
    n = chain.n_states - 1
    ev, a = _assessed(chain, sol, 1e-6 * 100.0, cache, serial)  # 1e-6 x the range of g
    calls = len(log.read_text().splitlines())
    assert n == 4526 and calls == ev.n_evaluated == a.bounds.evaluated_states
    assert calls < 0.1 * n
    left = a.bounds.unevaluated_probability
    assert np.all(left * 100.0 <= 1e-4) and np.all(left > 0)
    g = a.bounds.expected_performance["g"]
    with capsys.disabled():
        print(f"\n30 modes, max_events 3: {calls} runs of {n} states at EPS = 1e-6 x range "
              f"({calls / n:.1%}); unevaluated p {left[0]:.2e}; EG g in "
              f"[{g.lower[0]:.7f}, {g.upper[0]:.7f}]")
    # a tighter tolerance runs only the states it adds, the others come from the cache
    ev2, a2 = _assessed(chain, sol, 3e-7 * 100.0, cache, serial)
    again = len(log.read_text().splitlines()) - calls
    assert ev2.n_cached == calls
    assert again == ev2.n_evaluated == a2.bounds.evaluated_states - calls > 0
    g2 = a2.bounds.expected_performance["g"]
    assert g.lower[0] - 1e-12 <= g2.lower[0] <= g2.upper[0] <= g.upper[0] + 1e-12


def test_results_json_and_report(tmp_path, serial):
    res = run(_spec(8, 2, tolerance=1e-3), execution=ms.Execution(executor=serial, progress=False))
    doc, report = to_dict(res), markdown(res)
    assert doc["tolerance"] == 1e-3 and doc["evaluated_states"] == res.bounds.evaluated_states
    assert 0 < res.bounds.evaluated_states < 36
    assert doc["unevaluated_probability"] == pytest.approx(list(res.bounds.unevaluated_probability))
    for v in [*doc["classes"].values(), *doc["expected_performance"].values()]:
        assert set(v) >= {"value", "lower", "upper"}
        assert np.all(np.array(v["lower"]) <= np.array(v["upper"]))
    loss = doc["classes"]["loss"]
    assert loss["upper"][0] == pytest.approx(loss["lower"][0] + doc["unevaluated_probability"][0],
                                             rel=1e-12)
    classes = {s["class"] for s in doc["states"]}
    assert UNEVALUATED in classes and {"unknown", "truncated"} <= set(doc["classes"])
    assert "Bounds over the unevaluated states (tolerance 0.001)" in report
    assert f"{res.bounds.evaluated_states} of 37 states evaluated" in report


def test_no_tolerance_no_bounds(serial):
    res = run(_spec(2, None), execution=ms.Execution(executor=serial, progress=False))
    doc = to_dict(res)
    assert res.bounds is None and "tolerance" not in doc and UNEVALUATED not in doc["classes"]
    assert isinstance(doc["classes"]["ok"], list)


def test_a_metric_without_bounds_warns(serial):
    spec = ms.spec_from_mapping({**{"markovsys": 1, "name": "half", "mission": {"times": [10.0]},
                                    "state_space": {"max_events": 2}},
                                 "components": [{"name": f"c{i}", "modes": [
                                     {"name": "failed", "rate": 1e-3}]} for i in range(4)],
                                 "behavior": {"model": "bounded:HalfBounded"}})
    with pytest.warns(UnboundedMetricWarning, match="no bounds .* for the metric.s. g"):
        res = run(spec, execution=ms.Execution(executor=serial, progress=False), tolerance=1e-3)
    g = res.bounds.expected_performance["g"]
    assert res.bounds.unbounded_metrics == ("g",)
    assert np.all(np.isinf(g.upper)) and np.all(np.isfinite(g.lower))
    # mass-only for g; flow's declared range (10) still scales the rule
    assert np.all(res.bounds.unevaluated_probability * 10.0 <= 1e-3)
    assert np.all(res.bounds.unevaluated_probability > 0)


@pytest.mark.parametrize("value, message", [
    ("-1", "must be >= 0"), ("abc", "expected number"), (".inf", "finite number")])
def test_bad_tolerance_in_the_spec(tmp_path, capsys, value, message):
    path = tmp_path / "s.yaml"
    path.write_text("markovsys: 1\nname: s\ncomponents: [{name: a, modes: [{name: f, rate: 1}]}]\n"
                    f"evaluation:\n  tolerance: {value}\n")
    assert main(["run", str(path), "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:5:3: evaluation.tolerance" in err and message in err
    assert "Traceback" not in err


@pytest.mark.parametrize("value", ["-1e-3", "nan", "inf"])
def test_bad_tolerance_on_the_command_line(tmp_path, capsys, value):
    path = tmp_path / "s.yaml"
    path.write_text("markovsys: 1\nname: s\ncomponents: [{name: a, modes: [{name: f, rate: 1}]}]\n"
                    "mission: {times: [1]}\nbehavior: {model: table, options: {default: {g: 1}}}\n")
    assert main(["run", str(path), "-q", f"--tolerance={value}"]) == 2
    err = capsys.readouterr().err
    assert "--tolerance must be a finite number >= 0" in err and "Traceback" not in err


def test_unevaluated_states_count_as_failed_for_the_mean_times():
    from markovsys.assessment.reliability import failure_sets

    sets = failure_sets(["ok", UNEVALUATED, "loss", "ok"], ["loss", "ok"])
    assert sets["loss"].tolist() == [False, True, True, False]


def _write_components(folder, n, model, extra=""):
    """``folder/s.yaml``: ``n`` one-mode components at 1e-3 per hour, a 10 h mission."""
    path = folder / "s.yaml"
    comps = "".join(f"  - {{name: c{i}, modes: [{{name: failed, rate: 1.0e-3}}]}}\n"
                    for i in range(n))
    path.write_text(f"markovsys: 1\nname: s\ncomponents:\n{comps}mission: {{times: [10]}}\n"
                    f"behavior: {{model: '{model}'}}\n{extra}")
    return path


def test_the_command_line_option_overrides_the_spec(tmp_path, capsys):
    path = _write_components(tmp_path, 5, "bounded:Bounded", "evaluation: {tolerance: 0.5}\n")
    out = tmp_path / "out"
    assert main(["run", str(path), "--executor", "serial", "--no-cache", "--out", str(out),
                 "--tolerance", "1e-3"]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "results.json").read_text())
    assert doc["tolerance"] == 1e-3 and 1 < doc["evaluated_states"] < 32
    assert f"{doc['evaluated_states']} of 32 states evaluated" in printed
    assert "Bounds over the unevaluated states (tolerance 0.001)" in printed


def test_unknown_may_gain_the_unevaluated_probability(serial):
    # the double failure raises: a full evaluation has it unknown, the tolerance skips it
    spec = ms.spec_from_mapping({
        "markovsys": 1, "name": "f", "mission": {"times": [1.0]},
        "components": [{"name": n, "modes": [{"name": "x", "rate": 0.01}]} for n in "ab"],
        "behavior": {"model": "faulty:Faulty", "options": {"raise_for": ["a.x+b.x"]}}})
    chain = ms.build_chain(spec)
    sol = ms.solve(chain, [1.0])
    full = assess(chain, sol,
                  evaluate(chain, execution=ms.Execution(executor=serial, progress=False)))
    ev, part = _assessed(chain, sol, 1e-3, None, serial)
    assert ev.n_unevaluated == 1 and full.unknown_probability[0] > 0
    unknown = part.bounds.classes["unknown"]
    assert unknown.lower[0] == 0 and _within(full.unknown_probability, unknown.lower,
                                             unknown.upper)


DESIGN_MODEL = '''
import zlib

from markovsys import ModelMetric, ModelVariable


class DesignBounded:
    """g in [0, 100] (declared): a slope in the design variable x, lower per failed unit,
    and a spread between states (from a CRC of the failed modes)."""
    name = "design-bounded"
    version = "1"
    accepts_any_mode = True
    design_variables = {"x": ModelVariable(1.0)}
    metrics = {"g": ModelMetric("", 0.0, 100.0)}

    def evaluate(self, failed_modes, design, options):
        units = sum(failed_modes.values())
        spread = zlib.crc32(",".join(sorted(failed_modes)).encode()) % 17
        return {"g": min(100.0, max(0.0, 40.0 + 20.0 * design["x"] - 6.0 * units + spread))}


class Unbounded(DesignBounded):
    metrics = {"g": ModelMetric("")}
'''


def _study_project(folder, model="DesignBounded", extra=""):
    (folder / "design_bounded.py").write_text(DESIGN_MODEL)
    comps = "".join(f"  - {{name: c{i}, modes: [{{name: failed, rate: {2e-3 * (1 + i % 3):g}}}]}}\n"
                    for i in range(9))
    path = folder / "s.yaml"
    path.write_text(f"markovsys: 1\nname: s\ncomponents:\n{comps}"
                    "state_space: {max_events: 2}\nmission: {times: [10]}\n"
                    f"behavior: {{model: 'design_bounded:{model}'}}\n"
                    "classes: [{name: loss, when: {metric: g, below: 45}}, {name: ok}]\n"
                    "study: {metric: g, periods: [10, 50],\n"
                    "  variables: {x: {low: 0.5, baseline: 1.0, high: 1.5}}}\n" + extra)
    return path


def test_study_within_a_tolerance_bounds_the_full_study(tmp_path):
    """The baseline in every state (its rate sensitivities exact); the other designs in
    probability order: the full study's EG, P(loss) and EG range lie within the bounds."""
    from markovsys.workflows.study import study

    path = _study_project(tmp_path)
    full = study(path, execution=ms.Execution(executor="inprocess", progress=False))
    part = study(path, execution=ms.Execution(executor="inprocess", progress=False), tolerance=2.0)
    n = full.chain.n_states - 1
    assert part.runs.n_jobs < full.runs.n_jobs and part.tolerance == 2.0
    assert part.bounds["baseline"] is None
    assert part.expected_performance["baseline"].tolist() == \
        full.expected_performance["baseline"].tolist()
    for name in ("x-low", "x-high"):
        b = part.bounds[name]
        assert 0 < b.evaluated_states < n
        g, loss = b.expected_performance["g"], b.classes["loss"]
        assert _within(full.expected_performance[name], g.lower, g.upper)
        assert _within(full.class_probabilities[name]["loss"], loss.lower, loss.upper)
        assert np.all(b.unevaluated_probability * 100.0 <= 2.0 * (1 + 1e-9))
        assert (part.expected_performance[name] == 0.5 * (g.lower + g.upper)).all()
    for f, s in zip(full.design_sensitivities, part.design_sensitivities):
        assert s.deg_range_lower - 1e-12 <= f.deg_range <= s.deg_range_upper + 1e-12
        assert s.deg_range_lower < s.deg_range_upper
        assert np.isnan(f.deg_range_lower)
    for f, s in zip(full.rate_sensitivities, part.rate_sensitivities):
        assert s.deg_drate == f.deg_drate
    assert not any(s.state_class == UNEVALUATED for s in part.lost_states)


def test_study_tolerance_from_the_command_line_and_the_spec(tmp_path, capsys):
    path = _study_project(tmp_path, extra="evaluation: {tolerance: 1.0}\n")
    out = tmp_path / "out"
    assert main(["study", str(path), "--executor", "serial", "--no-cache", "--out", str(out),
                 "--tolerance", "2.0", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "Bounds (tolerance 2)" in printed
    doc = json.loads((out / "study.json").read_text())
    assert doc["study"]["tolerance"] == 2.0
    low = next(d for d in doc["designs"] if d["name"] == "x-low")
    assert low["bounds"]["tolerance"] == 2.0 and low["bounds"]["evaluated_states"] > 0
    assert "bounds" not in doc["designs"][0]  # the baseline: every state
    ds = doc["design_sensitivities"][0]
    assert ds["deg_range_lower"] <= ds["deg_range"] <= ds["deg_range_upper"]
    assert "Bounds (tolerance 2)" in (out / "report.md").read_text()
    # without --tolerance the spec's evaluation.tolerance applies
    assert main(["study", str(path), "--executor", "serial", "--no-cache", "--out", str(out),
                 "-q", "--no-progress"]) == 0
    assert json.loads((out / "study.json").read_text())["study"]["tolerance"] == 1.0


def test_study_tolerance_refused_without_bounds_or_with_global(tmp_path, capsys):
    path = _study_project(tmp_path, "Unbounded")
    assert main(["study", str(path), "--tolerance", "1", "--executor", "serial",
                 "--no-cache", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "study.metric" in err and "declares none" in err
    path = _study_project(tmp_path)
    assert main(["study", str(path), "--tolerance", "1", "--global", "--executor", "serial",
                 "--no-cache", "--no-progress"]) == 2
    assert "cannot be combined with a tolerance" in capsys.readouterr().err


def test_a_value_outside_the_declared_bounds_is_refused(tmp_path, capsys):
    # bounds over the unevaluated states rest on the model's declared [low, high]: a model
    # that breaks them gets an error, not bounds that may not hold
    path = _write_components(tmp_path, 3, "bounded:TooTight")
    cache = tmp_path / "c.sqlite"
    assert main(["run", str(path), "--executor", "serial", "--cache", str(cache),
                 "--out", str(tmp_path / "out"), "--tolerance", "1e-3", "-q"]) == 2
    err = capsys.readouterr().err
    assert "returned g = 100 for state 'nominal', outside its declared bounds [0, 50]" in err
    assert not (tmp_path / "out" / "results.json").exists()
    assert main(["run", str(path), "--executor", "serial", "--cache", str(cache),
                 "--out", str(tmp_path / "out"), "-q"]) == 0  # without a tolerance: no bounds
