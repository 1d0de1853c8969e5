"""PT6A-41 turboprop and feathering propeller as JSBSim definitions [Agte2010]_.

The paper's propulsion discipline gives thrust and fuel flow as functions of
speed and altitude [Agte2010]_. Here that is done the way JSBSim does it
(JSBSim Reference Manual, "Propulsion"): a ``<turboprop_engine>`` (FGTurboProp)
delivers shaft power, a constant-speed ``<propeller>`` (FGPropeller) turns it
into thrust through thrust/power coefficient tables ``C_THRUST(J, pitch)`` and
``C_POWER(J, pitch)``; fuel flow is power times the power-specific fuel
consumption. Speed enters through the advance ratio ``J = V/(nD)`` and the
ram term of ``EnginePowerVC``; altitude through air density in the propeller
coefficients and static pressure in ``EnginePowerVC``.

Assumptions (all numbers say where they come from)
---------------------------------------------------
* Engine: Pratt & Whitney Canada PT6A-41, 850 shp flat-rated, 2,000 propeller
  rpm (aeropedia King Air 200 page; Conklin & de Decker). The gas generator's
  thermodynamic capacity is set to 1,180 shp at sea level, static, 100 % N1
  (an assumption: enough that the 850 shp flat rating, enforced by JSBSim's
  ``maxpower`` cap, holds up to roughly 9,000 ft, which covers the 5,000 ft
  scenario). Power lapse with altitude: proportional to the static pressure
  ratio, plus about 3 % ram recovery per 100 KEAS.
* Power-specific fuel consumption 0.59 lb/(hp h) at take-off power
  (typical published PT6A-41 figure; unverified), rising at part power
  through JSBSim's ``CombustionEfficiency_N1`` table.
* The propeller is modelled at the shaft: gear ratio 1, the table's "engine
  rpm" is the propeller rpm.
* Propeller: 3 blades, 98.5 in (Hartzell, kingair-data.md, unverified),
  constant speed 1,800-2,000 rpm, blade pitch at 75 % radius from 10 deg to the
  feather stop at 88 deg. Its coefficient tables are computed here with a
  blade-element momentum method (:func:`propeller_tables`), not copied from
  any data set.
* Engine failure: the engine file's ``EnginePowerVC`` function multiplies the
  power by ``fcs/kingair/engine-power-factor[n]`` (1 running, 0 failed), so
  the flight control system can cut an engine without Python work; the
  feather command drives the blades to ``maxpitch`` (FGPropeller moves pitch
  1/300 of the remaining way per step, about 2.5 s at 120 Hz).

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
.. [JSBSim] J. S. Berndt et al., "JSBSim Reference Manual", jsbsim.org;
   classes FGTurboProp and FGPropeller.
.. [McCormick] B. W. McCormick, "Aerodynamics, Aeronautics, and Flight
   Mechanics", Wiley (blade-element momentum theory, Prandtl tip loss).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

__all__ = [
    "EngineSpec",
    "PropellerSpec",
    "PT6A_41",
    "HARTZELL_3_BLADE",
    "propeller_tables",
    "governed_pitch_deg",
    "read_propeller_tables",
    "engine_xml",
    "propeller_xml",
    "ENGINE_FILE",
    "PROPELLER_FILE",
]

ENGINE_FILE = "PT6A-41"
"""Engine definition file name (without ``.xml``) in the ``engine/`` folder."""

PROPELLER_FILE = "prop_kingair_3blade"
"""Propeller definition file name (without ``.xml``) in the ``engine/`` folder."""


@dataclass(frozen=True)
class EngineSpec:
    """Turboprop engine parameters (FGTurboProp inputs).

    Attributes
    ----------
    name : str
        Engine name written to the XML.
    max_power_hp : float
        Flat rating (JSBSim ``maxpower`` cap) [shp].
    thermo_power_sl_hp : float
        Gas-generator capacity at sea level, static, 100 % N1 [shp].
    psfc_lb_hphr : float
        Power-specific fuel consumption at full power [lb/(hp h)].
    idle_n1_pct, max_n1_pct : float
        Gas-generator speed at idle and full throttle [%].
    n1_time_constant_s : float
        Spool time constant (``n1idle_max_delay``) [s].
    design_rpm : float
        Propeller rpm at which the power table peaks [rpm].
    """

    name: str = "PT6A-41"
    max_power_hp: float = 850.0
    thermo_power_sl_hp: float = 1180.0
    psfc_lb_hphr: float = 0.59
    idle_n1_pct: float = 52.0
    max_n1_pct: float = 100.0
    n1_time_constant_s: float = 1.0
    design_rpm: float = 2000.0


@dataclass(frozen=True)
class PropellerSpec:
    """Constant-speed, feathering propeller parameters (FGPropeller inputs).

    Attributes
    ----------
    diameter_in : float
        Propeller diameter [in].
    blades : int
        Number of blades.
    chord_over_radius : float
        Blade chord at 70 % radius over tip radius (blade-element input).
    design_advance_ratio : float
        Advance ratio of the helical twist distribution.
    min_pitch_deg, feather_pitch_deg : float
        Fine-pitch stop and feather stop, blade angle at 75 % radius [deg].
    min_rpm, max_rpm : float
        Governor range; the governor holds ``max_rpm`` at full advance.
    ixx_slugft2 : float
        Polar moment of inertia of the propeller and gearbox [slug ft^2]
        (an estimate: 3 blades of about 30 lb, about 7 slug ft^2, plus the
        power turbine and gearbox reflected to the propeller shaft; at least
        about 16 is also needed for JSBSim's fixed-pitch steady-state
        iteration, which steps 0.5 s, to converge).
    """

    diameter_in: float = 98.5
    blades: int = 3
    chord_over_radius: float = 0.14
    design_advance_ratio: float = 1.0
    min_pitch_deg: float = 10.0
    feather_pitch_deg: float = 88.0
    min_rpm: float = 1800.0
    max_rpm: float = 2000.0
    ixx_slugft2: float = 20.0


PT6A_41 = EngineSpec()
"""The King Air 200's engine with the defaults documented above."""

