"""Open-loop frequency response of the HLA force loop and its stability margins (paper Fig. 10, R1).

Around a loaded operating point (the leg on the drum at `force` N, in static equilibrium) the
servovalve command is held at the value that keeps that force and a small logarithmic swept sine is
added; the twin — servovalve, chambers, by-pass, friction, MuJoCo mechanics, load cell and its A/D —
gives the plant G(e^jwT) = F_z / u_valve, estimated from the sampled signals. The loop is then

    L(e^jwT) = C(e^jwT) z^-n_d G(e^jwT)

with C the feedback part of eq. (1) (`frequency_response.force_controller_frf`) and n_d the RT
computer's delay in periods. Gain and phase margins come from python-control on the FRD.
`closed_loop_check` measures L on the closed loop instead (valve-input injection,
L = -u_f / u_valve) to cross-check the open-loop composition.
"""

from __future__ import annotations

import numpy as np

from ..loop import Twin
from ..params import Rig
from ..scenario import Scenario
from .frequency_response import estimate_frf, force_controller_frf, log_sweep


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
    """(freqs [Hz], G [N per unit valve command]) from an open-loop swept sine at the valve."""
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


def open_loop(rig: Rig, freqs: np.ndarray, G: np.ndarray) -> np.ndarray:
    from ..actuation.electrohydraulic_hla import force_loop_gains
    T = rig.simulation.controller_period
    n_d = int(round(rig.rt_computer.transport_delay / T))
    C = force_controller_frf(force_loop_gains(rig), T, freqs)
    return C * np.exp(-2j * np.pi * freqs * T * n_d) * G


def margins(freqs: np.ndarray, L: np.ndarray) -> dict:
    import control as ct
    w = 2 * np.pi * freqs
    sys = ct.frd(L, w, name="L")
    gm, pm, _, w_pc, w_gc, _ = ct.stability_margins(sys)
    return {"gain_margin_db": float(20 * np.log10(gm)) if np.isfinite(gm) else None,
            "phase_margin_deg": float(pm) if np.isfinite(pm) else None,
            "phase_crossover_hz": float(w_pc / (2 * np.pi)) if np.isfinite(w_pc) else None,
            "gain_crossover_hz": float(w_gc / (2 * np.pi)) if np.isfinite(w_gc) else None}
