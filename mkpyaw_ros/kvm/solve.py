"""``kvm.solve``: frictionless normal contact of two elastic half-spaces on a rectangular grid
(Kalker's variational method, docs/kvm.md), with the per-row and per-patch figures of docs/kvm.md.

Grid convention: ``z[i, j]`` at element centre (x0 + i dx, y0 + j dy): axis 0 is x (rolling
direction), axis 1 is y (lateral).  A "row" in the sense of the paper (docs/kvm.md) is a strip at fixed
y, i.e. one column j of the grid.  Units: mm, N, MPa.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Sequence, cast

import numpy as np

from ..materials import STEEL, Material, MaterialPair
from ..results import ContactStatus
from ._grid import label8, region_stats
from .cg import CGOutcome, bccg
from .influence import influence_operator
from .norm import MAX_DENSE_ELEMENTS, NormOutcome, norm_solve
from .subpatch import SubpatchOperator, interaction_matrix

__all__ = ["KVMPatch", "KVMResult", "solve", "whole_patch"]

# 8-connectivity: elements touching at a corner belong to the same patch [decision, docs/kvm.md]


@dataclass
class KVMPatch:
    """One connected contact region of a KVM solution (8-connected elements)."""

    label: int
    mask: np.ndarray               # (nx, ny) bool
    force_N: float
    max_pressure_MPa: float
    area_mm2: float
    pmax_xy_mm: tuple[float, float]   # centre of the element with the largest pressure
    y_mm: np.ndarray               # centres of the strips (grid columns) the patch covers
    x_left_mm: np.ndarray          # rear edge of the first contact element of the strip
    x_right_mm: np.ndarray         # front edge of the last contact element of the strip
    x_pmax_mm: np.ndarray          # centre of the element with the strip maximum (docs/kvm.md)
    p_row_max_MPa: np.ndarray      # the strip maximum, MPa


@dataclass
class KVMResult:
    """Solution of ``kvm.solve``.  Arrays are (nx, ny) on the input grid; per-row arrays have ny
    entries (NaN where the strip has no contact)."""

    status: ContactStatus
    message: str
    method: str
    pressure_MPa: np.ndarray
    contact: np.ndarray
    x_mm: np.ndarray               # element centres along x (nx)
    y_mm: np.ndarray               # element centres along y (ny)
    dx_mm: float
    dy_mm: float
    force_N: float
    approach_mm: float
    max_pressure_MPa: float
    area_mm2: float
    x_left_mm: np.ndarray
    x_right_mm: np.ndarray
    x_pmax_mm: np.ndarray
    patches: list[KVMPatch] = field(default_factory=list)
    iterations: int = 0
    residual: float = 0.0
    matvecs: int = 0
    h_mm: Optional[np.ndarray] = None       # undeformed distance z - delta, mm
    material: MaterialPair = STEEL
    subpatch: tuple = ((), ())              # (boundaries y mm, interaction matrix F rows): kvm.subpatch

    @property
    def converged(self) -> bool:
        return self.status not in (ContactStatus.NOT_CONVERGED, ContactStatus.INVALID_INPUT)

    def deformed_gap_mm(self) -> np.ndarray:
        """e = h + A p on the whole grid (mm; one DC-FFT product, docs/kvm.md); NaN for invalid input."""
        nx, ny = self.pressure_MPa.shape
        if self.h_mm is None:
            return np.full((nx, ny), np.nan)
        op = influence_operator(nx, ny, self.dx_mm, self.dy_mm, self.material)
        ys, fs = self.subpatch
        if len(ys):
            lab = np.searchsorted(np.asarray(ys, dtype=float), self.y_mm)
            return self.h_mm + SubpatchOperator(op, lab, interaction_matrix(fs)).matvec(self.pressure_MPa)
        return self.h_mm + op.matvec(self.pressure_MPa)

    def pressure_at(self, x_mm: np.ndarray, y_mm: np.ndarray) -> np.ndarray:
        """Piecewise-constant pressure at points (nearest element).

        Parameters
        ----------
        x_mm, y_mm : array_like
            Points (mm), broadcast.

        Returns
        -------
        ndarray
            Pressure (MPa); 0 outside the grid.
        """
        x = np.asarray(x_mm, float)
        y = np.asarray(y_mm, float)
        nx, ny = self.pressure_MPa.shape
        fi = np.floor((x - self.x_mm[0]) / self.dx_mm + 0.5)
        fj = np.floor((y - self.y_mm[0]) / self.dy_mm + 0.5)
        ok = (fi >= 0) & (fi < nx) & (fj >= 0) & (fj < ny) & np.isfinite(fi) & np.isfinite(fj)
        i = np.where(ok, fi, 0).astype(np.intp)
        j = np.where(ok, fj, 0).astype(np.intp)
        return np.where(ok, self.pressure_MPa[i, j], 0.0)


def _strip_arrays(p, first, last, rmax, x, dx):
    """x_l, x_r, x_p and the strip maximum from region_stats' column indices (-1: none)."""
    has = first >= 0
    f = np.where(has, first, 0)
    l = np.where(has, last, 0)
    r = np.where(has, rmax, 0)
    nan = np.nan
    xl = np.where(has, x[f] - 0.5 * dx, nan)
    xr = np.where(has, x[l] + 0.5 * dx, nan)
    xp = np.where(has, x[r], nan)
    pr = np.where(has, p[r, np.arange(p.shape[1])], nan)
    return xl, xr, xp, pr


