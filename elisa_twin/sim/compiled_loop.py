"""The compiled inner loop: the twin's per-base-step physics between two controller ticks in one numba
call around MuJoCo's C step (docs/design.md §2 rule 6; docs/architecture.md). `loop.Twin.run` wires it; this module only
knows plain arrays and the blocks' kernels (kernels.py).

Each base step k, in the order of `loop.py` (whose Python loop stays as the reference path):

    mj_step1(m, d)                                    MuJoCo's C library, called through its address
    plant_step(...)                                   tire, shock absorber, rolling resistance (plant.py)
    -- every n_ctrl steps: return to Python for the controller tick (sequencer, force and position
       loops, anti-skid, brake control, drum drive, faults, protections); the blocks' `control` writes
       their held commands into their own arrays, Python the loop's into `io` and the held record
       values into `held_vals` --
    blocks            each block's kernel, through its C entry, in the loop's order (load actuator, then
                      brake), its result into its MuJoCo control; the law is the block's (kernels.py)
    ctrl              the drum motor torque
    record            every n_rec steps a row (`record_row`, the Python loop's too, then the blocks' RECORD
                      elements), every n_pose steps the body poses; a row after which the run ends
                      (io[IO_STOP]) returns before mj_step2, as the Python loop breaks there
    mj_step2(m, d)

The kernels are the blocks' own laws on the blocks' own arrays: this module holds no block behaviour,
and a block it can run is any `kernels.KernelBlock` (`kernels.kernel_of`). Every operation is the Python
path's, in its order, on the same float64 values (no fastmath), so the two paths give bit-identical
signals (tests/system/test_system_inner_loop.py).

Why a loop around MuJoCo's C step and not a control callback, what it costs per step, its caveats (the GIL,
numba's bounds and cache, the array table): docs/architecture.md. The record columns are addressed by name
in loop.py (from signals.py) and passed in as indices; the arrays reach `run_block` as one table of their
addresses and shapes (`kernels.array_table`), so the run's session keeps them alive (`loop.Twin._compiled_arrays`) and
a component must not rebind one during it.
"""

from __future__ import annotations

import ctypes
import glob
import os

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

from elisa_twin.sim import kernels as K
from elisa_twin.sim import plant as P

# ---- io: scalars shared between the Python tick and the compiled steps (float64 slots) -------------
(IO_MOTOR,          # drum motor torque [N m] (set by the tick)
 IO_STOP,           # 1: the run ends after the next recorded row (end_when_done and done / halted)
 IO_N) = range(3)

# ---- ints: sizes, indices and the rates -------------------------------------------------------------
(IN_N_STEPS, IN_N_CTRL, IN_N_REC, IN_N_POSE, IN_SLIP_TENDON, IN_SLIP_WRAP, IN_C_JOINT, IN_FLY_QADR,
 IN_C_TIME, IN_C_FORCE_HLA, IN_C_BRAKE_TORQUE,  # record columns (loop.SIGNALS order, by name in loop.py)
 IN_N) = range(12)

# ---- blocks: one row per block, in the order their kernels run --------------------------------------
(B_KERNEL,          # address of the kernel's C entry (kernels.ENTRY_SIGNATURE)
 B_TABLE,           # address of the block's array table, and its rows
 B_TABLE_ROWS,
 B_CTRL,            # the MuJoCo control the kernel's result goes to
 B_REC_SRC,         # RECORD: address and length of the recorded array, address of the element indices,
 B_REC_SRC_N,       # their number, the first record column
 B_REC_IDX,
 B_REC_N,
 B_REC_COL,
 B_N) = range(10)

