"""Wang's contact locus, Eq. (8)-(10), and its analysis along one wheel (numba kernels).

All kernels work on a RIGHT-hand wheel (lateral wheel coordinate y_w > 0 on the right wheel, + toward
its field side); the left wheel is evaluated as the mirror image (see ``track``).  Units: mm, rad.

Locus, docs/geometry.md (signed convention tan(delta_w) = -dR_w/dy_w), with the axle direction of Eq. (9)
l = (-cos(phi) sin(psi), cos(phi) cos(psi), sin(phi)) and S = sqrt(1 - l_x^2 (1 + t^2)):

    x_d0 = l_x (y_w - R t)
    y_d0 = y_w l_y + Y_w + R/(1 - l_x^2) (l_x^2 l_y t - l_z S)
    z_d0 = y_w l_z + Z_c + R/(1 - l_x^2) (l_x^2 l_z t + l_y S)          (Z_c = -R0 + Z_w, z down)

Vertical separation along the locus (docs/geometry.md): dz(y_w) = z_r(y_d0) - z_d0 (> 0: gap).
Points whose normal cannot be perpendicular to x0 (S^2 <= 0, |t| > 1/|l_x|, i.e. near-vertical faces
at yaw) and points beyond the placed rail table get dz = +inf.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["axle_direction", "normal_angle", "locus_points", "locus_range", "wheel_kernel", "wheel_analysis",
           "min_separation", "INFO_FIELDS"]

BIG = np.inf
# LLVM fast-math flags that keep NaN/inf semantics (the kernels use inf as "no rail here")
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@njit(cache=True, inline="always")
def _axle(phi: float, psi: float):
    cphi = math.cos(phi)
    return -cphi * math.sin(psi), cphi * math.cos(psi), math.sin(phi)


@njit(cache=True, inline="always")
def _kernel_frame(phi: float, psi: float, r0: float, rstep: float, nr: int):
    """Per-pose constants of the locus loops: (l_x, l_y, l_z) of Eq. (9), l_x^2, 1/(1 - l_x^2), and the
    rail table's last lateral y0 (mm) and 1/step (1/mm)."""
    lx, ly, lz = _axle(phi, psi)
    lx2 = lx * lx
    return lx, ly, lz, lx2, 1.0 / (1.0 - lx2), r0 + rstep * (nr - 1), 1.0 / rstep


def axle_direction(phi_rad: float, psi_rad: float) -> tuple[float, float, float]:
    """Direction cosines of the axle in track axes, Eq. (9) of Sun et al. (2020).

    Parameters
    ----------
    phi_rad, psi_rad : float
        Roll and yaw (rad).

    Returns
    -------
    tuple of float
        (l_x, l_y, l_z).
    """
    return _axle(phi_rad, psi_rad)


@njit(cache=True, inline="always")
def _normal_angle(t, phi, psi):
    """Inclination (rad) of the wheel surface normal at a locus point in the y0-z0 plane:
    atan2(n_y, n_z) with n = r + t l (the locus normal has n_x = 0).  Equals delta_w - phi exactly at
    zero yaw; at yaw it is atan(t / S) - phi to first order in phi (S of Eq. (8))."""
    lx, ly, lz = _axle(phi, psi)
    lx2 = lx * lx
    s2 = 1.0 - lx2 * (1.0 + t * t)
    if s2 <= 0.0:
        return np.nan
    S = math.sqrt(s2)
    inv = 1.0 / (1.0 - lx2)
    ry = inv * (lx2 * ly * t - lz * S)
    rz = inv * (lx2 * lz * t + ly * S)
    return math.atan2(ry + t * ly, rz + t * lz)


