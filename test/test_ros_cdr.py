"""ros/cdr.py: the node's hand-written CDR equals rclpy's (de)serialisation, both ways."""
from __future__ import annotations

import math

import pytest

rclpy_serialization = pytest.importorskip("rclpy.serialization")
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from mkpyaw_interfaces.msg import WheelsetContact  # noqa: E402

from mkpyaw_ros.session import cdr  # noqa: E402
from mkpyaw_ros.engine.convert import PatchSI, WheelSI  # noqa: E402
from mkpyaw_interfaces.msg import ContactPatch, WheelContact  # noqa: E402

serialize, deserialize = rclpy_serialization.serialize_message, rclpy_serialization.deserialize_message


def _fill(msg, d):
    """Set an rclpy message's fields from a nested dict (unknown names raise: the dict's names are the message's)."""
    for k, v in d.items():
        if isinstance(v, dict):
            _fill(getattr(msg, k), v)
        else:
            setattr(msg, k, v)
    return msg


def _wheel_msg(w: WheelSI) -> WheelContact:
    """The rclpy WheelContact of ``cdr.wheel_dict`` (the one field source, also used by the KVM replay)."""
    d = cdr.wheel_dict(w)
    patches = [_fill(ContactPatch(), p) for p in d.pop("patches")]
    m = _fill(WheelContact(), d)
    m.patches = patches
    return m


def _pose(frame: str, sec: int = 12, nsec: int = 345) -> PoseStamped:
    m = PoseStamped()
    m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec = frame, sec, nsec
    p, o = m.pose.position, m.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = 1.25, -0.003, 2e-4, 0.1, -0.2, 0.3, math.sqrt(1 - 0.14)
    return m


def _patch(k: int, rr: float = 0.46) -> PatchSI:
    return PatchSI((0.1 * k, -0.7, 1e-4), 0.05 * k, rr, 0.012, 0.006, 7e-5, 1.2e9, 4e4 + k, (0.0, -3e3, 4e4),
                   k % 2 == 1)


def _wheel(side: str, n: int, message: str = "", rr: float = 0.46) -> WheelSI:
    return WheelSI(side, 2 if n > 1 else 0, message, 1e-4, 8e4, (0.0, 1.0, 8e4), 1.1e9,
                   [_patch(k, rr) for k in range(n)])


@pytest.mark.parametrize("frame", ["", "t", "track", "track_frame_long_name_1"])
def test_pose_decode_equals_rclpy(frame: str) -> None:
    m = _pose(frame)
    data = serialize(m)
    hend, sec, nsec, v = cdr.decode_pose_stamped(data)
    p, o = m.pose.position, m.pose.orientation
    assert (sec, nsec) == (12, 345)
    assert v == (p.x, p.y, p.z, o.x, o.y, o.z, o.w)
    assert data[16:hend - 1].decode() == frame


def test_malformed_pose_is_an_error_not_a_crash() -> None:
    data = serialize(_pose("track"))
    for bad in (b"", data[:10], data[:30], b"\x00\x00" + data[2:], data[:12] + b"\xff\xff\x00\x00" + data[16:]):
        with pytest.raises(cdr.CdrError):
            cdr.decode_pose_stamped(bad)


@pytest.mark.parametrize("frame", ["", "track", "abcdefg"])
@pytest.mark.parametrize("n_left,n_right,msg", [(0, 0, ""), (1, 2, "x"), (3, 0, "flange contact on the left")])
def test_wheelset_contact_encode_equals_rclpy(frame: str, n_left: int, n_right: int, msg: str) -> None:
    data = serialize(_pose(frame))
    hend = cdr.header_end(data)
    left, right = _wheel("left", n_left, msg), _wheel("right", n_right, rr=math.inf)
    out = cdr.encode_wheelset_contact(data[:hend], b"ws12", b"mkp-yaw", b"wheel_load", 1.5e-4, 2**40 + 3, left, right)
    ref = WheelsetContact(header=_pose(frame).header, wheelset_id="ws12", model="mkp-yaw", mode="wheel_load",
                          computation_time=1.5e-4, sequence=2**40 + 3, left=_wheel_msg(left), right=_wheel_msg(right))
    assert deserialize(out, WheelsetContact) == ref
    assert len(out) == len(serialize(ref))
    if n_right:
        assert deserialize(out, WheelsetContact).right.patches[0].rolling_radius == 0.0  # non-finite -> 0


def test_computation_time_measured_after_encoding() -> None:
    import time

    data = serialize(_pose("track"))
    t0 = time.perf_counter() - 0.25
    out = cdr.encode_wheelset_contact(data[:cdr.header_end(data)], b"a", b"kp", b"penetration", 0.0, 1,
                                      _wheel("left", 1), _wheel("right", 1), t0=t0)
    assert 0.25 <= deserialize(out, WheelsetContact).computation_time < 1.25


def test_wrench_encode_equals_rclpy() -> None:
    m = _pose("trk")
    data = serialize(m)
    out = deserialize(cdr.encode_wrench_stamped(data[:cdr.header_end(data)], (1.0, -2.5, 8e4)), WrenchStamped)
    assert out.header == m.header
    f, t = out.wrench.force, out.wrench.torque
    assert (f.x, f.y, f.z, t.x, t.y, t.z) == (1.0, -2.5, 8e4, 0.0, 0.0, 0.0)


