"""MKP-YAW (published) / MKP-YAW-3D / MKP / KP / Hertz on S1002 / 60E1 1:40 against KVM (0.2 mm grid),
and the tests that decide the spec's [ASSUMED] points (docs/model-notes.md).  Tolerances are the measured errors
rounded up (see the comments); approach 0.08 mm, rigid contact (spec E set-up).
"""
import numpy as np
import pytest

from mkpyaw_ros import contact
from mkpyaw_ros import metrics
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.kvm.solve import solve as kvm_solve
from mkpyaw_ros.geometry.mainaxis import MainAxis
from mkpyaw_ros.models import mkp, mkp_solver, mkp_yaw, mkp_yaw_3d, reference
from mkpyaw_ros.models.wheel import fill_from_geometry, prepared_axis
from mkpyaw_ros.profiles.core import load_rail, load_wheel
from mkpyaw_ros.results import ContactStatus

DELTA = 0.08


@pytest.fixture(scope="module")
def cg():
    w, r = load_wheel("S1002"), load_rail("60E1")
    return ContactGeometry(w, w, r, r)


_KVM = {}


def case(cg, Y, psi):
    g = cg.wheel(cg.rigid_contact(Y, psi), "right")
    key = (Y, psi)
    if key not in _KVM:
        # the per-surface KVM: the fast models' decisions below were measured against it (and compare its
        # grid in O's plane); against CONTACT's rule, KVM's default, the full sweeps measure them
        # (docs/model-notes.md, "Accuracy sweeps")
        _KVM[key] = contact.solve_wheel(g, "kvm", approach_mm=DELTA, plane_rule="surface")
    return g, _KVM[key]


# measured 18:30 UTC (published mkp-yaw vs KVM, %): eN / ep / eA / OR_C / OR_V; mkp-yaw-3d within 0.3 points
# (before its residual-level rule, decision 11; with it see below)
#  (-3, .02): -0.23 / -0.8 / -1.6 / 98.1 / 98.0      (3, .02): +0.22 / -1.8 / -1.0 / 98.6 / 98.2
#  (0, .05):  -2.18 / -2.1 / -5.4 / 94.5 / 94.5      (2, 0):   -2.06 / -4.3 / -13.1 / 91.3 / 93.5
#  (-2, .04): -0.37 / -0.9 / -2.1 / 97.6 / 97.7      (4, .05): -0.01 / -1.3 / -0.5 / 97.7 / 97.6
@pytest.mark.parametrize("model", ["mkp-yaw", "mkp-yaw-3d"])
@pytest.mark.parametrize("Y,psi", [(-3.0, 0.02), (3.0, 0.02), (0.0, 0.05), (2.0, 0.0), (-2.0, 0.04), (4.0, 0.05)])
def test_mkp_yaw_within_tolerance_of_kvm(cg, Y, psi, model):
    g, k = case(cg, Y, psi)
    r = contact.solve_wheel(g, model, approach_mm=DELTA)
    assert r.status == ContactStatus.OK
    c = metrics.compare_results(r, k.kvm)
    assert abs(c.force_error) < 0.03
    # mkp-yaw-3d at (0, .05) and (2, 0): the residual-level rule (decision 11) acts: e_N +0.67 / -1.97 %, p_max
    # -5.7 / -4.4 % (2026-12-24)
    assert abs(c.pmax_error) < (0.06 if model == "mkp-yaw-3d" else 0.05)
    assert abs(c.area_error) < 0.16
    assert c.overlap_patch > 0.90 and c.overlap_pressure > 0.92
    if psi != 0.0:   # the yaw shift of the main axis helps whenever yaw != 0
        m = metrics.compare_results(contact.solve_wheel(g, "mkp", approach_mm=DELTA), k.kvm)
        assert c.overlap_patch >= m.overlap_patch and c.overlap_pressure >= m.overlap_pressure
    # contact point, angle and rolling radius are filled from the geometry
    p = r.patches[0]
    assert np.isfinite(p.rolling_radius_mm) and 400 < p.rolling_radius_mm < 500
    assert abs(p.contact_angle_rad - g.theta_c_rad) < 0.05


