"""Regions on CONTACT's interpenetration zones for ``mkp-yaw-3d`` (geometry.regions.regions(zone_merge=True),
contact.solve_wheel(zone_regions=); docs/model-notes.md "Accuracy sweeps", docs/geometry.md "Contact regions"):
contact points on one connected interpenetration zone are one region, separate zones keep their own planes,
and the rule only merges.
"""
import pytest

from mkpyaw_ros import contact
from mkpyaw_ros.batch.sweep import SweepSpec, sweep_geometry
from mkpyaw_ros.geometry import patch_rule
from mkpyaw_ros.geometry.regions import regions
from mkpyaw_ros.models.wheel import ModelOptionError

DELTA = 0.08


def _geom(wheel, Y, yaw):
    spec = SweepSpec(wheel, "60E1", "1:40", 1435.0, "right", DELTA, 0.2, ("mkp-yaw-3d",), ())
    cg = sweep_geometry(spec)
    return cg.wheel(cg.rigid_contact(Y, yaw), "right")


def _span(g):
    """Track y range (mm) of a region's main axis (its basins)."""
    a = g._axis_data
    ys = [float(g.plane_to_track(0.0, float(a[0, i]))[1]) for i in (0, -1)]
    return min(ys), max(ys)


def _zone_of(spans, y):
    return [i for i, (lo, hi) in enumerate(spans) if lo <= y <= hi]


def test_points_on_one_zone_are_one_region():
    # Car7216 Y = 5.3, yaw 0.01 (the sweep's worst case, +65.6 % with separate regions): two contact points
    # 0.5 mm apart on the flank, 1.13 and 1.24 rad, ONE connected interpenetration zone.  The per-surface
    # rule keeps them apart (plane gap error 0.29 > 0.05); the zone rule makes one region of both.
    g = _geom("measured_wheel_Car7216", 5.3, 0.01)
    spans = patch_rule.zone_spans(g, DELTA)
    ys = [c.track_mm[1] for c in g.contact_points]
    assert len(ys) == 2 and len(spans) == 1
    assert all(_zone_of(spans, y) == [0] for y in ys)
    assert len(regions(g, DELTA)) == 2
    (merged,) = regions(g, DELTA, zone_merge=True)
    lo, hi = _span(merged)
    assert all(lo <= y <= hi for y in ys)


def test_separate_zones_keep_their_own_planes():
    # S1002 Y = 5.5, yaw 0.05: tread (0.16 rad) and flange (1.2 rad) zones 8.1 mm apart: two zones, two regions
    g = _geom("S1002", 5.5, 0.05)
    assert len(patch_rule.zone_spans(g, DELTA)) == 2
    a, b = regions(g, DELTA), regions(g, DELTA, zone_merge=True)
    assert len(a) == len(b) == 2
    assert sorted(round(r.theta_c_rad, 6) for r in a) == sorted(round(r.theta_c_rad, 6) for r in b)


@pytest.mark.parametrize("wheel,ys,yaws", [
    ("measured_wheel_Car7216", (4.8, 4.9, 5.0, 5.2, 5.3, 5.5, -6.0, -0.5), (0.0, 0.01, 0.035)),
    ("S1002-hollow-0.72", (5.1, 5.6, 5.9), (0.0, 0.03, 0.045)),
])
def test_zone_merge_only_merges(wheel, ys, yaws):
    # contact points that the default rule puts in one region are in one region of the zone rule too (it
    # never splits), and the zone rule never has more regions; some of these poses do merge
    merged = 0
    for Y in ys:
        for yaw in yaws:
            g = _geom(wheel, Y, yaw)
            a, b = regions(g, DELTA), regions(g, DELTA, zone_merge=True)
            assert len(b) <= len(a)
            merged += len(b) < len(a)
            pts = [c.track_mm[1] for c in g.contact_points]
            where_b = [_holder(b, y) for y in pts]
            for r in a:
                lo, hi = _span(r)
                members = {where_b[i] for i, y in enumerate(pts) if lo <= y <= hi}
                assert len(members) <= 1, (Y, yaw)
    if wheel.startswith("measured"):
        assert merged >= 2   # Y = 4.9 / 0.035 (3 points) and 5.3 / 0.01 (2 points)


