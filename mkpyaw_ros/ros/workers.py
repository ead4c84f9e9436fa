"""Worker processes of the contact node (parameter ``workers`` > 1; docs/ros.md, "Worker processes").

One rclpy node is one Python interpreter, i.e. one core.  The leader serves wheelsets ``ids[0::N]``
itself and starts N-1 child processes ``python -m mkpyaw_ros.ros.node`` serving ``ids[k::N]`` with the
same topics and configuration; the workers follow the leader's accepted runtime changes
(``/parameter_events``) and exit when the leader disappears.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from typing import Any, Callable

from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python

from ..engine import config as C


def split(n_wheelsets: int, n_workers: int) -> list[list[int]]:
    """Wheelset indices per process: ``[0::N], [1::N], ...`` (empty groups dropped); the first is the leader's."""
    groups = [list(range(n_wheelsets))[k::n_workers] for k in range(max(1, n_workers))]
    return [g for g in groups if g]


@dataclass
class Worker:
    """One worker process: its Popen, configuration and log files, and the wheelset indices it serves."""

    proc: subprocess.Popen
    config_path: str
    log_path: str
    group: list[int]


class WorkerPool:
    """The worker processes of a leader node."""

    def __init__(self, leader: Node, cfg: C.NodeConfig, groups: list[list[int]], wait_outputs_matched: bool) -> None:
        """Start one process per group with the group's wheelsets (node name ``<leader>_w<k>``).

        Parameters
        ----------
        leader : the leader node (its fully qualified name is passed to the workers).
        cfg : the leader's effective configuration (topic names resolved).
        groups : wheelset indices per worker.
        wait_outputs_matched : the workers subscribe to their poses only once their outputs are matched
            (by the leader's recorder), so that nothing is missing from the recording.
        """
        self.cfg = cfg
        self.workers: list[Worker] = []
        ids, topics = cfg.wheelset_ids, cfg.pose_topics
        env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
        for k, g in enumerate(groups, start=1):
            # "vehicle": a worker serves part of the wheelsets, never the vehicle step (docs/ros.md)
            raw = C.merge(cfg.raw, {"record_path": "", "workers": 1, "vehicle": {"pose_topic": ""},
                                    "wheelsets": {"ids": [ids[j] for j in g], "pose_topics": [topics[j] for j in g]}})
            fd, path = tempfile.mkstemp(prefix=f"mkpyaw_worker{k}_", suffix=".yaml")
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(C.dump_yaml(raw))
            log = tempfile.NamedTemporaryFile(prefix=f"mkpyaw_worker{k}_", suffix=".log", delete=False)
            proc = subprocess.Popen(
                [sys.executable, "-m", "mkpyaw_ros.ros.node", "--config", path, "--worker-of",
                 leader.get_fully_qualified_name(), "--parent-pid", str(os.getpid()),
                 *(["--wait-outputs-matched"] if wait_outputs_matched else []),
                 "--ros-args", "-r", f"__node:={leader.get_name()}_w{k}"],
                env=env, stdout=log, stderr=subprocess.STDOUT)
            log.close()
            self.workers.append(Worker(proc, path, log.name, g))

    def wait_ready(self, leader: Node, timeout_s: float = 120.0) -> None:
        """Wait until each worker subscribes to its poses and publishes its outputs; ``OSError`` (with the
        end of the worker's log) when one exits or does not get there in ``timeout_s``."""
        ids, topics = self.cfg.wheelset_ids, self.cfg.pose_topics
        out_topics = C.output_topics(self.cfg)
        t_end = time.monotonic() + timeout_s
        for w in self.workers:
            need = [(topics[j], out_topics[ids[j]]["contact"]) for j in w.group]
            while not all(leader.count_subscribers(a) >= 1 and leader.count_publishers(b) >= 1 for a, b in need):
                if w.proc.poll() is not None or time.monotonic() > t_end:
                    with open(w.log_path, errors="replace") as fh:
                        text = fh.read()[-2000:]
                    self.stop()
                    raise OSError(f"worker process for {[ids[j] for j in w.group]} failed to start: {text}")
                time.sleep(0.05)
            os.unlink(w.config_path)
        leader.get_logger().info(f"{len(self.workers)} worker process(es): " + "; ".join(
            f"pid {w.proc.pid}: {', '.join(ids[j] for j in w.group)}" for w in self.workers))

    def stop(self, timeout_s: float = 20.0) -> None:
        """SIGINT to every worker (each finishes and acknowledges its outputs), wait, remove its files."""
        for w in self.workers:
            if w.proc.poll() is None:
                w.proc.send_signal(signal.SIGINT)
        for w in self.workers:
            try:
                w.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                w.proc.kill()
                w.proc.wait()
            for f in (w.config_path, w.log_path):
                if os.path.exists(f):
                    os.unlink(f)
        self.workers = []


def wait_outputs_matched(publishers: list[Any], timeout_s: float = 60.0) -> bool:
    """Wait until every publisher has a matched reader (a worker of a recording leader); True if so."""
    t_end = time.monotonic() + timeout_s
    while not all(p.get_subscription_count() >= 1 for p in publishers):
        if time.monotonic() > t_end:
            return False
        time.sleep(0.01)
    return True


def follow_leader(node: Node, leader: str, is_own: Callable[[str], bool]) -> Any:
    """Worker side: apply every runtime parameter change the leader accepted (it validated them); returns
    the ``/parameter_events`` subscription.  ``is_own(name)``: the parameter is part of the node
    configuration and may change at runtime."""
    from rcl_interfaces.msg import ParameterEvent

    def on_event(ev: Any) -> None:
        if ev.node != leader:
            return
        params = [Parameter(p.name, value=parameter_value_to_python(p.value))
                  for p in list(ev.new_parameters) + list(ev.changed_parameters) if is_own(p.name)]
        if params:
            for r in node.set_parameters(params):
                if not r.successful:
                    node.get_logger().error(f"leader's parameter change not applicable here: {r.reason}")

    return node.create_subscription(ParameterEvent, "/parameter_events", on_event, 100)