HARTZELL_3_BLADE = PropellerSpec()
"""The King Air 200's propeller with the defaults documented above."""

_ADVANCE_RATIOS = np.round(np.arange(0.0, 3.01, 0.1), 2)
_PITCHES_DEG = np.array(
    [10.0, 15.0, 20.0, 25.0, 28.0, 31.0, 34.0, 37.0, 40.0, 45.0, 50.0, 55.0, 60.0, 70.0,
     80.0, 88.0]
)


def _section(alpha_rad):
    """Blade-section lift and drag: thin-airfoil slope, soft stall, flat plate.

    Linear range ``cl = 0.9 * 2 pi (alpha - alpha0)``, ``alpha0 = -2 deg``,
    clipped at ``|cl| = 1.3``, blended between 12 and 18 deg from zero lift
    into flat-plate values ``cl = 1.1 sin 2a``, ``cd = 0.02 + 1.6 sin^2 a``.
    """
    a0 = np.radians(-2.0)
    cl_lin = np.clip(0.9 * 2.0 * np.pi * (alpha_rad - a0), -1.3, 1.3)
    w = np.clip((np.degrees(np.abs(alpha_rad - a0)) - 12.0) / 6.0, 0.0, 1.0)
    cl = (1.0 - w) * cl_lin + w * 1.1 * np.sin(2.0 * alpha_rad)
    cd = (1.0 - w) * (0.010 + 0.012 * (cl_lin - 0.3) ** 2) + w * (
        0.02 + 1.6 * np.sin(alpha_rad) ** 2
    )
    return cl, cd


def propeller_tables(prop: PropellerSpec = HARTZELL_3_BLADE, *, stations: int = 24):
    """Thrust and power coefficients by blade-element momentum theory.

    Each of ``stations`` radial strips (22 %-99 % radius) is solved for its
    axial and swirl induction factors with Prandtl's tip-loss factor
    ([McCormick]_, propeller chapter); the strips are summed to
    ``C_T = T/(rho n^2 D^4)`` and ``C_P = P/(rho n^3 D^5)``. The blade has a
    helical twist for ``prop.design_advance_ratio`` and the pitch is quoted
    at 75 % radius, as JSBSim's FGPropeller expects.

    To keep JSBSim's pitch governor stable ([JSBSim]_: it increases pitch when
    rpm is high), ``C_P`` is made non-decreasing in pitch at every ``J``
    (stall dips are filled), which only lowers efficiency where the blade is
    stalled.

    Parameters
    ----------
    prop : PropellerSpec
        Propeller geometry.
    stations : int, optional
        Number of radial strips.

    Returns
    -------
    advance_ratio : ndarray, shape (nJ,)
    pitch_deg : ndarray, shape (nP,)
    ct, cp : ndarray, shape (nJ, nP)

    Examples
    --------
    >>> J, pitch, ct, cp = propeller_tables()
    >>> ct.shape == (J.size, pitch.size)
    True
    >>> bool(np.all(np.diff(cp, axis=1) >= 0.0))
    True
    """
    j, pitch, ct, cp = _bem_tables(prop, stations)
    return j.copy(), pitch.copy(), ct.copy(), cp.copy()