def test_zero_yaw_mkp_yaw_equals_mkp_on_profiles(cg):
    g = cg.wheel(cg.rigid_contact(1.5, 0.0), "right")
    assert np.all(g.main_axis.xd_mm == 0.0)
    a = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA)
    b = contact.solve_wheel(g, "mkp", approach_mm=DELTA)
    assert a.normal_force_N == b.normal_force_N and a.max_pressure_MPa == b.max_pressure_MPa


def test_yaw_sign_symmetry_on_profiles(cg):
    # spec E: p(x, y, Y, -psi) = p(-x, y, Y, psi)
    gp = cg.wheel(cg.rigid_contact(2.5, 0.03), "right")
    gn = cg.wheel(cg.rigid_contact(2.5, -0.03), "right")
    rp = contact.solve_wheel(gp, "mkp-yaw", approach_mm=DELTA)
    rn = contact.solve_wheel(gn, "mkp-yaw", approach_mm=DELTA)
    assert rp.normal_force_N == pytest.approx(rn.normal_force_N, rel=1e-6)
    x = np.linspace(-8, 8, 81)
    y = np.linspace(-6, 6, 61)
    np.testing.assert_allclose(rp.pressure_grid(x, y), rn.pressure_grid(-x, y), atol=1e-3 * rp.max_pressure_MPa)


def test_decision_coupled_kernel_for_double_contact(cg):
    # [ASSUMED] A.8: Eq. (35) couples the patches.  Two-patch case (Y = 5.25, psi = 0.03):
    # coupled +1.4 %, uncoupled +21 % force error against KVM (which solves both patches in one problem).
    g, k = case(cg, 5.25, 0.03)
    rc = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA)
    ru = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, coupled=False)
    # (published model, R_w / cos(theta_c): +1.41 / +21.2 %; with R from the 3-D gap +1.58 / +21.5 %, 18:30 UTC)
    assert len(rc.patches) == 2 and len(k.patches) == 2
    ec = metrics.relative_error(rc.normal_force_N, k.normal_force_N)
    eu = metrics.relative_error(ru.normal_force_N, k.normal_force_N)
    assert abs(ec) < 0.03 and eu > 0.15


def test_decision_kp_local_approach(cg):
    # [ASSUMED] B.1: local delta_i for secondary KP patches is closer to KVM (+28 % vs +34 %)
    g, k = case(cg, 5.25, 0.03)
    el = metrics.relative_error(contact.solve_wheel(g, "kp", approach_mm=DELTA).normal_force_N, k.normal_force_N)
    eg = metrics.relative_error(contact.solve_wheel(g, "kp", approach_mm=DELTA, local_approach=False).normal_force_N,
                                k.normal_force_N)
    assert abs(el) < abs(eg)


@pytest.mark.parametrize("Y,psi", [(3.0, 0.02), (4.0, 0.05), (5.0, 0.0)])
def test_decision_xd_mode_and_radius_on_the_tread(cg, Y, psi):
    # [ASSUMED] A.5: x_d geometric (kept) vs scaled; R from the 3-D gap (kept) vs R_w / cos(theta_c)
    # ("normal") vs R_w ("rolling").  On the tread all of them agree with KVM within <= 1.2 points of
    # force error and <= 0.3 points of overlap.
    g, k = case(cg, Y, psi)
    base = metrics.compare_results(contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, radius="gap3d"), k.kvm)
    for opts in ({"radius": "normal"}, {"radius": "rolling"}, {"xd_mode": "scaled"}):
        alt = metrics.compare_results(contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, **opts), k.kvm)
        assert abs(abs(alt.force_error) - abs(base.force_error)) < 0.015
        assert abs(alt.overlap_patch - base.overlap_patch) < 0.005


@pytest.mark.parametrize("Y,psi", [(5.7, 0.05), (5.8, 0.045)])
def test_decision_radius_from_3d_gap_on_yawed_flange(cg, Y, psi):
    # On the yawed flange the fixed-y section crosses the steep profile: the x-radius of the 3-D gap is
    # about half of R_w / cos(theta_c) (619 vs 1220 mm at Y = 5.7, psi = 0.05).  Measured force errors
    # against KVM: gap3d -2.5 / -1.9 %, R_w/cos +25 / +24 %, R_w -11 / -14 % (geometry of 08:45; with the
    # geometry of 08:55: +2.5 / +2.7, +32 / +29, -7 / -9 %).
    g, k = case(cg, Y, psi)
    assert g.status == ContactStatus.FLANGE_CONTACT
    e = {rad: metrics.relative_error(contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, radius=rad).normal_force_N,
                                     k.normal_force_N) for rad in ("gap3d", "normal", "rolling")}
    assert abs(e["gap3d"]) < 0.04
    assert e["normal"] > 0.15 and e["rolling"] < -0.04


