"""What the plain and the lifecycle contact node share (docs/ros.md): parameters with descriptors, the
engine and its table path (``geometry: table``, engine/fast_path.py), outputs, inputs, the pose callback
on wire bytes, per-wheelset state and diagnostics.

``ContactCore`` is a mixin for an rclpy ``Node`` (``ros/node.py``) or ``LifecycleNode``
(``ros/lifecycle.py``); the services are in ``ros/services.py``, the vehicle step in ``ros/vehicle.py``.
"""
from __future__ import annotations

import copy
import math
import time
import traceback
from collections import deque
from typing import Any, Optional

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from geometry_msgs.msg import PoseArray, PoseStamped, WrenchStamped
from mkpyaw_interfaces.msg import VehicleContact, WheelsetContact
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions

from ..errors import MkpyawError
from ..results import ContactStatus
from ..session import cdr
from ..engine import config as C
from ..engine.convert import SIDES, pose_check, rejected_wheel, wheel_to_si
from ..engine.contact_engine import ContactEngine, check_model_options
from ..engine.fast_path import FastPath, cache_dir
from .diagnostics import DiagnosticsReport
from .realtime import RealtimeError, apply_realtime
from .vehicle import VehicleState, VehicleStep, readable_header

NODE_NAME = "mkpyaw_contact_node"
_STATUS_NAMES = {int(s): s.name for s in ContactStatus}
_OK = ContactStatus.OK
_BAD = frozenset(int(s) for s in (ContactStatus.INVALID_INPUT, ContactStatus.OUT_OF_RANGE, ContactStatus.NOT_CONVERGED))
_ENGINE_KEYS = ("profiles.", "track.", "wheelset.", "material.")
_FREE_SECTIONS = ("track.", "wheelset.", "discretisation.")
#: errors that mean "this set-up is not acceptable" (a rejection with the reason, never a crash)
SETUP_ERRORS = (MkpyawError, ValueError, OSError)


def qos_from_config(cfg: C.NodeConfig) -> QoSProfile:
    """The QoS of every input and output topic (``qos.*`` parameters; ``qos_overrides.*`` apply on top)."""
    q = cfg.raw["qos"]
    keep_all = q.get("history") == "keep_all"
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST, depth=int(q["depth"]),
        reliability=ReliabilityPolicy.RELIABLE if q["reliability"] == "reliable" else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if q["durability"] == "transient_local"
                    else DurabilityPolicy.VOLATILE))


def ros_internal(name: str) -> bool:
    """Parameters rclpy declares itself (not part of the node configuration)."""
    return name in ("use_sim_time", "start_type_description_service") or name.startswith("qos_overrides.")


def runtime_parameter(name: str) -> bool:
    """A node-configuration parameter that may change at runtime."""
    return not ros_internal(name) and name not in C.STARTUP_ONLY


def descriptor(name: str, value: Any) -> ParameterDescriptor:
    """Description, range (``config.NUMERIC``) and read_only (start-up-only parameters) of a parameter."""
    d = ParameterDescriptor(name=name, dynamic_typing=True, read_only=name in C.STARTUP_ONLY)
    if name in C.NUMERIC:
        text, lo, hi, _ = C.NUMERIC[name]
        d.description = text
        if isinstance(value, int) and not isinstance(value, bool):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    else:
        d.description = C.DESCRIPTIONS.get(name, "")
    return d


class WheelsetState:
    """Per-wheelset ordering, sequence and counters (diagnostics; docs/ros.md "No silent loss")."""

    def __init__(self, wid: str) -> None:
        self.id_bytes = wid.encode()  # the WheelsetContact wheelset_id (ASCII)
        self.sequence = 0            # next WheelsetContact.sequence of this wheelset
        self.received = 0            # inputs taken (topic and service, malformed ones included)
        self.answered = 0            # WheelsetContact published
        self.dropped = 0             # inputs lost before the node (gaps in the publisher's sequence numbers)
        self.last_pub_seq: Optional[int] = None
        self.last_stamp_ns: Optional[int] = None
        self.time_jumps = 0
        self.resets = 0
        self.frame_mismatch = 0
        self.malformed = 0
        self.internal_errors = 0
        self.table_poses = 0         # answered by the table path (geometry: table)
        self.general_poses = 0       # computed by the general path (direct geometry, or the table path's fallback)
        self.period_count = 0
        self.period_bad = 0
        self.period_events: list[str] = []
        self.last_message = ""
        self.status_counts = {s.name: 0 for s in ContactStatus}
        self.comp_s: deque[float] = deque(maxlen=2000)
        self.latency_s: deque[float] = deque(maxlen=2000)
        self.last_markers_t = -math.inf

    def reset_ordering(self) -> None:
        """Forget the last stamp and restart the sequence (``~/reset``, a /clock jump)."""
        self.last_stamp_ns = None
        self.sequence = 0


