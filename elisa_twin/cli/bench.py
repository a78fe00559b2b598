"""Benchmark: real-time factor of landing-dry-55 and the twin's cost per base step against a bare
`mj_step` loop of the same compiled model, all measured in one process (compare figures of one run
only: on a shared machine they move with the load).

    elisa-twin bench [--duration T] [--repeat N] [--json] [--out bench.json]
    elisa-twin bench --sweep [--cases N] [--json] [--out bench.json]

Figures (us per 0.1 ms base step, real-time factor = simulated / wall time):
    bare mj_step          mj_step(m, d, nstep) of the twin's model from the landing's start state, measured
                          right before and after each timed run; each step-cost ratio is against the
                          mean of its own two (the machine's load moves less in between)
    full baseline         the shipped rig, compiled inner loop (compiled_loop.py) and the Python loop
    ideal brake, ideal HLA  the same scenario with brake.model / hla.model = ideal (the cost of the
                          E-brake and of the hydraulics), compiled inner loop
    first step            Twin build + its first base step in this process (numba kernels loaded from
                          the cache, or compiled when the cache is cold)
    compiled steps        of the full baseline's compiled run, the wall time inside compiled_loop.run_block
                          per base step, and the rest (the Python controller tick and its glue) per 1 ms
                          tick; `compiled_steps_realtime_factor` is the real-time factor the run would
                          have with a tick that cost nothing: the ceiling of compiling the tick too
With --repeat N every timed run is repeated and the fastest kept.

--sweep, sweep scaling: the same N cases (default 8 whole landings, platform guide friction 150, 151, ... N
so that each is a real run) through `elisa-twin sweep`'s local process pool with 1 and with 2 workers,
efficiency = T_1 / (2 T_2) (1 = perfect; the workers' start-up, numba kernels loaded from the cache, is
inside T). Each worker runs single-threaded: NUMBA_NUM_THREADS, OMP / OpenBLAS / MKL threads = 1 in the
pool's processes (sweep.py), so 2 workers use 2 cores and no more.
"""

from __future__ import annotations

import time

import mujoco

from elisa_twin.sim.loop import Twin
from elisa_twin.io.run import resolve_inputs, simulate

#: the timed variants: name -> (rig overrides, inner loop)
VARIANTS = {
    "compiled": (None, "compiled"),
    "python": (None, "python"),
    "ideal_brake": ({"brake.model": "ideal"}, "compiled"),
    "ideal_hla": ({"hla.model": "ideal"}, "compiled"),
}


def _first_step(inputs) -> float:
    t0 = time.perf_counter()
    Twin(inputs.rig, inputs.scenario).run(duration=inputs.rig.simulation.timestep, progress=False)
    return time.perf_counter() - t0


def _timed(scenario: str, duration: float | None, sets: dict | None, inner_loop: str, repeat: int):
    """(result, bare mj_step seconds per step next to it, seconds inside the compiled steps or None) of the
    fastest of `repeat` runs."""
    inputs = resolve_inputs(scenario, sets)
    twin, _, _ = simulate(inputs, duration=0.05, progress=False, inner_loop=inner_loop)   # warm-up
    best = None
    for _ in range(repeat):
        before = bare_mj_step_cost(twin, inputs, 20_000)
        twin, result, _ = simulate(inputs, duration=duration, progress=False, inner_loop=inner_loop)
        bare = (before + bare_mj_step_cost(twin, inputs, 20_000)) / 2
        assert twin.last_inner_loop == inner_loop
        if best is None or result.wall_time < best[0].wall_time:
            best = (result, bare, twin.last_compiled_steps_wall)
    return best


