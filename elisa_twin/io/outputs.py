"""A run's outputs (docs/design.md §6): signals.parquet, summary.json, params.resolved.toml, recording.rrd.

Everything is written into a temporary sibling folder and moved into place only when complete,
so an interrupted or failed run leaves nothing half-written. An existing output folder is replaced
only if it holds a previous run (a `summary.json`) or is empty.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import tomli_w

from elisa_twin.errors import UserError
from elisa_twin.sim.loop import RunResult
from elisa_twin.control.sequencer import BRAKING, LOADING, PHASE_NAMES, STANDSTILL, TOUCHDOWN

PACKAGES = ("elisa-twin", "mujoco", "numpy", "numba", "scipy", "rerun-sdk", "pint", "pydantic", "pyarrow")


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine_info() -> dict[str, str]:
    """The machine a run was made on: the last bits of a run depend on it (CPU model and the LLVM
    target numba compiles for), so golden summaries record it beside the package versions."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import llvmlite.binding as llvm
        target = llvm.get_host_cpu_name()
    except Exception:                       # noqa: BLE001 - informative only
        target = "unknown"
    return {"system": platform.system(), "arch": platform.machine(), "cpu": cpu, "numba_target": target,
            "cores": str(os.cpu_count())}


def signals_table(result: RunResult) -> pa.Table:
    fields = [pa.field(name, pa.float64(), metadata={"unit": result.units[name]}) for name in result.signals]
    schema = pa.schema(fields, metadata={"source": "elisa-twin", "time_column": "time"})
    return pa.Table.from_arrays([pa.array(v) for v in result.signals.values()], schema=schema)


def read_signals(run_dir: Path) -> pa.Table:
    """signals.parquet of a run folder (written by `write_run`)."""
    sig = Path(run_dir) / "signals.parquet"
    if not sig.is_file():
        raise UserError("not a run folder (no signals.parquet)", file=str(run_dir))
    return pq.read_table(sig)


def write_parquet(result: RunResult, path: Path) -> None:
    pq.write_table(signals_table(result), path, compression="zstd", write_statistics=False)


#: the touchdown's window [s]: the impact, the strut's first stroke and rebound (Fig. 14: about 1 s)
TOUCHDOWN_WINDOW_S = 1.0


def summarize(result: RunResult) -> dict:
    """Key figures of a run, computed from the recorded signals (SI units, names say which). The force
    tracking runs from the end of the touchdown's window (or the loaded event, if later) to standstill;
    the touchdown's own figures are the `touchdown` block (touchdown_tracking)."""
    s, ev = result.signals, result.events
    t = s["time"]
    phase = s["phase"]
    out: dict = {
        "phases_reached": [PHASE_NAMES[int(p)] for p in np.unique(phase)],
        "events_s": {k: round(v, 6) for k, v in ev.items()},
        "peak_force_hla_n": float(np.max(s["force_hla"])),
        "peak_tire_force_n": float(np.max(s["tire_force"])),
        "peak_shock_stroke_m": float(np.max(s["shock_stroke"])),
    }
    loaded = (phase >= LOADING) & (phase <= STANDSTILL)
    if "touchdown" in ev:                                   # the touchdown's window has its own block
        loaded &= t >= ev["touchdown"] + TOUCHDOWN_WINDOW_S
    if loaded.any():
        err = s["load_cell_force"][loaded] - s["force_cmd"][loaded]   # what the force loop regulates
        out["force_tracking_rms_n"] = float(np.sqrt(np.mean(err ** 2)))
        out["force_tracking_max_abs_n"] = float(np.max(np.abs(err)))
    if "touchdown" in ev:
        i = int(np.searchsorted(t, ev["touchdown"]))
        out["touchdown_tip_speed_m_s"] = float(s["drum_tip_speed"][i])
        rolling = np.nonzero((t > ev["touchdown"]) & (np.abs(s["slip"]) < 0.05))[0]
        if rolling.size:
            out["wheel_spin_up_time_s"] = float(t[rolling[0]] - ev["touchdown"])
    if "braking" in ev:
        start = ev["braking"]
        end = ev.get("standstill", float(t[-1]))
        sel = (t >= start) & (t <= end)
        v = s["drum_tip_speed"][sel]
        out["braking_start_tip_speed_m_s"] = float(v[0])
        out["stopping_distance_m"] = float(np.trapezoid(v, t[sel]))
        out["stopping_time_s"] = float(end - start)
        out["reached_standstill"] = "standstill" in ev
        out["mean_deceleration_m_s2"] = float((v[0] - v[-1]) / max(end - start, 1e-12))
        braking = phase == BRAKING
        out["max_slip_braking"] = float(np.max(s["slip"][braking])) if braking.any() else 0.0
        out["peak_brake_torque_n_m"] = float(np.max(s["brake_torque"]))
    touch = touchdown_tracking(s, ev)
    if touch is not None:
        out["touchdown"] = touch
    lost = contact_lost(s)
    if lost is not None:
        out["contact_lost"] = lost
    if "brake_clamp_limited" in result.extra:
        out["brake_clamp_limited"] = result.extra["brake_clamp_limited"]
    if "protections" in result.extra:
        out["protections"] = protections_summary(result)
    return out