@functools.lru_cache(maxsize=8)
def _bem_tables(prop: PropellerSpec, stations: int):
    nb = prop.blades
    big_r = 0.5  # non-dimensional: D = 1, n = 1 rps
    omega = 2.0 * np.pi
    x = np.linspace(0.22, 0.99, stations)
    r = x * big_r
    dr = (x[1] - x[0]) * big_r
    jj = _ADVANCE_RATIOS[:, None, None]
    beta = (
        np.radians(_PITCHES_DEG)[None, :, None]
        + np.arctan(prop.design_advance_ratio / (np.pi * x))[None, None, :]
        - np.arctan(prop.design_advance_ratio / (0.75 * np.pi))
    )
    chord = prop.chord_over_radius * big_r * (1.0 - 0.5 * ((x - 0.7) / 0.3) ** 2 * 0.5)
    sigma = nb * chord / (2.0 * np.pi * r)
    shape = (jj.shape[0], beta.shape[1], x.size)
    a = np.zeros(shape)
    ap = np.zeros(shape)
    for _ in range(200):
        phi = np.arctan2(jj * (1.0 + a), omega * r * (1.0 - ap))
        cl, cd = _section(beta - phi)
        cx = cl * np.cos(phi) - cd * np.sin(phi)
        cy = cl * np.sin(phi) + cd * np.cos(phi)
        sphi = np.maximum(np.abs(np.sin(phi)), 1e-3)
        f = 0.5 * nb * (big_r - r) / (r * sphi)
        tip = np.maximum(2.0 / np.pi * np.arccos(np.clip(np.exp(-f), 0.0, 1.0)), 1e-3)
        k = sigma * cx / (4.0 * tip * np.sin(phi) ** 2 + 1e-9)
        a_new = np.clip(k / np.maximum(1.0 - k, 0.2), -0.4, 0.8)
        kp = sigma * cy / (4.0 * tip * np.sin(phi) * np.cos(phi) + 1e-9)
        ap_new = np.clip(kp / (1.0 + kp), -0.5, 0.5)
        a = 0.7 * a + 0.3 * a_new
        ap = 0.7 * ap + 0.3 * ap_new
    phi = np.arctan2(jj * (1.0 + a), omega * r * (1.0 - ap))
    cl, cd = _section(beta - phi)
    w2 = (jj * (1.0 + a)) ** 2 + (omega * r * (1.0 - ap)) ** 2
    cx = cl * np.cos(phi) - cd * np.sin(phi)
    cy = cl * np.sin(phi) + cd * np.cos(phi)
    thrust = np.sum(0.5 * w2 * nb * chord * cx * dr, axis=-1)
    power = omega * np.sum(0.5 * w2 * nb * chord * cy * r * dr, axis=-1)
    cp = np.maximum.accumulate(power, axis=1)
    return _ADVANCE_RATIOS.copy(), _PITCHES_DEG.copy(), thrust, cp


def read_propeller_tables(path):
    """Read ``C_THRUST`` and ``C_POWER`` back from a propeller XML file.

    Parameters
    ----------
    path : path
        A file written by :func:`propeller_xml`.

    Returns
    -------
    advance_ratio, pitch_deg, ct, cp : ndarray
        As :func:`propeller_tables`, exactly the numbers JSBSim reads.
    """
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    out = {}
    for table in root.iter("table"):
        rows = [r.split() for r in table.findtext("tableData").strip().splitlines()]
        cols = np.array([float(v) for v in rows[0]])
        body = np.array([[float(v) for v in r] for r in rows[1:]])
        out[table.get("name")] = (body[:, 0], cols, body[:, 1:])
    j, pitch, ct = out["C_THRUST"]
    _j, _p, cp = out["C_POWER"]
    return j, pitch, ct, cp