def normal_angle(t, phi_rad: float, psi_rad: float) -> np.ndarray:
    """Contact-plane inclination at locus points (vectorised ``_normal_angle``).

    Parameters
    ----------
    t : array_like
        tan(delta_w) of the locus points.
    phi_rad, psi_rad : float
        Roll and yaw (rad).

    Returns
    -------
    ndarray
        atan2(n_y, n_z) (rad) of the wheel's surface normal; NaN where no locus point exists.
    """
    t = np.asarray(t, dtype=float)
    lx, ly, lz = _axle(phi_rad, psi_rad)
    lx2 = lx * lx
    s2 = 1.0 - lx2 * (1.0 + t * t)
    S = np.sqrt(np.where(s2 > 0, s2, np.nan))
    inv = 1.0 / (1.0 - lx2)
    ry = inv * (lx2 * ly * t - lz * S)
    rz = inv * (lx2 * lz * t + ly * S)
    return np.arctan2(ry + t * ly, rz + t * lz)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def locus_points(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz):
    """Wang's contact locus, Eq. (8)-(10), and the vertical separation at every profile point.

    Parameters
    ----------
    yw, R, t : ndarray
        Wheel lateral coordinate (mm, from the wheelset centre), rolling radius (mm) and
        tan(delta_w) = -dR/dy_w of each profile point.
    Y, Zc, phi, psi : float
        Wheelset centre (y0, z0) (mm), roll and yaw (rad).
    r0, rstep, rz : float, float, ndarray
        Rail table z_r(y0 = r0 + i*rstep) (mm).
    xd0, yd0, zd0, dz : ndarray
        Output: locus points (track frame, mm) and vertical separation (mm; +inf off the rail).
    """
    locus_range(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz, 0, yw.size)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def locus_range(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz, i0, i1):
    """``locus_points`` on the profile points i0 <= i < i1 only (the same arrays, no views)."""
    lx, ly, lz, lx2, inv, ylast, invstep = _kernel_frame(phi, psi, r0, rstep, rz.size)
    for i in range(i0, i1):
        ti = t[i]
        Ri = R[i]
        s2 = 1.0 - lx2 * (1.0 + ti * ti)
        if s2 <= 0.0:
            xd0[i] = np.nan
            yd0[i] = np.nan
            zd0[i] = np.nan
            dz[i] = BIG
            continue
        S = math.sqrt(s2)
        k = Ri * inv
        xd0[i] = lx * (yw[i] - Ri * ti)
        y = yw[i] * ly + Y + k * (lx2 * ly * ti - lz * S)
        z = yw[i] * lz + Zc + k * (lx2 * lz * ti + ly * S)
        yd0[i] = y
        zd0[i] = z
        if y < r0 or y >= ylast:
            dz[i] = BIG
            continue
        u = (y - r0) * invstep
        j = int(u)
        w = u - j
        dz[i] = rz[j] + w * (rz[j + 1] - rz[j]) - z


# indices into the info vector filled by wheel_kernel
INFO_FIELDS = ("ok", "i0", "lo", "hi", "yw_c", "x_c", "y_c", "z_c", "dz_c", "t_c", "R_c", "theta_c",
               "k_first", "n_axis", "k0", "edge", "n_minima")


@njit(cache=True, inline="always")
def _refine(dz, i):
    """Parabolic vertex through (i-1, i, i+1): offset u in (-0.5, 0.5) and the vertex value."""
    a = dz[i - 1]
    b = dz[i]
    c = dz[i + 1]
    den = a - 2.0 * b + c
    if den <= 0.0 or not math.isfinite(den):
        return 0.0, b
    u = 0.5 * (a - c) / den
    if u > 0.5:
        u = 0.5
    elif u < -0.5:
        u = -0.5
    return u, b - 0.25 * (a - c) * u


@njit(cache=True, inline="always")
def _lin(a, i, u):
    """Linear interpolation of a at fractional index i + u (u in [-0.5, 0.5])."""
    if u >= 0.0:
        return a[i] + u * (a[i + 1] - a[i])
    return a[i] + u * (a[i] - a[i - 1])


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def min_separation(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz):
    """Smallest vertical separation along the locus, refined by a parabola (the rigid-contact solver's).

    Parameters
    ----------
    yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz
        As ``locus_points`` (the last four are work buffers).

    Returns
    -------
    float
        min dz (mm); +inf when nothing lies over the rail."""
    locus_points(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz)
    i0 = -1
    best = np.inf
    for i in range(yw.size):
        if dz[i] < best:
            best = dz[i]
            i0 = i
    if i0 <= 0 or i0 >= yw.size - 1:
        return best
    if not (math.isfinite(dz[i0 - 1]) and math.isfinite(dz[i0 + 1])):
        return best
    u, v = _refine(dz, i0)
    return v