def test_decision_compressed_state_clip():
    # [ASSUMED] A.6: a flat-bottomed transverse gap with steep walls (W/L > 1, gamma > 1) stretches the
    # virtual patch past the walls where f > delta.  With the clip the patch stays inside {f < delta}
    # and is closer to KVM in force and area (measured: force -0.2 % vs -4.2 %, area +7.8 % vs +9.7 %).
    A = 1.0 / 860.0
    def f_of(y):
        return np.where(np.abs(y) < 7.0, 1e-4 * y * y, 1e-4 * 49 + 0.5 * (np.abs(y) - 7.0))
    y = np.arange(-15, 15 + 1e-9, 0.05)
    ax = MainAxis(y, 0 * y, f_of(y), np.full_like(y, 430.0))
    dx = 0.2
    xg = np.arange(-10, 10 + 1e-9, dx)
    yg = np.arange(-12, 12 + 1e-9, dx)
    X, Yg = np.meshgrid(xg, yg, indexing="ij")
    k = kvm_solve(A * X * X + f_of(Yg), dx, dx, approach_mm=DELTA, x0_mm=xg[0], y0_mm=yg[0])
    on = mkp_yaw.solve_axis(ax, DELTA)
    off = mkp_yaw.solve_axis(ax, DELTA, compressed_clip=False)
    assert reference.build_patches(ax, DELTA)[0].gamma > 1.0
    assert on.area_mm2 < off.area_mm2
    con, coff = metrics.compare_results(on, k), metrics.compare_results(off, k)
    assert abs(con.force_error) < 0.01 < abs(coff.force_error)
    assert abs(con.area_error) < abs(coff.area_error)
    assert con.overlap_patch >= coff.overlap_patch


def test_decision_secondary_coupled_recovers_missed_patches(cg):
    # Y = 5.2, psi = 0: KVM has a second patch at a local gap minimum of 0.041 mm, just above eps*delta.
    # The paper's rule (f < eps*delta, spec D.3) misses it: -21 % force, OR_C 55 %.  secondary="local"
    # (level f_o + eps (delta - f_o) per basin): +5.1 %; the opt-in "coupled" (the basin's approach
    # reduced by the primary patch's displacement there): +3.1 % (docs/model-notes.md).  The published
    # "mkp-yaw" keeps the paper's rule; the variant "mkp-yaw-3d" has the coupled one.
    g, k = case(cg, 5.2, 0.0)
    paper = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, secondary="paper")
    local = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, secondary="local")
    dflt = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, secondary="coupled")
    assert paper.normal_force_N == contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA).normal_force_N
    assert dflt.normal_force_N == mkp_yaw_3d.solve_wheel(g, DELTA, radius="normal").normal_force_N
    assert len(paper.patches) == 1 and len(local.patches) == 2 == len(dflt.patches) == len(k.patches)
    cp, cl, cd = (metrics.compare_results(r, k.kvm) for r in (paper, local, dflt))
    assert cp.force_error < -0.15 and abs(cd.force_error) < abs(cl.force_error) < 0.07 and abs(cd.force_error) < 0.04
    assert cd.overlap_patch > 0.85 > 0.6 > cp.overlap_patch
    # single-basin cases are exactly the paper's rule
    g3, _ = case(cg, 3.0, 0.02)
    assert contact.solve_wheel(g3, "mkp-yaw", approach_mm=DELTA, secondary="paper").normal_force_N == \
        contact.solve_wheel(g3, "mkp-yaw", approach_mm=DELTA).normal_force_N


