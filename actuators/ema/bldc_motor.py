"""Brushless (permanent-magnet synchronous) motor of one EMA: three-phase circuit, rotor, winding heat.

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, eq. 11 (electrical) and eq. 12 (rotor).

Electrical, eq. 11 (star connection, isolated star point n, phases a, b, c):

    v_k - v_n = R(T_w) i_k + sum_j L_kj di_j/dt + d phi_k/dt                     [V]
    R(T_w)    = R_20 (1 + alpha_cu (T_w - T_ref)),  alpha_cu = 0.00393 1/K (copper)  [ohm]
    L         = [[L_ls + L_s, -M, -M], [-M, L_ls + L_s, -M], [-M, -M, L_ls + L_s]]  [H]
    phi_k     = lambda_m cos(theta_el - k 2 pi/3),  k = 0, 1, 2 (sinusoidal PM flux)   [Wb]
    d phi_k/dt = -lambda_m omega_el sin(theta_el - k 2 pi/3)  (back-EMF e_k)          [V]
    theta_el  = p theta_m, omega_el = p omega_m (p pole pairs)

    v_k are the inverter pole voltages against the DC-link midpoint. With no neutral wire
    i_a + i_b + i_c = 0; on such zero-sum vectors L acts as L_eq = L_ls + L_s + M times the
    identity, so the star-point voltage is v_n = mean(v - R i - e) and
    di/dt = (v - v_n - R i - e) / L_eq  (exact for the circulant L, not an approximation).

    Open phase (fault, `open_phase` j = 0, 1, 2 for a, b, c: a broken winding lead or connector, or an
    inverter leg that no longer conducts): i_j = 0 and di_j/dt = 0, the terminal j floats, and the other two
    phases form one series loop, i_k = -i_l. KVL around it gives the same law over the conducting phases
    only: v_n = mean over k != j of (v_k - R i_k - e_k), di_k/dt = (v_k - v_n - R i_k - e_k) / L_eq (the
    currents still sum to zero, so L still acts as L_eq). The torque below then loses the open phase's
    term: with a open, T_em = sqrt(3) p lambda_m cos(theta_el) i_b, which vanishes twice per electrical
    revolution whatever the current (the torque ripple and the dead spots of a two-phase-running PMSM;
    Bianchi & Bolognani, "Fault-tolerant PM machines", IEEE IAS 2004; Welchko et al., IEEE Trans. Ind.
    Appl. 40(4), 2004, for the phase-open fault of a star-connected drive).
    M is entered as a magnitude (>= 0) and enters the matrix as -M (ideal 120 deg windings give
    M = L_s/2). The paper writes L(T_w); winding inductance does not depend on the copper
    temperature in any measurable way, so L is constant here (only R carries T_w).

Rotor, eq. 12 (the paper's "sum dphi/dt i" is the electrical power; the torque is its
d/d theta_m form, as the brief and every PM-machine text write it):

    T_em = sum_k (d phi_k / d theta_m) i_k = -p lambda_m sum_k sin(theta_el - k 2 pi/3) i_k
         = 1.5 p lambda_m i_q = K_t i_q                                              [N m]
    I_m domega_m/dt = T_em - c omega_m - k_m (theta_m - theta_gb) - c_m (omega_m - omega_gb)

Park transform (amplitude-invariant, d axis on the magnet flux):

    i_d =  2/3 sum_k i_k cos(theta_el - k 2 pi/3),  i_q = -2/3 sum_k i_k sin(theta_el - k 2 pi/3)

Winding temperature (first-order lumped thermal model, not in the paper, keeps R(T_w) honest
during long braking):  C_th dT_w/dt = R(T_w) sum i_k^2 - (T_w - T_amb)/R_th.

Inputs/outputs (SI): pole voltages [V], phase currents [A], angles [rad], speeds [rad/s],
temperatures [K], torques [N m]. Trapezoidal back-EMF is not modelled (sinusoidal PMSM only).

Kernels (numba, p = BldcMotorParams.as_array(), MOT_* indices):
    resistance(t_w, p) -> R [ohm];  effective_inductance(p) -> L_eq [H];  torque_constant(p)
    flux_linkage(theta_el, lambda_m, out3);  back_emf(theta_el, omega_el, lambda_m, out3)
    park(i_a, i_b, i_c, theta_el) -> (d, q);  inv_park(d, q, theta_el, out3)
    electromagnetic_torque(i_a, i_b, i_c, theta_el, p) -> T_em
    current_derivatives(v_a, v_b, v_c, i_a, i_b, i_c, theta_el, omega_el, t_w, p, out3) -> v_n
    winding_temperature_rate(i_a, i_b, i_c, t_w, p) -> dT_w/dt [K/s]
    rotor_acceleration(t_em, theta_m, omega_m, theta_gb, omega_gb, p) -> (domega_m/dt, T_shaft)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ._validation import check_fields

__all__ = [
    "MOT_POLE_PAIRS", "MOT_LAMBDA_M", "MOT_R_20", "MOT_T_REF", "MOT_ALPHA_CU", "MOT_L_S", "MOT_M",
    "MOT_L_LEAK", "MOT_I_M", "MOT_C_VISC", "MOT_K_M", "MOT_C_M", "MOT_C_TH", "MOT_R_TH", "MOT_T_AMB", "MOT_OPEN_PHASE",
    "MOT_N_PARAMS", "BldcMotorParams", "resistance", "effective_inductance", "torque_constant",
    "flux_linkage", "back_emf", "park", "inv_park", "electromagnetic_torque", "current_derivatives",
    "winding_temperature_rate", "rotor_acceleration", "inductance_matrix", "electrical_derivatives",
]

_TWO_PI_3 = 2.0 * math.pi / 3.0


@dataclass(frozen=True)
class BldcMotorParams:
    """PM brushless motor, SI units (see the module docstring for the equations).

    pole_pairs [-] whole number; lambda_m PM flux linkage amplitude per phase [Wb];
    r_20 phase resistance at t_ref [ohm]; t_ref [K]; alpha_cu [1/K]; l_s self (magnetising)
    inductance [H]; m_mutual mutual inductance magnitude [H] (>= 0, enters as -M); l_leak leakage
    inductance [H] (>= 0); i_m rotor inertia [kg m^2]; c_visc rotor viscous friction [N m s/rad]
    (>= 0); k_m shaft torsional stiffness to the gear shaft [N m/rad]; c_m its damping
    [N m s/rad] (>= 0); c_th winding heat capacity [J/K]; r_th winding-to-ambient thermal
    resistance [K/W]; t_amb ambient temperature [K]; open_phase -1 (healthy) or 0, 1, 2: phase a, b, c
    open (a fault: the module docstring).
    """

    pole_pairs: float
    lambda_m: float
    r_20: float
    t_ref: float
    alpha_cu: float
    l_s: float
    m_mutual: float
    l_leak: float
    i_m: float
    c_visc: float
    k_m: float
    c_m: float
    c_th: float
    r_th: float
    t_amb: float
    open_phase: float = -1.0

    def __post_init__(self) -> None:
        check_fields(self, nonneg=("m_mutual", "l_leak", "c_visc", "c_m"), integer=("pole_pairs",),
                     choices={"open_phase": (-1.0, 0.0, 1.0, 2.0)})

    @classmethod
    def baseline(cls) -> "BldcMotorParams":
        """0.4 kW-class frameless PMSM for a 270 V DC brake EMA (values are class estimates)."""
        return cls(
            pole_pairs=4.0,        # 8-pole frameless servo motor, usual for 0.2-0.5 kW at <= 10 krpm
            lambda_m=0.035,        # K_t = 1.5*4*0.035 = 0.21 N m/A; phase back-EMF 0.14 V s/rad -> no-load ~960 rad/s (9.2 krpm) at V_dc/2 = 135 V
            r_20=1.8,              # phase (star) resistance of a 270 V, 0.4 kW winding; 1.5*R*(3 A)^2 = 26 W copper loss at 10 kN
            t_ref=293.15,          # 20 degC, temperature at which r_20 is specified (datasheet convention)
            alpha_cu=0.00393,      # copper temperature coefficient of resistance [1/K] (IEC 60028)
            l_s=1.6e-3,            # self (magnetising) inductance per phase, surface-PM 0.4 kW class
            m_mutual=0.8e-3,       # = l_s/2: ideal 120-deg distributed winding (enters the matrix as -M)
            l_leak=0.3e-3,         # slot + end-winding leakage ~ 10 % of L_eq; L_eq = 2.7 mH, L/R ~ 1.4 ms
            i_m=1.2e-5,            # rotor inertia of a ~60 mm frameless 0.4 kW rotor [kg m^2]
            c_visc=2.0e-5,         # bearings + windage: 0.018 N m at 900 rad/s (~2 % of rated torque)
            k_m=800.0,             # steel shaft d 10 mm, 0.1 m: G J / L = 80e9 * 9.8e-10 / 0.1 [N m/rad]
            c_m=5.0e-3,            # ~5 % damping of the shaft mode (reduced inertia 3e-6 kg m^2)
            c_th=150.0,            # ~0.4 kg of copper and slot insulation * 385 J/(kg K)
            r_th=1.0,              # winding to housing/ambient, small enclosed motor [K/W]
            t_amb=313.15,          # 40 degC in the wheel/brake bay; also the default initial T_w
        )

    def as_array(self) -> np.ndarray:
        """Float64 parameter array for the kernels, indexed by the MOT_* constants."""
        return MOT.pack(self)

    @property
    def torque_constant(self) -> float:
        """K_t = 1.5 p lambda_m [N m/A] (amplitude-invariant i_q)."""
        return 1.5 * self.pole_pairs * self.lambda_m

    @property
    def l_eq(self) -> float:
        """Per-phase inductance seen by balanced currents, L_ls + L_s + M [H]."""
        return self.l_leak + self.l_s + self.m_mutual

    def resistance(self, t_w: float) -> float:
        """R(T_w) [ohm]."""
        return self.r_20 * (1.0 + self.alpha_cu * (t_w - self.t_ref))


# BldcMotorParams.as_array() layout and its index constants
MOT = Layout.of(BldcMotorParams)
MOT_POLE_PAIRS = MOT["pole_pairs"]    # -
MOT_LAMBDA_M = MOT["lambda_m"]        # Wb, PM flux linkage amplitude per phase
MOT_R_20 = MOT["r_20"]                # ohm, phase resistance at t_ref
MOT_T_REF = MOT["t_ref"]              # K
MOT_ALPHA_CU = MOT["alpha_cu"]        # 1/K
MOT_L_S = MOT["l_s"]                  # H, self (magnetising) inductance
MOT_M = MOT["m_mutual"]               # H, mutual inductance magnitude
MOT_L_LEAK = MOT["l_leak"]            # H, leakage inductance
MOT_I_M = MOT["i_m"]                  # kg m^2, rotor inertia
MOT_C_VISC = MOT["c_visc"]            # N m s/rad, rotor viscous friction
MOT_K_M = MOT["k_m"]                  # N m/rad, shaft torsional stiffness to the gear shaft
MOT_C_M = MOT["c_m"]                  # N m s/rad, its damping
MOT_C_TH = MOT["c_th"]                # J/K, winding heat capacity
MOT_R_TH = MOT["r_th"]                # K/W, winding-to-ambient thermal resistance
MOT_T_AMB = MOT["t_amb"]              # K, ambient temperature
MOT_OPEN_PHASE = MOT["open_phase"]    # -1 healthy; 0, 1, 2: phase a, b, c open (fault)
MOT_N_PARAMS = MOT.n


def inductance_matrix(p: np.ndarray) -> np.ndarray:
    """The 3x3 inductance matrix of eq. 11 [H] (self L_ls + L_s on the diagonal, -M off it)."""
    diag = p[MOT_L_LEAK] + p[MOT_L_S]
    m = -p[MOT_M]
    return np.array([[diag, m, m], [m, diag, m], [m, m, diag]], dtype=np.float64)


@njit(cache=True)
def resistance(t_w, p):
    """Phase resistance at winding temperature t_w [K]: R_20 (1 + alpha_cu (T_w - T_ref)) [ohm]."""
    return p[MOT_R_20] * (1.0 + p[MOT_ALPHA_CU] * (t_w - p[MOT_T_REF]))


@njit(cache=True)
def effective_inductance(p):
    """L_eq = L_ls + L_s + M [H], the inductance of the circulant L on zero-sum currents."""
    return p[MOT_L_LEAK] + p[MOT_L_S] + p[MOT_M]


@njit(cache=True)
def torque_constant(p):
    """K_t = 1.5 p lambda_m [N m/A]."""
    return 1.5 * p[MOT_POLE_PAIRS] * p[MOT_LAMBDA_M]


@njit(cache=True)
def flux_linkage(theta_el, lambda_m, out):
    """PM flux linkages phi_abc [Wb] into out[0:3]."""
    out[0] = lambda_m * math.cos(theta_el)
    out[1] = lambda_m * math.cos(theta_el - _TWO_PI_3)
    out[2] = lambda_m * math.cos(theta_el + _TWO_PI_3)


@njit(cache=True)
def back_emf(theta_el, omega_el, lambda_m, out):
    """Back-EMF e_abc = d phi_abc/dt [V] into out[0:3]."""
    k = -lambda_m * omega_el
    out[0] = k * math.sin(theta_el)
    out[1] = k * math.sin(theta_el - _TWO_PI_3)
    out[2] = k * math.sin(theta_el + _TWO_PI_3)


@njit(cache=True)
def park(x_a, x_b, x_c, theta_el):
    """Amplitude-invariant Park transform abc -> (d, q), d on the magnet flux."""
    c0 = math.cos(theta_el)
    c1 = math.cos(theta_el - _TWO_PI_3)
    c2 = math.cos(theta_el + _TWO_PI_3)
    s0 = math.sin(theta_el)
    s1 = math.sin(theta_el - _TWO_PI_3)
    s2 = math.sin(theta_el + _TWO_PI_3)
    d = (2.0 / 3.0) * (x_a * c0 + x_b * c1 + x_c * c2)
    q = -(2.0 / 3.0) * (x_a * s0 + x_b * s1 + x_c * s2)
    return d, q


@njit(cache=True)
def inv_park(d, q, theta_el, out):
    """Inverse Park (d, q) -> abc into out[0:3] (zero zero-sequence)."""
    out[0] = d * math.cos(theta_el) - q * math.sin(theta_el)
    out[1] = d * math.cos(theta_el - _TWO_PI_3) - q * math.sin(theta_el - _TWO_PI_3)
    out[2] = d * math.cos(theta_el + _TWO_PI_3) - q * math.sin(theta_el + _TWO_PI_3)


@njit(cache=True)
def electromagnetic_torque(i_a, i_b, i_c, theta_el, p):
    """T_em = sum_k d phi_k/d theta_m i_k [N m] (eq. 12); equals 1.5 p lambda_m i_q."""
    s0 = math.sin(theta_el)
    s1 = math.sin(theta_el - _TWO_PI_3)
    s2 = math.sin(theta_el + _TWO_PI_3)
    return -p[MOT_POLE_PAIRS] * p[MOT_LAMBDA_M] * (s0 * i_a + s1 * i_b + s2 * i_c)


@njit(cache=True)
def current_derivatives(v_a, v_b, v_c, i_a, i_b, i_c, theta_el, omega_el, t_w, p, out):
    """di_abc/dt [A/s] into out[0:3] from eq. 11 with an isolated star point; returns v_n [V].

    v_a, v_b, v_c: pole voltages against the DC-link midpoint [V].
    """
    r = resistance(t_w, p)
    k = -p[MOT_LAMBDA_M] * omega_el
    u_a = v_a - r * i_a - k * math.sin(theta_el)
    u_b = v_b - r * i_b - k * math.sin(theta_el - _TWO_PI_3)
    u_c = v_c - r * i_c - k * math.sin(theta_el + _TWO_PI_3)
    return _star_point_derivatives(u_a, u_b, u_c, p, out)


@njit(cache=True)
def _star_point_derivatives(u_a, u_b, u_c, p, out):
    """di_abc/dt into out[0:3] from the phase voltages u_k = v_k - R i_k - e_k; returns v_n [V]. The star
    point is the mean of the conducting phases' u_k: all three, or two with an open phase (its di/dt 0)."""
    inv_l = 1.0 / effective_inductance(p)
    j = p[MOT_OPEN_PHASE]
    if j < 0.0:
        v_n = (u_a + u_b + u_c) / 3.0
        out[0] = (u_a - v_n) * inv_l
        out[1] = (u_b - v_n) * inv_l
        out[2] = (u_c - v_n) * inv_l
        return v_n
    if j == 0.0:
        v_n = 0.5 * (u_b + u_c)
    elif j == 1.0:
        v_n = 0.5 * (u_a + u_c)
    else:
        v_n = 0.5 * (u_a + u_b)
    out[0] = 0.0 if j == 0.0 else (u_a - v_n) * inv_l
    out[1] = 0.0 if j == 1.0 else (u_b - v_n) * inv_l
    out[2] = 0.0 if j == 2.0 else (u_c - v_n) * inv_l
    return v_n


