"""Contact node end to end: node in a subprocess (clean env, own ROS_DOMAIN_ID), poses from this process.

One node (2 wheelsets, recording on) serves the whole module; the tests run in file order and the last
one stops it with SIGTERM and reads the recording back with rosbags and mcap-ros2-support.
"""
from __future__ import annotations

import math
import os
import time

import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("mkpyaw_interfaces")

from mkpyaw_ros.contact import solve_wheel  # noqa: E402
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry  # noqa: E402
from mkpyaw_ros.results import ContactStatus  # noqa: E402
from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.ros import testing as T  # noqa: E402
from mkpyaw_ros.engine.convert import PaperPose, pose_to_ros, wheel_to_si  # noqa: E402
from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, WheelsetSetup  # noqa: E402

IDS = ["ws1", "ws2"]


class Session:
    """The running node and this process's publishers/subscribers, with everything sent and received."""

    def __init__(self, tmp: str) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, WrenchStamped
        from mkpyaw_interfaces.msg import WheelsetContact
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.domain = T.unique_domain_id()
        raw = T.node_config(IDS, "test")
        raw["record_path"] = os.path.join(tmp, "session.mcap")
        raw["publish"]["diagnostics_period"] = 0.2
        self.raw = raw
        self.record_path = raw["record_path"]
        self.cfg_path = T.write_config(os.path.join(tmp, "node.yaml"), raw)
        self.log = os.path.join(tmp, "node.log")
        self.proc = T.spawn("mkpyaw_ros.ros.node", ["--config", self.cfg_path], self.domain, self.log)
        self.client = T.RosClient(self.domain)
        n = self.client.node
        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.pubs = {i: n.create_publisher(PoseStamped, f"/test/{i}/pose", q) for i in IDS}
        self.sent = {i: [] for i in IDS}
        self.got = {i: [] for i in IDS}
        self.wrench = {(i, s): [] for i in IDS for s in ("left", "right")}
        self.diag = []
        self.subs = [n.create_subscription(WheelsetContact, f"/mkpyaw/{i}/contact",
                                           lambda m, i=i: self.got[i].append(m), q) for i in IDS]
        self.subs += [n.create_subscription(WrenchStamped, f"/mkpyaw/{i}/wrench/{s}",
                                            lambda m, k=(i, s): self.wrench[k].append(m), q)
                      for i in IDS for s in ("left", "right")]
        self.subs.append(n.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, 10))
        # ready: the node (and its recorder) subscribe to our poses, and we see its outputs
        self.client.spin_until(lambda: all(p.get_subscription_count() >= 2 for p in self.pubs.values())
                               and all(s.get_publisher_count() >= 1 for s in self.subs), 60, "the contact node")
        cfg = C.NodeConfig.from_dict(raw)
        self.cfg = cfg
        from mkpyaw_ros.profiles.core import load_rail, load_wheel

        p = cfg.profiles
        self.geometry = ContactGeometry(load_wheel(p["wheel_left"]), load_wheel(p["wheel_right"]),
                                        load_rail(p["rail_left"]), load_rail(p["rail_right"]),
                                        track=TrackSetup(**cfg.track_kwargs_mm),
                                        wheelset=WheelsetSetup(**cfg.wheelset_kwargs_mm))
        self.stamp_ns = time.time_ns()

    def pose_msg(self, pos, q, stamp_ns=None):
        if stamp_ns is None:
            self.stamp_ns += 1_000_000
            stamp_ns = self.stamp_ns
        return T.pose_stamped(pos, q, stamp_ns)

    def send(self, wid, pos, q, stamp_ns=None, wait=True):
        """Publish one pose; return its WheelsetContact."""
        m = self.pose_msg(pos, q, stamp_ns)
        n0 = len(self.got[wid])
        self.pubs[wid].publish(m)
        self.sent[wid].append(m)
        if wait:
            self.client.spin_until(lambda: len(self.got[wid]) > n0, 10, f"the result on {wid}")
            return self.got[wid][n0]
        return None

    def expected(self, p: PaperPose, model: str | None = None, **kw):
        """The library's answer for the same pose: ContactGeometry.evaluate + solve_wheel per wheel (SI), with
        the node's configured model unless ``model`` is given."""
        model = model or self.cfg.model
        g = self.geometry.evaluate(WheelsetPose(p.lateral_mm, p.vertical_mm, p.roll_rad, p.yaw_rad))
        opts = dict(self.cfg.model_options)
        opts.update(kw)
        return {s: wheel_to_si(solve_wheel(g[s], model, **opts), s) for s in ("left", "right")}

    def close(self):
        try:
            if self.proc.poll() is None:
                T.stop(self.proc)
        finally:
            self.client.close()


