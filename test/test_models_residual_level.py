"""The residual-level rule of ``mkp-yaw-3d`` (decision 11 of docs/model-notes.md, ``mkp_levels.mkp_solve``): a
single-basin patch whose own pressure leaves the surfaces overlapping outside it is solved again at a raised
virtual-penetration level.  Hertzian gaps are untouched, the flat tread-to-flange transitions that the constant
eps misses are corrected against KVM, the rule is continuous in the pose, the published models do not use it,
the hot path carries it.  Approach 0.08 mm, rigid contact, 60E1 1:40."""
import math

import numpy as np
import pytest

from mkpyaw_ros import contact, metrics
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.geometry.mainaxis import MainAxis
from mkpyaw_ros.geometry.table import ContactTable, TabulatedGeometry
from mkpyaw_ros.geometry.track import TrackSetup, parse_cant
from mkpyaw_ros.models import mkp_core, mkp_levels, mkp_yaw_3d
from mkpyaw_ros.models.hot_path import W_N, HotPath
from mkpyaw_ros.materials import STEEL
from mkpyaw_ros.models.mkp_solver import _legendre
from mkpyaw_ros.models.wheel import ModelOptionError
from mkpyaw_ros.profiles.core import load_rail, load_wheel

DELTA = 0.08


def _geometry(wheel: str) -> ContactGeometry:
    w, r = load_wheel(wheel), load_rail("60E1")
    return ContactGeometry(w, w, r, r)


@pytest.fixture(scope="module")
def s1002():
    return _geometry("S1002")


@pytest.mark.parametrize("R_y_mm", [50.0, 300.0, 600.0, 1600.0, 20000.0, 100000.0])
@pytest.mark.parametrize("kappa", [0.0, 0.5])
def test_hertzian_gaps_are_left_as_they_are(R_y_mm, kappa):
    # f = y^2 / (2 R_y) with x_d = kappa y, R_w = 430 mm: the eps = 0.5 patch relieves the whole overlap (r <= 0
    # measured on every one), so the variant equals its rule switched off bit for bit
    half = max(15.0, 1.6 * math.sqrt(2.0 * R_y_mm * DELTA))
    y = np.arange(-half, half + 1e-9, 0.05)
    ax = MainAxis(y, kappa * y, y * y / (2.0 * R_y_mm), np.full_like(y, 430.0))
    on = mkp_yaw_3d.solve_axis(ax, DELTA)
    off = mkp_yaw_3d.solve_axis(ax, DELTA, residual_level=False)
    assert (on.normal_force_N, on.max_pressure_MPa, on.area_mm2) == (off.normal_force_N, off.max_pressure_MPa,
                                                                     off.area_mm2)
    assert on.patches[0].y_right_mm == off.patches[0].y_right_mm


# measured 2026-12-24 (mkp-yaw-3d against KVM, %): e_N off -> on; area error off -> on
#  S1002 (1.5, 0):        -6.85 -> -2.78;  -24.3 -> -12.4
#  S1002 (2.2, 0.05):     -8.85 -> -2.45;  -24.1 -> -8.1
#  hollow 0.72 (5.0, .025): -11.9 -> -7.19; -16.6 -> -2.3
@pytest.mark.parametrize("wheel,Y,psi,off_below,on_within", [("S1002", 1.5, 0.0, -0.05, 0.035),
                                                              ("S1002", 2.2, 0.05, -0.08, 0.035),
                                                              ("S1002-hollow-0.72", 5.0, 0.025, -0.10, 0.08)])
def test_flat_transition_gets_the_patch_kvm_finds(wheel, Y, psi, off_below, on_within, s1002):
    cg = s1002 if wheel == "S1002" else _geometry(wheel)
    g = cg.wheel(cg.rigid_contact(Y, psi), "right")
    k = contact.solve_wheel(g, "kvm", approach_mm=DELTA)
    on = metrics.compare_results(contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA), k.kvm)
    off = metrics.compare_results(contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, residual_level=False),
                                  k.kvm)
    assert off.force_error < off_below                # the constant eps misses the flat side of the gap
    assert abs(on.force_error) < on_within
    assert abs(on.area_error) < 0.6 * abs(off.area_error)
    assert on.overlap_patch > off.overlap_patch


