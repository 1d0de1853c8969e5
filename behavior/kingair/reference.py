"""Reference (fallback) mass properties and aerodynamics of the King Air 200.

This dataset is **not** the paper's computed model: it is a hand-assembled
stand-in built only from the public figures in the project's data notes, so
the flight half (JSBSim aircraft writer, flight control system, scenario) can
be built and tested in isolation from the weights and AVL disciplines
[Agte2010]_. It is also the fallback when those disciplines are unavailable.

Sources of every number
-----------------------
* Weight 12,500 lb (maximum take-off weight; NASA SP-468, aeropedia), split
  as 7,700 lb empty (published 7,315-7,650 lb plus equipment), 1,400 lb crew,
  passengers and baggage, 3,400 lb fuel (capacity 544 US gal = 3,645 lb).
* Wing: 303 ft^2, 54 ft span (the design study's baseline), mean chord
  303/54 = 5.61 ft.
* Inertias: Raymer's radii-of-gyration estimate for the King Air at
  12,500 lb (Ixx 24,300, Iyy 22,200, Izz 45,700 slug ft^2), minus the
  contribution of the fuel and payload point masses that JSBSim adds itself
  (about 7,300 slug ft^2 of fuel in roll and yaw, 1,600 of payload in pitch
  and yaw). ``Ixz`` is taken as zero (body axes close to principal axes).
* Derivatives: Beech 99 cruise values (Roskam, "Airplane Flight Dynamics",
  App. B), stability axes, per radian: CLa 5.48, Cma -1.89, Cmq -34,
  Cmde -2.0, CYb -0.59, Clb -0.130, Clp -0.50, Clr 0.14, Cnb 0.08,
  Cnr -0.197, Clda 0.156, |Cndr| 0.076. The remaining ones (CLq, Cnp, CYr,
  CYdr, Cldr, Cnda, CLde, CDde) are typical light-twin magnitudes, marked
  "assumed" below.
* Polar: ``CD = 0.025 + CL^2 / (pi * 0.8 * 9.8)`` (Oswald factor 0.8, aspect
  ratio 9.8 from NASA SP-468); ``CL = 0.30 + 5.48 alpha`` up to a clean
  ``CL_max`` of about 1.55 at 14 deg, then falling.
* Feathered propeller and nacelle: extra ``CD = 0.003`` (about 0.9 ft^2 of
  flat-plate area for a stopped, feathered 3-blade 98.5 in propeller;
  assumed).

Structural frame: x aft from the nose, y right, z up, inches.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
.. [Raymer] D. P. Raymer, "Aircraft Design: A Conceptual Approach", AIAA.
.. [Roskam] J. Roskam, "Airplane Flight Dynamics and Automatic Flight
   Controls", Part I, Appendix B (Beech 99).
"""

from __future__ import annotations

import math

from behavior.kingair.data import AeroData, MassProperties

__all__ = [
    "reference_mass_properties",
    "reference_aero_data",
    "REFERENCE_ENGINE_LOCATION_IN",
]

REFERENCE_ENGINE_LOCATION_IN = (150.0, 103.0, -6.0)
"""Right propeller hub (x, y, z) [in]; the left one mirrors y. ``y`` is the
Table 1 spanwise engine location, 8.58 ft."""

_MAC_LE_X_IN = 188.0
_MAC_IN = 303.0 / 54.0 * 12.0


