"""The compiled inner loop: the twin's per-base-step physics between two controller ticks in one numba
call around MuJoCo's C step (docs/design.md §2 rule 6; docs/architecture.md). `loop.Twin.run` wires it; this module only
knows plain arrays.

Each base step k, in the order of `loop.py` (whose Python loop stays as the reference path):

    mj_step1(m, d)                                    MuJoCo's C library, called through its address
    plant_step(...)                                   tire, shock absorber, rolling resistance (plant.py)
    -- every n_ctrl steps: return to Python for the controller tick (sequencer, force and position
       loops, anti-skid, brake control, drum drive, faults, protections); Python writes the held
       commands into `io` and the held record values into `held_vals` --
    load actuator     electro-hydraulic: load cell, LVDT, p1, p2 sensor dynamics (control/sensors.py's
                      exact discretisation, same expression order), then `hla_substeps`;
                      ideal: F = F_target or F_target + (F - F_target) exp(-dt / tau)
    brake             E-brake: idle skip, jammed-EMA hold (faults.py ema_jammed), `brake_step` (the four
                      EMAs integrated once while identical), eq. 14 `brake_torque_hold`;
                      ideal: T = -T_cmd tanh(omega_w / omega_s)
    ctrl              HLA force, brake torque, drum motor torque into MuJoCo's controls
    record            every n_rec steps the row's per-step columns (the held ones from `held_vals`), every
                      n_pose steps the body poses; a row after which the run ends (io[IO_STOP]) returns
                      before mj_step2, as the Python loop breaks there
    mj_step2(m, d)

Every operation is the Python path's, in its order, on the same float64 values (no fastmath), so the
two paths give bit-identical signals (tests/system/test_system_inner_loop.py).

Why a loop around MuJoCo's C step and not a control callback, what it costs per step, its caveats (the GIL,
numba's bounds and cache, the array table): docs/architecture.md. The record columns are addressed by name
in loop.py (from signals.py) and passed in as indices; the arrays reach `run_block` as one table of their
addresses and shapes (`array_table`), so `loop.Twin._run_compiled` keeps them alive for the run and a
component must not rebind one during it.

What runs here: both load actuators (electro-hydraulic, ideal), both brakes (E-brake, ideal), every
fault kind (the HLA's act at the tick through hla.p and u_valve; ema_unpowered through the force
commands; ema_jammed through the jam mask), the protections, the aircraft model, both fixtures.
`loop.Twin` falls back to its Python loop for a load actuator or brake of another class (an analysis'
subclass or a test double), which this kernel cannot know.
"""

from __future__ import annotations

import ctypes
import glob
import math
import os

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

from actuators.ema import BRK_O_FN, BRK_O_FORCE, BRK_O_IQ, BRK_O_SPEED, brake_step
from actuators.ema.brake_stack import brake_torque_hold
from actuators.ema.ema import EMA_S_TH_M, EMA_S_TICK, EMA_S_V_RS
from actuators.hydraulics import OUT_FORCE, OUT_P1, OUT_P2, OUT_QBP, OUT_SPOOL, S_P1, S_P2, hla_substeps

from . import plant as P

# ---- io: scalars shared between the Python tick and the compiled steps (float64 slots) -------------
(IO_U_VALVE,        # electro-hydraulic HLA: held valve command [-] (set by the tick)
 IO_HLA_FORCE,      # ideal HLA: its force state [N] (both ways)
 IO_HLA_TARGET,     # ideal HLA: held force target [N] (set by the tick)
 IO_HLA_DECAY,      # ideal HLA: exp(-dt / tau), or -1 without lag
 IO_CLAMP_CMD,      # E-brake: held clamp-force command [N]
 IO_IDLE,           # E-brake: 1 while never commanded since reset (both ways)
 IO_JAMMED,         # E-brake: 1 when an EMA is jammed (then `jam` says which)
 IO_BRAKE_TORQUE,   # E-brake: last eq. 14 torque [N m] (out)
 IO_BRAKE_CMD,      # ideal brake: held torque command [N m]
 IO_BRAKE_OMEGA_S,  # ideal brake: speed regularisation [rad/s]
 IO_MOTOR,          # drum motor torque [N m] (set by the tick)
 IO_STOP,           # 1: the run ends after the next recorded row (end_when_done and done / halted)
 IO_C_W,            # wheel bearing damping [N m s/rad]
 IO_I_OVER_DT,      # wheel inertia / dt [kg m^2 / s]
 IO_N) = range(15)

