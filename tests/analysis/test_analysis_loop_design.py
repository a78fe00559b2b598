"""The eq. (1) gain search (elisa_twin/analysis/loop_design.py): the composed set response against
closed forms, analytic margins of an integral loop on a flat plant, and the search's selection."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from elisa_twin.actuation.electrohydraulic_hla import force_loop_gains
from elisa_twin.analysis import loop_design as LD
from elisa_twin.analysis.frequency_response import force_controller_frf
from elisa_twin.model.params import load_rig

T = 1e-3                       # controller period of the baseline [s]
F = np.geomspace(0.1, 400.0, 900)   # below the 500 Hz Nyquist frequency


@pytest.fixture(scope="module")
def rig():
    return load_rig("baseline")


def _gains(rig, **kw):
    return dataclasses.replace(force_loop_gains(rig), **{"k_x": 0.0, "k_f_lead": 0.0, **kw})


def test_set_response_is_the_closed_loop_of_eq1(rig):
    """T = S d G / (1 + C d G) with S the integral + K_F path: with K_F = K_P it is a PI on the error,
    i.e. C d G / (1 + C d G) with C the same PI (K_D = 0)."""
    G = 2e4 / (1 + 1j * F / 20.0) * np.exp(-1j * F * 1e-3)          # any plant
    g = _gains(rig, k_i=5e-4, k_p=3e-6, k_d=0.0, k_f=3e-6)
    L, Tset = LD.set_response_frf(g, T, 1, F, G)
    C = force_controller_frf(g, T, F) * np.exp(-2j * np.pi * F * T)
    assert np.allclose(L, C * G, rtol=1e-12)
    assert np.allclose(Tset, L / (1 + L), rtol=1e-12)
    # the feed-forward's lead multiplies K_F by 1 + tau_F D(z), D the filtered derivative
    tau = 0.014
    _, T_lead = LD.set_response_frf(dataclasses.replace(g, k_f_lead=tau), T, 1, F, G)
    z1 = np.exp(-2j * np.pi * F * T)
    a = T / (g.derivative_filter + T)
    D = a * (1 - z1) / (T * (1 - (1 - a) * z1))
    assert np.allclose(T_lead - Tset, g.k_f * tau * D * np.exp(-2j * np.pi * F * T) * G / (1 + L), rtol=1e-9)


def _flat(g0):
    """A flat plant behind the valve's zero-order hold (phase -w T / 2)."""
    return g0 * np.exp(-1j * np.pi * F * T)


def test_integral_loop_on_a_flat_plant_has_the_analytic_margins(rig):
    """Flat plant g0 behind a zero-order hold, backward-Euler integral K_I T z / (z - 1) and one period
    of delay: the phase is -90 deg + w T / 2 - w T - w T / 2 = -90 deg - w T, so it crosses -180 deg at
    f = 1 / (4 T), where |L| = K_I g0 T / (2 sin(pi / 4)): GM = -20 log10(K_I g0 T / sqrt 2). At
    f_c ~ K_I g0 / (2 pi), PM = 90 deg - w_c T. With GM 25.6 dB this puts the crossover at 11.8 Hz and
    the PM at 85.7 deg: the paper's pair (25.6 dB, 82.7 deg, 8.9 Hz at +-5 kN) is that of an integral
    loop on a nearly flat plant (a few degrees more lag from the load cell and the valve)."""
    g0 = 2.0e4
    ki = 2 * math.pi * 5.0 / g0                                       # crossover near 5 Hz
    ev = LD.evaluate(_gains(rig, k_i=ki, k_p=0.0, k_d=0.0, k_f=0.0), T, 1, {0.01: (F, _flat(g0))})
    r = ev["per_level"][0.01]
    assert r["phase_crossover_hz"] == pytest.approx(1 / (4 * T), rel=2e-3)
    assert r["gain_margin_db"] == pytest.approx(-20 * math.log10(ki * g0 * T / math.sqrt(2)), abs=0.02)
    assert r["gain_crossover_hz"] == pytest.approx(5.0, rel=0.01)
    assert r["phase_margin_deg"] == pytest.approx(90 - math.degrees(2 * math.pi * 5.0 * T), abs=0.3)
    # a first-order closed loop: -3 dB near the crossover, no peak
    assert r["bandwidth_hz"] == pytest.approx(5.0, rel=0.1)
    assert r["peak_db"] < 0.05
    ki_g0 = 10 ** (-25.6 / 20) * math.sqrt(2) / T
    assert ki_g0 / (2 * math.pi) == pytest.approx(11.8, abs=0.05)


def test_search_picks_the_widest_admissible_candidate(rig):
    """On a flat plant every integral-only candidate is flat (no peak), so the best one is the
    largest K_I that keeps the GM: K_I g0 T / sqrt 2 <= 10^(-GM_min / 20)."""
    g0 = 2.0e4
    plants = {0.01: (F, _flat(g0)), 0.03: (F, _flat(0.8 * g0))}
    grid = {"k_i": (1e-4, 3e-4, 1e-3, 3e-3, 1e-2), "k_p": (0.0,), "k_d": (0.0,), "k_f": (0.0,)}
    res = LD.search(rig, plants, grid, gm_min=25.6, pm_min=60.0, peak_max=1.0)
    ok = [c["gains"]["k_i"] for c in res["candidates"] if c["admissible"]]
    assert ok == [k for k in grid["k_i"] if -20 * math.log10(k * g0 * T / math.sqrt(2)) >= 25.6]
    assert res["best"]["gains"]["k_i"] == max(ok)
    assert res["best"]["worst"]["gain_margin_db"] >= 25.6
    # the worst level is the lower plant gain: the slower loop
    per = res["best"]["per_level"]
    assert res["best"]["worst"]["bandwidth_hz"] == pytest.approx(min(per[0.01]["bandwidth_hz"], per[0.03]["bandwidth_hz"]))
    with pytest.raises(ValueError, match="unknown gains"):
        LD.search(rig, plants, {"k_q": (1.0,)})


@pytest.mark.slow
def test_baseline_loop_design_files(rig, tmp_path):
    """On the twin's plant (two levels, a small grid): the files, the calibrated baseline's figures per
    level (measured: GM 26.0 / 46.5 dB, PM 78.9 / 85.5 deg at 1 / 3 % valve: the platform-on-leg mode's phase
    crossover at 7.5 Hz exists only at the small level, the oil column's at 47 Hz above), and that the grid's gains
    (the scale of eq. (1) alone before the loaded-leg tuning: K_I >= 2.2e-4) all break GM >= 25.6 dB on the
    compensated plant, whose gain is ~6 dB higher."""
    grid = {"k_i": (2.2e-4, 1e-3), "k_p": (0.0, 2e-6), "k_d": (0.0,), "k_f": (0.0, 4e-5)}
    doc = LD.analyze_loop_design(rig, tmp_path, levels=(0.01, 0.03), grid=grid, pm_min=0.0, progress=None)
    assert {p.name for p in tmp_path.iterdir()} == {"loop_design.json", "candidates.csv", "loop_design.png"}
    assert json.loads((tmp_path / "loop_design.json").read_text())["candidates"] == 8
    base = doc["baseline"]["per_level"]
    assert base["0.01"]["gain_margin_db"] == pytest.approx(26.0, abs=1.0)     # R1 at the margins' level
    assert base["0.01"]["phase_margin_deg"] == pytest.approx(78.9, abs=5.0)
    assert base["0.03"]["phase_margin_deg"] == pytest.approx(85.5, abs=5.0)  # less of the seal friction's lag
    assert doc["best"] is None
