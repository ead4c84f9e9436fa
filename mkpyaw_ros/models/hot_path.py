"""Lean hot path of one wheelset pose (docs/table.md): both wheels' geometry and a named MKP model in ONE
compiled call, results converted to SI / REP 103 and written straight into a preallocated CDR buffer of
mkpyaw_interfaces/WheelsetContact.  The numbers are those of ``contact.solve_wheel(geom, model, ...)``:
"mkp-yaw-3d" (R(y) from the contact table's curvature of the 3-D gap, the coupled secondary rule; a wheel
with two contact points solved region by region as the direct path does, ``hot_regions.two_regions``; more
points FALL BACK),
"mkp-yaw" as published and "mkp" (R = R_w / cos(theta_c), the paper's secondary rule, one plane; no table).

Per wheel (``_wheel``): the window of profile points that holds the contact (``_window``: the bounded
search ``geometry.locus_window.window_scan``, exact locus only where a lower bound of dz allows a point
within reach; the whole profile when the crop comes near its ends), ``locus.wheel_analysis`` on it (the
analysis part of the direct geometry's own compiled step ``wheel_kernel``: initial point, main axis,
minima, on the locus values the search computed; the axis built only on the nodes a lower bound of dz allows
below the approach, ``locus._node_span``), the main axis cropped to the region f < delta (plus two
nodes; the models see nothing else), R(y) = R_w / cos(theta_c), for "gap3d" rescaled on every run f < delta
by the table's c R_w at ``mkp_core.radius_sample_indices`` (the same rule as ``mkp_core.gap_radius_scale``,
with the curvature from ``geometry.table_kernel`` instead of a Newton solve per sample), ``mkp_core.mkp_core``
(and ``basins.basins_below`` / ``mkp_levels.coupled_levels`` for secondary="coupled"), then per patch the contact point,
rolling radius and angle as ``mkp_wheel.mkp_wheel`` computes them, and the ROS conversion of
``engine.convert.wheel_to_si``.  A case the lean path does not cover (a pose outside the table, off the
profiles, flange climbing, a patch at the end of the profile data: all of them carry a message; for a
region-by-region model what ``hot_regions`` does not reproduce, docs/table.md "The hot path") returns
``FALLBACK``: the caller then runs the general path.

Nothing is allocated per pose: the Python side writes into preallocated arrays, and every temporary array of
the compiled call (the model's patches, strips, kernel targets, levels, basins, the regions' tables) is a
view of the side's preallocated workspace (``models.workspace``, reset at the start of each wheel;
test_models_workspace counts the numba heap's allocations over the pose grid).
Units inside: mm, N, MPa, rad; outputs SI (m, N, Pa) in the REP 103 track frame.
"""
from __future__ import annotations

import math
import struct
from time import perf_counter
from typing import Any, Optional

import numpy as np
from numba import njit

from ..geometry.locus import INFO_FIELDS, wheel_analysis
from ..geometry.locus_window import fill_range, rail_block_min, segment_stats, window_scan
from ..geometry.regions import REGION_DEPTH
from ..geometry.table_kernel import cell_weights
from .hot_plane import (FALLBACK, MAX_PATCHES, N_PATCH, N_WHEEL, RES_SIZE, W_APPROACH, W_FX, W_FY, W_FZ, W_MSG, W_N,
                        W_NP, W_PMAX, W_STATUS, _NO, crop_axis, solve_plane, totals)
from .hot_regions import RETRY, kept_minima, two_regions
from .mkp_core import (legendre_transform)
from .workspace import HOT_PATH_WORKSPACE, reset, take, take_int
from .wheel import RADIUS_H_MM

# models that contact.solve_wheel solves region by region (as its PER_PATCH_PLANE_MODELS, a higher layer;
# test_table pins that the two agree): on the hot path with one or two contact points (hot_regions)
PER_REGION_MODELS = frozenset({"mkp-yaw-3d"})
MESSAGES = (b"", b"no gap below eps*delta on the main axis")   # W_MSG indices
# constants of the compiled step (numba freezes global arrays into the code: nothing to unbox per call)
_MSGS = np.frombuffer(b"".join(MESSAGES), np.uint8).copy()
_MSG_OFF = np.cumsum([0] + [len(m) for m in MESSAGES]).astype(np.int64)


