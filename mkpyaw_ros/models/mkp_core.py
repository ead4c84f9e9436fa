"""Numba core of MKP / MKP-YAW for one wheel (Eqs. (21)-(35), docs/model-notes.md): patches, correction, clip, strips,
kernel at Gauss-Legendre targets, force, area and p_max in one compiled call (no Python per strip).

Same mathematics as the numpy oracle ``models.reference`` (``build_patches`` + ``kernel_I``); the tests
check that both agree.  Called through ``models.mkp_solver``; the levels beyond the paper's eps*delta are
``models.mkp_levels``, the one-call wheel step ``models.mkp_wheel``.  Units: mm, N, MPa.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from numba import njit

from ..geometry.gap import x_curvature
# FASTMATH: LLVM fast-math flags that keep NaN / inf semantics
from ..geometry.locus import FASTMATH
from .basins import runs_below
from .kernel import strip_sums
from .workspace import mark, release, take, take_int, take_zeros


# meta columns of one patch
(M_YL, M_YR, M_YM, M_ALPHA, M_GAMMA, M_YBL, M_YBR, M_N, M_PMAX, M_YPM, M_AREA, M_TOUCH, M_S0, M_S1, M_T0, M_T1,
 M_LEV) = range(17)
N_META = 17


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _interp_u(y0: float, idy: float, arr: np.ndarray, q: float) -> float:
    """Linear interpolation on the uniform grid y0 + k dy (idy = 1/dy), clamped at the ends."""
    n = arr.shape[0]
    s = (q - y0) * idy
    if s <= 0.0:
        return arr[0]
    if s >= n - 1:
        return arr[n - 1]
    k = int(s)
    t = s - k
    return arr[k] * (1.0 - t) + arr[k + 1] * t


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, inline="always")
def _a_dw(y0, idy, f, R, q, delta, level, ym, alpha, gamma, ybl, ybr, clip):
    """Corrected half-length a(q) (Eq. 25 with the A.6 clip), mm, and the compressed gap delta - f(q), mm
    (the clip's and the pressure's, Eq. 33, one interpolation).

    The four interpolations run unconditionally: an array read only on a branch of this inlined function
    makes numba keep an atomic incref/decref pair per call (~10 ns, more than the reads; docs/table.md "Eighth
    pass")."""
    s = ym + (q - ym) / gamma
    fs = _interp_u(y0, idy, f, s)
    Rs = _interp_u(y0, idy, R, s)
    fq = _interp_u(y0, idy, f, q)
    Rq = _interp_u(y0, idy, R, q)
    a = 0.0
    if ybl <= s <= ybr:
        g = level - fs
        if g > 0.0:
            a = alpha * math.sqrt(2.0 * Rs * g)
    dw = delta - fq
    if clip and a > 0.0:
        c = math.sqrt(2.0 * Rq * dw) if dw > 0.0 else 0.0
        if c < a:
            a = c
    return a, dw


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, inline="always")
def _a_of(y0, idy, f, R, q, delta, level, ym, alpha, gamma, ybl, ybr, clip):
    """Corrected half-length a(q) (Eq. 25 with the A.6 clip), mm."""
    return _a_dw(y0, idy, f, R, q, delta, level, ym, alpha, gamma, ybl, ybr, clip)[0]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _beta0(r):
    if r < 1e-6:
        r = 1e-6
    if r > 1.0:
        r = 1.0
    return 1.0 / (0.5837 * r - 0.1053 * r * r + 0.5184 * math.sqrt(r))


_INVK = 1.0 / np.maximum(np.arange(64, dtype=np.float64), 1.0)   # 1/k for the Legendre recurrence


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _legval_row(coefs, r, t):
    """Legendre series sum c_k P_k(t) of row r of coefs (no row view: each view is a reference count pair
    inside the callers' loops)."""
    n = coefs.shape[1]
    p0 = 1.0
    s = coefs[r, 0]
    if n == 1:
        return s
    p1 = t
    s += coefs[r, 1] * p1
    for k in range(2, n):
        p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) * _INVK[k]
        s += coefs[r, k] * p2
        p0, p1 = p1, p2
    return s


#: the p_max search's sub-samples: SUB_PER_STRIP per strip at fixed fractions; with the fixed strip count
#: (strip_mm < 0, the default 16) their normalised positions t = -1 + (SUB_PER_STRIP j + m + 1/2) /
#: (SUB_PER_STRIP nst / 2) are fixed, so P_k(t) is a table (``_sub_legendre``) instead of a recurrence per sample
SUB_PER_STRIP = 4
SUB_TABLE_STRIPS = 16
SUB_TABLE_TERMS = 16


