"""The paper's results R1-R7 (docs/design.md §7) as report rows: what each row measures, the paper's number
and where it comes from, the tolerance (the issue's), and how the twin's number is taken from the
analyses' documents and the runs. Pure functions of those documents (no simulation here); the
orchestration is `reproduce.py`, the row type and pass/fail `report.py`.

Paper: De Martin, Jacazio, Sorli, "Simulation of Runway Irregularities in a Novel Test Rig for Fully
Electrical Landing Gear Systems", Aerospace 2022, 9, 114.

- R1 (Fig. 10): open-loop force-loop gain margin 25.6 dB and phase margin 82.7 deg; tolerance ±2 dB,
  ±5 deg. Twin: `analyze margins` (L = C z^-n G from a stepped sine at the valve input at 30 kN of
  load-cell force, 1 % valve amplitude, the leg on the stationary drum), margins by python-control;
  and, as a second row set, on the locked fixture at 0 kN with the rig `paper-eq1` (eq. (1) alone, gains
  tuned on the blocked load).
- R2 (Fig. 11): closed-loop -3 dB bandwidth 8.9 Hz at ±5 kN (±0.9 Hz), below 1 Hz at ±50 kN ("above
  40 kN"), peaks < 1 dB. Twin: `analyze closed-loop` sine tests, first harmonic of `load_cell_force`
  over `force_cmd`; on the leg at a 30 kN mean (the tire only pushes: the paper's "mean 0 kN" is
  impossible there) and, as a second row set, on the locked fixture at a mean of 0 kN (rig `paper-eq1`).
- R3 (§3.1): landing-gear leg first resonance ~2.25 Hz (±0.05 Hz). Twin: `analyze gear-response`,
  the mode of the linearised aircraft-on-gears model that dominates the main-leg force (22 m/s, lift on).
- R4 (Fig. 12-13): irregularities <= 6 mm reproduced at every speed up to 60 m/s down to a 10 m pitch
  (L_min(6 mm) <= 10 m), 20 mm only below 1.67 Hz, i.e. L_min(20 mm) = 35.9 m at 60 m/s (±10 %);
  "IRI > 2 mm/m reproducible" (informational). Twin: `analyze capability` on the R2 leg tests: F_cap(f)
  = the largest tested amplitude whose bandwidth reaches f, against the any-speed demand.
- R5 (Fig. 14-15): the 6 t, 55 m/s dry landing with the E-brake: descent, touchdown, brake engagement,
  anti-skid braking to standstill, EMA currents. The paper gives curves, no numbers: informational
  rows (pass = the run completes and reaches standstill). Twin: `run landing-dry-55`.
- R6 (Fig. 16-17): 5 mm / 10 m irregularities at 60 m/s, braking through the leg resonance near
  22 m/s: the HLA force follows the command with minimal delay. Tolerances (the issue's): gain of the
  load-cell force over the command within ±1 dB and phase lag <= 15 deg at 19-25 m/s drum tip speed,
  ±3 dB / <= 45 deg at 45-58 m/s (tracking.py: band-passed analytic signals, least-squares gain).
- R7 (Fig. 18, §3.4, conclusions): +15 % aircraft mass reproduces the irregularities "without significant
  loss": judged with R6's tolerances on the heavier run and the capability's L_min(6 mm), L_min(20 mm)
  within 15 % of the baseline mass's (R7_LMIN_FACTOR); +30 % (the conclusions' text, no figure) stays
  informational beside it. The heavier aircraft needs a heavier drum: inertia disks as `disks_for_mass`.
"""

from __future__ import annotations

import math

import numpy as np

from .report import Row, Tolerance, check_row, failed_rows, info_row, not_run_row

SOURCE = "De Martin et al. 2022"

# R1 -------------------------------------------------------------------------------------------------
R1_GM = Tolerance.around(25.6, 2.0, "dB")
R1_PM = Tolerance.around(82.7, 5.0, "deg")
# R2 -------------------------------------------------------------------------------------------------
R2_BW_5KN = Tolerance.around(8.9, 0.9, "Hz")
R2_BW_50KN = Tolerance.below(1.0, "Hz")
R2_PEAK = Tolerance.below(1.0, "dB")
#: the set-up R1 and R2 are judged on, and why; the other set-ups' rows are shown beside it, not judged
R12_FIXTURE = "spring"
R12_SETUP_WHY = (
    "R1/R2 are judged on the spring fixture (mean 0 kN, a plate on the leg's own stiffness, the leg parked): "
    "the paper's Figs. 10-11 are at a mean of 0 kN, which the loaded leg cannot give (the tire only pushes), and "
    "Fig. 11's fall of the bandwidth with the amplitude (8.9 Hz at ±5 kN, < 1 Hz above 40 kN) is the valve's "
    "flow limit on a compliant load (F f ≈ v_max k / 2π), which a blocked load never reaches (the locked "
    "fixture keeps ±50 kN at 2.7-4.4 Hz on both rigs) and the spring does (0.96 Hz). The leg's and the locked "
    "fixture's figures are shown beside, informational (docs/fixtures.md).")
# R3 -------------------------------------------------------------------------------------------------
R3_FREQ = Tolerance.around(2.25, 0.05, "Hz")
# R4 -------------------------------------------------------------------------------------------------
R4_SPEED = 60.0                                   # m/s
R4_LMIN_6MM = Tolerance.at_most(10.0, "m")
R4_LMIN_20MM = Tolerance.relative(35.9, 0.10, "m")
R4_IRI_PITCHES = (10.0, 35.9)                    # m, the paper's two envelope points
#: §3.3: "able to reproduce, in most instances, the effects of runways with IRI higher than 3.5 mm/m" (the
#: failed-pavement threshold): read on the sinusoids the envelope reproduces at pitches over Fig. 13's range
#: (informational: the paper's own envelope points fail that reading, 6 mm / 10 m is ~3 mm/m)
R4_IRI_FAILED = 3.5                              # mm/m
R4_IRI_SWEEP = tuple(float(x) for x in np.geomspace(5.0, 50.0, 10).round(2))   # m
# R6 -------------------------------------------------------------------------------------------------
R6_SCENARIO = "irregular-5mm-10m-60"
R6_WINDOWS = (                                    # (lo, hi) m/s, gain tolerance, lag tolerance
    ((19.0, 25.0), Tolerance.around(0.0, 1.0, "dB"), Tolerance.at_most(15.0, "deg", absolute=True)),
    ((45.0, 58.0), Tolerance.around(0.0, 3.0, "dB"), Tolerance.at_most(45.0, "deg", absolute=True)),
)
# R7 -------------------------------------------------------------------------------------------------
R7_MASS_FACTORS = (1.15, 1.30)


