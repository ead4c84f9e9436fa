"""Two-point contact: every contact region in its own plane (issue 9; docs/kvm.md, "Two-point contact").

Analytic part: two Hertzian bodies at different inclinations, each a quadratic gap in its own plane, both
moving with one rigid wheelset motion.  Real part: S1002 / UIC60 (the Manchester benchmark's files) against
the independent CONTACT solutions of /work/shared/reference (README there), with tolerances measured on
those rows (the figures are in docs/kvm.md; the held-out set is of the same kind).
"""
import csv
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from mkpyaw_ros import contact
from mkpyaw_ros.geometry.contact_geometry import (COMBINE_GAP_ERROR, COMBINE_MM, SEPARATE_MM, SIMILAR_GAP_ERROR,
                                                  ContactGeometry, region_approach_mm)
from mkpyaw_ros.geometry.regions import plane_gap_error
from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, WheelsetSetup
from mkpyaw_ros.hertz import hertz
from mkpyaw_ros.kvm.wheelrail import solve_wheel as kvm_one_plane
from mkpyaw_ros.profiles import load_rail, load_wheel
from mkpyaw_ros.results import ContactStatus, track_normal


@dataclass
class Point:
    y_plane_mm: float = 0.0
    on_flange: bool = False
    separation_mm: float = 0.0


@dataclass
class PlaneBody:
    """One Hertzian body in its own contact plane: gap A x^2 + B y^2 (mm), inclination theta_c_rad, plane
    origin at track (0, y0_mm, z0_mm); ``approach_mm`` its own normal approach at the pose."""

    A: float
    B: float
    theta_c_rad: float
    approach_mm: float
    y0_mm: float = 750.0
    z0_mm: float = 0.0
    status: ContactStatus = ContactStatus.OK
    message: str = ""
    main_axis: object = None
    lateral_limits_mm: object = None
    contact_points: list = field(default_factory=lambda: [Point()])

    def gap3d(self, x_mm, y_mm):
        X, Y = np.meshgrid(np.asarray(x_mm, float), np.asarray(y_mm, float), indexing="ij")
        return self.A * X ** 2 + self.B * Y ** 2

    def plane_to_track(self, x_mm, y_mm):
        x, y = np.broadcast_arrays(np.asarray(x_mm, float), np.asarray(y_mm, float))
        return x, self.y0_mm + y * math.cos(self.theta_c_rad), self.z0_mm - y * math.sin(self.theta_c_rad)

    def rolling_radius_at(self, y_mm):
        return np.full(np.shape(y_mm), 460.0)

    def regions(self, approach_mm=None, **_):
        return [self]


@dataclass
class TwoBodies:
    """A wheel with two separate regions (the first one holds O)."""

    first: PlaneBody
    second: PlaneBody
    status: ContactStatus = ContactStatus.OK
    message: str = ""

    @property
    def approach_mm(self):
        return self.first.approach_mm

    @property
    def theta_c_rad(self):
        return self.first.theta_c_rad

    def regions(self, approach_mm=None, **_):
        return [self.first, self.second]


TREAD = dict(A=1 / 920, B=1 / 300, theta_c_rad=0.05, approach_mm=0.08)
FLANGE = dict(A=1 / 920, B=1 / 40, theta_c_rad=1.2, approach_mm=0.05, y0_mm=716.0, z0_mm=10.0)


def by_angle(res):
    return sorted(res.patches, key=lambda p: p.contact_angle_rad)


# The synthetic bodies have no locus: they run the per-plane machinery under plane_rule="surface" (every
# region in its own plane); CONTACT's rule on profiles is tested below and in test_kvm_contact_rule.py.

def test_each_patch_is_the_hertz_solution_of_its_own_plane():
    w = TwoBodies(PlaneBody(**TREAD), PlaneBody(**FLANGE))
    # penetration mode: each region's approach from the pose
    res = contact.solve_wheel(w, "kvm", plane_rule="surface")
    assert res.status == ContactStatus.OK and len(res.patches) == 2
    for p, body in zip(by_angle(res), (w.first, w.second)):
        H = hertz(body.A, body.B, approach_mm=body.approach_mm)
        assert p.normal_force_N == pytest.approx(H.force_N, rel=3e-3)
        assert p.max_pressure_MPa == pytest.approx(H.p0_MPa, rel=5e-3)
        assert p.area_mm2 == pytest.approx(H.area_mm2, rel=3e-2)
        # the force acts along the plane's own normal; the contact point is in that plane
        assert p.contact_angle_rad == pytest.approx(body.theta_c_rad)
        assert p.normal_track == pytest.approx(track_normal(body.theta_c_rad))
        assert p.contact_point_track_mm[1] == pytest.approx(body.y0_mm, abs=0.3)
    assert res.normal_force_N == pytest.approx(sum(p.normal_force_N for p in res.patches), rel=1e-12)