@pytest.fixture(scope="module")
def sess(tmp_path_factory):
    s = Session(str(tmp_path_factory.mktemp("ros_node")))
    yield s
    s.close()


def _nominal(sess, lateral_mm, yaw_rad, pen_mm=0.1) -> PaperPose:
    rc = sess.geometry.rigid_contact(lateral_mm, yaw_rad)
    return PaperPose(0.0, rc.lateral_mm, rc.vertical_mm + pen_mm, rc.roll_rad, rc.yaw_rad)


def _assert_wheel_equal(msg_wheel, exp, rtol=1e-6):
    assert msg_wheel.status == exp.status, (msg_wheel.message, exp.message)
    assert msg_wheel.normal_force == pytest.approx(exp.normal_force_N, rel=rtol, abs=1e-6)
    assert msg_wheel.approach == pytest.approx(exp.approach_m, rel=rtol, abs=1e-12)
    assert msg_wheel.max_pressure == pytest.approx(exp.max_pressure_Pa, rel=rtol, abs=1e-3)
    assert (msg_wheel.force.x, msg_wheel.force.y, msg_wheel.force.z) == pytest.approx(exp.force_N, rel=rtol, abs=1e-6)
    assert len(msg_wheel.patches) == len(exp.patches)
    for mp, ep in zip(msg_wheel.patches, exp.patches):
        assert (mp.contact_point.x, mp.contact_point.y, mp.contact_point.z) == pytest.approx(ep.contact_point_m,
                                                                                             abs=1e-9)
        assert mp.contact_angle == pytest.approx(ep.contact_angle_rad, abs=1e-9)
        assert mp.area == pytest.approx(ep.area_m2, rel=rtol)
        assert mp.half_length_max == pytest.approx(ep.half_length_max_m, rel=rtol)
        assert mp.lateral_extent == pytest.approx(ep.lateral_extent_m, rel=rtol)
        assert mp.rolling_radius == pytest.approx(ep.rolling_radius_m, rel=1e-9)
        assert mp.normal_force == pytest.approx(ep.normal_force_N, rel=rtol)
        assert mp.on_flange == ep.on_flange


def test_results_equal_the_library_for_the_same_pose(sess):
    for lat, yaw in ((0.0, 0.0), (3.0, 0.01), (-4.0, -0.02), (5.5, 0.015)):
        p = _nominal(sess, lat, yaw)
        pos, q = pose_to_ros(p)
        out = sess.send("ws1", pos, q)
        exp = sess.expected(p)
        assert out.wheelset_id == "ws1" and out.model == C.DEFAULTS["model"] and out.mode == "penetration"
        assert out.header.frame_id == "track"
        assert out.header.stamp == sess.sent["ws1"][-1].header.stamp
        assert 0.0 < out.computation_time < 1.0
        _assert_wheel_equal(out.left, exp["left"])
        _assert_wheel_equal(out.right, exp["right"])
        assert out.left.normal_force > 1e4 and out.right.normal_force > 1e4   # 0.1 mm into the rails: tens of kN
        assert out.left.side == out.left.SIDE_LEFT and out.right.side == out.right.SIDE_RIGHT


def test_flange_climbing_is_published_with_its_warning(sess):
    # Y = 8 mm: the right wheel's contact lies beyond the steepest flange point at a face still steeper than
    # 45 deg: computed, FLANGE_CONTACT, and the geometry's warning in the published message
    p = _nominal(sess, 8.0, 0.0)
    out = sess.send("ws1", *pose_to_ros(p))
    exp = sess.expected(p)
    _assert_wheel_equal(out.right, exp["right"])
    assert out.right.status == ContactStatus.FLANGE_CONTACT and out.right.normal_force > 1e4
    assert "climbing the flange" in out.right.message and out.right.message == exp["right"].message
    assert out.left.message == ""


