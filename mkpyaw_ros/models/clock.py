"""A monotonic clock inside compiled code: ``monotonic_s()`` reads ``clock_gettime(CLOCK_MONOTONIC)`` in
seconds, the clock of ``time.perf_counter`` on Linux, so that a compiled loop can time its own steps
against a ``perf_counter()`` taken in Python (``models.hot_vehicle``).  The call is a symbol reference
resolved when the code is loaded (as numba's own libm calls), so the functions that use it stay in
numba's on-disk cache.

``PERF_COUNTER_IS_MONOTONIC``: whether ``time.perf_counter`` is that clock on this system; where it is not,
callers must not mix the two (``models.hot_vehicle.BATCH_CLOCK``).
"""
from __future__ import annotations

import sys
import time

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: Linux's clock id of CLOCK_MONOTONIC (time.CLOCK_MONOTONIC where the time module has it)
CLOCK_MONOTONIC = int(getattr(time, "CLOCK_MONOTONIC", 1))

#: time.perf_counter reads CLOCK_MONOTONIC (Linux); elsewhere the compiled clock is not used
PERF_COUNTER_IS_MONOTONIC = (sys.platform.startswith("linux")
                             and "CLOCK_MONOTONIC" in time.get_clock_info("perf_counter").implementation
                             and "RAW" not in time.get_clock_info("perf_counter").implementation)

__all__ = ["monotonic_s", "CLOCK_MONOTONIC", "PERF_COUNTER_IS_MONOTONIC"]


@intrinsic
def monotonic_s(typingctx):  # type: ignore[no-untyped-def]
    """``clock_gettime(CLOCK_MONOTONIC)`` in seconds (float64), callable from compiled code only."""
    sig = types.float64()

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        i64 = ir.IntType(64)
        timespec = ir.LiteralStructType([i64, i64])     # struct timespec {time_t tv_sec; long tv_nsec;} (LP64)
        fnty = ir.FunctionType(ir.IntType(32), [ir.IntType(32), timespec.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        ts = cgutils.alloca_once(builder, timespec)
        builder.call(fn, [ir.Constant(ir.IntType(32), CLOCK_MONOTONIC), ts])
        sec = builder.load(cgutils.gep_inbounds(builder, ts, 0, 0))
        nsec = builder.load(cgutils.gep_inbounds(builder, ts, 0, 1))
        d = ir.DoubleType()
        return builder.fadd(builder.sitofp(sec, d), builder.fmul(builder.sitofp(nsec, d), ir.Constant(d, 1e-9)))

    return sig, codegen
