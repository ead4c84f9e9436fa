"""End-to-end latency and loss of the contact node, cross-process (docs/ros.md, "Performance").

The node runs in its own process (clean env, LOCALHOST discovery, a private ROS_DOMAIN_ID); this process
publishes geometry_msgs/PoseStamped at a fixed rate per wheelset from a publisher thread and receives
mkpyaw_interfaces/WheelsetContact in the main thread.  Latency = receipt time - publish time of the
same pose (matched by header stamp, one clock); loss = poses without a result 5 s after the last one.
Reliable QoS, keep-last 1000.  Cases: 1 and 4 wheelsets at 100 Hz and 1 kHz per wheelset, with and
without recording (``record_path`` with ``record_mode`` thread = in the
node, or child = a child recorder process; or a stand-alone ``mkpyaw record`` process); the highest
sustained rate of 1 and 4 wheelsets (no loss and no growing backlog: median latency <= 20 ms; p99 is
reported beside it); and, side by side in the same run, the in-process cost of the per-pose computation
(ContactEngine.compute) that bounds the rate; first, the lock-step round trip of a fixed-step simulator
(``~/compute_contact`` service vs publish + wait for every result on the topics, 1 and 4 wheelsets per step).

Run: ``.venv/bin/python benchmarks/bench_ros.py [--quick]``; ``main(quick) -> list[dict]`` for run_all.py.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from typing import Any

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.ros import testing as T  # noqa: E402
from mkpyaw_ros.engine.convert import pose_to_ros  # noqa: E402

IDS = ["ws1", "ws2", "ws3", "ws4"]


def paced_publish(n: int, rate_hz: float, bufs: list[bytearray], publishers: list,
                  stamp: Any) -> tuple[list[int], float]:
    """Publish step k = 0 .. n-1 at ``rate_hz`` from a thread: ``bufs[k % len(bufs)]`` on every callable of
    ``publishers``, each message with a fresh strictly increasing ``time.time_ns()`` stamp (packed by
    ``stamp.pack_into(buf, 4, sec, nanosec)``: the key its answer is matched by).

    Returns
    -------
    tuple
        ``(sent, publish_s)``: the stamps in publishing order (ns) and the wall time of publishing (s).
    """
    sent: list[int] = []
    period = 1.0 / rate_hz

    def publisher() -> None:
        last = 0
        t0 = time.perf_counter()
        for k in range(n):
            t_next = t0 + k * period
            buf = bufs[k % len(bufs)]
            while True:
                d = t_next - time.perf_counter()
                if d <= 0:
                    break
                time.sleep(d if d > 2e-4 else 0)
            for pub in publishers:
                t = max(time.time_ns(), last + 1)
                last = t
                stamp.pack_into(buf, 4, *divmod(t, 1_000_000_000))
                sent.append(t)
                pub(bytes(buf))

    th = threading.Thread(target=publisher)
    t_start = time.perf_counter()
    th.start()
    th.join()
    return sent, time.perf_counter() - t_start


def wait_until_quiet(recv: dict, quiet_s: float, max_s: float = 60.0) -> None:
    """Wait until ``recv`` (filled by a subscription) has not grown for ``quiet_s`` s, at most ``max_s`` s:
    the node has worked off its backlog."""
    t_end = time.monotonic() + max_s
    n, t_last = -1, time.monotonic()
    while time.monotonic() < t_end:
        time.sleep(0.02)
        if len(recv) != n:
            n, t_last = len(recv), time.monotonic()
        elif time.monotonic() - t_last > quiet_s:
            return


def collect_latencies(recv: dict, sent: list[int], duration_s: float) -> np.ndarray:
    """Wait (up to ``duration_s`` + 5 s) until ``recv`` ({stamp ns: receipt ns}, filled by a subscription)
    holds every stamp of ``sent``; the latencies of the answered ones (ms, publish to receipt)."""
    t_end = time.monotonic() + 5.0 + duration_s
    while len(recv) < len(sent) and time.monotonic() < t_end:
        time.sleep(0.01)
    got = dict(recv)
    return np.array([(got[k] - k) * 1e-6 for k in sent if k in got])


def _compute_cost_ms(cfg: C.NodeConfig, n: int = 50) -> float:
    from mkpyaw_ros.engine.contact_engine import ContactEngine

    e = ContactEngine(cfg)
    p = e.nominal_pose(2.0, 0.005, 0.1)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        e.compute(p)
        ts.append(time.perf_counter() - t)
    return float(np.median(ts) * 1e3)


def _node_overhead_us(cfg: C.NodeConfig, n: int = 300) -> dict:
    """In-process cost of the node's pose callback (``ContactNode.on_pose_raw``) and of its computation."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from mkpyaw_ros.ros.node import ContactNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=T.unique_domain_id())
    try:
        raw = dict(cfg.raw)
        raw["wheelsets"] = {"ids": ["ws1"], "pose_topics": ["/overhead/ws1/pose"]}
        node = ContactNode(raw, context=ctx)
        pose = node.engine.nominal_pose(2.0, 0.005, 0.1)
        pos, q = pose_to_ros(pose)
        m = PoseStamped()
        m.header.frame_id = "track"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = q
        data = serialize_message(m)
        tc, tn, ts = [], [], []
        for _ in range(n):
            t = time.perf_counter()
            node.engine.compute(pose)
            tc.append(time.perf_counter() - t)
            t = time.perf_counter()
            node.on_pose_raw("ws1", data)
            tn.append(time.perf_counter() - t)
        fixed = node.engine.compute(pose)
        node.engine.compute = lambda p: fixed  # the node's own work alone
        node.fast = None                       # (geometry table: the general path's stubbed compute)
        for _ in range(n):
            t = time.perf_counter()
            node.on_pose_raw("ws1", data)
            ts.append(time.perf_counter() - t)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    return {"case": "in-process pose callback (decode, both wheels, encode, 3 publishes, stats)",
            "callback_median_us": float(np.median(tn) * 1e6), "compute_median_us": float(np.median(tc) * 1e6),
            "node_overhead_us (callback with the computation stubbed)": float(np.median(ts) * 1e6)}