# rows of the work buffer / the axis buffer / the minima buffer of wheel_kernel
W_XD0, W_YD0, W_ZD0, W_DZ = 0, 1, 2, 3
A_Y, A_XD, A_F, A_RW, A_T, A_YW = 0, 1, 2, 3, 4, 5
M_YW, M_X, M_Y, M_Z, M_DZ, M_T, M_R, M_I, M_ZR = 0, 1, 2, 3, 4, 5, 6, 7, 8


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def wheel_kernel(prof, rz, par, work, axis, mins, info):
    """Fused per-pose step for one (right-hand) wheel: locus, separation, initial and further contact
    points, main axis on the uniform grid.  No allocation: results go to preallocated buffers.

    prof[3, n]: y_w, R_w, t = tan(delta_w) of the profile points.  rz: rail table.
    par: (Y, Zc, phi, psi, r0, rstep, dy, threshold, forced[, basin_lo, basin_hi[, span, level[, deep]]]): forced >= 0
    puts the origin at that profile index (a contact point in its own plane) and limits the axis to its
    basin of dz: between basin_lo and basin_hi (profile indices) when given (>= 0), else up to the
    nearest maxima of dz on both sides.  span 1 / 2 (the hot path): on a monotone locus only the axis nodes
    that can have f below an approach ``level`` (mm, in the plane) / dz below the absolute ``level`` are
    built, the others get f = +inf (``_node_span``).  deep > 0 (the hot path's per-region search in mode
    "penetration"): the further minima are searched within deep x the pose's own approach a = -dz_c cos(theta_c)
    (mm, in the plane) where a exceeds the threshold, within the threshold otherwise (one pass instead of a
    second one at the deeper threshold; with threshold = deep x a already it changes nothing).
    work[4, n]: x_d0, y_d0, z_d0, dz.  axis[6, n]: y, x_d, f, R_w, t, y_w on the axis grid
    (first ``info[13]`` columns).  mins[n, 9]: (y_w, x0, y0, z0, dz, t, R_w, index, z_r) of the
    minima (first row the global one; ``info[16]`` rows).  info[17]: see INFO_FIELDS (+ n_minima).
    """
    yw = prof[0]
    R = prof[1]
    t = prof[2]
    xd0 = work[0]
    yd0 = work[1]
    zd0 = work[2]
    dz = work[3]
    Y = par[0]
    Zc = par[1]
    phi = par[2]
    psi = par[3]
    r0 = par[4]
    rstep = par[5]
    dy = par[6]
    threshold = par[7]
    forced = int(par[8]) if par.size > 8 else -1
    n = yw.size
    lx, ly, lz, lx2, inv, ylast, invstep = _kernel_frame(phi, psi, r0, rstep, rz.size)
    alz = abs(lz)
    i0 = -1
    best = np.inf
    for i in range(n):
        ti = t[i]
        Ri = R[i]
        yi = yw[i]
        # cheap rejection of points far from the rail (bound on the bracket term of y_d0)
        yapp = yi * ly + Y
        marg = Ri * inv * (lx2 * abs(ti) + alz) + 1.0
        if yapp + marg < r0 or yapp - marg > ylast:
            dz[i] = np.inf
            yd0[i] = yapp
            continue
        s2 = 1.0 - lx2 * (1.0 + ti * ti)
        if s2 <= 0.0:
            dz[i] = np.inf
            yd0[i] = yapp
            continue
        S = math.sqrt(s2)
        k = Ri * inv
        xd0[i] = lx * (yi - Ri * ti)
        y = yapp + k * (lx2 * ly * ti - lz * S)
        z = yi * lz + Zc + k * (lx2 * lz * ti + ly * S)
        yd0[i] = y
        zd0[i] = z
        if y < r0 or y >= ylast:
            dz[i] = np.inf
            continue
        u = (y - r0) * invstep
        j = int(u)
        d = rz[j] + (u - j) * (rz[j + 1] - rz[j]) - z
        dz[i] = d
        if d < best:
            best = d
            i0 = i
    _analysis(yw, R, t, xd0, yd0, zd0, dz, phi, psi, dy, threshold, forced, n, i0, par, axis, mins, info)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def wheel_analysis(prof, par, work, a, b, axis, mins, info):
    """``wheel_kernel`` on locus rows already in ``work`` (``locus_points`` / ``locus_range`` values of the
    same pose), on the profile points a <= i < b only (e.g. a window's): initial and further contact points
    and the main axis, without evaluating the locus again.  Profile indices in ``mins`` / ``info`` count from
    a.  Arguments otherwise as ``wheel_kernel`` (the rail table is not needed).  The rows are taken as
    contiguous slices ``prof[r, a:b]`` (not ``prof[:, a:b]``, whose rows numba types as strided): the same
    numbers, ~20 % less time on a window (issue 12)."""
    dz = work[3, a:b]
    n = b - a
    i0 = -1
    best = np.inf
    for i in range(n):
        if dz[i] < best:
            best = dz[i]
            i0 = i
    forced = int(par[8]) if par.size > 8 else -1
    _analysis(prof[0, a:b], prof[1, a:b], prof[2, a:b], work[0, a:b], work[1, a:b], work[2, a:b], dz, par[2],
              par[3], par[6], par[7], forced, n, i0, par, axis, mins, info)