def _sub_legendre(nst: int, nterms: int) -> np.ndarray:
    """P_k(t_q), k < nterms, at the nst * SUB_PER_STRIP sub-sample positions of a patch of nst equal strips
    (numpy's Legendre Vandermonde matrix, as ``legendre_transform``)."""
    nq = nst * SUB_PER_STRIP
    t = -1.0 + (np.arange(nq) + 0.5) / (0.5 * nq)
    return np.ascontiguousarray(np.polynomial.legendre.legvander(t, nterms - 1))


_PSUB = _sub_legendre(SUB_TABLE_STRIPS, SUB_TABLE_TERMS)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, inline="always")
def run_ends(y: np.ndarray, f: np.ndarray, k: int, delta: float) -> tuple:
    """Ends (mm) of the run of f < delta around grid index k: the linear crossings of f = delta, or the axis'
    ends where the run reaches them (the compressed-state clip, A.6; the residual-level rule's tails)."""
    n = y.shape[0]
    dy = y[1] - y[0]
    kl = k
    while kl > 0 and f[kl - 1] < delta:
        kl -= 1
    kr = k
    while kr < n - 1 and f[kr + 1] < delta:
        kr += 1
    ydl = y[kl - 1] + (delta - f[kl - 1]) / (f[kl] - f[kl - 1]) * dy if kl > 0 else y[0]
    ydr = y[kr] + (delta - f[kr]) / (f[kr + 1] - f[kr]) * dy if kr < n - 1 else y[n - 1]
    return ydl, ydr


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, inline="always")
def strip_rows(strips: np.ndarray, ns: int, rows: int, ws: Optional[np.ndarray] = None) -> np.ndarray:
    """The first ns strips (rows of (lo, hi, eta, a, x_d), mm) as the rows lo, hi, a, x_d of ``kernel.strip_sums``:
    (rows, ns), rows 4, or 5 with a fifth row (the weights) set to 0; in ``ws`` (``models.workspace``) when
    given."""
    S = take(ws, rows * ns).reshape((rows, ns))
    for j in range(ns):
        S[0, j] = strips[j, 0]
        S[1, j] = strips[j, 1]
        S[2, j] = strips[j, 3]
        S[3, j] = strips[j, 4]
        if rows > 4:
            S[4, j] = 0.0
    return S


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def mkp_patches(y: np.ndarray, xd: np.ndarray, f: np.ndarray, R: np.ndarray, delta: float, eps: float,
                clip: bool, correction: bool, yaw: bool, xd_scaled: bool, strip_mm: float, min_strips: int,
                max_strips: int, coupled: bool, order: int, gl_t: np.ndarray, gl_w: np.ndarray, leg_T: np.ndarray,
                E_star: float, lev: np.ndarray, ws: Optional[np.ndarray] = None):
    """The patches of ``mkp_core`` without their force, area and p_max (``mkp_finish``): the intervals below
    the level, the corrected half-lengths (Eqs. (25), (A1)-(A6)), the strips, the kernel sums I at the targets
    (Eq. (35)), the pressure factors q and the Legendre series of I.  What the levels' rules need to measure a
    solution's displacement (``mkp_levels``) before they decide whether to keep it.  Same arguments and
    returns as ``mkp_core``, the meta columns M_N, M_PMAX, M_YPM and M_AREA left 0.  The arrays come from ``ws``
    (``models.workspace``) when it is given; the caller's mark gives them back."""
    n = y.shape[0]
    y0 = y[0]
    dy = y[1] - y[0]
    idy = 1.0 / dy
    level0 = eps * delta
    uselev = lev.shape[0] == n
    # 1. intervals where f < eps*delta (or f < lev)
    starts = take_int(ws, n)
    ends = take_int(ws, n)
    npch = 0
    i = 0
    while i < n:
        if f[i] < (lev[i] if uselev else level0):
            j = i
            while j + 1 < n and f[j + 1] < (lev[j + 1] if uselev else level0) and (not uselev or lev[j + 1] == lev[i]):
                j += 1
            starts[npch] = i
            ends[npch] = j
            npch += 1
            i = j + 1
        else:
            i += 1
    ntp = gl_t.shape[0]
    meta = take_zeros(ws, npch * N_META).reshape((npch, N_META))
    cap = max_strips              # strips per patch at most (a fixed count: exactly that, see nst below)
    if strip_mm <= 0.0:
        cap = min(max(int(-strip_mm), min_strips), max_strips)
    strips = take_zeros(ws, npch * cap * 5).reshape((npch * cap, 5))
    targets = take_zeros(ws, npch * ntp * 3).reshape((npch * ntp, 3))
    coefs = take_zeros(ws, npch * ntp).reshape((npch, ntp))
    ns = 0
    nt = 0
    kp = 0
    for p in range(npch):
        i0, i1 = starts[p], ends[p]
        level = lev[i0] if uselev else level0
        # edges: where f crosses the level (a run of a per-basin level may end at a basin boundary
        # with f still below it: then the edge is the boundary node, fraction clamped to [0, 1])
        if i0 > 0:
            fr = (level - f[i0 - 1]) / (f[i0] - f[i0 - 1]) if f[i0 - 1] >= level else 1.0
            ybl = y[i0 - 1] + min(max(fr, 0.0), 1.0) * dy
        else:
            ybl = y[0]
        if i1 < n - 1:
            fr = (level - f[i1]) / (f[i1 + 1] - f[i1]) if f[i1 + 1] >= level else 0.0
            ybr = y[i1] + min(max(fr, 0.0), 1.0) * dy
        else:
            ybr = y[n - 1]
        if not ybr > ybl:
            continue
        k = i0
        for m in range(i0, i1 + 1):
            if f[m] < f[k]:
                k = m
        ym = y[k]
        fm = f[k]
        if 0 < k < n - 1:
            fa, fb, fc = f[k - 1], f[k], f[k + 1]
            den = fa - 2.0 * fb + fc
            if den > 0.0:
                s = 0.5 * (fa - fc) / den
                if -1.0 <= s <= 1.0:
                    ym = y[k] + s * dy
                    fm = fb - 0.25 * (fa - fc) * s
        # 2. correction (A1)-(A5)
        Rm = _interp_u(y0, idy, R, ym)
        L = 2.0 * math.sqrt(max(2.0 * Rm * (level - fm), 0.0))
        W = ybr - ybl
        alpha = 1.0
        gamma = 1.0
        if correction and L > 0.0 and W > 0.0:
            qq = W / L
            if qq <= 1.0:
                beta = _beta0(qq * qq)
            else:
                beta = 1.0 / _beta0(1.0 / (qq * qq))
            alpha = math.sqrt(beta * W / L)
            gamma = 1.0 / alpha
        yl = ym + gamma * (ybl - ym)
        yr = ym + gamma * (ybr - ym)
        if yl < y[0]:
            yl = y[0]
        if yr > y[n - 1]:
            yr = y[n - 1]
        # 3. compressed-state clip: y-range inside the interval of f < delta around y_m
        if clip:
            ydl, ydr = run_ends(y, f, k, delta)
            if ydl > yl:
                yl = ydl
            if ydr < yr:
                yr = ydr
        if not yr > yl:
            continue
        nst = int(math.ceil((yr - yl) / strip_mm)) if strip_mm > 0.0 else int(-strip_mm)
        if nst < min_strips:
            nst = min_strips
        if nst > max_strips:
            nst = max_strips
        h = (yr - yl) / nst
        s0 = ns
        for j in range(nst):
            lo = yl + j * h
            hi = yl + (j + 1) * h
            if j == nst - 1:
                hi = yr
            eta = 0.5 * (lo + hi)
            strips[ns, 0] = lo
            strips[ns, 1] = hi
            strips[ns, 2] = eta
            strips[ns, 3] = _a_of(y0, idy, f, R, eta, delta, level, ym, alpha, gamma, ybl, ybr, clip)
            if yaw:
                qx = ym + (eta - ym) / gamma if xd_scaled else eta
                strips[ns, 4] = _interp_u(y0, idy, xd, qx)
            ns += 1
        t0 = nt
        for j in range(ntp):
            tq = 0.5 * (yl + yr) + 0.5 * (yr - yl) * gl_t[j]
            targets[nt, 0] = tq
            nt += 1
        meta[kp, M_YL] = yl
        meta[kp, M_YR] = yr
        meta[kp, M_YM] = ym
        meta[kp, M_ALPHA] = alpha
        meta[kp, M_GAMMA] = gamma
        meta[kp, M_YBL] = ybl
        meta[kp, M_YBR] = ybr
        meta[kp, M_LEV] = level
        meta[kp, M_TOUCH] = 1.0 if (i0 == 0 or i1 == n - 1) else 0.0
        meta[kp, M_S0] = s0
        meta[kp, M_S1] = ns
        meta[kp, M_T0] = t0
        meta[kp, M_T1] = nt
        kp += 1
    meta = meta[:kp]
    # 4. kernel at the targets, summed over the strips of all patches (Eq. 35) or of the own patch (``strip_sums``
    # on the strips' rows and the targets' positions; a patch's strips follow the previous patch's; both given back
    # at the end)
    mk = mark(ws)
    S = strip_rows(strips, ns, 4, ws)
    T = take(ws, 3 * nt).reshape((3, nt))
    for p in range(kp):
        ym, gamma = meta[p, M_YM], meta[p, M_GAMMA]
        t0, t1 = int(meta[p, M_T0]), int(meta[p, M_T1])
        for it in range(t0, t1):
            ty = targets[it, 0]
            T[0, it] = ty
            if yaw:
                qx = ym + (ty - ym) / gamma if xd_scaled else ty
                T[1, it] = _interp_u(y0, idy, xd, qx)
            else:
                T[1, it] = 0.0
        strip_sums(S, 0 if coupled else int(meta[p, M_S0]), ns if coupled else int(meta[p, M_S1]), T, t0, t1)
        for it in range(t0, t1):
            ty = targets[it, 0]
            s = T[2, it]
            targets[it, 1] = s
            dwr = delta - _interp_u(y0, idy, f, ty)
            targets[it, 2] = math.pi * E_star * dwr / s if (s > 0.0 and dwr > 0.0) else 0.0
        # the Legendre series of I
        for kk in range(ntp):
            c = 0.0
            for j in range(ntp):
                c += leg_T[kk, j] * targets[t0 + j, 1]
            coefs[p, kk] = c
    release(ws, mk)
    return meta, strips[:ns], targets[:nt], coefs[:kp]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def mkp_finish(y: np.ndarray, f: np.ndarray, R: np.ndarray, delta: float, clip: bool, gl_w: np.ndarray,
               E_star: float, meta: np.ndarray, strips: np.ndarray, targets: np.ndarray, coefs: np.ndarray) -> None:
    """Step 5 of ``mkp_core`` on a solution of ``mkp_patches`` (in place, meta columns M_N, M_PMAX, M_YPM,
    M_AREA): per patch the force N (N, Gauss-Legendre in y of pi/2 q(y) a(y)^2, Eq. (34)), the area (mm^2) and
    p_max (MPa) with its y (mm) on 4 sub-samples per strip (p = pi E* (delta - f) a / I, Eq. (33))."""
    y0 = y[0]
    idy = 1.0 / (y[1] - y[0])
    ntp = gl_w.shape[0]
    for p in range(meta.shape[0]):
        ylp, yrp, ym, alpha, gamma = meta[p, M_YL], meta[p, M_YR], meta[p, M_YM], meta[p, M_ALPHA], meta[p, M_GAMMA]
        level = meta[p, M_LEV]
        t0 = int(meta[p, M_T0])
        half = 0.5 * (yrp - ylp)
        N = 0.0
        for j in range(ntp):
            it = t0 + j
            a = _a_of(y0, idy, f, R, targets[it, 0], delta, level, ym, alpha, gamma, meta[p, M_YBL], meta[p, M_YBR],
                      clip)
            N += gl_w[j] * half * targets[it, 2] * a * a
        meta[p, M_N] = 0.5 * math.pi * N
        area = 0.0
        pmax = 0.0
        ypm = ym
        s0p, s1p = int(meta[p, M_S0]), int(meta[p, M_S1])
        table = s1p - s0p == SUB_TABLE_STRIPS and ntp <= SUB_TABLE_TERMS
        ybl, ybr = meta[p, M_YBL], meta[p, M_YBR]
        for js in range(s0p, s1p):
            lo, hi = strips[js, 0], strips[js, 1]
            hs = (1.0 / SUB_PER_STRIP) * (hi - lo)
            for m in range(SUB_PER_STRIP):
                yq = lo + (m + 0.5) * hs
                a, dwr = _a_dw(y0, idy, f, R, yq, delta, level, ym, alpha, gamma, ybl, ybr, clip)
                area += 2.0 * a * hs
                if a > 0.0:
                    if table:
                        row = SUB_PER_STRIP * (js - s0p) + m
                        Iq = 0.0
                        for k in range(ntp):
                            Iq += coefs[p, k] * _PSUB[row, k]
                    else:
                        Iq = _legval_row(coefs, p, (2.0 * yq - (ylp + yrp)) / (yrp - ylp))
                    if Iq > 0.0 and dwr > 0.0:
                        pq = math.pi * E_star * dwr * a / Iq
                        if pq > pmax:
                            pmax = pq
                            ypm = yq
        meta[p, M_AREA] = area
        meta[p, M_PMAX] = pmax
        meta[p, M_YPM] = ypm


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def mkp_core(y: np.ndarray, xd: np.ndarray, f: np.ndarray, R: np.ndarray, delta: float, eps: float,
             clip: bool, correction: bool, yaw: bool, xd_scaled: bool, strip_mm: float, min_strips: int,
             max_strips: int, coupled: bool, order: int, gl_t: np.ndarray, gl_w: np.ndarray, leg_T: np.ndarray,
             E_star: float, lev: np.ndarray, ws: Optional[np.ndarray] = None):
    """The MKP patches of one main axis (``mkp_patches``) with their force, area and p_max (``mkp_finish``).
    lev: per-point virtual-penetration level (empty: eps*delta everywhere, the paper).  ws: workspace of the
    returned arrays (``models.workspace``; None: allocated).
    Returns (meta[np, 17], strips[ns, 5] = (lo, hi, eta, a, xd), targets[nt, 3] = (ty, I, q), coef[np, nt_p])."""
    meta, strips, targets, coefs = mkp_patches(y, xd, f, R, delta, eps, clip, correction, yaw, xd_scaled, strip_mm,
                                               min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T, E_star,
                                               lev, ws)
    mkp_finish(y, f, R, delta, clip, gl_w, E_star, meta, strips, targets, coefs)
    return meta, strips, targets, coefs


