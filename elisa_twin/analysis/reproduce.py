"""`elisa-twin reproduce`: regenerate the paper's results R1-R7 (docs/design.md §7) with the twin, in one command.

    elisa-twin reproduce [--out DIR] [--quick] [--rig NAME[,NAME...]] [--workers N] [--update-readme]

With several rigs (`--rig baseline,e-lisa-paper`) each is reproduced into DIR/<rig>/ as below and
DIR/comparison.md puts them side by side (per id: rows passed and the first failure or caveat of each
rig); --update-readme then writes that table into the README.

Runs, in-process through the API (api.py, the same functions as the `analyze` and `run` commands):

- R1 `analyze margins` on the leg (30 kN, 1 % valve) and on the locked fixture (0 kN; the closed-loop
  injection check in full mode only); in full mode the leg's margins at 1.5, 2 and 3 % valve too
  (informational: the seal friction's describing function), and the loop across the mean load: ±5 / ±10
  kN closed-loop tests and margins at the irregular run's load-cell mean at rest and at 60 m/s;
- R2 `analyze closed-loop` on the leg (mean 30 kN) and on the locked fixture (mean 0 kN): ±5-50 kN over
  0.2-30 Hz (quick: ±5 and ±50 kN at 10 frequencies, 1 settling + 2 analysed periods);
  the locked-fixture rows run the rig `paper-eq1` when the rig is `baseline` (LOCKED_RIG: eq. (1) alone,
  gains tuned on the blocked load), any other --rig as given; and both on the spring fixture (mean 0 kN, a
  50 kg plate on the leg's stiffness, the leg parked: Fig. 11's flow-limited roll-off, docs/fixtures.md)
  with the same rig as the locked fixture's;
- R3 `analyze gear-response`; R4 `analyze capability` on the R2 leg tests, the IRI of the sinusoidal
  runways it reproduces (`runway iri` on the profiles written to DIR/capability/), and, informational,
  the same envelope when a test passes only with the valve saturated <= 5 % of its time
  (`--saturation-limit 0.05`, DIR/capability-saturation/) and with the demand of each runway at its own
  speeds (`--demand pitch`, DIR/capability-pitch/, full mode only); the time-domain check `analyze
  envelope-runs` (full mode only): braking from 60 m/s against the paper's envelope, quasi-steady against
  the pitch demand's (RUNS_CAPABILITY);
- R5 `run landing-dry-55`; R6 `run irregular-5mm-10m-60` and `analyze tracking` of it; R7 the same run
  with the aircraft mass +15 % and +30 % (and the inertia disks that mass needs) and the capability
  for the heavier aircraft (R6, R7: full mode only, "not run in --quick").

The scenario runs go on one background process while the analyses use `--workers` processes (with
`--workers 1` everything runs in sequence). A step that fails gives failing rows with its error and
the others go on. Writes into DIR (default runs/reproduce): report.md and report.json (one row per
number: paper, twin, tolerance, status, the command that reproduces it), results_table.md (the
README's table), the figures fig10_open_loop.png ... fig18_mass_variants.png, and each analysis' and
run's own folder (margins*/, closed-loop/, closed-loop-locked/, closed-loop-spring/, gear-response/, capability*/, runs/).
`--update-readme` then puts results_table.md into README.md between `<!-- results:begin -->` and
`<!-- results:end -->` (full mode only). Rows, tolerances and the paper's numbers: paper_results.py.
Exit code 0 when every step ran (rows that fail their tolerance are results, not errors), 1 when a
step raised (its rows fail with the error), 2 on bad input (one line, as the other commands).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from ..errors import UserError
from . import paper_results as P
from .capability import SATURATION_LIMIT
from elisa_twin.model.params import BENCH_FIXTURES
from elisa_twin.model.paths import check_writable
from .report import (FAIL, Row, comparison_table, failed_rows, not_run_row, readme_table, replace_between_markers,
                     report_json, report_markdown, results_table)

#: the R4 capability variants beside the paper's envelope (capability.py) and the rows' wording
R4_VARIANTS = {"saturation": P.saturation_criterion(SATURATION_LIMIT), "pitch": P.PITCH_CRITERION}
#: the capability each envelope-runs deceleration checks: the braking runs (the paper's Fig. 17 test) the
#: paper's envelope; the quasi-steady runs, which reach the steady state, the demand of the same runway at its
#: own speeds (the envelope's no-lift, worst-NLG-phase demand overstates what a run meets)
RUNS_CAPABILITY = {"braking": "capability", "quasi-steady": "capability-pitch"}


FULL_AMPLITUDES = (5e3, 10e3, 20e3, 30e3, 40e3, 50e3)
QUICK_AMPLITUDES = (5e3, 50e3)
QUICK_FREQS = (0.6, 1.0, 1.6, 2.5, 4.0, 6.3, 8.0, 10.0, 12.5)       # Hz: both sides of 1 Hz and of 8.9 ± 0.9 Hz
QUICK_GEAR_POINTS = 40            # frequencies of the gear-response curves in --quick (197 in full; R3 is the same)
LEG_MEAN = 30e3                                                         # N, closed_loop.DEFAULT_MEAN
LANDING = "landing-dry-55"
LOCKED_RIG = {"baseline": "paper-eq1"}     # rig of the locked and spring fixtures' rows (R1, R2) per --rig; others: --rig itself
IDS = ("R1", "R2", "R3", "R4", "R5", "R6", "R7")
ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"          # the checkout's (editable install); else --update-readme uses ./README.md

FIGURES = {
    "margins": "fig10_open_loop.png",
    "margins-locked": "fig10_open_loop_locked.png",
    "margins-spring": "fig10_open_loop_spring.png",
    "closed-loop": "fig11_closed_loop.png",
    "closed-loop-locked": "fig11_closed_loop_locked.png",
    "closed-loop-spring": "fig11_closed_loop_spring.png",
    "gear-response": "fig12_gear_response.png",
    "capability": "fig12-13_capability.png",
    "capability-pitch": "fig12-13_capability_pitch.png",
    "envelope-runs": "fig12-13_envelope_runs.png",
    "envelope-runs-quasi-steady": "fig12-13_envelope_runs_quasi_steady.png",
    "landing": "fig14-15_landing.png",
    "irregular": "fig16-17_irregular.png",
    "mass": "fig18_mass_variants.png",
}


class _Progress:
    def __init__(self, enabled: bool):
        self.t0 = time.perf_counter()
        self.enabled = enabled

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def __call__(self, msg: str) -> None:
        if self.enabled:
            sys.stderr.write(f"[{self.elapsed():6.1f} s] {msg}\n")
            sys.stderr.flush()


def _one_line(exc: BaseException) -> str:
    text = exc.one_line() if isinstance(exc, UserError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())[:300]


def _git_commit() -> str | None:
    if not (ROOT / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head + (" (with uncommitted changes)" if dirty else "")


def prepare_out(out: Path) -> None:
    """DIR must be a writable folder, empty or a previous reproduce's (report.json); UserError otherwise."""
    if out.exists() and not out.is_dir():
        raise UserError("exists and is not a folder", file=str(out))
    if out.is_dir() and any(out.iterdir()) and not (out / "report.json").is_file():
        raise UserError("exists, is not empty and is not a previous reproduce folder (no report.json); choose "
                        "another --out", file=str(out))
    check_writable(out)
    out.mkdir(parents=True, exist_ok=True)


