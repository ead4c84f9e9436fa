"""The vehicle topics (one geometry_msgs/PoseArray per vehicle step in, ONE VehicleContact out; docs/ros.md
"Vehicle topics") against the per-wheelset topics, in ONE invocation and ONE node process (issue 12's node
target: 4 wheelsets x 1 kHz with the child recorder, no loss, p99 <= 2 ms over 10 s runs, five runs).

The node: config/contact_node.yaml (``geometry: table``, 4 wheelsets, ``vehicle.pose_topic``
mkpyaw/vehicle/poses), child recorder (``record_mode: process``), with the harness of benchmarks/bench_ros.py
(publisher thread and receiver beside it in this process, LOCALHOST discovery, reliable QoS keep-last
1000).  Poses: bench_table_node's hunting cycle (lateral +-5 mm, yaw +-0.01 rad, 0.1 mm below rigid
contact, 40 poses); in a vehicle step wheelset j is 10 poses further on the cycle than wheelset j - 1.

- in-process: one vehicle step (``ContactCore.on_vehicle_raw``) against the four pose callbacks
  (``on_pose_raw``) of the same poses;
- 4 wheelsets x 1 kHz, ``duration`` s per run, five runs each, alternating: per-wheelset topics (4000
  PoseStamped in, 12000 messages out per second) and vehicle topic (1000 PoseArray in, 1000 VehicleContact
  out): lost, median / p99 latency (publish to receipt of the answer; for the wheelset topics per pose),
  on the vehicle topic the node's own time per step (VehicleContact.computation_time, median / p99), the
  load average before each run; where SCHED_FIFO is permitted, also the vehicle topic with the node's
  threads under SCHED_FIFO 50 (what ``realtime.priority: 50`` gives, docs/ros.md "Real-time scheduling") and
  with the node's and this process's (the simulator's publisher and receiver) threads under it; the
  scheduling is switched between the runs from here, so one node serves every kind, in turn;
- both on the hunting cycle and on bench_ros's one served pose (every wheelset; the table path's ceiling);
- the highest sustained vehicle-step rate of the process on each pose set (ramp; no loss, median <= 20 ms;
  and the highest with p99 <= 2 ms), with the default scheduling and (where permitted) with the node and
  this process under SCHED_FIFO.

Usage: ``nice -n 5 .venv/bin/python benchmarks/bench_vehicle.py [--quick]`` (~14 min on 2 cores; ``--quick``
~2.5 min); ``main(quick) -> list[dict]`` (run_all.py area "vehicle").  Timings are not pass/fail: compare
within one run, and read them with the load printed beside them.
"""
from __future__ import annotations

import contextlib
import math
import os
import struct
import sys
import tempfile
import time
from collections.abc import Iterator

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_ros as BR  # noqa: E402
import bench_table_node as BT  # noqa: E402
from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.engine.convert import pose_to_ros  # noqa: E402
from mkpyaw_ros.ros.realtime import set_policy, thread_ids  # noqa: E402

_STAMP = struct.Struct("<iI")
_F64 = struct.Struct("<d")
N_WS = 4
PHASE = 10       # wheelset j of a vehicle step is PHASE poses further on the hunting cycle
RT_PRIORITY = 50  # SCHED_FIFO priority of the real-time runs (ros2_control's default thread_priority)


def vehicle_templates(cfg: C.NodeConfig, cycle: bool = True, n: int = BT.CYCLE) -> list[bytes]:
    """Serialised PoseArray: ``cycle`` the hunting cycle, step k with wheelset j at cycle pose (k + PHASE j)
    mod n; else one step with every wheelset at bench_ros's one served pose (lateral 2 mm, yaw 0.005 rad)."""
    from geometry_msgs.msg import Pose, PoseArray
    from rclpy.serialization import serialize_message

    from mkpyaw_ros.engine.contact_engine import ContactEngine

    eng = ContactEngine(cfg, warm_up=False)
    cyc = []
    for k in range(n if cycle else 1):
        a = 2.0 * math.pi * k / n
        p = eng.nominal_pose(5.0 * math.sin(a), 0.01 * math.cos(a), 0.1) if cycle else eng.nominal_pose(2.0, 0.005, 0.1)
        cyc.append(pose_to_ros(p))
    n = len(cyc)
    out = []
    for k in range(n):
        m = PoseArray()
        m.header.frame_id = "track"
        for j in range(N_WS):
            pos, q = cyc[(k + PHASE * j) % n]
            p = Pose()
            p.position.x, p.position.y, p.position.z = pos
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
            m.poses.append(p)
        out.append(serialize_message(m))
    return out