def _patches(p: np.ndarray, mask: np.ndarray, x: np.ndarray, y: np.ndarray, dx: float, dy: float):
    """(patches heaviest first, whole-grid strip arrays x_l, x_r, x_p)."""
    el = dx * dy
    lab, n = label8(mask)
    if n == 0:
        nan = np.full(p.shape[1], np.nan)
        return [], (nan, nan.copy(), nan.copy())
    psum, cnt, pmax, imax, jmax, first, last, rmax = region_stats(p, lab, n)
    if n == 1:   # one patch: its strips are the whole grid's
        rows = _strip_arrays(p, first[0], last[0], rmax[0], x, dx)[:3]
    else:
        _, _, _, _, _, f_all, l_all, r_all = region_stats(p, mask.astype(np.int32), 1)
        rows = _strip_arrays(p, f_all[0], l_all[0], r_all[0], x, dx)[:3]
    out = []
    for k in range(n):
        cols = np.flatnonzero(first[k] >= 0)
        xl, xr, xp, pr = _strip_arrays(p[:, cols], first[k, cols], last[k, cols], rmax[k, cols], x, dx)
        out.append(KVMPatch(label=k + 1, mask=lab == k + 1, force_N=float(psum[k] * el),
                            max_pressure_MPa=float(pmax[k]), area_mm2=float(cnt[k] * el),
                            pmax_xy_mm=(float(x[imax[k]]), float(y[jmax[k]])), y_mm=y[cols].copy(),
                            x_left_mm=xl, x_right_mm=xr, x_pmax_mm=xp, p_row_max_MPa=pr))
    out.sort(key=lambda q: -q.force_N)
    return out, rows


def whole_patch(res: KVMResult) -> Optional[KVMPatch]:
    """All contact elements of a solution as ONE patch (CONTACT reports one patch per contact patch, however
    many connected regions its plane holds; docs/kvm.md, "CONTACT's patch rule"); None without contact."""
    mask = res.contact
    if not mask.any():
        return None
    p, x, y = res.pressure_MPa, res.x_mm, res.y_mm
    psum, cnt, pmax, imax, jmax, first, last, rmax = region_stats(p, mask.astype(np.int32), 1)
    cols = np.flatnonzero(first[0] >= 0)
    xl, xr, xp, pr = _strip_arrays(p[:, cols], first[0, cols], last[0, cols], rmax[0, cols], x, res.dx_mm)
    el = res.dx_mm * res.dy_mm
    return KVMPatch(label=1, mask=mask.copy(), force_N=float(psum[0] * el), max_pressure_MPa=float(pmax[0]),
                    area_mm2=float(cnt[0] * el), pmax_xy_mm=(float(x[imax[0]]), float(y[jmax[0]])),
                    y_mm=y[cols].copy(), x_left_mm=xl, x_right_mm=xr, x_pmax_mm=xp, p_row_max_MPa=pr)


