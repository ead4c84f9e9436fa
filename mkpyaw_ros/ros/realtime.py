"""Real-time scheduling of a node process (parameters ``realtime.*``; docs/ros.md "Real-time scheduling").

A hardware-in-the-loop simulator steps at 1 kHz and waits for the answer; on a shared machine the node's
latency tail is then set by the scheduler (a runnable node waiting behind other processes), not by its
computation.  As ros2_control's controller_manager does with ``thread_priority`` and ``cpu_affinity``,
the node can put every thread of its process (the executor's and the middleware's) under the POSIX
real-time policy SCHED_FIFO and onto chosen CPUs.  Imports no ROS: it acts on the process it runs in.

SCHED_FIFO needs CAP_SYS_NICE or an ``rtprio`` limit (``ulimit -r``, /etc/security/limits.conf); without
it the node says so (log, diagnostics) and runs on, unless ``realtime.required`` asks it to refuse to start.
The kernel's real-time throttling (/proc/sys/kernel/sched_rt_runtime_us, 95 % by default) keeps a
runaway FIFO thread from taking a core entirely.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable, Sequence

from ..errors import MkpyawError

__all__ = ["RealtimeError", "RealtimeResult", "apply_realtime", "set_policy", "thread_ids"]


class RealtimeError(MkpyawError, OSError):
    """``realtime.required`` and the scheduling asked for could not be applied (the reason in the message)."""


@dataclass(frozen=True)
class RealtimeResult:
    """What ``apply_realtime`` did.

    Attributes
    ----------
    applied : everything asked for is in effect on every thread (True also when nothing was asked).
    text : one line for the log and the diagnostics (``realtime`` value), e.g. ``"SCHED_FIFO 50, CPUs [1],
        23 threads"`` or ``"not applied: ..."``.
    """

    applied: bool
    text: str


def thread_ids(pid: int | str = "self") -> list[int]:
    """Kernel thread ids of process ``pid`` ("self": this one) from ``/proc/<pid>/task``."""
    return sorted(int(t) for t in os.listdir(f"/proc/{pid}/task"))


def set_policy(tids: Sequence[int], priority: int) -> None:
    """Threads ``tids`` under SCHED_FIFO ``priority`` (1-99), or SCHED_OTHER for 0; a thread that ended since
    it was listed is skipped.  Raises PermissionError where SCHED_FIFO is not permitted."""
    policy = os.SCHED_FIFO if priority else os.SCHED_OTHER
    param = os.sched_param(priority)
    for tid in tids:
        _for_thread(os.sched_setscheduler, tid, policy, param)


def apply_realtime(priority: int, cpus: Sequence[int]) -> RealtimeResult:
    """Put every current thread of this process under SCHED_FIFO ``priority`` and onto ``cpus``.

    Threads created later (by any of these) inherit both, and so would child processes started after the
    call (the node starts its recorder and workers before it; ``SCHED_RESET_ON_FORK`` is not used: on Linux
    it also resets the threads a thread creates, which are the middleware's and the executor's).

    Parameters
    ----------
    priority : SCHED_FIFO priority 1-99; 0 leaves the policy as it is (SCHED_OTHER).
    cpus : CPU indices to run on; empty leaves the affinity as it is.

    Returns
    -------
    RealtimeResult
        ``applied`` False with the reason when a part could not be applied (no permission, a CPU outside
        the process's allowed set); the affinity is then left unchanged, the policy too.
    """
    if not priority and not cpus:
        return RealtimeResult(True, "off (default scheduling)")
    if not (hasattr(os, "sched_setscheduler") and os.path.isdir("/proc/self/task")):
        return RealtimeResult(False, "not applied: SCHED_FIFO and per-thread CPU affinity need Linux "
                                     "(sched_setscheduler, /proc/self/task)")
    tids = thread_ids()
    done: list[str] = []
    before: dict[int, set[int]] = {}
    if cpus:
        allowed = os.sched_getaffinity(0)
        outside = sorted(set(cpus) - allowed)
        if outside:
            return RealtimeResult(False, f"not applied: CPU(s) {outside} are not in this process's allowed set "
                                         f"{sorted(allowed)} (realtime.cpu_affinity)")
        before = {tid: os.sched_getaffinity(tid) for tid in tids}
        for tid in tids:
            _for_thread(os.sched_setaffinity, tid, set(cpus))
        done.append(f"CPUs {sorted(set(cpus))}")
    if priority:
        try:
            set_policy(tids, priority)
        except PermissionError as exc:
            set_policy(tids, 0)  # back to the normal policy (no thread left half-way) and the old CPUs
            for tid in before:
                _for_thread(os.sched_setaffinity, tid, before[tid])
            return RealtimeResult(False, f"not applied: SCHED_FIFO {priority}: {exc.strerror} (needs CAP_SYS_NICE "
                                         "or an rtprio limit >= the priority: ulimit -r, docs/ros.md)")
        done.insert(0, f"SCHED_FIFO {priority}")
    return RealtimeResult(True, ", ".join(done) + f", {len(tids)} threads")


def _for_thread(fn: Callable[..., object], tid: int, *args: object) -> None:
    """``fn(tid, *args)``; a thread that ended since it was listed is skipped."""
    try:
        fn(tid, *args)
    except ProcessLookupError:
        pass
