"""Minimal CDR (XCDR1, little endian) codec for the node's hot path; no rclpy import.

Why: building rclpy message objects and converting them to C structures costs ~100 us per pose, more
than the rest of the node's own work.  The node therefore takes PoseStamped as raw wire bytes
(``raw=True`` subscription), reads the 7 doubles with one ``struct.unpack_from`` and writes
WheelsetContact / WrenchStamped straight to wire bytes, which ``Publisher.publish`` accepts.

Layout rules (OMG CDR as rmw_fastrtps writes it for ROS 2 Jazzy): a 4-byte encapsulation header
``00 01 00 00`` (CDR_LE); then every primitive aligned to its own size (float64 and uint64 to 8)
relative to the byte after the encapsulation header; strings = uint32 length including the NUL, the
bytes, NUL; sequences = uint32 count then the elements.  test/test_ros_cdr.py checks every function
against ``rclpy.serialization`` both ways.

The output header is the input's header *bytes* (stamp and frame_id), so it is copied exactly.
"""
from __future__ import annotations

import struct
import time
from typing import Any, Optional, Sequence

from ..errors import MkpyawError

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_POSE = struct.Struct("<7d")
_D6 = struct.Struct("<6d")
_PATCH = struct.Struct("<13d?")
_D2Q = struct.Struct("<dQ")
_F64 = struct.Struct("<d")
_B2 = struct.Struct("<BB")
_ZEROS = b"\x00" * 8
#: the padding after n bytes (encapsulation included) up to an 8-aligned float64, by n % 8 (``_pad``'s rule)
_PAD8 = tuple(_ZEROS[:(4 - n) % 8] for n in range(8))
#: encapsulation + std_msgs/Header with stamp 0 and an empty frame_id (answer to unreadable input)
#: CDR little-endian encapsulation (the 4 bytes every serialised message starts with)
ENCAPSULATION = b"\x00\x01\x00\x00"
EMPTY_HEADER = ENCAPSULATION + _STAMP.pack(0, 0) + _U32.pack(1) + b"\x00"


class CdrError(MkpyawError, ValueError):
    """Bytes that are not a well-formed message of the expected type."""


def header_end(data: bytes) -> int:
    """Where a leading std_msgs/Header ends.

    Parameters
    ----------
    data : CDR wire bytes (encapsulation header included) of a message that starts with a Header.

    Returns
    -------
    int
        Byte index in ``data`` just after the Header (its frame_id's NUL); ``data[:i]`` is what the
        node copies into its outputs.

    Raises
    ------
    CdrError
        Not little-endian CDR, or a frame_id length that does not fit.
    """
    if len(data) < 16 or data[:2] != b"\x00\x01":
        raise CdrError("not a little-endian CDR message with a header")
    (n,) = _U32.unpack_from(data, 12)
    end = 16 + n
    if n == 0 or end > len(data) or data[end - 1] != 0:
        raise CdrError("malformed header frame_id")
    return end


def decode_pose_stamped(data: bytes) -> tuple[int, int, int, tuple[float, ...]]:
    """Decode geometry_msgs/PoseStamped wire bytes (one ``struct.unpack_from`` for the 7 doubles).

    Parameters
    ----------
    data : the wire bytes (a raw subscription's message).

    Returns
    -------
    tuple
        ``(header_end, sec, nanosec, (x, y, z, qx, qy, qz, qw))``: position in m, unit quaternion.

    Raises
    ------
    CdrError
        Malformed header or too short for the pose.
    """
    end = header_end(data)
    sec, nsec = _STAMP.unpack_from(data, 4)
    off = end + ((4 - end) % 8)          # align to 8 relative to the byte after the encapsulation header
    if off + 56 > len(data):
        raise CdrError("PoseStamped too short")
    return end, sec, nsec, _POSE.unpack_from(data, off)


#: at most this many poses in a PoseArray (a larger count is a malformed message, not an allocation)
MAX_POSES = 4096
_POSES: dict[int, struct.Struct] = {}     # the unpacker of n poses, by n (at most MAX_POSES entries)


def decode_pose_array(data: bytes) -> tuple[int, int, int, list[tuple[float, ...]]]:
    """Decode geometry_msgs/PoseArray wire bytes (one ``struct.unpack_from`` for all the doubles).

    Parameters
    ----------
    data : the wire bytes (a raw subscription's message).

    Returns
    -------
    tuple
        ``(header_end, sec, nanosec, poses)``: ``poses`` one ``(x, y, z, qx, qy, qz, qw)`` per pose
        (position in m, quaternion), in message order.

    Raises
    ------
    CdrError
        Malformed header, a pose count beyond ``MAX_POSES`` or bytes too short for the poses.
    """
    end = header_end(data)
    sec, nsec = _STAMP.unpack_from(data, 4)
    at = end + ((4 - end) % 4)
    if at + 4 > len(data):
        raise CdrError("PoseArray too short for its pose count")
    (n,) = _U32.unpack_from(data, at)
    if n > MAX_POSES:
        raise CdrError(f"PoseArray of {n} poses (more than {MAX_POSES})")
    at += 4
    if n == 0:
        return end, sec, nsec, []
    off = at + ((4 - at) % 8)
    if off + 56 * n > len(data):
        raise CdrError(f"PoseArray too short for its {n} poses")
    fmt = _POSES.get(n)
    if fmt is None:
        fmt = _POSES[n] = struct.Struct(f"<{7 * n}d")
    v = fmt.unpack_from(data, off)
    return end, sec, nsec, [v[k:k + 7] for k in range(0, 7 * n, 7)]


