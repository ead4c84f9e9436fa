"""CONTACT's contact patches and contact planes for one wheel (docs/kvm.md, "CONTACT's patch rule").

Our own implementation of the rule of Vollebregt's CONTACT (``m_wr_locatecp``: ``locate_interpen_1d``,
``compute_wgt_center_1d``, ``sort_cpatches_yvalue``, ``combine_cpatches``, ``turn_cpatch_refangle``,
``set_cpatch_reference``; ``m_wr_undefdist.wr_ud_planar``; ``m_wr_solvecp.wr_setup_cp``), read from its
open source and written anew:

1. Interpenetration zones: along the contact locus (the lowest wheel point of every wheel profile
   point, rows uniform in track y), the maximal runs where the rigidly displaced wheel penetrates the
   rail vertically.  Each zone's lateral edges are the zero crossings of the vertical gap, taken on the
   rail surface (y, z).
2. Weights: row i counts with the squared penetration integrated along x of the quadratic gap
   pen_i - x^2 / (2 R_i): w_i = (16/15) pen_i^2 sqrt(2 R_i pen_i).  A zone's reference point is the
   weighted mean of the rows' (x, y) (on the rail surface), its reference angle the weighted mean of the
   rail surface inclination of its rows.  (CONTACT's source writes the nominal radius for R_i; with it our
   angles lie up to 0.0038 rad from the reference rows' on F2R, with each row's rolling radius 0.0015 rad:
   decided by that test, docs/kvm.md.)  The zone's x range is x_i -+ sqrt(2 R_nom pen_i) over its rows, with
   the wheel's nominal (taping-line) radius, as CONTACT's.
3. Zones sorted from the field side toward the gauge (``sort_cpatches_yvalue``).  Every pair of patches
   whose bounding boxes (x, y, z ranges) are at most ``D_COMB_MM`` apart is combined fully; then every
   pair at most ``D_SEP_MM`` apart is combined keeping each part as a sub-patch (weights, centre and
   angle combined by the weights; the distance is that of the growing combined box).  The box distance
   counts the gap between the x ranges: with yaw a flank zone leads the tread's, so zones can be
   separate although their lateral chord is short.  The elastic interaction between two sub-patches is
   multiplied by ((D_SEP - d) / (D_SEP - D_COMB))^0.8 of their boxes' distance d (1 at D_COMB: one body;
   0 at D_SEP: independent).  This is ``combine_cpatches`` / ``cpatch_distance`` of CONTACT's newer
   source (copyright 2016-2026); the older one compared lateral neighbours by their chord only.  The
   sub-patches split the patch's grid laterally, halfway between neighbouring parts (CONTACT labels the
   elements by the parts' x-s boxes padded by 0.4 D_COMB; an element outside every box then deforms
   nothing, itself included: docs/kvm.md).
4. Separate neighbours whose lateral chord (the y-z distance of the facing edges) lies between D_SEP and
   ``D_TURN_MM`` have their angles turned toward their combined angle by (D_TURN - d) / (D_TURN - D_SEP)
   (``turn_cpatch_refangle``, a-priori angles).
5. Each patch is solved in the plane through its reference point at its reference angle; the undeformed
   distance is the distance between the surfaces along that plane's normal (``normal_gap``), exact for
   any turn, with the wheel in the one rigid pose; the patch's approach is the largest interpenetration
   on its grid.

A zone enters with zero weight, the interaction factor is 1 at D_COMB and the turn 0 at D_TURN, so the
forces are continuous there.  At D_SEP they are continuous only where the chord equals the box distance
(overlapping x ranges): across an x gap the separate patches are not turned (their chord is below D_SEP)
and the forces jump, as CONTACT's do (measured +4.8 % normal at P2R Y = 6.445, test_kvm_contact_rule).
Kernel (right-hand) frame inside, output frame (``WheelGeometry.plane_to_track``) outside.  Units: mm, rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple, Optional

import numpy as np

from .normal_gap import normal_gap_grid

__all__ = ["D_COMB_MM", "D_SEP_MM", "D_TURN_MM", "PatchPlane", "contact_patches", "zone_spans"]

# CONTACT's defaults (m_wrprof_data.wrprof_ini: dist_comb, dist_sep, dist_turn; angl_sep = pi never separates)
D_COMB_MM = 4.0
D_SEP_MM = 8.0
D_TURN_MM = 12.0


@dataclass
class _Zone:
    """One interpenetration zone (or a combination of neighbouring zones), kernel frame (mm, rad)."""

    y_sta: float
    z_sta: float
    y_end: float
    z_end: float
    x_sta: float
    x_end: float
    totgap: float
    x_w: float
    y_w: float
    angle: float
    pen_max: float
    boxes: list = field(default_factory=list)    # sub-patch boxes (_box of each part; [] : one body)


@dataclass
class _Axis:
    """The locus in a patch plane (``PatchPlane.main_axis``): lateral y and x_d (mm)."""

    y_mm: np.ndarray
    xd_mm: np.ndarray


@dataclass
class PatchPlane:
    """One contact patch of CONTACT's rule: its plane and what KVM needs to solve it.

    Attributes (output frame as ``WheelGeometry``): ``theta_c_rad`` the reference angle; ``origin`` the
    track (x0, y0, z0) of the reference point on the rail surface; ``s_range_mm`` the zone's lateral
    extent projected on the plane; ``x_range_mm`` its extent along x (relative to the origin);
    ``lateral_limits_mm`` the plane's window limits (halfway to the neighbouring patches);
    ``subpatch_y_mm`` / ``subpatch_factor`` the sub-patch boundaries (plane y, ascending) and the
    elastic interaction factors across them; ``contact_points`` the wheel's contact points in this
    plane's coordinates.
    """

    theta_c_rad: float
    origin: tuple
    s_range_mm: tuple
    x_range_mm: tuple
    lateral_limits_mm: tuple
    subpatch_y_mm: list
    subpatch_factor: list
    contact_points: list
    weight: float
    _base: object = None
    _shift_mm: float = 0.0

    @property
    def sign(self) -> float:
        return -1.0 if self._base.mirror else 1.0  # type: ignore[attr-defined]

    def plane_to_track(self, x_mm, y_mm):
        """Track position of plane points (mm): x0 = x_o + x, y0 = y_o + y cos(theta), z0 = z_o - y sin(theta)."""
        x, y = np.broadcast_arrays(np.asarray(x_mm, dtype=float), np.asarray(y_mm, dtype=float))
        xo, yo, zo = self.origin
        th = self.theta_c_rad
        return xo + x, yo + y * math.cos(th), zo - y * math.sin(th)

    def track_to_plane_y(self, y0_mm: float, z0_mm: float) -> float:
        """Plane lateral coordinate (mm) of a track point projected along the plane's normal."""
        _, yo, zo = self.origin
        th = self.theta_c_rad
        return (y0_mm - yo) * math.cos(th) - (z0_mm - zo) * math.sin(th)

    def gap_mm(self, x_mm, y_mm) -> np.ndarray:
        """Distance between the surfaces along this plane's normal on the grid (x_mm, y_mm), mm, with the
        wheel in the rigid pose of the solve (< 0: interpenetration; +inf where a surface is missing)."""
        w = self._base
        x = np.ascontiguousarray(np.asarray(x_mm, dtype=float))
        s = np.ascontiguousarray(self.sign * np.asarray(y_mm, dtype=float))
        xo, yo, zo = self.origin
        (_, _, _, _, Y, Zc, phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz, _, _) = w.gap_kernel_args()  # type: ignore[attr-defined]
        loc = _locus_track(w)
        out = np.empty((x.size, s.size))
        normal_gap_grid(x, s, xo, self.sign * yo, zo, self.sign * self.theta_c_rad, Y, Zc + self._shift_mm,  # type: ignore[call-arg]
                        phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz, loc.y, loc.yw, out)
        return out

    @property
    def main_axis(self) -> "_Axis":
        """The contact locus seen in this plane: lateral y (mm, increasing) and x_d(y) of its points relative
        to the origin (for the ERA figures of Eqs. (11), (13), which need x_d along the plane's strips)."""
        loc = _locus_track(self._base)
        _, yo, zo = self.origin
        th = self.theta_c_rad
        s = (self.sign * loc.y - yo) * math.cos(th) - (loc.z_rail - zo) * math.sin(th)   # track_to_plane_y
        order = np.argsort(s)
        return _Axis(y_mm=s[order], xd_mm=(loc.x - self.origin[0])[order])

    def rolling_radius_at(self, y_mm) -> np.ndarray:
        """Rolling radius (mm) of the locus point at the track y of plane points (NaN off the locus)."""
        _, y0, _ = self.plane_to_track(0.0, y_mm)
        loc = _locus_track(self._base)
        yk = self.sign * np.asarray(y0, dtype=float)
        out = np.interp(yk, loc.y, loc.radius)
        return np.where((yk < loc.y[0]) | (yk > loc.y[-1]), np.nan, out)