class _Bench:
    """Node (and recorder) subprocesses; a light publisher (pre-serialised PoseStamped bytes, stamp patched
    in place) and a light receiver (raw subscriptions, stamp read from the bytes, EventsExecutor thread).

    ``geometry``: the node's ``geometry`` parameter (None: config/contact_node.yaml's); ``templates``: the
    poses published in turn (serialised PoseStamped; default one pose, ``template``)."""

    def __init__(self, tmp: str, record, workers: int = 1, stub: bool = False, geometry: str | None = None) -> None:
        import struct

        import rclpy
        from geometry_msgs.msg import PoseStamped
        from mkpyaw_interfaces.msg import WheelsetContact
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rclpy.serialization import serialize_message

        self.dom = T.unique_domain_id()
        raw = C.load_yaml(C.default_config_path())
        raw["wheelsets"] = {"ids": IDS, "pose_topics": [f"/bench/{i}/pose" for i in IDS]}
        recording = record in ("thread", "child")
        raw["record_path"] = (os.path.join(tmp, f"bench_{record}_{workers}" + (f"_{geometry}" if geometry else "")
                                           + ".mcap") if recording else "")
        raw["workers"] = workers
        if geometry is not None:
            raw["geometry"] = geometry
        if record == "thread":
            raw["record_mode"] = "thread"
        self.cfg = C.NodeConfig.from_dict(raw)
        tag = f"{record}_{workers}" + (f"_{geometry}" if geometry else "")
        path = T.write_config(os.path.join(tmp, f"bench_{tag}.yaml"), raw)
        os.environ["MKPYAW_BENCH_STUB_COMPUTE"] = "1" if stub else "0"  # inherited by T.spawn's child env
        self.log_path = os.path.join(tmp, f"node_{tag}.log")
        self.proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path], self.dom, self.log_path)
        os.environ.pop("MKPYAW_BENCH_STUB_COMPUTE", None)
        self.rec = None
        if record == "standalone":  # the stand-alone recorder (mkpyaw record) in its own process
            self.rec = T.spawn("mkpyaw_ros.cli.main", ["record", "--config", path, "-o", os.path.join(tmp, "rec.mcap")],
                               self.dom, os.path.join(tmp, "rec.log"))
        self.cl = T.RosClient(self.dom, "mkpyaw_bench")
        self.io = rclpy.create_node("mkpyaw_bench_io", context=self.cl.context)
        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.pubs = [self.io.create_publisher(PoseStamped, f"/bench/{i}/pose", q) for i in IDS]
        self.recv: dict[int, int] = {}
        stamp = struct.Struct("<iI")

        self.wake = threading.Event()   # set on every result (lock-step waits on it instead of polling)

        def on(data: bytes, recv=self.recv, unpack=stamp.unpack_from, now=time.time_ns, wake=self.wake) -> None:
            s, ns = unpack(data, 4)
            recv[s * 1_000_000_000 + ns] = now()
            wake.set()

        self.subs = [self.io.create_subscription(WheelsetContact, f"/mkpyaw/{i}/contact", on, q, raw=True) for i in IDS]
        self.ex = EventsExecutor(context=self.cl.context)
        self.ex.add_node(self.io)
        self._stop = False
        self._spin = threading.Thread(target=self._spin_io, daemon=True)
        self._spin.start()
        need = 2 if record else 1
        T.wait_for(lambda: all(self.io.count_subscribers(f"/mkpyaw/{i}/contact") >= need for i in IDS), 120,
                   what="the recorder")
        T.wait_for(lambda: all(p.get_subscription_count() >= need for p in self.pubs)
                   and all(s.get_publisher_count() >= 1 for s in self.subs), 120, what="the node")
        time.sleep(0.3)
        from mkpyaw_ros.engine.contact_engine import ContactEngine

        eng = ContactEngine(self.cfg, warm_up=False)
        pos, qq = pose_to_ros(eng.nominal_pose(2.0, 0.005, 0.1))
        m = PoseStamped()
        m.header.frame_id = "track"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = qq
        self.template = serialize_message(m)
        self.templates = [self.template]
        self.stamp = stamp

    def _spin_io(self) -> None:
        # spin_once in a loop: EventsExecutor.spin() in a thread other than the main one blocks the process
        try:
            while not self._stop:
                self.ex.spin_once(timeout_sec=0.01)
        except Exception as exc:  # noqa: BLE001 - shutdown
            print(f"bench receiver stopped: {exc!r}", flush=True)

    def settle(self, quiet_s: float = 0.5, max_s: float = 60.0) -> None:
        """Wait until the node has worked off any backlog (no result for ``quiet_s``)."""
        wait_until_quiet(self.recv, quiet_s, max_s)

    def run(self, n_ws: int, rate_hz: float, duration_s: float) -> dict:
        self.settle(quiet_s=1.0)
        self.recv.clear()
        n = max(1, int(round(rate_hz * duration_s)))
        sent, pub_s = paced_publish(n, rate_hz, [bytearray(t) for t in self.templates],
                                    [p.publish for p in self.pubs[:n_ws]], self.stamp)
        lat = collect_latencies(self.recv, sent, duration_s)
        lost = len(sent) - lat.size
        return {"wheelsets": n_ws, "rate_hz_per_wheelset": rate_hz, "sent": len(sent), "lost": lost,
                "loss_pct": 100.0 * lost / max(1, len(sent)),
                "latency_median_ms": float(np.median(lat)) if lat.size else float("nan"),
                "latency_p99_ms": float(np.percentile(lat, 99)) if lat.size else float("nan"),
                "achieved_publish_rate_hz": len(sent) / max(pub_s, 1e-9) / n_ws}

    def lockstep(self, n_ws: int, steps: int, service: bool) -> np.ndarray:
        """Lock-step round trips (s), as a fixed-step simulator waits for each answer: per step the poses
        of ``n_ws`` wheelsets, either as one ``~/compute_contact`` call or published on the pose topics
        with a wait for every WheelsetContact."""
        from geometry_msgs.msg import PoseStamped
        from mkpyaw_interfaces.srv import ComputeContact
        from rclpy.serialization import deserialize_message

        self.settle(quiet_s=0.5)
        bufs = [bytearray(t) for t in self.templates]
        cli = self.io.create_client(ComputeContact, "/mkpyaw_contact_node/compute_contact")
        assert cli.wait_for_service(timeout_sec=30)
        out = []
        for step in range(steps):
            buf = bufs[step % len(bufs)]
            t = time.time_ns()
            stamps = [t + k for k in range(n_ws)]
            t0 = time.perf_counter()
            if service:
                req = ComputeContact.Request(wheelset_ids=IDS[:n_ws])
                for st in stamps:
                    self.stamp.pack_into(buf, 4, *divmod(st, 1_000_000_000))
                    req.poses.append(deserialize_message(bytes(buf), PoseStamped))
                done = threading.Event()
                fut = cli.call_async(req)
                fut.add_done_callback(lambda f, d=done: d.set())
                done.wait(30.0)
                assert fut.result().success
            else:
                self.wake.clear()
                for pub, st in zip(self.pubs, stamps):
                    self.stamp.pack_into(buf, 4, *divmod(st, 1_000_000_000))
                    pub.publish(bytes(buf))
                t_end = time.monotonic() + 30.0
                while not all(st in self.recv for st in stamps) and time.monotonic() < t_end:
                    self.wake.wait(0.05)
                    self.wake.clear()
            out.append(time.perf_counter() - t0)
        self.io.destroy_client(cli)
        return np.array(out)

    def close(self) -> None:
        T.stop(self.proc)
        if self.rec is not None:
            T.stop(self.rec)
        self._stop = True
        self._spin.join(timeout=2.0)
        self.ex.shutdown(timeout_sec=1.0)
        self.cl.close()


