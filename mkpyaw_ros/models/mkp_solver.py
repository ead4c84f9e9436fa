"""The compiled solver shared by the three MKP models (``mkp_yaw``, ``mkp``, ``mkp_yaw_3d``).

A named model is an ``MkpModel``: its name, whether x_d(y) is used (MKP-YAW) or 0 (MKP), and the
defaults of its R(y) rule (``radius``) and secondary-patch rule (``secondary``).  The mathematics
(Sun et al. 2020, Eqs. (23)-(35); docs/model-notes.md) runs in one compiled call: ``mkp_core.mkp_core``
on a main axis (``solve_axis``), ``mkp_wheel.mkp_wheel`` on a wheel geometry (``solve_wheel``, the hot
path: R(y), secondary levels, patches, kernel and contact points without Python in between).  The
numpy oracle the tests hold this to is ``models.reference``.  Units: mm, N, MPa, rad.
"""
from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from ..geometry.mainaxis import MainAxis
from ..geometry.protocol import WheelGeometryLike
from ..materials import STEEL, MaterialPair
from ..results import ContactStatus, PatchResult, WheelContactResult
from . import mkp_core as C
from . import mkp_levels as L
from .mkp_wheel import mkp_wheel
from .basins import basins_below
from .patches import half_length, xd_at
from .wheel import (RADIUS_H_MM, RADIUS_RULES, ModelOptionError, assembled_result, checked_approach,
                    fill_from_geometry, limit_columns, limited_axis, mark_flange, prepared_axis, unsolvable)

__all__ = ["MkpModel", "EPSILON_MKP", "SECONDARY_RULES", "solve_axis", "solve_wheel"]

EPSILON_MKP = 0.5
COUPLED_PROMINENCE_MM = 1e-3   # secondary="coupled": minima separated by a barrier < 1 um are one basin
COUPLED_MERGE_MM = 5.0   # ... and minima closer than this (mm) with a barrier below eps*delta (decision 10)
SECONDARY_RULES = ("paper", "local", "coupled")
XD_MODES = ("geometric", "scaled")
_LEGC: dict[int, tuple] = {}


@dataclass(frozen=True)
class MkpModel:
    """One named model of the MKP family.

    Attributes
    ----------
    name : str
        The name in ``contact.MODELS`` ("mkp-yaw", "mkp", "mkp-yaw-3d").
    yaw_axis : bool
        True: the main axis x_d(y) of Eq. (10) shifts the strips (MKP-YAW); False: x_d == 0 (MKP).
    radius : str
        Default R(y) rule of Eq. (24): "normal" (R_w / cos(theta_c)), "gap3d" (x-curvature of the 3-D gap)
        or "rolling" (R_w); docs/model-notes.md, decision 1.
    secondary : str
        Default secondary-patch rule: "paper" (every interval f < eps*delta, Eq. (23)), "coupled" or
        "local" (docs/model-notes.md, decision 10).
    residual_level : bool
        Default of the residual-level rule (``mkp_levels.mkp_solve``; docs/model-notes.md, decision 11):
        False for the published models.
    """

    name: str
    yaw_axis: bool
    radius: str
    secondary: str
    residual_level: bool = False


@dataclass(frozen=True)
class _Settings:
    """Validated options in the form of the compiled core's arguments."""

    eps: float
    strip_mm: float       # > 0: strip width; < 0: -(strips per patch)
    min_strips: int
    max_strips: int
    correction: bool
    clip: bool
    coupled: bool
    order: int
    n_targets: int
    xd_scaled: bool
    secondary: str
    merge_mm: float
    residual: float       # gain of the residual-level rule: 1.0 on, 0.0 off (decision 11)


