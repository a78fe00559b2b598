"""What one calibration evaluation runs: every target of the spec on the rig with a parameter vector.

- `frf`: each measured point (f, amplitude, mean) is one closed-loop sine test of the twin
  (`analysis/closed_loop.run_case`: loaded at the mean, first harmonic of load cell / command over whole
  periods). Residuals (gain_twin - gain_meas) / gain_tolerance and wrap(phase_twin - phase_meas) /
  phase_tolerance, two per point. Caveats kept per point: contact lost, valve saturated (fraction of
  the analysed window at |valve_cmd| >= 0.999), a protection tripped.
- `summary`: one run of a scenario, residual (figure - value) / tolerance (side "below": only above counts).
- `margins`: the open-loop gain / phase margins (analysis/margins.py, 1 % valve stepped sine), one residual each.
- `bandwidth`: sine tests at the target's frequencies, the -3 dB crossing (log interpolation) against its
  value (side "below": an upper limit), and optionally the largest gain above `peak_max_db`.
- `tracking`: one run of a scenario, the load cell's gain over the command in a drum-speed window (R6,
  analysis/tracking.py) against `gain_db`, and optionally its lag above `lag_max_deg`.
- `resonance`: the virtual gear's first resonance (R3, command/gear_response.first_resonance).
- `timeseries`: a measured run replayed on the stepped twin (Twin.step with the file's force command and
  drum speed as inputs), one residual per row: (load cell twin - measured) / tolerance_n.

Scenario runs are shared within one evaluation: targets on the same scenario, sets and duration (R6's two
speed windows) take one run. `evaluate(targets, rig_ref, data, sets)` runs in a worker process (plain, picklable arguments) and never
raises for a bad point: a point the twin cannot simulate comes back with its error, and the search
treats it as infeasible (a large cost).
"""

from __future__ import annotations

import math
import time
import traceback

import numpy as np

from ..errors import UserError
from elisa_twin.model.params import BENCH_FIXTURES

#: the cost of a point the twin could not simulate (each residual at this value)
FAILED_RESIDUAL = 1e3


def _wrap_deg(x: float) -> float:
    return (x + 180.0) % 360.0 - 180.0


def _target_rig(target, rig_ref: str, sets: dict):
    from elisa_twin.model.params import load_rig
    rig_sets = dict(sets)
    if target.fixture is not None:
        rig_sets["platform.fixture"] = target.fixture
    return load_rig(rig_ref, rig_sets)


class Runs:
    """The scenario runs of one evaluation, by (scenario, sets, duration): each simulated once."""

    def __init__(self, rig_ref: str, sets: dict):
        self.rig_ref, self.sets, self.done = rig_ref, sets, {}

    def get(self, target):
        from elisa_twin.io.run import resolve_inputs, simulate
        key = (target.scenario, repr(sorted(target.sets.items())), target.duration)
        if key not in self.done:
            inputs = resolve_inputs(target.scenario, {"scenario.rig": self.rig_ref, **target.sets, **self.sets})
            _, result, summary = simulate(inputs, duration=target.duration, progress=False)
            self.done[key] = (result, summary)
        return self.done[key]


def frf_residuals(target, data: np.ndarray, rig_ref: str, sets: dict) -> tuple[list[float], dict]:
    from ..analysis.closed_loop import run_case
    rig = _target_rig(target, rig_ref, sets)
    res, points = [], []
    for f, g, ph, amp, mean in data:
        c = run_case(rig, float(mean), float(amp), float(f))
        res += [(c["gain_db"] - g) / target.gain_tolerance_db,
                _wrap_deg(c["phase_deg"] - ph) / target.phase_tolerance_deg]
        points.append({"freq_hz": float(f), "amplitude_n": float(amp), "mean_n": float(mean),
                       "gain_db": c["gain_db"], "phase_deg": c["phase_deg"], "contact_lost": c["contact_lost"],
                       "valve_saturated_fraction": c["valve_saturated_fraction"],
                       "protection_tripped": c["protection_tripped"]})
    caveats = sorted({k for p in points for k in ("contact_lost", "protection_tripped") if p[k]}
                     | ({"valve_saturated"} if any(p["valve_saturated_fraction"] > 0.01 for p in points) else set()))
    return res, {"points": points, "caveats": caveats}


def summary_residuals(target, runs: Runs) -> tuple[list[float], dict]:
    _, summary = runs.get(target)
    if target.figure not in summary or not isinstance(summary[target.figure], (int, float)):
        raise UserError(f"the summary of {target.scenario} has no figure {target.figure!r}", key="figure")
    v = float(summary[target.figure])
    caveats = ([] if summary.get("reached_standstill", True) else ["no standstill"]) + \
        (["contact_lost"] if "contact_lost" in summary else [])
    miss = v - target.value
    return [(max(miss, 0.0) if target.side == "below" else miss) / target.tolerance], {"figure": v, "caveats": caveats}


