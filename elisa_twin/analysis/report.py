"""The rows of `elisa-twin reproduce`'s report: tolerances, pass/fail, Markdown, JSON, the README table.

A `Row` is one number of the paper's results (docs/design.md §7, R1-R7) against the twin's: what it measures,
the paper's value, the twin's, the tolerance, the status and the shell command behind the twin's
number. Statuses:

- ``pass`` / ``fail``: a check row (a `Tolerance`) judged by `judge(value, tolerance)`; a value that
  could not be computed (None, NaN) fails;
- informational rows (``tolerance=None``) pass when their step completed and fail when it did not
  (R5: "pass = the run completes and stops"); their numbers are for reading, not judged;
- ``not run``: a row the ``--quick`` mode leaves out (its twin value says so); neither pass nor fail.

Tolerances are the issue's, never widened so that a row passes. `report_markdown`, `report_json` and
`results_table` render the rows, `readme_table` the short one; `replace_between_markers` puts it into README.md
between ``<!-- results:begin -->`` and ``<!-- results:end -->``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

PASS, FAIL, NOT_RUN = "pass", "fail", "not run"
STATUSES = (PASS, FAIL, NOT_RUN)
NOT_RUN_QUICK = "not run in --quick"
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


@dataclass(frozen=True)
class Tolerance:
    """An acceptance interval: lo <= v <= hi (either side open when None; `strict` makes both strict),
    on |v| when `absolute`. `text` is how the report states it."""
    lo: float | None = None
    hi: float | None = None
    strict: bool = False
    absolute: bool = False
    text: str = ""

    @classmethod
    def around(cls, centre: float, half_width: float, unit: str = "") -> "Tolerance":
        u = f" {unit}" if unit else ""
        return cls(centre - half_width, centre + half_width, text=f"{centre:g} ± {half_width:g}{u}")

    @classmethod
    def relative(cls, centre: float, fraction: float, unit: str = "") -> "Tolerance":
        u = f" {unit}" if unit else ""
        return cls(centre * (1 - fraction), centre * (1 + fraction),
                   text=f"{centre:g}{u} ± {fraction * 100:g} % ({centre * (1 - fraction):.4g}-{centre * (1 + fraction):.4g}{u})")

    @classmethod
    def below(cls, limit: float, unit: str = "") -> "Tolerance":
        return cls(None, limit, strict=True, text=f"< {limit:g}{' ' + unit if unit else ''}")

    @classmethod
    def at_most(cls, limit: float, unit: str = "", absolute: bool = False) -> "Tolerance":
        what = "|x| " if absolute else ""
        return cls(None, limit, absolute=absolute, text=f"{what}<= {limit:g}{' ' + unit if unit else ''}")

    def accepts(self, value: float | None) -> bool:
        if value is None or not isinstance(value, (int, float)) or math.isnan(value):
            return False
        v = abs(value) if self.absolute else float(value)
        if self.lo is not None and not (v > self.lo if self.strict else v >= self.lo):
            return False
        if self.hi is not None and not (v < self.hi if self.strict else v <= self.hi):
            return False
        return True


def judge(value: float | None, tolerance: Tolerance | None, *, completed: bool = True) -> str:
    """The status of a row: a check row passes when `tolerance` accepts `value`; an informational row
    (no tolerance) passes when its step `completed`."""
    if tolerance is None:
        return PASS if completed else FAIL
    return PASS if completed and tolerance.accepts(value) else FAIL


@dataclass
class Row:
    id: str                       # R1..R7
    what: str                     # what is measured, with the operating point / scenario
    paper: str                    # the paper's value as the paper states it
    twin: str                     # the twin's value, formatted
    tolerance: str                # the tolerance as text ("informational" for info rows)
    status: str                   # pass | fail | not run
    command: str                  # the shell command that reproduces the twin's number
    value: float | None = None    # the judged number (SI or the unit of `unit`)
    unit: str = ""
    why: str | None = None        # a one-line reason (failing row) or caveat (passing row) where the analysis gives one
    bounds: dict = field(default_factory=dict)   # {"lo", "hi", "strict", "absolute"} of a check row

    def as_dict(self) -> dict:
        d = asdict(self)
        if isinstance(d["value"], float) and not math.isfinite(d["value"]):
            d["value"] = None
        return d


def check_row(id: str, what: str, paper: str, value: float | None, tolerance: Tolerance, command: str, *,  # noqa: A002
              unit: str = "", twin: str | None = None, why: str | None = None, completed: bool = True) -> Row:
    """A judged row: status from `judge`; `why` is the reason of a fail or the caveat of a pass (contact lost,
    valve saturated, protections off): a passing row shows what it holds only under."""
    status = judge(value, tolerance, completed=completed)
    if twin is None:
        twin = "not computed" if value is None or (isinstance(value, float) and math.isnan(value)) else \
            f"{value:.4g}{' ' + unit if unit else ''}"
    return Row(id, what, paper, twin, tolerance.text, status, command, value, unit, why,
               {"lo": tolerance.lo, "hi": tolerance.hi, "strict": tolerance.strict, "absolute": tolerance.absolute})


def info_row(id: str, what: str, paper: str, twin: str, command: str, *, value: float | None = None,  # noqa: A002
             unit: str = "", completed: bool = True, why: str | None = None) -> Row:
    status = judge(value, None, completed=completed)
    return Row(id, what, paper, twin, "informational", status, command, value, unit, why)


def not_run_row(id: str, what: str, paper: str, tolerance: str, command: str) -> Row:  # noqa: A002
    return Row(id, what, paper, NOT_RUN_QUICK, tolerance, NOT_RUN, command)


def failed_rows(template: list[tuple[str, str, str, str]], command: str, error: str) -> list[Row]:
    """Rows of a step that raised: (id, what, paper, tolerance) each, failing with the error as `why`."""
    return [Row(i, w, p, "not computed (step failed)", t, FAIL, command, why=error) for i, w, p, t in template]


# ---- rendering ---------------------------------------------------------------------------------

def _cell(text) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def counts(rows: list[Row]) -> dict:
    return {s: sum(r.status == s for r in rows) for s in STATUSES}


def report_markdown(rows: list[Row], header: dict) -> str:
    """report.md: the header (date, commit, machine, run time, mode), the table, the reasons of the fails."""
    c = counts(rows)
    m = header.get("machine", {})
    lines = [
        "# E-LISA twin: the paper's results reproduced",
        "",
        f"- generated: {header.get('generated', '?')} by `{header.get('command', 'elisa-twin reproduce')}`",
        f"- mode: **{header.get('mode', '?')}**; rig `{header.get('rig', '?')}`; workers {header.get('workers', '?')}",
        f"- git commit: {header.get('git_commit') or 'not available'}",
        f"- machine: {m.get('cpu', '?')} ({m.get('cores', '?')} cores, {m.get('system', '?')} {m.get('arch', '?')}, "
        f"numba target {m.get('numba_target', '?')})",
        f"- total run time: {header.get('wall_time_s', float('nan')):.0f} s",
        f"- rows: {len(rows)}: {c[PASS]} pass, {c[FAIL]} fail, {c[NOT_RUN]} not run",
        "",
        "Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114. Tolerances as stated in the issue; "
        "informational rows pass when their step completes; each command reproduces its row's number "
        "(capability reads R2's closed_loop.json in this folder).",
        "",
        *([f"Set-up: {header['setup']}", ""] if header.get("setup") else []),
        "| id | what | paper | twin | tolerance | status | command |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        status = f"**{r.status.upper()}**" if r.status == FAIL else r.status
        lines.append(f"| {r.id} | {_cell(r.what)} | {_cell(r.paper)} | {_cell(r.twin)} | {_cell(r.tolerance)} | "
                     f"{status} | `{_cell(r.command)}` |")
    why = [r for r in rows if r.status == FAIL and r.why]
    if why:
        lines += ["", "## Why the failing rows fail (from the analyses' outputs)", ""]
        lines += [f"- {r.id} {_cell(r.what)}: {_cell(r.why)}" for r in why]
    caveats = [r for r in rows if r.status == PASS and r.why]
    if caveats:
        lines += ["", "## What the passing rows hold only under", ""]
        lines += [f"- {r.id} {_cell(r.what)}: {_cell(r.why)}" for r in caveats]
    steps = header.get("steps") or []
    if steps:
        lines += ["", "## Steps", "", "| step | wall time | result |", "|---|---|---|"]
        for s in steps:
            res = "ok" if s.get("ok") else ("not run in --quick" if s.get("skipped") else f"failed: {_cell(s.get('error', ''))}")
            lines.append(f"| {s['name']} | {s.get('wall_s', 0.0):.1f} s | {res} |")
    figs = header.get("figures") or []
    if figs:
        lines += ["", "## Figures", ""] + [f"- [{f}]({f})" for f in figs]
    return "\n".join(lines) + "\n"


def report_json(rows: list[Row], header: dict) -> dict:
    return {**header, "counts": counts(rows), "rows": [r.as_dict() for r in rows]}


#: the README's "result" column per id (docs/design.md §7)
RESULT_TITLES = {
    "R1": "open-loop force-loop margins",
    "R2": "closed-loop −3 dB bandwidth",
    "R3": "landing-gear leg first resonance",
    "R4": "capability envelope",
    "R5": "landing 6 t, 55 m/s, dry, E-brake",
    "R6": "5 mm / 10 m at 60 m/s",
    "R7": "+15 % / +30 % aircraft mass",
}


def results_table(rows: list[Row], header: dict | None = None, out_dir: str | None = None) -> str:
    """The README-style table (id, result, paper, twin (command)): one line per id, its rows joined
    (twin value, status, the tolerance of a failing row and its reason), then the distinct commands,
    the report's folder `out_dir` written as `DIR`."""
    import shlex

    def short(cmd: str) -> list[str]:
        if out_dir:
            for form in dict.fromkeys((shlex.quote(out_dir.rstrip("/")), out_dir.rstrip("/"))):
                cmd = cmd.replace(form + "/", "DIR/")
        return [c.strip() for c in cmd.split("&&") if c.strip()]

    lines = ["| id | result | paper | twin (command) |", "|---|---|---|---|"]
    ids = list(dict.fromkeys(r.id for r in rows))
    for i in ids:
        rs = [r for r in rows if r.id == i]
        paper = "; ".join(dict.fromkeys(_cell(r.paper) for r in rs if r.paper and r.paper != "-"))
        parts = []
        for r in rs:
            if r.status == FAIL:
                mark = f"**FAIL**, needs {_cell(r.tolerance)}" + (f"; {_cell(r.why)}" if r.why else "")
            else:
                mark = {PASS: "pass", NOT_RUN: "not run"}[r.status] + (", info" if r.tolerance == "informational" else "")
                if r.status == PASS and r.why:
                    mark += f"; caveat: {_cell(r.why)}"
            parts.append(f"{_cell(r.what)}: {_cell(r.twin)} ({mark})")
        cmds = "; ".join(f"`{_cell(c)}`" for c in dict.fromkeys(c for r in rs for c in short(r.command)))
        lines.append(f"| {i} | {RESULT_TITLES.get(i, '')} | {paper} | {'; '.join(parts)} ({cmds}) |")
    if header:
        lines += ["", f"Generated by `elisa-twin reproduce` ({header.get('mode', '?')} mode, {header.get('generated', '?')}, "
                      f"commit {(header.get('git_commit') or '?')[:12]}, {header.get('wall_time_s', float('nan')):.0f} s); "
                      "`DIR` is its output folder (report.md there has every row with its exact command)."]
    return "\n".join(lines) + "\n"


