"""Kernel integral I(y) of MKP / MKP-YAW (Eq. (35), docs/model-notes.md "Numerics of the kernel"), numba.

    I(y') = sum_j  integral_{strip j} integral_{-a_j}^{a_j} sqrt(a_j^2 - xi^2)
                   / sqrt((xi + x_d(eta_j) - x_d(y'))^2 + (eta - y')^2) dxi deta

Method (docs/model-notes.md "Numerics of the kernel"; accuracy: test/test_models_kernel.py):
- the patch is cut into lateral strips j with half-length a_j and main-axis position x_d(eta_j) at the
  strip centre (piecewise constant in eta);
- one strip-target pair (``strip_integral``) is homogeneous of degree 2: a_j^2 [H(|c|/a_j, u2/a_j) -
  H(|c|/a_j, u1/a_j)] with one function H of two variables, tabulated once at import with its singular
  part -2 sqrt(1 - c^2) u ln|u| subtracted (exact), on grids in sqrt(|1 - |c||) and sqrt(u), and
  interpolated by 4 x 4 Lagrange cubics (``strip_table``): |c| < 2 a_j and |u| < 2 a_j;
- target far from the strip (|c| >= 2 a_j, or the strip at least 2 a_j away in eta, and the part of a wide
  strip beyond 2 a_j): the eta-integrated kernel is analytic in xi on [-a_j, a_j], Gauss-Chebyshev of the
  2nd kind on the exact weight sqrt(a_j^2 - xi^2), 4 nodes (``_far``, ``FAR_RULES``);
- near the table's corner singularity (|c| ~ a_j with a strip end near the target in eta, rare): the
  singular split below with 64 nodes per side (``_corner``).
Per pair within 2e-5 relative of the converged value or 1e-7 mm^2 absolute over A in [0.05, 20] mm,
c in [-3A, 3A], u in [-5A, 5A]; ~2.5x faster per pair than the former rule on the wheel-rail patches.
The former rule (``strip_integral_split``, the comparison of the tests and benchmarks/bench_kernel.py):
- the eta-integral of 1/r over a strip is exact: asinh((eta_hi - y')/|X|) - asinh((eta_lo - y')/|X|),
  X = xi + c_j, written as a log ratio that is stable for X -> 0;
- target inside or near the strip: xi = a_j sin(theta); theta is split at the log singularity
  theta* = asin(-c_j/a_j) (clamped to +-pi/2), the weight at the singular point is subtracted and
  integrated exactly (rectangle formula), and each side is integrated by Gauss-Legendre after the
  substitution theta = theta* +- s t^2 (8 / 5 / 3 nodes per side; both sides as one padded loop of 16 / 12 / 8
  lanes with an inline log, which vectorises: ``_sides``); up to 1e-2 per pair;
- target at least 0.3 a_j outside the strip: Gauss-Chebyshev with 12 / 8 / 6 / 4 nodes (0.3 / 0.5 / 1 /
  2 a_j away), up to 1.2e-4 per pair.

Units: mm (I has units mm^2).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fastlog import fast_log
from .strip_table import C_MAX, U_MAX, in_corner, remainder_pair

_HALF_PI = 0.5 * math.pi


def _gauss01(n: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (t + 1.0), 0.5 * w


_T8, _W8 = _gauss01(8)
_T5, _W5 = _gauss01(5)
_T3, _W3 = _gauss01(3)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _ld(u1: float, u2: float, r1: float, r2: float, X: float) -> float:
    """integral_{u1}^{u2} dv / sqrt(X^2 + v^2) for u1 < u2 (stable; X = |X| > 0), with the radii
    r_i = sqrt(u_i^2 + X^2) given (shared between the rectangle's terms)."""
    if u1 >= 0.0:
        return math.log((u2 + r2) / (u1 + r1))
    if u2 <= 0.0:
        return math.log((-u1 + r1) / (-u2 + r2))
    return math.log((u2 + r2) * (-u1 + r1) / (X * X))


@njit(cache=True, fastmath=True, error_model="numpy")
def _rect(X1: float, X2: float, u1: float, u2: float) -> float:
    """integral over [X1, X2] x [u1, u2] of 1/sqrt(X^2 + v^2), exact (mm): the Love corner sum
    P(X, v) = X ln(v + r) + v ln(X + r) grouped into four stable log ratios (4 corner radii)."""
    r11 = math.sqrt(X1 * X1 + u1 * u1)
    r12 = math.sqrt(X1 * X1 + u2 * u2)
    r21 = math.sqrt(X2 * X2 + u1 * u1)
    r22 = math.sqrt(X2 * X2 + u2 * u2)
    s = 0.0
    if X2 != 0.0:
        s += X2 * _ld(u1, u2, r21, r22, abs(X2))
    if X1 != 0.0:
        s -= X1 * _ld(u1, u2, r11, r12, abs(X1))
    if u2 != 0.0:
        s += u2 * _ld(X1, X2, r12, r22, abs(u2))
    if u1 != 0.0:
        s -= u1 * _ld(X1, X2, r11, r21, abs(u1))
    return s


@njit(cache=True, fastmath=True, error_model="numpy")
def _sin_half_range(x: float) -> float:
    """sin(x) for |x| <= pi/2 by its Taylor polynomial to x^13 (|error| < 1e-9): no libm call."""
    x2 = x * x
    return x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (
        1.0 / 362880.0 + x2 * (-1.0 / 39916800.0 + x2 * (1.0 / 6227020800.0)))))))


