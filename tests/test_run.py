"""Tests of markovsys.workflows.run (the library verb and the ``markovsys run`` command) and the report."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import markovsys as ms
from markovsys.cli import main
from markovsys.errors import BehaviorError, SpecError
from markovsys.evaluation.executors import InProcessExecutor
from markovsys.workflows.run import default_cache_path, run

MODELS = Path(__file__).parent / "models"
MARKOVSYS = Path(sys.executable).parent / "markovsys"

SPEC = """\
markovsys: 1
name: tiny
components:
  - {name: pump, count: 2, modes: [{name: failed, rate: 0.001}]}
  - {name: bus, modes: [{name: failed, rate: 0.0001}]}
cascades:
  - {on: bus.failed, then: [pump.failed*all]}
state_space: {max_events: 1}
mission:
  times: [10, 1000]
  intervals: [{duration: 1000, metric: %(metric)s, at_least: 5}]
behavior:
  model: %(model)s
  options:
    %(options)s
classes:
  - name: loss
    when: {metric: %(metric)s, below: 1}
  - name: ok
"""
TABLE_OPTIONS = "{states: {nominal: {flow: 10}, pump.failed: {flow: 6}}, default: {flow: 0}}"


def write(tmp_path, model="table", options=TABLE_OPTIONS, metric="flow", name="tiny.yaml"):
    path = tmp_path / name
    path.write_text(SPEC % dict(model=model, options=options, metric=metric))
    return path


@pytest.fixture
def models_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(MODELS))


@pytest.fixture(scope="module")
def serial():
    with InProcessExecutor() as ex:  # no worker process: the models here cannot crash
        yield ex


class TestRun:
    def test_writes_the_report(self, tmp_path, serial):
        res = run(write(tmp_path), out=tmp_path / "out", execution=serial)
        assert set(res.files) == {"results.json", "states.csv", "report.md", "report.html",
                                  "model.pm", "model.props"}
        doc = json.loads((tmp_path / "out" / "results.json").read_text())
        assert [s["class"] for s in doc["states"]] == ["ok", "ok", "loss", "truncated"]
        assert doc["evaluation"]["jobs"] == 3 and doc["model"]["name"] == "table"
        assert doc["times"] == [10.0, 1000.0]
        assert doc["expected_availability"]["value"] == pytest.approx(res.expected_availability)
        rows = list(csv.DictReader(open(tmp_path / "out" / "states.csv")))
        assert [r["label"] for r in rows] == list(res.chain.labels)
        assert rows[0]["flow"] == "10.0" and rows[-1]["flow"] == ""
        page = (tmp_path / "out" / "report.html").read_text()
        assert page.count("data:image/png;base64,") >= 1
        assert "src='http" not in page and 'src="http' not in page and "<link" not in page
        md = (tmp_path / "out" / "report.md").read_text()
        assert "Expected availability EA (eq. 1)" in md and "| truncated |" in md
        # truncated probability is reported beside unknown
        assert doc["classes"]["unknown"] == [0.0, 0.0]
        # truncated: the second pump fails after the first (rate lp from pump.failed; a bus
        # failure there joins bus.failed+pump.failed*2): lp * integral of P(pump.failed),
        # P(pump.failed)(s) = 2 lp (e^{-r1 s} - e^{-r0 s}) / (r0 - r1)
        lp, lb = 0.001, 0.0001
        r0, r1 = 2 * lp + lb, lp + lb
        for t, got in zip((10.0, 1000.0), doc["truncated_probability"]):
            want = lp * 2 * lp / (r0 - r1) * ((1 - math.exp(-r1 * t)) / r1
                                              - (1 - math.exp(-r0 * t)) / r0)
            assert got == pytest.approx(want, rel=1e-9)

    def test_a_library_call_writes_nothing_unless_asked(self, tmp_path, monkeypatch, serial):
        monkeypatch.chdir(tmp_path)
        path = write(tmp_path)
        res = run(path, execution=serial)
        assert res.files == {} and res.curves is None and res.closed_form is None
        assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.yaml"]

    @pytest.mark.usefixtures("jobs_in_process", "undrawn_figures")  # files and cache only
    def test_the_cli_defaults_out_dir_and_cache(self, tmp_path, monkeypatch, capsys):
        monkeypatch.chdir(tmp_path)
        path = write(tmp_path)
        assert main(["run", str(path), "--executor", "serial", "-q"]) == 0
        assert (tmp_path / "results" / "tiny" / "results.json").exists()
        assert Path(default_cache_path(ms.load_spec(path))) == tmp_path / "tiny.cache.sqlite"
        assert (tmp_path / "tiny.cache.sqlite").exists()
        again = run(path,
                    execution=ms.Execution(executor=serial,
                                           cache=default_cache_path(ms.load_spec(path))))
        assert again.evaluation.n_evaluated == 0 and again.evaluation.n_cached == 3

    def test_series_with_nan_in_report(self, tmp_path, serial, models_on_path):
        res = run(write(tmp_path, "faulty:WithSeries", "{}", "g"), out=tmp_path / "out",
                  execution=serial)
        doc = json.loads((tmp_path / "out" / "results.json").read_text())
        assert doc["jobs"][0]["series"] == {"time_s": [0.0, 1.0, 2.0], "y": [1.0, None, 3.0]}
        page = (tmp_path / "out" / "report.html").read_text()
        # class probabilities, unreliability and unavailability, the metric per state, the series
        assert "Behavioural time series" in page and page.count("data:image/png;base64,") == 4
        assert res.evaluation.n_failed == 0

    def test_times_override(self, tmp_path, serial):
        res = run(write(tmp_path), times=[5.0], execution=serial)
        assert res.times == (5.0,)

    def test_no_behavior(self, tmp_path):
        spec = ms.loads_spec("markovsys: 1\nname: x\ncomponents: [{name: a, modes: "
                             "[{name: f, rate: 1}]}]\nmission: {times: [1]}\n")
        with pytest.raises(SpecError, match="needs a 'behavior' section"):
            run(spec)

    def test_missing_model_points_at_behavior_model(self, tmp_path):
        with pytest.raises(BehaviorError, match="no behavioural model 'nosuch-model'") as e:
            run(write(tmp_path, model="nosuch-model"))
        assert isinstance(e.value, SpecError)
        assert (e.value.key_path, e.value.line) == ("behavior.model", 13)


def _cli(capsys, *argv):
    code = main(["run", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# the models here are pure Python and the tests read text and files, not figures: the jobs
# run in process and the PNGs are not drawn (tests/quick.py); the real entry point is as it was
@pytest.mark.usefixtures("jobs_in_process", "undrawn_figures")
class TestCli:
    """``markovsys run`` in-process through cli.main, plus the real entry point."""

    def test_summary(self, tmp_path, capsys):
        code, out, err = _cli(capsys, write(tmp_path), "--out", tmp_path / "o", "--executor",
                              "serial", "--cache", tmp_path / "c.sqlite")
        assert code == 0, err
        assert "Class probabilities" in out and "Expected performance EG" in out
        assert "written:" in out and (tmp_path / "o" / "report.html").exists()

    @pytest.mark.parametrize("model, options, metric, message", [
        ("nosuch-model", TABLE_OPTIONS, "flow", "no behavioural model 'nosuch-model'"),
        ("no_such_module_zz:M", "{}", "flow", "no module 'no_such_module_zz'"),
        ("broken:Model", "{}", "flow", "'broken:Model' cannot be imported: ImportError"),
        ("faulty:NoEvaluate", "{}", "flow", "does not follow the markovsys model protocol"),
        ("table", TABLE_OPTIONS, "pressure",
         "tiny.yaml:18:12: classes[0].when.metric: metric 'pressure' is not returned by the "
         "behavioural model 'table'; it returns: flow"),
        ("table", "{states: {valve.stuck: {flow: 1}}}", "flow",
         "behavior.options.states.valve.stuck: state 'valve.stuck' names the mode"),
    ], ids=["entry-point", "module", "broken", "protocol", "metric", "table-label"])
    def test_bad_input_exit_2(self, tmp_path, capsys, models_on_path, model, options, metric,
                              message):
        code, out, err = _cli(capsys, write(tmp_path, model, options, metric), "--out",
                              tmp_path / "o", "--executor", "serial", "--no-cache")
        assert code == 2
        assert message in err and err.startswith("markovsys run: error:")
        assert "Traceback" not in err

    @pytest.mark.parametrize("args, message", [
        (["--timeout", "0"], "--timeout must be > 0"), (["--workers", "0"], "--workers must be")])
    def test_bad_options(self, tmp_path, capsys, args, message):
        code, _, err = _cli(capsys, write(tmp_path), *args)
        assert code == 2 and message in err

    def test_strict_exits_1_on_failed_evaluations(self, tmp_path, capsys, models_on_path):
        path = write(tmp_path, "faulty:Faulty", "{raise_for: [pump.failed]}", "g")
        args = [path, "--out", tmp_path / "o", "--executor", "serial", "--cache",
                tmp_path / "c.sqlite"]
        code, out, _ = _cli(capsys, *args)
        assert code == 0 and "WARNING: 1 evaluation(s) failed" in out
        code, out, _ = _cli(capsys, *args, "--strict")  # from the cache
        assert code == 1 and "0 run now" in out

    def test_real_entry_point_bad_input(self, tmp_path):
        proc = subprocess.run([str(MARKOVSYS), "run", str(write(tmp_path, model="nosuch-model")),
                               "--out", str(tmp_path / "o")],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2
        assert "no behavioural model 'nosuch-model'" in proc.stderr

    def test_help_lists_run(self, capsys):
        with pytest.raises(SystemExit):
            main(["run", "--help"])
        out = capsys.readouterr().out
        for flag in ("--executor", "--scheduler", "--cache", "--timeout", "--out", "--workers"):
            assert flag in out