def _callback_us(vtemplates: list[bytes], ptemplates: list[bytes], rounds: int) -> list[dict]:
    """In-process: one vehicle step against the 4 pose callbacks of the same poses (table geometry)."""
    import rclpy

    from mkpyaw_ros.ros import testing as T
    from mkpyaw_ros.ros.node import ContactNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=T.unique_domain_id())
    try:
        raw = T.node_config(BR.IDS, "cb", geometry="table")
        node = ContactNode(raw, context=ctx)
        stamp = time.time_ns()
        tv, tp, tc = [], [], []
        n = len(vtemplates)
        fast = node.fast
        from mkpyaw_ros.engine.convert import pose_from_ros
        from mkpyaw_ros.session import cdr

        paper = [[pose_from_ros(v[:3], v[3:], node.cfg.limits).pose for v in cdr.decode_pose_array(t)[3]]
                 for t in vtemplates]
        for r in range(rounds + 1):
            for k in range(n):
                stamp += 1000
                sec = divmod(stamp, 1_000_000_000)
                buf = bytearray(vtemplates[k])
                _STAMP.pack_into(buf, 4, *sec)
                t = time.perf_counter()
                node.on_vehicle_raw(bytes(buf))
                dt_v = time.perf_counter() - t
                bufs = []
                for j in range(len(BR.IDS)):
                    b = bytearray(ptemplates[(k + PHASE * j) % n])
                    _STAMP.pack_into(b, 4, *sec)
                    bufs.append(bytes(b))
                t = time.perf_counter()
                for w, b in zip(BR.IDS, bufs):
                    node.on_pose_raw(w, b)
                dt_p = time.perf_counter() - t
                t = time.perf_counter()
                for p in paper[k]:           # the compiled steps alone (what neither path can save)
                    fast.hp.step(p.lateral_mm, p.vertical_mm, p.roll_rad, p.yaw_rad)
                dt_c = time.perf_counter() - t
                if r:
                    tv.append(dt_v)
                    tp.append(dt_p)
                    tc.append(dt_c)
        served = sum(st.table_poses for st in node.state.values()) / max(
            1, sum(st.table_poses + st.general_poses for st in node.state.values()))
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    rows = []
    for label, ts in (("one vehicle step (on_vehicle_raw, 1 publish)", tv),
                      ("4 pose callbacks (on_pose_raw, 12 publishes)", tp),
                      ("the 4 compiled HotPath steps alone", tc)):
        a = np.array(ts) * 1e6
        rows.append({"bench": "vehicle", "case": f"in-process, 4 wheelsets on the hunting cycle: {label}",
                     "median_us": float(np.median(a)), "mean_us": float(np.mean(a)),
                     "p99_us": float(np.percentile(a, 99)), "steps": int(a.size), "table_path_share": served,
                     "load": BT._uptime()})
    rows.append({"bench": "vehicle", "case": "in-process: vehicle step / 4 pose callbacks; Python around the "
                 "compiled steps (median - compiled median)", "ratio_mean": rows[0]["mean_us"] / rows[1]["mean_us"],
                 "ratio_median": rows[0]["median_us"] / rows[1]["median_us"],
                 "vehicle_python_us": rows[0]["median_us"] - rows[2]["median_us"],
                 "wheelset_python_us": rows[1]["median_us"] - rows[2]["median_us"]})
    return rows


