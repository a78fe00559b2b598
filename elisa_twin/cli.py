"""`elisa-twin`: run scenarios, list what ships, check data files, benchmark.

    elisa-twin run SCENARIO [--out DIR] [--set KEY=VALUE ...] [--duration T] [--no-rerun] [--quiet]
                   [--inner-loop auto|compiled|python]
    elisa-twin list
    elisa-twin check FILE [FILE ...]
    elisa-twin bench [--duration T] [--repeat N] [--sweep [--cases N]] [--json] [--out bench.json]
    elisa-twin diff RIG_A RIG_B
    elisa-twin sweep SWEEP.toml [--workers N] [--cluster ADDRESS] [--out DIR]
    elisa-twin calibrate SPEC.toml [--workers N] [--cluster ADDRESS] [--out DIR]
    elisa-twin compare RUN_A RUN_B [--tolerances FILE] [--out DIR]
    elisa-twin runway iri PROFILE.csv [--json] [--segment M] [--plot FILE.png]
    elisa-twin analyze margins | closed-loop | loop-design | capability | gear-response | tracking [...]
    elisa-twin reproduce [--out DIR] [--quick] [--rig NAME] [--workers N] [--update-readme]
    elisa-twin snapshot RECORDING.rrd --at T --out FILE.png
    elisa-twin plot RUN_DIR [--signals a,b] [--t T0,T1] [--out FILE.png]

Bad input is reported as one line `error: <file>: key '<key>': <reason>` with exit code 2. Interrupted
(Ctrl-C), a command says so in one line, exit code 130; a sweep stopped with SIGTERM likewise, exit code 143.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import warnings
from contextlib import contextmanager
from pathlib import Path

from .errors import ArgumentParser, UserError
from .paths import check_writable


_Parser = ArgumentParser          # errors.ArgumentParser: a bad command line is one UserError line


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


def _cmd_run(args) -> int:
    from .run import parse_set, run_scenario
    if args.rerun_only:
        from .recording import rebuild_recording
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
    from .params import read_toml
    from .paths import RIGS_DIR, SCENARIOS_DIR
    for title, folder in (("scenarios", SCENARIOS_DIR), ("rigs", RIGS_DIR)):
        print(f"{title}:")
        for path in sorted(folder.glob("*.toml")):
            doc = read_toml(path)
            desc = doc.get("description", f"variant of {doc['base']}" if "base" in doc else "")
            print(f"  {path.stem:<24} {desc}")
    return 0


def check_file(path: str) -> str:
    """Validate one rig or scenario file; returns its kind or raises UserError."""
    from .params import load_rig, read_toml
    from .run import build_twin, resolve_inputs
    from .paths import SCENARIOS_DIR, shipped_names
    doc = read_toml(Path(path))
    scenario_keys = {"descent", "force_command", "faults", "surface", "initial", "aircraft_model", "brake_command"}
    variant_of_scenario = isinstance(doc.get("base"), str) and doc["base"] in shipped_names(SCENARIOS_DIR)
    if isinstance(doc.get("scenario"), dict) or scenario_keys & set(doc) or variant_of_scenario:
        inputs = resolve_inputs(path)
        build_twin(inputs)                          # rates, stability checks and the model build
        return "scenario"
    rig = load_rig(path)
    from .mujoco_rig import build_model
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


def _duration(text: str | None) -> float | None:
    """--duration: seconds as a bare number ("5") or with a unit ("5 s", "500 ms"); None: the scenario's."""
    from .units import to_si
    if text is None:
        return None
    try:
        text = text.strip()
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
    from .bench import benchmark, sweep_scaling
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
    from .params import diff_rigs, load_rig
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
    from .sweep import sweep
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
    from .calibration import calibrate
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
    from .compare import compare_runs, format_report
    report = compare_runs(args.run_a, args.run_b, args.tolerances, Path(args.out) if args.out else None)
    print(format_report(report))
    return 0 if report["ok"] else 1