def test_decision_secondary_coupled_on_hollow_tread():
    # hollow-worn tread (0.72 mm) at Y = 1, psi = 0.025: a W-shaped gap, KVM has two patches.  Measured:
    # paper -16.6 %, local +2.3 %, coupled +0.9 %.
    w, r = load_wheel("S1002-hollow-0.72"), load_rail("60E1")
    cgh = ContactGeometry(w, w, r, r)
    g = cgh.wheel(cgh.rigid_contact(1.0, 0.025), "right")
    # the two patches lie 22 mm apart (separate planes in the per-patch KVM): the one-plane model is
    # compared with KVM in the same one plane
    k = contact.solve_wheel(g, "kvm", approach_mm=DELTA, per_patch_planes=False)
    e = {s: metrics.compare_results(contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA, secondary=s, radius="gap3d"),
                                    k.kvm).force_error for s in ("paper", "local", "coupled")}
    assert e["paper"] < -0.12 and abs(e["coupled"]) < 0.02 and abs(e["coupled"]) < abs(e["local"])


def test_basins_split_at_the_separating_maximum():
    from mkpyaw_ros.models.basins import basins_below
    f = np.array([0.09, 0.05, 0.0, 0.02, 0.03, 0.01, 0.0404, 0.0405, 0.06, 0.09, 0.02, 0.09])
    b = basins_below(f, 0.08, 1e-3).tolist()
    # [1..8]: minima at 2 and 5 (barrier 0.03 >> prominence) -> split at 4; minima 5 and 6? 6 is no minimum
    assert b == [[1, 4, 2], [4, 9, 5], [10, 11, 10]]
    # a barrier below the prominence merges the minima (deeper one kept)
    assert basins_below(np.array([0.0, 0.0005, 0.0002, 0.09]), 0.08, 1e-3).tolist() == [[0, 3, 0]]
    assert basins_below(np.array([0.09, 0.1]), 0.08, 1e-3).shape == (0, 3)
    # secondary="coupled" also merges across a barrier below eps*delta (0.04 here): the 0.03 barrier
    # between the minima at 2 and 5 no longer separates them
    assert basins_below(f, 0.08, 1e-3, 0.04).tolist() == [[1, 9, 2], [10, 11, 10]]
    # ... only while the minima lie closer than merge_span grid points (here 3 apart: split at 2 and below)
    assert basins_below(f, 0.08, 1e-3, 0.04, 4.0).tolist() == [[1, 9, 2], [10, 11, 10]]
    assert basins_below(f, 0.08, 1e-3, 0.04, 3.0).tolist() == b


def test_decision_coupled_rule_splits_distant_minima_below_eps_delta():
    # hollow-worn tread (0.33 mm) at Y = 4.95, psi = 0: gap minima at y = 0 and ~7 mm (f = 0.034 mm) with a
    # 5 um barrier, both below eps*delta = 0.04 mm.  Merged (coupled_merge_mm = inf, the rule until 18:40
    # UTC) the paper's one patch misses most of the second lobe: -14.6 %, OR_C 76 %; split (minima > 5 mm
    # apart, the default): -1.1 %, OR_C 92 % (KVM: one connected patch over both lobes).  Full sweeps
    # (docs/model-notes.md, decision 10): mean |e_N| lower on all four profiles, OR_C share lower on Car7216.
    w, r = load_wheel("S1002-hollow-0.33"), load_rail("60E1")
    c = ContactGeometry(w, w, r, r)
    g = c.wheel(c.rigid_contact(4.95, 0.0), "right")
    k = contact.solve_wheel(g, "kvm", approach_mm=DELTA, plane_rule="surface")
    split = metrics.compare_results(contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA), k.kvm)
    # merged = one basin, where the residual-level rule (decision 11, later) would act: switched off, as measured
    merged = metrics.compare_results(contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, residual_level=False,
                                                         coupled_merge_mm=float("inf")), k.kvm)
    assert abs(split.force_error) < 0.03 and merged.force_error < -0.10
    assert split.overlap_patch > 0.88 > 0.8 > merged.overlap_patch


@pytest.mark.parametrize("model", ["mkp-yaw", "mkp-yaw-3d", "mkp", "kp", "hertz"])
def test_bad_poses_give_status_not_crash(cg, model):
    from mkpyaw_ros.geometry.track import WheelsetPose
    g = cg.wheel(WheelsetPose(float("nan"), 0.0, 0.0, 0.0), "right")
    r = contact.solve_wheel(g, model, approach_mm=DELTA)
    assert r.status == ContactStatus.INVALID_INPUT and r.normal_force_N == 0.0
    g = cg.wheel(cg.rigid_contact(0.0, 0.0), "right")
    assert contact.solve_wheel(g, model, approach_mm=0.0).status == ContactStatus.NO_CONTACT
    assert contact.solve_wheel(g, model, approach_mm=float("nan")).status == ContactStatus.INVALID_INPUT
    r = contact.solve_wheel(g, model, wheel_load_N=float("inf"))
    assert r.status == ContactStatus.INVALID_INPUT


