"""Aerodynamics of a King Air 200 design: AVL plus a parasite-drag build-up [Agte2010]_.

The aerodynamics discipline of [Agte2010]_ (their Figure 2, item 3). The
vortex-lattice program AVL ([AVL]_, through its Python build ``optvl``) gives
the lift curve, induced drag, pitching moment, the flap and elevator
increments and the stability and control derivatives; a component build-up
([Raymer]_ section 12.5) gives the parasite drag, and a simple stall model
caps the lift.

Flight condition
----------------
Derivatives are taken at the scenario's start ([Agte2010]_ section 4 and
:mod:`behavior.kingair.scenario`): 140 KCAS at 5,000 ft ISA (150.6 KTAS,
Mach 0.231, q = 66.3 lb/ft^2 taking EAS = CAS), in the 15 deg banked turn at
the mission gross weight, i.e. trimmed to the lift coefficient
``W / (q S cos 15 deg)`` (:func:`trim_cl`; 0.644 for the baseline at
12,500 lb; the climb angle is ignored) with the elevator trimming Cm = 0,
about the mission c.g. from :mod:`behavior.kingair.weights`. (A brief
suggested CL ~ 0.45; that is the level-flight value near 170 KCAS, not at
140 KCAS, and the AVL derivatives change little between the two.)

Polar (``alpha_deg``, ``cl``, ``cd``, ``cm``)
---------------------------------------------
* AVL CL(alpha), Cm(alpha) at zero elevator, -10 ... 20 deg in 2 deg steps.
* CD = cd0 + CDi (AVL, surface integration) + lift-dependent profile drag
  ``K_PROFILE (CL - CL_MIN_DRAG)**2`` with K_PROFILE = 0.010 and
  CL_MIN_DRAG = 0.15 (estimate: the growth of section drag away from the
  drag bucket of a cambered 23-series section), + post-stall separation drag.
* Stall: clean CLmax from [Raymer]_ eq. 12.15, ``0.9 clmax cos L_c/4``, with
  ``clmax`` the chord-weighted spanwise mean of the section maximum lift
  at each station's thickness (NACA 23018 root to 23012 tip) and Reynolds
  number at the 1-g stall speed at sea level (:func:`cl_max_clean`; section
  data :data:`SECTION_CLMAX`, smooth NACA 230-series sections from
  [TR824]_); CLmin = -0.6 CLmax. The curve follows AVL up to 0.9 CLmax,
  bends over a parabola tangent to the linear curve that peaks at CLmax,
  then loses 0.03 per degree, floored at 0.75 CLmax. Beyond the peak the
  drag grows by 1.2 sin^2(alpha - alpha_stall).

Parasite drag (``cd0``)
-----------------------
Raymer's component build-up, fully turbulent flat-plate skin friction
Cf = 0.455 / (log10 Re)^2.58 / (1 + 0.144 M^2)^0.65 at 140 kt / 5,000 ft
(propeller wash over the wing roots and nacelles; a laminar run is not
credited), form factors FF = [1 + 0.6/0.3 t/c + 100 (t/c)^4][1.34 M^0.18
cos^0.28 Lambda] for surfaces, 1 + 60/f^3 + f/400 for the fuselage and
1 + 0.35/f for the nacelles, interference Q = 1.0 (filleted low wing,
fuselage), 1.04 (T-tail surfaces), 1.5 (nacelles on the wing). Wetted areas
of surfaces: 2 x exposed area x (1 + 0.25 t/c). Miscellaneous:
``CD_MISC_FT2`` = 1.0 ft^2 (engine intake/exhaust stacks and oil coolers of
two PT6A nacelles, windshield, antennas; estimate) and leakage and
protuberances +5 % (Raymer, propeller aircraft 2-5 %). Baseline: 0.0254
(see :func:`parasite_drag`); the minimum of the whole polar is then about
0.029 (washout makes the span loading poor at low CL), against about 0.02
at the low-CL end of the C-12C flight-test polar quoted by [Agte2010]_.

Feathered propeller (``cd_feathered_prop_nacelle``)
---------------------------------------------------
Extra drag of one dead engine with its propeller feathered, on top of the
clean nacelle drag already in ``cd0``: a drag coefficient of 0.02 based on
the propeller disc area (estimate; feathered blades are nearly edge-on,
published values lie around 0.01-0.03 of disc area) plus 25 % of that
nacelle's own parasite drag for inlet spillage and the lost cowl/cooling
flow. About 0.0039 at the baseline.

What AVL misses, added by named methods (``LateralCorrections``)
---------------------------------------------------------------
AVL's fuselage is a slender body (a source/doublet line): it adds the body's
full Munk yawing moment but is no wall. The flow does not turn around it, so
the fin sees no body-induced sidewash, the wing no body crossflow, and a fin
root buried in the body is a free end (its strip loaded like exposed area). So
AVL is given the fin's exposed panel above the body
(:func:`~behavior.kingair.avl_geometry.fin_exposed_panel`), joined to the
T-tail as one AVL component, and these corrections, each computed from the
design, replace or add what the vortex lattice cannot give (stability axes,
per rad; baseline sizes in :attr:`AeroAnalysis.lateral` and
``behavior/kingair/FIN.md``):

* **Body end plate on the fin** (USAF DATCOM section 5.3.1.1, Figure
  5.3.1.1-22a; Roskam Part VI Figure 10.14): the aspect ratio that gives AVL's
  in-airframe fin lift slope (T-tail end plate included) is multiplied by
  ``Av(B)/Av`` at ``bv/2r1``; the ratio of the lift slopes (DATCOM 4.1.3.2)
  multiplies the fin's share (AVL with minus without the fin) of every
  sideslip, rate and rudder derivative (1.36 at the baseline;
  :func:`fin_end_plate_lift_ratio`).
* **Fin sidewash and dynamic pressure** (DATCOM 5.3.1.1; Roskam Part VI,
  eq. 10.28): the fin's share of CYbeta, Clbeta and Cnbeta is also multiplied
  by ``(1 + dsigma/dbeta) eta_v = 0.724 + 3.06 (S_v/S)/(1 + cos L_c/4)
  + 0.4 z_w/d + 0.009 A`` (1.22 at the baseline: S_v the fin panel, z_w the
  wing root below the body axis, d the body depth). The rate and rudder
  derivatives do not get it (a sideslip effect).
* **Body Cnbeta** ([Raymer]_ eq. 16.50): AVL's slender-body share of Cnbeta
  (AVL with and without the fuselage) is replaced by
  ``-1.3 V_f/(S b) (D_f/W_f)`` (-0.067 at the baseline).
* **Wing-body Clbeta of a low wing** ([Raymer]_ eq. 16.47, from DATCOM
  5.1.2.1): ``-1.2 sqrt(A) (z_wf/b) (D_f + W_f)/b`` with z_wf the wing root
  height above the body axis, negative for the King Air's low wing (+0.022 at
  the baseline, destabilising), added to AVL's Clbeta.
* **Rudder power at large deflection** (DATCOM 6.1.1.1, Figure 6.1.1.1-40):
  :func:`rudder_effectiveness`, carried to JSBSim as a table.
* **Sideslip drag**: fin induced drag from its side force at its effective
  aspect ratio and body cross-flow drag (Hoerner; Allen & Perkins):
  :func:`fin_induced_drag_factor`, :func:`body_crossflow_drag`.

Nacelle side force and yawing moment are left to AVL's nacelle bodies. No
constant factor scales any derivative. The lattice (:data:`LATTICE`) is the
converged one of the study in ``FIN.md``.

Sign conventions and units
--------------------------
As documented in :mod:`behavior.kingair.data`: per radian, stability axes;
rate derivatives per pb/2V, qc/2V, rb/2V (AVL's p', q', r'). AVL's control
derivatives are per degree and are multiplied by 180/pi here; the control
gains in :mod:`behavior.kingair.avl_geometry` give ``cl_da > 0`` for a right
roll command and ``cn_dr < 0`` for positive (trailing-edge-left) rudder.
Propeller slipstream and thrust effects are not modelled (AVL has none).

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
.. [AVL] M. Drela, H. Youngren, "AVL 3.x User Primer" (avl_doc.txt): run
   case variables, stability-axis derivatives, control derivatives per degree.
.. [Raymer] D. P. Raymer, "Aircraft Design: A Conceptual Approach", AIAA,
   section 12.5 (component build-up), eq. 12.15 (CLmax with sweep),
   section 16.4, eqs. 16.47 and 16.50 (wing-body Clbeta, fuselage Cnbeta).
.. [TR824] I. H. Abbott, A. E. von Doenhoff, L. S. Stivers, "Summary of
   Airfoil Data", NACA Report 824, 1945 (section maximum lift, smooth,
   Re = 3, 6 and 9 million; values read from its plots, to be checked
   against the report before relying on them).
.. [DATCOM] D. E. Hoak et al., "USAF Stability and Control DATCOM", 1978
   (Finck, AFWAL-TR-83-3048): 4.1.3.2 (lift-curve slope), 5.3.1.1 (vertical
   tail: sidewash and dynamic pressure, end-plate effects, Figs.
   5.3.1.1-22a to c), 6.1.1.1 (flap effectiveness at large deflection, Fig.
   6.1.1.1-40). Chart values read from the digitised curves published with
   the FAST-GA design code (supaero-aircraft-design/FAST-GA, resources
   k_ar_fuselage.csv, k_vh.csv, k_plain_flap.csv).
.. [Hoerner] S. F. Hoerner, "Fluid-Dynamic Drag", 1965, ch. 3 (cross-flow
   drag of cylinders and inclined bodies), ch. 7 (induced drag).
.. [AllenPerkins] H. J. Allen, E. W. Perkins, "A study of effects of viscosity
   on flow over slender inclined bodies of revolution", NACA TR 1048, 1951.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import sys
import tempfile
import threading
from dataclasses import dataclass

import numpy as np

from .avl_geometry import CONTROL_NAMES, avl_input
from .lateral import (  # noqa: F401  (re-exported: the public names of aero)
    CROSSFLOW_CD_CYLINDER,
    CROSSFLOW_ETA,
    CROSSFLOW_ETA_FINENESS,
    DATCOM_AVB_BV_2R1,
    DATCOM_AVB_TAPER_06,
    DATCOM_AVB_TAPER_10,
    DATCOM_KPRIME,
    DATCOM_KPRIME_CHORD_FRAC,
    DATCOM_KPRIME_DEFLECTION_DEG,
    LateralCorrections,
    _aspect_ratio_of_slope,
    _corrected_stab,
    _fin_half_chord_sweep_deg,
    _lift_slope_per_rad,
    _rudder_table,
    body_cn_beta,
    body_crossflow_drag,
    body_end_plate_factor,
    fin_end_plate_lift_ratio,
    fin_exposed_span_ratio,
    fin_induced_drag_factor,
    fin_sidewash_factor,
    rudder_effectiveness,
    wing_body_cl_beta,
)
from .data import AeroData, MassProperties
from .design import Design
from .errors import AeroError
from .geometry import Geometry, geometry
from .weights import gross_properties, mass_properties

__all__ = [
    "TRIM_SPEED_KCAS",
    "TRIM_ALTITUDE_FT",
    "TRIM_BANK_DEG",
    "trim_cl",
    "SECTION_CLMAX",
    "cl_max_clean",
    "ALPHA_DEG",
    "SWEEP_RUN_ALPHA_DEG",
    "alpha_sweep",
    "MAX_DEFLECTION_DEG",
    "AvlLattice",
    "LATTICE",
    "rudder_effectiveness",
    "body_crossflow_drag",
    "fin_induced_drag_factor",
    "body_end_plate_factor",
    "fin_end_plate_lift_ratio",
    "fin_exposed_span_ratio",
    "AeroAnalysis",
    "aero_data",
    "aero_analysis",
    "parasite_drag",
    "LateralCorrections",
    "fin_sidewash_factor",
    "body_cn_beta",
    "wing_body_cl_beta",
]

#: Scenario start: calibrated airspeed, altitude and bank ([Agte2010]_ section 4).
TRIM_SPEED_KCAS = 140.0
TRIM_ALTITUDE_FT = 5000.0
TRIM_BANK_DEG = 15.0
#: Section maximum lift of smooth NACA 230-series sections [TR824]_:
#: thickness ratios, Reynolds numbers, and clmax[thickness][reynolds].
SECTION_CLMAX = {
    "tc": (0.12, 0.18),
    "reynolds": (3.0e6, 6.0e6, 9.0e6),
    "clmax": ((1.62, 1.72, 1.79), (1.50, 1.60, 1.66)),
}
#: Angle-of-attack breakpoints of the polar tables, degrees.
ALPHA_DEG: tuple[float, ...] = tuple(float(a) for a in range(-10, 21, 2))
#: Deflection limits (aileron, elevator, rudder, flap), degrees; estimates typical
#: of the type (King Air 200 flaps 35 deg full; others not from a primary source).
MAX_DEFLECTION_DEG: tuple[float, float, float, float] = (15.0, 20.0, 25.0, 35.0)

K_PROFILE = 0.010
CL_MIN_DRAG = 0.15
CD_MISC_FT2 = 1.0
LEAKAGE_PROTUBERANCE = 0.05
FEATHERED_DISC_CD = 0.02
NACELLE_SPILLAGE_FRAC = 0.25
FLAP_SECANT_DEG = 30.0
#: Raymer eq. 12.61 flap profile-drag factor, slotted flaps (0.0074 per degree above 10).
F_FLAP_SLOTTED = 0.0074

_RAD = math.pi / 180.0


@dataclass(frozen=True)
class AeroAnalysis:
    """Everything the aero run produced: the hand-over data and diagnostics.

    Attributes
    ----------
    data : AeroData
        The hand-over object (what :func:`aero_data` returns).
    trim_cl : float
        Lift coefficient of the derivative run (:func:`trim_cl`).
    alpha_trim_deg, elevator_trim_deg : float
        Trim at ``trim_cl`` about the reference point (AVL's elevator angle,
        trailing edge down positive).
    cl_max : float
        Clean CLmax of the stall model.
    static_margin : float
        AVL's static margin (neutral point minus c.g., fraction of MAC).
    neutral_point_x_ft : float
    cd0_breakdown : tuple of (name, D/q ft^2)
    mach : float
    span_efficiency : float
        AVL's span efficiency at trim.
    lateral : LateralCorrections
        The named corrections added to AVL's lateral derivatives.
    """

    data: AeroData
    trim_cl: float
    alpha_trim_deg: float
    elevator_trim_deg: float
    cl_max: float
    static_margin: float
    neutral_point_x_ft: float
    cd0_breakdown: tuple[tuple[str, float], ...]
    mach: float
    span_efficiency: float
    lateral: "LateralCorrections"


# ---------------------------------------------------------------------------
# atmosphere and parasite drag
# ---------------------------------------------------------------------------
def _isa(h_ft: float) -> tuple[float, float, float]:
    """ISA density (slug/ft^3), speed of sound (ft/s), viscosity (slug/ft/s) below 36,089 ft."""
    theta = 1.0 - 6.8756e-6 * h_ft
    t_r = 518.67 * theta
    rho = 0.0023769 * theta**4.2561
    a = math.sqrt(1.4 * 1716.49 * t_r)
    t_k = t_r / 1.8
    mu = 1.458e-6 * t_k**1.5 / (t_k + 110.4) * 0.0208854  # Sutherland, Pa s -> slug/ft/s
    return rho, a, mu


def _flight_condition() -> tuple[float, float, float]:
    """Mach, Reynolds number per ft and dynamic pressure (lb/ft^2) of the trim point.

    EAS is taken equal to CAS (compressibility correction ~0.3 % at M 0.23).
    """
    rho, a, mu = _isa(TRIM_ALTITUDE_FT)
    rho0 = _isa(0.0)[0]
    v_eas = TRIM_SPEED_KCAS * 1.687810
    v = v_eas * math.sqrt(rho0 / rho)
    return v / a, rho * v / mu, 0.5 * rho0 * v_eas * v_eas


def trim_cl(design: Design, weight_lb: float) -> float:
    """Lift coefficient of the scenario's banked turn: W / (q S cos(bank)).

    Parameters
    ----------
    design : Design
    weight_lb : float
        Gross weight.

    Examples
    --------
    >>> from behavior.kingair.design import Design
    >>> round(trim_cl(Design.baseline(), 12500.0), 3)
    0.644
    """
    _, _, q = _flight_condition()
    return weight_lb / (q * design.wing_area_ft2 * math.cos(math.radians(TRIM_BANK_DEG)))


def _cf_turbulent(re: float, mach: float) -> float:
    return 0.455 / (math.log10(re) ** 2.58 * (1.0 + 0.144 * mach * mach) ** 0.65)


def _ff_surface(tc: float, sweep_max_t_deg: float, mach: float) -> float:
    return (1.0 + 0.6 / 0.3 * tc + 100.0 * tc**4) * (
        1.34 * mach**0.18 * math.cos(math.radians(sweep_max_t_deg)) ** 0.28
    )


def parasite_drag(
    design: Design, geom: Geometry | None = None
) -> tuple[float, tuple[tuple[str, float], ...]]:
    """Parasite drag coefficient from Raymer's component build-up (module notes).

    Parameters
    ----------
    design : Design
    geom : Geometry, optional
        ``geometry(design)`` if not given.

    Returns
    -------
    cd0 : float
        Referred to the wing area.
    breakdown : tuple of (name, D/q in ft^2)

    Examples
    --------
    >>> from behavior.kingair.design import Design
    >>> cd0, parts = parasite_drag(Design.baseline())
    >>> 0.018 < cd0 < 0.032
    True
    """
    d = design
    g = geom if geom is not None else geometry(d)
    mach, re_ft, _ = _flight_condition()
    parts: list[tuple[str, float]] = []

    # wing: exposed area outside the fuselage
    y_side = 0.5 * d.fuselage_width_ft
    c_side = g.wing_chord_ft(y_side)
    exposed = d.wing_area_ft2 - y_side * (g.wing.root_chord_ft + c_side)
    tc_w = 0.5 * (d.wing_tc_root + d.wing_tc_tip)
    sweep_t = _sweep_line(g.wing.sweep_qc_deg, 0.3, g.wing.aspect_ratio, d.wing_taper)
    parts.append(("wing", _cf_turbulent(re_ft * g.wing.mac_ft, mach)
                  * _ff_surface(tc_w, sweep_t, mach) * 1.0 * 2.0 * exposed * (1.0 + 0.25 * tc_w)))
    sweep_t = _sweep_line(g.htail.sweep_qc_deg, 0.3, g.htail.aspect_ratio, d.htail_taper)
    parts.append(("htail", _cf_turbulent(re_ft * g.htail.mac_ft, mach)
                  * _ff_surface(d.htail_tc, sweep_t, mach) * 1.04
                  * 2.0 * d.htail_area_ft2 * (1.0 + 0.25 * d.htail_tc)))
    sweep_t = _sweep_line(g.vtail.sweep_qc_deg, 0.3, 2.0 * g.vtail.aspect_ratio, d.vtail_taper)
    parts.append(("vtail", _cf_turbulent(re_ft * g.vtail.mac_ft, mach)
                  * _ff_surface(d.vtail_tc, sweep_t, mach) * 1.04
                  * 2.0 * g.vtail.area_ft2 * (1.0 + 0.25 * d.vtail_tc)))
    f_fus = d.fuselage_length_ft / math.sqrt(d.fuselage_width_ft * d.fuselage_height_ft)
    parts.append(("fuselage", _cf_turbulent(re_ft * d.fuselage_length_ft, mach)
                  * (1.0 + 60.0 / f_fus**3 + f_fus / 400.0) * 1.0 * g.fuselage_wetted_area_ft2))
    parts.append(("nacelles", d.engine_count * _nacelle_dq(g, re_ft, mach)))
    parts.append(("misc_intakes_exhausts_windshield_antennas", CD_MISC_FT2))
    subtotal = sum(p[1] for p in parts)
    parts.append(("leakage_protuberances", LEAKAGE_PROTUBERANCE * subtotal))
    total = sum(p[1] for p in parts)
    return total / d.wing_area_ft2, tuple(parts)


def _nacelle_dq(g: Geometry, re_ft: float, mach: float) -> float:
    f = g.nacelle_length_ft / g.nacelle_diameter_ft
    return (_cf_turbulent(re_ft * g.nacelle_length_ft, mach) * (1.0 + 0.35 / f) * 1.5
            * g.nacelle_wetted_area_ft2)


def _sweep_line(sweep_qc_deg: float, n: float, aspect_ratio: float, taper: float) -> float:
    t = math.tan(math.radians(sweep_qc_deg)) - 4.0 / aspect_ratio * (n - 0.25) * (1.0 - taper) / (
        1.0 + taper
    )
    return math.degrees(math.atan(t))


def _feathered_drag(design: Design, geom: Geometry) -> float:
    mach, re_ft, _ = _flight_condition()
    disc = math.pi * 0.25 * design.prop_diameter_ft**2
    dq = FEATHERED_DISC_CD * disc + NACELLE_SPILLAGE_FRAC * _nacelle_dq(geom, re_ft, mach)
    return dq / design.wing_area_ft2


def section_clmax(tc: float, reynolds: float) -> float:
    """Section clmax of a smooth NACA 230xx section ([TR824]_, :data:`SECTION_CLMAX`).

    Linear in thickness and in log10(Re) between the tabulated points, held
    at the ends of the table.

    Examples
    --------
    >>> round(section_clmax(0.15, 6.0e6), 3)
    1.66
    """
    t = SECTION_CLMAX
    tcs, res, table = t["tc"], t["reynolds"], np.asarray(t["clmax"])
    lre = np.log10(np.asarray(res))
    by_tc = [float(np.interp(math.log10(reynolds), lre, row)) for row in table]
    return float(np.interp(tc, tcs, by_tc))


def cl_max_clean(design: Design, geom: Geometry, weight_lb: float) -> float:
    """Clean wing CLmax by [Raymer]_ eq. 12.15 with section data [TR824]_.

    ``CLmax = 0.9 clmax_bar cos(L_c/4)``, where ``clmax_bar`` is the
    chord-weighted mean over the semispan of :func:`section_clmax` at the
    local thickness (linear root to tip) and the local chord Reynolds number
    at the 1-g stall speed at sea level for ``weight_lb`` (a fixed point,
    three passes). Sweep, taper, thickness and wing area therefore all
    change it.

    Parameters
    ----------
    design : Design
    geom : Geometry
    weight_lb : float

    Returns
    -------
    float

    Examples
    --------
    >>> from behavior.kingair.design import Design
    >>> from behavior.kingair.geometry import geometry
    >>> d = Design.baseline()
    >>> 1.3 < cl_max_clean(d, geometry(d), 12500.0) < 1.6
    True
    """
    d = design
    rho0, _, mu0 = _isa(0.0)
    eta = np.linspace(0.0, 1.0, 41)
    chord = geom.wing.root_chord_ft * (1.0 - eta * (1.0 - d.wing_taper))
    tc = d.wing_tc_root + eta * (d.wing_tc_tip - d.wing_tc_root)
    cos_sweep = math.cos(math.radians(geom.wing.sweep_qc_deg))
    cl_max = 1.5
    for _ in range(3):
        v_fps = math.sqrt(2.0 * weight_lb / (rho0 * d.wing_area_ft2 * cl_max))
        local = np.array([section_clmax(t, rho0 * v_fps * c / mu0) for t, c in zip(tc, chord)])
        clmax_bar = float(np.trapezoid(local * chord, eta) / np.trapezoid(chord, eta))
        cl_max = 0.9 * clmax_bar * cos_sweep
    return cl_max


# ---------------------------------------------------------------------------
# stall model
# ---------------------------------------------------------------------------
def _stall_polar(alpha_deg: np.ndarray, cl_lin: np.ndarray, cl_max: float,
                 slope_per_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Apply the documented stall model to the linear AVL lift curve.

    Returns the corrected CL and the post-stall separation drag increment.
    """
    cl = cl_lin.copy()
    dcd = np.zeros_like(cl)
    a = slope_per_deg
    for sign, cmax in ((1.0, cl_max), (-1.0, 0.6 * cl_max)):
        c1 = 0.9 * cmax
        dc = cmax - c1
        # alpha at which the linear curve reaches c1 (interpolated on the linear fit)
        a0 = float(np.interp(0.0, cl_lin, alpha_deg)) if np.all(np.diff(cl_lin) > 0) else 0.0
        alpha1 = a0 + sign * c1 / a
        da_peak = 2.0 * dc / a
        s = sign * (alpha_deg - alpha1)
        knee = (s > 0) & (s <= da_peak)
        post = s > da_peak
        cl[knee] = sign * (c1 + a * s[knee] - a * a * s[knee] ** 2 / (4.0 * dc))
        drop = np.maximum(cmax - 0.03 * (s[post] - da_peak), 0.75 * cmax)
        cl[post] = sign * drop
        dcd[post] = 1.2 * np.sin(np.radians(s[post] - da_peak)) ** 2
    return cl, dcd


