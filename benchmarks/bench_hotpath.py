"""Hot-path cost of this tree against a base commit, side by side in one run (ratios).

One wheel INCLUDING geometry, ``contact.solve_wheel(cg.wheel(pose, "right"), model, approach_mm=0.08)``,
S1002 / 60E1 1:40, one-patch poses (the node's common case) and one two-patch pose, for MKP-YAW and KVM, and
the node's table hot path per wheel (``HotPath.step`` / 2, "hot-table").
The base commit is exported with ``git archive`` into a temporary directory; worker processes of this
tree and of the base alternate (A B A B ...), each timing blocks of calls after JIT warm-up, so a load
burst of the shared machine hits both alike.  Reported: the median over the workers' block medians
(µs) and the ratio this / base.  Issue 9's target: <= 1.10 on the one-patch poses.

Usage: ``.venv/bin/python benchmarks/bench_hotpath.py [--base main] [--quick]``; ``main(quick)`` rows for
benchmarks/run_all.py.  Timings are not pass/fail (noisy shared machines): compare the ratios.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = [(3.0, 0.02, "one patch, tread"), (0.0, 0.05, "one patch, yaw 0.05"), (5.25, 0.03, "two patches")]
#: "node-default": the model of the tree's default node configuration (engine/config.py DEFAULTS);
#: "hot-table": that model on the node's table hot path (``HotPath.step`` / 2: per wheel, both wheels in one call,
#: mode "penetration" at rigid contact + 0.08 mm; the pose must be served in both trees)
MODELS = ["node-default", "hot-table", "mkp-yaw", "kvm"]

WORKER = r"""
import json, statistics, sys, time
from mkpyaw_ros.contact import solve_wheel
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.profiles.core import load_rail, load_wheel
from mkpyaw_ros.engine.config import DEFAULTS
cases, models, n_fast, n_kvm, blocks = json.loads(sys.argv[1])
w, r = load_wheel("S1002"), load_rail("60E1")
cg = ContactGeometry(w, w, r, r)
out = {}
hp = None
if "hot-table" in models:
    from mkpyaw_ros.geometry.table import TabulatedGeometry, cached_table
    from mkpyaw_ros.models.hot_path import HotPath
    hp = HotPath(TabulatedGeometry(cg, cached_table(cg)[0]), DEFAULTS["model"])
for Y, psi, label in cases:
    pose = cg.rigid_contact(Y, psi)
    for m in models:
        name = DEFAULTS["model"] if m == "node-default" else m
        if m == "hot-table":
            P = (pose.lateral_mm, pose.vertical_mm + 0.08, pose.roll_rad, pose.yaw_rad)
            if not hp.step(*P):
                continue
            fn = lambda: hp.step(*P)
        else:
            fn = lambda: solve_wheel(cg.wheel(pose, "right"), name, approach_mm=0.08)
        fn()
        n = n_kvm if m == "kvm" else n_fast
        meds = []
        for _ in range(blocks):
            ts = []
            for _ in range(n):
                t = time.perf_counter()
                fn()
                ts.append(time.perf_counter() - t)
            meds.append(statistics.median(ts) * 1e6 / (2.0 if m == "hot-table" else 1.0))
        out[label + "|" + m] = meds
print(json.dumps(out))
"""


def _export(commit: str, dest: Path) -> Path:
    """``git archive`` of the package at ``commit`` into ``dest`` (returns the tree root)."""
    tar = dest / "base.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(tar), commit, "mkpyaw_ros", "config"], check=True)
    with tarfile.open(tar) as tf:
        tf.extractall(dest / "tree", filter="data")
    return dest / "tree"


def _run(tree: Path, args: list) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), MKPYAW_PROFILE_DIR=str(tree / "config" / "profiles"))
    out = subprocess.run([sys.executable, "-c", WORKER, json.dumps(args)], env=env, cwd=str(tree),
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(quick: bool = False, base: str = "main") -> list[dict]:
    rounds = 2 if quick else 3
    args = [CASES, MODELS, 100 if quick else 300, 2 if quick else 5, 3 if quick else 5]
    times: dict[str, dict[str, list[float]]] = {"this": {}, "base": {}}
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this": ROOT, "base": _export(base, Path(tmp))}
        for _ in range(rounds):
            for name in ("this", "base"):
                for k, v in _run(trees[name], args).items():
                    times[name].setdefault(k, []).extend(v)
    rows = []
    for k in times["this"]:
        if k not in times["base"]:
            continue
        label, model = k.split("|")
        a, b = statistics.median(times["this"][k]), statistics.median(times["base"][k])
        rows.append({"bench": "hotpath", "case": label, "model": model, "this_us": a, "base_us": b,
                     "ratio": a / b, "base": base})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="main")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    for row in main(a.quick, a.base):
        print(f"{row['case']:22s} {row['model']:12s} this {row['this_us']:10.1f} us  base {row['base_us']:10.1f} us  "
              f"ratio {row['ratio']:.3f}")
