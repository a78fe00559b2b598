"""Open-loop frequency response of the HLA force loop and its stability margins (paper Fig. 10, R1).

Around a loaded operating point (the leg on the stationary drum at `force` N, in static
equilibrium, constant force set) a small periodic multisine `d` is injected at the servovalve input
(`hla.injection`). Two estimates of the loop transfer L(e^jwT) come out of it:

- **open-loop composition** (`plant_frf` + `open_loop`): the loops are bypassed (`hla.open_loop`:
  valve = u_hold + d) and the twin — servovalve, chambers, by-pass, seal friction, MuJoCo mechanics,
  load cell and its A/D — gives the plant G = F_z / u_valve. Then

      L = C(e^jwT) z^-n_d G,     C = K_0 [K_I T / (1 - z^-1) + K_P + K_D a (1 - z^-1) / (T (1 - (1 - a) z^-1))]

  with C the feedback part of eq. (1) as implemented (`frequency_response.force_controller_frf`; at a
  constant set the K_x term is zero) and n_d the RT computer's delay in periods;
- **closed-loop injection** (`loop_frf_closed`): the loop stays closed and the same d is added
  after the delay. What reaches the valve is u_valve = u_f(k - n_d) + d, so the force-loop output
  after the delay is u_f(k - n_d) = u_valve - d, derived from the recorded `valve_cmd` and the known
  injection (no extra signal needed), and L = -u_f(k - n_d) / u_valve = D / U_valve - 1.

Both are best linear approximations at the excitation level (the strut seal and bearing friction,
the valve's flow law and the unilateral tire make the twin nonlinear): measured over whole periods
of the multisine in periodic steady state, the DFT has no leakage and the two agree where the loop
crosses over (tests/analysis). Gain and phase margins come from python-control on the FRD
(`control.stability_margins`, spline-interpolated crossings).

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

from ..loop import Twin
from ..params import Rig
from ..scenario import Scenario
from .frequency_response import Multisine, estimate_frf, force_controller_frf, log_sweep, multisine_frf

#: the paper's Fig. 10 (R1 of DESIGN §7)
PAPER_GAIN_MARGIN_DB = 25.6
PAPER_PHASE_MARGIN_DEG = 82.7


def operating_point_scenario(force: float, duration: float) -> Scenario:
    """The wheel on the stationary drum, loaded at `force`, constant force command."""
    return Scenario.model_validate({
        "name": "force-loop-operating-point", "description": "loaded operating point for the force-loop analyses",
        "rig": "baseline", "duration": duration, "surface": "dry_asphalt", "record_period": 1e-3,
        "end_when_done": False,
        "initial": {"gap": 0.01, "loaded_force": force},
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
# multisine measurements at the operating point

@dataclass(frozen=True)
class Excitation:
    """The valve-input multisine of the margin analyses (fraction of rated valve command)."""
    f_lo: float = 0.25          # Hz, lowest tone (= 1 / period)
    f_hi: float = 150.0         # Hz, above the oil-column resonance and the phase crossover
    period: float = 4.0         # s, multisine period: frequency resolution 0.25 Hz
    n_tones: int = 44
    rms: float = 0.004          # ~200 N rms of load-cell force at 1 Hz: small signal, above the 4.6 N LSB
    settle_periods: int = 1     # periodic steady state: the slowest closed-loop mode is ~0.2 s
    periods: int = 2            # analysed periods (averaged)

    def signal(self) -> Multisine:
        return Multisine(self.f_lo, self.f_hi, self.period, self.n_tones, self.rms)


@dataclass
class Measurement:
    freqs: np.ndarray           # Hz
    H: np.ndarray               # complex FRF
    scatter: np.ndarray         # relative spread over the analysed periods
    operating_point: dict
    wall_time: float


def _inject(rig: Rig, force: float, exc: Excitation, closed: bool):
    ms = exc.signal()
    T = rig.simulation.controller_period
    table = ms.table(T)
    n = table.size
    sc = operating_point_scenario(force, (exc.settle_periods + exc.periods) * exc.period)
    sc = sc.model_copy(update={"record_period": T})
    twin = Twin(rig, sc)
    hla = twin.hla
    hla.open_loop = not closed
    hla.injection = lambda t: float(table[int(round(t / T)) % n])
    result = twin.run(progress=False)
    s = result.signals
    d = table[np.round(s["time"] / T).astype(np.int64) % n]
    if np.max(np.abs(s["valve_cmd"])) >= 1.0:
        raise RuntimeError("the valve command saturated during the multisine: lower the excitation")
    first = {k: float(s[k][0]) for k in ("p1", "p2", "valve_cmd", "load_cell_meas", "tire_force", "shock_stroke")}
    op = {"force_n": float(force), "bypass_diameter_m": rig.hydraulics.bypass.diameter,
          "supply_pressure_pa": rig.hydraulics.supply_pressure, "oil_temperature_k": rig.hydraulics.oil_temperature,
          "p1_pa": first["p1"], "p2_pa": first["p2"], "u_hold": first["valve_cmd"],
          "load_cell_n": first["load_cell_meas"], "tire_force_n": first["tire_force"],
          "shock_stroke_m": first["shock_stroke"], "loop": "closed" if closed else "open",
          "excitation": {"kind": "Schroeder multisine at the valve input", "f_lo_hz": exc.f_lo, "f_hi_hz": exc.f_hi,
                         "period_s": exc.period, "tones": int(ms.freqs.size), "rms": exc.rms,
                         "settle_periods": exc.settle_periods, "periods": exc.periods},
          "contact_lost": bool(np.min(s["tire_force"]) <= 0.0)}
    return ms, n, d, s, op, result.wall_time


def plant_frf(rig: Rig, force: float = 20e3, exc: Excitation = Excitation()) -> Measurement:
    """The plant G = F_z / u_valve [N per unit valve command], loops bypassed, at the tone frequencies."""
    ms, n, d, s, op, wall = _inject(rig, force, exc, closed=False)
    G, sc = multisine_frf(d, s["load_cell_meas"], n, exc.periods, ms.harmonics)
    return Measurement(ms.freqs, G, sc, op, wall)


def loop_frf_closed(rig: Rig, force: float = 20e3, exc: Excitation = Excitation()) -> Measurement:
    """L measured on the closed loop: L = -u_f(k - n_d) / u_valve = D / U_valve - 1 (module docstring)."""
    ms, n, d, s, op, wall = _inject(rig, force, exc, closed=True)
    S, sc = multisine_frf(d, s["valve_cmd"], n, exc.periods, ms.harmonics)   # S = 1 / (1 + L)
    return Measurement(ms.freqs, 1.0 / S - 1.0, sc, op, wall)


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
    sys = ct.frd(L, w, name="L")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # python-control warns on FRDs with few points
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


def compare_near_crossover(f_gc: float, freqs: np.ndarray, L_open: np.ndarray, L_closed: np.ndarray,
                           band: float = 1.6) -> dict:
    """Largest magnitude [dB] and phase [deg] differences of the two estimates over f_gc / band .. f_gc * band."""
    sel = (freqs >= f_gc / band) & (freqs <= f_gc * band)
    if not sel.any():
        sel = np.argsort(np.abs(np.log(freqs / f_gc)))[:2]
    dmag = 20 * np.log10(np.abs(L_closed[sel]) / np.abs(L_open[sel]))
    dph = np.degrees(np.angle(L_closed[sel] / L_open[sel]))
    return {"band_hz": [float(f_gc / band), float(f_gc * band)], "freqs_hz": [float(x) for x in freqs[sel]],
            "max_abs_mag_diff_db": float(np.max(np.abs(dmag))), "max_abs_phase_diff_deg": float(np.max(np.abs(dph)))}


def _phase_deg(H: np.ndarray) -> np.ndarray:
    ph = np.degrees(np.unwrap(np.angle(H)))
    return ph - 360.0 * np.round(ph[0] / 360.0)      # low-frequency phase in (-180, 180]


def plot_open_loop(path: Path, freqs, L, m: dict, closed: tuple | None = None, title: str = "") -> None:
    import matplotlib
    matplotlib.use("Agg")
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
                    (f, -m["gain_margin_db"] / 2), xytext=(5, 0), textcoords="offset points", color="C3")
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
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _gains_dict(rig: Rig) -> dict:
    return {k: float(v) for k, v in rig.force_loop.model_dump().items()}


def analyze_margins(rig: Rig, out_dir, force: float = 20e3, exc: Excitation = Excitation(),
                    check: bool = True) -> dict:
    """Measure G, compose L, compute the margins; with `check`, measure L on the closed loop too.

    Writes margins.json, open_loop.csv and open_loop.png into out_dir; returns the JSON document."""
    from ..errors import UserError
    if not (math.isfinite(force) and force > 0):
        raise UserError(f"must be a positive force in N, got {force!r}", key="--force")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meas = plant_frf(rig, force, exc)
    if meas.operating_point["contact_lost"]:
        raise UserError(f"the wheel lost contact with the drum at {force:g} N during the measurement", key="--force")
    L = open_loop(rig, meas.freqs, meas.H)
    m = margins(meas.freqs, L)
    doc = {"rig": rig.name, **m,
           "paper": {"gain_margin_db": PAPER_GAIN_MARGIN_DB, "phase_margin_deg": PAPER_PHASE_MARGIN_DEG,
                     "source": "De Martin et al. 2022, Fig. 10"},
           "difference_to_paper": {
               "gain_margin_db": None if m["gain_margin_db"] is None else m["gain_margin_db"] - PAPER_GAIN_MARGIN_DB,
               "phase_margin_deg": None if m["phase_margin_deg"] is None else m["phase_margin_deg"] - PAPER_PHASE_MARGIN_DEG},
           "operating_point": meas.operating_point,
           "force_loop": _gains_dict(rig),
           "transport_delay_s": rig.rt_computer.transport_delay,
           "controller_period_s": rig.simulation.controller_period,
           "method": "L = C z^-n G with G measured open loop (valve-input multisine); margins by "
                     "python-control stability_margins on the FRD"}
    closed = None
    if check:
        mc = loop_frf_closed(rig, force, exc)
        closed = (mc.freqs, mc.H)
        m_closed = margins(mc.freqs, mc.H)
        f_gc = m["gain_crossover_hz"]
        doc["closed_loop_check"] = {
            **{k: v for k, v in m_closed.items()},
            "method": "L = -u_f(k - n_d) / u_valve = D / U_valve - 1, multisine injected after the delay, loop closed",
            **(compare_near_crossover(f_gc, meas.freqs, L, mc.H) if f_gc else {})}
    with open(out / "open_loop.csv", "w") as fh:
        fh.write("freq_hz,mag_db,phase_deg\n")
        for f, mg, ph in zip(meas.freqs, 20 * np.log10(np.abs(L)), _phase_deg(L)):
            fh.write(f"{f:.6g},{mg:.6g},{ph:.6g}\n")
    (out / "margins.json").write_text(json.dumps(doc, indent=2) + "\n")
    plot_open_loop(out / "open_loop.png", meas.freqs, L, m, closed,
                   title=f"Force loop L at {force / 1e3:g} kN, by-pass {rig.hydraulics.bypass.diameter * 1e3:g} mm")
    return doc
