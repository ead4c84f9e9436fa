"""Wheel-level helpers shared by every fast model (MKP-YAW, MKP, MKP-YAW-3D, KP, Hertz).

From an axis-level result to a wheel's result: the approach check, the result assembly, the main axis a
model uses (R(y) of Eq. (24), Sun et al. 2020; docs/model-notes.md, decision 1) and the contact point,
angle, rolling radius and flange flag of each patch, read from the geometry through the typed contract
``geometry.protocol.WheelGeometryLike``.  Units: mm, N, MPa, rad.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Optional

import numpy as np

from ..errors import MkpyawError
from ..geometry.mainaxis import MainAxis
from ..geometry.protocol import WheelGeometryLike
from ..materials import MaterialPair
from ..results import ContactStatus, PatchResult, WheelContactResult
from . import mkp_core
from .basins import runs_below

__all__ = ["ModelOptionError", "RADIUS_H_MM", "RADIUS_RULES", "checked_approach", "assembled_result",
           "unsolvable", "solve_wheel_on_axis", "fill_from_geometry", "mark_flange", "prepared_axis",
           "axis_with_gap_radius", "limit_columns", "limited_axis"]

RADIUS_H_MM = 3.0   # x-spacing of the gap's second difference for R(y) (decision 1, docs/model-notes.md)
RADIUS_RULES = ("gap3d", "normal", "rolling")


class ModelOptionError(MkpyawError, ValueError):
    """A model option outside its domain (unknown rule name, epsilon outside (0, 1], strip width <= 0 ...)."""


def checked_approach(model: str, approach_mm: Any) -> tuple[float, Optional[WheelContactResult]]:
    """The approach as a float and, where no model needs to run, the result to return at once.

    Parameters
    ----------
    model : str
        Model name for the result.
    approach_mm : Any
        The prescribed approach delta (mm, along the normal).

    Returns
    -------
    (float, WheelContactResult or None)
        delta (mm) and INVALID_INPUT for a non-number or non-finite approach, NO_CONTACT for
        approach <= 0, else None (the model runs).
    """
    try:
        delta = float(approach_mm)
    except (TypeError, ValueError):
        return math.nan, WheelContactResult.empty(model, ContactStatus.INVALID_INPUT,
                                                  message=f"approach {approach_mm!r} is not a number")
    if not math.isfinite(delta):
        return delta, WheelContactResult.empty(model, ContactStatus.INVALID_INPUT,
                                               message=f"approach {delta} mm is not finite")
    if delta <= 0.0:
        return delta, WheelContactResult.empty(model, ContactStatus.NO_CONTACT, approach_mm=delta)
    return delta, None


def assembled_result(model: str, delta: float, patches: list[PatchResult], msgs: list[str],
                     pressure_fn: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> WheelContactResult:
    """An OK result from its patches.

    Parameters
    ----------
    model : str
        Model name.
    delta : float
        Approach (mm).
    patches : list of PatchResult
        At least one patch.
    msgs : list of str
        Notes joined into the message.
    pressure_fn : callable
        p(x_mm, y_mm) -> MPa in the contact plane (broadcast).

    Returns
    -------
    WheelContactResult
        Total normal force (N) = sum over the patches (Eq. 35), max pressure (MPa) = max over them.
    """
    return WheelContactResult(model=model, status=ContactStatus.OK, approach_mm=delta,
                              normal_force_N=float(sum(p.normal_force_N for p in patches)),
                              max_pressure_MPa=float(max(p.max_pressure_MPa for p in patches)),
                              patches=patches, message="; ".join(msgs), pressure_fn=pressure_fn)


def unsolvable(model: str, geom: WheelGeometryLike) -> Optional[WheelContactResult]:
    """The result for a geometry without numbers (INVALID_INPUT / OUT_OF_RANGE, its message), else None."""
    if geom.status in (ContactStatus.INVALID_INPUT, ContactStatus.OUT_OF_RANGE):
        return WheelContactResult.empty(model, geom.status, message=geom.message)
    return None


def solve_wheel_on_axis(solve_axis_fn: Callable[..., WheelContactResult], model: str, geom: WheelGeometryLike,
                        approach_mm: float, material: MaterialPair, opts: dict,
                        radius: str = "gap3d") -> WheelContactResult:
    """A wheel-level solve through the main axis.

    Parameters
    ----------
    solve_axis_fn : callable
        ``solve_axis_fn(axis, approach_mm, material, **opts)`` of the model.
    model : str
        Model name.
    geom : WheelGeometryLike
        The wheel's geometry.
    approach_mm : float
        Approach (mm).
    material : MaterialPair
        Materials.
    opts : dict
        Options of ``solve_axis_fn``; ``radius`` (see ``prepared_axis``) is taken out of it.
    radius : str
        The R(y) rule when ``opts`` has none.

    Returns
    -------
    WheelContactResult
        The geometry's status passed on, or the model's result with the contact points filled in.
    """
    early = unsolvable(model, geom)
    if early is not None:
        return early
    axis = limited_axis(geom)
    if axis is None:
        return WheelContactResult.empty(model, ContactStatus.NO_CONTACT, approach_mm=float(approach_mm))
    opts = dict(opts)
    axis = prepared_axis(geom, axis, approach_mm, opts.pop("radius", radius))
    return fill_from_geometry(solve_axis_fn(axis, approach_mm, material, **opts), geom)


def limit_columns(y_mm: np.ndarray, limits: Optional[tuple[float, float]]) -> Optional[slice]:
    """The grid columns of ``y_mm`` (increasing, mm) inside ``limits`` = (y_lo, y_hi) (mm) as a slice;
    None when fewer than 2 lie inside; ``slice(None)`` for no limits."""
    if limits is None:
        return slice(None)
    i0 = int(np.searchsorted(y_mm, limits[0], side="left"))
    i1 = int(np.searchsorted(y_mm, limits[1], side="right"))
    return slice(i0, i1) if i1 - i0 >= 2 else None


def limited_axis(geom: WheelGeometryLike) -> Optional[MainAxis]:
    """The geometry's main axis restricted to its ``lateral_limits_mm`` (a contact region's basin: the
    neighbouring region, solved in its own plane, is not seen twice); None without an axis."""
    axis = geom.main_axis
    if axis is None:
        return None
    cols = limit_columns(axis.y_mm, geom.lateral_limits_mm)
    if cols is None:
        return None
    if cols == slice(None):
        return axis
    return MainAxis.trusted(axis.y_mm[cols], axis.xd_mm[cols], axis.f_mm[cols], axis.R_mm[cols], axis.theta_c_rad)


def fill_from_geometry(res: WheelContactResult, geom: WheelGeometryLike) -> WheelContactResult:
    """Contact point (track frame, mm), contact angle (rad), rolling radius (mm) and flange flag of every
    patch of ``res``, from the geometry at the patch's contact-plane point (``point_properties``).

    Parameters
    ----------
    res : WheelContactResult
        An axis-level result (``contact_point_plane_mm`` set per patch).
    geom : WheelGeometryLike
        The geometry the axis came from.

    Returns
    -------
    WheelContactResult
        ``res``, filled in (FLANGE_CONTACT when a patch holds a flange contact point).
    """
    if res.status != ContactStatus.OK or not res.patches:
        return res
    for p in res.patches:
        track, radius, angle = geom.point_properties(*p.contact_point_plane_mm)
        p.contact_point_track_mm, p.rolling_radius_mm, p.contact_angle_rad = track, radius, angle
    return mark_flange(res, geom)


def mark_flange(res: WheelContactResult, geom: WheelGeometryLike) -> WheelContactResult:
    """Flange flag per patch (a geometry contact point on the flange inside the patch's y-range) and the
    FLANGE_CONTACT status of the wheel; returns ``res``."""
    cps = geom.contact_points
    if not any(c.on_flange for c in cps):
        for p in res.patches:
            p.on_flange = False
        return res
    flange = False
    for p in res.patches:
        p.on_flange = any(c.on_flange for c in cps if p.y_left_mm - 1e-9 <= c.y_plane_mm <= p.y_right_mm + 1e-9)
        flange = flange or p.on_flange
    if flange:
        res.status = ContactStatus.FLANGE_CONTACT
    return res


def _axis_with_R(axis: MainAxis, R: np.ndarray) -> MainAxis:
    """``axis`` with R_mm replaced by R (a positive rescaling of a validated axis keeps the invariants)."""
    return MainAxis.trusted(axis.y_mm, axis.xd_mm, axis.f_mm, R, axis.theta_c_rad)


def axis_with_gap_radius(geom: WheelGeometryLike, axis: MainAxis, delta: float, h_mm: float = RADIUS_H_MM) -> MainAxis:
    """R(y) of Eq. (24) from the x-curvature of the 3-D gap (docs/model-notes.md, decision 1).

    On every run f < delta, the x-curvature c of the gap (second difference at x_d(y) +- h_mm,
    ``geom.gap_x_curvature``) is sampled at 7 points (``mkp_core.radius_sample_indices``) and R(y) there
    becomes R(y) / rho, rho = the (delta - f)-weighted mean of c R.  R_w / cos(theta_c) (the MainAxis
    value) is exact only without yaw; at yaw on the steep flange the fixed-y section crosses the
    profile's transverse curvature and R_gap can be half of it (S1002, Y = 5.7 mm, psi = 0.05: 619 vs
    1220 mm).  The compiled twin is ``mkp_core.gap_radius_scale``.

    Parameters
    ----------
    geom : WheelGeometryLike
        The geometry the axis came from.
    axis : MainAxis
        Its main axis, R = R_w / cos(theta_c) (mm).
    delta : float
        Approach (mm); <= 0 or non-finite: ``axis`` unchanged.
    h_mm : float
        x-spacing of the second difference (mm).

    Returns
    -------
    MainAxis
        ``axis`` with the rescaled R(y) (unchanged where no sample has a finite positive curvature).
    """
    if not math.isfinite(delta) or delta <= 0.0:
        return axis
    runs = runs_below(axis.f_mm, delta)
    y, xd, f, Rn = axis.y_mm, axis.xd_mm, axis.f_mm, axis.R_mm
    R = Rn.copy()
    changed = False
    for i0, i1, _ in runs.tolist():
        idx = mkp_core.radius_sample_indices(i0, i1)
        c = np.asarray(geom.gap_x_curvature(xd[idx], y[idx], h_mm), float)
        w = delta - f[idx]
        ok = np.isfinite(c) & (c > 0.0) & (w > 0.0)
        sw = float(np.sum(w[ok]))
        swr = float(np.sum(w[ok] * c[ok] * Rn[idx][ok]))
        if sw > 0.0 and swr > 0.0:
            R[i0:i1 + 1] = Rn[i0:i1 + 1] / (swr / sw)
            changed = True
    return _axis_with_R(axis, R) if changed else axis


def prepared_axis(geom: WheelGeometryLike, axis: MainAxis, approach_mm: float, radius: str = "gap3d") -> MainAxis:
    """The main axis a model uses, by its R(y) rule (Eq. (24); docs/model-notes.md, decision 1).

    Parameters
    ----------
    geom : WheelGeometryLike
        The geometry.
    axis : MainAxis
        Its main axis (R = R_w / cos(theta_c), mm).
    approach_mm : float
        Approach (mm).
    radius : str
        "gap3d": R from the x-curvature of the 3-D gap (``axis_with_gap_radius``); "normal": R_w /
        cos(theta_c) as delivered (the published model's reading); "rolling": R_w.

    Returns
    -------
    MainAxis
        The axis with that R(y).
    """
    if radius == "gap3d":
        return axis_with_gap_radius(geom, axis, float(approach_mm))
    if radius == "rolling":
        return _axis_with_R(axis, axis.R_mm * math.cos(axis.theta_c_rad))
    if radius != "normal":
        raise ModelOptionError(f"radius must be one of {', '.join(RADIUS_RULES)}, got {radius!r}")
    return axis
