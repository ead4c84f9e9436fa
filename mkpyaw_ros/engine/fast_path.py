"""The node's table path (parameter ``geometry: table``, docs/ros.md "Geometry: table or direct",
docs/table.md "Node integration"): a ``ContactEngine``'s set-up served by the contact table
(``geometry.table``) and the lean hot path (``models.hot_path.HotPath``) instead of
``ContactEngine.compute`` + ``session.cdr``.  No rclpy.

``FastPath.for_engine(engine, cache_dir)`` gives ``(FastPath, "")`` or ``(None, reason)`` when the
configuration asks for the direct geometry or the hot path does not run it (a model other than
mkp-yaw-3d / mkp-yaw / mkp, mode wheel_load, an option the hot path refuses).  Per pose, ``encode``
returns the WheelsetContact wire bytes, or None for a pose the hot path does not serve (two contact
regions for mkp-yaw-3d, flange climbing, outside the table, ...; ``models.hot_path`` FALLBACK) or whose
approach reaches ``limits.approach`` (mode penetration: the general path answers OUT_OF_RANGE with its
message).  After a served pose, ``wheels`` are the two wheels as reused ``TableWheel`` views (status,
message, force, torque; patches on demand for the markers).
"""
from __future__ import annotations

import os
from time import perf_counter
from typing import Any, Optional

import numpy as np

from ..models.hot_path import MESSAGES, N_PATCH, N_WHEEL, W_APPROACH, W_MSG, W_N, W_NP, W_PMAX, W_STATUS
from ..models.hot_vehicle import BATCH_CLOCK, VehicleBatch
from .convert import PatchSI, PaperPose, wheel_wrench

#: models the hot path runs (``models.hot_path.HotPath``)
TABLE_MODELS = ("mkp-yaw-3d", "mkp-yaw", "mkp")
_MESSAGES = tuple(m.decode() for m in MESSAGES)
#: a served pose whose approach is within this relative margin of ``limits.approach`` goes to the
#: general path, so that the limit is decided by one rule (``ContactEngine.compute``)
_LIMIT_MARGIN = 1e-6
_NO_LIMIT = float("inf")     # the approach limit of the modes with a prescribed approach
#: bytes a WheelsetContact may take after its header on the hot path (``models.hot_path.HotPath``'s buffer)
MAX_ELEMENT = 4096


def table_reason(cfg: Any) -> str:
    """Why the table path does not serve a configuration ("" when it does).

    Parameters
    ----------
    cfg : ``engine.config.NodeConfig``.

    Returns
    -------
    str
        "" or the reason, e.g. ``"model kp: the table path runs mkp-yaw-3d, mkp-yaw, mkp"``.
    """
    if cfg.raw["geometry"] != "table":
        return "geometry: direct"
    if cfg.model not in TABLE_MODELS:
        return f"model {cfg.model}: the table path runs {', '.join(TABLE_MODELS)}"
    if cfg.mode == "wheel_load":
        return "mode wheel_load: the table path runs modes penetration and fixed_approach"
    return ""


def cache_dir(cfg: Any) -> Optional[str]:
    """The table cache directory of a configuration (``table.cache_dir``; "" -> None = the user's cache,
    ``geometry.table.default_cache_dir``), ``~`` expanded."""
    d = cfg.raw["table"]["cache_dir"]
    return os.path.expanduser(d) if d else None


