"""Contact regions of one wheel, each in its own contact plane (docs/geometry.md, "Contact regions").

A wheel in two-point contact (tread + flange) has separate contact regions: its contact points (locus
minima within the multi-point threshold) each with a basin of the vertical separation, bounded by the
separating maxima.  Every region gets its own ``WheelGeometry``: origin at its own minimum, plane
tangent there, its own gap, approach, contact angle and rolling radius (``point_geometries``).  All
regions share the wheelset's one rigid motion (``region_approach_mm``).  ``regions`` groups them for one
approach of O: regions whose interpenetration zones come closer than ``COMBINE_MM`` (or closer than
``SEPARATE_MM``) are one region solved in one plane if that plane serves both (``plane_gap_error``
below ``COMBINE_GAP_ERROR`` / ``SIMILAR_GAP_ERROR``); the rule and the tests that decided it are in
docs/geometry.md.  Units: mm, rad.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

import numpy as np

from . import locus as _locus

__all__ = ["COMBINE_MM", "COMBINE_GAP_ERROR", "SEPARATE_MM", "SIMILAR_GAP_ERROR", "REGION_DEPTH", "TURN_MIN_RAD",
           "TURN_FULL_RAD",
           "plane_gap_error", "point_geometries", "regions", "region_approach_mm", "weighted_plane"]

# when two contact regions are solved as one (in one plane, interacting elastically); docs/geometry.md,
# "Contact regions", pinned by test/test_kvm_twopoint.py:
COMBINE_MM = 4.0          # interpenetration zones closer than this (mm) are one (CONTACT's D_COMB) ...
COMBINE_GAP_ERROR = 0.05  # ... if one plane changes neither's planar gap by more than this (cos ratio)
SEPARATE_MM = 8.0         # farther than this (mm): always separate (CONTACT's D_SEP)
SIMILAR_GAP_ERROR = 0.005  # in between: one when one plane serves both to this (angles within ~0.1 rad)
#: where O's approach exceeds the multi-point threshold, the contact points are searched within this multiple of
#: it (the separation a region may have and still interpenetrate at that approach of O; the hot path's too)
REGION_DEPTH = 2.0
TURN_MIN_RAD = 0.02       # weighted_planes: turn a region's plane only when the weighted angle differs more,
TURN_FULL_RAD = 0.05      # fully from this difference on (linear in between: continuous in the approach)


def plane_gap_error(theta_a_rad: float, theta_b_rad: float) -> float:
    """Relative change of a region's planar gap (vertical gap x cos(theta)) when it is solved in the plane
    of the other region: max(cos a / cos b, cos b / cos a) - 1 (0 for parallel planes).

    Parameters
    ----------
    theta_a_rad, theta_b_rad : float
        Contact angles of the two regions (rad).

    Returns
    -------
    float
        The gap error (dimensionless): 0.039 for tread 0.125 / flange root 0.30 rad, 1.7 for flange root
        0.43 / flank 1.22 rad.
    """
    ca, cb = math.cos(theta_a_rad), math.cos(theta_b_rad)
    return max(ca / cb, cb / ca) - 1.0


def point_geometries(w) -> list:
    """One geometry per contact point, each in the point's OWN contact plane (docs/geometry.md).

    Parameters
    ----------
    w : WheelGeometry
        The wheel's full geometry at its pose (built by a ``ContactGeometry``; cached on it).

    Returns
    -------
    list of WheelGeometry
        Entry k: origin at contact point k, theta_c its contact angle, main axis limited to its basin
        of the vertical separation (between the separating maxima), ``approach_mm`` its own
        (-dz_k cos(theta_k)), ``lateral_limits_mm`` the basin's extent.  A wheel with one contact
        point returns ``[w]``.
    """
    if len(w.contact_points) <= 1 or not w.valid:
        return [w]
    if w._point_geoms is None:
        if w._parent is None:
            raise ValueError("point_geometries: this WheelGeometry was copied without its ContactGeometry")
        out = []
        basins = w._parent.basins(w)
        for k, cp in enumerate(w.contact_points):
            g = w._parent._wheel(w.pose, w.side, w._point_index[k], cp, basins[k])
            if g.valid and g._axis_data is not None:
                g._limits = (float(g._axis_data[0, 0]), float(g._axis_data[0, -1]))
            out.append(g)
        w._point_geoms = out
    return w._point_geoms


def regions(w, approach_mm: Optional[float] = None, combine_mm: float = COMBINE_MM,
            weighted_planes: bool = False, zone_merge: bool = False) -> list:
    """The wheel's separate contact regions at approach ``approach_mm`` of O, each in its own plane.

    Parameters
    ----------
    w : WheelGeometry
        The wheel's full geometry at its pose.
    approach_mm : float, optional
        Approach of the initial point O along its normal (mm); default ``w.approach_mm`` (the pose).
        Every region's approach follows from the same rigid vertical motion (``region_approach_mm``).
    combine_mm : float
        Regions whose interpenetration zones {gap < approach} come closer than this (mm, track y-z
        distance between their nearest edges) are one region solved in one plane (the plane of the
        point O, or of the deepest member) when that plane changes neither's planar gap by more than
        ``COMBINE_GAP_ERROR`` (``plane_gap_error``); so are regions closer than ``SEPARATE_MM`` when
        the error is below ``SIMILAR_GAP_ERROR``.  Default 4 mm, CONTACT's combination distance
        (docs/geometry.md, "Contact regions").
    weighted_planes : bool
        Turn each region's plane to the interpenetration-weighted mean inclination of its surface where
        that differs from the angle at its minimum by more than ``TURN_MIN_RAD`` (``weighted_plane``;
        wide, conformal zones on the gauge corner).  False keeps the one-point hot path at ``[w]``.
    zone_merge : bool
        Also make one region of neighbouring regions that lie in ONE interpenetration zone of CONTACT's
        rule (a connected run of vertical penetration along the locus, ``patch_rule.zone_spans``), whatever
        their planes: contact points on one connected zone interact as one elastic body (docs/kvm.md,
        "CONTACT's patch rule"); the model's secondary rule then handles the several minima on the one
        main axis.  Only merges: never splits what the default rule keeps together.  A group that only the
        zone rule joins is solved in the plane of its weighted mean inclination (``weighted_plane``,
        CONTACT's reference angle; its geometry carries ``zone_region = True``, so that the solver lets the
        forces act along that plane's normal, as CONTACT's patch does).

    Returns
    -------
    list of WheelGeometry
        ``[w]`` for a wheel with one contact point (the one-patch hot path); otherwise one geometry
        per region that interpenetrates at this approach (the deepest first), each anchored at its
        own minimum: ``point_geometries()`` entries, or for a combined group one geometry (``_combined``)
        limited to the group's basins.  Empty when nothing interpenetrates.
    """
    delta = w.approach_mm if approach_mm is None else float(approach_mm)
    if not w.valid:
        return [w]
    if delta > w._threshold:
        # deeper than the points were searched for: regions further up may touch too
        out = regions(_deeper(w, delta), delta, combine_mm, zone_merge=zone_merge)
        return [weighted_plane(w, g, delta) for g in out] if weighted_planes else out
    if len(w.contact_points) <= 1:
        return [weighted_plane(w, w, delta)] if weighted_planes else [w]
    pts = point_geometries(w)
    live = []
    for k, g in enumerate(pts):
        if not g.valid:
            continue
        dk = region_approach_mm(w, g, delta)
        ext = _interpenetration(g, dk)
        if ext is not None:
            live.append((k, g, dk, ext))
    if len(live) <= 1:
        single = [g for _, g, _, _ in live]
        return [weighted_plane(w, g, delta) for g in single] if weighted_planes else single
    live.sort(key=lambda t: t[3][0][0])   # by track y0 of the lower edge
    zone_of = _zone_index(w, delta, [t[0] for t in live]) if zone_merge else {}
    groups = [[live[0]]]
    by_zone = [False]   # per group: joined by the zone rule alone somewhere
    for item in live[1:]:
        prev = groups[-1][-1]
        (ya, za), (yb, zb) = prev[3][1], item[3][0]
        dist = math.hypot(yb - ya, zb - za)
        err = plane_gap_error(item[1].theta_c_rad, prev[1].theta_c_rad)
        same_zone = zone_of.get(item[0], -1) >= 0 and zone_of.get(item[0]) == zone_of.get(prev[0])
        near = (dist < combine_mm and err < COMBINE_GAP_ERROR) or (dist < SEPARATE_MM and err < SIMILAR_GAP_ERROR)
        if same_zone or near:
            groups[-1].append(item)
            by_zone[-1] = by_zone[-1] or not near
        else:
            groups.append([item])
            by_zone.append(False)
    out = []
    for grp, zoned in zip(groups, by_zone):
        if len(grp) == 1:
            out.append((grp[0][2], grp[0][1]))
            continue
        g = _combined(w, [t[0] for t in grp])
        if zoned:
            g = weighted_plane(w, g, delta)   # a copy of w or a new geometry: never w itself
            g.zone_region = True
        out.append((region_approach_mm(w, g, delta), g))
    out.sort(key=lambda t: -t[0])
    res = [g for _, g in out]
    return [weighted_plane(w, g, delta) for g in res] if weighted_planes else res


def weighted_plane(base, g, approach_mm: float):
    """The region ``g`` in the plane of its weighted mean inclination (CONTACT's reference angle).

    CONTACT sets a patch's contact reference angle to the mean surface inclination over its
    interpenetration zone, weighted by the squared interpenetration integrated along x (per strip
    pen^2.5 sqrt(2 R), ``m_wr_locatecp.compute_wgt_center_1d``).  For a Hertz-like zone that is the angle
    at the minimum (P1_right: within 0.01 rad); for a zone spread along the curved gauge corner it is the
    better single plane: the planar gap (vertical gap x cos(theta)) of the plane at the minimum
    underestimates the gap of every point inclined less, and spreads the patch (docs/kvm.md).

    Parameters
    ----------
    base : WheelGeometry
        The wheel's full geometry (for the rigid motion, ``region_approach_mm``).
    g : WheelGeometry
        One region of ``base`` (``regions``).
    approach_mm : float
        Approach of O (mm).

    Returns
    -------
    WheelGeometry
        ``g`` itself when the weighted angle is within ``TURN_MIN_RAD`` of ``g.theta_c_rad`` or nothing
        interpenetrates; else a copy whose plane (through the same origin) is inclined toward the
        weighted angle (fully from ``TURN_FULL_RAD`` on, linearly in between, so that the result is
        continuous in the approach): main-axis lateral coordinates and f rescaled (y = (y0 - y_O) / cos(theta),
        f = vertical gap x cos(theta)), approach_mm = -dz_O cos(theta), lateral limits and contact points rescaled.
    """
    a = g._axis_data
    if a is None or not g.valid:
        return g
    d = region_approach_mm(base, g, approach_mm)
    pen = d - a[2]
    sel = pen > 0.0
    if not np.any(sel):
        return g
    phi, psi = g._kpose[2], g._kpose[3]
    ang = g.sign * _locus.normal_angle(a[4, sel], phi, psi)
    wgt = pen[sel] ** 2.5 * np.sqrt(a[3, sel])
    ok = np.isfinite(ang)
    if not np.any(ok):
        return g
    tw = float(np.sum(wgt[ok] * ang[ok]) / np.sum(wgt[ok]))
    dev = abs(tw - g.theta_c_rad)
    if dev <= TURN_MIN_RAD:
        return g
    # ramp from no turn at TURN_MIN_RAD to the full weighted angle at TURN_FULL_RAD: continuous in the
    # approach, so a prescribed-load search sees a continuous vertical force
    th = g.theta_c_rad + (tw - g.theta_c_rad) * min(1.0, (dev - TURN_MIN_RAD) / (TURN_FULL_RAD - TURN_MIN_RAD))
    r = math.cos(g.theta_c_rad) / math.cos(th)
    c = _copy_geometry(g)
    c._axis_data = np.ascontiguousarray(np.vstack([a[0] * r, a[1], a[2] / r, a[3], a[4], a[5]]))
    c.theta_c_rad = th
    c.approach_mm = g.approach_mm / r
    if g._limits is not None:
        c._limits = (g._limits[0] * r, g._limits[1] * r)
    c.contact_points = [replace(p, y_plane_mm=p.y_plane_mm * r, separation_mm=p.separation_mm / r)
                        for p in g.contact_points]
    c._point_geoms = g._point_geoms
    return c


def _zone_index(w, approach_mm: float, points: list[int]) -> dict[int, int]:
    """Index of CONTACT's interpenetration zone (``patch_rule.zone_spans``) that holds contact point k of
    ``w`` at approach ``approach_mm`` of O, for k in ``points``; -1 for a point outside every zone."""
    from .patch_rule import zone_spans

    spans = zone_spans(w, approach_mm)
    out = {}
    for k in points:
        yk = float(w.contact_points[k].track_mm[1])
        out[k] = next((i for i, (lo, hi) in enumerate(spans) if lo <= yk <= hi), -1)
    return out


def _deeper(w, approach_mm: float):
    """This pose's geometry with the contact points searched up to REGION_DEPTH x ``approach_mm``."""
    if w._parent is None:
        raise ValueError("regions: the approach exceeds the multi-point threshold and this WheelGeometry "
                         "was copied without its ContactGeometry (the deeper points cannot be searched)")
    g = w._parent._wheel(w.pose, w.side, -1, None, threshold_mm=REGION_DEPTH * approach_mm)
    return g


def _combined(w, members: list[int]):
    """Geometry of a combined group of contact points, solved in one plane: the plane of O when O is a
    member (its main axis restricted to the members' basins), else the plane of the member deepest along
    its own normal with the main axis over the union of the members' basins; limited laterally to that
    span."""
    pts = point_geometries(w)
    if 0 not in members:
        deep = max(members, key=lambda k: pts[k].approach_mm)
        bs = w._basins   # filled by point_geometries above
        basin = (min(bs[k][0] for k in members), max(bs[k][1] for k in members))
        g = w._parent._wheel(w.pose, w.side, w._point_index[deep], w.contact_points[deep], basin)
        if g.valid and g._axis_data is not None:
            g._limits = (float(g._axis_data[0, 0]), float(g._axis_data[0, -1]))
        return g
    g = _copy_geometry(w)
    lo, hi = math.inf, -math.inf
    for k in members:
        pk = pts[k]
        if pk._limits is None:
            continue
        for yk in pk._limits:
            t = pk.plane_to_track(0.0, yk)
            y = g.track_to_plane_y(float(t[1]), float(t[2]))
            lo, hi = min(lo, y), max(hi, y)
    if math.isfinite(lo) and math.isfinite(hi):
        a = g._axis_data
        keep = (a[0] >= lo - 1e-9) & (a[0] <= hi + 1e-9)
        if np.count_nonzero(keep) >= 2:   # the main axis restricted to the group (as for a single region)
            g._axis_data = np.ascontiguousarray(a[:, keep])
        g._limits = (lo, hi)
    return g


def _interpenetration(w, approach_mm: float) -> Optional[tuple[tuple[float, float], tuple[float, float]]]:
    """Track (y0, z0) of the lower and upper lateral edge of {f(y) < approach} around O on this
    geometry's main axis (mm), or None when it does not interpenetrate."""
    if not (approach_mm > 0.0) or w._axis_data is None:
        return None
    y, f = w._axis_data[0], w._axis_data[2]
    k0 = int(np.argmin(np.abs(y)))
    if f[k0] >= approach_mm:
        return None
    i = k0
    while i > 0 and f[i - 1] < approach_mm:
        i -= 1
    j = k0
    while j < y.size - 1 and f[j + 1] < approach_mm:
        j += 1
    a = w.plane_to_track(0.0, float(y[i]))
    b = w.plane_to_track(0.0, float(y[j]))
    ea, eb = (float(a[1]), float(a[2])), (float(b[1]), float(b[2]))
    return (ea, eb) if ea[0] <= eb[0] else (eb, ea)


def region_approach_mm(base, region, approach_mm: float) -> float:
    """Approach (mm, along the region's own normal) of ``region`` when O of ``base`` has ``approach_mm``.

    Parameters
    ----------
    base, region : WheelGeometry
        The wheel's full geometry and one of its regions (``regions``), same pose.
    approach_mm : float
        Approach of O along its normal (mm).

    Returns
    -------
    float
        The region's normal approach (mm; <= 0: it does not reach its rail).

    All regions share the wheelset's rigid motion: a vertical shift dv of the wheel changes every
    region's vertical interpenetration by dv, its normal approach by dv cos(theta).  With the pose's own
    approaches a_O (``base.approach_mm``) and a_r (``region.approach_mm``):
    delta_r = a_r + (approach_mm - a_O) cos(theta_r) / cos(theta_O)   (docs/geometry.md, "Contact regions").
    """
    if region is base:
        return float(approach_mm)
    return float(region.approach_mm + (approach_mm - base.approach_mm)
                 * math.cos(region.theta_c_rad) / math.cos(base.theta_c_rad))


def _basins(indices: list[int], dz: np.ndarray) -> list[tuple[int, int]]:
    """Basin (first, last profile index) of each kept contact point: bounded by the highest dz between
    it and its neighbouring kept points (the separating maxima that passed the prominence test), and
    by the finite part of the locus outside them."""
    if len(indices) <= 1:
        return [(-1, -1)] * len(indices)
    order = sorted(range(len(indices)), key=lambda k: indices[k])
    cuts = []
    for a, b in zip(order[:-1], order[1:]):
        ia, ib = indices[a], indices[b]
        seg = dz[ia:ib + 1]
        cuts.append(ia + int(np.argmax(np.where(np.isfinite(seg), seg, -np.inf))))
    n = dz.size
    out: list[tuple[int, int]] = [(-1, -1)] * len(indices)
    for pos, k in enumerate(order):
        lo = cuts[pos - 1] if pos > 0 else 0
        hi = cuts[pos] if pos < len(cuts) else n - 1
        out[k] = (int(lo), int(hi))
    return out


def _copy_geometry(g):
    """A shallow copy of a WheelGeometry with its own lazy caches (main axis, gap offset, limits)."""
    c = type(g).__new__(type(g))
    c.__dict__.update(g.__dict__)
    c._main_axis = None
    c._gap0 = None
    c._point_geoms = None
    c._limits = None
    c.__dict__.pop("_locus_cache", None)   # patch_rule's locus rows belong to the full geometry
    return c