def readme_path() -> Path:
    """The README that --update-readme edits: the checkout's next to the package, else ./README.md."""
    return README if README.is_file() else Path.cwd() / "README.md"


def readme_markers_present(path: Path | None = None) -> None:
    path = readme_path() if path is None else path
    if not path.is_file():
        raise UserError("no README.md (neither next to the package nor in the current folder)", file=str(path))
    try:
        replace_between_markers(path.read_text(encoding="utf-8"), "")
    except ValueError as exc:
        raise UserError(str(exc), file=str(path)) from None


def update_readme(table: str, path: Path | None = None) -> None:
    path = readme_path() if path is None else path
    text = path.read_text(encoding="utf-8")
    try:
        path.write_text(replace_between_markers(text, table), encoding="utf-8")
    except ValueError as exc:
        raise UserError(str(exc), file=str(path)) from None


# ---- the scenario runs (a background process) -------------------------------------------------------

def _scenario_worker(scenario: str, sets: dict, out_dir: str) -> dict:
    """Run a scenario and save it (no recording); returns its summary."""
    from ..api import run
    r = run(scenario, set=sets, progress=False)
    r.save(out_dir, rerun=False)
    return r.summary


class _Runs:
    """The scenario runs: on a one-process spawn pool next to the analyses (workers >= 2), or in sequence
    when collected (workers = 1)."""

    def __init__(self, jobs: dict, parallel: bool, progress: _Progress):
        self.jobs, self.progress, self.futures, self.pool = jobs, progress, {}, None
        self.started = {}
        if parallel and jobs:
            from elisa_twin.analysis.sweep import process_pool
            self.pool = process_pool(1)
            for key, (scenario, sets, out) in jobs.items():
                self.futures[key] = self.pool.submit(_scenario_worker, scenario, sets, str(out))
                self.futures[key].add_done_callback(lambda fu, key=key: self._done(key, fu))

    def _done(self, key, fu) -> None:
        if fu.cancelled():
            return
        err = fu.exception()
        self.progress(f"run {key}: " + ("done" if err is None else f"FAILED ({_one_line(err)})"))

    def get(self, key):
        """The Run (loaded from its folder) or raises the run's error."""
        from ..api import Run
        scenario, sets, out = self.jobs[key]
        if self.pool is None:
            t = time.perf_counter()
            _scenario_worker(scenario, sets, str(out))
            self.progress(f"run {key}: done ({time.perf_counter() - t:.0f} s)")
        else:
            self.futures[key].result()
        return Run.load(out)

    def close(self, cancel: bool = False) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=not cancel, cancel_futures=cancel)
            self.pool = None


