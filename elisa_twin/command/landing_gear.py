"""Virtual landing gears of the force-command generator: two main legs and the nose leg (paper §2.3).

Each virtual leg links the airframe (aircraft.py) to the runway profile (runway.py) at its own position
along the runway (the NLG ahead of the MLG by the wheelbase H_NLG):

    airframe attachment  dZ_j, dZ_j'            (aircraft.attachment_motion)
        |  strut:  F_strut = F_gas(s) + F_hyd(s') + F_fric(s', F_x) + F_stop(s, s')      [N], > 0 compression
    unsprung mass m_u    u_j, u_j'  (axle, wheel, lower strut: its own state)
        |  tire:   F_tire  = max(0, k_t delta + c_t delta')   if delta > 0, else 0          (eq. 8)
    runway               x_rw(s_j), slope(s_j) v

    stroke        s_j     = u_j - dZ_j                (s = 0 fully extended, > 0 compressed)
    deflection    delta_j = x_rw(s_j) - u_j,    delta_j' = slope(s_j) v - u_j'
    unsprung      m_u u_j'' = F_tire - F_strut - m_u g

The strut is the rig's oleo-pneumatic shock absorber (test_article.shock_absorber: polytropic gas
spring, quadratic compression/rebound orifices, seal + bearing friction, Milwitzky & Cook, NACA Rep.
1154) and the tire is the rig's compressive contact (test_article.tire.normal_force, eq. 8):

- main legs (x2): the rig's own strut and tire numbers, read from the Rig passed in (the virtual MLG is
  the real leg on the rig); unsprung mass = shock_absorber.axle_mass + wheel.mass;
- nose leg: the same strut design scaled by the area factor a = aircraft.nose_gear.strut_area_scale
  (gas, hydraulic and orifice areas and the gas volume x a; pressures, gas-column length, stroke,
  discharge and friction coefficients unchanged), so its force-stroke-rate law is exactly a times the
  MLG's: F_gas scales with A, F_hyd = rho A_h^3 s'^2 / (2 Cd^2 A_o^2) with A_h^3/A_o^2, friction with
  F_gas. With a = F_NLG/F_MLG at rest both struts sit at the same static stroke. Its tire and unsprung
  mass come from the aircraft file.

End stops (the kernel of shock_absorber.py leaves them to the caller): top-out for s < 0 and bottoming
for s > stroke_max, a one-sided spring-damper F_stop = k_stop (s - s_end) + c_stop s', clipped to the
side that pushes the strut back into its stroke. Before touchdown the gas preload (p0 - p_atm) A_a holds
the extended strut on its top-out stop.

Horizontal force at the axle for the bearing friction: the tire's rolling drag F_tire u / r_w (the rig
tire's rolling-resistance arm u over the wheel radius) plus, while the tire is on the runway and with
``brake_share`` > 0, that share of the braking drag ``f_brake`` the caller gives (the generator: the
MLG's share of the horizontal runway reaction that the imposed deceleration needs,
aircraft.horizontal_reaction). The paper is silent on the virtual gear's friction. With the drag the
virtual strut's bearings load under braking as the rig leg's do (its friction takes the real tire's
traction); the generator gives the MLG brake_share 1 with braking_drag_on_strut, else 0 (the default:
no braking drag, the virtual gear does not brake); the measured effect of both: docs/strut.md.

Describing-function (first-harmonic) linearisation of the strut for the frequency-domain analyses
(gear_response.py), at a sinusoidal stroke rate of amplitude V [m/s]:

    orifice (K_c s'|s'| compressing, K_r s'|s'| rebounding):  c_hyd = (4 V / (3 pi)) (K_c + K_r),
        K = rho A_h^3 / (2 Cd^2 A_o^2)
    friction F_c tanh(s'/v_f):  c_fric = (2 F_c / (pi V)) int_0^pi tanh((V/v_f) sin phi) sin phi dphi
        (-> 4 F_c / (pi V) for V >> v_f, F_c / v_f for V << v_f),
        F_c = mu_s |F_gas| + mu_b (N_upper + N_lower) at the static point
    gas spring:  k_gas = dF_gas/ds = n p A_a^2 / (V0 - A_a s)  at the static stroke.

Kernel: ``gear_force(s, s_dot, delta, delta_dot, f_brake, sa, gp) -> (f_strut, f_tire, f_gas, f_hyd, f_fric, f_stop)``
with sa = ShockAbsorberParams.as_array() and gp = GearParams.as_array() (GR_* indices).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from numba import njit

from actuators.layout import Layout

from ..test_article.shock_absorber import (
    SA_STROKE_MAX,
    ShockAbsorberParams,
    gas_force,
    shock_absorber_force,
)
from ..test_article.tire import normal_force

__all__ = [
    "GR_K_T", "GR_C_T", "GR_MASS", "GR_K_STOP", "GR_C_STOP", "GR_DRAG_RATIO", "GR_X", "GR_COUNT", "GR_BRAKE_SHARE",
    "GR_N_PARAMS",
    "GearParams",
    "strut_from_rig",
    "scaled_strut",
    "main_gear",
    "nose_gear",
    "gear_force",
    "static_strut_force",
    "static_stroke",
    "strut_stiffness",
    "coulomb_friction_level",
    "orifice_equivalent_damping",
    "friction_equivalent_damping",
    "equivalent_damping",
]

# GearParams.as_array() layout: its numeric fields (not strut and name), in order
GR = Layout("tire_stiffness", "tire_damping", "unsprung_mass", "stop_stiffness", "stop_damping", "drag_ratio",
            "attach_x", "count", "brake_share")
GR_K_T = GR["tire_stiffness"]       # N/m
GR_C_T = GR["tire_damping"]         # N s/m
GR_MASS = GR["unsprung_mass"]       # kg
GR_K_STOP = GR["stop_stiffness"]    # N/m
GR_C_STOP = GR["stop_damping"]      # N s/m
GR_DRAG_RATIO = GR["drag_ratio"]    # -
GR_X = GR["attach_x"]               # m
GR_COUNT = GR["count"]              # -
GR_BRAKE_SHARE = GR["brake_share"]  # -
GR_N_PARAMS = GR.n


@dataclass(frozen=True)
class GearParams:
    """One virtual landing gear (a leg type; ``count`` identical legs share its state).

    strut            ShockAbsorberParams of the leg's oleo-pneumatic strut
    tire_stiffness   k_t [N/m];  tire_damping c_t [N s/m]
    unsprung_mass    m_u [kg] (axle, wheel, sliding tube)
    stop_stiffness   [N/m], stop_damping [N s/m]: top-out and bottoming stops
    drag_ratio       rolling drag / tire normal force [-] (axle horizontal force for bearing friction)
    attach_x         strut line ahead of the MLG [m] (0 for the MLG, the wheelbase for the NLG)
    count            number of identical legs (2 for the symmetric main gear)
    name             "mlg" / "nlg"
    brake_share      [-] share of the braking drag ``f_brake`` that loads the strut's bearings (0: the
                     virtual gear does not brake; 1: the MLG's share of the runway reaction does)
    """

    strut: ShockAbsorberParams
    tire_stiffness: float
    tire_damping: float
    unsprung_mass: float
    stop_stiffness: float
    stop_damping: float
    drag_ratio: float
    attach_x: float
    count: int
    name: str = "gear"
    brake_share: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            if f.name in ("strut", "name", "count"):
                continue
            v = float(getattr(self, f.name))
            if not math.isfinite(v):
                raise ValueError(f"{f.name} must be finite, got {v!r}")
            if f.name in ("tire_stiffness", "unsprung_mass", "stop_stiffness") and v <= 0:
                raise ValueError(f"{f.name} must be > 0, got {v!r}")
            if f.name in ("tire_damping", "stop_damping", "drag_ratio", "brake_share") and v < 0:
                raise ValueError(f"{f.name} must be >= 0, got {v!r}")
            object.__setattr__(self, f.name, v)
        if int(self.count) != self.count or self.count < 1:
            raise ValueError(f"count must be a positive integer, got {self.count!r}")
        object.__setattr__(self, "count", int(self.count))

    def as_array(self) -> np.ndarray:
        return GR.pack(self)


def strut_from_rig(rig) -> ShockAbsorberParams:
    """The rig leg's shock absorber as kernel parameters (the rig file's [shock_absorber])."""
    sa = rig.shock_absorber
    return ShockAbsorberParams(**{f.name: getattr(sa, f.name) for f in fields(ShockAbsorberParams)})


def scaled_strut(sa: ShockAbsorberParams, area_scale: float) -> ShockAbsorberParams:
    """The same strut design with all areas and the gas volume scaled by ``area_scale`` (forces x a)."""
    a = float(area_scale)
    return replace(sa, area_gas=sa.area_gas * a, volume_gas_extended=sa.volume_gas_extended * a,
                   area_hydraulic=sa.area_hydraulic * a, orifice_area_compression=sa.orifice_area_compression * a,
                   orifice_area_rebound=sa.orifice_area_rebound * a)


def _drag_ratio(rig) -> float:
    return rig.tire.rolling_resistance_arm / (0.5 * rig.wheel.diameter)


def main_gear(rig, aircraft, brake_share: float = 0.0) -> GearParams:
    """The virtual MLG legs: the rig's strut, tire and unsprung mass; ``count`` from the aircraft;
    ``brake_share`` of the braking drag on the strut's bearings (GearParams)."""
    mg = aircraft.main_gear
    return GearParams(strut=strut_from_rig(rig), tire_stiffness=rig.tire.stiffness, tire_damping=rig.tire.damping,
                      unsprung_mass=rig.shock_absorber.axle_mass + rig.wheel.mass,
                      stop_stiffness=mg.stop_stiffness, stop_damping=mg.stop_damping, drag_ratio=_drag_ratio(rig),
                      attach_x=0.0, count=mg.count, name="mlg", brake_share=brake_share)


