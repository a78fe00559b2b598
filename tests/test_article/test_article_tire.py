"""Tire - drum contact (paper eqs. 8-10)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from elisa_twin.test_article import (
    TIRE_C1,
    TIRE_C4,
    TIRE_D_DRUM,
    TIRE_K_T,
    TIRE_N_PARAMS,
    burckhardt_dmu_dslip,
    burckhardt_mu,
    drum_torque,
    normal_force,
    slip,
    surface,
    tire_forces,
    wheel_torque,
)
from elisa_twin.test_article import tire as tire_mod

from article_params import TIRE, tire

P = TIRE.as_array()
R_DRUM = 0.5 * TIRE.drum_diameter
R_W = 0.5 * TIRE.wheel_diameter


def test_as_array_layout():
    assert P.dtype == np.float64 and P.shape == (TIRE_N_PARAMS,)
    assert P[TIRE_K_T] == TIRE.k_t and P[TIRE_D_DRUM] == TIRE.drum_diameter
    assert P[TIRE_C1] == TIRE.c1 and P[TIRE_C4] == TIRE.c4
    names = {
        "TIRE_K_T": "k_t", "TIRE_C_T": "c_t", "TIRE_D_W": "wheel_diameter",
        "TIRE_D_DRUM": "drum_diameter", "TIRE_U_ROLL": "u_roll", "TIRE_OMEGA_REF": "omega_ref",
        "TIRE_V_EPS": "v_eps", "TIRE_C1": "c1", "TIRE_C2": "c2", "TIRE_C3": "c3", "TIRE_C4": "c4",
        "TIRE_SIGMA": "relaxation_length", "TIRE_TREAD_DAMPING": "tread_damping", "TIRE_V_LOW": "low_speed",
        "TIRE_TRANSIENT": "transient",
    }
    assert sorted(getattr(tire_mod, k) for k in names) == list(range(TIRE_N_PARAMS))
    for const, field in names.items():
        assert P[getattr(tire_mod, const)] == getattr(TIRE, field)


def test_default_surface_is_dry_asphalt_and_with_surface():
    dry = surface("dry_asphalt")
    assert (TIRE.c1, TIRE.c2, TIRE.c3, TIRE.c4) == (dry.c1, dry.c2, dry.c3, dry.c4)
    snow = surface("snow")
    t = TIRE.with_surface(snow)
    assert (t.c1, t.c2, t.c3, t.c4) == (snow.c1, snow.c2, snow.c3, snow.c4)
    assert t.k_t == TIRE.k_t


# ---------------------------------------------------------------- normal force

@settings(deadline=None, max_examples=300)
@given(
    delta=st.floats(-1.0, 1.0, allow_nan=False),
    delta_dot=st.floats(-1e3, 1e3, allow_nan=False),
)
def test_tire_never_pulls(delta, delta_dot):
    f_n = normal_force(delta, delta_dot, TIRE.k_t, TIRE.c_t)
    assert f_n >= 0.0
    assert tire_forces(delta, delta_dot, 10.0, 10.0, P)[0] == f_n
    if delta <= 0.0:
        assert f_n == 0.0
    else:
        assert f_n == max(0.0, TIRE.k_t * delta + TIRE.c_t * delta_dot)


@pytest.mark.parametrize("delta", [0.0, -1e-3, -0.2])
@pytest.mark.parametrize("delta_dot", [-5.0, 0.0, 5.0])
def test_no_force_off_contact(delta, delta_dot):
    out = tire_forces(delta, delta_dot, 30.0, 10.0, P)
    assert out[0] == 0.0 and out[1] == 0.0 and out[5] == 0.0


@pytest.mark.parametrize("delta", [1e-4, 0.01, 0.03])
def test_static_force_is_spring(delta):
    assert tire_forces(delta, 0.0, 0.0, 0.0, P)[0] == TIRE.k_t * delta


def test_unloading_fast_does_not_pull():
    # Rebounding faster than k/c * delta: the damper would pull, the contact does not.
    delta = 0.01
    delta_dot = -2.0 * TIRE.k_t * delta / TIRE.c_t
    assert tire_forces(delta, delta_dot, 0.0, 0.0, P)[0] == 0.0


@pytest.mark.parametrize("delta", [-0.01, 0.0, 0.02])
def test_effective_radius(delta):
    r_eff = tire_forces(delta, 0.0, 0.0, 0.0, P)[4]
    assert r_eff == pytest.approx(R_W - max(delta, 0.0), rel=1e-15)


# ---------------------------------------------------------------- slip

@pytest.mark.parametrize("v", [0.5, 20.0, 60.0])
def test_slip_values(v):
    assert slip(v, v, 0.1) == 0.0
    assert slip(v, 0.0, 0.1) == 1.0
    assert slip(v, 1.1 * v, 0.1) < 0.0
    assert slip(v, 0.9 * v, 0.1) == pytest.approx(0.1, rel=1e-12)


@pytest.mark.parametrize("v", [0.5, 20.0, 60.0])
@pytest.mark.parametrize("ratio", [0.0, 0.5, 0.9, 1.0, 1.3])
def test_slip_odd_under_reversal(v, ratio):
    # Drum running backwards: everything mirrors, so f_t = mu F_n still points from wheel to drum speed.
    assert slip(-v, -ratio * v, 0.1) == -slip(v, ratio * v, 0.1)


def test_slip_bounded_at_zero_drum_speed():
    for v_wheel in (0.0, 1e-3, 0.05, 3.0, 60.0, -60.0):
        lam = slip(0.0, v_wheel, 0.1)
        assert math.isfinite(lam) and -1.0 <= lam <= 1.0
    assert slip(0.0, 0.0, 0.1) == 0.0
    assert slip(0.0, 0.05, 0.1) == pytest.approx(-0.5)
    assert slip(0.0, 60.0, 0.1) == -1.0


@settings(deadline=None, max_examples=300)
@given(
    v_drum=st.floats(-100.0, 100.0, allow_nan=False),
    v_wheel=st.floats(-100.0, 100.0, allow_nan=False),
)
def test_slip_always_bounded(v_drum, v_wheel):
    lam = slip(v_drum, v_wheel, 0.1)
    assert -1.0 <= lam <= 1.0


def test_kernel_slip_matches_speeds():
    delta, omega_d = 0.02, 60.0 / R_DRUM
    r_eff = R_W - delta
    assert tire_forces(delta, 0.0, 60.0 / r_eff, omega_d, P)[3] == pytest.approx(0.0, abs=1e-14)
    assert tire_forces(delta, 0.0, 0.0, omega_d, P)[3] == 1.0
    assert tire_forces(delta, 0.0, 0.8 * 60.0 / r_eff, omega_d, P)[3] == pytest.approx(0.2, rel=1e-12)
    assert tire_forces(delta, 0.0, 1.2 * 60.0 / r_eff, omega_d, P)[3] == pytest.approx(-0.2, rel=1e-12)


# ---------------------------------------------------------------- tangential force

def test_tangential_force_sign_and_value():
    delta, v = 0.02, 40.0
    omega_d = v / R_DRUM
    r_eff = R_W - delta
    f_n = TIRE.k_t * delta
    # Braking (wheel slower than drum): f_t > 0 accelerates the wheel.
    out = tire_forces(delta, 0.0, 0.9 * v / r_eff, omega_d, P)
    mu_exp = burckhardt_mu(0.1, v, TIRE.c1, TIRE.c2, TIRE.c3, TIRE.c4)
    assert out[2] == pytest.approx(mu_exp, rel=1e-12)
    assert out[1] == pytest.approx(mu_exp * f_n, rel=1e-12) and out[1] > 0.0
    # Wheel faster than the drum: f_t < 0, same magnitude at the mirrored slip.
    out_m = tire_forces(delta, 0.0, 1.1 * v / r_eff, omega_d, P)
    assert out_m[1] == pytest.approx(-out[1], rel=1e-9)
    # Free rolling: no force.
    assert tire_forces(delta, 0.0, v / r_eff, omega_d, P)[1] == pytest.approx(0.0, abs=1e-9)
    # Locked wheel: mu(1).
    assert tire_forces(delta, 0.0, 0.0, omega_d, P)[2] == pytest.approx(
        burckhardt_mu(1.0, v, TIRE.c1, TIRE.c2, TIRE.c3, TIRE.c4), rel=1e-14
    )


def test_velocity_term_uses_drum_speed():
    p = tire(c4=0.03).as_array()
    delta, v = 0.02, 40.0
    out = tire_forces(delta, 0.0, 0.9 * v / (R_W - delta), v / R_DRUM, p)
    assert out[2] == pytest.approx(burckhardt_mu(0.1, 0.0, TIRE.c1, TIRE.c2, TIRE.c3, 0.0) * math.exp(-1.2), rel=1e-12)


@pytest.mark.parametrize("name", ["dry_asphalt", "wet_asphalt", "snow", "ice"])
@pytest.mark.parametrize("lam", [0.02, 0.1, 0.3, 0.8, -0.05, -0.4])
@pytest.mark.parametrize("v", [40.0, 0.03])
def test_dft_dvrel_against_finite_difference(name, lam, v):
    p = tire().with_surface(surface(name)).as_array()
    p[TIRE_C4] = 0.02
    delta = 0.02
    r_eff = R_W - delta
    omega_d = v / R_DRUM
    den = max(abs(v), TIRE.v_eps)
    omega_w = (v - lam * den) / r_eff
    out = tire_forces(delta, 0.0, omega_w, omega_d, p)
    assert out[3] == pytest.approx(lam, rel=1e-9)
    h = 1e-7 * den / r_eff  # wheel-speed perturbation (slip changes by 1e-7)
    f_plus = tire_forces(delta, 0.0, omega_w + h, omega_d, p)[1]
    f_minus = tire_forces(delta, 0.0, omega_w - h, omega_d, p)[1]
    fd = (f_plus - f_minus) / (2.0 * h * r_eff)  # d f_t / d v_wheel = d f_t / d v_rel
    assert out[5] == pytest.approx(fd, rel=1e-5, abs=1e-6 * abs(out[1]) / den + 1e-9)
    c1, c2, c3, c4 = p[TIRE_C1], p[tire_mod.TIRE_C2], p[tire_mod.TIRE_C3], p[TIRE_C4]
    dmu = burckhardt_dmu_dslip(abs(lam), abs(v), c1, c2, c3, c4)
    assert out[5] == pytest.approx(-out[0] * dmu / den, rel=1e-12)
    rising = c3 == 0.0 or abs(lam) < math.log(c1 * c2 / c3) / c2
    if rising:
        assert out[5] <= 0.0  # rising side of the mu-slip curve: dissipative
    else:
        assert out[5] > 0.0  # past the peak: destabilising


def test_dft_dvrel_zero_when_slip_clipped():
    # Wheel spinning backwards against a forward drum: raw slip > 1, mu saturated.
    out = tire_forces(0.02, 0.0, -5.0, 40.0 / R_DRUM, P)
    assert out[3] == 1.0 and out[5] == 0.0


# ---------------------------------------------------------------- torques

@pytest.mark.parametrize("omega", [-50.0, -0.3, 0.3, 2.0, 150.0])
def test_rolling_resistance_opposes_rotation(omega):
    f_n = 2.4e4
    r_eff = 0.23
    t_w = wheel_torque(0.0, f_n, r_eff, omega, P)
    t_d = drum_torque(0.0, f_n, omega, P)
    assert t_w * omega < 0.0 and t_d * omega < 0.0
    expected = f_n * TIRE.u_roll * math.tanh(omega / TIRE.omega_ref)
    assert t_w == pytest.approx(-expected, rel=1e-14)
    assert t_d == pytest.approx(-expected, rel=1e-14)
    assert wheel_torque(0.0, f_n, r_eff, 0.0, P) == 0.0
    assert drum_torque(0.0, f_n, 0.0, P) == 0.0
    # omega_ref scales the argument
    p2 = tire(omega_ref=10.0).as_array()
    assert wheel_torque(0.0, f_n, r_eff, omega, p2) == pytest.approx(
        -f_n * TIRE.u_roll * math.tanh(omega / 10.0), rel=1e-14
    )


def test_torques_eq9_eq10():
    delta, v = 0.02, 40.0
    omega_d = v / R_DRUM
    omega_w = 0.9 * v / (R_W - delta)
    f_n, f_t, mu, lam, r_eff, _ = tire_forces(delta, 0.0, omega_w, omega_d, P)
    t_w = wheel_torque(f_t, f_n, r_eff, omega_w, P)
    t_d = drum_torque(f_t, f_n, omega_d, P)
    assert t_w == pytest.approx(f_n * mu * r_eff - f_n * TIRE.u_roll * math.tanh(omega_w), rel=1e-14)
    assert t_d == pytest.approx(-f_n * mu * R_DRUM - f_n * TIRE.u_roll * math.tanh(omega_d), rel=1e-14)
    # Braking slip: the contact spins the wheel up and slows the drum down.
    assert t_w > 0.0 and t_d < 0.0


@njit(cache=False)
def _loop_like(delta, delta_dot, omega_w, omega_d, p):
    f_n, f_t, mu, lam, r_eff, dft = tire_forces(delta, delta_dot, omega_w, omega_d, p)
    return wheel_torque(f_t, f_n, r_eff, omega_w, p) + drum_torque(f_t, f_n, omega_d, p) + dft * 0.0


def test_kernels_callable_from_njit():
    val = _loop_like(0.02, 0.0, 150.0, 40.0, P)
    assert math.isfinite(val)