# ---- the report ------------------------------------------------------------------------------------

class _Reproduction:
    def __init__(self, out: Path, out_text: str, rig: str, quick: bool, workers: int, progress: _Progress):
        from elisa_twin.model.params import load_rig
        self.out, self.D, self.rig_name, self.quick, self.workers, self.progress = out, out_text, rig, quick, workers, progress
        self.rig = load_rig(rig)
        self.rows: list[Row] = []
        self.steps: list[dict] = []
        self.figures: list[str] = []
        self.docs: dict = {}
        self.rig_opt = "" if rig == "baseline" else f" --rig {shlex.quote(rig)}"
        self.locked_rig = LOCKED_RIG.get(rig, rig)
        self.run_rig = "" if rig == "baseline" else f" --set scenario.rig={shlex.quote(rig)}"

    # commands ---------------------------------------------------------------------------------------
    def d(self, sub: str) -> str:
        return shlex.quote(f"{self.D.rstrip('/')}/{sub}")

    def fixture_rig(self, fixture: str) -> str:
        return self.locked_rig if fixture in BENCH_FIXTURES else self.rig_name

    def fixture_rig_opt(self, fixture: str) -> str:
        rig = self.fixture_rig(fixture)
        return "" if rig == "baseline" else f" --rig {shlex.quote(rig)}"

    def cmd_margins(self, fixture: str = "free") -> str:
        sub, opts = ("margins", "") if fixture == "free" else (f"margins-{fixture}", f" --fixture {fixture}")
        return (f"elisa-twin analyze margins{self.fixture_rig_opt(fixture)}{opts}{' --no-check' if self.quick else ''} "
                f"--out {self.d(sub)}")

    def cmd_margins_amplitudes(self) -> str:
        return "; ".join(f"elisa-twin analyze margins{self.fixture_rig_opt('free')} --amplitude {a:g} --no-check "
                         f"--out {self.d(f'margins-{a * 100:g}pct')}" for a in P.R1_AMPLITUDES)

    def cl_args(self, fixture: str):
        amps = QUICK_AMPLITUDES if self.quick else FULL_AMPLITUDES
        mean = LEG_MEAN if fixture == "free" else 0.0
        freqs = list(QUICK_FREQS) if self.quick else None
        return amps, mean, freqs

    def cmd_closed_loop(self, fixture: str) -> str:
        amps, mean, freqs = self.cl_args(fixture)
        sub = "closed-loop" if fixture == "free" else f"closed-loop-{fixture}"
        opts = "" if fixture == "free" else f" --fixture {fixture}"
        opts += f" --amplitudes {','.join(f'{a / 1e3:g}' for a in amps)}kN --mean {mean / 1e3:g}kN"
        if freqs:
            opts += f" --freqs {','.join(f'{f:g}' for f in freqs)} --quick"
        return f"elisa-twin analyze closed-loop{self.fixture_rig_opt(fixture)}{opts} --out {self.d(sub)}"

    def cmd_gear(self) -> str:
        return f"elisa-twin analyze gear-response{self.rig_opt} --out {self.d('gear-response')}"

    def cmd_capability(self, factor: float = 1.0, variant: str | None = None) -> str:
        """The capability command: the paper's envelope, or a `variant` ("saturation": the 5 % saturation
        limit; "pitch": the demand at the runway's own speeds)."""
        sub = "capability" if factor == 1.0 else f"capability-mass-{factor:g}"
        mf = "" if factor == 1.0 else f" --mass-factor {factor:g}"
        if variant == "saturation":
            sub, mf = "capability-saturation", f"{mf} --saturation-limit {SATURATION_LIMIT:g}"
        elif variant == "pitch":
            sub, mf = "capability-pitch", f"{mf} --demand pitch"
        return (f"elisa-twin analyze capability --closed-loop {self.d('closed-loop/closed_loop.json')} --speed 60{mf} "
                f"--out {self.d(sub)}")

    def run_sets(self, factor: float = 1.0) -> dict:
        sets = {} if self.rig_name == "baseline" else {"scenario.rig": self.rig_name}
        if factor != 1.0:
            sets["scenario.aircraft_model.mass_factor"] = factor
            sets["inertia_disks.count"] = P.disks_for_mass(self.rig, factor)
        return sets

    def run_key(self, factor: float | None) -> str:
        return LANDING if factor is None else (P.R6_SCENARIO if factor == 1.0 else f"irregular-mass-{factor:g}")

    def cmd_run_wet(self) -> str:
        f = P.R7_WET_FACTOR
        return (f"elisa-twin run {P.R7_WET_SCENARIO}{self.run_rig} --set scenario.aircraft_model.mass_factor={f:g}"
                f" --set inertia_disks.count={P.disks_for_mass(self.rig, f)} --no-rerun --out {self.d('runs/wet-mass-' + f'{f:g}')}")

    def cmd_run(self, factor: float | None, speeds=None) -> str:
        key = self.run_key(factor)
        scenario = LANDING if factor is None else P.R6_SCENARIO
        sets = "" if factor in (None, 1.0) else \
            (f" --set scenario.aircraft_model.mass_factor={factor:g}"
             f" --set inertia_disks.count={P.disks_for_mass(self.rig, factor)}")
        c = f"elisa-twin run {scenario}{self.run_rig}{sets} --no-rerun --out {self.d('runs/' + key)}"
        if speeds and speeds[0] is not None:
            c += f" && elisa-twin analyze tracking {self.d('runs/' + key)} --speeds {speeds[0]:g},{speeds[1]:g}"
        return c

    # steps ------------------------------------------------------------------------------------------
    def step(self, name: str, fn, template_rows, command: str):
        """Run one step; on an exception its rows fail with the error. Returns fn's result or None."""
        t = time.perf_counter()
        try:
            result = fn()
            self.steps.append({"name": name, "wall_s": time.perf_counter() - t, "ok": True})
            self.progress(f"{name}: done ({time.perf_counter() - t:.0f} s)")
            return result
        except (KeyboardInterrupt, SystemExit):
            raise
        except Exception as exc:            # noqa: BLE001 - a failed step is a row, the others go on
            err = _one_line(exc)
            self.steps.append({"name": name, "wall_s": time.perf_counter() - t, "ok": False, "error": err})
            self.progress(f"{name}: FAILED ({err})")
            self.rows += failed_rows(template_rows, command, err)
            return None

    def skip(self, name: str, template_rows, commands) -> None:
        """Rows not run in --quick; `commands`: one per template row (or one for all)."""
        self.steps.append({"name": name, "wall_s": 0.0, "ok": False, "skipped": True})
        commands = [commands] * len(template_rows) if isinstance(commands, str) else commands
        self.rows += [not_run_row(i, w, p, t, c) for (i, w, p, t), c in zip(template_rows, commands)]
        self.progress(f"{name}: not run in --quick")

    def figure(self, key: str, fig) -> None:
        import matplotlib.pyplot as plt
        name = FIGURES[key]
        fig.savefig(self.out / name, dpi=110)
        plt.close(fig)
        self.figures.append(name)

    def r1(self, fixture: str):
        from .. import api
        key = "margins" if fixture == "free" else f"margins-{fixture}"
        rig = self.fixture_rig(fixture)
        a = api.margins(rig, fixture=fixture, check=not self.quick, out=self.out / key, workers=self.workers)
        self.figure(key, a.plot())
        rows = P.rows_r1(a.doc, self.cmd_margins(fixture), quick=self.quick, rig=rig)
        self.rows += rows if fixture == P.R12_FIXTURE else P.beside(rows, fixture)
        return a.doc

    def r1_amplitudes(self) -> None:
        """The leg's margins at P.R1_AMPLITUDES (no closed-loop check), beside the 1 % ones of `r1`."""
        from .. import api
        docs = [self.docs["margins"]]
        for amp in P.R1_AMPLITUDES:
            docs.append(api.margins(self.fixture_rig("free"), amplitude=amp, check=False, out=self.out / f"margins-{amp * 100:g}pct",
                                    workers=self.workers).doc)
        self.rows += P.rows_r1_amplitudes(docs, self.cmd_margins_amplitudes())

    def r2(self, fixture: str):
        from .. import api
        amps, mean, freqs = self.cl_args(fixture)
        sub = "closed-loop" if fixture == "free" else f"closed-loop-{fixture}"
        a = api.closed_loop(self.fixture_rig(fixture), amplitudes=amps, mean=mean, freqs=freqs, fixture=fixture, quick=self.quick,
                            out=self.out / sub, workers=self.workers, progress=False)
        self.figure(sub, a.plot())
        rows = P.rows_r2(a.doc, self.cmd_closed_loop(fixture), quick=self.quick, rig=self.fixture_rig(fixture))
        self.rows += rows if fixture == P.R12_FIXTURE else P.beside(rows, fixture)
        return a.doc

    def load_means(self) -> list[tuple[float, float]]:
        """(mean [N], speed [m/s]) of the loop-across-the-mean rows: the run's load cell at P.LOAD_SPEEDS."""
        return [(float(round(P.run_load_cell_mean(self.rig, v), -2)), v) for v in P.LOAD_SPEEDS]

    def r2_means(self) -> None:
        """The leg's ±5 / ±10 kN closed-loop tests and 1 % margins at the runs' load-cell means, beside R2's."""
        from .. import api
        items = [(LEG_MEAN, None, self.docs["closed-loop"], self.docs["margins"])]
        for mean, speed in self.load_means():
            tag = f"{mean / 1e3:g}kN"
            cl = api.closed_loop(self.fixture_rig("free"), amplitudes=P.LOAD_AMPLITUDES, mean=mean,
                                 out=self.out / f"closed-loop-{tag}", workers=self.workers).doc
            mg = api.margins(self.fixture_rig("free"), force=mean, check=False, out=self.out / f"margins-{tag}",
                             workers=self.workers).doc
            items.append((mean, speed, cl, mg))
        self.rows += P.rows_loop_means(items, self.cmd_loop_means())

    def cmd_loop_means(self) -> str:
        rig = self.fixture_rig_opt("free")
        amps = ",".join(f"{a / 1e3:g}" for a in P.LOAD_AMPLITUDES) + "kN"
        return "; ".join(f"elisa-twin analyze closed-loop{rig} --amplitudes {amps} --mean {m / 1e3:g}kN "
                         f"--out {self.d(f'closed-loop-{m / 1e3:g}kN')}; elisa-twin analyze margins{rig} --force "
                         f"{m / 1e3:g}kN --no-check --out {self.d(f'margins-{m / 1e3:g}kN')}"
                         for m, _ in self.load_means())

    def r3(self):
        from .. import api
        kw = {"n_points": QUICK_GEAR_POINTS} if self.quick else {}
        a = api.gear_response(out=self.out / "gear-response", rig=self.rig, **kw)
        self.figure("gear-response", a.plot())
        self.rows += P.rows_r3(a.doc, self.cmd_gear())
        return a.doc

    def capability(self, cl_doc: dict, factor: float = 1.0):
        from .. import api
        from ..command.aircraft import load_aircraft, with_mass_factor
        sub = "capability" if factor == 1.0 else f"capability-mass-{factor:g}"
        aircraft = None if factor == 1.0 else with_mass_factor(load_aircraft(), factor)
        return api.capability(cl_doc, out=self.out / sub, speed=P.R4_SPEED, aircraft=aircraft)

    def r4(self, cl_doc: dict):
        a = self.capability(cl_doc)
        self.figure("capability", a.plot())
        iri_cmds = []
        for pitch in P.R4_IRI_PITCHES:                  # the profiles behind the IRI row, for `runway iri`
            x, z = P.sinusoid_profile(P.reproducible_x0(a.doc, pitch), pitch)
            path = self.out / "capability" / f"runway-{pitch:g}m.csv"
            path.write_text("distance_m,elevation_m\n" + "".join(f"{u:.6g},{v:.9g}\n" for u, v in zip(x, z)))
            iri_cmds.append(f"elisa-twin runway iri {self.d(f'capability/runway-{pitch:g}m.csv')}")
        self.rows += P.rows_r4(a.doc, self.cmd_capability(), "; ".join(iri_cmds))
        return a.doc

    def cmd_envelope_runs(self, deceleration: str = "braking") -> str:
        """The braking runs check the paper's envelope; the quasi-steady ones the pitch demand's (RUNS_CAPABILITY)."""
        sub, opt = ("envelope-runs", "") if deceleration == "braking" else \
            (f"envelope-runs-{deceleration}", f" --deceleration {deceleration}")
        cap = self.d(f"{RUNS_CAPABILITY[deceleration]}/capability.json")
        return f"elisa-twin analyze envelope-runs --capability {cap}{opt} --out {self.d(sub)}"

    def r4_variant(self, cl_doc: dict, variant: str):
        from .capability import analyze_capability
        kw = {"saturation_limit": SATURATION_LIMIT} if variant == "saturation" else {"demand": "pitch"}
        doc = analyze_capability(cl_doc, self.out / f"capability-{variant}", speed=P.R4_SPEED, **kw)
        if variant == "pitch":
            from .capability import capability_figure
            self.figure("capability-pitch", capability_figure(doc))
        self.rows += P.rows_r4_variant(doc, self.cmd_capability(variant=variant), R4_VARIANTS[variant])
        return doc

    def r4_runs(self, cap: dict, deceleration: str):
        from .envelope_runs import analyze_envelope_runs, envelope_runs_figure
        key = "envelope-runs" if deceleration == "braking" else f"envelope-runs-{deceleration}"
        doc = analyze_envelope_runs(cap, self.out / key, workers=self.workers, deceleration=deceleration)
        self.figure(key, envelope_runs_figure(doc))
        self.rows += P.rows_r4_runs(doc, self.cmd_envelope_runs(deceleration))
        return doc

    def r5(self, runs: _Runs):
        from .run_figures import landing_figure
        run = runs.get(LANDING)
        self.figure("landing", landing_figure(run))
        self.rows += P.rows_r5(run, self.cmd_run(None))
        return run

    def r6(self, runs: _Runs):
        from .run_figures import irregular_figure
        run = runs.get(P.R6_SCENARIO)
        self.figure("irregular", irregular_figure(run, [w for w, _, _ in P.R6_WINDOWS]))
        a5 = P._amp(self.docs.get("closed-loop") or {}, 5e3)
        self.rows += P.rows_r6(run, lambda lo, hi: self.cmd_run(1.0, (lo, hi)),
                               bandwidth_5kn_hz=None if a5 is None else a5["bandwidth_hz"])
        return run

    def r7(self, runs: _Runs, base_run, cl_doc):
        from .run_figures import mass_variants_figure
        base_cap = self.docs.get("capability")
        all_runs, caps = {1.0: base_run}, {1.0: base_cap}
        for f in P.R7_MASS_FACTORS:
            name = f"R7 mass x{f:g}"
            run = self.step(f"{name} run", lambda f=f: runs.get(self.run_key(f)), [], self.cmd_run(f))
            cap = None
            if cl_doc is not None:
                cap = self.step(f"{name} capability", lambda f=f: self.capability(cl_doc, f).doc, [],
                                self.cmd_capability(f))
            all_runs[f], caps[f] = run, cap
            if run is None:
                self.rows += failed_rows(P.r7_template(f), self.cmd_run(f), "the run failed (see the steps)")
                continue
            disks = P.disks_for_mass(self.rig, f)
            self.rows += P.rows_r7(f, run, base_run, cap, base_cap, disks, P.equivalent_mass(self.rig, disks),
                                   lambda lo, hi, f=f: self.cmd_run(f, (lo, hi)), self.cmd_capability(f))
        self.figure("mass", mass_variants_figure(all_runs, caps))
        f = P.R7_WET_FACTOR
        wet = self.step(f"R7 mass x{f:g} wet run", lambda: runs.get(f"wet-mass-{f:g}"), [], self.cmd_run_wet())
        if wet is None:
            self.rows += failed_rows([("R7", f"+{(f - 1) * 100:.0f} % mass on the wet runway", "still reproduced (§3.4)",
                                       "informational")], self.cmd_run_wet(), "the run failed (see the steps)")
        else:
            self.rows += P.rows_r7_wet(f, wet, P.disks_for_mass(self.rig, f), self.cmd_run_wet())

    def run_all(self) -> None:
        jobs = {LANDING: (LANDING, self.run_sets(), self.out / "runs" / LANDING)}
        if not self.quick:
            for f in (1.0,) + P.R7_MASS_FACTORS:
                jobs[self.run_key(f)] = (P.R6_SCENARIO, self.run_sets(f), self.out / "runs" / self.run_key(f))
            f = P.R7_WET_FACTOR
            jobs[f"wet-mass-{f:g}"] = (P.R7_WET_SCENARIO, self.run_sets(f), self.out / "runs" / f"wet-mass-{f:g}")
        runs = _Runs(jobs, self.workers >= 2, self.progress)
        self.progress(f"{'quick' if self.quick else 'full'} reproduction into {self.out}/ (rig {self.rig_name}, "
                      f"{self.workers} workers" + (f", {len(jobs)} scenario run(s) on a background process)"
                                                   if runs.pool else ")"))
        try:
            self.r1_r2_rows()
            self.docs["gear-response"] = self.step("R3 analyze gear-response", self.r3, P.R3_TEMPLATE, self.cmd_gear())
            self.r4_rows(self.docs.get("closed-loop"))
            self.r5_r7_rows(runs, self.docs.get("closed-loop"))
        except BaseException:
            runs.close(cancel=True)
            raise
        runs.close()
        order = {i: k for k, i in enumerate(IDS)}
        self.rows.sort(key=lambda r: order.get(r.id, len(IDS)))      # stable: within an id, as made

    def r1_r2_rows(self) -> None:
        """R1's margins and R2's closed-loop tests on the three set-ups, the valve amplitudes, the mean loads."""
        for fixture, key in (("free", "margins"), ("locked", "margins-locked"), ("spring", "margins-spring")):
            label = P.r1_label(fixture, self.fixture_rig(fixture))
            self.docs[key] = self.step(f"R1 analyze margins ({label})", lambda fx=fixture: self.r1(fx),
                                       P.r1_template(label), self.cmd_margins(fixture))
        cmd = self.cmd_margins_amplitudes()
        if self.quick:
            self.skip("R1 analyze margins (valve amplitudes)", P.R1_AMPLITUDE_TEMPLATE, cmd)
        elif self.docs.get("margins") is not None:
            self.step("R1 analyze margins (valve amplitudes)", self.r1_amplitudes, P.R1_AMPLITUDE_TEMPLATE, cmd)
        for fixture, key in (("free", "closed-loop"), ("locked", "closed-loop-locked"),
                             ("spring", "closed-loop-spring")):
            label = P.r2_label(fixture, LEG_MEAN if fixture == "free" else 0.0, self.fixture_rig(fixture))
            self.docs[key] = self.step(f"R2 analyze closed-loop ({label})", lambda fx=fixture: self.r2(fx),
                                       P.r2_template(label), self.cmd_closed_loop(fixture))
        cmd = self.cmd_loop_means()
        if self.quick:
            self.skip("R2 the loop across the mean load", P.LOAD_TEMPLATE, cmd)
        elif self.docs.get("closed-loop") is not None and self.docs.get("margins") is not None:
            self.step("R2 the loop across the mean load", self.r2_means, P.LOAD_TEMPLATE, cmd)

    def r4_rows(self, cl: dict | None) -> None:
        """R4's capability envelopes (and their variants, the envelope runs) from R2's closed-loop tests."""
        if cl is not None:
            self.docs["capability"] = self.step("R4 analyze capability", lambda: self.r4(cl), P.R4_TEMPLATE,
                                                self.cmd_capability())
        else:
            self.rows += failed_rows(P.R4_TEMPLATE, self.cmd_capability(), "R2's closed-loop tests failed")
        for variant, criterion in R4_VARIANTS.items():
            template, cmd = P.r4_variant_template(criterion), self.cmd_capability(variant=variant)
            if cl is None:
                self.rows += failed_rows(template, cmd, "R2's closed-loop tests failed")
            elif variant == "pitch" and self.quick:
                self.skip(f"R4 analyze capability --demand {variant}", template, cmd)
            else:
                self.docs[f"capability-{variant}"] = self.step(
                    f"R4 analyze capability ({variant})", lambda v=variant: self.r4_variant(cl, v), template, cmd)
        for dec in ("braking", "quasi-steady"):
            cap = self.docs.get(RUNS_CAPABILITY[dec])
            if self.quick:
                self.skip(f"R4 analyze envelope-runs ({dec})", P.r4_runs_template(dec), self.cmd_envelope_runs(dec))
            elif cap is not None:
                self.docs[f"envelope-runs-{dec}"] = self.step(
                    f"R4 analyze envelope-runs ({dec})", lambda dec=dec, cap=cap: self.r4_runs(cap, dec),
                    P.r4_runs_template(dec), self.cmd_envelope_runs(dec))

    def r5_r7_rows(self, runs, cl: dict | None) -> None:
        """R5's landing, R6's irregular runway and R7's heavier aircraft (scenario runs)."""
        self.step("R5 run landing-dry-55", lambda: self.r5(runs), P.R5_TEMPLATE, self.cmd_run(None))
        if self.quick:
            windows = [w for w, _, _ in P.R6_WINDOWS]
            self.skip("R6 run irregular-5mm-10m-60", P.r6_template(),
                      [self.cmd_run(1.0, w) for w in windows for _ in range(2)])
            for f in P.R7_MASS_FACTORS:
                self.skip(f"R7 mass x{f:g}", P.r7_template(f),
                          [self.cmd_run(f, w) for w in windows] + [self.cmd_run(f), self.cmd_capability(f)])
        else:
            base = self.step("R6 run irregular-5mm-10m-60", lambda: self.r6(runs), P.r6_template(),
                             self.cmd_run(1.0, (19, 25)))
            self.r7(runs, base, cl)