def nose_gear(rig, aircraft) -> GearParams:
    """The virtual NLG: the rig's strut scaled by nose_gear.strut_area_scale, the aircraft's nose tire."""
    ng, mg = aircraft.nose_gear, aircraft.main_gear
    return GearParams(strut=scaled_strut(strut_from_rig(rig), ng.strut_area_scale), tire_stiffness=ng.tire_stiffness,
                      tire_damping=ng.tire_damping, unsprung_mass=ng.unsprung_mass,
                      stop_stiffness=mg.stop_stiffness, stop_damping=mg.stop_damping, drag_ratio=_drag_ratio(rig),
                      attach_x=aircraft.geometry.wheelbase, count=1, name="nlg")


@njit(cache=True)
def gear_force(s, s_dot, delta, delta_dot, f_brake, sa, gp):
    """(f_strut, f_tire, f_gas, f_hyd, f_fric, f_stop) [N] of one leg.

    s stroke [m] (> 0 compressed), s_dot [m/s], delta tire deflection [m] (> 0 pressed), delta_dot [m/s],
    f_brake braking drag at the axle [N] (>= 0), acting only while the tire carries load.
    """
    f_tire = normal_force(delta, delta_dot, gp[GR_K_T], gp[GR_C_T])
    f_x = gp[GR_DRAG_RATIO] * f_tire
    if f_tire > 0.0:
        f_x += gp[GR_BRAKE_SHARE] * f_brake
    f_sa, f_gas, f_hyd, f_fric = shock_absorber_force(s, s_dot, f_x, sa)
    f_stop = 0.0
    if s < 0.0:
        f_stop = gp[GR_K_STOP] * s + gp[GR_C_STOP] * s_dot
        if f_stop > 0.0:
            f_stop = 0.0
    elif s > sa[SA_STROKE_MAX]:
        f_stop = gp[GR_K_STOP] * (s - sa[SA_STROKE_MAX]) + gp[GR_C_STOP] * s_dot
        if f_stop < 0.0:
            f_stop = 0.0
    return f_sa + f_stop, f_tire, f_gas, f_hyd, f_fric, f_stop


