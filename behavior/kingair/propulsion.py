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
  any data set and not adjusted afterwards: blade elements with Prandtl's
  tip loss [Glauert1935]_ [McCormick]_, solved by bracketing one residual in
  the inflow angle [Ning2014]_, Buhl's relation in the windmill states
  [Buhl2005]_. The one residual model is the blade section
  (:func:`_section_coefficients`): a linear lift curve and a quadratic drag
  polar up to ``cl_max = 1.3`` [Abbott1959]_, the Viterna-Corrigan
  post-stall extrapolation beyond [Viterna1981]_, with the rotational
  stall delay of Chaviaropoulos and Hansen [Chaviaropoulos2000]_ on the
  stalled lift of the rotating blade (:func:`_rotating_section_coefficients`,
  the constants as published); the same section for every radius and every
  design.
* Blade geometry (estimates; Hartzell publishes none): chord 0.18 of the tip
  radius at 70 % radius (activity factor about 126), narrowing to 75 % of
  that at the tip and 31 % at the root; helical twist for ``J = 1.0``. The
  chord is sized, as propellers are, for the cruise: at 289 KTAS and
  15,000 ft, or 270 KTAS and 25,000 ft, the outer blade (0.7 radius to the
  tip) then works at ``cl`` 0.4-0.55, about the usual design lift
  coefficient of propeller sections (0.5 is the base value of the Hamilton
  Standard charts, whose integrated design lift coefficients span 0.3-0.8
  [Worobel1971]_), and at 0.6-0.75 in the full-power climb (140 KCAS,
  5,000 ft), 5-7 deg below stall. The first version's unsourced 0.14
  (activity factor 98) put the climb blade at ``cl`` 0.9-1.0, 4 deg from
  stall, so that below about 95 KCAS at full power the governor could absorb
  850 shp only past blade stall, on the deep-stall branch (1,195 lb at
  60 KCAS and 5,000 ft; 2,160 lb with this chord). The twist is that of
  Betz's minimum-loss propeller [Glauert1935]_ for the climb: its blade
  follows the helix of the wake, ``tan(phi) = (J/(pi x)) (1 + zeta/2)``, and
  the climb's ``J = 0.93`` with the displacement velocity ``zeta`` of its
  thrust (about 0.19, twice the actuator-disc inflow) gives 1.0; designing
  it for the take-off (``J`` 0.6-0.8) instead changes the full-power thrust
  by under 3 % from static to 160 KCAS.
* At full power the governed blade angle is 25-35 deg from static to
  160 KCAS at sea level and 5,000 ft, far above the 10 deg fine-pitch stop,
  so the governor holds 2,000 rpm and absorbs the full 850 shp at every
  speed (tests/kingair/test_propulsion.py). Only at idle below about
  80 KCAS (taxi, flare, landing roll: ``C_P`` at 10 deg is 0.01-0.03 for
  ``J`` up to 0.5, idle needs about 0.01) does the blade reach the stop;
  there the propeller absorbs more than the engine gives, so its rpm falls
  below the governed value, as JSBSim's governor models it (pitch clamped
  at ``minpitch``).
* Static thrust, for reference against momentum theory (ideal actuator disc
  ``T = (2 rho A P^2)^(1/3)``, 3,800 lb at sea level and 3,620 lb at
  5,000 ft for 850 shp on 98.5 in): 2,480 lb at sea level and 1,970 lb at
  5,000 ft, figures of merit 0.53 and 0.40. The static blade runs past
  stall: its sections from 0.5 to 0.9 radius are 5-17 deg beyond the 2-D
  stall angle at sea level, and 8-22 deg out to the tip at 5,000 ft, where
  the flat-rated power is a 16 % higher power coefficient; so the thrust
  first rises a little with speed, as the inflow unloads the blade, to a
  maximum at 20 KCAS (sea level, 4 % above static) or 40 KCAS (5,000 ft,
  13 %), and falls from there as ``eta P / V``. Propellers stalled at rest
  do this [Hepperle]_; the static figure is the least certain number of the
  map.
