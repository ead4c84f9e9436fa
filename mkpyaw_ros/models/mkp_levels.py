"""The virtual-penetration levels of the MKP patches beyond the paper's one level eps*delta (Eq. (23)), in numba:
the coupled secondary rule for several basins of the gap (``coupled_levels``, docs/model-notes.md decision 10),
the residual-level rule for one basin (``residual_interpenetration``, decision 11) and ``mkp_solve`` =
``mkp_core.mkp_core`` with the latter.  Both measure the displacement the patches' own MKP pressure causes
(``weighted_strips`` and ``kernel.strip_sums``, Eqs. (32)-(33)).  Units: mm, N, MPa.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from numba import njit

from ..geometry.locus import FASTMATH
from .basins import basins_below
from .kernel import GAUSS, strip_integral, strip_sums
from .mkp_core import (M_S0, M_S1, M_YL, M_YM, M_YR, _interp_u, _legval_row, mkp_core, mkp_finish, mkp_patches,
                       run_ends, strip_rows)
from .workspace import mark, release, take

_T8, _W8, _T5, _W5, _T3, _W3 = GAUSS   # ``strip_integral``'s (unused) Gauss arguments, as module constants


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def weighted_strips(meta: np.ndarray, strips: np.ndarray, coefs: np.ndarray, y: np.ndarray, f: np.ndarray,
                    delta: float, ws: Optional[np.ndarray] = None) -> np.ndarray:
    """The strips of a solution of ``mkp_core`` as the rows of ``kernel.strip_sums`` with weights: (5, n_strips)
    = lo, hi, a, x_d (mm) and w_j = (delta - f(eta_j)) / I(eta_j) (dimensionless, I from the patch's Legendre
    series; 0 where I <= 0 or delta <= f), with which ``strip_sums`` gives the displacement (mm) the patches'
    pressure causes: u = sum_j w_j S_j (Eqs. (32)-(33), E* cancels).  In ``ws`` (``models.workspace``) when
    given."""
    y0 = y[0]
    idy = 1.0 / (y[1] - y[0])
    S = strip_rows(strips, strips.shape[0], 5, ws)
    for k in range(meta.shape[0]):
        yl = meta[k, M_YL]
        yr = meta[k, M_YR]
        for j in range(int(meta[k, M_S0]), int(meta[k, M_S1])):
            eta = strips[j, 2]
            t = (2.0 * eta - (yl + yr)) / (yr - yl)
            if t < -1.0:
                t = -1.0
            elif t > 1.0:
                t = 1.0
            I = _legval_row(coefs, k, t)
            dwr = delta - _interp_u(y0, idy, f, eta)
            if I > 0.0 and dwr > 0.0:
                S[4, j] = dwr / I
    return S


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def coupled_levels(y, xd, f, R, delta, eps, clip, correction, yaw, xd_scaled, strip_mm, min_strips, max_strips,
                   order, gl_t, gl_w, leg_T, E_star, bas, ws=None):
    """Per-point levels of secondary="coupled" for the basins ``bas`` (>= 2 rows of ``basins_below``):
    docs/model-notes.md decision 10 (pass 1 = the primary basin alone with eps*delta, then
    level f_o + eps (delta - u_p - f_o) on every other basin; empty array when pass 1 has no patch).  The
    levels in ``ws`` (``models.workspace``) when given, pass 1's arrays given back."""
    n = y.shape[0]
    kprim = 0
    for k in range(bas.shape[0]):
        if f[bas[k, 2]] < f[bas[kprim, 2]]:
            kprim = k
    lev = take(ws, n)
    lev[:] = -np.inf
    mk = mark(ws)
    for i in range(bas[kprim, 0], bas[kprim, 1]):
        lev[i] = eps * delta
    # pass 1 needs its strips and Legendre series only, not its force or p_max
    meta, strips, targets, coefs = mkp_patches(y, xd, f, R, delta, eps, clip, correction, yaw, xd_scaled, strip_mm,
                                               min_strips, max_strips, True, order, gl_t, gl_w, leg_T, E_star,
                                               lev, ws)
    if meta.shape[0] == 0:
        release(ws, mk)
        return lev[:0]
    S = weighted_strips(meta, strips, coefs, y, f, delta, ws)
    nb = bas.shape[0]
    T = take(ws, 3 * nb).reshape((3, nb))   # the other basins' minima (u_p there), in basin order without kprim
    m = 0
    for k in range(nb):
        if k != kprim:
            im = bas[k, 2]
            T[0, m] = y[im]
            T[1, m] = xd[im] if yaw else 0.0
            m += 1
    strip_sums(S, 0, S.shape[1], T, 0, m)
    m = 0
    for k in range(nb):
        if k == kprim:
            continue
        d_i = delta - T[2, m]
        m += 1
        fo = f[bas[k, 2]]
        if d_i > fo:
            for i in range(bas[k, 0], bas[k, 1]):
                lev[i] = fo + eps * (d_i - fo)
    release(ws, mk)
    return lev


