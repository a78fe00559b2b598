"""The `elisa-twin` commands, each declared once: its options, its handler and the API functions it fronts.

`COMMANDS` lists every command (`("run",)`) and every analysis (`("analyze", "margins")`); `elisa_twin.cli.main`
generates its parser from it. An option that passes its value to an API parameter names it (`api="workers"`)
and takes that parameter's default from the function's signature, its help's "(default X)" with it; an
option of no API parameter carries its own default. The handlers of the top-level commands are here,
those of the analyses in `cli/analyze.py`.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import math
import signal
import sys
import threading
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

from elisa_twin.cli import analyze as analyses
from elisa_twin.errors import UserError
from elisa_twin.model.paths import check_writable


@dataclass(frozen=True)
class Option:
    """One argument of a command, as argparse's add_argument takes it: a flag (`--out`) or a positional
    (`scenario`). Its default is EITHER its own (`default`) OR, with `api`, that of the API parameter of
    this name; `as_text` writes such a default as the command line gives it, where the handler parses text.
    `help` is a string or a function that makes it (for help naming a constant of a module imported late)."""

    name: str
    help: str | Callable[[], str] | None = None
    type: Callable[[str], Any] | None = None
    choices: tuple[str, ...] | None = None
    action: str | None = None
    metavar: str | None = None
    nargs: str | None = None
    const: Any = None
    required: bool = False
    default: Any = None
    api: str | None = None
    as_text: Callable[[Any], str] | None = None

    def __post_init__(self):
        if self.api is not None and self.default is not None:
            raise ValueError(f"{self.name}: its default is API parameter {self.api!r}'s, not its own")

    @property
    def dest(self) -> str:
        return self.name.lstrip("-").replace("-", "_")


@dataclass(frozen=True)
class Command:
    """A command: its words (`("analyze", "margins")`), help, options and handler `(args) -> int` (the exit
    code). `api`: the functions it fronts, as "module:function", read when its parser is built; an option's
    `api` parameter is that of the first of them with a default for it. A group (`analyze`) names what its
    commands are called (`subcommands="analysis"`), has neither options nor handler, and precedes them."""

    path: tuple[str, ...]
    help: str
    handler: Callable[[argparse.Namespace], int] | None = None
    options: tuple[Option, ...] = ()
    description: str | None = None
    api: tuple[str, ...] = ()
    subcommands: str | None = None


def api_default(command: Command, parameter: str) -> Any:
    """The default of `parameter` in the first of the command's API functions with a default for it."""
    for ref in command.api:
        module, name = ref.split(":")
        param = inspect.signature(getattr(importlib.import_module(module), name)).parameters.get(parameter)
        if param is not None and param.default is not inspect.Parameter.empty:
            return param.default
    raise TypeError(f"{' '.join(command.path)}: no API function of {command.api} has a default for {parameter!r}")


