"""ROS 2 contact node (console scripts ``mkpyaw-node`` and ``contact_node``); docs/ros.md.

Per wheelset: subscribes geometry_msgs/PoseStamped (REP 103 track frame, SI), publishes
mkpyaw_interfaces/WheelsetContact on ``<ns>/<id>/contact`` and geometry_msgs/WrenchStamped per wheel on
``<ns>/<id>/wrench/{left,right}`` (optionally visualization_msgs/MarkerArray on ``<ns>/<id>/markers``);
diagnostic_msgs/DiagnosticArray on ``/diagnostics``; services ``~/compute_contact``, ``~/rigid_contact``,
``~/reset`` (ros/services.py).  Pose-independent work (profiles, geometry, JIT) happens at start-up
(``ContactEngine``); the pose callback converts, evaluates and publishes (ros/core.py).  A
lifecycle-managed variant is ``mkpyaw-node --lifecycle`` (ros/lifecycle.py).

Usage: ``mkpyaw-node [--config FILE] [--lifecycle] [--ros-args -p model:=kp --params-file FILE ...]``.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from typing import Any, Optional

import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node

from ..engine import config as C
from ..engine.contact_engine import ContactEngine
from . import workers as W
from .core import NODE_NAME, SETUP_ERRORS, ContactCore, qos_from_config, runtime_parameter
from .realtime import RealtimeError
from .services import ContactServices

__all__ = ["ContactNode", "NODE_NAME", "main", "qos_from_config"]


class ContactNode(ContactCore, ContactServices, Node):
    """The contact node; ``config_defaults`` = nested SI configuration (from --config)."""

    def __init__(self, config_defaults: Optional[dict[str, Any]] = None, worker_of: Optional[str] = None,
                 wait_outputs_matched: bool = False, message_info: bool = False, **kwargs: Any) -> None:
        """Build everything and start serving.

        Parameters
        ----------
        config_defaults : nested SI configuration whose values are the parameters' defaults.
        worker_of : fully qualified name of the leader when this node is one of its worker processes
            (``workers`` > 1): it then follows the leader's runtime parameter changes.
        wait_outputs_matched : subscribe to the poses only once every output has a matched reader (the
            leader's recorder), so that no result of this worker is missing from the recording.
        message_info : take the publishers' sequence numbers with each pose (counts ``dropped``; not
            with the EventsExecutor).
        """
        super().__init__(NODE_NAME, allow_undeclared_parameters=True,
                         automatically_declare_parameters_from_overrides=False, **kwargs)
        self.worker_of = worker_of
        self.pool: Optional[W.WorkerPool] = None
        self.recorder: Any = None
        self._declare_parameters(config_defaults)
        self._load_config()
        self._build_engine()
        groups = W.split(len(self.cfg.wheelset_ids), 1 if worker_of else int(self.cfg.raw["workers"]))
        self._init_state(groups[0])
        self._create_outputs()
        if wait_outputs_matched:  # a worker of a recording leader: no pose before the recorder takes our outputs
            W.wait_outputs_matched([p for ps in (self._pub_contact, self._pub_service_pose, *self._pub_wrench.values())
                                    for p in ps.values()])
        self._create_inputs(message_info)
        self._check_qos_overrides()
        self._create_services()
        self._watch_clock()
        self._diag_timer = self.create_timer(float(self.cfg.raw["publish"]["diagnostics_period"]),
                                             self.publish_diagnostics)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if worker_of:
            self._param_events = W.follow_leader(self, worker_of, runtime_parameter)
        self._start_recorder()
        if len(groups) > 1:  # after the recorder: the workers wait until it has matched their outputs
            self._start_workers(groups[1:])
        try:  # after the children: the recorder keeps the default scheduling, each worker applies its own
            self._apply_realtime()
        except RealtimeError:
            self.stop_workers()
            if self.recorder is not None:
                self.recorder.close()
            raise
        self.get_logger().info("subscribed to " + ", ".join(self.cfg.pose_topics))

    def _start_recorder(self) -> None:
        """``record_path``: a child recorder process (default) or a recorder thread (``record_mode``)."""
        path = self.cfg.raw["record_path"]
        if not path:
            return
        from .recorder import ChildRecorder, SessionRecorder

        if self.cfg.raw["record_mode"] == "process":
            self.recorder = ChildRecorder(self, path)
            self.get_logger().info(f"recording the session to {path} (recorder process {self.recorder.proc.pid})")
        else:
            self.recorder = SessionRecorder.for_node(self, path)

    def _start_workers(self, groups: list[list[int]]) -> None:
        try:
            self.pool = W.WorkerPool(self, self.cfg, groups, wait_outputs_matched=self.recorder is not None)
            self.pool.wait_ready(self)
        except OSError:
            if self.recorder is not None:
                self.recorder.close()
            raise

    def _on_config_changed(self, cfg: C.NodeConfig, engine: ContactEngine) -> None:
        if self.recorder is not None:
            self.recorder.config_changed(cfg, engine)

    def stop_inputs(self) -> None:
        """Shutdown path: no new poses or requests after this."""
        self.destroy_inputs()
        self._destroy_services()

    def stop_workers(self) -> None:
        """SIGINT to every worker (each finishes and acknowledges its outputs), then wait."""
        if self.pool is not None:
            self.pool.stop()
            self.pool = None

    def destroy_node(self) -> None:
        self.stop_workers()
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        super().destroy_node()


def _stub_compute(node: ContactNode) -> None:
    """BENCHMARK ONLY (environment MKPYAW_BENCH_STUB_COMPUTE=1, inherited by workers): every pose gets the
    warm-up pose's result, so that benchmarks/bench_ros.py can measure what the node and the transport
    cost without the per-pose computation.  The results are then wrong; the node says so in its log."""
    eng = node.engine
    fixed = eng.compute(eng.nominal_pose(2.0, 0.005, 0.1))
    eng.compute = lambda p, r=fixed: r  # type: ignore[method-assign]
    node.fast = None  # the table path computes too: the stub answers every pose through compute
    node.get_logger().warning("MKPYAW_BENCH_STUB_COMPUTE=1: results are NOT computed (benchmark of the node alone)")


def main(argv: Optional[list[str]] = None) -> int:
    """Console script ``mkpyaw-node``."""
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    argv = list(sys.argv if argv is None else argv)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    own = rclpy.utilities.remove_ros_args(argv)[1:]
    ap = argparse.ArgumentParser(prog="mkpyaw-node", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=C.default_config_path(),
                    help="YAML with the defaults of every parameter (config/contact_node.yaml); "
                         "--ros-args overrides win")
    ap.add_argument("--executor", choices=("events", "single"), default=os.environ.get("MKPYAW_EXECUTOR", "events"),
                    help="rclpy executor: the C++ EventsExecutor (rclpy.experimental, default: less overhead per "
                         "message) or the SingleThreadedExecutor (also counts inputs dropped before the node)")
    ap.add_argument("--lifecycle", action="store_true",
                    help="a lifecycle-managed node (configure / activate / deactivate / cleanup / shutdown "
                         "through ~/change_state; docs/ros.md)")
    ap.add_argument("--worker-of", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--parent-pid", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--wait-outputs-matched", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(own)
    info = args.executor == "single"
    try:
        defaults = C.load_yaml(args.config) if args.config else {}
        if args.lifecycle:
            from .lifecycle import LifecycleContactNode

            node: Any = LifecycleContactNode(defaults, message_info=info)
        else:
            node = ContactNode(defaults, worker_of=args.worker_of, wait_outputs_matched=args.wait_outputs_matched,
                               message_info=info)
    except (*SETUP_ERRORS, InvalidParameterValueException) as exc:  # bad configuration, profile, record_path
        print(f"mkpyaw-node: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    if os.environ.get("MKPYAW_BENCH_STUB_COMPUTE") == "1":  # benchmarks only: node + transport cost alone
        _stub_compute(node)
    # SIGINT/SIGTERM: stop taking poses, let the recorder write what is in flight, finalise the file.
    stop = threading.Event()

    def _on_signal(signum: int, frame: Any) -> None:
        stop.set()

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    if args.executor == "events":
        from rclpy.experimental import EventsExecutor

        ex = EventsExecutor()
    else:
        ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
            if args.parent_pid and os.getppid() != args.parent_pid:  # worker whose leader died
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        _shutdown(node, ex)
    return 0


def _shutdown(node: Any, ex: Any) -> None:
    """Stop inputs and workers, publish what is in flight and the final diagnostics (the recording's last
    counts), let the readers acknowledge, finalise the recording."""
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException

    node.get_logger().info("stopping")
    node.stop_inputs()
    node.stop_workers()
    if rclpy.ok():
        try:
            for _ in range(5):  # outputs of poses already taken are published by now; flush the executor
                ex.spin_once(timeout_sec=0.0)
        except ExternalShutdownException:
            pass
        if getattr(node, "state", None):
            node.publish_diagnostics()
        for pub in list(node.publishers):  # reliable outputs: let every reader acknowledge the last ones
            pub.wait_for_all_acked(Duration(seconds=0.5))
    if node.recorder is not None:
        node.recorder.drain()
    ex.remove_node(node)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
