"""Contact table (geometry/table.py, table_kernel.py) and the wheelset hot path (models/hot_path.py)
against the direct path: accuracy over the paper's grid, exactness at the nodes, continuity, roll, cache
keys and files, bad input, the CDR bytes.  docs/table.md."""
from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from mkpyaw_ros.contact import PER_PATCH_PLANE_MODELS, solve_wheel
from mkpyaw_ros.engine.convert import wheel_to_si
from mkpyaw_ros.errors import MkpyawError
from mkpyaw_ros.geometry import table_kernel as K
from mkpyaw_ros.geometry.contact_geometry import ContactGeometry, WheelGeometry
from mkpyaw_ros.geometry.locus import locus_points, normal_angle
from mkpyaw_ros.geometry.locus_window import RAIL_BLOCK, _blocks_min, rail_block_min, segment_stats, window_scan
from mkpyaw_ros.geometry.table import (ContactTable, TabulatedGeometry, TableError, TableGrid, cached_table,
                                       table_key)
from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, WheelsetSetup, parse_cant
from mkpyaw_ros.materials import Material, MaterialPair
from mkpyaw_ros.models.hot_path import (N_PATCH, N_WHEEL, PER_REGION_MODELS, W_APPROACH, W_N, W_NP, W_PMAX, W_STATUS,
                                        HotPath)
from mkpyaw_ros.results import ContactStatus
from mkpyaw_ros.session import cdr

DELTA = 0.08
# least share of the grid poses on the hot path for MODEL (docs/table.md, "Two contact regions": measured 0.89 /
# 0.65 with two-point poses, 0.76 / 0.40 with one contact point only; the rest falls back: zone-merged groups,
# patch orders a prescribed approach leaves to rounding, flange climbing), and of the poses with one point
SHARE_S1002, SHARE_CAR7216 = 0.85, 0.6
SHARE_ONE_S1002, SHARE_ONE_CAR7216 = 0.7, 0.35
MODEL = "mkp-yaw-3d"     # the model the table serves (R(y) from the 3-D gap's curvature)
HEADER = cdr.ENCAPSULATION + b"\x05\x00\x00\x00\x07\x00\x00\x00\x06\x00\x00\x00track\x00"
TRACK = TrackSetup(cant_rad=parse_cant("1:40"))


def _setup(wheel: str):
    cg = ContactGeometry(wheel, wheel, "60E1", "60E1", TRACK)
    tg = TabulatedGeometry(cg, ContactTable.build(cg))
    return cg, tg, HotPath(tg, MODEL, fixed_approach_mm=DELTA, mode="fixed_approach")


@pytest.fixture(scope="module")
def s1002():
    return _setup("S1002")


@pytest.fixture(scope="module")
def car7216():
    return _setup("measured_wheel_Car7216")


def _compare_grid(cg, hp, Ys, psis):
    """Worst relative N and p_max error, worst patch-edge error (mm) of the hot path against the direct path
    ``contact.solve_wheel(geom, hp.model, approach_mm=DELTA)`` (both wheels, rigid contact), with their cases;
    the share of poses on the hot path, the share served with one contact point per wheel (what the hot path
    served before two-point poses), the number of sliver cases.  A pose the hot path refuses must be one
    the direct path solves region by region (more than one locus minimum) or one with a message.  Per patch:
    edges, force and force vector (``engine.convert.wheel_to_si``; for two regions each along its own normal)."""
    worst = {"N": (0.0, None), "p": (0.0, None), "edge": (0.0, None), "p_sliver": (0.0, None), "F": (0.0, None),
             "N_two": (0.0, None)}
    served = total = slivers = one = 0
    for Y in Ys:
        for psi in psis:
            pose = cg.rigid_contact(float(Y), float(psi))
            total += 1
            if not hp.step(pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad):
                geoms = [cg.wheel(pose, s) for s in ("left", "right")]
                direct = [solve_wheel(g, hp.model, approach_mm=DELTA) for g in geoms]
                assert any(r.message or r.status != ContactStatus.OK for r in direct) or (
                    hp.model in PER_REGION_MODELS and any(len(g.contact_points) > 1 for g in geoms)), (Y, psi)
                continue
            served += 1
            geoms = [cg.wheel(pose, s) for s in ("left", "right")]
            two = any(len(g.contact_points) > 1 for g in geoms)
            one += not two
            for side, g in zip(("left", "right"), geoms):
                r = solve_wheel(g, hp.model, approach_mm=DELTA)
                res = hp.result[side]
                si = wheel_to_si(r, side)
                assert int(res[W_STATUS]) == si.status, (Y, psi, side)
                assert int(res[W_NP]) == len(r.patches), (Y, psi, side)
                if not r.patches:
                    continue
                case = (round(float(Y), 3), round(float(psi), 4), side)
                # p_max of a sliver patch (< 0.1 mm wide, < 1 % of the force) hangs on the curvature of a
                # measured flange between profile points (docs/table.md): reported apart
                pk = max(r.patches, key=lambda q: q.max_pressure_MPa)
                sliver = pk.y_right_mm - pk.y_left_mm < 0.1 and pk.normal_force_N < 0.01 * r.normal_force_N
                ep = abs(res[W_PMAX] / (r.max_pressure_MPa * 1e6) - 1.0)
                slivers += sliver and ep > 0.01
                dN = abs(res[W_N] / r.normal_force_N - 1.0)
                for k, v in (("N", dN), ("p_sliver" if sliver else "p", ep), ("N_two", dN if two else 0.0)):
                    if v > worst[k][0]:
                        worst[k] = (v, case)
                for i, (p, q) in enumerate(zip(r.patches, si.patches)):
                    b = N_WHEEL + i * N_PATCH
                    e = max(abs(res[b + 14] - p.y_left_mm), abs(res[b + 15] - p.y_right_mm))
                    if e > worst["edge"][0]:
                        worst["edge"] = (e, case)
                    # force vector of the patch (track frame, N) against the wheel's force: 0.5 %
                    eF = max(abs(res[b + 10 + c] - q.force_N[c]) for c in range(3)) / r.normal_force_N
                    if eF > worst["F"][0]:
                        worst["F"] = (eF, case)
    return worst, served / total, one / total, slivers


