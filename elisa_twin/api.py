"""The Python API: load rigs and scenarios, run, inspect, plot, save, compare.

    import elisa_twin as et
    r = et.run("sine-5kN-2Hz", duration=1.0, set={"tire.stiffness": "1.5 MN/m"})
    r.summary["peak_tire_force_n"]; r.signals.to_pandas(); r.plot().savefig("run.png")
    r.save("runs/sine"); et.Run.load("runs/sine").compare(r)

The CLI (`elisa-twin run`, `plot`, `compare`) goes through the same functions: `resolve_inputs` and
`simulate` (run.py), `write_run` (outputs.py), `compare_signals` (compare.py), `plot_signals` here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .errors import UserError
from elisa_twin.model.params import BENCH_FIXTURES, Rig
from elisa_twin.model.params import load_rig as _load_rig
from elisa_twin.model.scenario import Scenario
from elisa_twin.model.scenario import load_scenario as _load_scenario

__all__ = ["load_rig", "load_scenario", "run", "twin", "Run", "sweep", "Sweep", "calibrate", "plot_signals", "Analysis",
           "margins", "closed_loop", "gear_response", "capability"]


def load_rig(name_or_path: str | Path, set: dict[str, Any] | None = None) -> Rig:  # noqa: A002 - the CLI's word
    """A rig by shipped name ("baseline", "six-disks") or path, with dotted-key overrides
    (`set={"drum.diameter": "2.2 m"}`). `rig.diff(other)` lists the parameters that differ."""
    return _load_rig(name_or_path, set)


def load_scenario(name_or_path: str | Path, set: dict[str, Any] | None = None) -> Scenario:  # noqa: A002
    """A scenario by shipped name ("landing-dry-55") or path, with dotted scenario-key overrides
    (`set={"surface": "wet_asphalt"}`, without the CLI's `scenario.` prefix)."""
    return _load_scenario(name_or_path, set)[0]


def run(scenario: str | Path, *, rig: str | Path | None = None, set: dict[str, Any] | None = None,  # noqa: A002
        duration: float | None = None, progress: bool = True) -> "Run":
    """Simulate a scenario (shipped name, path, or a run's params.resolved.toml) on its rig, or on `rig`
    (a shipped name or path); `set` overrides rig keys ("tire.stiffness") and scenario keys
    ("scenario.surface") as `elisa-twin run --set` does; `duration` [s] cuts the run short."""
    from elisa_twin.io.run import simulate
    if duration is not None and not (isinstance(duration, (int, float)) and np.isfinite(duration) and duration > 0):
        raise UserError(f"must be a positive number of seconds, got {duration!r}", key="duration")
    inputs = _inputs(scenario, rig, set)
    twin, result, summary = simulate(inputs, duration=duration, progress=progress)
    from elisa_twin.io.outputs import signals_table
    return Run(signals_table(result), summary, inputs.resolved, _result=result, _model=twin.model,
               _recording_id=f"{inputs.scenario.name}-{inputs.sha256[:12]}")


def twin(scenario: str | Path, *, rig: str | Path | None = None, set: dict[str, Any] | None = None,  # noqa: A002
         inner_loop: str = "auto"):
    """The twin of a scenario, to drive tick by tick: `reset(duration=...)`, `step(ticks)`, `advance_to(t)`,
    `set_input(name, value)` (force_cmd, brake_cmd, drum_speed_set, valve_cmd), the last recorded row by
    name, `result()`. Same arguments as `run`; stepped, it gives `run`'s bits (elisa_twin.sim.loop.Twin)."""
    from elisa_twin.io.run import build_twin
    return build_twin(_inputs(scenario, rig, set), inner_loop=inner_loop)


def _inputs(scenario, rig, set):  # noqa: A002
    """A run's inputs as `elisa-twin run` resolves them: `rig` is `--set scenario.rig=...`."""
    from elisa_twin.io.run import resolve_inputs
    sets = dict(set or {})
    if rig is not None:
        sets["scenario.rig"] = str(rig)
    return resolve_inputs(scenario, sets)


class Run:
    """One run: `signals` (a pyarrow Table, one column per signal, its SI unit in the field metadata),
    `summary` (dict: peaks, tracking, events, versions), `events` (name -> time [s]), `params` (the
    resolved rig and scenario, as written to params.resolved.toml)."""

    def __init__(self, signals: pa.Table, summary: dict, params: dict, *, _result=None, _model=None,
                 _recording_id: str = "run", _source: Path | None = None):
        self.signals = signals
        self.summary = summary
        self.params = params
        self._result, self._model, self._recording_id, self._source = _result, _model, _recording_id, _source

    def __repr__(self) -> str:
        s = self.summary
        return (f"<Run {s.get('scenario', '?')} on {s.get('rig', '?')}: {s.get('sim_time_s', 0):g} s simulated, "
                f"{self.signals.num_columns} signals, peak tire force {s.get('peak_tire_force_n', float('nan')):.0f} N>")

    @property
    def events(self) -> dict[str, float]:
        return dict(self.summary.get("events_s", {}))

    @property
    def units(self) -> dict[str, str]:
        return {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in self.signals.schema}

    def __getitem__(self, name: str) -> np.ndarray:
        """One signal as a numpy array: `run["force_hla"]`."""
        if name not in self.signals.column_names:
            raise KeyError(f"no signal {name!r} (signals: {', '.join(self.signals.column_names[:8])}, ...)")
        return self.signals.column(name).to_numpy()

    def to_pandas(self):
        return self.signals.to_pandas()

    def to_polars(self):
        import polars as pl
        return pl.from_arrow(self.signals)

    # ---- files ---------------------------------------------------------------------------------
    def save(self, out_dir: str | Path, rerun: bool = True) -> Path:
        """Write the CLI's four files (signals.parquet, summary.json, params.resolved.toml, recording.rrd)
        into `out_dir`, atomically. A loaded run copies its recording when it has one."""
        from elisa_twin.sim.loop import RunResult
        from elisa_twin.io.outputs import write_run
        out = Path(out_dir)
        result = self._result
        if result is None:                 # a loaded run: its signals as recorded
            result = RunResult(signals={n: self[n] for n in self.signals.column_names}, units=self.units,
                               pose_times=np.zeros(0), poses={}, events=self.events,
                               sim_time=float(self.summary.get("sim_time_s", 0.0)),
                               wall_time=float(self.summary.get("wall_time_s", 0.0)),
                               steps=int(self.summary.get("base_steps", 0)))
        rec = self._source / "recording.rrd" if self._source is not None else None
        write_run(out, result, self.summary, self.params, model=self._model, rerun=rerun,
                  recording_id=self._recording_id, recording=rec if rec is not None and rec.is_file() else None)
        return out

    @classmethod
    def load(cls, run_dir: str | Path) -> "Run":
        """A run folder written by `elisa-twin run` or `Run.save`."""
        import tomllib

        from elisa_twin.io.outputs import read_signals
        run_dir = Path(run_dir)
        table = read_signals(run_dir)
        summary_path, params_path = run_dir / "summary.json", run_dir / "params.resolved.toml"
        summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
        params = tomllib.loads(params_path.read_text()) if params_path.is_file() else {}
        return cls(table, summary, params, _source=run_dir)

    # ---- looking at it -------------------------------------------------------------------------
    def plot(self, signals: list[str] | None = None, *, t: tuple[float, float] | None = None):
        """A matplotlib Figure: the recording's default views (force, pressures, speeds, slip and mu,
        brake, EMA currents; those the run has), or one panel per name in `signals`; `t` = (t0, t1) [s]."""
        return plot_signals(self.signals, signals, t=t, title=self._title())

    def _title(self) -> str:
        s = self.summary
        return f"{s.get('scenario', 'run')} on {s.get('rig', '?')}"

    def show(self) -> None:
        """Open the run's recording in the rerun viewer (a separate window; saved to a temporary folder
        first when the run has none). Inline notebook display is not provided."""
        import subprocess
        import sys
        import tempfile
        rec = self._source / "recording.rrd" if self._source is not None else None
        if rec is None or not rec.is_file():
            rec = self.save(Path(tempfile.mkdtemp(prefix="elisa-run-")) / "run") / "recording.rrd"
        subprocess.Popen([sys.executable, "-m", "rerun", str(rec)])

    def tracking(self, lo_speed: float, hi_speed: float, band: tuple[float, float] = (0.8, 6.0), **kwargs):
        """Gain [dB] and phase lag [deg] of the load-cell force over the force command while the drum tip
        speed is in [lo_speed, hi_speed] m/s (R6; analysis/tracking.py): `(gain_db, phase_lag_deg, samples)`."""
        from .analysis.tracking import force_tracking_gain
        return force_tracking_gain(self.signals, lo_speed, hi_speed, band, **kwargs)

    def compare(self, other: "Run", tolerances: str | Path | None = None) -> dict:
        """Signal-by-signal comparison with `other` (this run is the reference), as `elisa-twin compare`:
        the report dict, `report["ok"]` False when a tolerance (TOML file, compare.py format) is exceeded."""
        from elisa_twin.analysis.compare import compare_signals, load_tolerances
        a = {n: self.signals.column(n).to_numpy() for n in self.signals.column_names}
        b = {n: other.signals.column(n).to_numpy() for n in other.signals.column_names}
        return compare_signals(a, b, load_tolerances(tolerances), self.summary, other.summary)


def plot_signals(table: pa.Table, names: list[str] | None = None, *, t: tuple[float, float] | None = None,
                 title: str = ""):
    """The Figure of `Run.plot` from a signals table (also `elisa-twin plot`)."""
    import matplotlib.pyplot as plt

    from elisa_twin.sim.signals import VIEWS
    cols = set(table.column_names)
    if names is None:
        panels = [(view, [n for n in sig if n in cols]) for view, sig in VIEWS]
        panels = [(v, s) for v, s in panels if s]
    else:
        unknown = [n for n in names if n not in cols]
        if unknown:
            raise UserError(f"no signal {unknown[0]!r} in the run", key="signals")
        panels = [(n, [n]) for n in names]
    if not panels:
        raise UserError("the run has none of the default views' signals: name them", key="signals")
    time = table.column("time").to_numpy()
    sel = np.ones(time.size, dtype=bool) if t is None else (time >= t[0]) & (time <= t[1])
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 1.9 * len(panels) + 0.8), sharex=True, squeeze=False)
    for ax, (view, sig) in zip(axes[:, 0], panels):
        for n in sig:
            ax.plot(time[sel], table.column(n).to_numpy()[sel], lw=0.9, label=n)
        unit = {units.get(n, "") for n in sig}
        ax.set_ylabel(f"{view}\n[{unit.pop()}]" if len(unit) == 1 and "" not in unit else view, fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def sweep(spec: str | Path | dict, *, out: str | Path | None = None, workers: int | None = None,
          cluster: str | None = None, progress: bool = True) -> "Sweep":
    """Run a sweep: a sweep file (format in sweep.py) or the same as a dict, e.g.
    `{"scenario": "landing-dry-55", "duration": 6.0, "grid": {"inertia_disks.count": [4, 6]}}`; cases
    go to `out` (default runs/<sweep name>), on a local pool of `workers` or a Dask `cluster`."""
    import tomli_w

    from elisa_twin.analysis.sweep import sweep as _sweep
    if isinstance(spec, dict):
        out = Path(out) if out is not None else Path("runs") / "sweep"
        out.mkdir(parents=True, exist_ok=True)
        path = out / "sweep.toml"
        try:
            path.write_text(tomli_w.dumps(spec))
        except TypeError as exc:
            raise UserError(f"not a sweep table: {exc}", key="spec") from None
    else:
        path = Path(spec)
        out = Path(out) if out is not None else Path("runs") / path.stem
    info = _sweep(path, out, workers=workers, cluster=cluster, progress=progress)
    return Sweep(out, info)


def calibrate(spec: str | Path, *, out: str | Path | None = None, workers: int | None = None,
              cluster: str | None = None, progress: bool = True) -> dict:
    """Calibrate the free rig keys of a spec file (format in calibration/spec.py) on its targets; outputs go
    to `out` (default runs/calibrate-<spec name>), evaluations on `workers` local processes (1: in this
    process) or a Dask `cluster`. A rerun into the same folder resumes. Returns result.json's content."""
    from .calibration import calibrate as _calibrate
    path = Path(spec)
    out = Path(out) if out is not None else Path("runs") / f"calibrate-{path.stem}"
    return _calibrate(path, out, workers=workers, cluster=cluster, progress=progress)


class Sweep:
    """A finished sweep: `table` (one row per case: swept values in SI, summary figures, status), `info`
    (cases, failed, wall time), `out` (its folder); `plot()` draws figures against a swept key."""

    def __init__(self, out: Path, info: dict):
        self.out, self.info = Path(out), info
        self.table = pq.read_table(self.out / "sweep.parquet")

    def __repr__(self) -> str:
        return f"<Sweep {self.out}: {self.info['cases']} cases, {len(self.info['failed'])} failed>"

    def plot(self, figures: list[str] | None = None, *, x: str | None = None, hue: str | None = None):
        """A matplotlib Figure of `figures` (default: stopping distance and time, or the first two
        summary figures present) against `x` (default: the first swept key)."""
        from elisa_twin.analysis.sweep import sweep_figure
        cols = self.table.column_names
        swept = [c for c in cols if "." in c]
        x = x or (swept[0] if swept else cols[0])
        default = ("stopping_distance_m", "stopping_time_s", "peak_tire_force_n", "force_tracking_rms_n")
        figures = figures or [n for n in default if n in cols][:2]
        fig = sweep_figure(self.table, x, hue, figures)
        if fig is None:
            raise UserError(f"nothing to plot: figures {figures} against {x!r}", key="figures")
        return fig


# ---------------------------------------------------------------------------------------------------
# the analyses (elisa_twin/analysis, command/gear_response.py): the CLI's `elisa-twin analyze ...`

class Analysis:
    """An analysis' result: `doc` (its JSON document, also written to `out` with its CSV and PNG),
    `doc["key"]` through `result["key"]`, and `plot()` (its figure, a matplotlib Figure)."""

    def __init__(self, kind: str, doc: dict, out: Path, figure):
        self.kind, self.doc, self.out, self._figure = kind, doc, Path(out), figure

    def __getitem__(self, key: str):
        return self.doc[key]

    def __repr__(self) -> str:
        return f"<Analysis {self.kind} in {self.out}>"

    def plot(self):
        return self._figure()


def _analysis_rig(rig, set, fixture):  # noqa: A002
    sets = dict(set or {})
    if fixture != "free":
        sets["platform.fixture"] = fixture
    return load_rig(rig, sets)


def margins(rig: str | Path = "baseline", *, set: dict | None = None, force: float | None = None,  # noqa: A002
            fixture: str = "free", amplitude: float | None = None, check: bool = True,
            out: str | Path = "runs/margins", workers: int = 2) -> Analysis:
    """Open-loop force-loop response and margins (Fig. 10, `analyze margins`, which calls this): force [N] at
    the load cell (default margins.DEFAULT_FORCE on the leg, 0 on the locked and spring fixtures), amplitude:
    the stepped sine's valve amplitude, a fraction of rated in (0, 0.5) (default margins.Excitation's)."""
    from .analysis.margins import DEFAULT_FORCE, Excitation, analyze_margins, open_loop_figure
    amplitude = Excitation().amplitude if amplitude is None else float(amplitude)
    if not 0 < amplitude < 0.5:
        raise UserError("must be in (0, 0.5)", key="--amplitude")
    from elisa_twin.analysis.sweep import _check_workers
    _check_workers(workers)
    r = _analysis_rig(rig, set, fixture)
    force = (0.0 if fixture in BENCH_FIXTURES else DEFAULT_FORCE) if force is None else float(force)
    doc = analyze_margins(r, out, force=force, exc=Excitation(amplitude=amplitude), check=check, workers=workers)

    def figure():
        data = np.loadtxt(Path(out) / "open_loop.csv", delimiter=",", skiprows=1, ndmin=2)
        L = 10 ** (data[:, 1] / 20) * np.exp(1j * np.radians(data[:, 2]))
        return open_loop_figure(data[:, 0], L, doc, title=f"Force loop L at {force / 1e3:g} kN ({fixture} fixture)")
    return Analysis("margins", doc, Path(out), figure)


def closed_loop(rig: str | Path = "baseline", *, set: dict | None = None, amplitudes=None,  # noqa: A002
                mean: float | None = None, freqs=None, fixture: str = "free", quick: bool = False,
                out: str | Path = "runs/closed-loop", workers: int = 2, progress: bool = False,
                refine: int | None = None) -> Analysis:
    """Closed-loop sine tests against amplitude (Fig. 11, `analyze closed-loop`, which calls this): amplitudes
    [N] (default closed_loop.DEFAULT_AMPLITUDES), mean [N] (default closed_loop.DEFAULT_MEAN on the leg, 0 on
    the locked and spring fixtures), freqs [Hz] (default 0.2-30 Hz), refine: rounds sharpening each
    amplitude's peak and -3 dB crossing (default closed_loop.REFINE_ROUNDS, 0 when quick)."""
    from .analysis.closed_loop import (DEFAULT_AMPLITUDES, DEFAULT_MEAN, REFINE_ROUNDS, SineTest, analyze_closed_loop,
                                       closed_loop_figure, default_freqs)
    from elisa_twin.analysis.sweep import _check_workers
    _check_workers(workers)
    amplitudes = DEFAULT_AMPLITUDES if amplitudes is None else amplitudes
    r = _analysis_rig(rig, set, fixture)
    mean = (0.0 if fixture in BENCH_FIXTURES else DEFAULT_MEAN) if mean is None else float(mean)
    test = SineTest.quick() if quick else SineTest()
    refine = (0 if quick else REFINE_ROUNDS) if refine is None else refine
    doc = analyze_closed_loop(r, out, amplitudes, mean, default_freqs() if freqs is None else np.asarray(freqs, float),
                              test, workers, progress, refine)
    return Analysis("closed-loop", doc, Path(out), lambda: closed_loop_figure(doc["cases"], doc["amplitudes"], mean))


def gear_response(*, out: str | Path = "runs/gear-response", **kwargs) -> Analysis:
    """The leg's first resonance and the force the aircraft model demands per irregularity amplitude
    against frequency (Fig. 12's demand, `analyze gear-response`); kwargs as command/gear_response.py."""
    from .command.gear_response import gear_response_figure, write_gear_response
    paths = write_gear_response(out, **kwargs)
    doc = json.loads(Path(paths["json"]).read_text())
    return Analysis("gear-response", doc, Path(out), lambda: gear_response_figure(doc))


def capability(closed_loop_result: "Analysis | dict | str | Path", *, out: str | Path = "runs/capability",
               **kwargs) -> Analysis:
    """The capability envelope (Figs. 12-13, `analyze capability`) from closed-loop tests: an Analysis
    of `closed_loop`, its document, or its closed_loop.json."""
    from .analysis.capability import analyze_capability, capability_figure
    src = closed_loop_result
    cl = src.doc if isinstance(src, Analysis) else src if isinstance(src, dict) else json.loads(Path(src).read_text())
    doc = analyze_capability(cl, out, **kwargs)
    return Analysis("capability", doc, Path(out), lambda: capability_figure(doc))