# ---- ints: sizes, indices and the rates -------------------------------------------------------------
(IN_N_STEPS, IN_N_CTRL, IN_N_REC, IN_N_POSE, IN_HLA_KIND, IN_HLA_NSUB, IN_BRAKE_KIND, IN_BRAKE_NSUB,
 IN_SLIP_TENDON, IN_SLIP_WRAP, IN_C_JOINT, IN_FLY_QADR, IN_C_HLA, IN_N_HLA, IN_C_BRAKE, IN_N_BRAKE,
 IN_C_TIME, IN_C_FORCE_HLA, IN_C_BRAKE_TORQUE,  # record columns (loop.SIGNALS order, by name in loop.py)
 IN_N) = range(20)
HLA_ELECTROHYDRAULIC, HLA_IDEAL = 0, 1
BRAKE_ELECTROMECHANICAL, BRAKE_IDEAL = 0, 1

# ---- counters: where the block left the run ---------------------------------------------------------
CN_ROW, CN_PROW, CN_STATUS, CN_N = 0, 1, 2, 3
TICK, FINISHED, STOPPED = 0, 1, 2         # CN_STATUS: a controller tick is due / k > n_steps / stopped

# ---- sensor slots (rows of `sens` and `sens_p`) ------------------------------------------------------
SENS_LOAD_CELL, SENS_LVDT, SENS_P1, SENS_P2 = range(4)


@intrinsic
def _call_void_pp(typingctx, fn, a, b):
    """Call the C function `void fn(void*, void*)` at address `fn` with the addresses a, b."""
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        vp = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [vp, vp])
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(fptr, [builder.inttoptr(args[1], vp), builder.inttoptr(args[2], vp)])
        return context.get_dummy_value()
    return sig, codegen


_MJ_STEP_ADDRESSES: tuple[int, int] | None = None


def mj_step_addresses() -> tuple[int, int]:
    """Addresses of mj_step1 and mj_step2 in the libmujoco the `mujoco` package loaded (the same library:
    dlopen of a loaded path returns its handle)."""
    global _MJ_STEP_ADDRESSES
    if _MJ_STEP_ADDRESSES is None:
        import mujoco
        libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
        if not libs:
            raise RuntimeError("libmujoco not found next to the mujoco package")
        lib = ctypes.CDLL(libs[-1])
        _MJ_STEP_ADDRESSES = (ctypes.cast(lib.mj_step1, ctypes.c_void_p).value,
                              ctypes.cast(lib.mj_step2, ctypes.c_void_p).value)
    return _MJ_STEP_ADDRESSES


