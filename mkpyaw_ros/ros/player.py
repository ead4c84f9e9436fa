"""Republish a recorded session with its original timing (``mkpyaw play``); owned by the batch helper.

There is no ``ros2 bag play`` with the PyPI ROS wheels, so this plays an mkpyaw session .mcap:
the recorded INPUT topics (geometry_msgs/PoseStamped per wheelset, geometry_msgs/PoseArray of the
vehicle topic) by default, or the ``topics`` given, as the
exact recorded CDR bytes (rclpy publishes serialized messages unchanged), spaced by the recorded
receipt times (log_time) divided by ``rate``; ``loops`` repeats (0: until SIGINT) with the stamps as
recorded, so each pass jumps back in time.  The message classes are imported
from their installed packages (mkpyaw_interfaces for the node's outputs).
"""
from __future__ import annotations

import importlib
import signal
import threading
import time
from typing import Any, Callable, Optional, Sequence

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from ..errors import MkpyawError
from ..session.reader import POSE_TYPE, POSE_ARRAY_TYPE, Session, read_session

__all__ = ["PlayError", "SessionPlayer", "play", "play_standalone"]


class PlayError(MkpyawError, ValueError):
    """A session or an option that cannot be played (unknown topic, nothing to play, bad rate)."""


def message_class(type_name: str) -> type:
    """``pkg/msg/Type`` -> the installed Python message class."""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise PlayError(f"cannot publish message type {type_name!r} (expected pkg/msg/Type)")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise PlayError(f"message type {type_name} is not installed: {exc}") from None


class SessionPlayer(Node):
    """A node with one publisher per played topic."""

    def __init__(self, session: Session, topics: Sequence[str], qos: QoSProfile, name: str = "mkpyaw_player") -> None:
        super().__init__(name)
        self.session = session
        self.pubs = {t: self.create_publisher(message_class(session.channels[t].schema_name), t, qos) for t in topics}

    def wait_for_subscribers(self, timeout_s: float, count: int = 1) -> bool:
        """Wait until every publisher has at least ``count`` matched subscriptions (or the timeout)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if all(p.get_subscription_count() >= count for p in self.pubs.values()):
                return True
            time.sleep(0.02)
        return False


#: pause (s) between the publishers seeing their subscriptions matched and the first message: DDS reports
#: the match on the writer's side before every reader has matched the writer, and a sample written in that
#: window is lost on a volatile topic (seen: the first 2 of 10 poses missing at a loaded machine)
MATCH_SETTLE_S = 0.3


def play(path: str, *, rate: float = 1.0, loops: int = 1, topics: Optional[Sequence[str]] = None,
         wait_subscribers_s: float = 2.0, subscribers: int = 1, start_delay_s: float = MATCH_SETTLE_S,
         stop: Optional[threading.Event] = None,
         log: Callable[[str], None] = print) -> int:
    """Play a session (``rclpy`` must be initialised).

    Parameters
    ----------
    path : str
        Session file (.mcap, docs/recording.md); a truncated one plays up to its last complete chunk.
    rate : float
        Speed factor (> 0): recorded receipt-time spacing divided by ``rate``.
    loops : int
        Number of passes (>= 1), or 0 to repeat until ``stop`` is set (SIGINT in ``mkpyaw play``).  Every
        pass publishes the recorded bytes unchanged, so the header stamps jump back at each new pass (what
        a looping simulator or bag does); passes are one mean message spacing apart.
    topics : sequence of str, optional
        Topics to play (default: every recorded geometry_msgs/PoseStamped and geometry_msgs/PoseArray
        topic: the node's inputs).
    wait_subscribers_s : float
        Wait up to this long (s) for ``subscribers`` subscriptions on every played topic.
    subscribers : int
        Matched subscriptions to wait for per topic (>= 1; e.g. 2 for a node and its recorder, so the
        recorder matching first does not start the playback before the node listens).
    start_delay_s : float
        Pause (s) between the subscriptions matching and the first message (default ``MATCH_SETTLE_S``).
    stop : threading.Event, optional
        Set it to end the playback after the message in progress.
    log : callable
        Receives the progress lines.

    Returns
    -------
    int
        Number of messages published.
    """
    if not (rate > 0.0):
        raise PlayError(f"--rate must be > 0, got {rate}")
    if loops < 0:
        raise PlayError(f"--loop must be >= 0 (0: until Ctrl-C), got {loops}")
    s = read_session(path, require_config=False)
    chosen = list(topics) if topics else sorted(s.topics(POSE_TYPE) + s.topics(POSE_ARRAY_TYPE))
    unknown = [t for t in chosen if t not in s.channels]
    if unknown:
        raise PlayError(f"topic(s) not in {path}: {', '.join(unknown)} (recorded: {', '.join(s.topics())})")
    msgs = list(s.iter_messages(chosen))
    if not msgs:
        raise PlayError(f"{path}: nothing to play on {', '.join(chosen) or 'no topics'}")
    stop = stop or threading.Event()
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    node = SessionPlayer(s, chosen, qos)
    t0_log = msgs[0].log_time_ns
    span_s = (msgs[-1].log_time_ns - t0_log) * 1e-9 / rate
    gap_s = span_s / (len(msgs) - 1) if len(msgs) > 1 else 0.0
    sent = n_loop = 0
    try:
        if wait_subscribers_s > 0 and not node.wait_for_subscribers(wait_subscribers_s, subscribers):
            log(f"play: fewer than {subscribers} subscriber(s) on some topic after {wait_subscribers_s:g} s; "
                "publishing anyway")
        stop.wait(start_delay_s)   # the subscribers' side of the match settles (MATCH_SETTLE_S)
        t0 = time.monotonic()
        while not stop.is_set() and rclpy.ok() and (loops == 0 or n_loop < loops):
            for m in msgs:
                delay = t0 + (m.log_time_ns - t0_log) * 1e-9 / rate - time.monotonic()
                if (delay > 0 and stop.wait(delay)) or stop.is_set() or not rclpy.ok():
                    break
                node.pubs[m.topic].publish(m.data)
                sent += 1
            else:
                n_loop += 1
            t0 += span_s + gap_s
        time.sleep(0.2)  # let reliable QoS deliver the last messages before the node goes away
    finally:
        node.destroy_node()
    log(f"play: {sent} messages on {len(chosen)} topic(s) from {path}"
        + (f" ({n_loop} complete loops)" if loops != 1 else ""))
    return sent


def play_standalone(path: str, **kwargs: Any) -> int:
    """``play`` in a process of its own (the ``mkpyaw play`` CLI): initialise rclpy, play until done or
    SIGINT/SIGTERM (which end the playback cleanly), shut down.

    Parameters
    ----------
    path : str
        Session file.
    **kwargs
        Keyword arguments of :func:`play` (``stop`` is provided here).

    Returns
    -------
    int
        Number of messages published.
    """
    stop = threading.Event()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return play(path, stop=stop, **kwargs)
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        rclpy.try_shutdown()
