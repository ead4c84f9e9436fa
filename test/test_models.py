"""MKP-YAW (published), MKP-YAW-3D, MKP, KP and Hertz models on synthetic gaps: analytic (Hertz) and
reference (KVM) checks, the compiled path against the numpy oracle (models.reference), bad input.

Reference values: the seed's verification table as reconstructed in docs/model-notes.md ("Spec A.10
verification"), the KP numbers and the Hertz test vector quoted there.
"""
import math

import numpy as np
import pytest

from mkpyaw_ros import contact
from mkpyaw_ros import metrics
from mkpyaw_ros.hertz import hertz
from mkpyaw_ros.kvm.solve import solve as kvm_solve
from mkpyaw_ros.geometry.mainaxis import MainAxis
from mkpyaw_ros.models import hertz_model
from mkpyaw_ros.models import kp
from mkpyaw_ros.models import mkp
from mkpyaw_ros.models import mkp_yaw
from mkpyaw_ros.models import mkp_yaw_3d
from mkpyaw_ros.models import reference
from mkpyaw_ros.models.wheel import ModelOptionError
from mkpyaw_ros.models.patches import hertz_correction
from mkpyaw_ros.results import ContactStatus

A_X = 1.0 / 860.0          # R_w = 430 mm
DELTA = 0.08
SOLVE_AXIS = {"mkp-yaw": mkp_yaw.solve_axis, "mkp": mkp.solve_axis, "mkp-yaw-3d": mkp_yaw_3d.solve_axis}


def axis(kappa=0.0, B=1.0 / 600.0, half=15.0, dy=0.05):
    y = np.arange(-half, half + 1e-9, dy)
    return MainAxis(y, kappa * y, B * y * y, np.full_like(y, 430.0))


def kvm_skewed(kappa, B, dx=0.2):
    x = np.arange(-10.0, 10.0 + 1e-9, dx)
    y = np.arange(-13.0, 13.0 + 1e-9, dx)
    X, Y = np.meshgrid(x, y, indexing="ij")
    return kvm_solve(A_X * (X - kappa * Y) ** 2 + B * Y * Y, dx, dx, approach_mm=DELTA, x0_mm=x[0], y0_mm=y[0])


@pytest.fixture(scope="module")
def hz():
    return hertz(A_X, 1.0 / 600.0, approach_mm=DELTA)


@pytest.mark.parametrize("model", ["mkp", "mkp-yaw"])
def test_hertzian_gap_reproduces_hertz(model, hz):
    r = SOLVE_AXIS[model](axis(), DELTA)
    assert r.status == ContactStatus.OK and len(r.patches) == 1 and r.model == model
    p = r.patches[0]
    assert r.normal_force_N == pytest.approx(hz.force_N, rel=3e-3)          # 65.294 kN
    assert r.max_pressure_MPa == pytest.approx(hz.p0_MPa, rel=3e-3)        # 1086.9 MPa
    assert p.half_length_max_mm == pytest.approx(hz.semi_axis_xp_mm, rel=3e-3)   # 6.038 mm
    assert 0.5 * (p.y_right_mm - p.y_left_mm) == pytest.approx(hz.semi_axis_yp_mm, rel=3e-3)  # 4.750 mm
    assert r.area_mm2 == pytest.approx(hz.area_mm2, rel=5e-3)
    # Eq. (33)/(34) consistency: the pressure integrates to the force
    x = np.arange(-7, 7, 0.02) + 0.01
    y = np.arange(-6, 6, 0.02) + 0.01
    assert r.pressure_grid(x, y).sum() * 0.02 ** 2 == pytest.approx(r.normal_force_N, rel=3e-3)


def test_intermediate_values_of_spec_a10():
    sp = reference.build_patches(axis(), DELTA)[0]
    L = 2 * math.sqrt(2 * 430 * 0.5 * DELTA)
    W = 2 * math.sqrt(0.5 * DELTA * 600)
    assert (L, W) == (pytest.approx(11.730, abs=2e-3), pytest.approx(9.798, abs=2e-3))
    assert (sp.alpha, sp.gamma) == (pytest.approx(1.0289, abs=3e-4), pytest.approx(0.9719, abs=3e-4))
    al, ga = hertz_correction(L, W)
    assert al * ga == pytest.approx(1.0)            # (A1) with the radicals: area kept
    # W/L > 1 branch (crown 800 of spec A.10): gamma = 1.051
    sp2 = reference.build_patches(axis(B=1.0 / 1600.0), DELTA)[0]
    assert sp2.gamma == pytest.approx(1.051, abs=2e-3)


@pytest.mark.parametrize("kappa,B,N_ref,p_ref", [(0.0, 1 / 600, 65319, 1085.8), (0.5, 1 / 600, 66320, 1098.8),
                                                  (0.3, 1 / 1600, 84890, 862.6)])