def test_residual_is_measured_outside_the_patch(s1002):
    # the rule's measure itself, on the main axis (R_w / cos(theta)): at the flat transition the eps-patch
    # leaves an overlap beyond its edge (12 um of 80 at a quarter of the flat side's tail), on the Hertz-like
    # tread (Y = 4) none above the tolerance
    out = {}
    for Y in (1.5, 4.0):
        ax = s1002.wheel(s1002.rigid_contact(Y, 0.0), "right").main_axis
        meta, strips, _, coefs = mkp_core.mkp_core(
            ax.y_mm, ax.xd_mm, ax.f_mm, np.array(ax.R_mm), DELTA, 0.5, True, True, True, False, -16.0, 1, 200,
            True, 5, *_legendre(8), STEEL.E_star_MPa, np.zeros(0))
        assert meta.shape[0] == 1
        out[Y] = mkp_levels.residual_interpenetration(ax.y_mm, ax.xd_mm, ax.f_mm, DELTA, meta, strips, coefs, True,
                                                    5, 0.0)
    assert out[1.5] > 0.008 and out[4.0] < mkp_levels.RESIDUAL_TOLERANCE * DELTA


def test_split_solve_is_the_whole_solve(s1002):
    # mkp_solve computes the first solution's force, area and p_max (mkp_finish) only when it keeps it: on a pose
    # the rule re-solves (Y = 1.5) and one it keeps (Y = 4), the result is mkp_core's at the level it ends on
    # (to the last bits only: fastmath code inlined into different callers may round a sum differently; the small
    # Legendre coefficients of I carry the rounding of the largest, so the tolerance is relative to the array's largest)
    for Y, resolves in ((1.5, True), (4.0, False)):
        ax = s1002.wheel(s1002.rigid_contact(Y, 0.0), "right").main_axis
        a = (ax.y_mm, ax.xd_mm, ax.f_mm, np.array(ax.R_mm), DELTA)
        o = (True, True, True, False, -16.0, 1, 200, True, 5, *_legendre(8), STEEL.E_star_MPa, np.zeros(0))
        part = mkp_core.mkp_patches(*a, 0.5, *o)
        assert part[0].shape[0] == 1 and part[0][0, mkp_core.M_N] == 0.0 and part[0][0, mkp_core.M_PMAX] == 0.0
        mkp_core.mkp_finish(a[0], a[2], a[3], DELTA, True, _legendre(8)[1], STEEL.E_star_MPa, *part)
        whole = mkp_core.mkp_core(*a, 0.5, *o)
        for x, y in zip(part, whole):
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=1e-14 * np.abs(y).max(initial=0.0))
        solved = mkp_levels.mkp_solve(*a, 0.5, 1.0, *o)
        r = mkp_levels.residual_interpenetration(*a[:3], DELTA, part[0], part[1], part[3], True, 5,
                                                 mkp_levels.RESIDUAL_TOLERANCE * DELTA)
        assert (r > 0.0) == resolves
        level = min(0.5 * (1.0 + r / DELTA), 1.0) if resolves else 0.5
        for x, y in zip(solved, mkp_core.mkp_core(*a, level, *o)):
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=1e-14 * np.abs(y).max(initial=0.0))
        assert (solved[0][0, mkp_core.M_N] > whole[0][0, mkp_core.M_N]) == resolves


