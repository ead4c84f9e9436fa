"""Bounded search for the profile points near the contact (docs/table.md "The hot path"): lower bounds of
the vertical separation dz of Wang's locus (Eq. (8)-(10), ``locus``) per segment of profile points, so that
only the segments that can hold a point with dz <= min dz + reach are evaluated exactly.

Per segment of ``SEGMENT`` consecutive profile points the ranges of y_w, R_w, t and t^2 are precomputed
(``segment_stats``); per pose, interval arithmetic on the closed-form locus

    y_d0 = y_w l_y + Y + R/(1 - l_x^2) (l_x^2 l_y t - l_z S)
    z_d0 = y_w l_z + Z_c + R/(1 - l_x^2) (l_x^2 l_z t + l_y S)

(S = sqrt(1 - l_x^2 (1 + t^2))) bounds y_d0 and z_d0 over the segment, and the rail's lowest table node over
that lateral range (minima of blocks of the rail table, ``rail_block_min``; the linear interpolation between
nodes never lies below its nodes) minus the highest z_d0 bounds dz from below.  ``window_scan`` evaluates
the segment with the lowest bound first, then every segment whose bound does not exceed the running
minimum (so the minimum it finds is the exact global one: the bound holds for each point), then every
segment whose bound does not exceed min dz + reach: every point with dz <= min + reach lies in an
evaluated segment, so its window equals the one of a full scan over all points.  Kernel frame (right-hand
wheel), units mm, rad.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .locus import _kernel_frame, _normal_angle, locus_range

SEGMENT = 16          # profile points per segment
RAIL_BLOCK = 16       # rail table nodes per block minimum
BOUND_SLACK_MM = 1e-7  # subtracted from every bound (rounding of the exact evaluation)
N_STATS = 8           # columns of segment_stats: first, end, yw_min, yw_max, R_min, R_max, t_min, t_max


def segment_stats(prof: np.ndarray) -> np.ndarray:
    """Per segment of ``SEGMENT`` profile points: (first index, end index (exclusive), min / max of y_w (mm),
    R_w (mm) and t = tan(delta_w)).

    Parameters
    ----------
    prof : ndarray
        (3, n) kernel-frame profile rows y_w, R_w, t (``locus.locus_points``).

    Returns
    -------
    ndarray
        (n_segments, ``N_STATS``) float64.
    """
    n = prof.shape[1]
    starts = np.arange(0, n, SEGMENT)
    out = np.empty((starts.size, N_STATS))
    for s, a in enumerate(starts):
        b = min(a + SEGMENT, n)
        out[s, 0], out[s, 1] = a, b
        for r in range(3):
            out[s, 2 + 2 * r] = prof[r, a:b].min()
            out[s, 3 + 2 * r] = prof[r, a:b].max()
    if not (out[:, 4] > 0.0).all():
        raise ValueError("segment_stats: every rolling radius must be > 0 mm")
    return out


def rail_block_min(rz: np.ndarray) -> np.ndarray:
    """Minima of the rail table z_r over blocks of ``RAIL_BLOCK`` nodes, as a sparse table for range minima
    (mm): row k (of ``n_blocks`` entries, rows one after the other) holds the minimum over the blocks
    b ... b + 2^k - 1 (fewer at the end), block b being the nodes b*RAIL_BLOCK ... (b + 1)*RAIL_BLOCK (both
    ends included).  The minimum over any run of blocks is then the smaller of two entries of one row
    (``_blocks_min``): the same value as the loop over the blocks, in constant time.

    Parameters
    ----------
    rz : ndarray
        Rail table z_r at y0 = r0 + i*rstep (mm).

    Returns
    -------
    ndarray
        ((floor(log2(n_blocks)) + 1) * n_blocks,) float64, n_blocks = (rz.size - 1) // RAIL_BLOCK + 1.
    """
    nb = (rz.size - 1) // RAIL_BLOCK + 1
    rows = [np.array([rz[b * RAIL_BLOCK:(b + 1) * RAIL_BLOCK + 1].min() for b in range(nb)])]
    h = 1
    while 2 * h <= nb:
        prev = rows[-1]
        row = prev.copy()
        row[:nb - h] = np.minimum(prev[:nb - h], prev[h:])
        rows.append(row)
        h *= 2
    return np.concatenate(rows)


@njit(cache=True, inline="always")
def _blocks_min(rmin, nb, ba, bb):
    """min z_r (mm) over the blocks ba ... bb (0 <= ba <= bb < nb) of the sparse table ``rail_block_min``."""
    k = 0
    while (2 << k) <= bb - ba + 1:
        k += 1
    return min(rmin[k * nb + ba], rmin[k * nb + bb - (1 << k) + 1])


@njit(cache=True, inline="always")
def _scaled(c, lo, hi):
    """The interval c * [lo, hi]."""
    if c >= 0.0:
        return c * lo, c * hi
    return c * hi, c * lo


@njit(cache=True, inline="always")
def _product(alo, ahi, blo, bhi):
    """The interval [alo, ahi] * [blo, bhi]."""
    p1 = alo * blo
    p2 = alo * bhi
    p3 = ahi * blo
    p4 = ahi * bhi
    return min(min(p1, p2), min(p3, p4)), max(max(p1, p2), max(p3, p4))


@njit(cache=True)
def segment_bounds(seg, Y, Zc, phi, psi, r0, rstep, nr, rmin, out):
    """Lower bound of dz (mm) over each segment of ``segment_stats`` into out (+inf: no point of the
    segment lies over the rail table or has a locus point).  rmin: ``rail_block_min`` of the rail table (nr
    nodes)."""
    lx, ly, lz, lx2, inv, ylast, invstep = _kernel_frame(phi, psi, r0, rstep, nr)
    nb = (nr - 1) // RAIL_BLOCK + 1
    cA = inv * lx2 * ly      # y_d0: coefficient of R t
    cB = -inv * lz           # y_d0: coefficient of R S
    cC = inv * lx2 * lz      # z_d0: coefficient of R t
    cD = inv * ly            # z_d0: coefficient of R S
    for s in range(seg.shape[0]):
        ywl, ywh, Rl, Rh, tl, th = seg[s, 2], seg[s, 3], seg[s, 4], seg[s, 5], seg[s, 6], seg[s, 7]
        t2h = max(tl * tl, th * th)
        t2l = 0.0 if tl <= 0.0 <= th else min(tl * tl, th * th)
        s2h = 1.0 - lx2 * (1.0 + t2l)
        if s2h <= 0.0:
            out[s] = np.inf
            continue
        s2l = 1.0 - lx2 * (1.0 + t2h)
        Sl = math.sqrt(s2l) if s2l > 0.0 else 0.0
        Sh = math.sqrt(s2h)
        RTl, RTh = _product(Rl, Rh, tl, th)
        RSl, RSh = Rl * Sl, Rh * Sh
        a1, b1 = _scaled(ly, ywl, ywh)
        a2, b2 = _scaled(cA, RTl, RTh)
        a3, b3 = _scaled(cB, RSl, RSh)
        ylo = a1 + a2 + a3 + Y
        yhi = b1 + b2 + b3 + Y
        a1, b1 = _scaled(lz, ywl, ywh)
        a2, b2 = _scaled(cC, RTl, RTh)
        a3, b3 = _scaled(cD, RSl, RSh)
        zhi = b1 + b2 + b3 + Zc
        if ylo < r0:
            ylo = r0
        if yhi > ylast:
            yhi = ylast
        if not ylo <= yhi:
            out[s] = np.inf
            continue
        ja = int((ylo - r0) * invstep)
        jb = min(int((yhi - r0) * invstep) + 1, nr - 1)
        out[s] = _blocks_min(rmin, nb, ja // RAIL_BLOCK, jb // RAIL_BLOCK) - zhi - BOUND_SLACK_MM


@njit(cache=True, inline="always")
def _end_point(seg, done, dz, lim, last):
    """The first (``last`` False) or the last profile index of the evaluated segments with dz <= lim (-1: none)."""
    ns = seg.shape[0]
    for q in range(ns):
        s = ns - 1 - q if last else q
        if done[s]:
            a, b = int(seg[s, 0]), int(seg[s, 1])
            for r in range(b - a):
                i = b - 1 - r if last else a + r
                if dz[i] <= lim:
                    return i
    return -1


@njit(cache=True)
def window_scan(prof, rz, par, work, seg, rmin, lb, done, fixed_delta, margin, level=0.0, deep=0.0):
    """min dz over all profile points and the range of points with dz <= min + reach (mm), evaluating the
    locus (``locus.locus_range``, into the rows of ``work``) only on the segments whose bound allows such a
    point: first every segment whose bound does not exceed the running minimum (the lowest bound first),
    which finds the exact global minimum, then every segment whose bound does not exceed min + reach.
    reach = max(delta, level, deep * delta) / cos(theta_0) + margin (mm, vertical): delta the approach in
    the contact plane (``fixed_delta`` > 0: prescribed; else the penetration -min cos(theta_0)), level an
    in-plane depth the caller needs as well (e.g. the multi-point threshold), deep a multiple of delta
    (the threshold of a deeper search), theta_0 the contact-plane inclination at the minimum's profile
    point (``locus._normal_angle``): f < d in the plane is dz < min + d / cos(theta) along the locus.
    margin covers the linear interpolation of the axis nodes between points (their Bessel term) and the
    refined minimum's angle.  lb, done: work arrays of the segment count.  Returns (first, last, min dz,
    reach); first = -1 when no point qualifies (min dz = +inf: nothing over the rail)."""
    Y, Zc, phi, psi, r0, rstep = par[0], par[1], par[2], par[3], par[4], par[5]
    ns = seg.shape[0]
    segment_bounds(seg, Y, Zc, phi, psi, r0, rstep, rz.size, rmin, lb)
    s0 = 0
    for s in range(ns):
        done[s] = 0
        if lb[s] < lb[s0]:
            s0 = s
    best = np.inf
    ibest = -1
    p0, p1, p2 = prof[0], prof[1], prof[2]
    w0, w1, w2, w3 = work[0], work[1], work[2], work[3]
    # phase 0: the lowest bound first, then every segment whose bound does not exceed the running minimum (one
    # pass in index order: the minimum only falls, so a segment skipped stays skippable)
    for q in range(ns + 1):
        s = s0 if q == 0 else q - 1
        if done[s] or lb[s] > best:    # (a NaN bound: evaluated)
            continue
        a, b = int(seg[s, 0]), int(seg[s, 1])
        locus_range(p0, p1, p2, Y, Zc, phi, psi, r0, rstep, rz, w0, w1, w2, w3, a, b)
        done[s] = 1
        for i in range(a, b):
            if w3[i] < best:
                best = w3[i]
                ibest = i
    if not math.isfinite(best):
        return -1, -1, best, np.inf
    ct = math.cos(_normal_angle(prof[2, ibest], phi, psi))
    if not ct > 1e-3:
        ct = 1e-3
    d = fixed_delta if fixed_delta > 0.0 else max(-best, 0.0) * ct
    reach = max(max(d, level), deep * d) / ct + margin
    lim = best + reach
    # phase 1: every segment whose bound does not exceed min + reach.  best is the global minimum now (every
    # other segment's bound exceeds it), so the level is fixed: each run of such consecutive segments is
    # evaluated in one call
    s = 0
    while s < ns:
        if done[s] or lb[s] > lim:
            s += 1
            continue
        e = s + 1
        while e < ns and not done[e] and not lb[e] > lim:
            e += 1
        locus_range(p0, p1, p2, Y, Zc, phi, psi, r0, rstep, rz, w0, w1, w2, w3, int(seg[s, 0]), int(seg[e - 1, 1]))
        for q in range(s, e):
            done[q] = 1
        s = e
    # the first and the last evaluated point with dz <= lim, each searched from its end (the points between
    # them are not visited; the global minimum's point qualifies, so both exist)
    return _end_point(seg, done, w3, lim, False), _end_point(seg, done, w3, lim, True), best, reach


@njit(cache=True)
def fill_range(prof, rz, par, work, seg, done, a, b):
    """Evaluate the locus (into ``work``) on every segment overlapping the profile points [a, b) that
    ``window_scan`` skipped, so that work[:, a:b] holds the locus of the pose on all of them."""
    for s in range(a // SEGMENT, min((b - 1) // SEGMENT + 1, seg.shape[0])):
        if not done[s]:
            locus_range(prof[0], prof[1], prof[2], par[0], par[1], par[2], par[3], par[4], par[5], rz, work[0],
                        work[1], work[2], work[3], int(seg[s, 0]), int(seg[s, 1]))
            done[s] = 1


__all__ = ["SEGMENT", "RAIL_BLOCK", "segment_stats", "rail_block_min", "segment_bounds", "window_scan",
           "fill_range"]
