"""Force-loop margins (paper Fig. 10, R1 of docs/design.md §7): the controller transfer, the estimators, the
JSON/CSV/PNG outputs, the open-loop composition against the closed-loop injection, and the
calibrated baseline against the paper's 25.6 dB / 82.7 deg."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from elisa_twin.analysis import margins as M
from elisa_twin.analysis.frequency_response import first_harmonic, force_controller_frf
from elisa_twin.control.force_loop import ForceLoop, ForceLoopGains
from elisa_twin.model.params import load_rig


@pytest.fixture(scope="module")
def rig():
    return load_rig("baseline")


def test_controller_frf_is_the_discrete_block():
    """force_controller_frf is what ForceLoop.step does on the feedback (constant set): u = -C F_z."""
    g = ForceLoopGains(k_i=2e-4, k_p=3e-6, k_d=2e-8, k_f=0.0, k_x=0.0, k_0=1.5, rate_ff_max=0.0,
                       derivative_filter=2e-3)
    T = 1e-3
    loop = ForceLoop(g, T)
    loop.start_at(0.0, f_cmd=0.0, f_meas=0.0)
    t = np.arange(6000) * T
    for f in (0.9, 7.0, 45.0):
        loop.start_at(0.0, f_cmd=0.0, f_meas=0.0)
        fz = 100.0 * np.sin(2 * np.pi * f * t)
        u = np.array([loop.step(0.0, x, -1e9, 1e9) for x in fz])
        H = first_harmonic(t, u, f, 2.0, t[-1]) / first_harmonic(t, fz, f, 2.0, t[-1])
        C = force_controller_frf(g, T, np.array([f]))[0]
        assert abs(H / -C - 1) < 2e-3, f


def test_first_harmonic_is_exact_with_harmonics_and_drift():
    t = np.arange(0, 4.0, 1e-3)
    w = 2 * np.pi * 1.25
    x = 3.0 * np.cos(w * t + 0.3) + 1.0 * np.sin(2 * w * t) + 0.4 * np.cos(3 * w * t) + 0.5 + 0.02 * t
    X = first_harmonic(t, x, 1.25, 0.8, 0.8 + 2 / 1.25)
    assert abs(X - 3.0 * np.exp(0.3j)) < 1e-6


def test_margins_of_a_known_loop():
    """L = w_c / (j w) e^{-j w tau}: PM = 90 deg - w_c tau, GM = (pi / 2 tau) / w_c at w = pi / (2 tau)."""
    f = np.geomspace(0.1, 200, 400)
    w = 2 * np.pi * f
    wc, tau = 2 * np.pi * 1.0, 2e-3
    m = M.margins(f, wc / (1j * w) * np.exp(-1j * w * tau))
    assert m["phase_margin_deg"] == pytest.approx(90 - math.degrees(wc * tau), abs=0.05)
    assert m["gain_crossover_hz"] == pytest.approx(1.0, rel=1e-3)
    assert m["phase_crossover_hz"] == pytest.approx(1 / (4 * tau), rel=1e-3)
    assert m["gain_margin_db"] == pytest.approx(20 * math.log10(math.pi / (2 * tau) / wc), abs=0.02)


def test_margins_json_written_with_the_keys(rig, tmp_path):
    exc = M.Excitation(f_lo=0.2, f_hi=100.0, per_decade=3)             # a coarse grid (crossover ~0.5 Hz): the outputs, quickly
    doc = M.analyze_margins(rig, tmp_path, exc=exc, check=False, workers=2)
    on_disk = json.loads((tmp_path / "margins.json").read_text())
    assert on_disk == json.loads(json.dumps(doc))
    for key in ("gain_margin_db", "phase_margin_deg", "gain_crossover_hz", "phase_crossover_hz",
                "operating_point", "paper", "difference_to_paper", "force_loop"):
        assert key in on_disk, key
    assert on_disk["paper"]["gain_margin_db"] == 25.6 and on_disk["paper"]["phase_margin_deg"] == 82.7
    op = on_disk["operating_point"]
    assert op["force_n"] == M.DEFAULT_FORCE and op["bypass_diameter_m"] == rig.hydraulics.bypass.diameter
    assert op["excitation"]["valve_amplitude"] == exc.amplitude
    assert all(isinstance(on_disk[k], float) for k in ("gain_margin_db", "phase_margin_deg"))
    lines = (tmp_path / "open_loop.csv").read_text().strip().splitlines()
    assert lines[0] == "freq_hz,mag_db,phase_deg"
    assert len(lines) == 1 + exc.freqs().size
    assert all(len(r.split(",")) == 3 and all(math.isfinite(float(v)) for v in r.split(",")) for r in lines[1:])
    assert (tmp_path / "open_loop.png").stat().st_size > 10_000


def test_open_loop_composition_agrees_with_closed_loop_injection(rig):
    """L = C z^-n G (G measured with the loops bypassed) against L = -u_f(k - n) / u_valve measured with
    the loop closed, at the two grid frequencies around the gain crossover (~0.48 Hz), valve amplitude
    matched: within 1 dB and 5 deg."""
    freqs = M.Excitation().freqs()
    freqs = freqs[(freqs > 0.35) & (freqs < 0.6)]                     # 0.40 and 0.53 Hz
    assert freqs.size == 2
    G = M.plant_frf(rig, freqs=freqs, workers=2)
    L_open = M.open_loop(rig, freqs, G.H)
    closed = M.loop_frf_closed(rig, freqs=freqs, L_guess=L_open, workers=2)
    assert np.all(np.abs(closed.valve_amplitude / 0.01 - 1) < 0.05)
    assert abs(L_open[0]) > 1 > abs(L_open[1]) and abs(closed.H[0]) > 1 > abs(closed.H[1])
    cmp = M.compare_near_crossover(freqs, L_open, closed.H)
    assert cmp["max_abs_mag_diff_db"] < 1.0, cmp
    assert cmp["max_abs_phase_diff_deg"] < 5.0, cmp


@pytest.mark.slow
def test_calibrated_baseline_margins(rig, tmp_path):
    """R1 as the loaded-leg calibration reaches it (30 kN, 1 % valve stepped sine): GM 26.0 dB at
    7.5 Hz and PM 78.9 deg at 0.48 Hz (paper 25.6 dB / 82.7 deg), within 1.5 dB / 3 deg, with the
    closed-loop check (reached: 0.08 dB, 0.36 deg). The phase crossover is the platform-on-leg mode, whose
    phase dips through -180 deg only at the small excitations (1.5 % and up: the oil column at ~45 Hz,
    GM ~45 dB); the phase margin is the HLA seal friction's describing function at the slow crossover
    (150 N Coulomb: 78.9 deg; 400 N: 65.8 deg)."""
    doc = M.analyze_margins(rig, tmp_path, workers=2)
    assert doc["gain_margin_db"] == pytest.approx(26.0, abs=1.5)
    assert doc["phase_margin_deg"] == pytest.approx(78.9, abs=3.0)
    assert 0.3 < doc["gain_crossover_hz"] < 0.7                      # the slow integral under the feed-forward
    assert 5 < doc["phase_crossover_hz"] < 10                        # the platform-on-leg mode
    chk = doc["closed_loop_check"]
    assert chk["max_abs_mag_diff_db"] < 1.0 and chk["max_abs_phase_diff_deg"] < 5.0
