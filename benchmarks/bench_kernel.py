"""Benchmark of the kernel's strip integral (docs/model-notes.md "Numerics of the kernel"), old vs new in ONE run.

The pose of ``benchmarks/profile_table.py`` (S1002 / 60E1 1:40, Y = 3 mm, yaw 0.02, approach 0.08 mm below
rigid contact, right wheel, model MKP-YAW-3D):
- ``pairs``: the strip-target pairs of ``mkp_core.mkp_core`` on that wheel's cropped axis (16 strips x 8
  targets), each timed as one call of ``kernel.strip_integral`` (the table, "new") and of
  ``kernel.strip_integral_split`` (the former singular-split quadrature of order 5, "old": until this
  change the rule ``strip_integral`` ran), ns per call, in one compiled loop each, interleaved blocks; and
  the same pairs as mkp_core sums them since session 15, per target through ``kernel.strip_sums`` (its
  table pairs in one vectorised loop), "sums", ns per pair;
- ``mkp_core``: one patch (``mkp_core.mkp_core`` on the cropped axis, as profile_table's "model");
- ``hot_step``: ``HotPath.step`` per wheel (both wheels / 2, as benchmarks/bench_table.py).
With ``--old-tree DIR`` (a checkout of the code before the change, e.g. ``git archive main | tar -x -C DIR``)
the last two also run in a worker process on DIR's code, block by block interleaved with this process's
(the old mkp_core cannot share a process with the new one: same module names), so the ratios old / new
come from one run.  Medians of the blocks' medians.

Usage: ``.venv/bin/python benchmarks/bench_kernel.py [--quick] [--old-tree DIR]``; ``main(quick) -> list[dict]``
for benchmarks/run_all.py (pairs and the in-process figures; no worker).  Timings are not pass/fail.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parent))   # timing.py
if __name__ == "__main__" and "--worker" in sys.argv:   # the worker imports the code of the old tree
    sys.path.insert(0, sys.argv[sys.argv.index("--worker") + 1])
else:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from timing import median_us, profile_pose  # noqa: E402


def _setup() -> dict[str, Callable[[], object]]:
    """The timed closures on the profile pose (``timing.profile_pose``): "mkp_core" (one patch) and
    "hot_step" (one wheelset pose)."""
    c = profile_pose()
    hp, P, crop = c["hp"], c["P"], c["crop"]
    return {"mkp_core": c["model"], "hot_step": lambda: hp.step(*P), "_crop": lambda: crop}


def pairs_of(crop: list[np.ndarray], out: tuple) -> np.ndarray:
    """The (A, c, u1, u2) of every strip-target pair mkp_core evaluated (mm), from its strips and targets."""
    strips, targets = out[1], out[2]
    y, xd = crop[0], crop[1]
    rows = []
    for ty in targets[:, 0]:
        txd = float(np.interp(ty, y, xd))
        for s in strips:
            rows.append((s[3], s[4] - txd, s[0] - ty, s[1] - ty))
    return np.ascontiguousarray(np.array(rows))




def rows_of(crop: list[np.ndarray], out: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The strips' rows (lo, hi, a, xd) and the targets' rows (y, x, I) of ``kernel.strip_sums`` for the pairs of
    ``pairs_of`` (mm)."""
    strips, targets = out[1], out[2]
    S = np.ascontiguousarray(np.array([strips[:, 0], strips[:, 1], strips[:, 3], strips[:, 4]]))
    T = np.zeros((3, targets.shape[0]))
    T[0] = targets[:, 0]
    T[1] = np.interp(T[0], crop[0], crop[1])
    return S, T


def _sums_loop():
    from numba import njit

    from mkpyaw_ros.models.kernel import strip_sums

    @njit(cache=False)
    def run(S, T, reps):
        for _ in range(reps):
            strip_sums(S, 0, S.shape[1], T, 0, T.shape[1])
    return run


def _pair_loops():
    from numba import njit

    from mkpyaw_ros.models.kernel import GAUSS, strip_integral, strip_integral_split

    def loop(pair):
        """A compiled loop of ``reps`` passes of ``pair`` over the rows (A, c, u1, u2) of P."""
        @njit(cache=False)
        def run(P, reps, t8, w8, t5, w5, t3, w3):
            s = 0.0
            for _ in range(reps):
                for k in range(P.shape[0]):
                    s += pair(P[k, 0], P[k, 1], P[k, 2], P[k, 3], 5, t8, w8, t5, w5, t3, w3)
            return s
        return run

    run_new, run_old = loop(strip_integral), loop(strip_integral_split)
    return (lambda P, r: run_new(P, r, *GAUSS)), (lambda P, r: run_old(P, r, *GAUSS))