def ramp_rates(run, rates, label: str, note=None) -> tuple[float, float, float]:
    """Raise the rate until it is not sustained (loss, or median > 20 ms, or the publisher cannot keep up):
    ``run(rate)`` gives a run row; returns (highest sustained rate, its p99 (ms), highest rate with p99 <= 2 ms),
    printing one line per rate after ``label`` (and ``note()`` in brackets, e.g. the load)."""
    best, best_p99, best_target = 0.0, float("nan"), 0.0
    for rate in rates:
        r = run(float(rate))
        ok = r["lost"] == 0 and r["latency_median_ms"] <= 20.0 and r["achieved_publish_rate_hz"] > 0.9 * rate
        print(f"  ramp {label} @ {rate:5.0f} Hz: median {r['latency_median_ms']:8.2f} ms, "
              f"p99 {r['latency_p99_ms']:8.2f} ms, lost {r['lost']}"
              f" -> {'sustained' if ok else 'not sustained'}" + (f" ({note()})" if note else ""), flush=True)
        if not ok:
            break
        best, best_p99 = float(rate), r["latency_p99_ms"]
        if r["latency_p99_ms"] <= 2.0:
            best_target = float(rate)
    return best, best_p99, best_target


def _ramp(b: _Bench, n_ws: int, rates, dur: float, label: str) -> dict:
    """``ramp_rates`` of ``n_ws`` wheelsets on their pose topics."""
    best, best_p99, best_target = ramp_rates(lambda rate: b.run(n_ws, rate, dur), rates, f"{label} {n_ws} ws")
    return {"case": f"highest sustained rate per wheelset, {n_ws} wheelset(s), {label} "
                    "(no loss, no backlog: median <= 20 ms)", "rate_hz": best, "p99_ms_at_that_rate": best_p99,
            "highest_rate_with_p99_le_2ms": best_target, "total_poses_per_s": best * n_ws}


