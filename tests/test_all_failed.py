"""Every evaluation failed: ``run``, ``study``, ``optimize`` and ``uncertainty`` exit 1
with one line naming how many runs failed and where the log is, and keep what they wrote
(no traceback, no exit 0 with reports built from nothing, no exit 2 as for bad input)."""

from pathlib import Path

import pytest

from markovsys.cli import main

MODELS = Path(__file__).parent / "models"

# tests/models/faulty.py raises for every state named in raise_for: here, every state
SPEC = """\
markovsys: 1
name: allfail
components:
  - {name: pump, count: 2, modes: [{name: failed, rate: 0.001, error_factor: 3}]}
state_space: {max_events: 1}
mission: {times: [10, 1000]}
behavior:
  model: faulty:Faulty
  options: {raise_for: [%(which)s]}
  design: {g0: 100.0}
classes:
  - {name: loss, when: {metric: g, below: 50}}
  - {name: ok}
study:
  metric: g
  periods: [1000]
  variables:
    g0: {low: 90, baseline: 100, high: 110}
optimize:
  variables: {g0: {low: 90, high: 110}}
  objective: {maximize: nominal, metric: g}
"""

pytestmark = pytest.mark.usefixtures("undrawn_figures")


@pytest.fixture(autouse=True)
def models_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(MODELS))


def cli(tmp_path, capsys, command, every=True, *more):
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC % dict(which="nominal, pump.failed" if every else "pump.failed"))
    out = tmp_path / "out"
    code = main([command, str(spec), "--out", str(out), "--executor", "serial", "--no-cache",
                 "--no-progress", "-q", *more])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err, out


# (command, failed runs of the message, files written besides the log)
CASES = [("run", "2 of 2", {"results.json", "report.md", "states.csv"}),
         ("study", "6 of 6", set()),  # 3 designs (baseline, g0 low, high) x 2 states
         ("optimize", "2 of 2", set()),
         ("uncertainty", "2 of 2", {"uncertainty.json"})]


@pytest.mark.parametrize("command, counted, files", CASES, ids=[c[0] for c in CASES])
def test_every_evaluation_failed_exits_1(tmp_path, capsys, command, counted, files):
    code, err, out = cli(tmp_path, capsys, command)
    assert code == 1, err
    line = f"markovsys {command}: error: every evaluation failed ({counted}"
    assert line in err, err
    assert "model blew up for" in err  # the first failure's own message
    assert f"the log is {out / 'evaluation.log'}" in err
    assert (out / "evaluation.log").is_file()
    written = {p.name for p in out.iterdir()}
    assert files <= written, written


@pytest.mark.parametrize("command", ["run", "study", "uncertainty"])
def test_some_evaluations_worked_exits_0(tmp_path, capsys, command):
    code, err, _ = cli(tmp_path, capsys, command, False)
    assert code == 0, err
    assert "every evaluation failed" not in err


def test_optimize_with_a_failed_baseline_state_is_still_exit_2(tmp_path, capsys):
    """One failed state of the baseline: no design can be compared with it (unchanged)."""
    code, err, _ = cli(tmp_path, capsys, "optimize", False)
    assert code == 2 and "1 state(s) of the baseline design failed" in err
    assert "every evaluation failed" not in err