def reproduce(out: str | Path = "runs/reproduce", *, quick: bool = False, rig: str = "baseline", workers: int = 2,
              progress: bool = True, update_readme_table: bool = False, command: str | None = None) -> dict:
    """Regenerate R1-R7 into `out` (module docstring); returns the report.json document. `rig` with commas
    (`baseline,e-lisa-paper`): each rig into out/<rig>/, then comparison.md side by side in `out` (and the
    README's table, with `update_readme_table`); returns {"rigs": {rig: report.json document}}."""
    rigs = [g.strip() for g in str(rig).split(",") if g.strip()]
    if len(rigs) > 1:
        return _reproduce_rigs(Path(out), rigs, quick=quick, workers=workers, progress=progress,
                               update_readme_table=update_readme_table, command=command)
    import matplotlib
    matplotlib.use("Agg")
    if not isinstance(workers, int) or workers < 1:
        raise UserError("must be at least 1", key="--workers")
    if update_readme_table:
        if quick:
            raise UserError("--update-readme takes the table of a full run only (drop --quick)", key="--update-readme")
        readme_markers_present()
    out_text = str(out)
    out = Path(out)
    pr = _Progress(progress)
    rep = _Reproduction(out, out_text, rig, quick, workers, pr)       # loads the rig: a bad name fails here
    prepare_out(out)
    from elisa_twin.io.outputs import machine_info
    started = {"git_commit": _git_commit(), "machine": machine_info()}   # as at the start, before minutes of work
    rep.run_all()
    header = {
        "generated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "command": command or ("elisa-twin reproduce" + (" --quick" if quick else "") +
                               (f" --rig {rig}" if rig != "baseline" else "") + f" --workers {workers} --out {out_text}"),
        "mode": "quick" if quick else "full", "rig": rig, "workers": workers,
        **started,
        "wall_time_s": pr.elapsed(), "steps": rep.steps, "figures": rep.figures,
        "paper": "De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114", "setup": P.R12_SETUP_WHY,
    }
    rows = rep.rows
    doc = report_json(rows, header)
    (out / "report.json").write_text(json.dumps(doc, indent=2, allow_nan=False, default=_json_default) + "\n")
    (out / "report.md").write_text(report_markdown(rows, header), encoding="utf-8")
    table = results_table(rows, header, out_text)
    (out / "results_table.md").write_text(table, encoding="utf-8")
    if update_readme_table:
        update_readme(readme_table(rows, header))
    fails = sum(r.status == FAIL for r in rows)
    pr(f"wrote {out}/report.md, report.json, results_table.md and {len(rep.figures)} figures: {len(rows)} rows, "
       f"{fails} fail" + ("; README.md updated" if update_readme_table else ""))
    return doc