* Not modelled: compressibility of the blade sections (helical tip Mach
  about 0.8 in the climb; an estimate with Korn's drag-divergence Mach
  number and Lock's fourth-power drag rise [Mason1990]_ for a 6 % tip
  section puts the
  cost at 1-1.5 % of efficiency at 5,000 ft, under 1 % at sea level),
  the Mach number's effect on ``cl_max`` (higher inboard, lower at the tip
  than the one value), rotational effects on drag and on negative stall,
  spinner and nacelle blockage.
* Engine failure: the engine file's ``EnginePowerVC`` function multiplies the
  power by ``fcs/kingair/engine-power-factor[n]`` (1 running, 0 failed), so
  the flight control system can cut an engine without Python work; it also
  drives the blades to ``maxpitch`` itself, in manual pitch, at 1/300 of the
  remaining way per 1/120 s at any rate (FGPropeller's own feathering moves
  1/300 per *step*: 2.5 s at 120 Hz but 5 s at 60 Hz;
  :func:`behavior.kingair.fcs._feathering_xml`).

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
.. [JSBSim] J. S. Berndt et al., "JSBSim Reference Manual", jsbsim.org;
   classes FGTurboProp and FGPropeller.
.. [McCormick] B. W. McCormick, "Aerodynamics, Aeronautics, and Flight
   Mechanics", Wiley (blade-element momentum theory, Prandtl tip loss).
.. [Glauert1935] H. Glauert, "Airplane Propellers", in W. F. Durand (ed.),
   "Aerodynamic Theory", vol. IV, div. L, Springer, 1935 (blade-element and
   momentum theory of the propeller; Prandtl's tip-loss factor).
.. [Ning2014] S. A. Ning, "A simple solution method for the blade element
   momentum equations with guaranteed convergence", Wind Energy 17 (9),
   1327-1345, 2014.
.. [Buhl2005] M. L. Buhl, "A New Empirical Relationship between Thrust
   Coefficient and Induction Factor for the Turbulent Windmill State",
   NREL/TP-500-36834, 2005.
.. [Viterna1981] L. A. Viterna, R. D. Corrigan, "Fixed pitch rotor
   performance of large horizontal axis wind turbines", DOE/NASA Workshop on
   Large Horizontal Axis Wind Turbines, NASA CP-2230, 1981.
.. [Abbott1959] I. H. Abbott, A. E. von Doenhoff, "Theory of Wing
   Sections", Dover, 1959 (section data, Appendix IV).
.. [Mason1990] W. H. Mason, "Analytic Models for Technology Integration in
   Aircraft Design", AIAA 90-3262, 1990 (Korn's equation, drag rise).
.. [Chaviaropoulos2000] P. K. Chaviaropoulos, M. O. L. Hansen, "Investigating
   three-dimensional and rotational effects on wind turbine blades by means
   of a quasi-3D Navier-Stokes solver", Journal of Fluids Engineering 122 (2),
   330-336, 2000.
.. [Himmelskamp1947] H. Himmelskamp, "Profile investigations on a rotating
   airscrew", MAP Völkenrode Reports and Translations 832, 1947 (Göttingen
   dissertation, 1945: lift coefficients far above the 2-D maximum on the
   inner sections of a rotating propeller blade).
.. [Worobel1971] R. Worobel, M. G. Mayo, "Advanced General Aviation
   Propeller Study", NASA CR-114399, 1971 (the Hamilton Standard
   generalized propeller charts: activity factors 80-200, integrated design
   lift coefficients 0.3-0.8).
.. [Hepperle] M. Hepperle, "Static Thrust of Propellers", mh-aerotools.de
   (propellers at rest partly separated; static thrust as low as half the
   momentum-theory value).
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
        Blade chord at 70 % radius over tip radius (blade-element input; an
        estimate sized for the cruise lift coefficient, see the module notes).
    design_advance_ratio : float
        Advance ratio of the helical twist distribution (Betz's climb
        propeller, see the module notes).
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
    chord_over_radius: float = 0.18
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

