"""The vehicle step of the contact node (docs/ros.md "Vehicle topics"): one geometry_msgs/PoseArray in (one
pose per wheelset, ``wheelsets.ids`` order), ONE mkpyaw_interfaces/VehicleContact out, and the vehicle
input's diagnostics.  ``VehicleStep`` is a mixin of ``ros/core.ContactCore`` (it uses the core's
``_solve``, ``_account``, ``_check_frame``, ``_strings_of`` and ``_count_dropped``).
"""
from __future__ import annotations

import time
from typing import Any, Optional

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from ..engine import config as C
from ..engine.convert import SIDES, rejected_wheel
from ..engine.fast_path import MAX_ELEMENT
from ..results import ContactStatus
from ..session import cdr

__all__ = ["VehicleState", "VehicleStep", "readable_header"]


def readable_header(data: bytes) -> bytes:
    """The encapsulation + Header bytes of a message that did not decode, or an empty header when even
    that is unreadable (the answer to malformed input)."""
    try:
        return data[:cdr.header_end(data)]
    except cdr.CdrError:
        return cdr.EMPTY_HEADER


class VehicleState:
    """Counters of the vehicle input (``vehicle.pose_topic``; the per-wheelset ones stay in WheelsetState)."""

    def __init__(self) -> None:
        self.sequence = 0            # next VehicleContact.sequence
        self.received = 0            # PoseArray messages taken (malformed ones included)
        self.answered = 0            # VehicleContact published
        self.malformed = 0           # undecodable PoseArray (every wheelset answered INVALID_INPUT)
        self.wrong_count = 0         # a pose count other than len(wheelsets.ids) (every wheelset INVALID_INPUT)
        self.dropped = 0             # inputs lost before the node (publisher sequence gaps; --executor single)
        self.last_pub_seq: Optional[int] = None
        self.last_message = ""


class VehicleStep:
    """Mixin: the vehicle callback and its diagnostic status (needs ``ros/core.ContactCore`` as ``self``)."""

    def on_vehicle_raw(self, data: bytes, info: Optional[dict[str, Any]] = None) -> bytes:
        """One vehicle step: PoseArray wire bytes in (one pose per wheelset, ``wheelsets.ids`` order), ONE
        VehicleContact out (docs/ros.md "Vehicle topics").

        Each element is what the wheelset's contact topic would carry for its pose (``_solve``: the same
        checks, statuses, table or general path), with a copy of the array's header and the wheelset's own
        sequence counter; table-path elements are written straight into the one reused buffer
        (``FastPath.encode_into``), the others encoded at their offset (``cdr.wheelset_contact_at``).  An
        undecodable message or a pose count other than the number of wheelsets gives every wheelset
        INVALID_INPUT with the reason.  No wrench, marker or wheelset-topic output.

        Parameters
        ----------
        data : the PoseArray wire bytes.
        info : rclpy's message info (``--executor single``): counts the PoseArrays lost before the node.

        Returns
        -------
        bytes
            The VehicleContact wire bytes that were published.
        """
        t0 = time.perf_counter()
        vs = self.vehicle
        assert vs is not None   # the subscription exists only with the vehicle state
        vs.received += 1
        if info is not None:
            self._count_dropped(vs, info.get("publication_sequence_number"))  # type: ignore[attr-defined]
        cfg = self.engine.cfg
        ids = self.own_ids
        states = [self.state[w] for w in ids]
        problem = ""
        malformed = False
        poses: list[tuple[float, ...]] = []
        try:
            hend, sec, nsec, poses = cdr.decode_pose_array(data)
            header = data[:hend]
            if len(poses) != len(ids):
                vs.wrong_count += 1
                problem = (f"{C.VEHICLE_REJECTED[0]}{len(poses)} pose(s) for {len(ids)} wheelset(s) "
                           f"({', '.join(ids)}: one pose each, in wheelsets.ids order)")
        except cdr.CdrError as exc:
            vs.malformed += 1
            malformed = True
            header = readable_header(data)
            problem = f"{C.VEHICLE_REJECTED[1]}{exc}"
        if problem:
            vs.last_message = problem
            self.get_logger().error(f"vehicle: {problem}: every wheelset answered INVALID_INPUT",  # type: ignore[attr-defined]
                                    throttle_duration_sec=5.0)
        body = header[4:]
        need = cdr.vehicle_contact_head_size(header) + len(ids) * (len(body) + 4 + MAX_ELEMENT)
        if self._vbuf.size < need:
            self._vbuf = np.zeros(max(need, 2 * self._vbuf.size), np.uint8)
        buf = self._vbuf
        mv = memoryview(buf)  # type: ignore[arg-type]  # a uint8 array is a buffer
        pos, at = cdr.vehicle_contact_head_into(mv, header, vs.sequence, len(ids))
        for k, (wid, st) in enumerate(zip(ids, states)):
            tw = time.perf_counter() if k else t0
            st.received += 1
            pos += (-pos) % 4     # a WheelsetContact starts with its Header's int32
            stamp_ns = 0
            if problem:
                if malformed:
                    st.malformed += 1
                out = None
                wheels: Any = [rejected_wheel(s, ContactStatus.INVALID_INPUT, problem) for s in SIDES]
            else:
                self._check_frame(wid, st, cfg, data, hend)
                wheels, out, stamp_ns = self._solve(wid, st, body, sec, nsec, poses[k], tw, (buf, pos))
            if out is None:
                strings = self._strings_of(wid, cfg)
                b = cdr.wheelset_contact_at(pos, body, strings[0], strings[1], strings[2], st.sequence,
                                            wheels[0], wheels[1], t0=tw)
                mv[pos:pos + len(b)] = b
                pos += len(b)
            else:
                pos = out
            st.sequence += 1
            self._account(st, wheels, tw, stamp_ns)
        cdr.set_computation_time(buf, at, t0)
        msg = mv[:pos].tobytes()
        self._pub_vehicle.publish(msg)
        vs.sequence += 1
        vs.answered += 1
        for st in states:
            st.answered += 1
        return msg

    def _vehicle_status(self, vs: VehicleState) -> DiagnosticStatus:
        """The vehicle input's counts (each wheelset's own status counts its vehicle poses too)."""
        bad = vs.malformed + vs.wrong_count
        ds = DiagnosticStatus(name=f"{self.get_name()}: vehicle", hardware_id="vehicle",  # type: ignore[attr-defined]
                              level=DiagnosticStatus.WARN if bad else DiagnosticStatus.OK,
                              message=f"{bad} rejected PoseArray(s) since start-up: {vs.last_message}" if bad else "ok")
        values = {"received": vs.received, "answered": vs.answered, "sequence": vs.sequence,
                  "malformed": vs.malformed, "wrong_pose_count": vs.wrong_count,
                  "dropped": vs.dropped if self._message_info else "n/a (events executor; --executor single counts it)",
                  "pose_topic": C.vehicle_topics(self.cfg)["poses"]}  # type: ignore[index]
        ds.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return ds
