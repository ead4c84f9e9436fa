"""The contact node with ``geometry: table`` against ``geometry: direct`` in ONE invocation (docs/ros.md
"Geometry: table or direct", docs/table.md "Node integration"; issue 12's node targets).

Both nodes run at the same time (one process each, own ROS_DOMAIN_ID, each with its child recorder
``record_mode: process``, 4 wheelsets), with the harness of benchmarks/bench_ros.py (publisher thread and
receiver beside them in this process, LOCALHOST discovery, reliable QoS keep-last 1000).  The poses follow
a hunting cycle (lateral +-5 mm, yaw +-0.01 rad, 0.1 mm below rigid contact, 40 poses), so that the
table path meets the poses it does not serve (two contact points near the centre: the general path) as a
vehicle does.

- in-process pose callback (``ContactCore.on_pose_raw``: decode, both wheels, encode, 3 publishes,
  statistics) per path, over the cycle and on bench_ros's one pose (served by the table path), and the
  share of poses the table path served;
- 4 wheelsets x 1 kHz on the cycle, ``duration`` s per run, five runs per path, alternating (direct,
  table, table, direct, ...): loss, median / p99 latency (publish to receipt), the load average before
  each run;
- the highest sustained rate per wheelset of each process (ramp; no loss, median <= 20 ms): direct and
  table on the cycle, table on the one served pose (its ceiling);
- the lock-step service ``~/compute_contact`` round trip of a 4-wheelset request on the cycle (median / p99).

Usage: ``nice -n 5 .venv/bin/python benchmarks/bench_table_node.py [--quick]`` (~4 min on 2 cores;
``--quick`` ~1.5 min); ``main(quick) -> list[dict]`` (run_all.py area "table_node").
Timings are not pass/fail: compare the ratios of one run, and read them with the load printed beside them.
"""
from __future__ import annotations

import argparse
import math
import os
import struct
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_ros as BR  # noqa: E402
from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.engine.convert import pose_to_ros  # noqa: E402

GEOMETRIES = ("direct", "table")
CYCLE = 40
_STAMP = struct.Struct("<iI")      # header stamp (sec, nanosec) after the 4-byte encapsulation


def _uptime() -> str:
    with open("/proc/loadavg", encoding="ascii") as fh:
        return "load average " + ", ".join(fh.read().split()[:3])


def pose_templates(cfg: C.NodeConfig, cycle: bool, n: int = CYCLE) -> list[bytes]:
    """Serialised PoseStamped, each 0.1 mm below its rigid contact (``ContactEngine.nominal_pose``):
    ``cycle`` a hunting cycle of ``n`` poses, lateral 5 sin, yaw 0.01 cos (paper frame: mm, rad); else the
    one pose of bench_ros (lateral 2 mm, yaw 0.005 rad: one contact point per wheel, served by the table)."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from mkpyaw_ros.engine.contact_engine import ContactEngine

    eng = ContactEngine(cfg, warm_up=False)
    out = []
    for k in range(n if cycle else 1):
        a = 2.0 * math.pi * k / n
        p = eng.nominal_pose(5.0 * math.sin(a), 0.01 * math.cos(a), 0.1) if cycle else eng.nominal_pose(2.0, 0.005, 0.1)
        pos, q = pose_to_ros(p)
        m = PoseStamped()
        m.header.frame_id = "track"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = q
        out.append(serialize_message(m))
    return out


def _callback_us(geometry: str, templates: list[bytes], rounds: int, label: str) -> dict:
    """In-process cost of the pose callback (``on_pose_raw``) over the cycle, and the table path's share."""
    import rclpy

    from mkpyaw_ros.ros import testing as T
    from mkpyaw_ros.ros.node import ContactNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=T.unique_domain_id())
    try:
        raw = T.node_config(["ws1"], "cb", geometry=geometry)
        node = ContactNode(raw, context=ctx)
        stamp = time.time_ns()
        ts = []
        for r in range(rounds + 1):
            for data in templates:
                buf = bytearray(data)
                stamp += 1000
                _STAMP.pack_into(buf, 4, *divmod(stamp, 1_000_000_000))
                t = time.perf_counter()
                node.on_pose_raw("ws1", bytes(buf))
                if r:                       # the first round warms up
                    ts.append(time.perf_counter() - t)
        st = node.state["ws1"]
        served = st.table_poses / max(1, st.table_poses + st.general_poses)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    a = np.array(ts) * 1e6
    return {"case": f"in-process pose callback, {label}, geometry {geometry}", "poses_set": label,
            "callback_median_us": float(np.median(a)), "callback_mean_us": float(np.mean(a)),
            "callback_p99_us": float(np.percentile(a, 99)),
            "table_path_share": served if geometry == "table" else 0.0, "poses": int(a.size), "load": _uptime()}


def run_totals(runs: list[dict]) -> dict:
    """Totals of timed runs (rows with ``lost``, ``sent``, ``latency_median_ms``, ``latency_p99_ms``,
    ``target_met``): lost / sent in all, median of the run medians and of the run p99s, worst p99 (ms),
    the number of runs meeting the target."""
    return {"lost_total": int(sum(r["lost"] for r in runs)), "sent_total": int(sum(r["sent"] for r in runs)),
            "median_of_run_medians_ms": float(np.median([r["latency_median_ms"] for r in runs])),
            "median_of_run_p99_ms": float(np.median([r["latency_p99_ms"] for r in runs])),
            "worst_run_p99_ms": float(max(r["latency_p99_ms"] for r in runs)),
            "runs_meeting_target": int(sum(r["target_met"] for r in runs))}