def solve_axis(model: MkpModel, axis: MainAxis, approach_mm: float, material: MaterialPair = STEEL, *,
               epsilon: float = EPSILON_MKP, strip_mm: Optional[float] = None, min_strips: int = 12,
               max_strips: int = 200, correction: bool = True, compressed_clip: bool = True,
               coupled: bool = True, kernel_order: int = 5, n_targets: int = 8,
               xd_mode: str = "geometric", n_strips: int = 16, secondary: Optional[str] = None,
               coupled_merge_mm: float = COUPLED_MERGE_MM,
               residual_level: Optional[bool] = None) -> WheelContactResult:
    """An MKP model on a main axis, prescribed approach (Eqs. (23)-(35) of Sun et al. 2020).

    Parameters
    ----------
    model : MkpModel
        The named model (its ``yaw_axis`` and default ``secondary``).
    axis : MainAxis
        x_d(y), f(y), R(y) (mm), used as given (R is not rescaled here).
    approach_mm : float
        Approach delta (mm, along the normal).
    material : MaterialPair
        Materials (E*).
    epsilon : float
        Reduction factor of Eq. (23), in (0, 1]; 0.5.
    strip_mm : float or None
        Lateral strip width of the kernel (mm): ceil(width / strip_mm) strips clamped to
        [min_strips, max_strips]; None -> ``n_strips`` strips per patch (docs/model-notes.md, "Numerics").
    min_strips, max_strips : int
        Clamp of the strip count when ``strip_mm`` is given.
    correction : bool
        The Hertz-based alpha/gamma correction, Appendix (A1)-(A5).
    compressed_clip : bool
        The compressed-state clip (decision 4).
    coupled : bool
        Eq. (35) kernel over all patches (False: each patch alone, for comparison).
    kernel_order : int
        Gauss nodes per side of the singular split of I(y): 0 (adaptive), 3, 5, 8.
    n_targets : int
        Gauss-Legendre points per patch where I(y) is evaluated (>= 1; the midpoint rule is the
        reference oracle's, ``models.reference``).
    xd_mode : str
        "geometric" | "scaled" (decision 2).
    n_strips : int
        Strips per patch when ``strip_mm`` is None.
    secondary : str or None
        "paper" | "coupled" | "local" (decision 10); None -> the model's default.
    coupled_merge_mm : float
        secondary="coupled": two minima separated by a barrier below eps*delta are one basin when they lie
        closer than this (mm; decision 10); inf = always.
    residual_level : bool or None
        The residual-level rule (decision 11, an extension of the paper): a single patch whose own pressure
        leaves the surfaces overlapping by r (mm) beyond its edges is solved again at the level
        eps (delta + r); None -> the model's default (``mkp-yaw-3d``: on; the published models: off).

    Returns
    -------
    WheelContactResult
        NO_CONTACT for approach <= 0 or no gap below eps*delta, INVALID_INPUT for a non-finite approach.

    Raises
    ------
    ModelOptionError
        An option outside its domain.
    """
    s = _checked(model, epsilon, strip_mm, min_strips, max_strips, correction, compressed_clip, coupled,
                 kernel_order, n_targets, xd_mode, n_strips, secondary, coupled_merge_mm, residual_level)
    delta, early = checked_approach(model.name, approach_mm)
    if early is not None:
        return early
    tr = _legendre(s.n_targets)
    Es = material.E_star_MPa
    if s.secondary == "local":
        lev = _levels_local(axis, delta, s.eps)
    elif s.secondary == "coupled":
        bas = basins_below(axis.f_mm, delta, COUPLED_PROMINENCE_MM, s.eps * delta, s.merge_mm / axis.dy_mm)
        lev = np.zeros(0) if bas.shape[0] <= 1 else L.coupled_levels(
            axis.y_mm, axis.xd_mm, axis.f_mm, axis.R_mm, delta, s.eps, s.clip, s.correction, model.yaw_axis,
            s.xd_scaled, s.strip_mm, s.min_strips, s.max_strips, s.order, tr[0], tr[1], tr[2], Es, bas)
    else:
        lev = np.zeros(0)
    meta, strips, _, coefs = L.mkp_solve(axis.y_mm, axis.xd_mm, axis.f_mm, axis.R_mm, delta, s.eps, s.residual,
                                         s.clip, s.correction, model.yaw_axis, s.xd_scaled, s.strip_mm, s.min_strips,
                                         s.max_strips, s.coupled, s.order, tr[0], tr[1], tr[2], Es, lev)
    if meta.shape[0] == 0:
        return WheelContactResult.empty(model.name, ContactStatus.NO_CONTACT, approach_mm=delta,
                                        message="no gap below eps*delta on the main axis")
    xd_mode = "scaled" if s.xd_scaled else "geometric"
    patches: list[PatchResult] = []
    params = []
    msgs = []
    for k in range(meta.shape[0]):
        m = meta[k]
        s0, s1 = int(m[C.M_S0]), int(m[C.M_S1])
        eta = strips[s0:s1, 2].copy()
        a = strips[s0:s1, 3].copy()
        xd = strips[s0:s1, 4].copy()
        ypm = float(m[C.M_YPM])
        xpm = float(xd_at(axis, np.array([ypm]), model.yaw_axis, xd_mode, float(m[C.M_YM]), float(m[C.M_GAMMA]))[0])
        if m[C.M_TOUCH]:
            msgs.append(f"patch at y={m[C.M_YM]:.2f} mm reaches the end of the main axis (profile end)")
        patches.append(PatchResult(
            normal_force_N=float(m[C.M_N]), max_pressure_MPa=float(m[C.M_PMAX]), area_mm2=float(m[C.M_AREA]),
            y_left_mm=float(m[C.M_YL]), y_right_mm=float(m[C.M_YR]), half_length_max_mm=float(a.max()),
            y_mm=eta, x_centre_mm=xd, half_length_mm=a, x_pmax_mm=xd.copy(), x_left_mm=xd - a, x_right_mm=xd + a,
            contact_point_plane_mm=(xpm, ypm)))
        params.append((float(m[C.M_YL]), float(m[C.M_YR]), float(m[C.M_YM]), float(m[C.M_ALPHA]), float(m[C.M_GAMMA]),
                       (float(m[C.M_YBL]), float(m[C.M_YBR])), coefs[k].copy(), float(m[C.M_LEV]) / delta))
    return assembled_result(model.name, delta, patches, msgs,
                            _pressure_closure(axis, delta, params, s.clip, model.yaw_axis, xd_mode, Es))