def bare_mj_step_cost(twin: Twin, inputs, n: int) -> float:
    """Seconds per bare mj_step of the twin's model (fresh MjData at the scenario's start state)."""
    m = twin.model
    d = mujoco.MjData(m)
    sc = inputs.scenario
    twin.adapter.set_initial_state(d, gap=sc.initial.gap, drum_speed=sc.initial.drum_tip_speed / twin.drum_radius,
                                   gear_ratio=inputs.rig.inertia_disks.gear_ratio)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    return (time.perf_counter() - t0) / n


def benchmark(scenario: str = "landing-dry-55", duration: float | None = None, repeat: int = 1) -> dict:
    """The figures above as one flat dict (keys with their unit)."""
    if repeat < 1:
        raise ValueError("repeat must be >= 1")
    inputs = resolve_inputs(scenario)
    first_step = _first_step(inputs)
    runs = {name: _timed(scenario, duration, sets, loop, repeat) for name, (sets, loop) in VARIANTS.items()}
    result = runs["compiled"][0]
    figures = {
        "scenario": scenario,
        "sim_time_s": round(result.sim_time, 4),
        "base_step_s": inputs.rig.simulation.timestep,
        "first_step_s": round(first_step, 3),
        "bare_mj_step_us_per_step": round(min(bare for _, bare, _ in runs.values()) * 1e6, 2),
    }
    for name, (r, bare, _) in runs.items():
        per_step = r.wall_time / r.steps
        figures[f"{name}_us_per_step"] = round(per_step * 1e6, 2)
        figures[f"{name}_realtime_factor"] = round(r.sim_time / r.wall_time, 3)
        figures[f"{name}_step_cost_ratio"] = round(per_step / bare, 2)
    figures["compiled_speedup_over_python"] = round(runs["python"][0].wall_time / result.wall_time, 2)
    in_steps = runs["compiled"][2]
    ticks = -(-result.steps // round(inputs.rig.simulation.controller_period / inputs.rig.simulation.timestep))
    figures["compiled_steps_us_per_step"] = round(in_steps / result.steps * 1e6, 2)
    figures["compiled_tick_us_per_tick"] = round((result.wall_time - in_steps) / ticks * 1e6, 1)
    figures["compiled_steps_realtime_factor"] = round(result.sim_time / in_steps, 3)
    # the names of the previous bench output: the shipped configuration
    figures["realtime_factor"] = figures["compiled_realtime_factor"]
    figures["twin_us_per_step"] = figures["compiled_us_per_step"]
    figures["step_cost_ratio"] = figures["compiled_step_cost_ratio"]
    figures["wall_time_s"] = round(result.wall_time, 3)
    return figures


def sweep_scaling(scenario: str = "landing-dry-55", cases: int = 4, duration: float | None = None) -> dict:
    """Wall time of the same sweep with 1 and 2 workers and the per-worker efficiency (module docstring)."""
    import tempfile
    from pathlib import Path

    import tomli_w

    from elisa_twin.analysis.sweep import sweep
    if cases < 2:
        raise ValueError("cases must be >= 2")
    spec = {"scenario": scenario, "zip": {"platform.guide_friction": [f"{150 + i} N" for i in range(cases)]}}
    if duration is not None:
        spec["duration"] = f"{duration} s"
    walls = {}
    with tempfile.TemporaryDirectory(prefix="elisa-bench-sweep-") as tmp:
        path = Path(tmp) / "scaling.toml"
        path.write_text(tomli_w.dumps(spec))
        for workers in (1, 2):
            info = sweep(path, Path(tmp) / f"workers-{workers}", workers=workers, progress=False)
            if info["failed"]:
                raise RuntimeError(f"bench --sweep: cases failed: {', '.join(info['failed'])}")
            walls[workers] = info["wall_time_s"]
    return {"scenario": scenario, "sweep_cases": cases, "sweep_wall_1_worker_s": round(walls[1], 2),
            "sweep_wall_2_workers_s": round(walls[2], 2), "sweep_speedup": round(walls[1] / walls[2], 3),
            "sweep_efficiency_per_worker": round(walls[1] / (2 * walls[2]), 3)}