AXIS_SPAN_MARGIN = 4     # nodes built beyond the span a lower bound allows (the crop's 2, grid rounding)
AXIS_LEVEL_SLACK_MM = 1e-7


@njit(cache=True, inline="always")
def _segment_bound(dz, j, lo, hi):
    """Lower bound of dz (mm) over the axis nodes on the profile segment [j, j+1] of the locus run
    [lo, hi]: min(dz_j, dz_j+1) - max(d2z, 0) / 16 (``_node_span``)."""
    jm = j - 1 if j > lo else j
    jp = j + 2 if j + 2 <= hi else j + 1
    d2z = (dz[jm] - dz[j] - dz[j + 1] + dz[jp]) if (jm < j and jp > j + 1) else 0.0
    return min(dz[j], dz[j + 1]) - 0.0625 * max(d2z, 0.0)


@njit(cache=True, inline="always")
def _node_span(dz, yd0, lo, hi, kf, m, dy, yc, dzc, ict, par):
    """Axis nodes [qa, qb] (of the m nodes from kf) that can have f below a level, on a monotone locus:
    par[11] = 1 -> f < par[12] (mm, the region's approach in its plane, dz level dzc + par[12] / cos),
    2 -> dz below the absolute level par[12] (mm); else (or a shorter par) all nodes.  A node on the profile
    segment [j, j+1] interpolates dz linearly plus the Bessel term c2 d2z with c2 = w (w - 1) / 4 in
    [-1/16, 0], so its dz >= min(dz_j, dz_j+1) - max(d2z, 0) / 16: only segments whose bound lies below the
    level hold such nodes; AXIS_SPAN_MARGIN nodes more on each side (the crop keeps two beyond f < delta, a
    zone's edge one).  Every node in the span is the full axis' node to the bit; outside it f >= the level
    (docs/table.md "The hot path")."""
    if par.size < 13 or m <= 0:
        return 0, m - 1
    kind = par[11]
    if kind == 1.0:
        lev = dzc + par[12] * ict
    elif kind == 2.0:
        lev = par[12]
    else:
        return 0, m - 1
    lev += AXIS_LEVEL_SLACK_MM + 1e-12 * abs(lev)
    # the first and the last segment whose bound lies below the level: searched from both ends (only the
    # segments outside the span are visited, not all of them)
    ja = -1
    for j in range(lo, hi):
        if _segment_bound(dz, j, lo, hi) < lev:
            ja = j
            break
    if ja < 0:
        return m, -1           # no node below the level
    jb = ja
    for j in range(hi - 1, ja, -1):
        if _segment_bound(dz, j, lo, hi) < lev:
            jb = j
            break
    qa = 0
    qb = m - 1
    if ja > lo:
        qa = max(int(math.floor((yd0[ja] - yc) * ict / dy)) - kf - AXIS_SPAN_MARGIN, 0)
    if jb < hi - 1:
        qb = min(int(math.ceil((yd0[jb + 1] - yc) * ict / dy)) - kf + AXIS_SPAN_MARGIN, m - 1)
    return qa, qb


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _analysis(yw, R, t, xd0, yd0, zd0, dz, phi, psi, dy, threshold, forced, n, i0, par, axis, mins, info):
    """The part of ``wheel_kernel`` after the locus: i0 = index of the smallest dz (-1: none finite)."""
    for q in range(info.size):
        info[q] = 0.0
    if i0 < 0:
        return
    if forced >= 0:
        # a secondary contact point as origin (its own contact plane): the axis covers its basin only,
        # up to the separating maxima of dz on both sides
        if forced >= n or not math.isfinite(dz[forced]):
            return
        i0 = forced
        lo = i0
        hi = i0
        if par.size > 10 and par[9] >= 0.0:
            # explicit basin (profile indices of the separating maxima, e.g. chosen with a prominence)
            blo = int(par[9])
            bhi = int(par[10])
            while lo > blo and lo > 0 and math.isfinite(dz[lo - 1]):
                lo -= 1
            while hi < bhi and hi < n - 1 and math.isfinite(dz[hi + 1]):
                hi += 1
        else:
            while lo > 0 and math.isfinite(dz[lo - 1]) and dz[lo - 1] >= dz[lo]:
                lo -= 1
            while hi < n - 1 and math.isfinite(dz[hi + 1]) and dz[hi + 1] >= dz[hi]:
                hi += 1
    else:
        # contiguous finite part of the locus around i0; y_d0 may fold (non-monotone) at yaw on
        # strongly curved flanks (dy_d0/dy_w ~ 1 + l_x^2 (R t)'), then the axis is the lower envelope
        lo = i0
        while lo > 0 and math.isfinite(dz[lo - 1]):
            lo -= 1
        hi = i0
        while hi < n - 1 and math.isfinite(dz[hi + 1]):
            hi += 1
    mono = True
    ymin = yd0[lo]
    ymax = yd0[lo]
    for i in range(lo + 1, hi + 1):
        if yd0[i] <= yd0[i - 1]:
            mono = False
        if yd0[i] < ymin:
            ymin = yd0[i]
        if yd0[i] > ymax:
            ymax = yd0[i]
    edge = 0.0
    if i0 == lo or i0 == hi:
        edge = 1.0
        u0 = 0.0
        dzc = dz[i0]
        ywc, xc, yc, zc, tc, Rc = yw[i0], xd0[i0], yd0[i0], zd0[i0], t[i0], R[i0]
    else:
        u0, dzc = _refine(dz, i0)
        ywc = _lin(yw, i0, u0)
        xc = _lin(xd0, i0, u0)
        yc = _lin(yd0, i0, u0)
        zc = _lin(zd0, i0, u0)
        tc = _lin(t, i0, u0)
        Rc = _lin(R, i0, u0)
    theta = _normal_angle(tc, phi, psi)
    ct = math.cos(theta)
    ict = 1.0 / ct
    ylo = (ymin - yc) * ict
    yhi = (ymax - yc) * ict
    kf = int(math.ceil(ylo / dy - 1e-9))
    kl = int(math.floor(yhi / dy + 1e-9))
    m = kl - kf + 1
    if m < 2 or hi == lo:
        m = 0
    if m > axis.shape[1]:
        m = axis.shape[1]
    if mono:
        qa, qb = _node_span(dz, yd0, lo, hi, kf, m, dy, yc, dzc, ict, par)
        j = lo
        for q in range(m):
            y = (kf + q) * dy
            yt = yc + y * ct
            while j < hi - 1 and yd0[j + 1] <= yt:
                j += 1
            if q < qa or q > qb:       # f >= the approach here (``_node_span``): not built
                axis[0, q] = y
                axis[2, q] = np.inf
                continue
            w = (yt - yd0[j]) / (yd0[j + 1] - yd0[j])
            if w < 0.0:
                w = 0.0
            elif w > 1.0:
                w = 1.0
            # x_d and dz: linear plus the Bessel quadratic term (mean second difference of the two
            # neighbouring nodes), O(h^3): matters on the strongly curved flange (test_geometry)
            jm = j - 1 if j > lo else j
            jp = j + 2 if j + 2 <= hi else j + 1
            c2 = 0.25 * w * (w - 1.0)
            d2z = (dz[jm] - dz[j] - dz[j + 1] + dz[jp]) if (jm < j and jp > j + 1) else 0.0
            d2x = (xd0[jm] - xd0[j] - xd0[j + 1] + xd0[jp]) if (jm < j and jp > j + 1) else 0.0
            axis[0, q] = y
            axis[1, q] = xd0[j] + w * (xd0[j + 1] - xd0[j]) + c2 * d2x - xc
            fv = (dz[j] + w * (dz[j + 1] - dz[j]) + c2 * d2z - dzc) * ct
            axis[2, q] = fv if fv > 0.0 else 0.0
            axis[3, q] = R[j] + w * (R[j + 1] - R[j])
            axis[4, q] = t[j] + w * (t[j + 1] - t[j])
            axis[5, q] = yw[j] + w * (yw[j + 1] - yw[j])
    else:
        # lower envelope: every segment writes the grid nodes it covers where it is the lowest so far
        for q in range(m):
            axis[0, q] = (kf + q) * dy
            axis[2, q] = np.inf
        sd = dy * ct
        for j in range(lo, hi):
            a = yd0[j]
            b = yd0[j + 1]
            if a == b:
                continue
            if a < b:
                ya_, yb_ = a, b
            else:
                ya_, yb_ = b, a
            qa = int(math.ceil((ya_ - yc) / sd - 1e-9)) - kf
            qb = int(math.floor((yb_ - yc) / sd + 1e-9)) - kf
            if qa < 0:
                qa = 0
            if qb > m - 1:
                qb = m - 1
            inv_ab = 1.0 / (b - a)
            jm = j - 1 if j > lo else j
            jp = j + 2 if j + 2 <= hi else j + 1
            full = jm < j and jp > j + 1
            d2z = (dz[jm] - dz[j] - dz[j + 1] + dz[jp]) if full else 0.0
            d2x = (xd0[jm] - xd0[j] - xd0[j + 1] + xd0[jp]) if full else 0.0
            for q in range(qa, qb + 1):
                yt = yc + (kf + q) * sd
                w = (yt - a) * inv_ab
                if w < 0.0:
                    w = 0.0
                elif w > 1.0:
                    w = 1.0
                c2 = 0.25 * w * (w - 1.0)
                fv = (dz[j] + w * (dz[j + 1] - dz[j]) + c2 * d2z - dzc) * ct
                if fv < axis[2, q]:
                    axis[1, q] = xd0[j] + w * (xd0[j + 1] - xd0[j]) + c2 * d2x - xc
                    axis[2, q] = fv
                    axis[3, q] = R[j] + w * (R[j + 1] - R[j])
                    axis[4, q] = t[j] + w * (t[j + 1] - t[j])
                    axis[5, q] = yw[j] + w * (yw[j + 1] - yw[j])
        for q in range(m):
            if axis[2, q] < 0.0:
                axis[2, q] = 0.0
    k0 = -kf
    if 0 <= k0 < m:
        axis[1, k0] = 0.0
        axis[2, k0] = 0.0
    # minima: the global one first, then every other local minimum within the threshold (par[13] > 0: within
    # par[13] x the approach -dzc cos(theta) where that is deeper than the threshold, ``wheel_kernel``)
    if forced < 0 and par.size > 13 and par[13] > 0.0 and -dzc * ct > threshold:
        threshold = par[13] * (-dzc * ct)
    mins[0, 0] = ywc
    mins[0, 1] = xc
    mins[0, 2] = yc
    mins[0, 3] = zc
    mins[0, 4] = dzc
    mins[0, 5] = tc
    mins[0, 6] = Rc
    mins[0, 7] = i0
    mins[0, 8] = zc + dzc
    r = 1
    for i in range(lo + 1, hi):
        if forced >= 0:
            break
        if i == i0:
            continue
        if dz[i] < dz[i - 1] and dz[i] <= dz[i + 1] and (dz[i] - dzc) * ct <= threshold:
            if not mono:  # a minimum hidden under ANOTHER branch of a folded locus is no contact (the
                # envelope node of the same branch differs from the node value by the grid rounding:
                # up to ~5e-4 mm on a steep flange, so the branch is told by its wheel coordinate)
                q = int(round((yd0[i] - yc) * ict / dy)) - kf
                if 0 <= q < m and axis[2, q] < (dz[i] - dzc) * ct - 1e-4 and abs(axis[5, q] - yw[i]) > 1.0:
                    continue
            u, v = _refine(dz, i)
            mins[r, 0] = _lin(yw, i, u)
            mins[r, 1] = _lin(xd0, i, u)
            mins[r, 2] = _lin(yd0, i, u)
            mins[r, 3] = _lin(zd0, i, u)
            mins[r, 4] = v
            mins[r, 5] = _lin(t, i, u)
            mins[r, 6] = _lin(R, i, u)
            mins[r, 7] = i
            mins[r, 8] = mins[r, 3] + v
            r += 1
    info[0] = 1.0
    info[1] = i0
    info[2] = lo
    info[3] = hi
    info[4] = ywc
    info[5] = xc
    info[6] = yc
    info[7] = zc
    info[8] = dzc
    info[9] = tc
    info[10] = Rc
    info[11] = theta
    info[12] = kf
    info[13] = m
    info[14] = k0
    info[15] = edge
    info[16] = r