def _side_lanes(t: np.ndarray, w: np.ndarray, lanes: int) -> np.ndarray:
    """The Gauss-Legendre nodes (t, w on [0, 1]) of both sides of the theta split as ``lanes`` flat lanes for
    ``_sides``: rows QA, QB, WA, WB with the node's angle th0 + (+-pi/2 - th0) t^2 = QA th0 + QB and its
    weight 2 t w |+-pi/2 - th0| = WA + WB th0 (th0 in [-pi/2, pi/2]); the lanes beyond the 2 n nodes have
    weight 0 (they add exact zeros), so that every rule is a multiple of 4 lanes and one branch-free loop
    covers both sides (AVX2: four lanes per instruction)."""
    out = np.zeros((4, lanes))
    out[0, :] = 1.0
    n = t.size
    for side, sgn in enumerate((1.0, -1.0)):
        q = t * t
        wk = w * 2.0 * t
        sl = slice(side * n, (side + 1) * n)
        out[0, sl] = 1.0 - q
        out[1, sl] = sgn * _HALF_PI * q
        out[2, sl] = wk * _HALF_PI
        out[3, sl] = -sgn * wk
    return np.ascontiguousarray(out)


_L8 = _side_lanes(_T8, _W8, 16)
_L5 = _side_lanes(_T5, _W5, 12)
_L3 = _side_lanes(_T3, _W3, 8)
_L64 = _side_lanes(*_gauss01(64), 128)   # the corner rule (``_corner``): converged to ~1e-12 relative