def test_wheel_force_is_the_vector_sum_and_the_vertical_load_its_z():
    w = TwoBodies(PlaneBody(**TREAD), PlaneBody(**FLANGE))
    res = contact.solve_wheel(w, "kvm", plane_rule="surface")
    fx, fy, fz = res.force_track_N
    want = [sum(p.normal_force_N * track_normal(p.contact_angle_rad)[i] for p in res.patches) for i in range(3)]
    assert (fx, fy, fz) == pytest.approx(tuple(want), rel=1e-12)
    # the rail pushes the right wheel up (z down: fz < 0) and the flange pushes it toward the track centre
    assert fz < 0.0 and fy < 0.0 and fx == 0.0
    fl = max(res.patches, key=lambda p: p.contact_angle_rad)
    assert fy == pytest.approx(sum(-p.normal_force_N * math.sin(p.contact_angle_rad) for p in res.patches))
    assert abs(fl.force_track_N[1]) > abs(fl.force_track_N[2])      # a 1.2 rad flange: mostly lateral
    assert contact.vertical_load_N(res) == pytest.approx(-fz, rel=1e-12)


def test_prescribed_approach_of_O_moves_every_region_by_one_rigid_motion():
    w = TwoBodies(PlaneBody(**TREAD), PlaneBody(**FLANGE))
    d = 0.1
    res = contact.solve_wheel(w, "kvm", approach_mm=d, plane_rule="surface")
    d2 = FLANGE["approach_mm"] + (d - TREAD["approach_mm"]) * math.cos(1.2) / math.cos(0.05)
    assert region_approach_mm(w, w.second, d) == pytest.approx(d2, rel=1e-14)
    tread, flange = by_angle(res)
    assert tread.normal_force_N == pytest.approx(hertz(TREAD["A"], TREAD["B"], approach_mm=d).force_N, rel=3e-3)
    assert flange.normal_force_N == pytest.approx(hertz(FLANGE["A"], FLANGE["B"], approach_mm=d2).force_N, rel=3e-3)
    # a second region that does not reach its rail at this motion contributes nothing
    w_off = TwoBodies(PlaneBody(**TREAD), PlaneBody(**dict(FLANGE, approach_mm=-0.03)))
    off = contact.solve_wheel(w_off, "kvm", approach_mm=d, plane_rule="surface")
    assert len(off.patches) == 1 and off.normal_force_N == pytest.approx(tread.normal_force_N, rel=1e-9)


def test_prescribed_load_with_two_patches_meets_the_load_with_the_vertical_sum():
    w = TwoBodies(PlaneBody(**TREAD), PlaneBody(**FLANGE))
    Q = 80_000.0
    res = contact.solve_wheel(w, "kvm", wheel_load_N=Q, plane_rule="surface")
    assert res.status == ContactStatus.OK and len(res.patches) == 2
    assert contact.vertical_load_N(res) == pytest.approx(Q, rel=1e-4)
    assert -res.force_track_N[2] == pytest.approx(Q, rel=1e-4)
    # the scalar sum of the normal forces is larger than the load (the flange's normal is tilted)
    assert res.normal_force_N > 1.05 * Q
    d = res.approach_mm
    tread, flange = by_angle(res)
    assert tread.normal_force_N == pytest.approx(hertz(TREAD["A"], TREAD["B"], approach_mm=d).force_N, rel=3e-3)
    d2 = region_approach_mm(w, w.second, d)
    assert flange.normal_force_N == pytest.approx(hertz(FLANGE["A"], FLANGE["B"], approach_mm=d2).force_N, rel=3e-3)


def test_moving_a_separate_region_changes_nothing_in_the_other():
    alone = contact.solve_wheel(PlaneBody(**TREAD), "kvm", plane_rule="surface")
    got = []
    for y0 in (700.0, 716.0, 730.0):
        w = TwoBodies(PlaneBody(**TREAD), PlaneBody(**dict(FLANGE, y0_mm=y0)))
        tread = by_angle(contact.solve_wheel(w, "kvm", plane_rule="surface"))[0]
        got.append(tread.normal_force_N)
    assert got == pytest.approx([alone.normal_force_N] * 3, rel=1e-9)   # to the solver's tolerance


