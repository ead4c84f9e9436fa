"""Hot-path cost of this tree against a base commit, side by side in one run (ratios).

One wheel INCLUDING geometry, ``contact.solve_wheel(cg.wheel(pose, "right"), model, approach_mm=0.08)``,
S1002 / 60E1 1:40, one-patch poses (the node's common case), one two-patch pose and one heavy wheel (the tread
pose at 0.15 mm: 151 kN), for MKP-YAW and KVM, and
the node's table hot path per wheel (``HotPath.step`` / 2: "hot-table" the node's default model, "hot-table:mkp-yaw"
the published one).
The base commit is exported with ``git archive`` into a temporary directory; one persistent worker process
per tree sets everything up and warms the JIT once, then the two time one short block of calls per case and
model in turn (A B B A A B ...), many rounds, so a slow phase of the shared machine (its speed swings by 1.5x
within a minute) hits both alike.  Reported per case and model: the best block median of each tree (µs) and
the ratio this / base as the median of the ratios of neighbouring blocks.  Issue 9's target: <= 1.10 on the
one-patch poses.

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
#: (Y mm, yaw rad, approach mm below rigid contact, label): the 0.15 mm tread pose is a heavy wheel (151 kN on the
#: right wheel), whose own approach exceeds the 0.1 mm multi-point threshold (the per-region search goes deeper)
CASES = [(3.0, 0.02, 0.08, "one patch, tread"), (0.0, 0.05, 0.08, "one patch, yaw 0.05"),
         (5.25, 0.03, 0.08, "two patches"), (3.0, 0.02, 0.15, "one patch, tread, 0.15 mm")]
#: "node-default": the model of the tree's default node configuration (engine/config.py DEFAULTS);
#: "hot-table": that model on the node's table hot path (``HotPath.step`` / 2: per wheel, both wheels in one call,
#: mode "penetration" at rigid contact + 0.08 mm; the pose must be served in both trees); "hot-table:M": model M
#: on it (the published "mkp-yaw": issue 12's "MKP-YAW per wheel" for the paper's model, beside the variant)
MODELS = ["node-default", "hot-table", "hot-table:mkp-yaw", "mkp-yaw", "kvm"]

WORKER = r"""
import json, statistics, sys, time
from mkpyaw_ros.contact import solve_wheel
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.profiles.core import load_rail, load_wheel
from mkpyaw_ros.engine.config import DEFAULTS
cases, models, n_fast, n_kvm = json.loads(sys.argv[1])
w, r = load_wheel("S1002"), load_rail("60E1")
cg = ContactGeometry(w, w, r, r)
fns = {}
hps = {}
hot = {m: (m.partition(":")[2] or DEFAULTS["model"]) for m in models if m.startswith("hot-table")}
if hot:
    from mkpyaw_ros.geometry.table import TabulatedGeometry, cached_table
    from mkpyaw_ros.models.hot_path import HotPath
    tg = TabulatedGeometry(cg, cached_table(cg)[0])
    hps = {m: HotPath(tg, name) for m, name in hot.items()}
for Y, psi, dz, label in cases:
    pose = cg.rigid_contact(Y, psi)
    for m in models:
        name = DEFAULTS["model"] if m == "node-default" else m
        if m in hps:
            P = (pose.lateral_mm, pose.vertical_mm + dz, pose.roll_rad, pose.yaw_rad)
            if not hps[m].step(*P):
                continue
            fn = (lambda P=P, step=hps[m].step: step(*P))
        else:
            fn = (lambda pose=pose, name=name, dz=dz: solve_wheel(cg.wheel(pose, "right"), name, approach_mm=dz))
        fn()
        fns[label + "|" + m] = (fn, n_kvm if m == "kvm" else n_fast, 2.0 if m in hps else 1.0)
print("READY", flush=True)
for _ in sys.stdin:            # one block of every case and model per line
    out = {}
    for key, (fn, n, per) in fns.items():
        ts = []
        for _ in range(n):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
        out[key] = statistics.median(ts) * 1e6 / per
    print(json.dumps(out), flush=True)
"""


def _export(commit: str, dest: Path) -> Path:
    """``git archive`` of the package at ``commit`` into ``dest`` (returns the tree root)."""
    tar = dest / "base.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(tar), commit, "mkpyaw_ros", "config"], check=True)
    with tarfile.open(tar) as tf:
        tf.extractall(dest / "tree", filter="data")
    return dest / "tree"


def _start(tree: Path, args: list) -> subprocess.Popen:
    """A worker of ``tree`` after its set-up and warm-up (it has printed READY)."""
    env = dict(os.environ, PYTHONPATH=str(tree), MKPYAW_PROFILE_DIR=str(tree / "config" / "profiles"))
    proc = subprocess.Popen([sys.executable, "-c", WORKER, json.dumps(args)], env=env, cwd=str(tree),
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if line.strip() != "READY":
        proc.kill()
        raise RuntimeError(f"bench_hotpath worker of {tree} did not start (printed {line!r})")
    return proc


def _block(proc: subprocess.Popen) -> dict:
    """One block of every case and model from a worker: {case|model: block median (µs)}."""
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("go\n")
    proc.stdin.flush()
    return json.loads(proc.stdout.readline())


def main(quick: bool = False, base: str = "main") -> list[dict]:
    rounds = 12 if quick else 40
    args = [CASES, MODELS, 100 if quick else 200, 2 if quick else 3]
    times: dict[str, dict[str, list[float]]] = {"this": {}, "base": {}}
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this": ROOT, "base": _export(base, Path(tmp))}
        procs = {name: _start(tree, args) for name, tree in trees.items()}
        try:
            for r in range(rounds):
                for name in (("this", "base") if r % 2 == 0 else ("base", "this")):
                    for k, v in _block(procs[name]).items():
                        times[name].setdefault(k, []).append(v)
        finally:
            for proc in procs.values():
                assert proc.stdin is not None
                proc.stdin.close()
                proc.wait(timeout=60)
    rows = []
    for k in times["this"]:
        if k not in times["base"]:
            continue
        label, model = k.split("|")
        a, b = times["this"][k], times["base"][k]
        rows.append({"bench": "hotpath", "case": label, "model": model, "this_us": min(a), "base_us": min(b),
                     "ratio": statistics.median(x / y for x, y in zip(a, b)), "base": base})
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="main")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    for row in main(a.quick, a.base):
        print(f"{row['case']:22s} {row['model']:18s} this {row['this_us']:10.1f} us  base {row['base_us']:10.1f} us  "
              f"ratio {row['ratio']:.3f}")