# the window keeps the profile points with dz <= min + max(approach, threshold) / cos(theta_0) + this margin
# (``locus_window.window_scan``; test_table.test_window_margin_changes_nothing: the same results as 1 mm) ...
WINDOW_MARGIN_MM = 0.1
WINDOW_WIDEN = 8         # ... widened by this many points (0.8 mm) on each side


@njit(cache=True)
def _window(prof, rz, par, work, seg, rmin, lb, done, fixed_delta, margin, deep):
    """Profile-point range [a, b) that holds the contact, and its reach (mm: every point outside it has
    dz > min + reach): the points with dz <= the locus' minimum + max(approach, par[7], deep * approach) /
    cos(theta_0) + margin (approach: the prescribed one, or the pose's penetration; par[7]: the
    multi-point threshold; theta_0: the contact angle at the minimum's point), widened by WINDOW_WIDEN
    points, found by
    ``locus_window.window_scan`` (the locus evaluated only on the segments whose lower bound of dz allows
    such a point: the same range as a scan over all points).  Every axis node with f < delta interpolates
    a segment with an end point in it (the margin covers the Bessel term; on a measured profile's end it
    reached 0.09 mm, Car7216).  (0, n) when nothing lies over the rail; ``_wheel`` falls back to the whole
    profile when the crop comes near the window's ends."""
    n = prof.shape[1]
    ja, jb, best, reach = window_scan(prof, rz, par, work, seg, rmin, lb, done, fixed_delta, margin, par[7], deep)
    if ja < 0:
        return 0, n, np.inf
    return max(ja - WINDOW_WIDEN, 0), min(jb + WINDOW_WIDEN + 1, n), reach