def margins_residuals(target, rig_ref: str, sets: dict) -> tuple[list[float], dict]:
    from ..analysis.margins import DEFAULT_FORCE, Excitation, margins, open_loop, plant_frf
    rig = _target_rig(target, rig_ref, sets)
    locked = rig.platform.fixture in BENCH_FIXTURES
    force = (0.0 if locked else DEFAULT_FORCE) if target.force is None else target.force
    meas = plant_frf(rig, force, Excitation(), workers=1)
    m = margins(meas.freqs, open_loop(rig, meas.freqs, meas.H))
    res = []
    for key, tol in (("gain_margin_db", target.gain_margin_tolerance_db),
                     ("phase_margin_deg", target.phase_margin_tolerance_deg)):
        want = getattr(target, key)
        if want is not None:
            got = m[key]
            res.append(FAILED_RESIDUAL if got is None else (got - want) / tol)   # None: no crossover (unstable)
    caveats = ["contact_lost"] if meas.contact_lost and not locked else []
    return res, {"gain_margin_db": m["gain_margin_db"], "phase_margin_deg": m["phase_margin_deg"],
                 "gain_crossover_hz": m.get("gain_crossover_hz"), "caveats": caveats}


def bandwidth_residuals(target, rig_ref: str, sets: dict) -> tuple[list[float], dict]:
    from ..analysis.closed_loop import DEFAULT_MEAN, DISTORTION_LIMIT, bandwidth, run_case
    rig = _target_rig(target, rig_ref, sets)
    mean = (0.0 if rig.platform.fixture in BENCH_FIXTURES else DEFAULT_MEAN) if target.mean is None else target.mean
    cases = [run_case(rig, mean, target.amplitude, f) for f in target.freqs]
    gains = np.array([c["gain_db"] for c in cases])
    bw = bandwidth(np.array(target.freqs), gains)
    caveats = sorted({k for c in cases for k in ("contact_lost", "protection_tripped") if c[k]}
                     | ({"valve_saturated"} if any(c["valve_saturated_fraction"] > 0.01 for c in cases) else set()))
    if bw is None:                                   # above the grid: counted at its last frequency
        caveats.append("no -3 dB crossing in freqs")
    value = target.freqs[-1] if bw is None else bw
    miss = value - target.bandwidth_hz
    res = [(max(miss, 0.0) if target.side == "below" else miss) / target.tolerance_hz]
    peak = float(gains.max())
    if target.peak_max_db is not None:
        res.append(max(peak - target.peak_max_db, 0.0) / target.peak_tolerance_db)
    # a limit cycle's first-harmonic gain means nothing: its excess distortion is a residual of its own
    # (0 for a sine response; one tolerance per 0.1 beyond the limit)
    worst = max(c["distortion"] for c in cases)
    res.append(max(worst - DISTORTION_LIMIT, 0.0) / 0.1)
    if worst > DISTORTION_LIMIT:
        caveats.append("no sine response (limit cycle)")
    return res, {"bandwidth_hz": bw, "peak_db": peak, "gain_db": [float(g) for g in gains],
                 "distortion_max": worst, "caveats": caveats}


def tracking_residuals(target, runs: Runs) -> tuple[list[float], dict]:
    from ..analysis.tracking import force_tracking_gain
    result, summary = runs.get(target)
    g = force_tracking_gain(result.signals, *target.speeds)
    if g.samples == 0 or not math.isfinite(g.gain_db):
        raise UserError(f"the run never reaches drum tip speeds {target.speeds[0]:g}-{target.speeds[1]:g} m/s "
                        "while the leg is loaded", key="speeds")
    res = [(g.gain_db - target.gain_db) / target.gain_tolerance_db]
    if target.lag_max_deg is not None:
        res.append(max(g.phase_lag_deg - target.lag_max_deg, 0.0) / target.lag_tolerance_deg)
    return res, {"gain_db": g.gain_db, "phase_lag_deg": g.phase_lag_deg, "samples": g.samples,
                 "caveats": ["contact_lost"] if "contact_lost" in summary else []}


def resonance_residuals(target, rig_ref: str, sets: dict) -> tuple[list[float], dict]:
    from ..command.aircraft import load_aircraft, with_mass_factor
    from ..command.gear_response import first_resonance
    from elisa_twin.model.params import load_rig
    aircraft = with_mass_factor(load_aircraft(), target.mass_factor)
    r = first_resonance(aircraft, load_rig(rig_ref, sets), speed=target.speed, x0=target.x0)
    return [(r.frequency_hz - target.frequency_hz) / target.tolerance_hz], {
        "frequency_hz": r.frequency_hz, "damping_ratio": r.damping_ratio, "caveats": []}