def _reproduce_rigs(out: Path, rigs: list[str], *, quick: bool, workers: int, progress: bool,
                    update_readme_table: bool, command: str | None) -> dict:
    if len(set(rigs)) != len(rigs) or any("/" in g for g in rigs):
        raise UserError("give each shipped rig once, by name, separated by commas", key="--rig")
    if update_readme_table:
        if quick:
            raise UserError("--update-readme takes the table of a full run only (drop --quick)", key="--update-readme")
        readme_markers_present()
    from elisa_twin.model.params import load_rig
    for g in rigs:                                   # every name checked before minutes of work
        load_rig(g)
    docs = {}
    for g in rigs:
        sub = out / g
        docs[g] = reproduce(sub, quick=quick, rig=g, workers=workers, progress=progress,
                            command=(command or "elisa-twin reproduce") + f"  # rig {g} into {sub}")
    fields = set(Row.__dataclass_fields__)
    rows = {g: [Row(**{k: v for k, v in r.items() if k in fields}) for r in d["rows"]] for g, d in docs.items()}
    table = comparison_table(rows, {g: d for g, d in docs.items()})
    (out / "comparison.md").write_text("# E-LISA twin: the rigs side by side\n\n" + table, encoding="utf-8")
    if update_readme_table:
        update_readme(table)
    return {"rigs": docs, "comparison": str(out / "comparison.md")}


