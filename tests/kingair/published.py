"""Published King Air 200 figures the tests compare with, and the tolerance of each
(issue 17, item 6).

Every figure is from ``shared/brief/kingair-data.md`` (its source named beside it).
Every tolerance is either the source's own uncertainty or a documented model-form error,
with the reason written here; none compares a quantity with a number it was calibrated to
(the empty weight is calibrated to the published figure by one constant residual of
``weights.py``, so only the *uncalibrated* build-up is compared with it).
"""

from __future__ import annotations

#: Empty weight, lb: the range of NASA SP-468 and aeropedia.
EMPTY_WEIGHT_LB = (7315.0, 7650.0)

#: Model-form error of the raw Raymer general-aviation weight build-up (Raymer,
#: Aircraft Design, 15.3.3), which is used as written, without fitting. The equations
#: are statistical fits over general aviation types, and kingair-data.md notes that two
#: public implementations disagree in details; the build-up may miss the published range
#: by this fraction (the residual that weights.py then adds is this miss).
RAYMER_BUILD_UP_ERROR = 0.10

#: Inertias at 12,500 lb, slug ft^2 (roll, pitch, yaw): Raymer's radii-of-gyration
#: estimate with a Beech 99's radii (kingair-data.md).
RADII_OF_GYRATION_INERTIAS = (24300.0, 22200.0, 45700.0)
#: The generic (Aeromatic) King Air 350 JSBSim model's inertias at 15,000 lb, the
#: second public estimate (kingair-data.md), and its weight.
KA350_INERTIAS, KA350_WEIGHT_LB = (26392.0, 20469.0, 46381.0), 15000.0


def inertia_estimate_spread() -> float:
    """The uncertainty of the inertia estimates: how far the two public estimates
    (radii of gyration; the King Air 350 model scaled by weight to 12,500 lb, I ∝ W at
    equal radii) differ on any axis, relative to the radii-of-gyration estimate
    (0.23, on pitch)."""
    scaled = [i * 12500.0 / KA350_WEIGHT_LB for i in KA350_INERTIAS]
    return max(abs(a - b) / a for a, b in zip(RADII_OF_GYRATION_INERTIAS, scaled))


#: Documented model-form error of Ixx (behavior/kingair/VALIDATION.md): the component
#: build-up places the fuel, nacelles and engines at their stations far out on the wing,
#: where the radii of gyration of a Beech 99 (fuel and engines further in) do not; Ixx may
#: exceed the radii-of-gyration estimate by this fraction.
IXX_BUILD_UP_EXCESS = 0.30

#: Stability derivatives of the two similar twins, per rad, stability axes
#: (kingair-data.md: Beech 99, Roskam App. B, cruise; Cessna 310, JSBSim c310.xml).
TWIN_DERIVATIVES = {
    "cl_alpha": (5.48,), "cm_alpha": (-1.89, -1.8), "cm_q": (-34.0, -26.3),
    "cm_de": (-2.0,), "cy_beta": (-0.59, -0.698), "cl_beta": (-0.130, -0.089),
    "cl_p": (-0.50, -0.551), "cl_r": (0.14,), "cn_beta": (0.08, 0.144),
    "cn_r": (-0.197, -0.150), "cl_da": (0.156, 0.172), "cn_dr": (-0.076, -0.115),
}


def twin_spread() -> float:
    """The largest factor by which the two similar twins differ on one derivative
    (Cn_beta: 0.144 / 0.08 = 1.8): the type-to-type spread of these derivatives, so a
    third similar type is expected within that factor of the pair's range."""
    return max(max(abs(v) for v in p) / min(abs(v) for v in p)
               for p in TWIN_DERIVATIVES.values() if len(p) == 2)


def twin_band(field: str) -> tuple[float, float]:
    """The range of the twins' values of ``field`` widened by :func:`twin_spread`."""
    refs, k = TWIN_DERIVATIVES[field], twin_spread()
    lo, hi = min(refs), max(refs)
    return (lo * k, hi / k) if lo < 0 else (lo / k, hi * k)


#: Initial climb, two engines, sea level, 12,500 lb: ft/min (aeropedia).
SEA_LEVEL_CLIMB_FT_MIN = 2520.0
#: Model-form error of the flown climb rate: the parasite-drag build-up and the
#: propeller map (blade-element with Viterna post-stall data) are the two estimated
#: inputs of excess power; 10 % of the climb rate (VALIDATION.md states the same band).
CLIMB_MODEL_FORM_ERROR = 0.10

#: Climb to 5,000 ft at 145 KIAS, two engines: about 2,000 ft/min, an average at climb
#: power (SKYbrary BE20), so a lower bound of the full-power climb there.
CLIMB_TO_5000_FT_MIN = 2000.0

#: What the climbing turn's 15 deg bank costs in Ps at 5,000 ft and 140 KCAS: the
#: induced drag grows by 1/cos^2(15 deg) - 1 = 7 %; with CL = W / (q S) = 0.62 and
#: e = 0.8, A = 9.8 (kingair-data.md) the induced drag is about 315 lb, so 7 % of it at
#: 254 ft/s true speed is about 27 ft/min at 12,500 lb. Allowed: 100 ft/min.
BANK_PS_COST_FT_MIN = 100.0

#: Single-engine climb at sea level: about 740 ft/min, "unverified" in kingair-data.md
#: (a commonly quoted figure whose primary source was not read).
ONE_ENGINE_CLIMB_FT_MIN = 740.0
#: The uncertainty given to an unverified figure: 30 % (the band VALIDATION.md uses).
UNVERIFIED_FIGURE_TOLERANCE = 0.30
#: Ps the one-engine climbing turn loses against the sea-level wings-level figure: at
#: 5,000 ft the power required is 7.7 % higher at the same calibrated speed (about
#: 30 hp, 80 ft/min), and the bank and the rudder holding zero sideslip add drag
#: (about as much again); allowed: 200 ft/min.
ONE_ENGINE_TURN_COST_FT_MIN = 200.0