def replay(target, data: np.ndarray, rig_ref: str, sets: dict):
    """The twin stepped through a measured run: the file's force command (and drum tip speed, where given)
    as the inputs at each tick; returns the run's RunResult up to the file's last time."""
    from elisa_twin.io.run import build_twin, resolve_inputs
    twin = build_twin(resolve_inputs(target.scenario, {"scenario.rig": rig_ref, **target.sets, **sets}))
    t_file, t_end = data[:, 0], float(data[-1, 0])
    has_drum = not np.isnan(data[0, 3])
    twin.reset(duration=t_end)
    tick = twin.n_ctrl * twin.dt
    for _ in range(int(math.floor(t_end / tick + 1e-9)) + 1):
        t = twin.time
        twin.set_input("force_cmd", float(np.interp(t, t_file, data[:, 1])))
        if has_drum:
            twin.set_input("drum_speed_set", float(np.interp(t, t_file, data[:, 3])))
        try:
            twin.step(1)
        except RuntimeError:                    # the run reached the reset's duration (or the scenario's end)
            break
    return twin.result()


def timeseries_residuals(target, data: np.ndarray, rig_ref: str, sets: dict) -> tuple[list[float], dict]:
    result = replay(target, data, rig_ref, sets)
    t, f = result.signals["time"], result.signals["load_cell_force"]
    start = data[0, 0] if target.start is None else target.start
    rows = data[data[:, 0] >= start - 1e-12]
    if t.size == 0 or rows[-1, 0] > t[-1] + 1e-9:
        raise UserError(f"the twin's run of {target.scenario} ended at {t[-1] if t.size else 0.0:g} s, before the "
                        f"file's last time {rows[-1, 0]:g} s", key="scenario")
    err = np.interp(rows[:, 0], t, f) - rows[:, 2]
    from elisa_twin.io.outputs import contact_lost
    caveats = (["contact_lost"] if contact_lost(result.signals) else []) + \
        (["protection tripped"] if any(k.startswith("trip_") for k in result.events) else [])
    return list(err / target.tolerance_n), {"rms_error_n": float(np.sqrt(np.mean(err ** 2))),
                                           "max_error_n": float(np.max(np.abs(err))), "rows": int(len(rows)),
                                           "caveats": caveats}


RESIDUALS = {"margins": margins_residuals, "bandwidth": bandwidth_residuals, "resonance": resonance_residuals}
RUN_RESIDUALS = {"summary": summary_residuals, "tracking": tracking_residuals}
DATA_RESIDUALS = {"frf": frf_residuals, "timeseries": timeseries_residuals}


def evaluate(targets, rig_ref: str, data: dict, sets: dict) -> dict:
    """{"residuals": {name: [..]}, "details": {name: {...}}, "error": str | None, "wall_s": float}."""
    t0 = time.perf_counter()
    residuals, details = {}, {}
    runs = Runs(rig_ref, sets)
    try:
        for t in targets:
            if t.kind in DATA_RESIDUALS:
                r, d = DATA_RESIDUALS[t.kind](t, data[t.name], rig_ref, sets)
            elif t.kind in RUN_RESIDUALS:
                r, d = RUN_RESIDUALS[t.kind](t, runs)
            else:
                r, d = RESIDUALS[t.kind](t, rig_ref, sets)
            residuals[t.name], details[t.name] = [float(v) for v in r], d
            if not all(math.isfinite(v) for v in residuals[t.name]):
                raise ArithmeticError(f"target {t.name}: non-finite residual")
        error = None
    except UserError as exc:
        error = exc.one_line()
    except Exception as exc:  # noqa: BLE001 - one bad point must not stop the search
        error = f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=3)}"
    if error is not None:
        residuals = {t.name: [FAILED_RESIDUAL] * n_residuals(t, data) for t in targets}
    return {"residuals": residuals, "details": details, "error": error, "wall_s": time.perf_counter() - t0}


def n_residuals(target, data: dict) -> int:
    if target.kind == "frf":
        return 2 * len(data[target.name])
    if target.kind == "timeseries":
        start = data[target.name][0, 0] if target.start is None else target.start
        return int(np.sum(data[target.name][:, 0] >= start - 1e-12))
    if target.kind == "margins":
        return (target.gain_margin_db is not None) + (target.phase_margin_deg is not None)
    if target.kind == "bandwidth":
        return 1 + (target.peak_max_db is not None)
    if target.kind == "tracking":
        return 1 + (target.lag_max_deg is not None)
    return 1