def test_hot_path_equals_direct_on_the_paper_grid(s1002):
    cg, _, hp = s1002
    worst, share, one, slivers = _compare_grid(cg, hp, np.round(np.arange(-6.0, 6.0001, 0.05), 4),
                                               np.round(np.arange(0.0, 0.05001, 0.005), 4))
    print(f"S1002 {MODEL} worst (value, (Y, psi, side)):", worst, "share on the hot path", share,
          "of it with one contact point per wheel", one)
    assert worst["N"][0] <= 0.005 and worst["p"][0] <= 0.01 and worst["edge"][0] <= 0.1, worst
    assert worst["F"][0] <= 0.005 and worst["N_two"][0] > 0.0, worst     # two-point poses served and compared
    # the rest (zone-merged groups, ties of the patch order, flange climbing messages): the general path
    assert slivers == 0 and share > SHARE_S1002 and one > SHARE_ONE_S1002 and share > one + 0.05


def test_published_model_on_the_hot_path_is_the_direct_one(s1002):
    """"mkp-yaw" as published (R = R_w / cos(theta_c), one plane) needs no table: the same numbers as the
    direct path to rounding, on every pose of the grid without a message (two-point contact included)."""
    cg, tg, _ = s1002
    hp = HotPath(tg, "mkp-yaw", fixed_approach_mm=DELTA, mode="fixed_approach")
    worst, share, _, slivers = _compare_grid(cg, hp, np.round(np.arange(-6.0, 6.0001, 0.25), 4),
                                             np.round(np.arange(0.0, 0.05001, 0.01), 4))
    print("S1002 mkp-yaw worst (value, (Y, psi, side)):", worst, "share on the hot path", share)
    assert worst["N"][0] <= 1e-6 and worst["p"][0] <= 1e-6 and worst["edge"][0] <= 1e-6, worst
    assert slivers == 0 and share > 0.9


def test_approach_beyond_the_threshold_searches_deeper(s1002):
    """Approach 0.3 mm > the 0.1 mm multi-point threshold: the direct path searches the contact points up to
    twice the approach (geometry.regions); the hot path too.  Served poses: one region, the direct numbers;
    some poses with ONE point at 0.1 mm fall back (a second point within 0.6 mm)."""
    cg, tg, _ = s1002
    D = 0.3
    hp = HotPath(tg, MODEL, fixed_approach_mm=D, mode="fixed_approach")
    served = deeper = 0
    for Y in np.arange(-6.0, 6.001, 0.5):
        for psi in (0.0, 0.02, 0.04):
            pose = cg.rigid_contact(float(Y), psi)
            geoms = [cg.wheel(pose, s) for s in ("left", "right")]
            if not hp.step(pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad):
                deeper += all(len(g.contact_points) == 1 and not g.message for g in geoms)
                continue
            served += 1
            for side, g in zip(("left", "right"), geoms):
                assert len(g.regions(D)) == 1, (Y, psi, side)
                r = solve_wheel(g, MODEL, approach_mm=D)
                assert hp.result[side][W_N] == pytest.approx(r.normal_force_N, rel=1e-4), (Y, psi, side)
    print("approach 0.3 mm: served", served, "of", 25 * 3, "; fallbacks from the deeper search", deeper)
    assert served > 30 and deeper > 0


@pytest.mark.parametrize("wheel, dz, Ys", [("S1002", 0.3, np.arange(-6.0, 6.001, 0.5)),
                                           ("S1002-hollow-0.72", 0.2, np.arange(-3.0, 3.001, 0.5))])
def test_penetration_beyond_the_threshold_searches_deeper(wheel, dz, Ys):
    """Mode "penetration" with the wheel dz below rigid contact (its own approach beyond the 0.1 mm threshold):
    the hot path's analysis searches the contact points within twice that approach in the same pass
    (``locus.wheel_kernel``'s deep) where the general path searches again (geometry.regions); served poses have
    the direct path's regions and numbers.  On the worn wheel a second point lies between the threshold and
    twice the approach on several poses (a search at the threshold alone solves one region there)."""
    cg = ContactGeometry(wheel, wheel, "60E1", "60E1", TRACK)
    hp = HotPath(TabulatedGeometry(cg, cached_table(cg)[0]), MODEL)
    served = two = 0
    for Y in Ys:
        for psi in (0.0, 0.02, 0.04):
            rc = cg.rigid_contact(float(Y), psi)
            pose = WheelsetPose(float(Y), rc.vertical_mm + dz, rc.roll_rad, psi)
            if not hp.step(pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad):
                continue
            served += 1
            for side in ("left", "right"):
                r = solve_wheel(cg.wheel(pose, side), MODEL)
                two += len(r.patches) > 1
                assert int(hp.result[side][W_NP]) == len(r.patches), (Y, psi, side)
                assert hp.result[side][W_N] == pytest.approx(r.normal_force_N, rel=1e-4), (Y, psi, side)
    print(wheel, dz, "mm: served", served, "of", 3 * len(Ys), "; two-patch wheels", two)
    assert served > 0.8 * 3 * len(Ys) and two > 0


def test_per_region_models_agree_with_the_dispatcher():
    """The hot path's own list of region-by-region models is contact.PER_PATCH_PLANE_MODELS among its models."""
    assert PER_REGION_MODELS == PER_PATCH_PLANE_MODELS & {"mkp-yaw-3d", "mkp-yaw", "mkp"}


def test_two_region_fallback_happens_where_it_must(s1002):
    """Every pose the hot path refuses on the S1002 grid (prescribed approach) has a wheel the compiled region
    rules do not reproduce: a message, more than two contact points, a group joined by CONTACT's zone rule
    (solved in a weighted plane), or a combined group or one region whose patch order the general path leaves
    to a last-bit equality; such two-point fallbacks exist.  Mode "penetration" serves the hunting cycle of
    benchmarks/bench_table_node.py (lateral 5 sin, yaw 0.01 cos, 0.1 mm below rigid contact) whole."""
    from mkpyaw_ros.geometry.regions import regions

    cg, tg, hp = s1002
    two_point_fallbacks = 0
    for Y in np.arange(-6.0, 6.001, 0.25):
        for psi in (0.0, 0.02, 0.04):
            pose = cg.rigid_contact(float(Y), psi)
            if hp.step(pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad):
                continue
            geoms = [cg.wheel(pose, s) for s in ("left", "right")]
            other = two = False
            for g in geoms:
                r = solve_wheel(g, MODEL, approach_mm=DELTA)
                other = other or bool(r.message) or r.status != ContactStatus.OK or len(g.contact_points) > 2
                rg = regions(g, DELTA, zone_merge=True) if len(g.contact_points) == 2 else []
                two = two or any(getattr(q, "zone_region", False) for q in rg) or (len(rg) == 1 and len(r.patches) > 1)
            assert other or two, (Y, psi)
            two_point_fallbacks += two
    assert two_point_fallbacks > 0
    hpp = HotPath(tg, MODEL)
    served = 0
    for k in range(40):
        Y, psi = 5.0 * math.sin(2 * math.pi * k / 40), 0.01 * math.cos(2 * math.pi * k / 40)
        rc = cg.rigid_contact(Y, psi)
        pose = WheelsetPose(Y, rc.vertical_mm + 0.1, rc.roll_rad, psi)
        served += hpp.step(Y, pose.vertical_mm, pose.roll_rad, psi)
        for side in ("left", "right"):
            r = solve_wheel(cg.wheel(pose, side), MODEL)
            assert int(hpp.result[side][W_NP]) == len(r.patches)
            assert hpp.result[side][W_N] == pytest.approx(r.normal_force_N, rel=1e-4), (Y, psi, side)
    assert served == 40