@njit(cache=True)
def _wheel(prof, rz, par, work, axis, mins, info, crop, crop2, sg, R0, h, s_climb, flange_angle,
           tab, P0, dP, nP, F0, dF, nF, w0, wstep, seg, rmin, lb, seg_done, Y, Z, phi, psi, fixed_delta,
           eps, residual, clip, correction, yaw, xd_scaled, strip_mm, min_strips, max_strips, coupled, order,
           gl_t, gl_w, leg_T, E_star, prominence, merge_mm, gap3d, one_region, threshold,
           min_prominence, axis_span, margin, full, ws, res):
    """One wheel: geometry, model and SI results into res (layout W_* then N_PATCH per patch); returns 0,
    FALLBACK or RETRY (run again with ``full``: the whole profile instead of the window).  fixed_delta > 0:
    prescribed approach (mm); <= 0: the pose's penetration.  gap3d: R(y) rescaled by the table's curvature;
    one_region: the model solves every contact region in its own plane (contact points: locus minima within
    the multi-point threshold, ``threshold`` mm or twice the approach when that is deeper, kept by the
    ``min_prominence`` rule): two of them are solved as ``geometry.regions.regions`` does where it keeps
    them apart (``_two_regions``), more fall back.  axis_span: build the main axis only on the nodes that
    can have f below the approach (the same results to the bit; False: the whole window's axis).  margin:
    the window's margin (mm, ``_window``).  ws: the side's workspace (``models.workspace``) of every temporary
    array."""
    reset(ws)
    Yk, phik, psik = sg * Y, sg * phi, sg * psi
    Zc = -R0 + Z
    par[0] = Yk
    par[1] = Zc
    par[2] = phik
    par[3] = psik
    par[7] = REGION_DEPTH * fixed_delta if one_region and fixed_delta > threshold else threshold
    par[8] = -1.0
    # the main axis only where f can be below the approach (``locus._node_span``; axis_span False: all of it)
    par[11] = (1.0 if fixed_delta > 0.0 else 2.0) if axis_span else 0.0
    par[12] = fixed_delta if fixed_delta > 0.0 else 0.0      # penetration: f < delta <=> dz < 0
    # per region in mode "penetration": the minima within REGION_DEPTH x the pose's own approach where that is
    # deeper than the threshold, found in the analysis itself (``locus.wheel_kernel``'s deep; the te below)
    par[13] = REGION_DEPTH if one_region and fixed_delta <= 0.0 else 0.0
    npf = prof.shape[1]
    a, b, reach = _window(prof, rz, par, work, seg, rmin, lb, seg_done, fixed_delta, margin,
                          REGION_DEPTH if one_region else 0.0)
    if full:
        a, b = 0, npf
    done = sliced = False
    theta_k = ct = dzc = delta = 0.0
    m = n = -1
    for _ in range(4):
        sliced = a > 0 or b < npf
        fill_range(prof, rz, par, work, seg, seg_done, a, b)      # the window's points the scan skipped
        wheel_analysis(prof, par, work, a, b, axis, mins, info)
        m = int(info[13])
        ok = info[0] != 0.0 and m >= 2 and info[15] == 0.0
        if ok:
            theta_k = info[11]
            ct = math.cos(theta_k)
            dzc = info[8]
            delta = fixed_delta if fixed_delta > 0.0 else -dzc * ct
            te = 0.0
            if one_region:
                # the analysis searched the minima within te already: par[7] with a prescribed approach, par[13]
                # in mode penetration (kept in par[7] for the region rules' analyses below)
                te = threshold if delta <= threshold else REGION_DEPTH * delta
                par[7] = te
            # every node with f < delta and every minimum within te must come from points in the window
            # (every point outside it has dz > min + reach)
            ok = not (sliced and max(delta, te) / ct >= reach)
        if ok:
            # the crop must lie well inside the window's axis (its end nodes lack the Bessel term), and a run
            # may not reach the end of the profile data (the general path says so)
            edge = 4 if sliced else 0
            n = crop_axis(axis, m, delta, sg, crop, edge)
            ok = n >= 0
        if ok:
            done = True
            break
        if not sliced:
            return FALLBACK
        a, b = 0, npf           # the window did not hold everything: the whole profile
    if not done or info[4] - h < s_climb:
        return FALLBACK
    for q in range(RES_SIZE):
        res[q] = 0.0
    res[W_APPROACH] = delta * 1e-3
    res[W_STATUS] = _NO
    if not delta > 0.0:
        return 0
    cj = take_int(ws, 8)
    ck = take_int(ws, 8)
    cw = take(ws, 8)
    if gap3d and not cell_weights(psik, P0, dP, nP, phik, F0, dF, nF, cj, ck, cw):
        return FALLBACK
    nmin = int(info[16])
    if one_region and nmin > 1:
        kept = take_int(ws, nmin)
        nk = kept_minima(mins, nmin, work[3, a:b], min_prominence, kept, ws)
        if nk > 2:
            return FALLBACK
        if nk == 2:
            return two_regions(prof, par, work, axis, mins, info, crop, crop2, a, b, sliced, reach, kept[1], sg, h,
                                s_climb, flange_angle, phik, psik, delta, theta_k, dzc, tab, cj, ck, cw, w0, wstep,
                                eps, residual, clip, correction, yaw, xd_scaled, strip_mm, min_strips, max_strips,
                                coupled, order, gl_t, gl_w, leg_T, E_star, prominence,
                                merge_mm, gap3d, fixed_delta > 0.0, ws, res)
    if n == 0:
        res[W_MSG] = 1
        return 0
    st_out = math.sin(sg * theta_k)
    npch = solve_plane(crop, n, delta, ct, st_out, sg, info[5], info[6], info[7], mins, nmin,
                        flange_angle, phik, psik, gap3d, tab, cj, ck, cw, w0, wstep, eps, residual, clip, correction,
                        yaw, xd_scaled, strip_mm, min_strips, max_strips, coupled, order, gl_t, gl_w, leg_T, E_star,
                        prominence, merge_mm, ws, res, 0)
    if npch == FALLBACK:
        return FALLBACK
    if npch == 0:
        res[W_MSG] = 1
        return 0
    totals(res, npch)
    return 0


@njit(cache=True, inline="always")
def _pad(buf, pos, align):
    while (pos - 4) % align:
        buf[pos] = 0
        pos += 1
    return pos


@njit(cache=True, inline="always")
def _f64(buf, pos, v, scratch, b8):
    """Append the float64 v (little-endian) through scratch (1 float64) and b8 = scratch.view(np.uint8) (one
    view per message instead of one per value: each view is a reference count pair)."""
    scratch[0] = v
    for i in range(8):
        buf[pos + i] = b8[i]
    return pos + 8


@njit(cache=True, inline="always")
def _u32(buf, pos, v):
    for i in range(4):
        buf[pos + i] = (v >> (8 * i)) & 0xFF
    return pos + 4


