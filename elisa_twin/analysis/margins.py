"""Open-loop frequency response of the HLA force loop and its stability margins (paper Fig. 10, R1).

Around a loaded operating point (the leg on the stationary drum at `force` N, in static
equilibrium, constant force set) sine tones are injected at the servovalve input (`hla.injection`),
one tone per run from the same equilibrium (a stepped sine: raised-cosine fade-in over the settling
periods, then the first harmonics fitted by least squares over whole periods). Two estimates of the
loop transfer L(e^jwT) come out of it:

- **open-loop composition** (`plant_frf` + `open_loop`): eq. (1) is bypassed (`hla.open_loop`:
  valve = u_hold + d, plus the compensations when they are on) and the twin — servovalve, chambers,
  by-pass, seal friction, MuJoCo mechanics, load cell and its A/D — gives the plant G = F_z / d. Then

      L = C(e^jwT) z^-n_d G,     C = K_0 [K_I T / (1 - z^-1) + K_P + K_D a (1 - z^-1) / (T (1 - (1 - a) z^-1))]

  with C the feedback part of eq. (1) as implemented (`frequency_response.force_controller_frf`; at a
  constant set the K_x term is zero) and n_d the RT computer's delay in periods;
- **closed-loop injection** (`loop_frf_closed`): the loop stays closed and the tone d is added
  after the delay, where eq. (1)'s delayed output u_f(k - n_d) enters the plant. The plant's input is
  w = u_f(k - n_d) + d (u_f recorded as `force_loop_cmd`, delayed by n_d periods in the fit), and
  L = -u_f(k - n_d) / w = D / W - 1. With Fig. 5's compensations on (`[compensation]`,
  control/compensation.py) they are part of the plant eq. (1) sees: the valve then gets w plus the
  compensation command, G = F_z / d is measured with them active, and L is eq. (1)'s loop around them.

The twin is nonlinear (seal and strut friction, the turbulent by-pass, the valve's flow law), so G
is a describing function at the valve amplitude of the test (`Excitation.amplitude`, 1 % of rated
by default, ~0.2-0.5 kN of force): a swept sine or a multisine mixes levels and frequencies and the
two estimates then disagree near crossover; stepped single tones at the same valve amplitude (the
closed-loop injection is sized for that) make them agree within 0.4 dB and 4 deg around the
crossover at the calibrated baseline (tests/analysis). Gain and phase margins come from python-control on the FRD
(`control.stability_margins`, spline-interpolated crossings).

The level (1 % of rated valve, `Excitation.amplitude`) and the operating point (30 kN, `DEFAULT_FORCE`)
are chosen for reasons measured in docs/analyses.md (the seal frictions' describing function sets the
phase margin at small levels; the single-rod option degenerates near 20 kN).

`analyze_margins(rig, out_dir, force)` writes margins.json (the margins beside the paper's 25.6 dB /
82.7 deg, the crossover frequencies, the operating point, the cross-check), open_loop.csv
(freq_hz, mag_db, phase_deg) and open_loop.png (Bode with the margins marked).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UserError
from elisa_twin.sim.loop import Twin
from elisa_twin.model.params import BENCH_FIXTURES, Rig
from elisa_twin.model.scenario import Scenario
from .frequency_response import (estimate_frf, first_harmonic, force_controller_frf, log_sweep, ramped_sine,
                                 tone_periods)

#: the paper's Fig. 10 (R1 of docs/design.md §7)
PAPER_GAIN_MARGIN_DB = 25.6
#: the operating point of the margin analysis [N] (module docstring)
DEFAULT_FORCE = 30e3
PAPER_PHASE_MARGIN_DEG = 82.7


def loaded_hla_force(rig: Rig, load_cell_force: float) -> float:
    """The HLA force of the static equilibrium in which the load cell reads `load_cell_force`: the
    load cell sits between rod and platform and also carries the rod's weight."""
    return load_cell_force - rig.hla.rod_mass * rig.simulation.gravity


def operating_point_scenario(force: float, duration: float, rig: Rig | None = None) -> Scenario:
    """The wheel on the stationary drum, constant force command `force` [N, load cell]; with `rig`
    the twin starts in the equilibrium where the load cell already reads it (no initial step)."""
    hla_force = force if rig is None else loaded_hla_force(rig, force)
    return Scenario.model_validate({
        "name": "force-loop-operating-point", "description": "loaded operating point for the force-loop analyses",
        "rig": "baseline" if rig is None else rig.name, "duration": duration, "surface": "dry_asphalt",
        "record_period": 1e-3 if rig is None else rig.simulation.controller_period,
        "end_when_done": False,
        "initial": {"gap": 0.01, "loaded_force": hla_force},
        "descent": {"velocity": 0.04, "touchdown_force": 300.0, "release_rate": 0.5, "release_depth": 0.5},
        "force_command": [{"kind": "constant", "value": force}],
    })