class VehicleIO:
    """PoseArray publisher and VehicleContact receiver beside a ``bench_ros._Bench`` node (its io node)."""

    def __init__(self, b: BR._Bench, templates: list[bytes]) -> None:
        from geometry_msgs.msg import PoseArray
        from mkpyaw_interfaces.msg import VehicleContact
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from mkpyaw_ros.ros import testing as T

        self.b = b
        self.templates = templates
        vt = C.vehicle_topics(b.cfg.resolved())
        assert vt is not None, "the configuration has no vehicle topics"
        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = b.io.create_publisher(PoseArray, vt["poses"], q)
        self.recv: dict[int, int] = {}
        self.comp: dict[int, float] = {}    # stamp -> the VehicleContact's computation_time (s), in the node
        from mkpyaw_ros.session import cdr

        hend = cdr.header_end(templates[0])
        at = cdr.vehicle_contact_head(templates[0][:hend], 0, N_WS)[1]   # every template: the same header length

        def on(data: bytes, recv=self.recv, comp=self.comp, unpack=_STAMP.unpack_from, now=time.time_ns,
               f64=_F64.unpack_from) -> None:
            s, ns = unpack(data, 4)
            k = s * 1_000_000_000 + ns
            recv[k] = now()
            comp[k] = f64(data, at)[0]

        self.sub = b.io.create_subscription(VehicleContact, vt["contact"], on, q, raw=True)
        T.wait_for(lambda: self.pub.get_subscription_count() >= 2 and self.sub.get_publisher_count() >= 1, 120,
                   what="the node and its recorder on the vehicle topics")
        time.sleep(0.3)

    def run(self, rate_hz: float, duration_s: float) -> dict:
        """``rate_hz`` vehicle steps per second for ``duration_s``: lost, latency (publish to answer)."""
        self.b.settle(quiet_s=1.0)
        BR.wait_until_quiet(self.recv, 1.0)
        self.recv.clear()
        self.comp.clear()
        n = max(1, int(round(rate_hz * duration_s)))
        sent, pub_s = BR.paced_publish(n, rate_hz, [bytearray(t) for t in self.templates], [self.pub.publish], _STAMP)
        lat = BR.collect_latencies(self.recv, sent, duration_s)
        lost = len(sent) - lat.size
        comp = np.array([self.comp[k] for k in sent if k in self.comp]) * 1e3
        return {"vehicle_steps_per_s": rate_hz, "sent": len(sent), "lost": lost,
                "loss_pct": 100.0 * lost / max(1, len(sent)),
                "latency_median_ms": float(np.median(lat)) if lat.size else float("nan"),
                "latency_p99_ms": float(np.percentile(lat, 99)) if lat.size else float("nan"),
                # the node's own time per vehicle step (VehicleContact.computation_time): the rest of the
                # latency is transport, waiting for the callback thread and the receiver's wake-up
                "computation_median_ms": float(np.median(comp)) if comp.size else float("nan"),
                "computation_p99_ms": float(np.percentile(comp, 99)) if comp.size else float("nan"),
                "achieved_publish_rate_hz": len(sent) / max(pub_s, 1e-9)}



def _summary(rows: list[dict], kind: str, poses: str) -> dict:
    runs = [r for r in rows if r.get("topics") == kind and r.get("kind") == "run" and r.get("poses_set") == poses]
    return {"bench": "vehicle", "case": f"4 ws x 1 kHz, recording child, {kind} topics, {poses}: {len(runs)} runs",
            "topics": kind, "poses_set": poses, **BT.run_totals(runs)}


