"""Contact-node configuration: schema, validation, flattening to ROS parameters; no rclpy import.

The YAML schema is that of config/contact_node.yaml (docs/ros.md, "Parameters"); every value is SI at
this boundary (m, N, Pa, rad) and converted to the core's mm / N / MPa here.  A configuration is a
nested dict; ROS parameters are its flattened form with dotted names (``profiles.wheel_left``).
``NodeConfig.from_dict`` validates and raises ``ConfigError`` with a reason that the node's parameter
callback hands back to the caller.  The same module rebuilds the computation from a recording's
``config.yaml`` attachment (``build_engine``), so a recording alone reproduces every case.
"""
from __future__ import annotations

import copy
import io
import math
import os
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional

import numpy as np
import yaml

from ..contact import MODELS
from ..errors import MkpyawError
from .convert import PoseLimits

#: the fast models the node may run (KVM is the offline reference: docs/batch.md)
MODEL_NAMES = tuple(m for m in MODELS if m != "kvm")
MODES = ("penetration", "fixed_approach", "wheel_load")
#: the node's geometry paths (docs/ros.md, "Geometry: table or direct")
GEOMETRIES = ("table", "direct")
RELIABILITY = ("reliable", "best_effort")
DURABILITY = ("volatile", "transient_local")
HISTORY = ("keep_last", "keep_all")
PROFILE_KEYS = ("wheel_left", "wheel_right", "rail_left", "rail_right")

#: Default configuration (the content of config/contact_node.yaml).
DEFAULTS: dict[str, Any] = {
    "wheelsets": {"ids": ["ws1"], "pose_topics": []},   # [] -> mkpyaw/<id>/pose (relative: follows __ns)
    "vehicle": {"pose_topic": "mkpyaw/vehicle/poses"},  # PoseArray of every wheelset per step; "" = off
    "output_namespace": "mkpyaw",    # relative: resolved in the node's namespace
    "frame_id": "track",
    "model": "mkp-yaw-3d",
    "geometry": "table",             # table: contact table + hot path, the general path for the poses it does not
    #                                  serve; direct: ContactGeometry + contact.solve_wheel for every pose
    #                                  (docs/ros.md "Geometry: table or direct", why table is the default)
    "table": {"cache_dir": ""},      # contact-table cache ("": $MKPYAW_CACHE_DIR or ~/.cache/mkpyaw_ros/tables)
    "mode": "penetration",
    "fixed_approach": 1.0e-4,        # m, mode fixed_approach (both wheels)
    "wheel_load": 80.0e3,            # N, vertical load per wheel, mode wheel_load
    "profiles": {"wheel_left": "S1002", "wheel_right": "S1002", "rail_left": "60E1", "rail_right": "60E1"},
    "track": {},                     # TrackSetup fields in SI (see docs/ros.md); {} = library defaults
    "wheelset": {},                  # WheelsetSetup fields in SI; {} = library defaults
    "material": {"shear_modulus": 82.0e9, "poisson_ratio": 0.28},   # Pa, -, wheel and rail alike
    "discretisation": {},            # model options (see docs/ros.md); {} = model defaults
    "limits": {"lateral": 0.03, "vertical": 0.02, "yaw": 0.2, "roll": 0.05, "quaternion_tolerance": 1.0e-6,
               "approach": 3.0e-4},  # m, per wheel, mode penetration: beyond -> OUT_OF_RANGE
    "time": {"backward_jump": 0.5},  # s: a stamp older than the last by more than this resets the ordering
    "qos": {"reliability": "reliable", "durability": "volatile", "history": "keep_last", "depth": 1000},
    "publish": {"wrench": True, "markers": False, "markers_period": 0.0, "diagnostics_period": 1.0},
    "workers": 1,                    # node processes the wheelsets are split over (start-up only)
    "record_path": "",
    "record_mode": "process",        # process: a child `mkpyaw record` (own core); thread: inside the node
    "record_nice": 0,                # the child recorder's niceness above the node's (0-19)
    "realtime": {"priority": 0, "cpu_affinity": [], "required": False},  # SCHED_FIFO / CPUs of the node process
}