def plant_response(rig: Rig, force: float = 20e3, amplitude: float = 0.01, f_lo: float = 0.3,
                   f_hi: float = 200.0, sweep_time: float = 30.0, n_freq: int = 80):
    """(freqs [Hz], G [N per unit valve command], result) from an open-loop swept sine at the valve.

    Quick look only: below a few hertz a log sweep gives few cycles per band and the strut friction
    biases the estimate (phase off by 5-10 deg at 1 Hz); the margins use `plant_frf`."""
    settle = 0.5
    sc = operating_point_scenario(force, settle + sweep_time)
    sc = sc.model_copy(update={"record_period": rig.simulation.controller_period})
    twin = Twin(rig, sc)
    hla = twin.hla
    hla.open_loop = True
    hla.injection = lambda t: float(log_sweep(t - settle, f_lo, f_hi, sweep_time, amplitude)) if t >= settle else 0.0
    result = twin.run(progress=False)
    s = result.signals
    sel = s["time"] >= settle
    freqs = np.geomspace(f_lo * 1.2, min(f_hi, 0.45 / rig.simulation.controller_period), n_freq)
    G = estimate_frf(s["valve_cmd"][sel], s["load_cell_meas"][sel], rig.simulation.controller_period, freqs)
    return freqs, G, result


# ---------------------------------------------------------------------------------------------------
# stepped-sine measurements at the operating point

@dataclass(frozen=True)
class Excitation:
    """The valve-input stepped sine of the margin analyses.

    `amplitude` is the valve-command amplitude [fraction of rated] of each tone, the same in the open
    and in the closed loop (there the injection is scaled by |1 + L| so the valve sees it): the twin
    is nonlinear (seal and strut friction, flow law), so its FRD is a describing function at this
    level, and the two estimates of L agree only at equal valve amplitudes. 1 % gives ~450 N of load
    -cell force at 1 Hz, far from any flow limit; on the loaded leg the piston then moves ~0.5 mm
    (~3 mm/s, below the seals' 10 mm/s Stribeck velocity, against their 150 N Coulomb / 225 N break-away
    force), so the seal friction's describing function is part of what 1 % measures: measured on the
    leg at 30 kN, PM 78.9 / 82.2 / 83.9 / 85.5 deg at 1 / 1.5 / 2 / 3 %, and GM 26.0 dB at 1 % at the
    platform-on-leg mode (7.5 Hz), whose phase dips through -180 deg only at that level (1.5-3 %:
    45.5-46.5 dB at the oil column, ~45 Hz); 4 % saturates the valve at the platform mode (~6.7 Hz).
    With the former 400 N seals: PM 65.8 / 73.4 / 76.9 / 79.9 / 81.4 deg, GM 38.3-40.5 dB at 1-4 %. 1 %
    stays the default: the smallest margins, the stability statement on the safe side (`reproduce`
    reports the series)."""
    amplitude: float = 0.01
    f_lo: float = 0.4           # Hz
    f_hi: float = 150.0         # Hz: above the oil-column resonance and the phase crossover
    per_decade: int = 8
    settle_periods: int = 1     # raised-cosine fade-in over these periods (open loop), then
    settle_periods_closed: int = 3  # closed loop: the strut's friction-held creep settles over ~3 s near 1 Hz
    settle_min: float = 0.25    # s, at least this long
    periods: int = 2            # analysed whole periods
    measure_min: float = 0.2    # s, at least this long

    def freqs(self) -> np.ndarray:
        n = int(round(self.per_decade * math.log10(self.f_hi / self.f_lo))) + 1
        return np.geomspace(self.f_lo, self.f_hi, n)

    def as_dict(self) -> dict:
        return {"kind": "stepped sine at the valve input, one tone per run from the loaded equilibrium",
                "valve_amplitude": self.amplitude, "f_lo_hz": self.f_lo, "f_hi_hz": self.f_hi,
                "per_decade": self.per_decade, "settle_periods": self.settle_periods,
                "settle_periods_closed": self.settle_periods_closed, "settle_min_s": self.settle_min,
                "periods": self.periods, "measure_min_s": self.measure_min}