def _worker(root: str) -> None:
    """Serve "NAME N" lines on stdin with the median (us) of N calls of NAME of ``_setup`` on root's code."""
    fns = _setup()
    for k in ("mkp_core", "hot_step"):
        fns[k]()
    print("ready", flush=True)
    for line in sys.stdin:
        name, n = line.split()
        print(median_us(fns[name], int(n)), flush=True)


def main(quick: bool = False, old_tree: str | None = None) -> list[dict]:
    fns = _setup()
    crop = fns["_crop"]()
    P = pairs_of(crop, fns["mkp_core"]())   # type: ignore[arg-type]
    new, old = _pair_loops()
    S, T = rows_of(crop, fns["mkp_core"]())   # type: ignore[arg-type]
    sums = _sums_loop()
    reps = 20 if quick else 100
    blocks = 5 if quick else 15
    new(P, 1), old(P, 1), sums(S, T, 1)
    pair_ns: dict[str, list[float]] = {"new": [], "old": [], "sums": []}
    for _ in range(blocks):
        for name, fn in (("new", lambda r: new(P, r)), ("old", lambda r: old(P, r)), ("sums", lambda r: sums(S, T, r))):
            t = time.perf_counter()
            fn(reps)
            pair_ns[name].append((time.perf_counter() - t) / (reps * P.shape[0]) * 1e9)
    worker = None
    if old_tree:
        worker = subprocess.Popen([sys.executable, __file__, "--worker", old_tree], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True, cwd=old_tree,
                                  env={**os.environ, "PYTHONPATH": old_tree})
        assert worker.stdout is not None and worker.stdin is not None
        if worker.stdout.readline().strip() != "ready":
            raise RuntimeError("the old-tree worker did not start")
    n = 200 if quick else 1000
    times: dict[str, list[float]] = {f"{k}_{v}": [] for k in ("mkp_core", "hot_step") for v in ("new", "old")}
    for _ in range(3 if quick else 7):
        for k in ("mkp_core", "hot_step"):
            times[f"{k}_new"].append(median_us(fns[k], n))
            if worker is not None:
                worker.stdin.write(f"{k} {n}\n")   # type: ignore[union-attr]
                worker.stdin.flush()               # type: ignore[union-attr]
                times[f"{k}_old"].append(float(worker.stdout.readline()))   # type: ignore[union-attr]
    if worker is not None:
        worker.stdin.close()   # type: ignore[union-attr]
        worker.wait(timeout=30)
    med = {k: statistics.median(v) for k, v in {**pair_ns, **times}.items() if v}
    row: dict[str, object] = {"bench": "kernel", "case": "profile pose (Y=3, psi=0.02, right wheel)",
                              "pairs": int(P.shape[0]), "pair_new_ns": round(med["new"], 1),
                              "pair_old_ns": round(med["old"], 1), "pair_old/new": round(med["old"] / med["new"], 2),
                              "pair_sums_ns": round(med["sums"], 1),
                              "pair_new/sums": round(med["new"] / med["sums"], 2),
                              "mkp_core_new_us": round(med["mkp_core_new"], 2),
                              "hot_step_per_wheel_new_us": round(med["hot_step_new"] / 2.0, 2)}
    if worker is not None:
        row.update({"mkp_core_old_us": round(med["mkp_core_old"], 2),
                    "hot_step_per_wheel_old_us": round(med["hot_step_old"] / 2.0, 2),
                    "mkp_core_old/new": round(med["mkp_core_old"] / med["mkp_core_new"], 2),
                    "hot_step_old/new": round(med["hot_step_old"] / med["hot_step_new"], 2)})
    row["loadavg"] = Path("/proc/loadavg").read_text().split()[0]
    return [row]


if __name__ == "__main__":
    if "--worker" in sys.argv:
        _worker(sys.argv[sys.argv.index("--worker") + 1])
    else:
        ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
        ap.add_argument("--quick", action="store_true")
        ap.add_argument("--old-tree", help="a checkout of the code before the change (worker process)")
        args = ap.parse_args()
        for r in main(args.quick, args.old_tree):
            print(json.dumps(r))