_AXIS_OPTIONS = tuple(p for p in inspect.signature(solve_axis).parameters.values()
                      if p.kind is inspect.Parameter.KEYWORD_ONLY)


def solve_wheel(model: MkpModel, geom: WheelGeometryLike, approach_mm: float, material: MaterialPair = STEEL,
                *, radius: Optional[str] = None, **options: Any) -> WheelContactResult:
    """An MKP model for one wheel, prescribed approach.

    R(y) by the ``radius`` rule (``wheel.prepared_axis``), then ``solve_axis``, then the contact point,
    angle, rolling radius and flange flag of each patch from the geometry; for the rules "gap3d" and
    "normal" with secondary "paper" or "coupled" all of it in one compiled call (``mkp_wheel.mkp_wheel``,
    the same numbers; ``test_hot_path_equals_general_path``).

    Parameters
    ----------
    model : MkpModel
        The named model.
    geom : WheelGeometryLike
        The wheel's geometry at the pose.
    approach_mm : float
        Approach delta (mm).
    material : MaterialPair
        Materials.
    radius : str or None
        R(y) rule ("gap3d" | "normal" | "rolling"); None -> the model's default.
    **options
        Options of ``solve_axis``.

    Returns
    -------
    WheelContactResult
        The geometry's status passed on for a geometry without numbers, else the model's result.
    """
    early = unsolvable(model.name, geom)
    if early is not None:
        return early
    radius = model.radius if radius is None else radius
    if radius not in RADIUS_RULES:
        raise ModelOptionError(f"radius must be one of {', '.join(RADIUS_RULES)}, got {radius!r}")
    s = _wheel_settings(model, options)
    ad = geom.axis_data
    cols = None if ad is None else limit_columns(ad[0], geom.lateral_limits_mm)
    if ad is None or cols is None:
        return WheelContactResult.empty(model.name, ContactStatus.NO_CONTACT, approach_mm=float(approach_mm),
                                        message=geom.message or "no main axis inside the region's limits")
    if cols != slice(None):   # a contact region: its basin only (docs/geometry.md, "Contact regions")
        ad = np.ascontiguousarray(ad[:, cols])
    if radius == "rolling" or s.secondary == "local":
        axis = limited_axis(geom)
        if axis is None:
            return WheelContactResult.empty(model.name, ContactStatus.NO_CONTACT, approach_mm=float(approach_mm))
        axis = prepared_axis(geom, axis, approach_mm, radius)
        return fill_from_geometry(solve_axis(model, axis, approach_mm, material, **options), geom)
    delta, early = checked_approach(model.name, approach_mm)
    if early is not None:
        return early
    return _solve_hot(model, geom, ad, delta, material, radius, s)


_SETTINGS: dict[tuple, _Settings] = {}


