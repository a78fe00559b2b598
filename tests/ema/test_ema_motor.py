"""BLDC motor (eq. 11-12): torque constant, locked-rotor L/R, R(T_w), Park transform, L matrix."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from actuators.ema import bldc_motor as bm
from actuators.ema.ema import (EMA_N_OUT, EMA_O_IQ, EMA_O_TORQUE, EMA_S_TH_HAT, EMA_S_TH_M, EmaParams,
                               ema_initial_state, ema_step_locked)

MOTOR = bm.BldcMotorParams.baseline()
PM = MOTOR.as_array()


@pytest.mark.parametrize("theta_m", [0.0, 0.7, 2.0])
def test_locked_rotor_torque_per_ampere_is_kt(theta_m):
    """Steady torque / commanded i_q = K_t = 1.5 p lambda_m within 1 % (locked rotor, current loop on)."""
    p = EmaParams.baseline().as_array()
    s = ema_initial_state(p)
    s[EMA_S_TH_M] = theta_m
    s[EMA_S_TH_HAT] = MOTOR.pole_pairs * theta_m
    out = np.zeros(EMA_N_OUT)
    iq_cmd = 3.0
    for _ in range(200):                           # 20 ms = 14 electrical time constants
        ema_step_locked(s, iq_cmd, p, 1e-4, 10, out)
    k_t = 1.5 * MOTOR.pole_pairs * MOTOR.lambda_m
    assert out[EMA_O_TORQUE] / iq_cmd == pytest.approx(k_t, rel=0.01)
    # and the torque of eq. 12 (sum dphi/dtheta_m i) is exactly K_t times the true i_q
    assert out[EMA_O_TORQUE] == pytest.approx(k_t * out[EMA_O_IQ], rel=1e-12)


def test_locked_rotor_time_constant_from_voltage_step():
    """Voltage step on the d axis, rotor locked: i(t) = V/R (1 - exp(-t/tau)), tau = L_eq / R(T_w)
    within 2 %, with R at the winding temperature T_w = 80 degC (steady V/I = R(T_w) within 0.5 %)."""
    t_w = 353.15
    v = 10.0
    h = 1e-6
    i = np.zeros(3)
    di = np.zeros(3)
    k = np.zeros((4, 3))
    ts, ia = [0.0], [0.0]
    n = 15000                                      # 15 ms, > 10 tau
    for j in range(n):                             # RK4 on the eq. 11 kernel, theta_el = 0, omega = 0
        for st in range(4):
            c = (0.0, 0.5, 0.5, 1.0)[st]
            y = i + c * h * (k[st - 1] if st else 0.0)
            bm.current_derivatives(v, -0.5 * v, -0.5 * v, y[0], y[1], y[2], 0.0, 0.0, t_w, PM, di)
            k[st] = di
        i = i + h / 6.0 * (k[0] + 2 * k[1] + 2 * k[2] + k[3])
        ts.append((j + 1) * h)
        ia.append(i[0])
    ts, ia = np.array(ts), np.array(ia)
    r_tw = MOTOR.resistance(t_w)
    assert v / ia[-1] == pytest.approx(r_tw, rel=5e-3)
    target = (1.0 - math.exp(-1.0)) * ia[-1]
    j = int(np.argmax(ia >= target))
    tau = ts[j - 1] + (target - ia[j - 1]) / (ia[j] - ia[j - 1]) * h
    print(f"L/R: measured {tau * 1e3:.4f} ms, L_eq/R(T_w) {MOTOR.l_eq / r_tw * 1e3:.4f} ms")
    assert tau == pytest.approx(MOTOR.l_eq / r_tw, rel=0.02)
    assert abs(i.sum()) < 1e-9                     # isolated star point: currents sum to zero


def test_resistance_follows_copper_coefficient():
    """R(T_w) = R_20 (1 + 0.00393 (T_w - 293.15)) exactly (rel 1e-12)."""
    for t_w in (233.15, 293.15, 373.15):
        assert bm.resistance(t_w, PM) == pytest.approx(1.8 * (1 + 0.00393 * (t_w - 293.15)), rel=1e-12)


def test_inductance_matrix_on_balanced_currents_is_l_eq():
    """The circulant L (self L_ls + L_s, mutual -M) maps zero-sum currents to L_eq i (rel 1e-12)."""
    lm = bm.inductance_matrix(PM)
    x = np.array([1.0, -0.3, -0.7])
    assert lm @ x == pytest.approx(bm.effective_inductance(PM) * x, rel=1e-12)
    assert lm[0, 1] == -MOTOR.m_mutual and lm[0, 0] == MOTOR.l_leak + MOTOR.l_s


@settings(max_examples=50, deadline=None)
@given(hst.floats(-50.0, 50.0), hst.floats(-20.0, 20.0), hst.floats(-20.0, 20.0))
def test_park_round_trip_and_torque_identity(theta, d, q):
    """inv_park then park returns (d, q) (abs 1e-9); T_em(abc) = 1.5 p lambda_m i_q (abs 1e-9)."""
    abc = np.zeros(3)
    bm.inv_park(d, q, theta, abc)
    assert abs(abc.sum()) < 1e-9
    d2, q2 = bm.park(abc[0], abc[1], abc[2], theta)
    assert d2 == pytest.approx(d, abs=1e-9) and q2 == pytest.approx(q, abs=1e-9)
    t_em = bm.electromagnetic_torque(abc[0], abc[1], abc[2], theta, PM)
    assert t_em == pytest.approx(bm.torque_constant(PM) * q, abs=1e-9)
    # the one-pass kernel used by the EMA agrees with the separate kernels
    di1, di2 = np.zeros(3), np.zeros(3)
    bm.current_derivatives(10.0, -3.0, 1.0, abc[0], abc[1], abc[2], theta, 300.0, 330.0, PM, di1)
    t2, _ = bm.electrical_derivatives(10.0, -3.0, 1.0, abc[0], abc[1], abc[2], theta, 300.0, 330.0, PM, di2)
    assert di2 == pytest.approx(di1, rel=1e-12, abs=1e-9) and t2 == pytest.approx(t_em, abs=1e-9)


def test_back_emf_is_flux_derivative():
    """e_abc = d phi_abc / dt by central difference (rel 1e-6)."""
    th, w, dt = 0.4, 800.0, 1e-7
    f1, f2, e = np.zeros(3), np.zeros(3), np.zeros(3)
    bm.flux_linkage(th - w * dt, MOTOR.lambda_m, f1)
    bm.flux_linkage(th + w * dt, MOTOR.lambda_m, f2)
    bm.back_emf(th, w, MOTOR.lambda_m, e)
    assert e == pytest.approx((f2 - f1) / (2 * dt), rel=1e-6)


@pytest.mark.parametrize("open_phase", [0, 1, 2])
@given(theta=hst.floats(-10.0, 10.0), omega=hst.floats(-900.0, 900.0), i=hst.floats(-8.0, 8.0),
       v=hst.lists(hst.floats(-135.0, 135.0), min_size=3, max_size=3))
@settings(max_examples=40, deadline=None)
def test_open_phase_is_one_series_loop_of_the_other_two(open_phase, theta, omega, i, v):
    """Phase j open: di_j/dt = 0, the two others carry one loop current (di_k = -di_l to the last bits) that obeys KVL
    around the loop, v_k - v_l = R (i_k - i_l) + 2 L_eq di_k/dt + e_k - e_l (to 1e-9 relative), and the
    torque of eq. 12 is that loop's: with a open T = sqrt(3) p lambda_m cos(theta_el) i_b (and cyclically)."""
    pm = bm.BldcMotorParams(**{**MOTOR.__dict__, "open_phase": float(open_phase)}).as_array()
    k, l_ = [c for c in range(3) if c != open_phase]
    cur = np.zeros(3)
    cur[k], cur[l_] = i, -i
    t_w = 330.0
    out = np.zeros(3)
    t_em, _ = bm.electrical_derivatives(v[0], v[1], v[2], cur[0], cur[1], cur[2], theta, omega, t_w, pm, out)
    assert out[open_phase] == 0.0 and out[k] == pytest.approx(-out[l_], rel=1e-12, abs=1e-9)
    e = np.zeros(3)
    bm.back_emf(theta, omega, MOTOR.lambda_m, e)
    r, l_eq = MOTOR.resistance(t_w), MOTOR.l_eq
    lhs = v[k] - v[l_]
    rhs = r * (cur[k] - cur[l_]) + 2.0 * l_eq * out[k] + e[k] - e[l_]
    assert lhs == pytest.approx(rhs, rel=1e-9, abs=1e-9 * (abs(lhs) + 135.0))
    # torque: the open phase's term is gone; phase a open, i_b = i: T = sqrt(3) p lambda_m cos(theta) i
    shift = 2.0 * math.pi / 3.0 * open_phase           # the same law, rotated to the open phase
    sign = 1.0 if k == (open_phase + 1) % 3 else -1.0
    expected = sign * math.sqrt(3.0) * MOTOR.pole_pairs * MOTOR.lambda_m * math.cos(theta - shift) * i
    assert t_em == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_a_healthy_motor_is_unchanged_by_the_open_phase_law():
    """open_phase = -1 (healthy): the star point is the mean of the three phases, as eq. 11 writes it."""
    out = np.zeros(3)
    v_n = bm.current_derivatives(100.0, -20.0, 5.0, 1.0, 2.0, -3.0, 0.3, 400.0, 320.0, PM, out)
    assert out.sum() == pytest.approx(0.0, abs=1e-9) and v_n != 0.0
    with pytest.raises(ValueError, match="open_phase must be one of -1, 0, 1, 2"):
        bm.BldcMotorParams(**{**MOTOR.__dict__, "open_phase": 3.0})