def test_split_solve_of_an_axis_without_patches():
    # an axis whose gap never drops below the level: no patch from mkp_patches, mkp_finish and mkp_solve accept
    # the empty solution
    y = np.arange(-5.0, 5.0 + 1e-9, 0.05)
    a = (y, np.zeros_like(y), np.full_like(y, 0.5), np.full_like(y, 430.0), 0.08)
    o = (True, True, True, False, -16.0, 1, 200, True, 5, *_legendre(8), STEEL.E_star_MPa, np.zeros(0))
    part = mkp_core.mkp_patches(*a, 0.5, *o)
    assert part[0].shape[0] == 0 and part[1].shape[0] == 0
    mkp_core.mkp_finish(y, a[2], a[3], 0.08, True, _legendre(8)[1], STEEL.E_star_MPa, *part)
    assert mkp_levels.mkp_solve(*a, 0.5, 1.0, *o)[0].shape[0] == 0


def test_rule_is_continuous_along_the_transition(s1002):
    # S1002, yaw 0, Y = 0.8 ... 2.6 mm every 0.02 mm: where the rule starts and stops acting the force follows
    # the rule-off force without a step: the ratio on / off changes by <= 0.23 % per 0.01 mm (measured)
    ratio = []
    for Y in np.arange(0.8, 2.6 + 1e-9, 0.02):
        g = s1002.wheel(s1002.rigid_contact(float(Y), 0.0), "right")
        on = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA).normal_force_N
        off = contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, residual_level=False).normal_force_N
        ratio.append(on / off)
    ratio = np.array(ratio)
    assert ratio.min() >= 1.0 - 1e-12 and ratio.max() > 1.05          # it acts, and only ever raises the level
    assert np.abs(np.diff(ratio)).max() < 0.006


def test_published_models_do_not_use_it_and_bad_values_are_refused(s1002):
    g = s1002.wheel(s1002.rigid_contact(1.5, 0.0), "right")
    for model in ("mkp-yaw", "mkp"):
        a = contact.solve_wheel(g, model, approach_mm=DELTA)
        b = contact.solve_wheel(g, model, approach_mm=DELTA, residual_level=False)
        c = contact.solve_wheel(g, model, approach_mm=DELTA, residual_level=True)
        assert a.normal_force_N == b.normal_force_N
        assert c.normal_force_N > 1.03 * a.normal_force_N      # the option works for them too
    for bad in ("yes", 1.0):
        with pytest.raises(ModelOptionError, match="residual_level"):
            contact.solve_wheel(g, "mkp-yaw-3d", approach_mm=DELTA, residual_level=bad)


def test_prescribed_load_meets_the_load_with_the_rule(s1002):
    g = s1002.wheel(s1002.rigid_contact(1.5, 0.0), "right")
    r = contact.solve_wheel(g, "mkp-yaw-3d", wheel_load_N=80e3)
    assert contact.vertical_load_N(r) == pytest.approx(80e3, rel=2e-4)


def test_hot_path_carries_the_rule(s1002):
    # the table's hot path (models/hot_path.py) against the direct path where the rule acts: N within the
    # table's 0.5 % (docs/table.md), and both 3 % above the rule switched off
    cg = ContactGeometry("S1002", "S1002", "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:40")))
    tg = TabulatedGeometry(cg, ContactTable.build(cg))
    hp = HotPath(tg, "mkp-yaw-3d", fixed_approach_mm=DELTA, mode="fixed_approach")
    hp_off = HotPath(tg, "mkp-yaw-3d", fixed_approach_mm=DELTA, mode="fixed_approach", residual_level=False)
    pose = cg.rigid_contact(1.5, 0.0)
    P = (pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad)
    assert hp.step(*P) and hp_off.step(*P)
    direct = contact.solve_wheel(cg.wheel(pose, "right"), "mkp-yaw-3d", approach_mm=DELTA).normal_force_N
    n_on, n_off = hp.result["right"][W_N], hp_off.result["right"][W_N]
    assert n_on == pytest.approx(direct, rel=5e-3)
    assert n_on > 1.03 * n_off