def test_hot_path_equals_direct_on_a_measured_wheel(car7216):
    cg, _, hp = car7216
    worst, share, one, slivers = _compare_grid(cg, hp, np.round(np.arange(-6.0, 6.0001, 0.1), 4),
                                               np.round(np.arange(0.0, 0.05001, 0.005), 4))
    print(f"Car7216 {MODEL} worst (value, (Y, psi, side)):", worst, "share on the hot path", share,
          "of it with one contact point per wheel", one, "sliver cases", slivers)
    assert worst["N"][0] <= 0.005 and worst["p"][0] <= 0.01 and worst["edge"][0] <= 0.1, worst
    assert worst["F"][0] <= 0.005 and worst["N_two"][0] > 0.0, worst
    assert slivers <= 2 and worst["p_sliver"][0] <= 0.05 and share > SHARE_CAR7216 and one > SHARE_ONE_CAR7216
    assert share > one + 0.1


@pytest.mark.parametrize("model", [MODEL, "mkp-yaw"])
def test_penetration_mode_and_yaw_between_nodes(s1002, model):
    """Approach from the pose (Z lowered; 0.15 mm: deeper than the multi-point threshold), yaw and roll
    between table nodes, negative yaw."""
    cg, tg, _ = s1002
    hp = HotPath(tg, model)
    for Y, psi, dz, dphi in [(2.3, 0.0237, 0.06, 0.0), (-3.1, -0.0412, 0.1, 3e-4), (4.9, 0.0183, 0.05, -2e-4),
                             (1.5, 0.011, 0.15, 0.0), (0.0, 0.05, 0.2, 0.0)]:
        rc = cg.rigid_contact(Y, psi)
        pose = WheelsetPose(Y, rc.vertical_mm + dz, rc.roll_rad + dphi, psi)
        assert hp.step(Y, pose.vertical_mm, pose.roll_rad, psi)
        for side in ("left", "right"):
            r = solve_wheel(cg.wheel(pose, side), model)
            assert hp.result[side][W_N] == pytest.approx(r.normal_force_N, rel=1e-4), (Y, psi, side)


def test_approach_limit_is_not_served(s1002):
    """``max_approach_mm``: a pose where a wheel's approach reaches it is not served (the general path
    answers OUT_OF_RANGE); below it the results are those without a limit, to the bit."""
    cg, tg, _ = s1002
    free, lim = HotPath(tg, MODEL), HotPath(tg, MODEL, max_approach_mm=0.1)
    rc = cg.rigid_contact(2.3, 0.0237)
    below = (2.3, rc.vertical_mm + 0.06, rc.roll_rad, 0.0237)
    assert free.step(*below) and lim.step(*below)
    for side in ("left", "right"):
        assert np.array_equal(free.result[side], lim.result[side])
    beyond = (2.3, rc.vertical_mm + 0.15, rc.roll_rad, 0.0237)
    assert free.step(*beyond) and max(free.result[s][W_APPROACH] for s in ("left", "right")) * 1e3 >= 0.1
    assert not lim.step(*beyond)
    assert lim.encode(HEADER, b"ws", 1, *beyond) is None


def test_vehicle_batch_equals_one_wheelset_at_a_time(s1002):
    """``hot_vehicle.VehicleBatch``: the elements of one compiled call are the bytes ``HotPath.encode_into``
    writes wheelset by wheelset (computation_time aside), the loop stops at a pose the hot path does not
    serve and goes on from the next one; each element's computation time is the one in its bytes, timed
    by the compiled clock between perf_counter readings."""
    from time import perf_counter

    from numba import njit

    from mkpyaw_ros.models.clock import PERF_COUNTER_IS_MONOTONIC, monotonic_s
    from mkpyaw_ros.models.hot_vehicle import BATCH_CLOCK, VehicleBatch

    assert PERF_COUNTER_IS_MONOTONIC == BATCH_CLOCK == sys.platform.startswith("linux")
    now = njit(lambda: monotonic_s())
    t1 = perf_counter()
    c = now()
    assert t1 <= c <= perf_counter()
    cg, tg, _ = s1002
    hp = HotPath(tg, MODEL)
    ids = [b"ws1", b"wheelset_2", b"w3", b"ws_4"]       # prefixes of different lengths
    poses = []
    for Y, psi, dz in ((2.3, 0.0237, 0.06), (-3.1, -0.0412, 0.1), (80.0, 0.0, 0.1), (4.9, 0.0183, 0.05)):
        rc = cg.rigid_contact(min(Y, 6.0), psi)
        poses.append((Y, rc.vertical_mm + dz, rc.roll_rad, psi))
    header = HEADER[4:]
    b = VehicleBatch(hp, ids)
    for k, p in enumerate(poses):
        b.poses[k] = p
        b.seqs[k] = 10 + k
    buf = np.zeros(8 * 4096, np.uint8)
    t0 = perf_counter()
    assert b.into(buf, 28, header, 0, 4, t0) == 2         # the third pose is outside the table
    ends = b.ends[:2].tolist()
    assert b.into(buf, ends[1] + (-ends[1]) % 4, header, 3, 4, perf_counter()) == 4
    assert 0.0 < b.out[0, 0] and b.out[0, 0] + b.out[1, 0] <= perf_counter() - t0
    ref = np.zeros_like(buf)
    starts = [28, ends[0] + (-ends[0]) % 4, None, ends[1] + (-ends[1]) % 4]
    for k in (0, 1, 3):
        end = hp.encode_into(ref, starts[k], header, ids[k], 10 + k, *poses[k])
        assert end == b.ends[k]
        at = starts[k] + len(header) + len(hp.prefix(ids[k], len(header) % 4))
        at += (4 - at) % 8
        got = buf[starts[k]:end].copy()
        assert got[at - starts[k]:at - starts[k] + 8].view(np.float64)[0] == b.out[k, 0]
        got[at - starts[k]:at - starts[k] + 8] = 0
        assert bytes(got) == bytes(ref[starts[k]:end]), k
    assert (b.out[3, 1], b.out[3, 3]) == (hp.result["left"][W_STATUS], hp.result["right"][W_STATUS])
    assert not hp.step(*poses[2])
    # bad input: a NaN pose is declined like any unserved one; indices, offsets and buffers the compiled loop
    # could run past are refused before it; an empty batch does nothing
    b.set(1, math.nan, poses[1][1], 0.0, 0.0, 11)
    assert b.into(buf, 28, header, 0, 4, perf_counter()) == 1
    for k0, k1, pos, bad in ((0, 5, 0, buf), (2, 1, 0, buf), (-1, 2, 0, buf), (0, 1, -4, buf),
                             (0, 4, 0, buf[:4 * 4096]), (0, 1, 0, buf.astype(np.float64)), (0, 1, 0, buf.tolist())):
        with pytest.raises(ValueError):
            b.into(bad, pos, header, k0, k1, perf_counter())
    assert VehicleBatch(hp, []).into(buf, 0, header, 0, 0, perf_counter()) == 0