# ---- arrays: run_block's, by address and shape in one int64 table (`array_table`, made once per run) ----
#: name, dtype, ndim of each, in the order of the AR_* rows. Why a table and not 40 array arguments: numba
#: unboxes every array argument of a call (its type, a MemInfo made and freed: ~0.12 us each), ~5 us per
#: controller tick for the 40 arrays; one table of their addresses is one argument.
ARRAYS = (
    ("step_fns", np.int64, 1), ("mj_addr", np.int64, 1), ("ints", np.int64, 1), ("io", np.float64, 1),
    ("qpos", np.float64, 1), ("qvel", np.float64, 1), ("ctrl", np.float64, 1),
    ("qadr", np.int64, 1), ("vadr", np.int64, 1), ("cadr", np.int64, 1),
    ("tendon_damping", np.float64, 1), ("dof_damping", np.float64, 1), ("wrap_prm", np.float64, 1),
    ("rig_p", np.float64, 1), ("sa_p", np.float64, 1), ("tire_p", np.float64, 1), ("plant_state", np.float64, 1),
    ("out", np.float64, 1),
    ("plant_cols", np.int64, 2), ("sens_p", np.float64, 2), ("sens", np.float64, 2),
    ("hla_state", np.float64, 1), ("hla_p", np.float64, 1), ("hla_out", np.float64, 1),
    ("ema_states", np.float64, 2), ("stack_state", np.float64, 1), ("f_cmds", np.float64, 1),
    ("p_ema", np.float64, 2), ("p_stack", np.float64, 1), ("brk_out", np.float64, 1),
    ("jam", np.int64, 1), ("jam_frozen", np.float64, 2),
    ("rows", np.float64, 2), ("held_cols", np.int64, 1), ("held_vals", np.float64, 1),
    ("xpos", np.float64, 2), ("xquat", np.float64, 2), ("body_ids", np.int64, 1),
    ("pos", np.float64, 3), ("quat", np.float64, 3), ("pose_t", np.float64, 1), ("counters", np.int64, 1),
)
(AR_STEP_FNS, AR_MJ_ADDR, AR_INTS, AR_IO, AR_QPOS, AR_QVEL, AR_CTRL, AR_QADR, AR_VADR, AR_CADR,
 AR_TENDON_DAMPING, AR_DOF_DAMPING, AR_WRAP_PRM, AR_RIG_P, AR_SA_P, AR_TIRE_P, AR_PLANT_STATE, AR_OUT,
 AR_PLANT_COLS, AR_SENS_P, AR_SENS,
 AR_HLA_STATE, AR_HLA_P, AR_HLA_OUT, AR_EMA_STATES, AR_STACK_STATE, AR_F_CMDS, AR_P_EMA, AR_P_STACK,
 AR_BRK_OUT, AR_JAM, AR_JAM_FROZEN, AR_ROWS, AR_HELD_COLS, AR_HELD_VALS, AR_XPOS, AR_XQUAT, AR_BODY_IDS,
 AR_POS, AR_QUAT, AR_POSE_T, AR_COUNTERS) = range(len(ARRAYS))
assert all(globals()["AR_" + name.upper()] == i for i, (name, _, _) in enumerate(ARRAYS))


def array_table(arrays: dict[str, np.ndarray]) -> np.ndarray:
    """run_block's `arrays`: row i the address and shape (address, n0, n1, n2) of ARRAYS[i]. Each must be
    a C-contiguous, writeable array of its dtype and ndim. The table holds no reference: the caller keeps
    the arrays alive while run_block uses it, and must not rebind them (run_block works on these)."""
    if list(arrays) != [name for name, _, _ in ARRAYS]:
        raise ValueError(f"array_table: needs the arrays {', '.join(name for name, _, _ in ARRAYS)} in that order")
    table = np.zeros((len(ARRAYS), 4), dtype=np.int64)
    for i, (name, dtype, ndim) in enumerate(ARRAYS):
        a = arrays[name]
        if not (isinstance(a, np.ndarray) and a.dtype == dtype and a.ndim == ndim and a.flags.c_contiguous
                and a.flags.writeable):
            raise ValueError(f"array_table: {name} must be a C-contiguous writeable {ndim}-d {np.dtype(dtype)} array")
        table[i, 0] = a.ctypes.data
        table[i, 1:1 + ndim] = a.shape
    return table


