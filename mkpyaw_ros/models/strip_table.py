"""Tabulated strip integral of the MKP kernel (Eq. (35); docs/model-notes.md "Numerics of the kernel"), numba.

The strip integral is homogeneous of degree 2: with s = xi / A, w = v / A,

    integral_{u1}^{u2} integral_{-A}^{A} sqrt(A^2 - xi^2) / sqrt((xi + c)^2 + v^2) dxi dv
        = A^2 [H(|c| / A, u2 / A) - H(|c| / A, u1 / A)],
    H(c, u) = integral_0^u integral_{-1}^{1} sqrt(1 - s^2) / sqrt((s + c)^2 + w^2) ds dw
            = integral_{-1}^{1} sqrt(1 - s^2) asinh(u / |s + c|) ds          (odd in u, even in c),

so every strip-target pair needs two values of one function of two variables.  H has a
-2 w0 u ln|u| singularity at u = 0 for |c| < 1 (the 1/r singularity at s = -c, weight
w0 = sqrt(1 - c^2) there) and a corner singularity at (|c| = 1, u = 0) where the singular point meets the
end of the semicircle weight.  The table holds the smooth remainder

    K(c, u) = H(c, u) + 2 w0(c) u ln u      (|c| < 1),      K(c, u) = H(c, u)      (|c| >= 1),

on a uniform grid in the coordinates p = sqrt(|1 - |c||) (one sheet each for |c| < 1 and |c| >= 1: the
square-root behaviour of w0 and of the outer log potential at |c| = 1 becomes polynomial in p) and
q = sqrt(u) (0 <= u <= U_MAX: the u^3 ln u terms left after the subtraction become q^6 ln q), and
interpolates it with tensor 4 x 4 Lagrange cubics (C^0, derivative error O(h^3): the error of a difference
K(u2) - K(u1) shrinks with the strip width, so tiny strips keep their relative accuracy).  Values are
built once at import by Gauss-Legendre quadrature (64 nodes per side of the theta split at the singular
point, converged to ~1e-14: ``build_table``; ~0.2 s, 96 kB) and frozen into the compiled code.

Outside the table (|c| >= C_MAX A, or the strip at least U_MAX A away from the target in eta, or the
part of a strip beyond U_MAX A) the caller uses the far-field Chebyshev rule (``kernel._far``); in the
corner zone (``in_corner``: ||c| - A| and a strip end's distance below CORNER^2 A) the 64-node split
(``kernel._corner``).  Measured accuracy and speed: docs/model-notes.md, test/test_models_kernel.py.

Units: dimensionless (H in units of A^2).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import MkpyawError
from .fastlog import fast_log

N_P = 64                 # grid intervals per unit of p
N_Q = 64                 # grid intervals per unit of q
C_MAX = 2.0              # |c| / A covered by the table (sheet 1: p = sqrt(|c| - 1) <= 1)
U_MAX = 2.0              # |u| / A covered by the table (q = sqrt(u) <= sqrt(2))
_HP = 1.0 / N_P
_HQ = 1.0 / N_Q
_NP = N_P + 1
_NQ = int(math.ceil(N_Q * math.sqrt(U_MAX))) + 1
BUILD_NODES = 64
CORNER = 0.25            # corner zone: sqrt(||c| - 1|) < CORNER and sqrt(|u|) < CORNER at an end of the strip


class KernelDomainError(MkpyawError, ValueError):
    """An argument of the table's builder outside its domain (negative or not finite)."""


