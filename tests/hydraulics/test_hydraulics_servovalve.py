"""Three-stage servovalve: land flow law, small-signal phase, step time, stroke saturation."""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest

from actuators.hydraulics import actuator as A
from actuators.hydraulics import servovalve as SV
from actuators.hydraulics.servovalve import Servovalve

BAR = 1e5
DT = 1e-4


@pytest.fixture(scope="module")
def hla() -> A.HlaParams:
    return A.baseline()


def spool_response(hla, u_of_t, n_steps, n_sub=A.N_SUB_DEFAULT):
    """Spool position / x_max after each base step; u sampled at mid-step (no hold lag)."""
    a = hla.as_array()
    s = A.initial_state(hla, 105 * BAR, 105 * BAR)
    out = A.new_output()
    y = np.empty(n_steps)
    for i in range(n_steps):
        A.hla_substeps(s, u_of_t((i + 0.5) * DT), 0.0, 0.0, a, DT, n_sub, out)
        y[i] = out[A.OUT_SPOOL] / hla.servovalve.spool_stroke
    return y


def sine_phase_gain(hla, f, amp=0.1, cycles=10):
    n = int(round(cycles / (f * DT)))
    y = spool_response(hla, lambda t: amp * math.sin(2 * math.pi * f * t), n)
    t = (np.arange(n) + 1) * DT
    m = t >= 0.5 * cycles / f                      # skip the start transient
    basis = np.column_stack([np.sin(2 * math.pi * f * t[m]), np.cos(2 * math.pi * f * t[m]), np.ones(m.sum())])
    c, *_ = np.linalg.lstsq(basis, y[m], rcond=None)
    return math.degrees(math.atan2(c[1], c[0])), math.hypot(c[0], c[1]) / amp, np.abs(y).max()


def test_land_flow_is_rated_flow_law(hla):
    """Full opening: Q = Q_N sqrt(dp / dp_N,land) per land (rel 1e-9), dp_N,land = 35 bar."""
    v = hla.servovalve.as_array()
    rho, nu = hla.as_array()[A.H_RHO], hla.as_array()[A.H_NU]
    qn = hla.servovalve.rated_flow
    for dp in (5 * BAR, 35 * BAR, 100 * BAR, 204 * BAR):
        q, _ = SV.land_flow(hla.servovalve.spool_stroke, dp, v, rho, nu)
        assert q == pytest.approx(qn * math.sqrt(dp / (35 * BAR)), rel=1e-9)
    # rated point over the whole valve: 70 bar total, 35 bar per land, symmetric load-free bridge
    ps, pr = 70 * BAR + 0.0, 0.0
    q1, q2, _, _ = SV.metering_flows(hla.servovalve.spool_stroke, ps, pr, 35 * BAR, 35 * BAR,
                                     dc.replace(hla.servovalve, land_leakage=0.0).as_array(), rho, nu)
    assert q1 == pytest.approx(qn, rel=1e-9) and q2 == pytest.approx(-qn, rel=1e-9)


def test_small_signal_phase_90_in_catalogue_class(hla):
    """+-10 % sine: -90 deg between 50 and 100 Hz, within 2 % of the linear formula; model phase within 1 deg."""
    freqs = [40.0, 50.0, 60.0, 70.0, 75.0, 80.0, 85.0, 90.0, 100.0]
    phases = []
    for f in freqs:
        ph, gain, peak = sine_phase_gain(hla, f)
        assert peak < 0.11                                        # stays a small signal
        h = hla.servovalve.small_signal_response(f)
        assert ph == pytest.approx(math.degrees(np.angle(h)), abs=1.0)
        assert gain == pytest.approx(abs(h), rel=0.01)
        phases.append(ph)
    phases = np.array(phases)
    assert np.all(np.diff(phases) < 0.0)
    i = int(np.argmax(phases < -90.0))
    f90 = freqs[i - 1] + (-90.0 - phases[i - 1]) * (freqs[i] - freqs[i - 1]) / (phases[i] - phases[i - 1])
    print(f"servovalve f_-90 (simulated, +-10 %): {f90:.1f} Hz; analytic {hla.servovalve.phase_90_frequency():.1f} Hz")
    assert 50.0 <= f90 <= 100.0
    assert f90 == pytest.approx(hla.servovalve.phase_90_frequency(), rel=0.02)
    # the +-10 % signal never saturates the pilot drive
    assert 0.1 * (1 + abs(hla.servovalve.small_signal_response(f90))) < hla.servovalve.saturation_error()


