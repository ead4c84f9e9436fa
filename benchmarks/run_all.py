"""Run every benchmark of mkpyaw_ros in one process, side by side, and print one table.

Usage: ``.venv/bin/python benchmarks/run_all.py [--quick] [--only geometry,kvm,...] [--json FILE]``
(``make bench`` installs the peer solvers of benchmarks/requirements.txt first).
Each ``benchmarks/bench_<area>.py`` exposes ``main(quick: bool) -> list[dict]``; rows carry at least
``bench`` and ``case`` and then whatever figures the area measures (times, ratios, errors).
Timings are never pass/fail: machines here are noisy, so compare the ratios printed in one run.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
AREAS = ["profiles", "geometry", "kvm", "models", "kernel", "hotpath", "hotpath_grid", "table", "table_accuracy", "ros",
         "table_node", "vehicle", "batch", "startup"]


def _load(area: str):
    path = HERE / f"bench_{area}.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location(f"bench_{area}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (CI smoke)")
    ap.add_argument("--only", default=",".join(AREAS), help="comma list of areas")
    ap.add_argument("--json", type=Path, help="write all rows as JSON")
    args = ap.parse_args(argv)
    rows: list[dict] = []
    failed = []
    for area in [a.strip() for a in args.only.split(",") if a.strip()]:
        mod = _load(area)
        if mod is None:
            print(f"[bench] {area}: no benchmarks/bench_{area}.py", file=sys.stderr)
            continue
        t0 = time.perf_counter()
        try:
            out = mod.main(quick=args.quick)
        except Exception:  # one broken area must not hide the others' figures
            traceback.print_exc()
            failed.append(area)
            continue
        for r in out:
            r.setdefault("bench", area)
        rows.extend(out)
        print(f"[bench] {area}: {len(out)} rows in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    for area in sorted({r["bench"] for r in rows}):
        sub = [r for r in rows if r["bench"] == area]
        keys = list(dict.fromkeys(k for r in sub for k in r if k != "bench"))
        print(f"\n== {area} ==")
        print(" | ".join(keys))
        for r in sub:
            print(" | ".join(_fmt(r.get(k, "")) for k in keys))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=1, default=str))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