def test_regions_close_together_interact_elastically_so_similar_planes_are_combined():
    # Decision (docs/geometry.md, "Contact regions"): two bodies of ONE plane, solved together (half-space
    # interaction) and separately, at edge gaps of the interpenetration zones of 2 and 8 mm: the
    # interaction lowers the force by 16-23 % (measured), i.e. it is not negligible anywhere in
    # CONTACT's 4-8 mm band.  Hence regions closer than SEPARATE_MM that one plane serves (planar gap
    # changed by < SIMILAR_GAP_ERROR) are one region; regions with very different planes (flange root +
    # flank: gap error 1.7) cannot share a plane and are separate, as in CONTACT beyond 8 mm.
    from test_kvm_wheelrail import FakeGeometry, FakePoint   # one plane, two bumps

    A, B, B2, d = 1 / 920, 1 / 600, 1 / 200, 0.08
    b1 = hertz(A, B, approach_mm=d).semi_axis_yp_mm
    b2 = hertz(A, B2, approach_mm=d).semi_axis_yp_mm
    s1 = kvm_one_plane(FakeGeometry(), d).normal_force_N
    s2 = kvm_one_plane(FakeGeometry(B=B2), d).normal_force_N
    ratios = []
    for gap in (2.0, 8.0):
        y2 = -(b1 + b2 + gap)
        joint = kvm_one_plane(FakeGeometry(y2=y2, B2=B2, contact_points=[FakePoint(0.0), FakePoint(y2)]), d)
        assert len(joint.patches) == 2
        ratios.append(joint.normal_force_N / (s1 + s2))
    assert 0.74 < ratios[0] < 0.80 and 0.81 < ratios[1] < 0.87 and ratios[0] < ratios[1]
    assert COMBINE_MM == 4.0 and SEPARATE_MM == 8.0 and SIMILAR_GAP_ERROR == 0.005 and COMBINE_GAP_ERROR == 0.05


# ------------------------------------------------------------------------------------------------------
# real profiles against CONTACT (independent Kalker solver, each patch in its own plane)

# CONTACT rev. 2707, frictionless, 0.2 mm elements, G = 82 GPa, nu = 0.28 (set-up: test/data/README.md)
REF = Path(__file__).parent / "data" / "contact_frictionless_right_wheel.csv"


@pytest.fixture(scope="module")
def mbench():
    w, r = "S1002_MBench_v3_wheel", "UIC60_MBench_v3_rail_canted1in40"
    return ContactGeometry(w, w, r, r, TrackSetup(gauge_mm=1435.0, gauge_depth_mm=14.0),
                           WheelsetSetup(nominal_radius_mm=460.0, back_to_back_mm=1360.0))


@pytest.fixture(scope="module")
def reference():
    rows = list(csv.DictReader(REF.open()))
    cases = {}
    for r in rows:
        cases.setdefault((r["set"], float(r["y_ws_mm"]), float(r["yaw_rad"])), []).append(r)
    return cases


def solve_case(cg, Y, yaw, placement):
    """The README's placements: 0.08 mm below first touch (position prescribed) or 80 kN vertical."""
    touch = cg.touch_vertical_mm("right", Y, yaw)
    if placement.startswith("vertical"):
        return contact.solve_wheel(cg.wheel(WheelsetPose(Y, touch, 0.0, yaw), "right"), "kvm", wheel_load_N=80_000.0)
    return contact.solve_wheel(cg.wheel(WheelsetPose(Y, touch + 0.08, 0.0, yaw), "right"), "kvm")


def test_single_patch_rows_agree_with_contact(mbench, reference):
    # measured on P1_right (15 rows, the MBench files interpolated as index.json says, CONTACT's rule): force
    # -0.31 ... +0.03 %, p_max -0.93 ... +0.07 %, area -0.57 ... +0.05 % (with the point-data smoothing of 2 mm:
    # force -0.38 ... +0.73 %, p_max -2.6 ... +0.14 %; with the plane at the locus minimum, the former default:
    # force |e| <= 0.92 %); CONTACT's reported reference angles are reproduced to 0.0016 rad (Y = 0: 0.0352,
    # where the minimum has 0.0243 rad).
    # Asserted: issue 9's targets
    for (st, Y, yaw), refs in reference.items():
        if st != "P1_right":
            continue
        res = solve_case(mbench, Y, yaw, refs[0]["placement"])
        (ref,) = refs
        assert len(res.patches) == 1, (Y, yaw)
        assert res.normal_force_N == pytest.approx(float(ref["normal_force_N"]), rel=0.02), (Y, yaw)
        assert res.area_mm2 == pytest.approx(float(ref["area_mm2"]), rel=0.05), (Y, yaw)
        assert res.max_pressure_MPa == pytest.approx(float(ref["max_pressure_MPa"]), rel=0.05), (Y, yaw)
        assert abs(res.patches[0].contact_angle_rad) == pytest.approx(abs(float(ref["contact_angle_rad"])), abs=0.002)