def test_node_hot_path_in_process_equals_the_engine_and_throttles_markers() -> None:
    """ContactNode.on_pose_raw: bytes in -> the engine's answer out (decoded); markers at most once per period."""
    import rclpy

    from mkpyaw_ros.engine import config as C
    from mkpyaw_ros.ros import testing as T
    from mkpyaw_ros.engine.convert import pose_to_ros, wheel_to_si
    from mkpyaw_ros.ros.node import ContactNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=T.unique_domain_id())
    try:
        raw = C.load_yaml(C.default_config_path())
        raw["geometry"] = "direct"     # equal to engine.compute exactly, whatever the default (table: test_ros_table)
        raw["wheelsets"] = {"ids": ["ws1"], "pose_topics": ["/inproc/ws1/pose"]}
        raw["publish"]["markers"] = True
        raw["publish"]["markers_period"] = 60.0
        node = ContactNode(raw, context=ctx)
        got: dict[str, list] = {"contact": [], "left": [], "right": [], "markers": []}
        node._pub_contact["ws1"].publish = got["contact"].append
        for s in ("left", "right"):
            node._pub_wrench["ws1"][s].publish = got[s].append
        node._pub_markers["ws1"].publish = got["markers"].append
        pose = node.engine.nominal_pose(3.0, 0.004, 0.1)
        pos, q = pose_to_ros(pose)
        m = _pose("track", sec=100)
        p, o = m.pose.position, m.pose.orientation
        p.x, p.y, p.z = pos
        o.x, o.y, o.z, o.w = q
        for k in range(3):
            m.header.stamp.nanosec = k
            node.on_pose_raw("ws1", serialize(m))
        exp = node.engine.compute(pose)
        assert len(got["contact"]) == 3 and len(got["left"]) == 3 and len(got["markers"]) == 1
        out = [deserialize(b, WheelsetContact) for b in got["contact"]]
        assert [x.sequence for x in out] == [0, 1, 2] and [x.header.stamp.nanosec for x in out] == [0, 1, 2]
        for side in ("left", "right"):
            e = wheel_to_si(exp[side], side)
            w = getattr(out[-1], side)
            assert w.status == e.status and w.normal_force == e.normal_force_N and len(w.patches) == len(e.patches)
            assert deserialize(got[side][-1], WrenchStamped).wrench.force.z == e.force_N[2]
        assert out[0].model == node.cfg.model and out[0].wheelset_id == "ws1" and out[0].computation_time > 0
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def _pose_array(frame: str, n: int, sec: int = 7, nsec: int = 89):
    from geometry_msgs.msg import Pose, PoseArray

    m = PoseArray()
    m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec = frame, sec, nsec
    for k in range(n):
        p = Pose()
        p.position.x, p.position.y, p.position.z = 0.5 * k, -1e-3 * k, 2e-4
        p.orientation.z, p.orientation.w = 0.01 * k, math.sqrt(1 - 1e-4 * k * k)
        m.poses.append(p)
    return m


@pytest.mark.parametrize("frame", ["", "t", "track", "abcdefg"])
@pytest.mark.parametrize("n", [0, 1, 4])
def test_pose_array_decode_equals_rclpy(frame: str, n: int) -> None:
    m = _pose_array(frame, n)
    data = serialize(m)
    hend, sec, nsec, poses = cdr.decode_pose_array(data)
    assert (sec, nsec) == (7, 89) and data[16:hend - 1].decode() == frame and len(poses) == n
    for v, p in zip(poses, m.poses):
        a, o = p.position, p.orientation
        assert v == (a.x, a.y, a.z, o.x, o.y, o.z, o.w)


def test_malformed_pose_array_is_an_error_not_a_crash() -> None:
    data = serialize(_pose_array("track", 2))
    hend = cdr.header_end(data)
    huge = bytearray(data)
    huge[hend + (-hend % 4):hend + (-hend % 4) + 4] = (10**6).to_bytes(4, "little")   # a pose count far too large
    for bad in (b"", data[:12], data[:hend], data[:-8], bytes(huge), b"\x00\x00" + data[2:]):
        with pytest.raises(cdr.CdrError):
            cdr.decode_pose_array(bad)


@pytest.mark.parametrize("frame", ["", "t", "tr", "trk", "track", "abcdefg"])
def test_vehicle_contact_of_elements_at_every_offset_equals_rclpy(frame: str) -> None:
    """VehicleContact = head + WheelsetContact elements, each encoded at its own offset (the padding inside an
    element depends on where it starts: CDR alignment is relative to the payload start)."""
    from mkpyaw_interfaces.msg import VehicleContact

    data = serialize(_pose_array(frame, 3))
    header = data[:cdr.header_end(data)]
    wheels = [(_wheel("left", 1, "x"), _wheel("right", 0)), (_wheel("left", 0, "ab"), _wheel("right", 3)),
              (_wheel("left", 2), _wheel("right", 1, "flange"))]
    head, at = cdr.vehicle_contact_head(header, 2**33 + 1, len(wheels))
    buf = bytearray(head)
    for k, (lw, rw) in enumerate(wheels):
        buf += b"\x00" * (-len(buf) % 4)
        buf += cdr.wheelset_contact_at(len(buf), header[4:], f"ws{k}".encode(), b"mkp-yaw-3d", b"penetration",
                                       10 + k, lw, rw)
    ref = VehicleContact(header=_pose_array(frame, 0).header, computation_time=0.0, sequence=2**33 + 1)
    for k, (lw, rw) in enumerate(wheels):
        ref.wheelsets.append(WheelsetContact(header=ref.header, wheelset_id=f"ws{k}", model="mkp-yaw-3d",
                                             mode="penetration", computation_time=0.0, sequence=10 + k,
                                             left=_wheel_msg(lw), right=_wheel_msg(rw)))
    assert deserialize(bytes(buf), VehicleContact) == ref
    assert len(buf) == len(serialize(ref))     # (rclpy leaves its padding bytes unset: lengths, not bytes)
    cdr.set_computation_time(buf, at, 0.0)
    assert deserialize(bytes(buf), VehicleContact).computation_time > 0.0