def _cmd_plot(args) -> int:
    import matplotlib
    matplotlib.use("Agg")                      # to a file: no display needed
    from .api import Run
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


def _cmd_runway(args) -> int:
    if not args.rest or args.rest[0] != "iri":
        raise UserError("usage: elisa-twin runway iri PROFILE.csv [--json] [--segment M] [--plot FILE.png]")
    from .command.roughness import main_iri
    return main_iri(args.rest[1:])


def _cmd_analyze(args) -> int:
    rest = args.rest
    if rest and rest[0] == "gear-response":
        p = _Parser(prog="elisa-twin analyze gear-response")
        p.add_argument("--rig", default="baseline")
        p.add_argument("--aircraft", default="small-transport-6t")
        p.add_argument("--out", default="runs/gear-response")
        a = p.parse_args(rest[1:])
        from .command.aircraft import load_aircraft
        from .command.gear_response import write_gear_response
        from .params import load_rig
        paths = write_gear_response(Path(a.out), aircraft=load_aircraft(a.aircraft), rig=load_rig(a.rig))
        result = json.loads(Path(paths["json"]).read_text()) if isinstance(paths, dict) and "json" in paths else {}
        print(f"wrote {a.out}/ (gear_response.json, .csv, .png)"
              + (f"; first resonance {result['first_resonance_hz']:.3f} Hz" if "first_resonance_hz" in result else ""))
        return 0
    from .analysis.cli import main_analyze          # an ImportError here is a broken install: it says so
    return main_analyze(rest)


def _cmd_reproduce(args) -> int:
    from .analysis.reproduce import main_reproduce
    return main_reproduce(args)


