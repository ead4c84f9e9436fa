"""Benchmark of the contact-table hot path (docs/table.md) against the direct path and KVM, in ONE run.

Per case (S1002 / 60E1 1:40, rigid contact, approach 0.08 mm on both wheels, after JIT warm-up), for the
model the table serves, MODEL = "mkp-yaw-3d":
- ``direct_wheel``: one wheel, ``contact.solve_wheel(ContactGeometry.wheel(pose, side), MODEL)`` (the
  general path's per-wheel call), averaged over the two wheels;
- ``direct_wheelset_cdr``: both wheels + ``engine.convert.wheel_to_si`` + ``session.cdr`` encoding (what the
  node's pose callback computes, without ROS);
- ``hot_wheelset``: ``HotPath.step`` (both wheels in one compiled call, R(y) from the table);
- ``hot_wheelset_cdr``: ``HotPath.encode`` (the same plus the WheelsetContact bytes);
- ``hot_per_wheel`` = hot_wheelset / 2 (the issue's "per wheel including geometry" figure);
- ``hot_published_per_wheel``: the same for the published "mkp-yaw" (R = R_w / cos(theta_c), no table);
- ``kvm_wheel``: KVM 0.2 mm, one wheel (right).
Two-patch cases (``TWO_PATCH_CASES``, docs/table.md "Two contact regions"): a wheel with two contact points
served by the hot path, per wheel hot vs direct in the same run: two regions the <4 / 4-8 mm rule combines
(one plane, O's whole axis within the group's limits) and two separate regions (each in its own plane, mode
"penetration", 0.08 mm below rigid contact); ``kind`` names which the general path does.
Medians of interleaved blocks (load bursts of the shared machine hit all alike); ratios in the same run.

Usage: ``.venv/bin/python benchmarks/bench_table.py [--quick]``; ``main(quick) -> list[dict]`` for run_all.
Timings are not pass/fail.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_us  # noqa: E402

from mkpyaw_ros.contact import solve_wheel  # noqa: E402
from mkpyaw_ros.engine.convert import wheel_to_si  # noqa: E402
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry  # noqa: E402
from mkpyaw_ros.geometry.table import ContactTable, TabulatedGeometry  # noqa: E402
from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, parse_cant  # noqa: E402
from mkpyaw_ros.models.hot_path import W_N, HotPath  # noqa: E402
from mkpyaw_ros.session import cdr  # noqa: E402

CASES = [(3.0, 0.02, "one patch per wheel, tread"), (0.0, 0.05, "one patch, yaw 0.05"),
         (6.0, 0.0, "right wheel flange root")]   # all on the hot path (two contact regions fall back)
# (Y mm, yaw rad, extra penetration mm or None for the prescribed approach, label)
TWO_PATCH_CASES = [(-5.0, 0.0, None, "two points, left wheel"), (5.0, 0.0, 0.02, "two points, right wheel"),
                   (-4.75, 0.0, 0.05, "two points, left wheel"), (5.25, 0.03, 0.08, "two points, right wheel")]
MODEL = "mkp-yaw-3d"
APPROACH_MM = 0.08
HEADER = cdr.ENCAPSULATION + b"\x01\x00\x00\x00\x02\x00\x00\x00\x06\x00\x00\x00track\x00"




def _timings(cg, hp, hp_pub, pose: WheelsetPose, quick: bool) -> dict[str, list[float]]:
    """Interleaved blocks of median timings (us) of every path at one pose."""
    P = (pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad)
    sides = ("left", "right")

    def direct_cdr() -> bytes:
        w = [wheel_to_si(solve_wheel(cg.wheel(pose, s), MODEL, approach_mm=APPROACH_MM), s) for s in sides]
        return cdr.encode_wheelset_contact(HEADER, b"ws0", MODEL.encode(), b"fixed_approach", 0.0, 1, w[0], w[1])

    fns = {
        "direct_wheel": lambda: [solve_wheel(cg.wheel(pose, s), MODEL, approach_mm=APPROACH_MM) for s in sides],
        "direct_wheelset_cdr": direct_cdr,
        "hot_wheelset": lambda: hp.step(*P),
        "hot_wheelset_cdr": lambda: hp.encode(HEADER, b"ws0", 1, *P),
        "hot_published_wheelset": lambda: hp_pub.step(*P),
        "kvm_wheel": lambda: solve_wheel(cg.wheel(pose, "right"), "kvm", approach_mm=APPROACH_MM),
    }
    blocks: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(3 if quick else 7):
        for k, fn in fns.items():
            n = (1 if quick else 3) if k == "kvm_wheel" else (50 if quick else 300)
            blocks[k].append(median_us(fn, n))
    return blocks


def main(quick: bool = False) -> list[dict]:
    t0 = time.perf_counter()
    cg = ContactGeometry("S1002", "S1002", "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:40")))
    table = ContactTable.build(cg)
    build_s = time.perf_counter() - t0
    tg = TabulatedGeometry(cg, table)
    hp = HotPath(tg, MODEL, fixed_approach_mm=APPROACH_MM, mode="fixed_approach")
    hp_pub = HotPath(tg, "mkp-yaw", fixed_approach_mm=APPROACH_MM, mode="fixed_approach")
    rows: list[dict] = []
    for Y, psi, label in CASES[:2] if quick else CASES:
        pose = cg.rigid_contact(Y, psi)
        P = (pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad)
        assert isinstance(pose, WheelsetPose) and hp.step(*P), "the benchmark cases run on the hot path"
        blocks = _timings(cg, hp, hp_pub, pose, quick)
        med = {k: statistics.median(v) for k, v in blocks.items()}
        best = {k: min(v) for k, v in blocks.items()}
        med["direct_wheel"] /= 2.0
        best["direct_wheel"] /= 2.0
        hot_w = med["hot_wheelset"] / 2.0
        hp.step(*P)
        dN = max(abs(hp.result[s][W_N] / solve_wheel(cg.wheel(pose, s), MODEL, approach_mm=APPROACH_MM).normal_force_N
                     - 1.0) for s in ("left", "right"))
        rows.append({"bench": "table", "case": f"Y={Y:g} psi={psi:g} ({label})", "model": MODEL,
                     "direct_wheel_us": round(med["direct_wheel"], 1), "hot_per_wheel_us": round(hot_w, 1),
                     "hot_published_per_wheel_us": round(med["hot_published_wheelset"] / 2.0, 1),
                     "hot_per_wheel_best_us": round(best["hot_wheelset"] / 2.0, 1),
                     "direct_wheelset_cdr_us": round(med["direct_wheelset_cdr"], 1),
                     "hot_wheelset_cdr_us": round(med["hot_wheelset_cdr"], 1),
                     "kvm_wheel_us": round(med["kvm_wheel"], 1),
                     "direct/hot": round(med["direct_wheel"] / hot_w, 2),
                     "direct_cdr/hot_cdr": round(med["direct_wheelset_cdr"] / med["hot_wheelset_cdr"], 2),
                     "kvm/hot": round(med["kvm_wheel"] / hot_w, 1), "max_rel_dN_hot_vs_direct": float(f"{dN:.2e}"),
                     "table_build_s": round(build_s, 2), "table_MB": round(table.nbytes / 1e6, 2)})
    rows += _two_patch_rows(cg, tg, quick)
    return rows


def _two_patch_rows(cg, tg, quick: bool) -> list[dict]:
    """Per wheel, hot (``HotPath.step`` / 2) against direct (``solve_wheel`` of both wheels / 2) on the
    two-patch cases, interleaved blocks in this run."""
    from mkpyaw_ros.geometry.regions import regions
    from mkpyaw_ros.models.hot_path import W_NP

    rows: list[dict] = []
    hp_fixed = HotPath(tg, MODEL, fixed_approach_mm=APPROACH_MM, mode="fixed_approach")
    hp_pen = HotPath(tg, MODEL)
    for Y, psi, dz, label in TWO_PATCH_CASES[:1] if quick else TWO_PATCH_CASES:
        rc = cg.rigid_contact(Y, psi)
        pose = rc if dz is None else WheelsetPose(Y, rc.vertical_mm + dz, rc.roll_rad, psi)
        hp = hp_fixed if dz is None else hp_pen
        P = (pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad)
        assert hp.step(*P), "the two-patch cases run on the hot path"
        sides = ("left", "right")
        opt = {"approach_mm": APPROACH_MM} if dz is None else {}
        geoms = [cg.wheel(pose, s) for s in sides]
        two = [i for i, g in enumerate(geoms) if len(g.contact_points) == 2 and hp.result[sides[i]][W_NP] == 2]
        assert two, "a wheel with two contact points and two patches"
        g = geoms[two[0]]
        n_regions = len(regions(g, opt.get("approach_mm", g.approach_mm), zone_merge=True))
        kind = "separate" if n_regions == 2 else "combined"

        def direct(pose=pose, opt=opt) -> list:
            return [solve_wheel(cg.wheel(pose, s), MODEL, **opt) for s in ("left", "right")]

        fns = {"hot": lambda hp=hp, P=P: hp.step(*P), "direct": direct}
        blocks: dict[str, list[float]] = {k: [] for k in fns}
        for _ in range(3 if quick else 7):
            for k, fn in fns.items():
                blocks[k].append(median_us(fn, 30 if quick else 200))
        hot_w = statistics.median(blocks["hot"]) / 2.0
        dir_w = statistics.median(blocks["direct"]) / 2.0
        hp.step(*P)
        dN = max(abs(hp.result[s][W_N] / solve_wheel(cg.wheel(pose, s), MODEL, **opt).normal_force_N - 1.0)
                 for s in sides)
        rows.append({"bench": "table_two_patch", "case": f"Y={Y:g} psi={psi:g} ({label})", "model": MODEL,
                     "mode": "fixed_approach" if dz is None else "penetration", "kind": kind,
                     "hot_per_wheel_us": round(hot_w, 1), "direct_wheel_us": round(dir_w, 1),
                     "direct/hot": round(dir_w / hot_w, 2), "max_rel_dN_hot_vs_direct": float(f"{dN:.2e}")})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    out = main(ap.parse_args().quick)
    for r in out:
        print("  ".join(f"{k}={v}" for k, v in r.items() if k != "bench"))
