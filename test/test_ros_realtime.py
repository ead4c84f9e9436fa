"""Real-time scheduling of the node process (``realtime.*``, ros/realtime.py; docs/ros.md "Real-time scheduling").

Where this machine allows SCHED_FIFO (root or CAP_SYS_NICE, as in a real-time set-up) the node must run every
thread of its process under it and leave its child recorder alone; where it does not, the node must say so and
run on.  Which case applies is probed by a separate process first, so each branch asserts what it should.
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from mkpyaw_ros.results import ContactStatus
from mkpyaw_ros.ros import testing as T
from mkpyaw_ros.ros.realtime import apply_realtime

PRIORITY = 10


def _can_fifo() -> bool:
    """Whether a process of this user may take SCHED_FIFO ``PRIORITY`` (probed in a child, nothing changes here)."""
    code = f"import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param({PRIORITY}))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def _policy(tid: int) -> int:
    return os.sched_getscheduler(tid)


def test_without_permission_nothing_changes_and_the_reason_is_given():
    # a process that may not take SCHED_FIFO: no rtprio limit, and (when we are root) an unprivileged user
    code = textwrap.dedent(f"""
        import os, resource, threading, time
        from mkpyaw_ros.ros.realtime import apply_realtime, thread_ids  # before the user change (its files)
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
        if os.geteuid() == 0:
            os.setgid(65534); os.setuid(65534)
        t = threading.Thread(target=time.sleep, args=(1.0,)); t.start()
        cpus = sorted(os.sched_getaffinity(0))
        r = apply_realtime({PRIORITY}, cpus[:1])
        print(r.applied, len(thread_ids()), r.text)
        for tid in thread_ids():
            print(tid, os.sched_getscheduler(tid), sorted(os.sched_getaffinity(tid)) == cpus)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert out.returncode == 0, out.stderr
    head, *threads = out.stdout.splitlines()
    applied, n, text = head.split(" ", 2)
    assert applied == "False" and int(n) == 2
    assert text.startswith(f"not applied: SCHED_FIFO {PRIORITY}:") and "CAP_SYS_NICE" in text
    # no thread left half-way: the normal policy, and the CPUs it had before (the affinity is rolled back)
    assert [t.split()[1:] for t in threads] == [[str(os.SCHED_OTHER), "True"]] * 2


def test_a_cpu_outside_the_allowed_set_is_refused_with_the_set():
    allowed = sorted(os.sched_getaffinity(0))
    r = apply_realtime(0, [max(allowed) + 1000])
    assert not r.applied and f"[{max(allowed) + 1000}]" in r.text and str(allowed) in r.text
    assert sorted(os.sched_getaffinity(0)) == allowed
    assert apply_realtime(0, []).applied  # nothing asked: nothing done



@pytest.mark.ros
def test_node_threads_take_the_priority_and_cpus_and_the_recorder_keeps_its_own(tmp_path):
    pytest.importorskip("rclpy")
    from diagnostic_msgs.msg import DiagnosticArray
    from mkpyaw_interfaces.msg import WheelsetContact

    can = _can_fifo()
    allowed = sorted(os.sched_getaffinity(0))
    cpu = allowed[-1]
    dom = T.unique_domain_id()
    raw = T.node_config(["ws1"], "rt")
    raw["record_path"] = str(tmp_path / "rt.mcap")
    raw["record_mode"] = "process"
    raw["publish"]["diagnostics_period"] = 0.2
    raw["realtime"] = {"priority": PRIORITY, "cpu_affinity": [cpu], "required": False}
    cfg_path = T.write_config(str(tmp_path / "cfg.yaml"), raw)
    log = tmp_path / "node.log"
    node = T.spawn("mkpyaw_ros.ros.node", ["--config", cfg_path], dom, str(log))
    cl = T.RosClient(dom)
    diag: list = []
    got: list = []
    cl.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, 10)
    cl.node.create_subscription(WheelsetContact, "/mkpyaw/ws1/contact", got.append, 100)
    try:
        cl.spin_until(lambda: cl.node.count_subscribers("/rt/ws1/pose") >= 2, 60, "the node and its recorder")
        cl.spin_until(lambda: any(s.hardware_id == "ws1" for a in diag for s in a.status), 20, "diagnostics")
        value = {kv.key: kv.value for a in diag for s in a.status if s.hardware_id == "ws1" for kv in s.values}
        tids = [int(t) for t in os.listdir(f"/proc/{node.pid}/task")]
        kids = [int(k) for t in tids for k in open(f"/proc/{node.pid}/task/{t}/children").read().split()]
        assert len(kids) == 1 and b"record" in open(f"/proc/{kids[0]}/cmdline", "rb").read()
        rec_tids = [int(t) for t in os.listdir(f"/proc/{kids[0]}/task")]
        if can:
            assert value["realtime"].startswith(f"SCHED_FIFO {PRIORITY}, CPUs [{cpu}]"), value["realtime"]
            assert [(_policy(t), os.sched_getparam(t).sched_priority, sorted(os.sched_getaffinity(t))) for t in tids] \
                == [(os.SCHED_FIFO, PRIORITY, [cpu])] * len(tids)
        else:
            assert value["realtime"].startswith(f"not applied: SCHED_FIFO {PRIORITY}"), value["realtime"]
            assert "real-time scheduling not applied" in log.read_text()
            assert all(_policy(t) == os.SCHED_OTHER for t in tids)
        # the child recorder was started before: the default policy on every CPU the node was started with
        assert [(_policy(t), sorted(os.sched_getaffinity(t))) for t in rec_tids] \
            == [(os.SCHED_OTHER, allowed)] * len(rec_tids)
        # and the node serves poses
        sim = T.spawn("mkpyaw_ros.ros.sim", ["--config", cfg_path, "--wheelsets", "1", "--rate", "50",
                                             "--duration", "0.5", "--wait-subscribers", "2"], dom,
                      str(tmp_path / "sim.log"))
        assert sim.wait(timeout=60) == 0
        cl.spin_until(lambda: len(got) >= 20, 20, "the node's results")
        ok = (int(ContactStatus.OK), int(ContactStatus.FLANGE_CONTACT))  # the simulator's hunting reaches the flange
        assert all(w.status in ok and w.normal_force > 0.0 for m in got for w in (m.left, m.right))
    finally:
        assert T.stop(node) == 0, log.read_text()[-3000:]
        cl.close()


@pytest.mark.ros
def test_required_realtime_that_cannot_apply_refuses_to_start(tmp_path):
    pytest.importorskip("rclpy")
    raw = T.node_config(["ws1"], "rt2")
    bad = max(os.sched_getaffinity(0)) + 1000
    raw["realtime"] = {"priority": 0, "cpu_affinity": [bad], "required": True}
    cfg_path = T.write_config(str(tmp_path / "cfg.yaml"), raw)
    log = tmp_path / "node.log"
    node = T.spawn("mkpyaw_ros.ros.node", ["--config", cfg_path], T.unique_domain_id(), str(log))
    assert node.wait(timeout=120) == 2
    text = log.read_text()
    assert f"mkpyaw-node: error: realtime.required: not applied: CPU(s) [{bad}]" in text