@pytest.mark.parametrize("nr", [1, 2, 17, 33, 800, 6001])
def test_rail_block_min_gives_the_minimum_over_any_run_of_blocks(nr):
    """The sparse table of rail_block_min: _blocks_min over blocks ba ... bb is the minimum of the rail table
    over the nodes ba*RAIL_BLOCK ... (bb + 1)*RAIL_BLOCK (clipped at the table's end), exactly, for every run
    of a small table and random runs of a large one (the lower bound of window_scan)."""
    rng = np.random.default_rng(nr)
    rz = rng.normal(size=nr)
    rmin = rail_block_min(rz)
    nb = (nr - 1) // RAIL_BLOCK + 1
    assert rmin.size % nb == 0 and rmin.size // nb == int(math.log2(nb)) + 1
    runs = [(a, b) for a in range(nb) for b in range(a, nb)] if nb <= 40 else \
        [tuple(sorted(rng.integers(0, nb, 2))) for _ in range(2000)] + [(0, nb - 1), (nb - 1, nb - 1)]
    for ba, bb in runs:
        want = rz[ba * RAIL_BLOCK:(bb + 1) * RAIL_BLOCK + 1].min()
        assert _blocks_min(rmin, nb, ba, bb) == want, (ba, bb)


@pytest.mark.parametrize("wheel", ["S1002", "measured_wheel_Car7216"])
def test_window_scan_equals_a_scan_over_all_points(wheel):
    """The bounded window search (geometry/locus_window.py) returns the exact global min dz and the same
    range of points with dz <= min + reach (reach = max(approach, level, deep * approach) / cos(theta_0) +
    margin) as the locus over every profile point, on random poses (both
    modes of the approach, rigid contact and lifted / pressed wheels, yaw and roll also outside the
    table), and it skips most segments on S1002."""
    cg = ContactGeometry(wheel, wheel, "60E1", "60E1", TRACK)
    rng = np.random.default_rng(7)
    skipped = []
    for side in ("left", "right"):
        tb = cg._tables[side]
        prof, rz = tb.prof, tb.rail.z_mm
        seg = segment_stats(prof)
        rmin = rail_block_min(rz)
        lb, done = np.zeros(len(seg)), np.zeros(len(seg), np.int64)
        work, full = np.zeros((4, prof.shape[1])), np.zeros((4, prof.shape[1]))
        sg = -1.0 if side == "left" else 1.0
        for k in range(400):
            Y, psi = rng.uniform(-10.0, 10.0), rng.uniform(-0.07, 0.07)
            rc = cg.rigid_contact(Y, psi) if k % 3 == 0 else None
            Z = (rc.vertical_mm if rc else rng.uniform(-1.0, 1.0)) + rng.uniform(-0.5, 1.0)
            phi = rc.roll_rad + rng.uniform(-2e-3, 2e-3) if rc else rng.uniform(-0.012, 0.012)
            fixed = 0.08 if k % 2 else 0.0
            par = np.array([sg * Y, -tb.R0 + Z, sg * phi, sg * psi, tb.rail.y0_start_mm, tb.rail.step_mm])
            level, deep = (0.1, 2.0) if k % 4 < 2 else (0.0, 0.0)     # the hot path's, or the approach alone
            got = window_scan(prof, rz, par, work, seg, rmin, lb, done, fixed, 0.05, level, deep)
            locus_points(prof[0], prof[1], prof[2], *par, rz, *full)
            dz = full[3]
            best = dz.min()
            if not np.isfinite(best):
                assert got[0] == -1, (side, k)
                continue
            ct = math.cos(normal_angle(prof[2][np.argmin(dz)], par[2], par[3]))
            d = fixed if fixed > 0.0 else max(-best, 0.0) * ct
            reach = max(d, level, deep * d) / ct + 0.05
            idx = np.nonzero(dz <= best + reach)[0]
            # the reach is the same formula in numba (fastmath: contractions may differ by the CPU in the last
            # bit, 5e-17 on an AMD EPYC) and here: compared to 1e-12; indices and the minimum exactly
            assert got[:3] == (idx[0], idx[-1], best), (side, k, got, idx[[0, -1]], best)
            assert got[3] == pytest.approx(reach, rel=1e-12, abs=0.0), (side, k, got, reach)
            skipped.append(1.0 - done.mean())
    if wheel == "S1002":
        assert np.median(skipped) > 0.5


