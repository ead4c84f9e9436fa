"""CONTACT's patch rule (geometry.patch_rule, kvm.subpatch, kvm.wheelrail.solve_patch; docs/kvm.md,
"CONTACT's patch rule"): the exact gap along a turned normal, the reduced interaction of sub-patches,
the thresholds D_COMB, D_SEP and D_TURN (box distance for combining, chord for turning), the reference
angles against CONTACT's own.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mkpyaw_ros import contact
from mkpyaw_ros.geometry import patch_rule
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, WheelsetSetup
from mkpyaw_ros.hertz import hertz
from mkpyaw_ros.kvm import solve
from mkpyaw_ros.kvm.subpatch import interaction_matrix
from mkpyaw_ros.kvm.wheelrail import solve_patch
from mkpyaw_ros.models.wheel import ModelOptionError


@pytest.fixture(scope="module")
def mbench():
    w, r = "S1002_MBench_v3_wheel", "UIC60_MBench_v3_rail_canted1in40"
    return ContactGeometry(w, w, r, r, TrackSetup(gauge_mm=1435.0, gauge_depth_mm=14.0),
                           WheelsetSetup(nominal_radius_mm=460.0, back_to_back_mm=1360.0))


def pose(cg, Y, yaw, below_mm=0.08, side="right"):
    return cg.wheel(WheelsetPose(Y, cg.touch_vertical_mm(side, Y, yaw) + below_mm, 0.0, yaw), side)


def test_gap_along_a_turned_normal_is_exact(mbench):
    # P2R Y = 6.435: root (0.47 rad) and flank (1.22 rad) zones 4.6 mm apart, one patch at 0.495 rad.
    # Independent check: the wheel surface height from the vertical 3-D gap of O's plane (geometry.gap),
    # the rail from its table, both intersected with the line P + t N by bracketing (scipy brentq).
    g = pose(mbench, 6.43518, 0.02)
    (pl,) = patch_rule.contact_patches(g)
    assert pl.theta_c_rad - g.theta_c_rad > 0.04          # the plane is not O's
    xo, yo, _, dzo = g.origin
    th = g.theta_c_rad
    g.gap3d(np.zeros(1), np.zeros(1))
    rail = g._tables.rail
    ys = rail.y0_start_mm + rail.step_mm * np.arange(rail.z_mm.size)

    def zr(y):
        return float(np.interp(y, ys, rail.z_mm))

    def wheel_z(x0, y0):
        v = g.gap3d(np.array([x0 - xo]), np.array([(y0 - yo) / math.cos(th)]))[0, 0]
        return zr(y0) - dzo - (v + g._gap0) / math.cos(th)

    tp = pl.theta_c_rad
    ny, nz = -math.sin(tp), -math.cos(tp)
    xs, ss = np.array([-3.0, 0.0, 11.0]), np.array([-7.5, -5.0, 0.0, 2.0])
    h = pl.gap_mm(xs, ss)
    worst_cos = 0.0
    for i, x in enumerate(xs):
        for j, s in enumerate(ss):
            X0, Y0, Z0 = (float(v) for v in pl.plane_to_track(x, s))
            t_r = brentq(lambda t, Y0=Y0, Z0=Z0: zr(Y0 + t * ny) - (Z0 + t * nz), -6.0, 1.0)
            t_w = brentq(lambda t, X0=X0, Y0=Y0, Z0=Z0: wheel_z(X0, Y0 + t * ny) - (Z0 + t * nz), -6.0, 1.0)
            assert h[i, j] == pytest.approx(t_w - t_r, abs=2e-6), (x, s)
            # the rescaled vertical gap (right only for a tangent plane)
            worst_cos = max(worst_cos, abs((zr(Y0) - wheel_z(X0, Y0)) * math.cos(tp) - h[i, j]))
    # measured: 0.55 mm on the flank side (its surface 0.72 rad from the plane), against gaps of 0.03-0.2 mm
    assert worst_cos > 0.1


def test_subpatch_interaction_factor_interpolates_between_separate_and_joint():
    # two Hertzian bumps in one plane, 3 mm between their zones: factor 1 = one elastic body, 0 = independent
    A, B, d, step = 1 / 920, 1 / 300, 0.08, 0.2
    x = step * np.arange(-45, 46)
    y = step * np.arange(-40, 80)
    b = hertz(A, B, approach_mm=d).semi_axis_yp_mm
    y2 = 2 * b + 3.0
    X, Y = np.meshgrid(x, y, indexing="ij")
    z = np.minimum(A * X ** 2 + B * Y ** 2, A * X ** 2 + B * (Y - y2) ** 2)
    kw = dict(dx_mm=step, dy_mm=step, approach_mm=d, x0_mm=float(x[0]), y0_mm=float(y[0]))
    joint = solve(z, **kw)
    single = hertz(A, B, approach_mm=d).force_N
    sep = solve(z, subpatch_y_mm=[y2 / 2], subpatch_factor=[0.0], **kw)
    one = solve(z, subpatch_y_mm=[y2 / 2], subpatch_factor=[1.0], **kw)
    half = solve(z, subpatch_y_mm=[y2 / 2], subpatch_factor=[0.5], **kw)
    assert one.force_N == pytest.approx(joint.force_N, rel=1e-6)
    assert sep.force_N == pytest.approx(2 * single, rel=4e-3)          # each bump its own Hertz solution
    assert joint.force_N < half.force_N < sep.force_N
    assert np.all(half.deformed_gap_mm()[~half.contact] >= -1e-7)       # complementarity with the factor
    assert np.max(np.abs(half.deformed_gap_mm()[half.contact])) < 1e-6
    assert interaction_matrix([0.3, 0.7]).tolist() == [[1, 0.3, 0], [0.3, 1, 0.7], [0, 0.7, 1]]


def _total(planes):
    """Sum of the normal forces and of the vertical components of one wheel's CONTACT patches (N)."""
    rs = [solve_patch(pl) for pl in planes]
    n = sum(r.normal_force_N for r in rs)
    v = sum(r.normal_force_N * math.cos(pl.theta_c_rad) for r, pl in zip(rs, planes))
    return n, v