# ---- counters: where the block left the run ---------------------------------------------------------
CN_ROW, CN_PROW, CN_STATUS, CN_N = 0, 1, 2, 3
TICK, FINISHED, STOPPED = 0, 1, 2         # CN_STATUS: a controller tick is due / k > n_steps / stopped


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
#: name, dtype, ndim of each, in the order of the AR_* rows. Why a table and not 30 array arguments: numba
#: unboxes every array argument of a call (its type, a MemInfo made and freed: ~0.12 us each), ~4 us per
#: controller tick for 30 arrays; one table of their addresses is one argument.
ARRAYS = (
    ("step_fns", np.int64, 1), ("mj_addr", np.int64, 1), ("ints", np.int64, 1), ("io", np.float64, 1),
    ("qpos", np.float64, 1), ("qvel", np.float64, 1), ("ctrl", np.float64, 1),
    ("qadr", np.int64, 1), ("vadr", np.int64, 1), ("cadr", np.int64, 1),
    ("tendon_damping", np.float64, 1), ("dof_damping", np.float64, 1), ("wrap_prm", np.float64, 1),
    ("rig_p", np.float64, 1), ("sa_p", np.float64, 1), ("tire_p", np.float64, 1), ("plant_state", np.float64, 1),
    ("out", np.float64, 1), ("plant_cols", np.int64, 2), ("blocks", np.int64, 2),
    ("rows", np.float64, 2), ("held_cols", np.int64, 1), ("held_vals", np.float64, 1),
    ("xpos", np.float64, 2), ("xquat", np.float64, 2), ("body_ids", np.int64, 1),
    ("pos", np.float64, 3), ("quat", np.float64, 3), ("pose_t", np.float64, 1), ("counters", np.int64, 1),
)
(AR_STEP_FNS, AR_MJ_ADDR, AR_INTS, AR_IO, AR_QPOS, AR_QVEL, AR_CTRL, AR_QADR, AR_VADR, AR_CADR,
 AR_TENDON_DAMPING, AR_DOF_DAMPING, AR_WRAP_PRM, AR_RIG_P, AR_SA_P, AR_TIRE_P, AR_PLANT_STATE, AR_OUT,
 AR_PLANT_COLS, AR_BLOCKS, AR_ROWS, AR_HELD_COLS, AR_HELD_VALS, AR_XPOS, AR_XQUAT, AR_BODY_IDS,
 AR_POS, AR_QUAT, AR_POSE_T, AR_COUNTERS) = range(len(ARRAYS))
assert all(globals()["AR_" + name.upper()] == i for i, (name, _, _) in enumerate(ARRAYS))


def array_table(arrays: dict[str, np.ndarray]) -> np.ndarray:
    """run_block's `arrays`: kernels.array_table of ARRAYS, each checked for its dtype and ndim."""
    if list(arrays) != [name for name, _, _ in ARRAYS]:
        raise ValueError(f"array_table: needs the arrays {', '.join(name for name, _, _ in ARRAYS)} in that order")
    for name, dtype, ndim in ARRAYS:
        a = arrays[name]
        if not (isinstance(a, np.ndarray) and a.dtype == dtype and a.ndim == ndim):
            raise ValueError(f"array_table: {name} must be a {ndim}-d {np.dtype(dtype)} array")
    return K.array_table(list(arrays.values()), list(arrays))


def block_table(blocks, ctrl_indices, record_columns) -> np.ndarray:
    """run_block's `blocks`: one row per kernel block (kernels.KernelBlock), in the order they run."""
    table = np.zeros((len(blocks), B_N), dtype=np.int64)
    for row, block, ci, col in zip(table, blocks, ctrl_indices, record_columns):
        kernel = K.kernel_of(block)
        if kernel is None:
            raise ValueError(f"block_table: {type(block).__name__} has no kernel the compiled loop can run")
        row[B_KERNEL], row[B_TABLE], row[B_TABLE_ROWS], row[B_CTRL] = (kernel, block.table.ctypes.data,
                                                                       block.table.shape[0], ci)
        src, idx = block.record_source, block.record_index
        row[B_REC_SRC], row[B_REC_SRC_N] = src.ctypes.data, src.shape[0]
        row[B_REC_IDX], row[B_REC_N], row[B_REC_COL] = idx.ctypes.data, idx.shape[0], col
    return table


