"""The vehicle topics (docs/ros.md "Vehicle topics"): one geometry_msgs/PoseArray per vehicle step in, ONE
mkpyaw_interfaces/VehicleContact out, each element exactly the WheelsetContact of the wheelset topic.

In process (ContactNode with its publishers captured): the VehicleContact bytes, decoded by rclpy, against
the same node's wheelset-topic answers for the same poses, on the table path (elements written by the
hot path at their offset) and the general path (geometry: direct), mixed steps, header lengths of every
alignment, bad input, diagnostics counts.  Then a real node subprocess with its child recorder: the
recording read back with mcap-ros2-support, ``kvm-batch`` cases from the VehicleContact elements, ``mkpyaw
play`` of the PoseArray.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("mkpyaw_interfaces")

from geometry_msgs.msg import Pose, PoseArray  # noqa: E402
from mkpyaw_interfaces.msg import VehicleContact, WheelsetContact  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from mkpyaw_ros.engine import config as C  # noqa: E402
from mkpyaw_ros.engine.convert import pose_to_ros  # noqa: E402
from mkpyaw_ros.results import ContactStatus as S  # noqa: E402
from mkpyaw_ros.ros import testing as T  # noqa: E402

IDS = ["ws1", "ws2", "ws3", "ws4"]
# (lateral mm, yaw rad, mm below rigid contact) per wheelset: one-patch and flange poses the table serves
SERVED = [(3.0, 0.01, 0.1), (-4.0, -0.02, 0.1), (2.0, 0.0, 0.08), (6.0, 0.01, 0.1)]
DEEP = (3.0, 0.01, 0.5)      # 0.5 mm > limits.approach 0.3 mm: the general path answers OUT_OF_RANGE


def _array(poses, stamp_ns: int, frame: str = "track") -> PoseArray:
    m = PoseArray()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    m.header.frame_id = frame
    for pos, q in poses:
        p = Pose()
        p.position.x, p.position.y, p.position.z = (float(v) for v in pos)
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = (float(v) for v in q)
        m.poses.append(p)
    return m


class InProcess:
    """A ContactNode in this process with every output captured (no transport)."""

    def __init__(self, ctx, geometry: str, cache: str, **extra) -> None:
        from mkpyaw_ros.ros.node import ContactNode

        raw = T.node_config(IDS, f"inproc_{geometry}", geometry)
        raw["table"] = {"cache_dir": cache}
        raw["output_namespace"] = f"/inproc_{geometry}_out"
        raw["vehicle"] = {"pose_topic": f"/inproc_{geometry}/vehicle/poses"}
        raw.update(extra)
        self.node = n = ContactNode(raw, context=ctx)
        self.vehicle: list[bytes] = []
        self.contact: dict[str, list[bytes]] = {w: [] for w in IDS}
        self.wrenches: list[bytes] = []
        self.diag: list = []
        n._pub_vehicle.publish = self.vehicle.append
        for w in IDS:
            n._pub_contact[w].publish = self.contact[w].append
            for p in n._pub_wrench.get(w, {}).values():
                p.publish = self.wrenches.append
        n._pub_diag.publish = self.diag.append

    def ros_pose(self, lateral_mm: float, yaw_rad: float, pen_mm: float):
        return pose_to_ros(self.node.engine.nominal_pose(lateral_mm, yaw_rad, pen_mm))

    def step_and_compare(self, poses, stamp_ns: int, frame: str = "track") -> VehicleContact:
        """One vehicle step, then each pose on its wheelset topic with the same header: the elements equal
        the wheelset answers in every field but sequence (one on) and computation_time."""
        n0 = len(self.vehicle)
        out = self.node.on_vehicle_raw(serialize_message(_array(poses, stamp_ns, frame)))
        assert len(self.vehicle) == n0 + 1 and self.vehicle[-1] == out
        v = deserialize_message(out, VehicleContact)
        assert [e.wheelset_id for e in v.wheelsets] == IDS
        for w, e, (pos, q) in zip(IDS, v.wheelsets, poses):
            t = T.pose_stamped(pos, q, stamp_ns, frame)
            ref = deserialize_message(self.node.on_pose_raw(w, serialize_message(t)), WheelsetContact)
            assert ref.sequence == e.sequence + 1 and e.computation_time > 0.0
            e.sequence, e.computation_time = ref.sequence, ref.computation_time
            assert e == ref, w
            assert e.header == v.header
        return v


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return str(tmp_path_factory.mktemp("vehicle_cache"))


@pytest.fixture(scope="module")
def ctx():
    c = rclpy.Context()
    rclpy.init(context=c, domain_id=T.unique_domain_id())
    yield c
    rclpy.try_shutdown(context=c)


@pytest.mark.parametrize("geometry", ["table", "direct"])
def test_vehicle_elements_equal_the_wheelset_topic_answers(ctx, cache, geometry):
    ip = InProcess(ctx, geometry, cache)
    node = ip.node
    assert (node.fast is not None) == (geometry == "table")
    served = [ip.ros_pose(*c) for c in SERVED]
    stamp = 1_700_000_000_000_000_000
    v = ip.step_and_compare(served, stamp)
    assert v.sequence == 0 and 0.0 < v.computation_time < 1.0
    assert all(w.status in (S.OK, S.FLANGE_CONTACT) and w.normal_force > 1e3
               for e in v.wheelsets for w in (e.left, e.right))
    if geometry == "table":
        assert all(node.state[w].table_poses == 2 for w in IDS)   # the vehicle element and the wheelset pose
    # mixed steps: NaN, a bad quaternion and an approach beyond the limit (general path) beside served poses;
    # frame_ids of every length mod 8 shift every element's offset
    (pos, q) = served[0]
    mixed = [served[0], ((math.nan, pos[1], pos[2]), q), ip.ros_pose(*DEEP), (pos, (q[0], q[1], q[2] + 0.05, q[3]))]
    for k, frame in enumerate(["track", "", "t", "tr", "trk", "trac", "track_", "track_f", "track_fr"]):
        stamp += 1_000_000
        v = ip.step_and_compare(mixed if k % 2 else served, stamp, frame)
        assert v.sequence == k + 1
        if k % 2:
            e = v.wheelsets          # a mixed step
    assert [e[i].left.status for i in range(4)] == [S.OK, S.INVALID_INPUT, S.OUT_OF_RANGE, S.INVALID_INPUT]
    assert "NaN" in e[1].left.message and "quaternion" in e[3].left.message and "limits.approach" in e[2].left.message
    # the wheelset topics, wrenches: nothing from the vehicle steps (the wheelset poses above: one each)
    assert [len(ip.contact[w]) for w in IDS] == [10] * 4
    assert len(ip.wrenches) == 2 * 4 * 10
    node.destroy_node()


def test_vehicle_bad_input_every_wheelset_gets_a_status(ctx, cache):
    ip = InProcess(ctx, "table", cache)
    node = ip.node
    good = [ip.ros_pose(*c) for c in SERVED]
    stamp = 1_700_000_000_000_000_000

    def step(data):
        return deserialize_message(node.on_vehicle_raw(data), VehicleContact)

    v = step(serialize_message(_array(good, stamp)))
    assert all(e.left.status != S.INVALID_INPUT for e in v.wheelsets)
    cases = [
        (serialize_message(_array(good[:3], stamp + 1)), "3 pose(s) for 4 wheelset(s)", True),
        (serialize_message(_array(good + good[:1], stamp + 2)), "5 pose(s) for 4 wheelset(s)", True),
        (serialize_message(_array([], stamp + 3)), "0 pose(s) for 4 wheelset(s)", True),
        (b"\x00\x01\x00\x00\x07", "malformed PoseArray", False),
        (serialize_message(_array(good, stamp + 4))[:-20], "malformed PoseArray", True),   # header readable
        (serialize_message(_array(good, stamp - 100_000_000)), "out of order", True),
    ]
    for data, word, header in cases:
        v = step(data)
        assert len(v.wheelsets) == 4
        for e, w in zip(v.wheelsets, IDS):
            assert e.wheelset_id == w
            for wh in (e.left, e.right):
                assert wh.status == S.INVALID_INPUT and word in wh.message, (word, wh.message)
                assert wh.normal_force == 0.0 and len(wh.patches) == 0
            assert (e.header.frame_id == "track") == header and e.header == v.header
    v = step(serialize_message(_array(good, stamp + 5)))     # in order again: computed
    assert all(e.left.status in (S.OK, S.FLANGE_CONTACT) for e in v.wheelsets)
    assert [e.sequence for e in v.wheelsets] == [len(cases) + 1] * 4 and v.sequence == len(cases) + 1
    # /diagnostics: every wheelset received and answered each vehicle step; the vehicle's own counts
    node.publish_diagnostics()
    vals = {st.name.split(": ")[-1]: {kv.key: kv.value for kv in st.values} for st in ip.diag[-1].status}
    for w in IDS:
        d = vals[f"wheelset {w}"]
        assert d["received"] == d["answered"] == str(len(cases) + 2)
        assert d["malformed"] == "2" and int(d["status_invalid_input"]) == 2 * len(cases)
    assert vals["vehicle"]["received"] == vals["vehicle"]["answered"] == str(len(cases) + 2)
    assert vals["vehicle"]["malformed"] == "2" and vals["vehicle"]["wrong_pose_count"] == "3"
    node.destroy_node()


def test_vehicle_configuration_errors_and_off():
    base = T.node_config(IDS, "cfg")
    with pytest.raises(C.ConfigError, match="reserved for the vehicle"):
        C.NodeConfig.from_dict({**base, "wheelsets": {"ids": ["ws1", "vehicle"], "pose_topics": []}})
    for clash in ("/cfg/ws2/pose", "mkpyaw/ws1/contact", "mkpyaw/vehicle/contact", "mkpyaw/ws3/wrench/left"):
        with pytest.raises(C.ConfigError, match="vehicle.pose_topic"):
            C.NodeConfig.from_dict({**base, "vehicle": {"pose_topic": clash}})
    with pytest.raises(C.ConfigError, match="vehicle.pose_topic must be"):
        C.NodeConfig.from_dict({**base, "vehicle": {"pose_topic": 3}})
    # a relative PoseArray topic that becomes a wheelset's once resolved in the namespace
    cfg = C.NodeConfig.from_dict({**base, "wheelsets": {"ids": IDS, "pose_topics": ["/ns/a", "b", "c", "d"]},
                                  "vehicle": {"pose_topic": "a"}})
    with pytest.raises(C.ConfigError, match="pose topic of a wheelset"):
        cfg.resolved(lambda t: t if t.startswith("/") else "/ns/" + t)
    # "" = off: a wheelset may then be called "vehicle"
    off = C.NodeConfig.from_dict({**base, "wheelsets": {"ids": ["vehicle"], "pose_topics": []},
                                  "vehicle": {"pose_topic": ""}})
    assert C.vehicle_topics(off) is None
    on = C.NodeConfig.from_dict(base).resolved()
    assert C.vehicle_topics(on) == {"poses": "/mkpyaw/vehicle/poses", "contact": "/mkpyaw/vehicle/contact"}


def test_vehicle_node_start_up_rejects_a_clash(ctx, cache):
    from mkpyaw_ros.ros.node import ContactNode

    raw = T.node_config(IDS, "clash")
    raw["vehicle"] = {"pose_topic": "/clash/ws1/pose"}
    with pytest.raises(C.ConfigError, match="pose topic of a wheelset"):
        ContactNode(raw, context=ctx)
    raw["vehicle"] = {"pose_topic": ""}
    raw["table"] = {"cache_dir": cache}
    node = ContactNode(raw, context=ctx)
    assert node.vehicle is None and node._pub_vehicle is None
    assert all(s.topic_name != "/mkpyaw/vehicle/poses" for s in node.subscriptions)
    node.destroy_node()


# ---------------------------------------------------------------------------------------------------
# a real node process with its child recorder; recording, kvm-batch, play

def test_vehicle_node_records_replays_and_plays(tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from mkpyaw_ros.batch.executor import CaseExecutor
    from mkpyaw_ros.batch.replay import run_kvm_batch, session_cases
    from mkpyaw_ros.session.reader import POSE_ARRAY_TYPE, VEHICLE_RESULT_TYPE, read_session

    dom = T.unique_domain_id()
    raw = T.node_config(IDS, "rec", "table")
    raw["table"] = {"cache_dir": str(tmp_path / "cache")}
    raw["vehicle"] = {"pose_topic": "/rec/vehicle/poses"}
    rec = str(tmp_path / "vehicle.mcap")
    raw["record_path"] = rec
    path = T.write_config(str(tmp_path / "node.yaml"), raw)
    log = str(tmp_path / "node.log")
    proc = T.spawn("mkpyaw_ros.ros.node", ["--config", path], dom, log)
    client = T.RosClient(dom)
    got: list[bytes] = []
    try:
        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pub = client.node.create_publisher(PoseArray, "/rec/vehicle/poses", q)
        sub = client.node.create_subscription(VehicleContact, "/mkpyaw/vehicle/contact", got.append, q, raw=True)
        client.spin_until(lambda: pub.get_subscription_count() >= 2 and sub.get_publisher_count() >= 1, 240,
                          "the node and its recorder")
        cfg = C.NodeConfig.from_dict(raw)
        from mkpyaw_ros.engine.contact_engine import ContactEngine

        eng = ContactEngine(cfg)
        stamp = 1_700_000_000_000_000_000
        steps = []
        for k in range(12):      # the hunting cycle's lateral positions, each wheelset its own phase
            stamp += 1_000_000
            poses = [pose_to_ros(eng.nominal_pose(5.0 * math.sin(0.5 * k + j), 0.004 * math.cos(0.5 * k + j), 0.1))
                     for j in range(4)]
            steps.append(serialize_message(_array(poses, stamp)))
        steps.insert(5, serialize_message(_array([], stamp)))        # wrong count
        steps.insert(8, b"\x00\x01\x00\x00\x07")                      # undecodable
        for data in steps:
            pub.publish(data)
        client.spin_until(lambda: len(got) >= len(steps), 60, "every vehicle answer")
        assert T.stop(proc) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        client.close()
    answers = [deserialize_message(b, VehicleContact) for b in got]
    assert [a.sequence for a in answers] == list(range(len(steps)))
    assert [e.sequence for e in answers[-1].wheelsets] == [len(steps) - 1] * 4
    # the recording, read back with mcap-ros2-support (session/reader.py decodes with the embedded schemas)
    s = read_session(rec)
    assert s.channels["/rec/vehicle/poses"].schema_name == POSE_ARRAY_TYPE
    assert s.channels["/mkpyaw/vehicle/contact"].schema_name == VEHICLE_RESULT_TYPE
    inputs = [m.data for m in s.iter_messages(["/rec/vehicle/poses"])]
    assert len(inputs) == len(steps)      # nothing lost, as sent (DDS pads a payload to 4 bytes: the 5-byte one)
    assert all(a == b or (len(b) % 4 and a[:len(b)] == b and len(a) % 4 == 0) for a, b in zip(inputs, steps))
    recorded = list(s.iter_messages(["/mkpyaw/vehicle/contact"]))
    assert [m.data for m in recorded] == got
    dec = s.decode(recorded[0])
    assert [e.wheelset_id for e in dec.wheelsets] == IDS and dec.wheelsets[0].left.normal_force > 1e3
    # kvm-batch: each contained WheelsetContact is a case (the wrong-count and undecodable steps have no pose)
    _, cases = session_cases(s)
    assert len(cases) == 4 * 12
    assert sorted({c.vehicle_sequence for c in cases}) == [k for k in range(len(steps)) if k not in (5, 8)]
    assert all(c.topic == "/mkpyaw/vehicle/contact" for c in cases)
    by = {(c.vehicle_sequence, c.wheelset_id): c for c in cases}
    a = answers[3].wheelsets[2]
    c = by[(3, "ws3")]
    assert c.stamp_ns == a.header.stamp.sec * 1_000_000_000 + a.header.stamp.nanosec and c.sequence == a.sequence
    assert c.recorded[0][3] == a.left.normal_force
    out = run_kvm_batch([rec], tmp_path / "kvm", CaseExecutor(workers=1, progress=False), kvm_options={"grid_mm": 0.5},
                        every=6)
    assert len(out.rows) == 2 * 4 * 2
    assert all(abs(r["fast_recompute_dN"]) < 1e-9 for r in out.rows if r["kvm_N"] > 0)
    k = read_session(out.mcaps[0])
    kv = [k.decode(m) for m in k.iter_messages(["/kvm/mkpyaw/vehicle/contact"])]
    assert [m.sequence for m in kv] == [0, 7]            # vehicle steps of the kept cases (every 6th pose)
    assert all([e.wheelset_id for e in m.wheelsets] == IDS and e.model == "kvm" for m in kv for e in m.wheelsets)
    # mkpyaw play republishes the PoseArray byte for byte
    dom = T.unique_domain_id()
    client = T.RosClient(dom)
    played: list[bytes] = []
    try:
        client.node.create_subscription(PoseArray, "/rec/vehicle/poses", played.append,
                                        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
        pp = subprocess.Popen([sys.executable, "-m", "mkpyaw_ros.cli.main", "play", rec, "--wait-subscribers", "10"],
                              env=T.child_env(dom), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        client.spin_until(lambda: len(played) >= len(steps) or pp.poll() is not None, 60, "played PoseArrays")
        text, _ = pp.communicate(timeout=30)
        client.spin_until(lambda: len(played) >= len(steps), 5, "the last PoseArrays")
    finally:
        if pp.poll() is None:
            pp.send_signal(signal.SIGINT)
        client.close()
    assert pp.returncode == 0, text
    assert played == inputs
    assert os.path.getsize(rec) > 0