#: where the residual interpenetration of the residual-level rule is evaluated (``residual_interpenetration``):
#: fractions of each interval from a patch's edge outward; one point per side (decision 11: 0.2, 0.4, 0.6, 0.8
#: and 0.2, 0.5 gave the same sweeps within 0.4 points of P(|e_N| <= 5 %) at 2.6 and 1.5 times its cost)
RESIDUAL_AT = (0.25,)
#: the residual-level rule's tolerance (fraction of delta): smaller overlaps leave the patches as they are; about
#: the model's own displacement error inside a patch (u + f - delta up to +-0.044 delta at S1002 Y = 1.5 mm;
#: decision 11: 0 / 0.025 / 0.05 measured on the full sweeps)
RESIDUAL_TOLERANCE = 0.05


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def residual_interpenetration(y: np.ndarray, xd: np.ndarray, f: np.ndarray, delta: float, meta: np.ndarray,
                              strips: np.ndarray, coefs: np.ndarray, yaw: bool, order: int,
                              tol: float, ws: Optional[np.ndarray] = None) -> float:
    """The largest residual interpenetration r = delta - f(y) - u(y) (mm) outside the patches of a
    ``mkp_core`` solution (patches in ascending y) less ``tol`` (mm): u is the displacement their MKP pressure
    causes at (x_d(y), y) (``weighted_strips``: u = sum_j w_j S_j, S_j the strip integral), sampled at the
    fractions RESIDUAL_AT of every interval between neighbouring patches and between the outer edges and the
    ends of the run of f < delta around the outer patches' minima; -inf when no interval is left.  r > 0: the
    surfaces still overlap there after the patches' deformation (docs/model-notes.md, decision 11).  Exact
    where the result is > 0; a point whose partial sum already shows r <= max(tol, the largest r so far) is
    left there (the result is then <= 0 or another point's; this early stop makes the pair-by-pair sum cheaper
    here than ``kernel.strip_sums``' vectorised one).  order: unused (``strip_integral``'s).  Its weights in
    ``ws`` (``models.workspace``) when given, and given back."""
    n = y.shape[0]
    y0 = y[0]
    idy = 1.0 / (y[1] - y[0])
    npch = meta.shape[0]
    k0 = min(max(int(round((meta[0, M_YM] - y0) * idy)), 0), n - 1)
    k1 = min(max(int(round((meta[npch - 1, M_YM] - y0) * idy)), 0), n - 1)
    ends_l, ends_r = run_ends(y, f, k0, delta)
    if k1 != k0:
        ends_r = run_ends(y, f, k1, delta)[1]
    best = -np.inf
    mk = mark(ws)
    S = take(ws, 0).reshape((5, 0))
    for g in range(npch + 1):
        e = meta[0, M_YL] if g == 0 else meta[g - 1, M_YR]     # from the patch edge ...
        d = ends_l if g == 0 else (ends_r if g == npch else meta[g, M_YL])    # ... outward
        if not (d < e if g == 0 else d > e):
            continue
        if S.shape[1] == 0:
            S = weighted_strips(meta, strips, coefs, y, f, delta, ws)
        ns = S.shape[1]
        for t in RESIDUAL_AT:
            q = e + (d - e) * t
            xq = _interp_u(y0, idy, xd, q) if yaw else 0.0
            # u summed from the nearest strip inward; every term is >= 0, so delta - f - (partial u) bounds r
            # from above: once it is below max(best, tol) the point cannot matter and the sum stops
            r = delta - _interp_u(y0, idy, f, q)
            stop = max(best, tol)
            for m in range(ns):
                j = ns - 1 - m if g == npch else m
                if S[4, j] != 0.0:
                    r -= S[4, j] * strip_integral(S[2, j], S[3, j] - xq, S[0, j] - q, S[1, j] - q, 0, _T8, _W8, _T5,
                                                  _W5, _T3, _W3)
                    if r <= stop:
                        break
            if r > best:
                best = r
    release(ws, mk)
    return best - tol


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def mkp_solve(y: np.ndarray, xd: np.ndarray, f: np.ndarray, R: np.ndarray, delta: float, eps: float,
              residual: float, clip: bool, correction: bool, yaw: bool, xd_scaled: bool, strip_mm: float,
              min_strips: int, max_strips: int, coupled: bool, order: int, gl_t: np.ndarray, gl_w: np.ndarray,
              leg_T: np.ndarray, E_star: float, lev: np.ndarray,
              ws: Optional[np.ndarray] = None):
    """``mkp_core`` with the residual-level rule (decision 11 of docs/model-notes.md; an extension of the
    paper, ``residual`` = its gain, 0 = off = the paper): when the patches lie at the uniform level eps*delta
    (one basin; ``coupled_levels``' per-basin levels stay as they are) and their pressure leaves the
    surfaces overlapping outside them by more than RESIDUAL_TOLERANCE delta (``residual_interpenetration``:
    the excess r, mm), they are solved again at the level eps (delta + residual r) (eps capped at 1): the
    virtual penetration is raised by eps times the overlap the patches' deformation does not relieve.  Same
    returns as ``mkp_core``.  The first solution's force, area and p_max (``mkp_finish``) are computed only
    when it is kept (the same numbers; a re-solved pose saves them).  ws: workspace of the returned arrays
    (``models.workspace``; None: allocated); a discarded first solution's arrays are given back (``lev`` must
    lie below them)."""
    mk = mark(ws)
    meta, strips, targets, coefs = mkp_patches(y, xd, f, R, delta, eps, clip, correction, yaw, xd_scaled, strip_mm,
                                               min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T, E_star,
                                               lev, ws)
    if residual > 0.0 and lev.shape[0] == 0 and meta.shape[0] > 0:
        r = residual_interpenetration(y, xd, f, delta, meta, strips, coefs, yaw, order,
                                      RESIDUAL_TOLERANCE * delta, ws)
        if r > 0.0:
            e2 = min(eps * (1.0 + residual * r / delta), 1.0)
            release(ws, mk)
            return mkp_core(y, xd, f, R, delta, e2, clip, correction, yaw, xd_scaled, strip_mm, min_strips,
                            max_strips, coupled, order, gl_t, gl_w, leg_T, E_star, lev, ws)
    mkp_finish(y, f, R, delta, clip, gl_w, E_star, meta, strips, targets, coefs)
    return meta, strips, targets, coefs


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def mkp_solve_rules(y: np.ndarray, xd: np.ndarray, f: np.ndarray, R: np.ndarray, delta: float, eps: float,
                    residual: float, clip: bool, correction: bool, yaw: bool, xd_scaled: bool, strip_mm: float,
                    min_strips: int, max_strips: int, coupled: bool, order: int, gl_t: np.ndarray,
                    gl_w: np.ndarray, leg_T: np.ndarray, E_star: float, prominence: float,
                    merge_steps: float, ws: Optional[np.ndarray] = None):
    """``mkp_solve`` after the levels of secondary="coupled" when prominence > 0 (mm; ``basins_below`` with
    minima closer than ``merge_steps`` grid steps and a barrier below eps*delta merged, then ``coupled_levels``
    for two basins or more); prominence 0: the paper's one level.  Same returns as ``mkp_core``, in ``ws``
    (``models.workspace``) when given."""
    lev = take(ws, 0)
    if prominence > 0.0:   # secondary="coupled" (decision 10)
        bas = basins_below(f, delta, prominence, eps * delta, merge_steps, ws)
        if bas.shape[0] > 1:
            lev = coupled_levels(y, xd, f, R, delta, eps, clip, correction, yaw, xd_scaled, strip_mm, min_strips,
                                 max_strips, order, gl_t, gl_w, leg_T, E_star, bas, ws)
    return mkp_solve(y, xd, f, R, delta, eps, residual, clip, correction, yaw, xd_scaled, strip_mm, min_strips,
                     max_strips, coupled, order, gl_t, gl_w, leg_T, E_star, lev, ws)


__all__ = ["coupled_levels", "mkp_solve", "mkp_solve_rules", "residual_interpenetration", "weighted_strips",
           "RESIDUAL_AT", "RESIDUAL_TOLERANCE"]
