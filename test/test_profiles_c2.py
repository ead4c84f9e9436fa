"""Profiles with continuous curvature (issue 9 item 1, docs/profiles.md "Evaluation: one C2
representation"): the analytic profiles do not move, point data are smoothed by default, and KVM's
maximum pressure on point files matches the analytic profiles and is free of polyline spikes."""
from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
from scipy.ndimage import median_filter

from mkpyaw_ros.contact import solve_wheel
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.profiles import ProfileError, RailProfile, WheelProfile, load_rail, load_wheel
from mkpyaw_ros.profiles import standard as sp
from mkpyaw_ros.profiles.curve import DEFAULT_SMOOTHING_MM

TREAD_POSES = [(y, psi) for y in (-6.0, -3.0, 0.0, 3.0) for psi in (0.0, 0.05)]


def _polyline(p):
    return dataclasses.replace(p, fit="polyline", smoothing_mm=None)


def _p_max(wheel, rail, poses, model="kvm", **options) -> np.ndarray:
    """Maximum pressure (MPa) of the right wheel, 0.08 mm below first touch, at (Y mm, yaw rad) poses."""
    cg = ContactGeometry(wheel, wheel, rail, rail)
    out = []
    for y, psi in poses:
        g = cg.wheel(cg.rigid_contact(y, psi), "right")
        out.append(solve_wheel(g, model, approach_mm=0.08, **options).max_pressure_MPa)
    return np.array(out)


def _spike(p: np.ndarray) -> float:
    """Largest deviation of p from its 5-point running median, relative to the median of p: a jump
    of the contact point (a step) passes a median filter, an isolated spike does not."""
    return float(np.max(np.abs(p - median_filter(p, size=5, mode="nearest"))) / np.median(p))


def _60e1_z(y: np.ndarray) -> np.ndarray:
    """60E1 head z down (mm) from its arcs R300 / R80 / R13 and the 1:20 flank (EN 13674-1)."""
    a = np.abs(y)
    zu = np.where(a <= sp.R300_END, -300.0 + np.sqrt(300.0 ** 2 - a ** 2), np.nan)
    zu = np.where((a > sp.R300_END) & (a <= sp.R80_END),
                  sp.R80_C[1] + np.sqrt(np.maximum(80.0 ** 2 - (a - sp.R80_C[0]) ** 2, 0)), zu)
    zu = np.where((a > sp.R80_END) & (a <= sp.FLANK_TOP[0]),
                  sp.R13_C[1] + np.sqrt(np.maximum(13.0 ** 2 - (a - sp.R13_C[0]) ** 2, 0)), zu)
    zu = np.where(a > sp.FLANK_TOP[0], sp.FLANK_TOP[1] - 20.0 * (a - sp.FLANK_TOP[0]), zu)
    return -zu


# --- the analytic profiles do not move ---------------------------------------------------------

def test_s1002_spline_equals_the_definition_at_and_between_breakpoints():
    w = load_wheel("S1002")
    assert w.fit == "interpolate"
    bp = np.array(sp.S1002_BREAKPOINTS_MM)
    s = np.linspace(-69.5, 60.0, 130001)  # 0.7 um steps: at and between the breakpoints
    err = np.abs(w.dr(s) - sp.s1002_dr(s))
    near = np.min(np.abs(s[:, None] - bp[None, :]), axis=1) < 0.1
    # the definition itself jumps by 1.2e-4 mm at two breakpoints (rounded coefficients, docs/profiles.md)
    assert err.max() < 1.5e-4 and err[~near].max() < 1e-5
    assert np.abs(w.dr(bp) - sp.s1002_dr(bp)).max() < 1e-12  # breakpoints are nodes
    # slope and second derivative of the definition on the tread and flange, away from the breakpoints
    q = s[np.min(np.abs(s[:, None] - bp[None, :]), axis=1) > 0.2][::50]
    h = 1e-3
    d1 = (sp.s1002_dr(q + h) - sp.s1002_dr(q - h)) / (2 * h)
    d2 = (sp.s1002_dr(q + h) - 2 * sp.s1002_dr(q) + sp.s1002_dr(q - h)) / h ** 2
    assert np.abs(w.slope(q) - d1).max() < 1e-4
    tread = np.abs(q) < 30
    assert np.abs(w.curvature(q[tread]) - d2[tread]).max() < 1e-3  # tread |d2| up to 0.054 / mm
    assert np.abs(w.curvature(q) - d2).max() < 0.02 * np.abs(d2).max()


def test_60e1_spline_equals_the_arcs_between_points():
    r = load_rail("60E1")
    y = np.linspace(-36.78, 36.78, 73561)
    err = np.abs(r.z(y) - _60e1_z(y))
    assert err[np.abs(y) < 35.9].max() < 1e-5
    # at the R13 / 1:20-flank tangent (curvature jump on a slope of 20) the vertical error is larger,
    # the distance normal to the head stays below 2e-5 mm
    assert (err / np.hypot(1.0, r.slope(y))).max() < 2e-5
    crown = np.abs(y) < 9.0
    assert np.abs(r.curvature(y[crown]) - 1.0 / 300.0).max() < 2e-4  # z'' of R300 (z down): 1/300 at the crown