def _pad(buf: bytearray, align: int) -> None:
    p = (4 - len(buf)) % align
    if p:
        buf += _ZEROS[:p]


def _string(buf: bytearray, s: bytes) -> None:
    _pad(buf, 4)
    buf += _U32.pack(len(s) + 1)
    buf += s
    buf += b"\x00"


def encode_wrench_stamped(header: bytes, force: Sequence[float], torque: Sequence[float] = (0.0, 0.0, 0.0)) -> bytes:
    """Encode geometry_msgs/WrenchStamped wire bytes.

    Parameters
    ----------
    header : encapsulation + Header bytes (``data[:header_end(data)]`` of the input pose).
    force : N, (x, y, z) in the header's frame.
    torque : N m, about the frame's origin (docs/ros.md, "Wrenches").

    Returns
    -------
    bytes
    """
    return b"".join((header, _PAD8[len(header) % 8],
                     _D6.pack(force[0], force[1], force[2], torque[0], torque[1], torque[2])))


#: ContactPatch / WheelContact fields in message order with their number of float64 values (3 = a
#: geometry_msgs Point / Vector3).  The one source of these messages' content: the CDR encoder below,
#: ``wheel_dict`` (the KVM replay's messages, batch/replay.kvm_message) and the tests' rclpy messages
#: all go through ``patch_values`` / ``wheel_values``.
PATCH_FIELDS: tuple[tuple[str, int], ...] = (
    ("contact_point", 3), ("contact_angle", 1), ("rolling_radius", 1), ("lateral_extent", 1),
    ("half_length_max", 1), ("area", 1), ("max_pressure", 1), ("normal_force", 1), ("force", 3), ("on_flange", 1))
WHEEL_FIELDS: tuple[tuple[str, int], ...] = (
    ("side", 1), ("status", 1), ("message", 1), ("approach", 1), ("normal_force", 1), ("force", 3),
    ("max_pressure", 1))


def patch_values(p: Any) -> tuple[Any, ...]:
    """The ContactPatch field values of a patch, the one source of that message's content.

    Parameters
    ----------
    p : ``engine.convert.PatchSI`` (SI, REP 103 track frame).

    Returns
    -------
    tuple
        The values in ``PATCH_FIELDS`` order, vectors flattened (14 values: 13 float64 and the bool);
        a non-finite rolling radius is written as 0.
    """
    c, pf = p.contact_point_m, p.force_N
    rr = p.rolling_radius_m
    return (c[0], c[1], c[2], p.contact_angle_rad, rr if rr == rr and abs(rr) != float("inf") else 0.0,
            p.lateral_extent_m, p.half_length_max_m, p.area_m2, p.max_pressure_Pa, p.normal_force_N,
            pf[0], pf[1], pf[2], bool(p.on_flange))


def wheel_values(w: Any) -> tuple[Any, ...]:
    """The WheelContact field values of a wheel (patches excepted), the one source of that message.

    Parameters
    ----------
    w : ``engine.convert.WheelSI``.

    Returns
    -------
    tuple
        The values in ``WHEEL_FIELDS`` order, vectors flattened: side (``"left"`` -> SIDE_LEFT 0,
        ``"right"`` -> SIDE_RIGHT 1), status, message, approach (m), normal_force (N), force (N, 3 values),
        max_pressure (Pa).
    """
    f = w.force_N
    return (0 if w.side == "left" else 1, int(w.status), w.message, w.approach_m, w.normal_force_N,
            f[0], f[1], f[2], w.max_pressure_Pa)


