"""ROS-boundary conversions and configuration, without rclpy (fast, no subprocesses)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mkpyaw_ros.results import ContactStatus, PatchResult, WheelContactResult
from mkpyaw_ros.engine import config as C
from mkpyaw_ros.engine import convert as V


def _rot(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_round_trip_random_poses():
    rng = np.random.default_rng(1)
    for _ in range(300):
        p = V.PaperPose(*rng.uniform(-5, 5, 1), *rng.uniform(-20, 20, 1), *rng.uniform(-10, 10, 1),
                        *rng.uniform(-0.04, 0.04, 1), *rng.uniform(-0.19, 0.19, 1))
        pos, q = V.pose_to_ros(p)
        back = V.pose_from_ros(pos, q).pose
        assert back is not None
        np.testing.assert_allclose([back.longitudinal_mm, back.lateral_mm, back.vertical_mm, back.roll_rad,
                                    back.yaw_rad],
                                   [p.longitudinal_mm, p.lateral_mm, p.vertical_mm, p.roll_rad, p.yaw_rad], atol=1e-9)


def test_frame_mapping_matches_eq9_axle():
    """Axle (toward the RIGHT wheel) in paper axes must be Eq. (9): (-cos phi sin psi, cos phi cos psi, sin phi)."""
    psi, phi = 0.03, 0.01
    pos, q = V.pose_to_ros(V.PaperPose(0, 0, 0, phi, psi))
    right_axle_ros = _rot(q) @ np.array([0.0, -1.0, 0.0])       # ROS body y points to the LEFT wheel
    M = np.diag([1.0, -1.0, -1.0])
    l = M @ right_axle_ros
    np.testing.assert_allclose(l, [-math.cos(phi) * math.sin(psi), math.cos(phi) * math.cos(psi), math.sin(phi)],
                               atol=1e-12)
    # positive paper Y (toward the right rail) is negative ROS y; paper Z down is ROS -z
    pos, _ = V.pose_to_ros(V.PaperPose(0, 5.0, 2.0, 0, 0))
    assert pos[1] == pytest.approx(-0.005) and pos[2] == pytest.approx(-0.002)


def test_spin_about_axle_is_ignored():
    """Wheel rotation about the axle (ROS pitch) does not change yaw and roll."""
    _, q0 = V.pose_to_ros(V.PaperPose(0, 1.0, 0, 0.004, 0.02))
    a = 0.7  # rotate about the body y axis
    qs = (0.0, math.sin(a / 2), 0.0, math.cos(a / 2))
    x1, y1, z1, w1 = q0
    x2, y2, z2, w2 = qs
    q = (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
         w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)
    p = V.pose_from_ros((0, -0.001, 0), q).pose
    assert p.yaw_rad == pytest.approx(0.02, abs=1e-12) and p.roll_rad == pytest.approx(0.004, abs=1e-12)


@pytest.mark.parametrize("pos,q,status", [
    ((float("nan"), 0, 0), (0, 0, 0, 1), ContactStatus.INVALID_INPUT),
    ((0, float("inf"), 0), (0, 0, 0, 1), ContactStatus.INVALID_INPUT),
    ((0, 0, 0), (0, 0, 0, 1.01), ContactStatus.INVALID_INPUT),
    ((0, 0, 0), (0, 0, 0, 0), ContactStatus.INVALID_INPUT),
    ((0, 1.0, 0), (0, 0, 0, 1), ContactStatus.OUT_OF_RANGE),
    ((0, 0, -0.5), (0, 0, 0, 1), ContactStatus.OUT_OF_RANGE),
    ((0, 0, 0), (0, 0, math.sin(0.25), math.cos(0.25)), ContactStatus.OUT_OF_RANGE),
])
def test_bad_poses_get_a_status(pos, q, status):
    chk = V.pose_from_ros(pos, q)
    assert chk.status == status and chk.pose is None and chk.message


def test_quaternion_is_never_renormalised():
    q = np.array([0.0, 0.0, math.sin(0.01), math.cos(0.01)]) * (1 + 2e-6)
    assert V.pose_from_ros((0, 0, 0), q).status == ContactStatus.INVALID_INPUT
    assert V.pose_from_ros((0, 0, 0), q, V.PoseLimits(quaternion_tolerance=1e-5)).status == ContactStatus.OK


def test_force_points_up_and_toward_the_track_centre():
    patch = PatchResult(normal_force_N=1000.0, max_pressure_MPa=1000.0, area_mm2=100.0, y_left_mm=-5, y_right_mm=5,
                        half_length_max_mm=6.0, y_mm=np.zeros(2), x_centre_mm=np.zeros(2), half_length_mm=np.zeros(2),
                        contact_point_track_mm=(1.0, 750.0, 0.5), contact_angle_rad=0.5, rolling_radius_mm=460.0)
    r = WheelContactResult("mkp-yaw", ContactStatus.OK, 0.1, 1000.0, 1000.0, [patch])
    right = V.wheel_to_si(r, "right")
    assert right.force_N[2] > 0 and right.force_N[1] > 0           # right wheel at y < 0: pushed to +y (left)
    assert right.patches[0].contact_point_m == pytest.approx((0.001, -0.75, -0.0005))
    assert right.patches[0].max_pressure_Pa == pytest.approx(1e9) and right.patches[0].area_m2 == pytest.approx(1e-4)
    assert math.hypot(*right.force_N) == pytest.approx(1000.0)
    patch.contact_angle_rad = -0.5                                  # the left wheel's signed angle
    patch.contact_point_track_mm = (1.0, -750.0, 0.5)
    left = V.wheel_to_si(r, "left")
    assert left.force_N[1] < 0 and left.patches[0].contact_angle_rad == pytest.approx(0.5)
    patch.on_flange = True
    assert V.wheel_to_si(r, "left").status == ContactStatus.FLANGE_CONTACT


def test_patch_force_is_its_track_frame_vector_in_rep103():
    # one mapping: PatchResult.normal (normal_track, or the plane at the contact angle) -> force_track_N ->
    # REP 103 (x, -y, -z); the vertical load of the core is the same vector's z
    from mkpyaw_ros.contact import vertical_load_N

    patch = PatchResult(normal_force_N=1000.0, max_pressure_MPa=1000.0, area_mm2=100.0, y_left_mm=-5, y_right_mm=5,
                        half_length_max_mm=6.0, y_mm=np.zeros(2), x_centre_mm=np.zeros(2), half_length_mm=np.zeros(2),
                        contact_point_track_mm=(1.0, 750.0, 0.5), contact_angle_rad=0.5, rolling_radius_mm=460.0)
    r = WheelContactResult("mkp-yaw", ContactStatus.OK, 0.1, 1000.0, 1000.0, [patch])
    assert patch.normal_track is None
    assert V.wheel_to_si(r, "right").patches[0].force_N == pytest.approx(
        (0.0, 1000 * math.sin(0.5), 1000 * math.cos(0.5)))
    assert vertical_load_N(r) == pytest.approx(1000 * math.cos(0.5))
    patch.normal_track = (0.0, -math.sin(1.2), -math.cos(1.2))     # a plane other than the contact angle's
    si = V.wheel_to_si(r, "right")
    assert si.patches[0].force_N == pytest.approx((0.0, 1000 * math.sin(1.2), 1000 * math.cos(1.2)))
    assert si.force_N == pytest.approx(si.patches[0].force_N)
    assert vertical_load_N(r) == pytest.approx(si.force_N[2])


def test_config_defaults_file_is_valid_and_si():
    cfg = C.NodeConfig.from_dict(C.load_yaml(C.default_config_path()))
    assert cfg.profiles["rail_left"] == "60E1"                      # quoted in the YAML: not the number 600
    assert cfg.track_kwargs_mm["gauge_mm"] == pytest.approx(1435.0)
    assert cfg.model_options == {}  # the models' own defaults (explicit 0.2 mm strips cost 3x, no accuracy gain)
    opts = C.NodeConfig.from_dict({"discretisation": {"strip_m": 2e-4}}).model_options
    assert opts == {"strip_mm": pytest.approx(0.2)}
    assert cfg.fixed_approach_mm == pytest.approx(0.1)


@pytest.mark.parametrize("change,words", [
    ({"model": "foo"}, "model must be one of"),
    ({"mode": "fixed"}, "mode must be one of"),
    ({"fixed_approach": -1e-4}, "fixed_approach must be >"),
    ({"wheel_load": float("nan")}, "finite"),
    ({"limits": {"lateral": 0.0}}, "limits.lateral"),
    ({"profiles": {"wheel_left": 600.0}}, "profiles.wheel_left"),
    ({"wheelsets": {"ids": ["a", "a"]}}, "duplicates"),
    ({"qos": {"depth": 0}}, "qos.depth"),
    ({"track": {"gauge_mm": 1435}}, "SI"),
    ({"typo": 1}, "unknown parameter"),
    ({"workers": 0}, "workers must be an integer"),
    ({"workers": 2.5}, "workers must be an integer"),
    ({"workers": True}, "workers must be an integer"),
    ({"record_nice": -1}, "record_nice must be an integer"),
    ({"record_nice": 20}, "record_nice must be an integer"),
    ({"record_nice": 1.5}, "record_nice must be an integer"),
    ({"record_nice": float("nan")}, "record_nice must be an integer"),
    ({"record_nice": "5"}, "record_nice must be an integer"),
    ({"record_nice": None}, "record_nice must be an integer"),
    ({"publish": {"markers_period": -1.0}}, "publish.markers_period"),
    ({"wheelset": {"nominal_radius_m": 0.01}}, "wheelset.nominal_radius_m must be >= 0.1"),
    ({"qos": {"history": "keep_some"}}, "qos.history"),
    ({"limits": {"approach": 0.0}}, "limits.approach"),
    ({"realtime": {"priority": 100}}, "realtime.priority must be an integer"),
    ({"realtime": {"priority": -1}}, "realtime.priority must be an integer"),
    ({"realtime": {"priority": 5.0}}, "realtime.priority must be an integer"),
    ({"realtime": {"cpu_affinity": [0, -1]}}, "realtime.cpu_affinity must be a list of CPU indices"),
    ({"realtime": {"cpu_affinity": [True]}}, "realtime.cpu_affinity must be a list of CPU indices"),
    ({"realtime": {"cpu_affinity": 1}}, "realtime.cpu_affinity must be a list of CPU indices"),
    ({"realtime": {"required": "yes"}}, "realtime.required must be true or false"),
    ({"realtime": {"priority": float("nan")}}, "realtime.priority must be an integer"),
    ({"realtime": {"priority": None}}, "realtime.priority must be an integer"),
    ({"realtime": {"priority": "50"}}, "realtime.priority must be an integer"),
    ({"realtime": {"cpu_affinity": [float("nan")]}}, "realtime.cpu_affinity must be a list of CPU indices"),
    ({"realtime": {"cpu_affinity": "0,1"}}, "realtime.cpu_affinity must be a list of CPU indices"),
    ({"realtime": {"cpu_affinity": None}}, "realtime.cpu_affinity must be a list of CPU indices"),
    ({"realtime": {"required": None}}, "realtime.required must be true or false"),
    ({"realtime": {"typo": 1}}, "unknown parameter"),
])
def test_config_rejects_with_reason(change, words):
    with pytest.raises(C.ConfigError, match=words):
        C.NodeConfig.from_dict(change)


def test_yaml_dump_quotes_number_like_strings():
    d = {"profiles": {"rail_left": "60E1"}, "x": 8.2e10}
    assert C.parse_yaml(C.dump_yaml(d)) == d
    assert C.parse_yaml("a: 8.2e10\nb: 60E1")["b"] == 600.0        # as ROS's parameter parser reads it


def test_profile_csv_round_trip_is_exact():
    from mkpyaw_ros.profiles.core import load_rail, load_wheel

    for kind, prof in (("wheel", load_wheel("S1002")), ("rail", load_rail("60E1"))):
        back = C.profile_from_csv(C.profile_to_csv(prof, kind, "left"), kind, "x")
        a, b = (prof.s_mm, back.s_mm) if kind == "wheel" else (prof.y_mm, back.y_mm)
        assert np.array_equal(a, b)
        a, b = (prof.dr_mm, back.dr_mm) if kind == "wheel" else (prof.z_mm, back.z_mm)
        assert np.array_equal(a, b)
        assert back.synthetic == prof.synthetic


def test_schema_text_is_rosbag2_style():
    from mkpyaw_ros.session.writer import ros2msg_schema, type_hash

    s = ros2msg_schema("mkpyaw_interfaces/msg/WheelsetContact")
    heads = [ln for ln in s.splitlines() if ln.startswith("MSG: ")]
    assert len(heads) == len(set(heads))
    assert set(heads) == {"MSG: mkpyaw_interfaces/WheelContact", "MSG: mkpyaw_interfaces/ContactPatch",
                          "MSG: geometry_msgs/Point", "MSG: geometry_msgs/Vector3", "MSG: std_msgs/Header",
                          "MSG: builtin_interfaces/Time"}
    assert "=" * 80 + "\nMSG: " in s
    assert type_hash("mkpyaw_interfaces/msg/WheelsetContact").startswith("RIHS01_")
    from mcap_ros2._dynamic import generate_dynamic

    assert "mkpyaw_interfaces/msg/WheelsetContact" in generate_dynamic("mkpyaw_interfaces/msg/WheelsetContact", s)


# --- the ROS-free engine: the node's per-pose computation -----------------------------------------

@pytest.fixture(scope="module")
def engine():
    from mkpyaw_ros.engine.contact_engine import ContactEngine

    return ContactEngine(C.NodeConfig.from_dict(C.load_yaml(C.default_config_path())))


@pytest.mark.parametrize("model", ["mkp-yaw", "mkp", "kp", "hertz"])
def test_engine_runs_every_model_with_the_default_options(engine, model):
    from mkpyaw_ros.engine.contact_engine import ContactEngine

    raw = C.merge(C.load_yaml(C.default_config_path()), {"model": model})
    e = ContactEngine(C.NodeConfig.from_dict(raw), warm_up=False)
    res = e.compute(e.nominal_pose(2.0, 0.005, 0.1))
    for side in ("left", "right"):
        assert res[side].status == ContactStatus.OK, res[side].message
        assert res[side].model == model and res[side].normal_force_N > 1e4


def test_engine_modes_fixed_approach_and_wheel_load(engine):
    from mkpyaw_ros.contact import vertical_load_N

    p = engine.nominal_pose(3.0, 0.01, 0.0)
    cfg = engine.cfg
    try:
        engine.cfg = C.NodeConfig.from_dict(C.merge(cfg.raw, {"mode": "fixed_approach", "fixed_approach": 8e-5}))
        res = engine.compute(p)
        assert all(res[s].approach_mm == pytest.approx(0.08) for s in res)
        engine.cfg = C.NodeConfig.from_dict(C.merge(cfg.raw, {"mode": "wheel_load", "wheel_load": 60e3}))
        res = engine.compute(p)
        for s in res:
            assert vertical_load_N(res[s]) == pytest.approx(60e3, rel=1e-3)
    finally:
        engine.cfg = cfg


def test_engine_reports_geometry_failures_as_status(engine):
    res = engine.compute(V.PaperPose(0.0, 60.0, 0.0, 0.0, 0.0))       # 60 mm: right flange over the rail
    assert res["right"].status == ContactStatus.OUT_OF_RANGE and "derailment" in res["right"].message
    assert res["left"].status == ContactStatus.NO_CONTACT              # the left wheel lifts off
    assert all(r.normal_force_N == 0.0 for r in res.values())


def test_engine_rejects_an_unknown_discretisation_option():
    from mkpyaw_ros.engine.contact_engine import ContactEngine

    with pytest.raises(ValueError, match="unknown option"):
        ContactEngine(C.NodeConfig.from_dict({"discretisation": {"strips_m": 1e-4}}), warm_up=False)


def test_empty_pose_topics_default_to_the_ids():
    cfg = C.NodeConfig.from_dict({"wheelsets": {"ids": ["a", "b"]}})
    assert cfg.pose_topics == ["mkpyaw/a/pose", "mkpyaw/b/pose"]   # relative: resolved in the node's namespace


def test_config_error_is_a_package_error_and_a_value_error():
    from mkpyaw_ros.errors import MkpyawError

    assert issubclass(C.ConfigError, MkpyawError) and issubclass(C.ConfigError, ValueError)


def test_moment_about_origin_is_r_cross_f():
    """The wrench torque: a vertical force at y = +0.75 m (left rail) turns about -x... by the right-hand rule:
    r x F = (0, 0.75, 0) x (0, 0, F) = (0.75 F, 0, 0)."""
    assert V.moment_about_origin([((0.0, 0.75, 0.0), (0.0, 0.0, 1e5))]) == pytest.approx((0.75e5, 0.0, 0.0))
    rng = np.random.default_rng(3)
    pf = [(tuple(rng.normal(size=3)), tuple(rng.normal(size=3))) for _ in range(3)]
    exp = sum(np.cross(r, f) for r, f in pf)
    assert V.moment_about_origin(pf) == pytest.approx(tuple(exp))


def test_wheel_wrench_moves_the_patch_forces_to_the_origin(engine):
    """Applied at the track frame's origin, (force, torque) of a wheel equals its patch forces applied at
    their contact points: same resultant, same moment about any point (here the left wheel's contact point)."""
    res = engine.compute(engine.nominal_pose(5.8, 0.004, 0.1))
    for side in ("left", "right"):
        w = V.wheel_to_si(res[side], side)
        assert w.patches
        f = np.sum([p.force_N for p in w.patches], axis=0)
        assert w.force_N == pytest.approx(tuple(f))
        a = np.array(w.patches[0].contact_point_m)
        m_patches = sum(np.cross(np.array(p.contact_point_m) - a, p.force_N) for p in w.patches)
        m_wrench = np.array(w.torque_Nm) - np.cross(a, w.force_N)   # M_a = M_0 - a x F
        assert np.allclose(m_wrench, m_patches, atol=1e-6 * np.linalg.norm(f))
        assert abs(w.torque_Nm[0]) > 0.5 * 0.7 * abs(w.force_N[2])   # ~0.75 m lever about x: not zero


def test_penetration_limit_answers_out_of_range_with_the_value(engine):
    deep = engine.compute(engine.nominal_pose(0.0, 0.0, 1.0))       # 1 mm below rigid contact
    for r in deep.values():
        assert r.status == ContactStatus.OUT_OF_RANGE
        assert "limits.approach 0.3 mm" in r.message and "approach 0.99" in r.message
        assert r.normal_force_N == 0.0
    ok = engine.compute(engine.nominal_pose(0.0, 0.0, 0.25))
    assert all(r.status == ContactStatus.OK and r.normal_force_N < 1e6 for r in ok.values())


def test_rigid_contact_ros_is_where_both_wheels_just_touch(engine):
    for lat_m, yaw in ((0.0, 0.0), (-0.004, 0.01), (0.003, -0.005)):
        z, roll, p = engine.rigid_contact_ros(lat_m, yaw)
        assert p.lateral_mm == pytest.approx(-1000 * lat_m) and p.yaw_rad == pytest.approx(-yaw)
        assert z == pytest.approx(-p.vertical_mm / 1000) and roll == p.roll_rad
        res = engine.compute(p)                                    # zero approach: no force yet
        assert all(r.normal_force_N == pytest.approx(0.0, abs=1.0) for r in res.values())
        lower = engine.compute(V.PaperPose(0.0, p.lateral_mm, p.vertical_mm + 0.01, p.roll_rad, p.yaw_rad))
        assert all(r.normal_force_N > 100.0 for r in lower.values())   # 0.01 mm lower: both wheels touch


def test_engine_set_up_is_checked_on_the_nominal_pose():
    from mkpyaw_ros.engine.contact_engine import ContactEngine, SetupError

    with pytest.raises(SetupError, match="no rigid contact"):     # gauge below back-to-back + flanges
        ContactEngine(C.NodeConfig.from_dict({"track": {"gauge_m": 1.0}}))


def test_mode_kwargs_is_the_one_mapping():
    from mkpyaw_ros.engine.contact_engine import mode_kwargs

    cfg = C.NodeConfig.from_dict({"fixed_approach": 5e-5, "wheel_load": 7e4})
    assert mode_kwargs(cfg, "penetration") == {}
    assert mode_kwargs(cfg, "fixed_approach") == {"approach_mm": pytest.approx(0.05)}
    assert mode_kwargs(cfg, "wheel_load") == {"wheel_load_N": 7e4}


_LIMITS = V.PoseLimits()


def _pose_from_ros_before(position_m, quaternion_xyzw, limits=_LIMITS):
    """``pose_from_ros`` as it was before ``pose_check`` (commit 061408d: lists, a generator for the
    finiteness check): the oracle of the node's per-pose check."""
    vals = [float(v) for v in position_m] + [float(v) for v in quaternion_xyzw]
    if len(vals) != 7:
        return V.PoseCheck(ContactStatus.INVALID_INPUT, "pose needs 3 position and 4 quaternion components")
    if not all(math.isfinite(v) for v in vals):
        return V.PoseCheck(ContactStatus.INVALID_INPUT, "pose contains NaN or inf")
    x, y, z, qx, qy, qz, qw = vals
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > limits.quaternion_tolerance:
        return V.PoseCheck(ContactStatus.INVALID_INPUT,
                           f"quaternion not normalised (|q| = {norm:.9g}, tolerance {limits.quaternion_tolerance:g})")
    lx_r, ly_r, lz_r = V.axle_from_quaternion(qx, qy, qz, qw)
    lx, ly, lz = -lx_r, ly_r, lz_r
    yaw = math.atan2(-lx, ly)
    roll = math.asin(max(-1.0, min(1.0, lz)))
    if abs(y) > limits.lateral_m:
        return V.PoseCheck(ContactStatus.OUT_OF_RANGE,
                           f"lateral displacement {y:.6g} m beyond +-{limits.lateral_m:g} m")
    if abs(z) > limits.vertical_m:
        return V.PoseCheck(ContactStatus.OUT_OF_RANGE,
                           f"vertical displacement {z:.6g} m beyond +-{limits.vertical_m:g} m")
    if abs(yaw) > limits.yaw_rad:
        return V.PoseCheck(ContactStatus.OUT_OF_RANGE, f"yaw {yaw:.6g} rad beyond +-{limits.yaw_rad:g} rad")
    if abs(roll) > limits.roll_rad:
        return V.PoseCheck(ContactStatus.OUT_OF_RANGE, f"roll {roll:.6g} rad beyond +-{limits.roll_rad:g} rad")
    return V.PoseCheck(ContactStatus.OK, "", V.PaperPose(x * 1e3, -y * 1e3, -z * 1e3, roll, yaw))


def _bad_and_edge_poses():
    rng = np.random.default_rng(12)
    nan, inf = float("nan"), float("inf")
    ok = [0.0, 0.002, -0.001, 0.0, 0.0, 0.0, 1.0]
    out = []
    for i in range(7):                      # NaN / +-inf / huge finite in every component
        for bad in (nan, inf, -inf, 1e308, -1e308, 1e200, 5e-324):
            v = list(ok)
            v[i] = bad
            out.append(v)
    out.append([1e308] * 7)                 # sums overflow, every value finite
    s = 1.0 / math.sqrt(2.0)
    for f in (1.0, 1.0 + 4e-7, 1.0 + 9.9e-7, 1.0 + 1.1e-6, 1.0 - 2e-6, 1.2, 0.0):   # |q| around the tolerance
        out.append([0.0, 0.001, 0.0, s * f, 0.0, 0.0, s * f])          # roll +pi/2: lz >= 1 (the clamp)
        out.append([0.0, 0.001, 0.0, -s * f, 0.0, 0.0, s * f])
        out.append([0.0, 0.001, 0.0, 0.0, 0.0, 0.1 * f, math.sqrt(0.99) * f])
    for y in (0.03, 0.0300001, -0.031, 0.5):
        out.append([0.0, y, 0.0, 0.0, 0.0, 0.0, 1.0])
    for z in (0.02, -0.0200001):
        out.append([0.0, 0.0, z, 0.0, 0.0, 0.0, 1.0])
    for _ in range(300):                    # random poses near and beyond every limit
        pos = rng.uniform(-0.04, 0.04, 3)
        ang = rng.uniform(-0.3, 0.3, 3)
        q = rng.normal(size=4) if rng.random() < 0.2 else np.array(
            [math.sin(ang[0] / 2), math.sin(ang[1] / 2), math.sin(ang[2] / 2), 1.0])
        q = q / np.linalg.norm(q) * (1.0 + rng.choice([0.0, 0.0, 5e-7, 2e-6]))
        out.append([*pos.tolist(), *q.tolist()])
    return out


def test_pose_check_gives_the_statuses_messages_and_poses_of_before():
    """The node's per-pose check (``pose_check`` on the 7 decoded floats, and ``pose_from_ros`` on
    sequences) answers NaN, inf, huge finite values, non-normalised quaternions (either side of the
    tolerance), the roll clamp and every limit exactly as the list-based check did: same status, same
    message, the same pose to the bit."""
    lim = V.PoseLimits()
    tight = V.PoseLimits(lateral_m=0.01, vertical_m=0.005, yaw_rad=0.05, roll_rad=0.01, quaternion_tolerance=1e-9)
    seen = set()
    for v in _bad_and_edge_poses():
        for limits in (lim, tight):
            want = _pose_from_ros_before(v[:3], v[3:], limits)
            for got in (V.pose_check(*v, limits), V.pose_from_ros(v[:3], v[3:], limits),
                        V.pose_from_ros(np.array(v[:3]), tuple(v[3:]), limits)):
                assert got.status == want.status and got.message == want.message, (v, got, want)
                assert got.pose == want.pose, (v, got, want)
            seen.add((want.status, want.message.split(" ")[0]))
    # every kind of answer was met (the inputs reach each branch)
    assert {s for s, _ in seen} == {ContactStatus.OK, ContactStatus.INVALID_INPUT, ContactStatus.OUT_OF_RANGE}
    assert {m for _, m in seen} >= {"", "pose", "quaternion", "lateral", "vertical", "yaw", "roll"}
    assert V.pose_check(0.0, float("nan"), 0.0, 0.0, 0.0, 0.0, 1.0).message == "pose contains NaN or inf"
    assert V.pose_from_ros((0.0, 0.0), (0.0, 0.0, 0.0, 1.0)).message == \
        "pose needs 3 position and 4 quaternion components"
    # 2 + 5 components are 7 values, as before (pose_from_ros checks the total)
    two_five = ((0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 1.0))
    assert V.pose_from_ros(*two_five) == _pose_from_ros_before(*two_five)