@njit(cache=True)
def record_row(r, t, held_cols, held_vals, ctrl, cadr, out, plant_cols, qpos, qadr, fly_qadr, c_joint, c_time,
               c_force_hla, c_brake_torque):
    """One recorded row's loop columns (both inner loops): the time, the held tick values, the HLA force
    and the brake torque applied, the plant outputs (loop.PLANT_SIGNALS: column, plant output), the joints."""
    r[c_time] = t
    for j in range(held_cols.shape[0]):
        r[held_cols[j]] = held_vals[j]
    r[c_force_hla] = ctrl[cadr[P.A_HLA]]
    r[c_brake_torque] = -ctrl[cadr[P.A_BRAKE]]
    for j in range(plant_cols.shape[0]):
        r[plant_cols[j, 0]] = out[plant_cols[j, 1]]
    for j in range(7):
        r[c_joint + j] = qpos[qadr[j]]
    r[c_joint + 7] = qpos[fly_qadr] if fly_qadr >= 0 else 0.0


@njit(cache=True)
def record_pose(pos, quat, xpos, xquat, body_ids):
    """One pose row (both inner loops): the moving bodies' positions and orientations."""
    for j in range(body_ids.shape[0]):
        b = body_ids[j]
        for c in range(3):
            pos[j, c] = xpos[b, c]
        for c in range(4):
            quat[j, c] = xquat[b, c]


@njit(cache=True)
def _record_blocks(r, blocks):
    """Each block's RECORD elements into its columns."""
    for b in range(blocks.shape[0]):
        n = blocks[b, B_REC_N]
        if n:
            src = carray(K.f64_ptr(blocks[b, B_REC_SRC]), (blocks[b, B_REC_SRC_N],))
            idx = carray(K.i64_ptr(blocks[b, B_REC_IDX]), (n,))
            col = blocks[b, B_REC_COL]
            for j in range(n):
                r[col + j] = src[idx[j]]


@njit(cache=True)
def run_block(begin, k, dt, arrays):
    """Advance the run from base step k to the next controller tick (or the end); returns that step.

    begin: step k has not started (mj_step1 and the plant kernel are run first; the block then returns
    for the tick at k). Otherwise the tick at k is done: the blocks' kernels, the record, mj_step2 of k,
    then steps k+1, ... up to the mj_step1 and plant kernel of the next tick's step. `arrays` is the table
    of `array_table` (ARRAYS): counters holds the next row / pose row and the status (TICK, FINISHED,
    STOPPED). step_fns = (mj_step1, mj_step2) addresses, mj_addr = (MjModel, MjData) addresses; the
    arrays qpos ... xquat are views of the same MjModel / MjData.
    """
    step_fns = K.i1(arrays, AR_STEP_FNS)
    mj_addr = K.i1(arrays, AR_MJ_ADDR)
    ints = K.i1(arrays, AR_INTS)
    io = K.f1(arrays, AR_IO)
    ctrl = K.f1(arrays, AR_CTRL)
    cadr = K.i1(arrays, AR_CADR)
    out = K.f1(arrays, AR_OUT)
    blocks = K.i2(arrays, AR_BLOCKS)
    counters = K.i1(arrays, AR_COUNTERS)
    step2 = step_fns[1]
    m_addr, d_addr = mj_addr[0], mj_addr[1]
    n_steps, n_ctrl, n_rec = ints[IN_N_STEPS], ints[IN_N_CTRL], ints[IN_N_REC]
    out_addr, n_out = arrays[AR_OUT, 0], out.shape[0]
    i_motor = cadr[P.A_MOTOR]
    if begin:
        _step1_and_plant(arrays, dt)
        counters[CN_STATUS] = TICK
        return k
    while True:
        for b in range(blocks.shape[0]):
            ctrl[blocks[b, B_CTRL]] = K.call_kernel(blocks[b, B_KERNEL], blocks[b, B_TABLE], blocks[b, B_TABLE_ROWS],
                                                    dt, out_addr, n_out)
        ctrl[i_motor] = io[IO_MOTOR]
        if k % n_rec == 0:
            _record_step(arrays, k, dt)
            if io[IO_STOP] != 0.0:
                counters[CN_STATUS] = STOPPED
                return k
        _call_void_pp(step2, m_addr, d_addr)
        k += 1
        if k > n_steps:
            counters[CN_STATUS] = FINISHED
            return k
        _step1_and_plant(arrays, dt)
        if k % n_ctrl == 0:
            counters[CN_STATUS] = TICK
            return k