def test_wrench_per_wheel_matches_the_contact_message(sess):
    sess.client.spin_until(lambda: len(sess.wrench[("ws1", "right")]) >= len(sess.got["ws1"]), 5, "wrenches")
    for side in ("left", "right"):
        w = sess.wrench[("ws1", side)][-1]
        c = getattr(sess.got["ws1"][-1], side)
        assert w.header.stamp == sess.got["ws1"][-1].header.stamp
        assert (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z) == pytest.approx((c.force.x, c.force.y,
                                                                                         c.force.z))


def test_multi_wheelset_outputs_are_separate(sess):
    poses = {"ws1": _nominal(sess, 2.0, 0.005), "ws2": _nominal(sess, -2.0, -0.005)}
    n0 = {i: len(sess.got[i]) for i in IDS}
    for _ in range(3):
        for i in IDS:
            sess.send(i, *pose_to_ros(poses[i]), wait=False)
    sess.client.spin_until(lambda: all(len(sess.got[i]) == n0[i] + 3 for i in IDS), 10, "both wheelsets")
    for i in IDS:
        exp = sess.expected(poses[i])
        for m, sent in zip(sess.got[i][n0[i]:], sess.sent[i][-3:]):
            assert m.wheelset_id == i and m.header.stamp == sent.header.stamp
            _assert_wheel_equal(m.left, exp["left"])
            _assert_wheel_equal(m.right, exp["right"])
    # the mirrored pose swaps the wheels (left/right symmetry of the set-up)
    a, b = sess.got["ws1"][-1], sess.got["ws2"][-1]
    assert a.left.normal_force == pytest.approx(b.right.normal_force, rel=1e-6)


def test_bad_input_gets_a_status_and_the_node_keeps_running(sess):
    good = pose_to_ros(_nominal(sess, 1.0, 0.0))
    pos, q = good
    S = ContactStatus
    cases = [
        ((math.nan, pos[1], pos[2]), q, S.INVALID_INPUT, "NaN"),
        ((pos[0], math.inf, pos[2]), q, S.INVALID_INPUT, "inf"),
        (pos, (q[0], q[1], q[2] + 0.05, q[3]), S.INVALID_INPUT, "quaternion"),
        ((pos[0], 0.5, pos[2]), q, S.OUT_OF_RANGE, "lateral"),
        ((pos[0], pos[1], 3.0), q, S.OUT_OF_RANGE, "vertical"),
    ]
    for p_, q_, status, word in cases:
        out = sess.send("ws2", p_, q_)
        for w in (out.left, out.right):
            assert w.status == status and word in w.message
            assert w.normal_force == 0.0 and len(w.patches) == 0
    ok = sess.send("ws2", pos, q)
    assert ok.left.status == S.OK and ok.right.status == S.OK
    # a stamp older than the last accepted one: rejected; the next in-order pose is fine
    out = sess.send("ws2", pos, q, stamp_ns=sess.stamp_ns - 200_000_000)
    assert out.left.status == S.INVALID_INPUT and "out of order" in out.left.message
    assert sess.send("ws2", pos, q).right.status == S.OK
    # diagnostics: a WARN for ws2 with the rejected counts, the node still alive
    n0 = len(sess.diag)
    sess.client.spin_until(lambda: len(sess.diag) > n0, 5, "diagnostics")
    st = None
    for arr in sess.diag:
        for s in arr.status:
            if s.hardware_id == "ws2" and s.level == s.WARN:
                st = s
    assert st is not None, "no WARN diagnostic for ws2"
    vals = {kv.key: kv.value for kv in st.values}
    assert int(vals["status_invalid_input"]) >= 8 and int(vals["status_out_of_range"]) >= 4
    assert float(vals["rate_hz"]) >= 0.0 and "computation_p99_ms" in vals
    assert sess.proc.poll() is None


