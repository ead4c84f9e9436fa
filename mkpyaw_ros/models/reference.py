"""The numpy reference oracle of MKP / MKP-YAW (Sun et al. 2020, Eqs. (23)-(35)): the published
model's mathematics written plainly with numpy, for the tests only.

The production path is compiled (``mkp_core.mkp_core`` / ``mkp_wheel.mkp_wheel`` through
``mkp_solver``); this module re-derives the same numbers step by step (patches of Eq. (23), a(y) of
Eqs. (24)-(25) with (A1)-(A5), the kernel I(y) of Eqs. (32), (35) at Gauss-Legendre targets or at every
strip centre (``n_targets=0``, the midpoint rule), p(x, y) of Eq. (33), N of Eqs. (34)-(35)), so that
``test/test_models.py`` can hold the compiled path to it (equal to 1e-10) and converge both against a
fine discretisation.  Only the paper's secondary-patch rule (every interval f < eps*delta is a patch).
Nothing outside the tests imports it.  Units: mm, N, MPa.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..geometry.mainaxis import MainAxis
from ..materials import STEEL, MaterialPair
from ..results import ContactStatus, PatchResult, WheelContactResult
from .kernel import kernel_I
from .mkp_solver import EPSILON_MKP
from .patches import half_length, hertz_correction, intervals_below, xd_at
from .wheel import assembled_result, checked_approach

__all__ = ["StripPatch", "build_patches", "solve_axis"]

_GL: dict[int, tuple[np.ndarray, np.ndarray]] = {}
_LEGT: dict[int, np.ndarray] = {}


@dataclass
class StripPatch:
    """Discretised patch: strips [lo_j, hi_j], centres eta_j, a_j, x_d,j, delta_wr,j (mm)."""

    lo: np.ndarray
    hi: np.ndarray
    eta: np.ndarray
    a: np.ndarray
    xd: np.ndarray
    dwr: np.ndarray
    y_left_mm: float
    y_right_mm: float
    y_min_mm: float
    alpha: float
    gamma: float
    touches_end: bool
    ty: np.ndarray      # kernel target points (Gauss-Legendre nodes over [y_l, y_r], or the strip centres)
    tw: np.ndarray      # and their weights
    ta: np.ndarray      # a, x_d, delta_wr at the targets
    txd: np.ndarray
    tdwr: np.ndarray
    # continuous description for the pressure evaluator: (y_m, gamma, alpha, eps*delta)
    abar_scale: tuple[float, float, float, float]


def _legendre_interp(values: np.ndarray, yq: np.ndarray, yl: float, yr: float) -> np.ndarray:
    """Interpolate values given at the n Gauss-Legendre nodes of [yl, yr] to yq (degree n-1 series)."""
    n = values.shape[0]
    T = _LEGT.get(n)
    if T is None:
        t, w = np.polynomial.legendre.leggauss(n)
        V = np.polynomial.legendre.legvander(t, n - 1)          # V[j, k] = P_k(t_j)
        T = _LEGT.setdefault(n, ((2.0 * np.arange(n) + 1.0) / 2.0)[:, None] * (V * w[:, None]).T)
    coef = T @ values
    tq = np.clip((2.0 * np.asarray(yq, float) - (yl + yr)) / (yr - yl), -1.0, 1.0)
    return np.polynomial.legendre.legval(tq, coef)


def build_patches(axis: MainAxis, delta: float, eps: float = EPSILON_MKP, *, correction: bool = True,
                  clip: bool = True, strip_mm: float = 0.2, min_strips: int = 12,
                  max_strips: int = 200, yaw_axis: bool = True, n_targets: int = 16,
                  xd_mode: str = "geometric") -> list[StripPatch]:
    """Patches of Eqs. (23)-(25) with (A1)-(A5) and the A.6 clip, cut into strips (mm)."""
    y, f = axis.y_mm, axis.f_mm
    level = eps * delta
    out: list[StripPatch] = []
    outer = intervals_below(y, f, delta) if clip else []
    for iv in intervals_below(y, f, level):
        if not iv.y_right_mm > iv.y_left_mm:
            continue
        ym = iv.y_min_mm
        R_m = float(np.interp(ym, y, axis.R_mm))
        L = 2.0 * math.sqrt(max(2.0 * R_m * (level - iv.f_min_mm), 0.0))
        W = iv.y_right_mm - iv.y_left_mm
        alpha, gamma = hertz_correction(L, W) if correction else (1.0, 1.0)
        yl = ym + gamma * (iv.y_left_mm - ym)
        yr = ym + gamma * (iv.y_right_mm - ym)
        # never beyond the ends of the main axis (profile end)
        yl, yr = max(yl, float(y[0])), min(yr, float(y[-1]))
        if clip:
            for ov in outer:
                if ov.y_left_mm <= ym <= ov.y_right_mm:
                    yl, yr = max(yl, ov.y_left_mm), min(yr, ov.y_right_mm)
                    break
        if not yr > yl:
            continue
        n = int(min(max(math.ceil((yr - yl) / strip_mm), min_strips), max_strips))
        e = np.linspace(yl, yr, n + 1)
        lo, hi = e[:-1], e[1:]
        eta = 0.5 * (lo + hi)
        a = half_length(axis, eta, delta, eps, (iv.y_left_mm, iv.y_right_mm), ym, alpha, gamma, clip)
        xd = xd_at(axis, eta, yaw_axis, xd_mode, ym, gamma)
        dwr = delta - np.interp(eta, y, f)
        if n_targets > 0:
            t, w = _GL.get(n_targets) or _GL.setdefault(n_targets, np.polynomial.legendre.leggauss(n_targets))
            ty = 0.5 * (yl + yr) + 0.5 * (yr - yl) * t
            tw = 0.5 * (yr - yl) * w
            ta = half_length(axis, ty, delta, eps, (iv.y_left_mm, iv.y_right_mm), ym, alpha, gamma, clip)
            txd = xd_at(axis, ty, yaw_axis, xd_mode, ym, gamma)
            tdwr = delta - np.interp(ty, y, f)
        else:   # targets = strip centres, midpoint rule
            ty, tw, ta, txd, tdwr = eta, hi - lo, a, xd, dwr
        out.append(StripPatch(lo, hi, eta, a, xd, dwr, float(yl), float(yr), ym, alpha, gamma, iv.touches_end,
                              ty, tw, ta, txd, tdwr, (ym, gamma, alpha, level)))
    return out


def _pressure_fn(axis: MainAxis, delta: float, eps: float, patches: list[StripPatch],
                 q: list[np.ndarray], clip: bool, yaw_axis: bool, ybars: list[tuple[float, float]],
                 Is: list, Es: float, xd_mode: str = "geometric"):
    """p(x, y) of Eq. (33), MPa; strip values of pi E* delta_wr / I interpolated in y."""
    def p(x: np.ndarray, yq: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        yq = np.asarray(yq, dtype=float)
        x, yq = np.broadcast_arrays(x, yq)
        out = np.zeros(x.shape)
        for sp, qj, ybar, Ij in zip(patches, q, ybars, Is, strict=True):
            m = (yq >= sp.y_left_mm) & (yq <= sp.y_right_mm)
            if not m.any():
                continue
            yy = yq[m]
            a = half_length(axis, yy, delta, eps, ybar, sp.y_min_mm, sp.alpha, sp.gamma, clip)
            xd = xd_at(axis, yy, yaw_axis, xd_mode, sp.y_min_mm, sp.gamma)
            if Ij is None:
                qq = np.interp(yy, sp.eta, qj)
            else:
                Iy = _legendre_interp(Ij, yy, sp.y_left_mm, sp.y_right_mm)
                dy_ = delta - np.interp(yy, axis.y_mm, axis.f_mm)
                qq = np.where(Iy > 0.0, Es * math.pi * np.maximum(dy_, 0.0) / np.where(Iy > 0, Iy, 1.0), 0.0)
            out[m] += qq * np.sqrt(np.maximum(a * a - (x[m] - xd) ** 2, 0.0))
        return out
    return p


def solve_axis(axis: MainAxis, approach_mm: float, material: MaterialPair = STEEL, model: str = "mkp-yaw",
               epsilon: float = EPSILON_MKP, strip_mm: Optional[float] = None, min_strips: int = 12,
               max_strips: int = 200, correction: bool = True, compressed_clip: bool = True,
               coupled: bool = True, kernel_order: int = 5, n_targets: int = 8,
               xd_mode: str = "geometric", n_strips: int = 16) -> WheelContactResult:
    """MKP-YAW (model="mkp-yaw") or MKP (model="mkp", x_d == 0) on a main axis with the paper's patch rule,
    numpy reference (Eqs. (23)-(35)).

    Parameters
    ----------
    axis : MainAxis
        x_d(y), f(y), R(y) (mm).
    approach_mm : float
        Approach delta (mm).
    material : MaterialPair
        Materials (E*).
    model : str
        "mkp-yaw" or "mkp".
    epsilon, strip_mm, min_strips, max_strips, correction, compressed_clip, coupled, kernel_order, xd_mode, n_strips
        As ``mkp_solver.solve_axis``.
    n_targets : int
        Gauss-Legendre points per patch where I(y) is evaluated; 0 = every strip centre (midpoint rule).

    Returns
    -------
    WheelContactResult
        NO_CONTACT for approach <= 0 or no gap below eps*delta, INVALID_INPUT for a non-finite approach.
    """
    if model not in ("mkp-yaw", "mkp"):
        raise ValueError(f"model must be 'mkp-yaw' or 'mkp', got {model!r}")
    delta, early = checked_approach(model, approach_mm)
    if early is not None:
        return early
    if strip_mm is not None:
        n_strips = 0
    yaw_axis = model == "mkp-yaw"
    sps = build_patches(axis, delta, epsilon, correction=correction, clip=compressed_clip,
                        strip_mm=1e9 if strip_mm is None else strip_mm,
                        min_strips=min_strips if n_strips <= 0 else n_strips,
                        max_strips=max_strips, yaw_axis=yaw_axis, n_targets=n_targets, xd_mode=xd_mode)
    if not sps:
        return WheelContactResult.empty(model, ContactStatus.NO_CONTACT, approach_mm=delta,
                                        message="no gap below eps*delta on the main axis")
    Es = material.E_star_MPa
    if coupled:
        lo = np.concatenate([s.lo for s in sps])
        hi = np.concatenate([s.hi for s in sps])
        a = np.concatenate([s.a for s in sps])
        xd = np.concatenate([s.xd for s in sps])
        ty = np.concatenate([s.ty for s in sps])
        txd = np.concatenate([s.txd for s in sps])
        I_all = kernel_I(lo, hi, a, xd, ty, txd, kernel_order)
        Is, k = [], 0
        for s in sps:
            Is.append(I_all[k:k + s.ty.size])
            k += s.ty.size
    else:
        Is = [kernel_I(s.lo, s.hi, s.a, s.xd, s.ty, s.txd, kernel_order) for s in sps]
    patches: list[PatchResult] = []
    qs: list[np.ndarray] = []
    ybars: list[tuple[float, float]] = []
    msgs: list[str] = []
    for s, I in zip(sps, Is, strict=True):
        with np.errstate(divide="ignore", invalid="ignore"):
            qt = np.where(I > 0.0, math.pi * Es * np.maximum(s.tdwr, 0.0) / I, 0.0)   # Eq. (33) / sqrt(.)
        ym, g, al, lev = s.abar_scale
        ybar = (ym + (s.y_left_mm - ym) / g, ym + (s.y_right_mm - ym) / g)
        ybars.append(ybar)
        N = float(0.5 * math.pi * np.sum(qt * s.ta * s.ta * s.tw))            # Eq. (34)
        # q = pi E* delta_wr / I on the strip centres (interpolated I between targets)
        if s.ty is s.eta:
            q = qt
        else:   # I(y) is smooth: Legendre series through the Gauss nodes (exact interpolation)
            Ie = _legendre_interp(I, s.eta, s.y_left_mm, s.y_right_mm)
            q = np.where(Ie > 0.0, math.pi * Es * np.maximum(s.dwr, 0.0) / np.where(Ie > 0, Ie, 1.0), 0.0)
        qs.append(q)
        # area and p_max: 4 sub-samples per strip of a(y) and q(y) a(y)
        dy = s.hi - s.lo
        sub = (s.lo[:, None] + (np.arange(4)[None, :] + 0.5) * 0.25 * dy[:, None]).ravel()
        asub = half_length(axis, sub, delta, epsilon, ybar, s.y_min_mm, s.alpha, s.gamma, compressed_clip)
        area = float(np.sum(2.0 * asub) * 0.25 * dy[0])
        if s.ty is s.eta:
            qsub = np.interp(sub, s.eta, q)
        else:
            Isub = _legendre_interp(I, sub, s.y_left_mm, s.y_right_mm)
            dsub = delta - np.interp(sub, axis.y_mm, axis.f_mm)
            qsub = np.where(Isub > 0.0, math.pi * Es * np.maximum(dsub, 0.0) / np.where(Isub > 0, Isub, 1.0), 0.0)
        psub = qsub * asub
        jm = int(np.argmax(psub))
        pmax, ypm = float(psub[jm]), float(sub[jm])
        xpm = float(xd_at(axis, np.array([ypm]), yaw_axis, xd_mode, s.y_min_mm, s.gamma)[0])
        if s.touches_end:
            msgs.append(f"patch at y={s.y_min_mm:.2f} mm reaches the end of the main axis (profile end)")
        patches.append(PatchResult(
            normal_force_N=N, max_pressure_MPa=pmax, area_mm2=area,
            y_left_mm=s.y_left_mm, y_right_mm=s.y_right_mm, half_length_max_mm=float(np.max(s.a)),
            y_mm=s.eta, x_centre_mm=s.xd, half_length_mm=s.a, x_pmax_mm=s.xd.copy(),
            x_left_mm=s.xd - s.a, x_right_mm=s.xd + s.a,
            contact_point_plane_mm=(xpm, ypm)))
    I_fit = [None if s.ty is s.eta else I for s, I in zip(sps, Is, strict=True)]
    return assembled_result(model, delta, patches, msgs,
                            _pressure_fn(axis, delta, epsilon, sps, qs, compressed_clip, yaw_axis, ybars, I_fit, Es,
                                         xd_mode))