@njit(cache=True, fastmath=True, error_model="numpy")
def _sides(A: float, c: float, u1: float, u2: float, th0: float, w0: float, lanes: np.ndarray) -> float:
    """Both sides of the theta split, theta = th0 + span t^2 with span = +-pi/2 - th0, of
    integral A cos(theta) (A cos(theta) - w0) F(A sin(theta) + c) dtheta  (singularity subtracted),
    F = integral_{u1}^{u2} dv / sqrt(X^2 + v^2), on the flat lanes of ``_side_lanes`` (u mirrored so that
    u2 > 0; F is even in v; the sign case of the log ratio decided once per pair).  One branch-free loop
    with the inline ``fastlog.fast_log``: LLVM vectorises it (the former loop over nodes and sides with
    libm's log: the same sum to rounding, 1.3x the time; ``test_table.test_flat_side_lanes_are_the_split_rule``)."""
    if u2 <= 0.0:
        u1, u2 = -u2, -u1
    a1 = u1 * u1
    a2 = u2 * u2
    s = 0.0
    if u1 < 0.0:     # the target inside the strip's lateral range: log((u2 + r2)(r1 - u1) / X^2)
        for k in range(lanes.shape[1]):
            st = _sin_half_range(lanes[0, k] * th0 + lanes[1, k])
            X = A * st + c
            X2 = max(X * X, 1e-300)
            ct = math.sqrt(max(1.0 - st * st, 0.0))
            r1 = math.sqrt(a1 + X2)
            r2 = math.sqrt(a2 + X2)
            s += (lanes[2, k] + lanes[3, k] * th0) * ct * (A * ct - w0) * fast_log((u2 + r2) * (r1 - u1) / X2)
    else:
        for k in range(lanes.shape[1]):
            st = _sin_half_range(lanes[0, k] * th0 + lanes[1, k])
            X = A * st + c
            X2 = max(X * X, 1e-300)
            ct = math.sqrt(max(1.0 - st * st, 0.0))
            r1 = math.sqrt(a1 + X2)
            r2 = math.sqrt(a2 + X2)
            s += (lanes[2, k] + lanes[3, k] * th0) * ct * (A * ct - w0) * fast_log((u2 + r2) / (u1 + r1))
    return s * A


