"""The vehicle step of the contact node (docs/ros.md "Vehicle topics"): one geometry_msgs/PoseArray in (one
pose per wheelset, ``wheelsets.ids`` order), ONE mkpyaw_interfaces/VehicleContact out, and the vehicle
input's diagnostics.  ``VehicleStep`` is a mixin of ``ros/core.ContactCore`` (it uses the core's
``_solve``, ``_account``, ``_check_frame``, ``_strings_of`` and ``_count_dropped``).
"""
from __future__ import annotations

import time
import traceback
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

        Each element is what the wheelset's contact topic would carry for its pose (``_checked`` then
        ``_answer``: the same checks, statuses, table or general path, the same bits), with a copy of the
        array's header and the wheelset's own sequence counter.  Every pose is checked first; each run of
        wheelsets whose poses passed goes through the table path in ONE compiled call
        (``FastPath.batch``, ``models.hot_vehicle``), written straight into the one reused buffer; a pose
        the hot path declines, and a rejected one, is answered by the general path / as rejected and
        encoded at its offset (``cdr.wheelset_contact_at``).  An element's computation_time runs from the
        end of the one before (the first: from the callback's start, with the decoding and every pose's
        checks).  An undecodable message or a pose count other than the number of wheelsets gives every
        wheelset INVALID_INPUT with the reason.  No wrench, marker or wheelset-topic output.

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
        # every pose checked first (limits, stamp order): a run of checked poses is ONE compiled call
        checks: list[Any] = []
        for k, (wid, st) in enumerate(zip(ids, states)):
            st.received += 1
            if problem:
                if malformed:
                    st.malformed += 1
                checks.append(None)
            else:
                self._check_frame(wid, st, cfg, data, hend)
                checks.append(self._checked(wid, st, sec, nsec, poses[k]))
        fast = self.fast
        batch = fast.batch(self._vehicle_ids) if fast is not None and not problem else None
        n = len(ids)
        tw = t0          # where the element in hand started (perf_counter)
        k = 0
        while k < n:
            pos += (-pos) % 4     # a WheelsetContact starts with its Header's int32
            if batch is not None and checks[k][0].status == ContactStatus.OK:
                k, pos, tw, batch = self._batch_run(batch, checks, states, k, buf, pos, body, tw)
                if k >= n:
                    break
                pos += (-pos) % 4
            wid, st, c = ids[k], states[k], checks[k]
            stamp_ns = 0
            table = batch is None      # a checked pose here after a batch run: the hot path declined it
            if c is None:
                out = None
                wheels: Any = [rejected_wheel(s, ContactStatus.INVALID_INPUT, problem) for s in SIDES]
            else:
                stamp_ns = c[1]
                wheels, out = self._answer(wid, st, body, c[0], stamp_ns, tw, (buf, pos), table=table)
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
            k += 1
            tw = time.perf_counter()
        cdr.set_computation_time(buf, at, t0)
        msg = mv[:pos].tobytes()
        self._pub_vehicle.publish(msg)
        vs.sequence += 1
        vs.answered += 1
        for st in states:
            st.answered += 1
        return msg

    def _batch_run(self, batch: Any, checks: list[Any], states: list[Any], k: int, buf: Any, pos: int,
                   body: bytes, tw: float) -> tuple[int, int, float, Any]:
        """The wheelsets from ``k`` whose poses passed their checks, in ONE compiled call
        (``FastPath.batch``: ``models.hot_vehicle.VehicleBatch``), accounted as the table path's answers.

        Returns
        -------
        (k, pos, tw, batch)
            The first wheelset not answered here (the hot path declined it, or its check failed, or none
            is left), the end of the last element written, the time the next element starts (perf_counter),
            and the batch (None after a bug in it: logged, the rest of the message one wheelset at a time).
        """
        j = k
        while j < len(checks) and checks[j] is not None and checks[j][0].status == ContactStatus.OK:
            p = checks[j][0].pose
            batch.set(j, p.lateral_mm, p.vertical_mm, p.roll_rad, p.yaw_rad, states[j].sequence)
            states[j].last_stamp_ns = checks[j][1]
            j += 1
        try:
            stop = batch.into(buf, pos, body, k, j, tw)
        except Exception:  # noqa: BLE001 - a bug: logged; the wheelsets go one by one (_answer reports it)
            self.get_logger().error(f"vehicle: internal error (a bug) in the compiled vehicle step:\n"  # type: ignore[attr-defined]
                                    f"{traceback.format_exc()}", throttle_duration_sec=5.0)
            return k, pos, tw, None
        message = self.fast.message  # type: ignore[attr-defined]
        for q in range(k, stop):
            st = states[q]
            comp, s_l, m_l, s_r, m_r = batch.out[q].tolist()
            st.table_poses += 1
            st.sequence += 1
            tw += comp
            self._account_time(st, comp, checks[q][1])  # type: ignore[attr-defined]
            if self._count_status(st, int(s_l)):  # type: ignore[attr-defined]
                st.last_message = message(int(m_l))
            if self._count_status(st, int(s_r)):  # type: ignore[attr-defined]
                st.last_message = message(int(m_r))
        if stop > k:
            pos = int(batch.ends[stop - 1])
        if stop == j:
            tw = time.perf_counter()
        return stop, pos, tw, batch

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