def _short(text: str, n: int) -> str:
    text = _cell(text)
    return text if len(text) <= n else text[: n - 1].rstrip() + "…"


def _id_summary(rs: list[Row]) -> tuple[str, str, str]:
    """One id's rows at a glance: (the first row's what and twin figure, rows passed of those judged, one
    short note: the first failing row with what it needs, else the first caveat of a passing row)."""
    judged = [r for r in rs if r.status != NOT_RUN]
    passed = sum(r.status == PASS for r in judged)
    fail = next((r for r in rs if r.status == FAIL), None)
    caveat = next((r for r in rs if r.status == PASS and r.why and r.tolerance != "informational"), None)
    if fail is not None:
        note = f"fails: {fail.what}: {fail.twin}, needs {fail.tolerance}"
    elif caveat is not None:
        note = f"caveat ({caveat.what}): {caveat.why}"
    else:
        note = "not run in --quick" if not judged else ""
    return rs[0].what + ": " + rs[0].twin, f"{passed}/{len(judged)}", note


def _header_line(header: dict) -> str:
    return (f"`elisa-twin reproduce` ({header.get('mode', '?')} mode, {header.get('generated', '?')}, commit "
            f"{(header.get('git_commit') or '?')[:12]}, {header.get('wall_time_s', float('nan')):.0f} s)")