@dataclass
class Measurement:
    freqs: np.ndarray           # Hz
    H: np.ndarray               # complex FRF (G, or L for the closed loop)
    valve_amplitude: np.ndarray # first-harmonic amplitude of the plant input w per tone (= the valve's,
                                # compensations off)
    operating_point: dict
    contact_lost: bool


def _tone_worker(rig: Rig, force: float, closed: bool, tones: list, exc: Excitation) -> list:
    """Run tones (index, f, injection amplitude) on one twin; returns (index, D, W, F_z, contact_lost, op),
    W the first harmonic of the plant's input: the injection (open loop) or eq. (1)'s delayed output plus
    the injection (closed loop). With the compensations off W is the valve command's harmonic."""
    T = rig.simulation.controller_period
    n_d = int(round(rig.rt_computer.transport_delay / T))
    sc = operating_point_scenario(force, 1.0, rig)
    twin = Twin(rig, sc)
    hla = twin.hla
    hla.open_loop = not closed
    out = []
    settle = exc.settle_periods_closed if closed else exc.settle_periods
    for index, f, amp in tones:
        n_s, n_m = tone_periods(f, settle, exc.settle_min, exc.periods, exc.measure_min)
        ramp = n_s / f
        hla.injection = lambda t, f=f, amp=amp, ramp=ramp: ramped_sine(t, f, amp, ramp)
        result = twin.run(duration=(n_s + n_m) / f, progress=False)
        s = result.signals
        t = s["time"]
        t0, t1 = n_s / f, (n_s + n_m) / f - T
        d = np.array([ramped_sine(x, f, amp, ramp) for x in t])
        D = first_harmonic(t, d, f, t0, t1)
        Y = first_harmonic(t, s["load_cell_meas"], f, t0, t1)
        E = first_harmonic(t, s["force_loop_cmd"], f, t0, t1) * np.exp(-2j * np.pi * f * T * n_d)
        if np.max(np.abs(s["valve_cmd"])) >= 1.0:
            raise UserError(f"the valve command saturated at {f:g} Hz with a valve amplitude of {exc.amplitude:g}: "
                            "lower the excitation", key="--amplitude")
        op = {k: float(s[k][0]) for k in ("p1", "p2", "valve_cmd", "load_cell_meas", "tire_force", "shock_stroke")}
        # W: what enters the plant eq. (1) sees, its delayed output plus the injection (electrohydraulic_hla)
        W = D if not closed else E + D
        out.append((index, D, W, Y, bool(np.min(s["tire_force"]) <= 0.0), op))
    return out


def _run_tones(rig: Rig, force: float, closed: bool, freqs: np.ndarray, amps: np.ndarray, exc: Excitation,
               workers: int) -> list:
    tones = [(i, float(f), float(a)) for i, (f, a) in enumerate(zip(freqs, amps))]
    if workers <= 1 or len(tones) < 2:
        res = _tone_worker(rig, force, closed, tones, exc)
    else:
        from elisa_twin.analysis.sweep import process_pool
        # balance by simulated time: deal the tones out longest first
        cost = [sum(tone_periods(f, exc.settle_periods, exc.settle_min, exc.periods, exc.measure_min)) / f
                for _, f, _ in tones]
        chunks: list[list] = [[] for _ in range(workers)]
        load = [0.0] * workers
        for k in np.argsort(cost)[::-1]:
            j = int(np.argmin(load))
            chunks[j].append(tones[k])
            load[j] += cost[k]
        with process_pool(workers) as ex:
            futs = [ex.submit(_tone_worker, rig, force, closed, c, exc) for c in chunks if c]
            res = [r for fu in futs for r in fu.result()]
    return sorted(res, key=lambda r: r[0])


def _operating_point(rig: Rig, force: float, op: dict, exc: Excitation, closed: bool) -> dict:
    return {"force_n": float(force), "fixture": rig.platform.fixture, "bypass_diameter_m": rig.hydraulics.bypass.diameter,
            "supply_pressure_pa": rig.hydraulics.supply_pressure, "oil_temperature_k": rig.hydraulics.oil_temperature,
            "hla_force_n": loaded_hla_force(rig, force), "p1_pa": op["p1"], "p2_pa": op["p2"], "u_hold": op["valve_cmd"], "load_cell_n": op["load_cell_meas"],
            "tire_force_n": op["tire_force"], "shock_stroke_m": op["shock_stroke"],
            "loop": "closed" if closed else "open", "excitation": exc.as_dict()}


