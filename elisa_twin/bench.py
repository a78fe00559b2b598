"""Benchmark: real-time factor of landing-dry-55 and the twin's cost per base step against a bare
`mj_step` loop of the same compiled model, measured in the same process.

    elisa-twin bench [--duration T] [--json]
"""

from __future__ import annotations

import time

import mujoco

from .run import resolve_inputs, simulate


def benchmark(scenario: str = "landing-dry-55", duration: float | None = None) -> dict:
    inputs = resolve_inputs(scenario)
    simulate(inputs, duration=0.05, progress=False)          # warm-up: numba kernels load from cache
    twin, result, summary = simulate(inputs, duration=duration, progress=False)
    per_step_twin = result.wall_time / result.steps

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
    }