def test_two_point_transition_at_yaw_002_has_contacts_shape(mbench, reference):
    # P2R_right (yaw 0.02, 0.08 mm below first touch): the flank zone appears at 6.41 mm and the root zone
    # vanishes at 6.48.  With yaw the flank zone leads the root's along x; CONTACT combines zones by the
    # distance of their boxes, x included (cpatch_distance): 8.6 mm at 6.425 (separate), 7.1 / 5.9 / 7.6 mm
    # at 6.435-6.455 (one patch with sub-patches), 9.6 / 12.4 mm at 6.465-6.475 (separate); the lateral chord
    # (4.2-7.6 mm) is below D_SEP on every row, so no separate patch is turned.  Every row has CONTACT's
    # patches (docs/kvm.md, "CONTACT's patch rule").  Compared (README: the shape, not rows): where the
    # total falls through the level halfway between the transition's peak and the flank-alone plateau, to
    # the reference's own step; the total on every row (measured -1.6 ... -0.05 %); every separate patch
    # with the per-patch targets (force -3.0 ... +0.5 %, the -3.0 % on a 1.9 kN root patch; p_max
    # -1.1 ... +0.4 %; area -2.9 ... +0.4 %, angles within 0.0003 rad); the combined patches (angle within
    # 0.0034 rad, force -0.26 ... -0.07 %, area 0.0 ... +2.6 %, p_max -9.5, -0.4, -1.7 %: at 6.435 CONTACT's
    # flank column lies outside its sub-patch box, docs/kvm.md).  Profiles: the MBench files interpolated
    # (index.json "fit", as CONTACT's own MBench input, SMOOTH 0).
    rows = sorted((Y, refs) for (st, Y, _), refs in reference.items() if st == "P2R_right")
    ys = [Y for Y, _ in rows]
    ours = {Y: solve_case(mbench, Y, 0.02, refs[0]["placement"]) for Y, refs in rows}
    n_ref = [sum(float(r["normal_force_N"]) for r in refs) for _, refs in rows]
    n_ours = [ours[Y].normal_force_N for Y in ys]

    def fall(n):
        level = 0.5 * (max(n) + n[-1])
        i = next(i for i in range(int(np.argmax(n)), len(n)) if n[i] < level)
        return ys[i - 1] + (ys[i] - ys[i - 1]) * (n[i - 1] - level) / (n[i - 1] - n[i])

    assert fall(n_ref) == pytest.approx(6.4589, abs=1e-4)
    assert fall(n_ours) == pytest.approx(fall(n_ref), abs=min(np.diff(ys)))
    for (Y, refs), nr in zip(rows, n_ref):
        res = ours[Y]
        assert res.normal_force_N == pytest.approx(nr, rel=0.02), Y
        assert len(res.patches) == len(refs), Y
        mine = sorted(res.patches, key=lambda p: abs(p.contact_angle_rad))
        for p, r in zip(mine, sorted(refs, key=lambda r: abs(float(r["contact_angle_rad"])))):
            combined = len(refs) == 1 and abs(float(r["contact_angle_rad"])) < 1.0
            assert abs(p.contact_angle_rad) == pytest.approx(abs(float(r["contact_angle_rad"])),
                                                             abs=0.005 if combined else 0.001), Y
            assert p.normal_force_N == pytest.approx(float(r["normal_force_N"]), rel=0.03), Y
            assert p.area_mm2 == pytest.approx(float(r["area_mm2"]), rel=0.05), Y
            assert p.max_pressure_MPa == pytest.approx(float(r["max_pressure_MPa"]), rel=0.12 if combined else 0.05), Y