# ---------------------------------------------------------------------------------------------------
# statics and linearisation

def static_strut_force(gear: GearParams, s: float) -> float:
    """Static strut force (gas + end stops) at stroke s [m], any s."""
    sa = gear.strut
    f = float(gas_force(s, sa.as_array()))
    if s < 0.0:
        f += gear.stop_stiffness * s
    elif s > sa.stroke_max:
        f += gear.stop_stiffness * (s - sa.stroke_max)
    return f


def static_stroke(gear: GearParams, force: float) -> float:
    """Stroke s [m] where the static strut force (gas + stops) equals ``force`` [N] (may be < 0 at
    top-out or > stroke_max when bottomed on the stop)."""
    from scipy.optimize import brentq

    force = float(force)
    k = gear.stop_stiffness
    lo = -(abs(force) + static_strut_force(gear, 0.0)) / k - 1e-3
    hi = gear.strut.stroke_max + abs(force) / k + 1e-3
    return float(brentq(lambda s: static_strut_force(gear, s) - force, lo, hi, xtol=1e-15, rtol=8.9e-16))


def strut_stiffness(gear: GearParams, s: float) -> float:
    """d(static strut force)/ds [N/m] at stroke s: gas slope n p A^2/(V0 - A s) inside the stroke, plus
    the stop stiffness outside it."""
    sa = gear.strut
    if s < 0.0:
        return gear.stop_stiffness
    sc = min(s, sa.stroke_max)
    vol = sa.volume_gas_extended - sa.area_gas * sc
    p_abs = sa.p0 * (sa.volume_gas_extended / vol) ** sa.polytropic_index
    k = sa.polytropic_index * p_abs * sa.area_gas ** 2 / vol
    if s > sa.stroke_max:
        k = gear.stop_stiffness
    return k