def plant_frf(rig: Rig, force: float = DEFAULT_FORCE, exc: Excitation = Excitation(), freqs=None,
              workers: int = 1) -> Measurement:
    """The plant G = F_z / d [N per unit valve command], eq. (1) bypassed, one tone at a time."""
    freqs = exc.freqs() if freqs is None else np.asarray(freqs, float)
    res = _run_tones(rig, force, False, freqs, np.full(freqs.size, exc.amplitude), exc, workers)
    G = np.array([Y / U for _, D, U, Y, _, _ in res])
    return Measurement(freqs, G, np.array([abs(U) for _, D, U, Y, _, _ in res]),
                       _operating_point(rig, force, res[0][5], exc, False), any(r[4] for r in res))


def loop_frf_closed(rig: Rig, force: float = DEFAULT_FORCE, exc: Excitation = Excitation(), freqs=None,
                    L_guess=None, workers: int = 1, iterations: int = 2) -> Measurement:
    """L measured on the closed loop: L = -u_f(k - n_d) / w = D / W - 1 (module docstring).

    The injection is sized so that the valve amplitude is `exc.amplitude`, as in the open-loop
    measurement: first |1 + L_guess| times it (`L_guess` per frequency, e.g. the open-loop
    composition), then `iterations - 1` corrections by the measured valve amplitude. The describing
    function of the plant changes steeply with the level (at 30 kN the phase of G at 1 Hz moves by
    ~40 deg between 0.5 % and 2 % of valve), so a 5 % level mismatch alone shifts L by a few degrees."""
    freqs = exc.freqs() if freqs is None else np.asarray(freqs, float)
    amps = exc.amplitude * (np.ones(freqs.size) if L_guess is None else np.abs(1.0 + np.asarray(L_guess)))
    for _ in range(max(1, iterations)):
        res = _run_tones(rig, force, True, freqs, amps, exc, workers)
        U = np.array([abs(r[2]) for r in res])
        amps = amps * exc.amplitude / U
    L = np.array([D / U - 1.0 for _, D, U, Y, _, _ in res])
    return Measurement(freqs, L, np.array([abs(U) for _, D, U, Y, _, _ in res]),
                       _operating_point(rig, force, res[0][5], exc, True), any(r[4] for r in res))


# ---------------------------------------------------------------------------------------------------
# composition and margins

def controller_delay_frf(rig: Rig, freqs: np.ndarray, gains=None) -> np.ndarray:
    """C(e^jwT) z^-n_d: the feedback part of eq. (1) and the RT computer's delay."""
    from ..actuation.electrohydraulic_hla import force_loop_gains
    T = rig.simulation.controller_period
    n_d = int(round(rig.rt_computer.transport_delay / T))
    C = force_controller_frf(force_loop_gains(rig) if gains is None else gains, T, freqs)
    return C * np.exp(-2j * np.pi * np.asarray(freqs) * T * n_d)


def open_loop(rig: Rig, freqs: np.ndarray, G: np.ndarray, gains=None) -> np.ndarray:
    return controller_delay_frf(rig, freqs, gains) * G


