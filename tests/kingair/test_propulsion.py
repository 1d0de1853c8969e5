"""Tests of the PT6A-41 / feathering-propeller definitions [Agte2010]_.

Expected values and where they come from are written next to each check.
The JSBSim checks run the reference aircraft (``behavior.kingair.reference``)
with the equations of motion frozen, so thrust, power and fuel flow are seen
at a fixed flight condition.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import jsbsim
import numpy as np
import pytest

from behavior.kingair import propulsion as prop
from behavior.kingair.aircraft_xml import AIRCRAFT_NAME, write_aircraft
from behavior.kingair.reference import (
    REFERENCE_ENGINE_LOCATION_IN,
    reference_aero_data,
    reference_mass_properties,
)


@pytest.fixture(scope="session")
def reference_aircraft(tmp_path_factory):
    return write_aircraft({}, reference_mass_properties(), reference_aero_data(),
                          REFERENCE_ENGINE_LOCATION_IN, tmp_path_factory.mktemp("ka_prop"))


def _isa_density(h_ft):
    t = 518.67 - 0.00356616 * h_ft
    return 0.0023769 * (t / 518.67) ** 4.2559


class TestPropellerTables:
    def test_shapes_and_pitch_range(self):
        j, pitch, ct, cp = prop.propeller_tables()
        assert ct.shape == cp.shape == (j.size, pitch.size)
        assert pitch[0] == prop.HARTZELL_3_BLADE.min_pitch_deg
        # feathering needs data out to the feather stop, 85-90 deg (kingair-data.md)
        assert 85.0 <= pitch[-1] <= 90.0

    def test_power_coefficient_non_decreasing_in_pitch(self):
        # JSBSim's governor raises pitch when rpm is high; it needs dCP/dpitch >= 0
        _j, _p, _ct, cp = prop.propeller_tables()
        assert np.all(np.diff(cp, axis=1) >= 0.0)

    def test_climb_efficiency(self):
        # Climb at 5,000 ft, 150 KTAS = 253 ft/s, 2,000 rpm, D = 8.21 ft:
        # J = 253 / (33.3 * 8.21) = 0.93; 850 shp gives CP = 0.165. A good
        # constant-speed propeller there has eta = J CT / CP of 0.75-0.88
        # (McCormick, propeller charts); below 0.7 the climb would be far too low.
        rho = _isa_density(5000.0)
        pitch = prop.governed_pitch_deg(253.0, rho, 850.0, 2000.0)
        j_tab, p_tab, ct, cp = prop.propeller_tables()
        j = 253.0 / (2000.0 / 60.0 * 98.5 / 12.0)
        ct_j = np.array([np.interp(j, j_tab, ct[:, k]) for k in range(p_tab.size)])
        cp_j = np.array([np.interp(j, j_tab, cp[:, k]) for k in range(p_tab.size)])
        eta = j * np.interp(pitch, p_tab, ct_j) / np.interp(pitch, p_tab, cp_j)
        assert 0.75 <= eta <= 0.88

    def test_static_thrust_positive(self):
        _j, _p, ct, _cp = prop.propeller_tables()
        assert np.all(ct[0, :10] > 0.0)

    def test_feathered_blade_absorbs_power(self):
        # at the feather stop an unpowered propeller must slow down (CP > 0)
        _j, _p, _ct, cp = prop.propeller_tables()
        assert np.all(cp[:, -1] > 0.0)


class TestGovernedPitch:
    def test_more_power_needs_more_pitch(self):
        rho = _isa_density(5000.0)
        lo = prop.governed_pitch_deg(253.0, rho, 500.0, 2000.0)
        hi = prop.governed_pitch_deg(253.0, rho, 850.0, 2000.0)
        assert prop.HARTZELL_3_BLADE.min_pitch_deg < lo < hi < 60.0


class TestXML:
    def test_engine_xml_is_a_turboprop(self):
        root = ET.fromstring(prop.engine_xml())
        assert root.tag == "turboprop_engine"
        assert float(root.findtext("maxpower")) == 850.0
        names = {t.get("name") for t in root.iter("table")} | {
            f.get("name") for f in root.iter("function")}
        assert {"EnginePowerVC", "EnginePowerRPM_N1"} <= names

    def test_propeller_xml_feathers(self):
        root = ET.fromstring(prop.propeller_xml())
        assert root.tag == "propeller"
        assert int(root.findtext("numblades")) == 3
        assert float(root.findtext("diameter")) == pytest.approx(98.5)
        assert 85.0 <= float(root.findtext("maxpitch")) <= 90.0


def _frozen_condition(folder, h_ft, kcas, *, feather_left_at_s=None, seconds=6.0):
    """Run the engines at a fixed flight condition; return per-engine readings."""
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(folder))
    fdm.set_debug_level(0)
    fdm.load_model(AIRCRAFT_NAME)
    fdm.set_dt(1.0 / 120.0)
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/vc-kts"] = kcas
    fdm["propulsion/set-running"] = -1
    for i in range(2):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = 1.0
        fdm[f"fcs/advance-cmd-norm[{i}]"] = 1.0
    fdm.run_ic()
    fdm["simulation/models/FGPropagate/enabled"] = 0
    if feather_left_at_s is not None:
        fdm["fcs/kingair/left-engine-failed"] = 1.0
        fdm["fcs/kingair/engine-failure-time-s"] = feather_left_at_s
    for _ in range(int(seconds * 120)):
        fdm.run()
    return {k: (fdm[f"propulsion/engine[0]/{k}"], fdm[f"propulsion/engine[1]/{k}"])
            for k in ("thrust-lbs", "power-hp", "fuel-flow-rate-pps", "propeller-rpm",
                      "blade-angle")}


class TestJSBSimEngine:
    def test_rated_power_and_fuel_flow_at_5000ft(self, reference_aircraft):
        r = _frozen_condition(reference_aircraft, 5000.0, 140.0)
        # flat-rated 850 shp at 5,000 ft; governor holds 2,000 rpm
        assert r["power-hp"][1] == pytest.approx(850.0, abs=1.0)
        assert r["propeller-rpm"][1] == pytest.approx(2000.0, abs=30.0)
        # fuel flow = psfc * P = 0.59 * 850 = 502 lb/h = 0.139 lb/s (combustion
        # efficiency 1 at 100 % N1)
        assert r["fuel-flow-rate-pps"][1] == pytest.approx(0.59 * 850.0 / 3600.0, rel=0.03)

    def test_thrust_falls_with_speed(self, reference_aircraft):
        # constant power: T ~ eta P / V, so 180 KCAS gives clearly less thrust
        slow = _frozen_condition(reference_aircraft, 5000.0, 120.0)["thrust-lbs"][1]
        fast = _frozen_condition(reference_aircraft, 5000.0, 180.0)["thrust-lbs"][1]
        assert fast < 0.85 * slow

    def test_power_and_fuel_lapse_with_altitude(self, reference_aircraft):
        # at 20,000 ft the pressure ratio is 0.46: 1,180 shp * 0.46 * ram (~1.04)
        # = 565 shp < 850, so the engine is no longer flat-rated and burns less
        hi = _frozen_condition(reference_aircraft, 20000.0, 140.0)
        assert 450.0 < hi["power-hp"][1] < 700.0
        assert hi["fuel-flow-rate-pps"][1] < 0.8 * 0.59 * 850.0 / 3600.0

    def test_engine_failure_feathers_left_propeller(self, reference_aircraft):
        r = _frozen_condition(reference_aircraft, 5000.0, 140.0, feather_left_at_s=1.0,
                              seconds=12.0)
        assert r["power-hp"][0] == pytest.approx(0.0, abs=1e-6)
        assert r["blade-angle"][0] >= 85.0
        assert abs(r["thrust-lbs"][0]) < 50.0
        assert r["propeller-rpm"][0] < 500.0
        assert r["power-hp"][1] == pytest.approx(850.0, abs=1.0)
        assert math.isfinite(r["thrust-lbs"][1])
