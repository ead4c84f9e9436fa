"""The profiles shipped in config/profiles: where they are, their index, their loaders.

``index.json`` names, per file stem, the kind, the file, the declared conventions of the FILE
(arguments of ``read_wheel`` / ``read_rail``), the representation ``fit`` where it is not the point-data
default ``"smooth"`` (``"interpolate"``: exact samples of a design definition), source and licence
(config/profiles/README.md).
``registry`` registers every entry under its stem (docs/profiles.md).
"""
from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import cast

from .rail import RailProfile
from .readers import read_rail, read_wheel
from .wheel import WheelProfile

__all__ = ["profile_dir", "shipped_factories", "shipped_index"]


def profile_dir() -> Path:
    """The folder with the shipped profiles (config/profiles of the source tree, or the installed
    share/mkpyaw_ros/config/profiles; override with $MKPYAW_PROFILE_DIR)."""
    cands = []
    if os.environ.get("MKPYAW_PROFILE_DIR"):
        cands.append(Path(os.environ["MKPYAW_PROFILE_DIR"]))
    repo = Path(__file__).resolve().parents[2] / "config" / "profiles"
    cands.append(repo)
    cands.append(Path(sys.prefix) / "share" / "mkpyaw_ros" / "config" / "profiles")
    for pre in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if pre:
            cands.append(Path(pre) / "share" / "mkpyaw_ros" / "config" / "profiles")
    for c in cands:
        if (c / "index.json").is_file():
            return c
    return cands[0] if os.environ.get("MKPYAW_PROFILE_DIR") else repo


def shipped_index() -> dict:
    """The index of shipped profiles: {stem: {"kind", "file", "conventions", "source", "licence"[, "fit"]}}."""
    idx = profile_dir() / "index.json"
    if not idx.is_file():
        return {}
    with open(idx, encoding="utf-8") as fh:
        return json.load(fh)["profiles"]


def shipped_factories() -> tuple[dict[str, Callable[[], WheelProfile]], dict[str, Callable[[], RailProfile]]]:
    """Zero-argument loaders of every shipped profile, by stem: (wheels, rails).

    Returns
    -------
    wheels, rails : dict
        ``{stem: factory}``; each factory reads its file with the conventions of ``index.json`` and
        a provenance naming source, licence and file.
    """
    base = profile_dir()
    wheels: dict[str, Callable[[], WheelProfile]] = {}
    rails: dict[str, Callable[[], RailProfile]] = {}
    for stem, ent in shipped_index().items():
        path = str(base / ent["file"])
        conv = dict(ent.get("conventions", {}))
        if conv.get("lateral_range_mm") is not None:
            conv["lateral_range_mm"] = tuple(conv["lateral_range_mm"])
        if "fit" in ent:  # the representation: "interpolate" for exact samples of a design definition
            conv["fit"] = ent["fit"]
        prov = (f"{ent.get('source', '')} ({ent.get('licence', 'licence unknown')}); "
                f"shipped as config/profiles/{ent['file']}")
        if ent["kind"] == "wheel":
            wheels[stem] = cast(Callable[[], WheelProfile],
                                lambda p=path, c=conv, n=stem, pr=prov: read_wheel(p, name=n, provenance=pr, **c))
        elif ent["kind"] == "rail":
            rails[stem] = cast(Callable[[], RailProfile],
                               lambda p=path, c=conv, n=stem, pr=prov: read_rail(p, name=n, provenance=pr, **c))
    return wheels, rails
