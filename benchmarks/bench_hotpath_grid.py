"""The node's per-wheel hot-path time over the paper's pose grid, not at one pose (issue 12's per-wheel targets).

bench_hotpath.py times three chosen poses against another tree. A pose where `mkp-yaw-3d`'s residual-level rule
acts costs a second solve, so one pose says little about what the node spends over a run.  Here: S1002 and the
measured wheel Car7216 on 60E1 1:40, Y = -6 ... 6 mm x psi = 0 ... 0.05 rad (step 0.5 mm x 0.01 rad; ``--quick``
1 mm x 0.025 rad), 0.08 mm below rigid contact (approach from the pose, mode penetration).  Per pose, for the
node's default `mkp-yaw-3d` and the published `mkp-yaw` in turn, three times: the smallest of the three medians
of 25 `HotPath.step` calls (both wheels, after 5 warm-up calls) / 2 = per wheel (the machine's speed swings
within seconds).  Poses are split by the direct path's patch count
(`contact.solve_wheel` with `mkp-yaw-3d`, the larger of both wheels): one patch per wheel, or two and more.
Rows: median / p75 / p90 / max per wheel over the poses the hot path serves, the served count, and the median
over the poses of the per-pose ratio `mkp-yaw-3d` / `mkp-yaw` (what survives the machine's phase: its speed
here swings by 1.5x over minutes).  Timings are not pass/fail: read the medians against the targets (one patch
<= 25 us, two <= 50 us) with the load beside them, and the two models side by side in the same run.

Usage: ``.venv/bin/python benchmarks/bench_hotpath_grid.py [--quick]`` (~15 s with the contact tables cached, a first
build adds ~1 min per wheel; ``--quick`` ~5 s);
``main(quick) -> list[dict]`` (run_all.py area "hotpath_grid").
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

MODELS = ("mkp-yaw-3d", "mkp-yaw")
WHEELS = ("S1002", "measured_wheel_Car7216")
APPROACH_MM = 0.08
REPS = 25
PASSES = 3


def _grid(quick: bool) -> list[tuple[float, float]]:
    ys = np.round(np.arange(-6.0, 6.0001, 1.0 if quick else 0.5), 4)
    ps = np.round(np.arange(0.0, 0.05001, 0.025 if quick else 0.01), 4)
    return [(float(y), float(p)) for y in ys for p in ps]


def _per_wheel_us(hp, P: tuple[float, float, float, float]) -> tuple[float, bool]:
    served = hp.step(*P)
    for _ in range(5):
        hp.step(*P)
    ts = np.empty(REPS)
    for k in range(REPS):
        t0 = time.perf_counter()
        hp.step(*P)
        ts[k] = time.perf_counter() - t0
    return float(np.median(ts)) * 1e6 / 2.0, served


def main(quick: bool = False) -> list[dict]:
    from mkpyaw_ros.contact import solve_wheel
    from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
    from mkpyaw_ros.geometry.table import TabulatedGeometry, cached_table
    from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, parse_cant
    from mkpyaw_ros.models.hot_path import HotPath

    rows: list[dict] = []
    for wheel in WHEELS[:1] if quick else WHEELS:
        cg = ContactGeometry(wheel, wheel, "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:40")))
        tg = TabulatedGeometry(cg, cached_table(cg)[0])
        hps = {m: HotPath(tg, m) for m in MODELS}
        times: dict[tuple[str, bool], list[float]] = {(m, one): [] for m in MODELS for one in (True, False)}
        ratios: dict[bool, list[float]] = {True: [], False: []}   # per pose: MODELS[0] / MODELS[1]
        poses = _grid(quick)
        for Y, psi in poses:
            rc = cg.rigid_contact(Y, psi)
            P = (Y, rc.vertical_mm + APPROACH_MM, rc.roll_rad, psi)
            g = cg.evaluate(WheelsetPose(*P))
            one = max(len(solve_wheel(g[s], MODELS[0]).patches) for s in ("left", "right")) == 1
            best = {m: np.inf for m in MODELS}
            for _ in range(PASSES):     # the models in turn, PASSES times; the smaller median of each model
                for m, hp in hps.items():
                    us, served = _per_wheel_us(hp, P)
                    best[m] = min(best[m], us) if served else np.nan
            for m in MODELS:
                if np.isfinite(best[m]):
                    times[(m, one)].append(best[m])
            if all(np.isfinite(best[m]) for m in MODELS):
                ratios[one].append(best[MODELS[0]] / best[MODELS[1]])
        for (m, one), v in times.items():
            if not v:
                continue
            a = np.array(v)
            kind = "one patch" if one else "two or more patches"
            rows.append({"bench": "hotpath_grid", "case": f"{wheel}, {m}, {kind} per wheel: per-wheel hot-path time "
                         f"over {a.size} served poses of {len(poses)}",
                         "median_us": float(np.median(a)), "p75_us": float(np.percentile(a, 75)),
                         "p90_us": float(np.percentile(a, 90)), "max_us": float(a.max()), "served": int(a.size)})
        for one, r in ratios.items():
            if r:
                rows.append({"bench": "hotpath_grid", "case": f"{wheel}: {MODELS[0]} / {MODELS[1]} per pose, "
                             f"{'one patch' if one else 'two or more patches'} per wheel (median over the poses)",
                             "ratio": float(np.median(r)), "poses": len(r)})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    for r in main(ap.parse_args().quick):
        print("  ".join(f"{k}={v:.3f}" if k == "ratio" else f"{k}={v:.1f}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in r.items() if k != "bench"))