@njit(cache=True)
def _encode_wheel(buf, pos, side, res, msgs, msg_off, scratch):
    """Append one WheelContact (the layout of session.cdr._wheel) from ``res``."""
    b8 = scratch.view(np.uint8)
    buf[pos] = side
    buf[pos + 1] = int(res[W_STATUS])
    pos += 2
    pos = _pad(buf, pos, 4)
    k = int(res[W_MSG])
    a, b = msg_off[k], msg_off[k + 1]
    pos = _u32(buf, pos, b - a + 1)
    for i in range(a, b):
        buf[pos] = msgs[i]
        pos += 1
    buf[pos] = 0
    pos += 1
    pos = _pad(buf, pos, 8)
    for q in (W_APPROACH, W_N, W_FX, W_FY, W_FZ, W_PMAX):
        pos = _f64(buf, pos, res[q], scratch, b8)
    pos = _pad(buf, pos, 4)
    npch = int(res[W_NP])
    pos = _u32(buf, pos, npch)
    for p in range(npch):
        pos = _pad(buf, pos, 8)
        base = N_WHEEL + p * N_PATCH
        for q in range(13):
            pos = _f64(buf, pos, res[base + q], scratch, b8)
        buf[pos] = 1 if res[base + 13] != 0.0 else 0
        pos += 1
    return pos


# the per-side state of HotPath in ONE float64 array (one argument to unbox per call instead of ~25: the
# dispatch cost per wheelset fell from ~7 us): the parts in this order, their offsets then the sizes
# n, nr, ns, nb (profile points, rail nodes, segments, entries of the rail's block-minimum table) in the int64
# array ``lay``; "ws", the workspace of the compiled step's temporary arrays (``models.workspace``), comes last and
# runs to the arena's end
_PARTS = ("prof", "rz", "par", "work", "axis", "mins", "info", "crop", "seg", "rmin", "lb", "done", "sc", "res",
          "crop2", "ws")
_N_PAR = 14    # par: the locus / analysis parameters of ``locus.wheel_kernel`` (Y ... level, deep)
_N_INFO = len(INFO_FIELDS)   # info: ``locus.wheel_kernel``'s
_N_SC = 16     # sc: sg, R0, h, s_climb, flange_angle, P0, dP, nP, F0, dF, nF, w0, wstep, axis_span, margin,
#                      then the count of the side's runs on the whole profile (RETRY of the window)


#: the model parameters of ``HotPath.mp`` (one float64 array; flags 0 / 1, counts as floats), in this order
MP_FIELDS = ("eps", "clip", "correction", "yaw", "xd_scaled", "strip_mm", "min_strips", "max_strips", "coupled",
             "order", "E_star", "prominence", "merge_mm", "gap3d", "one_region", "threshold", "min_prominence",
             "max_approach", "residual")
_MP_MAX_APPROACH = MP_FIELDS.index("max_approach")
_MP_RESIDUAL = MP_FIELDS.index("residual")
#: the pose (Y, Z mm, phi, psi rad) of the compiling / cache-loading step at construction
WARM_UP_POSE = (0.0, 0.1, 0.0, 0.0)
_pack_f64 = struct.Struct("<d").pack_into


_CROP_ROWS = 7   # a cropped axis: y, x_d, f, R_w, t, y_w (``crop_axis``) and R(y) (``solve_plane``'s)


def _part_shapes(n: int, nr: int, ns: int, nb: int) -> tuple:
    return ((3, n), (nr,), (_N_PAR,), (4, n), (6, n + 2), (n, 9), (_N_INFO,), (_CROP_ROWS, n + 2), (ns, 8), (nb,),
            (ns,), (ns,), (_N_SC,), (RES_SIZE,), (_CROP_ROWS, n + 2), (HOT_PATH_WORKSPACE + 1,))