def test_spec_a10_table(kappa, B, N_ref, p_ref):
    # the published model against the verification figures (docs/model-notes.md, "Spec A.10 verification")
    r = mkp_yaw.solve_axis(axis(kappa, B), DELTA)
    assert r.normal_force_N == pytest.approx(N_ref, rel=2e-3)
    assert r.max_pressure_MPa == pytest.approx(p_ref, rel=2e-3)
    # one basin and R(y) given on the axis: the variant's coupled rule is the paper's rule exactly
    v = mkp_yaw_3d.solve_axis(axis(kappa, B), DELTA)
    assert (v.normal_force_N, v.max_pressure_MPa, v.area_mm2) == (r.normal_force_N, r.max_pressure_MPa, r.area_mm2)


@pytest.mark.parametrize("kappa,B", [(0.5, 1 / 600), (0.3, 1 / 1600)])
def test_skewed_gap_mkp_yaw_close_to_kvm_mkp_not(kappa, B):
    k = kvm_skewed(kappa, B)
    ry = mkp_yaw.solve_axis(axis(kappa, B), DELTA)
    rm = mkp.solve_axis(axis(kappa, B), DELTA)
    cy = metrics.compare_results(ry, k)
    cm = metrics.compare_results(rm, k)
    # measured: |e_N| 0.15 / 0.2 %, OR_C 94.8 / 97.0 %, OR_V 94.7 / 96.8 % (MKP: 82.7 / 82.9 % overlaps)
    assert abs(cy.force_error) < 0.005
    assert cy.overlap_patch > 0.94 and cy.overlap_pressure > 0.94
    assert cm.overlap_patch < 0.86 and cm.overlap_pressure < 0.86
    assert cy.overlap_patch > cm.overlap_patch + 0.08
    assert abs(cy.pmax_error) < abs(cm.pmax_error)


def test_zero_yaw_equals_mkp():
    a = axis(0.0)
    ry, rm = mkp_yaw.solve_axis(a, DELTA), mkp.solve_axis(a, DELTA)
    assert ry.normal_force_N == rm.normal_force_N and ry.max_pressure_MPa == rm.max_pressure_MPa
    x = np.linspace(-7, 7, 57)
    y = np.linspace(-6, 6, 49)
    np.testing.assert_array_equal(ry.pressure_grid(x, y), rm.pressure_grid(x, y))


def test_yaw_sign_symmetry_synthetic():
    # p(x, y, -psi) = p(-x, y, psi): main axis x_d -> -x_d
    rp = mkp_yaw.solve_axis(axis(0.4), DELTA)
    rn = mkp_yaw.solve_axis(axis(-0.4), DELTA)
    assert rp.normal_force_N == pytest.approx(rn.normal_force_N, rel=1e-12)
    x = np.linspace(-9, 9, 73)
    y = np.linspace(-6, 6, 49)
    np.testing.assert_allclose(rp.pressure_grid(x, y), rn.pressure_grid(-x, y), atol=1e-9)


def test_kp_reference_numbers_and_hertz_model(hz):
    r = kp.solve_axis(axis(), DELTA)
    assert r.normal_force_N == pytest.approx(68440, rel=2e-3)     # spec B.1: +4.8 % vs Hertz
    assert r.max_pressure_MPa == pytest.approx(1033.8, rel=2e-3)
    h = hertz_model.solve_axis(axis(), DELTA)
    assert h.normal_force_N == pytest.approx(hz.force_N, rel=1e-3)   # B from the fitted parabola
    assert h.max_pressure_MPa == pytest.approx(hz.p0_MPa, rel=1e-3)


def test_multi_patch_coupled_and_per_patch_forces():
    y = np.arange(-20, 20 + 1e-9, 0.05)
    f = np.minimum((y + 8) ** 2, (y - 8) ** 2 + 0.01 * 600) / 600   # two minima, second 0.01 mm higher
    a = MainAxis(y, 0.1 * y, f, np.full_like(y, 430.0))
    rc = mkp_yaw.solve_axis(a, DELTA, coupled=True)
    ru = mkp_yaw.solve_axis(a, DELTA, coupled=False)
    assert len(rc.patches) == 2
    assert rc.normal_force_N == pytest.approx(sum(p.normal_force_N for p in rc.patches))
    # the patches load each other through the half-space (Eq. 35): each carries less than alone
    for pc, pu in zip(rc.patches, ru.patches, strict=True):
        assert pc.normal_force_N < pu.normal_force_N
    assert rc.patches[0].normal_force_N > rc.patches[1].normal_force_N


