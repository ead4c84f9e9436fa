"""Compiled region rules of the hot path (docs/table.md, "Two contact regions"): the same decisions as
``geometry.contact_geometry`` / ``geometry.regions`` take for a wheel with several contact points, on the
arrays of ``locus.wheel_analysis`` (kernel frame, right-hand wheel; the left wheel mirrored by the caller).

* ``kept_minima``: the contact points (``ContactGeometry._contact_points``' prominence rule);
* ``basin_cut``: the separating maximum of two points (``regions._basins``);
* ``interpenetration_edges``: the edges of a region's zone {f < approach} (``regions._interpenetration``);
* ``same_zone``: whether two points lie in one of CONTACT's interpenetration zones of O's main axis
  (``patch_rule.zone_spans`` as ``regions._zone_index`` uses it);
* ``combined``: the <4 mm / 4-8 mm combination rule of ``regions.regions`` (its constants imported);
* ``two_regions``: a wheel with two contact points as ``contact.solve_wheel`` solves it for a per-patch-plane
  model (separate regions each in its own plane, or ``_one_plane`` for a combined group), the patches and
  their order as ``contact._per_region`` / ``_merge`` give them (``order_as_merged``).

Every function is exact where the general path is (the same float operations in the same order, frame
signs aside) and the caller falls back wherever a rule is not reproduced.  Units: mm, rad.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry.locus import wheel_analysis
from ..geometry.regions import COMBINE_GAP_ERROR, COMBINE_MM, SEPARATE_MM, SIMILAR_GAP_ERROR, plane_gap_error

from .hot_plane import (FALLBACK, MAX_PATCHES, N_PATCH, N_WHEEL, by_force, crop_axis, run_span, solve_plane,  # noqa: E402
                        sort_patches, totals)
from .basins import basins_below
from .workspace import take, take_int

_plane_gap_error = njit(cache=True)(plane_gap_error)     # the one rule, compiled

GROUP_CROP_NODES = 2    # a combined group's axis: the nodes f < approach plus this many on each side
WINDOW_EDGE_NODES = 4   # on a window: the run f < approach at least this many nodes inside the group's limits
MERGE_SPAN_REL = 1e-9   # relative rounding of the merge span merge_mm / dy covered by ``_merge_span_matters``
LIMIT_TIE_MM = 1e-9     # regions._combined's slack: a main-axis node this near a group limit is a tie
RETRY = -2      # internal: a region reaches beyond the window; ``_side`` runs the wheel on the whole profile

__all__ = ["RETRY", "two_regions", "kept_minima", "basin_cut", "interpenetration_edges", "same_zone", "combined"]


@njit(cache=True)
def kept_minima(mins, nmin, dz, min_prominence, kept, ws):
    """Contact points of the geometry (``ContactGeometry._contact_points``' prominence rule): the global
    minimum, then every further minimum of ``mins`` (by rising dz, stable) whose highest dz towards every
    kept one exceeds it by ``min_prominence`` (mm).  dz and the indices mins[:, 7]: the same run.

    ws: workspace of its temporary array (``models.workspace``).

    Returns
    -------
    int
        The number of kept points; their rows of ``mins`` in ``kept[:n]`` (in the geometry's order)."""
    order = take_int(ws, nmin)
    for r in range(nmin):
        order[r] = r
    for i in range(2, nmin):          # insertion sort of 1..nmin-1 by dz (stable, as Python's sorted)
        j = i
        while j > 1 and mins[order[j], 4] < mins[order[j - 1], 4]:
            order[j], order[j - 1] = order[j - 1], order[j]
            j -= 1
    kept[0] = 0
    nk = 1
    for q in range(1, nmin):
        r = order[q]
        ok = True
        for u in range(nk):
            a = int(mins[r, 7])
            b = int(mins[kept[u], 7])
            if a > b:
                a, b = b, a
            top = -np.inf
            for i in range(a, b + 1):
                if dz[i] > top:
                    top = dz[i]
            if top - mins[r, 4] < min_prominence:
                ok = False
                break
        if ok:
            kept[nk] = r
            nk += 1
    return nk


@njit(cache=True)
def basin_cut(dz, ia, ib):
    """Profile index of the highest finite dz between two contact points' indices (the first one on a tie,
    as ``regions._basins``' argmax): the bound of both basins."""
    if ia > ib:
        ia, ib = ib, ia
    best = -np.inf
    cut = ia
    for i in range(ia, ib + 1):
        v = dz[i] if math.isfinite(dz[i]) else -np.inf
        if v > best:
            best = v
            cut = i
    return cut


@njit(cache=True)
def interpenetration_edges(axis, m, approach, yo, zo, theta, out):
    """Kernel-frame (y0, z0) of both lateral edges of a region's zone {f < approach} around its origin on
    its main axis (``axis`` rows y, -, f; first ``m`` nodes), as ``regions._interpenetration``: out[0:2]
    the edge of the lower axis node, out[2:4] the other one (the plane through (yo, zo) inclined by theta,
    Eq. (10)).  Returns False when the region does not interpenetrate."""
    if not approach > 0.0 or m < 1:
        return False
    k0 = 0
    for q in range(1, m):
        if abs(axis[0, q]) < abs(axis[0, k0]):
            k0 = q
    if axis[2, k0] >= approach:
        return False
    i = k0
    while i > 0 and axis[2, i - 1] < approach:
        i -= 1
    j = k0
    while j < m - 1 and axis[2, j + 1] < approach:
        j += 1
    ct, st = math.cos(theta), math.sin(theta)
    out[0] = yo + axis[0, i] * ct
    out[1] = zo - axis[0, i] * st
    out[2] = yo + axis[0, j] * ct
    out[3] = zo - axis[0, j] * st
    return True


@njit(cache=True)
def _zone_index(axis, m, approach, yo, ct, y):
    """Index of the run of O's main axis with f < approach (CONTACT's interpenetration zone, from zero
    crossing to zero crossing, linear: ``patch_rule._crossing``) whose kernel-frame track span holds y;
    -1 for none."""
    zi = -1
    q = 0
    while q < m:
        if not axis[2, q] < approach:
            q += 1
            continue
        q1 = q
        while q1 + 1 < m and axis[2, q1 + 1] < approach:
            q1 += 1
        zi += 1
        end0 = end1 = 0.0
        for e in range(2):
            i = q if e == 0 else q1
            jj = i - 1 if e == 0 else i + 1
            v = yo + axis[0, i] * ct
            if 0 <= jj < m:
                yj = yo + axis[0, jj] * ct
                pi = (approach - axis[2, i]) / ct
                pj = (approach - axis[2, jj]) / ct
                v = v + (yj - v) * pi / (pi - pj)
            if e == 0:
                end0 = v
            else:
                end1 = v
        if min(end0, end1) <= y <= max(end0, end1):
            return zi
        q = q1 + 1
    return -1


@njit(cache=True)
def same_zone(axis, m, approach, yo, theta, y_a, y_b):
    """Whether the contact points at kernel-frame track y ``y_a`` and ``y_b`` lie in ONE interpenetration
    zone of O's main axis at approach ``approach`` of O (``regions.regions(zone_merge=True)``'s test)."""
    ct = math.cos(theta)
    za = _zone_index(axis, m, approach, yo, ct, y_a)
    return za >= 0 and za == _zone_index(axis, m, approach, yo, ct, y_b)


@njit(cache=True)
def combined(ea, eb, theta_a, theta_b):
    """The combination rule of ``regions.regions`` for two live regions with zone edges ``ea``, ``eb``
    (``interpenetration_edges``) and contact angles (rad): 1 when they are one region (zones closer than
    COMBINE_MM with a plane gap error below COMBINE_GAP_ERROR, or closer than SEPARATE_MM below
    SIMILAR_GAP_ERROR; ``regions.plane_gap_error``), 0 when they stay apart, -1 when the zones overlap
    laterally (the rule's order by lower edge is frame dependent there: the caller falls back)."""
    lo_a, hi_a = min(ea[0], ea[2]), max(ea[0], ea[2])
    lo_b, hi_b = min(eb[0], eb[2]), max(eb[0], eb[2])
    if lo_a > lo_b:
        ea, eb = eb, ea
        lo_a, hi_a, lo_b, hi_b = lo_b, hi_b, lo_a, hi_a
    if lo_b <= hi_a:
        return -1
    # facing edges: the upper edge of the lower zone, the lower edge of the upper one
    ka = 0 if ea[0] >= ea[2] else 2
    kb = 0 if eb[0] <= eb[2] else 2
    dist = math.hypot(eb[kb] - ea[ka], eb[kb + 1] - ea[ka + 1])
    err = _plane_gap_error(theta_b, theta_a)
    near = (dist < COMBINE_MM and err < COMBINE_GAP_ERROR) or (dist < SEPARATE_MM and err < SIMILAR_GAP_ERROR)
    return 1 if near else 0


@njit(cache=True)
def _near_window_end(axis, m, approach, y_window, y_cut):
    """Whether a region's run f < approach on its basin's main axis (first ``m`` nodes) comes within
    WINDOW_EDGE_NODES of the axis end that lies at the window's end (where the window's axis ends before
    the whole profile's and its end nodes lack the Bessel term).  The basin's other end is the separating
    maximum, the same in the window as on the whole profile.  y_window, y_cut: the locus' track y (mm,
    kernel frame) at the basin's window-side point and at the separating maximum; the axis runs with track
    y (cos(theta) > 0), so the window side is its first node when y_window < y_cut (a point without a
    locus value: True)."""
    if not (math.isfinite(y_window) and math.isfinite(y_cut)):
        return True
    ia, ib = run_span(axis[2], m, approach)
    if ia < 0:
        return False
    if y_window < y_cut:
        return ia <= WINDOW_EDGE_NODES
    return ib >= m - 1 - WINDOW_EDGE_NODES


@njit(cache=True)
def order_as_merged(res, npch, merged, fixed):
    """Put the patches in ``contact._per_region``'s order: sorted by falling force when the result is merged
    (``contact._merge``), the model's own order when its one result is returned as it is.  Which of the two
    happens for a one-result wheel hangs on ``approach_mm == delta`` of the region to the last bit; with a
    prescribed approach (``fixed``) that is a rounding of ((delta - a_O) cos / cos), which the hot path's
    O (the same numbers to ~1e-13 mm) cannot reproduce: then False (the caller falls back) unless both orders
    are the same.  In mode "penetration" delta = a_O and the region's approach is delta exactly."""
    if by_force(res, npch):
        return True
    if fixed:
        return False
    if merged:
        sort_patches(res, npch)
    return True


@njit(cache=True)
def two_regions(prof, par, work, axis, mins, info, crop, crop2, a, b, sliced, reach, r2, sg, h, s_climb,
                 flange_angle, phik, psik, delta, theta_O, dzc_O, tab, cj, ck, cw, w0, wstep, eps, residual, clip,
                 correction, yaw, xd_scaled, strip_mm, min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T,
                 E_star, prominence, merge_mm, gap3d, fixed, ws, res):
    """A wheel with two contact points (O = row 0 of ``mins``, the other = row r2; O's analysis in axis /
    info) at approach ``delta`` of O, as ``contact.solve_wheel`` solves it (``geometry.regions``): each
    point in its own plane (``point_geometries``: origin at its minimum, main axis over its basin up to the
    separating maximum, ``locus.wheel_analysis`` with the point forced), its approach from the one rigid
    motion delta_r = a_r + (delta - a_O) cos(theta_r) / cos(theta_O) (``regions.region_approach_mm``), its
    own MKP solve, the patches of both (by falling force, ``contact._merge``).  FALLBACK where the general
    path does something else: the regions combined (<4 mm / 4-8 mm rule) or on one interpenetration zone
    (``ZONE_REGION_MODELS``: solved in a weighted plane), a region off the profile data or climbing, a live
    region without a patch; RETRY when a region reaches beyond the window.  Its arrays come from ``ws``
    (``models.workspace``; the caller resets it per wheel)."""
    ct_O = math.cos(theta_O)
    a_O = -dzc_O * ct_O
    y_pt = (mins[0, 2], mins[r2, 2])
    yO, zO = info[6], info[7]
    zoned = same_zone(axis, int(info[13]), delta, info[6], theta_O, y_pt[0], y_pt[1])
    idx = (int(mins[0, 7]), int(mins[r2, 7]))
    cut = basin_cut(work[3, a:b], idx[0], idx[1])
    rg = take(ws, 18).reshape((2, 9))   # per region: approach, theta (kernel), origin x, y, z, crop nodes, live,
    #                                     axis ends
    ct_s, st_s = math.cos(theta_O), math.sin(theta_O)
    rm = take(ws, 18).reshape((2, 9))   # per region: its minimum (the one contact point of its geometry)
    edges = take(ws, 8).reshape((2, 4))
    if par[11] != 0.0:       # each region's axis where f_r < delta_r: dz below dzc_O + delta / cos(theta_O)
        par[11] = 2.0
        par[12] = dzc_O + delta / ct_O
    for k in range(2):
        lower = idx[k] < idx[1 - k]
        par[8] = idx[k]
        par[9] = 0.0 if lower else cut
        par[10] = cut if lower else b - a - 1
        wheel_analysis(prof, par, work, a, b, axis, mins, info)
        m = int(info[13])
        if info[0] == 0.0 or m < 2 or info[15] != 0.0 or info[4] - h < s_climb:
            par[8] = -1.0
            return FALLBACK
        th = info[11]
        c = math.cos(th)
        dk = -info[8] * c + (delta - a_O) * c / ct_O
        live = interpenetration_edges(axis, m, dk, info[6], info[7], th, edges[k])
        nk = 0
        if live:
            if sliced and (info[8] - dzc_O) + dk / c >= reach:
                par[8] = -1.0
                return RETRY
            cb = crop if k == 0 else crop2
            if sliced and _near_window_end(axis, m, dk, work[1, a + (0 if lower else b - a - 1)],
                                           work[1, a + cut]):
                par[8] = -1.0       # the zone's edge may lie beyond the window: the whole profile
                return RETRY
            nk = crop_axis(axis, m, dk, sg, cb, 0)
        rg[k, 0], rg[k, 1], rg[k, 2], rg[k, 3], rg[k, 4] = dk, th, info[5], info[6], info[7]
        rg[k, 5], rg[k, 6] = nk, 1.0 if live else 0.0
        for e in range(2):      # the basin axis' ends seen in O's plane (regions._combined's limits, kernel frame)
            ye = axis[0, 0] if e == 0 else axis[0, m - 1]
            rg[k, 7 + e] = (info[6] + ye * c - yO) * ct_s - (info[7] - ye * math.sin(th) - zO) * st_s
        rm[k, :] = mins[0, :]
    par[8] = -1.0
    nlive = int(rg[0, 6] + rg[1, 6])
    if nlive == 0:
        return FALLBACK
    if nlive == 2:
        near = combined(edges[0], edges[1], rg[0, 1], rg[1, 1])
        if near < 0 or (near == 0 and zoned):
            return FALLBACK     # the order of the rule undefined / one zone: a weighted plane (ZONE_REGION_MODELS)
        if near == 1:
            return _one_plane(prof, par, work, axis, mins, info, crop, a, b, sliced, r2, sg, rg, flange_angle, phik,
                              psik, delta, theta_O, dzc_O, tab, cj, ck, cw, w0, wstep, eps, residual, clip,
                              correction, yaw, xd_scaled, strip_mm, min_strips, max_strips, coupled, order, gl_t,
                              gl_w, leg_T, E_star, prominence, merge_mm, gap3d, fixed, ws,
                              res)
    for k in range(2):
        if rg[k, 6] != 0.0 and rg[k, 5] <= 0.0:
            return FALLBACK     # a separate region's run reaches its basin's end (the general path: a message)
    first = 1 if rg[1, 0] > rg[0, 0] else 0     # the deeper region first (regions' order)
    p = 0
    for q in range(2):
        k = first if q == 0 else 1 - first
        if rg[k, 6] == 0.0:
            continue
        th = rg[k, 1]
        cb = crop if k == 0 else crop2
        nc = int(rg[k, 5])
        ck_, sk_ = math.cos(th), math.sin(sg * th)
        npch = solve_plane(cb, nc, rg[k, 0], ck_, sk_,
                            sg, rg[k, 2], rg[k, 3], rg[k, 4], rm[k:k + 1], 1, flange_angle, phik, psik, gap3d, tab,
                            cj, ck, cw, w0, wstep, eps, residual, clip, correction, yaw, xd_scaled, strip_mm,
                            min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T, E_star,
                            prominence, merge_mm, ws, res, p)
        if npch <= 0:          # FALLBACK, or a live region without a patch (the general path's message)
            return FALLBACK
        p += npch
    # one live region in O's own plane and approach: the model's result as it is (contact._per_region)
    if not order_as_merged(res, p, nlive == 2 or rg[first, 0] != delta, fixed and nlive == 1):
        return FALLBACK
    totals(res, p)
    return 0


@njit(cache=True)
def _merge_span_matters(f, level, merge_below, prominence, merge_mm, dy, ws):
    """Whether the coupled rule's basins of ``f`` (``basins.basins_below`` at ``level``) hang on the last
    bits of the axis step ``dy`` (mm) its merge span ``merge_mm / dy`` is counted in: two minima exactly
    that many nodes apart (the span is compared with whole node counts, so the spans just below and just
    above cover every step that rounds to ``dy``).  False without the coupled rule (``prominence`` 0).  ws: the
    workspace of the basins (``models.workspace``)."""
    if not prominence > 0.0:
        return False
    span = merge_mm / dy
    lo = basins_below(f, level, prominence, merge_below, span * (1.0 - MERGE_SPAN_REL), ws)
    hi = basins_below(f, level, prominence, merge_below, span * (1.0 + MERGE_SPAN_REL), ws)
    if lo.shape[0] != hi.shape[0]:
        return True
    for i in range(lo.shape[0]):
        for c in range(3):
            if lo[i, c] != hi[i, c]:
                return True
    return False


@njit(cache=True)
def _one_plane(prof, par, work, axis, mins, info, crop, a, b, sliced, r2, sg, rg, flange_angle, phik, psik, delta,
               theta_O, dzc_O, tab, cj, ck, cw, w0, wstep, eps, residual, clip, correction, yaw, xd_scaled, strip_mm,
               min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T, E_star, prominence,
               merge_mm, gap3d, fixed, ws, res):
    """Two regions the <4 mm / 4-8 mm rule combines (``regions._combined`` with O a member): ONE solve in O's
    plane on O's main axis restricted to the members' basins (``rg[:, 7:9]``: their axis ends in O's plane),
    at the approach ``regions.region_approach_mm`` gives the group; flange flags from both contact points.
    The model sees that whole restricted axis (its coupled secondary rule over several basins depends on
    more than the nodes f < delta), or with ``HotPath(axis_span=True)`` its nodes f < d plus
    GROUP_CROP_NODES.  On a window (``sliced``) only the latter: the window's basins end at the window, so
    its limits lie inside the whole profile's, and the crop must lie WINDOW_EDGE_NODES inside them (where
    the window's axis nodes are the whole axis' own); the one number of the whole restricted axis the crop
    cannot know, the step its first node gives the coupled rule's merge span, must not matter
    (``_merge_span_matters``).  Anything else on a window: RETRY (the whole profile).  With the crop, O's axis
    is built only where f < d can lie (``locus._node_span``), the whole of it only when the crop is not
    inside the limits on the whole profile.  Its arrays come from ``ws`` (``models.workspace``)."""
    ct_O = math.cos(theta_O)
    a_O = -dzc_O * ct_O
    d = a_O + (delta - a_O) * ct_O / ct_O       # region_approach_mm of the group (same plane as O)
    crop_group = par[11] != 0.0     # HotPath(axis_span=True): the group's axis cropped to f < d
    if sliced and not crop_group:
        return RETRY        # the group's whole restricted axis: the whole profile
    par[8] = -1.0
    lo = np.inf
    hi = -np.inf
    for k in range(2):
        for e in range(2):
            v = sg * rg[k, 7 + e]
            lo = min(lo, v)
            hi = max(hi, v)
    spans = take(ws, 6).reshape((2, 3))
    n = nvar = 0
    for whole in (False, True):
        # O's axis again: with the group crop first only where f < d can lie (``locus._node_span`` at d in
        # O's plane; the crop and its checks read nothing else, every other node has f >= d), the whole axis
        # when the crop is not inside the limits on the whole profile (the whole restricted axis is solved)
        span = crop_group and not whole
        par[11] = 1.0 if span else 0.0
        par[12] = d
        wheel_analysis(prof, par, work, a, b, axis, mins, info)
        m = int(info[13])
        # O's axis (output order) within [lo, hi]: regions._combined's restriction (+-1e-9) and the solver's
        # limit_columns (closed interval).  A node within LIMIT_TIE_MM of a limit is in or out by the last bits
        # of the limit (region 0's ends are O's nodes rotated by 0): solved with and without such nodes,
        # served when both give the same patches
        n = 0
        s0 = 0
        s1 = 0
        for j in range(m):
            q = j if sg > 0.0 else m - 1 - j
            v = sg * axis[0, q] + 0.0
            if lo - LIMIT_TIE_MM <= v <= hi + LIMIT_TIE_MM:
                if v < lo + LIMIT_TIE_MM:
                    s0 = n + 1
                if v <= hi - LIMIT_TIE_MM:
                    s1 = n + 1
                crop[0, n] = v
                for r in range(1, 6):
                    crop[r, n] = axis[r, q]
                n += 1
        if s1 - s0 < 2 or not (min(crop[2, 0], crop[2, s0]) >= d and min(crop[2, n - 1], crop[2, s1 - 1]) >= d):
            # too short, or a patch would reach the limits (the general path: a message); a window's limits
            # are not the whole profile's
            return RETRY if sliced else FALLBACK
        # the solves: (0, n) and, when a node ties with a limit, (s0, s1) without the tying nodes; each counts
        # the coupled rule's merge span in its own axis' first step (mkp_solver: merge_mm / axis.dy_mm)
        nvar = 2 if (s0 > 0 or s1 < n) else 1
        spans[0, 0], spans[0, 1], spans[0, 2] = 0, n, crop[0, 1] - crop[0, 0]
        spans[1, 0], spans[1, 1], spans[1, 2] = s0, s1, crop[0, s0 + 1] - crop[0, s0]
        if not crop_group:
            break
        # the nodes f < d plus GROUP_CROP_NODES on each side give the same patches as the whole restricted
        # axis (mkp_core and the coupled rule read nothing beyond a run's neighbours; the one far dependence
        # is the merge span's step, kept above) when no limit node or tie is among them: both solves on that
        # crop
        ia, ib = run_span(crop[2], n, d)
        found = ia >= 0
        inside = found and ia > s0 + WINDOW_EDGE_NODES and ib < s1 - 1 - WINDOW_EDGE_NODES
        ia = max(ia - GROUP_CROP_NODES, 0)
        ib = min(ib + GROUP_CROP_NODES, n - 1)
        if sliced and not (inside and not _merge_span_matters(crop[2, ia:ib + 1], d, eps * d, prominence,
                                                              merge_mm, spans[0, 2], ws)):
            return RETRY
        if found and ia >= s0 and ib < s1:
            for v in range(2):
                spans[v, 0], spans[v, 1] = ia, ib + 1
            if nvar == 2 and (spans[1, 2] == spans[0, 2] or sliced):
                nvar = 1        # (sliced: the step does not matter, _merge_span_matters)
            break
    pts = take(ws, 18).reshape((2, 9))
    pts[0, :] = mins[0, :]
    pts[1, :] = mins[r2, :]
    st_out = math.sin(sg * theta_O)
    ref = take(ws, MAX_PATCHES + 1)
    npch = 0
    for var in range(nvar):
        i0, i1 = int(spans[var, 0]), int(spans[var, 1])
        npch = solve_plane(crop, i1 - i0, d, ct_O, st_out, sg, info[5], info[6], info[7], pts, 2, flange_angle, phik,
                           psik, gap3d, tab, cj, ck, cw, w0, wstep, eps, residual, clip, correction, yaw, xd_scaled,
                           strip_mm, min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T, E_star, prominence,
                           merge_mm, ws, res, 0, spans[var, 2], i0)
        if npch <= 0:
            return FALLBACK
        if var == 0:
            ref[0] = npch
            for p in range(npch):
                ref[1 + p] = res[N_WHEEL + p * N_PATCH + 9]
        elif ref[0] != npch:
            return FALLBACK
        else:
            for p in range(npch):
                if abs(res[N_WHEEL + p * N_PATCH + 9] - ref[1 + p]) > 1e-9 * abs(ref[1 + p]):
                    return FALLBACK
    if not order_as_merged(res, npch, d != delta, fixed):
        return FALLBACK
    totals(res, npch)
    return 0