def _set(sess, **params):
    from rclpy.parameter import Parameter
    from rcl_interfaces.srv import SetParameters

    cli = sess.client.node.create_client(SetParameters, "/mkpyaw_contact_node/set_parameters")
    assert cli.wait_for_service(timeout_sec=10)
    req = SetParameters.Request(parameters=[Parameter(k.replace("__", "."), value=v).to_parameter_msg()
                                            for k, v in params.items()])
    fut = cli.call_async(req)
    sess.client.spin_until(fut.done, 30, "set_parameters")
    sess.client.node.destroy_client(cli)
    return fut.result().results


def test_parameter_update_accepted_and_rejected(sess):
    p = _nominal(sess, 3.0, 0.01)
    pos, q = pose_to_ros(p)
    (r,) = _set(sess, model="kp")
    assert r.successful, r.reason
    out = sess.send("ws1", pos, q)
    assert out.model == "kp"
    exp = sess.expected(p, model="kp")
    _assert_wheel_equal(out.right, exp["right"])
    for kw, word in (({"model": "foo"}, "model must be one of"), ({"fixed_approach": -1.0}, "fixed_approach"),
                     ({"wheelsets__ids": ["a"]}, "read-only"), ({"profiles__wheel_left": "NoSuchWheel"}, "NoSuchWheel"),
                     ({"mode": 3}, "mode must be one of"), ({"discretisation__strips_m": 1e-4}, "unknown option")):
        (r,) = _set(sess, **kw)
        assert not r.successful and word in r.reason, r.reason
    # fixed approach: both wheels at the prescribed 0.05 mm
    rs = _set(sess, model="mkp-yaw", mode="fixed_approach", fixed_approach=5e-5)
    assert all(r.successful for r in rs)
    out = sess.send("ws1", pos, q)
    assert out.mode == "fixed_approach"
    assert out.left.approach == pytest.approx(5e-5) and out.right.approach == pytest.approx(5e-5)
    exp = sess.expected(p, model="mkp-yaw", approach_mm=0.05)
    _assert_wheel_equal(out.left, exp["left"])
    (r,) = _set(sess, mode="penetration")
    assert r.successful
    assert sess.send("ws1", pos, q).model == "mkp-yaw"


def test_record_from_node_takes_the_effective_parameters(sess, tmp_path):
    """`mkpyaw record --from-node` asks the running node for its parameters (runtime changes included)."""
    (r,) = _set(sess, wheel_load=65000.0)
    assert r.successful
    out = str(tmp_path / "from_node.mcap")
    proc = T.spawn("mkpyaw_ros.cli.main", ["record", "--from-node", "/mkpyaw_contact_node", "-o", out,
                                           "--duration", "0.3"], sess.domain, str(tmp_path / "rec.log"))
    assert proc.wait(timeout=60) == 0, open(tmp_path / "rec.log").read()
    from mcap.reader import make_reader

    with open(out, "rb") as fh:
        atts = {a.name: a.data for a in make_reader(fh).iter_attachments()}
    cfg = C.parse_yaml(atts["config.yaml"].decode())
    assert cfg["wheel_load"] == 65000.0
    assert cfg["wheelsets"]["pose_topics"] == [f"/test/{i}/pose" for i in IDS]
    assert cfg["profiles"]["rail_right"] in atts