def test_combination_follows_the_distance_and_the_angle(mbench):
    # plane_rule="surface" (geometry.regions, the former default, kept as an option):
    # root (0.44 rad) and flank (1.22 rad) 5.8 mm apart: separate (planes differ); two tread points
    # 0.15 mm apart (0.024 / 0.063 rad): one region in the plane of O
    Y, yaw = 6.42518, 0.02
    g = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, yaw) + 0.08, 0.0, yaw), "right")
    regs = g.regions()
    assert len(regs) == 2
    root, flank = sorted(r.theta_c_rad for r in regs)
    # the angles at the regions' minima (C2 profiles 0.440 / 1.223, polyline 0.446 / 1.217; CONTACT's
    # weighted reference angles 0.462 / 1.222): within the 0.02 rad the CONTACT comparisons allow
    assert root == pytest.approx(0.45, abs=0.02) and flank == pytest.approx(1.22, abs=0.02)
    assert plane_gap_error(root, flank) > 1.5          # far beyond COMBINE_GAP_ERROR: one plane cannot serve both
    assert all(r.lateral_limits_mm is not None for r in regs)
    assert len(g.regions(combine_mm=20.0)) == 2          # however close: one plane cannot serve both
    # each region's patch is the one-plane KVM of that region's geometry alone, in the plane KVM takes
    # (weighted_planes: the root's interpenetration-weighted angle, 0.463 rad, lies 0.023 rad from its
    # minimum's on C2 profiles, so its plane is turned by the ramp's first 0.002 rad; CONTACT: 0.462)
    kregs = g.regions(g.approach_mm, weighted_planes=True)
    assert [r.theta_c_rad for r in kregs] == pytest.approx([r.theta_c_rad for r in regs], abs=0.005)
    res = contact.solve_wheel(g, "kvm", plane_rule="surface")
    assert not hasattr(res, "kvm") and len(res.regions) == 2   # no single grid: compare per region
    assert all(r.kvm.force_N == pytest.approx(r.normal_force_N) for r in res.regions)
    assert [r.region_geometry.theta_c_rad for r in res.regions] == [r.theta_c_rad for r in kregs]
    for r in kregs:
        alone = kvm_one_plane(r, region_approach_mm(g, r, g.approach_mm))
        assert any(p.normal_force_N == pytest.approx(alone.normal_force_N, rel=1e-9) for p in res.patches)
    Y, yaw = 0.0, 0.0
    g0 = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, yaw) + 0.08, 0.0, yaw), "right")
    assert len(g0.contact_points) == 2 and len(g0.regions()) == 1
    one = contact.solve_wheel(g0, "kvm", plane_rule="surface")
    assert one.normal_force_N == pytest.approx(kvm_one_plane(g0, g0.approach_mm).normal_force_N, rel=1e-9)


def test_prescribed_load_rows_agree_with_contact_patch_by_patch(mbench, reference):
    # F2R_right (yaw 0.05, 80 kN vertical): CONTACT combines tread and root into one patch and turns it and
    # the flange patch toward each other (8-12 mm apart: 0.18-1.11 rad where the surfaces are at 0.19-0.31 and
    # 0.53-1.13 rad).  Our rule, read from CONTACT's source, gives the same patches.  Measured on the 8 rows
    # (the MBench files interpolated, index.json "fit", as in CONTACT's own MBench input: SMOOTH 0):
    # total -0.11 ... -0.01 %; reference angles within 0.0015 rad; tread + root patch force +0.02 ... +0.22 %,
    # p_max -1.4 ... +0.1 %, area -0.2 ... +0.4 %; flange patch force -1.2 ... -0.2 %, area -0.9 ... +1.6 %,
    # p_max -2.0 ... -0.8 %.  With the 2 mm point-data smoothing of these design samples the flange's p_max was
    # -5.7 ... -2.6 % (the smoothing rounds the flange's curvature; asserted below).  The vertical SUM meets
    # the load.
    for (st, Y, yaw), refs in sorted(reference.items()):
        if st != "F2R_right":
            continue
        res = solve_case(mbench, Y, yaw, refs[0]["placement"])
        assert res.status in (ContactStatus.OK, ContactStatus.FLANGE_CONTACT)
        assert contact.vertical_load_N(res) == pytest.approx(80_000.0, rel=2e-4), Y
        assert res.normal_force_N == pytest.approx(sum(float(r["normal_force_N"]) for r in refs), rel=0.02), Y
        ours = sorted(res.patches, key=lambda p: abs(p.contact_angle_rad))
        theirs = sorted(refs, key=lambda r: abs(float(r["contact_angle_rad"])))
        assert len(ours) == len(theirs) == 2, Y
        for p, r in zip(ours, theirs):
            assert abs(p.contact_angle_rad) == pytest.approx(abs(float(r["contact_angle_rad"])), abs=0.002), Y
            assert p.normal_force_N == pytest.approx(float(r["normal_force_N"]), rel=0.03), Y
            assert p.area_mm2 == pytest.approx(float(r["area_mm2"]), rel=0.05), Y
            assert p.max_pressure_MPa == pytest.approx(float(r["max_pressure_MPa"]), rel=0.03), Y
    # why the design files are not smoothed: the 2 mm smoothing lowers the flange's p_max by a few %
    (st, Y, yaw), refs = min((k, v) for k, v in reference.items() if k[0] == "F2R_right")
    w = dataclasses.replace(load_wheel("S1002_MBench_v3_wheel"), fit="smooth", smoothing_mm=None)
    r = dataclasses.replace(load_rail("UIC60_MBench_v3_rail_canted1in40"), fit="smooth", smoothing_mm=None)
    smoothed = ContactGeometry(w, w, r, r, mbench.track, mbench.wheelset)
    res = solve_case(smoothed, Y, yaw, refs[0]["placement"])
    flange = max(res.patches, key=lambda p: abs(p.contact_angle_rad))
    ref_flange = max(refs, key=lambda r: abs(float(r["contact_angle_rad"])))
    assert flange.max_pressure_MPa / float(ref_flange["max_pressure_MPa"]) - 1 < -0.04, Y