def _holder(regs, y):
    """Index of the region whose main axis spans track y (the nearest one if none does)."""
    spans = [_span(r) for r in regs]
    inside = [i for i, (lo, hi) in enumerate(spans) if lo <= y <= hi]
    if inside:
        return inside[0]
    return min(range(len(spans)), key=lambda i: min(abs(y - spans[i][0]), abs(y - spans[i][1])))


@pytest.mark.parametrize("Y,yaw", [(5.3, 0.01), (4.9, 0.035)])
def test_decision_one_zone_one_elastic_body(Y, yaw):
    # KVM (CONTACT's rule) solves the zone as one patch at ~1.18 rad: 53.4 / 50.9 kN.  mkp-yaw-3d with the
    # touching basins as independent regions: 88.4 / 83.4 kN (+65.6 / +63.8 %); on the zone as one region in
    # its deepest member's plane: +7.4 / +2.3 %; in its weighted plane (the rule): +0.0 / -0.0 % (21:05 UTC)
    g = _geom("measured_wheel_Car7216", Y, yaw)
    k = contact.solve_wheel(g, "kvm", approach_mm=DELTA, grid_mm=0.2)
    assert len(k.patches) == 1
    # the decision as measured: without the residual-level rule (decision 11, later), which acts on the one
    # region of the zone: +3.97 / +0.0 % with it (2026-12-24)
    sep = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, zone_regions=False, residual_level=False)
    one = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, zone_regions=True, residual_level=False)
    e_sep = sep.normal_force_N / k.normal_force_N - 1.0
    e_one = one.normal_force_N / k.normal_force_N - 1.0
    assert e_sep > 0.4
    assert abs(e_one) < 0.03
    default = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA)
    assert abs(default.normal_force_N / k.normal_force_N - 1.0) < 0.05


def test_decision_zone_forces_along_the_weighted_plane_normal():
    # Car7216 Y = 6.75, yaw 0.04, 80 kN: two points (0.955 / 1.064 rad) on one zone; KVM one patch at 1.008 rad,
    # 149.9 kN.  Under a prescribed load the normal force follows the direction it acts in: the merged region
    # with its force along the deepest point's normal (1.064) needed 165.1 kN (+10.2 %); in its weighted plane
    # (1.012 rad) with the force along that plane's normal, as CONTACT's patch: 150.9 kN (+0.6 %, 21:05 UTC)
    g = _geom("measured_wheel_Car7216", 6.75, 0.04)
    k = contact.solve_wheel(g, "kvm", wheel_load_N=80e3)
    (kp,) = k.patches
    r = contact.solve_wheel(g, "mkp-yaw-3d", wheel_load_N=80e3)
    assert contact.vertical_load_N(r) == pytest.approx(80e3, rel=2e-4)
    (p,) = r.patches
    (reg,) = r.regions
    assert reg.region_geometry.zone_region
    assert p.contact_angle_rad == pytest.approx(reg.region_geometry.theta_c_rad)
    assert abs(p.contact_angle_rad - kp.contact_angle_rad) < 0.02
    assert abs(r.normal_force_N / k.normal_force_N - 1.0) < 0.03


def test_zone_regions_option_errors():
    g = _geom("measured_wheel_Car7216", 5.3, 0.01)
    with pytest.raises(ModelOptionError, match="true or false"):
        contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, zone_regions="weighted")
    with pytest.raises(ModelOptionError, match="plane_rule='surface'"):
        contact.solve_wheel(g, "kvm", approach_mm=DELTA, zone_regions=True)      # CONTACT's rule: zones already
    with pytest.raises(ModelOptionError, match="one plane"):
        contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, zone_regions=True, per_patch_planes=False)
    # the default of mkp-yaw-3d is the zone rule; the published one-plane model is untouched
    assert "mkp-yaw-3d" in contact.ZONE_REGION_MODELS and "mkp-yaw" not in contact.ZONE_REGION_MODELS
    one = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA)
    assert len(one.patches) == 1