def test_thresholds_blend_except_at_d_sep_across_an_x_gap(mbench):
    # P2R Y = 6.44518: root (0.47 rad) and flank (1.22 rad) zones whose x ranges do not overlap (yaw 0.02:
    # the flank zone leads), so their boxes are farther apart (5.9 mm) than their lateral chord (4.21 mm).
    # Combination counts the boxes' distance, turning the chord (CONTACT: cpatch_distance,
    # turn_cpatch_refangle).  Moving D_COMB across the box distance or D_TURN across the chord changes the
    # forces by the solver's tolerance (the sub-patch factor is 1 at D_COMB, the turn 0 at D_TURN).  At
    # D_SEP the combined patch (factor -> 0, the combined angle) meets separate patches that are NOT turned
    # (their chord is below D_SEP): CONTACT's rule jumps there, measured +4.8 % normal, +15.7 % vertical.
    g = pose(mbench, 6.44518, 0.02)
    zones = patch_rule._zones(g, g.approach_mm)
    assert len(zones) == 2
    chord = patch_rule._distance(zones[0], zones[1])
    box = patch_rule._box_distance(patch_rule._box(zones[0]), patch_rule._box(zones[1]))
    assert 4.0 < chord < 4.4 and 5.7 < box < 6.1
    e = 1e-3
    cases = {"D_COMB": [dict(d_comb_mm=box + s) for s in (e, -e)],
             "D_TURN": [dict(d_comb_mm=1.0, d_sep_mm=2.0, d_turn_mm=chord + s) for s in (e, -e)],
             "D_SEP": [dict(d_comb_mm=1.0, d_sep_mm=box + s, d_turn_mm=12.0) for s in (e, -e)]}
    for name, (a, b) in cases.items():
        pa, pb = patch_rule.contact_patches(g, **a), patch_rule.contact_patches(g, **b)
        (na, va), (nb, vb) = _total(pa), _total(pb)
        if name == "D_SEP":
            assert (len(pa), len(pb)) == (1, 2)      # combined just below D_SEP, separate just beyond
            assert [p.theta_c_rad for p in pb] == pytest.approx([z.angle for z in zones], abs=1e-12)   # unturned
            assert na / nb - 1 == pytest.approx(0.048, abs=0.01)
            assert va / vb - 1 == pytest.approx(0.157, abs=0.02)
        else:
            assert nb == pytest.approx(na, rel=2e-3), name
            assert vb == pytest.approx(va, rel=2e-3), name
    with pytest.raises(ValueError, match="D_COMB <= D_SEP <= D_TURN"):
        patch_rule.contact_patches(g, d_comb_mm=9.0)


