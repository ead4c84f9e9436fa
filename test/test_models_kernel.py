"""The kernel's strip integral (models/kernel.py ``strip_integral``, models/strip_table.py; Eq. (35),
docs/model-notes.md "Numerics of the kernel") against independent high-order quadrature."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import integrate

from mkpyaw_ros.errors import MkpyawError
from mkpyaw_ros.models import strip_table as ST
from mkpyaw_ros.models.kernel import GAUSS, kernel_I, strip_integral, strip_integral_split

REL = 2e-5      # the contract: per pair within 2e-5 relative of the converged value ...
ABS = 1e-7      # ... or 1e-7 mm^2 absolute where the value is tiny


def _eta_integral(X: float, u1: float, u2: float) -> float:
    """integral_{u1}^{u2} dv / sqrt(X^2 + v^2), exact and stable (log ratio)."""
    X = abs(X)
    if u1 == u2:
        return 0.0
    if u2 <= 0.0:
        u1, u2 = -u2, -u1
    if X == 0.0:
        return math.log(u2 / u1) if u1 > 0.0 else math.inf
    r1, r2 = math.hypot(u1, X), math.hypot(u2, X)
    if u1 >= 0.0:
        return math.log((u2 + r2) / (u1 + r1))
    return math.log((u2 + r2) * (r1 - u1) / (X * X))


def reference(A: float, c: float, u1: float, u2: float) -> float:
    """The strip integral by scipy's adaptive quad over theta (xi = A sin theta), eta integral exact, the
    theta range split at the log singularity xi = -c (mm^2)."""
    def f(th: float) -> float:
        return A * A * math.cos(th) ** 2 * _eta_integral(A * math.sin(th) + c, u1, u2)
    brk = [-0.5 * math.pi, 0.5 * math.pi]
    if abs(c) < A:
        brk.insert(1, math.asin(-c / A))
    tot = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        for a, b in zip(brk[:-1], brk[1:]):
            if b > a:
                tot += integrate.quad(f, a, b, limit=500, epsabs=1e-15, epsrel=1e-12)[0]
    return tot


def _cases(n: int, seed: int) -> list[tuple[float, float, float, float]]:
    """The brief's range: A in [0.05, 20] mm (log-uniform), c in [-3A, 3A], u1 < u2 in [-5A, 5A], and in
    every 8 cases one of: c = +-A exactly, u1 = 0, u2 = 0, a tiny strip (1e-6 ... 1e-1 A), near the corner
    (|c| ~ A, an end near the target), a near-field strip, the target at a strip edge."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        A = math.exp(rng.uniform(math.log(0.05), math.log(20.0)))
        c = rng.uniform(-3.0, 3.0) * A
        u = np.sort(rng.uniform(-5.0, 5.0, 2)) * A
        kind = k % 8
        if kind == 1:
            c = A * rng.choice([-1.0, 1.0])
        elif kind == 2:
            u[0] = 0.0
        elif kind == 3:
            u[1] = 0.0
        elif kind == 4:
            u[1] = u[0] + 10 ** rng.uniform(-6, -1) * A
        elif kind == 5:
            c = A * rng.choice([-1.0, 1.0]) * (1.0 + rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-6, -0.5))
            u[0] = rng.uniform(-0.2, 0.2) * A
            u[1] = u[0] + 10 ** rng.uniform(-5, 0) * A
        elif kind == 6:
            c = rng.uniform(-0.99, 0.99) * A
            u[0] = rng.uniform(-0.6, 0.6) * A
            u[1] = u[0] + rng.uniform(0.01, 0.3) * A
        elif kind == 7:
            u = np.array([0.0, rng.uniform(0.001, 3.0) * A]) * rng.choice([-1.0, 1.0])
        u = np.sort(u)
        out.append((A, float(c), float(u[0]), float(u[1])))
    return out


def test_strip_integral_against_quadrature():
    """Every pair within max(2e-5 |I|, 1e-7 mm^2) of the adaptive reference over the models' range, every
    order (ignored since the table: the same value); the former order-5 split misses it on most pairs
    (measured: ~2500 of 4000; here: on more than a third), so the test can tell the two apart."""
    worst, old_misses = 0.0, 0
    cases = _cases(4000, 11)
    for A, c, u1, u2 in cases:
        ref = reference(A, c, u1, u2)
        got = strip_integral(A, c, u1, u2, 5, *GAUSS)
        tol = max(REL * abs(ref), ABS)
        worst = max(worst, abs(got - ref) / tol)
        assert abs(got - ref) <= tol, (A, c, u1, u2, got, ref)
        old_misses += abs(strip_integral_split(A, c, u1, u2, 5, *GAUSS) - ref) > tol
    assert worst > 0.0
    assert old_misses > len(cases) / 3
    for A, c, u1, u2 in cases[:200]:
        v = [strip_integral(A, c, u1, u2, o, *GAUSS) for o in (0, 3, 5, 8)]
        assert v[0] == v[1] == v[2] == v[3]


