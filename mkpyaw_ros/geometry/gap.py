"""Full 3-D undeformed distance z_wr(x, y) in the contact plane (docs/geometry.md), numba kernel.

For a grid point (x, y) of the contact plane at O (x along the track, y lateral in the tangent plane,
same sense as track y): its track position is x0 = x_O + x, y0 = y_O + y cos(theta_c).  The wheel
surface point above it solves P_x(y_w, a) = x0, P_y(y_w, a) = y0 with
P = O1 + y_w l + R_w(y_w) (cos(a) e3 + sin(a) e2), e3 = unit(z0 - l_z l), e2 = l x e3 (docs/geometry.md),
by Newton from the locus point of the same y (a continuation along x).  Then
dz = z_r(y0) - P_z and z_wr = (dz - dz_O) cos(theta_c)  (planar contact approach).

This is exact in 3-D except for the planar approach (vertical gap scaled by cos(theta_c) instead of
the distance along the plane normal); it is consistent with the main axis of Eq. (10)/(31), whose
lateral coordinate is the same (y_d0 - y_O)/cos(theta_c): f(y) = z_wr(x_d(y), y) up to the profile
interpolation, which test_geometry checks.  Near yaw, the strip y = const is no longer a wheel circle;
the Newton solve handles that exactly (no O(psi^2) section approximation).  R_w between profile
points is the cubic Hermite interpolant of the profile values and slopes.  Points where the wheel
surface or the rail table does not exist (beyond the profiles) get +inf (no contact possible there).
Units: mm, rad.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .locus import FASTMATH, min_separation

__all__ = ["gap_grid", "gap_grid_numpy", "min_separation_fine", "FINE_POINTS", "FINE_BAND_MM"]


@njit(cache=True, inline="always")
def _hermite(w0, wstep, Rv, Dv, yw):
    """R_w(yw) and dR_w/dyw by cubic Hermite interpolation on the uniform wheel grid; (nan, nan) outside."""
    u = (yw - w0) / wstep
    n = Rv.size
    if not (u >= 0.0 and u <= n - 1):
        return np.nan, np.nan
    i = int(u)
    if i >= n - 1:
        i = n - 2
    s = u - i
    h = wstep
    p0 = Rv[i]
    p1 = Rv[i + 1]
    m0 = Dv[i] * h
    m1 = Dv[i + 1] * h
    s2 = s * s
    s3 = s2 * s
    R = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1
    dR = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1) / h
    return R, dR


#: ``min_separation_fine``: locus points between the profile points on each side of a minimum (5 um apart at the
#: 0.1 mm wheel grid), and the band above the smallest value within which a local minimum is refined (mm)
FINE_POINTS = 41
FINE_BAND_MM = 1e-3


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def min_separation_fine(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz, w0, wstep, Rv, Dv):
    """Smallest vertical separation (mm) of the wheel at the pose, exact between the profile points.

    ``locus.min_separation`` takes the parabola through the three profile points around the smallest dz; on a
    steep flank dz is not a parabola over 0.2 mm of the wheel grid and its vertex lay 0.17 um below the true
    minimum (S1002 MBench, Y = 6.495 mm, yaw 0.02: the first touch placed that much high, docs/kvm.md).  Here
    every local minimum of dz at the profile points within FINE_BAND_MM of the smallest is evaluated again on
    FINE_POINTS locus points between its neighbours, the profile between them the cubic Hermite interpolant
    of ``gap_grid`` (``_hermite``: the surface the 3-D gap and KVM use), and the smallest refined value is
    returned.  Arguments as ``locus.min_separation``, then the Hermite table (w0, wstep, R_w, dR_w/dy_w) of
    the same profile.  dz (the work row) keeps the profile points' values; +inf when nothing lies over the
    rail."""
    best = min_separation(yw, R, t, Y, Zc, phi, psi, r0, rstep, rz, xd0, yd0, zd0, dz)
    if not math.isfinite(best):
        return best
    n = yw.size
    sw = np.empty(FINE_POINTS)
    sR = np.empty(FINE_POINTS)
    st = np.empty(FINE_POINTS)
    b0 = np.empty(FINE_POINTS)
    b1 = np.empty(FINE_POINTS)
    b2 = np.empty(FINE_POINTS)
    b3 = np.empty(FINE_POINTS)
    lo = dz[0]
    for i in range(n):
        if dz[i] < lo:
            lo = dz[i]
    out = np.inf
    for i in range(1, n - 1):
        if not (dz[i] <= lo + FINE_BAND_MM and dz[i] <= dz[i - 1] and dz[i] <= dz[i + 1]
                and math.isfinite(dz[i - 1]) and math.isfinite(dz[i + 1])):
            continue
        a = yw[i - 1]
        b = yw[i + 1]
        for k in range(FINE_POINTS):
            y = a + (b - a) * (k / (FINE_POINTS - 1.0))
            Rk, dRk = _hermite(w0, wstep, Rv, Dv, y)
            sw[k] = y
            sR[k] = Rk
            st[k] = -dRk
        v = min_separation(sw, sR, st, Y, Zc, phi, psi, r0, rstep, rz, b0, b1, b2, b3)
        if v < out:
            out = v
    return out if math.isfinite(out) else best


@njit(cache=True, inline="always")
def nearest_index(x_mm, x):
    """Index of the element of x_mm (mm) nearest to x (mm); the first of ties."""
    ic = 0
    bestd = 1e300
    for ix in range(x_mm.size):
        d = abs(x_mm[ix] - x)
        if d < bestd:
            bestd = d
            ic = ix
    return ic


@njit(cache=True, inline="always")
def radial(a, e2x, e2y, e2z, e3x, e3y, e3z):
    """The wheel surface's radial direction at angle a (rad) about the axle, r = cos(a) e3 + sin(a) e2
    (``axle_frame``): (cos a, sin a, rx, ry, rz); a wheel point is y_w l + R(y_w) r."""
    ca = math.cos(a)
    sa = math.sin(a)
    return ca, sa, ca * e3x + sa * e2x, ca * e3y + sa * e2y, ca * e3z + sa * e2z


@njit(cache=True, inline="always")
def axle_frame(phi, psi):
    """The wheelset's axle direction l (roll phi, yaw psi, rad; paper frame) and the wheel-fixed frame of
    the surface of revolution: e3 = unit(z - l_z l) (the wheel's "up" at the axle), e2 = l x e3.

    Returns
    -------
    tuple
        (lx, ly, lz, e2x, e2y, e2z, e3x, e3y, e3z), unit vectors in the track frame.
    """
    cphi = math.cos(phi)
    lx = -cphi * math.sin(psi)
    ly = cphi * math.cos(psi)
    lz = math.sin(phi)
    e3x, e3y, e3z = -lz * lx, -lz * ly, 1.0 - lz * lz
    nn = math.sqrt(e3x * e3x + e3y * e3y + e3z * e3z)
    e3x /= nn
    e3y /= nn
    e3z /= nn
    return (lx, ly, lz, ly * e3z - lz * e3y, lz * e3x - lx * e3z, lx * e3y - ly * e3x, e3x, e3y, e3z)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def gap_grid(x_mm, y_mm, xO, yO, dzO, theta_c, Y, Zc, phi, psi,
             w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw, out):
    """The planar 3-D undeformed distance on a tensor grid of the contact plane (docs/geometry.md).

    Parameters
    ----------
    x_mm, y_mm : ndarray
        Grid lines (mm): x sorted, along the track; y lateral in the contact plane.
    xO, yO, dzO : float
        Track (x0, y0) of the plane's origin and the vertical separation there (mm).
    theta_c : float
        Inclination of the plane (rad, kernel frame).
    Y, Zc, phi, psi : float
        Wheelset centre (y0, z0) (mm) and angles (rad).
    w0, wstep, Rv, Dv : float, float, ndarray, ndarray
        Rolling radius R_w and dR_w/dy_w on the uniform wheel grid y_w = w0 + i*wstep.
    r0, rstep, rz : float, float, ndarray
        Rail table.
    axis_y, axis_yw : ndarray
        Main-axis lateral grid and the wheel coordinate y_w of its locus points (Newton start).
    out : ndarray
        Output z_wr[nx, ny] (mm).

    Returns
    -------
    int
        Number of grid points where Newton did not converge (their value is +inf).
    """
    lx, ly, lz, e2x, e2y, e2z, e3x, e3y, e3z = axle_frame(phi, psi)
    ct = math.cos(theta_c)
    nx = x_mm.size
    ny = y_mm.size
    na = axis_y.size
    nr = rz.size
    rlast = r0 + rstep * (nr - 1)
    bad = 0
    # index of the x closest to the main axis start (0 = O)
    for jy in range(ny):
        y = y_mm[jy]
        y0 = yO + y * ct
        # rail
        zr = np.nan
        if y0 >= r0 and y0 < rlast:
            u = (y0 - r0) / rstep
            k = int(u)
            zr = rz[k] + (u - k) * (rz[k + 1] - rz[k])
        # Newton start from the locus (main axis) point of this y
        if na >= 2:
            ua = (y - axis_y[0]) / (axis_y[1] - axis_y[0])
            if ua < 0.0:
                ua = 0.0
            if ua > na - 1:
                ua = na - 1.0
            ka = int(ua)
            if ka >= na - 1:
                ka = na - 2
            yw_start = axis_yw[ka] + (ua - ka) * (axis_yw[ka + 1] - axis_yw[ka])
        else:
            yw_start = axis_yw[0]
        # locus angle a at yw_start: r_x = -t l_x with t = -dR/dyw;  r = cos(a) e3 + sin(a) e2
        R, dR = _hermite(w0, wstep, Rv, Dv, yw_start)
        a_start = 0.0
        if math.isfinite(R):
            rx = dR * lx
            sa = rx / e2x if abs(e2x) > 1e-12 else 0.0
            if sa > 1.0:
                sa = 1.0
            if sa < -1.0:
                sa = -1.0
            a_start = math.asin(sa)
        # start column at the x nearest to the locus x (x0 of the locus point ~ xO + x_d)
        xloc = lx * (yw_start - R * (-dR)) - xO if math.isfinite(R) else 0.0
        ic = nearest_index(x_mm, xloc)
        for direction in range(2):
            yw = yw_start
            a = a_start
            yw_prev = np.nan
            a_prev = np.nan
            if direction == 0:
                i_begin, i_end, step = ic, nx, 1
            else:
                i_begin, i_end, step = ic - 1, -1, -1
            ix = i_begin
            while ix != i_end:
                x0 = xO + x_mm[ix]
                # predictor: linear extrapolation from the two previous solutions of this strip
                yw_guess = yw
                a_guess = a
                if math.isfinite(yw_prev) and ix - step != i_begin - step:
                    yw_guess = 2.0 * yw - yw_prev
                    a_guess = 2.0 * a - a_prev
                yw_last = yw
                a_last = a
                yw = yw_guess
                a = a_guess
                ok = False
                pz = 0.0
                for _it in range(30):
                    R, dR = _hermite(w0, wstep, Rv, Dv, yw)
                    if not math.isfinite(R):
                        break
                    ca, sa, rx, ry, rz_ = radial(a, e2x, e2y, e2z, e3x, e3y, e3z)
                    fx = yw * lx + R * rx - x0
                    fy = Y + yw * ly + R * ry - y0
                    j11 = lx + dR * rx
                    j21 = ly + dR * ry
                    j12 = R * (-sa * e3x + ca * e2x)
                    j22 = R * (-sa * e3y + ca * e2y)
                    det = j11 * j22 - j12 * j21
                    if det == 0.0:
                        break
                    dyw = (fx * j22 - fy * j12) / det
                    da = (j11 * fy - j21 * fx) / det
                    if abs(fx) < 1e-6 and abs(fy) < 1e-6:
                        # converged: z at the Newton-corrected point (first order; error ~ residual^2)
                        pz = Zc + yw * lz + R * rz_ - (lz + dR * rz_) * dyw - R * (-sa * e3z + ca * e2z) * da
                        yw -= dyw
                        a -= da
                        ok = True
                        break
                    if dyw > 5.0:
                        dyw = 5.0
                    elif dyw < -5.0:
                        dyw = -5.0
                    yw -= dyw
                    a -= da
                if ok and math.isfinite(zr):
                    out[ix, jy] = (zr - pz - dzO) * ct
                    yw_prev = yw_last
                    a_prev = a_last
                else:
                    out[ix, jy] = np.inf
                    bad += 1
                    yw = yw_start
                    a = a_start
                    yw_prev = np.nan
                ix += step
    return bad


def gap_grid_numpy(x_mm, y_mm, xO, yO, dzO, theta_c, Y, Zc, phi, psi,
                   w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw, iters: int = 8) -> np.ndarray:
    """Plain-numpy version of ``gap_grid`` (the benchmark baseline of benchmarks/bench_geometry.py).

    Parameters
    ----------
    x_mm, y_mm, xO, yO, dzO, theta_c, Y, Zc, phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw
        As ``gap_grid``.
    iters : int
        Fixed Newton iteration count (vectorised; R_w interpolated linearly).

    Returns
    -------
    ndarray
        z_wr[nx, ny] (mm, without the offset at O subtracted), the layout of ``gap_grid``."""
    cphi = math.cos(phi)
    l = np.array([-cphi * math.sin(psi), cphi * math.cos(psi), math.sin(phi)])
    e3 = np.array([0.0, 0.0, 1.0]) - l[2] * l
    e3 /= np.linalg.norm(e3)
    e2 = np.cross(l, e3)
    ct = math.cos(theta_c)
    X, Yp = np.meshgrid(np.asarray(x_mm, float), np.asarray(y_mm, float), indexing="ij")
    x0 = xO + X
    y0 = yO + Yp * ct
    wg = w0 + wstep * np.arange(Rv.size)
    yw = np.interp(Yp, axis_y, axis_yw)
    a = np.zeros_like(X)
    for _ in range(iters):
        R = np.interp(yw, wg, Rv)
        dR = np.interp(yw, wg, Dv)
        ca, sa = np.cos(a), np.sin(a)
        rx = ca * e3[0] + sa * e2[0]
        ry = ca * e3[1] + sa * e2[1]
        fx = yw * l[0] + R * rx - x0
        fy = Y + yw * l[1] + R * ry - y0
        j11 = l[0] + dR * rx
        j21 = l[1] + dR * ry
        j12 = R * (-sa * e3[0] + ca * e2[0])
        j22 = R * (-sa * e3[1] + ca * e2[1])
        det = j11 * j22 - j12 * j21
        yw = yw - (fx * j22 - fy * j12) / det
        a = a - (j11 * fy - j21 * fx) / det
    R = np.interp(yw, wg, Rv)
    pz = Zc + yw * l[2] + R * (np.cos(a) * e3[2] + np.sin(a) * e2[2])
    rg = r0 + rstep * np.arange(rz.size)
    zr = np.interp(y0, rg, rz)
    return (zr - pz - dzO) * ct


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def x_curvature(xc_mm, yc_mm, h_mm, xO, yO, dzO, theta_c, Y, Zc, phi, psi,
                w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw, out):
    """x-curvature (= 1/R) of the 3-D gap at points of the contact plane.

    Parameters
    ----------
    xc_mm, yc_mm : ndarray
        Points (xc_mm[i], yc_mm[i]) (mm).
    h_mm : float
        Step (mm).
    xO, yO, dzO, theta_c, Y, Zc, phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw
        As ``gap_grid``.
    out : ndarray
        Output: (z(x - h) - 2 z(x) + z(x + h)) / h^2 (1/mm) per point, each from one 3 x 1 ``gap_grid``
        (the constant offset dz_O cancels); NaN where the surface does not exist."""
    xs = np.empty(3)
    ys = np.empty(1)
    z = np.empty((3, 1))
    for i in range(xc_mm.size):
        xs[0] = xc_mm[i] - h_mm
        xs[1] = xc_mm[i]
        xs[2] = xc_mm[i] + h_mm
        ys[0] = yc_mm[i]
        gap_grid(xs, ys, xO, yO, dzO, theta_c, Y, Zc, phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz,
                 axis_y, axis_yw, z)
        c = (z[0, 0] - 2.0 * z[1, 0] + z[2, 0]) / (h_mm * h_mm)
        out[i] = c if math.isfinite(c) else np.nan
