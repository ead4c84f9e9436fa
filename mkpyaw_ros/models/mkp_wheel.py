"""The whole MKP / MKP-YAW wheel step in one compiled call (``mkp_wheel``): R(y) from the 3-D gap, the levels of
the secondary and residual-level rules (``mkp_levels``), ``mkp_core``, the contact points of the patches.
Called by ``models.mkp_solver``.  Units: mm, N, MPa, rad.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry.locus import FASTMATH, _normal_angle
from .mkp_core import M_GAMMA, M_S0, M_S1, M_YM, M_YPM, N_META, _interp_u, gap_radius_scale
from .mkp_levels import mkp_solve_rules


# rows of the per-strip output of mkp_wheel and columns of its per-patch point output
S_ETA, S_A, S_XD, S_XL, S_XR, S_XP = range(6)
P_XPM, P_X0, P_Y0, P_Z0, P_RW, P_ANG = range(6)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def mkp_wheel(ax, inv_cos, delta, eps, residual, clip, correction, yaw, xd_scaled, strip_mm, min_strips, max_strips,
              coupled, order, gl_t, gl_w, leg_T, E_star, h_mm, mirror, sign, theta_out,
              prominence, merge_mm, zO, xO, yO, dzO, theta_k, Y, Zc, phi, psi, w0, wstep, Rv, Dv, r0, rstep, rz, axis_y,
              axis_yw):
    """The whole MKP / MKP-YAW wheel step in one compiled call (the geometry's per-pose arrays in, numbers
    out): R(y) = R_w / cos(theta_c) rescaled on every run f < delta to the x-curvature of the 3-D gap
    (``gap_radius_scale``, spacing h_mm; h_mm <= 0: no rescaling), the levels of secondary="coupled"
    when prominence > 0 (``basins_below`` + ``coupled_levels``, minima closer than merge_mm with a barrier
    below eps*delta merged; prominence 0: the paper's rule), then ``mkp_core``, then
    per patch the contact point (x_d at the p_max position), its track position, R_w and contact angle
    (as ``WheelGeometry.point_properties``).  ax: the WheelGeometry's axis rows (y, x_d, f, R_w, t, y_w).
    Returns (R, out[np, N_META + 7 + n_targets] = meta | points (x_pm, x0, y0, z0, R_w, contact angle,
    max a) | Legendre coefficients of I, srows[6, ns] = (eta, a, x_d, x_d - a, x_d + a, x_d)) (mm, N, MPa,
    rad)."""
    y = ax[0]
    xd = ax[1]
    f = ax[2]
    n = y.shape[0]
    R = ax[3] * inv_cos
    if h_mm > 0.0:
        gap_radius_scale(y, xd, f, R, ax[3] * inv_cos, delta, h_mm, mirror, xO, yO, dzO, theta_k, Y, Zc, phi, psi,
                         w0, wstep, Rv, Dv, r0, rstep, rz, axis_y, axis_yw)
    meta, strips, targets, coefs = mkp_solve_rules(y, xd, f, R, delta, eps, residual, clip, correction, yaw,
                                                   xd_scaled, strip_mm, min_strips, max_strips, coupled, order, gl_t,
                                                   gl_w, leg_T, E_star, prominence,
                                                   merge_mm / (y[1] - y[0]))
    ns = strips.shape[0]
    npch = meta.shape[0]
    ntp = coefs.shape[1]
    out = np.empty((npch, N_META + 7 + ntp))
    srows = np.empty((6, ns))
    for j in range(ns):
        a = strips[j, 3]
        x = strips[j, 4]
        srows[0, j] = strips[j, 2]
        srows[1, j] = a
        srows[2, j] = x
        srows[3, j] = x - a
        srows[4, j] = x + a
        srows[5, j] = x
    pts = out[:, N_META:N_META + 7]
    y0 = y[0]
    dy = y[1] - y[0]
    idy = 1.0 / dy
    ct = math.cos(theta_out)
    st = math.sin(theta_out)
    for p in range(npch):
        yq = meta[p, M_YPM]
        if yaw:
            qx = meta[p, M_YM] + (yq - meta[p, M_YM]) / meta[p, M_GAMMA] if xd_scaled else yq
            xq = _interp_u(y0, idy, xd, qx)
        else:
            xq = 0.0
        pts[p, 0] = xq
        pts[p, 1] = xO + xq
        pts[p, 2] = sign * yO + yq * ct
        pts[p, 3] = zO - yq * st
        if y0 <= yq <= y[n - 1]:
            s = (yq - y0) / dy
            k = int(s)
            if k > n - 2:
                k = n - 2
            if k < 0:
                k = 0
            w = (yq - y[k]) / (y[k + 1] - y[k])
            pts[p, 4] = ax[3, k] + w * (ax[3, k + 1] - ax[3, k])
            g0 = sign * _normal_angle(ax[4, k], phi, psi)
            g1 = sign * _normal_angle(ax[4, k + 1], phi, psi)
            pts[p, 5] = g0 + w * (g1 - g0)
        else:
            pts[p, 4] = np.nan
            pts[p, 5] = np.nan
        amax = 0.0
        for j in range(int(meta[p, M_S0]), int(meta[p, M_S1])):
            if srows[1, j] > amax:
                amax = srows[1, j]
        pts[p, 6] = amax
        for q in range(N_META):
            out[p, q] = meta[p, q]
        for q in range(ntp):
            out[p, N_META + 7 + q] = coefs[p, q]
    return R, out, srows


__all__ = ["mkp_wheel"]