def _shown(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def argument_keywords(command: Command, option: Option) -> dict[str, Any]:
    """add_argument's keywords for one option of a command: its default (a fronted one from the API) and its
    help with "(default X)" appended where it has a default (an API default None: the help says what it means)."""
    text = option.help() if callable(option.help) else option.help
    default = option.default
    if option.api is not None:
        default = api_default(command, option.api)
        if option.as_text is not None:
            default = option.as_text(default)
    if default is not None:
        shown = f"(default {_shown(default)})".replace("%", "%%")
        text = f"{text} {shown}" if text else shown
    keywords = {"help": text, "type": option.type, "choices": option.choices, "action": option.action,
                "metavar": option.metavar, "nargs": option.nargs, "const": option.const, "default": default}
    keywords = {k: v for k, v in keywords.items() if v is not None}
    if option.required:
        keywords["required"] = True
    return keywords


# ---- interruption ----------------------------------------------------------------------------------------

class Terminated(BaseException):
    """SIGTERM, raised in the main thread inside `sigterm_unwinds()`, so that the command unwinds as it does
    on Ctrl-C (KeyboardInterrupt): a sweep's worker pool is stopped and reaped, its semaphores released."""


@contextmanager
def sigterm_unwinds():
    """Within: the first SIGTERM raises Terminated in the main thread (main() reports it, exit code 143); a
    second one, during that unwinding, acts as before. Only for commands whose own pools stop at once on an
    exception (a `with ProcessPoolExecutor()` would wait for all its queued work)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    previous = signal.getsignal(signal.SIGTERM)
    if previous is None:                                 # a handler not set from Python: keep the default
        previous = signal.SIG_DFL

    def raise_terminated(signum, frame):
        signal.signal(signal.SIGTERM, previous)
        raise Terminated

    signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


# ---- the top-level commands' handlers --------------------------------------------------------------------

def _cmd_run(args) -> int:
    from elisa_twin.io.run import parse_set, run_scenario
    if args.rerun_only:
        from elisa_twin.io.recording import rebuild_recording
        path = rebuild_recording(Path(args.rerun_only), camera=args.camera_frames)
        print(f"wrote {path} (from signals.parquet, no simulation)")
        return 0
    if not args.scenario:
        raise UserError("give a SCENARIO (or --rerun-only RUNDIR)")
    sets = parse_set(args.set or [])
    duration = _duration(args.duration)
    name = Path(args.scenario).stem if args.scenario.endswith(".toml") else args.scenario
    out = Path(args.out) if args.out else Path("runs") / name
    live = None
    if args.rerun_connect is not None or args.rerun_spawn:
        live = {"connect": args.rerun_connect or None, "spawn": args.rerun_spawn}
    summary = run_scenario(args.scenario, out, sets=sets, duration=duration, rerun=not args.no_rerun,
                           progress=not args.quiet, camera=args.camera_frames, live=live, inner_loop=args.inner_loop)
    if not args.quiet:
        keys = ("sim_time_s", "wall_time_s", "realtime_factor", "peak_force_hla_n", "peak_tire_force_n",
                "force_tracking_rms_n", "stopping_time_s", "stopping_distance_m")
        print(f"wrote {out}/ (signals.parquet, summary.json, params.resolved.toml"
              f"{', recording.rrd' if not args.no_rerun else ''})")
        for key in keys:
            if key in summary:
                print(f"  {key:<24} {summary[key]:.6g}")
    return 0


def _cmd_list(args) -> int:
    from elisa_twin.model.params import read_toml
    from elisa_twin.model.paths import RIGS_DIR, SCENARIOS_DIR
    for title, folder in (("scenarios", SCENARIOS_DIR), ("rigs", RIGS_DIR)):
        print(f"{title}:")
        for path in sorted(folder.glob("*.toml")):
            doc = read_toml(path)
            desc = doc.get("description", f"variant of {doc['base']}" if "base" in doc else "")
            print(f"  {path.stem:<24} {desc}")
    return 0


def check_file(path: str) -> str:
    """Validate one rig or scenario file; returns its kind or raises UserError."""
    from elisa_twin.model.params import load_rig, read_toml
    from elisa_twin.io.run import build_twin, resolve_inputs
    from elisa_twin.model.paths import SCENARIOS_DIR, shipped_names
    doc = read_toml(Path(path))
    scenario_keys = {"descent", "force_command", "faults", "surface", "initial", "aircraft_model", "brake_command"}
    variant_of_scenario = isinstance(doc.get("base"), str) and doc["base"] in shipped_names(SCENARIOS_DIR)
    if isinstance(doc.get("scenario"), dict) or scenario_keys & set(doc) or variant_of_scenario:
        inputs = resolve_inputs(path)
        build_twin(inputs)                          # rates, stability checks and the model build
        return "scenario"
    rig = load_rig(path)
    from elisa_twin.model.mujoco_rig import build_model
    try:
        build_model(rig)
    except ValueError as exc:                       # MuJoCo's compiler refuses it (a mass below mjMINVAL)
        raise UserError(f"cannot build the MJCF model: {exc}", file=path) from None
    return "rig"


def _cmd_check(args) -> int:
    failed = 0
    for path in args.files:
        try:
            kind = check_file(path)
            print(f"ok     {path} ({kind})")
        except UserError as exc:
            failed += 1
            print(f"error: {exc.one_line()}", file=sys.stderr)
    return 2 if failed else 0


def _duration(text: str | float | None) -> float | None:
    """--duration: seconds as a bare number ("5") or with a unit ("5 s", "500 ms"); None: the scenario's."""
    from elisa_twin.model.units import to_si
    if text is None:
        return None
    try:
        text = str(text).strip()
        try:
            number = float(text)                       # a bare number: seconds ("5", "-1", "1e3")
        except ValueError:
            number = None
        duration = to_si(number if number is not None else text, "s")
    except ValueError as exc:
        raise UserError(str(exc), file="--duration") from None
    if not duration > 0:
        raise UserError("must be positive", file="--duration")
    return duration


def _cmd_bench(args) -> int:
    from elisa_twin.cli.bench import benchmark, sweep_scaling
    if args.repeat < 1:
        raise UserError("must be >= 1", file="--repeat")
    if args.cases < 2:
        raise UserError("must be >= 2", file="--cases")
    if args.out and not Path(args.out).resolve().parent.is_dir():
        raise UserError("its folder does not exist", file=args.out)
    if args.sweep:
        figures = sweep_scaling(cases=args.cases, duration=_duration(args.duration))
    else:
        figures = benchmark(duration=_duration(args.duration), repeat=args.repeat)
    print(json.dumps(figures, indent=2) if args.json else "\n".join(f"{k:<34} {v}" for k, v in figures.items()))
    if args.out:
        Path(args.out).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


def _cmd_diff(args) -> int:
    from elisa_twin.model.params import diff_rigs, load_rig
    rows = diff_rigs(load_rig(args.rig_a), load_rig(args.rig_b))
    if not rows:
        print(f"{args.rig_a} and {args.rig_b} have identical parameters")
        return 0
    width = max(len(r[0]) for r in rows)
    print(f"{'key':<{width}}  {args.rig_a:>16}  {args.rig_b:>16}  unit")
    for key, va, vb, unit in rows:
        print(f"{key:<{width}}  {va!s:>16}  {vb!s:>16}  {unit}")
    return 0


def _cmd_sweep(args) -> int:
    import matplotlib
    matplotlib.use("Agg")                      # sweep.png: no display needed
    from elisa_twin.analysis.sweep import sweep
    out = Path(args.out) if args.out else Path("runs") / Path(args.sweep).stem
    try:
        with sigterm_unwinds():
            info = sweep(args.sweep, out, workers=args.workers, cluster=args.cluster, progress=not args.quiet)
    except (KeyboardInterrupt, Terminated) as exc:
        # every case folder is written whole (outputs.write_outputs renames a finished one into place): the
        # complete ones stay, and a rerun of the sweep skips them; the table is not written
        kept = len(list((out / "cases").glob("*/summary.json"))) if (out / "cases").is_dir() else 0
        what = "interrupted" if isinstance(exc, KeyboardInterrupt) else "terminated"
        if not kept:
            print(f"error: {what}; nothing was written", file=sys.stderr)
        else:
            print(f"error: {what}; {kept} complete case(s) kept in {out / 'cases'} (a rerun skips them), "
                  "no sweep table written", file=sys.stderr)
        return 130 if isinstance(exc, KeyboardInterrupt) else 143
    print(f"wrote {out}/sweep.parquet ({info['cases']} cases, {info['ran']} run now, "
          f"{len(info['failed'])} failed) in {info['wall_time_s']:.1f} s")
    return 1 if info["failed"] else 0


def _cmd_calibrate(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    from elisa_twin.calibration import calibrate
    out = Path(args.out) if args.out else Path("runs") / f"calibrate-{Path(args.spec).stem}"
    try:
        with sigterm_unwinds():
            info = calibrate(args.spec, out, workers=args.workers, cluster=args.cluster, progress=not args.quiet)
    except (KeyboardInterrupt, Terminated) as exc:
        what = "interrupted" if isinstance(exc, KeyboardInterrupt) else "terminated"
        print(f"error: {what}; the finished evaluations are in {out / 'evaluations.jsonl'} (a rerun resumes from them)",
              file=sys.stderr)
        return 130 if isinstance(exc, KeyboardInterrupt) else 143
    best = info["best"]
    if best is None:
        print(f"error: {info['spec']}: no evaluation succeeded ({info['failed_evaluations']} failed): "
              f"see {out / 'evaluations.parquet'}", file=sys.stderr)
        return 1
    print(f"wrote {out}/ (result.json, calibrated.toml, evaluations.parquet, {', '.join(info['figures'])}): "
          f"{info['evaluations']} evaluations in {info['wall_time_s']:.1f} s, cost {info['start_cost']:.4g} -> "
          f"{info['best_cost']:.4g}")
    for key, value in best.items():
        print(f"  {key} = {value:.6g}   (start {info['start'][key]:.6g})")
    return 0


def _cmd_compare(args) -> int:
    from elisa_twin.analysis.compare import compare_runs, format_report
    report = compare_runs(args.run_a, args.run_b, args.tolerances, Path(args.out) if args.out else None)
    print(format_report(report))
    return 0 if report["ok"] else 1


def _cmd_plot(args) -> int:
    import matplotlib
    matplotlib.use("Agg")                      # to a file: no display needed
    from elisa_twin.api import Run
    run = Run.load(args.run_dir)
    names = [n.strip() for n in args.signals.split(",") if n.strip()] if args.signals else None
    out = Path(args.out) if args.out else Path(args.run_dir) / "signals.png"
    if out.suffix.lower() != ".png":
        raise UserError("must name a .png file", file="--out")
    t = None
    if args.t:
        try:
            t0, t1 = (float(x) for x in args.t.split(","))
        except ValueError:
            raise UserError(f"expected T0,T1 in seconds, got {args.t!r}", file="--t") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise UserError(f"expected T0 < T1, got {args.t!r}", file="--t")
        t = (t0, t1)
    check_writable(out)
    fig = run.plot(names, t=t)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


def _cmd_runway_iri(args) -> int:
    from elisa_twin.command.roughness import iri_command
    return iri_command(args.profile, args.json, args.segment, args.plot)


def _cmd_reproduce(args) -> int:
    from elisa_twin.analysis.reproduce import main_reproduce
    return main_reproduce(args)


def _cmd_snapshot(args) -> int:
    from viz.snapshot import snapshot_command
    return snapshot_command(args.recording, args.at, args.out, args.width, args.height, args.timeout)


# ---- how some defaults and helps read --------------------------------------------------------------------

def _comma_list(values) -> str:
    return ",".join(f"{x:g}" for x in values)


def _fraction_or_none_text(value: float | None) -> str:
    return "none" if value is None else f"{value:g}"


def _amplitudes_help() -> str:
    from elisa_twin.analysis.closed_loop import DEFAULT_AMPLITUDES
    return f"comma list, N or with a unit (default {_comma_list(a / 1e3 for a in DEFAULT_AMPLITUDES)}kN)"


def _refine_help() -> str:
    from elisa_twin.analysis.closed_loop import REFINE_ROUNDS
    return f"rounds sharpening each amplitude's peak and -3 dB crossing (default {REFINE_ROUNDS}, 0 with --quick)"


FIXTURE_HELP = ("free: the loaded leg on the drum; locked: the platform blocked against the frame (blocked-load "
                "characterization, the paper's Fig. 11 mean of 0 kN); spring: a light plate on a bilateral spring, "
                "the leg parked (platform.spring_*, mean 0 kN)")
FORCE_BY_FIXTURE_HELP = "(default 30 kN; 0 on the locked and spring fixtures)"
CLUSTER = Option("--cluster", api="cluster", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786")
QUIET = Option("--quiet", action="store_true", help="no progress lines")


def _rig_options(**own_defaults) -> tuple[Option, ...]:
    """--rig, --set, --out, --workers, --fixture of a simulating analysis: each fronts the API parameter of its
    name, but those given here, with their own default (an analysis whose API function has no such parameter)."""
    options = (Option("--rig", help="shipped rig name or path"),
               Option("--set", action="append", metavar="KEY=VALUE", help="override a rig parameter"),
               Option("--out", help="output folder"),
               Option("--workers", type=int, help="worker processes, an integer >= 1"),
               Option("--fixture", choices=("free", "locked", "spring"), help=FIXTURE_HELP))
    return tuple(replace(o, default=own_defaults[o.dest]) if o.dest in own_defaults else replace(o, api=o.dest)
                 for o in options)


# ---- the commands ----------------------------------------------------------------------------------------

COMMANDS: tuple[Command, ...] = (
    Command(("run",), "run a scenario and write its outputs", _cmd_run, api=("elisa_twin.io.run:run_scenario",), options=(
        Option("scenario", nargs="?", help="shipped scenario name, a scenario .toml, or a run's params.resolved.toml"),
        Option("--out", help="output folder (default runs/<scenario>)"),
        Option("--set", action="append", metavar="KEY=VALUE",
               help="override a rig key (drum.diameter=\"2.2 m\") or a scenario key (scenario.duration=5)"),
        Option("--duration", api="duration", help="simulated time, e.g. 5 or \"5 s\" (default: the scenario's)"),
        Option("--no-rerun", action="store_true", help="do not write recording.rrd"),
        Option("--quiet", action="store_true", help="no progress line, no summary print"),
        Option("--inner-loop", choices=("auto", "compiled", "python"), api="inner_loop",
               help="base steps in the compiled loop (auto, compiled) or the Python reference loop: "
                    "bit-identical, ~2x slower (loop.py, compiled_loop.py)"),
        Option("--rerun-connect", nargs="?", const="127.0.0.1:9876", metavar="ADDR",
               help="stream live to a running rerun viewer (default 127.0.0.1:9876)"),
        Option("--rerun-spawn", action="store_true", help="start a rerun viewer and stream live to it"),
        Option("--camera-frames", action="store_true",
               help="add MuJoCo off-screen frames of the side camera (10 Hz) to the recording"),
        Option("--rerun-only", metavar="RUNDIR", help="rebuild RUNDIR/recording.rrd from its signals.parquet"))),
    Command(("list",), "list shipped scenarios and rigs", _cmd_list),
    Command(("check",), "validate rig or scenario files", _cmd_check, options=(
        Option("files", nargs="+", help="rig or scenario .toml files"),)),
    Command(("diff",), "list the parameters that differ between two rigs, with units", _cmd_diff, options=(
        Option("rig_a", help="shipped rig name or path"), Option("rig_b", help="shipped rig name or path"))),
    Command(("sweep",), "run a scenario over a grid / list / random sample of parameters", _cmd_sweep,
            api=("elisa_twin.api:sweep",), options=(
        Option("sweep", help="sweep .toml"),
        Option("--workers", type=int, api="workers", help="local worker processes, an integer >= 1 (default: all cores)"),
        CLUSTER,
        Option("--out", api="out", help="output folder (default runs/<sweep>)"),
        QUIET)),
    Command(("calibrate",), "fit free rig keys to targets (FRF points, summary figures): screening, least squares, "
                            "differential evolution, NSGA-II", _cmd_calibrate, api=("elisa_twin.api:calibrate",), options=(
        Option("spec", help="calibration spec .toml (format: elisa_twin/calibration/spec.py)"),
        Option("--workers", type=int, api="workers",
               help="local worker processes, an integer >= 1 (1: in this process; default: all cores)"),
        CLUSTER,
        Option("--out", api="out", help="output folder (default runs/calibrate-<spec>); a rerun into it resumes"),
        QUIET)),
    Command(("compare",), "compare two runs signal by signal; exit 1 when a tolerance is exceeded", _cmd_compare,
            api=("elisa_twin.analysis.compare:compare_runs",), options=(
        Option("run_a", help="the reference run's folder"), Option("run_b", help="the other run's folder"),
        Option("--tolerances", api="tolerances", help="TOML file of per-signal tolerances"),
        Option("--out", api="out", help="folder for compare.json and overlay plots"))),
    Command(("plot",), "a run's default views (or --signals) as a PNG, without a viewer", _cmd_plot, options=(
        Option("run_dir", help="a run's folder"),
        Option("--signals", help="comma-separated signal names, one panel each (default: the default views)"),
        Option("--t", help="time window T0,T1 in seconds"),
        Option("--out", help="PNG file (default RUN_DIR/signals.png)"))),
    Command(("runway",), "runway tools: `runway iri PROFILE.csv` (International Roughness Index)",
            subcommands="tool"),
    Command(("runway", "iri"), "International Roughness Index of a profile CSV (mm/m)", _cmd_runway_iri, options=(
        Option("profile", help="CSV with the header distance_m,elevation_m"),
        Option("--json", action="store_true", help="print one JSON object"),
        Option("--segment", type=float, metavar="METRES", help="also give the IRI per segment of this length (e.g. 100)"),
        Option("--plot", metavar="FILE.png", help="write the profile and IRI plot"))),
    Command(("analyze",), "the analyses of the force loop and of the rig's capability (`analyze --help` lists them)",
            subcommands="analysis"),
    Command(("analyze", "margins"), "force-loop open-loop response and stability margins (paper Fig. 10)",
            analyses.margins_command, api=("elisa_twin.api:margins",), options=(
        *_rig_options(),
        Option("--force", api="force", help=f"operating point, N or with unit {FORCE_BY_FIXTURE_HELP}"),
        Option("--amplitude", type=float, api="amplitude",
               help="valve-command amplitude of the stepped sine (fraction of rated, default 0.01)"),
        Option("--no-check", action="store_true", help="skip the closed-loop injection cross-check"))),
    Command(("analyze", "closed-loop"), "closed-loop sine tests vs command amplitude (paper Fig. 11)",
            analyses.closed_loop_command, api=("elisa_twin.api:closed_loop",), options=(
        *_rig_options(),
        Option("--amplitudes", api="amplitudes", help=_amplitudes_help),
        Option("--mean", api="mean", help=f"mean force, N or with unit {FORCE_BY_FIXTURE_HELP}"),
        Option("--freqs", api="freqs", help="comma list of frequencies in Hz (default 0.2-30 Hz, 7 per decade)"),
        Option("--quick", action="store_true", help="1 settling + 2 analysed periods (rough look), no refinement"),
        Option("--refine", type=int, api="refine", help=_refine_help))),
    Command(("analyze", "loop-design"), "eq. (1) gain search on the plant measured at several valve levels",
            analyses.loop_design_command, api=("elisa_twin.analysis.loop_design:analyze_loop_design",), options=(
        *_rig_options(rig="baseline", set=None, out="runs/loop-design", fixture="free"),
        Option("--force", api="force", help="operating point in N, or with a unit"),
        Option("--levels", api="levels", as_text=_comma_list,
               help="valve-command amplitudes of the plant measurements, fractions of rated"),
        Option("--gm-min", type=float, api="gm_min", help="dB, the paper's gain margin"),
        Option("--pm-min", type=float, api="pm_min", help="deg"),
        Option("--peak-max", type=float, api="peak_max", help="dB, closed-loop peak"))),
    Command(("analyze", "gear-response"), "the leg's first resonance and the force the aircraft model demands per "
                                          "irregularity amplitude against frequency (paper Fig. 12's demand)",
            analyses.gear_response_command,
            api=("elisa_twin.api:gear_response", "elisa_twin.command.aircraft:load_aircraft"), options=(
        Option("--rig", default="baseline", help="shipped rig name or path"),
        Option("--aircraft", api="ref", help="aircraft parameter file, shipped name or path"),
        Option("--out", api="out", help="output folder"))),
    Command(("analyze", "capability"), "rig capability envelope vs runway demand (paper Fig. 12-13) from "
                                       "closed-loop tests", analyses.capability_command,
            api=("elisa_twin.api:capability", "elisa_twin.analysis.capability:capability"), options=(
        Option("--closed-loop", required=True, help="closed_loop.json of `analyze closed-loop`"),
        Option("--speed", type=float, api="speed", help="highest runway speed [m/s]"),
        Option("--demand", choices=("envelope", "reference", "pitch"), api="demand",
               help="envelope: no lift, worst nose-gear phase (any speed); reference: 22 m/s; pitch: each "
                    "frequency at the speed the runway meets it (f L0), as a run on that runway"),
        Option("--mass-factor", type=float, default=1.0,
               help="aircraft landing mass and pitch inertia scaled (as scenario.aircraft_model.mass_factor)"),
        Option("--saturation-limit", api="saturation_limit", as_text=_fraction_or_none_text,
               help="a test with the valve saturated more than this fraction of its time does not pass "
                    "(e.g. 0.05; 'none': the paper's -3 dB criterion alone)"),
        Option("--out", api="out", help="output folder"))),
    Command(("analyze", "envelope-runs"), "the capability envelope checked in the time domain: sinusoidal runways "
                                          "braking from 60 m/s", analyses.envelope_runs_command,
            api=("elisa_twin.analysis.envelope_runs:analyze_envelope_runs",), options=(
        Option("--capability", required=True, help="capability.json of `analyze capability`"),
        Option("--points", api="points", help="X0:L0 pairs in mm:m, e.g. 6:10,20:35.9 (default: 3 inside, 2 outside)"),
        Option("--deceleration", choices=("braking", "quasi-steady"), api="deceleration",
               help="braking: 2500 N m, ~0.37 g (Fig. 17); quasi-steady: 250 N m, ~0.06 g, the leg resonance "
                    "reaches the steady state the envelope's demand assumes"),
        Option("--out", default="runs/envelope-runs", help="output folder"),
        Option("--workers", type=int, api="workers", help="worker processes, an integer >= 1"))),
    Command(("analyze", "tracking"), "gain and phase lag of the load-cell force over the force command in a "
                                     "drum-speed window", analyses.tracking_command,
            api=("elisa_twin.analysis.tracking:force_tracking_gain",), options=(
        Option("run_dir", help="a run folder (signals.parquet)"),
        Option("--speeds", required=True, help="LO,HI drum tip speeds in m/s, e.g. 19,25"),
        Option("--band", api="band", as_text=_comma_list, help="band-pass F1,F2 in Hz"),
        Option("--measured", api="measured", help="measured force signal"),
        Option("--json", action="store_true", help="print one JSON object"))),
    Command(("reproduce",), "regenerate the paper's results R1-R7: report.md / .json, figures", _cmd_reproduce,
            api=("elisa_twin.analysis.reproduce:reproduce",), options=(
        Option("--out", api="out", help="output folder"),
        Option("--quick", action="store_true", help="fewer amplitudes and frequencies, no R6/R7 runs (~2 min)"),
        Option("--rig", api="rig", help="shipped rig name or path; several shipped names with commas "
                                        "(baseline,e-lisa-paper): each into DIR/<rig>/, side by side in DIR/comparison.md"),
        Option("--workers", type=int, api="workers", help="processes for the analyses"),
        Option("--update-readme", action="store_true",
               help="put the results table into README.md between the results markers (full mode only)"),
        Option("--quiet", action="store_true", help="no progress lines on stderr"))),
    Command(("snapshot",), "render a recording at one instant to a PNG, headless", _cmd_snapshot,
            api=("viz.snapshot:snapshot_command",), options=(
        Option("recording", help="a recording.rrd"),
        Option("--at", required=True, help="simulated time in seconds, e.g. 2 or '2 s'"),
        Option("--out", required=True, help="output .png"),
        Option("--width", type=int, api="width", help="pixels"),
        Option("--height", type=int, api="height", help="pixels"),
        Option("--timeout", type=float, api="timeout", help="seconds before giving up"))),
    # sweep_scaling's own default is 4 cases: --cases keeps the command line's 8
    Command(("bench",), "real-time factor and step-cost ratio of landing-dry-55", _cmd_bench,
            api=("elisa_twin.cli.bench:benchmark",), options=(
        Option("--duration", api="duration", help="simulated time of the timed run (default: the whole scenario)"),
        Option("--repeat", type=int, api="repeat", help="repeat each timed run, keep the fastest"),
        Option("--sweep", action="store_true", help="sweep scaling: the same cases with 1 and 2 workers"),
        Option("--cases", type=int, default=8, help="cases of --sweep"),
        Option("--json", action="store_true", help="print the figures as JSON"),
        Option("--out", help="also write the figures as JSON to this file (e.g. bench.json)"))),
)