def _lockstep_rows(b: _Bench, steps: int) -> list[dict]:
    """Service vs topic lock-step round trip, 1 and 4 wheelsets per step, one run (ratios)."""
    rows = []
    for n_ws in (1, 4):
        r = {}
        for service in (False, True):
            b.lockstep(n_ws, 20, service)                    # warm: connections, caches
            a = b.lockstep(n_ws, steps, service) * 1e3
            r[service] = (float(np.median(a)), float(np.percentile(a, 99)))
        row = {"case": f"lock-step round trip, {n_ws} wheelset(s) per step", "steps": steps,
               "topic_median_ms": r[False][0], "topic_p99_ms": r[False][1],
               "service_median_ms": r[True][0], "service_p99_ms": r[True][1],
               "median_ratio_service_topic": r[True][0] / r[False][0],
               "p99_ratio_service_topic": r[True][1] / r[False][1]}
        print(row, flush=True)
        rows.append(row)
    return rows


def _burst(tmp: str, history: str, executor: str, n: int = 5000) -> dict:
    """``n`` poses published as fast as possible into one wheelset: the node's received / answered / dropped
    counts (its diagnostics) once they settle (docs/ros.md, "No silent loss")."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    from mkpyaw_ros.engine.contact_engine import ContactEngine

    raw = T.node_config(["ws1"], "burst")
    raw["qos"]["history"] = history
    raw["publish"]["diagnostics_period"] = 0.2
    dom = T.unique_domain_id()
    cfg_path = T.write_config(os.path.join(tmp, "burst.yaml"), raw)
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", cfg_path, "--executor", executor], dom,
                   os.path.join(tmp, f"burst_{history}_{executor}.log"))
    cl = T.RosClient(dom, "mkpyaw_bench_burst")
    try:
        diag: list = []
        cl.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, 100)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL if history == "keep_all" else HistoryPolicy.KEEP_LAST)
        pub = cl.node.create_publisher(PoseStamped, "/burst/ws1/pose", qos)
        cl.spin_until(lambda: pub.get_subscription_count() >= 1 and bool(diag), 120, "the node")
        pos, q = pose_to_ros(ContactEngine(C.NodeConfig.from_dict(raw), warm_up=False).nominal_pose(0.5, 0.0, 0.05))
        m = PoseStamped()
        m.header.frame_id = "track"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = q
        t0, data = time.time_ns(), []
        for k in range(n):
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t0 + k * 1000, 1_000_000_000)
            data.append(serialize_message(m))
        ts = time.perf_counter()
        for d in data:
            pub.publish(d)
        pub_s = time.perf_counter() - ts

        def values() -> dict:
            return {kv.key: kv.value for kv in diag[-1].status[0].values} if diag and diag[-1].status else {}

        last, same, t_end = None, 0, time.monotonic() + 120
        while time.monotonic() < t_end and not (same > 40 and last and last["answered"] != "0"):
            cl.spin(0.05)
            v = values()
            same = same + 1 if v == last else 0
            last = v
        row = {"case": f"burst of {n} poses, {history}, executor {executor}", "publish_s": pub_s,
               "received": last["received"], "answered": last["answered"], "dropped": last["dropped"]}
        print(row, flush=True)
        return row
    finally:
        T.stop(proc)
        cl.close()


def _executor_rows(tmp: str, quick: bool) -> list[dict]:
    """Events vs single-threaded executor in one invocation (``MKPYAW_EXECUTOR``, inherited by the node
    process): per executor, the node and transport alone (computation stubbed, recording off: a rate ramp,
    4 wheelsets) and the real node (its configured geometry, child recorder: 4 ws x 1 kHz), alternating."""
    rates = (250, 500, 750, 1000, 1250, 1500, 2000)
    dur, runs = (1.0, 1) if quick else (3.0, 2)
    rows: list[dict] = []
    for stub in (True, False):
        benches: dict[str, _Bench] = {}
        try:
            for ex in ("events", "single"):
                os.environ["MKPYAW_EXECUTOR"] = ex
                try:
                    benches[ex] = _Bench(tmp, False if stub else "child", 1, stub=stub)
                finally:
                    os.environ.pop("MKPYAW_EXECUTOR", None)
            for k in range(runs):
                for ex in (("events", "single") if k % 2 == 0 else ("single", "events")):
                    b = benches[ex]
                    if stub:
                        r = _ramp(b, 4, rates, dur, f"STUB compute rec=off executor={ex}")
                    else:
                        r = b.run(4, 1000.0, dur)
                        r.update(workers=1, recording="child",
                                 target_met=bool(r["lost"] == 0 and r["latency_p99_ms"] <= 2.0))
                        print(f"executor {ex}: " + _fmt(r), flush=True)
                        r["case"] = "4 ws @ 1 kHz, real computation, rec=child"
                    rows.append(r | {"executor": ex, "run": k + 1, "stub": stub, "load_1min": os.getloadavg()[0]})
        finally:
            for b in benches.values():
                b.close()
    return rows


def main(quick: bool = False, workers: tuple[int, ...] = (1, 2), recordings: tuple = (False, "child"),
         lockstep_only: bool = False, burst_only: bool = False, executors_only: bool = False) -> list[dict]:
    dur = 1.0 if quick else 3.0
    rows: list[dict] = []
    cfg = C.NodeConfig.from_dict(C.load_yaml(C.default_config_path()))
    cost = _compute_cost_ms(cfg)
    load = os.getloadavg()[0]
    print(f"load average {load:.1f} on {os.cpu_count()} cores (the machine is shared: latencies include scheduling)")
    rows.append({"case": "in-process ContactEngine.compute (both wheels)", "median_ms": cost,
                 "max_rate_hz_one_core": 1e3 / cost, "load_average": load})
    rows.append(_node_overhead_us(cfg))
    print(rows[-1])
    rates = (100, 200, 400, 600, 800, 1000, 1500, 2000) if not quick else (200, 500, 1000, 2000)
    with tempfile.TemporaryDirectory() as tmp:
        if burst_only:
            return [_burst(tmp, h, e) for h in ("keep_last", "keep_all") for e in ("single", "events")]
        if executors_only:
            return rows + _executor_rows(tmp, quick)
        b = _Bench(tmp, False, 1)
        try:
            rows += _lockstep_rows(b, 100 if quick else 400)
        finally:
            b.close()
        if lockstep_only:
            return rows
        # the node and the transport alone (computation stubbed: every pose gets one fixed result)
        b = _Bench(tmp, False, 1, stub=True)
        try:
            for n_ws in (1, 4):
                rows.append(_ramp(b, n_ws, rates, dur, "STUB compute workers=1 rec=off")
                            | {"workers": 1, "recording": False})
            for rate in (100.0, 1000.0):
                r = b.run(4, rate, dur)
                r.update(case="e2e stub compute", recording=False, workers=1,
                         target_met=bool(r["lost"] == 0 and r["latency_p99_ms"] <= 2.0))
                rows.append(r)
                print("STUB compute: " + _fmt(r), flush=True)
        finally:
            b.close()
        for w in workers:
            for record in recordings:
                label = f"workers={w} rec={record or 'off'}"
                b = _Bench(tmp, record, w)
                try:
                    for n_ws in (1, 4):
                        rows.append(_ramp(b, n_ws, rates, dur, label) | {"workers": w, "recording": record})
                    for n_ws in (1, 4):
                        for rate in (100.0, 1000.0):
                            r = b.run(n_ws, rate, dur)
                            r.update(case="e2e", recording=record, workers=w,
                                     target_met=bool(r["lost"] == 0 and r["latency_p99_ms"] <= 2.0))
                            rows.append(r)
                            print(_fmt(r), flush=True)
                finally:
                    b.close()
    return rows


def _fmt(r: dict) -> str:
    return (f"{r['wheelsets']} ws @ {r['rate_hz_per_wheelset']:6.0f} Hz workers={r['workers']} "
            f"rec={str(r['recording']):6s} "
            f"median {r['latency_median_ms']:8.2f} ms  p99 {r['latency_p99_ms']:8.2f} ms  "
            f"loss {r['lost']:5d}/{r['sent']:5d} ({r['loss_pct']:.1f} %)  target(p99<=2ms,no loss) "
            f"{'MET' if r['target_met'] else 'missed'}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--lockstep-only", action="store_true", help="only the service / topic lock-step round trips")
    ap.add_argument("--burst-only", action="store_true", help="only the 5000-pose burst counts (keep-last / keep-all)")
    ap.add_argument("--workers", default="1,2", help="comma-separated node worker counts (default 1,2)")
    ap.add_argument("--recording", default="off,child",
                    help="comma-separated: off, child (record_mode process), thread, standalone (default off,child)")
    ap.add_argument("--executors-only", action="store_true",
                    help="only events vs single executor (stubbed ramp, real 4 ws x 1 kHz with the child recorder)")
    a = ap.parse_args()
    recs = tuple(False if x == "off" else x for x in a.recording.split(","))
    rows = main(a.quick, tuple(int(x) for x in a.workers.split(",")), recs, a.lockstep_only, a.burst_only,
                a.executors_only)
    print()
    for r in rows:
        if r.get("case") != "e2e":
            print(r)
    e2e = [r for r in rows if r.get("case") == "e2e"]
    for r in e2e:
        print(_fmt(r))
    for w in sorted({r["workers"] for r in e2e}):
        off = [r for r in e2e if not r["recording"] and r["workers"] == w]
        for mode in ("thread", "child", "standalone"):
            for a_, b_ in zip(off, [r for r in e2e if r["recording"] == mode and r["workers"] == w]):
                print(f"workers={w} recording {mode:10s} / off, {a_['wheelsets']} ws @ "
                      f"{a_['rate_hz_per_wheelset']:.0f} Hz: "
                      f"median ratio {b_['latency_median_ms'] / a_['latency_median_ms']:.2f}, "
                      f"p99 ratio {b_['latency_p99_ms'] / a_['latency_p99_ms']:.2f}")