#: Parameters that only take effect at start-up (topics, QoS): a runtime change is rejected.
STARTUP_ONLY = ("geometry", "table.cache_dir", "wheelsets.ids", "wheelsets.pose_topics", "vehicle.pose_topic",
                "output_namespace",
                "qos.reliability", "qos.durability", "qos.history", "qos.depth", "publish.wrench", "publish.markers",
                "record_path", "record_mode", "record_nice", "workers",
                "realtime.priority", "realtime.cpu_affinity", "realtime.required")


#: Numeric parameters: (description, lower bound, upper bound, lower bound excluded).  The one source
#: of the validation in ``NodeConfig.from_dict`` and of the ranges in the node's parameter descriptors.
NUMERIC: dict[str, tuple[str, float, float, bool]] = {
    "fixed_approach": ("m, approach of both wheels in mode fixed_approach", 0.0, 0.01, True),
    "wheel_load": ("N, vertical load per wheel in mode wheel_load (approach solved for)", 0.0, 1.0e6, True),
    "limits.lateral": ("m, |y| of an input pose beyond which it is OUT_OF_RANGE", 0.0, 1.0, True),
    "limits.vertical": ("m, |z| of an input pose beyond which it is OUT_OF_RANGE", 0.0, 1.0, True),
    "limits.yaw": ("rad, |yaw| of an input pose beyond which it is OUT_OF_RANGE", 0.0, 1.5, True),
    "limits.roll": ("rad, |roll| of an input pose beyond which it is OUT_OF_RANGE", 0.0, 1.5, True),
    "limits.quaternion_tolerance": ("allowed | |q| - 1 | of an input quaternion (never renormalised)", 0.0, 0.1, True),
    "limits.approach": ("m, largest approach per wheel in mode penetration; beyond: OUT_OF_RANGE with the value "
                        "(default 0.3 mm: 0.67 MN and 1.6 GPa on the S1002/60E1 tread, docs/ros.md)", 0.0, 0.01, True),
    "time.backward_jump": ("s, a stamp older than the wheelset's last accepted one by more than this is a time "
                           "jump (ordering reset, warning); by less, an out-of-order pose (INVALID_INPUT)",
                           0.0, 1.0e6, False),
    "material.shear_modulus": ("Pa, shear modulus of wheel and rail", 1.0e9, 1.0e12, False),
    "material.poisson_ratio": ("Poisson's ratio of wheel and rail", -0.99, 0.499, False),
    "publish.diagnostics_period": ("s, period of /diagnostics", 0.01, 3600.0, False),
    "publish.markers_period": ("s, at most one MarkerArray per wheelset per period (0: one per pose)",
                               0.0, 3600.0, False),
    "track.gauge_m": ("m, track gauge (plausible range; the nominal-pose check tests the combination)",
                      0.3, 3.0, False),
    "wheelset.nominal_radius_m": ("m, taping-line radius (railway wheels: 0.15-0.65 m)", 0.1, 1.5, False),
    "wheelset.radius_left_m": ("m, left taping-line radius (railway wheels: 0.15-0.65 m)", 0.1, 1.5, False),
    "wheelset.radius_right_m": ("m, right taping-line radius (railway wheels: 0.15-0.65 m)", 0.1, 1.5, False),
    "wheelset.back_to_back_m": ("m, back-to-back distance of the wheels", 0.3, 3.0, False),
    "qos.depth": ("keep-last depth of inputs and outputs (start-up only)", 1, 100000, False),
    "workers": ("node processes the wheelsets are split over (start-up only)", 1, 64, False),
    "record_nice": ("niceness the child recorder (record_mode process) runs at above the node's: under CPU "
                    "contention the node goes first, the recorder's queues take up the lag (start-up only)",
                    0, 19, False),
    "realtime.priority": ("SCHED_FIFO priority of every thread of the node process (1-99; 0 = the default "
                          "scheduling); needs CAP_SYS_NICE or an rtprio limit (start-up only)", 0, 99, False),
}

