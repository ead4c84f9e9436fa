"""Session recording to MCAP as rosbag2 writes it (docs/recording.md).

- Subscriptions with ``raw=True``: the exact wire (CDR) bytes are stored; log_time = receipt time (ns),
  publish_time = the message's header stamp (read from the CDR bytes) where it has one.
- Profile ``ros2``; per channel schema encoding ``ros2msg`` with the rosbag2-style concatenated
  definition (top-level .msg text, then every dependency once, sorted, each after a line of 80 '='
  and ``MSG: pkg/Type``), message encoding ``cdr``, channel metadata ``offered_qos_profiles`` (the QoS of
  the publishers seen when the topic's first message arrives, rosbag2 Jazzy YAML) and
  ``topic_type_hash`` (RIHS01 hash from the package's type description).
- Attachments ``config.yaml`` and ``profiles/<side>_<wheel|rail>_<name>.csv`` and the metadata record
  ``mkpyaw_session`` are written at start-up, so they survive a killed process.  A runtime parameter
  change adds an attachment ``config_changes/<n>.yaml`` (log_time = time of the change).
- Chunked (zstd) writing; the writer is flushed (chunk closed) at least every ``flush_period_s`` so a
  killed process leaves a file readable up to its last chunk; ``close()`` (SIGINT/SIGTERM path) writes
  the summary and footer.

``SessionRecorder`` runs its own rclpy node on its own executor thread; the contact node owns one when
``record_path`` is set, and ``mkpyaw record`` (mkpyaw_ros/cli/record.py) runs one stand-alone.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from typing import Any, Optional

from rclpy._rclpy_pybind11 import InvalidHandle, RCLError
from rclpy.executors import ExternalShutdownException, ShutdownException

from ..engine import config as C
from ..engine.recording import recorded_topics, write_session_header
from ..session.writer import McapSession, _split, header_stamp_ns, qos_yaml

#: what rclpy raises when its context is shut down under a running executor or node (SIGINT/SIGTERM);
#: RuntimeError: rclpy's "context is not valid" / "Failed to ... destroyed" on an already-shut-down context
_SHUTDOWN_ERRORS = (ExternalShutdownException, ShutdownException, InvalidHandle, RCLError, RuntimeError)


_HEADER_FIRST = {"geometry_msgs/msg/PoseStamped", "mkpyaw_interfaces/msg/WheelsetContact",
                 "geometry_msgs/msg/PoseArray", "mkpyaw_interfaces/msg/VehicleContact",
                 "geometry_msgs/msg/WrenchStamped", "diagnostic_msgs/msg/DiagnosticArray"}


def _msg_class(type_name: str) -> Any:
    import importlib

    pkg, kind, name = _split(type_name)
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


class SessionRecorder:
    """Records a session with its own rclpy node and executor thread."""

    def __init__(self, path: str, cfg: C.NodeConfig, profiles: dict[str, Any], context: Any = None,
                 flush_period_s: float = 1.0, topics: Optional[dict[str, str]] = None,
                 follow_node: Optional[str] = None) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        self.session = McapSession(path)
        self.cfg = cfg
        write_session_header(self.session, cfg, profiles)
        self._n_changes = 0
        self.errors = 0
        self.node = rclpy.create_node("mkpyaw_recorder", context=context, start_parameter_services=False)
        self.topics = dict(topics or recorded_topics(cfg))
        reliable = cfg.raw["qos"]["reliability"] == "reliable"
        rel = ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(10000, int(cfg.raw["qos"]["depth"])),
                         reliability=rel, durability=DurabilityPolicy.VOLATILE)
        self._subs = []
        for topic, tname in self.topics.items():
            self._subs.append(self.node.create_subscription(
                _msg_class(tname), topic, lambda data, t=topic, n=tname: self._on_message(t, n, data), qos, raw=True))
        self._flush_timer = self.node.create_timer(flush_period_s, self.session.flush)
        self._follow = None
        if follow_node:  # runtime parameter changes of that node -> config_changes/NNNN.yaml attachments
            from rcl_interfaces.msg import ParameterEvent

            self._follow = follow_node if follow_node.startswith("/") else "/" + follow_node
            self._flat = C.flatten(cfg.raw)
            self._subs.append(self.node.create_subscription(ParameterEvent, "/parameter_events",
                                                            self._on_parameter_event, 100))
        # The C++ EventsExecutor: about 3x less overhead per message than the SingleThreadedExecutor (the
        # recorder takes 4 topics per wheelset: 16 000 messages/s for 4 wheelsets at 1 kHz).
        self._stopping = False
        self._context = context
        try:
            from rclpy.experimental import EventsExecutor

            self._executor = EventsExecutor(context=context)
        except ImportError:  # pragma: no cover - older rclpy
            self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="mkpyaw-recorder", daemon=True)
        self._thread.start()

    @classmethod
    def for_node(cls, node: Any, path: str) -> "SessionRecorder":
        """The recorder of a ContactNode (``record_path``): waits until every output is matched."""
        rec = cls(path, node.cfg, node.engine.profiles, context=node.context)
        rec.wait_matched(node, timeout_s=3.0)
        node.get_logger().info(f"recording the session to {path}")
        return rec

    def wait_matched(self, node: Any, timeout_s: float = 3.0) -> bool:
        """Wait until the node's output publishers see the recorder's subscriptions."""
        pubs = [p for p in node.publishers if p.topic_name in self.topics]
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            if all(p.get_subscription_count() >= 1 for p in pubs):
                return True
            time.sleep(0.01)
        return False

    def _spin(self) -> None:
        # spin_once in a loop: EventsExecutor.spin() outside the main thread blocks the whole process
        import rclpy

        try:
            while not self._stopping and rclpy.ok(context=self._context):
                self._executor.spin_once(timeout_sec=0.05)
        except _SHUTDOWN_ERRORS:  # the context was shut down (signal): close() finalises the file
            return

    def _on_message(self, topic: str, type_name: str, data: bytes) -> None:
        t = time.time_ns()
        try:
            self._record(topic, type_name, data, t)
        except Exception as exc:  # noqa: BLE001 - log, keep recording the other topics
            self.errors += 1
            if self.errors <= 5:
                self.node.get_logger().error(f"recording {topic} failed: {type(exc).__name__}: {exc}")

    def _record(self, topic: str, type_name: str, data: bytes, t: int) -> None:
        if topic not in self.session.channels:
            try:
                infos = self.node.get_publishers_info_by_topic(topic)
                q = qos_yaml([i.qos_profile for i in infos])
            except _SHUTDOWN_ERRORS:  # the graph is gone (shutdown): the channel is recorded without QoS
                q = ""
            self.session.add_channel(topic, type_name, q)
        self.session.write(topic, bytes(data), t, header_stamp_ns(data) if type_name in _HEADER_FIRST else None)

    def _on_parameter_event(self, ev: Any) -> None:
        if ev.node != self._follow:
            return
        from rclpy.parameter import parameter_value_to_python

        changed = False
        for p in list(ev.new_parameters) + list(ev.changed_parameters):
            if p.name.split(".")[0] in C.DEFAULTS:
                self._flat[p.name] = parameter_value_to_python(p.value)
                changed = True
        if changed:
            try:
                self.config_changed(C.NodeConfig.from_dict(C.unflatten(self._flat)), None)
            except C.ConfigError as exc:  # the node accepted it, so this should not happen: keep a trace
                self.node.get_logger().error(f"parameter event not representable: {exc}")

    def config_changed(self, cfg: C.NodeConfig, engine: Any) -> None:
        """A runtime parameter change: attach the new effective configuration."""
        self._n_changes += 1
        self.session.attach(f"config_changes/{self._n_changes:04d}.yaml", "application/yaml", cfg.to_yaml().encode())

    @property
    def counts(self) -> dict[str, int]:
        return dict(self.session.counts)

    def drain(self, quiet_s: float = 0.2, max_s: float = 3.0) -> None:
        """Wait until no message has arrived for ``quiet_s`` (everything in flight is written)."""
        t_end = time.monotonic() + max_s
        last = -1
        t_last = time.monotonic()
        while time.monotonic() < t_end:
            n = sum(self.session.counts.values())
            if n != last:
                last, t_last = n, time.monotonic()
            elif time.monotonic() - t_last >= quiet_s:
                return
            time.sleep(0.02)

    def close(self) -> None:
        """Stop receiving and finalise the file (summary, footer)."""
        self._stopping = True
        self._thread.join(timeout=2.0)
        try:
            self._executor.shutdown(timeout_sec=1.0)
        except _SHUTDOWN_ERRORS:  # already shut down with its context: nothing left to stop
            pass
        self._thread.join(timeout=2.0)
        self.session.close()
        try:
            self.node.destroy_node()
        except _SHUTDOWN_ERRORS:  # destroyed with its context
            pass


class ChildRecorder:
    """The node's recorder as a separate process (``mkpyaw record``), so that recording does not share
    the node's interpreter (GIL) and can use another core.  Same file format; runtime parameter changes
    are followed through /parameter_events.  The child finalises the file on SIGINT and when its
    parent process disappears."""

    def __init__(self, node: Any, path: str, timeout_s: float = 60.0) -> None:
        import subprocess

        raw = C.merge(node.cfg.raw, {"record_path": ""})
        # The child's configuration goes next to the output (not /tmp) and the child deletes it as soon as
        # it has read it (--remove-config), so a SIGKILLed node leaves no stray file behind.
        self._cfg_path = os.path.abspath(path) + ".recorder.yaml"
        os.makedirs(os.path.dirname(self._cfg_path), exist_ok=True)
        with open(self._cfg_path, "w", encoding="utf-8") as fh:
            fh.write(C.dump_yaml(raw))
        topics = recorded_topics(node.cfg)
        base = {t: node.count_subscribers(t) for t in topics}
        env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
        self.log_path = os.path.abspath(path) + ".recorder.log"
        self._log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "mkpyaw_ros.cli.main", "record", "--config", self._cfg_path, "-o", path,
             "--remove-config", "--follow-node", node.get_fully_qualified_name(), "--parent-pid", str(os.getpid())],
            env=env, stdout=self._log, stderr=subprocess.STDOUT)
        # below the node's priority: under contention the computation goes first; the child's queues (keep-last
        # qos.depth per topic) and its file writer take up the lag (docs/ros.md, "Recording")
        nice = int(node.cfg.raw["record_nice"])
        if nice:
            os.setpriority(os.PRIO_PROCESS, self.proc.pid, min(19, os.getpriority(os.PRIO_PROCESS, 0) + nice))
        t_end = time.monotonic() + timeout_s
        while any(node.count_subscribers(t) <= base[t] for t in topics):
            if self.proc.poll() is not None:
                raise OSError(f"recorder process exited with {self.proc.returncode}: "
                              f"{open(self.log_path, errors='replace').read()[-2000:]}")
            if time.monotonic() > t_end:
                self.close()
                raise OSError(f"recorder process did not subscribe within {timeout_s:g} s (log: {self.log_path})")
            time.sleep(0.02)

    def drain(self) -> None:
        """Nothing to do here: the child drains on SIGINT (after the node's outputs are acknowledged)."""

    def config_changed(self, cfg: C.NodeConfig, engine: Any) -> None:
        """Followed by the child through /parameter_events."""

    def close(self) -> None:
        import signal

        import subprocess

        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        try:  # normally gone already (the child removes it once read)
            os.unlink(self._cfg_path)
        except FileNotFoundError:
            pass