@pytest.mark.parametrize("wheel", ["S1002", "measured_wheel_Car7216"])
def test_axis_span_equals_the_whole_window_axis(wheel, s1002, car7216):
    """``HotPath(axis_span=True)`` against ``axis_span=False`` (the former layout): the same served / fallback
    decisions and patch counts and the same numbers on random poses (both modes of the approach, rigid contact
    and lifted / pressed wheels, roll off rigid contact) and on a grid of two-point poses whose combined groups
    (one plane) have minima exactly ``coupled_merge_mm`` apart (Car7216, Y 1.3 ... 2.4 mm).
    - The main axis built only where a lower bound of dz (linear part minus the largest Bessel term,
      ``locus._node_span``) allows f below the approach: one-plane wheels equal to the bit.
    - A combined group solved on its nodes f < d plus two: equal to rounding (the interpolation origin), the
      merge span counted in the whole restricted axis' step (without that, 1 patch instead of 2 there).
    A good part of the window's axis nodes is not built."""
    cg, tg, _ = s1002 if wheel == "S1002" else car7216
    rng = np.random.default_rng(11)
    pairs = [(HotPath(tg, MODEL, fixed_approach_mm=fx, axis_span=True),
              HotPath(tg, MODEL, fixed_approach_mm=fx, axis_span=False)) for fx in (DELTA, None)]
    poses = []
    for k in range(300):
        Y, psi = rng.uniform(-7.0, 7.0), rng.uniform(-0.055, 0.055)
        rc = cg.rigid_contact(Y, psi)
        poses.append((k % 2, Y, rc.vertical_mm + rng.uniform(-0.2, 0.3),
                      rc.roll_rad + (rng.uniform(-1e-3, 1e-3) if k % 3 == 0 else 0.0), psi))
    for Y in np.arange(1.3, 2.401, 0.05):
        for psi in (0.02, 0.03, 0.04, 0.05):
            for sgn in (-1.0, 1.0):
                rc = cg.rigid_contact(float(sgn * Y), psi)
                poses.append((1, float(sgn * Y), rc.vertical_mm + DELTA, rc.roll_rad, psi))
    served = exact = 0
    shares = []
    for mode, Y, Z, phi, psi in poses:
        span, whole = pairs[mode]
        ok = span.step(Y, Z, phi, psi)
        assert ok == whole.step(Y, Z, phi, psi), (mode, Y, psi)
        served += ok
        if not ok:
            continue
        for side in ("left", "right"):
            a, b = span.result[side], whole.result[side]
            assert a[W_NP] == b[W_NP], (mode, Y, psi, side)
            np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-12 * max(abs(b[W_N]), 1.0), err_msg=str((Y, psi)))
            exact += bool(np.array_equal(a, b))
            if a[W_NP] == 1:
                ax = span._part[side]["axis"]
                m = int(span._part[side]["info"][13])
                shares.append(float(np.isinf(ax[2, :m]).mean()))
    # most wheels to the bit; the combined groups (the grid) to rounding: the group crop ran
    assert served > 250 and served < exact < 2 * served, (served, exact)
    # median share of unbuilt nodes 0.37 (the window of WINDOW_MARGIN_MM; 0.4+ with the former, wider one)
    assert np.median(shares) > 0.25, np.median(shares)


@pytest.mark.parametrize("wheel", ["S1002", "measured_wheel_Car7216"])
def test_combined_groups_are_solved_on_the_window(wheel, s1002, car7216):
    """Two contact points the <4 mm / 4-8 mm rule combines (tread at Y ~ 0, tread + flange root at |Y| ~ 4-5.5
    mm) on the window (``hot_regions._one_plane`` with the group crop; before, every such wheel ran again on the
    whole profile): the same served decisions, patch counts and numbers to rounding as ``axis_span=False``,
    which solves every combined group on the whole profile's restricted axis (the general path's), in both
    modes of the approach; the window holds every wheel (no whole-profile run) where the reference needed
    dozens.  (Groups with two minima exactly ``coupled_merge_mm`` apart, whose merge span hangs on the whole
    axis' step, ``hot_regions._merge_span_matters``, still run on the whole profile: Car7216 at |Y| 1.3-2.4 mm,
    test_axis_span_equals_the_whole_window_axis' grid, 36 of 362 wheels.)"""
    cg, tg, _ = s1002 if wheel == "S1002" else car7216
    Ys = np.round(np.concatenate([np.arange(-1.0, 1.001, 0.1), np.arange(3.8, 5.601, 0.1),
                                  -np.arange(3.8, 5.601, 0.1)]), 3)
    for fx in (DELTA, None):
        lean = HotPath(tg, MODEL, fixed_approach_mm=fx)
        whole = HotPath(tg, MODEL, fixed_approach_mm=fx, axis_span=False)
        served = 0
        for Y in Ys:
            for psi in (0.0, 0.01, 0.02, 0.03, 0.05):
                rc = cg.rigid_contact(float(Y), psi)
                P = (float(Y), rc.vertical_mm + (0.1 if fx is None else 0.0), rc.roll_rad, psi)
                ok = lean.step(*P)
                assert ok == whole.step(*P), (fx, P)
                served += ok
                if ok:
                    for side in ("left", "right"):
                        a, b = lean.result[side], whole.result[side]
                        assert a[W_NP] == b[W_NP], (fx, P, side)
                        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-9 * max(abs(b).max(), 1.0),
                                                   err_msg=str((fx, P, side)))
        runs = sum(whole.whole_profile_runs.values())
        # measured 2026-12-22: 108 / 128 (S1002), 88 / 93 (Car7216) whole-profile runs of the reference; 0 here
        assert served > 150 and runs > 40, (served, runs)
        assert sum(lean.whole_profile_runs.values()) <= 0.05 * runs, (lean.whole_profile_runs, runs)


@pytest.mark.parametrize("wheel", ["S1002", "measured_wheel_Car7216"])
def test_window_margin_changes_nothing(wheel, s1002, car7216):
    """The window's margin (``hot_path.WINDOW_MARGIN_MM``: points with dz <= min + max(approach, threshold) /
    cos(theta_0) + margin) against a 1 mm margin (about five times the window the former rule, approach +
    0.3 mm, kept on the tread): the same served / fallback decisions, patch counts and numbers to rounding
    (the axis grid's origin), for "mkp-yaw-3d" in both modes of the approach and the published "mkp-yaw", on
    random poses (rigid contact, pressed wheels, roll off rigid contact, yaw to 0.055 rad); and the window is
    narrower than with the 1 mm margin on the tread."""
    cg, tg, _ = s1002 if wheel == "S1002" else car7216
    rng = np.random.default_rng(5)
    served = 0
    for model, fx in ((MODEL, DELTA), (MODEL, None), ("mkp-yaw", None)):
        lean = HotPath(tg, model, fixed_approach_mm=fx)
        wide = HotPath(tg, model, fixed_approach_mm=fx, window_margin_mm=1.0)
        for k in range(200):
            Y, psi = rng.uniform(-7.0, 7.0), rng.uniform(-0.055, 0.055)
            rc = cg.rigid_contact(Y, psi)
            Z = rc.vertical_mm + (rng.uniform(0.0, 0.25) if fx is None else 0.0)
            phi = rc.roll_rad + (rng.uniform(-1e-3, 1e-3) if k % 3 == 0 else 0.0)
            ok = lean.step(Y, Z, phi, psi)
            assert ok == wide.step(Y, Z, phi, psi), (model, fx, Y, psi)
            served += ok
            if ok:
                for side in ("left", "right"):
                    a, b = lean.result[side], wide.result[side]
                    assert a[W_NP] == b[W_NP], (model, fx, Y, psi, side)
                    np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-9 * max(abs(b).max(), 1.0),
                                               err_msg=str((model, fx, Y, psi, side)))
    assert served > 300, served     # of 600 (S1002 ~490, Car7216 ~400)
    rc = cg.rigid_contact(3.0, 0.0)
    for hp in (lean, wide):
        assert hp.step(3.0, rc.vertical_mm, rc.roll_rad, 0.0)
    assert lean._part["right"]["info"][13] < 0.8 * wide._part["right"]["info"][13]