def _cmd_snapshot(args) -> int:
    from viz.snapshot import main_snapshot
    return main_snapshot(args.rest)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="elisa-twin", description="Digital twin of the E-LISA landing-gear iron bird")
    from . import __version__
    p.add_argument("--version", action="version", version=f"elisa-twin {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario and write its outputs")
    r.add_argument("scenario", nargs="?", help="shipped scenario name, a scenario .toml, or a run's params.resolved.toml")
    r.add_argument("--out", help="output folder (default runs/<scenario>)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a rig key (drum.diameter=\"2.2 m\") or a scenario key (scenario.duration=5)")
    r.add_argument("--duration", help="simulated time, e.g. 5 or \"5 s\" (default: the scenario's)")
    r.add_argument("--no-rerun", action="store_true", help="do not write recording.rrd")
    r.add_argument("--quiet", action="store_true", help="no progress line, no summary print")
    r.add_argument("--inner-loop", choices=("auto", "compiled", "python"), default="auto",
                   help="base steps in the compiled loop (auto, compiled) or the Python reference loop: "
                        "bit-identical, ~2x slower (loop.py, compiled_loop.py)")
    r.add_argument("--rerun-connect", nargs="?", const="127.0.0.1:9876", metavar="ADDR",
                   help="stream live to a running rerun viewer (default 127.0.0.1:9876)")
    r.add_argument("--rerun-spawn", action="store_true", help="start a rerun viewer and stream live to it")
    r.add_argument("--camera-frames", action="store_true",
                   help="add MuJoCo off-screen frames of the side camera (10 Hz) to the recording")
    r.add_argument("--rerun-only", metavar="RUNDIR", help="rebuild RUNDIR/recording.rrd from its signals.parquet")
    r.set_defaults(func=_cmd_run)
    ls = sub.add_parser("list", help="list shipped scenarios and rigs")
    ls.set_defaults(func=_cmd_list)
    c = sub.add_parser("check", help="validate rig or scenario files")
    c.add_argument("files", nargs="+")
    c.set_defaults(func=_cmd_check)
    df = sub.add_parser("diff", help="list the parameters that differ between two rigs, with units")
    df.add_argument("rig_a")
    df.add_argument("rig_b")
    df.set_defaults(func=_cmd_diff)
    sw = sub.add_parser("sweep", help="run a scenario over a grid / list / random sample of parameters")
    sw.add_argument("sweep", help="sweep .toml")
    sw.add_argument("--workers", type=int, help="local worker processes, an integer >= 1 (default: all cores)")
    sw.add_argument("--cluster", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786")
    sw.add_argument("--out", help="output folder (default runs/<sweep>)")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=_cmd_sweep)
    cb = sub.add_parser("calibrate", help="fit free rig keys to targets (FRF points, summary figures): "
                                          "screening, least squares, differential evolution, NSGA-II")
    cb.add_argument("spec", help="calibration spec .toml (format: elisa_twin/calibration/spec.py)")
    cb.add_argument("--workers", type=int, help="local worker processes, an integer >= 1 (1: in this process; "
                                                "default: all cores)")
    cb.add_argument("--cluster", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786")
    cb.add_argument("--out", help="output folder (default runs/calibrate-<spec>); a rerun into it resumes")
    cb.add_argument("--quiet", action="store_true")
    cb.set_defaults(func=_cmd_calibrate)
    cp = sub.add_parser("compare", help="compare two runs signal by signal; exit 1 when a tolerance is exceeded")
    cp.add_argument("run_a")
    cp.add_argument("run_b")
    cp.add_argument("--tolerances", help="TOML file of per-signal tolerances")
    cp.add_argument("--out", help="folder for compare.json and overlay plots")
    cp.set_defaults(func=_cmd_compare)
    pl = sub.add_parser("plot", help="a run's default views (or --signals) as a PNG, without a viewer")
    pl.add_argument("run_dir")
    pl.add_argument("--signals", help="comma-separated signal names, one panel each (default: the default views)")
    pl.add_argument("--t", help="time window T0,T1 in seconds")
    pl.add_argument("--out", help="PNG file (default RUN_DIR/signals.png)")
    pl.set_defaults(func=_cmd_plot)
    rw = sub.add_parser("runway", help="runway tools: `runway iri PROFILE.csv` (International Roughness Index)")
    rw.add_argument("rest", nargs=argparse.REMAINDER)
    rw.set_defaults(func=_cmd_runway)
    an = sub.add_parser("analyze", help="analyses: margins, closed-loop, loop-design, capability, gear-response, tracking")
    an.add_argument("rest", nargs=argparse.REMAINDER)
    an.set_defaults(func=_cmd_analyze)
    rp = sub.add_parser("reproduce", help="regenerate the paper's results R1-R7: report.md / .json, figures")
    from .analysis.reproduce import add_arguments
    add_arguments(rp)
    rp.set_defaults(func=_cmd_reproduce)
    sn = sub.add_parser("snapshot", help="render a recording at one instant to a PNG, headless")
    sn.add_argument("rest", nargs=argparse.REMAINDER)
    sn.set_defaults(func=_cmd_snapshot)
    b = sub.add_parser("bench", help="real-time factor and step-cost ratio of landing-dry-55")
    b.add_argument("--duration", help="simulated time of the timed run (default: the whole scenario)")
    b.add_argument("--repeat", type=int, default=1, help="repeat each timed run, keep the fastest (default 1)")
    b.add_argument("--sweep", action="store_true", help="sweep scaling: the same cases with 1 and 2 workers")
    b.add_argument("--cases", type=int, default=8, help="cases of --sweep (default 8)")
    b.add_argument("--json", action="store_true", help="print the figures as JSON")
    b.add_argument("--out", help="also write the figures as JSON to this file (e.g. bench.json)")
    b.set_defaults(func=_cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        with warnings.catch_warnings(record=True) as caught:    # a refused input's symptoms: not shown
            code = args.func(args)
        for w in caught:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno, w.file, w.line)
        return code
    except UserError as exc:
        print(f"error: {exc.one_line()}", file=sys.stderr)
        return 2
    except OSError as exc:              # a file or folder the system refused: the path and its reason, one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted; nothing was written", file=sys.stderr)
        return 130
    except Terminated:
        print("error: terminated; nothing was written", file=sys.stderr)
        return 143


if __name__ == "__main__":
    sys.exit(main())
