"""Time-domain confirmation of the capability envelope (paper Fig. 12-13, R4).

`capability.py` predicts from the closed-loop sine tests which sinusoidal runways (amplitude X0, pitch
L0) the rig reproduces at every speed up to v_max: X0 <= X0_max(f) for all f <= v_max / L0, with
X0_max(f) from the -3 dB bandwidths. This module runs the twin on such runways and checks the
prediction, point by point, with the same criterion:

- the runway: the shipped `irregular-5mm-10m-60` (6 t aircraft touching down at 60 m/s, irregularities
  from t = 5 s, E-brake from 6 s after touchdown, through the leg resonance to standstill) with its
  sinusoid replaced by X0, L0 (a scenario variant file `base = "irregular-5mm-10m-60"`, written beside
  the runs so that each can be rerun with `elisa-twin run FILE`);
- the deceleration (`DECELERATIONS`): "braking", the scenario's 2500 N m (~0.37 g, the paper's Fig. 17
  test), or "quasi-steady", 250 N m (~0.06 g with the rolling resistance). The envelope's demand is the
  steady-state response of the aircraft on its gear (gear_response.py), and the leg resonance (~2.3 Hz,
  damping 0.08, build-up time 1 / (zeta omega) ~ 0.9 s) needs a slow sweep to reach it, so a braking
  run tests less than the envelope claims and the quasi-steady run tests what it claims (the figures:
  docs/analyses.md);
- the figure: while the drum slows from v_max, the runway's frequency f = v / L0 sweeps from
  v_max / L0 down. The record is cut into frequency windows [f_k, 1.25 f_k] (speed windows
  [L0 f_k, 1.25 L0 f_k]) from `F_MIN` to v_max / L0; in each the gain and phase lag of the load-cell
  force over the command come from `tracking.force_tracking_gain` with the band-pass [f_k / 1.25,
  1.25^2 f_k] around the window (the runway's force there, not the static load or the other windows);
- reproduced: in every window where the command's band-passed amplitude is at least `MIN_FORCE` (a
  window with no irregularity force tests nothing) the gain stays within -3 dB and the valve sits at its
  stop for at most the capability's `saturation_limit` of the window's time: the envelope's own
  criteria (capability.py; a capability document made with `saturation_limit = None` judges the gain
  alone); the largest deviation in dB, the largest lag, the valve's saturated time and the wheel's
  contact loss are reported beside it.

A point is *inside* when the capability document says X0 <= X0_max(f) for every tabulated f <=
v_max / L0 (and v_max / L0 is within its table), else *outside*. An envelope that its own runs contradict (an inside point not reproduced,
an outside point reproduced with margin) is a defect of the envelope: `agrees` says so per point.

`analyze_envelope_runs(capability_doc, out_dir, points=None, workers=2)` writes envelope_runs.json,
envelope_runs.csv (one row per point and window) and envelope_runs.png (gain against frequency per
point), the scenario files and each run's signals.parquet under runs/.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .tracking import force_tracking_gain

BASE_SCENARIO = "irregular-5mm-10m-60"
F_MIN = 0.8                 # Hz, lowest window (below it the leg follows the runway quasi-statically)
WINDOW_RATIO = 1.25         # frequency ratio of one window
MIN_FORCE = 500.0           # N, band-passed command amplitude below which a window tests nothing
GAIN_LIMIT_DB = -3.0        # the envelope's criterion
#: brake torque of the run [N m] per deceleration mode (None: the base scenario's ramp to 2500 N m)
DECELERATIONS = {"braking": None, "quasi-steady": 250.0}
QUASI_STEADY_DURATION = "200 s"   # 60 m/s to standstill at ~0.6 m/s^2 (98 s measured) with margin
SATURATION = 0.999          # |valve command| at or above this counts as saturated


def inside_envelope(cap: dict, x0: float, pitch: float) -> bool:
    """X0 <= X0_max(f) at every tabulated f <= v_max / L0 of the capability document (capability.reproduces:
    for a "pitch" document X0_max at the speed f L0); a pitch whose top frequency lies beyond the tabulated
    range is outside (nothing is known there)."""
    from .capability import reproduces
    return reproduces(cap, x0, pitch)


def default_points(cap: dict) -> list[tuple[float, float]]:
    """Three points inside and two outside the envelope of `cap`, (X0 [m], L0 [m]): the paper's two
    (6 mm / 10 m, 20 mm / 35.9 m) wherever they fall, then 20 mm at 1.1 x and 0.9 x its shortest pitch (the
    boundary, from both sides), 6 mm at 1.5 x and 0.6 x its shortest pitch (L_min from the capability
    document), and 2 mm at the shortest pitch of 4 mm x 1.5."""
    x0s = np.asarray(cap["x0_m"], float)
    lmin = np.asarray(cap["min_pitch_m"], float)

    def l_min(x0):
        return float(np.interp(x0, x0s, lmin))

    pts = [(0.006, 10.0), (0.020, 35.9), (0.020, 1.1 * l_min(0.020)), (0.006, 1.5 * l_min(0.006)),
           (0.020, 0.9 * l_min(0.020)), (0.006, 0.6 * l_min(0.006)), (0.002, 1.5 * l_min(0.004))]
    inside = [p for p in pts if inside_envelope(cap, *p)]
    outside = [p for p in pts if not inside_envelope(cap, *p)]
    return inside[:3] + outside[:2]


def scenario_text(x0: float, pitch: float, name: str, deceleration: str = "braking") -> str:
    torque = DECELERATIONS[deceleration]
    text = (f'# {x0 * 1e3:g} mm / {pitch:g} m sinusoidal runway at 60 m/s (elisa_twin/analysis/envelope_runs.py)\n'
            f'base = "{BASE_SCENARIO}"\nname = "{name}"\n'
            f'description = "envelope check: +-{x0 * 1e3:g} mm, {pitch:g} m pitch, {deceleration} from 60 m/s"\n')
    if torque is not None:
        text += f'duration = "{QUASI_STEADY_DURATION}"\n'
    text += (f'\n[[aircraft_model.runway_elements]]\nkind = "sinusoid"\namplitude = "{x0} m"\n'
             f'wavelength = "{pitch} m"\nstart_time = "5 s"\n')
    if torque is not None:
        text += (f'\n[[brake_command]]\nkind = "ramp"\nanchor = "braking"\nduration = "0.5 s"\n'
                 f'value = "{torque:g} N*m"\n')
    return text


def windows(pitch: float, v_max: float) -> list[tuple[float, float]]:
    """Frequency windows [f_k, ratio f_k] from F_MIN up to v_max / L0."""
    out, f = [], F_MIN
    top = v_max / pitch
    while f < top:
        out.append((f, min(f * WINDOW_RATIO, top)))
        f *= WINDOW_RATIO
    return out


def judge(signals, x0: float, pitch: float, v_max: float, saturation_limit: float | None = None) -> dict:
    """Per frequency window the gain / lag of the load-cell force over the command, the valve's saturated
    fraction, and the verdict (module docstring)."""
    from scipy import signal as sps
    t = np.asarray(signals["time"], float)
    T = float(t[1] - t[0])
    cmd = np.asarray(signals["force_cmd"], float)
    v = np.asarray(signals["drum_tip_speed"], float)
    u = np.asarray(signals["valve_cmd"], float)
    phase = np.rint(np.asarray(signals["phase"], float)).astype(int)
    loaded = np.isin(phase, (3, 4, 5))
    saturated = loaded & (np.abs(u) >= SATURATION)
    rows = []
    for f0, f1 in windows(pitch, v_max):
        band = (f0 / WINDOW_RATIO, f1 * WINDOW_RATIO)
        g = force_tracking_gain(signals, pitch * f0, pitch * f1, band)
        sos = sps.butter(4, band, btype="bandpass", fs=1.0 / T, output="sos")
        c = np.abs(sps.hilbert(sps.sosfiltfilt(sos, cmd)))
        win = (v >= pitch * f0) & (v <= pitch * f1)
        amp = float(np.median(c[win])) if np.any(win) else 0.0
        sat = float(np.mean(saturated[win & loaded])) if np.any(win & loaded) else 0.0
        tested = bool(amp >= MIN_FORCE and g.samples > 0)
        ok = g.gain_db >= GAIN_LIMIT_DB and (saturation_limit is None or sat <= saturation_limit)
        rows.append({"f_lo_hz": f0, "f_hi_hz": f1, "speed_lo_mps": pitch * f0, "speed_hi_mps": pitch * f1,
                     "command_amplitude_n": amp, "gain_db": g.gain_db, "phase_lag_deg": g.phase_lag_deg,
                     "valve_saturated_fraction": sat, "samples": g.samples, "tested": tested,
                     "passed": bool(tested and ok)})
    tested = [r for r in rows if r["tested"]]
    worst = min((r["gain_db"] for r in tested), default=math.nan)
    dev = max((abs(r["gain_db"]) for r in tested), default=math.nan)
    lag = max((abs(r["phase_lag_deg"]) for r in tested), default=math.nan)
    return {"windows": rows, "worst_gain_db": worst, "largest_deviation_db": dev, "largest_lag_deg": lag,
            "largest_window_saturation": max((r["valve_saturated_fraction"] for r in tested), default=math.nan),
            "reproduced": all(r["passed"] for r in tested) if tested else None,    # None: no window tested
            "valve_saturated_s": float(np.count_nonzero(saturated) * T),
            "contact_lost": bool(np.any(loaded & (np.asarray(signals["tire_force"], float) <= 0.0))),
            "force_tracking_rms_n": float(np.sqrt(np.mean((np.asarray(signals["load_cell_force"])[loaded]
                                                           - cmd[loaded]) ** 2))) if np.any(loaded) else math.nan}


def _run_point(path: str, out_dir: str) -> dict:
    """One envelope run (a worker): the scenario file, its run folder; returns the signals it needs."""
    from ..api import run
    r = run(path, progress=False)
    r.save(out_dir, rerun=False)
    names = ("time", "force_cmd", "load_cell_force", "drum_tip_speed", "valve_cmd", "phase", "tire_force")
    return {n: np.asarray(r[n]) for n in names} | {"_standstill": bool(r.summary.get("reached_standstill", False))}


def analyze_envelope_runs(cap: dict, out_dir: str | Path, points=None, workers: int = 2, progress=None,
                          deceleration: str = "braking") -> dict:
    if deceleration not in DECELERATIONS:
        raise ValueError(f"deceleration must be one of {', '.join(DECELERATIONS)}, got {deceleration!r}")
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    pts = default_points(cap) if points is None else [tuple(map(float, p)) for p in points]
    v_max = float(cap["speed_mps"])
    jobs = []
    for x0, pitch in pts:
        name = f"envelope-{x0 * 1e3:g}mm-{pitch:.3g}m" + ("" if deceleration == "braking" else f"-{deceleration}")
        path = out / "runs" / f"{name}.toml"
        path.write_text(scenario_text(x0, pitch, name, deceleration))
        jobs.append((x0, pitch, name, str(path), str(out / "runs" / name)))
    if workers > 1 and len(jobs) > 1:
        from elisa_twin.analysis.sweep import process_pool
        with process_pool(min(workers, len(jobs))) as ex:
            futs = [ex.submit(_run_point, j[3], j[4]) for j in jobs]
            results = []
            for j, fu in zip(jobs, futs):
                results.append(fu.result())
                if progress:
                    progress(f"envelope run {j[2]}: done")
    else:
        results = []
        for j in jobs:
            results.append(_run_point(j[3], j[4]))
            if progress:
                progress(f"envelope run {j[2]}: done")
    doc_points = []
    for (x0, pitch, name, path, run_dir), sig in zip(jobs, results):
        inside = inside_envelope(cap, x0, pitch)
        j = judge(sig, x0, pitch, v_max, cap.get("saturation_limit"))
        doc_points.append({"name": name, "x0_m": x0, "pitch_m": pitch, "top_frequency_hz": v_max / pitch,
                           "inside_envelope": inside,
                           "agrees": None if j["reproduced"] is None else j["reproduced"] == inside,
                           "reached_standstill": sig["_standstill"], "scenario": path, "run": run_dir,
                           "command": f"elisa-twin run {path}", **j})
    doc = {"base_scenario": BASE_SCENARIO, "deceleration": deceleration,
           "brake_torque_n_m": DECELERATIONS[deceleration], "speed_mps": v_max, "criterion_db": GAIN_LIMIT_DB,
           "capability_demand": cap.get("demand_kind", "envelope"),
           "saturation_limit": cap.get("saturation_limit"),
           "window_ratio": WINDOW_RATIO, "min_force_n": MIN_FORCE, "points": doc_points,
           "contradictions": [p["name"] for p in doc_points if p["agrees"] is False],
           "untested": [p["name"] for p in doc_points if p["agrees"] is None],
           "method": f"runs on sinusoidal runways from 60 m/s, {deceleration}; per frequency window the load-cell "
                     "gain over the command (elisa_twin/analysis/envelope_runs.py)"}
    (out / "envelope_runs.json").write_text(json.dumps(doc, indent=2, default=float))
    with open(out / "envelope_runs.csv", "w") as fh:
        fh.write("name,x0_m,pitch_m,inside_envelope,f_lo_hz,f_hi_hz,command_amplitude_n,gain_db,phase_lag_deg,"
                 "valve_saturated_fraction,tested,passed\n")
        for p in doc_points:
            for w in p["windows"]:
                fh.write(f"{p['name']},{p['x0_m']},{p['pitch_m']},{p['inside_envelope']},{w['f_lo_hz']:.4g},"
                         f"{w['f_hi_hz']:.4g},{w['command_amplitude_n']:.1f},{w['gain_db']:.3f},"
                         f"{w['phase_lag_deg']:.2f},{w['valve_saturated_fraction']:.4f},{w['tested']},{w['passed']}\n")
    fig = envelope_runs_figure(doc)
    fig.savefig(out / "envelope_runs.png", dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return doc


def verdict(reproduced) -> str:
    return "untested" if reproduced is None else "reproduced" if reproduced else "not reproduced"


def envelope_runs_figure(doc: dict):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for p in doc["points"]:
        w = [x for x in p["windows"] if x["tested"]]
        f = [math.sqrt(x["f_lo_hz"] * x["f_hi_hz"]) for x in w]
        ls = "-" if p["inside_envelope"] else "--"
        ax.semilogx(f, [x["gain_db"] for x in w], ls, marker="o",
                    label=f"{p['x0_m'] * 1e3:g} mm / {p['pitch_m']:.3g} m ({'inside' if p['inside_envelope'] else 'outside'}"
                          f", {verdict(p['reproduced'])})")
    ax.axhline(doc["criterion_db"], color="k", lw=0.8)
    ax.set_xlabel("runway frequency f = v / L0 [Hz]")
    ax.set_ylabel("load-cell force / command [dB]")
    ax.set_title(f"Envelope check in the time domain: {doc.get('deceleration', 'braking')} from 60 m/s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


__all__ = ["analyze_envelope_runs", "default_points", "inside_envelope", "judge", "windows", "envelope_runs_figure"]