def _round_box(a: int, b: int, n: int, q: int = 8) -> tuple[int, int]:
    """Widen [a, b) within [0, n) to a length that is a multiple of q (or n): the cropped shapes of
    a sweep then repeat, so the cached influence operators (kernel FFTs) are reused."""
    want = min(n, -(-(b - a) // q) * q)
    extra = want - (b - a)
    up = min(extra, n - b)
    b += up
    a -= extra - up
    return max(a, 0), b


def _invalid(msg: str, shape, x, y, dx, dy, method, material) -> KVMResult:
    nx, ny = shape
    nan = np.full(ny, np.nan)
    return KVMResult(status=ContactStatus.INVALID_INPUT, message=msg, method=method,
                     pressure_MPa=np.zeros(shape), contact=np.zeros(shape, bool), x_mm=x, y_mm=y,
                     dx_mm=dx, dy_mm=dy, force_N=0.0, approach_mm=float("nan"), max_pressure_MPa=0.0,
                     area_mm2=0.0, x_left_mm=nan, x_right_mm=nan.copy(), x_pmax_mm=nan.copy(), material=material)


def solve(z_mm: Optional[np.ndarray] = None, dx_mm: float = 0.2, dy_mm: float = 0.2, *,
          approach_mm: Optional[float] = None, force_N: Optional[float] = None,
          h_mm: Optional[np.ndarray] = None, material: MaterialPair | Material = STEEL,
          method: str = "cg", tol: float = 1e-8, max_iter: int = 2000, precondition: bool | str = "periodic",
          init: str = "auto", crop: bool = True, x0_mm: float = 0.0, y0_mm: float = 0.0,
          subpatch_y_mm: Sequence[float] = (), subpatch_factor: Sequence[float] = ()) -> KVMResult:
    """Frictionless normal contact on a rectangular grid (Kalker's variational method, docs/kvm.md).

    Parameters
    ----------
    z_mm : ndarray
        Undeformed normal distance z_wr (nx, ny) at the element centres, mm (axis 0 = x).
    dx_mm, dy_mm : float
        Element size, mm.
    approach_mm, force_N : float, optional
        The approach delta (mm) or the total normal force (N > 0).
    h_mm : ndarray, optional
        Alternatively the undeformed distance with delta already subtracted (h = z - delta); the
        approach is then reported as max(-h).  Give neither approach_mm nor force_N.
    material : MaterialPair or Material
        (wheel, rail) or one ``Material`` for both.
    method : str
        "cg" (preconditioned bound-constrained CG with DC-FFT) or "norm" (dense active set; <= 4096
        elements).
    tol : float
        Complementarity residual relative to the largest penetration.
    max_iter, precondition, init
        Iteration limit, preconditioner ("periodic", "padded", "none") and start (docs/kvm.md).
    crop : bool
        Solve on the bounding box of the interpenetration region only (exact for a prescribed
        approach: A >= 0 elementwise, so e >= h > 0 wherever h > 0).
    x0_mm, y0_mm : float
        Centre of element [0, 0], mm.
    subpatch_y_mm : sequence of float
        Sub-patch boundaries (lateral y, ascending, mm) of CONTACT's combined patch between D_COMB and
        D_SEP; empty: one body.
    subpatch_factor : sequence of float or (n, n) array_like
        The factors multiplying the elastic interaction between the sub-patches: one per boundary
        (neighbours only) or the full n x n matrix (``kvm.subpatch.interaction_matrix``).

    Returns
    -------
    KVMResult
        Pressure grid, mask, force, approach, p_max, area, per-strip edges, patches, status.

    Notes
    -----
    Malformed calls (empty grid, bad element size, both or neither load, unknown method) raise
    ValueError.  Non-finite gaps, a non-finite approach or a force <= 0 give status INVALID_INPUT;
    no interpenetration gives a valid zero-force result (status NO_CONTACT); a solver stopping
    above tol gives NOT_CONVERGED with the residual.
    """
    if method not in ("cg", "norm"):
        raise ValueError(f"unknown KVM method {method!r}; use 'cg' or 'norm'")
    if (z_mm is None) == (h_mm is None):
        raise ValueError("give exactly one of z_mm and h_mm")
    if h_mm is not None and (approach_mm is not None or force_N is not None):
        raise ValueError("with h_mm the approach is already included: give neither approach_mm nor force_N")
    if z_mm is not None and (approach_mm is None) == (force_N is None):
        raise ValueError("prescribe exactly one of approach_mm and force_N")
    if not (math.isfinite(dx_mm) and math.isfinite(dy_mm) and dx_mm > 0 and dy_mm > 0):
        raise ValueError(f"element size must be finite and > 0 mm, got {dx_mm} x {dy_mm}")
    grid = np.asarray(z_mm if z_mm is not None else h_mm, dtype=float)
    if grid.ndim != 2 or grid.size == 0:
        raise ValueError(f"the gap must be a non-empty 2-D grid, got shape {grid.shape}")
    if isinstance(material, Material):
        material = MaterialPair(material, material)
    nx, ny = grid.shape
    x = x0_mm + dx_mm * np.arange(nx)
    y = y0_mm + dy_mm * np.arange(ny)
    if not np.all(np.isfinite(grid)):
        bad = int(np.count_nonzero(~np.isfinite(grid)))
        return _invalid(f"{bad} non-finite gap values", grid.shape, x, y, dx_mm, dy_mm, method, material)
    if h_mm is not None:
        approach_mm = float(max(-grid.min(), 0.0))
        z = grid + approach_mm
    else:
        z = grid
    if force_N is not None and not (math.isfinite(force_N) and force_N > 0):
        return _invalid(f"prescribed force must be finite and > 0 N, got {force_N}", grid.shape, x, y,
                        dx_mm, dy_mm, method, material)
    if approach_mm is not None and not math.isfinite(approach_mm):
        return _invalid(f"approach {approach_mm} mm is not finite", grid.shape, x, y, dx_mm, dy_mm, method, material)

    p = np.zeros((nx, ny))
    force_mode = force_N is not None
    # --- potential-contact box
    if not force_mode:
        approach_mm = cast(float, approach_mm)  # approach mode: given
        pen = z - approach_mm < 0.0
        if not pen.any():
            res = _assemble(p, z - approach_mm, x, y, dx_mm, dy_mm, approach_mm, 0, 0.0, 0, True, method, material)
            res.status = ContactStatus.NO_CONTACT
            res.message = "no interpenetration: zero load"
            return res
    if crop and not force_mode:
        ii = np.flatnonzero(pen.any(axis=1))
        jj = np.flatnonzero(pen.any(axis=0))
        i0, i1 = _round_box(max(ii[0] - 1, 0), min(ii[-1] + 2, nx), nx)
        j0, j1 = _round_box(max(jj[0] - 1, 0), min(jj[-1] + 2, ny), ny)
    else:
        i0, i1, j0, j1 = 0, nx, 0, ny
    zc = np.ascontiguousarray(z[i0:i1, j0:j1])
    el = dx_mm * dy_mm
    out: NormOutcome | CGOutcome
    F_sub = interaction_matrix(subpatch_factor)
    if F_sub.shape[0] != len(subpatch_y_mm) + 1:
        raise ValueError(f"{len(subpatch_y_mm)} sub-patch boundaries need {len(subpatch_y_mm)} neighbour factors "
                         f"or a {len(subpatch_y_mm) + 1} x {len(subpatch_y_mm) + 1} matrix")

    def operator(nx_: int, ny_: int):
        base = influence_operator(nx_, ny_, dx_mm, dy_mm, material)
        if not len(subpatch_y_mm):
            return base
        lab = np.searchsorted(np.asarray(subpatch_y_mm, dtype=float), y[j0:j1])
        return SubpatchOperator(base, lab, F_sub)

    if method == "norm":
        if zc.size > MAX_DENSE_ELEMENTS:
            raise ValueError(f"NORM is dense: {zc.size} potential-contact elements exceed "
                             f"{MAX_DENSE_ELEMENTS}; use method='cg'")
        op = operator(zc.shape[0], zc.shape[1])
        out = norm_solve(op.dense(), zc, el, approach_mm=approach_mm, force_N=force_N,
                         max_iter=max_iter, tol=tol)
        matvecs = 0
    else:
        op = operator(zc.shape[0], zc.shape[1])
        out = bccg(op, zc, approach_mm=approach_mm, force_N=force_N, tol=tol, max_iter=max_iter,
                   precondition=precondition, init=init)
        matvecs = out.matvecs
    p[i0:i1, j0:j1] = out.p
    res = _assemble(p, z - out.approach_mm, x, y, dx_mm, dy_mm, out.approach_mm, out.iterations,
                    out.residual, matvecs, out.converged, method, material)
    res.subpatch = (tuple(subpatch_y_mm), tuple(map(tuple, F_sub)))
    return res


def _assemble(p, h, x, y, dx, dy, delta, iterations, residual, matvecs, converged, method, material) -> KVMResult:
    mask = p > 0.0
    patches, (xl, xr, xp) = _patches(p, mask, x, y, dx, dy)
    el = dx * dy
    status = ContactStatus.OK if converged else ContactStatus.NOT_CONVERGED
    msg = "" if converged else f"KVM {method} stopped after {iterations} iterations at residual {residual:.3g}"
    if converged and not mask.any():
        status = ContactStatus.NO_CONTACT
    return KVMResult(status=status, message=msg, method=method, pressure_MPa=p, contact=mask, x_mm=x, y_mm=y,
                     dx_mm=dx, dy_mm=dy, force_N=float(p.sum() * el), approach_mm=float(delta),
                     max_pressure_MPa=float(p.max()) if p.size else 0.0, area_mm2=float(mask.sum() * el),
                     x_left_mm=xl, x_right_mm=xr, x_pmax_mm=xp, patches=patches,
                     iterations=int(iterations), residual=float(residual), matvecs=int(matvecs), h_mm=h,
                     material=material)
