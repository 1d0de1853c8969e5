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
        assert states["truncated"]["class"] == "truncated"
        # the bus stops every pump that still works (requires), so every bus-down state
        # delivers nothing; its labels keep the root causes
        for label in ("bus.failed", "bus.failed+pump.failed", "bus.failed+valve.stuck",
                      "bus.failed+pump.failed*2", "bus.failed+pump.failed+valve.stuck"):
            assert states[label]["metrics"]["flow_m3_per_h"] == 0.0
            assert states[label]["class"] == "system_loss"
        assert "bus.failed+pump.failed*3" not in states  # four events: truncated
        # the model sees bus.failed as pump.inoperative*3, not as pump.failed*3: no state
        # shares a job with another, though both deliver nothing
        assert states["bus.failed"]["job"] != states["pump.failed*3"]["job"]
        assert doc["evaluation"]["jobs"] == len(doc["states"]) - 1
        assert doc["evaluation"]["failed"] == 0
        total = [sum(doc["classes"][c][k] for c in doc["classes"]) for k in range(4)]
        assert total == pytest.approx([1.0] * 4, abs=1e-12)

    def test_each_class_follows_from_the_flow_the_model_computes(self, cli_run, model):
        """The class of each state from the spec's thresholds and the flow of the pumps
        that run, pump_count - pump.failed - pump.inoperative (the effective view)."""
        import markovsys as ms

        tmp, _, _ = cli_run
        doc = json.loads((tmp / "out" / "results.json").read_text())
        chain = ms.build_chain(ms.load_spec(SPEC))
        for s in doc["states"]:
            if s["label"] == "truncated":
                continue
            view = chain.effective(chain.index(s["label"]))
            flow = model.evaluate(view, {}, {}).metrics["flow_m3_per_h"]
            want = ("system_loss" if flow < 150 else "mission_loss" if flow < 300
                    else "operational")
            assert s["class"] == want, (s["label"], view, flow)

    def test_bus_outages_follow_the_two_state_chain(self, cli_run):
        """The bus needs nothing and nothing acts on it, so the probability that it is down
        is that of its own repairable two-state chain, lambda/(lambda+mu) (1 -
        exp(-(lambda+mu) t)), up to the mass truncation takes; and at t = 24 h the system
        is lost by a bus outage or by all three pumps failing, at most (1 - exp(-24/8000))^3
        (the pumps fail independently at their rate, running or stopped)."""
        tmp, _, _ = cli_run
        doc = json.loads((tmp / "out" / "results.json").read_text())
        lam, mu = 1 / 50000, 0.125
        for k, t in enumerate(doc["times"]):
            down = sum(s["probability"][k] for s in doc["states"]
                       if s["label"].startswith("bus.failed"))
            closed = lam / (lam + mu) * (1 - math.exp(-(lam + mu) * t))
            assert abs(down - closed) <= doc["truncated_probability"][k] + 1e-15
        assert doc["times"][0] == 24
        closed = lam / (lam + mu) * (1 - math.exp(-(lam + mu) * 24))
        three_pumps = (1 - math.exp(-24 / 8000)) ** 3
        loss = doc["classes"]["system_loss"][0]
        assert closed - doc["truncated_probability"][0] <= loss
        assert loss <= closed + three_pumps + 1e-15

    def test_rerun_uses_the_cache(self, cli_run):
        _, _, second = cli_run
        assert second.returncode == 0, second.stderr
        assert "0 run now" in second.stdout and "12 from the cache" in second.stdout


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

    def test_inoperative_pumps_deliver_nothing(self, model):
        # a pump without power is as good as a broken one for the flow, whatever the mix
        for failed, inoperative in ((0, 1), (1, 1), (0, 2), (1, 2), (0, 3)):
            a = model.evaluate({"pump.failed": failed, "pump.inoperative": inoperative},
                               {}, {}).metrics
            b = model.evaluate({"pump.failed": failed + inoperative}, {}, {}).metrics
            assert a == b
        # the bus itself is not flown: only through pump.inoperative
        assert model.evaluate({"bus.failed": 1}, {}, {}).metrics == \
            model.evaluate({}, {}, {}).metrics

    def test_the_contract_names_the_inoperative_pumps(self, model):
        assert "pump.inoperative" in model.modes and model.accepts_any_mode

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