@intrinsic
def _f64_ptr(typingctx, addr):
    """The address addr as a float64 pointer."""
    sig = types.CPointer(types.float64)(types.intp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
    return sig, codegen


@intrinsic
def _i64_ptr(typingctx, addr):
    """The address addr as an int64 pointer."""
    sig = types.CPointer(types.int64)(types.intp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
    return sig, codegen


@njit(cache=True)
def _f1(table, i):
    return carray(_f64_ptr(table[i, 0]), (table[i, 1],))


@njit(cache=True)
def _f2(table, i):
    return carray(_f64_ptr(table[i, 0]), (table[i, 1], table[i, 2]))


@njit(cache=True)
def _f3(table, i):
    return carray(_f64_ptr(table[i, 0]), (table[i, 1], table[i, 2], table[i, 3]))


@njit(cache=True)
def _i1(table, i):
    return carray(_i64_ptr(table[i, 0]), (table[i, 1],))


@njit(cache=True)
def _i2(table, i):
    return carray(_i64_ptr(table[i, 0]), (table[i, 1], table[i, 2]))


@njit(cache=True)
def _advance_sensor(sens, sens_p, i, x):
    """control/sensors.py Sensor.advance: one base step of the second-order sensor with x held."""
    y = sens[i, 0]
    yd = sens[i, 1]
    sens[i, 0] = sens_p[i, 0] * y + sens_p[i, 1] * yd + sens_p[i, 4] * x
    sens[i, 1] = sens_p[i, 2] * y + sens_p[i, 3] * yd + sens_p[i, 5] * x


@njit(cache=True)
def _hold_jammed(ema_states, jam, jam_frozen):
    for e in range(jam.shape[0]):
        if jam[e] != 0:
            for j in range(EMA_S_V_RS + 1 - EMA_S_TH_M):
                ema_states[e, EMA_S_TH_M + j] = jam_frozen[e, j]


@njit(cache=True)
def run_block(begin, k, dt, arrays):
    """Advance the run from base step k to the next controller tick (or the end); returns that step.

    begin: step k has not started (mj_step1 and the plant kernel are run first; the block then returns
    for the tick at k). Otherwise the tick at k is done: the actuators, the record, mj_step2 of k, then
    steps k+1, ... up to the mj_step1 and plant kernel of the next tick's step. `arrays` is the table of
    `array_table` (ARRAYS): counters holds the next row / pose row and the status (TICK, FINISHED,
    STOPPED). step_fns = (mj_step1, mj_step2) addresses, mj_addr = (MjModel, MjData) addresses; the
    arrays qpos ... xquat are views of the same MjModel / MjData.
    """
    step_fns = _i1(arrays, AR_STEP_FNS)
    mj_addr = _i1(arrays, AR_MJ_ADDR)
    ints = _i1(arrays, AR_INTS)
    io = _f1(arrays, AR_IO)
    qpos = _f1(arrays, AR_QPOS)
    qvel = _f1(arrays, AR_QVEL)
    ctrl = _f1(arrays, AR_CTRL)
    qadr = _i1(arrays, AR_QADR)
    vadr = _i1(arrays, AR_VADR)
    cadr = _i1(arrays, AR_CADR)
    tendon_damping = _f1(arrays, AR_TENDON_DAMPING)
    dof_damping = _f1(arrays, AR_DOF_DAMPING)
    wrap_prm = _f1(arrays, AR_WRAP_PRM)
    rig_p = _f1(arrays, AR_RIG_P)
    sa_p = _f1(arrays, AR_SA_P)
    tire_p = _f1(arrays, AR_TIRE_P)
    plant_state = _f1(arrays, AR_PLANT_STATE)
    out = _f1(arrays, AR_OUT)
    plant_cols = _i2(arrays, AR_PLANT_COLS)
    sens_p = _f2(arrays, AR_SENS_P)
    sens = _f2(arrays, AR_SENS)
    hla_state = _f1(arrays, AR_HLA_STATE)
    hla_p = _f1(arrays, AR_HLA_P)
    hla_out = _f1(arrays, AR_HLA_OUT)
    ema_states = _f2(arrays, AR_EMA_STATES)
    stack_state = _f1(arrays, AR_STACK_STATE)
    f_cmds = _f1(arrays, AR_F_CMDS)
    p_ema = _f2(arrays, AR_P_EMA)
    p_stack = _f1(arrays, AR_P_STACK)
    brk_out = _f1(arrays, AR_BRK_OUT)
    jam = _i1(arrays, AR_JAM)
    jam_frozen = _f2(arrays, AR_JAM_FROZEN)
    rows = _f2(arrays, AR_ROWS)
    held_cols = _i1(arrays, AR_HELD_COLS)
    held_vals = _f1(arrays, AR_HELD_VALS)
    xpos = _f2(arrays, AR_XPOS)
    xquat = _f2(arrays, AR_XQUAT)
    body_ids = _i1(arrays, AR_BODY_IDS)
    pos = _f3(arrays, AR_POS)
    quat = _f3(arrays, AR_QUAT)
    pose_t = _f1(arrays, AR_POSE_T)
    counters = _i1(arrays, AR_COUNTERS)
    step1 = step_fns[0]
    step2 = step_fns[1]
    m_addr = mj_addr[0]
    d_addr = mj_addr[1]
    n_steps = ints[IN_N_STEPS]
    n_ctrl = ints[IN_N_CTRL]
    n_rec = ints[IN_N_REC]
    n_pose = ints[IN_N_POSE]
    hla_kind = ints[IN_HLA_KIND]
    hla_nsub = ints[IN_HLA_NSUB]
    brake_kind = ints[IN_BRAKE_KIND]
    brake_nsub = ints[IN_BRAKE_NSUB]
    slip_tendon = ints[IN_SLIP_TENDON]
    slip_wrap = ints[IN_SLIP_WRAP]
    c_joint = ints[IN_C_JOINT]
    c_time = ints[IN_C_TIME]
    c_force_hla = ints[IN_C_FORCE_HLA]
    c_brake_torque = ints[IN_C_BRAKE_TORQUE]
    fly_qadr = ints[IN_FLY_QADR]
    c_hla = ints[IN_C_HLA]
    n_hla = ints[IN_N_HLA]
    c_brake = ints[IN_C_BRAKE]
    n_brake = ints[IN_N_BRAKE]
    i_hla = cadr[P.A_HLA]
    i_brake = cadr[P.A_BRAKE]
    i_motor = cadr[P.A_MOTOR]
    c_w = io[IO_C_W]
    row = counters[CN_ROW]
    prow = counters[CN_PROW]
    if begin:
        _call_void_pp(step1, m_addr, d_addr)
        P.plant_step(qpos, qvel, ctrl, qadr, vadr, cadr, tendon_damping, dof_damping, wrap_prm, slip_tendon,
                     slip_wrap, rig_p, sa_p, tire_p, plant_state, dt, 0.0, 0.0, out)
        counters[CN_STATUS] = TICK
        return k
    while True:
        wheel_speed = out[P.O_WHEEL_SPEED]
        wheel_other_torque = out[P.O_FT] * out[P.O_REFF] + out[P.O_WHEEL_RR] - c_w * wheel_speed
        # load actuator
        if hla_kind == HLA_ELECTROHYDRAULIC:
            _advance_sensor(sens, sens_p, SENS_LOAD_CELL, out[P.O_LOAD_CELL])
            _advance_sensor(sens, sens_p, SENS_LVDT, out[P.O_HLA_STROKE])
            _advance_sensor(sens, sens_p, SENS_P1, hla_state[S_P1])
            _advance_sensor(sens, sens_p, SENS_P2, hla_state[S_P2])
            hla_substeps(hla_state, io[IO_U_VALVE], out[P.O_HLA_STROKE], out[P.O_HLA_STROKE_RATE], hla_p, dt,
                         hla_nsub, hla_out)
            ctrl[i_hla] = hla_out[OUT_FORCE]
        else:
            if io[IO_HLA_DECAY] < 0.0:
                io[IO_HLA_FORCE] = io[IO_HLA_TARGET]
            else:
                io[IO_HLA_FORCE] = io[IO_HLA_TARGET] + (io[IO_HLA_FORCE] - io[IO_HLA_TARGET]) * io[IO_HLA_DECAY]
            ctrl[i_hla] = io[IO_HLA_FORCE]
        # brake
        if brake_kind == BRAKE_ELECTROMECHANICAL:
            torque = 0.0
            skip = False
            if io[IO_IDLE] != 0.0:
                if io[IO_CLAMP_CMD] == 0.0:
                    # at rest with no command: only the controllers' substep counter moves (exact)
                    for e in range(ema_states.shape[0]):
                        ema_states[e, EMA_S_TICK] += brake_nsub
                    skip = True
                else:
                    io[IO_IDLE] = 0.0
            if not skip:
                jammed = io[IO_JAMMED] != 0.0
                if jammed:
                    _hold_jammed(ema_states, jam, jam_frozen)
                brake_step(ema_states, stack_state, f_cmds, p_ema, p_stack, dt, brake_nsub, brk_out)
                if jammed:
                    _hold_jammed(ema_states, jam, jam_frozen)
                    for e in range(jam.shape[0]):
                        if jam[e] != 0:
                            brk_out[BRK_O_SPEED + e] = 0.0
                torque = brake_torque_hold(brk_out[BRK_O_FN], wheel_speed, wheel_other_torque, io[IO_I_OVER_DT],
                                           p_stack)
                io[IO_BRAKE_TORQUE] = torque
            ctrl[i_brake] = torque
        else:
            ctrl[i_brake] = -io[IO_BRAKE_CMD] * math.tanh(wheel_speed / io[IO_BRAKE_OMEGA_S])
        ctrl[i_motor] = io[IO_MOTOR]
        # record
        if k % n_rec == 0:
            if row >= rows.shape[0]:                  # numba checks no bounds: never write past the table
                raise IndexError("run_block: more recorded rows than the table holds")
            r = rows[row]
            r[c_time] = k * dt
            for j in range(held_cols.shape[0]):
                r[held_cols[j]] = held_vals[j]
            r[c_force_hla] = ctrl[i_hla]
            r[c_brake_torque] = -ctrl[i_brake]
            for j in range(plant_cols.shape[0]):            # loop.PLANT_SIGNALS: (column, plant output)
                r[plant_cols[j, 0]] = out[plant_cols[j, 1]]
            for j in range(7):
                r[c_joint + j] = qpos[qadr[j]]
            r[c_joint + 7] = qpos[fly_qadr] if fly_qadr >= 0 else 0.0
            if n_hla:
                r[c_hla] = hla_out[OUT_P1]
                r[c_hla + 1] = hla_out[OUT_P2]
                r[c_hla + 2] = hla_out[OUT_QBP]
                r[c_hla + 3] = hla_out[OUT_SPOOL]
            if n_brake:
                for e in range(4):
                    r[c_brake + e] = brk_out[BRK_O_IQ + e]
                    r[c_brake + 4 + e] = brk_out[BRK_O_FORCE + e]
                    r[c_brake + 8 + e] = brk_out[BRK_O_SPEED + e]
                r[c_brake + 12] = brk_out[BRK_O_FN]
            row += 1
            if k % n_pose == 0:
                if prow >= pos.shape[0]:
                    raise IndexError("run_block: more pose rows than the table holds")
                pose_t[prow] = k * dt
                for j in range(body_ids.shape[0]):
                    b = body_ids[j]
                    for c in range(3):
                        pos[prow, j, c] = xpos[b, c]
                    for c in range(4):
                        quat[prow, j, c] = xquat[b, c]
                prow += 1
            if io[IO_STOP] != 0.0:
                counters[CN_ROW] = row
                counters[CN_PROW] = prow
                counters[CN_STATUS] = STOPPED
                return k
        _call_void_pp(step2, m_addr, d_addr)
        k += 1
        if k > n_steps:
            counters[CN_ROW] = row
            counters[CN_PROW] = prow
            counters[CN_STATUS] = FINISHED
            return k
        _call_void_pp(step1, m_addr, d_addr)
        P.plant_step(qpos, qvel, ctrl, qadr, vadr, cadr, tendon_damping, dof_damping, wrap_prm, slip_tendon,
                     slip_wrap, rig_p, sa_p, tire_p, plant_state, dt, 0.0, 0.0, out)
        if k % n_ctrl == 0:
            counters[CN_ROW] = row
            counters[CN_PROW] = prow
            counters[CN_STATUS] = TICK
            return k


def sensor_matrix(sensors) -> np.ndarray:
    """(n, 6) rows phi00 phi01 phi10 phi11 gam0 gam1 of control/sensors.py Sensor objects."""
    return np.array([s.coefficients() for s in sensors], dtype=np.float64)