def _summary(rows: list[dict], geometry: str) -> dict:
    runs = [r for r in rows if r.get("geometry") == geometry and r.get("kind") == "run"]
    return {"case": f"4 ws x 1 kHz, recording child, geometry {geometry}: {len(runs)} runs",
            "geometry": geometry, **run_totals(runs)}


def main(quick: bool = False) -> list[dict]:
    runs, dur = (1, 2.0) if quick else (5, 10.0)
    ramp_s = 1.0 if quick else 2.0
    rates = (250, 500, 1000, 1500) if quick else (100, 250, 500, 750, 1000, 1250, 1500, 2000)
    steps = 100 if quick else 300
    rows: list[dict] = []
    start = _uptime()
    print(f"start: {start} ({os.cpu_count()} cores; other jobs' load included in every figure)", flush=True)
    cfg = C.NodeConfig.from_dict(C.load_yaml(C.default_config_path()))
    sets = {"hunting cycle": pose_templates(cfg, True), "one served pose": pose_templates(cfg, False)}
    templates = sets["hunting cycle"]
    for label, tpl in sets.items():
        for g in GEOMETRIES:
            rows.append(_callback_us(g, tpl, (3 if quick else 10) * CYCLE // len(tpl), label)
                        | {"bench": "table_node", "geometry": g})
            print(rows[-1], flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        benches: dict[str, BR._Bench] = {}
        try:
            for g in GEOMETRIES:
                benches[g] = BR._Bench(tmp, "child", 1, geometry=g)
                benches[g].templates = templates
                with open(benches[g].log_path, encoding="utf-8", errors="replace") as fh:
                    line = next((x for x in fh if "contact engine ready" in x), "")
                print(f"node {g}: {line.split(': ', 1)[-1].strip()}", flush=True)
            for k in range(runs):               # alternating: d t t d d t t d ...
                order = GEOMETRIES if k % 2 == 0 else GEOMETRIES[::-1]
                for g in order:
                    load = os.getloadavg()[0]
                    r = benches[g].run(4, 1000.0, dur)
                    r.update(bench="table_node", kind="run", geometry=g, run=k + 1, load_1min=load,
                             case=f"4 ws x 1 kHz, recording child, geometry {g}, run {k + 1}",
                             target_met=bool(r["lost"] == 0 and r["latency_p99_ms"] <= 2.0))
                    rows.append(r)
                    print(f"run {k + 1} {g:6s}: lost {r['lost']}/{r['sent']}, median {r['latency_median_ms']:.2f} ms, "
                          f"p99 {r['latency_p99_ms']:.2f} ms (load {load:.2f})", flush=True)
            for label, g in (("hunting cycle", "direct"), ("hunting cycle", "table"), ("one served pose", "table")):
                benches[g].templates = sets[label]
                r = BR._ramp(benches[g], 4, rates, ramp_s, f"geometry {g}, {label}, rec=child")
                r.update(bench="table_node", geometry=g, poses_set=label)
                rows.append(r)
                print(r, flush=True)
                benches[g].templates = templates
            for g in GEOMETRIES:
                b = benches[g]
                b.lockstep(4, 20, True)         # warm: connections, caches
                a = b.lockstep(4, steps, True) * 1e3
                rows.append({"bench": "table_node", "geometry": g, "steps": steps,
                             "case": f"lock-step ~/compute_contact, 4 wheelsets per request, geometry {g}",
                             "service_median_ms": float(np.median(a)), "service_p99_ms": float(np.percentile(a, 99)),
                             "load": _uptime()})
                print(rows[-1], flush=True)
        finally:
            for b in benches.values():
                b.close()
    s = {g: _summary(rows, g) for g in GEOMETRIES}
    rows += [s[g] | {"bench": "table_node"} for g in GEOMETRIES]
    lk = {r["geometry"]: r for r in rows if str(r.get("case", "")).startswith("lock-step")}
    cb = {r["geometry"]: r for r in rows if str(r.get("case", "")).startswith("in-process")
          and r["poses_set"] == "hunting cycle"}
    rows.append({"bench": "table_node", "case": "ratios table / direct (same invocation)",
                 "callback_mean_cycle": cb["table"]["callback_mean_us"] / cb["direct"]["callback_mean_us"],
                 "run_p99_median": s["table"]["median_of_run_p99_ms"] / s["direct"]["median_of_run_p99_ms"],
                 "service_median": lk["table"]["service_median_ms"] / lk["direct"]["service_median_ms"],
                 "load_start": start, "load_end": _uptime()})
    return rows


def run_cli(main, doc: str) -> None:
    """The command line of a node benchmark: ``--quick``, then every summary row of ``main(quick)`` (rows with
    kind "run" are the per-run details) and the total time."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    t0 = time.perf_counter()
    out = main(ap.parse_args().quick)
    print()
    for row in out:
        if row.get("kind") != "run":
            print(row)
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    run_cli(main, __doc__)
