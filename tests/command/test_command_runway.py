"""Runway profiles produce what they claim; bad files and configs are refused clearly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from elisa_twin.command.runway import (
    ISO8608_CLASSES,
    Bump,
    Crack,
    Flat,
    Iso8608,
    Measured,
    Sinusoid,
    Step,
    Sum,
    load_runway,
    read_profile_csv,
    runway_from_config,
    write_profile_csv,
    RUNWAYS_DIR,
)
from elisa_twin.errors import UserError


def _fd_slope(p, s, h=1e-6):
    return (p.elevation(s + h) - p.elevation(s - h)) / (2 * h)


def test_sinusoid_is_eq4_amplitude_and_pitch():
    x0, l0, v = 0.005, 10.0, 22.0
    p = Sinusoid(x0, l0)
    t = np.linspace(0.0, 5.0, 5001)
    # eq. 4 in time at constant speed: x_rw = X0 sin(2 pi v t / L0), to round-off
    assert np.max(np.abs(p.elevation(v * t) - x0 * np.sin(2 * np.pi * v / l0 * t))) < 1e-15
    s = np.linspace(0.0, 100.0, 200001)
    z = p.elevation(s)
    assert abs(z.max() - x0) < 1e-9 and abs(z.min() + x0) < 1e-9          # amplitude, 1e-9 m
    up = s[1:][(z[:-1] < 0) & (z[1:] >= 0)]                                # upward zero crossings
    assert np.allclose(np.diff(up), l0, atol=1e-3)                          # pitch, 1 mm
    # slope is the derivative, 1e-6 relative to its amplitude 2 pi X0 / L0
    ss = np.linspace(0.3, 40.0, 97)
    assert np.max(np.abs(p.slope(ss) - _fd_slope(p, ss))) < 1e-6 * 2 * math.pi * x0 / l0


def test_scalar_fast_path_matches_vectorised():
    profiles = [Sinusoid(0.004, 7.0, start=3.0), Bump(0.02, 5.0, start=2.0), Step(0.01, 0.05, start=1.0),
                Crack(0.02, 0.06, 0.01, start=4.0), Iso8608("D", 3, length=200.0, start=1.5),
                Measured((0.0, 1.0, 2.5), (0.0, 0.01, -0.02), start=2.0)]
    s = np.linspace(-1.0, 12.0, 1301)
    for p in profiles:
        vec_z, vec_d = p.elevation(s), p.slope(s)
        sca_z = np.array([p.elevation(float(x)) for x in s])
        sca_d = np.array([p.slope(float(x)) for x in s])
        assert np.array_equal(vec_z, sca_z), p
        assert np.allclose(vec_d, sca_d, rtol=0, atol=1e-12), p


def test_zero_before_start_and_start_time_pending():
    p = Sinusoid(0.005, 10.0, start=50.0)
    assert p.elevation(49.999) == 0.0 and p.slope(10.0) == 0.0
    assert abs(p.elevation(52.5) - 0.005) < 1e-15
    q = Sinusoid(0.005, 10.0, start_time=3.0)
    assert q.pending_start_times() == (3.0,)
    assert np.all(q.elevation(np.linspace(0, 100, 11)) == 0.0)            # pending: contributes nothing
    assert q.resolve(2.9, 80.0) is q                                       # not yet due
    r = q.resolve(3.0, 80.0)
    assert r.start == 80.0 and r.start_time is None and r.pending_start_times() == ()
    assert abs(r.elevation(82.5) - 0.005) < 1e-15
    both = Sum((Flat(), q, Bump(0.01, 2.0, start_time=5.0)))
    assert both.pending_start_times() == (3.0, 5.0)
    assert both.resolve(4.0, 10.0).pending_start_times() == (5.0,)


def test_bump_height_and_length():
    h, length, s0 = 0.03, 12.0, 200.0
    p = Bump(h, length, start=s0)
    s = np.linspace(150.0, 260.0, 110001)
    z = p.elevation(s)
    assert abs(z.max() - h) < 1e-12 and abs(s[np.argmax(z)] - (s0 + length / 2)) < 1e-3
    nonzero = s[z > 1e-12]
    assert abs(nonzero.min() - s0) < 2e-3 and abs(nonzero.max() - (s0 + length)) < 2e-3
    assert np.all(z >= 0.0)
    ss = np.linspace(s0 + 0.1, s0 + length - 0.1, 50)
    assert np.max(np.abs(p.slope(ss) - _fd_slope(p, ss))) < 1e-8


def test_step_height_and_finite_slope():
    h, ramp = 0.01, 0.05
    p = Step(h, ramp, start=150.0)
    assert p.elevation(149.0) == 0.0
    assert abs(p.elevation(150.0 + ramp) - h) < 1e-15 and abs(p.elevation(400.0) - h) < 1e-15
    s = np.linspace(149.9, 150.2, 30001)
    z = p.elevation(s)
    assert np.all(np.diff(z) >= 0.0)                                       # monotonic ramp
    assert abs(p.slope(s).max() - math.pi * h / (2 * ramp)) < 1e-9         # finite, pi H / (2 l)
    assert abs(Step(-0.02).elevation(10.0) + 0.02) < 1e-15                 # a step down


def test_crack_depth_and_width():
    d, w, ramp = 0.02, 0.05, 0.01
    p = Crack(d, w, ramp, start=300.0)
    s = np.linspace(299.9, 300.2, 300001)
    z = p.elevation(s)
    assert abs(z.min() + d) < 1e-15 and z.max() == 0.0
    inside = s[z < 0.0]
    assert abs(inside.min() - 300.0) < 2e-6 and abs(inside.max() - 300.05) < 2e-6
    assert abs(np.mean(z[(s > 300.0 + ramp) & (s < 300.0 + w - ramp)]) + d) < 1e-15   # flat bottom
    with pytest.raises(ValueError, match="ramp_length"):
        Crack(0.02, 0.01, 0.01)


def test_csv_round_trip(tmp_path):
    d = np.array([0.0, 0.25, 0.5, 1.0, 2.0, 3.5])
    z = np.array([0.001, 0.002, -0.003, 0.0041, 0.0, 1.234567891234e-3])
    path = tmp_path / "p.csv"
    write_profile_csv(path, d, z)
    d2, z2 = read_profile_csv(path)
    assert np.array_equal(d, d2) and np.array_equal(z, z2)                 # exact round trip
    p = Measured.from_csv(path, start=10.0, zero_at_start=False)
    assert np.array_equal(p.elevation(10.0 + d), z)
    assert abs(p.elevation(10.0 + 0.75) - 0.5 * (-0.003 + 0.0041)) < 1e-15  # linear interpolation
    assert p.elevation(5.0) == 0.0 and p.elevation(100.0) == z[-1]         # zero before, held after
    q = Measured.from_csv(path)                                            # default: joins at zero
    assert q.elevation(0.0) == 0.0 and abs(q.elevation(0.5) - (z[2] - z[0])) < 1e-15
    assert abs(p.slope(10.6) - (0.0041 + 0.003) / 0.5) < 1e-12


def _estimate_gd_n0(p, length, dx):
    x = np.arange(0.0, length, dx)
    f, psd = welch(p.elevation(x), fs=1.0 / dx, nperseg=2 ** 15)
    sel = (f > 0.05) & (f < 1.0)
    # one-sided PSD [m^3]; G_d(n0) from the fitted w = 2 line: geometric mean of G(n) (n/n0)^2
    return float(np.exp(np.mean(np.log(psd[sel] * (f[sel] / 0.1) ** 2))))


@pytest.mark.parametrize("cls", ["A", "C", "F"])
def test_iso8608_class_psd_at_n0(cls):
    p = Iso8608(cls, 42, length=4000.0, dx=0.02)
    est = _estimate_gd_n0(p, 4000.0, 0.02)
    # Welch estimate of a long seeded profile matches the class value at n0 within a factor 1.2
    assert 1 / 1.2 < est / ISO8608_CLASSES[cls] < 1.2


def test_iso8608_seeded_and_classes():
    a = Iso8608("C", 7, length=500.0)
    b = Iso8608("C", 7, length=500.0)
    c = Iso8608("C", 8, length=500.0)
    s = np.linspace(0.0, 1200.0, 5001)
    assert np.array_equal(a.elevation(s), b.elevation(s))                  # same seed, same profile
    assert not np.allclose(a.elevation(s), c.elevation(s))
    d = Iso8608("D", 7, length=500.0)
    assert np.allclose(d.elevation(s), 2.0 * a.elevation(s), rtol=1e-12, atol=1e-15)  # 4x PSD = 2x amplitude
    assert a.elevation(0.0) == 0.0                                          # joins the runway at zero
    assert np.allclose(a.elevation(s[:100] + 500.0 * 1), a.elevation(s[:100]), atol=1e-15)  # periodic
    smooth = Iso8608("C", 7, length=500.0, n_max=1.0)                     # slope = derivative, 1 % of its peak
    ss = np.linspace(3.0, 60.0, 400)
    assert np.max(np.abs(smooth.slope(ss) - _fd_slope(smooth, ss, 1e-3))) < 0.01 * np.max(np.abs(smooth.slope(ss)))
    for bad in ({"road_class": "Z"}, {"seed": -1}, {"dx": 0.1}, {"length": 50.0}):
        kw = {"road_class": "C", "seed": 1, **bad}
        with pytest.raises(ValueError):
            Iso8608(**kw)


def test_sum_adds():
    p = Sum((Sinusoid(0.005, 10.0), Bump(0.02, 4.0, start=3.0)))
    s = np.linspace(0.0, 20.0, 201)
    assert np.allclose(p.elevation(s), Sinusoid(0.005, 10.0).elevation(s) + Bump(0.02, 4.0, start=3.0).elevation(s),
                       rtol=0, atol=1e-16)
    expected = Sinusoid(0.005, 10.0).elevation(4.0) + Bump(0.02, 4.0, start=3.0).elevation(4.0)
    assert p.elevation(4.0) == pytest.approx(expected)


def test_runway_from_config_builds_every_kind(tmp_path):
    csv_path = tmp_path / "m.csv"
    write_profile_csv(csv_path, [0.0, 1.0, 2.0], [0.0, 0.01, 0.0])
    rw = runway_from_config([
        {"kind": "flat"},
        {"kind": "sinusoid", "amplitude": "5 mm", "wavelength": "10 m", "start_time": "3 s"},
        {"kind": "bump", "height": "30 mm", "length": 12, "start": "200 m"},
        {"kind": "step", "height": "1 cm"},
        {"kind": "crack", "depth": "20 mm", "width": "50 mm"},
        {"kind": "measured", "file": "m.csv", "start": "1 km"},
        {"kind": "iso8608", "road_class": "B", "seed": 3, "length": "300 m"},
    ], base_dir=tmp_path)
    kinds = [type(e).__name__ for e in rw.elements]
    assert kinds == ["Flat", "Sinusoid", "Bump", "Step", "Crack", "Measured", "Iso8608"]
    assert rw.elements[1].amplitude == 0.005 and rw.elements[1].start_time == 3.0
    assert rw.elements[5].start == 1000.0 and rw.elements[3].height == 0.01
    single = runway_from_config([{"kind": "sinusoid", "amplitude": 0.005, "wavelength": 10}])
    assert isinstance(single, Sinusoid)
    assert isinstance(runway_from_config([]), Flat)


@pytest.mark.parametrize("items, key, reason", [
    ([{"kind": "wavy"}], "elements.0", "wavy"),
    ([{"kind": "sinusoid", "amplitude": "5 mm"}], "elements.0.sinusoid.wavelength", "missing key"),
    ([{"kind": "sinusoid", "amplitude": "5 kg", "wavelength": "10 m"}], "elements.0.sinusoid.amplitude", "dimension"),
    ([{"kind": "sinusoid", "amplitude": "5 mm", "wavelength": "-10 m"}], "elements.0.sinusoid.wavelength",
     "greater than 0"),
    ([{"kind": "bump", "height": "1 cm", "length": "1 m", "colour": "red"}], "elements.0.bump.colour", "unknown key"),
    ([{"kind": "bump", "height": "1 cm", "length": "1 m", "start": "1 m", "start_time": "1 s"}], "elements.0.bump",
     "not both"),
    ([{"kind": "iso8608", "road_class": "Q", "seed": 1}], "elements.0.iso8608.road_class", ""),
    ([{"kind": "measured", "file": "does-not-exist.csv"}], None, "file not found"),
])
def test_bad_config_refused(items, key, reason):
    with pytest.raises(UserError) as exc:
        runway_from_config(items, source="scenario.toml")
    msg = str(exc.value)
    assert "\n" not in msg
    if key is not None:
        assert "scenario.toml" in msg and f"key '{key}'" in msg, msg
    assert reason in msg, msg


@pytest.mark.parametrize("text, reason", [
    ("", "empty file"),
    ("x,y\n0,0\n1,0\n", "line 1: header"),
    ("distance_m,elevation_m\n0,0\n1\n", "line 3: expected 2 columns"),
    ("distance_m,elevation_m\n0,0\n1,abc\n", "line 3: not a number"),
    ("distance_m,elevation_m\n0,0\n1,0\n1,0.1\n", "line 4: distance 1.0 m does not increase"),
    ("distance_m,elevation_m\n0,0\n1,nan\n", "line 3: values must be finite"),
    ("distance_m,elevation_m\n0,0\n", "at least two samples"),
])
def test_bad_csv_refused(tmp_path, text, reason):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(UserError) as exc:
        read_profile_csv(path)
    msg = str(exc.value)
    assert str(path) in msg and reason in msg, msg
    assert "\n" not in msg


def test_csv_missing_file(tmp_path):
    with pytest.raises(UserError, match="file not found"):
        Measured.from_csv(tmp_path / "nope.csv")


def test_shipped_runways_load():
    names = sorted(p.stem for p in RUNWAYS_DIR.glob("*.toml"))
    assert len(names) >= 4
    for name in names:
        rw = load_runway(name)
        z = rw.elevation(np.linspace(0.0, 500.0, 101))
        assert np.all(np.isfinite(z))


def test_runway_file_unknown_key(tmp_path):
    path = tmp_path / "r.toml"
    path.write_text('elements = []\ncolour = "red"\n')
    with pytest.raises(UserError, match="colour"):
        load_runway(path)