# ---------------------------------------------------------------------------
# AVL driver
# ---------------------------------------------------------------------------
_AVL_LOCK = threading.Lock()


@contextlib.contextmanager
def _avl_import_guard():
    """optvl copies its Fortran library into a fresh directory under the system temp
    dir and imports it from there; it refuses to if that temp dir is itself on
    ``sys.path`` (e.g. a script run from /tmp). Hide such entries while it loads."""
    tmp = os.path.realpath(tempfile.gettempdir())
    saved = list(sys.path)
    sys.path[:] = [p for p in sys.path if os.path.realpath(p or os.getcwd()) != tmp]
    try:
        yield
    finally:
        sys.path[:] = saved


@contextlib.contextmanager
def _quiet_stdout():
    """Silence the Fortran layer's writes to file descriptor 1."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


def _finite(name: str, v: float) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise AeroError(f"AVL returned a non-finite {name}: {v}")
    return v


def _ovl_solver_class():
    """optvl's ``OVLSolver``, imported without optvl's OpenMDAO wrapper.

    optvl's package ``__init__`` also imports its OpenMDAO wrapper whenever
    OpenMDAO is installed, and with it OpenMDAO and matplotlib's pyplot: about
    1.3 CPU-s of the start of every worker process, for a wrapper the model
    never uses. optvl skips the wrapper when that import fails, so OpenMDAO is
    hidden (``sys.modules["openmdao"] = None``) while optvl loads, unless it is
    loaded already; the solver itself is the same code either way.

    Raises
    ------
    AeroError
        If optvl is not installed.
    """
    hide = "optvl" not in sys.modules and "openmdao" not in sys.modules
    if hide:
        sys.modules["openmdao"] = None  # type: ignore[assignment]
    try:
        from optvl import OVLSolver
    except ImportError as exc:  # pragma: no cover - dependency missing
        raise AeroError("optvl (AVL) is not installed; pip install optvl") from exc
    finally:
        if hide and sys.modules.get("openmdao", False) is None:
            del sys.modules["openmdao"]
    return OVLSolver


@dataclass(frozen=True)
class AvlLattice:
    """Vortex-lattice density of the AVL model (:func:`~behavior.kingair.avl_geometry.avl_input`).

    Attributes
    ----------
    nchord : int
        Chordwise vortices per strip of the wing.
    nspan_wing, nspan_fin, nspan_htail : int
        Spanwise strips per wing half, on the fin, per horizontal-tail half.
    nchord_tail : int
        Chordwise vortices per strip of the fin (and of the horizontal tail
        unless ``nchord_htail`` is given).
    nchord_htail : int
        Chordwise vortices per strip of the horizontal tail.
    """

    nchord: int = 6
    nspan_wing: int = 20
    nspan_fin: int = 8
    nspan_htail: int = 10
    nchord_tail: int = 8
    nchord_htail: int = 6

    def kwargs(self) -> dict:
        return {"nchord": self.nchord, "nspan_wing": self.nspan_wing,
                "nspan_fin": self.nspan_fin, "nspan_htail": self.nspan_htail,
                "nchord_tail": self.nchord_tail, "nchord_htail": self.nchord_htail}


#: The lattice every design is run at (the convergence study in ``FIN.md``).
LATTICE = AvlLattice()


def _run_avl(design: Design, geom: Geometry, ref_ft: tuple[float, float, float],
             cl_trim: float, lattice: AvlLattice = LATTICE) -> dict:
    OVLSolver = _ovl_solver_class()
    mach, _, _ = _flight_condition()
    inp = avl_input(design, geom, ref_ft, mach, **lattice.kwargs())
    out: dict = {"mach": mach}
    with _AVL_LOCK, _quiet_stdout():
        with _avl_import_guard():
            try:
                solver = OVLSolver(input_dict=inp)
            except Exception as exc:
                raise AeroError(f"AVL could not load the geometry: {exc}") from exc
        names = solver.get_control_names()
        if tuple(names) != CONTROL_NAMES:
            raise AeroError(f"unexpected AVL control order {names}")

        def set_all_controls(**vals: float) -> None:
            for c in CONTROL_NAMES:
                solver.set_constraint(c, c, float(vals.get(c, 0.0)))

        # 1. alpha sweep, controls neutral: five runs give the whole sweep exactly
        set_all_controls()

        def sweep(alphas_deg) -> np.ndarray:
            rows = []
            for a in alphas_deg:
                solver.set_constraint("alpha", "alpha", float(a))
                solver.execute_run()
                f = solver.get_total_forces()
                rows.append([_finite(k, f[k]) for k in ("CL", "CDi", "Cm")])
            return np.array(rows)

        out["cl_lin"], out["cdi"], out["cm"] = alpha_sweep(sweep)

        # 2. trim: alpha -> CL, elevator -> Cm = 0
        solver.set_constraint("alpha", "CL", float(cl_trim))
        solver.set_constraint("elevator", "Cm", 0.0)
        solver.execute_run()
        f = solver.get_total_forces()
        if abs(f["CL"] - cl_trim) > 1e-3 or abs(f["Cm"]) > 1e-3:
            raise AeroError(f"AVL trim did not converge: CL={f['CL']}, Cm={f['Cm']}")
        out["alpha_trim"] = _finite("alpha", solver.get_variable("alpha"))
        out["de_trim"] = _finite("elevator", solver.get_control_deflection("elevator"))
        out["trim_forces"] = dict(f)
        out["stab"] = {k: _finite(k, v) for k, v in solver.get_stab_derivs().items()}
        out["ctrl"] = {k: _finite(k, v) for k, v in solver.get_control_stab_derivs().items()}

        # 3. flap secant at fixed alpha and elevator, from the trimmed state: the
        # trim run's forces are the flap-up end. A run at the trimmed alpha and
        # elevator gave the same forces to the last bit on 22 of the 23 Table 1
        # designs (on wing_span_ft-low cm_df moved by 4e-17, 1.5e-15 relative;
        # the JSBSim files stayed byte-identical on all 23), so it is not repeated
        solver.set_constraint("alpha", "alpha", out["alpha_trim"])
        solver.set_constraint("elevator", "elevator", out["de_trim"])
        f0 = dict(f)
        solver.set_constraint("flap", "flap", FLAP_SECANT_DEG)
        solver.execute_run()
        f1 = dict(solver.get_total_forces())
        out["flap_secant"] = (f0, f1)
        del solver

        # 4. the same condition without the fin, to isolate the fin's share,
        # and 5. without the fuselage body, to isolate AVL's slender-body moment
        for tag, kw in (("nofin", {"with_fin": False}), ("nobody", {"with_fuselage": False})):
            with _avl_import_guard():
                try:
                    part = OVLSolver(input_dict=avl_input(design, geom, ref_ft, mach,
                                                          **lattice.kwargs(), **kw))
                except Exception as exc:
                    raise AeroError(f"AVL could not load the {tag} geometry: {exc}") from exc
            for c in CONTROL_NAMES:
                part.set_constraint(c, c, 0.0)
            part.set_constraint("alpha", "alpha", out["alpha_trim"])
            part.set_constraint("elevator", "elevator", out["de_trim"])
            part.execute_run()
            out[f"stab_{tag}"] = {k: _finite(k, v) for k, v in part.get_stab_derivs().items()}
            out[f"ctrl_{tag}"] = {k: _finite(k, v)
                                  for k, v in part.get_control_stab_derivs().items()}
            del part
    return out


#: The angles of attack AVL is run at; :func:`alpha_sweep` gives every ALPHA_DEG from them.
SWEEP_RUN_ALPHA_DEG: tuple[float, ...] = (-10.0, -2.0, 6.0, 14.0, 20.0)
#: Largest misfit of the fifth run (relative to the largest value) that
#: :func:`alpha_sweep` accepts before running AVL at every angle instead.
SWEEP_FIT_RTOL = 1e-9


def _trig_basis(alpha_deg, degree: int) -> np.ndarray:
    """Columns cos^(n-k) sin^k of alpha, k = 0..n: a homogeneous trigonometric basis."""
    a = np.radians(np.asarray(alpha_deg, dtype=float))
    c, s = np.cos(a), np.sin(a)
    return np.stack([c ** (degree - k) * s ** k for k in range(degree + 1)], axis=1)


def alpha_sweep(run, alpha_deg=ALPHA_DEG):
    """CL, CDi and Cm at every ``alpha_deg`` from AVL runs at :data:`SWEEP_RUN_ALPHA_DEG`.

    AVL's vortex strengths are linear in the freestream direction, ``Gamma =
    Gamma_u cos(alpha) + Gamma_w sin(alpha)`` at zero sideslip, rates and
    deflections, and its forces are quadratic in the total velocity and the
    strengths ([AVL]_ theory notes, Kutta-Joukowski). So the body-axis moment Cm
    is a quadratic form in ``(cos, sin)`` and the stability-axis CL and the
    Trefftz-plane CDi, one more rotation through alpha, cubic forms. The
    sweep is fitted exactly through those forms: four runs fix a cubic,
    three a quadratic, and the fifth run checks them. If any misfit exceeds
    :data:`SWEEP_FIT_RTOL` (a geometry or AVL version where the forms do not
    hold), AVL is run at every angle instead. This is no approximation: on the
    baseline the sweep agrees with direct runs to 1e-15 (tests/kingair/test_avl_sweep.py).

    Parameters
    ----------
    run : callable
        ``run(alphas_deg) -> ndarray (n, 3)``: AVL's CL, CDi, Cm at each angle.
    alpha_deg : sequence of float, optional
        The angles wanted.

    Returns
    -------
    cl, cdi, cm : ndarray
        At each of ``alpha_deg``.
    """
    runs = run(SWEEP_RUN_ALPHA_DEG)
    out, worst = [], 0.0
    for j, degree in enumerate((3, 3, 2)):
        basis = _trig_basis(SWEEP_RUN_ALPHA_DEG, degree)
        coef, *_ = np.linalg.lstsq(basis, runs[:, j], rcond=None)
        scale = max(float(np.max(np.abs(runs[:, j]))), 1e-12)
        worst = max(worst, float(np.max(np.abs(basis @ coef - runs[:, j]))) / scale)
        out.append(_trig_basis(alpha_deg, degree) @ coef)
    if worst > SWEEP_FIT_RTOL:
        direct = run(alpha_deg)
        return direct[:, 0], direct[:, 1], direct[:, 2]
    return out[0], out[1], out[2]


def _ref_point_ft(design: Design, mass: MassProperties | None
                  ) -> tuple[tuple[float, float, float], float]:
    """Gross c.g. (ft) and gross weight (lb) of the scenario start."""
    m = mass if mass is not None else mass_properties(design)
    gp = gross_properties(m)
    return (gp.cg_x_in / 12.0, 0.0, gp.cg_z_in / 12.0), gp.weight_lb


@functools.lru_cache(maxsize=64)
def _aero_cached(design: Design, mass: MassProperties | None) -> AeroAnalysis:
    d = design
    g = geometry(d)
    ref, weight_lb = _ref_point_ft(d, mass)
    cl_trim = trim_cl(d, weight_lb)
    r = _run_avl(d, g, ref, cl_trim)
    st, ct, corrections = _corrected_stab(d, g, r)
    per_rad = 180.0 / math.pi

    def ctrl(func: str, control: str) -> float:
        return ct[f"d{func}/d{control}"] * per_rad

    cd0, breakdown = parasite_drag(d, g)
    alpha = np.array(ALPHA_DEG)
    cl_alpha = st["dCL/dalpha"]
    cl_max = cl_max_clean(d, g, weight_lb)
    cl, dcd_stall = _stall_polar(alpha, r["cl_lin"], cl_max, cl_alpha * _RAD)
    cl_prof = np.clip(cl, -cl_max, cl_max)
    cd = cd0 + r["cdi"] + K_PROFILE * (cl_prof - CL_MIN_DRAG) ** 2 + dcd_stall
    # induced drag after the stall follows the reduced lift (CDi ~ CL^2)
    lin = r["cl_lin"]
    safe = np.where(np.abs(lin) > 1e-9, lin, 1.0)
    ratio = np.where(np.abs(lin) > 1e-9, (cl / safe) ** 2, 1.0)
    cd = cd - r["cdi"] * (1.0 - np.minimum(ratio, 1.0))

    f0, f1 = r["flap_secant"]
    dfl = FLAP_SECANT_DEG * _RAD
    # Raymer eq. 12.61 profile-drag increment over the flapped (exposed) wing area
    y0 = 0.5 * d.fuselage_width_ft
    y1 = d.flap_span_frac * 0.5 * d.wing_span_ft
    s_flapped = 2.0 * (y1 - y0) * 0.5 * (g.wing_chord_ft(y0) + g.wing_chord_ft(y1))
    dcd0_flap = F_FLAP_SLOTTED * d.flap_chord_frac * (s_flapped / d.wing_area_ft2) * max(
        FLAP_SECANT_DEG - 10.0, 0.0
    )
    cd_df = (f1["CD"] - f0["CD"] + dcd0_flap) / dfl

    data = AeroData(
        wing_area_ft2=d.wing_area_ft2,
        wing_span_ft=d.wing_span_ft,
        mac_ft=g.wing.mac_ft,
        aero_ref_x_in=12.0 * ref[0],
        aero_ref_y_in=12.0 * ref[1],
        aero_ref_z_in=12.0 * ref[2],
        alpha_deg=tuple(float(a) for a in alpha),
        cl=tuple(float(v) for v in cl),
        cd=tuple(float(v) for v in cd),
        cm=tuple(float(v) for v in r["cm"]),
        cd0=cd0,
        cd_feathered_prop_nacelle=_feathered_drag(d, g),
        cl_de=ctrl("CL", "elevator"),
        cd_de=abs(ctrl("CD", "elevator")),
        cm_de=ctrl("Cm", "elevator"),
        cl_df=(f1["CL"] - f0["CL"]) / dfl,
        cd_df=cd_df,
        cm_df=(f1["Cm"] - f0["Cm"]) / dfl,
        cy_beta=st["dCY/dbeta"],
        cl_beta=st["dCl'/dbeta"],
        cn_beta=st["dCn'/dbeta"],
        cl_p=st["dCl'/dp'"],
        cy_p=st["dCY/dp'"],
        cn_p=st["dCn'/dp'"],
        cl_r=st["dCl'/dr'"],
        cn_r=st["dCn'/dr'"],
        cy_r=st["dCY/dr'"],
        cm_q=st["dCm/dq'"],
        cl_q_rate=st["dCL/dq'"],
        cm_alpha=st["dCm/dalpha"],
        cl_alpha=cl_alpha,
        cl_da=ctrl("Cl'", "aileron"),
        cn_da=ctrl("Cn'", "aileron"),
        cy_da=ctrl("CY", "aileron"),
        cl_dr=ctrl("Cl'", "rudder"),
        cn_dr=ctrl("Cn'", "rudder"),
        cy_dr=ctrl("CY", "rudder"),
        max_deflection_deg=MAX_DEFLECTION_DEG,
        rudder_effectiveness=_rudder_table(d),
        cy_fin_beta=corrections.fin_cy_beta_per_rad,
        cd_fin_per_cy_fin2=fin_induced_drag_factor(d, g, corrections.fin_effective_aspect_ratio),
        cd_crossflow_per_sin3_beta=body_crossflow_drag(d),
    )
    return AeroAnalysis(
        data=data,
        trim_cl=cl_trim,
        alpha_trim_deg=r["alpha_trim"],
        elevator_trim_deg=r["de_trim"],
        cl_max=cl_max,
        static_margin=st["static margin"],
        neutral_point_x_ft=st["neutral point"],
        cd0_breakdown=breakdown,
        mach=r["mach"],
        span_efficiency=float(r["trim_forces"]["e"]),
        lateral=corrections,
    )


def aero_analysis(design: Design, mass: MassProperties | None = None) -> AeroAnalysis:
    """Run the aerodynamics of ``design`` and return data plus diagnostics.

    Parameters
    ----------
    design : Design
    mass : MassProperties, optional
        Gives the moment reference point (the gross c.g. at the start of the
        scenario); ``mass_properties(design)`` if omitted.

    Returns
    -------
    AeroAnalysis

    Raises
    ------
    AeroError
        If AVL cannot load the geometry, fails to trim or returns non-finite
        values.

    Notes
    -----
    Results are cached per (design, mass) in the process (both are frozen
    and hashable), so repeated calls are free. AVL runs are serialised by a
    lock (optvl's Fortran state is per instance, but its loader is not
    thread-safe). The Fortran layer's console output is silenced by pointing
    file descriptor 1 at /dev/null for the duration of a run (about 1 s), which
    also silences other threads' stdout meanwhile.
    """
    if not isinstance(design, Design):
        raise AeroError(f"expected a Design, got {type(design)!r}")
    if mass is not None and not isinstance(mass, MassProperties):
        raise AeroError(f"expected MassProperties or None, got {type(mass)!r}")
    return _aero_cached(design, mass)


def aero_data(design: Design, mass: MassProperties | None = None) -> AeroData:
    """Aerodynamic hand-over data of ``design`` (AVL + parasite build-up + stall).

    See the module docstring for the flight condition, the drag build-up,
    the stall model and the sign conventions [Agte2010]_ [AVL]_ [Raymer]_.

    Parameters
    ----------
    design : Design
    mass : MassProperties, optional
        Moment reference (gross c.g.); ``mass_properties(design)`` if omitted.

    Returns
    -------
    AeroData

    Raises
    ------
    AeroError

    Examples
    --------
    >>> from behavior.kingair.design import Design
    >>> a = aero_data(Design.baseline())
    >>> a.cl_da > 0 and a.cn_dr < 0 and a.cm_alpha < 0
    True
    """
    return aero_analysis(design, mass).data