class _Locus(NamedTuple):
    """The contact locus of a wheel in the kernel frame, rows by increasing track y (mm, rad)."""

    x: np.ndarray          # track x of the locus points
    y: np.ndarray          # track y
    f: np.ndarray          # gap f of the main axis (O's planar gap)
    radius: np.ndarray     # rolling radius R_w
    yw: np.ndarray         # wheel coordinate y_w (Newton start of the normal gap)
    z_rail: np.ndarray     # rail surface z at y
    incl: np.ndarray       # rail surface inclination -atan(dz/dy)


def _locus_track(w) -> _Locus:
    """The locus rows of the full geometry ``w`` in the kernel frame (cached on it)."""
    cached = w.__dict__.get("_locus_cache")
    if cached is not None:
        return cached
    a = w.axis_data
    th_k = w.sign * w.theta_c_rad
    xo, yo, _, _ = w.origin
    if w.mirror:
        a = a[:, ::-1]
        y_plane = -a[0]
    else:
        y_plane = a[0]
    y0 = yo + y_plane * math.cos(th_k)
    r = w._tables.rail
    zr, incl = _rail_at(y0, r.y0_start_mm, r.step_mm, r.z_mm)
    out = _Locus(np.ascontiguousarray(xo + a[1]), np.ascontiguousarray(y0), np.ascontiguousarray(a[2]),
                 np.ascontiguousarray(a[3]), np.ascontiguousarray(a[5]), zr, incl)
    w.__dict__["_locus_cache"] = out
    return out