def test_flat_side_lanes_are_the_split_rule():
    """models/kernel.py ``_sides`` (both sides of the near-field theta split as flat, padded lanes with the
    inline log, vectorised) is the split rule as written per node and side (the former loop with libm's
    log, written out here) to rounding, for the 8 / 5 / 3-node rules, targets inside and outside the
    strip, singular points inside the strip and clamped to the strip's ends (th0 = +-pi/2)."""
    from numba import njit

    from mkpyaw_ros.models import kernel as KN

    @njit(fastmath=True, error_model="numpy")
    def per_node(A, c, u1, u2, th0, w0, t, w):
        if u2 <= 0.0:
            u1, u2 = -u2, -u1
        s = np.zeros(2)
        for k in range(t.shape[0]):
            q = t[k] * t[k]
            wk = w[k] * 2.0 * t[k]
            for side in range(2):
                sp = (0.5 * math.pi if side == 0 else -0.5 * math.pi) - th0
                st = KN._sin_half_range(th0 + sp * q)
                X2 = max((A * st + c) ** 2, 1e-300)
                ct = math.sqrt(max(1.0 - st * st, 0.0))
                r1, r2 = math.sqrt(u1 * u1 + X2), math.sqrt(u2 * u2 + X2)
                L = math.log((u2 + r2) * (r1 - u1) / X2) if u1 < 0.0 else math.log((u2 + r2) / (u1 + r1))
                s[side] += wk * ct * (A * ct - w0) * L * abs(sp)
        return (s[0] + s[1]) * A

    rng = np.random.default_rng(5)
    worst = 0.0
    for lanes, t, w in ((KN._L8, KN._T8, KN._W8), (KN._L5, KN._T5, KN._W5), (KN._L3, KN._T3, KN._W3)):
        assert lanes.shape[1] % 4 == 0 and lanes.shape[1] >= 2 * t.size
        for k in range(3000):
            A = rng.uniform(0.5, 8.0)
            c = A * (rng.uniform(-1.5, 1.5) if k % 5 else rng.choice([-1.0, 1.0]))
            off, h = A * rng.uniform(-0.4, 0.4), A * rng.uniform(0.02, 0.5)
            u1, u2 = off - 0.5 * h, off + 0.5 * h
            th0 = math.asin(min(max(-c / A, -1.0), 1.0))
            w0 = math.sqrt(A * A - c * c) if abs(c) < A else 0.0
            ref = per_node(A, c, u1, u2, th0, w0, t, w)
            got = KN._sides(A, c, u1, u2, th0, w0, lanes)
            scale = A * A * abs(u2 - u1)       # the size of the strip integral (mm^2 per mm of v)
            worst = max(worst, abs(got - ref) / scale)
    assert worst < 1e-13, worst


def test_fast_log_is_within_one_ulp_of_numpy():
    """models/fastlog.py: ln(x) to <= 1 ulp over the whole float range (subnormals too) and libm's values
    at 0, inf, negative and NaN arguments; the far-field strip rule that uses it (models/kernel.py ``_far``,
    the 6-node rule padded with two weight-0 nodes) equals the same rule summed with numpy's log."""
    from numba import njit

    from mkpyaw_ros.models import kernel as KN
    from mkpyaw_ros.models.fastlog import fast_log

    @njit
    def apply(x, out):
        for i in range(x.size):
            out[i] = fast_log(x[i])

    rng = np.random.default_rng(3)
    x = np.concatenate([10.0 ** rng.uniform(-307.0, 308.0, 200_000), rng.uniform(0.5, 2.0, 100_000),
                        1.0 + rng.uniform(-1e-9, 1e-9, 10_000), [1.0, 2.0, 0.5, np.sqrt(0.5), np.sqrt(2.0),
                                                                  5e-324, 1e-310, 2.2250738585072014e-308,
                                                                  1.7976931348623157e308]])
    out = np.empty_like(x)
    apply(x, out)
    ref = np.log(x)
    assert np.all(np.abs(out - ref) <= np.spacing(np.abs(ref)))
    special = np.array([0.0, np.inf, -1.0, np.nan])
    apply(special, out[:4])
    assert out[0] == -np.inf and out[1] == np.inf and np.isnan(out[2]) and np.isnan(out[3])
    assert KN._CW6[6:].tolist() == [0.0, 0.0]
    for A, c, u1, u2 in ((5.0, 0.1, 1.6, 2.0), (2.0, -1.3, -9.0, -4.5), (0.7, 0.0, 0.3, 0.35)):
        for xk, wk in ((KN._CX4, KN._CW4), (KN._CX6, KN._CW6), (KN._CX8, KN._CW8), (KN._CX12, KN._CW12)):
            X2 = (A * xk + c) ** 2
            lo, hi = (u1, u2) if u2 > 0.0 else (-u2, -u1)
            want = np.sum(wk * np.log((hi + np.sqrt(hi * hi + X2)) / (lo + np.sqrt(lo * lo + X2)))) * A * A
            assert KN._far(A, c, u1, u2, xk, wk) == pytest.approx(want, rel=1e-14)


def test_table_is_exact_at_its_nodes_and_matches_the_newton_curvature(s1002):
    cg, tg, _ = s1002
    t = tg.table
    P, F = t.grid.yaw_nodes, t.grid.roll_nodes
    d, P0, dP, nP, F0, dF, nF, w0, wstep = tg.args("right")
    yw = cg._tables["right"].prof[0]
    out = np.empty(yw.size)
    for j, k in ((3, 4), (10, 10), (20, 15)):
        assert K.curvature_points(d, P0, dP, nP, F0, dF, nF, w0, wstep, float(P[j]), float(F[k]), yw, out)
        ref = d[j, k][::t.grid.refine]
        # exact up to the rounding of the node coordinates (weights 1 +- 1e-15)
        assert np.max(np.abs(out - ref)) <= 1e-9 * np.max(ref), (j, k, np.max(np.abs(out - ref)))
    # against the direct Newton solve at the axis points of a tread contact, at a node pose
    pose = WheelsetPose(2.0, 0.3, float(F[11]), float(P[17]))
    g = tg.wheel(pose, "right")
    a = g._axis_data
    m = a[2] < 0.3
    direct = WheelGeometry.gap_x_curvature(g, a[1][m], a[0][m], 3.0)
    assert np.allclose(g.gap_x_curvature(a[1][m], a[0][m], 3.0), direct, rtol=1e-5)


