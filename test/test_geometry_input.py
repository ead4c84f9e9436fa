"""Bad input to the geometry (issue 2, section 4): NaN/inf poses, derailment, profiles that cannot be
placed, invalid parameters: clear errors or status values, never a crash or a silent number."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mkpyaw_ros.contact import solve_wheel
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.profiles.core import RailProfile, load_rail, load_wheel
from mkpyaw_ros.results import ContactStatus
from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose


@pytest.fixture(scope="module")
def geo() -> ContactGeometry:
    w, r = load_wheel("S1002"), load_rail("60E1")
    return ContactGeometry(w, w, r, r)


@pytest.mark.parametrize("field", ["lateral_mm", "vertical_mm", "roll_rad", "yaw_rad"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_pose_is_invalid_input(geo, field, bad):
    pose = WheelsetPose(**{field: bad})
    for side in ("left", "right"):
        g = geo.wheel(pose, side)
        assert g.status == ContactStatus.INVALID_INPUT
        assert field in g.message
        assert g.main_axis is None and g.contact_points == [] and math.isnan(g.approach_mm)
        with pytest.raises(ValueError):
            g.gap3d(np.zeros(2), np.zeros(2))
        # the model switch turns it into an empty result without calling a model
        res = solve_wheel(g, "mkp-yaw")
        assert res.status == ContactStatus.INVALID_INPUT and res.normal_force_N == 0.0


@pytest.mark.parametrize("lat,yaw", [(math.nan, 0.0), (0.0, math.inf), ("abc", 0.0)])
def test_rigid_contact_non_finite(geo, lat, yaw):
    p = geo.rigid_contact(lat, yaw)
    assert p.status == ContactStatus.INVALID_INPUT and p.message
    assert all(g.status == ContactStatus.INVALID_INPUT for g in geo.evaluate(p).values())


def test_not_a_pose_and_bad_side(geo):
    assert geo.wheel((0.0, 0.0, 0.0, 0.0), "right").status == ContactStatus.INVALID_INPUT
    with pytest.raises(ValueError):
        geo.wheel(WheelsetPose(), "middle")


@pytest.mark.parametrize("Y", [13.0, 20.0, -20.0, 35.0, -60.0])
def test_past_flange_contact_is_out_of_range(geo, Y):
    """Far past flange contact the wheel climbs over its flange: OUT_OF_RANGE on that wheel, no numbers."""
    p = geo.rigid_contact(Y, 0.0)
    side = "right" if Y > 0 else "left"
    g = geo.wheel(p, side)
    assert g.status == ContactStatus.OUT_OF_RANGE, (p, g.message)
    assert g.message and g.main_axis is None and g.contact_points == []
    assert solve_wheel(g, "mkp-yaw").status == ContactStatus.OUT_OF_RANGE


def test_flange_climbing_is_flagged_before_derailment(geo):
    g = geo.wheel(geo.rigid_contact(8.0, 0.0), "right")
    assert g.status == ContactStatus.FLANGE_CONTACT and "climbing" in g.message
    # the warning reaches the result (and so the published WheelContact and the recorded session) of every
    # model, with its force; a load search's own message keeps it too
    rc = geo.rigid_contact(8.0, 0.0)
    g = geo.wheel(WheelsetPose(rc.lateral_mm, rc.vertical_mm + 0.08, rc.roll_rad, rc.yaw_rad), "right")
    assert g.status == ContactStatus.FLANGE_CONTACT and "climbing" in g.message and g.approach_mm > 0.0
    for model in ("mkp-yaw", "mkp-yaw-3d", "kp", "hertz", "kvm"):
        res = solve_wheel(g, model)
        assert res.status == ContactStatus.FLANGE_CONTACT and res.normal_force_N > 0.0, model
        assert res.message == g.message, model
    res = solve_wheel(g, "mkp-yaw-3d", wheel_load_N=50e3)
    assert g.message in res.message and res.normal_force_N > 0.0
    # a wheel below the steepest flange point has no message
    rc = geo.rigid_contact(6.4, 0.0)
    g = geo.wheel(WheelsetPose(rc.lateral_mm, rc.vertical_mm + 0.08, rc.roll_rad, rc.yaw_rad), "right")
    assert g.status == ContactStatus.FLANGE_CONTACT and g.message == "" and solve_wheel(g, "mkp-yaw-3d").message == ""


def test_wheelset_off_the_track_and_absurd_angles(geo):
    for pose in (WheelsetPose(lateral_mm=150.0), WheelsetPose(yaw_rad=0.5), WheelsetPose(roll_rad=-0.3)):
        g = geo.wheel(pose, "right")
        assert g.status == ContactStatus.OUT_OF_RANGE and g.message
    # lifted far off the rails: still a valid geometry with a negative approach (no contact)
    g = geo.wheel(WheelsetPose(vertical_mm=-5.0), "right")
    assert g.valid and g.approach_mm < -4.9
    assert solve_wheel(g, "mkp-yaw").status == ContactStatus.NO_CONTACT


def test_rail_that_cannot_be_placed_by_gauge_point():
    y = np.linspace(-20, 20, 401)
    flat = RailProfile(y, 0.001 * y**2, "shallow")  # only 0.4 mm deep: no gauge point at 14 mm
    w = load_wheel("S1002")
    with pytest.raises(ValueError, match="gauge depth"):
        ContactGeometry(w, w, flat, flat)
    ContactGeometry(w, w, flat, flat, TrackSetup(rail_lateral_mm=750.0))  # absolute placement works


@pytest.mark.parametrize("kwargs", [dict(gauge_mm=math.nan), dict(gauge_mm=10.0), dict(cant_rad=0.5),
                                    dict(gauge_depth_mm=-1.0), dict(rail_lateral_mm=math.inf)])
def test_bad_track_setup(kwargs):
    with pytest.raises(ValueError):
        TrackSetup(**kwargs)


@pytest.mark.parametrize("kwargs", [dict(wheel_step_mm=0.0), dict(axis_dy_mm=math.nan),
                                    dict(contact_threshold_mm=-1.0)])
def test_bad_geometry_parameters(kwargs):
    w, r = load_wheel("S1002"), load_rail("60E1")
    with pytest.raises(ValueError):
        ContactGeometry(w, w, r, r, **kwargs)


def test_gap3d_bad_grid(geo):
    g = geo.wheel(geo.rigid_contact(0.0, 0.0), "right")
    with pytest.raises(ValueError):
        g.gap3d(np.array([]), np.zeros(3))
    with pytest.raises(ValueError):
        g.gap3d(np.array([np.nan]), np.zeros(3))
    # beyond the rail head the gap is +inf (no contact possible), never NaN
    z = g.gap3d(np.zeros(1), np.array([0.0, 60.0, -60.0]))
    assert z[0, 0] == 0.0 and np.isinf(z[0, 1]) and np.isinf(z[0, 2])