def test_curvature_is_continuous_and_polyline_has_none():
    w = load_wheel("S1002")
    nodes = w.s_mm[(w.s_mm > -60.0) & (w.s_mm < 59.0)]
    jump = np.abs(w.curvature(nodes + 1e-9) - w.curvature(nodes - 1e-9))
    assert jump.max() < 1e-5  # no jump of the second derivative at the nodes (C2)
    with pytest.raises(ProfileError, match="polyline"):
        _polyline(w).curvature(0.0)
    assert np.isnan(w.curvature(-80.0)) and np.isnan(load_rail("60E1").curvature(50.0))


# --- which data are point data -----------------------------------------------------------------

def test_files_are_point_data_arrays_are_exact(tmp_path):
    w = load_wheel("measured_wheel_Car7216")  # a measurement: smoothed
    assert w.fit == "smooth" and w.smoothing_mm == DEFAULT_SMOOTHING_MM
    # exact samples of a design definition (index.json "fit"): interpolated through every point
    for p in (load_wheel("S1002_MBench_v3_wheel"), load_rail("UIC60_MBench_v3_rail_canted1in40")):
        assert p.fit == "interpolate" and p.smoothing_mm is None
        x, v = (p.s_mm, p.dr_mm) if isinstance(p, WheelProfile) else (p.y_mm, p.z_mm)
        assert np.abs((p.dr(x) if isinstance(p, WheelProfile) else p.z(x)) - v).max() < 1e-9
    assert load_rail("UIC60_MBench_v3_rail_canted1in40").inclination_rad == pytest.approx(math.atan(1 / 40))
    assert WheelProfile([0, 1, 2, 3], [0, 1, 4, 9], "arr").fit == "interpolate"
    assert load_wheel("S1002-hollow-0.33").fit == "interpolate" and load_rail("60E1").canted(0.025).fit == "interpolate"
    p = tmp_path / "w.csv"
    s = np.arange(-70.0, 60.0001, 0.5)
    np.savetxt(p, np.c_[s, sp.s1002_dr(s)], delimiter=",")
    assert load_wheel(str(p)).fit == "smooth"
    assert load_wheel(f"{p}?smoothing_mm=4").smoothing_mm == 4.0
    exact = load_wheel(f"{p}?fit=interpolate")
    assert exact.fit == "interpolate" and np.abs(exact.dr(s) - sp.s1002_dr(s)).max() < 1e-12
    # the default smoothing moves the running surface of exact samples by less than 1 um
    tread = np.abs(s) < 50
    assert np.abs(load_wheel(str(p)).dr(s[tread]) - sp.s1002_dr(s[tread])).max() < 1e-3
    with pytest.raises(ProfileError, match="fit"):
        WheelProfile([0, 1, 2, 3], [0, 1, 4, 9], "bad", fit="linear")
    with pytest.raises(ProfileError, match="smoothing_mm"):
        RailProfile([0, 1, 2, 3], [0, 1, 4, 9], "bad", smoothing_mm=2.0)
    with pytest.raises(ProfileError, match="smoothing_mm"):
        load_wheel(str(p), smoothing_mm=-1.0)


def test_default_smoothing_keeps_the_running_band_of_every_shipped_file():
    """Wheels |s| < 30 mm, rails within 20 mm of the top: the C2 curve at the file's points stays within
    0.05 mm of them (measured: wheel treads <= 4.5 um, 39 um at the worn gauge corner of
    worn_rail_left_iter288)."""
    from mkpyaw_ros.profiles import shipped_index

    worst = {}
    for stem, ent in shipped_index().items():
        p = load_wheel(stem) if ent["kind"] == "wheel" else load_rail(stem)
        assert p.fit == ent.get("fit", "smooth"), stem
        x, v = (p.s_mm, p.dr_mm) if ent["kind"] == "wheel" else (p.y_mm, p.z_mm)
        band = np.abs(x) < 30.0 if ent["kind"] == "wheel" else np.abs(x - p.top_y_mm) < 20.0
        worst[stem] = float(np.abs((p.dr(x[band]) if ent["kind"] == "wheel" else p.z(x[band])) - v[band]).max())
    assert max(worst.values()) < 0.05, worst
    assert max(d for k, d in worst.items() if shipped_index()[k]["kind"] == "wheel") < 0.01, worst