def main(quick: bool = False) -> list[dict]:
    runs, dur = (1, 2.0) if quick else (5, 10.0)
    ramp_s = 1.0 if quick else 2.0
    rates = (250, 500, 1000, 2000) if quick else (100, 250, 500, 750, 1000, 1500, 2000, 3000, 4000)
    rows: list[dict] = []
    start = BT._uptime()
    print(f"start: {start} ({os.cpu_count()} cores; other jobs' load included in every figure)", flush=True)
    cfg = C.NodeConfig.from_dict(C.load_yaml(C.default_config_path()))
    vt = vehicle_templates(cfg)
    pt = BT.pose_templates(cfg, True)
    sets = {"hunting cycle": (pt, vt),
            "one served pose": (BT.pose_templates(cfg, False), vehicle_templates(cfg, False))}
    rows += _callback_us(vt, pt, 3 if quick else 10)
    for r in rows:
        print(r, flush=True)
    kinds = ["wheelset", "vehicle"]
    if _fifo_allowed():
        kinds += ["vehicle, node FIFO", "vehicle, node + simulator FIFO"]
    else:
        print("SCHED_FIFO is not permitted here (no CAP_SYS_NICE / rtprio limit): runs with the default "
              "scheduling only", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        b = BR._Bench(tmp, "child", 1, geometry="table")
        try:
            v = VehicleIO(b, vt)
            for label, (ptpl, vtpl) in sets.items():
                b.templates, v.templates = ptpl, vtpl
                for k in range(runs):               # the kinds in turn, the order rotated by one each round
                    order = kinds[k % len(kinds):] + kinds[:k % len(kinds)]
                    for kind in order:
                        load = os.getloadavg()[0]
                        with _scheduling(b.proc.pid, RT_PRIORITY if "FIFO" in kind else 0,
                                         RT_PRIORITY if "simulator" in kind else 0):
                            r = b.run(N_WS, 1000.0, dur) if kind == "wheelset" else v.run(1000.0, dur)
                        r.update(bench="vehicle", kind="run", topics=kind, poses_set=label, run=k + 1, load_1min=load,
                                 case=f"4 ws x 1 kHz, recording child, {kind} topics, {label}, run {k + 1}",
                                 target_met=bool(r["lost"] == 0 and r["latency_p99_ms"] <= 2.0))
                        rows.append(r)
                        node = (f", in the node {r['computation_median_ms']:.2f} / {r['computation_p99_ms']:.2f} ms"
                                if kind != "wheelset" else "")
                        print(f"{label}, run {k + 1} {kind:8s}: lost {r['lost']}/{r['sent']}, "
                              f"median {r['latency_median_ms']:.2f} ms, p99 {r['latency_p99_ms']:.2f} ms{node} "
                              f"(load {load:.2f})", flush=True)
            for label, (_, vtpl) in sets.items():
                v.templates = vtpl
                rows.append(_ramp(v, rates, ramp_s, label))
                print(rows[-1], flush=True)
                if len(kinds) > 2:   # the same ramp with the node and the simulator under SCHED_FIFO
                    with _scheduling(b.proc.pid, RT_PRIORITY, RT_PRIORITY):
                        rows.append(_ramp(v, rates, ramp_s, label + ", node + simulator FIFO"))
                    print(rows[-1], flush=True)
        finally:
            b.close()
    for label in sets:
        s = {k: _summary(rows, k, label) for k in kinds}
        rows += list(s.values())
        rows.append({"bench": "vehicle", "case": f"ratios vehicle / wheelset topics, {label} (same invocation, "
                     "same node)",
                     "run_p99_median": s["vehicle"]["median_of_run_p99_ms"] / s["wheelset"]["median_of_run_p99_ms"],
                     "run_median_median": s["vehicle"]["median_of_run_medians_ms"]
                     / s["wheelset"]["median_of_run_medians_ms"],
                     "load_start": start, "load_end": BT._uptime()})
        for k in kinds[2:]:
            rows.append({"bench": "vehicle", "case": f"ratios {k} / vehicle (default scheduling), {label}",
                         "run_p99_median": s[k]["median_of_run_p99_ms"] / s["vehicle"]["median_of_run_p99_ms"],
                         "run_median_median": s[k]["median_of_run_medians_ms"]
                         / s["vehicle"]["median_of_run_medians_ms"]})
    return rows


def _fifo_allowed() -> bool:
    """Whether this process may put threads under SCHED_FIFO (tried on a short-lived thread of its own)."""
    import threading

    ok: list[bool] = []

    def probe() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
            ok.append(True)
        except PermissionError:
            ok.append(False)

    t = threading.Thread(target=probe)
    t.start()
    t.join()
    return ok[0]


@contextlib.contextmanager
def _scheduling(node_pid: int, node_priority: int, own_priority: int) -> Iterator[None]:
    """Every thread of the node process and of this one (the simulator's publisher and receiver) under
    SCHED_FIFO at the given priorities (0: SCHED_OTHER) for the block, SCHED_OTHER after it: what the node's
    ``realtime.priority`` does at start-up (ros/realtime.py; test/test_ros_realtime.py checks the node's),
    switched from outside here so that one node serves every kind of run, alternating."""
    set_policy(thread_ids(node_pid), node_priority)
    set_policy(thread_ids(), own_priority)
    try:
        yield
    finally:
        set_policy(thread_ids(node_pid), 0)
        set_policy(thread_ids(), 0)


def _ramp(v: VehicleIO, rates: tuple, ramp_s: float, label: str) -> dict:
    """``bench_ros.ramp_rates`` of the vehicle-step rate (loss, median > 20 ms, publisher late)."""
    best, best_p99, best_target = BR.ramp_rates(lambda rate: v.run(rate, ramp_s), rates,
                                                f"vehicle steps, {label}", BT._uptime)
    return {"bench": "vehicle", "case": f"highest sustained vehicle-step rate, {label} (4 wheelsets per step, "
            "recording child; no loss, median <= 20 ms)", "poses_set": label, "steps_per_s": best,
            "p99_ms_at_that_rate": best_p99, "highest_rate_with_p99_le_2ms": best_target,
            "wheelset_poses_per_s": best * N_WS, "load": BT._uptime()}


if __name__ == "__main__":
    BT.run_cli(main, __doc__)
