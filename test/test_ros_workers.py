"""workers > 1: wheelsets split over node processes; same answers, parameter changes followed, nothing
recorded lost, workers end with the leader."""
from __future__ import annotations

import os
import time

import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("mkpyaw_interfaces")

from mkpyaw_ros.contact import solve_wheel  # noqa: E402
from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.ros import testing as T  # noqa: E402
from mkpyaw_ros.engine.convert import pose_to_ros, wheel_to_si  # noqa: E402
from mkpyaw_ros.engine.contact_engine import ContactEngine  # noqa: E402

IDS = ["wa", "wb", "wc"]


def _pids_of_workers(leader_pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    if int(fh.read().rsplit(")", 1)[1].split()[1]) == leader_pid:
                        out.append(int(d))
            except (OSError, ValueError, IndexError):
                pass
    return out


def test_workers_split_wheelsets_follow_parameters_and_record_everything(tmp_path):
    from geometry_msgs.msg import PoseStamped
    from mkpyaw_interfaces.msg import WheelsetContact
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    dom = T.unique_domain_id()
    raw = T.node_config(IDS, "wk")
    raw["workers"] = 2
    raw["record_path"] = str(tmp_path / "w.mcap")
    allowed = sorted(os.sched_getaffinity(0))
    raw["realtime"] = {"priority": 0, "cpu_affinity": [allowed[-1]], "required": True}  # every worker applies it
    log = str(tmp_path / "node.log")
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", T.write_config(str(tmp_path / "n.yaml"), raw)], dom, log)
    cl = T.RosClient(dom)
    try:
        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pubs = {i: cl.node.create_publisher(PoseStamped, f"/wk/{i}/pose", q) for i in IDS}
        got = {i: [] for i in IDS}
        subs = [cl.node.create_subscription(WheelsetContact, f"/mkpyaw/{i}/contact", got[i].append, q) for i in IDS]
        cl.spin_until(lambda: all(p.get_subscription_count() >= 2 for p in pubs.values())
                      and all(s.get_publisher_count() >= 1 for s in subs), 90, "leader, worker and recorder")
        # wa, wc on the leader; wb on the worker process (round-robin split)
        kids = _pids_of_workers(proc.pid)
        assert len(kids) == 2  # the worker and the recorder
        # realtime.cpu_affinity: on every thread of the leader and of the worker (which applies it at the end of
        # its start-up, just after subscribing); the recorder keeps every CPU
        def affinities() -> dict[tuple[int, bool], set]:
            out = {}
            for pid in [proc.pid, *kids]:
                rec = b"record" in open(f"/proc/{pid}/cmdline", "rb").read()
                out[(pid, rec)] = {tuple(sorted(os.sched_getaffinity(int(t)))) for t in os.listdir(f"/proc/{pid}/task")}
            return out

        def applied() -> bool:
            return all(v == {tuple(allowed) if rec else (allowed[-1],)} for (_, rec), v in affinities().items())

        t_end = time.monotonic() + 20.0
        while not applied() and time.monotonic() < t_end:
            time.sleep(0.05)
        assert applied(), affinities()
        eng = ContactEngine(C.NodeConfig.from_dict(raw), warm_up=False)
        poses = [eng.nominal_pose(lat, yaw, 0.1) for lat, yaw in ((0.0, 0.0), (3.0, 0.004), (-2.0, -0.003))]
        stamp = time.time_ns()

        def send_all(model: str) -> None:
            nonlocal stamp
            n0 = {i: len(got[i]) for i in IDS}
            for p in poses:
                pos, qq = pose_to_ros(p)
                for i in IDS:
                    stamp += 1000
                    m = PoseStamped()
                    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                    m.header.frame_id = "track"
                    m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
                    o = m.pose.orientation
                    o.x, o.y, o.z, o.w = qq
                    pubs[i].publish(m)
            # 60 s: 20 s timed out once at load 3; the wait ends as soon as every answer is in
            cl.spin_until(lambda: all(len(got[i]) == n0[i] + len(poses) for i in IDS), 60, "all results")
            for i in IDS:
                for p, out in zip(poses, got[i][n0[i]:]):
                    g = eng.geometry.evaluate(eng.pose(p))
                    assert out.model == model and out.wheelset_id == i
                    for side in ("left", "right"):
                        exp = wheel_to_si(solve_wheel(g[side], model, material=eng.material,
                                                      **eng.cfg.model_options), side)
                        w = getattr(out, side)
                        assert w.status == exp.status
                        assert w.normal_force == pytest.approx(exp.normal_force_N, rel=1e-9, abs=1e-9)

        send_all(C.DEFAULTS["model"])
        # a runtime change on the leader reaches the worker (parameter events)
        cli = cl.node.create_client(SetParameters, "/mkpyaw_contact_node/set_parameters")
        assert cli.wait_for_service(timeout_sec=10)
        fut = cli.call_async(SetParameters.Request(parameters=[Parameter("model", value="kp").to_parameter_msg()]))
        cl.spin_until(fut.done, 20, "set_parameters")
        assert fut.result().results[0].successful
        t_end = time.monotonic() + 10
        while True:  # the worker applies it when the parameter event arrives
            send_all_ok = True
            try:
                send_all("kp")
            except AssertionError:
                send_all_ok = False
                if time.monotonic() > t_end:
                    raise
            if send_all_ok:
                break
        assert T.stop(proc, timeout_s=30) == 0
        text = open(log).read()
        assert "Traceback" not in text, text[-3000:]
        assert _pids_of_workers(proc.pid) == []
        # nothing recorded lost: every pose and every result of both processes
        from mcap.reader import make_reader

        with open(raw["record_path"], "rb") as fh:
            counts = {}
            summary = make_reader(fh).get_summary()
            topics = {cid: c.topic for cid, c in summary.channels.items()}
            for cid, n in summary.statistics.channel_message_counts.items():
                counts[topics[cid]] = n
        for i in IDS:
            assert counts[f"/mkpyaw/{i}/contact"] == len(got[i]), (counts, {k: len(v) for k, v in got.items()})
            assert counts[f"/wk/{i}/pose"] == len(got[i]), (counts, {k: len(v) for k, v in got.items()})
    finally:
        if proc.poll() is None:
            T.stop(proc)
        cl.close()


def test_killed_leader_takes_its_workers_along(tmp_path):
    import signal

    dom = T.unique_domain_id()
    raw = T.node_config(IDS[:2], "wk")
    raw["workers"] = 2
    log = str(tmp_path / "node.log")
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", T.write_config(str(tmp_path / "n.yaml"), raw)], dom, log)
    t_end = time.monotonic() + 90
    while "worker process(es)" not in open(log).read():
        assert proc.poll() is None and time.monotonic() < t_end, open(log).read()
        time.sleep(0.1)
    workers = _pids_of_workers(proc.pid)
    assert len(workers) == 1
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    t_end = time.monotonic() + 10
    while os.path.exists(f"/proc/{workers[0]}") and open(f"/proc/{workers[0]}/stat").read().split()[2] != "Z":
        assert time.monotonic() < t_end, "worker still running after its leader was killed"
        time.sleep(0.1)
