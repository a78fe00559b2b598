"""A new brake block in one file: an ideal brake whose torque builds up with a first-order lag.

    a <- c + (a - c) exp(-dt / tau)          a: the torque amplitude [N m], c: the held command
    T_brk = -a tanh(omega_w / omega_s)       as the ideal brake (actuation/ideal_brake.py)

tau stands for the time a real brake takes to build its clamp force (here 30 ms; the E-brake's EMAs take
~30-50 ms to their set, docs/results/). The block follows the brake interface (actuation/blocks.py) and
its base step is a kernel (elisa_twin/sim/kernels.py): one law, on the block's own array, that both inner
loops call, so the compiled loop runs it with no edit of the loop. Run:

    python examples/example_block.py [--duration 5.6] [--tau 0.03]

It plugs the block into a twin of landing-dry-55 on the ideal brake, runs it in both inner loops, checks
that they agree bit for bit, and prints how late the torque reaches half the command's peak against the
ideal brake (the command is a 0.5 s ramp to 3 kN m from ~5.08 s; a first-order lag follows a ramp tau late).
docs/architecture.md (Adding a block) shows the same block wired into the rig file's `brake.model`.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from numba import cfunc, njit

from elisa_twin.sim import kernels as K
from elisa_twin.sim import plant as P
from elisa_twin.sim.loop import Twin
from elisa_twin.model.params import load_rig
from elisa_twin.io.run import resolve_inputs

S_CMD, S_AMPLITUDE, S_TORQUE, S_DECAY, S_OMEGA_S, S_N = range(6)     # the block's one array


@njit(cache=True)
def lagged_brake_law(table, dt, plant_out):
    s = K.f1(table, 0)
    s[S_AMPLITUDE] = s[S_CMD] + (s[S_AMPLITUDE] - s[S_CMD]) * s[S_DECAY]
    s[S_TORQUE] = -s[S_AMPLITUDE] * math.tanh(plant_out[P.O_WHEEL_SPEED] / s[S_OMEGA_S])
    return s[S_TORQUE]


@cfunc(K.ENTRY_SIGNATURE, cache=True)
def lagged_brake_kernel(table_addr, n_rows, dt, out_addr, n_out):
    return lagged_brake_law(K.table_at(table_addr, n_rows), dt, K.vector_at(out_addr, n_out))


class LaggedBrake(K.KernelBlock):
    SIGNALS: dict[str, str] = {}
    ARRAYS = ("s",)
    law = staticmethod(lagged_brake_law)
    KERNEL = lagged_brake_kernel

    def __init__(self, brake, dt: float, tau: float):
        self.max_torque = brake.max_torque
        self.s = np.zeros(S_N)
        self.s[S_DECAY] = math.exp(-dt / tau)
        self.s[S_OMEGA_S] = brake.speed_regularization
        self.bind()
        self.reset()

    @property
    def torque(self) -> float:
        return float(self.s[S_TORQUE])

    def reset(self) -> None:
        self.s[[S_CMD, S_AMPLITUDE, S_TORQUE]] = 0.0

    def control(self, t: float, brake_cmd: float, meas) -> None:
        self.s[S_CMD] = min(max(brake_cmd, 0.0), self.max_torque)

    def limit_summary(self) -> None:
        return None


def landing(duration: float, tau: float | None, inner_loop: str = "auto"):
    """landing-dry-55 on the ideal brake, or with the lagged brake (tau [s]) in its place."""
    inputs = resolve_inputs("landing-dry-55")
    rig = load_rig("baseline", {"brake.model": "ideal"})
    twin = Twin(rig, inputs.scenario.model_copy(update={"duration": duration}), inner_loop=inner_loop)
    if tau is not None:
        twin.brake = LaggedBrake(rig.brake, rig.simulation.timestep, tau)
    return twin, twin.run(progress=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=5.6, help="simulated time [s] (default 5.6)")
    ap.add_argument("--tau", type=float, default=0.03, help="the torque build-up time constant [s] (default 0.03)")
    args = ap.parse_args(argv)
    twin, compiled = landing(args.duration, args.tau)
    _, python = landing(args.duration, args.tau, inner_loop="python")
    same = all(compiled.signals[n].tobytes() == python.signals[n].tobytes() for n in compiled.signals)
    _, ideal = landing(args.duration, None)
    late = half_torque_time(compiled.signals) - half_torque_time(ideal.signals)
    print(f"lagged brake (tau {args.tau * 1e3:g} ms): ran in the {twin.last_inner_loop} loop; "
          f"compiled and Python loops {'bit-identical' if same else 'DIFFER'}")
    print(f"brake torque at half the command's peak {late * 1e3:.1f} ms after the ideal brake's "
          f"(a first-order lag on a ramp: tau = {args.tau * 1e3:g} ms)")
    return 0 if same else 1


def half_torque_time(signals) -> float:
    """When the brake torque first reaches half the brake command's peak [s] (NaN: never)."""
    t, torque = signals["time"], signals["brake_torque"]
    reached = np.flatnonzero(np.abs(torque) >= 0.5 * signals["brake_cmd"].max())
    return float(t[reached[0]]) if reached.size else math.nan


if __name__ == "__main__":
    raise SystemExit(main())