def governed_pitch_deg(
    axial_speed_fps: float,
    density_slug_ft3: float,
    power_hp: float,
    rpm: float,
    prop: PropellerSpec = HARTZELL_3_BLADE,
    tables=None,
) -> float:
    """Blade angle at which the propeller absorbs ``power_hp`` at ``rpm``.

    Solves ``C_P(J, pitch) = P / (rho n^3 D^5)`` at ``J = V/(nD)`` with the
    same bilinear interpolation JSBSim's FGTable uses; used to start the
    propeller at its governed state before the scenario.

    Parameters
    ----------
    axial_speed_fps : float
        Air speed along the propeller axis [ft/s].
    density_slug_ft3 : float
        Air density [slug/ft^3].
    power_hp : float
        Shaft power [hp].
    rpm : float
        Propeller speed [rpm].
    prop : PropellerSpec
        Propeller.
    tables : tuple, optional
        ``(J, pitch, ct, cp)`` to use instead of :func:`propeller_tables`
        (e.g. from :func:`read_propeller_tables`).

    Returns
    -------
    float
        Blade angle at 75 % radius [deg], clipped to the pitch range.

    Examples
    --------
    >>> 20.0 < governed_pitch_deg(254.0, 0.002048, 850.0, 2000.0) < 45.0
    True
    """
    j_tab, pitch, _ct, cp = propeller_tables(prop) if tables is None else tables
    n = rpm / 60.0
    d = prop.diameter_in / 12.0
    j = axial_speed_fps / (n * d)
    cp_req = power_hp * 550.0 / (density_slug_ft3 * n**3 * d**5)
    cp_at_j = np.array([np.interp(j, j_tab, cp[:, k]) for k in range(pitch.size)])
    return float(np.interp(cp_req, cp_at_j, pitch))


def _table_2d(name, row_prop, col_prop, rows, cols, values, fmt="{:9.4f}"):
    lines = [f'  <table name="{name}" type="internal">' if row_prop is None else
             f'  <table name="{name}">']
    if row_prop is not None:
        lines.append(f'    <independentVar lookup="row">{row_prop}</independentVar>')
        lines.append(f'    <independentVar lookup="column">{col_prop}</independentVar>')
    lines.append("    <tableData>")
    lines.append("          " + "".join(f"{c:9.2f}" for c in cols))
    for rv, row in zip(rows, values):
        lines.append(f"    {rv:6.2f}" + "".join(fmt.format(v) for v in row))
    lines.append("    </tableData>")
    lines.append("  </table>")
    return "\n".join(lines)


def propeller_xml(prop: PropellerSpec = HARTZELL_3_BLADE) -> str:
    """JSBSim ``<propeller>`` definition of the feathering propeller.

    Parameters
    ----------
    prop : PropellerSpec
        Geometry and governor range.

    Returns
    -------
    str
        XML text for ``engine/prop_kingair_3blade.xml``.
    """
    j, pitch, ct, cp = propeller_tables(prop)
    return "\n".join([
        '<?xml version="1.0"?>',
        "<!-- King Air 200 propeller, written by behavior.kingair.propulsion.",
        "     C_THRUST and C_POWER from blade-element momentum theory;",
        "     rows: advance ratio J, columns: blade angle at 75 % radius [deg]. -->",
        '<propeller name="kingair-3-blade">',
        f'  <ixx unit="SLUG*FT2"> {prop.ixx_slugft2:.3f} </ixx>',
        f'  <diameter unit="IN"> {prop.diameter_in:.2f} </diameter>',
        f"  <numblades> {prop.blades:d} </numblades>",
        "  <gearratio> 1.0 </gearratio>",
        f"  <minpitch> {prop.min_pitch_deg:.1f} </minpitch>",
        f"  <maxpitch> {prop.feather_pitch_deg:.1f} </maxpitch>",
        f"  <minrpm> {prop.min_rpm:.1f} </minrpm>",
        f"  <maxrpm> {prop.max_rpm:.1f} </maxrpm>",
        _table_2d("C_THRUST", None, None, j, pitch, ct),
        _table_2d("C_POWER", None, None, j, pitch, cp),
        "</propeller>",
        "",
    ])