def _wheel_settings(model: MkpModel, options: dict[str, Any]) -> _Settings:
    """``_checked`` for keyword options of ``solve_axis``, memoised per (model, options): the per-pose hot
    path pays a dict look-up instead of the checks (ModelOptionError for an unknown option)."""
    key = (model, *sorted(options.items()))
    s = _SETTINGS.get(key)
    if s is None:
        unknown = set(options) - {p.name for p in _AXIS_OPTIONS}
        if unknown:
            raise ModelOptionError(f"{model.name}: unknown option(s) {', '.join(sorted(unknown))}")
        s = _checked(model, **{p.name: options.get(p.name, p.default) for p in _AXIS_OPTIONS})
        if len(_SETTINGS) < 256:
            _SETTINGS[key] = s
    return s


def _checked(model: MkpModel, epsilon: float, strip_mm: Optional[float], min_strips: int, max_strips: int,
             correction: bool, compressed_clip: bool, coupled: bool, kernel_order: int, n_targets: int,
             xd_mode: str, n_strips: int, secondary: Optional[str], coupled_merge_mm: float,
             residual_level: Optional[bool] = None) -> _Settings:
    """The options of ``solve_axis`` checked (ModelOptionError) and in the compiled core's form."""
    if not (0.0 < float(epsilon) <= 1.0):
        raise ModelOptionError(f"epsilon must lie in (0, 1], got {epsilon!r}")
    if strip_mm is None:
        if int(n_strips) < 1:
            raise ModelOptionError("n_strips must be >= 1 when strip_mm is not given")
        sm, mn = -float(n_strips), 1
    else:
        if not (math.isfinite(strip_mm) and strip_mm > 0.0):
            raise ModelOptionError(f"strip_mm must be finite and > 0 mm, got {strip_mm!r}")
        sm, mn = float(strip_mm), int(min_strips)
    if int(n_targets) < 1:
        raise ModelOptionError(f"n_targets must be >= 1, got {n_targets!r} (the midpoint rule is models.reference's)")
    if xd_mode not in XD_MODES:
        raise ModelOptionError(f"xd_mode must be 'geometric' or 'scaled', got {xd_mode!r}")
    secondary = model.secondary if secondary is None else secondary
    if secondary not in SECONDARY_RULES:
        raise ModelOptionError(f"secondary must be one of {', '.join(SECONDARY_RULES)}, got {secondary!r}")
    if not float(coupled_merge_mm) >= 0.0:
        raise ModelOptionError(f"coupled_merge_mm must be >= 0 mm, got {coupled_merge_mm!r}")
    residual = model.residual_level if residual_level is None else residual_level
    if not isinstance(residual, (bool, np.bool_)):
        raise ModelOptionError(f"residual_level must be True or False, got {residual_level!r}")
    return _Settings(float(epsilon), sm, mn, int(max_strips), bool(correction), bool(compressed_clip), bool(coupled),
                     int(kernel_order), int(n_targets), xd_mode == "scaled", secondary, float(coupled_merge_mm),
                     1.0 if residual else 0.0)


def _legendre(n: int) -> tuple:
    tr = _LEGC.get(n)
    if tr is None:
        tr = _LEGC.setdefault(n, C.legendre_transform(n))
    return tr