def test_a_load_inside_a_jump_of_the_vertical_load_says_so(mbench):
    # Y = 5.8 mm, yaw 0.05, 80 kN: between 0.150 and 0.155 mm of approach the vertical load jumps from ~67-76 to
    # ~91-99 kN (CONTACT's rule: the chord of tread and flank zones falls below D_SEP while their boxes stay
    # apart across the x gap, so the turned planes snap back, docs/kvm.md "Continuity").  No approach gives
    # 80 kN: the search must stop at the jump and say so, with the side nearer the load, not run its 60 steps
    # and return the upper side as if it had merely been slow.
    touch = mbench.touch_vertical_mm("right", 5.8, 0.05)
    g = mbench.wheel(WheelsetPose(5.8, touch, 0.0, 0.05), "right")
    res = contact.solve_wheel(g, "kvm", wheel_load_N=80_000.0)
    assert res.status == ContactStatus.NOT_CONVERGED
    assert "jumps from" in res.message and "no approach gives the wheel load 80000 N" in res.message
    assert res.iterations < 60
    delta = float(res.message.split("at approach ")[1].split(" mm")[0])
    below = contact.solve_wheel(g, "kvm", approach_mm=delta - 1e-6)
    above = contact.solve_wheel(g, "kvm", approach_mm=delta + 1e-6)
    v_lo, v_hi = contact.vertical_load_N(below), contact.vertical_load_N(above)
    assert v_lo < 80_000.0 < v_hi and v_hi - v_lo > 0.1 * 80_000.0      # a jump, not a slow convergence
    nearer = v_lo if 80_000.0 - v_lo < v_hi - 80_000.0 else v_hi
    assert contact.vertical_load_N(res) == pytest.approx(nearer, rel=1e-3)
    # one side has the planes turned together, the other the tread patch back in its own plane
    assert min(abs(p.contact_angle_rad) for p in below.patches) > 1.0
    assert min(abs(p.contact_angle_rad) for p in above.patches) < 0.3


def test_regions_survive_pickling_and_one_point_wheels_are_their_own_region(mbench):
    import pickle

    Y, yaw = 6.42518, 0.02
    g = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, yaw) + 0.08, 0.0, yaw), "right")
    h = pickle.loads(pickle.dumps(g))
    assert [r.theta_c_rad for r in h.regions()] == [r.theta_c_rad for r in g.regions()]
    assert [r.lateral_limits_mm for r in h.regions()] == [r.lateral_limits_mm for r in g.regions()]
    with pytest.raises(ValueError, match="without its ContactGeometry"):
        h.regions(approach_mm=1.0)     # deeper than the threshold: needs the ContactGeometry
    one = mbench.wheel(mbench.rigid_contact(3.0, 0.02), "right")
    assert len(one.contact_points) == 1 and one.regions() == [one] and one.point_geometries() == [one]
    assert one.normal_track == pytest.approx(track_normal(one.theta_c_rad))


