"""Simulate a run's inputs (inputs.py), summarise, write the outputs."""

from __future__ import annotations

import sys
from pathlib import Path

from elisa_twin.errors import UserError
from elisa_twin.io.inputs import Inputs, parse_set, resolve_inputs   # noqa: F401 - the run API's names
from elisa_twin.sim.loop import RunResult, Twin
from elisa_twin.model.paths import check_writable
from elisa_twin.io.outputs import machine_info, package_versions, summarize, write_run


#: recorded rows a run may hold in memory (every signal, 8 bytes each): 2.8 h at 1 kHz
MAX_ROWS = 10_000_000
#: MuJoCo's warnings that it reset the state to the initial pose: the simulation diverged
_RESETS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


def build_twin(inputs: Inputs, inner_loop: str = "auto") -> Twin:
    """The twin of a run's inputs. A value the schemas let through but a component refuses (a ValueError
    or an overflow in a constructor: the sensors, the aircraft model, MuJoCo's compiler) is a UserError.
    `inner_loop`: loop.Twin's ("auto", "compiled" or "python", the reference)."""
    try:
        return Twin(inputs.rig, inputs.scenario, inner_loop=inner_loop)
    except (ValueError, ArithmeticError) as exc:
        raise UserError(f"cannot build the twin: {exc}", file=inputs.source) from None


def simulate(inputs: Inputs, duration: float | None = None, progress: bool = True,
             live: dict | None = None, inner_loop: str = "auto") -> tuple[Twin, RunResult, dict]:
    """Run the twin; `live` = {"connect": ADDR or None, "spawn": bool} streams it to a rerun viewer."""
    import mujoco
    length = inputs.scenario.duration if duration is None else duration
    rows = length / inputs.scenario.record_period
    if not rows <= MAX_ROWS:
        raise UserError(f"{length!r} s would record {rows:.3g} rows of signals (at most {MAX_ROWS:.0e}): give a "
                        f"shorter duration", **({"file": "--duration"} if duration is not None
                                                 else {"file": inputs.source, "key": "duration"}))
    twin = build_twin(inputs, inner_loop)
    stream = None
    if live:
        from elisa_twin.io.recording import LiveStream
        stream = LiveStream(twin, live.get("connect"), bool(live.get("spawn")),
                            f"{inputs.scenario.name}-{inputs.sha256[:12]}")
    warned: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(warned.append)      # printed below unless they say the run diverged
    try:
        result = twin.run(duration=duration, progress=progress, on_block=stream)
    except ValueError as exc:                       # an initial state the components refuse
        raise UserError(f"cannot simulate: {exc}", file=inputs.source) from None
    except ArithmeticError as exc:                  # an overflow (a sensor reading inf): the state ran away
        raise UserError(f"the simulation diverged ({exc}); try a smaller timestep",
                        key="simulation.timestep") from None
    finally:
        mujoco.set_mju_user_warning(previous)
        if stream is not None:
            stream.close()
    if any(twin.data.warning[getattr(mujoco.mjtWarning, w)].number for w in _RESETS):
        raise UserError(f"the simulation diverged (MuJoCo reset the state: {next(iter(warned), 'unstable')}); "
                        "try a smaller timestep", key="simulation.timestep")
    for text in dict.fromkeys(warned):
        print(f"WARNING: {text}", file=sys.stderr)
    summary = {
        "scenario": inputs.scenario.name,
        "rig": inputs.rig.name,
        "surface": inputs.scenario.surface,
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "realtime_factor": result.sim_time / result.wall_time if result.wall_time > 0 else None,
        "inner_loop": twin.last_inner_loop,
        "base_steps": result.steps,
        "base_step_s": inputs.rig.simulation.timestep,
        "params_sha256": inputs.sha256,
        "versions": package_versions(),
        "machine": machine_info(),
        **summarize(result),
    }
    return twin, result, summary


def run_scenario(scenario_ref, out: Path, sets=None, duration=None, rerun=True, progress=True,
                 extra_summary: dict | None = None, camera: bool = False, live: dict | None = None,
                 inner_loop: str = "auto") -> dict:
    inputs = resolve_inputs(scenario_ref, sets)
    from elisa_twin.io.outputs import prepare_out_dir
    if Path.cwd().resolve().is_relative_to(Path(out).resolve()):
        raise UserError("is the working folder or holds it: choose another --out", file=str(out))
    prepare_out_dir(Path(out))          # refuse a bad --out before spending time simulating
    check_writable(out)
    twin, result, summary = simulate(inputs, duration, progress, live=live, inner_loop=inner_loop)
    summary.update(extra_summary or {})
    write_run(Path(out), result, summary, inputs.resolved, model=twin.model, rerun=rerun,
              recording_id=f"{inputs.scenario.name}-{inputs.sha256[:12]}", camera=camera)
    return summary
