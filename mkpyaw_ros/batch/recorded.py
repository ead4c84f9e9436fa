"""What the KVM replay reads from a recorded session besides its results (``replay.session_cases``): the
configuration versions with profile references to the recorded attachments, and the input poses indexed by
header stamp (the PoseStamped of each wheelset, the PoseArray of the vehicle topic).

Poses are kept as they were sent: position (m) and quaternion (x, y, z, w), REP 103 (docs/ros.md); the
conversion to the paper frame is the worker's (``ros.convert.pose_from_ros``).
"""
from __future__ import annotations

import re
from typing import Any, Optional

from ..session.reader import Session, SessionError

#: a recorded pose: ((x, y, z) m, (qx, qy, qz, qw))
PoseTuple = tuple[tuple[float, float, float], tuple[float, float, float, float]]

__all__ = ["PoseTuple", "stamp_ns", "setup_configs", "wheelset_poses", "vehicle_steps"]


def stamp_ns(header: Any) -> int:
    """A std_msgs/Header's stamp in ns."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _pose_tuple(pose: Any) -> PoseTuple:
    """A geometry_msgs/Pose as plain floats."""
    p, q = pose.position, pose.orientation
    return (float(p.x), float(p.y), float(p.z)), (float(q.x), float(q.y), float(q.z), float(q.w))


def setup_configs(session: Session) -> list[tuple[int, str]]:
    """The configuration versions of a session, (log time ns, YAML), whose profile references name the
    recorded attachments.

    A runtime change (``config_changes/<n>.yaml``) names profiles by their original spec; where that
    spec is the one recorded at start-up, its attachment is used instead.  The start-up version has time 0.
    """
    import yaml

    from ..engine.config import PROFILE_KEYS, unwrap_ros_params

    base = unwrap_ros_params(dict(session.config))
    base_prof = dict(base.get("profiles", {}))
    out = []
    for t, text in session.config_versions():
        cfg = unwrap_ros_params(yaml.safe_load(text) or {}) if t else base
        prof = dict(cfg.get("profiles", {}))
        for key in PROFILE_KEYS:
            spec = str(prof.get(key, ""))
            att = str(base_prof.get(key, ""))
            if spec and spec not in session.attachments and att in session.attachments:
                kind, side = key.split("_")
                if att == f"profiles/{side}_{kind}_{re.sub(r'[^A-Za-z0-9_.+-]', '_', spec)}.csv":
                    prof[key] = att
        if prof:
            cfg = dict(cfg, profiles=prof)
        out.append((t, yaml.safe_dump(cfg, sort_keys=False)))
    return out


def wheelset_poses(session: Session, topics: set[str]) -> tuple[dict[int, list[tuple[int, PoseTuple]]], int]:
    """The PoseStamped inputs of one wheelset on the recorded ones of ``topics`` (absolute names).

    Returns
    -------
    (dict, int)
        stamp (ns) -> [(log time ns, pose), ...] in receipt order (a stamp can repeat, e.g. a looped
        playback), and the number of undecodable messages (recorded as sent; the node answered them
        INVALID_INPUT).
    """
    table: dict[int, list[tuple[int, PoseTuple]]] = {}
    malformed = 0
    recorded = sorted(t for t in topics if t in session.channels)
    if recorded:
        for m in session.iter_messages(recorded):
            try:
                p = session.decode(m)
            except SessionError:
                malformed += 1
                continue
            table.setdefault(stamp_ns(p.header), []).append((m.log_time_ns, _pose_tuple(p.pose)))
    for entries in table.values():   # several topics: each stamp's poses in receipt order
        entries.sort(key=lambda e: e[0])
    return table, malformed


def vehicle_steps(session: Session, inputs: dict[str, list[str]]
                  ) -> tuple[dict[int, list[tuple[int, Optional[list[PoseTuple]]]]], int]:
    """The PoseArray inputs of the vehicle topic(s) (``inputs``: topic -> the wheelset ids of its poses).

    Returns
    -------
    (dict, int)
        stamp (ns) -> [(log time ns, its poses, or None for an array the node rejected as a whole: the
        wrong number of poses), ...] in receipt order, and the number of undecodable messages (their
        answer, INVALID_INPUT, matches no pose).
    """
    arrays: dict[int, list[tuple[int, Optional[list[PoseTuple]]]]] = {}
    malformed = 0
    for m in session.iter_messages(sorted(t for t in inputs if t in session.channels)):
        try:
            arr = session.decode(m)
        except SessionError:
            malformed += 1
            continue
        ps = [_pose_tuple(p) for p in arr.poses]
        arrays.setdefault(stamp_ns(arr.header), []).append(
            (m.log_time_ns, ps if len(ps) == len(inputs[m.topic]) else None))
    for entries in arrays.values():
        entries.sort(key=lambda e: e[0])
    return arrays, malformed
