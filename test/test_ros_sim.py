"""Simulator -> node -> recorders, all in subprocesses: the built-in scenario end to end; `mkpyaw record`
stand-alone (SIGINT finalises); a node killed with SIGKILL leaves a recording readable up to its last chunk
with nothing published before that chunk missing."""
from __future__ import annotations

import os
import signal
import time

import pytest

pytestmark = pytest.mark.ros

pytest.importorskip("rclpy")
pytest.importorskip("mkpyaw_interfaces")

from mkpyaw_ros.results import ContactStatus  # noqa: E402
from mkpyaw_ros.ros import testing as T  # noqa: E402

IDS = ["ws1", "ws2"]
RATE, DURATION = 50.0, 2.0
N = int(round(RATE * DURATION))


def _read_mcap(path):
    """{topic: count} with the non-seeking stream reader (works without summary/footer)."""
    import struct

    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    counts, chans = {}, {}
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False).records:
                if isinstance(rec, Channel):
                    chans[rec.id] = rec.topic
                elif isinstance(rec, Message):
                    counts[chans[rec.channel_id]] = counts.get(chans[rec.channel_id], 0) + 1
        except (EndOfFile, struct.error):  # the torn tail of a killed writer: stop at the last whole record
            pass
    return counts


def test_sim_node_and_recorders(tmp_path):
    from mkpyaw_interfaces.msg import WheelsetContact
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    dom = T.unique_domain_id()
    raw = T.node_config(IDS, "sim")
    raw["record_path"] = str(tmp_path / "node.mcap")
    raw["record_mode"] = "thread"   # the writer lives in the node: SIGKILL below kills the writer itself
    raw["publish"]["markers"] = True
    cfg_path = T.write_config(str(tmp_path / "cfg.yaml"), raw)
    node = T.spawn("mkpyaw_ros.ros.node", ["--config", cfg_path], dom, str(tmp_path / "node.log"))
    rec = T.spawn("mkpyaw_ros.cli.main", ["record", "-o", str(tmp_path / "rec.mcap"), "--config", cfg_path],
                  dom, str(tmp_path / "rec.log"))
    cl = T.RosClient(dom)
    try:
        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        got = {i: [] for i in IDS}
        markers = []
        subs = [cl.node.create_subscription(WheelsetContact, f"/mkpyaw/{i}/contact", lambda m, i=i: got[i].append(m), q)
                for i in IDS]
        subs.append(cl.node.create_subscription(MarkerArray, "/mkpyaw/ws1/markers", markers.append, q))
        # node + its recorder + the stand-alone recorder on every pose topic; both recorders on the outputs
        cl.spin_until(lambda: all(cl.node.count_subscribers(f"/sim/{i}/pose") >= 3 for i in IDS)
                      and all(cl.node.count_subscribers(f"/mkpyaw/{i}/contact") >= 3 for i in IDS), 60,
                      "node and recorders")
        sim = T.spawn("mkpyaw_ros.ros.sim", ["--config", cfg_path, "--wheelsets", "2", "--rate", str(RATE),
                                             "--duration", str(DURATION), "--wait-subscribers", "3"],
                      dom, str(tmp_path / "sim.log"))
        cl.spin_until(lambda: all(len(got[i]) >= N for i in IDS), 30, "the scenario's results")
        assert sim.wait(timeout=20) == 0
        for _ in range(30):
            cl.spin(0.01)
        assert all(len(got[i]) == N for i in IDS)
        # the scenario: hunting on straight track (both wheels OK), then the curve with flange contact
        # on the right wheel of the leading wheelset and none on the trailing one
        first, last = got["ws1"][: N // 2], got["ws1"][int(0.6 * N):]
        assert all(m.left.status == ContactStatus.OK and m.right.status == ContactStatus.OK for m in first)
        assert sum(m.right.status == ContactStatus.FLANGE_CONTACT for m in last) >= 0.8 * len(last)
        assert all(m.right.status == ContactStatus.OK for m in got["ws2"][int(0.6 * N):])
        assert all(m.left.normal_force > 1e4 for i in IDS for m in got[i])
        assert markers and any(mk.action == mk.ADD for mk in markers[-1].markers)
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got["ws1"]]
        assert stamps == sorted(stamps)

        # stand-alone recorder: SIGINT finalises; counts complete
        assert T.stop(rec, signal.SIGINT, timeout_s=15) == 0
        from mcap.reader import make_reader

        with open(tmp_path / "rec.mcap", "rb") as fh:
            summ = make_reader(fh).get_summary()
        by_topic = {summ.channels[k].topic: v for k, v in summ.statistics.channel_message_counts.items()}
        for i in IDS:
            assert by_topic[f"/sim/{i}/pose"] == N and by_topic[f"/mkpyaw/{i}/contact"] == N
            assert by_topic[f"/mkpyaw/{i}/wrench/left"] == N

        # SIGKILL the node > 1 flush period after its last output: the file has no footer but every message
        time.sleep(1.5)
        node.send_signal(signal.SIGKILL)
        node.wait(timeout=10)
        counts = _read_mcap(raw["record_path"])
        for i in IDS:
            assert counts.get(f"/sim/{i}/pose") == N and counts.get(f"/mkpyaw/{i}/contact") == N
            assert counts.get(f"/mkpyaw/{i}/markers", 0) == (N if i == "ws1" else counts.get(f"/mkpyaw/{i}/markers", 0))
        from mkpyaw_ros.session.reader import SESSION_METADATA

        with open(raw["record_path"], "rb") as fh:
            data = fh.read()
        assert SESSION_METADATA.encode() in data and b"config.yaml" in data
        # rosbags needs the footer: `mkpyaw record --recover` rewrites the readable part
        from pathlib import Path

        from rosbags.highlevel import AnyReader

        from mkpyaw_ros.cli.main import main as cli

        fixed = str(tmp_path / "recovered.mcap")
        assert cli(["record", "--recover", raw["record_path"], "-o", fixed]) == 0
        with AnyReader([Path(fixed)]) as ar:
            c = {}
            for con, _, _ in ar.messages():
                c[con.topic] = c.get(con.topic, 0) + 1
        assert c["/mkpyaw/ws1/contact"] == N and c["/sim/ws2/pose"] == N
    finally:
        for p in (node, rec):
            if p.poll() is None:
                p.kill()
                p.wait()
        cl.close()
        for f in ("node.log", "rec.log", "sim.log"):
            pth = tmp_path / f
            if pth.exists():
                assert "Traceback" not in pth.read_text(), (f, pth.read_text()[-3000:])