def beside(rows: list[Row], fixture: str) -> list[Row]:
    """An R1/R2 set-up that is not R12_FIXTURE: its check rows become informational (figures kept, the
    tolerance's verdict said in the twin column), so they are read beside the judged set-up's."""
    out = []
    for r in rows:
        if r.tolerance == "informational":
            out.append(r)
            continue
        verdict = "within" if r.status == "pass" else "outside"
        out.append(info_row(r.id, r.what, r.paper, f"{r.twin} ({verdict} {r.tolerance}; {fixture} set-up, not judged)",
                            r.command, value=r.value, unit=r.unit, completed=r.twin != "not computed", why=r.why))
    return out


def _fmt(v, spec: str = ".2f", unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return f"{v:{spec}}{' ' + unit if unit else ''}"


# ---- R1 ----------------------------------------------------------------------------------------------

def _rig_text(rig: str | None) -> str:
    return "" if rig in (None, "baseline") else f", rig {rig}"


def r1_label(fixture: str, rig: str | None = None) -> str:
    """The operating point of an R1 row set before it ran (the template's label)."""
    force = "30 kN" if fixture == "free" else "0 kN"
    return f"{force} load cell, {fixture} fixture, 1 % valve{_rig_text(rig)}"


def r1_template(label: str) -> list[tuple[str, str, str, str]]:
    return [("R1", f"gain margin ({label})", "25.6 dB (Fig. 10)", R1_GM.text),
            ("R1", f"phase margin ({label})", "82.7 deg (Fig. 10)", R1_PM.text)]


def rows_r1(doc: dict, command: str, *, quick: bool = False, rig: str | None = None) -> list[Row]:
    """Gain and phase margins of `analyze margins` (margins.json), at its operating point; in full mode
    also the closed-loop injection cross-check near the crossover (informational)."""
    op = doc.get("operating_point", {})
    where = (f"{op.get('force_n', float('nan')) / 1e3:g} kN load cell, {op.get('fixture', '?')} fixture, "
             f"{op.get('excitation', {}).get('valve_amplitude', float('nan')) * 100:g} % valve{_rig_text(rig)}")
    gm, pm = doc.get("gain_margin_db"), doc.get("phase_margin_deg")
    rows = [
        check_row("R1", f"gain margin ({where})", "25.6 dB (Fig. 10)", gm, R1_GM, command, unit="dB",
                  twin=f"{_fmt(gm, '.2f', 'dB')} at {_fmt(doc.get('phase_crossover_hz'), '.1f', 'Hz')}"),
        check_row("R1", f"phase margin ({where})", "82.7 deg (Fig. 10)", pm, R1_PM, command, unit="deg",
                  twin=f"{_fmt(pm, '.1f', 'deg')} at {_fmt(doc.get('gain_crossover_hz'), '.2f', 'Hz')}"),
    ]
    what = f"closed-loop injection check of L near the gain crossover ({where})"
    if "closed_loop_check" in doc:
        c = doc["closed_loop_check"]
        rows.append(info_row("R1", what, "-", f"max |dL| {c['max_abs_mag_diff_db']:.2f} dB, "
                             f"{c['max_abs_phase_diff_deg']:.1f} deg", command))
    elif quick:
        rows.append(not_run_row("R1", what, "-", "informational", command))
    return rows


#: valve amplitudes of R1's amplitude series on the leg (full mode; the 1 % margins are R1's own rows); 4 %
#: saturates the valve at the platform-on-leg mode (6.7 Hz) with the 150 N seal friction
R1_AMPLITUDES = (0.015, 0.02, 0.03)
R1_AMPLITUDE_WHAT = "margins against the valve amplitude (30 kN load cell, free fixture)"
R1_AMPLITUDE_TEMPLATE = [("R1", R1_AMPLITUDE_WHAT, "82.7 deg (Fig. 10, the paper's Simulink model)", "informational")]


def rows_r1_amplitudes(docs: list[dict], command: str) -> list[Row]:
    """The leg's margins at R1_AMPLITUDES beside the 1 % ones (docs: margins.json of each, 1 % first): the
    describing function of the HLA seals' Coulomb friction ([hydraulics.seal_friction]), which sticks under
    the small amplitudes, so the phase margin rises with the amplitude toward its friction-free value, and
    of the platform-on-leg mode's damping, which that friction provides at the small ones."""
    text = "; ".join(f"{d['operating_point']['excitation']['valve_amplitude'] * 100:g} %: "
                     f"{_fmt(d.get('gain_margin_db'), '.1f', 'dB')} / {_fmt(d.get('phase_margin_deg'), '.1f', 'deg')}"
                     f" at {_fmt(d.get('gain_crossover_hz'), '.2f', 'Hz')}" for d in docs)
    return [info_row("R1", R1_AMPLITUDE_WHAT, R1_AMPLITUDE_TEMPLATE[0][2],
                     text + " (GM / PM at the gain crossover frequency)", command)]


# ---- R2 ----------------------------------------------------------------------------------------------

def _amp(doc: dict, amplitude: float) -> dict | None:
    for s in doc.get("amplitudes", []):
        if abs(s["amplitude_n"] - amplitude) <= 1e-6 * amplitude:
            return s
    return None


def _bandwidth_text(s: dict | None, f_top: float) -> str:
    if s is None:
        return "not tested"
    if s["bandwidth_hz"] is None:
        return f"> {f_top:g} Hz (no -3 dB crossing)"
    return f"{s['bandwidth_hz']:.2f} Hz"


def _why_amplitude(s: dict | None, f_top: float) -> str | None:
    if s is None:
        return "amplitude not in the tested set"
    bits = []
    if s["bandwidth_hz"] is None:
        bits.append(f"the gain stays above -3 dB up to the top tested frequency {f_top:g} Hz")
    if s["peak_gain_db"] >= R2_PEAK.hi:
        bits.append(f"a resonant peak of {s['peak_gain_db']:+.1f} dB at {s['peak_freq_hz']:.2f} Hz")
    if s.get("valve_saturated"):
        bits.append("valve saturated")
    distorted = s.get("distorted_freqs_hz") or []
    if distorted:
        bits.append(f"no sine response (a limit cycle: the load cell's content off the fundamental above half the "
                    f"command's) at {min(distorted):.2g}-{max(distorted):.2g} Hz")
    if s.get("contact_lost"):
        freqs = s.get("contact_lost_freqs_hz") or []
        bits.append("the wheel left the drum" + (f" (at {min(freqs):.2g}-{max(freqs):.2g} Hz)" if freqs else ""))
    tripped = s.get("protection_tripped_freqs_hz") or []
    if tripped:
        bits.append(f"measured with the protections off (a monitor tripped at {min(tripped):.2g}-{max(tripped):.2g} Hz)")
    return "; ".join(bits) or None


def r2_template(label: str) -> list[tuple[str, str, str, str]]:
    return [("R2", f"-3 dB bandwidth at ±5 kN, {label}", "8.9 Hz (Fig. 11)", R2_BW_5KN.text),
            ("R2", f"-3 dB bandwidth at ±50 kN, {label}", "< 1 Hz above 40 kN (Fig. 11)", R2_BW_50KN.text),
            ("R2", f"largest closed-loop peak, {label}", "< 1 dB (Fig. 11)", R2_PEAK.text)]


def r2_label(doc_or_fixture, mean: float | None = None, rig: str | None = None) -> str:
    if isinstance(doc_or_fixture, dict):
        fixture, mean = doc_or_fixture.get("fixture", "free"), doc_or_fixture.get("mean_n", 0.0)
    else:
        fixture = doc_or_fixture
    where = "leg on the drum" if fixture == "free" else f"{fixture} fixture"
    return f"mean {mean / 1e3:g} kN, {where}{_rig_text(rig)}"


def rows_r2(doc: dict, command: str, *, quick: bool = False, rig: str | None = None) -> list[Row]:
    """Bandwidths at ±5 kN and ±50 kN and the largest peak of `analyze closed-loop` (closed_loop.json),
    with the mean force, fixture and rig stated; the other amplitudes' bandwidths as an informational row."""
    label = r2_label(doc, rig=rig)
    f_top = max(c["freq_hz"] for c in doc["cases"])
    a5, a50 = _amp(doc, 5e3), _amp(doc, 50e3)
    rows = [
        check_row("R2", f"-3 dB bandwidth at ±5 kN, {label}", "8.9 Hz (Fig. 11)",
                  None if a5 is None else a5["bandwidth_hz"], R2_BW_5KN, command, unit="Hz",
                  twin=_bandwidth_text(a5, f_top), why=_why_amplitude(a5, f_top)),
        check_row("R2", f"-3 dB bandwidth at ±50 kN, {label}", "< 1 Hz above 40 kN (Fig. 11)",
                  None if a50 is None else a50["bandwidth_hz"], R2_BW_50KN, command, unit="Hz",
                  twin=_bandwidth_text(a50, f_top), why=_why_amplitude(a50, f_top)),
    ]
    amps = doc.get("amplitudes", [])
    if amps:
        worst = max(amps, key=lambda s: s["peak_gain_db"])
        rows.append(check_row("R2", f"largest closed-loop peak, {label}", "< 1 dB (Fig. 11)", worst["peak_gain_db"],
                              R2_PEAK, command, unit="dB",
                              twin=f"{worst['peak_gain_db']:+.2f} dB at ±{worst['amplitude_n'] / 1e3:g} kN, "
                                   f"{worst['peak_freq_hz']:.2f} Hz",
                              why="peaks by amplitude: " + ", ".join(f"±{s['amplitude_n'] / 1e3:g} kN {s['peak_gain_db']:+.1f} dB"
                                                                     for s in amps)))
    others = [s for s in amps if s is not a5 and s is not a50]
    what = f"-3 dB bandwidth at the other amplitudes, {label}"
    if others:
        rows.append(info_row("R2", what, "decreasing with amplitude (Fig. 11)",
                             ", ".join(f"±{s['amplitude_n'] / 1e3:g} kN: {_bandwidth_text(s, f_top)}" for s in others),
                             command))
    elif quick:
        rows.append(not_run_row("R2", what, "decreasing with amplitude (Fig. 11)", "informational", command))
    return rows


# ---- R2 across the mean load (the loop good across the landing's loads) -------------

#: speeds [m/s] whose load-cell mean the loop is shown at, beside R2's 30 kN: at rest and at 60 m/s (lift)
LOAD_SPEEDS = (0.0, 60.0)
LOAD_AMPLITUDES = (5e3, 10e3)       # N, the small-signal amplitudes tested at each mean
LOAD_WHAT = "the loop across the mean load (free fixture; ±5 / ±10 kN bandwidth and peak, 1 % valve margins)"
LOAD_TEMPLATE = [("R2", LOAD_WHAT, "good across 5-45 kN (the landing's loads)", "informational")]


def run_load_cell_mean(rig, speed: float) -> float:
    """The load-cell mean [N] an aircraft-model run has at `speed` [m/s]: the static MLG strut force of eq. 2
    at that speed (lift unloads it) less the platform weight that `weight_compensation` takes off the
    command (loop.py)."""
    from ..command.aircraft import load_aircraft
    from ..command.generator import ForceCommandGenerator
    gen = ForceCommandGenerator(load_aircraft(), rig)
    return gen.static_leg_loads(float(speed)).f_mlg - rig.platform.mass * rig.simulation.gravity


def rows_loop_means(items: list[tuple[float, float | None, dict, dict]], command: str) -> list[Row]:
    """One informational row: per (mean [N], speed [m/s] it is the run's load at or None, closed_loop.json,
    margins.json) the ±5 / ±10 kN bandwidths and peaks and the margins."""
    parts = []
    for mean, speed, cl, mg in sorted(items, key=lambda it: it[0]):
        f_top = max(c["freq_hz"] for c in cl["cases"])
        amps = []
        for a in LOAD_AMPLITUDES:
            s = _amp(cl, a)
            if s is not None:
                amps.append(f"±{a / 1e3:g} kN {_bandwidth_text(s, f_top)}, peak {s['peak_gain_db']:+.1f} dB at "
                            f"{s['peak_freq_hz']:.2f} Hz" + (" (contact lost)" if s.get("contact_lost") else ""))
        where = ("R2's mean" if speed is None else "the irregular run's load cell at rest" if speed == 0
                 else f"the irregular run's load cell at {speed:g} m/s")
        parts.append(f"{mean / 1e3:.1f} kN ({where}): " + "; ".join(amps) +
                     f"; GM {_fmt(mg.get('gain_margin_db'), '.1f', 'dB')}, PM {_fmt(mg.get('phase_margin_deg'), '.1f', 'deg')}")
    return [info_row("R2", LOAD_WHAT, LOAD_TEMPLATE[0][2], " | ".join(parts), command)]


# ---- R3 ----------------------------------------------------------------------------------------------

R3_TEMPLATE = [("R3", "leg first resonance (linearised, 22 m/s, 6 mm)", "≈ 2.25 Hz (§3.1)", R3_FREQ.text)]


def rows_r3(doc: dict, command: str) -> list[Row]:
    """The leg resonance of `analyze gear-response` (gear_response.json): the linearised mode that
    dominates the main-leg force at the reference speed (lift on), c_eq at X0 = 6 mm."""
    f = doc.get("first_resonance_hz")
    speed = doc.get("reference_speed_mps", 22.0)
    x0 = doc.get("first_resonance_x0_m", 0.006)
    no_lift = doc.get("first_resonance_no_lift_hz")
    return [
        check_row("R3", f"leg first resonance (linearised, {speed:g} m/s, {x0 * 1e3:g} mm)", "≈ 2.25 Hz (§3.1)", f,
                  R3_FREQ, command, unit="Hz",
                  twin=f"{_fmt(f, '.3f', 'Hz')}, damping {_fmt(doc.get('first_resonance_damping_ratio'), '.2f')}",
                  why=None if no_lift is None else
                  f"the lift at {speed:g} m/s unloads the gear and softens its gas spring; without lift "
                  f"{no_lift:.3f} Hz"),
        info_row("R3", "leg resonance without lift (v -> 0)", "≈ 2.25 Hz (§3.1)", _fmt(no_lift, ".3f", "Hz"), command,
                 value=no_lift, unit="Hz"),
    ]


# ---- R4 ----------------------------------------------------------------------------------------------

R4_TEMPLATE = [("R4", "shortest pitch reproducing 6 mm at every speed up to 60 m/s", "10 m (Fig. 13)",
                R4_LMIN_6MM.text),
               ("R4", "shortest pitch reproducing 20 mm at every speed up to 60 m/s", "35.9 m, i.e. below 1.67 Hz (Fig. 13)",
                R4_LMIN_20MM.text),
               ("R4", "share of pitches whose reproduced sinusoid has IRI > 3.5 mm/m (failed pavement)",
                "in most instances (§3.3)", "informational")]


def r4_runs_template(deceleration: str) -> list[tuple[str, str, str, str]]:
    return [("R4", f"time-domain check of the envelope, {deceleration} (analyze envelope-runs)",
             "the envelope's prediction", "agrees with the envelope")]


def rows_r4_runs(doc: dict, command: str) -> list[Row]:
    """One row per envelope run (envelope_runs.py): the point, inside or outside the envelope it was judged
    against (the document's capability_demand), reproduced or not (-3 dB in every tested frequency window
    while decelerating from 60 m/s, braking or quasi-steady); pass = it agrees, untested = informational."""
    from .report import FAIL, PASS
    rows = []
    kind = doc.get("capability_demand", "envelope")
    envelope = "the envelope" if kind == "envelope" else f"the {kind}-demand envelope"
    for q in doc["points"]:
        where = ("inside " if q["inside_envelope"] else "outside ") + envelope
        sat = q.get("largest_window_saturation")
        if q["agrees"] is None:
            rows.append(info_row("R4", f"time domain, {doc.get('deceleration', 'braking')}: {q['x0_m'] * 1e3:g} mm / "
                                       f"{q['pitch_m']:.3g} m from 60 m/s ({where})",
                                 "the envelope's prediction", f"untested: no frequency window with "
                                 f"{doc.get('min_force_n', 500):g} N of command", f"{command} && {q['command']}"))
            continue
        twin = (f"{'reproduced' if q['reproduced'] else 'not reproduced'}: worst gain {q['worst_gain_db']:+.2f} dB, "
                f"largest lag {q['largest_lag_deg']:.0f} deg, valve saturated {q['valve_saturated_s']:.2f} s"
                + ("" if sat is None or not math.isfinite(sat) else f" (at most {sat * 100:.0f} % of a window)")
                + (", contact lost" if q["contact_lost"] else ""))
        rows.append(Row("R4", f"time domain, {doc.get('deceleration', 'braking')}: {q['x0_m'] * 1e3:g} mm / "
                              f"{q['pitch_m']:.3g} m from 60 m/s ({where})", f"{'reproduced' if q['inside_envelope'] else 'not reproduced'} (the envelope)",
                        twin, "agrees with the envelope", PASS if q["agrees"] else FAIL,
                        f"{command} && {q['command']}", value=q["worst_gain_db"], unit="dB",
                        why=None if q["agrees"] else "the envelope from the closed-loop tests and the run disagree"))
    return rows


def saturation_criterion(limit: float) -> str:
    return f"a test passing only with the valve saturated <= {limit * 100:g} % of its time"


#: the capability with the demand of each runway at its own speeds (capability.py, demand "pitch")
PITCH_CRITERION = "the demand at the speeds the runway is met at (lift, NLG delay; --demand pitch)"


def rows_r4_variant(doc: dict, command: str, criterion: str) -> list[Row]:
    """Informational: L_min(6 mm) and L_min(20 mm) of a capability variant (a saturation limit, the pitch
    demand; capability.py) beside the paper's -3 dB envelope."""
    rows = []
    for x0, paper in ((0.006, "10 m (Fig. 13, -3 dB, any speed)"), (0.020, "35.9 m (Fig. 13, -3 dB, any speed)")):
        lmin = min_pitch_for(doc, x0)
        rows.append(info_row("R4", f"shortest pitch reproducing {x0 * 1e3:g} mm at every speed up to 60 m/s, {criterion}",
                             paper, "not reproduced at any pitch" if lmin is None else f"{lmin:.1f} m", command,
                             value=lmin, unit="m"))
    return rows


def r4_variant_template(criterion: str) -> list[tuple[str, str, str, str]]:
    return [("R4", f"shortest pitch reproducing {x:g} mm at every speed up to 60 m/s, {criterion}", p, "informational")
            for x, p in ((6, "10 m (Fig. 13, -3 dB, any speed)"), (20, "35.9 m (Fig. 13, -3 dB, any speed)"))]


def min_pitch_for(doc: dict, x0: float) -> float | None:
    """L_min(X0) [m] from a capability document (capability.shortest_pitch); None: never."""
    from .capability import shortest_pitch
    v = shortest_pitch(doc, x0)
    return None if not math.isfinite(v) else float(v)


def reproducible_x0(doc: dict, pitch: float) -> float:
    """The largest X0 [m] reproduced at every speed up to the document's speed on a runway of `pitch` [m]
    (capability.largest_reproduced)."""
    from .capability import largest_reproduced
    return largest_reproduced(doc, pitch)


def sinusoid_profile(x0: float, pitch: float, length: float | None = None, dx: float = 0.05):
    """(distance [m], elevation [m]) of a sinusoidal runway X0 sin(2 pi x / L0), 20 pitches or 500 m."""
    length = max(500.0, 20.0 * pitch) if length is None else length
    x = np.arange(int(round(length / dx)) + 1) * dx
    return x, x0 * np.sin(2 * np.pi * x / pitch)


def sinusoid_iri(x0: float, pitch: float) -> float:
    """IRI [mm/m] (ASTM E1926 golden car, command/roughness.py) of the sinusoidal runway."""
    from ..command.roughness import iri
    x, z = sinusoid_profile(x0, pitch)
    return float(iri(x, z).iri)


def rows_r4(doc: dict, command: str, iri_command: str = "") -> list[Row]:
    """L_min(6 mm) and L_min(20 mm) at 60 m/s from `analyze capability` (capability.json), the largest
    X0 up to 6 Hz, and the IRI of the sinusoidal runways the twin reproduces at the paper's pitches."""
    l6, l20 = min_pitch_for(doc, 0.006), min_pitch_for(doc, 0.020)
    zero = doc.get("capability_zero_above_hz")
    smallest = min((t["amplitude_n"] for t in doc.get("tested", [])), default=float("nan"))
    v = doc["speed_mps"]
    zero_txt = (f"above {zero:.2f} Hz no tested amplitude (smallest ±{smallest / 1e3:g} kN) keeps -3 dB, so "
                f"F_cap = 0 there (R2)" if zero is not None else "")

    def why(lmin, f_paper):
        if lmin is None:
            return "X0_max is below it already at the lowest frequency; " + zero_txt
        side = "below" if v / lmin < f_paper else "above"
        return f"reproduced up to {v / lmin:.2f} Hz at {v:g} m/s, {side} the paper's {f_paper:.2f} Hz; " + zero_txt

    rows = [
        check_row("R4", "shortest pitch reproducing 6 mm at every speed up to 60 m/s", "10 m (Fig. 13)", l6,
                  R4_LMIN_6MM, command, unit="m", twin="not reproduced at any pitch" if l6 is None else f"{l6:.1f} m",
                  why=why(l6, v / 10.0)),
        check_row("R4", "shortest pitch reproducing 20 mm at every speed up to 60 m/s",
                  "35.9 m, i.e. below 1.67 Hz (Fig. 13)", l20, R4_LMIN_20MM, command, unit="m",
                  twin="not reproduced at any pitch" if l20 is None else f"{l20:.1f} m", why=why(l20, 1.67)),
        info_row("R4", "largest X0 reproduced at every frequency up to 6 Hz (10 m pitch at 60 m/s)",
                 "6 mm (Fig. 12)", f"{doc['x0_max_up_to_6hz_m'] * 1e3:.2f} mm; F_cap = 0 above "
                 f"{_fmt(zero, '.2f', 'Hz')}", command, value=doc["x0_max_up_to_6hz_m"], unit="m"),
    ]
    paper_iri = [sinusoid_iri(x, p) for x, p in ((0.006, 10.0), (0.020, 35.9))]
    twin = []
    for p in R4_IRI_PITCHES:
        x0 = reproducible_x0(doc, p)
        twin.append(f"{p:g} m pitch: X0 {x0 * 1e3:.1f} mm, IRI {sinusoid_iri(x0, p):.2f} mm/m")
    rows.append(info_row("R4", "IRI of the sinusoidal runways reproduced at every speed up to 60 m/s",
                         f"IRI > 2 mm/m reproducible (6 mm / 10 m: {paper_iri[0]:.2f} mm/m, 20 mm / 35.9 m: "
                         f"{paper_iri[1]:.2f} mm/m)", "; ".join(twin), iri_command or command))
    iris = [sinusoid_iri(reproducible_x0(doc, p), p) for p in R4_IRI_SWEEP]
    above = [p for p, v in zip(R4_IRI_SWEEP, iris) if v > R4_IRI_FAILED]
    share = len(above) / len(R4_IRI_SWEEP)
    rows.append(info_row(
        "R4", f"share of pitches {R4_IRI_SWEEP[0]:g}-{R4_IRI_SWEEP[-1]:g} m whose sinusoid reproduced at every speed up "
        f"to 60 m/s has IRI > {R4_IRI_FAILED:g} mm/m (failed pavement)",
        f"in most instances (§3.3); the paper's own envelope points read so: {paper_iri[0]:.2f} / {paper_iri[1]:.2f} mm/m",
        f"{len(above)}/{len(R4_IRI_SWEEP)} ({', '.join(f'{p:g}' for p in above) or 'none'} m); IRI "
        f"{min(iris):.2f}-{max(iris):.2f} mm/m", iri_command or command, value=share,
        why=None if share > 0.5 else "most pitches stay below 3.5 mm/m in this reading: at 60 m/s a pitch under "
        "10 m asks for more than 6 Hz, and a long pitch's sinusoid has a small IRI (the golden car filters it)"))
    return rows


# ---- R5 ----------------------------------------------------------------------------------------------

R5_TEMPLATE = [("R5", "landing-dry-55 runs to standstill and ascent", "Fig. 14-15", "informational")]


def brake_engagement_delay(run) -> float | None:
    """Seconds from the `braking` event to the first brake torque above 1 % of its peak."""
    ev = run.events
    if "braking" not in ev:
        return None
    t, torque = run["time"], run["brake_torque"]
    peak = float(np.max(torque))
    if peak <= 0:
        return None
    on = np.nonzero((t >= ev["braking"]) & (torque > 0.01 * peak))[0]
    return None if on.size == 0 else float(t[on[0]] - ev["braking"])


def _touchdown_row(s: dict, command: str) -> Row:
    """The touchdown's first second (outputs.touchdown_tracking): peaks, tracking, and the valve's
    saturation as the caveat where it happens."""
    td = s.get("touchdown")
    what = "touchdown: peak command vs load cell, tracking (first 1 s)"
    if not td:
        return info_row("R5", what, "Fig. 14 (curves)", "no touchdown", command, completed=False,
                        why="the run has no touchdown")
    sat = td.get("valve_saturated_s", 0.0)
    twin = (f"peaks {td['peak_force_cmd_n'] / 1e3:.1f} / {td['peak_load_cell_n'] / 1e3:.1f} kN, rms "
            f"{td['tracking_rms_n'] / 1e3:.2f} kN, max {td['tracking_max_abs_n'] / 1e3:.1f} kN, load-cell min "
            f"{td['min_load_cell_n'] / 1e3:.2f} kN")
    caveat = f"valve saturated {sat:.2f} s of it (flow limit)" if sat > 0 else None
    return info_row("R5", what, "Fig. 14 (curves)", twin, command, value=td["tracking_rms_n"], unit="N", why=caveat)


def rows_r5(run, command: str) -> list[Row]:
    """The landing's figures from the run's summary and signals (Fig. 14-15 show curves, no numbers)."""
    s = run.summary
    ev = run.events
    stopped = bool(s.get("reached_standstill")) and "done" in s.get("phases_reached", [])
    iq = max(float(np.max(np.abs(run[f"ema{k}_iq"]))) for k in range(1, 5)) if "ema1_iq" in run.signals.column_names \
        else None
    delay = brake_engagement_delay(run)
    rows = [
        info_row("R5", "landing-dry-55 runs to standstill and ascent", "Fig. 14-15",
                 f"phases {' > '.join(s.get('phases_reached', []))}; standstill at "
                 f"{_fmt(ev.get('standstill'), '.2f', 's')}" if stopped else
                 f"did not stop (phases {', '.join(s.get('phases_reached', []))})", command, completed=stopped,
                 why=None if stopped else "the run ended before standstill"),
        info_row("R5", "touchdown speed, wheel spin-up time", "55 m/s (Fig. 14)",
                 f"{_fmt(s.get('touchdown_tip_speed_m_s'), '.1f', 'm/s')}, spin-up "
                 f"{_fmt(s.get('wheel_spin_up_time_s'), '.3f', 's')}", command),
        info_row("R5", "standstill time (braking to standstill)", "Fig. 15 (curves)",
                 _fmt(s.get("stopping_time_s"), ".2f", "s"), command, value=s.get("stopping_time_s"), unit="s"),
        info_row("R5", "stopping distance", "Fig. 15 (curves)", _fmt(s.get("stopping_distance_m"), ".1f", "m"), command,
                 value=s.get("stopping_distance_m"), unit="m"),
        _touchdown_row(s, command),
        info_row("R5", "force tracking, load cell vs command (1 s after touchdown to standstill)", "Fig. 14 (curves)",
                 f"rms {_fmt((s.get('force_tracking_rms_n') or float('nan')) / 1e3, '.2f', 'kN')}, max "
                 f"{_fmt((s.get('force_tracking_max_abs_n') or float('nan')) / 1e3, '.2f', 'kN')}", command,
                 value=s.get("force_tracking_rms_n"), unit="N"),
        info_row("R5", "brake engagement delay, peak EMA current i_q", "Fig. 15 (curves)",
                 f"{_fmt(delay, '.3f', 's')} after the braking command; peak |i_q| {_fmt(iq, '.1f', 'A')}", command),
    ]
    return rows


# ---- R6 ----------------------------------------------------------------------------------------------

def r6_template() -> list[tuple[str, str, str, str]]:
    out = []
    for (lo, hi), tg, tl in R6_WINDOWS:
        out.append(("R6", f"load-cell force / command gain at {lo:g}-{hi:g} m/s", "follows the command (Fig. 16-17)", tg.text))
        out.append(("R6", f"load-cell force / command phase lag at {lo:g}-{hi:g} m/s",
                    "minimal delay near 22 m/s (Fig. 17)", tl.text))
    return out


def rows_r6(run, command_for, *, bandwidth_5kn_hz: float | None = None) -> list[Row]:
    """Gain and phase lag of `load_cell_force` over `force_cmd` (tracking.force_tracking_gain, 0.8-6 Hz)
    on irregular-5mm-10m-60 in the two drum-speed windows. `command_for(lo, hi)` gives the command."""
    rows = []
    for ((lo, hi), tg, tl), (_, w_gain, p_gain, _), (_, w_lag, p_lag, _) in zip(R6_WINDOWS, r6_template()[0::2],
                                                                                 r6_template()[1::2]):
        g = run.tracking(lo, hi)
        f_mid = 0.5 * (lo + hi) / 10.0
        why = None
        if bandwidth_5kn_hz is not None:
            why = (f"R2: the ±5 kN closed-loop -3 dB bandwidth on the leg is {bandwidth_5kn_hz:.2f} Hz, the 10 m "
                   f"pitch gives {lo / 10:.1f}-{hi / 10:.1f} Hz here")
        if g.samples == 0:
            why = f"the drum tip speed is never within {lo:g}-{hi:g} m/s while loaded"
        cmd = command_for(lo, hi)
        rows.append(check_row("R6", w_gain, p_gain, g.gain_db, tg, cmd, unit="dB",
                              twin=f"{_fmt(g.gain_db, '+.2f', 'dB')} ({g.samples / 1e3:.2f} s, ~{f_mid:.1f} Hz)", why=why))
        rows.append(check_row("R6", w_lag, p_lag, g.phase_lag_deg, tl, cmd, unit="deg",
                              twin=f"{_fmt(g.phase_lag_deg, '.1f', 'deg')}", why=why))
    return rows


# ---- R7 ----------------------------------------------------------------------------------------------

def disks_for_mass(rig, mass_factor: float) -> int:
    """Inertia disks for an aircraft `mass_factor` times heavier: the drum's equivalent mass
    (I_drum + g^2 N I_disk) / R^2 scaled by the factor from the rig's own (the baseline's 4 disks give
    3000 kg, half the 6 t aircraft per braked wheel), rounded to whole disks (0-12)."""
    d = rig.inertia_disks
    per_disk = d.gear_ratio ** 2 * d.inertia_each
    need = mass_factor * (rig.drum.inertia + per_disk * d.count)
    return int(min(12, max(0, round((need - rig.drum.inertia) / per_disk))))


def equivalent_mass(rig, count: int) -> float:
    d = rig.inertia_disks
    return (rig.drum.inertia + d.gear_ratio ** 2 * d.inertia_each * count) / (0.5 * rig.drum.diameter) ** 2


#: Fig. 18 ("without significant loss in performance", §3.4) read as: with +15 % mass the shortest pitch
#: reproducing 6 mm and 20 mm at most 15 % longer than the baseline mass's
R7_LMIN_FACTOR = 1.15
R7_JUDGED_FACTOR = 1.15            # the mass variant Fig. 18 shows; +30 % (§4's text, no figure) stays informational


def _r7_lmin_text(base: float | None) -> str:
    return "informational" if base is None else f"<= {R7_LMIN_FACTOR:g} x the baseline mass's {base:.1f} m"


def r7_template(factor: float) -> list[tuple[str, str, str, str]]:
    p = f"+{(factor - 1) * 100:.0f} %"
    judged = abs(factor - R7_JUDGED_FACTOR) < 1e-9
    rows = [("R7", f"{p} mass: tracking at {lo:g}-{hi:g} m/s", "still reproduced (Fig. 18)",
             tg.text if judged else "informational") for (lo, hi), tg, _ in R6_WINDOWS]
    rows.append(("R7", f"{p} mass: braking", "-", "informational"))
    if judged:
        rows += [("R7", f"{p} mass: capability L_min({a}) at 60 m/s", "without significant loss (Fig. 18)",
                  f"<= {R7_LMIN_FACTOR:g} x the baseline mass's") for a in ("6 mm", "20 mm")]
    else:
        rows.append(("R7", f"{p} mass: capability L_min(6 mm), L_min(20 mm) at 60 m/s", "still reproduced (§3.4)",
                     "informational"))
    return rows


#: R7 on the wet runway: the heavier aircraft's landing-wet-55, the wheel lock judged above this drum speed
R7_WET_SCENARIO = "landing-wet-55"
R7_WET_FACTOR = 1.15
R7_LOCK_SLIP = 0.95
R7_LOCK_SPEED = 10.0                              # m/s


def rows_r7_wet(factor: float, run, disks: int, command: str) -> list[Row]:
    """The heavier aircraft on the wet runway (R7 on the wet runway): the time the wheel is locked
    (slip > R7_LOCK_SLIP) while braking above R7_LOCK_SPEED, its largest slip and the stop; informational,
    a lock is reported as the rig's limit (the anti-skid is tuned at the baseline mass)."""
    from elisa_twin.control.sequencer import BRAKING
    t, slip, v, phase = (np.asarray(run[n]) for n in ("time", "slip", "drum_tip_speed", "phase"))
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    fast = (phase == BRAKING) & (v > R7_LOCK_SPEED)
    locked = float(np.sum(slip[fast] > R7_LOCK_SLIP)) * dt
    worst = float(np.max(slip[fast])) if fast.any() else float("nan")
    stop = run.summary.get("stopping_time_s")
    why = (f"the rig's limit at this mass: the anti-skid, tuned at the baseline mass, lets the wheel lock for "
           f"{locked:.2f} s above {R7_LOCK_SPEED:g} m/s") if locked > 0 else None
    return [info_row("R7", f"+{(factor - 1) * 100:.0f} % mass ({disks} disks) on the wet runway ({R7_WET_SCENARIO}): "
                     f"wheel locked (slip > {R7_LOCK_SLIP:g}) while braking above {R7_LOCK_SPEED:g} m/s",
                     "still reproduced (§3.4)", f"{locked:.2f} s, largest slip {worst:.2f}; stop in "
                     f"{_fmt(stop, '.2f', 's')}", command, value=locked, unit="s", why=why)]


def rows_r7(factor: float, run, base_run, cap: dict | None, base_cap: dict | None, disks: int, eq_mass: float,
            run_command_for, cap_command: str) -> list[Row]:
    """One mass variant beside the baseline: R6's tracking figures (with whether R6's tolerances would
    hold), braking, and the capability's L_min (the demand of the heavier aircraft against the same
    closed-loop capability)."""
    p = f"+{(factor - 1) * 100:.0f} %"
    judged = abs(factor - R7_JUDGED_FACTOR) < 1e-9
    rows = []
    for (lo, hi), tg, tl in R6_WINDOWS:
        g = run.tracking(lo, hi) if run is not None else None
        b = base_run.tracking(lo, hi) if base_run is not None else None
        ok = g is not None and tg.accepts(g.gain_db) and tl.accepts(g.phase_lag_deg)
        twin = "not computed" if g is None else (f"gain {_fmt(g.gain_db, '+.2f', 'dB')}, lag {_fmt(g.phase_lag_deg, '.1f', 'deg')}"
                                                 f"; R6 tolerances {'met' if ok else 'not met'}")
        if b is not None:
            twin += f" (baseline {_fmt(b.gain_db, '+.2f', 'dB')}, {_fmt(b.phase_lag_deg, '.1f', 'deg')})"
        what = f"{p} mass ({disks} disks): tracking at {lo:g}-{hi:g} m/s"
        if judged:             # Fig. 18: R6's tolerances on the heavier aircraft, gain judged, a lag beyond R6's fails it
            lag_ok = g is not None and tl.accepts(g.phase_lag_deg)
            rows.append(check_row("R7", what, "still reproduced (Fig. 18)", None if g is None else g.gain_db, tg,
                                  run_command_for(lo, hi), unit="dB", twin=twin, completed=lag_ok,
                                  why=None if lag_ok or g is None else f"lag {g.phase_lag_deg:.1f} deg beyond R6's {tl.text}"))
        else:
            rows.append(info_row("R7", what, "still reproduced (§3.4)", twin, run_command_for(lo, hi),
                                 completed=g is not None))
    s = run.summary if run is not None else {}
    stopped = bool(s.get("reached_standstill"))
    bs = base_run.summary if base_run is not None else {}
    rows.append(info_row(
        "R7", f"{p} mass ({disks} disks, {eq_mass:.0f} kg equivalent at the drum): braking", "-",
        f"standstill {'reached' if stopped else 'NOT reached'}: {_fmt(s.get('stopping_time_s'), '.1f', 's')}, "
        f"{_fmt(s.get('stopping_distance_m'), '.0f', 'm')} (baseline {_fmt(bs.get('stopping_time_s'), '.1f', 's')}, "
        f"{_fmt(bs.get('stopping_distance_m'), '.0f', 'm')})", run_command_for(None, None), completed=stopped,
        why=None if stopped else "the run ended before standstill"))
    if cap is not None:
        l6, l20 = min_pitch_for(cap, 0.006), min_pitch_for(cap, 0.020)
        b6, b20 = (min_pitch_for(base_cap, 0.006), min_pitch_for(base_cap, 0.020)) if base_cap is not None else (None, None)
        if judged and b6 is not None and b20 is not None:
            for label, mine, base in (("6 mm", l6, b6), ("20 mm", l20, b20)):
                tol = Tolerance(None, R7_LMIN_FACTOR * base, text=_r7_lmin_text(base))
                rows.append(check_row("R7", f"{p} mass: capability L_min({label}) at 60 m/s",
                                      "without significant loss (Fig. 18)", mine, tol, cap_command, unit="m",
                                      twin="never" if mine is None else f"{mine:.1f} m (baseline mass {base:.1f} m)",
                                      why=None if mine is None or mine <= R7_LMIN_FACTOR * base else
                                      f"{(mine / base - 1) * 100:+.0f} % on the baseline mass's pitch"))
        else:
            txt = f"{_fmt(l6, '.1f', 'm') if l6 else 'never'}, {_fmt(l20, '.1f', 'm') if l20 else 'never'}"
            if base_cap is not None:
                txt += f" (baseline {_fmt(b6, '.1f', 'm') if b6 else 'never'}, {_fmt(b20, '.1f', 'm') if b20 else 'never'})"
            rows.append(info_row("R7", f"{p} mass: capability L_min(6 mm), L_min(20 mm) at 60 m/s",
                                 "still reproduced (§3.4)", txt, cap_command))
    return rows


__all__ = ["beside", "R12_FIXTURE", "R12_SETUP_WHY", "rows_r7_wet", "R7_WET_SCENARIO", "R7_WET_FACTOR", "rows_r1", "rows_r2", "rows_r3", "rows_r4", "rows_r5", "rows_r6", "rows_r7", "r1_label",
           "r1_template", "r2_template",
           "R3_TEMPLATE", "R4_TEMPLATE", "r4_runs_template", "rows_r4_variant", "r4_variant_template", "saturation_criterion", "PITCH_CRITERION", "R5_TEMPLATE", "r6_template", "r7_template", "disks_for_mass",
           "equivalent_mass", "min_pitch_for", "sinusoid_profile", "sinusoid_iri", "failed_rows", "SOURCE"]