def _rail_at(y, r0: float, rstep: float, rz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rail surface z and inclination -atan(dz/dy) (kernel frame) at track y (linear table)."""
    y = np.asarray(y, dtype=float)
    u = np.clip((y - r0) / rstep, 0.0, rz.size - 1 - 1e-9)
    k = u.astype(int)
    z = rz[k] + (u - k) * (rz[k + 1] - rz[k])
    k0 = np.clip(k - 1, 0, rz.size - 1)
    k1 = np.clip(k + 2, 0, rz.size - 1)
    slope = (rz[k1] - rz[k0]) / ((k1 - k0) * rstep)
    return z, -np.arctan(slope)


def _zones(w, approach_mm: float) -> list[_Zone]:
    """CONTACT's interpenetration zones along the locus at approach ``approach_mm`` of O (kernel frame)."""
    x0, y0, f, R, _, _, incl = _locus_track(w)
    pen = (approach_mm - f) / math.cos(w.theta_c_rad)   # vertical penetration along the locus
    inside = pen > 0.0
    if not inside.any():
        return []
    r = w._tables.rail
    idx = np.flatnonzero(inside)
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    zones = []
    for run in runs:
        i0, i1 = int(run[0]), int(run[-1])
        p = pen[i0:i1 + 1]
        t0 = np.sqrt(2.0 * R[i0:i1 + 1] * p)
        wt = (16.0 / 15.0) * p * p * t0
        tx = np.sqrt(2.0 * w._tables.R0 * p)    # x extent: the nominal radius (compute_contact_length_1d)
        tot = float(wt.sum())
        ys = _crossing(y0, pen, i0, -1)
        ye = _crossing(y0, pen, i1, +1)
        zs, _ = _rail_at(ys, r.y0_start_mm, r.step_mm, r.z_mm)
        ze, _ = _rail_at(ye, r.y0_start_mm, r.step_mm, r.z_mm)
        xr = x0[i0:i1 + 1]
        zones.append(_Zone(y_sta=ys, z_sta=float(zs), y_end=ye, z_end=float(ze),
                           x_sta=float(np.min(xr - tx)), x_end=float(np.max(xr + tx)), totgap=tot,
                           x_w=float(np.sum(wt * xr) / tot), y_w=float(np.sum(wt * y0[i0:i1 + 1]) / tot),
                           angle=float(np.sum(wt * incl[i0:i1 + 1]) / tot), pen_max=float(p.max())))
    zones.sort(key=lambda z: -z.y_w)    # from the field side toward the gauge (sort_cpatches_yvalue)
    return zones


def zone_spans(w, approach_mm: float) -> list[tuple[float, float]]:
    """Track y spans (mm, output frame, lower < upper) of CONTACT's interpenetration zones (step 1 of the
    module docstring) at approach ``approach_mm`` of O: the connected runs of vertical penetration along
    the locus, each from one zero crossing to the other.

    Parameters
    ----------
    w : WheelGeometry
        The wheel's full geometry at its pose (a valid profile geometry).
    approach_mm : float
        Approach of O along its normal (mm).

    Returns
    -------
    list of (float, float)
        One span per zone (empty when nothing interpenetrates).
    """
    sg = w.sign
    return [tuple(sorted((sg * z.y_sta, sg * z.y_end))) for z in _zones(w, float(approach_mm))]


def _crossing(y: np.ndarray, pen: np.ndarray, i: int, direction: int) -> float:
    """Track y where the penetration crosses zero next to row i (toward ``direction``), linear."""
    j = i + direction
    if j < 0 or j >= y.size:
        return float(y[i])
    return float(y[i] + (y[j] - y[i]) * pen[i] / (pen[i] - pen[j]))


def _distance(a: _Zone, b: _Zone) -> float:
    """Distance (mm) between the gauge-side edge of ``a`` and the field-side edge of ``b`` (b nearer the gauge)."""
    return math.hypot(a.y_sta - b.y_end, a.z_sta - b.z_end)


def _box(z: _Zone) -> tuple:
    """The zone's bounding box (x_sta, x_end, y_sta, y_end, z_sta, z_end), kernel frame (mm)."""
    return (z.x_sta, z.x_end, z.y_sta, z.y_end, z.z_sta, z.z_end)


def _box_distance(a: tuple, b: tuple) -> float:
    """cpatch_distance: distance (mm) between two bounding boxes ``_box``: the gaps between their x
    intervals and between their y intervals, and, when the y intervals are disjoint, the z difference of
    the facing y edges (0 for overlapping intervals)."""
    ax0, ax1, ay0, ay1, az0, az1 = a
    bx0, bx1, by0, by1, bz0, bz1 = b
    dx = ax0 - bx1 if ax0 > bx1 else (bx0 - ax1 if bx0 > ax1 else 0.0)
    if ay0 > by1:
        dy, dz = ay0 - by1, az0 - bz1
    elif by0 > ay1:
        dy, dz = by0 - ay1, bz0 - az1
    else:
        dy = dz = 0.0
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def _absorb(a: _Zone, b: _Zone) -> None:
    """Merge zone ``b`` into ``a``: union of the ranges, weights summed, centre and angle by the weights."""
    if b.y_sta < a.y_sta:
        a.y_sta, a.z_sta = b.y_sta, b.z_sta
    if b.y_end > a.y_end:
        a.y_end, a.z_end = b.y_end, b.z_end
    a.x_sta, a.x_end = min(a.x_sta, b.x_sta), max(a.x_end, b.x_end)
    tot = a.totgap + b.totgap
    a.x_w = (a.x_w * a.totgap + b.x_w * b.totgap) / tot
    a.y_w = (a.y_w * a.totgap + b.y_w * b.totgap) / tot
    a.angle = (a.angle * a.totgap + b.angle * b.totgap) / tot
    a.totgap = tot
    a.pen_max = max(a.pen_max, b.pen_max)


def _combine(zones: list[_Zone], d_comb: float, d_sep: float) -> list[_Zone]:
    """combine_cpatches: every pair of patches (not only lateral neighbours) whose bounding boxes are at
    most d_comb apart is combined fully (pass 1); then pairs at most d_sep apart are combined with each
    part kept as a sub-patch (pass 2, its box in ``boxes``).  The distance is that of the growing
    combined box (``_box_distance``, which counts the gap along x: with yaw, zones whose x ranges do not
    overlap are farther apart than their lateral chord)."""
    out = list(zones)
    for full in (True, False):
        i = 0
        while i < len(out) - 1:
            a = out[i]
            if not full:
                a.boxes = [_box(a)]
            j = i + 1
            while j < len(out):
                b = out[j]
                d = _box_distance(_box(a), _box(b))
                if d > (d_comb if full else d_sep):
                    j += 1
                    continue
                _absorb(a, b)
                if not full:
                    a.boxes.append(_box(b))
                del out[j]
            if len(a.boxes) < 2:
                a.boxes = []
            i += 1
    return out


def _subpatches(pp: "PatchPlane", z: _Zone, d_comb: float, d_sep: float,
                sign: float) -> tuple[list[float], list[list[float]]]:
    """Sub-patch boundaries (plane y, ascending) and interaction matrix of a combined patch: the parts'
    boxes in lateral order, a boundary halfway between neighbours' facing edges; the factor between two
    parts ((D_SEP - d) / (D_SEP - D_COMB))^0.8 of their boxes' distance d (0 beyond D_SEP, at most 1).
    Parts whose lateral ranges overlap (x-separated only, not seen in a lateral split) count as one."""
    if len(z.boxes) < 2:
        return [], []
    parts = []
    for b in z.boxes:
        lo = pp.track_to_plane_y(sign * b[2], b[4])
        hi = pp.track_to_plane_y(sign * b[3], b[5])
        parts.append([min(lo, hi), max(lo, hi), b])
    parts.sort(key=lambda q: q[0])
    merged = [parts[0]]
    for q in parts[1:]:
        m = merged[-1]
        if q[0] <= m[1]:    # lateral overlap: one part
            bm, bq = m[2], q[2]
            lo_m = bm if bm[2] <= bq[2] else bq
            hi_m = bm if bm[3] >= bq[3] else bq
            m[2] = (min(bm[0], bq[0]), max(bm[1], bq[1]), lo_m[2], hi_m[3], lo_m[4], hi_m[5])
            m[1] = max(m[1], q[1])
        else:
            merged.append(q)
    if len(merged) < 2:
        return [], []
    ys = [0.5 * (merged[k][1] + merged[k + 1][0]) for k in range(len(merged) - 1)]
    n = len(merged)
    F = [[1.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            d = _box_distance(merged[i][2], merged[j][2])
            if d_sep > d_comb:
                f = min(1.0, (max(0.0, d_sep - d) / (d_sep - d_comb)) ** 0.8)
            else:
                f = 1.0 if d <= d_comb else 0.0
            F[i][j] = F[j][i] = f
    return ys, F


def _turn(zones: list[_Zone], d_sep: float, d_turn: float) -> None:
    """turn_cpatch_refangle: separate neighbours between d_sep and d_turn turn toward their combined angle."""
    if d_turn <= d_sep:
        return
    angle = [z.angle for z in zones]
    for i in range(len(zones) - 1):
        a, b = zones[i], zones[i + 1]
        d = _distance(a, b)
        if d < d_sep or d > d_turn:
            continue
        comb = (angle[i] * a.totgap + angle[i + 1] * b.totgap) / (a.totgap + b.totgap)
        fac = (d_turn - d) / (d_turn - d_sep)
        a.angle += fac * (comb - angle[i])
        b.angle += fac * (comb - angle[i + 1])


def contact_patches(w, approach_mm: Optional[float] = None, *, d_comb_mm: float = D_COMB_MM,
                    d_sep_mm: float = D_SEP_MM, d_turn_mm: float = D_TURN_MM) -> list[PatchPlane]:
    """The wheel's contact patches by CONTACT's rule at approach ``approach_mm`` of O (module docstring).

    Parameters
    ----------
    w : WheelGeometry
        The wheel's full geometry at its pose (a profile geometry: locus, wheel and rail tables).
    approach_mm : float, optional
        Approach of the initial point O along its normal (mm); default ``w.approach_mm`` (the pose).
        The wheel moves vertically by (approach_mm - w.approach_mm) / cos(theta_O) from the pose (one
        rigid motion for every patch).
    d_comb_mm, d_sep_mm, d_turn_mm : float
        CONTACT's D_COMB, D_SEP, D_TURN (mm): 4, 8, 12 by default.

    Returns
    -------
    list of PatchPlane
        One per patch, heaviest (largest weight) first; empty when nothing interpenetrates.

    Raises
    ------
    ValueError
        For a geometry without locus data (not a valid profile geometry) or unordered thresholds.
    """
    if not (0.0 <= d_comb_mm <= d_sep_mm <= d_turn_mm):
        raise ValueError(f"need 0 <= D_COMB <= D_SEP <= D_TURN, got {d_comb_mm}, {d_sep_mm}, {d_turn_mm}")
    if not getattr(w, "valid", False) or getattr(w, "_tables", None) is None:
        raise ValueError("CONTACT's patch rule needs a valid profile WheelGeometry (locus, wheel and rail tables)")
    delta = w.approach_mm if approach_mm is None else float(approach_mm)
    shift = (delta - w.approach_mm) / math.cos(w.theta_c_rad)
    zones = _combine(_zones(w, delta), d_comb_mm, d_sep_mm)
    _turn(zones, d_sep_mm, d_turn_mm)
    sg = w.sign
    out = []
    r = w._tables.rail
    for i, z in enumerate(zones):
        zo, _ = _rail_at(z.y_w, r.y0_start_mm, r.step_mm, r.z_mm)
        pp = PatchPlane(theta_c_rad=sg * z.angle, origin=(z.x_w, sg * z.y_w, float(zo)), s_range_mm=(0.0, 0.0),
                        x_range_mm=(z.x_sta - z.x_w, z.x_end - z.x_w), lateral_limits_mm=(-math.inf, math.inf),
                        subpatch_y_mm=[], subpatch_factor=[], contact_points=[], weight=z.totgap, _base=w,
                        _shift_mm=shift)
        ends = sorted([pp.track_to_plane_y(sg * z.y_sta, z.z_sta), pp.track_to_plane_y(sg * z.y_end, z.z_end)])
        pp.s_range_mm = (ends[0], ends[1])
        lim = [-math.inf, math.inf]
        for j, lo_side in ((i - 1, False), (i + 1, True)):
            if 0 <= j < len(zones):
                n = zones[j]
                # halfway between this patch's edge and the neighbour's nearest edge (rail surface points)
                ym, zm = ((z.y_sta + n.y_end) / 2, (z.z_sta + n.z_end) / 2) if lo_side else \
                    ((z.y_end + n.y_sta) / 2, (z.z_end + n.z_sta) / 2)
                s = pp.track_to_plane_y(sg * ym, zm)
                if s < 0.0:
                    lim[0] = max(lim[0], s)
                else:
                    lim[1] = min(lim[1], s)
        pp.lateral_limits_mm = (lim[0], lim[1])
        pp.subpatch_y_mm, pp.subpatch_factor = _subpatches(pp, z, d_comb_mm, d_sep_mm, sg)
        pp.contact_points = [replace(c, y_plane_mm=pp.track_to_plane_y(c.track_mm[1], c.track_mm[2]))
                             for c in w.contact_points]
        out.append(pp)
    out.sort(key=lambda p: -p.weight)
    return out