def readme_table(rows: list[Row], header: dict | None = None) -> str:
    """The README's table, read at a glance: one line per id (result, the paper's first figure, then
    _id_summary). Every row in full is in report.md / results_table.md."""
    lines = ["| id | result | paper | twin | pass | note |", "|---|---|---|---|---|---|"]
    for i in dict.fromkeys(r.id for r in rows):
        rs = [r for r in rows if r.id == i]
        twin, passed, note = _id_summary(rs)
        lines.append(f"| {i} | {RESULT_TITLES.get(i, '')} | {_short(rs[0].paper, 40)} | "
                     f"{_short(twin, 70)} | {passed} | {_short(note, 150)} |")
    if header:
        lines += ["", _header_line(header) + ": report.md in its folder has every row with its tolerance, caveat "
                  "and command (results_table.md: the same per id)."]
    return "\n".join(lines) + "\n"


def comparison_table(rows_by_rig: dict[str, list[Row]], headers: dict[str, dict] | None = None) -> str:
    """Rigs side by side (reproduce with several --rig): one line per id, the paper's first figure, then
    per rig its rows passed and its note (_id_summary); each rig's report.md has its rows in full."""
    rigs = list(rows_by_rig)
    ids = list(dict.fromkeys(r.id for rows in rows_by_rig.values() for r in rows))
    lines = ["| id | result | paper | " + " | ".join(f"`{g}`: pass | `{g}`: note" for g in rigs) + " |",
             "|---|---|---|" + "---|---|" * len(rigs)]
    for i in ids:
        paper = next((r.paper for rows in rows_by_rig.values() for r in rows if r.id == i), "")
        cells = []
        for g in rigs:
            rs = [r for r in rows_by_rig[g] if r.id == i]
            if not rs:
                cells += ["-", "not in this rig's report"]
                continue
            _, passed, note = _id_summary(rs)
            cells += [passed, _short(note, 110)]
        lines.append(f"| {i} | {RESULT_TITLES.get(i, '')} | {_short(paper, 40)} | " + " | ".join(cells) + " |")
    setup = next((h.get("setup") for h in (headers or {}).values() if h.get("setup")), None)
    if setup:
        lines += ["", f"Set-up: {setup}"]
    if headers:
        lines += [""] + [f"- `{g}`: {_header_line(h)}, {sum(r.status == PASS for r in rows_by_rig[g])} pass / "
                         f"{sum(r.status == FAIL for r in rows_by_rig[g])} fail; its rows in full: `{g}/report.md`"
                         for g, h in headers.items()]
    return "\n".join(lines) + "\n"


def replace_between_markers(text: str, table: str, begin: str = BEGIN, end: str = END) -> str:
    """`text` with everything between the begin and end markers replaced by `table` (markers kept).
    ValueError when the markers are missing, repeated or out of order."""
    if text.count(begin) != 1 or text.count(end) != 1:
        raise ValueError(f"needs exactly one {begin} and one {end}")
    i, j = text.index(begin), text.index(end)
    if j < i:
        raise ValueError(f"{end} comes before {begin}")
    return text[: i + len(begin)] + "\n" + table.rstrip("\n") + "\n" + text[j:]