def _json_default(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item"):
        return x.item()
    raise TypeError(f"not JSON serializable: {type(x).__name__}")


def main_reproduce(a: argparse.Namespace) -> int:
    argv = [f"--out {shlex.quote(a.out)}"] + (["--quick"] if a.quick else []) + \
        ([f"--rig {shlex.quote(a.rig)}"] if a.rig != "baseline" else []) + [f"--workers {a.workers}"] + \
        (["--update-readme"] if a.update_readme else [])
    doc = reproduce(a.out, quick=a.quick, rig=a.rig, workers=a.workers, progress=not a.quiet,
                    update_readme_table=a.update_readme, command="elisa-twin reproduce " + " ".join(argv))
    failed = False
    for name, d in (doc["rigs"].items() if "rigs" in doc else [(None, doc)]):
        c = d["counts"]
        errors = [s for s in d["steps"] if not s.get("ok") and not s.get("skipped")]
        failed |= bool(errors)
        where = f"{a.out}/{name}" if name else a.out
        print(f"wrote {where}/ (report.md, report.json, results_table.md, {len(d['figures'])} figures): "
              f"{c['pass']} pass, {c['fail']} fail, {c['not run']} not run in {d['wall_time_s']:.0f} s"
              + (f"; {len(errors)} step(s) raised: {', '.join(s['name'] for s in errors)}" if errors else ""))
    if "rigs" in doc:
        print(f"wrote {doc['comparison']}: the rigs side by side")
    return 1 if failed else 0
