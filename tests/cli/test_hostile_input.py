"""Hostile input, property-based: whatever a user hands the CLI (rig overrides, scenario
files, runway CSVs, sweep files, argv), the answer is a valid run or exactly one line `error: ...` on stderr
with exit code 2: never a traceback, never a half-written output folder.

The CLI runs in-process (`elisa_twin.cli.main.main`), each example in a fresh, empty working folder; a valid run is
cut to 10 ms of simulated time, and a sweep's cases run in-process (the local pool is tested in
tests/system/test_system_sweep.py). The numbers of examples are kept for a run of about a minute;
HOSTILE_SCALE=5 multiplies them for a longer hunt."""

from __future__ import annotations

import copy
import importlib
import math
import os
import tempfile
import tomllib
import warnings
from contextlib import contextmanager
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, assume, event, example, given, settings
from hypothesis import strategies as st

from elisa_twin.cli.main import main
from elisa_twin.model.params import flatten, load_rig
from elisa_twin.model.paths import DATA_DIR, RIGS_DIR, SCENARIOS_DIR
from elisa_twin.analysis.sweep import InProcessExecutor

DURATION = "0.01"                                   # s: a valid run costs ~0.25 s in-process
RUN = ["--duration", DURATION, "--no-rerun", "--quiet"]
RUN_FILES = ["params.resolved.toml", "signals.parquet", "summary.json"]
IGNORED = {"MUJOCO_LOG.TXT"}                        # MuJoCo's own log of its warnings, not an output

SHIPPED_CSV = str(DATA_DIR / "runways" / "synthetic-class-b-300m.csv")
SINE = SCENARIOS_DIR / "sine-5kN-2Hz.toml"
SINE_DOC = tomllib.loads(SINE.read_text())
RIG_KEYS = sorted(flatten(load_rig("baseline").model_dump()))
RIG_TABLES = sorted({k.rsplit(".", 1)[0] for k in RIG_KEYS if "." in k})
SCENARIO_KEYS = sorted(["scenario." + k for k in flatten(SINE_DOC)] + [
    "scenario.initial.loaded_force", "scenario.aircraft_model.mass_factor", "scenario.faults",
    "scenario.brake_command", "scenario.set", "scenario.spin_up", "scenario.braking.start_after_touchdown"])


def hostile(n: int, **kw):
    return settings(max_examples=n * int(os.environ.get("HOSTILE_SCALE", "1")), deadline=None, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                           HealthCheck.filter_too_much, HealthCheck.data_too_large], **kw)


# ---- running the CLI and judging the outcome ----------------------------------------------------------

@contextmanager
def sandbox():
    """A fresh, empty working folder for one example (default outputs such as runs/<name> land here)."""
    old = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="hostile-") as folder:
        os.chdir(folder)
        try:
            yield Path(folder)
        finally:
            os.chdir(old)


def tree(folder: Path) -> dict[str, bytes | None]:
    """Every path under `folder` with its bytes (None for a folder), MuJoCo's log left out."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*")) if p.name not in IGNORED}


def cli(argv: list[str], capfd) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of `elisa-twin argv`; Python warnings are on stderr as the console shows
    them; any exception other than SystemExit (--help, --version) propagates: a traceback."""
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    out, err = capfd.readouterr()
    err += "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught)
    return rc, out, err


def refused_cleanly(rc: int, err: str, folder: Path, before: dict, lines: int = 1) -> None:
    """Exit code 2, exactly one line `error: ...` on stderr (`check` gives one per bad file), and the working
    folder as it was (no output folder, no partial one)."""
    assert rc == 2, (rc, err)
    got = err.splitlines()
    assert 1 <= len(got) <= lines and all(line.startswith("error: ") for line in got), err
    assert tree(folder) == before


def outcome(rc: int, err: str, folder: Path, before: dict, ok=(0,), lines: int = 1) -> bool:
    """True for a valid run, else asserts a clean refusal; never a traceback."""
    assert "Traceback" not in err, err
    if rc in ok:
        event(f"valid (exit code {rc})")
        assert not [p for p in folder.rglob("*partial*")], list(folder.rglob("*"))
        return True
    event("refused")
    refused_cleanly(rc, err, folder, before, lines)
    return False


def ran_completely(out: Path) -> None:
    assert sorted(p.name for p in out.iterdir()) == RUN_FILES


def slow_timestep(key: str, text: str) -> bool:
    """A valid but tiny simulation.timestep: 10 ms would take minutes of wall time."""
    if key != "simulation.timestep":
        return False
    from elisa_twin.model.units import to_si
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except (ValueError, RecursionError):
        value = text.strip()
    try:
        return 0 < to_si(value, "s") < 2e-5
    except Exception:
        return False


# ---- strategies -----------------------------------------------------------------------------------------

HUGE_INT = "1" + "0" * 400
SPECIAL_NUMBERS = ["nan", "+nan", "-nan", "inf", "+inf", "-inf", "1e308", "-1e308", "1.7976931348623157e308",
                   "1e-308", "5e-324", "1e999", HUGE_INT, "-" + HUGE_INT, "0", "-0", "-0.0", "-1", "-350", "1e-9"]