def _solve_hot(model: MkpModel, geom: WheelGeometryLike, ad: np.ndarray, delta: float, material: MaterialPair,
               radius: str, s: _Settings) -> WheelContactResult:
    """The wheel-level hot path: ``mkp_wheel.mkp_wheel`` on the geometry's axis table ``ad`` and a thin
    Python result (secondary "paper" or "coupled", radius "gap3d" or "normal")."""
    tr = _legendre(s.n_targets)
    Es = material.E_star_MPa
    th = geom.theta_c_rad
    R, out, srows = mkp_wheel(
        ad, 1.0 / math.cos(th), delta, s.eps, s.residual, s.clip, s.correction, model.yaw_axis, s.xd_scaled, s.strip_mm,
        s.min_strips, s.max_strips, s.coupled, s.order, tr[0], tr[1], tr[2], Es,
        RADIUS_H_MM if radius == "gap3d" else 0.0, geom.mirror, geom.sign, th,
        COUPLED_PROMINENCE_MM if s.secondary == "coupled" else 0.0, s.merge_mm, geom.origin[2],
        *geom.gap_kernel_args())
    if out.shape[0] == 0:
        return WheelContactResult.empty(model.name, ContactStatus.NO_CONTACT, approach_mm=delta,
                                        message="no gap below eps*delta on the main axis")
    ax = MainAxis.trusted(ad[0], ad[1], ad[2], R, th)   # = geom.main_axis with the rescaled R (pressure_fn)
    patches: list[PatchResult] = []
    params = []
    msgs = []
    N_tot = 0.0
    p_tot = 0.0
    nm = C.N_META
    for k, m in enumerate(out.tolist()):
        s0, s1 = int(m[C.M_S0]), int(m[C.M_S1])
        xpm, x0, y0, z0, rw, ang, amax = m[nm:nm + 7]
        if m[C.M_TOUCH]:
            msgs.append(f"patch at y={m[C.M_YM]:.2f} mm reaches the end of the main axis (profile end)")
        N, pm = m[C.M_N], m[C.M_PMAX]
        N_tot += N
        if pm > p_tot:
            p_tot = pm
        patches.append(PatchResult(
            N, pm, m[C.M_AREA], m[C.M_YL], m[C.M_YR], amax, srows[0, s0:s1], srows[2, s0:s1], srows[1, s0:s1],
            srows[5, s0:s1], srows[3, s0:s1], srows[4, s0:s1], (xpm, m[C.M_YPM]), (x0, y0, z0), ang, rw))
        params.append((m[C.M_YL], m[C.M_YR], m[C.M_YM], m[C.M_ALPHA], m[C.M_GAMMA], (m[C.M_YBL], m[C.M_YBR]),
                       out[k, nm + 7:], m[C.M_LEV] / delta))
    xd_mode = "scaled" if s.xd_scaled else "geometric"
    res = WheelContactResult(model=model.name, status=ContactStatus.OK, approach_mm=delta, normal_force_N=N_tot,
                             max_pressure_MPa=p_tot, patches=patches, message="; ".join(msgs),
                             pressure_fn=_pressure_closure(ax, delta, params, s.clip, model.yaw_axis, xd_mode, Es))
    return mark_flange(res, geom)


def _levels_local(axis: MainAxis, delta: float, eps: float, prominence_mm: float = COUPLED_PROMINENCE_MM) -> np.ndarray:
    """Per-point virtual-penetration level of secondary="local" (an extension, not the paper): every basin
    of the gap below delta (``basins.basins_below``) with minimum f_o gets f_o + eps (delta - f_o), so the
    primary basin (f_o = 0) keeps the paper's eps*delta; -inf elsewhere (mm)."""
    f = axis.f_mm
    lev = np.full(f.shape, -np.inf)
    for i0, i1, im in basins_below(f, float(delta), float(prominence_mm), -math.inf).tolist():
        fo = float(f[im])
        lev[i0:i1] = fo + eps * (delta - fo)
    return lev


def _pressure_closure(axis: MainAxis, delta: float, params: list, clip: bool, yaw: bool, xd_mode: str,
                      Es: float) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """p(x, y) of Eq. (33) (MPa, broadcast) from the per-patch parameters of the compiled core:
    (y_l, y_r, y_m, alpha, gamma, (ybar_l, ybar_r), Legendre coefficients of I, eps_patch)."""
    def pressure(x: np.ndarray, yq: np.ndarray) -> np.ndarray:
        """Eq. (33), MPa, at contact-plane points (mm, broadcast)."""
        x, yq = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(yq, dtype=float))
        out = np.zeros(x.shape)
        for yl, yr, ym, al, ga, ybar, coef, eps_p in params:
            msk = (yq >= yl) & (yq <= yr)
            if not msk.any():
                continue
            yy = yq[msk]
            a = half_length(axis, yy, delta, eps_p, ybar, ym, al, ga, clip)
            xd = xd_at(axis, yy, yaw, xd_mode, ym, ga)
            Iy = np.polynomial.legendre.legval(np.clip((2.0 * yy - (yl + yr)) / (yr - yl), -1.0, 1.0), coef)
            dw = delta - np.interp(yy, axis.y_mm, axis.f_mm)
            q = np.where((Iy > 0.0) & (dw > 0.0), math.pi * Es * np.maximum(dw, 0.0) / np.where(Iy > 0, Iy, 1.0), 0.0)
            out[msk] += q * np.sqrt(np.maximum(a * a - (x[msk] - xd) ** 2, 0.0))
        return out

    return pressure