def test_strip_integral_near_field_against_dblquad():
    """A few near-field pairs (target inside the strip or at its edge, |c| < A, = A, > A) against scipy's
    2-D dblquad of the strip integral (no exact inner integral: independent of both the table and the
    reference above)."""
    for A, c, u1, u2 in ((3.0, 0.4, -0.2, 0.35), (2.0, -2.0, 0.0, 0.3), (1.5, 0.1, -0.9, 0.0),
                         (4.0, 5.0, -0.5, 0.5), (0.7, 0.69, 0.01, 0.2)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            ref = integrate.dblquad(lambda xi, v, A=A, c=c: math.sqrt(max(A * A - xi * xi, 0.0))
                                    / math.hypot(xi + c, v), u1, u2, -A, A, epsabs=1e-13, epsrel=1e-11)[0]
        assert strip_integral(A, c, u1, u2, 5, *GAUSS) == pytest.approx(ref, rel=REL, abs=ABS)


def test_strip_integral_symmetry_and_additivity():
    """Even in c, mirror-symmetric in v, additive over adjacent strips (the table's differences of one
    function telescope), zero for an empty strip and for A <= 0; NaN in, NaN out."""
    rng = np.random.default_rng(3)
    for _ in range(500):
        A = rng.uniform(0.1, 10.0)
        c = rng.uniform(-2.5, 2.5) * A
        u1, um, u2 = np.sort(rng.uniform(-3.0, 3.0, 3)) * A
        I = strip_integral(A, c, u1, u2, 5, *GAUSS)
        assert I > 0.0
        assert strip_integral(A, -c, u1, u2, 5, *GAUSS) == pytest.approx(I, rel=1e-12)
        assert strip_integral(A, c, -u2, -u1, 5, *GAUSS) == pytest.approx(I, rel=1e-12)
        split = strip_integral(A, c, u1, um, 5, *GAUSS) + strip_integral(A, c, um, u2, 5, *GAUSS)
        assert split == pytest.approx(I, rel=2 * REL, abs=2 * ABS)
    assert abs(strip_integral(2.0, 0.3, 0.4, 0.4, 5, *GAUSS)) <= 1e-14   # an empty strip: 0 to rounding
    assert strip_integral(0.0, 0.3, -1.0, 1.0, 5, *GAUSS) == 0.0
    assert strip_integral(-1.0, 0.3, -1.0, 1.0, 5, *GAUSS) == 0.0
    assert math.isnan(strip_integral(2.0, math.nan, -1.0, 1.0, 5, *GAUSS))
    assert math.isnan(strip_integral(2.0, 0.1, math.nan, 1.0, 5, *GAUSS))


def test_table_builder_is_converged():
    """The table's builder (``H_quadrature``, 64 nodes per side) against the adaptive reference of the
    one-sided strip H(c, u) = I(A = 1, c, 0, u) at grid nodes of both sheets, near the corner, at u = 0."""
    for c, u in ((0.0, 1.0), (0.5, 1e-3), (0.999, 1e-4), (1.0, 0.01), (1.001, 1e-3), (2.0, 2.0), (0.3, 2.0),
                 (0.0, 1e-6), (1.0 - 0.25 ** 2, 0.5 ** 2), (1.0 + (3 / 64) ** 2, (5 / 64) ** 2), (0.7, 0.0)):
        assert float(ST.H_quadrature(np.array(c), np.array(u))) == pytest.approx(reference(1.0, c, 0.0, u),
                                                                               rel=1e-10, abs=1e-14)
    assert ST.TABLE.shape == (2, ST.N_P + 1, int(math.ceil(ST.N_Q * math.sqrt(ST.U_MAX))) + 1)
    assert np.all(ST.TABLE[:, :, 0] == 0.0)   # H(c, 0) = 0: exact at the nodes u = 0


def test_table_builder_rejects_bad_input():
    for c, u in ((-0.1, 1.0), (0.5, -1.0), (math.nan, 1.0), (0.5, math.inf)):
        with pytest.raises(MkpyawError, match="H_quadrature"):
            ST.H_quadrature(np.array(c), np.array(u))


def test_kernel_I_sums_strip_integrals():
    """kernel_I (the numpy oracle's entry) is the sum of strip_integral over the strips at each target."""
    rng = np.random.default_rng(8)
    lo = np.sort(rng.uniform(-5.0, 5.0, 12))
    hi = np.append(lo[1:], 5.5)
    a = rng.uniform(0.5, 6.0, 12)
    xd = rng.uniform(-0.3, 0.3, 12)
    ty, txd = rng.uniform(-5.0, 5.0, 6), rng.uniform(-0.3, 0.3, 6)
    got = kernel_I(lo, hi, a, xd, ty, txd)
    for i in range(6):
        want = sum(reference(a[j], xd[j] - txd[i], lo[j] - ty[i], hi[j] - ty[i]) for j in range(12))
        assert got[i] == pytest.approx(want, rel=REL)


def _pair_mix(rng, n):
    """n strips in ascending eta (mm) with every kind of pair for targets among them: table pairs, far pairs by
    eta and by x, strips wider than 2 A (a far part), the table's corner (|c| = A with a strip end at the
    target) and strips of half-length 0."""
    edges = np.cumsum(rng.uniform(0.05, 1.5, n + 1)) - 20.0
    lo, hi = edges[:-1].copy(), edges[1:].copy()
    a = rng.uniform(0.05, 6.0, n)
    a[::7] = 0.0
    a[3::11] = 0.2 * (hi - lo)[3::11]              # wide strips: a part beyond 2 A
    xd = rng.uniform(-4.0, 4.0, n)
    k = [n // 4, n // 2, 3 * n // 4]
    a[k] = 1.0
    ty = np.concatenate([rng.uniform(lo[0], hi[-1], 9), hi[k]])
    txd = np.concatenate([rng.uniform(-4.0, 4.0, 9), xd[k] + a[k]])   # the corner: |c| = A, a strip end at the target
    return lo, hi, a, xd, ty, txd


@pytest.mark.parametrize("n", [16, 63, 64, 80])
def test_strip_sums_is_the_sum_of_strip_integrals(n):
    # kernel.strip_sums (mkp_core's sums: the table pairs in one vectorised loop, the rest one by one, the
    # latter's indices in one integer's bits for the first 63 strips) against the plain sum of strip_integral
    # over the same strips and targets, with weights (the coupled rule's displacement) and without; the pair
    # values are strip_integral's, only the order of the additions differs
    from mkpyaw_ros.models.kernel import strip_sums

    rng = np.random.default_rng(n)
    lo, hi, a, xd, ty, txd = _pair_mix(rng, n)
    w = rng.uniform(0.0, 2.0, n)
    w[::5] = 0.0
    S4 = np.ascontiguousarray(np.array([lo, hi, a, xd]))
    S5 = np.ascontiguousarray(np.array([lo, hi, a, xd, w]))
    kinds = set()
    for S, wt in ((S4, np.ones(n)), (S5, w)):
        for j0, j1 in ((0, n), (3, n - 2)):
            T = np.zeros((3, ty.size))
            T[0], T[1] = ty, txd
            strip_sums(S, j0, j1, T, 1, ty.size)
            assert T[2, 0] == 0.0          # only the targets t0 <= i < t1 are written
            for i in range(1, ty.size):
                terms = []
                for j in range(j0, j1):
                    A, c, u1, u2 = a[j], xd[j] - txd[i], lo[j] - ty[i], hi[j] - ty[i]
                    terms.append(wt[j] * strip_integral(A, c, u1, u2, 5, *GAUSS))
                    if A > 0:
                        cs, v1, v2 = abs(c) / A, u1 / A, u2 / A
                        inside = cs < ST.C_MAX and v1 < ST.U_MAX and v2 > -ST.U_MAX
                        kinds.add("corner" if inside and ST.in_corner(cs, v1, v2) else
                                  "far part" if inside and (v2 > ST.U_MAX or v1 < -ST.U_MAX) else
                                  "table" if inside else "far")
                assert T[2, i] == pytest.approx(sum(terms), rel=1e-13, abs=1e-13 * sum(map(abs, terms)))
    assert kinds == {"table", "far", "far part", "corner"}