def coulomb_friction_level(gear: GearParams, s: float, f_tire: float) -> float:
    """F_c [N] of the strut friction at stroke s [m] with tire force f_tire [N] (drag -> bearing loads)."""
    sa = gear.strut
    sc = min(max(s, 0.0), sa.stroke_max)
    f_gas = float(gas_force(sc, sa.as_array()))
    b = sa.bearing_overlap_extended + sc
    a = sa.axle_to_lower_bearing_extended - sc
    fx = abs(gear.drag_ratio * f_tire)
    return sa.seal_friction_coefficient * abs(f_gas) + sa.bearing_friction_coefficient * fx * (2.0 * a + b) / b


def orifice_equivalent_damping(gear: GearParams, rate_amplitude: float) -> float:
    """First-harmonic equivalent damping [N s/m] of the quadratic orifices at stroke-rate amplitude V."""
    sa = gear.strut
    kc = sa.oil_density * sa.area_hydraulic ** 3 / (2.0 * sa.cd_compression ** 2 * sa.orifice_area_compression ** 2)
    kr = sa.oil_density * sa.area_hydraulic ** 3 / (2.0 * sa.cd_rebound ** 2 * sa.orifice_area_rebound ** 2)
    return 4.0 * abs(rate_amplitude) / (3.0 * math.pi) * (kc + kr)


_PHI = (np.arange(4096) + 0.5) * (math.pi / 4096)
_SIN = np.sin(_PHI)


def friction_equivalent_damping(friction_level: float, v_f: float, rate_amplitude: float) -> float:
    """First-harmonic equivalent damping [N s/m] of F_c tanh(s'/v_f) at stroke-rate amplitude V [m/s]."""
    v = abs(rate_amplitude)
    if v < 1e-9 * v_f:
        return friction_level / v_f
    integral = float(np.sum(np.tanh((v / v_f) * _SIN) * _SIN)) * (math.pi / _PHI.size)
    return 2.0 * friction_level / (math.pi * v) * integral


def equivalent_damping(gear: GearParams, s_static: float, f_tire_static: float, rate_amplitude: float) -> float:
    """Orifice + friction describing-function damping [N s/m] of one strut about its static point."""
    fc = coulomb_friction_level(gear, s_static, f_tire_static)
    return (orifice_equivalent_damping(gear, rate_amplitude)
            + friction_equivalent_damping(fc, gear.strut.friction_velocity, rate_amplitude))
