"""The command line, driven through its real entry point."""

import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import networkx as nx
import pytest
import yaml

import markovsys as ms
from markovsys.cli import main
from markovsys.evaluation.cache import ResultCache

from test_evaluation import MODELS, _labels, spec_of

ROOT = pathlib.Path(__file__).parent.parent
KING_AIR = str(ROOT / "specs" / "king-air-200.yaml")


def run(*args):
    return subprocess.run([sys.executable, "-m", "markovsys", *args], capture_output=True,
                          text=True)


class TestSolve:
    def test_json_format(self):
        proc = run("solve", KING_AIR, "--format", "json")
        assert proc.returncode == 0, proc.stderr
        data = json.loads(proc.stdout)
        assert data["times"] == [8.0, 20000.0, 43800.0]
        labels = [s["label"] for s in data["states"]]
        assert labels[0] == "nominal" and len(labels) == 8
        for s in data["states"]:
            assert len(s["probability"]) == 3
        total = [sum(s["probability"][i] for s in data["states"]) for i in range(3)]
        assert total == pytest.approx([1, 1, 1], abs=1e-12)
        ref = ms.solve(ms.build_chain(ms.load_spec(KING_AIR))).at(8.0)
        assert data["states"][1]["probability"][0] == pytest.approx(ref[labels[1]], abs=0)
        assert data["states"][1]["failed"] == ["left_engine.failed"]

    def test_json_includes_truncated(self, tmp_path):
        spec = tmp_path / "s.yaml"
        spec.write_text("markovsys: 1\nname: s\ncomponents:\n"
                        "  - {name: a, modes: [{name: f, rate: 1.0e-2}]}\n"
                        "  - {name: b, modes: [{name: f, rate: 1.0e-2}]}\n"
                        "state_space: {max_events: 1}\n")
        data = json.loads(run("solve", str(spec), "--times", "10", "--format", "json").stdout)
        assert data["states"][-1]["label"] == "truncated"
        # both units failed by t = 10: (1 - e^-0.1)^2
        assert data["states"][-1]["probability"][0] == pytest.approx((1 - math.exp(-0.1)) ** 2,
                                                                     rel=1e-12)

    def test_table_and_csv(self, capsys):
        assert main(["solve", KING_AIR, "--times", "8"]) == 0
        out = capsys.readouterr().out
        assert "nominal" in out and "t=8 h" in out
        # P(nominal at 8 h) = exp(-2e-5 * 8): its distance from 1 shows (issue 13, item 4)
        nominal = next(ln for ln in out.splitlines() if ln.startswith("nominal"))
        assert nominal.split()[-1] == "1.600e-04" and "1.0000e+00" not in out
        assert main(["solve", KING_AIR, "--times", "8", "100", "--format", "csv"]) == 0
        lines = capsys.readouterr().out.splitlines()
        assert lines[0] == "label,p(t=8),p(t=100)"
        assert len(lines) == 9

    def test_bad_times_exit_2(self, capsys):
        assert main(["solve", KING_AIR, "--times", "-5"]) == 2
        assert ">= 0" in capsys.readouterr().err

    def test_no_times_names_the_key(self, tmp_path, capsys):
        spec = tmp_path / "s.yaml"
        spec.write_text("markovsys: 1\nname: s\ncomponents:\n"
                        "  - {name: a, modes: [{name: f, rate: 1.0e-2}]}\n"
                        "mission: {times: []}\n")
        assert main(["solve", str(spec)]) == 2
        err = capsys.readouterr().err
        assert f"{spec}:5: mission.times: no times" in err

    def test_unknown_option_exit_2(self):
        proc = run("solve", KING_AIR, "--frobnicate")
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr


class TestStatesAndValidate:
    def test_states_json(self):
        data = json.loads(run("states", KING_AIR, "--format", "json").stdout)
        assert [s["events"] for s in data["states"]] == [0, 1, 1, 1, 2, 2, 2, 3]

    def test_validate(self):
        proc = run("validate", KING_AIR)
        assert proc.returncode == 0
        assert "8 states" in proc.stdout