_ADVANCE_RATIOS = np.round(np.concatenate([np.arange(0.0, 1.6001, 0.05),
                                           np.arange(1.7, 3.0001, 0.1)]), 2)
"""Rows of the coefficient tables: advance ratio ``J = V/(nD)``; 0.05 apart
through the flight range (take-off to cruise, J = 0.5-1.6), 0.1 beyond."""

_PITCHES_DEG = np.concatenate([np.arange(10.0, 50.5, 1.0), np.arange(52.0, 70.5, 2.0),
                               np.arange(73.0, 88.5, 3.0)])
"""Columns of the coefficient tables: blade angle at 75 % radius [deg]. 1 deg
apart where the governor works (JSBSim interpolates linearly, and coarser
columns would cut the top off the C_P curve near blade stall), coarser on
the way to the feather stop."""

# Blade-section aerodynamics: the BEM's one residual model, the same for every
# design and every radius (the propeller does not change between designs).
_LIFT_SLOPE_PER_RAD = 0.9 * 2.0 * np.pi
"""Section lift-curve slope: thin-airfoil 2 pi times 0.9 for thickness and
boundary layer (measured slopes of 10-12 % sections are about 0.1 per deg;
Abbott & von Doenhoff [Abbott1959]_, Appendix IV)."""
_ZERO_LIFT_ALPHA_RAD = np.radians(-2.0)
"""Zero-lift angle of a cambered propeller section of design lift about 0.2."""
_CL_MAX = 1.3
"""Section maximum lift coefficient, both signs about the zero-lift angle.
Cambered 10-12 % sections reach about 1.5 at the blade Reynolds numbers
(1-3 million) at low Mach number [Abbott1959]_; at the propeller's
helical Mach numbers (0.5 at half radius to 0.8 at the tip in the climb)
the maximum lift of such sections is lower, so one value of 1.3 stands for
the whole blade. Kept from the first version of this model, not tuned."""
_CD_MIN = 0.010
_CD_LIFT_FACTOR = 0.012
_CL_MIN_DRAG = 0.3
"""Attached-flow section drag ``cd = 0.010 + 0.012 (cl - 0.3)^2``: turbulent
skin friction and pressure drag of a 10-12 % section at Reynolds numbers of
a few million [Abbott1959]_."""
_HUB_FRAC = 0.2
"""Blade root (spinner) radius over tip radius; the blade is integrated from
here to the tip."""


def _viterna_cd_max(aspect_ratio: float) -> float:
    """Drag coefficient of a blade section at 90 deg, Viterna & Corrigan [Viterna1981]_.

    ``cd_max = 1.11 + 0.018 AR`` with the blade aspect ratio ``AR`` (tip
    radius over mean chord) capped at 50.
    """
    return 1.11 + 0.018 * min(aspect_ratio, 50.0)