def _file_state(path):
    """(bytes, inode) of a file: what 'untouched' means."""
    return path.read_bytes(), path.stat().st_ino


def test_recover_never_destroys_input_and_child_config_cleaned(tmp_path, monkeypatch):
    """A real recorder killed with SIGKILL; `record --recover` onto its input (same name, symlink, hard
    link) refuses and leaves it byte for byte; onto another existing file it replaces it only when
    complete; a SIGKILLed node leaves no configuration file of its child recorder behind."""
    import subprocess
    import sys

    import warnings

    from mkpyaw_ros.cli.main import main as cli
    from mkpyaw_ros.session.reader import TruncatedSessionWarning, read_session

    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmpdir))          # where a tempfile of the node would land
    dom = T.unique_domain_id()
    raw = T.node_config(IDS, "rc")
    raw["record_path"] = str(tmp_path / "node.mcap")
    raw["record_mode"] = "process"                      # the ChildRecorder: `mkpyaw record` child of the node
    raw["record_nice"] = 7
    cfg_path = T.write_config(str(tmp_path / "cfg.yaml"), raw)
    node = T.spawn("mkpyaw_ros.ros.node", ["--config", cfg_path], dom, str(tmp_path / "node.log"))
    rec = T.spawn("mkpyaw_ros.cli.main", ["record", "-o", str(tmp_path / "killed.mcap"), "--config", cfg_path,
                                         "--flush-period", "0.2"], dom, str(tmp_path / "rec.log"))
    cl = T.RosClient(dom)
    try:
        cl.spin_until(lambda: all(cl.node.count_subscribers(f"/rc/{i}/pose") >= 3 for i in IDS), 60,
                      "node, its child recorder and the stand-alone recorder")
        # the child recorder runs record_nice below the node's priority (the computation goes first)
        kids = [int(k) for t in os.listdir(f"/proc/{node.pid}/task")
                for k in open(f"/proc/{node.pid}/task/{t}/children").read().split()]
        recorders = [k for k in kids if b"record" in open(f"/proc/{k}/cmdline", "rb").read()]
        assert len(recorders) == 1
        assert os.getpriority(os.PRIO_PROCESS, recorders[0]) == min(19, os.getpriority(os.PRIO_PROCESS, node.pid) + 7)
        # the child has read its configuration and deleted it: nothing in TMPDIR, nothing beside the output
        assert list(tmpdir.iterdir()) == []
        assert not (tmp_path / "node.mcap.recorder.yaml").exists()
        sim = T.spawn("mkpyaw_ros.ros.sim", ["--config", cfg_path, "--wheelsets", "2", "--rate", "50",
                                             "--duration", "1", "--wait-subscribers", "3"], dom,
                      str(tmp_path / "sim.log"))
        assert sim.wait(timeout=60) == 0
        time.sleep(1.0)                                    # > flush period: the poses are in closed chunks
        rec.send_signal(signal.SIGKILL)
        rec.wait(timeout=10)
        node.send_signal(signal.SIGKILL)                   # the node dies; its child recorder finalises
        node.wait(timeout=10)

        def finalised():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TruncatedSessionWarning)
                return not read_session(raw["record_path"]).truncated

        T.wait_for(finalised, 30, what="the child recorder to finalise after its node was killed")
        assert list(tmpdir.iterdir()) == [] and not (tmp_path / "node.mcap.recorder.yaml").exists()
    finally:
        for p in (node, rec):
            if p.poll() is None:
                p.kill()
                p.wait()
        cl.close()

    killed = tmp_path / "killed.mcap"
    before = _file_state(killed)
    assert _read_mcap(killed).get("/rc/ws1/pose") == 50      # the killed file holds the poses (stream reader)
    link = tmp_path / "link.mcap"
    link.symlink_to(killed)
    hard = tmp_path / "hard.mcap"
    os.link(killed, hard)
    for out in (killed, link, hard, tmp_path / "." / "killed.mcap"):
        r = subprocess.run([sys.executable, "-m", "mkpyaw_ros.cli.main", "record", "--recover", str(killed),
                            "-o", str(out)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, r.stderr
        assert "never overwrites its input" in r.stderr and "Traceback" not in r.stderr
        assert _file_state(killed) == before                # byte for byte, same inode
    # onto another, existing file: replaced only by the complete result; a failed recovery leaves it as it was
    other = tmp_path / "other.mcap"
    other.write_bytes(b"precious")
    not_mcap = tmp_path / "notes.txt"
    not_mcap.write_text("not a recording\n")
    assert cli(["record", "--recover", str(not_mcap), "-o", str(other)]) == 2
    assert other.read_bytes() == b"precious"
    assert cli(["record", "--recover", str(killed), "-o", str(other)]) == 0
    s = read_session(other)                                  # finalised: no truncation warning, every pose
    assert not s.truncated and len(list(s.iter_messages(["/rc/ws1/pose"]))) == 50
    assert _file_state(killed) == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []   # no temp file left
