"""Wheel-rail contact geometry of a yawed wheelset on real profiles (docs/geometry.md).

``ContactGeometry`` prepares everything that does not depend on the pose (profile tables, rail
placement, JIT compilation); ``wheel(pose, side)`` then returns a ``WheelGeometry`` in a few tens of
microseconds: Wang's contact locus (Eq. (8)-(10)), the vertical separation along it, the initial
contact point (global minimum), further contact points (other local minima), the contact angle,
rolling radius and contact positions, the main axis x_d(y) and gap f(y) (Eq. (10), (31)) on a
uniform lateral grid, and on request the full 3-D gap (``gap3d``).

Conventions (docs/geometry.md): paper's track frame, x along the track, y toward the right rail,
z down; mm and rad.  Contact angles are SIGNED as in the seed (tan(delta_w) = -dR_w/dy_w, docs/geometry.md):
theta > 0 on the right wheel's tread, < 0 on the left wheel's, so that in both cases
tan(theta) = -dz_r/dy0, the rail slope in track axes at the contact point.  The contact plane of
each wheel has y in the same sense as track y.

Decisions on the spec's [ASSUMED] points (each checked by test/test_geometry*.py):
* Contact angle / theta_c (A.3.3): the inclination of the wheel's surface normal at the locus point in
  the y0-z0 plane, atan2(n_y, n_z) with n = r + tan(delta_w) l.  It equals the seed's delta_w - phi_w
  exactly at zero yaw; at yaw it is atan(tan(delta_w)/S) - phi to first order, which differs from
  delta_w - phi by up to 3.5 mrad on a 70 deg flange at psi = 0.05.  Only this exact form equals the
  rail slope at the contact point (the A.3.3 check), so it is used everywhere.
* Eq. (10) lateral coordinate: y = (y_d0 - y_d0(O)) / cos(theta_c) (the seed's), because it is the
  one consistent with the planar 3-D gap of D.2 (y0 = y_O + y cos(theta_c)): f(y) = z_wr(x_d(y), y).
* Rigid contact (A.11.10): Z_w and phi_w from min dz_L = min dz_R = 0.
* R(y) = R_w(y) / cos(theta_c) (A.11.4).
* Multi-point contact (D.3): every local minimum of dz whose normal separation
  (dz_i - dz_min) cos(theta_c) <= ``contact_threshold_mm`` (default 0.1 mm) and that is separated from
  a deeper minimum by a maximum at least ``min_prominence_mm`` (default 1e-3 mm) higher.
* Flange: a contact point is ``on_flange`` when |delta_w| >= ``flange_angle_rad`` (default 0.5 rad).
  A contact beyond the steepest point of a real flange (toward the tip) is flange climbing: still
  FLANGE_CONTACT (with a message) while its contact angle is >= ``climb_angle_rad`` (45 deg), then
  OUT_OF_RANGE (derailment; S1002/60E1 1:40 at zero yaw: from Y ~ 10.3 mm).  Also OUT_OF_RANGE: the
  initial contact at the end of the part of the wheel or rail profile that exists, or no locus
  point over the rail.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional, cast

import numpy as np

from . import gap as _gap3d
from . import locus as _locus
from ..results import ContactStatus
from .regions import COMBINE_GAP_ERROR, COMBINE_MM, SEPARATE_MM, SIMILAR_GAP_ERROR, _basins, region_approach_mm
from .track import TrackSetup, WheelsetPose, WheelsetSetup, place_rail
from .wheel import SIDES, ContactPoint, WheelGeometry, _invalid, _WheelTables

__all__ = ["ContactPoint", "WheelGeometry", "ContactGeometry", "SIDES", "COMBINE_MM", "COMBINE_GAP_ERROR",
           "SEPARATE_MM", "SIMILAR_GAP_ERROR", "region_approach_mm"]

# default set-ups of ContactGeometry (frozen dataclasses, so one shared instance is safe)
_DEFAULT_TRACK = TrackSetup()
_DEFAULT_WHEELSET = WheelsetSetup()


class ContactGeometry:
    """Contact geometry of a wheelset on a track, prepared once for given profiles and set-up.

    wheel_left/right: ``profiles.WheelProfile`` (both in the package convention: s + field side);
    rail_left/right: ``profiles.RailProfile`` (both as RIGHT rails: y + field side, z down).
    wheel_step_mm: the wheel profile is sampled on this uniform s grid for the locus (0.1 mm).
    axis_dy_mm: spacing of the main-axis grid (0.1 mm; MainAxis y_mm = k * axis_dy_mm).
    contact_threshold_mm, min_prominence_mm, flange_angle_rad, climb_angle_rad: see the module docstring.
    Profiles may also be given by name or path (``profiles.load_wheel`` / ``load_rail``).
    Not thread-safe (preallocated kernel buffers): use one instance per thread; results
    (``WheelGeometry``) are independent copies.
    """

    def __init__(self, wheel_left, wheel_right, rail_left, rail_right, track: TrackSetup = _DEFAULT_TRACK,
                 wheelset: WheelsetSetup = _DEFAULT_WHEELSET, *, wheel_step_mm: float = 0.1,
                 axis_dy_mm: float = 0.1, contact_threshold_mm: float = 0.1, min_prominence_mm: float = 1e-3,
                 flange_angle_rad: float = 0.5, climb_angle_rad: float = math.pi / 4) -> None:
        for name, v in (("wheel_step_mm", wheel_step_mm), ("axis_dy_mm", axis_dy_mm)):
            if not (math.isfinite(v) and 0.0 < v <= 1.0):
                raise ValueError(f"{name} must lie in (0, 1] mm, got {v}")
        for name, v in (("contact_threshold_mm", contact_threshold_mm), ("min_prominence_mm", min_prominence_mm),
                        ("flange_angle_rad", flange_angle_rad), ("climb_angle_rad", climb_angle_rad)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        self.track = track
        self.wheelset = wheelset
        self.wheel_step_mm = float(wheel_step_mm)
        self.axis_dy_mm = float(axis_dy_mm)
        self.contact_threshold_mm = float(contact_threshold_mm)
        self.min_prominence_mm = float(min_prominence_mm)
        self.flange_angle_rad = float(flange_angle_rad)
        self.climb_angle_rad = float(climb_angle_rad)
        from ..profiles.core import load_rail, load_wheel

        wheel_left, wheel_right = load_wheel(wheel_left), load_wheel(wheel_right)
        rail_left, rail_right = load_rail(rail_left), load_rail(rail_right)
        self.profiles = {"left": (wheel_left, rail_left), "right": (wheel_right, rail_right)}
        h = 0.5 * wheelset.taping_line_mm
        self._tables = {side: self._prepare(side, w, r, h) for side, (w, r) in self.profiles.items()}
        self._warm_up()

    # -- preparation ---------------------------------------------------------------------------
    def _prepare(self, side: str, wheel, rail, h: float) -> _WheelTables:
        grid = wheel.uniform(self.wheel_step_mm)
        s = np.ascontiguousarray(grid.lateral_mm, dtype=float)
        dr = np.ascontiguousarray(grid.values_mm, dtype=float)
        sl = np.ascontiguousarray(grid.slopes, dtype=float)
        if not (np.all(np.isfinite(dr)) and np.all(np.isfinite(sl))):
            raise ValueError(f"wheel profile {wheel.name!r}: non-finite values on the uniform grid")
        R0 = self.wheelset.radius_mm(side)
        prof = np.ascontiguousarray(np.vstack([h + s, R0 + dr, -sl]))
        placed = place_rail(rail, self.track)
        # flange climbing limit: tip = max dr on the flange side; steepest part between tip and s = 0
        # (only for a real flange: tip >= 5 mm above the taping line, face steeper than 45 deg)
        s_climb = -np.inf
        flange = s < 0.0
        if np.any(flange):
            itip = int(np.argmax(np.where(flange, dr, -np.inf)))
            seg = slice(itip, int(np.searchsorted(s, 0.0)))
            mag = np.abs(sl[seg])
            if dr[itip] >= 5.0 and mag.size and mag.max() >= 1.0:
                big = np.nonzero(mag >= 0.99 * mag.max())[0]
                s_climb = float(s[seg][big[0]]) - 0.05
        n = s.size
        hermite = (float(prof[0, 0]), float(self.wheel_step_mm), np.ascontiguousarray(prof[1]),
                   np.ascontiguousarray(sl))
        return _WheelTables(side, prof, s, R0, h, placed, s_climb, hermite,
                            work=np.zeros((4, n)), axis=np.zeros((6, n + 2)), mins=np.zeros((n, 9)),
                            info=np.zeros(len(_locus.INFO_FIELDS)), par=np.full(11, -1.0))

    def _warm_up(self) -> None:
        """Compile (or load from the numba cache) every kernel with the real argument types."""
        g = self.wheel(WheelsetPose(), "right")
        if g.valid:
            g.gap3d(np.linspace(-1.0, 1.0, 3), np.linspace(-1.0, 1.0, 3))
        self._min_dz("right", 0.0, 0.0, 0.0, 0.0)

    # -- per-pose kernels ---------------------------------------------------------------------
    def _kernel_pose(self, side: str, pose: WheelsetPose) -> tuple[float, float, float, float]:
        """(Y, Zc, phi, psi) of the right-hand kernel frame for ``side`` (mirrored for the left wheel)."""
        tb = self._tables[side]
        Y, Z, phi, psi = float(pose.lateral_mm), float(pose.vertical_mm), float(pose.roll_rad), float(pose.yaw_rad)
        if side == "left":
            Y, phi, psi = -Y, -phi, -psi
        return Y, -tb.R0 + Z, phi, psi

    def _min_dz(self, side: str, Y: float, Z: float, phi: float, psi: float, exact: bool = False) -> float:
        """Smallest vertical separation of ``side`` at the pose (mm): as the per-pose geometry sees it (the
        locus at the profile points, ``locus.min_separation``), or with ``exact`` the surfaces' own minimum
        between the profile points (``gap.min_separation_fine``)."""
        tb = self._tables[side]
        if side == "left":
            Y, phi, psi = -Y, -phi, -psi
        w, p, r = tb.work, tb.prof, tb.rail
        args = (p[0], p[1], p[2], Y, -tb.R0 + Z, phi, psi, r.y0_start_mm, r.step_mm, r.z_mm, w[0], w[1], w[2], w[3])
        if exact:
            return _gap3d.min_separation_fine(*args, *tb.hermite)
        return _locus.min_separation(*args)

    def touch_vertical_mm(self, side: str, lateral_mm: float, yaw_rad: float = 0.0, roll_rad: float = 0.0) -> float:
        """Vertical position Z_w (mm, z down) at which the ``side`` wheel just touches its rail.

        Parameters
        ----------
        side : str
            "left" or "right".
        lateral_mm, yaw_rad, roll_rad : float
            Wheelset lateral displacement (mm), yaw and roll (rad).

        Returns
        -------
        float
            Z_w with min dz = 0 on that wheel (dz decreases one for one with Z_w, docs/geometry.md), the minimum
            exact between the profile points (``gap.min_separation_fine``: the surfaces' first touch, to
            compare with an external solver; ``rigid_contact`` keeps the per-pose geometry's own minimum);
            +inf when no locus point lies over the rail.  Z_w + 0.08 places the wheel 0.08 mm below first
            touch, as in the CONTACT reference set-up (docs/kvm.md).

        Raises
        ------
        ValueError
            For a side other than "left" / "right", or a pose value that is not a finite number.
        """
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        vals = (float(lateral_mm), float(yaw_rad), float(roll_rad))
        if not all(map(math.isfinite, vals)):
            raise ValueError(f"touch_vertical_mm needs finite lateral_mm, yaw_rad, roll_rad, got {vals}")
        return float(self._min_dz(side, vals[0], 0.0, vals[2], vals[1], exact=True))

    def wheel(self, pose: WheelsetPose, side: str, point: Optional[int] = None) -> WheelGeometry:
        """Contact geometry of one wheel at one pose (Eq. (8)-(10), (31) of Sun et al. 2020; docs/geometry.md).

        Parameters
        ----------
        pose : WheelsetPose
            The wheelset's pose (mm, rad).
        side : str
            "left" or "right".
        point : int, optional
            None: origin O at the initial (deepest) contact point, main axis over the whole locus.
            k >= 1: the k-th further contact point in its OWN contact plane: O at that point, theta_c
            its contact angle, the main axis over its basin of dz (between the separating maxima),
            ``approach_mm`` its own, ``contact_points`` = [that point] (``WheelGeometry.regions`` gives
            all regions at once).

        Returns
        -------
        WheelGeometry
            Invalid poses give a status (INVALID_INPUT / OUT_OF_RANGE), not an exception.

        Raises
        ------
        ValueError
            For a side other than "left" / "right" or a point beyond the contact points.
        """
        if point is not None and point != 0:
            base = self.wheel(pose, side)
            if not base.valid:
                return base
            if not (isinstance(point, (int, np.integer)) and 0 < point < len(base.contact_points)):
                raise ValueError(f"{side} wheel has {len(base.contact_points)} contact point(s); "
                                 f"point={point!r} is not one of the further points")
            idx = base._point_index[point]
            return self._wheel(pose, side, idx, base.contact_points[point], self.basins(base)[point])
        return self._wheel(pose, side, -1, None)

    def _wheel(self, pose: WheelsetPose, side: str, forced: int, cp: Optional[ContactPoint],
               basin: Optional[tuple[int, int]] = None, threshold_mm: Optional[float] = None) -> WheelGeometry:
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        if not isinstance(pose, WheelsetPose):
            return _invalid(side, ContactStatus.INVALID_INPUT, f"not a WheelsetPose: {pose!r}")
        status, msg = pose.check()
        if status != ContactStatus.OK:
            return _invalid(side, status, msg, pose)
        tb = self._tables[side]
        kpose = self._kernel_pose(side, pose)
        par = tb.par
        par[0], par[1], par[2], par[3] = kpose
        par[4], par[5] = tb.rail.y0_start_mm, tb.rail.step_mm
        thr = self.contact_threshold_mm if threshold_mm is None else float(threshold_mm)
        par[6], par[7], par[8] = self.axis_dy_mm, thr, float(forced)
        par[9], par[10] = basin if basin is not None else (-1.0, -1.0)
        _locus.wheel_kernel(tb.prof, tb.rail.z_mm, par, tb.work, tb.axis, tb.mins, tb.info)
        g = self._build(side, pose, tb, kpose)
        g._threshold = thr
        if cp is not None and g.contact_points:
            p0 = g.contact_points[0]
            g.contact_points = [replace(p0, y_plane_mm=0.0, separation_mm=cp.separation_mm)]
        return g

    def _build(self, side: str, pose: WheelsetPose, tb: _WheelTables, kpose: tuple) -> WheelGeometry:
        info = tb.info
        if info[0] == 0.0:
            return _invalid(side, ContactStatus.OUT_OF_RANGE,
                            f"{side} wheel: no point of the contact locus lies over the rail "
                            f"(Y = {pose.lateral_mm:.2f} mm)", pose)
        m = int(info[13])
        if m < 2:
            return _invalid(side, ContactStatus.OUT_OF_RANGE,
                            f"{side} wheel: contact locus over the rail too short", pose)
        theta = float(info[11])
        ct = math.cos(theta)
        dzc = float(info[8])
        mirror = side == "left"
        sg = -1.0 if mirror else 1.0
        ywc = float(info[4])
        s_c = ywc - tb.h
        g = WheelGeometry(side, ContactStatus.OK, "", pose)
        g.contact_points = self._contact_points(tb, kpose, dzc, ct, sg, int(info[16]), float(info[6]))
        g._point_index = self._last_indices
        if info[15] != 0.0:
            g.status = ContactStatus.OUT_OF_RANGE
            g.message = (f"{side} wheel: contact at the end of the profile data (wheel s = {s_c:.2f} mm, "
                         f"track y0 = {sg * info[6]:.2f} mm): wheelset off the profiles")
        elif s_c < tb.s_climb_mm and abs(theta) < self.climb_angle_rad:
            g.status = ContactStatus.OUT_OF_RANGE
            g.message = (f"{side} wheel: contact at wheel s = {s_c:.2f} mm, beyond the steepest flange point "
                         f"(s = {tb.s_climb_mm + 0.05:.2f} mm), contact angle {abs(theta):.3f} rad below "
                         f"{self.climb_angle_rad:.3f} rad: flange climbing / derailment")
        elif any(p.on_flange for p in g.contact_points):
            g.status = ContactStatus.FLANGE_CONTACT
            if s_c < tb.s_climb_mm:
                g.message = (f"{side} wheel: contact at wheel s = {s_c:.2f} mm lies beyond the steepest flange "
                             f"point (s = {tb.s_climb_mm + 0.05:.2f} mm): the wheelset is climbing the flange")
        if g.status == ContactStatus.OUT_OF_RANGE:
            g.contact_points = []
            return g
        a = tb.axis[:, :m]
        if mirror:
            a = a[:, ::-1].copy()
            a[0] = -a[0] + 0.0
        else:
            a = a.copy()
        g._axis_data = a
        g.theta_c_rad = sg * theta
        g.approach_mm = -dzc * ct
        g._tables = tb
        g._mirror = mirror
        g._origin = (float(info[5]), float(info[6]), float(info[7]), dzc)
        g._kpose = kpose
        g._parent = self
        return g

    def _contact_points(self, tb, kpose, dzc, ct, sg, nmin, y_O) -> list[ContactPoint]:
        mins = tb.mins
        dz_all = tb.work[3]
        # prominence merge: keep a secondary minimum only if the maximum of dz between it and every
        # deeper kept minimum exceeds it by min_prominence_mm
        kept = [0]
        if nmin > 1:
            for r in sorted(range(1, nmin), key=lambda r: mins[r, 4]):
                ok = True
                for k in kept:
                    a, b = sorted((int(mins[r, 7]), int(mins[k, 7])))
                    if dz_all[a:b + 1].max() - mins[r, 4] < self.min_prominence_mm:
                        ok = False
                        break
                if ok:
                    kept.append(r)
        phi, psi = kpose[2], kpose[3]
        rail = tb.rail
        self._last_indices = [int(mins[r, 7]) for r in kept]
        out = []
        for r in kept:
            yw, x0, y0, z0, dz, t, R, _, zr = mins[r].tolist()
            ang = math.atan(t)
            out.append(ContactPoint(
                y_plane_mm=sg * (y0 - y_O) / ct,
                track_mm=(x0, sg * y0, zr),
                wheel_s_mm=yw - tb.h,
                rail_y_mm=rail.to_profile(y0, zr),
                contact_angle_rad=sg * _locus._normal_angle(t, phi, psi),
                rolling_radius_mm=R,
                separation_mm=max((dz - dzc) * ct, 0.0),
                on_flange=abs(ang) >= self.flange_angle_rad))
        return out

    def basins(self, g: WheelGeometry) -> list[tuple[int, int]]:
        """Basin of each contact point of ``g`` along the locus (computed on first use, cached on ``g``).

        Parameters
        ----------
        g : WheelGeometry
            A wheel geometry built by this ContactGeometry (full locus, not a region).

        Returns
        -------
        list of tuple
            (first, last) profile index per contact point: bounded by the highest dz between it and its
            neighbouring contact points (the separating maxima that passed the prominence test).  The
            kernel is run once more for ``g``'s pose (the one-patch hot path never needs this).
        """
        if g._basins is None:
            if len(g._point_index) <= 1:
                g._basins = [(-1, -1)] * len(g._point_index)
            else:
                self._wheel(cast(WheelsetPose, g.pose), g.side, -1, None, threshold_mm=g._threshold)  # g is valid
                g._basins = _basins(g._point_index, self._tables[g.side].work[3])
        return g._basins

    def evaluate(self, pose: WheelsetPose) -> dict[str, WheelGeometry]:
        """Both wheels at one pose.

        Parameters
        ----------
        pose : WheelsetPose
            The wheelset's pose (mm, rad).

        Returns
        -------
        dict
            {"left": WheelGeometry, "right": WheelGeometry}.
        """
        return {side: self.wheel(pose, side) for side in SIDES}

    # -- rigid contact ------------------------------------------------------------------------
    def rigid_contact(self, lateral_mm: float, yaw_rad: float = 0.0, *, tol_mm: float = 1e-9) -> WheelsetPose:
        """Pose with Z_w and roll such that both wheels just touch: min dz_L = min dz_R = 0 (docs/geometry.md).

        Parameters
        ----------
        lateral_mm : float
            Wheelset lateral displacement Y (mm).
        yaw_rad : float
            Yaw angle (rad).
        tol_mm : float
            Tolerance of the roll equation (mm).

        Returns
        -------
        WheelsetPose
            With Z_w and roll solved; status INVALID_INPUT / OUT_OF_RANGE instead of numbers when no
            such pose exists.

        Notes
        -----
        For fixed roll, Z enters dz as -Z exactly, so Z = g(roll) is explicit and the roll solves
        h(roll) = min dz_R(0, roll) - min dz_L(0, roll) = 0, monotone (decreasing) in roll: bracketed
        secant (Illinois).  Non-finite input -> pose with status INVALID_INPUT; no solution within
        |roll| < 0.1 rad or off the profiles -> OUT_OF_RANGE.  The status of each wheel's geometry
        (flange climbing etc.) comes from ``wheel``.
        """
        try:
            Y = float(lateral_mm)
            psi = float(yaw_rad)
        except (TypeError, ValueError):
            return WheelsetPose(math.nan, math.nan, math.nan, math.nan, ContactStatus.INVALID_INPUT,
                                f"lateral {lateral_mm!r} / yaw {yaw_rad!r} are not numbers")
        if not (math.isfinite(Y) and math.isfinite(psi)):
            return WheelsetPose(Y, math.nan, math.nan, psi, ContactStatus.INVALID_INPUT,
                                f"lateral {Y} mm / yaw {psi} rad must be finite")
        st, msg = WheelsetPose(Y, 0.0, 0.0, psi).check()
        if st != ContactStatus.OK:
            return WheelsetPose(Y, math.nan, math.nan, psi, st, msg)

        def h(phi: float) -> float:
            return self._min_dz("right", Y, 0.0, phi, psi) - self._min_dz("left", Y, 0.0, phi, psi)

        a, fa = 0.0, h(0.0)
        if not math.isfinite(fa):
            return WheelsetPose(Y, math.nan, math.nan, psi, ContactStatus.OUT_OF_RANGE,
                                f"Y = {Y} mm: a wheel has no locus point over its rail")
        step = 1e-3 if fa > 0 else -1e-3
        b, fb = a + step, h(a + step)
        while fa * fb > 0:
            a, fa = b, fb
            step *= 2.0
            b = a + step
            if abs(b) > 0.1:
                return WheelsetPose(Y, math.nan, math.nan, psi, ContactStatus.OUT_OF_RANGE,
                                    f"Y = {Y} mm, yaw = {psi} rad: "
                                    "no roll angle |phi| < 0.1 rad puts both wheels on the rails")
            fb = h(b)
            if not math.isfinite(fb):
                return WheelsetPose(Y, math.nan, math.nan, psi, ContactStatus.OUT_OF_RANGE,
                                    f"Y = {Y} mm: a wheel leaves its rail")
        phi = b
        for _ in range(100):  # Illinois on the bracket [a, b], fa * fb < 0
            phi = b - fb * (b - a) / (fb - fa)
            if not (min(a, b) < phi < max(a, b)):
                phi = 0.5 * (a + b)
            fp = h(phi)
            if abs(fp) <= tol_mm or abs(b - a) < 1e-15:
                break
            if fp * fb < 0:
                a, fa = b, fb
            else:
                fa *= 0.5
            b, fb = phi, fp
        Z = self._min_dz("right", Y, 0.0, phi, psi)
        return WheelsetPose(Y, float(Z), float(phi), psi)