def _section_coefficients(alpha_rad, cd_max):
    """Lift and drag coefficients of a blade section at any angle of attack.

    Attached flow (between the stall angles ``alpha_0 +- cl_max/a``):
    ``cl = a (alpha - alpha_0)``, ``cd = cd_min + k (cl - cl_md)^2`` (the
    constants above). Beyond stall, up to 90 deg, the Viterna-Corrigan
    extrapolation [Viterna1981]_, continuous in cl and cd at the stall angle::

        cl = A1 sin(2 alpha) + A2 cos^2(alpha) / sin(alpha)
        cd = B1 sin^2(alpha) + B2 cos(alpha)

        A1 = cd_max / 2,   B1 = cd_max
        A2 = (cl_s - cd_max sin(a_s) cos(a_s)) sin(a_s) / cos^2(a_s)
        B2 = (cd_s - cd_max sin^2(a_s)) / cos(a_s)

    so past stall the lift falls and the drag rises towards the flat plate's
    ``cl = 0``, ``cd = cd_max`` at 90 deg. Between 90 and 180 deg (flow from
    the trailing edge, e.g. inboard stations of a feathered blade at rest)
    the section is a flat plate, ``cl = A1 sin(2 alpha)``,
    ``cd = cd_max sin^2(alpha) + cd_min cos^2(alpha)``. Negative angles use
    the same construction about the negative stall angle (cl odd, cd even).

    Parameters
    ----------
    alpha_rad : array_like
        Angle of attack [rad], any value (wrapped to [-pi, pi)).
    cd_max : float
        Drag coefficient at 90 deg (:func:`_viterna_cd_max`).

    Returns
    -------
    cl, cd : ndarray
        Section lift and drag coefficients.
    """
    alpha = np.mod(np.asarray(alpha_rad, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    side = np.where(alpha >= 0.0, 1.0, -1.0)
    mag = np.abs(alpha)
    # stall on this side: |alpha_s| and the drag there (cl = +-cl_max)
    a_s = np.abs(_ZERO_LIFT_ALPHA_RAD + side * _CL_MAX / _LIFT_SLOPE_PER_RAD)
    cd_s = _CD_MIN + _CD_LIFT_FACTOR * (side * _CL_MAX - _CL_MIN_DRAG) ** 2
    sin_s, cos_s = np.sin(a_s), np.cos(a_s)
    a1 = 0.5 * cd_max
    a2 = (_CL_MAX - cd_max * sin_s * cos_s) * sin_s / cos_s**2
    b2 = (cd_s - cd_max * sin_s**2) / cos_s
    sin_a, cos_a = np.sin(mag), np.cos(mag)
    cl_attached = _LIFT_SLOPE_PER_RAD * (alpha - _ZERO_LIFT_ALPHA_RAD)
    cd_attached = _CD_MIN + _CD_LIFT_FACTOR * (cl_attached - _CL_MIN_DRAG) ** 2
    cl_viterna = a1 * np.sin(2.0 * mag) + a2 * cos_a**2 / np.maximum(sin_a, 1e-12)
    cd_viterna = cd_max * sin_a**2 + b2 * cos_a
    cl_plate = a1 * np.sin(2.0 * mag)
    cd_plate = cd_max * sin_a**2 + _CD_MIN * cos_a**2
    attached = mag <= a_s
    reversed_flow = mag > 0.5 * np.pi
    cl = np.where(attached, cl_attached,
                  side * np.where(reversed_flow, cl_plate, cl_viterna))
    cd = np.where(attached, cd_attached, np.where(reversed_flow, cd_plate, cd_viterna))
    return cl, cd


_ROTATION_A = 2.2
_ROTATION_H = 1.3
_ROTATION_N = 4
"""Constants of Chaviaropoulos and Hansen's rotational lift correction
``f = a (c/r)^h cos^n(theta)`` as published [Chaviaropoulos2000]_
(fitted there to quasi-3D Navier-Stokes solutions of rotating blade
sections; not adjusted here)."""


def _rotational_lift_factor(blade_angle_rad, chord_over_r):
    """Fraction of the stalled lift deficit a rotating blade recovers [Chaviaropoulos2000]_.

    ``f = 2.2 (c/r)^1.3 cos^4(theta)``: the local chord over the local
    radius ``c/r`` measures how strongly the Coriolis and centrifugal forces
    on the separated boundary layer (pumped outwards, pushed towards the
    trailing edge) delay the separation, the effect Himmelskamp measured on
    a rotating propeller [Himmelskamp1947]_; ``theta`` is the angle between
    the chord and the plane of rotation (the local twist of a wind-turbine
    blade at zero pitch, the local blade angle ``beta`` of a propeller). The
    ``cos^4`` takes the correction away where the blade is turned towards
    the axis: for a thrusting element the blade angle is at least the angle
    of attack (``beta = alpha + phi``, ``phi >= 0``), so near 90 deg, and on a
    feathered blade, there is nothing left to correct, and no cut-off angle
    has to be chosen.

    Parameters
    ----------
    blade_angle_rad : array_like
        Local blade angle from the plane of rotation [rad].
    chord_over_r : array_like
        Local chord over local radius.

    Returns
    -------
    ndarray
        ``f`` (0 on a blade at 90 deg).
    """
    return (_ROTATION_A * np.asarray(chord_over_r, dtype=float) ** _ROTATION_H
            * np.cos(np.asarray(blade_angle_rad, dtype=float)) ** _ROTATION_N)


def _rotating_section_coefficients(alpha_rad, cd_max, blade_angle_rad, chord_over_r):
    """Blade-section coefficients on the rotating blade: 2-D section plus stall delay.

    Past the positive stall angle (up to 90 deg) the lift is moved towards
    the attached-flow line by the fraction ``f`` of
    :func:`_rotational_lift_factor` [Chaviaropoulos2000]_::

        cl_3D = cl_2D + f (a (alpha - alpha_0) - cl_2D)

    with the section's own lift slope ``a``, so the lift is continuous at the
    stall angle (the correction is zero there and grows as the 2-D lift
    falls away). Below the stall angle, at negative angles and for reversed
    flow the 2-D section (:func:`_section_coefficients`) is used unchanged;
    so is the drag (the rotating blade's lower drag is not credited, which
    can only lower the thrust for a given power).

    Parameters
    ----------
    alpha_rad : array_like
        Angle of attack [rad].
    cd_max : float
        Drag coefficient at 90 deg (:func:`_viterna_cd_max`).
    blade_angle_rad, chord_over_r : array_like
        As for :func:`_rotational_lift_factor`.

    Returns
    -------
    cl, cd : ndarray
        Section lift and drag coefficients.
    """
    cl, cd = _section_coefficients(alpha_rad, cd_max)
    alpha = np.mod(np.asarray(alpha_rad, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    a_stall = _ZERO_LIFT_ALPHA_RAD + _CL_MAX / _LIFT_SLOPE_PER_RAD
    stalled = (alpha > a_stall) & (alpha <= 0.5 * np.pi)
    cl_attached = _LIFT_SLOPE_PER_RAD * (alpha - _ZERO_LIFT_ALPHA_RAD)
    f = _rotational_lift_factor(blade_angle_rad, chord_over_r)
    return np.where(stalled, cl + f * (cl_attached - cl), cl), cd


def _axial_factor(k, tip):
    """``1/(1 + a)`` from the blade-element axial loading ``k`` [McCormick]_.

    Momentum theory gives ``a/(1 + a) = k``, i.e. ``1/(1 + a) = 1 - k``.
    It fails in the windmill states of a fine blade at high advance ratio,
    where the far-wake velocity ``V (1 + 2a)`` would fall below a fifth of
    the flight speed (``a < -0.4``, ``k < -2/3``); there Buhl's empirical thrust
    relation [Buhl2005]_, tangent to momentum theory at ``a = -0.4``,
    is solved for ``a`` instead (written for a wind turbine's induction
    ``a_w = -a`` and the tip-loss factor ``F``:
    ``4 F (-k)(1 - a_w)^2 = 8/9 + (4F - 40/9) a_w + (50/9 - 4F) a_w^2``).
    """
    fk = tip * np.minimum(-k, 1e6)
    qa = 4.0 * fk - 50.0 / 9.0 + 4.0 * tip
    qb = -8.0 * fk - 4.0 * tip + 40.0 / 9.0
    qc = 4.0 * fk - 8.0 / 9.0
    disc = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
    # the root in [0.4, 1): 2c / (-b + disc) is the stable form of (-b - disc)/(2a)
    with np.errstate(divide="ignore", invalid="ignore"):
        aw = 2.0 * qc / (-qb + disc)
    aw = np.clip(np.nan_to_num(aw, nan=0.4, posinf=0.4, neginf=0.4), 0.4, 0.999)
    return np.where(k >= -2.0 / 3.0, 1.0 - k, 1.0 / (1.0 - aw))


def _blade(prop: PropellerSpec, stations: int):
    """Radial stations of one blade, non-dimensional (D = 1, n = 1 rps).

    Midpoints of ``stations`` equal annuli from ``_HUB_FRAC`` to the tip:
    radius ``r``, annulus width ``dr``, chord (``prop.chord_over_radius`` at
    70 % radius, narrowing parabolically to 75 % of that at the tip and 31 %
    at the root; activity factor ``(10^5/16) int_0.15^1 (c/D) x^3 dx`` about
    126 for the default 0.18) and the helical twist
    ``beta(x) - beta(0.75) = atan(J_d/(pi x)) - atan(J_d/(0.75 pi))``
    (Betz's minimum-loss blade for ``J_d``; the geometry is an estimate,
    see the module notes).
    """
    tip_r = 0.5
    edges = np.linspace(_HUB_FRAC, 1.0, stations + 1)
    x = 0.5 * (edges[1:] + edges[:-1])
    r = x * tip_r
    dr = np.diff(edges) * tip_r
    chord = prop.chord_over_radius * tip_r * (1.0 - 0.25 * ((x - 0.7) / 0.3) ** 2)
    twist = (np.arctan(prop.design_advance_ratio / (np.pi * x))
             - np.arctan(prop.design_advance_ratio / (0.75 * np.pi)))
    return x, r, dr, chord, twist


def _solve_inflow(beta, lam, r, chord, blades, cd_max, *, iterations=40):
    """Inflow angle of every blade element by bracketed bisection [Ning2014]_.

    Blade-element momentum theory with Prandtl's tip loss [McCormick]_,
    propeller convention (axial induction ``a``: velocity ``V(1 + a)`` at the
    disc; swirl ``a'``: ``Omega r (1 - a')``). The inflow angle ``phi``
    satisfies ``tan(phi) = V (1 + a) / (Omega r (1 - a'))``; with
    ``k = sigma' c_n / (4 F sin^2 phi)`` and
    ``k' = sigma' c_t / (4 F sin phi cos phi)`` (local solidity
    ``sigma' = B c / (2 pi r)``, normal and tangential force coefficients
    ``c_n = cl cos phi - cd sin phi``, ``c_t = cl sin phi + cd cos phi``),
    momentum theory gives ``1/(1 + a) = 1 - k`` (:func:`_axial_factor`)
    and ``1/(1 - a') = 1 + k'``, so ``phi`` is the root of the single
    residual

        ``R(phi) = sin(phi) / (1 + a) - lambda cos(phi) / (1 - a')``

    with ``lambda = V / (Omega r)``, which stays finite at ``J = 0``. As Ning
    shows for the wind-turbine form of this residual, bracketing it (here
    between the geometric inflow ``atan(lambda)`` and 90 deg for a thrusting
    element, between 0 and ``atan(lambda)`` for a windmilling one) makes the
    solution certain to converge, where fixed-point iteration on ``a, a'``
    does not in stall. ``k'`` is kept above -1/3 (``a' >= -0.5``): beyond it the swirl
    equation has no meaning. An element with no sign change in either
    bracket (parts of a feathered blade at rest, where flow reverses
    through the disc and momentum theory has nothing to say) keeps the
    geometric inflow, ``a = a' = 0``. The section coefficients are those of
    the rotating blade (:func:`_rotating_section_coefficients`, the stall
    delay taken at the element's blade angle and ``c/r``).

    Parameters
    ----------
    beta : ndarray
        Local blade angle [rad], broadcastable with ``lam``.
    lam : ndarray
        ``V / (Omega r)`` at every element.
    r, chord : ndarray
        Station radius and chord (D = 1).
    blades : int
        Number of blades.
    cd_max : float
        Section drag at 90 deg.
    iterations : int, optional
        Bisection steps (40 halve 90 deg to 1.4e-12 rad).

    Returns
    -------
    phi, cl, cd : ndarray
        Inflow angle [rad] and the section coefficients there.
    speed_ratio : ndarray
        Relative speed at the element over ``Omega r``,
        ``W / (Omega r) = (1 - a') / cos(phi)``.
    """
    tip_r = 0.5
    solidity = blades * chord / (2.0 * np.pi * r)
    shape = np.broadcast_shapes(np.shape(beta), np.shape(lam))
    beta = np.broadcast_to(beta, shape)
    lam = np.broadcast_to(lam, shape)

    def loading(phi):
        """Section coefficients, loadings ``k, k'`` and the residual at ``phi``."""
        cl, cd = _rotating_section_coefficients(beta - phi, cd_max, beta, chord / r)
        sin_p, cos_p = np.sin(phi), np.cos(phi)
        tip = 2.0 / np.pi * np.arccos(np.exp(-0.5 * blades * (tip_r - r) / (r * sin_p)))
        tip = np.maximum(tip, 1e-6)
        k = solidity * (cl * cos_p - cd * sin_p) / (4.0 * tip * sin_p**2)
        kp = np.maximum(solidity * (cl * sin_p + cd * cos_p) / (4.0 * tip * sin_p * cos_p),
                        -1.0 / 3.0)
        return cl, cd, kp, sin_p * _axial_factor(k, tip) - lam * cos_p * (1.0 + kp)

    def residual(phi):
        return loading(phi)[-1]

    eps = 1e-9
    geometric = np.clip(np.arctan(lam), 1e-6, 0.5 * np.pi - 1e-6)
    r_lo = residual(np.full(shape, eps))
    r_mid = residual(geometric)
    r_hi = residual(np.full(shape, 0.5 * np.pi - eps))
    thrusting = np.sign(r_mid) != np.sign(r_hi)
    windmilling = ~thrusting & (np.sign(r_lo) != np.sign(r_mid))
    lo = np.where(thrusting, geometric, eps)
    hi = np.where(thrusting, 0.5 * np.pi - eps, geometric)
    r_at_lo = np.where(thrusting, r_mid, r_lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        r_at_mid = residual(mid)
        same = np.sign(r_at_mid) == np.sign(r_at_lo)
        lo = np.where(same, mid, lo)
        r_at_lo = np.where(same, r_at_mid, r_at_lo)
        hi = np.where(same, hi, mid)
    solved = thrusting | windmilling
    phi = np.where(solved, 0.5 * (lo + hi), geometric)
    cl, cd, kp, _r = loading(phi)
    # relative speed over Omega r: (1 - a') / cos(phi) = 1 / ((1 + k') cos(phi))
    # (V (1 + a) / sin(phi) would be undefined at J = 0)
    speed_ratio = 1.0 / (np.where(solved, 1.0 + kp, 1.0) * np.cos(phi))
    return phi, cl, cd, speed_ratio


def _bem_elements(prop: PropellerSpec, advance_ratio, pitch_deg, stations: int):
    """Solve every blade element at every (J, pitch); arrays (nJ, nP, stations).

    Returns station ``x, r, dr, chord``, local blade angle ``beta`` [rad],
    inflow angle ``phi`` [rad], section ``cl, cd`` and relative speed ``w``
    (D = 1, n = 1 rps).
    """
    x, r, dr, chord, twist = _blade(prop, stations)
    cd_max = _viterna_cd_max(0.5 / (np.sum(chord * dr) / np.sum(dr)))
    omega = 2.0 * np.pi
    jj = np.asarray(advance_ratio, dtype=float)[:, None, None]
    beta = np.radians(np.asarray(pitch_deg, dtype=float))[None, :, None] + twist
    lam = jj / (omega * r)
    phi, cl, cd, speed_ratio = _solve_inflow(beta, lam, r, chord, prop.blades, cd_max)
    return x, r, dr, chord, beta, phi, cl, cd, omega * r * speed_ratio


def propeller_tables(prop: PropellerSpec = HARTZELL_3_BLADE, *, stations: int = 24):
    """Thrust and power coefficients by blade-element momentum theory.

    Each of ``stations`` annuli (20 % radius to the tip, solved at their
    midpoints) is a blade element whose inflow angle satisfies both the
    blade-element forces and the axial and angular momentum balance with
    Prandtl's tip-loss factor [Glauert1935]_ [McCormick]_
    (:func:`_solve_inflow`); the elements are summed to
    ``C_T = T/(rho n^2 D^4)`` and ``C_P = P/(rho n^3 D^5)``. The blade has a
    helical twist for ``prop.design_advance_ratio`` and the pitch is quoted
    at 75 % radius, as JSBSim's FGPropeller expects.

    Nothing is filled or smoothed afterwards. Past blade stall (inboard
    first: with a helical twist the root sections run at the highest angle
    of attack when ``J`` is below the design value) the section lift falls
    and its drag rises (:func:`_section_coefficients`), less steeply on the
    rotating blade (:func:`_rotating_section_coefficients`), so ``C_T``
    falls with pitch and ``C_P`` flattens and may dip before the rising
    drag lifts it again. JSBSim's governor, coming from fine pitch, settles
    on the first, rising branch of ``C_P`` (:func:`governed_pitch_deg`); at
    full power that branch reaches 850 shp at every speed from static to
    160 KCAS at sea level and 5,000 ft, with ``C_P`` still rising at least
    8 deg beyond the governed blade angle (tests/kingair/test_propulsion.py).
    The columns are 1 deg apart up to 50 deg so JSBSim's linear
    interpolation does not cut off the top of that branch.

    Parameters
    ----------
    prop : PropellerSpec
        Propeller geometry.
    stations : int, optional
        Number of radial elements.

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
    >>> i = int(np.argmin(abs(J - 0.9)))   # climb, 140 KCAS at 5,000 ft
    >>> bool(np.all(np.diff(cp[i, pitch <= 35.0]) > 0.0))
    True
    """
    j, pitch, ct, cp = _bem_tables(prop, stations)
    return j.copy(), pitch.copy(), ct.copy(), cp.copy()


@functools.lru_cache(maxsize=8)
def _bem_tables(prop: PropellerSpec, stations: int):
    omega = 2.0 * np.pi
    _x, r, dr, chord, _beta, phi, cl, cd, w = _bem_elements(
        prop, _ADVANCE_RATIOS, _PITCHES_DEG, stations)
    w_sq = w * w
    c_n = cl * np.cos(phi) - cd * np.sin(phi)
    c_t = cl * np.sin(phi) + cd * np.cos(phi)
    thrust = np.sum(0.5 * w_sq * prop.blades * chord * c_n * dr, axis=-1)
    power = omega * np.sum(0.5 * w_sq * prop.blades * chord * c_t * r * dr, axis=-1)
    return _ADVANCE_RATIOS.copy(), _PITCHES_DEG.copy(), thrust, power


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

    JSBSim's constant-speed governor ([JSBSim]_, FGPropeller) moves the
    blade by ``-(rpm_cmd - rpm) dt`` degrees per step: it coarsens the pitch
    while the propeller overspeeds, so coming from the fine-pitch stop
    (where JSBSim starts the blade) it stops at the first, finest blade angle
    at which ``C_P`` reaches the power; that is the root returned here.
    ``C_P`` is not monotonic in pitch beyond blade stall (the lift falls,
    :func:`_section_coefficients`), so the governed state is stable where the
    root lies on the rising branch, which covers full power at every speed
    from static to 160 KCAS at sea level and 5,000 ft
    (tests/kingair/test_propulsion.py). Below about 20 KCAS at sea level
    and 45 KCAS at 5,000 ft that root lies beyond the blade angle of the
    largest thrust (the static blade runs partly stalled, see the module
    notes), but ``C_P`` still rises there, so the governor is stable.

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
        Blade angle at 75 % radius [deg]: the fine-pitch stop if the power
        is absorbed there, the feather stop if it is absorbed nowhere.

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
    if cp_at_j[0] >= cp_req:
        return float(pitch[0])
    above = np.nonzero(cp_at_j >= cp_req)[0]
    if above.size == 0:
        return float(pitch[-1])
    k = int(above[0])
    frac = (cp_req - cp_at_j[k - 1]) / (cp_at_j[k] - cp_at_j[k - 1])
    return float(pitch[k - 1] + frac * (pitch[k] - pitch[k - 1]))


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