N_RADIUS_SAMPLES = 7   # points per run of f < delta where the x-curvature of the 3-D gap is sampled


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def radius_sample_indices(i0: int, i1: int, ws: Optional[np.ndarray] = None) -> np.ndarray:
    """The distinct grid indices i0 + round(k (i1 - i0) / 6), k = 0..6, of a run [i0, i1] (in ``ws``,
    ``models.workspace``, when given)."""
    n = N_RADIUS_SAMPLES
    out = take_int(ws, n)
    m = 0
    for k in range(n):
        i = i0 + (2 * k * (i1 - i0) + (n - 1)) // (2 * (n - 1))
        if m == 0 or i != out[m - 1]:
            out[m] = i
            m += 1
    return out[:m]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def gap_radius_scale(y, xd, f, R, Rn, delta, h_mm, mirror, xO, yO, dzO, theta_k, Y, Zc, phi, psi,
                     w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw):
    """R(y) of Eq. (24) from the 3-D gap (decision 1 of docs/model-notes.md), in place: on every run
    f < delta, R = Rn / rho with rho = the (delta - f)-weighted mean over the ``radius_sample_indices`` of
    c Rn, c = the x-curvature of the gap at (x_d(y), y) (``gap3d.x_curvature``, spacing h_mm); Rn =
    R_w / cos(theta_c).  Points without a finite positive curvature are left out; no usable point: R
    unchanged on that run."""
    runs = runs_below(f, delta)
    for j in range(runs.shape[0]):
        i0, i1 = runs[j, 0], runs[j, 1]
        idx = radius_sample_indices(i0, i1)
        m = idx.shape[0]
        xc = np.empty(m)
        yc = np.empty(m)
        for q in range(m):
            xc[q] = xd[idx[q]]
            yc[q] = -y[idx[q]] if mirror else y[idx[q]]
        curv = np.empty(m)
        x_curvature(xc, yc, h_mm, xO, yO, dzO, theta_k, Y, Zc, phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz,
                    axis_y, axis_yw, curv)
        sw = 0.0
        swr = 0.0
        for q in range(m):
            c = curv[q]
            if c > 0.0 and math.isfinite(c):
                wq = delta - f[idx[q]]
                if wq > 0.0:
                    sw += wq
                    swr += wq * c * Rn[idx[q]]
        if sw > 0.0 and swr > 0.0:
            rho = swr / sw
            for i in range(i0, i1 + 1):
                R[i] = Rn[i] / rho


def legendre_transform(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes/weights on [-1, 1] and the matrix T with coef = T @ values (exact interpolation)."""
    t, w = np.polynomial.legendre.leggauss(n)
    V = np.polynomial.legendre.legvander(t, n - 1)
    T = ((2.0 * np.arange(n) + 1.0) / 2.0)[:, None] * (V * w[:, None]).T
    return t, w, np.ascontiguousarray(T)


__all__ = ["mkp_core", "mkp_patches", "mkp_finish", "legendre_transform", "N_META"]
