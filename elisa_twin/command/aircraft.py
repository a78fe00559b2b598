"""The 2-D aircraft of the force-command generator: vertical motion and pitch (paper §2.3, eq. 2-3, Fig. 6).

Frame and signs (the paper's Fig. 6 is not available; the signs below follow from the geometry, and
where eq. 2 writes a force with a sign that contradicts it, the physics wins - see "reading of eq. 2"):
x forward, z up, pitch theta > 0 nose up. The reference point O is the main-gear (MLG) strut line at
the height of the MLG axle with the strut fully extended, attitude theta = 0 being the three-point
ground attitude (all tyres just touching a flat runway with the struts extended). Body coordinates
relative to O:

    CG                (X_G, Y_G)        X_G forward of the MLG, Y_G above the MLG axle
    NLG strut line    x = H_NLG         (the wheelbase)
    wing lift         x = H_L           (lift centre of the wing; a foreplane is folded in)
    tail lift         x = H_Lt          (negative: aft)
    drag line         z = H_D,  thrust line  z = H_T

Aerodynamics (eq. 3), with the dynamic pressure written out:

    L   = 1/2 rho v^2 A_wing C_L(theta)
    L_T = 1/2 rho v^2 A_tail C_Lt(theta)
    D   = 1/2 rho v^2 A_drag C_D(theta)       (A_drag(t) of eq. 3 folded into C_D(theta))
    T   = thrust (idle at landing, a parameter)

Eq. 3 writes C v^2 A; read literally its "coefficients" would carry the units of rho/2 (kg/m^3). We
keep dimensionless coefficients and write rho/2 explicitly. The coefficient tables are against the
pitch attitude theta (on the runway the flight path is horizontal, so the angle of attack is theta plus
the wing incidence, which the table includes); flap state fixed "landing"; linear interpolation,
clamped at the table ends. L and L_T act along the body normal, T and D along the body axis, as the
cos/sin factors of eq. 2 say; their horizontal components are reacted by the runway (v is an input).

Equations of motion, rigid airframe of sprung mass m (total landing mass minus the unsprung gear
masses) and pitch inertia I_y about the CG, leg forces F > 0 in compression (pushing the airframe up):

    m  z_G''    = n_MLG F_MLG + F_NLG - W + (L + L_T) cos(theta) + (T - D) sin(theta)
    I_y theta'' = n_MLG F_MLG r_MLG + F_NLG r_NLG + L (H_L - X_G) + L_T (H_Lt - X_G)
                  - T (H_T - Y_G) + D (H_D - Y_G) + (X_G sin(theta) + Y_G cos(theta)) R_x

    r_j = (x_j - X_G) cos(theta) + Y_G sin(theta)   horizontal lever of the (vertical) leg force j about
                                                    the CG, x_j = 0 for the MLG, H_NLG for the NLG
    W = m g, n_MLG = 2 (symmetric main gear, null roll: both MLG legs carry the same F_MLG).

    R_x = m a_x - (T - D) cos(theta) + (L + L_T) sin(theta)
        the horizontal force the runway applies at the MLG point O (forward > 0): the horizontal speed v
        is imposed (on the rig by the drum), so the runway reacts the horizontal components of the
        body-axis forces and supplies the deceleration m a_x, a_x = dv/dt. Applied at the MLG, it makes
        the moment balance exactly eq. 2's moment equation about the MLG (where it has no arm); its
        m a_x part is the load transfer to the nose gear when braking (nose-down moment m |a_x| Y_G).
        a_x = 0 reproduces eq. 2 as printed.

Vertical displacement of the strut attachment j from the reference (for the gear kinematics):

    dZ_j  = z_G + (x_j - X_G) sin(theta) + Y_G (1 - cos(theta)),    dZ_j' = z_G' + r_j theta'.

Reading of eq. 2. The paper writes -sum F_MLG - F_NLG - W + L cos + ...: with z up and the weight
down, the leg forces there are counted positive in tension; here they are positive in compression
(the sign of the force command), hence +F. The moment equation of eq. 2 is written about the MLG with
I_y; about a moving point it lacks the m (r_G x a_O) coupling, so the dynamics are written about the
CG (exact for a rigid body). At rest the two forms agree: the static moment about the MLG,

    -W (X_G cos(theta) - Y_G sin(theta)) + L H_L + L_T H_Lt - T H_T + D H_D + F_NLG H_NLG cos(theta) = 0,

is eq. 2's moment equation with the arms signed by the geometry (the paper's -W Y_G cos - W X_G sin
swaps the roles of X_G and Y_G relative to the text's definition; we follow the definition).

Parameters come from a TOML file (``elisa_twin/data/aircraft/<name>.toml``), each value with its unit and
reason; ``load_aircraft(name or path)`` is strict (unknown / missing key, wrong unit -> UserError naming
the file and key). Sources: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, eq. 2-3; physics-notes
§6 (P.180-class data).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from elisa_twin.model.schema import Model, Q

__all__ = [
    "AIRCRAFT_DIR",
    "Aircraft",
    "AeroForces",
    "load_aircraft",
    "with_mass_factor",
    "aero_forces",
    "aircraft_array",
    "aero_table",
    "aero_kernel",
    "airframe_accelerations",
    "attachment_motion",
    "horizontal_reaction",
    "pitching_moment",
    "AC_MASS", "AC_INERTIA", "AC_XG", "AC_YG", "AC_H_NLG", "AC_H_L", "AC_H_LT", "AC_H_D", "AC_H_T",
    "AC_RHO", "AC_A_WING", "AC_A_TAIL", "AC_A_DRAG", "AC_THRUST", "AC_G", "AC_N_MLG", "AC_N_PARAMS",
]

AIRCRAFT_DIR = Path(__file__).resolve().parent.parent / "data" / "aircraft"
STANDARD_GRAVITY = 9.80665

# indices of the float64 airframe parameter array used by the kernels
(AC_MASS, AC_INERTIA, AC_XG, AC_YG, AC_H_NLG, AC_H_L, AC_H_LT, AC_H_D, AC_H_T, AC_RHO, AC_A_WING,
 AC_A_TAIL, AC_A_DRAG, AC_THRUST, AC_G, AC_N_MLG, AC_N_PARAMS) = range(17)


# ---------------------------------------------------------------------------------------------------
# schema

class Mass(Model):
    total: Q("kg", gt=0)                        # landing mass, gear included
    pitch_inertia: Q("kg*m^2", gt=0)            # I_y about the CG


class Geometry(Model):
    wheelbase: Q("m", gt=0)                     # H_NLG: NLG strut line ahead of the MLG
    cg_forward_of_mlg: Q("m")                   # X_G
    cg_height_above_mlg: Q("m")                 # Y_G
    wing_lift_arm: Q("m")                       # H_L  (forward of the MLG > 0)
    tail_lift_arm: Q("m")                       # H_Lt (aft < 0)
    drag_arm: Q("m")                            # H_D  (above the MLG axle > 0)
    thrust_arm: Q("m")                          # H_T

    @model_validator(mode="after")
    def _cg_between_gears(self):
        if not 0.0 < self.cg_forward_of_mlg < self.wheelbase:
            raise ValueError("cg_forward_of_mlg must lie between the main gear (0) and the nose gear (wheelbase)")
        return self


class AeroRow(Model):
    pitch: Q("rad")
    cl: float
    cl_tail: float
    cd: Annotated[float, Field(ge=0)]


class Aero(Model):
    air_density: Q("kg/m^3", gt=0)
    wing_area: Q("m^2", gt=0)
    tail_area: Q("m^2", gt=0)
    drag_area: Q("m^2", gt=0)
    thrust: Q("N")                              # idle thrust along the body axis (negative: reverse)
    table: list[AeroRow]

    @model_validator(mode="after")
    def _table(self):
        if len(self.table) < 2:
            raise ValueError("table needs at least two rows")
        p = [r.pitch for r in self.table]
        if any(b <= a for a, b in zip(p, p[1:])):
            raise ValueError("table pitch values must be strictly increasing")
        return self


class MainGear(Model):
    count: Annotated[int, Field(ge=1, le=8, strict=True)]    # legs sharing F_MLG (symmetric)
    stop_stiffness: Q("N/m", gt=0)              # top-out / bottoming end stops of the strut
    stop_damping: Q("N*s/m", ge=0)


class NoseGear(Model):
    strut_area_scale: Q("", gt=0, le=1)         # NLG strut = the rig's MLG strut with areas x this
    tire_stiffness: Q("N/m", gt=0)
    tire_damping: Q("N*s/m", ge=0)
    unsprung_mass: Q("kg", gt=0)


class Aircraft(Model):
    name: str
    description: str
    mass: Mass
    geometry: Geometry
    aero: Aero
    main_gear: MainGear
    nose_gear: NoseGear

    def table_arrays(self) -> np.ndarray:
        """(4, n) float64: pitch [rad], C_L, C_Lt, C_D."""
        return aero_table(self)


def load_aircraft(ref: str | Path = "small-transport-6t") -> Aircraft:
    """An aircraft parameter file by shipped name (elisa_twin/data/aircraft) or path; strict."""
    from elisa_twin.model.params import read_toml, validate
    from elisa_twin.model.paths import resolve_data_file

    path = resolve_data_file(ref, AIRCRAFT_DIR, "aircraft")
    doc = read_toml(path)
    doc.setdefault("name", path.stem)
    return validate(Aircraft, doc, str(path))


def with_mass_factor(aircraft: Aircraft, factor: float) -> Aircraft:
    """The aircraft with its landing mass and pitch inertia scaled by `factor` (the scenario key
    `aircraft_model.mass_factor`, §3.4: +15 %, +30 %; the same scaling as the twin's loop.py)."""
    if factor == 1.0:
        return aircraft
    mass = aircraft.mass.model_copy(update={"total": aircraft.mass.total * factor,
                                            "pitch_inertia": aircraft.mass.pitch_inertia * factor})
    return aircraft.model_copy(update={"mass": mass})


# ---------------------------------------------------------------------------------------------------
# physics

@dataclass(frozen=True)
class AeroForces:
    lift: float        # L [N]
    tail_lift: float   # L_T [N]
    drag: float        # D [N]
    thrust: float      # T [N]


def aero_table(ac: Aircraft) -> np.ndarray:
    rows = ac.aero.table
    return np.array([[r.pitch for r in rows], [r.cl for r in rows], [r.cl_tail for r in rows],
                     [r.cd for r in rows]], dtype=np.float64)


def aero_forces(ac: Aircraft, v: float, theta: float) -> AeroForces:
    """Eq. 3 with q = rho v^2 / 2: (L, L_T, D, T) [N] at speed v [m/s] and pitch theta [rad]."""
    tab = aero_table(ac)
    q = 0.5 * ac.aero.air_density * v * v
    cl = float(np.interp(theta, tab[0], tab[1]))
    clt = float(np.interp(theta, tab[0], tab[2]))
    cd = float(np.interp(theta, tab[0], tab[3]))
    return AeroForces(q * ac.aero.wing_area * cl, q * ac.aero.tail_area * clt, q * ac.aero.drag_area * cd,
                      ac.aero.thrust)


def aircraft_array(ac: Aircraft, sprung_mass: float, gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """Float64 parameter array (AC_* indices) for the kernels; ``sprung_mass`` = total - unsprung [kg]."""
    g = ac.geometry
    p = np.empty(AC_N_PARAMS)
    p[AC_MASS] = sprung_mass
    p[AC_INERTIA] = ac.mass.pitch_inertia
    p[AC_XG] = g.cg_forward_of_mlg
    p[AC_YG] = g.cg_height_above_mlg
    p[AC_H_NLG] = g.wheelbase
    p[AC_H_L] = g.wing_lift_arm
    p[AC_H_LT] = g.tail_lift_arm
    p[AC_H_D] = g.drag_arm
    p[AC_H_T] = g.thrust_arm
    p[AC_RHO] = ac.aero.air_density
    p[AC_A_WING] = ac.aero.wing_area
    p[AC_A_TAIL] = ac.aero.tail_area
    p[AC_A_DRAG] = ac.aero.drag_area
    p[AC_THRUST] = ac.aero.thrust
    p[AC_G] = gravity
    p[AC_N_MLG] = ac.main_gear.count
    return p


@njit(cache=True)
def aero_kernel(v, theta, ac, tab):
    """(L, L_T, D, T) [N] at speed v [m/s], pitch theta [rad]; ac = aircraft_array, tab = aero_table.

    Linear interpolation in the pitch table, clamped at its ends (as numpy.interp)."""
    q = 0.5 * ac[AC_RHO] * v * v
    x = tab[0]
    n = x.size
    if theta <= x[0]:
        cl, clt, cd = tab[1, 0], tab[2, 0], tab[3, 0]
    elif theta >= x[n - 1]:
        cl, clt, cd = tab[1, n - 1], tab[2, n - 1], tab[3, n - 1]
    else:
        i = 0
        while x[i + 1] < theta:
            i += 1
        w = (theta - x[i]) / (x[i + 1] - x[i])
        cl = tab[1, i] + w * (tab[1, i + 1] - tab[1, i])
        clt = tab[2, i] + w * (tab[2, i + 1] - tab[2, i])
        cd = tab[3, i] + w * (tab[3, i + 1] - tab[3, i])
    return q * ac[AC_A_WING] * cl, q * ac[AC_A_TAIL] * clt, q * ac[AC_A_DRAG] * cd, ac[AC_THRUST]


@njit(cache=True)
def attachment_motion(z, zd, th, thd, x_attach, ac):
    """(dZ [m], dZ' [m/s], r [m]) of the strut attachment at body x = x_attach (see module docstring)."""
    dx = x_attach - ac[AC_XG]
    yg = ac[AC_YG]
    c = math.cos(th)
    s = math.sin(th)
    r = dx * c + yg * s
    return z + dx * s + yg * (1.0 - c), zd + r * thd, r


@njit(cache=True)
def horizontal_reaction(th, lift, tail_lift, drag, thrust, a_x, ac):
    """R_x [N]: horizontal runway force at the MLG point for the imposed speed (module docstring)."""
    return ac[AC_MASS] * a_x - (thrust - drag) * math.cos(th) + (lift + tail_lift) * math.sin(th)


@njit(cache=True)
def pitching_moment(th, lift, tail_lift, drag, thrust, a_x, ac):
    """Moment about the CG [N m] (nose up > 0) of the aerodynamic forces, thrust and R_x."""
    r_x = horizontal_reaction(th, lift, tail_lift, drag, thrust, a_x, ac)
    return (lift * (ac[AC_H_L] - ac[AC_XG]) + tail_lift * (ac[AC_H_LT] - ac[AC_XG])
            - thrust * (ac[AC_H_T] - ac[AC_YG]) + drag * (ac[AC_H_D] - ac[AC_YG])
            + (ac[AC_XG] * math.sin(th) + ac[AC_YG] * math.cos(th)) * r_x)


@njit(cache=True)
def airframe_accelerations(th, lift, tail_lift, drag, thrust, f_mlg, r_mlg, f_nlg, r_nlg, a_x, ac):
    """(z_G'' [m/s^2], theta'' [rad/s^2]) from eq. 2 written about the CG (module docstring);
    a_x = dv/dt [m/s^2] the imposed longitudinal acceleration."""
    c = math.cos(th)
    s = math.sin(th)
    n = ac[AC_N_MLG]
    m = ac[AC_MASS]
    fz = n * f_mlg + f_nlg - m * ac[AC_G] + (lift + tail_lift) * c + (thrust - drag) * s
    my = n * f_mlg * r_mlg + f_nlg * r_nlg + pitching_moment(th, lift, tail_lift, drag, thrust, a_x, ac)
    return fz / m, my / ac[AC_INERTIA]