def reference_mass_properties() -> MassProperties:
    """Mass properties of the reference King Air at 12,500 lb.

    Returns
    -------
    MassProperties
        Empty airframe, crew/passenger/baggage point masses and two wing
        tanks (see the module docstring for the numbers' sources).

    Examples
    --------
    >>> m = reference_mass_properties()
    >>> round(m.empty_weight_lb + m.payload_weight_lb + m.fuel_weight_lb)
    12500
    """
    points = (
        ("crew", 360.0, 110.0, 0.0, 0.0),
        ("passengers", 800.0, 230.0, 0.0, 0.0),
        ("baggage", 240.0, 330.0, 0.0, 0.0),
    )
    tanks = (
        ("left_wing_tank", 1822.0, 1700.0, 205.0, -100.0, 0.0),
        ("right_wing_tank", 1822.0, 1700.0, 205.0, 100.0, 0.0),
    )
    return MassProperties(
        empty_weight_lb=7700.0,
        gross_weight_lb=12500.0,
        fuel_weight_lb=3400.0,
        payload_weight_lb=1400.0,
        cg_x_in=200.0,
        cg_y_in=0.0,
        cg_z_in=0.0,
        ixx_slugft2=17000.0,
        iyy_slugft2=20600.0,
        izz_slugft2=36800.0,
        ixz_slugft2=0.0,
        point_masses=points,
        fuel_tanks=tanks,
        components=(("airframe (reference lump)", 7700.0, 200.0, 0.0, 0.0),),
    )


def _polar():
    """Clean polar of the reference dataset: alpha [deg], CL, CD, Cm."""
    alpha = (-10.0, -8.0, -6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 13.0,
             14.0, 15.0, 16.0, 18.0, 20.0, 25.0, 30.0)
    cl_alpha = 5.48
    cl0 = 0.30
    post = {13.0: 1.525, 14.0: 1.55, 15.0: 1.52, 16.0: 1.45, 18.0: 1.30, 20.0: 1.18,
            25.0: 1.05, 30.0: 1.00}
    cl = tuple(post.get(a, cl0 + cl_alpha * math.radians(a)) for a in alpha)
    k = 1.0 / (math.pi * 0.8 * 9.8)
    cd = tuple(
        0.025 + k * c * c + (0.0 if a <= 12.0 else 0.01 * (a - 12.0) ** 1.5)
        for a, c in zip(alpha, cl)
    )
    cm0, cma = 0.06, -1.89
    cm = tuple(cm0 + cma * math.radians(a) for a in alpha)
    return alpha, cl, cd, cm


def reference_aero_data() -> AeroData:
    """Aerodynamic data of the reference King Air (Beech 99 derivatives).

    Returns
    -------
    AeroData
        Polar tables and stability/control derivatives, stability axes,
        per radian (module docstring lists the sources).

    Examples
    --------
    >>> a = reference_aero_data()
    >>> a.cl_da > 0 and a.cn_dr < 0
    True
    """
    alpha, cl, cd, cm = _polar()
    return AeroData(
        wing_area_ft2=303.0,
        wing_span_ft=54.0,
        mac_ft=_MAC_IN / 12.0,
        aero_ref_x_in=_MAC_LE_X_IN + 0.25 * _MAC_IN,
        aero_ref_y_in=0.0,
        aero_ref_z_in=0.0,
        alpha_deg=alpha,
        cl=cl,
        cd=cd,
        cm=cm,
        cd0=0.025,
        cd_feathered_prop_nacelle=0.003,
        cl_de=0.40,  # assumed: S_h/S * tail efficiency * tau * a_t
        cd_de=0.02,  # assumed
        cm_de=-2.0,
        cl_df=0.9,  # assumed, unused in the climb (flaps up)
        cd_df=0.05,
        cm_df=-0.3,
        cy_beta=-0.59,
        cl_beta=-0.130,
        cn_beta=0.08,
        cl_p=-0.50,
        cy_p=-0.05,  # assumed
        cn_p=-0.04,  # assumed (about -CL/16)
        cl_r=0.14,
        cn_r=-0.197,
        cy_r=0.25,  # assumed
        cm_q=-34.0,
        cl_q_rate=7.0,  # assumed
        cm_alpha=-1.89,
        cl_alpha=5.48,
        cl_da=0.156,
        cn_da=-0.006,  # assumed: adverse yaw
        cy_da=0.0,
        cl_dr=0.012,  # assumed: fin above the roll axis
        cn_dr=-0.076,
        cy_dr=0.19,  # assumed
        max_deflection_deg=(20.0, 20.0, 25.0, 30.0),
    )
