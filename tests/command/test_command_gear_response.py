"""Leg resonance (linearised vs nonlinear), describing functions, required-force curves and their files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from elisa_twin.command.aircraft import load_aircraft
from elisa_twin.command.gear_response import (
    first_resonance,
    linearise,
    required_force,
    simulate_sine,
    write_gear_response,
)
from elisa_twin.command.generator import ForceCommandGenerator
from elisa_twin.command.landing_gear import (
    friction_equivalent_damping,
    main_gear,
    orifice_equivalent_damping,
    static_stroke,
    strut_stiffness,
)
from elisa_twin.test_article.shock_absorber import (
    SA_BEARING_FRICTION_COEFFICIENT,
    SA_SEAL_FRICTION_COEFFICIENT,
    shock_absorber_force,
)


@pytest.fixture(scope="module")
def aircraft():
    return load_aircraft()


@pytest.fixture(scope="module")
def lin(aircraft, baseline):
    return linearise(aircraft, baseline, 22.0)


@pytest.fixture(scope="module")
def sim_gen(aircraft, baseline):
    return ForceCommandGenerator(aircraft, baseline, period=1e-3)


def test_describing_functions(baseline, aircraft):
    gear = main_gear(baseline, aircraft)
    fc, vf = 800.0, gear.strut.friction_velocity
    assert abs(friction_equivalent_damping(fc, vf, 200 * vf) - 4 * fc / (math.pi * 200 * vf)) < 0.01 * 4 * fc / (
        math.pi * 200 * vf)                                                     # Coulomb limit, 1 %
    assert abs(friction_equivalent_damping(fc, vf, 1e-4 * vf) - fc / vf) < 1e-6 * fc / vf   # viscous limit
    # orifice: first harmonic of the kernel's quadratic law (friction off) against the formula, 1e-4
    sa = gear.strut.as_array()
    sa[SA_SEAL_FRICTION_COEFFICIENT] = sa[SA_BEARING_FRICTION_COEFFICIENT] = 0.0
    v = 0.3
    phi = (np.arange(20000) + 0.5) * 2 * math.pi / 20000
    f = np.array([shock_absorber_force(0.15, v * math.sin(p), 0.0, sa)[2] for p in phi])
    b1 = 2 * np.mean(f * np.sin(phi))
    assert abs(b1 / v - orifice_equivalent_damping(gear, v)) < 1e-4 * b1 / v
    # gas slope against a finite difference of the static curve, 1e-6
    s0 = static_stroke(gear, 26e3)
    k_fd = (static_stroke(gear, 26e3 + 1.0) - static_stroke(gear, 26e3 - 1.0)) / 2.0
    assert abs(strut_stiffness(gear, s0) * k_fd - 1.0) < 1e-6


def test_first_resonance_linear_vs_nonlinear_sweep(lin, sim_gen):
    res = first_resonance(model=lin, x0=0.006)
    assert 1.9 < res.frequency_hz < 2.4 and 0.03 < res.damping_ratio < 0.3
    labels = {m.label for m in res.modes}
    assert {"heave", "pitch"} <= labels
    # nonlinear model, sine dwell at the same amplitude (6 mm), peak of the first harmonic of F_MLG
    freqs = np.array([1.95, 2.05, 2.15, 2.25, 2.35])
    amp = np.array([simulate_sine(0.006, f, generator=sim_gen, settle=5.0, cycles=5)["first_harmonic_n"]
                    for f in freqs])
    i = int(np.argmax(amp))
    assert 0 < i < len(freqs) - 1
    a, b, _ = np.polyfit(freqs[i - 1:i + 2], amp[i - 1:i + 2], 2)
    f_peak = -b / (2 * a)
    assert abs(f_peak - res.frequency_hz) < 0.03 * res.frequency_hz     # 3 %
    # the linear required force agrees with the nonlinear first harmonic near resonance within 12 %
    # (measured: -10.4 % at 1.95 Hz to +9.6 % at 2.35 Hz with the 7.1 bar precharge; within 10 % at 8.9 bar:
    # the lower precharge puts the static point on a steeper part of the gas spring's curve)
    lin_amp = required_force(freqs, 0.006, model=lin)
    assert np.all(np.abs(lin_amp - amp) < 0.12 * amp)


def test_required_force_grows_with_amplitude(lin):
    f = np.array([0.5, 1.0, 2.25, 4.0, 8.0])
    f2 = required_force(f, 0.002, model=lin)
    f6 = required_force(f, 0.006, model=lin)
    f20 = required_force(f, 0.020, model=lin)
    assert np.all(f2 < f6) and np.all(f6 < f20)
    low = required_force([0.2], 0.006, model=lin)[0]
    assert low < 0.05 * f6[2]                          # quasi-static: the aircraft follows the long waves


def test_write_gear_response(tmp_path, aircraft, baseline):
    paths = write_gear_response(tmp_path, aircraft, baseline, n_points=25, checks=((0.006, 2.25),))
    doc = json.loads((tmp_path / "gear_response.json").read_text())
    assert set(paths) == {"json", "csv", "png"}
    assert 1.9 < doc["first_resonance_hz"] < 2.4
    assert [c["x0_m"] for c in doc["curves"]] == [0.002, 0.005, 0.006, 0.010, 0.020]
    assert doc["frequency_hz"][0] == 0.2 and doc["frequency_hz"][-1] == 10.0
    assert len(doc["curves"][0]["force_amplitude_n"]) == 25
    assert len(doc["nonlinear_points"]) == 1
    p = doc["nonlinear_points"][0]
    assert abs(p["first_harmonic_n"] - p["linear_n"]) < 0.10 * p["first_harmonic_n"]
    lines = (tmp_path / "gear_response.csv").read_text().splitlines()
    assert lines[0].startswith("frequency_hz,force_x0_2mm_n") and len(lines) == 26
    assert (tmp_path / "gear_response.png").stat().st_size > 1000