@pytest.mark.parametrize("delta", [0.0, -0.05])
def test_no_contact_for_non_positive_approach(delta):
    for fn in (mkp_yaw.solve_axis, kp.solve_axis, hertz_model.solve_axis):
        r = fn(axis(), delta)
        assert r.status == ContactStatus.NO_CONTACT and r.normal_force_N == 0.0 and not r.patches


def test_nan_inputs():
    for fn in (mkp_yaw.solve_axis, kp.solve_axis, hertz_model.solve_axis):
        assert fn(axis(), float("nan")).status == ContactStatus.INVALID_INPUT
        assert fn(axis(), float("inf")).status == ContactStatus.INVALID_INPUT
    y = np.linspace(-1, 1, 5)
    with pytest.raises(ValueError):
        MainAxis(y, y * 0, np.array([0, 1, np.nan, 1, 0.0]), y * 0 + 430)


def test_one_strip_patch_and_patch_at_profile_end():
    # only one grid point below eps*delta
    y = np.arange(-5, 5 + 1e-9, 0.5)
    a = MainAxis(y, 0 * y, 0.2 * y * y, np.full_like(y, 430.0))
    r = mkp_yaw.solve_axis(a, DELTA)
    assert r.status == ContactStatus.OK and len(r.patches) == 1
    assert np.isfinite(r.normal_force_N) and r.normal_force_N > 0
    assert r.patches[0].y_right_mm - r.patches[0].y_left_mm < 1.0
    # the gap minimum at the end of the main axis: the patch is cut there, with a message
    y = np.arange(0, 10 + 1e-9, 0.05)
    a = MainAxis(y, 0 * y, y * y / 600, np.full_like(y, 430.0))
    for fn in (mkp_yaw.solve_axis, kp.solve_axis, hertz_model.solve_axis):
        r = fn(a, DELTA)
        assert r.status == ContactStatus.OK and np.isfinite(r.normal_force_N) and r.normal_force_N > 0
        assert "end of the main axis" in r.message
        if fn is not hertz_model.solve_axis:     # Hertz is local: its ellipse may stick out (flagged)
            assert r.patches[0].y_left_mm >= 0.0


@pytest.fixture(scope="module")
def tread_geometry():
    from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
    cg = ContactGeometry("S1002", "S1002", "60E1", "60E1")
    return cg.wheel(cg.rigid_contact(2.0, 0.02), "right")


@pytest.mark.parametrize("model", ["mkp-yaw", "mkp-yaw-3d", "mkp", "kp", "hertz"])
def test_prescribed_wheel_load(model, tread_geometry):
    g = tread_geometry
    r = contact.solve_wheel(g, model, wheel_load_N=50_000.0)
    assert r.status == ContactStatus.OK
    assert contact.vertical_load_N(r) == pytest.approx(50_000.0, rel=2e-4)
    r0 = contact.solve_wheel(g, model, approach_mm=r.approach_mm)
    assert r0.normal_force_N == pytest.approx(r.normal_force_N, rel=1e-9)
    assert contact.solve_wheel(g, model, approach_mm=-1.0).status == ContactStatus.NO_CONTACT


@pytest.mark.parametrize("kappa", [0.0, 0.4])
def test_compiled_path_equals_numpy_oracle(kappa):
    # the production (compiled) path against the plain numpy oracle of the same equations
    a = axis(kappa)
    for model in ("mkp", "mkp-yaw"):
        rn = SOLVE_AXIS[model](a, DELTA)
        rp = reference.solve_axis(a, DELTA, model=model)
        assert rn.normal_force_N == pytest.approx(rp.normal_force_N, rel=1e-10)
        assert rn.max_pressure_MPa == pytest.approx(rp.max_pressure_MPa, rel=1e-10)
        assert rn.area_mm2 == pytest.approx(rp.area_mm2, rel=1e-10)
        x = np.linspace(-8, 8, 161)
        y = np.linspace(-6, 6, 241)
        np.testing.assert_allclose(rn.pressure_grid(x, y), rp.pressure_grid(x, y), atol=1e-8)


@pytest.mark.parametrize("opts", [{"n_strips": 12}, {"strip_mm": 0.4}, {"n_targets": 18}])
def test_compiled_p_max_search_equals_oracle_off_the_tabulated_discretisation(opts):
    # the p_max search takes P_k at its sub-samples from a table for 16 equal strips and <= 16 targets
    # (mkp_core._PSUB) and the Legendre recurrence otherwise: both against the oracle's numpy series
    a = axis(0.4)
    rn = mkp_yaw.solve_axis(a, DELTA, **opts)
    rp = reference.solve_axis(a, DELTA, **opts)
    assert rn.max_pressure_MPa == pytest.approx(rp.max_pressure_MPa, rel=1e-10)
    assert rn.area_mm2 == pytest.approx(rp.area_mm2, rel=1e-10)
    assert rn.normal_force_N == pytest.approx(rp.normal_force_N, rel=1e-10)


