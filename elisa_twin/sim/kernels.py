"""A block's base-step law as one compiled kernel, the same function in both inner loops.

    applied = law(table, dt, plant_out)        # N for a load actuator, N m for a brake

`table` lists the block's own arrays (its state, parameters, held commands and outputs, in the order of the
block's `ARRAYS`) as rows (address, n0, n1, n2); `plant_out` is the plant kernel's outputs of this base step
(plant.O_*). The law is a numba function; the Python loop calls it through `KernelBlock.step`, the compiled
loop through the block's `KERNEL`, a C entry (`ENTRY_SIGNATURE`) that unpacks the same table and calls the
same law: one definition of the behaviour, run on the same float64 values in the same order in both.

The block keeps its arrays for its lifetime (`reset` and `control` write into them, never rebind them), so
its table is made once (`KernelBlock.bind`) and both loops see every write. What the block records every
step is `RECORD`: an array of `ARRAYS` and the elements, in the order of its step-rate signals (signals.py).
docs/architecture.md shows a block added this way.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

#: the C entry of a kernel: (table address, table rows, dt [s], plant_out address, plant_out length) -> applied
ENTRY_SIGNATURE = types.float64(types.intp, types.intp, types.float64, types.intp, types.intp)


def array_table(arrays, names=None) -> np.ndarray:
    """(len(arrays), 4) int64 rows: the address and shape (address, n0, n1, n2) of each array. Each must be C-contiguous
    and writeable (a kernel writes into it); the table holds no reference, the caller keeps the arrays alive
    and must not rebind them while a kernel uses it."""
    table = np.zeros((len(arrays), 4), dtype=np.int64)
    for i, a in enumerate(arrays):
        if not (isinstance(a, np.ndarray) and a.flags.c_contiguous and a.flags.writeable and 1 <= a.ndim <= 3
                and a.dtype in (np.float64, np.int64)):
            what = names[i] if names else f"array {i}"
            raise ValueError(f"array_table: {what} must be a C-contiguous writeable 1-3-d float64 or int64 array")
        table[i, 0] = a.ctypes.data
        table[i, 1:1 + a.ndim] = a.shape
    return table


@intrinsic
def f64_ptr(typingctx, addr):
    """The address addr as a float64 pointer."""
    sig = types.CPointer(types.float64)(types.intp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
    return sig, codegen


@intrinsic
def i64_ptr(typingctx, addr):
    """The address addr as an int64 pointer."""
    sig = types.CPointer(types.int64)(types.intp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
    return sig, codegen


@intrinsic
def call_kernel(typingctx, fn, table_addr, n_rows, dt, out_addr, n_out):
    """Call the kernel C entry at address `fn` (ENTRY_SIGNATURE) and return what it applies."""
    sig = types.float64(types.intp, types.intp, types.intp, types.float64, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        i64, f64 = ir.IntType(64), ir.DoubleType()
        fnty = ir.FunctionType(f64, [i64, i64, f64, i64, i64])
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(fptr, list(args[1:]))
    return sig, codegen


@njit(cache=True)
def table_at(addr, n_rows):
    """The table at `addr` (a kernel's C entry receives it so)."""
    return carray(i64_ptr(addr), (n_rows, 4))


@njit(cache=True)
def vector_at(addr, n):
    return carray(f64_ptr(addr), (n,))


@njit(cache=True)
def f1(table, i):
    return carray(f64_ptr(table[i, 0]), (table[i, 1],))


@njit(cache=True)
def f2(table, i):
    return carray(f64_ptr(table[i, 0]), (table[i, 1], table[i, 2]))


@njit(cache=True)
def f3(table, i):
    return carray(f64_ptr(table[i, 0]), (table[i, 1], table[i, 2], table[i, 3]))


@njit(cache=True)
def i1(table, i):
    return carray(i64_ptr(table[i, 0]), (table[i, 1],))


@njit(cache=True)
def i2(table, i):
    return carray(i64_ptr(table[i, 0]), (table[i, 1], table[i, 2]))


class KernelBlock:
    """The base-step half of a block whose law is a kernel. A subclass sets

        ARRAYS: tuple[str, ...]                    the attributes holding its arrays, in the law's table order
        RECORD: tuple[str, tuple[int, ...]]        the array and elements recorded every step (may be empty)
        law = staticmethod(<njit law>)             law(table, dt, plant_out) -> applied
        KERNEL = <numba cfunc of ENTRY_SIGNATURE>  the same law for the compiled loop

    and calls `bind()` once its arrays exist. A subclass that overrides `step` has Python behaviour the
    kernel does not know: the compiled loop then refuses it (`kernel_of`) and the Python loop runs it."""

    ARRAYS: tuple[str, ...] = ()
    RECORD: tuple[str, tuple[int, ...]] = ("", ())

    def bind(self) -> None:
        self.arrays = tuple(getattr(self, name) for name in self.ARRAYS)     # kept alive with the block
        self.table = array_table(self.arrays, [f"{type(self).__name__}.{n}" for n in self.ARRAYS])
        name, index = self.RECORD
        self.record_source = getattr(self, name) if name else np.zeros(0)
        self.record_index = np.array(index, dtype=np.int64)

    def step(self, dt: float, plant_out: np.ndarray) -> float:
        """One base step: the law on this block's arrays."""
        return self.law(self.table, dt, plant_out)

    def step_signal_values(self) -> list[float]:
        """The signals recorded every step (RECORD), now."""
        return self.record_source[self.record_index].tolist()

    def tick_signal_values(self) -> tuple[float, ...]:
        """The signals set at the controller tick and held until the next (after RECORD's in SIGNALS)."""
        return ()

    def signal_values(self) -> tuple[float, ...]:
        """Every signal of SIGNALS, now."""
        return (*self.step_signal_values(), *self.tick_signal_values())


def kernel_of(block) -> int | None:
    """The address of the block's kernel C entry, or None when the compiled loop cannot run it (not a
    KernelBlock, or one whose `step` is overridden in Python)."""
    if not isinstance(block, KernelBlock) or type(block).step is not KernelBlock.step:
        return None
    return int(type(block).KERNEL.address)