@njit(cache=True)
def electrical_derivatives(v_a, v_b, v_c, i_a, i_b, i_c, theta_el, omega_el, t_w, p, out):
    """current_derivatives, electromagnetic_torque and winding_temperature_rate in one pass
    (the phase sines computed once): di_abc/dt into out[0:3]; returns (T_em [N m], dT_w/dt [K/s])."""
    s0 = math.sin(theta_el)
    s1 = math.sin(theta_el - _TWO_PI_3)
    s2 = math.sin(theta_el + _TWO_PI_3)
    r = resistance(t_w, p)
    lam = p[MOT_LAMBDA_M]
    k = -lam * omega_el
    u_a = v_a - r * i_a - k * s0
    u_b = v_b - r * i_b - k * s1
    u_c = v_c - r * i_c - k * s2
    _star_point_derivatives(u_a, u_b, u_c, p, out)
    t_em = -p[MOT_POLE_PAIRS] * lam * (s0 * i_a + s1 * i_b + s2 * i_c)
    p_cu = r * (i_a * i_a + i_b * i_b + i_c * i_c)
    dtw = (p_cu - (t_w - p[MOT_T_AMB]) / p[MOT_R_TH]) / p[MOT_C_TH]
    return t_em, dtw


@njit(cache=True)
def winding_temperature_rate(i_a, i_b, i_c, t_w, p):
    """dT_w/dt [K/s] = (R(T_w) sum i^2 - (T_w - T_amb)/R_th) / C_th."""
    p_cu = resistance(t_w, p) * (i_a * i_a + i_b * i_b + i_c * i_c)
    return (p_cu - (t_w - p[MOT_T_AMB]) / p[MOT_R_TH]) / p[MOT_C_TH]


@njit(cache=True)
def rotor_acceleration(t_em, theta_m, omega_m, theta_gb, omega_gb, p):
    """Eq. 12: (domega_m/dt [rad/s^2], T_shaft [N m] passed to the gear shaft)."""
    t_shaft = p[MOT_K_M] * (theta_m - theta_gb) + p[MOT_C_M] * (omega_m - omega_gb)
    acc = (t_em - p[MOT_C_VISC] * omega_m - t_shaft) / p[MOT_I_M]
    return acc, t_shaft