def _as_dict(fields: tuple[tuple[str, int], ...], values: tuple[Any, ...]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    i = 0
    for name, n in fields:
        out[name] = dict(zip("xyz", values[i:i + 3])) if n == 3 else values[i]
        i += n
    return out


def wheel_dict(w: Any) -> dict[str, Any]:
    """A WheelContact as a nested dict, e.g. for ``mcap_ros2`` serialisation (batch/replay.kvm_message).

    Parameters
    ----------
    w : ``engine.convert.WheelSI``.

    Returns
    -------
    dict
        Field name -> value from ``wheel_values`` / ``patch_values``; vectors as ``{"x", "y", "z"}``;
        ``"patches"``: one dict per patch.
    """
    d = _as_dict(WHEEL_FIELDS, wheel_values(w))
    d["patches"] = [_as_dict(PATCH_FIELDS, patch_values(p)) for p in w.patches]
    return d


def _wheel(buf: bytearray, w: Any) -> None:
    """Append one mkpyaw_interfaces/WheelContact from a convert.WheelSI."""
    v = wheel_values(w)
    buf += _B2.pack(v[0], v[1])
    _string(buf, v[2].encode())
    _pad(buf, 8)
    buf += _D6.pack(*v[3:9])
    patches = w.patches
    _pad(buf, 4)
    buf += _U32.pack(len(patches))
    for p in patches:
        _pad(buf, 8)
        buf += _PATCH.pack(*patch_values(p))


def encode_wheelset_contact(header: bytes, wheelset_id: bytes, model: bytes, mode: bytes,
                            computation_time_s: float, sequence: int, left: Any, right: Any,
                            t0: Optional[float] = None) -> bytes:
    """Encode mkpyaw_interfaces/WheelsetContact wire bytes.

    Parameters
    ----------
    header : encapsulation + Header bytes of the input pose (copied: stamp and frame_id unchanged).
    wheelset_id, model, mode : ASCII bytes.
    computation_time_s : s; replaced by ``perf_counter() - t0`` taken after encoding when ``t0`` is given.
    sequence : the wheelset's sequence number.
    left, right : ``engine.convert.WheelSI`` (field values from ``wheel_values`` / ``patch_values``).
    t0 : a ``time.perf_counter()`` value at the start of the callback, or None.

    Returns
    -------
    bytes
    """
    buf = bytearray(header)
    _wheelset_body(buf, wheelset_id, model, mode, computation_time_s, sequence, left, right, t0)
    return bytes(buf)


def _wheelset_body(buf: bytearray, wheelset_id: bytes, model: bytes, mode: bytes, computation_time_s: float,
                   sequence: int, left: Any, right: Any, t0: Optional[float]) -> None:
    """Append the fields of a WheelsetContact after its header (alignment by ``len(buf)``)."""
    _string(buf, wheelset_id)
    _string(buf, model)
    _string(buf, mode)
    _pad(buf, 8)
    at = len(buf)
    buf += _D2Q.pack(computation_time_s, sequence)
    _wheel(buf, left)
    _wheel(buf, right)
    if t0 is not None:
        _F64.pack_into(buf, at, time.perf_counter() - t0)


def wheelset_contact_at(pos: int, header_body: bytes, wheelset_id: bytes, model: bytes, mode: bytes,
                        sequence: int, left: Any, right: Any, t0: Optional[float] = None) -> bytes:
    """The bytes of a WheelsetContact that starts at byte ``pos`` of a message (an element of
    VehicleContact.wheelsets): CDR alignment is relative to the payload start, so the padding inside
    depends on ``pos % 8``.

    Parameters
    ----------
    pos : where the element starts in the enclosing message (encapsulation included; a multiple of 4).
    header_body : the Header bytes WITHOUT the encapsulation (``header[4:]`` of the input).
    wheelset_id, model, mode, sequence, left, right, t0 : as ``encode_wheelset_contact``.

    Returns
    -------
    bytes
        ``message[pos:pos + len]`` of the enclosing message.
    """
    lead = pos % 8
    buf = bytearray(_ZEROS[:lead])
    buf += header_body
    _wheelset_body(buf, wheelset_id, model, mode, 0.0, sequence, left, right, t0)
    return bytes(buf[lead:])


def vehicle_contact_head(header: bytes, sequence: int, count: int) -> tuple[bytes, int]:
    """The leading bytes of a mkpyaw_interfaces/VehicleContact up to its first wheelset.

    Parameters
    ----------
    header : encapsulation + Header bytes of the input PoseArray.
    sequence : the vehicle result's sequence number.
    count : the number of WheelsetContact elements that follow.

    Returns
    -------
    (bytes, int)
        The bytes and the position of computation_time in them (written at the end with
        ``set_computation_time``).
    """
    buf = bytearray(vehicle_contact_head_size(header))
    _, at = vehicle_contact_head_into(buf, header, sequence, count)
    return bytes(buf), at


def vehicle_contact_head_size(header: bytes) -> int:
    """Bytes of ``vehicle_contact_head(header, ...)``: the header, padding to 8, computation_time,
    sequence and the element count."""
    n = len(header)
    return n + (4 - n) % 8 + 20


def vehicle_contact_head_into(buf: Any, header: bytes, sequence: int, count: int) -> tuple[int, int]:
    """``vehicle_contact_head`` written into ``buf`` from byte 0 (a writable buffer of at least
    ``vehicle_contact_head_size(header)`` bytes): no bytes object per message.

    Returns
    -------
    (int, int)
        Where the first wheelset starts, and the position of computation_time.
    """
    n = len(header)
    at = n + (4 - n) % 8
    buf[:n] = header
    buf[n:at] = _ZEROS[:at - n]
    _D2Q.pack_into(buf, at, 0.0, sequence)
    _U32.pack_into(buf, at + 16, count)      # a uint64 ends 8-aligned: the count needs no padding
    return at + 20, at


def set_computation_time(buf: Any, at: int, t0: float) -> None:
    """Write ``perf_counter() - t0`` (s) as the float64 at byte ``at`` of a writable buffer."""
    _F64.pack_into(buf, at, time.perf_counter() - t0)


def stamp_ns(sec: int, nanosec: int) -> int:
    """Header stamp (sec, nanosec) in ns."""
    return sec * 1_000_000_000 + nanosec