class TestExport:
    def test_prism_file(self, tmp_path):
        out = tmp_path / "k.pm"
        assert run("export", KING_AIR, "--to", "prism", "-o", str(out)).returncode == 0
        text = out.read_text()
        assert text.splitlines()[2] == "ctmc"
        assert "c_left_engine__failed" in text

    def test_graphml_roundtrip(self, tmp_path):
        out = tmp_path / "k.graphml"
        assert main(["export", KING_AIR, "--to", "graphml", "-o", str(out)]) == 0
        g = nx.read_graphml(out)
        assert g.number_of_nodes() == 8 and g.number_of_edges() == 12
        assert g["nominal"]["rudder.stuck"]["rate"] == pytest.approx(2e-6)

    def test_dot(self, capsys):
        assert main(["export", KING_AIR, "--to", "dot"]) == 0
        out = capsys.readouterr().out
        assert out.startswith('digraph "king-air-200"')
        assert '"nominal" -> "left_engine.failed"' in out

    def test_unwritable_output(self, capsys, tmp_path):
        assert main(["export", KING_AIR, "--to", "dot", "-o", str(tmp_path / "no" / "x")]) == 2
        assert "cannot write" in capsys.readouterr().err

    def test_explicit_form_for_cascades(self):
        spec = ms.loads_spec("markovsys: 1\nname: c\ncomponents:\n"
                             "  - {name: a, modes: [{name: f, rate: 1.0}]}\n"
                             "  - {name: b, modes: [{name: f, rate: 1.0}]}\n"
                             "cascades: [{on: a.f, then: [b.f]}]\n")
        from markovsys.reports.export import to_prism

        text = to_prism(ms.build_chain(spec))
        assert "explicit form" in text and 'label "st_0" = s=0;' in text
        with pytest.raises(ms.MarkovsysError, match="structured"):
            to_prism(ms.build_chain(spec), form="structured")


def test_solve_symbolic_takes_the_size_limits(tmp_path, capsys):
    spec = tmp_path / "rep.yaml"
    spec.write_text("markovsys: 1\nname: rep\ncomponents:\n"
                    "  - {name: b, count: 3, modes: [{name: f, rate: 0.2, repair_rate: 2}]}\n")
    assert main(["solve", str(spec), "--symbolic", "--max-repair-states", "2"]) == 2
    assert "--max-repair-states" in capsys.readouterr().err
    assert main(["solve", str(spec), "--symbolic", "--max-repair-states", "4"]) == 0
    assert "nominal" in capsys.readouterr().out


def test_states_show_what_a_model_sees_with_requires(capsys):
    import json

    spec = ROOT / "examples" / "pumping_station" / "station.yaml"
    assert main(["states", str(spec), "--format", "json"]) == 0
    rows = {r["label"]: r for r in json.loads(capsys.readouterr().out)["states"]}
    assert rows["bus.failed"]["inoperative"] == ["pump.inoperative*3"]
    assert rows["bus.failed+pump.failed"]["inoperative"] == ["pump.inoperative*2"]
    assert rows["pump.failed"]["inoperative"] == []
    assert main(["states", str(spec)]) == 0
    assert "pump.inoperative*3" in capsys.readouterr().out


# ---------------------------------------------------------------- process-level behaviour
def model_env():
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(MODELS)] + [p for p in [os.environ.get("PYTHONPATH")] if p])}


def write_spec(path, **options):
    path.write_text(yaml.safe_dump(spec_of(names="abcde", max_events=2, options=options)))
    return path


def cached(path) -> dict[str, str]:
    """``{label: status}`` of the results in the cache at ``path``."""
    with ResultCache(path) as c:
        rows = [c.get(k) for k in c.keys()]
    return {"+".join(k if n == 1 else f"{k}*{n}" for k, n in sorted(r.failed_modes.items()))
            or "nominal": r.status for r in rows}


