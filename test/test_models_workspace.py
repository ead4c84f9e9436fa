"""The workspace of the compiled hot path (``models.workspace``): arrays handed out as views of one preallocated
array, given back by mark / release; a workspace that is too small (or none) allocates instead and changes no
number; the hot path allocates nothing on the numba heap per pose (counted with numba's NRT statistics in a
child process, over the pose grid, one- and two-patch poses, S1002 and a measured wheel, both hot models)."""
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
from numba import njit

from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
from mkpyaw_ros.materials import STEEL
from mkpyaw_ros.models import mkp_core, mkp_levels, mkp_solver
from mkpyaw_ros.models.mkp_solver import _legendre
from mkpyaw_ros.models.workspace import mark, new_workspace, release, take, take_int, take_zeros
from mkpyaw_ros.profiles.core import load_rail, load_wheel


@njit(cache=False)
def _take_three(ws):
    """Three arrays (5 floats, 3 ints, 4 zeros) then the stack top after a release of the last two."""
    a = take(ws, 5)
    m = mark(ws)
    b = take_int(ws, 3)
    c = take_zeros(ws, 4)
    a[:] = 1.5
    b[:] = 7
    top = mark(ws)
    release(ws, m)
    return a, b, c, top, mark(ws)


def test_arrays_are_views_of_the_workspace_and_release_gives_them_back():
    ws = new_workspace(64)
    ws[1:] = 9.0
    a, b, c, top, after = _take_three(ws)
    assert top == 1 + 5 + 3 + 4 and after == 1 + 5
    assert np.shares_memory(a, ws) and np.shares_memory(b, ws) and np.shares_memory(c, ws)
    assert np.all(ws[1:6] == 1.5) and np.all(ws[6:9].view(np.int64) == 7) and np.all(c == 0.0)
    assert b.dtype == np.int64 and np.all(b == 7)


def test_a_full_workspace_or_none_allocates_instead():
    ws = new_workspace(6)      # room for the 5 floats only
    a, b, c, top, after = _take_three(ws)
    assert np.shares_memory(a, ws) and not np.shares_memory(b, ws) and not np.shares_memory(c, ws)
    assert np.all(b == 7) and np.all(c == 0.0) and top == after == 6
    a, b, c, top, after = _take_three(None)
    assert np.all(a == 1.5) and np.all(b == 7) and np.all(c == 0.0) and top == after == 0


def test_model_solve_in_a_workspace_equals_the_allocating_one():
    # mkp_solve_rules (coupled levels, residual rule) with an ample workspace, with one far too small (the
    # arrays from some point on allocated) and without: the same numbers (the hot path's are the same to the bit
    # as before, docs/table.md); what stays taken is the returned arrays plus at most the patch search's and the
    # basins' index arrays (2 n + 3 n) and the levels (n)
    w, r = load_wheel("S1002"), load_rail("60E1")
    cg = ContactGeometry(w, w, r, r)
    for Y, psi, two_levels in ((1.5, 0.0, False), (5.25, 0.03, True), (4.75, 0.0, True), (3.0, 0.02, False)):
        ax = cg.wheel(cg.rigid_contact(Y, psi), "right").main_axis
        a = (ax.y_mm, ax.xd_mm, ax.f_mm, np.array(ax.R_mm), 0.08, 0.5, 1.0, True, True, True, False, -16.0, 1, 200,
             True, 5, *_legendre(8), STEEL.E_star_MPa, mkp_solver.COUPLED_PROMINENCE_MM, 0.0)
        ref = mkp_levels.mkp_solve_rules(*a)
        assert (len(set(ref[0][:, mkp_core.M_LEV])) > 1) == two_levels
        for size in (1 << 15, 40):
            ws = new_workspace(size)
            got = mkp_levels.mkp_solve_rules(*a, ws)
            for x, y in zip(ref, got):      # (the last bits: fastmath code of two specialisations, as in
                assert x.shape == y.shape   # test_models_residual_level.test_split_solve_is_the_whole_solve)
                np.testing.assert_allclose(x, y, rtol=1e-13, atol=0.0)
            if size > 40:
                assert all(np.shares_memory(x, ws) for x in got if x.size)
                assert int(ws[0]) - 1 <= sum(x.size for x in got) + 6 * ax.y_mm.size


_COUNT = textwrap.dedent("""
    import json, sys
    import numpy as np
    from numba.core.runtime import rtsys
    from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
    from mkpyaw_ros.geometry.table import TabulatedGeometry, cached_table
    from mkpyaw_ros.geometry.track import TrackSetup, parse_cant
    from mkpyaw_ros.models.hot_path import W_NP, HotPath
    out = {}
    for wheel in ("S1002", "measured_wheel_Car7216"):
        cg = ContactGeometry(wheel, wheel, "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:40")))
        tg = TabulatedGeometry(cg, cached_table(cg)[0])
        for model in ("mkp-yaw-3d", "mkp-yaw"):
            hp = HotPath(tg, model)
            def allocs(P):
                hp.step(*P)
                s0 = rtsys.get_allocation_stats()
                ok = hp.step(*P)
                s1 = rtsys.get_allocation_stats()
                return s1.alloc - s0.alloc, ok
            # the dispatcher's own count (it wraps each array argument): a pose 5 mm above the rails
            base, _ = allocs((0.0, -5.0, 0.0, 0.0))
            rows = []
            for Y in np.arange(-6.0, 6.01, 0.5):
                for psi in (0.0, 0.025, 0.05):
                    rc = cg.rigid_contact(Y, psi)
                    n, ok = allocs((Y, rc.vertical_mm + 0.08, rc.roll_rad, psi))
                    rows.append((n - base, bool(ok), int(hp.result["right"][W_NP]), int(hp.result["left"][W_NP])))
            out[wheel + " " + model] = {"base": base, "rows": rows}
    print(json.dumps(out))
""")


def test_the_hot_path_allocates_nothing_per_pose():
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    r = subprocess.run([sys.executable, "-c", _COUNT], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for key, v in out.items():
        rows = v["rows"]
        served = [x for x in rows if x[1]]
        assert len(served) >= 0.6 * len(rows), key     # (Car7216 variant: 58 of 75)
        assert any(max(x[2], x[3]) >= 2 for x in served), key     # two-patch wheels among them
        extra = sorted({x[0] for x in served})
        assert extra == [0], f"{key}: allocations per pose beyond the dispatcher's {v['base']}: {extra}"
