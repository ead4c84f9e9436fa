"""Benchmark of the fast models: one wheel INCLUDING geometry (``ContactGeometry.wheel``) after JIT
warm-up, S1002 / 60E1 1:40, approach 0.08 mm, rigid contact.  Median wall time of MKP-YAW (published),
MKP-YAW-3D (the variant), MKP, KP, Hertz and KVM (0.2 mm grid) on the same cases, and their ratios to
MKP-YAW, in ONE run.  "mkp-yaw@gap3d" is the published model with R(y) from the 3-D gap: the code path
and numbers of the default "mkp-yaw" before the published model and the variant got their own names
(the before/after reference of the hot path, docs/model-notes.md "Speed").
"geometry_us" is ``ContactGeometry.wheel(...)`` (the models' hot path reads the main-axis rows directly,
so the lazily built ``main_axis`` object is not part of it); the model time ("model_us") contains the
geometry queries a model makes (x-curvature of the 3-D gap for R, contact point, angle, rolling radius),
which for MKP / MKP-YAW run inside the one compiled call ``mkp_wheel.mkp_wheel``.
Each time is the median of ``repeats`` blocks' medians (``n`` calls per block), interleaved over the
models, so a load burst of the shared machine hits all models alike; "best_us" is the fastest block's
median (the least-disturbed figure).

Usage: ``.venv/bin/python benchmarks/bench_models.py [--quick]``; ``main(quick) -> list[dict]`` rows
for benchmarks/run_all.py.  Timings are not pass/fail (noisy shared machines): compare the ratios.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_us  # noqa: E402

from mkpyaw_ros.contact import solve_wheel  # noqa: E402
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry  # noqa: E402
from mkpyaw_ros.profiles.core import load_rail, load_wheel  # noqa: E402

CASES = [(3.0, 0.02, "single patch, tread"), (0.0, 0.05, "single patch, yaw 0.05"),
         (5.25, 0.03, "two patches (Eq. 35)")]
MODELS = ["mkp-yaw", "mkp-yaw@gap3d", "mkp-yaw-3d", "mkp", "kp", "hertz", "kvm"]
OPTIONS = {"mkp-yaw@gap3d": ("mkp-yaw", {"radius": "gap3d"})}


def _solve(geom, label: str):
    name, opts = OPTIONS.get(label, (label, {}))
    return solve_wheel(geom, name, approach_mm=0.08, **opts)




def main(quick: bool = False) -> list[dict]:
    w, r = load_wheel("S1002"), load_rail("60E1")
    cg = ContactGeometry(w, w, r, r)
    rows: list[dict] = []
    cases = CASES[:1] + CASES[2:] if quick else CASES
    repeats = 3 if quick else 7
    for Y, psi, label in cases:
        pose = cg.rigid_contact(Y, psi)
        geom = cg.wheel(pose, "right")
        fns = {"geometry": lambda pose=pose: cg.wheel(pose, "right")}
        for m in MODELS:
            fns[m] = lambda m=m, pose=pose: _solve(cg.wheel(pose, "right"), m)
        blocks: dict[str, list[float]] = {k: [] for k in fns}
        for _ in range(repeats):
            for k, fn in fns.items():
                n = (2 if quick else 5) if k == "kvm" else (50 if quick else 300)
                blocks[k].append(median_us(fn, n))
        times = {k: statistics.median(v) for k, v in blocks.items()}
        best = {k: min(v) for k, v in blocks.items()}
        t_geom = times["geometry"]
        res = {m: _solve(geom, m) for m in MODELS}
        base = times["mkp-yaw"]
        for m in MODELS:
            rows.append({"bench": "models", "case": f"Y={Y:g} psi={psi:g} ({label})", "model": m,
                         "median_us_incl_geometry": round(times[m], 1), "best_us": round(best[m], 1),
                         "geometry_us": round(t_geom, 1), "model_us": round(times[m] - t_geom, 1),
                         "ratio_to_mkp_yaw": round(times[m] / base, 2),
                         "patches": len(res[m].patches), "N_kN": round(res[m].normal_force_N / 1e3, 3)})
    return rows


def _print(rows: list[dict]) -> None:
    keys = ["case", "model", "median_us_incl_geometry", "best_us", "geometry_us", "model_us", "ratio_to_mkp_yaw",
            "patches", "N_kN"]
    print("  ".join(f"{k:>12}" if k != "case" else f"{k:40}" for k in keys))
    for r in rows:
        print("  ".join(f"{str(r[k]):>12}" if k != "case" else f"{r[k]:40}" for k in keys))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    _print(main(ap.parse_args().quick))
