"""What a session of the contact node records: its topics and the header (configuration, profile
attachments, session metadata) of docs/recording.md.  No rclpy."""
from __future__ import annotations

import datetime
import re
from typing import Any

from ..session.reader import SESSION_METADATA
from ..session.writer import FORMAT_VERSION, McapSession, package_version
from . import config as C


def write_session_header(session: McapSession, cfg: C.NodeConfig, profiles: dict[str, Any]) -> None:
    """``config.yaml`` with the profile references replaced by their attachments, the profile CSVs,
    and the ``mkpyaw_session`` metadata record (docs/recording.md)."""
    raw = C.merge(cfg.resolved().raw, {})
    for key, prof in profiles.items():
        kind, side = key.split("_")
        safe = re.sub(r"[^A-Za-z0-9_.+-]", "_", str(getattr(prof, "name", cfg.profiles[key])))
        name = f"profiles/{side}_{kind}_{safe}.csv"
        session.attach(name, "text/csv", C.profile_to_csv(prof, kind, side).encode("utf-8"))
        raw["profiles"][key] = name
    raw["record_path"] = ""
    session.attach("config.yaml", "application/yaml", C.dump_yaml(raw).encode("utf-8"))
    session.metadata(SESSION_METADATA, {
        "format_version": FORMAT_VERSION, "package_version": package_version(),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "config_yaml_attachment": "config.yaml"})
    session.flush()


def recorded_topics(cfg: C.NodeConfig) -> dict[str, str]:
    """{topic: type} of a session: inputs, every output of the node, the poses of service requests, the
    vehicle topics (PoseArray in, VehicleContact out; when ``vehicle.pose_topic`` is set), /diagnostics.
    Names resolved (``NodeConfig.resolved``: relative ones in the root namespace)."""
    cfg = cfg.resolved()
    topics = {t: "geometry_msgs/msg/PoseStamped" for t in cfg.pose_topics}
    for tt in C.output_topics(cfg).values():
        topics[tt["contact"]] = "mkpyaw_interfaces/msg/WheelsetContact"
        topics[tt["service_pose"]] = "geometry_msgs/msg/PoseStamped"
        if cfg.raw["publish"]["wrench"]:
            topics[tt["wrench_left"]] = "geometry_msgs/msg/WrenchStamped"
            topics[tt["wrench_right"]] = "geometry_msgs/msg/WrenchStamped"
        if cfg.raw["publish"]["markers"]:
            topics[tt["markers"]] = "visualization_msgs/msg/MarkerArray"
    vt = C.vehicle_topics(cfg)
    if vt is not None:
        topics[vt["poses"]] = "geometry_msgs/msg/PoseArray"
        topics[vt["contact"]] = "mkpyaw_interfaces/msg/VehicleContact"
    topics["/diagnostics"] = "diagnostic_msgs/msg/DiagnosticArray"
    return topics