def _cheb_u(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Chebyshev nodes/weights of the 2nd kind: integral_{-1}^{1} sqrt(1 - x^2) g(x) dx."""
    k = np.arange(1, n + 1)
    th = k * np.pi / (n + 1)
    return np.ascontiguousarray(np.cos(th)), np.ascontiguousarray(np.pi / (n + 1) * np.sin(th) ** 2)


_CX4, _CW4 = _cheb_u(4)
_CX6, _CW6 = (np.concatenate([a, np.zeros(2)]) for a in _cheb_u(6))   # + 2 nodes of weight 0 (adds exact
#                                       zeros): 8 iterations vectorise fully (``_far``), 6 leave a scalar tail
_CX8, _CW8 = _cheb_u(8)
_CX12, _CW12 = _cheb_u(12)
# far-field rule of ``strip_integral``: the target lies at least r * a_j away from the strip (in eta, or
# beyond its ends in xi: |c| - a_j) -> n Chebyshev-U nodes.  Measured largest relative error per
# strip-target pair (20 000 random pairs, r <= min|u|/a <= 1.3 r, against 60 nodes): 1 / 6: 5.1e-6,
# 2 / 4: 2.4e-6 (0.5 / 8: 8.7e-5 and 0.3 / 12: 1.2e-4, the former rule's ``strip_integral_split``, miss
# the 2e-5 of the table and are not used by it; docs/model-notes.md).
FAR_RULES = ((2.0, 4), (1.0, 6))


@njit(cache=True, fastmath=True, error_model="numpy")
def _far(A: float, c: float, u1: float, u2: float, x: np.ndarray, wc: np.ndarray) -> float:
    """Strip integral for a target outside the strip (u1, u2 of one sign): F(xi + c) is analytic on
    [-A, A] (branch points at +-i min|u|), so Gauss-Chebyshev of the 2nd kind on the exact weight
    sqrt(A^2 - xi^2) converges geometrically with rate ~ (min|u|/A + sqrt(1 + (min|u|/A)^2))^(-2n).
    The loop has no branch and its log is the inline ``fastlog.fast_log``: it vectorises (12 / 8 / 4
    nodes: 0.6 / 0.8 / 0.8 of the time with libm's log; docs/table.md)."""
    if u2 <= 0.0:
        u1, u2 = -u2, -u1
    a1 = u1 * u1
    a2 = u2 * u2
    s = 0.0
    for k in range(x.shape[0]):
        X = A * x[k] + c
        X2 = X * X
        s += wc[k] * fast_log((u2 + math.sqrt(a2 + X2)) / (u1 + math.sqrt(a1 + X2)))
    return s * A * A


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _far_rule(A: float, c: float, u1: float, u2: float, d: float) -> float:
    """``_far`` with the node count of FAR_RULES for a target d >= 1 strip half-lengths away from the strip
    (d: the eta distance, or |c|/A - 1 for a target beyond the strip's ends in xi; ``strip_integral`` takes
    the table below d = 1)."""
    if d >= 2.0:
        return _far(A, c, u1, u2, _CX4, _CW4)
    return _far(A, c, u1, u2, _CX6, _CW6)


@njit(cache=True, fastmath=True, error_model="numpy")
def _corner(A: float, c: float, u1: float, u2: float) -> float:
    """Strip integral near the table's corner singularity (|c| ~ A with an end of the strip near the
    target in eta, ``strip_table.in_corner``): the singular split with 64 nodes per side (``_sides`` on
    ``_L64``; converged to ~1e-12 relative there, as the table's builder)."""
    return _split(A, c, u1, u2, _L64)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _split(A: float, c: float, u1: float, u2: float, lanes: np.ndarray) -> float:
    """The singular split on ``lanes`` (``_side_lanes``): theta split at theta* = asin(-c / A) (clamped), the
    weight at the singular point subtracted and integrated exactly (rectangle formula, ``_rect``), both sides
    by ``_sides`` (mm^2)."""
    th0 = math.asin(min(max(-c / A, -1.0), 1.0))
    w0 = 0.0
    exact = 0.0
    if abs(c) < A:
        w0 = math.sqrt(A * A - c * c)
        exact = w0 * _rect(c - A, c + A, u1, u2)
    return exact + _sides(A, c, u1, u2, th0, w0, lanes)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def strip_integral(A: float, c: float, u1: float, u2: float, order: int,
                   t8: np.ndarray, w8: np.ndarray, t5: np.ndarray, w5: np.ndarray,
                   t3: np.ndarray, w3: np.ndarray) -> float:
    """integral_{u1}^{u2} integral_{-A}^{A} sqrt(A^2 - xi^2) / sqrt((xi + c)^2 + v^2) dxi dv (mm^2), u1 <= u2.

    A^2 [H(|c|/A, u2/A) - H(|c|/A, u1/A)] from the table of ``strip_table`` where |c| < C_MAX A and the
    strip reaches within U_MAX A of the target in eta (near the table's corner, ``strip_table.in_corner``:
    ``_corner``); elsewhere, and for the part of a strip beyond U_MAX A, the far-field Chebyshev rule
    ``_far`` (FAR_RULES).  NaN in any argument gives NaN.  Per pair within 2e-5 relative of the
    converged value or 1e-7 mm^2 absolute (``test_models_kernel.test_strip_integral_against_quadrature``).

    order: accepted for the callers' and the model options' sake and ignored (0, 3, 5, 8 all give the same
    converged value; the former singular-split quadrature of that order is ``strip_integral_split``).
    t8 ... w3: kept for the callers' signatures (``GAUSS``), unused.
    """
    if A <= 0.0:
        return 0.0
    r = 1.0 / A
    cs = abs(c) * r
    v1 = u1 * r
    v2 = u2 * r
    if cs < C_MAX and v1 < U_MAX and v2 > -U_MAX:   # (part of) the strip within the table
        if in_corner(cs, v1, v2):
            return _corner(A, c, u1, u2)
        s = 0.0
        if v2 > U_MAX:    # the part of the strip beyond U_MAX A: far field
            s += _far_rule(A, c, U_MAX * A, u2, U_MAX)
            v2 = U_MAX
        if v1 < -U_MAX:
            s += _far_rule(A, c, u1, -U_MAX * A, U_MAX)
            v1 = -U_MAX
        return s + A * A * remainder_pair(cs, v1, v2)
    umin = v1 if v1 > 0.0 else (-v2 if v2 < 0.0 else 0.0)   # target beyond the strip: far-field rule
    return _far_rule(A, c, u1, u2, max(umin, cs - 1.0))


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _table_pair(A: float, c: float, u1: float, u2: float) -> tuple:
    """``strip_integral``'s table branch, branch-free: (A^2 [H(|c|/A, u2/A) - H(|c|/A, u1/A)] (mm^2), True) where
    the pair lies wholly in the table outside its corner zone (the exact value of ``strip_integral``), else
    (a placeholder, False): far field, a part beyond U_MAX A, the corner or a non-finite argument.  Arguments
    outside the table are replaced by a safe point before the look-up, so no lane reads outside it."""
    r = 1.0 / A
    cs = abs(c) * r
    v1 = u1 * r
    v2 = u2 * r
    ok = A > 0.0 and cs < C_MAX and v1 < U_MAX and v2 > -U_MAX
    simple = ok and v2 <= U_MAX and v1 >= -U_MAX and not in_corner(cs, v1, v2)
    csc = cs if ok else 0.5
    v1c = min(max(v1, -U_MAX), U_MAX) if ok else 0.0
    v2c = min(max(v2, -U_MAX), U_MAX) if ok else 0.0
    return A * A * remainder_pair(csc, v1c, v2c), simple


@njit(cache=True, fastmath=True, error_model="numpy")
def strip_sums(S: np.ndarray, j0: int, j1: int, T: np.ndarray, t0: int, t1: int) -> None:
    """I at the targets t0 <= i < t1 (mm^2, Eq. (35)): T[2, i] = the sum over the strips j0 <= j < j1 of
    ``strip_integral`` at the target (x = T[1, i], y = T[0, i]); S: the strips' rows lo, hi, a, xd (mm), and
    when S has a fifth row, weights w_j (then T[2, i] = sum_j w_j x the strip integral: the displacement
    sum_j w_j S_j of Eqs. (32)-(33), mm, with w_j = (delta - f(eta_j)) / I(eta_j); strips of weight 0 are
    skipped).  S: C-contiguous (4 or 5, n_strips), T: (3, n_targets).

    Per target first the pairs inside the table, in one branch-free loop without stores (``_table_pair``; LLVM
    vectorises it, with gathers from the table), then the others one by one (their indices in the bits of
    one integer for the first 63 strips).  The additions run in another order than in a loop of
    ``strip_integral`` calls, so the sums differ from one by rounding (~1e-16 relative).  Meant for one call
    per patch: every call of a compiled function pays a reference count pair per array argument, and
    numba's own inlining (inline="always") keeps LLVM from vectorising the loop."""
    weighted = S.shape[0] > 4
    for i in range(t0, t1):
        ty = T[0, i]
        txd = T[1, i]
        s = 0.0
        bits = 0      # bit j - j0: pair j left to the scalar loop (63: every strip from j0 + 63 on, re-tested there)
        for j in range(j0, j1):
            v, simple = _table_pair(S[2, j], S[3, j] - txd, S[0, j] - ty, S[1, j] - ty)
            if weighted:
                v *= S[4, j]
            s += v if simple else 0.0
            bits |= (0 if simple else 1) << min(j - j0, 63)
        for j in range(j0, j1):
            k = j - j0
            if k < 63 and not (bits >> k) & 1:
                continue
            A = S[2, j]
            if A == 0.0 or (weighted and S[4, j] == 0.0):
                continue
            c = S[3, j] - txd
            u1 = S[0, j] - ty
            u2 = S[1, j] - ty
            if k >= 63 and _table_pair(A, c, u1, u2)[1]:
                continue
            v = strip_integral(A, c, u1, u2, 0, _T8, _W8, _T5, _W5, _T3, _W3)
            s += v * S[4, j] if weighted else v
        T[2, i] = s


@njit(cache=True, fastmath=True, error_model="numpy")
def strip_integral_split(A: float, c: float, u1: float, u2: float, order: int,
                         t8: np.ndarray, w8: np.ndarray, t5: np.ndarray, w5: np.ndarray,
                         t3: np.ndarray, w3: np.ndarray) -> float:
    """The former rule of ``strip_integral`` (until the table; kept as the comparison of the tests and
    benchmarks/bench_kernel.py): the same integral by the singular split (module docstring), mm^2.

    order: 0 = choose by distance, 8/5/3 = that many nodes per side of the singular split.  Every order:
    a target at least 0.3 a_j outside the strip takes the far-field rule ``_far`` with 12 ... 4 nodes
    (per pair <= 1.2e-4 from the converged value, more accurate and cheaper than the
    singular split there; docs/model-notes.md).  t8 ... w3: the split's Gauss nodes (``GAUSS``); the split
    runs on the module's lanes built from the same nodes (``_side_lanes``), the arguments are kept for the
    callers' signatures.
    """
    if A <= 0.0:
        return 0.0
    if u1 > 0.0 or u2 < 0.0:   # target outside the strip: far-field rule
        umin = u1 if u1 > 0.0 else -u2
        if umin >= 0.3 * A:
            if umin >= 2.0 * A:
                return _far(A, c, u1, u2, _CX4, _CW4)
            if umin >= 1.0 * A:
                return _far(A, c, u1, u2, _CX6, _CW6)
            if umin >= 0.5 * A:
                return _far(A, c, u1, u2, _CX8, _CW8)
            return _far(A, c, u1, u2, _CX12, _CW12)
    if order == 0:   # adaptive: 5 nodes per side near the target, 3 where the integrand is smooth
        order = 5
        if not (u1 < 0.0 < u2):
            umin = min(abs(u1), abs(u2))
            dc = abs(c) - A
            if dc < 0.0:
                dc = 0.0
            if umin > 2.0 * (u2 - u1) and math.sqrt(dc * dc + umin * umin) > 0.5 * A:
                order = 3
    if order == 8:
        lanes = _L8
    elif order == 5:
        lanes = _L5
    else:
        lanes = _L3
    return _split(A, c, u1, u2, lanes)


@njit(cache=True, fastmath=True, error_model="numpy")
def kernel_matrix_sum(lo: np.ndarray, hi: np.ndarray, a: np.ndarray, xd: np.ndarray,
                      ty: np.ndarray, txd: np.ndarray, order: int,
                      t8: np.ndarray, w8: np.ndarray, t5: np.ndarray, w5: np.ndarray,
                      t3: np.ndarray, w3: np.ndarray) -> np.ndarray:
    """I at each target (ty[i], txd[i]) summed over all source strips [lo_j, hi_j] (mm^2; ``strip_sums``).
    order, t8 ... w3: kept for the callers' signatures, unused (``strip_integral``)."""
    nt = ty.shape[0]
    ns = lo.shape[0]
    S = np.empty((4, ns))
    S[0], S[1], S[2], S[3] = lo, hi, a, xd
    T = np.empty((3, nt))
    T[0], T[1] = ty, txd
    strip_sums(S, 0, ns, T, 0, nt)
    return T[2].copy()


def kernel_I(lo: np.ndarray, hi: np.ndarray, a: np.ndarray, xd: np.ndarray,
             ty: np.ndarray, txd: np.ndarray, order: int = 0) -> np.ndarray:
    """Kernel I(y') (mm^2) at targets (ty, txd) for source strips with edges lo/hi (mm), half-length a
    (mm) and main-axis position xd (mm); Eq. (32) with the yaw shift, all strips of all patches (Eq. 35)."""
    return kernel_matrix_sum(np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64),
                             np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(xd, dtype=np.float64),
                             np.ascontiguousarray(ty, dtype=np.float64), np.ascontiguousarray(txd, dtype=np.float64),
                             int(order), _T8, _W8, _T5, _W5, _T3, _W3)


GAUSS = (_T8, _W8, _T5, _W5, _T3, _W3)
