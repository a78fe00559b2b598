"""IRI: the standard's matrices, invariants, and an independent implementation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from elisa_twin.command.roughness import (
    golden_car_matrices,
    iri,
    iri_from_csv,
    iri_command,
    plot_profile_iri,
)
from elisa_twin.command.runway import Iso8608, write_profile_csv
from elisa_twin.errors import UserError

# Sayers 1995 (as quoted in physics-notes §3.1), dx = 0.25 m
ST_PUBLISHED = np.array([
    [0.9966071, 0.01091514, -0.002083274, 0.0003190145],
    [-0.5563044, 0.9438768, -0.8324718, 0.05064701],
    [0.02153176, 0.002126763, 0.7508714, 0.008221888],
    [3.335013, 0.3376467, -39.12762, 0.4347564],
])
PR_PUBLISHED = np.array([0.005476107, 1.388776, 0.2275968, 35.79262])


def test_standard_matrices_for_quarter_metre():
    st, pr = golden_car_matrices(0.25)
    assert np.max(np.abs(st - ST_PUBLISHED)) < 2e-5
    assert np.max(np.abs(pr - PR_PUBLISHED)) < 2e-5


def test_flat_and_constant_grade_give_zero():
    x = np.arange(0.0, 500.0 + 1e-9, 0.25)
    assert iri(x, np.zeros_like(x)).iri == 0.0
    for grade, offset in ((0.01, 3.0), (-0.03, -1.0), (0.0, 12.0)):
        assert abs(iri(x, grade * x + offset).iri) < 1e-12          # mm/m


def test_linear_in_amplitude():
    p = Iso8608("C", 11, length=400.0)
    x = np.arange(0.0, 300.0, 0.1)
    z = p.elevation(x)
    base = iri(x, z).iri
    for k in (0.1, 3.0, 17.0):
        assert abs(iri(x, k * z).iri - k * base) <= 1e-9 * k * base


def _independent_iri(x, y):
    """solve_ivp (RK45, dense steps) on the golden car with the same moving-average slope input."""
    k1, k2, c, mu, v = 653.0, 63.3, 6.0, 0.15, 80.0 / 3.6
    dx = x[1] - x[0]
    k = max(1, int(round(0.25 / dx)))
    ma = np.convolve(y, np.ones(k) / k, mode="valid")               # 250 mm box (k samples)
    yp = np.diff(ma) / dx                                           # slope of the smoothed profile
    t_step = dx / v

    def rhs(t, z):
        u = yp[min(int(t / t_step), yp.size - 1)]
        return [z[1], -k2 * (z[0] - z[2]) - c * (z[1] - z[3]), z[3],
                (k2 * (z[0] - z[2]) + c * (z[1] - z[3]) - k1 * (z[2] - u)) / mu]

    i11 = int(round(11.0 / dx))
    z0 = (y[i11] - y[0]) / (i11 * dx)
    t_eval = t_step * np.arange(1, yp.size + 1)
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), [z0, 0.0, z0, 0.0], t_eval=t_eval, max_step=t_step / 2,
                    rtol=1e-7, atol=1e-10)
    return 1000.0 * np.mean(np.abs(sol.y[0] - sol.y[2]))


@pytest.mark.parametrize("seed, dx, length", [(1, 0.25, 120.0), (2, 0.25, 120.0), (3, 0.05, 50.0)])
def test_agrees_with_independent_implementation(seed, dx, length):
    p = Iso8608("C", seed, length=400.0)
    x = np.arange(0.0, length, dx)
    z = p.elevation(x)
    ours = iri(x, z).iri
    ref = _independent_iri(x, z)
    assert abs(ours - ref) <= 0.01 * ref, (ours, ref)


def test_sinusoid_5mm_10m_and_segments():
    x = np.arange(0.0, 1000.0 + 1e-9, 0.25)
    z = 0.005 * np.sin(2 * np.pi * x / 10.0)
    res = iri(x, z, segment_length=100.0)
    ref = _independent_iri(x[:401], z[:401])
    assert abs(res.iri - ref) < 0.01 * ref
    assert len(res.segments) == 10
    assert res.segments[0][:2] == (0.0, 100.0)
    seg = np.array([s[2] for s in res.segments])
    assert np.allclose(seg[1:], res.iri, rtol=0.01)                 # steady periodic input: equal segments
    assert abs(np.mean(seg) - res.iri) < 0.01 * res.iri


def test_non_uniform_sampling_is_resampled():
    rng = np.random.default_rng(0)
    x = np.sort(np.concatenate([[0.0, 200.0], rng.uniform(0, 200, 3000)]))
    z = 0.005 * np.sin(2 * np.pi * x / 10.0)
    xu = np.arange(0.0, 200.0 + 1e-9, 0.05)
    res = iri(x, z, dx=0.05)
    assert res.dx == 0.05
    assert abs(res.iri - iri(xu, 0.005 * np.sin(2 * np.pi * xu / 10.0)).iri) < 0.01 * res.iri


def test_csv_cli_and_plot(tmp_path, capsys):
    from elisa_twin.cli.main import main as cli_main
    x = np.arange(0.0, 300.0 + 1e-9, 0.25)
    z = 0.004 * np.sin(2 * np.pi * x / 15.0)
    path = tmp_path / "prof.csv"
    write_profile_csv(path, x, z)
    res = iri_from_csv(path, segment_length=100.0)
    assert res.iri == iri(x, z).iri
    png = tmp_path / "iri.png"
    assert cli_main(["runway", "iri", str(path), "--json", "--segment", "100", "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["iri_mm_per_m"] == pytest.approx(res.iri) and len(doc["segments"]) == 3
    assert png.stat().st_size > 1000
    assert cli_main(["runway", "iri", str(path)]) == 0
    assert "mm/m" in capsys.readouterr().out
    plot_profile_iri(x, z, [(0.0, 150.0, 2.0), (150.0, 300.0, 3.0)], tmp_path / "p2.png")
    assert (tmp_path / "p2.png").is_file()


def test_bad_input_refused(tmp_path):
    short = tmp_path / "short.csv"
    write_profile_csv(short, [0.0, 1.0, 2.0], [0.0, 0.0, 0.0])
    with pytest.raises(UserError, match="too short"):
        iri_from_csv(short)
    with pytest.raises(UserError, match="--segment"):
        iri_command(str(short), segment=-5.0)
    with pytest.raises(UserError, match="file not found"):
        iri_command(str(tmp_path / "missing.csv"))
    with pytest.raises(ValueError, match="increasing"):
        iri([0.0, 1.0, 1.0], [0.0, 0.0, 0.0])