def test_interpolation_is_continuous_across_cells(s1002):
    cg, tg, _ = s1002
    d, P0, dP, nP, F0, dF, nF, w0, wstep = tg.args("left")
    yw = cg._tables["left"].prof[0]
    a, b = np.empty(yw.size), np.empty(yw.size)
    for psi, phi in ((P0 + 7 * dP, -0.0025), (0.0113, F0 + 12 * dF)):
        for dpsi, dphi in ((1e-10, 0.0), (0.0, 1e-10)):
            K.curvature_points(d, P0, dP, nP, F0, dF, nF, w0, wstep, psi - dpsi, phi - dphi, yw, a)
            K.curvature_points(d, P0, dP, nP, F0, dF, nF, w0, wstep, psi + dpsi, phi + dphi, yw, b)
            assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(a))   # a jump would be O(1e-2)


def test_roll_is_exact_and_matters(s1002):
    """A roll 2 mrad off rigid contact: the hot path follows the direct geometry, and the force differs
    from the rigid-roll force by much more than the table's error (roll cannot be ignored)."""
    cg, tg, hp = s1002
    rc = cg.rigid_contact(3.0, 0.02)
    forces = {}
    for dphi in (0.0, 2e-3):
        pose = WheelsetPose(3.0, rc.vertical_mm, rc.roll_rad + dphi, 0.02)
        hpp = HotPath(tg, MODEL)
        assert hpp.step(pose.lateral_mm, pose.vertical_mm + 0.08, pose.roll_rad, pose.yaw_rad)
        lowered = WheelsetPose(3.0, rc.vertical_mm + 0.08, rc.roll_rad + dphi, 0.02)
        r = solve_wheel(cg.wheel(lowered, "right"), MODEL)
        assert hpp.result["right"][W_N] == pytest.approx(r.normal_force_N, rel=1e-4)
        forces[dphi] = r.normal_force_N
    assert abs(forces[2e-3] / forces[0.0] - 1.0) > 0.05


def test_cache_key_changes_with_every_input():
    base = ContactGeometry("S1002", "S1002", "60E1", "60E1", TRACK)
    grid = TableGrid()
    k0 = table_key(base, grid)
    assert table_key(ContactGeometry("S1002", "S1002", "60E1", "60E1", TRACK), grid) == k0
    variants = [
        ContactGeometry("S1002", "measured_wheel_Car7216", "60E1", "60E1", TRACK),
        ContactGeometry("S1002", "S1002", "60E1", "UIC60_MBench_v3_rail_canted1in40", TRACK),
        ContactGeometry("S1002", "S1002", "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:20"))),
        ContactGeometry("S1002", "S1002", "60E1", "60E1", TrackSetup(gauge_mm=1437.0, cant_rad=parse_cant("1:40"))),
        ContactGeometry("S1002", "S1002", "60E1", "60E1", TRACK, WheelsetSetup(nominal_radius_mm=450.0)),
        ContactGeometry("S1002", "S1002", "60E1", "60E1", TRACK, WheelsetSetup(back_to_back_mm=1358.0)),
        ContactGeometry("S1002", "S1002", "60E1", "60E1", TRACK, wheel_step_mm=0.05),
    ]
    keys = {table_key(cg, grid) for cg in variants} | {k0}
    assert len(keys) == len(variants) + 1
    assert table_key(base, TableGrid(roll_rad=(-0.01, 0.01, 0.0005))) != k0
    m1 = MaterialPair(Material(G_GPa=82.0, nu=0.28), Material(G_GPa=82.0, nu=0.28))
    m2 = MaterialPair(Material(G_GPa=80.0, nu=0.28), Material(G_GPa=80.0, nu=0.28))
    assert len({k0, table_key(base, grid, m1), table_key(base, grid, m2)}) == 3


def test_files_are_atomic_and_never_overwritten(tmp_path, s1002):
    cg, tg, _ = s1002
    tab = tg.table
    path = tab.save(tmp_path / "t.npz")
    back = ContactTable.load(path, tab.key)
    assert back.key == tab.key and all(np.array_equal(back.sides[s], tab.sides[s]) for s in ("left", "right"))
    mtime, size = os.stat(path).st_mtime_ns, os.stat(path).st_size
    with pytest.raises(TableError):
        tab.save(path)
    user = tmp_path / "mine.npz"
    user.write_bytes(b"user data")
    with pytest.raises(TableError):
        tab.save(user)
    assert user.read_bytes() == b"user data" and os.stat(path).st_mtime_ns == mtime and os.stat(path).st_size == size
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".mkpyaw-table-")]   # no temporary left
    with pytest.raises(TableError, match="does not match"):
        ContactTable.load(path, "0" * 64)
    with pytest.raises(TableError):
        ContactTable.load(user)
    other = ContactGeometry("S1002", "S1002", "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:20")))
    with pytest.raises(TableError):
        TabulatedGeometry(other, back)
    # the cache: built once, then loaded; an unreadable file under the key's name is left as it is
    t1, how1 = cached_table(cg, cache_dir=tmp_path / "cache")
    t2, how2 = cached_table(cg, cache_dir=tmp_path / "cache")
    assert (how1, how2) == ("built", "loaded") and t2.key == t1.key
    (f,) = list((tmp_path / "cache").iterdir())
    f.write_bytes(b"broken")
    t3, how3 = cached_table(cg, cache_dir=tmp_path / "cache")
    assert how3 == "built" and f.read_bytes() == b"broken" and t3.key == t1.key


def test_cache_dir_that_is_not_a_directory_leaves_the_table_usable(tmp_path, monkeypatch):
    """A cache path that is a regular file, or under one, builds the table in memory and writes nothing;
    "" is the default cache (MKPYAW_CACHE_DIR here), never the working directory."""
    cg = ContactGeometry("S1002", "S1002", "60E1", "60E1")
    afile = tmp_path / "afile"
    afile.write_bytes(b"user data")
    for d in (afile, afile / "sub"):
        t, how = cached_table(cg, cache_dir=d)
        assert how == "built" and t.key and afile.read_bytes() == b"user data"
    monkeypatch.setenv("MKPYAW_CACHE_DIR", str(tmp_path / "default"))
    monkeypatch.chdir(tmp_path)
    before = set(tmp_path.iterdir())
    _, how = cached_table(cg, cache_dir="")
    assert how == "built" and len(list((tmp_path / "default").iterdir())) == 1
    assert set(tmp_path.iterdir()) - before == {tmp_path / "default"}


