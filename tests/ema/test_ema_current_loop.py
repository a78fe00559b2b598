"""Current loop (FOC PI at 20 kHz), PWM inverter models, Hall angle channel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from actuators.ema import inverter as inv
from actuators.ema.ema import (EMA_N_OUT, EMA_O_IQ, EMA_S_IA, EMA_S_TH_GB, EMA_S_TH_HAT, EMA_S_TH_M,
                               EMA_S_TH_RS, EMA_S_X_RS, EmaParams, ema_initial_state,
                               ema_step_current, ema_step_locked)

DESIGN_HZ = 1000.0   # EmaControlParams.baseline: kp = w_c L_eq, ki = w_c R, w_c = 2 pi 1 kHz


def _locked_response(p, cmd, n, dt, n_sub, theta_m=0.3):
    s = ema_initial_state(p)
    s[EMA_S_TH_M] = theta_m
    s[EMA_S_TH_HAT] = 4.0 * theta_m
    out = np.zeros(EMA_N_OUT)
    iq = np.empty(n)
    for k in range(n):
        ema_step_locked(s, cmd(k * dt), p, dt, n_sub, out)
        iq[k] = out[EMA_O_IQ]
    return iq


def test_current_step_response():
    """Locked rotor, i_q step 0 -> 3 A: 10-90 % rise time 0.25-0.5 ms (first order at 1 kHz: 0.35 ms),
    overshoot < 5 %, steady error < 1 % after 3 ms. Measured: rise ~0.3 ms, overshoot ~0 %."""
    p = EmaParams.baseline().as_array()
    dt = 1e-5                                      # sample every substep
    iq = _locked_response(p, lambda t: 3.0, 500, dt, 1)
    t = (np.arange(500) + 1) * dt
    t10 = t[np.argmax(iq >= 0.3)]
    t90 = t[np.argmax(iq >= 2.7)]
    assert 0.25e-3 <= t90 - t10 <= 0.5e-3
    assert iq.max() < 3.0 * 1.05
    assert abs(iq[300:].mean() - 3.0) < 0.03


def test_current_loop_bandwidth():
    """-3 dB bandwidth of i_q/i_q,ref (locked rotor, 1 A sine on 2 A) within 0.8-1.6 kHz of the
    1 kHz design; measured ~1.2 kHz (zero-order hold and discrete PI lift it). Gain at 100 Hz
    within 0.1 dB of 0 dB."""
    p = EmaParams.baseline().as_array()
    dt = 5e-5                                      # command updated at the 20 kHz current-loop rate
    freqs = np.array([100.0, 600.0, 900.0, 1200.0, 1500.0, 2000.0])
    gains = []
    for f in freqs:
        n = int(round((0.006 + 6.0 / f) / dt))
        iq = _locked_response(p, lambda t, f=f: 2.0 + math.sin(2 * math.pi * f * t), n, dt, 5)
        t = np.arange(n) * dt + dt
        m = t > 0.006
        a = np.column_stack([np.sin(2 * np.pi * f * (t[m] - dt)), np.cos(2 * np.pi * f * (t[m] - dt)), np.ones(m.sum())])
        co = np.linalg.lstsq(a, iq[m], rcond=None)[0]
        gains.append(20 * math.log10(math.hypot(co[0], co[1])))
    gains = np.array(gains)
    assert abs(gains[0]) < 0.1
    assert np.all(np.diff(gains) < 0)
    j = int(np.argmax(gains < -3.0))
    f3 = freqs[j - 1] + (-3.0 - gains[j - 1]) / (gains[j] - gains[j - 1]) * (freqs[j] - freqs[j - 1])
    print(f"current-loop -3 dB bandwidth {f3:.0f} Hz (design {DESIGN_HZ:.0f} Hz)")
    assert 0.8 * DESIGN_HZ <= f3 <= 1.6 * DESIGN_HZ


def _mean_iq(switching, n_sub, free, t_end=0.01, dt=1e-4):
    p = EmaParams.baseline(switching=switching).as_array()
    s = ema_initial_state(p)
    th = 0.3
    s[EMA_S_TH_M] = th
    s[EMA_S_TH_GB] = th
    s[EMA_S_TH_RS] = th / 6.0
    s[EMA_S_X_RS] = th / 6.0 * 2e-3 / (2 * math.pi)
    s[EMA_S_TH_HAT] = 4.0 * th
    out = np.zeros(EMA_N_OUT)
    iq = []
    for _ in range(int(round(t_end / dt))):
        if free:
            ema_step_current(s, 3.0, 0.0, 0.0, p, dt, n_sub, out)   # rotor accelerates, no contact
        else:
            ema_step_locked(s, 3.0, p, dt, n_sub, out)
        iq.append(out[EMA_O_IQ])
    return np.array(iq)


@pytest.mark.parametrize("free", [False, True], ids=["locked", "free-rotor"])
def test_average_and_switching_inverter_agree_on_mean_current(free):
    """Mean i_q over 3-10 ms (whole 10 kHz carrier periods) after a 3 A step: average-value model
    (10 substeps) and sine-triangle switching model (50 substeps, 2 us) agree within 2 % of the
    step (measured < 0.01 %); the step-by-step samples within 5 %."""
    a = _mean_iq(False, 10, free)
    b = _mean_iq(True, 50, free)
    assert abs(a[30:].mean() - b[30:].mean()) < 0.02 * 3.0
    assert np.max(np.abs(a - b)) < 0.05 * 3.0


def test_switching_model_has_carrier_ripple():
    """Sampled every 2 us in steady state, the switching model shows the PWM ripple on i_a
    (peak-to-peak > 0.05 A; measured ~0.1 A at this low modulation, 3 A locked) and the average
    model does not (< 0.01 A; measured ~0.002 A from the A/D and the PI)."""
    res = {}
    for switching in (False, True):
        p = EmaParams.baseline(switching=switching).as_array()
        s = ema_initial_state(p)
        s[EMA_S_TH_M] = 0.3
        s[EMA_S_TH_HAT] = 1.2
        out = np.zeros(EMA_N_OUT)
        for _ in range(50):
            ema_step_locked(s, 3.0, p, 1e-4, 50, out)
        ia = []
        for _ in range(50):                        # one carrier period, 2 us samples
            ema_step_locked(s, 3.0, p, 2e-6, 1, out)
            ia.append(s[EMA_S_IA])
        res[switching] = np.ptp(ia)
    print("ripple p-p [A] average %.4f switching %.4f" % (res[False], res[True]))
    assert res[True] > 0.05
    assert res[False] < 0.01


def test_carrier_on_time_is_duty():
    """Over whole carrier periods the on-time fraction equals the duty (abs 1e-12)."""
    for d in (0.0, 0.13, 0.5, 0.97, 1.0):
        v = np.zeros(3)
        inv.pole_voltages_switching(d, 0.5, 1.0 - d, 3.7e-4, 3.7e-4 + 5e-4, 270.0, 10e3, v)
        assert v[0] == pytest.approx((d - 0.5) * 270.0, abs=1e-9)
        assert v[1] == pytest.approx(0.0, abs=1e-9)


def test_hall_channel_tracks_constant_speed_without_lag():
    """Type-2 second-order Hall channel: after a speed step to 3600 rad/s el. the angle error
    decays to < 1e-3 rad within 10 ms (a plain low-pass would lag 2 zeta omega/w_n = 0.8 rad)."""
    wn, zeta = 2 * math.pi * 1000.0, 0.7
    w, h = 3600.0, 1e-6
    th_hat, w_hat = 0.0, 0.0
    for j in range(10000):
        th = w * j * h
        d1, d2 = inv.hall_observer_derivatives(th, th_hat, w_hat, wn, zeta)
        th_hat += h * d1
        w_hat += h * d2
    assert abs(w * 10000 * h - th_hat) < 1e-3 + w * h
    assert w_hat == pytest.approx(w, rel=1e-3)
    assert inv.hall_sector(0.0) == 0 and inv.hall_sector(math.pi) == 3