def test_box_distance_counts_the_x_gap_and_every_pair_combines():
    # cpatch_distance: gaps of the x and y intervals, z at the facing y edges; 0 for overlapping intervals
    b = patch_rule._box_distance
    assert b((0, 1, 0, 1, 0, 0), (4, 5, 4, 5, 3, 3)) == pytest.approx(math.sqrt(9 + 9 + 9))
    assert b((0, 10, 0, 1, 0, 0), (4, 5, 4, 5, 3, 3)) == pytest.approx(math.sqrt(9 + 9))   # x overlap
    assert b((0, 1, 0, 10, 0, 0), (4, 5, 4, 5, 3, 3)) == pytest.approx(3.0)               # y overlap: no z

    def zone(y0, y1, x0, x1, angle):
        return patch_rule._Zone(y_sta=y0, z_sta=0.0, y_end=y1, z_end=0.0, x_sta=x0, x_end=x1, totgap=1.0,
                                x_w=(x0 + x1) / 2, y_w=(y0 + y1) / 2, angle=angle, pen_max=0.05)

    # zones sorted field side first; the outer two are 3 mm apart in y and overlap in x, the middle one is
    # 1 mm from each laterally but 20 mm away along x: CONTACT combines the non-neighbours, not the middle
    zs = [zone(10, 12, 0, 5, 0.1), zone(8, 9, 25, 30, 0.5), zone(5, 7, 0, 5, 0.3)]
    out = patch_rule._combine(zs, 4.0, 8.0)
    assert len(out) == 2
    assert (out[0].y_sta, out[0].y_end) == (5, 12) and out[0].angle == pytest.approx(0.2)
    assert out[0].boxes == []                       # 3 mm <= D_COMB: one body
    # between D_COMB and D_SEP: sub-patches, each pair's factor from its boxes' distance
    zs = [zone(10, 12, 0, 5, 0.1), zone(4, 5, 0, 5, 0.3)]
    (one,) = patch_rule._combine(zs, 4.0, 8.0)
    assert len(one.boxes) == 2


class _FlatPlane:
    """A plane whose lateral coordinate is the track y (only what ``_subpatches`` reads)."""

    @staticmethod
    def track_to_plane_y(y_mm, z_mm):
        return y_mm


def test_subpatches_split_laterally_with_a_factor_for_every_pair():
    def zone_with(boxes):
        return patch_rule._Zone(y_sta=0, z_sta=0, y_end=0, z_end=0, x_sta=0, x_end=0, totgap=1.0, x_w=0, y_w=0,
                                angle=0.0, pen_max=0.05, boxes=boxes)

    # three parts 5 and 6 mm apart laterally (x ranges overlap): boundaries halfway, neighbours'
    # factors ((8 - d) / 4)^0.8, the outer pair 12 mm apart does not interact
    boxes = [(0, 5, 13, 14, 0, 0), (0, 5, 0, 1, 0, 0), (0, 5, 6, 7, 0, 0)]
    ys, F = patch_rule._subpatches(_FlatPlane(), zone_with(boxes), 4.0, 8.0, 1.0)
    assert ys == pytest.approx([3.5, 10.0])
    f12, f23 = (3 / 4) ** 0.8, (2 / 4) ** 0.8
    assert np.array(F) == pytest.approx(np.array([[1, f12, 0], [f12, 1, f23], [0, f23, 1]]))
    assert interaction_matrix(F).tolist() == F
    # x-separated parts whose lateral ranges overlap cannot be split by columns: one part, one body
    assert patch_rule._subpatches(_FlatPlane(), zone_with([(0, 1, 0, 2, 0, 0), (7, 9, 1, 3, 0, 0)]),
                                  4.0, 8.0, 1.0) == ([], [])
    # a sub-patch matrix must be symmetric with unit diagonal and factors in [0, 1]
    for bad in ([[1, 0.5], [0.4, 1]], [[0.9, 0.5], [0.5, 1]], [[1, 1.5], [1.5, 1]], [[1, np.nan], [np.nan, 1]],
                [np.nan], [-0.1], [[1, 0.5, 0.2], [0.5, 1, 0.3]], [[[1.0]]], 0.5):
        with pytest.raises(ValueError):
            interaction_matrix(bad)
    assert interaction_matrix([]).tolist() == [[1.0]]                  # no boundary: one body
    # the solver refuses factors that do not fit its boundaries, with the reason
    z = np.full((8, 8), 0.01)
    z[3:5, 3:5] = -0.01
    for ys, fs in (([0.5], []), ([0.5], [[1, 0.5, 0], [0.5, 1, 0], [0, 0, 1]]), ([], [0.5])):
        with pytest.raises(ValueError, match="sub-patch boundaries need"):
            solve(z, dx_mm=0.2, dy_mm=0.2, approach_mm=0.0, subpatch_y_mm=ys, subpatch_factor=fs)