def test_sigterm_finalises_a_recording_with_nothing_missing(sess):
    # everything we received has been published; wait for the last wrenches, then stop the node
    sess.client.spin_until(lambda: all(len(sess.wrench[(i, s)]) == len(sess.got[i]) for i in IDS
                                       for s in ("left", "right")), 10, "all wrenches")
    n_diag = len(sess.diag)
    assert T.stop(sess.proc, timeout_s=15) == 0
    for _ in range(20):
        sess.client.spin(0.01)
    log = open(sess.log).read()
    assert "Traceback" not in log, log[-3000:]
    expect = {f"/test/{i}/pose": len(sess.sent[i]) for i in IDS}
    expect.update({f"/mkpyaw/{i}/contact": len(sess.got[i]) for i in IDS})
    expect.update({f"/mkpyaw/{i}/wrench/{s}": len(sess.wrench[(i, s)]) for i in IDS for s in ("left", "right")})

    # mcap-ros2-support: summary present (finalised), decoded messages equal what we received
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(sess.record_path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        by_topic: dict[str, list] = {}
        for _, ch, msg, dec in reader.iter_decoded_messages():
            by_topic.setdefault(ch.topic, []).append((msg, dec))
        chans = {c.topic: c for c in summary.channels.values()}
        atts = {a.name: a for a in reader.iter_attachments()}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    for topic, n in expect.items():
        assert len(by_topic.get(topic, [])) == n, (topic, len(by_topic.get(topic, [])), n)
    assert len(by_topic.get("/diagnostics", [])) >= min(n_diag, 1)
    for i in IDS:
        for (msg, dec), got in zip(by_topic[f"/mkpyaw/{i}/contact"], sess.got[i]):
            assert dec.sequence == got.sequence and dec.right.normal_force == got.right.normal_force
            assert msg.publish_time == got.header.stamp.sec * 1_000_000_000 + got.header.stamp.nanosec
        for (_, dec), sent in zip(by_topic[f"/test/{i}/pose"], sess.sent[i]):
            assert dec.pose.position.y == sent.pose.position.y or (math.isnan(dec.pose.position.x))
    ch = chans["/mkpyaw/ws1/contact"]
    assert ch.message_encoding == "cdr" and ch.metadata["topic_type_hash"].startswith("RIHS01_")
    assert "reliability: reliable" in ch.metadata["offered_qos_profiles"]
    assert meta["mkpyaw_session"]["format_version"] == "1"
    cfg = C.parse_yaml(atts["config.yaml"].data.decode())
    assert cfg["profiles"]["wheel_left"] in atts
    # runtime parameter changes followed by the recorder process (/parameter_events)
    changes = sorted(k for k in atts if k.startswith("config_changes/"))
    assert len(changes) >= 4
    last = C.parse_yaml(atts[changes[-1]].data.decode())
    assert last["wheel_load"] == 65000.0 and last["mode"] == "penetration" and last["model"] == "mkp-yaw"
    assert any(C.parse_yaml(atts[k].data.decode())["model"] == "kp" for k in changes)
    # the recording alone reproduces a case: rebuild the engine from the attachments, recompute a pose
    from mkpyaw_ros.engine.convert import pose_from_ros
    from mkpyaw_ros.engine.contact_engine import ContactEngine

    eng = ContactEngine(C.NodeConfig.from_dict(cfg), attachments={k: a.data for k, a in atts.items()}, warm_up=False)
    _, pose_dec = by_topic["/test/ws1/pose"][0]
    pp = pose_dec.pose
    chk = pose_from_ros((pp.position.x, pp.position.y, pp.position.z),
                        (pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w))
    res = eng.compute(chk.pose)
    assert res["right"].normal_force_N == pytest.approx(sess.got["ws1"][0].right.normal_force, rel=1e-6)

    # rosbags reads the same file, custom types from the embedded schema
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    with AnyReader([Path(sess.record_path)]) as ar:
        counts = {c.topic: c.msgcount for c in ar.connections}
        for topic, n in expect.items():
            assert counts[topic] == n
        conns = [c for c in ar.connections if c.topic == "/mkpyaw/ws2/contact"]
        decoded = [ar.deserialize(raw, c.msgtype) for c, _, raw in ar.messages(connections=conns)]
    assert [d.left.status for d in decoded] == [g.left.status for g in sess.got["ws2"]]


@pytest.mark.parametrize("change,words", [
    ({"model": "foo"}, "model must be one of"),
    ({"profiles": {"wheel_left": "NoSuchWheel"}}, "NoSuchWheel"),
    ({"record_path": "/proc/no/such/dir/x.mcap"}, "mkpyaw-node: error"),
])
def test_node_refuses_a_bad_configuration_with_a_clear_message(tmp_path, change, words):
    raw = C.merge(C.load_yaml(C.default_config_path()), change)
    path = T.write_config(str(tmp_path / "bad.yaml"), raw)
    log = str(tmp_path / "node.log")
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path], T.unique_domain_id(), log)
    assert proc.wait(timeout=60) == 2
    text = open(log).read()
    assert words in text and "Traceback" not in text, text
