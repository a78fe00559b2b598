"""One electromechanical brake actuator (EMA): BLDC motor + PWM inverter + gearbox + ball screw + pad
contact, with its load cell, its field-oriented current loop and its force loop.

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, §2.5, eq. 11-13 and Fig. 9 ("a sequence
of proportional-integrative controllers operated on the force control loop and the current control
loop of each brushless motor", "second order transfer functions ... of the load cell", "the model
of the employed A/D converters"). Field-oriented control after Krishnan, *Permanent Magnet
Synchronous and Brushless DC Motor Drives*, ch. 3 and 7.

Plant (continuous states, RK4 on substeps h = dt/n_sub):
    eq. 11  three phase currents, bldc_motor.current_derivatives (pole voltages from inverter);
            winding temperature, bldc_motor.winding_temperature_rate
    eq. 12  rotor theta_m, omega_m, bldc_motor.rotor_acceleration
    eq. 13  gear shaft theta_gb, omega_gb, gearbox.gear_acceleration
            screw theta_rs, omega_rs and ram x_rs, v_rs, ball_screw.screw_accelerations
            pad force on the stack F = brake_stack.pad_force(x_rs, v_rs, x_stack, v_stack)
    sensors Hall angle channel (inverter.hall_observer_derivatives), load cell second order
            F_lc'' = w_lc^2 (F - F_lc) - 2 zeta_lc w_lc F_lc'   (measures the pad force)

Controls (discrete, held between ticks; ticks on the global substep counter, so the periods
1/f_current and 1/f_force must be whole numbers of substeps, check_rates()):
    force loop, every 1/f_force:   F_m = ADC(F_lc) (bits lc_bits over +-lc_range, clipped)
        e = F_cmd - F_m,  F_cmd clipped at >= 0 (a brake only pushes)
        I_F += ki_f e T_f   while F_m > f_contact (in contact), I_F = 0 in free travel
        i_q,ref = clip(kp_f e + I_F - kv omega_hat_m, +-i_max)   (conditional integration: I_F
        is not advanced while i_q,ref is clipped in the direction of e; |I_F| <= i_max)
        The speed term kv omega_hat_m damps the ram on the stack stiffness (reflected inertia of
        the motor ~ 6 t at the ram) and sets the free-travel speed kp_f F_cmd / kv across the gap.
    current loop, every 1/f_current:  i_a, i_b by ADC (i_bits over +-i_range), i_c = -i_a - i_b;
        (i_d, i_q) = Park(i, theta_hat);  PI on i_d (ref 0) and i_q (ref i_q,ref):
        v_d = kp_i e_d + I_d - omega_hat L_eq i_q,  v_q = kp_i e_q + I_q + omega_hat (L_eq i_d + lambda_m)
        |v_dq| <= m_max V_dc/2 (scaled; the integrators hold while limited), inverse Park at
        theta_hat + omega_hat T_c/2 (middle of the application period), duties by
        inverter.duty_from_voltage. The voltage is applied from the tick on (no computation delay).

Kernels (state: float64 array of EMA_N_STATE, EMA_S_* indices; p = EmaParams.as_array();
out: float64 array of at least EMA_N_OUT, EMA_O_* indices):
    ema_step(state, force_cmd, x_stack, v_stack, p, dt, n_sub, out)
        force command [N]; the stack (disks) moves as x_stack + v_stack t over the step [m, m/s]
    ema_step_current(state, iq_cmd, x_stack, v_stack, p, dt, n_sub, out)   i_q command [A]
    ema_step_locked(state, iq_cmd, p, dt, n_sub, out)                      locked rotor test
    outputs: pad force on the stack at the end of the step and its mean over the step [N], i_q, i_d
    (true currents, true angle) [A], motor speed [rad/s], i_q reference [A], measured force [N],
    ram position [m], electromagnetic torque [N m], winding temperature [K], mean electrical power
    into the motor [W].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..layout import Layout
from . import ball_screw as bs
from . import bldc_motor as bm
from . import brake_stack as st
from . import gearbox as gb
from . import inverter as inv
from ._validation import check_fields, check_type

__all__ = [
    "CTL_F_CURRENT", "CTL_KP_I", "CTL_KI_I", "CTL_I_MAX", "CTL_F_FORCE", "CTL_KP_F", "CTL_KI_F",
    "CTL_KV", "CTL_F_CONTACT", "CTL_LC_WN", "CTL_LC_ZETA", "CTL_LC_BITS", "CTL_LC_RANGE",
    "CTL_I_BITS", "CTL_I_RANGE", "CTL_N_PARAMS", "EmaControlParams", "EmaParams",
    "EMA_OFF_MOT", "EMA_OFF_INV", "EMA_OFF_GB", "EMA_OFF_BS", "EMA_OFF_PAD", "EMA_OFF_CTL",
    "EMA_N_PARAMS",
    "EMA_S_IA", "EMA_S_IB", "EMA_S_IC", "EMA_S_TW", "EMA_S_TH_M", "EMA_S_W_M", "EMA_S_TH_GB",
    "EMA_S_W_GB", "EMA_S_TH_RS", "EMA_S_W_RS", "EMA_S_X_RS", "EMA_S_V_RS", "EMA_S_TH_HAT",
    "EMA_S_W_HAT", "EMA_S_F_LC", "EMA_S_DF_LC", "EMA_N_CONT", "EMA_S_INT_D", "EMA_S_INT_Q",
    "EMA_S_INT_F", "EMA_S_IQ_REF", "EMA_S_DUTY_A", "EMA_S_DUTY_B", "EMA_S_DUTY_C", "EMA_S_F_MEAS",
    "EMA_S_ID_MEAS", "EMA_S_IQ_MEAS", "EMA_S_TICK", "EMA_N_STATE",
    "EMA_O_FORCE", "EMA_O_FORCE_MEAN", "EMA_O_IQ", "EMA_O_ID", "EMA_O_SPEED", "EMA_O_IQ_REF",
    "EMA_O_F_MEAS", "EMA_O_X_RS", "EMA_O_TORQUE", "EMA_O_T_W", "EMA_O_P_ELEC", "EMA_N_OUT",
    "ema_initial_state", "check_rates", "ema_step", "ema_step_current", "ema_step_locked",
    "quantize", "Ema",
]

# ---- state indices: continuous (integrated) first, then the discrete controller memory ------
EMA_S_IA = 0        # phase currents [A]
EMA_S_IB = 1
EMA_S_IC = 2
EMA_S_TW = 3        # winding temperature [K]
EMA_S_TH_M = 4      # motor angle [rad], speed [rad/s]
EMA_S_W_M = 5
EMA_S_TH_GB = 6     # gear input shaft angle [rad], speed [rad/s]
EMA_S_W_GB = 7
EMA_S_TH_RS = 8     # screw angle [rad], speed [rad/s]
EMA_S_W_RS = 9
EMA_S_X_RS = 10     # ram position [m], speed [m/s] (0 = retracted, gap g0 to the disks)
EMA_S_V_RS = 11
EMA_S_TH_HAT = 12   # Hall-channel electrical angle [rad] and speed [rad/s] estimates
EMA_S_W_HAT = 13
EMA_S_F_LC = 14     # load-cell output [N] and its rate [N/s]
EMA_S_DF_LC = 15
EMA_N_CONT = 16
EMA_S_INT_D = 16    # current PI integrators [V]
EMA_S_INT_Q = 17
EMA_S_INT_F = 18    # force PI integrator [A]
EMA_S_IQ_REF = 19   # held i_q reference [A]
EMA_S_DUTY_A = 20   # held PWM duties [-]
EMA_S_DUTY_B = 21
EMA_S_DUTY_C = 22
EMA_S_F_MEAS = 23   # last A/D force sample [N]
EMA_S_ID_MEAS = 24  # last measured i_d, i_q [A]
EMA_S_IQ_MEAS = 25
EMA_S_TICK = 26     # global substep counter (schedules the controller ticks and the PWM carrier)
EMA_N_STATE = 27

# ---- output indices ----------------------------------------------------------------------------
EMA_O_FORCE = 0
EMA_O_FORCE_MEAN = 1
EMA_O_IQ = 2
EMA_O_ID = 3
EMA_O_SPEED = 4
EMA_O_IQ_REF = 5
EMA_O_F_MEAS = 6
EMA_O_X_RS = 7
EMA_O_TORQUE = 8
EMA_O_T_W = 9
EMA_O_P_ELEC = 10
EMA_N_OUT = 11

MODE_FORCE = 0
MODE_CURRENT = 1
MODE_LOCKED = 2


@dataclass(frozen=True)
class EmaControlParams:
    """f_current current-loop rate [Hz]; kp_i [V/A], ki_i [V/(A s)] current PI; i_max current limit
    [A]; f_force force-loop rate [Hz]; kp_f [A/N], ki_f [A/(N s)] force PI; kv speed damping
    [A s/rad] (>= 0); f_contact contact threshold of the force integrator [N] (>= 0); lc_wn [rad/s],
    lc_zeta [-] load-cell second order; lc_bits [-], lc_range [N] force A/D (bipolar +-range);
    i_bits [-], i_range [A] phase-current A/D."""

    f_current: float
    kp_i: float
    ki_i: float
    i_max: float
    f_force: float
    kp_f: float
    ki_f: float
    kv: float
    f_contact: float
    lc_wn: float
    lc_zeta: float
    lc_bits: float
    lc_range: float
    i_bits: float
    i_range: float

    def __post_init__(self) -> None:
        check_fields(self, nonneg=("ki_i", "ki_f", "kv", "f_contact"), integer=("lc_bits", "i_bits"))

    @classmethod
    def baseline(cls, motor: bm.BldcMotorParams | None = None, bandwidth_hz: float = 1000.0) -> "EmaControlParams":
        m = motor if motor is not None else bm.BldcMotorParams.baseline()
        w_c = 2.0 * math.pi * bandwidth_hz
        return cls(
            f_current=20e3,                     # double-update sampling at the valleys and peaks of the 10 kHz carrier
            kp_i=w_c * m.l_eq,                  # pole-zero cancellation: kp = w_c L_eq (1 kHz design -> 17 V/A)
            ki_i=w_c * m.resistance(m.t_amb),   # ki = w_c R(T_amb): the PI zero on the hot R/L pole
            i_max=8.0,                          # 1.7 N m peak motor torque -> ~27 kN at the ram (overload margin 2.7x)
            f_force=2e3,                        # force loop 2 kHz: 100x its ~15 Hz bandwidth, 10x below the current loop
            kp_f=4.0e-4,                        # 4 A per 10 kN error; with kv a ~13 Hz, zeta ~0.8 loop on the 4-EMA stack
            ki_f=1.2e-2,                        # integral corner ki/kp = 30 rad/s (5 Hz), removes the friction/stiffness droop
            kv=1.0e-2,                          # 2.1e-3 N m s/rad of damping on the 1.6e-5 kg m^2 drive; 20 mm/s free travel at 10 kN cmd
            f_contact=100.0,                    # 1 % of the rated 10 kN (10 A/D counts): integrate only in contact
            lc_wn=2.0 * math.pi * 1000.0,       # strain-gauge load cell + conditioning, 1 kHz
            lc_zeta=0.7,                        # conditioning filter damping
            lc_bits=12.0,                       # 12-bit A/D of the actuator controller
            lc_range=20e3,                      # +-20 kN span (2x rated): 9.8 N per count
            i_bits=12.0,                        # 12-bit phase-current A/D
            i_range=20.0,                       # +-20 A span: 9.8 mA per count
        )

    def as_array(self) -> np.ndarray:
        return CTL.pack(self)


# ---- EmaControlParams.as_array() layout and its index constants -------------------------------
CTL = Layout.of(EmaControlParams)
CTL_F_CURRENT = CTL["f_current"]      # Hz, current-loop rate
CTL_KP_I = CTL["kp_i"]                # V/A, current PI
CTL_KI_I = CTL["ki_i"]                # V/(A s)
CTL_I_MAX = CTL["i_max"]              # A, current limit
CTL_F_FORCE = CTL["f_force"]          # Hz, force-loop rate
CTL_KP_F = CTL["kp_f"]                # A/N, force PI
CTL_KI_F = CTL["ki_f"]                # A/(N s)
CTL_KV = CTL["kv"]                    # A s/rad, speed damping
CTL_F_CONTACT = CTL["f_contact"]      # N, contact threshold of the force integrator
CTL_LC_WN = CTL["lc_wn"]              # rad/s, load-cell second order
CTL_LC_ZETA = CTL["lc_zeta"]          # -
CTL_LC_BITS = CTL["lc_bits"]          # -, force A/D bits
CTL_LC_RANGE = CTL["lc_range"]        # N, force A/D range (bipolar +-range)
CTL_I_BITS = CTL["i_bits"]            # -, phase-current A/D bits
CTL_I_RANGE = CTL["i_range"]          # A, phase-current A/D range
CTL_N_PARAMS = CTL.n


@dataclass(frozen=True)
class EmaParams:
    """One EMA: motor, inverter, gearbox, ball screw, its pad contact with the disks, its controls."""

    motor: bm.BldcMotorParams = field(default_factory=bm.BldcMotorParams.baseline)
    inverter: inv.InverterParams = field(default_factory=inv.InverterParams.baseline)
    gearbox: gb.GearboxParams = field(default_factory=gb.GearboxParams.baseline)
    screw: bs.BallScrewParams = field(default_factory=bs.BallScrewParams.baseline)
    pad: st.PadContactParams = field(default_factory=st.PadContactParams.baseline)
    control: EmaControlParams = field(default_factory=EmaControlParams.baseline)

    def __post_init__(self) -> None:
        check_type("EmaParams", "motor", self.motor, bm.BldcMotorParams)
        check_type("EmaParams", "inverter", self.inverter, inv.InverterParams)
        check_type("EmaParams", "gearbox", self.gearbox, gb.GearboxParams)
        check_type("EmaParams", "screw", self.screw, bs.BallScrewParams)
        check_type("EmaParams", "pad", self.pad, st.PadContactParams)
        check_type("EmaParams", "control", self.control, EmaControlParams)

    @classmethod
    def baseline(cls, switching: bool = False) -> "EmaParams":
        return cls(inverter=inv.InverterParams.baseline(switching=switching))

    def as_array(self) -> np.ndarray:
        """Flat float64 array: motor, inverter, gearbox, screw, pad, control blocks (EMA_OFF_*)."""
        return EMA.pack(self)

    @property
    def ram_per_motor_rad(self) -> float:
        """Ram travel per motor radian, lead / (2 pi tau) [m/rad]."""
        return self.screw.lead / (2.0 * math.pi * self.gearbox.ratio)

    @property
    def force_per_amp(self) -> float:
        """Steady forward-driving ram force per ampere of i_q, K_t eta_gb eta_s / (lead/(2 pi tau)) [N/A]."""
        return self.motor.torque_constant * self.gearbox.eta_gb * self.screw.eta_s / self.ram_per_motor_rad


# ---- EmaParams.as_array() layout: the component blocks, their offsets ---------------------------
EMA = Layout(("motor", bm.MOT), ("inverter", inv.INV), ("gearbox", gb.GB), ("screw", bs.BS),
             ("pad", st.PAD), ("control", CTL))
EMA_OFF_MOT = EMA["motor"]         # BldcMotorParams.as_array()
EMA_OFF_INV = EMA["inverter"]      # InverterParams.as_array()
EMA_OFF_GB = EMA["gearbox"]        # GearboxParams.as_array()
EMA_OFF_BS = EMA["screw"]          # BallScrewParams.as_array()
EMA_OFF_PAD = EMA["pad"]           # PadContactParams.as_array()
EMA_OFF_CTL = EMA["control"]       # EmaControlParams.as_array()
EMA_N_PARAMS = EMA.n


def ema_initial_state(p: np.ndarray, t_w0: float | None = None) -> np.ndarray:
    """Rest state: no current, ram retracted (pad gap open), duties 0.5, T_w = t_w0 (default T_amb)."""
    s = np.zeros(EMA_N_STATE, dtype=np.float64)
    s[EMA_S_TW] = p[EMA_OFF_MOT + bm.MOT_T_AMB] if t_w0 is None else float(t_w0)
    s[EMA_S_DUTY_A] = 0.5
    s[EMA_S_DUTY_B] = 0.5
    s[EMA_S_DUTY_C] = 0.5
    return s


def _ticks(f, h):
    n = 1.0 / (f * h)
    return n, int(round(n))


def check_rates(p: np.ndarray, dt: float, n_sub: int) -> tuple[int, int]:
    """Check that the current and force periods are whole numbers of substeps dt/n_sub; returns
    (substeps per current tick, substeps per force tick). Raises ValueError otherwise."""
    if not (dt > 0.0 and math.isfinite(dt)):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    if int(n_sub) != n_sub or n_sub < 1:
        raise ValueError(f"n_sub must be a whole number >= 1, got {n_sub!r}")
    h = dt / n_sub
    out = []
    for name, idx in (("f_current", CTL_F_CURRENT), ("f_force", CTL_F_FORCE)):
        n, k = _ticks(p[EMA_OFF_CTL + idx], h)
        if k < 1 or abs(n - k) > 1e-6 * k:
            raise ValueError(f"EmaControlParams.{name}: period {1.0 / p[EMA_OFF_CTL + idx]:g} s is not a whole "
                             f"number of substeps {h:g} s (dt {dt:g} s / n_sub {n_sub})")
        out.append(k)
    return out[0], out[1]


@njit(cache=True)
def quantize(x, bits, full_range):
    """Bipolar A/D: round to the LSB 2 range / 2^bits, clip to [-range, range - LSB]."""
    lsb = 2.0 * full_range / 2.0 ** bits
    q = lsb * math.floor(x / lsb + 0.5)
    return min(max(q, -full_range), full_range - lsb)


@njit(cache=True)
def _ema_rhs(y, vp, x_eb, v_eb, p, locked, dy):
    """Derivatives of the EMA_N_CONT continuous states into dy; returns (pad force [N], T_em [N m])."""
    pm = p[EMA_OFF_MOT:EMA_OFF_INV]
    pi_ = p[EMA_OFF_INV:EMA_OFF_GB]
    pg = p[EMA_OFF_GB:EMA_OFF_BS]
    pb = p[EMA_OFF_BS:EMA_OFF_PAD]
    pd = p[EMA_OFF_PAD:EMA_OFF_CTL]
    pc = p[EMA_OFF_CTL:EMA_N_PARAMS]
    pp = pm[bm.MOT_POLE_PAIRS]
    th_el = pp * y[EMA_S_TH_M]
    w_el = pp * y[EMA_S_W_M]
    ia = y[EMA_S_IA]
    ib = y[EMA_S_IB]
    ic = y[EMA_S_IC]
    t_em, dtw = bm.electrical_derivatives(vp[0], vp[1], vp[2], ia, ib, ic, th_el, w_el, y[EMA_S_TW], pm, dy)
    dy[EMA_S_TW] = dtw
    f_pad = st.pad_force(y[EMA_S_X_RS], y[EMA_S_V_RS], x_eb, v_eb, pd)
    if locked:
        for k in range(EMA_S_TH_M, EMA_S_V_RS + 1):
            dy[k] = 0.0
    else:
        dw_m, t_shaft = bm.rotor_acceleration(t_em, y[EMA_S_TH_M], y[EMA_S_W_M], y[EMA_S_TH_GB], y[EMA_S_W_GB], pm)
        t_mesh = gb.mesh_torque(y[EMA_S_TH_GB], y[EMA_S_W_GB], y[EMA_S_TH_RS], y[EMA_S_W_RS], pg)
        dw_gb = gb.gear_acceleration(t_shaft, t_mesh, y[EMA_S_W_GB], pg)
        f_s = bs.screw_force(y[EMA_S_TH_RS], y[EMA_S_W_RS], y[EMA_S_X_RS], y[EMA_S_V_RS], pb)
        dw_rs, dv_rs = bs.screw_accelerations(t_mesh, f_s, f_pad, y[EMA_S_W_RS], y[EMA_S_V_RS], pb)
        dy[EMA_S_TH_M] = y[EMA_S_W_M]
        dy[EMA_S_W_M] = dw_m
        dy[EMA_S_TH_GB] = y[EMA_S_W_GB]
        dy[EMA_S_W_GB] = dw_gb
        dy[EMA_S_TH_RS] = y[EMA_S_W_RS]
        dy[EMA_S_W_RS] = dw_rs
        dy[EMA_S_X_RS] = y[EMA_S_V_RS]
        dy[EMA_S_V_RS] = dv_rs
    dth, dw = inv.hall_observer_derivatives(th_el, y[EMA_S_TH_HAT], y[EMA_S_W_HAT],
                                            pi_[inv.INV_HALL_WN], pi_[inv.INV_HALL_ZETA])
    dy[EMA_S_TH_HAT] = dth
    dy[EMA_S_W_HAT] = dw
    wn = pc[CTL_LC_WN]
    dy[EMA_S_F_LC] = y[EMA_S_DF_LC]
    dy[EMA_S_DF_LC] = wn * wn * (f_pad - y[EMA_S_F_LC]) - 2.0 * pc[CTL_LC_ZETA] * wn * y[EMA_S_DF_LC]
    return f_pad, t_em


@njit(cache=True)
def _force_tick(s, f_cmd, p, t_f):
    """Force PI (with speed damping) -> held i_q reference."""
    pc = p[EMA_OFF_CTL:EMA_N_PARAMS]
    f_m = quantize(s[EMA_S_F_LC], pc[CTL_LC_BITS], pc[CTL_LC_RANGE])
    s[EMA_S_F_MEAS] = f_m
    e = max(f_cmd, 0.0) - f_m
    i_max = pc[CTL_I_MAX]
    w_m = s[EMA_S_W_HAT] / p[EMA_OFF_MOT + bm.MOT_POLE_PAIRS]
    if f_m > pc[CTL_F_CONTACT]:
        integ = s[EMA_S_INT_F] + pc[CTL_KI_F] * e * t_f
        integ = min(max(integ, -i_max), i_max)
    else:
        integ = 0.0
    iq = pc[CTL_KP_F] * e + integ - pc[CTL_KV] * w_m
    if iq > i_max:
        iq = i_max
        if e > 0.0 and integ > s[EMA_S_INT_F] and f_m > pc[CTL_F_CONTACT]:
            integ = s[EMA_S_INT_F]
    elif iq < -i_max:
        iq = -i_max
        if e < 0.0 and integ < s[EMA_S_INT_F] and f_m > pc[CTL_F_CONTACT]:
            integ = s[EMA_S_INT_F]
    s[EMA_S_INT_F] = integ
    s[EMA_S_IQ_REF] = iq


@njit(cache=True)
def _current_tick(s, p, t_c, v3):
    """Field-oriented PI current loop -> held PWM duties."""
    pm = p[EMA_OFF_MOT:EMA_OFF_INV]
    pi_ = p[EMA_OFF_INV:EMA_OFF_GB]
    pc = p[EMA_OFF_CTL:EMA_N_PARAMS]
    ia = quantize(s[EMA_S_IA], pc[CTL_I_BITS], pc[CTL_I_RANGE])
    ib = quantize(s[EMA_S_IB], pc[CTL_I_BITS], pc[CTL_I_RANGE])
    ic = -ia - ib
    th = s[EMA_S_TH_HAT]
    w = s[EMA_S_W_HAT]
    i_d, i_q = bm.park(ia, ib, ic, th)
    s[EMA_S_ID_MEAS] = i_d
    s[EMA_S_IQ_MEAS] = i_q
    e_d = -i_d
    e_q = s[EMA_S_IQ_REF] - i_q
    l_eq = bm.effective_inductance(pm)
    kp = pc[CTL_KP_I]
    int_d = s[EMA_S_INT_D] + pc[CTL_KI_I] * e_d * t_c
    int_q = s[EMA_S_INT_Q] + pc[CTL_KI_I] * e_q * t_c
    v_d = kp * e_d + int_d - w * l_eq * i_q
    v_q = kp * e_q + int_q + w * (l_eq * i_d + pm[bm.MOT_LAMBDA_M])
    v_max = inv.voltage_limit(pi_)
    mag = math.sqrt(v_d * v_d + v_q * v_q)
    if mag > v_max:
        scale = v_max / mag
        v_d *= scale
        v_q *= scale
    else:
        s[EMA_S_INT_D] = int_d
        s[EMA_S_INT_Q] = int_q
    bm.inv_park(v_d, v_q, th + 0.5 * w * t_c, v3)
    v_dc = pi_[inv.INV_V_DC]
    s[EMA_S_DUTY_A] = min(max(0.5 + v3[0] / v_dc, 0.0), 1.0)
    s[EMA_S_DUTY_B] = min(max(0.5 + v3[1] / v_dc, 0.0), 1.0)
    s[EMA_S_DUTY_C] = min(max(0.5 + v3[2] / v_dc, 0.0), 1.0)


@njit(cache=True)
def _ema_controls(s, cmd, mode, p, h, vp):
    """Controller ticks due at this substep, then the pole voltages over it into vp[0:3]."""
    pc = p[EMA_OFF_CTL:EMA_N_PARAMS]
    k = int(s[EMA_S_TICK])
    n_c = int(1.0 / (pc[CTL_F_CURRENT] * h) + 0.5)
    n_f = int(1.0 / (pc[CTL_F_FORCE] * h) + 0.5)
    if n_c < 1:
        n_c = 1
    if n_f < 1:
        n_f = 1
    if mode == MODE_FORCE:
        if k % n_f == 0:
            _force_tick(s, cmd, p, n_f * h)
    elif k % n_c == 0:
        i_max = pc[CTL_I_MAX]
        s[EMA_S_IQ_REF] = min(max(cmd, -i_max), i_max)
    if k % n_c == 0:
        _current_tick(s, p, n_c * h, vp)
    t0 = k * h
    inv.pole_voltages(s[EMA_S_DUTY_A], s[EMA_S_DUTY_B], s[EMA_S_DUTY_C], t0, t0 + h,
                      p[EMA_OFF_INV:EMA_OFF_GB], vp)


@njit(cache=True)
def _ema_outputs(s, p, x_eb, v_eb, f_mean, p_mean, out):
    """Fill out[EMA_O_*] from the state at the end of a step (disks at x_eb, v_eb)."""
    pm = p[EMA_OFF_MOT:EMA_OFF_INV]
    th_el = pm[bm.MOT_POLE_PAIRS] * s[EMA_S_TH_M]
    i_d, i_q = bm.park(s[EMA_S_IA], s[EMA_S_IB], s[EMA_S_IC], th_el)
    out[EMA_O_FORCE] = st.pad_force(s[EMA_S_X_RS], s[EMA_S_V_RS], x_eb, v_eb, p[EMA_OFF_PAD:EMA_OFF_CTL])
    out[EMA_O_FORCE_MEAN] = f_mean
    out[EMA_O_IQ] = i_q
    out[EMA_O_ID] = i_d
    out[EMA_O_SPEED] = s[EMA_S_W_M]
    out[EMA_O_IQ_REF] = s[EMA_S_IQ_REF]
    out[EMA_O_F_MEAS] = s[EMA_S_F_MEAS]
    out[EMA_O_X_RS] = s[EMA_S_X_RS]
    out[EMA_O_TORQUE] = bm.electromagnetic_torque(s[EMA_S_IA], s[EMA_S_IB], s[EMA_S_IC], th_el, pm)
    out[EMA_O_T_W] = s[EMA_S_TW]
    out[EMA_O_P_ELEC] = p_mean


@njit(cache=True)
def _ema_advance(s, cmd, mode, x_stack, v_stack, p, dt, n_sub, out):
    """Advance one EMA over dt against a stack moving as x_stack + v_stack t (RK4 substeps)."""
    nc = EMA_N_CONT
    h = dt / n_sub
    locked = mode == MODE_LOCKED
    y0 = np.empty(nc)
    yt = np.empty(nc)
    k1 = np.empty(nc)
    k2 = np.empty(nc)
    k3 = np.empty(nc)
    k4 = np.empty(nc)
    vp = np.empty(3)
    f_acc = 0.0
    p_acc = 0.0
    for j in range(n_sub):
        _ema_controls(s, cmd, mode, p, h, vp)
        t = j * h
        for k in range(nc):
            y0[k] = s[k]
        f1, _ = _ema_rhs(y0, vp, x_stack + v_stack * t, v_stack, p, locked, k1)
        for k in range(nc):
            yt[k] = y0[k] + 0.5 * h * k1[k]
        f2, _ = _ema_rhs(yt, vp, x_stack + v_stack * (t + 0.5 * h), v_stack, p, locked, k2)
        for k in range(nc):
            yt[k] = y0[k] + 0.5 * h * k2[k]
        f3, _ = _ema_rhs(yt, vp, x_stack + v_stack * (t + 0.5 * h), v_stack, p, locked, k3)
        for k in range(nc):
            yt[k] = y0[k] + h * k3[k]
        f4, _ = _ema_rhs(yt, vp, x_stack + v_stack * (t + h), v_stack, p, locked, k4)
        for k in range(nc):
            s[k] = y0[k] + (h / 6.0) * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k])
        f_acc += (f1 + 2.0 * f2 + 2.0 * f3 + f4) / 6.0
        p_acc += 0.5 * (vp[0] * (y0[0] + s[0]) + vp[1] * (y0[1] + s[1]) + vp[2] * (y0[2] + s[2]))
        s[EMA_S_TICK] += 1.0
    _ema_outputs(s, p, x_stack + v_stack * dt, v_stack, f_acc / n_sub, p_acc / n_sub, out)


@njit(cache=True)
def ema_step(state, force_cmd, x_stack, v_stack, p, dt, n_sub, out):
    """One base step dt [s] of an EMA in force control: force_cmd [N]; the disks at x_stack [m]
    moving at v_stack [m/s] over the step; n_sub RK4 substeps. Updates state, fills out (EMA_O_*)."""
    _ema_advance(state, force_cmd, MODE_FORCE, x_stack, v_stack, p, dt, n_sub, out)


@njit(cache=True)
def ema_step_current(state, iq_cmd, x_stack, v_stack, p, dt, n_sub, out):
    """As ema_step with the force loop open: iq_cmd [A] goes straight to the current loop."""
    _ema_advance(state, iq_cmd, MODE_CURRENT, x_stack, v_stack, p, dt, n_sub, out)


@njit(cache=True)
def ema_step_locked(state, iq_cmd, p, dt, n_sub, out):
    """Locked-rotor test: current loop on iq_cmd [A] with the mechanics held where they are."""
    _ema_advance(state, iq_cmd, MODE_LOCKED, 1.0, 0.0, p, dt, n_sub, out)


class Ema:
    """Stateless EMA object holding its frozen parameters; the state array is the caller's."""

    def __init__(self, params: EmaParams | None = None):
        self.params = params if params is not None else EmaParams.baseline()
        self.p = self.params.as_array()

    def initial_state(self, t_w0: float | None = None) -> np.ndarray:
        return ema_initial_state(self.p, t_w0)

    def check_rates(self, dt: float, n_sub: int) -> tuple[int, int]:
        return check_rates(self.p, dt, n_sub)

    def step(self, state, force_cmd, x_stack, v_stack, dt, n_sub, out=None) -> np.ndarray:
        if out is None:
            out = np.zeros(EMA_N_OUT)
        ema_step(state, float(force_cmd), float(x_stack), float(v_stack), self.p, float(dt), int(n_sub), out)
        return out