def test_full_stroke_step_time(hla):
    """0 -> 100 % step reaches 90 % in 5-15 ms (class, physics-notes §5.1), without overshoot past the stop."""
    y = spool_response(hla, lambda t: 1.0, 400)
    t90 = (np.argmax(y >= 0.9) + 1) * DT
    print(f"servovalve 0-100 % step: t90 = {t90 * 1e3:.1f} ms")
    assert 5e-3 <= t90 <= 15e-3
    assert y.max() <= 1.0


def test_stroke_saturation(hla):
    """Commands beyond +-1 act as +-1 (bit-identical): the spool settles at +-x_max (1e-5) and never passes it;
    the stop holds the spool; flows beyond the stroke are those at full stroke."""
    for sign in (1.0, -1.0):
        y_over = spool_response(hla, lambda t: 2.0 * sign, 300)
        y_full = spool_response(hla, lambda t: 1.0 * sign, 300)
        assert np.all(np.abs(y_over) <= 1.0)
        assert y_over[-1] == pytest.approx(sign, abs=1e-5) and np.array_equal(y_over, y_full)
    v = hla.servovalve.as_array()
    xmax = hla.servovalve.spool_stroke
    # the mechanical stop: at +-x_max a pilot flow pushing outward moves the spool no further
    assert SV.pilot_spool_rates(1.0, 0.0, xmax, 1.0, v)[2] == 0.0
    assert SV.pilot_spool_rates(-1.0, 0.0, -xmax, -1.0, v)[2] == 0.0
    assert SV.pilot_spool_rates(-1.0, 0.0, xmax, -1.0, v)[2] < 0.0
    rho, nu = hla.as_array()[A.H_RHO], hla.as_array()[A.H_NU]
    assert SV.metering_flows(1.5 * xmax, 207 * BAR, 3 * BAR, 50 * BAR, 80 * BAR, v, rho, nu) == \
        SV.metering_flows(xmax, 207 * BAR, 3 * BAR, 50 * BAR, 80 * BAR, v, rho, nu)


def test_critical_centre_and_leakage(hla):
    """Spool at null: only the laminar land leakage flows; blocked-port null leakage = G (p_s - p_r)."""
    sv = hla.servovalve
    v = sv.as_array()
    rho, nu = hla.as_array()[A.H_RHO], hla.as_array()[A.H_NU]
    ps, pr = 207 * BAR, 3 * BAR
    pm = 0.5 * (ps + pr)
    q1, q2, d1, d2 = SV.metering_flows(0.0, ps, pr, pm, pm, v, rho, nu)
    assert q1 == pytest.approx(0.0, abs=1e-18) and q2 == pytest.approx(0.0, abs=1e-18)
    assert d1 == pytest.approx(-2 * sv.land_leakage) and d2 == pytest.approx(-2 * sv.land_leakage)
    null_leak = 2 * sv.land_leakage * (ps - pm)            # P->A + P->B at blocked ports
    assert null_leak == pytest.approx(3.0 * SV.LPM, rel=1e-9)


@pytest.mark.parametrize("field", [f.name for f in dc.fields(Servovalve)])
@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_servovalve_validation_names_field(hla, field, bad):
    with pytest.raises(ValueError, match=field):
        dc.replace(hla.servovalve, **{field: bad})