def touchdown_tracking(s: dict, ev: dict) -> dict | None:
    """The touchdown as the load cell sees it, over the first ``TOUCHDOWN_WINDOW_S`` after the touchdown
    event (a fixed window, so runs with another position-set release compare): peak command and load-cell
    force, the load cell's minimum (a wrong-way dip), the tracking error's rms and largest magnitude, and
    the largest one-sample step of the command within +-5 ms of touchdown (the switch from the descent's
    set to the aircraft model's command), and the caveats: the time the valve is saturated and the time
    the position loop's bound has the valve. None without a touchdown."""
    if "touchdown" not in ev:
        return None
    t = s["time"]
    start = ev["touchdown"]
    end = min(start + TOUCHDOWN_WINDOW_S, float(t[-1]))
    sel = (t >= start) & (t <= end)
    if not sel.any():
        return None
    cmd, cell = s["force_cmd"], s["load_cell_force"]
    err = cell[sel] - cmd[sel]
    near = np.nonzero(np.abs(t - start) <= 5e-3)[0]
    step = float(np.max(np.abs(np.diff(cmd[near[0]:near[-1] + 1])))) if near.size > 1 else 0.0
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    out = {"start_s": float(start), "end_s": float(end),
           "peak_force_cmd_n": float(np.max(cmd[sel])), "peak_load_cell_n": float(np.max(cell[sel])),
           "min_load_cell_n": float(np.min(cell[sel])),
           "tracking_rms_n": float(np.sqrt(np.mean(err ** 2))), "tracking_max_abs_n": float(np.max(np.abs(err))),
           "command_step_n": step}
    if "valve_cmd" in s and "position_bound" in s:                  # the servo-hydraulic HLA's caveats
        u, bound = s["valve_cmd"][sel], s["position_bound"][sel]
        out["valve_saturated_s"] = float(np.sum(np.abs(u) >= 0.999)) * dt
        out["position_bound_capped_s"] = float(np.sum((np.abs(u - bound) < 1e-3) & (bound < 0.999))) * dt
    return out


def contact_lost(s: dict) -> dict | None:
    """Where the test is invalid: from touchdown to standstill, the wheel off the drum (tire force 0) while
    the command still loads the leg (force_cmd > 0). Total time, the first instant, the intervals (first
    ten: start, end, the largest command and virtual MLG tire force in them); None when it never happens."""
    t, phase = s["time"], s["phase"]
    off = (phase >= TOUCHDOWN) & (phase <= STANDSTILL) & (s["tire_force"] <= 0.0) & (s["force_cmd"] > 0.0)
    if not off.any():
        return None
    edges = np.diff(np.concatenate(([0], off.astype(np.int8), [0])))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]      # [start, end) row ranges
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    intervals = []
    for a, b in zip(starts[:10], ends[:10]):
        iv = {"start_s": float(t[a]), "end_s": float(t[b - 1]) + dt,
              "max_force_cmd_n": float(np.max(s["force_cmd"][a:b]))}
        if "mlg_tire_force" in s:
            iv["max_virtual_tire_force_n"] = float(np.max(s["mlg_tire_force"][a:b]))
        intervals.append(iv)
    return {"total_s": float(np.sum(off)) * dt, "first_s": float(t[starts[0]]), "intervals": int(starts.size),
            "first_intervals": intervals}


def protections_summary(result: RunResult) -> dict:
    """The protections block (protections.py): the first trip, its time, value and threshold, every
    monitor's band and extremes, and from the signals what the rig reached after the trip: the peak
    force on the leg (load cell, true) and of the HLA, the platform's lowest and highest position and
    where it ended."""
    block = dict(result.extra["protections"])
    t0 = block.get("trip_time_s")
    if t0 is not None:
        s = result.signals
        after = s["time"] >= t0 - 1e-9
        z = s["platform_z"][after]
        block["after_trip"] = {
            "peak_load_cell_force_n": float(np.max(np.abs(s["load_cell_force"][after]))),
            "peak_force_hla_n": float(np.max(np.abs(s["force_hla"][after]))),
            "platform_z_at_trip_m": float(z[0]), "platform_z_min_m": float(np.min(z)),
            "platform_z_max_m": float(np.max(z)), "platform_z_end_m": float(z[-1]),
            "peak_drum_tip_speed_m_s": float(np.max(np.abs(s["drum_tip_speed"][after]))),
            "drum_motor_torque_max_abs_n_m": float(np.max(np.abs(s["drum_motor_torque"][after]))),
        }
    return block


def prepare_out_dir(out: Path) -> None:
    """Refuse an output folder that exists and is neither empty nor a previous run."""
    if out.exists():
        if not out.is_dir():
            raise UserError("exists and is not a folder", file=str(out))
        if any(out.iterdir()) and not (out / "summary.json").is_file():
            raise UserError("exists, is not empty and is not a previous run folder (no summary.json); "
                            "choose another --out", file=str(out))


def write_run(out: Path, result: RunResult, summary: dict, resolved: dict, model=None, rerun: bool = True,
              recording_id: str = "run", camera: bool = False, recording: Path | None = None) -> None:
    """Write all outputs into `out` atomically (temporary folder, then rename). The recording is made
    from `model` and the result's poses, or copied from `recording` (a loaded run's)."""
    out = Path(out)
    prepare_out_dir(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)            # mkdtemp makes 0700; a run folder is an ordinary folder
    try:
        write_parquet(result, tmp / "signals.parquet")
        (tmp / "params.resolved.toml").write_text(tomli_w.dumps(resolved))
        if rerun and recording is not None:
            shutil.copy2(recording, tmp / "recording.rrd")
        elif rerun and model is not None:
            from elisa_twin.io.recording import write_run_recording
            write_run_recording(tmp / "recording.rrd", model, result.signals, result.units, result.pose_times,
                                result.poses, recording_id, camera=camera)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