def test_fit_survives_copies_and_pickling():
    w = load_wheel("measured_wheel_Car7216")
    for q in (pickle.loads(pickle.dumps(w)), w.with_name("x")):
        assert q.fit == "smooth" and q.smoothing_mm == w.smoothing_mm
        assert np.array_equal(q.dr(w.s_mm), w.dr(w.s_mm))
    res = w.resampled(0.2)  # samples of the smoothed curve: exact data now
    assert res.fit == "interpolate" and np.abs(res.dr(res.s_mm) - w.dr(res.s_mm)).max() < 1e-12
    assert _polyline(w).resampled(0.2).fit == "polyline"


def test_default_smoothing_tames_measurement_noise():
    """0.5 um of white noise on S1002 sampled every 0.2 mm: the interpolating spline (and the
    polyline) turn it into curvature and raise KVM's p_max by tens of %; the default smoothing
    brings it back to a few % (docs/profiles.md)."""
    s = np.round(np.arange(-70.0, 60.0001, 0.2), 9)
    d = sp.s1002_dr(s) + 0.5e-3 * np.random.default_rng(7).standard_normal(s.size)
    ref = _p_max(load_wheel("S1002"), load_rail("60E1"), [(-3.0, 0.0), (0.0, 0.0)])
    e = {fit: np.abs(_p_max(WheelProfile(s, d, "noisy", fit=fit), load_rail("60E1"), [(-3.0, 0.0), (0.0, 0.0)])
                     / ref - 1).max() for fit in ("interpolate", "smooth")}
    assert e["interpolate"] > 0.15 and e["smooth"] < 0.5 * e["interpolate"] and e["smooth"] < 0.10, e


# --- KVM on point files against the analytic profiles ---------------------------------------------

def test_kvm_p_max_on_mbench_point_files_equals_the_analytic_profiles():
    """S1002_MBench_v3_wheel / UIC60_MBench_v3_rail_canted1in40 (point data) against S1002 / 60E1 1:40
    (analytic): p_max within 2 % on tread poses with the C2 representation (measured: <= 0.7 %); the
    polyline evaluation of the same files is off by up to 5.7 %."""
    wa, ra = load_wheel("S1002"), load_rail("60E1")  # 60E1 canted 1:40 by the track (TrackSetup.cant_rad)
    wm, rm = load_wheel("S1002_MBench_v3_wheel"), load_rail("UIC60_MBench_v3_rail_canted1in40")
    ref = _p_max(wa, ra, TREAD_POSES)
    c2 = _p_max(wm, rm, TREAD_POSES) / ref - 1
    poly = _p_max(_polyline(wm), _polyline(rm), TREAD_POSES) / ref - 1
    assert np.abs(c2).max() < 0.02, c2
    assert np.abs(poly).max() > 0.03, poly


def test_p_max_along_a_fine_sweep_on_a_measured_wheel_has_no_polyline_spikes():
    """measured_wheel_Car7216 on 60E1 1:40, Y = -6 .. 4 mm every 0.05 mm, yaw 0, KVM on a 0.2 mm grid:
    the spike measure ``_spike`` is 3.5 % with the polyline and 0.6 % with the C2 representation
    (docs/profiles.md); the fast model mkp-yaw (slopes only) shows ~1 % either way."""
    w, r = load_wheel("measured_wheel_Car7216"), load_rail("60E1")
    poses = [(y, 0.0) for y in np.round(np.arange(-6.0, 4.0001, 0.05), 3)]
    c2 = _spike(_p_max(w, r, poses, grid_mm=0.2))
    poly = _spike(_p_max(_polyline(w), r, poses, grid_mm=0.2))
    assert c2 < 0.015 and poly > 0.025, (c2, poly)


def test_kvm_p_max_on_mbench_files_against_the_independent_kalker_solver():
    """The shared CONTACT figures (test/data, a copy of the shared reference; single tread patch: Y = -6 .. 3 mm,
    yaw 0 ..
    0.05) on the same MBench files: KVM's p_max with the C2 representation has a median error of
    +0.4 % (polyline: +3.3 %; the issue measured +4 % on the wider set).  Placement here is
    ``rigid_contact`` + 0.08 mm (the reference places without roll), so single rows differ by the
    placement too (one row by 5 % in force with either evaluation): medians are compared."""
    import csv
    from pathlib import Path

    ref_csv = Path(__file__).resolve().parent / "data" / "contact_frictionless_right_wheel.csv"  # test/data/README.md
    cases = {}
    with open(ref_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            if row["set"] == "P1_right" and float(row["y_ws_mm"]) <= 3.0:
                cases[(float(row["y_ws_mm"]), float(row["yaw_rad"]))] = float(row["max_pressure_MPa"])
    assert len(cases) >= 12
    poses, ref = list(cases), np.array(list(cases.values()))
    wm, rm = load_wheel("S1002_MBench_v3_wheel"), load_rail("UIC60_MBench_v3_rail_canted1in40")
    c2 = np.median(_p_max(wm, rm, poses) / ref - 1)
    poly = np.median(_p_max(_polyline(wm), _polyline(rm), poses) / ref - 1)
    assert abs(c2) < 0.015 and poly > 0.025, (c2, poly)