def engine_xml(engine: EngineSpec = PT6A_41) -> str:
    """JSBSim ``<turboprop_engine>`` definition of the PT6A-41.

    ``EnginePowerRPM_N1`` gives the sea-level static power [hp] against
    propeller rpm and N1 [%]: ``P = P_thermo * f(N1) * g(rpm)`` with
    ``f = ((N1 - 45)/55)^1.6`` (about 4 % at idle) and
    ``g = 1 - 0.5 ((rpm - rpm_design)/rpm_design)^2``. ``EnginePowerVC``
    multiplies by the pressure ratio (``atmosphere/P-psf`` / 2116.2), a ram
    term ``1 + 0.0003 KEAS`` and the failure switch
    ``fcs/kingair/engine-power-factor[n]``. JSBSim caps the result at
    ``maxpower`` (the 850 shp flat rating) [JSBSim]_.

    Parameters
    ----------
    engine : EngineSpec
        Engine parameters.

    Returns
    -------
    str
        XML text for ``engine/PT6A-41.xml``.
    """
    n1 = np.array([0.0, 20.0, engine.idle_n1_pct, 60.0, 70.0, 80.0, 90.0, 95.0, 100.0, 104.0])
    rpm = np.array([0.0, 600.0, 1200.0, 1600.0, 1800.0, 2000.0, 2200.0, 2400.0])
    f = np.clip((n1 - 45.0) / 55.0, 0.0, None) ** 1.6
    g = 1.0 - 0.5 * ((rpm - engine.design_rpm) / engine.design_rpm) ** 2
    power = engine.thermo_power_sl_hp * g[:, None] * f[None, :]
    rows = ["      " + "".join(f"{v:10.1f}" for v in n1)]
    for rv, row in zip(rpm, power):
        rows.append(f"{rv:8.1f}" + "".join(f"{v:10.2f}" for v in row))
    return "\n".join([
        '<?xml version="1.0"?>',
        "<!-- PT6A-41 turboprop, written by behavior.kingair.propulsion:",
        "     850 shp flat-rated (maxpower cap), 2,000 propeller rpm. -->",
        f'<turboprop_engine name="{engine.name}">',
        f"  <idlen1> {engine.idle_n1_pct:.1f} </idlen1>",
        f"  <maxn1> {engine.max_n1_pct:.1f} </maxn1>",
        f'  <maxpower unit="HP"> {engine.max_power_hp:.1f} </maxpower>',
        f'  <psfc unit="LBS/HR/HP"> {engine.psfc_lb_hphr:.3f} </psfc>',
        f"  <n1idle_max_delay> {engine.n1_time_constant_s:.2f} </n1idle_max_delay>",
        "  <maxstartingtime> 20 </maxstartingtime>",
        "  <startern1> 20 </startern1>",
        "  <itt_delay> 0.05 </itt_delay>",
        "  <betarangeend> 0 </betarangeend>",
        "  <reversemaxpower> 0 </reversemaxpower>",
        '  <function name="EnginePowerVC">',
        "    <description>Power lapse with pressure, ram recovery, failure switch</description>",
        "    <product>",
        "      <property>atmosphere/P-psf</property>",
        "      <value>4.7254e-4</value>",
        "      <sum><value>1.0</value>",
        "        <product><value>0.0003</value><property>velocities/ve-kts</property></product>",
        "      </sum>",
        "      <property>fcs/kingair/engine-power-factor[#]</property>",
        "    </product>",
        "  </function>",
        '  <table name="EnginePowerRPM_N1" type="internal">',
        "    <description>Sea-level static shaft power [hp], rows rpm, columns N1 [%]"
        "</description>",
        "    <tableData>",
        *rows,
        "    </tableData>",
        "  </table>",
        '  <table name="CombustionEfficiency_N1" type="internal">',
        "    <description>Fuel-flow multiplier 1/eff at part power (N1 [%])</description>",
        "    <tableData>",
        "       50.0  0.55",
        "       70.0  0.75",
        "       85.0  0.90",
        "      100.0  1.00",
        "      104.0  1.02",
        "    </tableData>",
        "  </table>",
        '  <table name="ITT_N1" type="internal">',
        "    <description>Inter-turbine temperature [degC] vs N1 and running flag</description>",
        "    <tableData>",
        "               0      1",
        "        0      0      0",
        "       20    100    100",
        "       52    180    480",
        "      100    280    695",
        "    </tableData>",
        "  </table>",
        "</turboprop_engine>",
        "",
    ])
