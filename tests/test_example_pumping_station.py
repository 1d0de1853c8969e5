"""The pumping-station example (examples/pumping_station) end to end through the CLI,
and its physical model against independent checks."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from markovsys.evaluation.plugins import load_model

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pumping_station"
SPEC = EXAMPLE / "station.yaml"
MARKOVSYS = Path(sys.executable).parent / "markovsys"


@pytest.fixture(scope="module")
def model():
    # resolved from the spec's folder, as `markovsys run` does
    return load_model("station_model:PumpingStation", search_path=[str(EXAMPLE)])


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("station")
    cmd = [str(MARKOVSYS), "run", str(SPEC), "--out", str(tmp / "out"), "--cache",
           str(tmp / "cache.sqlite"), "--executor", "serial"]
    # run from an unrelated folder, with nothing on PYTHONPATH: the model is found beside the spec
    first = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=120)
    second = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=120)
    return tmp, first, second


class TestCli:
    def test_exit_code_and_files(self, cli_run):
        tmp, first, second = cli_run
        assert first.returncode == 0, first.stderr
        assert "Expected availability EA (eq. 1)" in first.stdout
        for name in ("results.json", "states.csv", "report.md", "report.html"):
            assert (tmp / "out" / name).stat().st_size > 0

    def test_results(self, cli_run, model):
        tmp, first, _ = cli_run
        doc = json.loads((tmp / "out" / "results.json").read_text())
        states = {s["label"]: s for s in doc["states"]}
        nominal = model.evaluate({}, {}, {}).metrics["flow_m3_per_h"]
        assert states["nominal"]["metrics"]["flow_m3_per_h"] == pytest.approx(nominal)
        assert states["nominal"]["class"] == "operational"
        assert states["pump.failed*2"]["class"] == "mission_loss"
        assert states["bus.failed+pump.failed*3"]["class"] == "system_loss"
        assert states["truncated"]["class"] == "truncated"
        # the bus acts through the cascade only: its states share the jobs of the pump states
        assert states["bus.failed+pump.failed*3"]["job"] == states["pump.failed*3"]["job"]
        assert doc["evaluation"]["jobs"] == len(doc["states"]) - 2
        assert doc["evaluation"]["failed"] == 0
        total = [sum(doc["classes"][c][k] for c in doc["classes"]) for k in range(4)]
        assert total == pytest.approx([1.0] * 4, abs=1e-12)

    def test_rerun_uses_the_cache(self, cli_run):
        _, _, second = cli_run
        assert second.returncode == 0, second.stderr
        assert "0 run now" in second.stdout and "8 from the cache" in second.stdout


class TestPhysics:
    def test_operating_point_balances_heads(self, model):
        from station_model import (DESIGN_BASELINE as D, OPTIONS_DEFAULT as O,
                                   G_M_PER_S2 as G)

        for failed in ({}, {"pump.failed": 1}, {"valve.stuck": 1}):
            m = model.evaluate(failed, {}, {}).metrics
            q = m["flow_m3_per_h"] / 3600
            n = D["pump_count"] - failed.get("pump.failed", 0)
            pump_head = D["pump_shutoff_head_m"] * (1 - (q / (n * D["pump_max_flow_m3_per_h"]
                                                              / 3600)) ** 2)
            v = q / (math.pi * D["pipe_diameter_m"] ** 2 / 4)
            zeta = O["valve_loss_stuck"] if failed.get("valve.stuck") else O["valve_loss_open"]
            system_head = D["static_lift_m"] + (
                O["friction_factor"] * D["pipe_length_m"] / D["pipe_diameter_m"] + zeta
            ) * v * v / (2 * G)
            assert pump_head == pytest.approx(system_head, rel=1e-12)
            assert m["head_m"] == pytest.approx(system_head, rel=1e-12)
            assert m["power_kW"] == pytest.approx(998 * G * q * system_head / 0.7 / 1e3)

    def test_failures_reduce_flow(self, model):
        flows = [model.evaluate({"pump.failed": k} if k else {}, {}, {}).metrics["flow_m3_per_h"]
                 for k in range(4)]
        assert flows[0] > flows[1] > flows[2] > flows[3] == 0.0
        stuck = model.evaluate({"valve.stuck": 1}, {}, {}).metrics["flow_m3_per_h"]
        assert flows[1] < stuck < flows[0]

    def test_startup_transient_reaches_the_operating_point(self, model):
        ev = model.evaluate({}, {}, {})
        assert ev.series["flow_m3_per_h"][-1] == pytest.approx(ev.metrics["flow_m3_per_h"],
                                                               rel=1e-3)
        assert 0 < ev.metrics["rise_time_s"] < ev.series["time_s"][-1]

    def test_unknown_design_variable(self, model):
        with pytest.raises(KeyError, match="pipe_diameter_in"):
            model.evaluate({}, {"pipe_diameter_in": 12}, {})