NUMBERS = st.one_of(st.sampled_from(SPECIAL_NUMBERS),
                    st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.integers(-10**20, 10**20).map(str))
UNITS = ["", "m", "mm", "km", "kg", "g", "N", "kN", "N/m", "MN/m", "N*s/m", "s", "ms", "Pa", "bar", "rad/s",
         "Hz", "kg*m^2", "m^3/s", "degC", "K", "%", "foos", "(", ")", "m/0", "1/0", "m^(1/0)", "m**-1e-400",
         "m**", "m ** (2", "kg m", "[length]", "m\tkg", "é"]
QUANTITIES = st.builds(lambda n, u: f"{n} {u}".strip(), NUMBERS, st.sampled_from(UNITS))
WORDS = ["", " ", "true", "false", "[]", "{}", "[1, 2]", "{a = 1}", '"x"', "'5 kg'", '"5 kg"', '"10 mm"', "abc",
         "ideal", "electrohydraulic", "locked", "free", "switching", "average", "Euler", "wet_asphalt",
         "dry_asphalt", "lava", "1979-05-27", "07:32:00", "[" * 3000, "{a=" * 3000, '"\\ud800"', "5 kg\n[x]",
         "=", "a=b", "\x00", "'''"]
VALUES = st.one_of(NUMBERS, QUANTITIES, QUANTITIES.map(lambda q: f'"{q}"'), st.sampled_from(WORDS),
                   st.text(max_size=12))
KEYS = st.one_of(
    st.sampled_from(RIG_KEYS + SCENARIO_KEYS),
    st.sampled_from(RIG_TABLES + ["scenario.initial", "scenario.descent", "scenario", "scenario."]),
    st.builds(lambda k, t: f"{k}.{t}", st.sampled_from(RIG_KEYS + RIG_TABLES + SCENARIO_KEYS),
              st.sampled_from(["x", "mass", "0", "", "value", "kind"])),           # nested keys that do not exist
    st.text(max_size=15))

TOML_LEAVES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(min_value=-10**30, max_value=10**30),
    st.booleans(), st.text(max_size=10), st.datetimes(), st.dates(), st.times(),
    st.sampled_from(["5 kg", "10 mm", "-1 s", "1e308 s", "0 s", "nan", "inf N", "3 MN/m", "5 (", "1 foos",
                     "constant", "ramp", "sine", "touchdown", "dry_asphalt", "baseline", "sine-5kN-2Hz", ""]))
TOML_VALUES = st.recursive(TOML_LEAVES, lambda inner: st.lists(inner, max_size=3)
                           | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=6)


def _paths(doc, prefix=()):
    """Every path to a value in a TOML document (list items by index)."""
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for key, value in items:
        yield prefix + (key,)
        yield from _paths(value, prefix + (key,))


def _parent(doc, path):
    for part in path[:-1]:
        doc = doc[part]
    return doc


