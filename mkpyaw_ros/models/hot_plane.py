"""One contact plane on the hot path (docs/table.md): the result layout of ``HotPath`` (W_* fields of a
wheel, then N_PATCH per patch) and the compiled model step of one plane: the main axis cropped to f < delta,
R(y), ``mkp_core.mkp_core`` and the per-patch SI / REP 103 fields (``engine.convert.wheel_to_si``), the
wheel's totals.  Units inside: mm, N, MPa, rad; outputs SI (m, N, Pa).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry.locus import _normal_angle
from ..geometry.table_kernel import curvature_at
from ..results import ContactStatus
from .basins import runs_below
from .mkp_core import M_AREA, M_GAMMA, M_N, M_PMAX, M_S0, M_S1, M_YL, M_YM, M_YPM, M_YR, radius_sample_indices
from .mkp_levels import mkp_solve_rules
from .workspace import mark, release

FALLBACK = -1
MAX_PATCHES = 16
W_STATUS, W_APPROACH, W_N, W_FX, W_FY, W_FZ, W_PMAX, W_NP, W_MSG = range(9)
N_WHEEL = 9
N_PATCH = 16          # cx, cy, cz, angle, rolling radius, extent, half length, area, p_max, N, fx, fy, fz, flange
#                       (the 14 ContactPatch fields, SI), then y_left, y_right (contact plane, mm; not encoded)
RES_SIZE = N_WHEEL + MAX_PATCHES * N_PATCH
_OK, _NO, _FL = int(ContactStatus.OK), int(ContactStatus.NO_CONTACT), int(ContactStatus.FLANGE_CONTACT)


@njit(cache=True)
def run_span(f, m, level):
    """First and last index i < m with f[i] < level ((-1, -1) for none)."""
    ia = -1
    ib = -1
    for i in range(m):
        if f[i] < level:
            if ia < 0:
                ia = i
            ib = i
    return ia, ib


@njit(cache=True)
def crop_axis(axis, m, delta, sg, crop, edge):
    """The main axis cropped to the nodes with f < delta plus two on each side, in output order (the left
    wheel mirrored, as ContactGeometry._build) into ``crop``.  Returns the node count, 0 when no node has
    f < delta, -1 when the run comes within ``edge`` nodes of the axis' ends (the general path's axis
    goes on there, or a patch reaches the end of the profile data)."""
    ia, ib = run_span(axis[2], m, delta)
    if ia < 0:
        return 0
    if ia <= edge or ib >= m - 1 - edge:
        return -1
    ia = max(ia - 2, 0)
    ib = min(ib + 2, m - 1)
    n = ib - ia + 1
    for j in range(n):
        i = ia + j if sg > 0.0 else ib - j
        crop[0, j] = sg * axis[0, i] + 0.0
        for r in range(1, 6):
            crop[r, j] = axis[r, i]
    return n


@njit(cache=True)
def solve_plane(crop, n, delta, ct, st_out, sg, xO, yO, zO, mins, nmin, flange_angle, phik, psik, gap3d, tab,
                 cj, ck, cw, w0, wstep, eps, residual, clip, correction, yaw, xd_scaled, strip_mm, min_strips,
                 max_strips, coupled, order, gl_t, gl_w, leg_T, E_star, prominence, merge_mm,
                 ws, res, p0, dy_merge=0.0, c0=0):
    """The model in ONE contact plane (a region's cropped main axis ``crop[:, :n]``, output order, approach
    ``delta`` mm, origin (xO, yO, zO) kernel frame, angle with cos ``ct``, output sine ``st_out``): R(y)
    (for gap3d rescaled by the table's c R_w, ``mkp_core.gap_radius_scale``'s rule), ``mkp_levels.mkp_solve``
    (the coupled secondary rule, the residual-level rule), then per patch the SI fields of
    ``mkp_wheel.mkp_wheel`` / ``engine.convert`` into res from patch slot p0 on; flange flags from the geometry's
    minima ``mins[:nmin]``.  Returns the number of patches (0: none) or FALLBACK (more than MAX_PATCHES in
    all).  dy_merge > 0: the axis step (mm) the coupled rule's merge span ``merge_mm / dy`` is counted in (that
    of the uncropped axis the general path solves on: two minima exactly ``merge_mm`` apart are merged or not
    by the last bit of that step), else this axis' own first step.  R(y) is written into crop row 6.  c0: the
    axis starts at column c0 of ``crop`` (its rows taken as contiguous slices, which numba compiles as such;
    ``crop[:, c0:]`` would be strided).  ws: the workspace of its temporary arrays (``models.workspace``; all
    given back on return)."""
    y = crop[0, c0:c0 + n]
    xd = crop[1, c0:c0 + n]
    f = crop[2, c0:c0 + n]
    Rw = crop[3, c0:c0 + n]
    tw = crop[4, c0:c0 + n]
    yw = crop[5, c0:c0 + n]
    R = crop[6, c0:c0 + n]     # R(y) of Eq. (24): R_w / cos(theta_c), rescaled on the runs below (no allocation)
    for i in range(n):
        R[i] = Rw[i] / ct
    iw = 1.0 / wstep
    mk = mark(ws)
    runs = runs_below(f, delta if gap3d else -np.inf, ws)     # "normal": R = R_w / cos(theta_c)
    for jr in range(runs.shape[0]):
        i0, i1 = runs[jr, 0], runs[jr, 1]
        idx = radius_sample_indices(i0, i1, ws)
        sw = 0.0
        swr = 0.0
        for q in range(idx.shape[0]):
            k = idx[q]
            c = curvature_at(tab, cj, ck, cw, w0, iw, yw[k])
            wq = delta - f[k]
            if c > 0.0 and wq > 0.0:
                sw += wq
                swr += wq * c
        if sw > 0.0 and swr > 0.0:
            rho = swr / sw
            for i in range(i0, i1 + 1):
                R[i] = R[i] / rho
    meta, strips, targets, coefs = mkp_solve_rules(y, xd, f, R, delta, eps, residual, clip, correction, yaw,
                                                   xd_scaled, strip_mm, min_strips, max_strips, coupled, order, gl_t,
                                                   gl_w, leg_T, E_star, prominence,
                                                   merge_mm / (dy_merge if dy_merge > 0.0 else y[1] - y[0]), ws)
    npch = meta.shape[0]
    if p0 + npch > MAX_PATCHES:
        release(ws, mk)
        return FALLBACK
    y0 = y[0]
    dy = y[1] - y[0]
    for p in range(npch):
        yl, yr = meta[p, M_YL], meta[p, M_YR]
        yq = meta[p, M_YPM]
        if yaw:
            qx = meta[p, M_YM] + (yq - meta[p, M_YM]) / meta[p, M_GAMMA] if xd_scaled else yq
            s = (qx - y0) / dy
            if s <= 0.0:
                xq = xd[0]
            elif s >= n - 1:
                xq = xd[n - 1]
            else:
                kk = int(s)
                xq = xd[kk] + (s - kk) * (xd[kk + 1] - xd[kk])
        else:
            xq = 0.0
        cx = xO + xq
        cy = sg * yO + yq * ct
        cz = zO - yq * st_out
        s = (yq - y0) / dy
        k = min(max(int(s), 0), n - 2)
        w = (yq - y[k]) / (y[k + 1] - y[k])
        rw = Rw[k] + w * (Rw[k + 1] - Rw[k])
        g0 = sg * _normal_angle(tw[k], phik, psik)
        g1 = sg * _normal_angle(tw[k + 1], phik, psik)
        ang = g0 + w * (g1 - g0)
        amax = 0.0
        for js in range(int(meta[p, M_S0]), int(meta[p, M_S1])):
            if strips[js, 3] > amax:
                amax = strips[js, 3]
        on_fl = False
        for r in range(nmin):
            ypl = sg * (mins[r, 2] - yO) / ct
            if yl - 1e-9 <= ypl <= yr + 1e-9 and abs(math.atan(mins[r, 5])) >= flange_angle:
                on_fl = True
        N = meta[p, M_N]
        gam = ang if sg > 0.0 else -ang              # inward contact angle (engine.convert)
        b = N_WHEEL + (p0 + p) * N_PATCH
        res[b + 0] = cx * 1e-3
        res[b + 1] = -cy * 1e-3
        res[b + 2] = -cz * 1e-3
        res[b + 3] = gam
        res[b + 4] = rw * 1e-3 if math.isfinite(rw) else 0.0
        res[b + 5] = (yr - yl) * 1e-3
        res[b + 6] = amax * 1e-3
        res[b + 7] = meta[p, M_AREA] * 1e-6
        res[b + 8] = meta[p, M_PMAX] * 1e6
        res[b + 9] = N
        res[b + 10] = 0.0
        res[b + 11] = N * math.sin(gam) * sg
        res[b + 12] = N * math.cos(gam)
        res[b + 13] = 1.0 if on_fl else 0.0
        res[b + 14] = yl
        res[b + 15] = yr
    release(ws, mk)
    return npch


@njit(cache=True)
def totals(res, npch):
    """The wheel fields of res from its first ``npch`` patches: status (FLANGE_CONTACT when a patch is on the
    flange, as ``models.wheel.mark_flange`` and ``contact._merge``), force sums, the highest p_max."""
    N_tot = fy_tot = fz_tot = p_tot = 0.0
    flange_any = False
    for p in range(npch):
        b = N_WHEEL + p * N_PATCH
        N_tot += res[b + 9]
        fy_tot += res[b + 11]
        fz_tot += res[b + 12]
        p_tot = max(p_tot, res[b + 8])
        flange_any = flange_any or res[b + 13] != 0.0
    res[W_STATUS] = _FL if flange_any else _OK
    res[W_N] = N_tot
    res[W_FY] = fy_tot
    res[W_FZ] = fz_tot
    res[W_PMAX] = p_tot
    res[W_NP] = npch


@njit(cache=True)
def by_force(res, npch):
    """Whether the first ``npch`` patches of res are in falling normal force already (sorting changes nothing)."""
    for i in range(1, npch):
        if res[N_WHEEL + i * N_PATCH + 9] > res[N_WHEEL + (i - 1) * N_PATCH + 9]:
            return False
    return True


@njit(cache=True)
def sort_patches(res, npch):
    """Patches by falling normal force, stable (``contact._merge``'s order), in place."""
    for i in range(1, npch):
        j = i
        while j > 0 and res[N_WHEEL + j * N_PATCH + 9] > res[N_WHEEL + (j - 1) * N_PATCH + 9]:
            a = N_WHEEL + j * N_PATCH
            c = a - N_PATCH
            for q in range(N_PATCH):
                res[a + q], res[c + q] = res[c + q], res[a + q]
            j -= 1


__all__ = ["FALLBACK", "MAX_PATCHES", "N_WHEEL", "N_PATCH", "RES_SIZE", "W_STATUS", "W_APPROACH", "W_N", "W_FX", "W_FY",
           "W_FZ", "W_PMAX", "W_NP", "W_MSG", "by_force", "crop_axis", "run_span", "solve_plane",
           "sort_patches", "totals"]