@njit(cache=True)
def _step1_and_plant(arrays, dt):
    """mj_step1 of the step, then the plant kernel on its state (forces into ctrl, implicit dampings)."""
    step_fns = K.i1(arrays, AR_STEP_FNS)
    mj_addr = K.i1(arrays, AR_MJ_ADDR)
    ints = K.i1(arrays, AR_INTS)
    _call_void_pp(step_fns[0], mj_addr[0], mj_addr[1])
    P.plant_step(K.f1(arrays, AR_QPOS), K.f1(arrays, AR_QVEL), K.f1(arrays, AR_CTRL), K.i1(arrays, AR_QADR),
                 K.i1(arrays, AR_VADR), K.i1(arrays, AR_CADR), K.f1(arrays, AR_TENDON_DAMPING),
                 K.f1(arrays, AR_DOF_DAMPING), K.f1(arrays, AR_WRAP_PRM), ints[IN_SLIP_TENDON], ints[IN_SLIP_WRAP],
                 K.f1(arrays, AR_RIG_P), K.f1(arrays, AR_SA_P), K.f1(arrays, AR_TIRE_P),
                 K.f1(arrays, AR_PLANT_STATE), dt, 0.0, 0.0, K.f1(arrays, AR_OUT))


@njit(cache=True)
def _record_step(arrays, k, dt):
    """The record of step k: the next row (the loop's columns, the blocks' RECORD elements) and, every
    pose period, the next pose row; counters' row and pose row advance."""
    ints = K.i1(arrays, AR_INTS)
    counters = K.i1(arrays, AR_COUNTERS)
    rows = K.f2(arrays, AR_ROWS)
    pos = K.f3(arrays, AR_POS)
    row, prow = counters[CN_ROW], counters[CN_PROW]
    if row >= rows.shape[0]:                  # numba checks no bounds: never write past the table
        raise IndexError("run_block: more recorded rows than the table holds")
    r = rows[row]
    record_row(r, k * dt, K.i1(arrays, AR_HELD_COLS), K.f1(arrays, AR_HELD_VALS), K.f1(arrays, AR_CTRL),
               K.i1(arrays, AR_CADR), K.f1(arrays, AR_OUT), K.i2(arrays, AR_PLANT_COLS), K.f1(arrays, AR_QPOS),
               K.i1(arrays, AR_QADR), ints[IN_FLY_QADR], ints[IN_C_JOINT], ints[IN_C_TIME], ints[IN_C_FORCE_HLA],
               ints[IN_C_BRAKE_TORQUE])
    _record_blocks(r, K.i2(arrays, AR_BLOCKS))
    counters[CN_ROW] = row + 1
    if k % ints[IN_N_POSE] == 0:
        if prow >= pos.shape[0]:
            raise IndexError("run_block: more pose rows than the table holds")
        record_pose(pos[prow], K.f3(arrays, AR_QUAT)[prow], K.f2(arrays, AR_XPOS), K.f2(arrays, AR_XQUAT),
                    K.i1(arrays, AR_BODY_IDS))
        K.f1(arrays, AR_POSE_T)[prow] = k * dt
        counters[CN_PROW] = prow + 1
