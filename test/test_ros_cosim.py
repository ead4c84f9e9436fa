"""The node as a co-simulation partner (issue 10): lock-step service, time jumps, safe penetration,
counted input, validated rebuilds, wrench moments, ROS conventions.

One node (2 wheelsets on the default relative topics, recording on, ``--executor single`` so that the
inputs lost before the node are counted) serves the module; the tests run in file order and the last
one stops it and reads the recording back.  The lifecycle node, ``__ns`` and ``qos_overrides`` get
their own short-lived processes.
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("mkpyaw_interfaces.srv")

from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.engine.contact_engine import ContactEngine  # noqa: E402
from mkpyaw_ros.engine.convert import pose_to_ros, wheel_to_si  # noqa: E402
from mkpyaw_ros.results import ContactStatus as S  # noqa: E402
from mkpyaw_ros.ros import testing as T  # noqa: E402

IDS = ["ws1", "ws2"]
NODE = "/mkpyaw_contact_node"


def _pose(pos, q, stamp_ns, frame="track"):
    from geometry_msgs.msg import PoseStamped

    m = PoseStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in pos)
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    return m


class Cosim:
    def __init__(self, tmp: str) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, WrenchStamped
        from mkpyaw_interfaces.msg import WheelsetContact
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.tmp = tmp
        self.domain = T.unique_domain_id()
        raw = C.load_yaml(C.default_config_path())
        raw["geometry"] = "direct"     # compared with the direct library to 1e-9, whatever the default (test_ros_table)
        raw["wheelsets"] = {"ids": IDS, "pose_topics": []}          # default: relative mkpyaw/<id>/pose
        raw["record_path"] = os.path.join(tmp, "cosim.mcap")
        raw["publish"]["diagnostics_period"] = 0.2
        self.raw = raw
        path = T.write_config(os.path.join(tmp, "node.yaml"), raw)
        self.log = os.path.join(tmp, "node.log")
        self.proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path, "--executor", "single"], self.domain, self.log)
        self.client = T.RosClient(self.domain)
        n = self.client.node
        q = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)   # the burst's answers all fit
        self.pubs = {i: n.create_publisher(PoseStamped, f"/mkpyaw/{i}/pose", q) for i in IDS}
        self.got = {i: [] for i in IDS}
        self.wrench = {(i, s): [] for i in IDS for s in ("left", "right")}
        self.diag: list = []
        self.subs = [n.create_subscription(WheelsetContact, f"/mkpyaw/{i}/contact",
                                           lambda m, i=i: self.got[i].append(m), q) for i in IDS]
        self.subs += [n.create_subscription(WrenchStamped, f"/mkpyaw/{i}/wrench/{s}",
                                            lambda m, k=(i, s): self.wrench[k].append(m), q)
                      for i in IDS for s in ("left", "right")]
        self.subs.append(n.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, 50))
        self.client.spin_until(lambda: all(p.get_subscription_count() >= 2 for p in self.pubs.values())
                               and all(s.get_publisher_count() >= 1 for s in self.subs), 90, "the contact node")
        self.client.spin_until(lambda: len(self.diag) > 0, 90, "the node spinning (first diagnostics)")
        self.engine = ContactEngine(C.NodeConfig.from_dict(raw), warm_up=False)
        import time

        self.t_ns = time.time_ns()
        self.service_results = 0

    def stamp(self, dt_ns: int = 1_000_000) -> int:
        self.t_ns += dt_ns
        return self.t_ns

    def send(self, wid, pos, q, stamp_ns=None, frame="track"):
        n0 = len(self.got[wid])
        self.pubs[wid].publish(_pose(pos, q, self.stamp() if stamp_ns is None else stamp_ns, frame))
        self.client.spin_until(lambda: len(self.got[wid]) > n0, 20, f"the result on {wid}")
        return self.got[wid][n0]

    def call(self, srv_type, name, req, timeout_s=30.0):
        cli = self.client.node.create_client(srv_type, f"{NODE}/{name}")
        assert cli.wait_for_service(timeout_sec=10), name
        fut = cli.call_async(req)
        self.client.spin_until(fut.done, timeout_s, name)
        self.client.node.destroy_client(cli)
        return fut.result()

    def diag_values(self, wid, after=0):
        """Key values of the latest diagnostics status of ``wid`` received after index ``after``."""
        n0 = max(after, len(self.diag))
        self.client.spin_until(lambda: len(self.diag) > n0, 10, "diagnostics")
        for arr in reversed(self.diag):
            for st in arr.status:
                if st.hardware_id == wid:
                    return st, {kv.key: kv.value for kv in st.values}
        raise AssertionError(f"no diagnostics for {wid}")

    def expected(self, paper):
        res = self.engine.compute(paper)
        return {s: wheel_to_si(res[s], s) for s in ("left", "right")}

    def close(self):
        try:
            if self.proc.poll() is None:
                T.stop(self.proc)
        finally:
            self.client.close()


@pytest.fixture(scope="module")
def cs(tmp_path_factory):
    s = Cosim(str(tmp_path_factory.mktemp("ros_cosim")))
    yield s
    s.close()


def _request(poses):
    from mkpyaw_interfaces.srv import ComputeContact

    req = ComputeContact.Request()
    req.wheelset_ids = [w for w, _ in poses]
    req.poses = [m for _, m in poses]
    return req


def test_compute_contact_service_answers_several_wheelsets_like_the_topics(cs):
    from mkpyaw_interfaces.srv import ComputeContact

    papers = {"ws1": cs.engine.nominal_pose(2.0, 0.004, 0.08), "ws2": cs.engine.nominal_pose(-3.0, -0.002, 0.05)}
    msgs = [(w, _pose(*pose_to_ros(p), cs.stamp())) for w, p in papers.items()]
    n0 = {w: len(cs.got[w]) for w in IDS}
    resp = cs.call(ComputeContact, "compute_contact", _request(msgs))
    assert resp.success, resp.message
    assert [r.wheelset_id for r in resp.results] == ["ws1", "ws2"]
    for r, (w, m) in zip(resp.results, msgs):
        exp = cs.expected(papers[w])
        assert r.header.stamp == m.header.stamp and r.header.frame_id == "track"
        for side in ("left", "right"):
            got = getattr(r, side)
            assert got.status == exp[side].status == S.OK
            assert got.normal_force == pytest.approx(exp[side].normal_force_N, rel=1e-9)
    # the same results went out on the topics (so the recording holds them), sequence per wheelset
    cs.client.spin_until(lambda: all(len(cs.got[w]) > n0[w] for w in IDS), 10, "service results on the topics")
    for r in resp.results:
        on_topic = cs.got[r.wheelset_id][n0[r.wheelset_id]]
        assert on_topic.sequence == r.sequence and on_topic.right.normal_force == r.right.normal_force
    assert resp.results[0].sequence == resp.results[1].sequence == 0   # each wheelset counts its own
    cs.service_results += 2
    # a malformed request: no results, a reason
    bad = cs.call(ComputeContact, "compute_contact", _request([("nope", msgs[0][1])]))
    assert not bad.success and "nope" in bad.message and not bad.results
    n0 = len(cs.diag)   # where the wheelset is not known: a counted diagnostic
    cs.client.spin_until(lambda: any(st.name.endswith(": requests") and st.level == st.WARN
                                     for arr in cs.diag[n0:] for st in arr.status), 10, "the rejected request")


def test_rigid_contact_service_gives_the_touching_pose(cs):
    from mkpyaw_interfaces.srv import RigidContact

    r = cs.call(RigidContact, "rigid_contact", RigidContact.Request(lateral=-0.004, yaw=0.01))
    assert r.success, r.message
    z, roll, paper = cs.engine.rigid_contact_ros(-0.004, 0.01)
    assert r.z == pytest.approx(z, abs=1e-12) and r.roll == pytest.approx(roll, abs=1e-12)
    assert r.pose.position.y == pytest.approx(-0.004) and r.pose.position.z == pytest.approx(z)
    # published as it is: zero force; 0.05 mm lower: both wheels carry load
    p, o = r.pose.position, r.pose.orientation
    q = (o.x, o.y, o.z, o.w)
    touch = cs.send("ws1", (p.x, p.y, p.z), q)
    assert all(abs(w.normal_force) < 1.0 for w in (touch.left, touch.right))
    lower = cs.send("ws1", (p.x, p.y, p.z - 5e-5), q)
    assert lower.left.status == S.OK and lower.right.status == S.OK
    assert 1e3 < lower.left.normal_force < 3e5 and 1e3 < lower.right.normal_force < 3e5
    off = cs.call(RigidContact, "rigid_contact", RigidContact.Request(lateral=0.08, yaw=0.0))
    assert not off.success and off.message


def test_penetration_beyond_the_limit_is_out_of_range_with_the_value(cs):
    z, roll, paper = cs.engine.rigid_contact_ros(0.0, 0.0)
    pos, q = pose_to_ros(paper)
    out = cs.send("ws1", (0.0, 0.0, z - 0.005), q)        # 5 mm below rigid contact: 31 MN before the limit
    for w in (out.left, out.right):
        assert w.status == S.OUT_OF_RANGE and w.normal_force == 0.0
        assert "limits.approach 0.3 mm" in w.message and "approach 4.9" in w.message


def test_wrench_torque_is_the_moment_of_the_patch_forces_about_the_track_origin(cs):
    out = cs.send("ws2", *pose_to_ros(cs.engine.nominal_pose(5.8, 0.003, 0.08)))
    i = len(cs.got["ws2"]) - 1
    cs.client.spin_until(lambda: len(cs.wrench[("ws2", "right")]) > i, 10, "wrenches")
    for side in ("left", "right"):
        c = getattr(out, side)
        w = cs.wrench[("ws2", side)][i].wrench
        f = np.sum([[p.force.x, p.force.y, p.force.z] for p in c.patches], axis=0)
        m = np.sum([np.cross([p.contact_point.x, p.contact_point.y, p.contact_point.z],
                             [p.force.x, p.force.y, p.force.z]) for p in c.patches], axis=0)
        assert (w.force.x, w.force.y, w.force.z) == pytest.approx(tuple(f), rel=1e-9)
        assert (w.torque.x, w.torque.y, w.torque.z) == pytest.approx(tuple(m), rel=1e-9, abs=1e-6)
        assert abs(w.torque.x) > 0.7 * abs(w.force.z)     # the force acts ~0.75 m beside the origin


def test_backward_jump_resets_far_future_does_not_poison_reset_service(cs):
    from mkpyaw_interfaces.srv import Reset

    pos, q = pose_to_ros(cs.engine.nominal_pose(1.0, 0.0, 0.05))
    assert cs.send("ws2", pos, q).right.status == S.OK
    # a small step back: out of order (INVALID_INPUT), the ordering is kept
    late = cs.send("ws2", pos, q, stamp_ns=cs.t_ns - 100_000_000)
    assert late.left.status == S.INVALID_INPUT and "out of order" in late.left.message
    # a simulator reset (stamps from 101 s to 0.5 s): reset with a warning, computed
    assert cs.send("ws2", pos, q, stamp_ns=101_000_000_000).left.status == S.OK
    back = cs.send("ws2", pos, q, stamp_ns=500_000_000)
    assert back.left.status == S.OK and back.right.status == S.OK
    st, vals = cs.diag_values("ws2")
    assert int(vals["time_jumps"]) >= 1 and st.level == st.WARN and "jumped back" in st.message
    # one stamp far in the future (2^31 - 1 s) does not block the wheelset
    assert cs.send("ws2", pos, q, stamp_ns=(2**31 - 1) * 1_000_000_000).left.status == S.OK
    assert cs.send("ws2", pos, q, stamp_ns=cs.stamp()).left.status == S.OK
    assert cs.send("ws2", pos, q).right.status == S.OK
    # ~/reset: a slightly older stamp is accepted afterwards, the sequence restarts
    r = cs.call(Reset, "reset", Reset.Request(wheelset_id="ws2"))
    assert r.success, r.message
    after = cs.send("ws2", pos, q, stamp_ns=cs.t_ns - 100_000_000)
    assert after.left.status == S.OK and after.sequence == 0
    assert not cs.call(Reset, "reset", Reset.Request(wheelset_id="nope")).success


def test_malformed_input_and_wrong_frame_are_answered_and_counted(cs):
    from rclpy.serialization import serialize_message

    n0 = len(cs.got["ws1"])
    good = serialize_message(_pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), cs.stamp()))
    cs.pubs["ws1"].publish(good[:30])                   # header readable, pose cut off
    cs.pubs["ws1"].publish(b"\x00\x01\x00\x00\x07")     # not even a header
    cs.client.spin_until(lambda: len(cs.got["ws1"]) >= n0 + 2, 10, "answers to malformed input")
    for m in cs.got["ws1"][n0:n0 + 2]:
        assert m.left.status == m.right.status == S.INVALID_INPUT and "malformed" in m.left.message
    assert cs.got["ws1"][n0 + 1].header.frame_id == "" and cs.got["ws1"][n0 + 1].header.stamp.sec == 0
    pos, q = pose_to_ros(cs.engine.nominal_pose(0.0, 0.0, 0.05))
    assert cs.send("ws1", pos, q, frame="map").left.status == S.OK   # computed, but flagged
    st, vals = cs.diag_values("ws1")
    assert int(vals["malformed"]) == 2 and int(vals["frame_id_mismatch"]) == 1
    assert st.level == st.WARN and "'map'" in st.message


def _set(cs, **params):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    req = SetParameters.Request(parameters=[Parameter(k.replace("__", "."), value=v).to_parameter_msg()
                                            for k, v in params.items()])
    return cs.call(SetParameters, "set_parameters", req, timeout_s=60).results


def test_rebuilds_are_checked_on_the_nominal_pose_and_descriptors_say_so(cs):
    from rcl_interfaces.srv import DescribeParameters

    for kw, word in (({"track__gauge_m": 1.0}, "no rigid contact"),
                     ({"wheelset__nominal_radius_m": 0.01}, "nominal_radius_m out of range Min: 0.1"),
                     ({"limits__approach": 0.0}, "limits.approach")):
        (r,) = _set(cs, **kw)
        assert not r.successful and word in r.reason, r.reason
    (r,) = _set(cs, track__gauge_m=1.437)                     # a plausible change is accepted
    assert r.successful, r.reason
    d = cs.call(DescribeParameters, "describe_parameters",
                DescribeParameters.Request(names=["limits.approach", "qos.depth", "wheelsets.ids", "model"]))
    by = {x.name: x for x in d.descriptors}
    approach = by["limits.approach"]
    assert approach.floating_point_range[0].to_value == 0.01 and "OUT_OF_RANGE" in approach.description
    assert by["qos.depth"].integer_range[0].from_value == 1 and by["qos.depth"].read_only
    assert by["wheelsets.ids"].read_only and not by["model"].read_only and "mkp-yaw" in by["model"].description


def test_burst_is_counted_received_answered_dropped(cs):
    """5000 poses as fast as possible into the keep-last 1000 queue: whatever the queue drops is counted
    (received + dropped = sent) and every received pose is answered."""
    from rclpy.serialization import serialize_message

    _, before = cs.diag_values("ws1")
    n0 = len(cs.got["ws1"])
    pos, q = pose_to_ros(cs.engine.nominal_pose(0.5, 0.0, 0.05))
    t0 = cs.stamp()
    data = [serialize_message(_pose(pos, q, t0 + k * 1000)) for k in range(5000)]
    for d in data:
        cs.pubs["ws1"].publish(d)
    cs.t_ns = t0 + 5000 * 1000

    def settled():
        _, v = cs.diag_values("ws1")
        return int(v["received"]) + int(v["dropped"]) - int(before["received"]) - int(before["dropped"]) >= 5000

    cs.client.spin_until(settled, 120, "the burst to be taken or counted as dropped")
    _, v = cs.diag_values("ws1")
    received = int(v["received"]) - int(before["received"])
    dropped = int(v["dropped"]) - int(before["dropped"])
    assert received + dropped == 5000
    assert int(v["answered"]) == int(v["received"])
    cs.client.spin_until(lambda: len(cs.got["ws1"]) >= n0 + received, 60, "every answer of the burst")
    print(f"burst of 5000 (keep-last {cs.raw['qos']['depth']}): received {received}, dropped {dropped}")


def test_looping_bag_resets_instead_of_blocking(cs, tmp_path):
    """`mkpyaw play --loop 3` of a 0.59 s bag: each later pass jumps back 0.59 s (> time.backward_jump)
    and is computed, not rejected as out of order.  (play starts once one subscriber matched: the first
    poses can reach the recorder before the node, hence "at least two passes".)"""
    sys.path.insert(0, os.path.dirname(__file__))
    from _batch_session_writer import write_session

    bag = write_session(tmp_path / "loop.mcap", n=60)
    _, before = cs.diag_values("ws1")
    n0 = len(cs.got["ws1"])
    r = subprocess.run([sys.executable, "-m", "mkpyaw_ros.cli.main", "play", str(bag), "--loop", "3", "--rate", "4",
                        "--wait-subscribers", "10", "--subscribers", "2"], env=T.child_env(cs.domain),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    cs.client.spin_until(lambda: len(cs.got["ws1"]) >= n0 + 120, 30, "answers to two passes")
    for _ in range(50):
        cs.client.spin(0.01)
    got = cs.got["ws1"][n0:]
    assert [m.header.stamp for m in got[-60:]] == [m.header.stamp for m in got[-120:-60]]
    assert all(w.status not in (S.INVALID_INPUT, S.OUT_OF_RANGE) for m in got for w in (m.left, m.right))
    _, v = cs.diag_values("ws1")
    assert int(v["time_jumps"]) - int(before["time_jumps"]) >= 1


def test_recording_holds_service_poses_results_and_final_counts(cs):
    cs.client.spin_until(lambda: all(len(cs.wrench[(i, s)]) == len(cs.got[i]) for i in IDS
                                     for s in ("left", "right")), 20, "all wrenches")
    assert T.stop(cs.proc, timeout_s=20) == 0
    log = open(cs.log).read()
    assert "Traceback" not in log, log[-3000:]
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    by: dict[str, list] = {}
    topics = [f"/mkpyaw/{i}/{t}" for i in IDS for t in ("contact", "service_pose")] + ["/diagnostics"]
    with open(cs.raw["record_path"], "rb") as fh:   # (the pose topics hold the malformed inputs as sent)
        for _, ch, _, dec in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=topics):
            by.setdefault(ch.topic, []).append(dec)
    for i in IDS:   # the recorder may hold more than this test's own subscription kept under load, never less
        assert len(by[f"/mkpyaw/{i}/contact"]) >= len(cs.got[i])
    assert len(by["/mkpyaw/ws1/service_pose"]) == len(by["/mkpyaw/ws2/service_pose"]) == 1
    last = {}
    for arr in by["/diagnostics"]:
        for st in arr.status:
            last[st.hardware_id] = {kv.key: kv.value for kv in st.values}
    for i in IDS:   # the final diagnostics (published on shutdown) count every answer of the session, all recorded
        assert int(last[i]["answered"]) == int(last[i]["received"]) == len(by[f"/mkpyaw/{i}/contact"])
    # kvm-batch finds the input of every answer, the service's too (its poses on <ns>/<id>/service_pose);
    # only the answers to malformed inputs have none (the recorded bytes do not decode), and say so
    from mkpyaw_ros.batch.replay import session_cases
    from mkpyaw_ros.session.reader import read_session

    sess = read_session(cs.raw["record_path"])
    _, cases = session_cases(sess)
    malformed = sum(int(last[i]["malformed"]) for i in IDS)
    assert malformed >= 1 and f"{malformed} undecodable input pose message(s) skipped" in " ".join(sess.warnings)
    assert len(cases) == sum(len(by[f"/mkpyaw/{i}/contact"]) for i in IDS) - malformed, sess.warnings
    assert sum(c.topic.endswith("/contact") for c in cases) == len(cases)


def test_namespace_moves_the_default_topics_and_qos_overrides_apply(tmp_path):
    from rclpy.qos import ReliabilityPolicy

    dom = T.unique_domain_id()
    raw = C.load_yaml(C.default_config_path())
    raw["wheelsets"] = {"ids": ["ws1"], "pose_topics": []}
    path = T.write_config(str(tmp_path / "n.yaml"), raw)
    log = str(tmp_path / "ns.log")
    override = "qos_overrides./veh1/mkpyaw/ws1/contact.publisher.reliability:=best_effort"
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path, "--ros-args", "-r", "__ns:=/veh1", "-p", override],
                   dom, log)
    client = T.RosClient(dom)
    try:
        n = client.node
        client.spin_until(lambda: n.count_publishers("/veh1/mkpyaw/ws1/contact") >= 1
                          and n.count_subscribers("/veh1/mkpyaw/ws1/pose") >= 1, 90, "the namespaced node")
        assert n.count_subscribers("/mkpyaw/ws1/pose") == 0
        (info,) = n.get_publishers_info_by_topic("/veh1/mkpyaw/ws1/contact")
        assert info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        (winfo,) = n.get_publishers_info_by_topic("/veh1/mkpyaw/ws1/wrench/left")
        assert winfo.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    finally:
        T.stop(proc)
        client.close()
    # an override for a topic the node does not have: refused with a message, not ignored
    bad = T.spawn("mkpyaw_ros.ros.node", ["--config", path, "--ros-args", "-p",
                                          "qos_overrides./no/such/topic.publisher.depth:=5"], dom, log)
    assert bad.wait(timeout=90) == 2
    text = open(log).read()
    assert "qos_overrides" in text and "/no/such/topic" in text and "Traceback" not in text, text


def test_lifecycle_node_configure_activate_deactivate_cleanup(tmp_path):
    from geometry_msgs.msg import PoseStamped
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    from mkpyaw_interfaces.msg import WheelsetContact
    from mkpyaw_interfaces.srv import ComputeContact

    dom = T.unique_domain_id()
    raw = T.node_config(["ws1"], "lc")
    allowed = sorted(os.sched_getaffinity(0))
    raw["realtime"] = {"priority": 0, "cpu_affinity": [allowed[-1]], "required": True}  # applied by configure
    path = T.write_config(str(tmp_path / "lc.yaml"), raw)
    log = str(tmp_path / "lc.log")
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path, "--lifecycle"], dom, log)
    client = T.RosClient(dom)
    n = client.node
    try:
        def call(srv, name, req):
            cli = n.create_client(srv, f"{NODE}/{name}")
            assert cli.wait_for_service(timeout_sec=60), name
            fut = cli.call_async(req)
            client.spin_until(fut.done, 60, name)
            n.destroy_client(cli)
            return fut.result()

        def transition(tid):
            assert call(ChangeState, "change_state", ChangeState.Request(transition=Transition(id=tid))).success

        assert call(GetState, "get_state", GetState.Request()).current_state.label == "unconfigured"
        assert n.count_subscribers("/lc/ws1/pose") == 0

        def cpus():
            return {tuple(sorted(os.sched_getaffinity(int(t)))) for t in os.listdir(f"/proc/{proc.pid}/task")}

        assert cpus() == {tuple(allowed)}
        transition(Transition.TRANSITION_CONFIGURE)
        assert cpus() == {(allowed[-1],)}
        eng = ContactEngine(C.NodeConfig.from_dict(raw), warm_up=False)
        pose = _pose(*pose_to_ros(eng.nominal_pose(1.0, 0.0, 0.05)), 10**9)
        req = ComputeContact.Request(wheelset_ids=["ws1"], poses=[pose])
        assert not call(ComputeContact, "compute_contact", req).success        # inactive: refused
        transition(Transition.TRANSITION_ACTIVATE)
        got: list = []
        n.create_subscription(WheelsetContact, "/mkpyaw/ws1/contact", got.append, 10)
        pub = n.create_publisher(PoseStamped, "/lc/ws1/pose", 10)
        client.spin_until(lambda: pub.get_subscription_count() >= 1, 30, "active subscription")
        resp = call(ComputeContact, "compute_contact", req)
        assert resp.success and resp.results[0].right.status == S.OK
        transition(Transition.TRANSITION_DEACTIVATE)
        client.spin_until(lambda: pub.get_subscription_count() == 0, 30, "inputs gone after deactivate")
        transition(Transition.TRANSITION_CLEANUP)
        assert call(GetState, "get_state", GetState.Request()).current_state.label == "unconfigured"
        transition(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert call(GetState, "get_state", GetState.Request()).current_state.label == "finalized"
    finally:
        T.stop(proc)
        client.close()
    with open(log) as fh:
        assert "Traceback" not in fh.read()


def test_clock_jump_with_sim_time_resets_every_wheelset(tmp_path):
    """use_sim_time: /clock from 101 s back to 0.5 s (a simulator reset) -> the ordering of every wheelset
    is reset (time_jumps in the diagnostics), so the simulator's new, smaller stamps are computed."""
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from mkpyaw_interfaces.msg import WheelsetContact
    from rosgraph_msgs.msg import Clock

    dom = T.unique_domain_id()
    raw = T.node_config(["ws1"], "clk")
    raw["publish"]["diagnostics_period"] = 0.1
    path = T.write_config(str(tmp_path / "clk.yaml"), raw)
    log = str(tmp_path / "clk.log")
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path, "--ros-args", "-p", "use_sim_time:=true"], dom, log)
    client = T.RosClient(dom)
    n = client.node
    try:
        got, diag = [], []
        n.create_subscription(WheelsetContact, "/mkpyaw/ws1/contact", got.append, 10)
        n.create_subscription(DiagnosticArray, "/diagnostics", diag.append, 10)
        clock = n.create_publisher(Clock, "/clock", 10)
        pub = n.create_publisher(PoseStamped, "/clk/ws1/pose", 10)
        client.spin_until(lambda: pub.get_subscription_count() >= 1 and clock.get_subscription_count() >= 1, 90,
                          "the node")
        eng = ContactEngine(C.NodeConfig.from_dict(raw), warm_up=False)
        pos, q = pose_to_ros(eng.nominal_pose(0.0, 0.0, 0.05))

        def step(t_s: float) -> None:
            sec, nsec = int(t_s), int(round((t_s - int(t_s)) * 1e9))
            clock.publish(Clock(clock=Time(sec=sec, nanosec=nsec)))
            for _ in range(10):
                client.spin(0.01)

        for t in (100.0, 100.5, 101.0):
            step(t)
        pub.publish(_pose(pos, q, 101 * 10**9))
        client.spin_until(lambda: len(got) >= 1, 20, "the first result")
        step(0.5)                                  # /clock jumps back: every wheelset's ordering is reset
        pub.publish(_pose(pos, q, 100_800_000_000))   # 0.2 s older than the last: out of order but for the reset
        client.spin_until(lambda: len(got) >= 2, 20, "the result after the jump")
        assert got[1].left.status == S.OK and got[1].right.status == S.OK
        step(0.6)
        client.spin_until(lambda: any(kv.key == "time_jumps" and int(kv.value) >= 1
                                      for arr in diag for st in arr.status for kv in st.values), 20,
                          "time_jumps in the diagnostics")
    finally:
        T.stop(proc)
        client.close()
    with open(log) as fh:
        text = fh.read()
    assert "/clock jumped" in text and "Traceback" not in text, text