@njit(cache=True)
def _side(arena, tab, lay, Y, Z, phi, psi, fixed_delta, mp, gl_t, gl_w, leg_T):
    """``_wheel`` of one side from its state array (``_PARTS``, offsets and sizes in lay); mp: the model
    parameters (``MP_FIELDS``) as one float64 array."""
    eps, strip_mm, E_star, prominence, merge_mm, threshold, min_prominence = (mp[0], mp[5], mp[10], mp[11], mp[12],
                                                                              mp[15], mp[16])
    clip, correction, yaw, xd_scaled = mp[1] != 0.0, mp[2] != 0.0, mp[3] != 0.0, mp[4] != 0.0
    coupled, gap3d, one_region = mp[8] != 0.0, mp[13] != 0.0, mp[14] != 0.0
    min_strips, max_strips, order = int(mp[6]), int(mp[7]), int(mp[9])
    residual = mp[_MP_RESIDUAL]
    n, nr, ns, nb = lay[16], lay[17], lay[18], lay[19]
    o = lay
    prof = arena[o[0]:o[0] + 3 * n].reshape((3, n))
    work = arena[o[3]:o[3] + 4 * n].reshape((4, n))
    axis = arena[o[4]:o[4] + 6 * (n + 2)].reshape((6, n + 2))
    mins = arena[o[5]:o[5] + 9 * n].reshape((n, 9))
    crop = arena[o[7]:o[7] + _CROP_ROWS * (n + 2)].reshape((_CROP_ROWS, n + 2))
    crop2 = arena[o[14]:o[14] + _CROP_ROWS * (n + 2)].reshape((_CROP_ROWS, n + 2))
    seg = arena[o[8]:o[8] + 8 * ns].reshape((ns, 8))
    sc = arena[o[12]:o[12] + _N_SC]
    ws = arena[o[15]:]        # the workspace: the last part, to the arena's end
    r = RETRY
    for full in (False, True):
        r = _wheel(prof, arena[o[1]:o[1] + nr], arena[o[2]:o[2] + _N_PAR], work, axis, mins,
                   arena[o[6]:o[6] + _N_INFO], crop, crop2, sc[0], sc[1], sc[2], sc[3], sc[4], tab, sc[5], sc[6],
                   int(sc[7]), sc[8], sc[9], int(sc[10]), sc[11], sc[12], seg, arena[o[9]:o[9] + nb],
                   arena[o[10]:o[10] + ns], arena[o[11]:o[11] + ns],
                   Y, Z, phi, psi, fixed_delta, eps, residual, clip, correction, yaw, xd_scaled, strip_mm, min_strips,
                   max_strips, coupled, order, gl_t, gl_w, leg_T, E_star, prominence,
                   merge_mm, gap3d, one_region, threshold, min_prominence, sc[13] != 0.0, sc[14], full, ws,
                   arena[o[13]:o[13] + RES_SIZE])
        if r != RETRY:
            return r
        sc[15] += 1.0
    return FALLBACK


@njit(cache=True)
def wheelset_step(arena_l, tab_l, arena_r, tab_r, lay, Y, Z, phi, psi, fixed_delta, mp, gl_t, gl_w, leg_T, buf, pos,
                  seq, scratch):
    """Both wheels (per side its state array and table data, ``_PARTS``; lay[side]: that side's layout) and the
    CDR tail of WheelsetContact from byte ``pos`` of ``buf`` (header and strings already there).  Returns the
    message length, or FALLBACK (also when a wheel's approach reaches mp's ``max_approach``, mm).  mp: the model
    parameters array of ``HotPath`` (``MP_FIELDS``).  Arrays and scalars only: numba's dispatcher types a tuple
    argument in Python, an array in C (~1 us per call less)."""
    for side in range(2):
        if _side(arena_l if side == 0 else arena_r, tab_l if side == 0 else tab_r, lay[side], Y, Z, phi, psi,
                 fixed_delta, mp, gl_t, gl_w, leg_T) == FALLBACK:
            return FALLBACK
    resL = arena_l[lay[0, 13]:lay[0, 13] + RES_SIZE]
    resR = arena_r[lay[1, 13]:lay[1, 13] + RES_SIZE]
    lim = mp[_MP_MAX_APPROACH]        # mm; a wheel's approach (m) at or beyond it: not served
    if resL[W_APPROACH] * 1000.0 >= lim or resR[W_APPROACH] * 1000.0 >= lim:
        return FALLBACK
    pos = _pad(buf, pos, 8)
    pos = _f64(buf, pos, 0.0, scratch, scratch.view(np.uint8))   # computation_time, written by the caller last
    v = seq
    for i in range(8):
        buf[pos + i] = v & 0xFF
        v >>= 8
    pos += 8
    pos = _encode_wheel(buf, pos, 0, resL, _MSGS, _MSG_OFF, scratch)
    pos = _encode_wheel(buf, pos, 1, resR, _MSGS, _MSG_OFF, scratch)
    return pos