def test_bad_input_gives_a_status_not_a_crash(s1002):
    cg, tg, hp = s1002
    for pose in [(math.nan, 0.1, 0.0, 0.0), (0.0, math.inf, 0.0, 0.0), (1.0, 0.1, 0.0, 0.07), (1.0, 0.1, 0.02, 0.0),
                 (80.0, 0.1, 0.0, 0.0)]:
        assert hp.step(*pose) is False           # -> the general path, which reports the status
        assert hp.encode(HEADER, b"ws", 1, *pose) is None
    g = cg.wheel(WheelsetPose(math.nan, 0.0, 0.0, 0.0), "right")
    assert solve_wheel(g, "mkp-yaw").status == ContactStatus.INVALID_INPUT
    # outside the table the tabulated geometry falls back to the Newton curvature (same numbers)
    pose = WheelsetPose(1.0, 0.3, 0.0, 0.07)
    gt = tg.wheel(pose, "right")
    a = gt._axis_data
    assert np.allclose(gt.gap_x_curvature(a[1][:5], a[0][:5]),
                       WheelGeometry.gap_x_curvature(gt, a[1][:5], a[0][:5], 3.0), equal_nan=True)
    for bad in [dict(yaw_rad=(0.0, 0.01, 0.005)), dict(yaw_rad=(0.1, -0.1, 0.01)), dict(roll_rad=(0.0, 0.01, 0.003)),
                dict(roll_rad=(math.nan, 0.01, 0.001))]:
        with pytest.raises(TableError) as ei:
            TableGrid(**bad)
        assert isinstance(ei.value, MkpyawError) and isinstance(ei.value, ValueError)
    for model, opts in (("kp", {}), ("mkp-yaw", {"radius": "rolling"}), (MODEL, {"secondary": "local"}),
                        (MODEL, {"epsilon": 1.5}), (MODEL, {"no_such_option": 1}),
                        (MODEL, {"window_margin_mm": -0.1}), (MODEL, {"window_margin_mm": math.nan}),
                        (MODEL, {"max_approach_mm": 0.0}), (MODEL, {"max_approach_mm": math.nan})):
        with pytest.raises(ValueError):
            HotPath(tg, model, **opts)


@pytest.mark.parametrize("model", [MODEL, "mkp-yaw"])
def test_cdr_bytes_carry_the_general_paths_numbers(s1002, model):
    """HotPath.encode vs session.cdr.encode_wheelset_contact of the general path, decoded by rclpy; the
    two-point poses (Y = 5.25, -5.5 mm: two patches, each force along its own region's normal) too."""
    from mkpyaw_interfaces.msg import WheelsetContact
    from rclpy.serialization import deserialize_message

    cg, tg, _ = s1002

    def flat(m):
        out = [m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, m.wheelset_id, m.model, m.mode,
               m.sequence]
        for w in (m.left, m.right):
            out += [w.side, w.status, w.message, w.approach, w.normal_force, w.force.x, w.force.y, w.force.z,
                    w.max_pressure, len(w.patches)]
            for p in w.patches:
                out += [p.contact_point.x, p.contact_point.y, p.contact_point.z, p.contact_angle, p.rolling_radius,
                        p.lateral_extent, p.half_length_max, p.area, p.max_pressure, p.normal_force, p.force.x,
                        p.force.y, p.force.z, p.on_flange]
        return out

    hp = HotPath(tg, model)
    n_cases = n_two = 0
    for Y, psi, dz in [(3.0, 0.02, 0.08), (5.25, 0.03, 0.08), (-5.5, -0.04, 0.05), (1.0, 0.0, -0.05), (0.0, 0.05, 0.2)]:
        rc = cg.rigid_contact(Y, psi)
        pose = WheelsetPose(Y, rc.vertical_mm + dz, rc.roll_rad, psi)
        P = (pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad)
        for hdr in (HEADER, HEADER[:-1] + b"x\x00"[:1] + b"\x00",
                    cdr.ENCAPSULATION + b"\x00" * 8 + b"\x02\x00\x00\x00a\x00"):
            got = hp.encode(hdr, b"wheelset_3", 42, *P)
            assert got is not None
            n_two += any(len(cg.wheel(pose, s).contact_points) > 1 for s in ("left", "right"))
            w = [wheel_to_si(solve_wheel(cg.wheel(pose, s), model), s) for s in ("left", "right")]
            ref = cdr.encode_wheelset_contact(hdr, b"wheelset_3", model.encode(), b"penetration", 0.0, 42, w[0], w[1])
            a, b = flat(deserialize_message(ref, WheelsetContact)), flat(deserialize_message(got, WheelsetContact))
            assert len(a) == len(b)
            for x, y in zip(a, b):
                if isinstance(x, float):
                    assert y == pytest.approx(x, rel=1e-6, abs=1e-12)
                else:
                    assert x == y
            n_cases += 1
    assert n_two == 6 and n_cases == 15


def test_cli_build_and_inspect(tmp_path):
    exe = [sys.executable, "-m", "mkpyaw_ros.cli.main", "table"]
    out = tmp_path / "t.npz"
    r = subprocess.run(exe + ["build", "--out", str(out), "--yaw=-0.02:0.02:0.01", "--roll=-0.002:0.002:0.001"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert '"memory_MB"' in r.stdout and out.exists()
    r2 = subprocess.run(exe + ["build", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r2.returncode == 2 and "never written over an existing file" in r2.stderr
    r3 = subprocess.run(exe + ["inspect", str(out), "--check", "--cant", "1:20"], capture_output=True, text=True,
                        timeout=600)
    assert r3.returncode == 1 and '"matches_setup": false' in r3.stdout


@pytest.mark.parametrize("args, word", [
    (["build", "--yaw", "nan:0.05:0.005"], "--yaw"),          # NaN
    (["build", "--yaw", ""], "--yaw"),                         # empty
    (["build", "--roll", "a:b"], "--roll"),                    # malformed
    (["build", "--yaw", "0.05:0:0.005"], "yaw_rad"),           # out of range (reversed)
    (["build", "--refine", "0"], "refine"),                    # out of range
])
def test_cli_bad_grid_is_a_usage_error(tmp_path, args, word, capsys):
    from mkpyaw_ros.cli.main import main

    out = tmp_path / "t.npz"
    assert main(["table", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert word in err and "internal error" not in err
    assert not out.exists()