#: Descriptions of the other parameters (docs/ros.md, "Parameters").
DESCRIPTIONS: dict[str, str] = {
    "wheelsets.ids": "wheelset names: one pose input and one set of outputs each (start-up only)",
    "wheelsets.pose_topics": "PoseStamped input per wheelset; [] = mkpyaw/<id>/pose, relative to the node namespace",
    "vehicle.pose_topic": "geometry_msgs/PoseArray input, one pose per wheelset in wheelsets.ids order, answered "
                          "by ONE VehicleContact on <ns>/vehicle/contact; \"\" = off; relative to the node "
                          "namespace (start-up only)",
    "output_namespace": "outputs <ns>/<id>/contact, .../wrench/{left,right}; relative = in the node namespace",
    "frame_id": "expected frame_id of the input poses (REP 103 track frame); others: warning + diagnostics",
    "model": "contact model: " + " | ".join(MODEL_NAMES),
    "mode": "how the approach is obtained: " + " | ".join(MODES),
    "geometry": "table (contact table + one-call hot path; poses it does not serve: the general path) | direct "
                "(ContactGeometry + contact.solve_wheel for every pose) (start-up only)",
    "table.cache_dir": "directory of the contact-table cache; \"\" = $MKPYAW_CACHE_DIR, else "
                       "$XDG_CACHE_HOME/mkpyaw_ros/tables or ~/.cache/mkpyaw_ros/tables (start-up only)",
    "qos.reliability": "reliable | best_effort (start-up only)",
    "qos.durability": "volatile | transient_local (start-up only)",
    "qos.history": "keep_last (qos.depth) | keep_all (no input is dropped by the queue) (start-up only)",
    "publish.wrench": "WrenchStamped per wheel (start-up only)",
    "publish.markers": "MarkerArray of the patches (start-up only)",
    "record_path": "non-empty: record the session to this MCAP file (start-up only)",
    "record_mode": "process | thread (start-up only)",
    "realtime.cpu_affinity": "CPU indices every thread of the node process runs on; [] = the CPUs it was "
                             "started with (start-up only)",
    "realtime.required": "true: refuse to start when realtime.priority / realtime.cpu_affinity cannot be applied; "
                         "false: log a warning and run with the default scheduling (start-up only)",
}