def test_lateral_sweep_through_the_two_point_transition_is_continuous(mbench):
    # Y 6.40 ... 6.50 mm, step 0.005, yaw 0.02, 0.08 mm below first touch: the flank zone appears (6.41),
    # root and flank are combined from 6.43 to 6.455 (their boxes within D_SEP) and separate again to 6.475,
    # and the root zone vanishes (6.48).  The force moves by tens of kN over the transition, without an
    # isolated jump (the switches at D_SEP included): the largest change per 0.005 mm step is measured
    # 8.8 kN (6.455-6.460, after the 54.6 kN peak; CONTACT falls 15.7 kN per 0.01 mm there), no step
    # exceeds 0.64 of the bound below.
    ys = np.arange(6.40, 6.5001, 0.005)
    n = np.array([contact.solve_wheel(pose(mbench, Y, 0.02), "kvm").normal_force_N for Y in ys])
    steps = np.abs(np.diff(n))
    assert n.max() > 45_000.0 and n[-1] < 12_500.0
    assert steps.max() < 10_000.0
    # no isolated jump: every step is within 3 x the mean of its neighbours' steps + 1 kN
    nb = np.convolve(np.r_[steps[0], steps, steps[-1]], [0.5, 0.0, 0.5], mode="valid")
    assert np.all(steps <= 3.0 * nb + 1_000.0)


def test_reference_angles_and_points_are_contacts(mbench):
    # CONTACT's reference angle of a Hertz-like tread patch is the squared-penetration weighted surface
    # inclination, not the angle at the minimum: Y = 0, yaw 0: 0.0352 rad (CONTACT 0.0352) where the
    # locus minimum has 0.0243 rad.  The reference point lies on the rail surface.
    g = pose(mbench, 0.0, 0.0)
    (pl,) = patch_rule.contact_patches(g)
    assert pl.theta_c_rad == pytest.approx(0.0352, abs=5e-4)
    assert abs(g.theta_c_rad - 0.0243) < 1e-3
    assert pl.subpatch_y_mm == [] and pl.weight > 0.0
    assert pl.gap_mm(np.zeros(1), np.zeros(1))[0, 0] < 0.0     # the pose penetrates at the reference point
    assert patch_rule.contact_patches(g, 0.0) == []            # no approach: no patch
    # the left wheel mirrors the right
    gl = pose(mbench, -6.44518, -0.02, side="left")
    gr = pose(mbench, 6.44518, 0.02)
    (pr_,), (pl_,) = patch_rule.contact_patches(gr), patch_rule.contact_patches(gl)
    assert pl_.theta_c_rad == pytest.approx(-pr_.theta_c_rad, abs=1e-12)
    assert pl_.origin == pytest.approx((pr_.origin[0], -pr_.origin[1], pr_.origin[2]), abs=1e-9)
    assert pl_.subpatch_y_mm == pytest.approx([-s for s in pr_.subpatch_y_mm], abs=1e-9)


def test_plane_rule_option(mbench):
    g = pose(mbench, 6.43518, 0.02)
    c = contact.solve_wheel(g, "kvm")
    s = contact.solve_wheel(g, "kvm", plane_rule="surface")
    assert len(c.patches) == 1 and len(s.patches) == 2       # combined (boxes 7.08 mm apart) vs each surface's plane
    f = ((8 - 7.08) / 4) ** 0.8
    F = np.array(c.regions[0].region_geometry.subpatch_factor)
    assert F == pytest.approx(np.array([[1.0, f], [f, 1.0]]), abs=5e-3)
    with pytest.raises(ModelOptionError, match="plane_rule must be one of"):
        contact.solve_wheel(g, "kvm", plane_rule="wrong")
    with pytest.raises(ModelOptionError, match="KVM's"):
        contact.solve_wheel(g, "mkp-yaw-3d", plane_rule="contact")