class HotPath:
    """The lean per-pose path of one ``ContactGeometry`` + ``ContactTable`` for a named MKP model (docs/table.md).

    ``step(Y, Z, phi, psi)`` (mm, rad, paper frame) fills ``result["left" | "right"]`` (SI, REP 103; layout
    W_* / N_PATCH) and returns True, or False when the general path must run (``FALLBACK`` cases).
    ``encode(header, wheelset_id, seq, Y, Z, phi, psi)`` returns the WheelsetContact wire bytes (the same
    bytes as ``session.cdr.encode_wheelset_contact`` of the general path's results) or None.

    Parameters
    ----------
    tg : TabulatedGeometry
        The geometry and its contact table (``geometry.table``).
    model : str
        A key of ``MODELS``: "mkp-yaw-3d" (R(y) from the table, coupled secondary rule; two contact points
        solved region by region as ``contact.solve_wheel`` does, docs/table.md; what is not reproduced falls
        back),
        "mkp-yaw" (as published: R = R_w / cos(theta_c), the paper's secondary rule, one plane; the table
        is not used) or "mkp" (as "mkp-yaw" with x_d = 0).  The results are those of
        ``contact.solve_wheel(geom, model, approach_mm=..., **options)``.
    material : MaterialPair or None
        Materials (None: steel).
    fixed_approach_mm : float or None
        > 0: prescribed approach (mm); None: the pose's penetration (mode "penetration").
    mode : str
        The WheelsetContact ``mode`` string.
    max_message : int
        Size of the CDR buffer (bytes).
    axis_span : bool
        Build the main axis only on the nodes that can lie below the approach (``locus._node_span``; the
        results are the same to the bit, ``test_axis_span_equals_the_whole_window_axis``); False: on the
        whole window, as before.
    window_margin_mm : float
        The window's margin (mm, ``_window``); a larger one changes no result (``WINDOW_MARGIN_MM``,
        test_table.test_window_margin_changes_nothing), only the cost.
    max_approach_mm : float
        A pose where a wheel's approach is at or beyond this (mm) is not served (``step`` False, ``encode``
        None): the node's ``limits.approach`` in mode penetration, so that the general path answers it with
        its OUT_OF_RANGE message (``engine.fast_path``).  Default: no limit.
    **options
        Options of ``mkp_solver.solve_axis`` / ``solve_wheel`` (checked there: ``ModelOptionError``);
        ``secondary="local"`` and ``radius="rolling"`` are not on the hot path (ValueError).
    """

    def __init__(self, tg: Any, model: str = "mkp-yaw-3d", material: Any = None,
                 fixed_approach_mm: Optional[float] = None, mode: str = "penetration", max_message: int = 4096,
                 axis_span: bool = True, window_margin_mm: float = WINDOW_MARGIN_MM,
                 max_approach_mm: float = math.inf, **options: Any) -> None:
        from ..geometry import table as _table
        from ..materials import STEEL
        from . import mkp, mkp_solver, mkp_yaw, mkp_yaw_3d

        named = {m.name: m for m in (mkp_yaw_3d.MODEL, mkp_yaw.MODEL, mkp.MODEL)}
        if model not in named:
            raise ValueError(f"hot path: model must be one of {', '.join(named)}, got {model!r}")
        mdl = named[model]
        options = dict(options)
        radius = options.pop("radius", None) or mdl.radius
        if radius not in ("gap3d", "normal"):
            raise ValueError(f"hot path: radius must be 'gap3d' or 'normal', got {radius!r} (use the general path)")
        if radius == "gap3d" and _table.RADIUS_H_MM != RADIUS_H_MM:
            raise ValueError(f"hot path: table x-spacing {_table.RADIUS_H_MM} mm != the models' {RADIUS_H_MM} mm")
        st = mkp_solver._wheel_settings(mdl, options)
        if st.secondary not in ("paper", "coupled"):
            raise ValueError(f"hot path: secondary must be 'paper' or 'coupled', got {st.secondary!r}")
        if not (math.isfinite(window_margin_mm) and window_margin_mm >= 0.0):
            raise ValueError(f"hot path: window_margin_mm must be finite and >= 0 mm, got {window_margin_mm!r}")
        if not max_approach_mm > 0.0:      # NaN too
            raise ValueError(f"hot path: max_approach_mm must be > 0 mm (inf: no limit), got {max_approach_mm!r}")
        material = material or STEEL
        self.tg = tg
        self.cg = cg = tg.cg
        self.model = model
        self.fixed = float(fixed_approach_mm) if fixed_approach_mm else 0.0
        mp = dict(eps=st.eps, clip=st.clip, correction=st.correction, yaw=mdl.yaw_axis, xd_scaled=st.xd_scaled,
                  strip_mm=st.strip_mm, min_strips=st.min_strips, max_strips=st.max_strips, coupled=st.coupled,
                  order=st.order, E_star=float(material.E_star_MPa),
                  prominence=mkp_solver.COUPLED_PROMINENCE_MM if st.secondary == "coupled" else 0.0,
                  merge_mm=st.merge_mm, gap3d=radius == "gap3d", one_region=model in PER_REGION_MODELS,
                  threshold=float(cg.contact_threshold_mm), min_prominence=float(cg.min_prominence_mm),
                  max_approach=float(max_approach_mm), residual=st.residual)
        self.mp = np.array([mp[k] for k in MP_FIELDS], np.float64)
        self.legendre = legendre_transform(st.n_targets)
        self.result = {}
        arenas, tabs, lays = [], [], []
        self._part: dict = {}        # side -> {part name: view into that side's state array}
        for side in ("left", "right"):
            tb = cg._tables[side]
            d, P0, dP, nP, F0, dF, nF, w0, wstep = tg.args(side)
            seg = segment_stats(tb.prof)
            rmin = rail_block_min(tb.rail.z_mm)
            n, nr = tb.prof.shape[1], tb.rail.z_mm.size
            shapes = _part_shapes(n, nr, seg.shape[0], rmin.size)
            sizes = [int(np.prod(sh)) for sh in shapes]
            offs = np.concatenate([[0], np.cumsum(sizes)])
            arena = np.zeros(int(offs[-1]))
            part = {k: arena[offs[i]:offs[i + 1]].reshape(shapes[i]) for i, k in enumerate(_PARTS)}
            part["prof"][:] = tb.prof
            part["rz"][:] = tb.rail.z_mm
            part["par"][:] = (0.0, 0.0, 0.0, 0.0, tb.rail.y0_start_mm, tb.rail.step_mm, cg.axis_dy_mm,
                              cg.contact_threshold_mm, -1.0, -1.0, -1.0, 0.0, 0.0, 0.0)
            part["seg"][:] = seg
            part["ws"][0] = 1.0       # models.workspace: the stack top
            part["rmin"][:] = rmin
            part["sc"][:] = (-1.0 if side == "left" else 1.0, tb.R0, tb.h, tb.s_climb_mm, cg.flange_angle_rad, P0,
                             dP, nP, F0, dF, nF, w0, wstep, 1.0 if axis_span else 0.0,
                             float(window_margin_mm), 0.0)
            lay = np.array(list(offs[:-1]) + [n, nr, seg.shape[0], rmin.size], np.int64)
            arenas.append(arena)
            tabs.append(d)
            lays.append(lay)
            self.result[side] = part["res"]
            self._part[side] = part
        self._arena_l, self._arena_r = arenas
        self._tab_l, self._tab_r = tabs
        self._lay = np.stack(lays)
        self.max_message = int(max_message)
        self._buf = np.zeros(self.max_message, np.uint8)
        self._scratch = np.zeros(1)
        t, w, T = self.legendre
        #: the state arguments of a compiled loop over wheelsets (``hot_vehicle.wheelsets_into``'s leading ones)
        self.loop_state = (self._arena_l, self._tab_l, self._arena_r, self._tab_r, self._lay, self.fixed, self.mp, t,
                           w, T, self._scratch)
        self._prefix: dict = {}
        self.mode = mode.encode()
        self.step(*WARM_UP_POSE)     # compile / load the cache
        self.reset_whole_profile_runs()

    def reset_whole_profile_runs(self) -> None:
        """Set ``whole_profile_runs`` back to 0 (after a warm-up step)."""
        for side in ("left", "right"):
            self._part[side]["sc"][15] = 0.0

    @property
    def whole_profile_runs(self) -> dict[str, int]:
        """Per side, how many wheels the window did not hold (run again on the whole profile: a zone or
        a combined group reaching beyond the window, ``_wheel``'s RETRY) since construction (diagnostic)."""
        return {side: int(self._part[side]["sc"][15]) for side in ("left", "right")}

    def step(self, Y: float, Z: float, phi: float, psi: float) -> bool:
        """Both wheels at the pose (mm, rad); results in ``self.result``; False -> use the general path."""
        t, w, T = self.legendre
        return wheelset_step(self._arena_l, self._tab_l, self._arena_r, self._tab_r, self._lay, Y, Z, phi, psi,
                             self.fixed, self.mp, t, w, T, self._buf, 4, 0,
                             self._scratch) != FALLBACK

    def encode(self, header: bytes, wheelset_id: bytes, seq: int, Y: float, Z: float, phi: float, psi: float,
               t0: Optional[float] = None) -> Optional[bytes]:
        """WheelsetContact wire bytes for the pose (``header`` = encapsulation + Header bytes), or None -> the
        general path.  With ``t0`` (perf_counter) computation_time is perf_counter() - t0 at the end."""
        m = self.encode_into(self._buf, 0, header, wheelset_id, seq, Y, Z, phi, psi, t0)
        if m == FALLBACK:
            return None
        return memoryview(self._buf)[:m].tobytes()  # type: ignore[arg-type]  # a uint8 array is a buffer

    def prefix(self, wheelset_id: bytes, align: int) -> bytes:
        """The CDR bytes of WheelsetContact's three strings (wheelset id, model, mode) after a header that
        ends at ``align`` mod 4 (cached)."""
        key = (wheelset_id, align % 4)
        pre = self._prefix.get(key)
        if pre is None:
            from ..session.cdr import _string

            b = bytearray(b"\0" * (key[1] + 4))
            for s in (wheelset_id, self.model.encode(), self.mode):
                _string(b, s)
            pre = self._prefix[key] = bytes(b[key[1] + 4:])
        return pre

    def encode_into(self, buf: np.ndarray, pos: int, header: bytes, wheelset_id: bytes, seq: int, Y: float,
                    Z: float, phi: float, psi: float, t0: Optional[float] = None) -> int:
        """Write a WheelsetContact for the pose into ``buf`` from byte ``pos`` (an element of a larger
        message, e.g. VehicleContact.wheelsets; CDR alignment is relative to ``buf``'s byte 4, the payload
        start after the encapsulation).

        Parameters
        ----------
        buf : uint8 array holding the message from its encapsulation on; at least ``pos + len(header) +
            max_message`` bytes.
        pos : where the WheelsetContact starts (``header`` = the encapsulation + Header at 0, or the Header
            alone at a 4-aligned position).
        header, wheelset_id, seq, Y, Z, phi, psi, t0 : as ``encode``.

        Returns
        -------
        int
            The end position in ``buf``, or FALLBACK (nothing valid written; the general path must run).
        """
        n = len(header)
        end = pos + n
        pre = self.prefix(wheelset_id, end % 4)      # the three strings after a header ending there
        mv = memoryview(buf)  # type: ignore[arg-type]  # a uint8 array is a buffer; bytes in without numpy conversion
        mv[pos:end] = header
        mv[end:end + len(pre)] = pre
        end += len(pre)
        t, w, T = self.legendre
        m = wheelset_step(self._arena_l, self._tab_l, self._arena_r, self._tab_r, self._lay, Y, Z, phi, psi,
                          self.fixed, self.mp, t, w, T, buf, end, seq,
                          self._scratch)
        if m != FALLBACK and t0 is not None:
            _pack_f64(buf, end + ((4 - end) % 8), perf_counter() - t0)  # type: ignore[arg-type]  # a uint8 array
        return int(m)


__all__ = ["HotPath", "wheelset_step", "FALLBACK", "PER_REGION_MODELS", "RES_SIZE", "N_WHEEL", "N_PATCH", "MAX_PATCHES",
           "W_STATUS", "W_APPROACH", "W_N", "W_FX", "W_FY", "W_FZ", "W_PMAX", "W_NP", "W_MSG"]