class ConfigError(MkpyawError, ValueError):
    """An invalid configuration value; the message says which parameter and why."""


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict -> {"a.b": value} (lists are leaves)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Inverse of ``flatten``."""
    out: dict[str, Any] = {}
    for name, v in flat.items():
        parts = name.split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = v
    return out


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Deep merge (``over`` wins)."""
    out = copy.deepcopy(dict(base))
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 / ROS floats such as ``8.2e10`` (PyYAML wants ``8.2e+10``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


class _Dumper(yaml.SafeDumper):
    """SafeDumper that quotes every string the ROS parameter parser would read as a number (``"60E1"``)."""


_Dumper.add_implicit_resolver(
    "tag:yaml.org,2002:float", _Loader.yaml_implicit_resolvers["1"][-1][1], list("-+0123456789."))


def dump_yaml(data: Any) -> str:
    """YAML text that ``parse_yaml`` and ROS read back unchanged."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False)


def parse_yaml(text: str) -> Any:
    """YAML text -> Python (floats as ROS reads them)."""
    return yaml.load(text, Loader=_Loader)


def load_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A configuration file: the plain schema, or a ROS params file (``<node>: ros__parameters: ...``)."""
    with open(path, encoding="utf-8") as fh:
        data = parse_yaml(fh.read()) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: not a YAML mapping")
    return unwrap_ros_params(data)


def unwrap_ros_params(data: dict[str, Any]) -> dict[str, Any]:
    """Strip a ``<node name>: {ros__parameters: {...}}`` wrapper if present (``/**`` included)."""
    if len(data) == 1:
        (only,) = data.values()
        if isinstance(only, dict) and "ros__parameters" in only:
            return dict(only["ros__parameters"])
    return data


def default_config_path() -> str:
    """config/contact_node.yaml of the source tree, or share/mkpyaw_ros/config of an install."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(here, "..", "..", "config", "contact_node.yaml")]
    try:
        from ament_index_python.packages import get_package_share_directory  # type: ignore

        candidates.append(os.path.join(get_package_share_directory("mkpyaw_ros"), "config", "contact_node.yaml"))
    except (ImportError, LookupError, OSError):  # no ament index (or AMENT_PREFIX_PATH unset), or mkpyaw_ros
        # not installed in it: the source tree only
        pass
    for c in candidates:
        if os.path.exists(c):
            return os.path.normpath(c)
    return ""


def _num(flat: Mapping[str, Any], name: str, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False) -> float:
    v = flat[name]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"{name} must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ConfigError(f"{name} must be finite, got {v}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ConfigError(f"{name} must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
    if hi is not None and v > hi:
        raise ConfigError(f"{name} must be <= {hi:g}, got {v:g}")
    return v


def _checked(flat: Mapping[str, Any], name: str) -> float:
    """A numeric parameter checked against its range in ``NUMERIC``."""
    _, lo, hi, lo_open = NUMERIC[name]
    return _num(flat, name, lo, hi, lo_open=lo_open)


def _choice(flat: Mapping[str, Any], name: str, choices: tuple[str, ...]) -> str:
    v = flat[name]
    if not isinstance(v, str) or v not in choices:
        raise ConfigError(f"{name} must be one of {', '.join(choices)}; got {v!r}")
    return v


@dataclass
class NodeConfig:
    """A validated configuration (``raw`` = the nested SI dict it came from)."""

    raw: dict[str, Any]
    wheelset_ids: list[str]
    pose_topics: list[str]
    vehicle_pose_topic: str   # the PoseArray input of the vehicle step ("" = off; docs/ros.md "Vehicle topics")
    model: str
    mode: str
    fixed_approach_mm: float
    wheel_load_N: float
    limits: PoseLimits
    profiles: dict[str, str]
    max_approach_mm: float
    track_kwargs_mm: dict[str, Any] = field(default_factory=dict)
    wheelset_kwargs_mm: dict[str, Any] = field(default_factory=dict)
    model_options: dict[str, Any] = field(default_factory=dict)
    shear_modulus_GPa: float = 82.0
    poisson_ratio: float = 0.28

    @classmethod
    def from_dict(cls, cfg: Mapping[str, Any]) -> "NodeConfig":
        """Validate a (possibly partial) nested configuration merged over ``DEFAULTS``."""
        raw = merge(DEFAULTS, cfg)
        unknown = sorted(set(flatten(cfg)) - set(flatten(DEFAULTS))
                         - {k for k in flatten(cfg) if k.split(".")[0] in ("track", "wheelset", "discretisation")})
        if unknown:
            raise ConfigError(f"unknown parameter(s): {', '.join(unknown)}")
        flat = flatten(raw)
        ids = flat["wheelsets.ids"]
        topics = flat["wheelsets.pose_topics"]
        if not isinstance(ids, (list, tuple)) or not ids or not all(isinstance(i, str) and i for i in ids):
            raise ConfigError(f"wheelsets.ids must be a non-empty list of names, got {ids!r}")
        if len(set(ids)) != len(ids):
            raise ConfigError(f"wheelsets.ids has duplicates: {ids!r}")
        for i in ids:
            if not all(c.isalnum() or c == "_" for c in i) or i[0].isdigit():
                raise ConfigError(f"wheelset id {i!r} must be a valid ROS name token (letters, digits, _)")
        if not isinstance(topics, (list, tuple)) or (topics and len(topics) != len(ids)) \
                or not all(isinstance(t, str) for t in topics):
            raise ConfigError(f"wheelsets.pose_topics must be a list of {len(ids)} topic names (or empty), "
                              f"got {topics!r}")
        topics = [t if t else f"mkpyaw/{i}/pose" for i, t in zip(ids, topics or [""] * len(ids))]
        if len(set(topics)) != len(topics):
            raise ConfigError(f"wheelsets.pose_topics has duplicates: {topics!r}")
        vehicle = flat["vehicle.pose_topic"]
        if not isinstance(vehicle, str):
            raise ConfigError(f"vehicle.pose_topic must be a topic name (\"\" = off), got {vehicle!r}")
        if not isinstance(flat["output_namespace"], str):
            raise ConfigError("frame_id and output_namespace must be strings")
        if vehicle:
            _check_vehicle(ids, topics, vehicle, flat["output_namespace"])
        model = _choice(flat, "model", MODEL_NAMES)
        mode = _choice(flat, "mode", MODES)
        _choice(flat, "geometry", GEOMETRIES)
        if not isinstance(flat["table.cache_dir"], str):
            raise ConfigError(f"table.cache_dir must be a directory path (\"\" = the user's cache), "
                              f"got {flat['table.cache_dir']!r}")
        approach = _checked(flat, "fixed_approach")
        load = _checked(flat, "wheel_load")
        limits = PoseLimits(lateral_m=_checked(flat, "limits.lateral"),
                            vertical_m=_checked(flat, "limits.vertical"),
                            yaw_rad=_checked(flat, "limits.yaw"),
                            roll_rad=_checked(flat, "limits.roll"),
                            quaternion_tolerance=_checked(flat, "limits.quaternion_tolerance"))
        max_approach = _checked(flat, "limits.approach")
        _checked(flat, "time.backward_jump")
        profiles = {}
        for k in PROFILE_KEYS:
            v = flat[f"profiles.{k}"]
            if not isinstance(v, str) or not v.strip():
                raise ConfigError(f"profiles.{k} must be a built-in profile name or a file path, got {v!r}")
            profiles[k] = v
        G = _checked(flat, "material.shear_modulus")
        nu = _checked(flat, "material.poisson_ratio")
        _choice(flat, "qos.reliability", RELIABILITY)
        _choice(flat, "qos.durability", DURABILITY)
        _choice(flat, "qos.history", HISTORY)
        for name in ("qos.depth", "workers", "record_nice", "realtime.priority"):
            v = flat[name]
            lo, hi = NUMERIC[name][1:3]
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ConfigError(f"{name} must be an integer in [{lo}, {hi}], got {v!r}")
        for name in ("track.gauge_m", "wheelset.nominal_radius_m", "wheelset.radius_left_m", "wheelset.radius_right_m",
                     "wheelset.back_to_back_m"):
            if name in flat:
                _checked(flat, name)
        _checked(flat, "publish.diagnostics_period")
        _checked(flat, "publish.markers_period")
        cpus = flat["realtime.cpu_affinity"]
        if not isinstance(cpus, (list, tuple)) or not all(isinstance(c, int) and not isinstance(c, bool) and c >= 0
                                                          for c in cpus):
            raise ConfigError(f"realtime.cpu_affinity must be a list of CPU indices (integers >= 0; [] = every "
                              f"CPU the node was started with), got {cpus!r}")
        for b in ("publish.wrench", "publish.markers", "realtime.required"):
            if not isinstance(flat[b], bool):
                raise ConfigError(f"{b} must be true or false, got {flat[b]!r}")
        _choice(flat, "record_mode", ("process", "thread"))
        if not isinstance(flat["record_path"], str):
            raise ConfigError(f"record_path must be a string, got {flat['record_path']!r}")
        if not isinstance(flat["frame_id"], str) or not isinstance(flat["output_namespace"], str):
            raise ConfigError("frame_id and output_namespace must be strings")
        return cls(raw=raw, wheelset_ids=list(ids), pose_topics=topics, vehicle_pose_topic=vehicle, model=model,
                   mode=mode, fixed_approach_mm=approach * 1000.0, wheel_load_N=load, limits=limits, profiles=profiles,
                   max_approach_mm=max_approach * 1000.0,
                   track_kwargs_mm=_si_to_mm(raw.get("track", {}), "track"),
                   wheelset_kwargs_mm=_si_to_mm(raw.get("wheelset", {}), "wheelset"),
                   model_options=_si_to_mm(raw.get("discretisation", {}), "discretisation"),
                   shear_modulus_GPa=G / 1.0e9, poisson_ratio=nu)

    def resolved(self, resolve: Optional[Callable[[str], str]] = None) -> "NodeConfig":
        """This configuration with absolute topic names (pose topics, output namespace).

        Parameters
        ----------
        resolve : the node's ``resolve_topic_name`` (namespace, remappings); None: a relative name is
            taken in the root namespace (``rooted``), as a recorder without the node's namespace sees it.

        Returns
        -------
        NodeConfig
            ``self`` when the names are absolute already.
        """
        fn = resolve or rooted
        ns = fn(self.raw["output_namespace"].rstrip("/") or "/")
        topics = [fn(t) for t in self.pose_topics]
        vehicle = fn(self.vehicle_pose_topic) if self.vehicle_pose_topic else ""
        if ns == self.raw["output_namespace"] and topics == self.raw["wheelsets"]["pose_topics"] \
                and vehicle == self.raw["vehicle"]["pose_topic"]:
            return self
        return NodeConfig.from_dict(merge(self.raw, {"output_namespace": ns, "wheelsets": {"pose_topics": topics},
                                                     "vehicle": {"pose_topic": vehicle}}))

    def to_yaml(self) -> str:
        """The configuration as YAML, topic names resolved (``resolved()``: what a recording's readers
        match channels with)."""
        return dump_yaml(self.resolved().raw)


def rooted(name: str) -> str:
    """A topic name in the root namespace: ``/`` + a relative name, an absolute one unchanged."""
    return name if name.startswith("/") else "/" + name


def _si_to_mm(section: Mapping[str, Any], where: str) -> dict[str, Any]:
    """SI keyword section -> core keyword arguments.

    Naming rule (docs/ros.md): a key ending in ``_m`` is a length in m and becomes ``<stem>_mm`` (x1000);
    keys ending in ``_rad``, ``_N`` or without a unit suffix are passed unchanged.
    """
    out: dict[str, Any] = {}
    for k, v in section.items():
        if isinstance(v, Mapping):
            raise ConfigError(f"{where}.{k}: nested sections are not supported")
        if k.endswith("_m"):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise ConfigError(f"{where}.{k} must be a finite length in m, got {v!r}")
            out[k[:-2] + "_mm"] = float(v) * 1000.0
        elif k.endswith("_mm"):
            raise ConfigError(f"{where}.{k}: ROS parameters are SI; use {k[:-3]}_m (metres)")
        else:
            out[k] = v
    return out


# --------------------------------------------------------------------------------------------------
# Profiles and the computation (shared by the node and by offline recomputation of a recording)

def load_profiles(cfg: NodeConfig, attachments: Optional[Mapping[str, bytes]] = None) -> dict[str, Any]:
    """The four profiles of a configuration; a reference to an attachment (``profiles/...csv``) is read
    from ``attachments`` (a recording), anything else through profiles.load_wheel / load_rail."""
    from ..profiles import core as P

    out: dict[str, Any] = {}
    for key, spec in cfg.profiles.items():
        kind, side = key.split("_")
        if attachments is not None and spec in attachments:
            out[key] = profile_from_csv(attachments[spec].decode("utf-8"), kind, spec)
        else:
            out[key] = P.load_wheel(spec) if kind == "wheel" else P.load_rail(spec)
    return out


def profile_to_csv(profile: Any, kind: str, side: str) -> str:
    """Exact samples of a profile as CSV (docs/recording.md): wheel ``s_mm,dr_mm``; rail ``y_mm,z_mm_down``."""
    buf = io.StringIO()
    buf.write(f"# mkpyaw_ros {kind} profile, {side} side: {profile.name}\n")
    buf.write(f"# provenance: {getattr(profile, 'provenance', '') or 'n/a'}\n")
    buf.write(f"# synthetic: {str(bool(getattr(profile, 'synthetic', False))).lower()}\n")
    if kind == "wheel":
        buf.write("# units: mm; s from the taping line, + toward the field side; dr = radius increase, "
                  "+ toward the flange tip\n")
        buf.write("s_mm,dr_mm\n")
        x, v = np.asarray(profile.s_mm), np.asarray(profile.dr_mm)
    else:
        buf.write(f"# units: mm; right-rail axes, y + toward the field side, z down, origin top of head; "
                  f"inclination_rad: {float(getattr(profile, 'inclination_rad', 0.0))!r}\n")
        buf.write("y_mm,z_mm_down\n")
        x, v = np.asarray(profile.y_mm), np.asarray(profile.z_mm)
    for a, b in zip(x, v):
        buf.write(f"{float(a)!r},{float(b)!r}\n")
    return buf.getvalue()


def profile_from_csv(text: str, kind: str, name: str) -> Any:
    """Inverse of ``profile_to_csv`` (exact: values are written with repr)."""
    from ..profiles import core as P

    meta: dict[str, str] = {}
    rows: list[tuple[float, float]] = []
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            if ":" in s:
                k, _, v = s[1:].partition(":")
                meta.setdefault(k.strip(), v.strip())
            continue
        if s[0].isalpha():
            continue  # column header
        a, b = s.split(",")[:2]
        rows.append((float(a), float(b)))
    arr = np.array(rows, dtype=float)
    synthetic = meta.get("synthetic", "false") == "true"
    prov = meta.get("provenance", "")
    pname = text.splitlines()[0].split(": ", 1)[-1] if text else name
    if kind == "wheel":
        return P.WheelProfile(arr[:, 0], arr[:, 1], pname, provenance=prov, synthetic=synthetic)
    incl = 0.0
    units = meta.get("units", "")
    if "inclination_rad:" in text:
        incl = float(text.split("inclination_rad:")[1].split("\n")[0].strip())
    del units
    return P.RailProfile(arr[:, 0], arr[:, 1], pname, inclination_rad=incl, provenance=prov, synthetic=synthetic)


#: the wheelset id that cannot be used while the vehicle topics are on (``<ns>/vehicle/contact`` is theirs)
VEHICLE = "vehicle"
#: how the messages of a PoseArray rejected as a whole begin (wrong pose count, undecodable; every
#: wheelset INVALID_INPUT): the node writes them, the KVM replay skips such elements (no pose answered)
VEHICLE_REJECTED = ("PoseArray with ", "malformed PoseArray: ")


def _output_names(ns: str, wid: str) -> dict[str, str]:
    return {"contact": f"{ns}/{wid}/contact", "wrench_left": f"{ns}/{wid}/wrench/left",
            "wrench_right": f"{ns}/{wid}/wrench/right", "markers": f"{ns}/{wid}/markers",
            "service_pose": f"{ns}/{wid}/service_pose"}


def _check_vehicle(ids: list[str], pose_topics: list[str], vehicle: str, namespace: str) -> None:
    """The vehicle topics clash with nothing: no wheelset named ``vehicle`` (its outputs would be the
    vehicle's), the PoseArray topic is none of the wheelset inputs or outputs (ConfigError)."""
    if VEHICLE in ids:
        raise ConfigError(f"wheelset id {VEHICLE!r} is reserved for the vehicle topics (<ns>/vehicle/contact) "
                          "while vehicle.pose_topic is set; rename the wheelset or set vehicle.pose_topic to \"\"")
    ns = namespace.rstrip("/")
    taken = {t.lstrip("/"): "the pose topic of a wheelset" for t in pose_topics}
    for i in ids:
        taken.update({t.lstrip("/"): f"an output of wheelset {i}" for t in _output_names(ns, i).values()})
    taken[vehicle_contact_topic(ns).lstrip("/")] = "the vehicle contact output"
    what = taken.get(vehicle.lstrip("/"))
    if what:
        raise ConfigError(f"vehicle.pose_topic {vehicle!r} is {what}; give the PoseArray its own topic")


def vehicle_contact_topic(namespace: str) -> str:
    """The VehicleContact output ``<output_namespace>/vehicle/contact``."""
    return f"{namespace.rstrip('/')}/{VEHICLE}/contact"


def vehicle_topics(cfg: NodeConfig) -> Optional[dict[str, str]]:
    """{"poses": the PoseArray input, "contact": the VehicleContact output}, or None (``vehicle.pose_topic``
    "": off)."""
    if not cfg.vehicle_pose_topic:
        return None
    return {"poses": cfg.vehicle_pose_topic, "contact": vehicle_contact_topic(cfg.raw["output_namespace"])}


def output_topics(cfg: NodeConfig) -> dict[str, dict[str, str]]:
    """{wheelset id: {"contact", "wrench_left", "wrench_right", "markers", "service_pose": topic}}
    (``service_pose``: the poses of ``~/compute_contact`` requests, published so that they are recorded)."""
    ns = cfg.raw["output_namespace"].rstrip("/")
    return {i: _output_names(ns, i) for i in cfg.wheelset_ids}