def test_discretisation_converged_against_fine_reference():
    # defaults (8 Gauss targets, 16 strips, 5+5 theta nodes) vs 0.05 mm strips / 8+8 nodes / every strip:
    # measured <= 0.06 % (force) and <= 0.05 % (p_max) on the spec A.10 gaps, <= 0.46 % on S1002/60E1
    for kappa, B in ((0.0, 1 / 600), (0.5, 1 / 600), (0.3, 1 / 1600)):
        a = axis(kappa, B)
        ref = reference.solve_axis(a, DELTA, n_targets=0, strip_mm=0.05, kernel_order=8, max_strips=2000)
        r = mkp_yaw.solve_axis(a, DELTA)
        assert r.normal_force_N == pytest.approx(ref.normal_force_N, rel=1.5e-3)
        assert r.max_pressure_MPa == pytest.approx(ref.max_pressure_MPa, rel=1.5e-3)


def test_kernel_far_field_rule_against_dblquad():
    # targets outside the strip: the table (strip_table) or, 2 A away, Gauss-Chebyshev-U (kernel.FAR_RULES);
    # per pair <= 2e-5 (test_models_kernel.py), checked here against scipy dblquad of the strip integral
    from scipy.integrate import dblquad
    from mkpyaw_ros.models.kernel import GAUSS, strip_integral
    for A, c, u1, u2 in ((3.0, 0.4, 0.95, 1.6), (2.0, -0.3, 1.7, 2.3), (1.5, 0.1, -4.0, -3.2), (4.0, 2.0, 9.0, 9.5)):
        ref, _ = dblquad(lambda xi, v, A=A, c=c: math.sqrt(max(A * A - xi * xi, 0.0)) / math.hypot(xi + c, v),
                         u1, u2, -A, A, epsabs=1e-12, epsrel=1e-11)
        assert strip_integral(A, c, u1, u2, 5, *GAUSS) == pytest.approx(ref, rel=2e-5)


def test_compiled_path_equals_numpy_oracle_on_two_patches():
    y = np.arange(-20, 20 + 1e-9, 0.05)
    f = np.minimum((y + 8) ** 2, (y - 8) ** 2 + 0.01 * 600) / 600
    a = MainAxis(y, 0.1 * y, f, np.full_like(y, 430.0))
    for coupled in (True, False):
        rn = mkp_yaw.solve_axis(a, DELTA, coupled=coupled)
        rp = reference.solve_axis(a, DELTA, coupled=coupled)
        assert len(rn.patches) == len(rp.patches) == 2
        for pn, pp in zip(rn.patches, rp.patches, strict=True):
            assert pn.normal_force_N == pytest.approx(pp.normal_force_N, rel=1e-10)
            assert pn.max_pressure_MPa == pytest.approx(pp.max_pressure_MPa, rel=1e-10)


@pytest.mark.parametrize("opts", [{"epsilon": 0.0}, {"epsilon": 1.5}, {"strip_mm": -0.1}, {"strip_mm": float("nan")},
                                  {"n_strips": 0}, {"n_targets": 0}, {"xd_mode": "stretched"},
                                  {"secondary": "nearest"}, {"coupled_merge_mm": -1.0}])
def test_bad_options_raise_model_option_error(opts):
    for fn in (mkp_yaw.solve_axis, mkp.solve_axis, mkp_yaw_3d.solve_axis):
        with pytest.raises(ModelOptionError):
            fn(axis(), DELTA, **opts)
    assert issubclass(ModelOptionError, ValueError)


def test_named_models_fix_their_defaults():
    # the published model: R = R_w / cos(theta_c) as delivered, the paper's secondary rule; the variant:
    # R from the 3-D gap, the coupled rule.  The options stay available on both.
    assert (mkp_yaw.MODEL.radius, mkp_yaw.MODEL.secondary) == ("normal", "paper")
    assert (mkp.MODEL.radius, mkp.MODEL.secondary, mkp.MODEL.yaw_axis) == ("normal", "paper", False)
    assert (mkp_yaw_3d.MODEL.radius, mkp_yaw_3d.MODEL.secondary) == ("gap3d", "coupled")
    assert set(contact.MODELS) >= {"mkp-yaw", "mkp-yaw-3d", "mkp", "kp", "hertz", "kvm"}
    # the node reads the option names from the signature of the model module's solve_axis
    import inspect
    names = set(inspect.signature(mkp_yaw_3d.solve_axis).parameters)
    assert {"epsilon", "strip_mm", "secondary", "n_strips"} <= names and "model" not in names
