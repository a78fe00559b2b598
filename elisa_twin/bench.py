"""Benchmark: real-time factor of landing-dry-55 and the twin's cost per base step against a bare
`mj_step` loop of the same compiled model, measured in the same process.

    elisa-twin bench [--duration T] [--json]
"""

from __future__ import annotations

import time

import mujoco

from .run import resolve_inputs, simulate


def _timed(scenario: str, duration: float | None, sets: dict | None = None):
    inputs = resolve_inputs(scenario, sets)
    simulate(inputs, duration=0.05, progress=False)          # warm-up: numba kernels load from cache
    twin, result, _ = simulate(inputs, duration=duration, progress=False)
    return inputs, twin, result


def benchmark(scenario: str = "landing-dry-55", duration: float | None = None) -> dict:
    """Real-time factor of the scenario as shipped, with the ideal brake and with the ideal HLA instead
    (the cost of the E-brake and of the hydraulics), and the cost per base step against bare mj_step."""
    inputs, twin, result = _timed(scenario, duration)
    per_step_twin = result.wall_time / result.steps
    _, _, r_ideal_brake = _timed(scenario, duration, {"brake.model": "ideal"})
    _, _, r_ideal_hla = _timed(scenario, duration, {"hla.model": "ideal"})

    m = twin.model
    d = mujoco.MjData(m)
    twin.adapter.set_initial_state(d, gap=inputs.scenario.initial.gap, drum_speed=10.0,
                                   gear_ratio=inputs.rig.inertia_disks.gear_ratio)
    n = min(result.steps, 100_000)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    per_step_bare = (time.perf_counter() - t0) / n
    return {
        "scenario": scenario,
        "sim_time_s": round(result.sim_time, 4),
        "wall_time_s": round(result.wall_time, 3),
        "realtime_factor": round(result.sim_time / result.wall_time, 3),
        "base_step_s": inputs.rig.simulation.timestep,
        "twin_us_per_step": round(per_step_twin * 1e6, 2),
        "bare_mj_step_us_per_step": round(per_step_bare * 1e6, 2),
        "step_cost_ratio": round(per_step_twin / per_step_bare, 2),
        "realtime_factor_ideal_brake": round(r_ideal_brake.sim_time / r_ideal_brake.wall_time, 3),
        "realtime_factor_ideal_hla": round(r_ideal_hla.sim_time / r_ideal_hla.wall_time, 3),
    }