@st.composite
def mutated(draw, base: dict) -> dict:
    """`base` with 1-3 random deletions, replacements (wrong types, tables for scalars) and extra keys."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        op = draw(st.sampled_from(["delete", "replace", "add"]))
        if not paths:
            op = "add"
        if op == "add":
            tables = [()] + [p for p in paths if isinstance(_parent(doc, p + (0,)), dict)
                             and isinstance(_parent(doc, p)[p[-1]], dict)]
            where = draw(st.sampled_from(tables))
            _parent(doc, where + ("",))[draw(st.text(max_size=8))] = draw(TOML_VALUES)
            continue
        path = draw(st.sampled_from(paths))
        parent = _parent(doc, path)
        if op == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(TOML_VALUES)
    return doc


@st.composite
def tweaked(draw, base: dict) -> dict:
    """`base` with one to three of its quantities ("10 mm") scaled: mostly still valid, sometimes out of range."""
    doc = copy.deepcopy(base)
    leaves = [p for p in _paths(doc) if isinstance(_parent(doc, p)[p[-1]], str)
              and _parent(doc, p)[p[-1]][:1].isdigit()]
    for path in draw(st.lists(st.sampled_from(leaves), min_size=1, max_size=3, unique=True)):
        number, _, unit = _parent(doc, path)[path[-1]].partition(" ")
        factor = draw(st.sampled_from([1, 0.5, 2, 0.9, 1.1, 10, 0, -1, 1e300]))
        _parent(doc, path)[path[-1]] = f"{float(number) * factor!r} {unit}".strip()
    return doc


def toml_bytes(doc: dict) -> bytes:
    try:
        return tomli_w.dumps(doc).encode()
    except (TypeError, ValueError):                 # a value TOML cannot hold (e.g. a naive None)
        return b""


RAW_FILES = st.one_of(
    st.sampled_from([b"", b"\n", b"\xef\xbb\xbf", b"[", b"name = ", b"x = " + b"[" * 5000,
                     b"x = " + b"{a=" * 5000, b"\x00\x01\x02", b"\xff\xfe\x00\x00", b"\x89PNG\r\n\x1a\n",
                     b"[initial]\ngap = 1\n[initial]\ngap = 2\n", b"base = 5\n", b'base = "no-such"\n',
                     b'base = "sine-5kN-2Hz"\n', b'base = "sine-5kN-2Hz"\n[initial]\ngap = "-1 mm"\n',
                     b'base = "/"\n', b'base = ""\n', b'base = "sine-5kN-2Hz"\n[[faults]]\nkind = "x"\n',
                     b'scenario = {}\nrig = {}\n', b'scenario = 1\nrig = 2\n', b'[scenario]\n[rig]\n',
                     b"duration = 1\r\n", b"a = 1\rb = 2\n", b"\xed\xa0\x80 = 1\n"]),
    st.binary(max_size=100),
    st.text(max_size=100).map(lambda s: s.encode("utf-8", "surrogatepass")))


# ---- rig and scenario overrides: `run SCENARIO --set KEY=VALUE` -----------------------------------------

BASELINE = flatten(load_rig("baseline").model_dump())
NUMERIC_KEYS = sorted(k for k, v in BASELINE.items() if isinstance(v, (int, float)) and not isinstance(v, bool))
NEAR_BASELINE = st.builds(lambda k, f: (k, repr(BASELINE[k] * f) if isinstance(BASELINE[k], float)
                                        else str(int(BASELINE[k] * f))),
                          st.sampled_from(NUMERIC_KEYS), st.sampled_from([1, 0.5, 2, 1.1, 0.9, 10, 0, -1]))
SETS = st.lists(st.one_of(st.tuples(KEYS, VALUES), NEAR_BASELINE), min_size=1, max_size=3)


@hostile(100)
@given(scenario=st.sampled_from(["sine-5kN-2Hz", "landing-dry-55"]), sets=SETS, duration=st.just(DURATION))
@example(scenario="sine-5kN-2Hz", sets=[("tire.stiffness", "1.5 MN/m")], duration=DURATION)   # a valid run
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "5 kg")], duration=DURATION)   # a mass for a length
@example(scenario="sine-5kN-2Hz", sets=[("platform.mass", "-350")], duration=DURATION)   # negative mass
@example(scenario="sine-5kN-2Hz", sets=[("platform.mass", "nan")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("tire.stiffness", "inf")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("tire.stiffness", "-inf")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("drum.inertia", "1e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("drum.inertia", "")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("drum.colour", "1")], duration=DURATION)         # unknown key
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter.x", "1")], duration=DURATION)     # nested, not there
@example(scenario="sine-5kN-2Hz", sets=[("no.such.table", "1")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("scenario.initial.gap.x", "1")], duration=DURATION)
# regressions: each was a traceback (or a hang, or a diverged run reported as a success)
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "2 (")], duration=DURATION)        # TokenError
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "2 m/0")], duration=DURATION)      # ZeroDivisionError
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "2 m**-1e-400")], duration=DURATION)  # KeyError
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "2 m**9**9**9")], duration=DURATION)  # pint: hours
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", HUGE_INT)], duration=DURATION)     # OverflowError
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "1" * 5000)], duration=DURATION)   # 4300 digits
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "[" * 3000)], duration=DURATION)   # RecursionError
@example(scenario="sine-5kN-2Hz", sets=[("scenario.force_command", "[{kind = 'constant', value = '5 m'}]")],
         duration=DURATION)                                                                   # ValueError
@example(scenario="sine-5kN-2Hz", sets=[("scenario.initial.gap", "1e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("scenario.record_period", "1e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("scenario.initial.loaded_force", "1e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("platform.mass", "1e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("platform.mass", "1e-308")], duration=DURATION)    # MuJoCo compiler
@example(scenario="sine-5kN-2Hz", sets=[("sensors.lvdt.bits", "0")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("sensors.load_cell.full_scale", "-1")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("scenario.faults", "[{kind = 'load_cell_noise', start = 0, std = 1, "
                                                          "seed = -1}]")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("drum.diameter", "1e308")], duration=DURATION)     # MuJoCo reset
@example(scenario="sine-5kN-2Hz", sets=[("simulation.controller_period", "1.797693134862316e+304")],
         duration=DURATION)                                                                  # period / step = inf
@example(scenario="sine-5kN-2Hz", sets=[("rt_computer.transport_delay", "1.7e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("scenario.record_period", "1.7e305")], duration=DURATION)   # names the key
@example(scenario="sine-5kN-2Hz", sets=[("scenario.initial.drum_tip_speed", "1e308")], duration=DURATION)
@example(scenario="sine-5kN-2Hz", sets=[("scenario.duration", "1e308")], duration=None)     # no --duration
@example(scenario="sine-5kN-2Hz", sets=[("scenario.duration", "1e6")], duration=None)       # MemoryError
@example(scenario="sine-5kN-2Hz", sets=[("tire.damping", "1")], duration="1e308")
@example(scenario="landing-dry-55", sets=[("scenario.aircraft_model.mass_factor", "1e-6")], duration=DURATION)
def test_rig_and_scenario_overrides(scenario, sets, duration, capfd):
    assume(not any(slow_timestep(k, v) for k, v in sets))
    with sandbox() as folder:
        before = tree(folder)
        out = folder / "out"
        argv = ["run", scenario, "--out", str(out), "--no-rerun", "--quiet"]
        argv += ["--duration", duration] if duration is not None else []
        for key, value in sets:
            argv += ["--set", f"{key}={value}"]
        rc, _, err = cli(argv, capfd)
        if outcome(rc, err, folder, before):
            assert duration is not None, "a full-length run in a test"
            ran_completely(out)


@pytest.mark.parametrize("sets,needle", [
    (["drum.diameter=1e308"], "the simulation diverged (MuJoCo reset the state"),
    (["scenario.faults=[{kind = 'load_cell_noise', start = 0, std = 1e308}]"], "the simulation diverged (non-finite"),
], ids=["mujoco-reset", "non-finite-signals"])
def test_a_diverged_simulation_says_so(sets, needle, capfd):
    with sandbox() as folder:
        before = tree(folder)
        rc, _, err = cli(["run", "sine-5kN-2Hz", "--out", "out", *RUN, *(a for s in sets for a in ("--set", s))], capfd)
        refused_cleanly(rc, err, folder, before)
        assert needle in err and "key 'simulation.timestep'" in err, err


# ---- scenario files --------------------------------------------------------------------------------------

SCENARIO_FILES = st.one_of(mutated(SINE_DOC).map(toml_bytes), tweaked(SINE_DOC).map(toml_bytes), RAW_FILES,
                           mutated({"base": "sine-5kN-2Hz", "initial": {"gap": "5 mm"}}).map(toml_bytes))


@hostile(80)
@given(content=SCENARIO_FILES)
@example(content=b"")                                                # empty file
@example(content=b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")             # binary bytes
@example(content=b"name = \n")                                       # invalid TOML
@example(content=SINE.read_bytes().replace(b'rig = "baseline"\n', b""))              # a missing key
@example(content=SINE.read_bytes() + b"colour = 'red'\n")                            # an extra key
@example(content=SINE.read_bytes().replace(b'gap = "10 mm"', b"gap = [1, 2]"))        # a wrong type
@example(content=SINE.read_bytes().replace(b'gap = "10 mm"', b"gap = {value = 1}"))   # a table for a scalar
@example(content=b"x = " + b"[" * 5000)                               # RecursionError in tomllib
@example(content=b"x = " + b"1" * 5000)                               # ValueError: over 4300 digits
@example(content=b'base = "baseline"\n[platform]\nmass = 1e-308\n')   # a rig MuJoCo's compiler refuses
@example(content=SINE.read_bytes().replace(b'value = "1 kN"', b'value = "1 m"'))     # a force in metres
def test_scenario_files(content, capfd):
    with sandbox() as folder:
        path = folder / "scenario.toml"
        path.write_bytes(content)
        before = tree(folder)
        rc, out, err = cli(["check", str(path)], capfd)
        if outcome(rc, err, folder, before):
            assert out.startswith("ok")
        out = folder / "out"
        rc, _, err = cli(["run", str(path), "--out", str(out), *RUN], capfd)
        if outcome(rc, err, folder, before):
            ran_completely(out)


# ---- runway CSV profiles: `runway iri FILE` and a scenario whose runway file names the CSV --------------

CELLS = st.one_of(NUMBERS, st.sampled_from(["", " ", "abc", "0x10", "1_000", "1,5", '"1"', '"', "١", "\x00"]),
                  st.text(max_size=4))
HEADERS = ["distance_m,elevation_m", "\ufeffdistance_m,elevation_m", " distance_m , elevation_m ",
           "elevation_m,distance_m", "distance_m;elevation_m", "distance_m,elevation_m,extra", "distance_m", ""]


@st.composite
def profile_csvs(draw) -> bytes:
    kind = draw(st.sampled_from(["profile", "profile", "increasing", "cells", "binary"]))
    header = HEADERS[0] if kind == "profile" and draw(st.booleans()) else draw(st.sampled_from(HEADERS))
    if kind == "binary":
        return draw(st.binary(max_size=80))
    if kind == "profile":                          # a long valid profile (the IRI needs > 11.25 m), maybe spoiled
        steps = draw(st.lists(st.floats(0.05, 2.0), min_size=1, max_size=40))
        xs = [0.0]
        for step in steps:
            xs.append(xs[-1] + step)
        rows = [[repr(x), repr(draw(st.floats(-0.05, 0.05)))] for x in xs]
        spoil = draw(st.sampled_from([None, None, "duplicate", "backwards", "cell", "column", "blank"]))
        i = draw(st.integers(0, len(rows) - 1))
        if spoil == "duplicate":
            rows.insert(i, list(rows[i]))
        elif spoil == "backwards":
            rows[i], rows[-1] = rows[-1], rows[i]
        elif spoil == "cell":
            rows[i][draw(st.integers(0, 1))] = draw(CELLS)
        elif spoil == "column":
            rows[i].append(draw(CELLS))
        elif spoil == "blank":
            rows.insert(i, [])
    elif kind == "increasing":                     # strictly increasing distances, any size, then maybe spoiled
        xs = sorted(set(draw(st.lists(st.floats(-1e308, 1e308), min_size=0, max_size=6))))
        rows = [[repr(x), draw(NUMBERS)] for x in xs]
        if rows and draw(st.booleans()):
            rows.insert(draw(st.integers(0, len(rows))), list(draw(st.sampled_from(rows))))  # a duplicate
    else:
        rows = draw(st.lists(st.lists(CELLS, max_size=3), max_size=6))
    eol = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    return eol.join([header] + [",".join(r) for r in rows]).encode("utf-8", "surrogatepass")


def iri_can_resample(path: Path) -> bool:
    """False for a readable profile whose resampling on the IRI's grid (at most 0.25 m) is beyond memory or
    a float: a known failure of command/roughness.py (test_iri_of_a_profile_too_long_to_resample)."""
    from elisa_twin.command.runway import read_profile_csv
    from elisa_twin.errors import UserError
    try:
        d, _ = read_profile_csv(path)
    except UserError:
        return True
    return float(d[-1] - d[0]) < 1e6


@hostile(60)
@given(content=profile_csvs())
@example(content=b"")                                                # empty
@example(content=b"distance_m,elevation_m\n")                        # header only
@example(content=b"distance_m,elevation_m\n0,0\n")                   # one row
@example(content=b"distance_m,elevation_m\n0,0\n1,nan\n")            # NaN
@example(content=b"distance_m,elevation_m\n0,0\n2,0\n1,0\n")         # non-monotonic positions
@example(content=b"distance_m,elevation_m\n0,0\n1,0\n1,0\n")         # duplicates
@example(content=b"distance_m,elevation_m\n0,1e308\n1,-1e308\n2,1e308\n")   # huge values
@example(content=b"distance_m,elevation_m\n0,0\n1e308,0\n")
@example(content=b"\x89PNG\r\n\x1a\n\x00\x00")                        # binary
@example(content=b"distance_m,elevation_m\n0,0\n1," + b"1" * 140_000 + b"\n")   # a field over csv's limit
def test_runway_csv_profiles(content, capfd):
    with sandbox() as folder:
        csv_path = folder / "profile.csv"
        csv_path.write_bytes(content)
        runway = folder / "runway.toml"
        runway.write_text('[[elements]]\nkind = "measured"\nfile = "profile.csv"\n')
        before = tree(folder)
        if iri_can_resample(csv_path):
            rc, out, err = cli(["runway", "iri", str(csv_path)], capfd)
            if outcome(rc, err, folder, before):
                assert "IRI" in out
        out = folder / "out"
        rc, _, err = cli(["run", "landing-dry-55", "--out", str(out), *RUN,
                          "--set", f"scenario.aircraft_model.runway={runway}",
                          "--set", "scenario.aircraft_model.runway_elements=[]"], capfd)
        if outcome(rc, err, folder, before):
            ran_completely(out)


# ---- sweep files: `sweep FILE [--workers N]` --------------------------------------------------------------

SWEEP_KEYS = KEYS.filter(lambda k: k not in ("simulation.timestep", "scenario.duration"))
SWEEP_VALUES = st.one_of(TOML_LEAVES, st.sampled_from([300, 350.0, "1.2 MN/m", "2 kg", -1, math.nan, "ideal"]))
SHORT_SCENARIO = tomli_w.dumps({**SINE_DOC, "duration": "0.01 s"})


def _lists(values):
    return st.one_of(st.lists(values, max_size=2), TOML_LEAVES)


@st.composite
def sweep_docs(draw) -> dict:
    doc: dict = {}
    doc["scenario"] = draw(st.one_of(st.just("short.toml"), st.just("no-such"), TOML_LEAVES))
    if draw(st.booleans()):
        doc["duration"] = draw(st.sampled_from(["0.005 s", 0.005, 1e-300, "5 kg", "-1 s", "nan", math.inf, True,
                                                [], "", "1e308 s", "5 (", "10 ms"]))
    if draw(st.booleans()):
        doc["grid"] = draw(st.one_of(st.dictionaries(SWEEP_KEYS, _lists(SWEEP_VALUES), max_size=2), TOML_LEAVES))
    if draw(st.booleans()):
        doc["zip"] = draw(st.one_of(st.dictionaries(SWEEP_KEYS, _lists(SWEEP_VALUES), max_size=2), TOML_LEAVES))
    if draw(st.booleans()):
        dist = st.one_of(
            st.dictionaries(st.sampled_from(["uniform", "normal", "choice", "beta"]),
                            st.one_of(st.lists(st.one_of(st.floats(allow_nan=True), st.integers(-3, 3),
                                                         st.text(max_size=3)), max_size=3), TOML_LEAVES),
                            min_size=1, max_size=2),
            TOML_LEAVES)
        rnd = {"n": draw(st.one_of(st.integers(-1, 2), TOML_LEAVES)),
               "seed": draw(st.one_of(st.integers(-2, 2), st.just(-10**30), TOML_LEAVES)),
               "params": draw(st.one_of(st.dictionaries(SWEEP_KEYS, dist, max_size=2), TOML_LEAVES))}
        for key in draw(st.sets(st.sampled_from(["n", "seed", "params"]), max_size=1)):
            del rnd[key]
        doc["random"] = draw(st.one_of(st.just(rnd), TOML_LEAVES))
    if draw(st.booleans()):
        doc["plot"] = draw(st.one_of(
            st.fixed_dictionaries({}, optional={"x": TOML_LEAVES, "hue": TOML_LEAVES,
                                                "figures": st.one_of(st.lists(TOML_LEAVES, max_size=2),
                                                                     TOML_LEAVES)}),
            TOML_LEAVES))
    if draw(st.integers(0, 9)) == 0:
        doc[draw(st.text(max_size=6))] = draw(TOML_LEAVES)
    return doc


@st.composite
def near_valid_sweeps(draw) -> dict:
    """A sweep that runs (short.toml, rig keys near the baseline), maybe with one part spoiled."""
    doc: dict = {"scenario": "short.toml"}
    table = draw(st.sampled_from(["grid", "zip", "random"]))
    keys = draw(st.lists(st.sampled_from(NUMERIC_KEYS), min_size=1, max_size=2, unique=True))
    if table == "random":
        dist = {k: {"uniform": [0.9 * BASELINE[k], 1.1 * BASELINE[k]]} if isinstance(BASELINE[k], float)
                else {"choice": [BASELINE[k]]} for k in keys}
        doc["random"] = {"n": draw(st.integers(1, 2)), "seed": draw(st.integers(0, 2**64)), "params": dist}
    else:
        n = draw(st.integers(1, 2))
        doc[table] = {k: [BASELINE[k] * f if isinstance(BASELINE[k], float) else BASELINE[k]
                          for f in draw(st.lists(st.sampled_from([1.0, 0.9, 1.1, 2.0, 0.0, -1.0]), min_size=n,
                                                 max_size=n))] for k in keys}
    if draw(st.booleans()):
        doc["plot"] = {"x": keys[0], "figures": ["peak_tire_force_n"]}
    if draw(st.booleans()):
        doc["duration"] = draw(st.sampled_from(["5 ms", 0.005, "0 s", "-5 ms", "5 kg", "1e308 s"]))
    if draw(st.booleans()):
        part = draw(st.sampled_from(sorted(doc)))
        doc[part] = draw(TOML_VALUES)
    return doc


def n_cases(doc: dict) -> int:
    """How many cases the sweep would run, as far as its shape tells (a large product is skipped)."""
    n = 1
    for table in ("grid", "zip"):
        for values in (doc.get(table) if isinstance(doc.get(table), dict) else {}).values():
            n *= len(values) if isinstance(values, list) and table == "grid" else 1
    zipped = doc.get("zip") if isinstance(doc.get("zip"), dict) else {}
    n *= max([len(v) for v in zipped.values() if isinstance(v, list)] or [1])
    rnd = doc.get("random") if isinstance(doc.get("random"), dict) else {}
    n *= rnd.get("n", 1) if isinstance(rnd.get("n"), int) and not isinstance(rnd.get("n"), bool) else 1
    return n


@hostile(60)
@given(doc=st.one_of(sweep_docs(), near_valid_sweeps()),
       workers=st.sampled_from([None, "0", "-1", "1", "2", "abc", "1.5", "", "1e9"]))
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": [300, 400]}}, workers="1")   # a valid sweep
@example(doc={"scenario": "short.toml", "grid": {"no.such.key": [1]}}, workers=None)           # bad key
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": []}}, workers=None)          # empty list
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": 300}}, workers=None)         # not a list
@example(doc={"scenario": 5, "grid": {"platform.mass": [300]}}, workers=None)                  # wrong type
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": [300]}}, workers="0")
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": [300]}}, workers="-1")
# regressions: each was a traceback, most of them after the cases had run into DIR
@example(doc={"scenario": "short.toml", "grid": 5}, workers=None)
@example(doc={"scenario": "short.toml", "zip": [1]}, workers=None)
@example(doc={"scenario": "short.toml", "random": 5}, workers=None)
@example(doc={"scenario": "short.toml", "random": {"n": 1, "seed": 1, "params": 5}}, workers=None)
@example(doc={"scenario": "short.toml", "random": {"n": 1, "seed": 1}}, workers=None)         # nothing swept
@example(doc={"scenario": "short.toml", "random": {"n": 1, "seed": -1, "params": {"platform.mass": {
    "uniform": [300, 400]}}}}, workers=None)
@example(doc={"scenario": "short.toml", "random": {"n": 1, "seed": 1, "params": {"platform.mass": {
    "uniform": [300]}}}}, workers=None)
@example(doc={"scenario": "short.toml", "random": {"n": 1, "seed": 1, "params": {"platform.mass": {
    "normal": [300, -1]}}}}, workers=None)
@example(doc={"scenario": "short.toml", "random": {"n": 1, "seed": 1, "params": {"platform.mass": {
    "choice": []}}}}, workers=None)
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": [300]}, "plot": 5}, workers=None)
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": [300]}, "plot": {"figures": 5}}, workers=None)
@example(doc={"scenario": "short.toml", "grid": {"platform.mass": [300]}, "duration": "-1 s"}, workers=None)
def test_sweep_files(doc, workers, capfd, monkeypatch):
    assume(n_cases(doc) <= 4)
    monkeypatch.setattr(importlib.import_module("elisa_twin.analysis.sweep"), "make_executor",
                        lambda workers, cluster: (InProcessExecutor(), lambda abort=False: None))
    with sandbox() as folder:
        (folder / "short.toml").write_text(SHORT_SCENARIO)
        path = folder / "sweep.toml"
        path.write_bytes(toml_bytes(doc))
        before = tree(folder)
        out = folder / "out"
        argv = ["sweep", str(path), "--out", str(out), "--quiet"]
        if workers is not None:
            argv += ["--workers", workers]
        rc, _, err = cli(argv, capfd)
        if outcome(rc, err, folder, before, ok=(0, 1)):        # 1: some cases failed, each recorded
            assert (out / "sweep.parquet").is_file()
            for failed in (out / "cases").glob("*.error.txt"):
                assert "Traceback" not in failed.read_text(), failed.read_text()


# ---- random argv ----------------------------------------------------------------------------------------

SUBCOMMANDS = ["run", "list", "check", "diff", "sweep", "compare", "plot", "bench"]   # runway: see below
OPTIONS = ["--out", "--set", "--duration", "--no-rerun", "--quiet", "--rerun-only", "--workers", "--tolerances",
           "--signals", "--t", "--json", "--segment", "--plot", "--bogus", "-x", "--", "-", "--help", "iri"]
ARG_VALUES = ["0", "-1", "1", "nan", "inf", "1e308", "-1e308", "1e-300", "abc", "5 kg", "0.001", "", " ", "=",
              "a=b", "drum.diameter=2 kg", "tire.stiffness=1e308", "scenario.surface=lava", "sine-5kN-2Hz",
              "landing-dry-55", "baseline", "six-disks", "no-such", "missing.toml", "/", ".", "..", "0,1", "a,b",
              "1,0", SHIPPED_CSV, str(SINE), str(RIGS_DIR / "baseline.toml"), "x.png", "x.txt"]
#: options that would start a viewer, connect somewhere or render: never given, nor any abbreviation of them
NEVER = ("--rerun-spawn", "--rerun-connect", "--camera-frames", "--cluster")


def _safe(token: str) -> bool:
    name = token.split("=", 1)[0]
    return not (name.startswith("--") and len(name) > 2 and any(o.startswith(name) for o in NEVER))


TOKENS = st.one_of(st.sampled_from(OPTIONS), st.sampled_from(ARG_VALUES),
                   st.text(st.characters(blacklist_characters="\x00"), max_size=8)).filter(_safe)   # argv: no NUL


@hostile(120)
@given(command=st.one_of(st.sampled_from(SUBCOMMANDS), st.sampled_from(["", "--version", "-h", "nosuch"])),
       rest=st.lists(TOKENS, max_size=5))
@example(command="run", rest=["sine-5kN-2Hz", "--bogus"])            # an unknown option
@example(command="run", rest=["sine-5kN-2Hz", "--set"])              # a missing value
@example(command="run", rest=["sine-5kN-2Hz", "--duration", "abc"])  # a bad number
@example(command="sweep", rest=["x.toml", "--workers", "abc"])
@example(command="diff", rest=["baseline"])
@example(command="", rest=[])
@example(command="plot", rest=["no-such", "--t", "1,abc"])
@example(command="run", rest=["sine-5kN-2Hz", "--out", "."])        # was: the run's folder removed itself
@example(command="run", rest=["sine-5kN-2Hz", "--out", ""])
@example(command="runway", rest=[])
@example(command="runway", rest=["nosuch"])
def test_random_command_lines(command, rest, capfd):
    argv = ([command] if command else []) + rest
    if command in ("run", "bench"):                  # a valid run is cut short, its outputs in the sandbox
        argv += ["--duration", DURATION]
    if command == "run":
        argv += ["--no-rerun", "--quiet"] + ([] if "--out" in rest else ["--out", "out"])
    with sandbox() as folder:
        before = tree(folder)
        rc, _, err = cli(argv, capfd)
        outcome(rc, err, folder, before, lines=max(1, len(rest)) if command == "check" else 1)


# ---- runway iri and snapshot options; a profile too long to resample; a tiny --segment -----------------

@pytest.mark.parametrize("rest", [["--bogus"], ["--segment", "abc"], []], ids=["unknown", "bad-number", "missing"])
def test_runway_iri_bad_options_are_one_line(rest, capfd):
    with sandbox() as folder:
        before = tree(folder)
        rc, _, err = cli(["runway", "iri", *rest], capfd)
        refused_cleanly(rc, err, folder, before)


def test_snapshot_bad_options_are_one_line(capfd):
    with sandbox() as folder:
        before = tree(folder)
        rc, _, err = cli(["snapshot", "x.rrd", "--width", "abc"], capfd)
        refused_cleanly(rc, err, folder, before)


def test_iri_of_a_profile_too_long_to_resample(capfd):
    with sandbox() as folder:
        path = folder / "profile.csv"
        path.write_text("distance_m,elevation_m\n0,0\n1,0\n1e308,0\n")
        before = tree(folder)
        rc, _, err = cli(["runway", "iri", str(path)], capfd)
        refused_cleanly(rc, err, folder, before)


def test_iri_with_a_segment_too_small_for_the_profile(capfd):
    """--segment 1e-6 on a shipped runway used to loop ~3e8 times: refused in one line."""
    from elisa_twin.model.paths import DATA_DIR
    csv = DATA_DIR / "runways" / "synthetic-class-b-300m.csv"
    with sandbox() as folder:
        before = tree(folder)
        rc, _, err = cli(["runway", "iri", str(csv), "--segment", "1e-6"], capfd)
        refused_cleanly(rc, err, folder, before)


def test_margins_with_an_excitation_that_saturates_the_valve(capfd):
    """--amplitude 0.05 on the loaded leg saturates the valve at the platform mode (~6.7 Hz): one line
    naming the option, exit code 2, no output folder."""
    with sandbox() as folder:
        before = tree(folder)
        rc, _, err = cli(["analyze", "margins", "--amplitude", "0.05", "--no-check", "--workers", "1",
                          "--out", str(folder / "m")], capfd)
        refused_cleanly(rc, err, folder, before)
        assert "--amplitude" in err and "saturated" in err


def test_a_folder_named_like_a_shipped_scenario_does_not_hide_it(tmp_path, monkeypatch):
    """After `run sine-5kN-2Hz --out sine-5kN-2Hz`, the shipped name still resolves from that working
    directory (it failed "file not found"); a name with a separator or .toml stays a path."""
    from elisa_twin.errors import UserError
    from elisa_twin.model.paths import resolve_data_file
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sine-5kN-2Hz").mkdir()
    assert resolve_data_file("sine-5kN-2Hz", SCENARIOS_DIR, "scenario") == SCENARIOS_DIR / "sine-5kN-2Hz.toml"
    (tmp_path / "mine").mkdir()
    with pytest.raises(UserError, match="file not found"):
        resolve_data_file("mine", SCENARIOS_DIR, "scenario")        # no shipped 'mine': the folder is a path
    with pytest.raises(UserError, match="file not found"):
        resolve_data_file("./sine-5kN-2Hz", SCENARIOS_DIR, "scenario")
    (tmp_path / "my.toml").write_text("x = 1\n")
    assert resolve_data_file("my.toml", SCENARIOS_DIR, "scenario") == Path("my.toml")


OUT_COMMANDS = {
    "run": ["run", "sine-5kN-2Hz", "--duration", "0.2", "--no-rerun", "--out"],
    "plot": ["plot", "RUN", "--out"],
    "calibrate": ["calibrate", str(Path(__file__).resolve().parents[2] / "elisa_twin/data/calibrations/e-lisa-paper.toml"),
                  "--out"],
    "sweep": ["sweep", str(Path(__file__).resolve().parents[2] / "elisa_twin/data/sweeps/disks-x-mass.toml"), "--out"],
    "margins": ["analyze", "margins", "--out"],
    "closed-loop": ["analyze", "closed-loop", "--out"],
}


@pytest.mark.parametrize("name", OUT_COMMANDS)
def test_an_output_place_that_cannot_be_written_is_one_line_before_any_work(name, tmp_path, capfd):
    """--out under a regular file (as under a read-only or missing mount): exit 2, one line naming the path and
    --out, refused before the command simulates anything, nothing created."""
    (tmp_path / "afile").write_text("x")
    bad = tmp_path / "afile" / "sub" / ("p.png" if name == "plot" else "out")
    argv = [str(tmp_path / "run") if a == "RUN" else a for a in OUT_COMMANDS[name]] + [str(bad)]
    if name == "plot":
        assert main(["run", "sine-5kN-2Hz", "--duration", "0.2", "--no-rerun", "--quiet", "--out",
                     str(tmp_path / "run")]) == 0
        capfd.readouterr()
    assert main(argv) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "--out" in err and "cannot write there" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == (["afile", "run"] if name == "plot" else ["afile"])


def test_a_time_window_in_the_wrong_order_is_one_line(tmp_path, capfd):
    assert main(["run", "sine-5kN-2Hz", "--duration", "0.2", "--no-rerun", "--quiet", "--out", str(tmp_path / "r")]) == 0
    capfd.readouterr()
    assert main(["plot", str(tmp_path / "r"), "--t", "2,1", "--out", str(tmp_path / "p.png")]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "--t" in err and "T0 < T1" in err and not (tmp_path / "p.png").exists()