def test_two_point_left_wheel_mirrors_the_right(mbench):
    Y, yaw = 6.42518, 0.02
    Z = mbench.touch_vertical_mm("right", Y, yaw) + 0.08
    r = contact.solve_wheel(mbench.wheel(WheelsetPose(Y, Z, 0.0, yaw), "right"), "kvm")
    left = contact.solve_wheel(mbench.wheel(WheelsetPose(-Y, Z, 0.0, -yaw), "left"), "kvm")
    assert len(r.patches) == len(left.patches) >= 1
    fr, fl = r.force_track_N, left.force_track_N
    # mirrored to the KVM solver's own tolerance (residual 1e-8, relative): the left wheel's geometry is built
    # from the mirrored profiles, so rounding differs and the iterations end elsewhere within it (measured 2e-9)
    assert fl[0] == 0.0 == fr[0]
    assert fl[1:] == pytest.approx((-fr[1], fr[2]), rel=1e-8)
    for a, b in zip(r.patches, left.patches):
        assert b.normal_force_N == pytest.approx(a.normal_force_N, rel=1e-8)
        assert b.contact_angle_rad == pytest.approx(-a.contact_angle_rad, abs=1e-12)
        xa, ya, za = a.contact_point_track_mm
        assert b.contact_point_track_mm == pytest.approx((xa, -ya, za), abs=1e-9)


def test_fast_model_takes_the_same_regions(mbench):
    # (KVM under plane_rule="surface", the regions the fast models use) the per-region path is model
    # independent: MKP-YAW given the same regions (per_patch_planes=True,
    # what the variant mkp-yaw-3d does by default) has a patch in each of KVM's planes (angles at each
    # model's own pressure centre: 0.434 / 0.442 rad at 6.425), where the one-plane MKP-YAW loses the flank
    # patch at 6.425.  Total against KVM, measured (C2 profiles): 6.425 +1.5 % (lateral +0.2 %), 6.465
    # +4.0 % (lateral +5.1 %); on polyline profiles +1.6 / +2.2 % (lateral +2.0 / +2.8 %).  The difference
    # is the fast model's narrow flank patch (1.22 rad): 12 264 N against KVM's 11 452 N (+7.1 %; polyline
    # +3.7 %; CONTACT 11 608 N) while the root patches agree to 1.1 %; at 6.465 the flank is half the total.
    # Asserted: 3 % where the root dominates, the 5 % goal for the variant at 6.465 (docs/kvm.md).
    for Y, rel_total, rel_lateral in ((6.42518, 0.03, 0.05), (6.46518, 0.05, 0.06)):
        g = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, 0.02) + 0.08, 0.0, 0.02), "right")
        k = contact.solve_wheel(g, "kvm", plane_rule="surface")
        f = contact.solve_wheel(g, "mkp-yaw", per_patch_planes=True)
        assert len(f.patches) == len(k.patches) == 2
        assert sorted(p.contact_angle_rad for p in f.patches) == \
            pytest.approx(sorted(p.contact_angle_rad for p in k.patches), abs=0.01)
        assert f.normal_force_N == pytest.approx(k.normal_force_N, rel=rel_total)
        assert f.force_track_N[1] == pytest.approx(k.force_track_N[1], rel=rel_lateral)
    Y = 6.42518
    g = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, 0.02) + 0.08, 0.0, 0.02), "right")
    one_plane = contact.solve_wheel(g, "mkp-yaw", per_patch_planes=False)
    assert len(one_plane.patches) == 1 and len(g.regions()) == 2


def test_touching_regions_with_different_planes_stay_separate(mbench):
    # Y = 6.4, yaw 0.025, 80 kN: the flange-root (0.43 rad) and flank (1.22 rad) interpenetration zones come
    # within 1.2 mm; one plane would change the root's planar gap by a factor 2.7 (plane_gap_error 1.7):
    # solved in the flank plane the root became a 132 kN patch over 377 mm2 at 676 MPa.  Separate planes:
    assert plane_gap_error(0.428, 1.222) > 1.5 and plane_gap_error(0.125, 0.30) < COMBINE_GAP_ERROR
    Y, yaw = 6.4, 0.025
    g = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, yaw), 0.0, yaw), "right")
    res = contact.solve_wheel(g, "kvm", wheel_load_N=80_000.0, plane_rule="surface")
    assert contact.vertical_load_N(res) == pytest.approx(80_000.0, rel=2e-4)
    angles = sorted({round(abs(p.contact_angle_rad), 2) for p in res.patches})
    assert len(angles) == 2 and angles[0] < 0.5 and angles[1] > 1.2
    assert max(p.area_mm2 for p in res.patches) < 100.0