class ContactCore(VehicleStep, DiagnosticsReport):
    """Mixin with the contact node's machinery (needs an rclpy Node or LifecycleNode as ``self``)."""

    cfg: C.NodeConfig
    engine: ContactEngine
    #: the table path (``geometry: table``, engine/fast_path.py); None: every pose takes the general path
    fast: Optional[FastPath] = None
    _table: Any = None      # the contact table of the set-up (kept across runtime changes of model / mode)
    _active = True          # the lifecycle node is active only between activate and deactivate
    _message_info = False
    realtime_text = "off (default scheduling)"   # what ``_apply_realtime`` did (diagnostics value ``realtime``)

    # -- parameters --------------------------------------------------------------------------------
    def _declare_parameters(self, config_defaults: Optional[dict[str, Any]]) -> None:
        """Declare every configuration parameter with its descriptor; --ros-args overrides win over
        ``config_defaults`` (nested SI dict from --config), which win over ``config.DEFAULTS``."""
        defaults = C.flatten(C.merge(C.DEFAULTS, config_defaults or {}))
        overrides = {n: p.value for n, p in self._parameter_overrides.items() if not ros_internal(n)}  # type: ignore[attr-defined]
        for name, value in {**defaults, **{n: v for n, v in overrides.items() if n not in defaults}}.items():
            if self.has_parameter(name):  # type: ignore[attr-defined]
                continue
            if isinstance(value, list) and not value and name not in overrides:
                continue  # an empty list has no ROS type; NodeConfig fills the default
            self.declare_parameter(name, value, descriptor(name, value))  # type: ignore[attr-defined]

    def _param_values(self) -> dict[str, Any]:
        return {name: p.value for name, p in self._parameters.items() if not ros_internal(name)}  # type: ignore[attr-defined]

    def _resolved(self, cfg: C.NodeConfig) -> C.NodeConfig:
        """``cfg`` with the topic names resolved in this node's namespace (with remappings): what the
        recorder subscribes to and what the recording's config.yaml says."""
        return cfg.resolved(self.resolve_topic_name)  # type: ignore[attr-defined]

    def _load_config(self) -> None:
        self.cfg = self._resolved(C.NodeConfig.from_dict(C.unflatten(self._param_values())))

    # -- set-up pieces -------------------------------------------------------------------------------
    def _build_engine(self) -> None:
        """Profiles, geometry, JIT and the nominal-pose check (``ContactEngine.validate``)."""
        t0 = time.perf_counter()
        self.engine = ContactEngine(self.cfg)
        t1 = time.perf_counter()
        self.fast, why = FastPath.for_engine(self.engine, cache_dir(self.cfg))
        self._table = self.fast.table if self.fast is not None else None
        self.get_logger().info(f"contact engine ready in {time.perf_counter() - t0:.2f} s: model {self.cfg.model}, "  # type: ignore[attr-defined]
                               f"mode {self.cfg.mode}, wheelsets {', '.join(self.cfg.wheelset_ids)}, "
                               + self._geometry_text(why, time.perf_counter() - t1))

    def _geometry_text(self, why: str, seconds: float) -> str:
        """What serves the poses (the log of start-up and of runtime changes)."""
        if self.fast is not None:
            return (f"geometry table (contact table {self.fast.how} in {seconds:.2f} s, "
                    f"{self.fast.table.nbytes / 1e6:.1f} MB; poses it does not serve: the general path)")
        return f"geometry direct (general path for every pose: {why})"

    def _apply_realtime(self) -> None:
        """``realtime.*``: SCHED_FIFO priority and CPUs for every thread of this process (ros/realtime.py).
        Not applicable: a warning (log, diagnostics), or with ``realtime.required`` a ``RealtimeError``."""
        rt = self.cfg.raw["realtime"]
        res = apply_realtime(int(rt["priority"]), [int(c) for c in rt["cpu_affinity"]])
        self.realtime_text = res.text
        if res.applied:
            if rt["priority"] or rt["cpu_affinity"]:
                self.get_logger().info(f"real-time scheduling: {res.text}")  # type: ignore[attr-defined]
            return
        if rt["required"]:
            raise RealtimeError(f"realtime.required: {res.text}")
        self.get_logger().warning(f"real-time scheduling {res.text}; running with the default scheduling")  # type: ignore[attr-defined]

    def _init_state(self, own: list[int]) -> None:
        """Per-wheelset state of the wheelsets this process serves (indices into ``wheelset_ids``)."""
        self.own_ids = [self.cfg.wheelset_ids[j] for j in own]
        self.state = {wid: WheelsetState(wid) for wid in self.own_ids}
        self._qos_opts = QoSOverridingOptions.with_default_policies()
        self._strings: dict[tuple[str, str, str], tuple[bytes, bytes, bytes]] = {}
        self._frame = self.cfg.raw["frame_id"].encode()
        self._jump_ns = int(float(self.cfg.raw["time"]["backward_jump"]) * 1e9)
        self._sim_time = bool(self.get_parameter("use_sim_time").value)  # type: ignore[attr-defined]
        self._subs: list[Any] = []
        self._pub_contact: dict[str, Any] = {}
        self._pub_wrench: dict[str, dict[str, Any]] = {}
        self._pub_markers: dict[str, Any] = {}
        self._pub_service_pose: dict[str, Any] = {}
        self._pub_vehicle: Any = None
        vt = C.vehicle_topics(self.cfg)
        #: the vehicle topics (docs/ros.md "Vehicle topics"): only a process that serves every wheelset
        self.vehicle: Optional[VehicleState] = None
        if vt is not None and self.own_ids == self.cfg.wheelset_ids:
            self.vehicle = VehicleState()
            self._vbuf = np.zeros(0, np.uint8)    # the VehicleContact buffer, grown when needed, reused
            self._vehicle_ids = tuple(self.state[w].id_bytes for w in self.own_ids)   # element order
        elif vt is not None:
            self.get_logger().warning(  # type: ignore[attr-defined]
                f"vehicle.pose_topic {vt['poses']!r} is not served: workers > 1 split the wheelsets over "
                "processes and a vehicle step is one process's work (set workers: 1 to use it)")
        self.rejected_requests = 0      # ~/compute_contact requests without a known wheelset (no results)
        self._reported_rejected = 0
        self.last_rejected = ""
        self._diag_t = time.monotonic()

    def _q(self) -> QoSProfile:
        """A fresh QoS profile per endpoint (rclpy applies ``qos_overrides`` to the object it is given)."""
        return qos_from_config(self.cfg)

    def _create_outputs(self, factory: Any = None) -> None:
        """Publishers of the own wheelsets (``factory``: the lifecycle node's create_lifecycle_publisher)."""
        make = factory or self.create_publisher  # type: ignore[attr-defined]
        topics = C.output_topics(self.cfg)
        for wid in self.own_ids:
            t = topics[wid]
            self._pub_contact[wid] = make(WheelsetContact, t["contact"], self._q(),
                                          qos_overriding_options=self._qos_opts)
            self._pub_service_pose[wid] = make(PoseStamped, t["service_pose"], self._q())
            if self.cfg.raw["publish"]["wrench"]:
                self._pub_wrench[wid] = {s: make(WrenchStamped, t[f"wrench_{s}"], self._q(),
                                                 qos_overriding_options=self._qos_opts) for s in SIDES}
            if self.cfg.raw["publish"]["markers"]:
                from visualization_msgs.msg import MarkerArray

                self._pub_markers[wid] = make(MarkerArray, t["markers"], self._q())
        if self.vehicle is not None:
            self._pub_vehicle = make(VehicleContact, C.vehicle_topics(self.cfg)["contact"], self._q(),  # type: ignore[index]
                                     qos_overriding_options=self._qos_opts)
        self._pub_diag = make(DiagnosticArray, "/diagnostics", 10)

    def _create_inputs(self, message_info: bool) -> None:
        """Raw pose subscriptions (``message_info``: with the publisher's sequence numbers, which count
        the inputs lost before the node; the EventsExecutor cannot deliver them)."""
        for wid, topic in zip(self.cfg.wheelset_ids, self.cfg.pose_topics):
            if wid not in self.state:
                continue
            if message_info:
                cb: Any = (lambda data, info, w=wid: self.on_pose_raw(w, data, info))
            else:
                cb = (lambda data, w=wid: self.on_pose_raw(w, data))
            self._subs.append(self.create_subscription(  # type: ignore[attr-defined]
                PoseStamped, topic, cb, self._q(), raw=True, qos_overriding_options=self._qos_opts))
        if self.vehicle is not None:
            vcb: Any = ((lambda data, info: self.on_vehicle_raw(data, info)) if message_info
                        else (lambda data: self.on_vehicle_raw(data)))
            self._subs.append(self.create_subscription(  # type: ignore[attr-defined]
                PoseArray, C.vehicle_topics(self.cfg)["poses"], vcb, self._q(), raw=True,  # type: ignore[index]
                qos_overriding_options=self._qos_opts))
        self._message_info = message_info

    def _check_qos_overrides(self) -> None:
        """``qos_overrides.*`` for a topic this node does not have: a ConfigError naming them."""
        unused = sorted(n for n in self._parameter_overrides  # type: ignore[attr-defined]
                        if n.startswith("qos_overrides.") and not self.has_parameter(n))  # type: ignore[attr-defined]
        if unused:
            raise C.ConfigError("qos_overrides for topics or policies this node does not offer (inputs and "
                                "contact/wrench outputs take reliability, durability, history, depth): "
                                + ", ".join(unused))

    def _watch_clock(self) -> None:
        """With use_sim_time, a backward jump of /clock resets the ordering of every wheelset."""
        from rclpy.clock import JumpThreshold
        from rclpy.duration import Duration

        thr = JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-max(self._jump_ns, 1)),
                            on_clock_change=True)
        self._jump_handle = self.get_clock().create_jump_callback(thr, post_callback=self._on_clock_jump)  # type: ignore[attr-defined]

    def _on_clock_jump(self, jump: Any) -> None:
        for st in self.state.values():
            st.reset_ordering()
            st.time_jumps += 1
            st.period_events.append(f"/clock jumped by {jump.delta.nanoseconds * 1e-9:.6g} s: ordering reset")
        self.get_logger().warning(f"/clock jumped by {jump.delta.nanoseconds * 1e-9:.6g} s: ordering of every "  # type: ignore[attr-defined]
                                  "wheelset reset")

    def destroy_inputs(self) -> None:
        """Destroy the pose subscriptions (shutdown, deactivate): no new work after this."""
        for sub in self._subs:
            self.destroy_subscription(sub)  # type: ignore[attr-defined]
        self._subs = []

    # -- runtime parameter changes ---------------------------------------------------------------------
    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Validate a runtime change: the whole resulting configuration (``NodeConfig.from_dict``), then the
        set-up it gives on the nominal pose (``ContactEngine.validate``); rebuild the engine when profiles,
        track, wheelset or material change.  Rejections carry the reason."""
        current = self._param_values()
        candidate = dict(current)
        for p in params:
            if ros_internal(p.name):
                continue
            if p.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False, reason=f"{p.name}: parameters cannot be undeclared")
            if p.name in C.STARTUP_ONLY and p.value != current.get(p.name):
                return SetParametersResult(successful=False,
                                           reason=f"{p.name} takes effect at start-up only; restart the node "
                                                  "to change it")
            candidate[p.name] = p.value
        changed = [p.name for p in params if not ros_internal(p.name)]
        if not changed:
            return SetParametersResult(successful=True, reason="")
        try:
            new_cfg = self._resolved(C.NodeConfig.from_dict(C.unflatten(candidate)))
            if getattr(self, "engine", None) is None:  # a lifecycle node not configured yet
                return SetParametersResult(successful=True, reason="")
            if any(n.startswith(_ENGINE_KEYS) for n in changed):
                engine = ContactEngine(new_cfg)            # warm-up = validate on the nominal pose
            else:
                check_model_options(new_cfg.model_options)
                engine = copy.copy(self.engine)            # shares profiles and geometry
                engine.cfg = new_cfg
                engine.validate()
            t1 = time.perf_counter()
            fast, why = FastPath.for_engine(engine, cache_dir(new_cfg), self._table)  # reused if the geometry stayed
        except SETUP_ERRORS as exc:
            return SetParametersResult(successful=False, reason=f"rejected: {exc}")
        self.cfg, self.engine, self.fast = new_cfg, engine, fast
        if fast is not None:
            self._table = fast.table     # kept while another model runs the general path
        self._on_config_changed(new_cfg, engine)
        self.get_logger().info(f"parameters changed: {', '.join(changed)}; "  # type: ignore[attr-defined]
                               + self._geometry_text(why, time.perf_counter() - t1))
        return SetParametersResult(successful=True, reason="")

    def _on_config_changed(self, cfg: C.NodeConfig, engine: ContactEngine) -> None:
        """Hook for the recorder (``ros/node.py``)."""

    # -- the hot path ----------------------------------------------------------------------------------
    def on_pose_raw(self, wid: str, data: bytes, info: Optional[dict[str, Any]] = None) -> bytes:
        """The hot path: PoseStamped wire bytes in, WheelsetContact (+ WrenchStamped) out and published.

        No rclpy message object is built (session/cdr.py).  After the checks (decode, frame_id, limits,
        stamp order) a pose goes to the table path (``self.fast``, docs/ros.md "Geometry: table or
        direct"), whose WheelsetContact bytes are published as they are; a pose it does not serve, or
        every pose with ``geometry: direct``, to ``ContactEngine.compute`` + ``cdr``.  Every input gets
        exactly one output: a malformed message INVALID_INPUT (with an empty header when even the header
        is unreadable), a bug in the computation NOT_CONVERGED with "internal error" (traceback in the
        log, counted).

        Parameters
        ----------
        wid : the wheelset id (one of this process's).
        data : the PoseStamped wire bytes (topic, or a service request's pose serialised).
        info : rclpy's message info (``--executor single``): its ``publication_sequence_number`` counts
            the inputs dropped before the node.

        Returns
        -------
        bytes
            The WheelsetContact wire bytes that were published.
        """
        t0 = time.perf_counter()
        st = self.state[wid]
        st.received += 1
        if info is not None:
            self._count_dropped(st, info.get("publication_sequence_number"))
        cfg = self.engine.cfg
        try:
            hend, sec, nsec, v = cdr.decode_pose_stamped(data)
        except cdr.CdrError as exc:
            st.malformed += 1
            self.get_logger().error(f"{wid}: undecodable PoseStamped ({exc}): answered INVALID_INPUT",  # type: ignore[attr-defined]
                                    throttle_duration_sec=5.0)
            wheels = [rejected_wheel(s, ContactStatus.INVALID_INPUT, f"malformed PoseStamped: {exc}") for s in SIDES]
            return self._publish(wid, st, cfg, readable_header(data), wheels, t0, None, 0)
        header = data[:hend]
        self._check_frame(wid, st, cfg, data, hend)
        wheels, out, stamp_ns = self._solve(wid, st, header, sec, nsec, v, t0)
        return self._publish(wid, st, cfg, header, wheels, t0, data, stamp_ns, sec, nsec, hend, out)  # type: ignore[arg-type]

    def _check_frame(self, wid: str, st: WheelsetState, cfg: C.NodeConfig, data: bytes, hend: int) -> None:
        """An input frame_id other than the configured one: counted, warned (the pose is taken as given)."""
        if data[16:hend - 1] != self._frame:
            st.frame_mismatch += 1
            frame = bytes(data[16:hend - 1]).decode(errors="replace")
            st.period_events.append(f"input frame_id {frame!r} is not the configured {cfg.raw['frame_id']!r}")
            self.get_logger().warning(f"{wid}: input frame_id {frame!r} is not the configured frame_id "  # type: ignore[attr-defined]
                                      f"{cfg.raw['frame_id']!r}; the pose is taken as given in it",
                                      throttle_duration_sec=5.0)

    def _solve(self, wid: str, st: WheelsetState, header: bytes, sec: int, nsec: int, v: tuple[float, ...],
               t0: float, into: Optional[tuple[Any, int]] = None) -> tuple[Any, Any, int]:
        """The answer of one decoded pose: checks (limits, stamp order, ``_checked``), then the table path or
        the general path (``_answer``).

        Parameters
        ----------
        wid, st : the wheelset and its state.
        header : the Header bytes the answer carries (with the encapsulation for a wheelset topic, without
            it for an element of a VehicleContact).
        sec, nsec, v : the stamp and the 7 pose values (m, quaternion) of ``cdr.decode_pose_stamped``.
        t0 : perf_counter at the start of this pose's work (computation_time).
        into : None: the table path returns the WheelsetContact bytes; ``(buf, pos)``: it writes them into
            ``buf`` from ``pos`` (``FastPath.encode_into``) and returns the end position.

        Returns
        -------
        (wheels, out, stamp_ns)
            ``wheels``: two ``WheelSI`` (or the table path's ``TableWheel`` views); ``out``: the table
            path's bytes / end position, None when the answer is still to be encoded from ``wheels``.
        """
        check, stamp_ns = self._checked(wid, st, sec, nsec, v)
        wheels, out = self._answer(wid, st, header, check, stamp_ns, t0, into)
        return wheels, out, stamp_ns

    def _checked(self, wid: str, st: WheelsetState, sec: int, nsec: int,
                 v: tuple[float, ...]) -> tuple[Any, int]:
        """The checks of one decoded pose: ``convert.pose_check`` (limits), then the stamp order against the
        wheelset's last answered pose (older: INVALID_INPUT; older by more than ``time.backward_jump``: a
        time jump, counted and warned, the ordering reset).

        Returns
        -------
        (PoseCheck, int)
            The check (OK with the pose, or the status and its message) and the stamp in ns."""
        x, y, z, qx, qy, qz, qw = v
        check = pose_check(x, y, z, qx, qy, qz, qw, self.engine.cfg.limits)
        stamp_ns = sec * 1_000_000_000 + nsec
        if check.status == _OK and st.last_stamp_ns is not None and stamp_ns < st.last_stamp_ns:
            back = st.last_stamp_ns - stamp_ns
            if back > self._jump_ns:
                st.time_jumps += 1
                text = f"stamp jumped back by {back * 1e-9:.6g} s: ordering reset"
                st.period_events.append(text)
                self.get_logger().warning(f"{wid}: {text}", throttle_duration_sec=1.0)  # type: ignore[attr-defined]
            else:
                check = check.__class__(ContactStatus.INVALID_INPUT,
                                        f"stamp {stamp_ns} ns older than the previous pose's {st.last_stamp_ns} ns "
                                        f"(out of order; a jump back by more than time.backward_jump resets)")
        return check, stamp_ns

    def _answer(self, wid: str, st: WheelsetState, header: bytes, check: Any, stamp_ns: int, t0: float,
                into: Optional[tuple[Any, int]] = None, table: bool = True) -> tuple[Any, Any]:
        """The answer of a checked pose (``_checked``): rejected wheels, or the table path, or the general
        path; a bug in the computation is NOT_CONVERGED "internal error" (traceback logged, counted).
        Arguments and results as ``_solve``'s (without the stamp); ``table`` False: the general path at once
        (the table path has already declined the pose)."""
        engine = self.engine
        out: Any = None      # the table path's WheelsetContact bytes (or end position in ``into``)
        if check.status == _OK and check.pose is not None:   # (an OK check carries its pose)
            st.last_stamp_ns = stamp_ns
            try:
                fast = self.fast if table else None
                if fast is not None:   # the table path (docs/ros.md); None: a pose for the general path
                    if into is None:
                        out = fast.encode(header, st.id_bytes, st.sequence, check.pose, t0)
                    else:
                        out = fast.encode_into(into[0], into[1], header, st.id_bytes, st.sequence, check.pose, t0)
                if out is not None:
                    st.table_poses += 1
                    wheels = fast.wheels  # type: ignore[assignment,union-attr]  # TableWheel views: WheelSI's fields
                else:
                    res = engine.compute(check.pose)
                    st.general_poses += 1
                    wheels = [wheel_to_si(res["left"], "left"), wheel_to_si(res["right"], "right")]
            except Exception as exc:  # noqa: BLE001 - a bug: logged with its traceback, counted, answered
                st.internal_errors += 1
                out = None
                self.get_logger().error(f"{wid}: internal error (a bug) for pose {check.pose}:\n"  # type: ignore[attr-defined]
                                        f"{traceback.format_exc()}", throttle_duration_sec=5.0)
                wheels = [rejected_wheel(s, ContactStatus.NOT_CONVERGED,
                                         f"internal error (a bug, see the node log): {type(exc).__name__}: {exc}")
                          for s in SIDES]
        else:
            wheels = [rejected_wheel(s, check.status, check.message) for s in SIDES]
        return wheels, out

    def _count_dropped(self, st: WheelsetState | VehicleState, seq: Optional[int]) -> None:
        """A gap in the publisher's sequence numbers = inputs lost before the node (queue overflow).  A
        lower number (a new publisher, a restart) re-synchronises without counting."""
        if seq is None:
            return
        if st.last_pub_seq is not None and seq > st.last_pub_seq + 1:
            st.dropped += seq - st.last_pub_seq - 1
        st.last_pub_seq = seq

    def _strings_of(self, wid: str, cfg: C.NodeConfig) -> tuple[bytes, bytes, bytes]:
        """(wheelset id, model, mode) as the ASCII bytes of the WheelsetContact strings (cached)."""
        strings = self._strings.get((wid, cfg.model, cfg.mode))
        if strings is None:
            strings = self._strings[(wid, cfg.model, cfg.mode)] = (wid.encode(), cfg.model.encode(), cfg.mode.encode())
        return strings

    def _publish(self, wid: str, st: WheelsetState, cfg: C.NodeConfig, header: bytes, wheels: Any,
                 t0: float, data: Optional[bytes], stamp_ns: int, sec: int = 0, nsec: int = 0, hend: int = 0,
                 out: Optional[bytes] = None) -> bytes:
        """Publish one answer: the WheelsetContact (``out``, the table path's bytes, or encoded here from
        ``wheels``), the wrenches, the markers, and the statistics.  ``wheels``: two ``convert.WheelSI`` or
        the table path's ``fast_path.TableWheel`` views (the same fields)."""
        if out is None:
            strings = self._strings_of(wid, cfg)
            out = cdr.encode_wheelset_contact(header, strings[0], strings[1], strings[2], 0.0, st.sequence,
                                              wheels[0], wheels[1], t0=t0)
        st.sequence += 1
        self._pub_contact[wid].publish(out)
        st.answered += 1
        if self._pub_wrench:
            pubs = self._pub_wrench[wid]
            w = wheels[0]
            pubs["left"].publish(cdr.encode_wrench_stamped(header, w.force_N, w.torque_Nm))
            w = wheels[1]
            pubs["right"].publish(cdr.encode_wrench_stamped(header, w.force_N, w.torque_Nm))
        if self._pub_markers and data is not None:
            period = float(cfg.raw["publish"].get("markers_period", 0.0))
            if period <= 0.0 or t0 - st.last_markers_t >= period:
                st.last_markers_t = t0
                from std_msgs.msg import Header

                from .markers import markers

                hdr = Header(frame_id=bytes(data[16:hend - 1]).decode(errors="replace"))
                hdr.stamp.sec, hdr.stamp.nanosec = sec, nsec
                self._pub_markers[wid].publish(markers(hdr, cfg.raw["frame_id"], wid, wheels))
        self._account(st, wheels, t0, stamp_ns)
        return out

    def _account(self, st: WheelsetState, wheels: Any, t0: float, stamp_ns: int) -> None:
        """Statistics of one answer: computation time, stamp-to-answer latency, status counts."""
        self._account_time(st, time.perf_counter() - t0, stamp_ns)
        for w in wheels:
            if self._count_status(st, w.status):
                st.last_message = w.message

    def _account_time(self, st: WheelsetState, computation_s: float, stamp_ns: int) -> None:
        """The timing part of ``_account``: the answer's computation time (s) and its latency from the stamp."""
        st.period_count += 1
        st.comp_s.append(computation_s)
        if stamp_ns > 0:
            now_ns = self.get_clock().now().nanoseconds if self._sim_time else time.time_ns()  # type: ignore[attr-defined]
            st.latency_s.append((now_ns - stamp_ns) * 1e-9)

    @staticmethod
    def _count_status(st: WheelsetState, status: int) -> bool:
        """Count one wheel's status; True for a rejected one (the caller keeps its message)."""
        st.status_counts[_STATUS_NAMES[status]] += 1
        if status in _BAD:
            st.period_bad += 1
            return True
        return False