def H_quadrature(c: np.ndarray, u: np.ndarray, n: int = BUILD_NODES) -> np.ndarray:
    """H(c, u) (module docstring) for c >= 0, u >= 0 (broadcast arrays) by Gauss-Legendre quadrature in theta
    (s = sin theta): the theta range is split at the singular point theta* = asin(-c), the weight there,
    w0 = sqrt(1 - c^2), is subtracted and its part integrated exactly (``_rect``-type closed form over the
    full strip), each side takes n nodes after theta = theta* +- span t^2 (numpy; the table's builder)."""
    c = np.asarray(c, dtype=float)
    u = np.asarray(u, dtype=float)
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(u)) and np.all(c >= 0.0) and np.all(u >= 0.0)):
        raise KernelDomainError("H_quadrature: c and u must be finite and >= 0")
    t, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * (t + 1.0)
    w = 0.5 * w
    th0 = np.arcsin(np.clip(-c, -1.0, 1.0))
    w0 = np.sqrt(np.clip(1.0 - c * c, 0.0, None))
    tot = np.zeros(np.broadcast(c, u).shape)
    for sgn in (1.0, -1.0):
        span = sgn * 0.5 * math.pi - th0
        th = th0[..., None] + span[..., None] * t ** 2
        jac = (2.0 * t * w) * np.abs(span)[..., None]
        ct = np.cos(th)
        X = np.maximum(np.abs(np.sin(th) + c[..., None]), 1e-300)
        tot = tot + (ct * (ct - w0[..., None]) * np.arcsinh(u[..., None] / X) * jac).sum(-1)
    # exact part: w0 * integral_{c-1}^{c+1} asinh(u / |X|) dX (antiderivative X asinh(u/|X|) + u asinh(X/u))
    def P(X: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.where(X != 0.0, X * np.arcsinh(u / np.where(X != 0.0, np.abs(X), 1.0)), 0.0)
            b = np.where(u > 0.0, u * np.arcsinh(X / np.where(u > 0.0, u, 1.0)), 0.0)
        return a + b
    return tot + w0 * (P(c + 1.0) - P(c - 1.0))


def build_table() -> np.ndarray:
    """The remainder K (module docstring) on the grid: array (2, _NP, _NQ), sheet 0 for |c| = 1 - p^2
    (|c| <= 1), sheet 1 for |c| = 1 + p^2, columns u = q^2 (q = k / N_Q)."""
    p = np.arange(_NP) * _HP
    q = np.arange(_NQ) * _HQ
    u = q * q
    out = np.empty((2, _NP, _NQ))
    for sheet, c in enumerate((1.0 - p * p, 1.0 + p * p)):
        C, Uu = np.meshgrid(c, u, indexing="ij")
        Hv = H_quadrature(C, Uu)
        if sheet == 0:
            w0 = np.sqrt(np.clip(1.0 - C * C, 0.0, None))
            with np.errstate(divide="ignore", invalid="ignore"):
                Hv = Hv + 2.0 * w0 * np.where(Uu > 0.0, Uu * np.log(np.where(Uu > 0.0, Uu, 1.0)), 0.0)
        out[sheet] = Hv
    return np.ascontiguousarray(out)


TABLE = build_table()


TABLE_FLAT = np.ascontiguousarray(TABLE.ravel())
_SHEET = _NP * _NQ


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _lagrange4(f: float) -> tuple[float, float, float, float]:
    """Cubic Lagrange weights of the nodes -1, 0, 1, 2 at f (f in [0, 1] inside, [-1, 2] at the edges)."""
    fm = f - 1.0
    f2 = f - 2.0
    f1 = f + 1.0
    ff = f * fm
    return (-ff * f2 * (1.0 / 6.0), f1 * fm * f2 * 0.5, -f1 * f * f2 * 0.5, f1 * ff * (1.0 / 6.0))


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _patch(T: np.ndarray, k: int, a0: float, a1: float, a2: float, a3: float, v: float) -> float:
    """sign(v) K at |v| = q^2 from the 4 x 4 nodes starting at flat index k (rows of the c-weights a0 ... a3)."""
    y = math.sqrt(abs(v)) * N_Q
    j = min(max(int(y), 1), _NQ - 3)
    b0, b1, b2, b3 = _lagrange4(y - j)
    k += j - 1
    r0 = b0 * T[k] + b1 * T[k + 1] + b2 * T[k + 2] + b3 * T[k + 3]
    k += _NQ
    r1 = b0 * T[k] + b1 * T[k + 1] + b2 * T[k + 2] + b3 * T[k + 3]
    k += _NQ
    r2 = b0 * T[k] + b1 * T[k + 1] + b2 * T[k + 2] + b3 * T[k + 3]
    k += _NQ
    r3 = b0 * T[k] + b1 * T[k + 1] + b2 * T[k + 2] + b3 * T[k + 3]
    return math.copysign(a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3, v)


@njit(cache=True, fastmath=True, error_model="numpy")
def in_corner(cs: float, v1: float, v2: float) -> bool:
    """Whether a pair (|c|/A = cs, strip ends v1, v2 in units of A) has an end in the corner zone around
    (|c| = 1, u = 0), where H ~ rho^(3/2) and the cubic table loses its relative accuracy (module docstring)."""
    z = CORNER * CORNER
    return abs(cs - 1.0) < z and (abs(v1) < z or abs(v2) < z)


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def remainder_pair(cs: float, v1: float, v2: float) -> float:
    """H(cs, v2) - H(cs, v1) for 0 <= cs <= C_MAX, -U_MAX <= v1 <= v2 <= U_MAX (dimensionless; module
    docstring): the two table look-ups share the c-weights, the singular part -2 w0 u ln|u| is exact."""
    T = TABLE_FLAT
    inner = cs < 1.0
    p = math.sqrt(1.0 - cs if inner else cs - 1.0)
    x = p * N_P
    i = min(max(int(x), 1), _NP - 3)
    a0, a1, a2, a3 = _lagrange4(x - i)
    k = (i - 1) * _NQ + (0 if inner else _SHEET)
    s = _patch(T, k, a0, a1, a2, a3, v2) - _patch(T, k, a0, a1, a2, a3, v1)
    if inner:   # the singular part -2 w0 u ln|u| (exact)
        w0 = math.sqrt(max(1.0 - cs * cs, 0.0))
        s -= 2.0 * w0 * (v2 * fast_log(max(abs(v2), 1e-300)) - v1 * fast_log(max(abs(v1), 1e-300)))
    return s


__all__ = ["KernelDomainError", "TABLE", "C_MAX", "U_MAX", "CORNER", "N_P", "N_Q", "H_quadrature", "build_table",
           "in_corner", "remainder_pair"]