def test_wide_conformal_zone_is_solved_in_its_weighted_plane(mbench):
    # Y = 6.7, yaw 0.01, 80 kN: one contact point (flank, 1.22 rad) whose interpenetration spreads down the
    # gauge corner.  In the plane at the minimum the planar gap of every point inclined less is too
    # small: 230.6 kN over 378 mm2.  CONTACT's reference angle, the interpenetration-weighted mean
    # inclination (measured ~0.94-1.07 rad here), gives 167 kN over 141 mm2; a Hertz-like zone is not turned.
    from mkpyaw_ros.geometry.regions import TURN_MIN_RAD, weighted_plane

    Y, yaw = 6.7, 0.01
    g = mbench.wheel(WheelsetPose(Y, mbench.touch_vertical_mm("right", Y, yaw), 0.0, yaw), "right")
    res = contact.solve_wheel(g, "kvm", wheel_load_N=80_000.0, plane_rule="surface")
    assert contact.vertical_load_N(res) == pytest.approx(80_000.0, rel=2e-4)
    (p,) = res.patches
    assert 0.85 < p.contact_angle_rad < g.theta_c_rad - 0.1
    assert 120.0 < res.area_mm2 < 200.0 and 140_000.0 < res.normal_force_N < 200_000.0
    assert res.kvm.force_N == pytest.approx(res.normal_force_N)     # one region: its grid is the solution
    one_plane = contact.solve_wheel(g, "kvm", wheel_load_N=80_000.0, per_patch_planes=False)
    assert one_plane.area_mm2 > 1.8 * res.area_mm2
    h = mbench.wheel(WheelsetPose(6.0, mbench.touch_vertical_mm("right", 6.0, 0.0) + 0.08, 0.0, 0.0), "right")
    assert weighted_plane(h, h, h.approach_mm) is h and TURN_MIN_RAD == 0.02


def test_first_touch_is_exact_between_profile_points(mbench):
    # the steep V of dz on the flank (Y = 6.495, yaw 0.02): the parabola through three points of the 0.1 mm
    # wheel grid lay 0.17 um below the true minimum (measured: a 0.01 mm grid moves the touch by 0.17 um); the
    # refined touch equals a 0.01 mm grid's within 20 nm, and KVM placed 2 um below it finds an approach of
    # d n_z (its 3-D gap, the same Hermite surface) within 10 nm
    from mkpyaw_ros.geometry import locus
    Y, yaw = 6.49518, 0.02
    w, r = "S1002_MBench_v3_wheel", "UIC60_MBench_v3_rail_canted1in40"
    fine = ContactGeometry(w, w, r, r, TrackSetup(gauge_mm=1435.0, gauge_depth_mm=14.0),
                           WheelsetSetup(nominal_radius_mm=460.0, back_to_back_mm=1360.0), wheel_step_mm=0.01)
    z = mbench.touch_vertical_mm("right", Y, yaw)
    z_fine = fine.touch_vertical_mm("right", Y, yaw)
    tb = mbench._tables["right"]
    p, rl, wk = tb.prof, tb.rail, tb.work
    z_parabola = locus.min_separation(p[0], p[1], p[2], Y, -tb.R0, 0.0, yaw, rl.y0_start_mm, rl.step_mm, rl.z_mm,
                                      wk[0], wk[1], wk[2], wk[3])
    assert abs(z - z_fine) < 2e-5
    assert abs(z_parabola - z_fine) > 1e-4          # what the refinement corrects
    d = 0.002
    res = contact.solve_wheel(mbench.wheel(WheelsetPose(Y, z + d, 0.0, yaw), "right"), "kvm")
    n_z = abs(res.patches[0].normal_track[2])
    assert abs(res.kvm.approach_mm - d * n_z) < 1e-5


def test_first_touch_refuses_bad_input(mbench):
    # NaN / inf / non-numbers in the pose are refused with a message; a pose with nothing over the rail is +inf
    for bad in ((math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf), ("six", 0.0, 0.0)):
        with pytest.raises(ValueError):
            mbench.touch_vertical_mm("right", *bad)
    with pytest.raises(ValueError, match="side"):
        mbench.touch_vertical_mm("middle", 6.0)
    assert mbench.touch_vertical_mm("right", 1e6) == math.inf

