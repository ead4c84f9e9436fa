"""Sampling profile of the hot path by compiled function (Linux ``perf``; docs/table.md "Sixth pass").

numba's compiled code has no symbols, so ``perf report`` shows bare addresses.  This driver compiles the
package's numba functions afresh (a new, empty ``NUMBA_CACHE_DIR``: a library loaded from numba's cache
has no LLVM module to list), writes ``/tmp/perf-<pid>.map`` (perf's map of JIT code: start, size, name)
for every function of every compiled ``mkpyaw_ros`` dispatcher, prints READY and then runs
``HotPath.step`` at one pose (S1002 / 60E1 1:40, ``dz`` mm below rigid contact) for ``seconds``:

    NUMBA_CACHE_DIR=$(mktemp -d) .venv/bin/python benchmarks/perf_map.py 0 0.05 0.08 20 &
    # after READY:
    perf record -F 4000 -p $! -o /tmp/perf.data -- sleep 8
    perf report -i /tmp/perf.data --sort sym

Usage: ``perf_map.py Y_mm psi_rad dz_mm seconds``.  Not a benchmark (no timing is reported): where the
time goes, by function, to pick the next lever.
"""
from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import profile_pose  # noqa: E402


def write_perf_map(prefix: str = "mkpyaw_ros") -> int:
    """Write /tmp/perf-<pid>.map for every function compiled by the numba dispatchers of the loaded modules
    named ``prefix``*; the number of entries (0 when the code came from numba's on-disk cache)."""
    from numba.core.dispatcher import Dispatcher

    names: dict[int, str] = {}
    for mname, mod in list(sys.modules.items()):
        if not mname.startswith(prefix):
            continue
        for obj in list(vars(mod).values()):
            if not isinstance(obj, Dispatcher):
                continue
            for cres in obj.overloads.values():
                module = getattr(cres.library, "_final_module", None)
                if module is None:
                    continue
                for fn in module.functions:
                    if not fn.is_declaration:
                        addr = cres.library.get_pointer_to_function(fn.name)
                        if addr:
                            names[addr] = fn.name
    addrs = sorted(names)
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for i, a in enumerate(addrs):
            size = addrs[i + 1] - a if i + 1 < len(addrs) and addrs[i + 1] - a < 1 << 20 else 4096
            fh.write(f"{a:x} {size:x} {names[a]}\n")
    return len(addrs)


def main(Y: float, psi: float, dz: float, seconds: float) -> None:
    case = profile_pose()           # the profiling set-up of profile_table.py (its geometry and hot path)
    cg, hp = case["cg"], case["hp"]
    rc = cg.rigid_contact(Y, psi)
    P = (Y, rc.vertical_mm + dz, rc.roll_rad, psi)
    for _ in range(1000):
        hp.step(*P)
    n = write_perf_map()
    print(f"READY ({n} functions in /tmp/perf-{os.getpid()}.map)", flush=True)
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        for _ in range(1000):
            hp.step(*P)


if __name__ == "__main__":
    try:
        args = [float(a) for a in sys.argv[1:]]
    except ValueError as exc:
        sys.exit(f"perf_map.py: {exc} (arguments: Y_mm psi_rad dz_mm seconds)")
    if len(args) != 4 or not all(map(math.isfinite, args)):
        sys.exit(__doc__)
    main(*args)