class TableWheel:
    """One wheel of the last served pose, read from ``HotPath.result`` (reused, not reallocated): the
    fields of ``convert.WheelSI`` the node reads per pose (``side``, ``status``, ``message``, ``force_N``,
    ``torque_Nm``).  The message, and the wrench (``convert.wheel_wrench``), are read when first asked for after
    ``update`` (the wrench outputs: not at all with ``publish.wrench`` off); ``patches`` (``PatchSI``)
    are built on demand (markers only)."""

    __slots__ = ("side", "status", "_res", "_wrench")

    def __init__(self, side: str, res: Any) -> None:
        self.side = side
        self._res = res
        self.status = 0
        self._wrench: Optional[tuple[tuple[float, float, float], tuple[float, float, float]]] = None

    def update(self) -> None:
        """Read the status of ``_res`` (the one field the node reads of every wheel); forget the wrench.
        The message and the patches are read from ``_res`` when asked for."""
        self.status = int(self._res.item(W_STATUS))
        self._wrench = None

    @property
    def message(self) -> str:
        """The wheel's status message (``models.hot_path.MESSAGES``)."""
        return _MESSAGES[int(self._res.item(W_MSG))]

    def _wrench_of(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(force N, torque N m) of the patches (``convert.wheel_wrench``, as the general path), cached."""
        w = self._wrench
        if w is None:
            n = int(self._res.item(W_NP)) * N_PATCH
            v = self._res[N_WHEEL:N_WHEEL + n].tolist()
            w = self._wrench = wheel_wrench([((v[b], v[b + 1], v[b + 2]), (v[b + 10], v[b + 11], v[b + 12]))
                                             for b in range(0, n, N_PATCH)])
        return w

    @property
    def force_N(self) -> tuple[float, float, float]:
        """Resultant of the patch forces, N (REP 103 track frame)."""
        return self._wrench_of()[0]

    @property
    def torque_Nm(self) -> tuple[float, float, float]:
        """Moment of the patch forces about the track frame's origin, N m."""
        return self._wrench_of()[1]

    @property
    def approach_m(self) -> float:
        return float(self._res[W_APPROACH])

    @property
    def normal_force_N(self) -> float:
        return float(self._res[W_N])

    @property
    def max_pressure_Pa(self) -> float:
        return float(self._res[W_PMAX])

    @property
    def patches(self) -> list[PatchSI]:
        """The patches in ``PatchSI`` form (the hot path's N_PATCH layout: the 14 ContactPatch fields)."""
        r = self._res
        out = []
        for p in range(int(r[W_NP])):
            v = [float(x) for x in r[N_WHEEL + p * N_PATCH:N_WHEEL + p * N_PATCH + 14]]
            out.append(PatchSI(contact_point_m=(v[0], v[1], v[2]), contact_angle_rad=v[3], rolling_radius_m=v[4],
                               lateral_extent_m=v[5], half_length_max_m=v[6], area_m2=v[7], max_pressure_Pa=v[8],
                               normal_force_N=v[9], force_N=(v[10], v[11], v[12]), on_flange=v[13] != 0.0))
        return out


class FastPath:
    """Contact table + hot path of one ``ContactEngine`` (its configuration ``engine.cfg``).

    Parameters
    ----------
    engine : ContactEngine
        Profiles, ``ContactGeometry`` and material of the set-up.
    cache_dir : str or None
        Table cache directory (None: ``geometry.table.default_cache_dir``).
    table : ContactTable or None
        A table of the same geometry to reuse (a runtime change of model or mode); None: from the cache
        (``geometry.table.cached_table``: loaded, or built and written).
    """

    def __init__(self, engine: Any, cache_dir: Optional[str] = None, table: Any = None) -> None:
        from ..geometry.table import TabulatedGeometry, cached_table, table_key
        from ..models.hot_path import HotPath
        from .contact_engine import model_options

        cfg = engine.cfg
        self.cfg = cfg
        if table is not None and table.geometry_key == table_key(engine.geometry, table.grid):
            self.how = "reused"
        else:
            table, self.how = cached_table(engine.geometry, cache_dir=cache_dir)
        self.table = table
        fixed = cfg.fixed_approach_mm if cfg.mode == "fixed_approach" else None
        limit_mm = cfg.max_approach_mm * (1.0 - _LIMIT_MARGIN) if cfg.mode == "penetration" else _NO_LIMIT
        self.hp = HotPath(TabulatedGeometry(engine.geometry, table), cfg.model, engine.material, fixed, cfg.mode,
                          max_approach_mm=limit_mm, **model_options(cfg.model, cfg.model_options))
        self.wheels = (TableWheel("left", self.hp.result["left"]), TableWheel("right", self.hp.result["right"]))
        self._batches: dict[tuple[bytes, ...], Any] = {}
        self._buf = np.zeros(0, np.uint8)          # ``encode``'s message buffer, grown when needed, reused
        self.batch((b"",))       # compiles / loads the vehicle loop now (VehicleBatch), not in a callback

    @classmethod
    def for_engine(cls, engine: Any, cache_dir: Optional[str] = None,
                   table: Any = None) -> tuple[Optional["FastPath"], str]:
        """The table path of ``engine`` and "", or ``(None, reason)`` (``table_reason``, or the hot path's
        refusal of an option value).  ``table``: a table held already, reused when the geometry is the same."""
        reason = table_reason(engine.cfg)
        if reason:
            return None, reason
        try:
            return cls(engine, cache_dir, table), ""
        except ValueError as exc:   # an option the hot path does not run (ModelOptionError is a ValueError)
            return None, f"the hot path does not run this configuration: {exc}"

    def encode(self, header: bytes, wheelset_id: bytes, seq: int, p: PaperPose,
               t0: Optional[float] = None) -> Optional[bytes]:
        """WheelsetContact bytes of a pose (mm, rad, paper frame), or None -> the general path.

        Parameters
        ----------
        header : encapsulation + Header bytes of the input pose.
        wheelset_id : ASCII bytes.
        seq : the wheelset's sequence number.
        p : the pose (``convert.pose_from_ros``).
        t0 : ``perf_counter()`` at the start of the callback: computation_time = perf_counter() - t0 at the
            end (None: from the call).

        Returns
        -------
        bytes or None
            None: FALLBACK of the hot path, or (mode penetration) a wheel's approach at or beyond
            ``limits.approach``.  After bytes, ``wheels`` hold the pose's two wheels.
        """
        need = len(header) + 4 + MAX_ELEMENT
        if self._buf.size < need:
            self._buf = np.zeros(need, np.uint8)
        end = self.encode_into(self._buf, 0, header, wheelset_id, seq, p, t0)
        if end is None:
            return None
        return memoryview(self._buf)[:end].tobytes()  # type: ignore[arg-type]  # a uint8 array is a buffer

    def batch(self, ids: tuple[bytes, ...]) -> Any:
        """The compiled loop over several wheelsets (``models.hot_vehicle.VehicleBatch``) for these ids, in
        element order (cached); None where its clock is not ``time.perf_counter``'s (``BATCH_CLOCK``): the
        caller then steps them one by one (``encode_into``)."""
        if not BATCH_CLOCK:
            return None
        b = self._batches.get(ids)
        if b is None:
            b = self._batches[ids] = VehicleBatch(self.hp, list(ids))
        return b

    @staticmethod
    def message(index: int) -> str:
        """The status message of a hot-path message index (``VehicleBatch.out``, ``W_MSG``)."""
        return _MESSAGES[index]

    def encode_into(self, buf: Any, pos: int, header: bytes, wheelset_id: bytes, seq: int, p: PaperPose,
                    t0: Optional[float] = None) -> Optional[int]:
        """Write the WheelsetContact of a pose into ``buf`` from byte ``pos`` (an element of a
        VehicleContact, ``models.hot_path.HotPath.encode_into``), or None -> the general path.

        Parameters
        ----------
        buf : uint8 array of the enclosing message (encapsulation at byte 0), large enough
            (``pos + len(header) + 4 + MAX_ELEMENT``).
        pos : where the element starts (a multiple of 4).
        header : the Header bytes of the element (no encapsulation).
        wheelset_id, seq, p, t0 : as ``encode``.

        Returns
        -------
        int or None
            The element's end position; None as for ``encode`` (what was written is then to be overwritten).
        """
        b = self.batch((wheelset_id,))
        if b is None:
            end = self.hp.encode_into(buf, pos, header, wheelset_id, seq, p.lateral_mm, p.vertical_mm, p.roll_rad,
                                      p.yaw_rad, t0)
        else:       # the compiled loop of the vehicle step, for one wheelset: the same bits on both topics
            b.set(0, p.lateral_mm, p.vertical_mm, p.roll_rad, p.yaw_rad, seq)
            end = b.ends.item(0) if b.into(buf, pos, header, 0, 1, perf_counter() if t0 is None else t0) else -1
        if end < 0:
            return None
        self.wheels[0].update()
        self.wheels[1].update()
        return end