def test_no_subcommand_exits_2(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().err


def _default_sigint():
    """In the child: SIGINT as a terminal's shell leaves it. A pytest-xdist worker ignores
    SIGINT, and an ignored signal stays ignored across exec, so Python in the child would
    never raise KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_exits_130_and_keeps_every_finished_result(tmp_path):
    # Ctrl-C reaches the whole process group (the run and its workers), as from a terminal
    done, cache = tmp_path / "done", tmp_path / "c.sqlite"
    spec = write_spec(tmp_path / "s.yaml", sleep_s=0.2, done_log=str(done))
    proc = subprocess.Popen([sys.executable, "-m", "markovsys", "run", str(spec), "--workers",
                             "2", "--cache", str(cache), "--out", str(tmp_path / "out"),
                             "--no-progress", "-q"], env=model_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)
    deadline = time.monotonic() + 60
    while len(_labels(done)) < 4 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    finished, kept = set(_labels(done)), cached(cache)
    assert len(kept) < 16 and set(kept.values()) == {"ok"}  # no interrupt stored as failure
    # what the workers finished is in the cache, but for the (at most 2, one per worker)
    # results finished in a worker and not yet received when the interrupt came
    assert set(kept) <= finished and len(finished) >= 4 and len(finished - set(kept)) <= 2
    assert not (tmp_path / "out" / "results.json").exists()


def test_a_closed_pipe_is_not_an_error(tmp_path):
    # `markovsys states SPEC | head -1`: the reader goes away after the first line
    spec = tmp_path / "big.yaml"
    spec.write_text(yaml.safe_dump(spec_of(names="abcdefghijkl", max_events=4)))
    proc = subprocess.Popen([sys.executable, "-m", "markovsys", "states", str(spec)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0, err
    assert first.strip() and err == ""


@pytest.fixture
def models_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(MODELS))


@pytest.mark.usefixtures("undrawn_figures")  # the log and the cache are read, no PNG
def test_retry_failed_and_progress(tmp_path, models_on_path, capsys):
    log, cache = tmp_path / "log", tmp_path / "c.sqlite"
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump(spec_of(names="ab", max_events=None,
                                           options={"raise_for": ["b.failed"], "log": str(log)})))
    args = ["run", str(spec), "--workers", "2", "--cache", str(cache), "--out",
            str(tmp_path / "out"), "-q"]
    assert main(args + ["--progress"]) == 0
    first = _labels(log)
    assert len(first) == 4 and cached(cache)["b.failed"] == "failed"
    # --progress on a stream that is not a terminal: a plain line at every 10 %, no live bar
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("evaluating faulty:")]
    assert lines[-1].startswith("evaluating faulty: 4/4 (100 %), 1 failed")
    assert len(lines) == 4 and "\r" not in err
    # the failure, and only it, is evaluated again (without the flag it comes from the cache:
    # test_evaluation.py::TestFaultIsolation::test_longer_timeout_retries_a_timed_out_job)
    assert main(args + ["--retry-failed", "--no-progress"]) == 0
    assert _labels(log) == first + ["b.failed"]
    assert "evaluating" not in capsys.readouterr().err


def test_method_picks_the_solver(tmp_path, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text("markovsys: 1\nname: s\ncomponents:\n"
                    "  - {name: a, modes: [{name: f, rate: 0.1, repair_rate: 1.0}]}\n")
    # two-state repairable unit: p_failed(t) = l/(l+m) (1 - e^{-(l+m) t})
    want = 0.1 / 1.1 * (1 - math.exp(-1.1 * 2))
    for method in ("dense", "uniformization", "sparse"):
        assert main(["solve", str(spec), "--times", "2", "--format", "json",
                     "--method", method]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["method"] == method
        failed = next(s for s in data["states"] if s["label"] == "a.f")
        assert failed["probability"][0] == pytest.approx(want, rel=1e-9), method
    with pytest.raises(SystemExit) as exc:
        main(["solve", str(spec), "--method", "magic"])
    assert exc.value.code == 2