def test_left_wheel_mirrors_right_wheel(cg):
    # same profiles on both sides: the left wheel at (Y, psi) is the mirror image of the right wheel at (-Y, -psi)
    gl = cg.wheel(cg.rigid_contact(2.0, 0.03), "left")
    gr = cg.wheel(cg.rigid_contact(-2.0, -0.03), "right")
    rl = contact.solve_wheel(gl, "mkp-yaw", approach_mm=DELTA)
    rr = contact.solve_wheel(gr, "mkp-yaw", approach_mm=DELTA)
    assert rl.normal_force_N == pytest.approx(rr.normal_force_N, rel=1e-6)
    assert rl.max_pressure_MPa == pytest.approx(rr.max_pressure_MPa, rel=1e-6)
    assert rl.patches[0].contact_angle_rad == pytest.approx(-rr.patches[0].contact_angle_rad, abs=1e-9)
    assert rl.patches[0].contact_point_track_mm[1] == pytest.approx(-rr.patches[0].contact_point_track_mm[1], abs=1e-6)


@pytest.mark.parametrize("Y,psi,side", [(3.0, 0.02, "right"), (-2.0, -0.04, "left"), (5.25, 0.03, "right"),
                                        (5.7, 0.05, "right"), (1.2, 0.0, "left")])
def test_hot_path_equals_general_path(cg, Y, psi, side):
    # the one-call wheel path (mkp_wheel.mkp_wheel) against prepared_axis + solve_axis + fill_from_geometry,
    # for each named model with its own R(y) and secondary rule (and the published one with the other R)
    g = cg.wheel(cg.rigid_contact(Y, psi), side)
    for mod, radius in ((mkp_yaw, None), (mkp_yaw, "gap3d"), (mkp, None), (mkp_yaw_3d, None)):
        radius = mod.MODEL.radius if radius is None else radius
        a = mod.solve_wheel(g, DELTA, radius=radius)
        ax = prepared_axis(g, g.main_axis, DELTA, radius)
        b = fill_from_geometry(mkp_solver.solve_axis(mod.MODEL, ax, DELTA), g)
        assert a.status == b.status and len(a.patches) == len(b.patches) >= 1
        assert a.normal_force_N == pytest.approx(b.normal_force_N, rel=1e-10)
        for pa, pb in zip(a.patches, b.patches, strict=True):
            for f in ("max_pressure_MPa", "area_mm2", "y_left_mm", "y_right_mm", "half_length_max_mm",
                      "rolling_radius_mm", "contact_angle_rad"):
                assert getattr(pa, f) == pytest.approx(getattr(pb, f), rel=1e-10, abs=1e-12)
            np.testing.assert_allclose(pa.contact_point_track_mm, pb.contact_point_track_mm, atol=1e-9)
            np.testing.assert_allclose(pa.x_left_mm, pb.x_left_mm, atol=1e-12)
            assert pa.on_flange == pb.on_flange
        x = np.linspace(-8, 8, 33)
        y = np.linspace(-8, 8, 41)
        np.testing.assert_allclose(a.pressure_grid(x, y), b.pressure_grid(x, y), atol=1e-9 * b.max_pressure_MPa)


@pytest.mark.parametrize("side", ["right", "left"])
def test_geometry_scalar_queries_match_the_array_methods(cg, side):
    g = cg.wheel(cg.rigid_contact(2.5, 0.03), side)
    for x, y in ((0.3, 0.0), (-1.2, 2.37), (0.0, -4.01)):
        trk, rw, ang = g.point_properties(x, y)
        np.testing.assert_allclose(trk, [float(v) for v in g.plane_to_track(x, y)], atol=1e-12)
        assert rw == pytest.approx(float(g.rolling_radius_at(y)), rel=1e-12)
        assert ang == pytest.approx(float(g.contact_angle_at(y)), rel=1e-9, abs=1e-12)
    assert np.isnan(g.point_properties(0.0, 1e4)[1])
    xs, ys, h = np.array([0.1, -0.4]), np.array([0.0, 1.5]), 1.5
    c = g.gap_x_curvature(xs, ys, h)
    for i in range(2):
        z = g.gap3d(np.array([xs[i] - h, xs[i], xs[i] + h]), ys[i:i + 1])[:, 0]
        assert c[i] == pytest.approx((z[0] - 2 * z[1] + z[2]) / h**2, rel=1e-9)
    with pytest.raises(ValueError):
        g.gap_x_curvature(np.array([np.nan]), np.array([0.0]))


