"""Lifecycle-managed contact node (``mkpyaw-node --lifecycle``; docs/ros.md, "Lifecycle").

rclpy.lifecycle (REP 2000 managed nodes, ``~/change_state``, ``~/get_state``):

- configure: read the parameters, build and check the engine (profiles, geometry, JIT, nominal pose),
  create the (lifecycle) publishers and the services; a bad set-up fails the transition with the reason
  in the log and the node stays unconfigured;
- activate: subscribe to the poses, enable the publishers; ``~/compute_contact`` answers;
- deactivate: unsubscribe (poses are not taken), publishers disabled, ``~/compute_contact`` refuses;
- cleanup: drop engine, publishers and services (back to unconfigured); shutdown: the same, final.

Worker processes and in-node recording are features of the plain node only (``workers`` must be 1 and
``record_path`` empty here; record with a stand-alone ``mkpyaw record`` instead).
"""
from __future__ import annotations

from typing import Any, Optional

from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn

from ..engine import config as C
from .core import NODE_NAME, SETUP_ERRORS, ContactCore
from .services import ContactServices


class LifecycleContactNode(ContactCore, ContactServices, LifecycleNode):
    """The contact node as a managed (lifecycle) node; ``config_defaults`` as for ``ContactNode``."""

    def __init__(self, config_defaults: Optional[dict[str, Any]] = None, message_info: bool = False,
                 **kwargs: Any) -> None:
        super().__init__(NODE_NAME, allow_undeclared_parameters=True,
                         automatically_declare_parameters_from_overrides=False, **kwargs)
        self._message_info_wanted = message_info
        self._message_info = message_info
        self._active = False
        self.recorder = None
        self.state: dict[str, Any] = {}
        self._declare_parameters(config_defaults)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        try:
            self._load_config()
            if int(self.cfg.raw["workers"]) != 1 or self.cfg.raw["record_path"]:
                raise C.ConfigError("the lifecycle node serves every wheelset itself and does not record: "
                                    "workers must be 1 and record_path empty (use mkpyaw record)")
            self._build_engine()
            self._apply_realtime()
        except SETUP_ERRORS as exc:
            self.get_logger().error(f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        self._init_state(list(range(len(self.cfg.wheelset_ids))))
        self._message_info = self._message_info_wanted
        self._create_outputs(self.create_lifecycle_publisher)
        self._create_services()
        self._watch_clock()
        self._diag_timer = self.create_timer(float(self.cfg.raw["publish"]["diagnostics_period"]), self._diagnostics)
        self.get_logger().info("configured")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        self._create_inputs(self._message_info_wanted)
        try:
            self._check_qos_overrides()
        except C.ConfigError as exc:
            self.get_logger().error(f"activate failed: {exc}")
            self.destroy_inputs()
            return TransitionCallbackReturn.FAILURE
        self._active = True
        self.get_logger().info("active: subscribed to " + ", ".join(self.cfg.pose_topics))
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        self.destroy_inputs()
        self._active = False
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def _diagnostics(self) -> None:
        if self._active:
            self.publish_diagnostics()

    def _teardown(self) -> None:
        if getattr(self, "_subs", None):
            self.destroy_inputs()
        self._active = False
        self._destroy_services()
        if getattr(self, "_diag_timer", None) is not None:
            self.destroy_timer(self._diag_timer)
            self._diag_timer = None
        for pub in [p for ps in (self._pub_contact, self._pub_service_pose, self._pub_markers) for p in ps.values()] \
                + [p for ps in self._pub_wrench.values() for p in ps.values()] + [self._pub_diag]:
            self.destroy_lifecycle_publisher(pub)
        self._pub_contact, self._pub_wrench, self._pub_markers, self._pub_service_pose = {}, {}, {}, {}
        self.state = {}
        self.engine = None  # type: ignore[assignment]
        self.fast = self._table = None

    # the plain node's shutdown interface (ros/node.py: _shutdown)
    def stop_inputs(self) -> None:
        if self.state:
            self.destroy_inputs()
            self._destroy_services()

    def stop_workers(self) -> None:
        """No workers in the lifecycle node."""