def margins(freqs: np.ndarray, L: np.ndarray) -> dict:
    import warnings

    import control as ct
    w = 2 * np.pi * np.asarray(freqs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # python-control warns on FRDs with few points
        sys = ct.frd(L, w, name="L")
        gm, pm, _, w_pc, w_gc, _ = ct.stability_margins(sys)
    ok = lambda x: x is not None and np.isfinite(x)  # noqa: E731
    return {"gain_margin_db": float(20 * np.log10(gm)) if ok(gm) else None,
            "phase_margin_deg": float(pm) if ok(pm) else None,
            "phase_crossover_hz": float(w_pc / (2 * np.pi)) if ok(w_pc) else None,
            "gain_crossover_hz": float(w_gc / (2 * np.pi)) if ok(w_gc) else None}


def interpolate_frf(freqs: np.ndarray, H: np.ndarray, f: float) -> complex:
    """H at f by linear interpolation of log-magnitude and unwrapped phase over log-frequency."""
    lf = np.log(freqs)
    mag = np.interp(np.log(f), lf, np.log(np.abs(H)))
    ph = np.interp(np.log(f), lf, np.unwrap(np.angle(H)))
    return complex(np.exp(mag) * np.exp(1j * ph))


def gain_crossover(freqs: np.ndarray, L: np.ndarray) -> tuple[float | None, float | None]:
    """(f_gc [Hz], phase margin [deg]) at the first |L| = 1 crossing, log-linear interpolation."""
    mag = np.log(np.abs(L))
    ph = np.degrees(np.unwrap(np.angle(L)))
    for i in range(mag.size - 1):
        if mag[i] >= 0 > mag[i + 1]:
            x = mag[i] / (mag[i] - mag[i + 1])
            f = float(np.exp(np.log(freqs[i]) + x * (np.log(freqs[i + 1]) - np.log(freqs[i]))))
            p = ph[i] + x * (ph[i + 1] - ph[i])
            return f, float(180.0 + p - 360.0 * np.round((p + 180.0) / 360.0 - 0.5))
    return None, None


def compare_near_crossover(freqs: np.ndarray, L_open: np.ndarray, L_closed: np.ndarray) -> dict:
    """Largest magnitude [dB] and phase [deg] differences of the two estimates at the same frequencies."""
    dmag = 20 * np.log10(np.abs(L_closed) / np.abs(L_open))
    dph = np.degrees(np.angle(L_closed / L_open))
    return {"freqs_hz": [float(x) for x in freqs], "mag_diff_db": [float(x) for x in dmag],
            "phase_diff_deg": [float(x) for x in dph],
            "max_abs_mag_diff_db": float(np.max(np.abs(dmag))), "max_abs_phase_diff_deg": float(np.max(np.abs(dph)))}


def crossover_band(freqs: np.ndarray, f_gc: float, band: float = 1.6, min_points: int = 3) -> np.ndarray:
    """Indices of the grid frequencies within f_gc / band .. f_gc * band (at least the nearest min_points)."""
    sel = np.nonzero((freqs >= f_gc / band) & (freqs <= f_gc * band))[0]
    if sel.size < min_points:
        sel = np.sort(np.argsort(np.abs(np.log(freqs / f_gc)))[:min_points])
    return sel


def _phase_deg(H: np.ndarray) -> np.ndarray:
    ph = np.degrees(np.unwrap(np.angle(H)))
    return ph - 360.0 * np.round(ph[0] / 360.0)      # low-frequency phase in (-180, 180]


def plot_open_loop(path: Path, freqs, L, m: dict, closed: tuple | None = None, title: str = "") -> None:
    import matplotlib.pyplot as plt
    fig = open_loop_figure(freqs, L, m, closed, title)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def open_loop_figure(freqs, L, m: dict, closed: tuple | None = None, title: str = ""):
    """Bode plot of L with the margins marked (Fig. 10 analogue), a matplotlib Figure."""
    import matplotlib.pyplot as plt
    mag = 20 * np.log10(np.abs(L))
    ph = _phase_deg(L)
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 7))
    a1.semilogx(freqs, mag, "C0.-", label="L = C z^-n G (open-loop composition)")
    a2.semilogx(freqs, ph, "C0.-")
    if closed is not None:
        fc, Lc = closed
        a1.semilogx(fc, 20 * np.log10(np.abs(Lc)), "C1x", label="L from closed-loop injection")
        a2.semilogx(fc, _phase_deg(Lc), "C1x")
    a1.axhline(0, color="k", lw=0.8)
    a2.axhline(-180, color="k", lw=0.8)
    if m.get("phase_crossover_hz") and m.get("gain_margin_db") is not None:
        f = m["phase_crossover_hz"]
        a1.vlines(f, -m["gain_margin_db"], 0, color="C3", lw=2)
        a1.annotate(f"GM {m['gain_margin_db']:.1f} dB at {f:.1f} Hz (paper {PAPER_GAIN_MARGIN_DB} dB)",
                    (f, -m["gain_margin_db"] / 2), xytext=(-5, 0), textcoords="offset points", color="C3",
                    ha="right")
        a2.axvline(f, color="C3", ls=":", lw=0.8)
    if m.get("gain_crossover_hz") and m.get("phase_margin_deg") is not None:
        f = m["gain_crossover_hz"]
        a2.vlines(f, -180, -180 + m["phase_margin_deg"], color="C2", lw=2)
        a2.annotate(f"PM {m['phase_margin_deg']:.1f} deg at {f:.2f} Hz (paper {PAPER_PHASE_MARGIN_DEG} deg)",
                    (f, -180 + m["phase_margin_deg"] / 2), xytext=(5, 0), textcoords="offset points", color="C2")
        a1.axvline(f, color="C2", ls=":", lw=0.8)
    a1.set_ylabel("|L| [dB]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    a1.grid(True, which="both", alpha=0.3)
    a2.grid(True, which="both", alpha=0.3)
    a1.legend(loc="lower left", fontsize=8)
    a1.set_title(title or "Force-loop open-loop response (paper Fig. 10)")
    fig.tight_layout()
    return fig


def _gains_dict(rig: Rig) -> dict:
    return {k: float(v) for k, v in rig.force_loop.model_dump().items()}


def analyze_margins(rig: Rig, out_dir, force: float = DEFAULT_FORCE, exc: Excitation = Excitation(),
                    check: bool = True, workers: int = 2) -> dict:
    """Measure G, compose L, compute the margins; with `check`, measure L on the closed loop at the grid
    frequencies around the gain crossover too (same valve amplitude).

    Writes margins.json, open_loop.csv and open_loop.png into out_dir; returns the JSON document."""
    from ..errors import UserError
    locked = rig.platform.fixture in BENCH_FIXTURES      # the leg off the load path, the wheel clear
    if not (math.isfinite(force) and (force > 0 or locked)):
        raise UserError(f"must be a positive force in N on the loaded leg, got {force!r}", key="--force")
    out = Path(out_dir)
    meas = plant_frf(rig, force, exc, workers=workers)
    if meas.contact_lost and not locked:           # on the locked fixture the wheel is clear of the drum
        raise UserError(f"the wheel lost contact with the drum at {force:g} N during the measurement", key="--force")
    L = open_loop(rig, meas.freqs, meas.H)
    m = margins(meas.freqs, L)
    diff = {k: None if m[k] is None else m[k] - ref for k, ref in
            (("gain_margin_db", PAPER_GAIN_MARGIN_DB), ("phase_margin_deg", PAPER_PHASE_MARGIN_DEG))}
    doc = {"rig": rig.name, **m,
           "paper": {"gain_margin_db": PAPER_GAIN_MARGIN_DB, "phase_margin_deg": PAPER_PHASE_MARGIN_DEG,
                     "source": "De Martin et al. 2022, Fig. 10"},
           "difference_to_paper": diff,
           "operating_point": meas.operating_point,
           "force_loop": _gains_dict(rig),
           "transport_delay_s": rig.rt_computer.transport_delay,
           "controller_period_s": rig.simulation.controller_period,
           "method": "L = C z^-n G, G = F_z / d measured with eq. (1) bypassed (stepped sine at the valve input); "
                     "margins by python-control stability_margins on the FRD"}
    closed = None
    if check and m["gain_crossover_hz"]:
        sel = crossover_band(meas.freqs, m["gain_crossover_hz"])
        mc = loop_frf_closed(rig, force, exc, freqs=meas.freqs[sel], L_guess=L[sel], workers=workers)
        closed = (mc.freqs, mc.H)
        f_gc, pm = gain_crossover(mc.freqs, mc.H)
        doc["closed_loop_check"] = {
            "gain_crossover_hz": f_gc, "phase_margin_deg": pm,
            "valve_amplitude": [float(x) for x in mc.valve_amplitude],
            "method": "L = -u_f(k - n_d) / w = D / W - 1, w = u_f(k - n_d) + d: the same tones injected after the delay "
                      "with the loop closed, sized (|1 + L|, then one correction) so the valve amplitude "
                      "matches the open-loop one",
            **compare_near_crossover(mc.freqs, L[sel], mc.H)}
    out.mkdir(parents=True, exist_ok=True)            # after the measurement: a refused one writes nothing
    with open(out / "open_loop.csv", "w") as fh:
        fh.write("freq_hz,mag_db,phase_deg\n")
        for f, mg, ph in zip(meas.freqs, 20 * np.log10(np.abs(L)), _phase_deg(L)):
            fh.write(f"{f:.6g},{mg:.6g},{ph:.6g}\n")
    (out / "margins.json").write_text(json.dumps(doc, indent=2) + "\n")
    plot_open_loop(out / "open_loop.png", meas.freqs, L, m, closed,
                   title=f"Force loop L at {force / 1e3:g} kN, by-pass {rig.hydraulics.bypass.diameter * 1e3:g} mm")
    return doc