def test_variant_solves_each_region_in_its_own_plane(cg):
    # the issue-9 example, S1002 Y = 5.5 mm, psi = 0.05: flange (theta 1.22 rad) and tread (0.12 rad) regions.
    # Measured 19:00 UTC against the per-patch KVM with weighted planes (210.9 kN): mkp-yaw-3d -1.9 % (the
    # tread region as two patches of the coupled rule where KVM has one; each region with its own contact
    # angle); the published one-plane mkp-yaw -54 % (the tread patch in the flange plane).
    g, k = case(cg, 5.5, 0.05)
    assert len(g.regions(DELTA)) == 2 and len(k.patches) == 2
    v = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA)
    assert len(v.regions) == 2 and abs(metrics.relative_error(v.normal_force_N, k.normal_force_N)) < 0.04
    angles = sorted(p.contact_angle_rad for p in v.patches)
    assert angles[0] < 0.2 and angles[-1] > 1.1
    pub = contact.solve_wheel(g, "mkp-yaw", approach_mm=DELTA)
    assert metrics.relative_error(pub.normal_force_N, k.normal_force_N) < -0.4
    # one region: the variant is the one-plane model with its own defaults (per-region path = direct call)
    g1, _ = case(cg, 3.0, 0.02)
    assert contact.solve_wheel(g1, "mkp-yaw-3d", approach_mm=DELTA).normal_force_N == \
        mkp_yaw_3d.solve_wheel(g1, DELTA).normal_force_N


@pytest.mark.parametrize("wheel,Y,psi", [("S1002", 5.75, 0.04), ("S1002-hollow-0.33", 5.6, 0.045)])
def test_variant_keeps_each_region_inside_its_limits(wheel, Y, psi):
    # O's region (tread, combined with a tread point) and a flange region in its own plane: O's main axis
    # reaches the flange basin, which the flange region solves.  Restricted to the region's
    # lateral_limits_mm the variant has KVM's patch count; before (18:25 UTC sweep) it solved the flange
    # basin twice: +11.8 / +23.0 %.  Measured after: +2.7 / +2.9 %.
    w, r = load_wheel(wheel), load_rail("60E1")
    c = ContactGeometry(w, w, r, r)
    g = c.wheel(c.rigid_contact(Y, psi), "right")
    k = contact.solve_wheel(g, "kvm", approach_mm=DELTA, plane_rule="surface")
    v = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA)
    assert len(v.patches) == len(k.patches) and len(v.regions) == len(k.regions) == 2
    assert abs(metrics.relative_error(v.normal_force_N, k.normal_force_N)) < 0.04
    lim = g.regions(DELTA)[0].lateral_limits_mm
    assert all(lim[0] <= p.y_left_mm and p.y_right_mm <= lim[1] for p in v.regions[0].patches)


def test_variant_prescribed_load_on_two_regions(cg):
    # 80 kN on the two-region pose S1002 Y = 5.5 mm, psi = 0.05: the sum of the regions' vertical components
    # meets the load; the track-frame force (vector sum of the patches along their own normals) against the
    # per-patch KVM, measured 19:10 UTC: approach 0.0615 / 0.0612 mm, lateral -40.9 / -39.3 kN (+4.0 %).
    g, _ = case(cg, 5.5, 0.05)
    v = contact.solve_wheel(g, "mkp-yaw-3d", wheel_load_N=80e3)
    k = contact.solve_wheel(g, "kvm", wheel_load_N=80e3, plane_rule="surface")
    assert len(v.regions) == 2 and contact.vertical_load_N(v) == pytest.approx(80e3, rel=2e-4)
    assert v.approach_mm == pytest.approx(k.approach_mm, rel=0.02)
    assert v.force_track_N[1] == pytest.approx(k.force_track_N[1], rel=0.06)
