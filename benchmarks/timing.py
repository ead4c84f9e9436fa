"""Wall-clock helpers shared by the benchmarks (no package import: safe in bench_kernel's old-tree worker)."""
from __future__ import annotations

import statistics
import time
from typing import Callable


def median_us(fn: Callable[[], object], n: int) -> float:
    """Median wall time (µs) of n calls of ``fn`` after one warm-up call."""
    fn()
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) * 1e6


def profile_pose(model: str = "mkp-yaw-3d") -> dict:
    """The per-pose profiling case of benchmarks/profile_table.py and bench_kernel.py: S1002 / 60E1 1:40,
    Y = 3 mm, yaw 0.02 rad, 0.08 mm below rigid contact (approach from the pose).  The package is imported
    here, from whatever ``sys.path`` holds (bench_kernel's worker: an older tree).

    Returns
    -------
    dict
        "cg", "tg", "hp" (``HotPath`` of ``model``), "pose" (``WheelsetPose``), "P" (its 4 values, mm / rad),
        "crop" (the right wheel's main axis rows y, x_d, f, R_w / cos(theta_c) on f < 0.08 mm plus two nodes)
        and "model" (one ``mkp_core.mkp_core`` call on that crop: one patch, the paper's eps, 16 strips, 8
        targets; the coupled rule adds no levels there).
    """
    import inspect
    import math

    import numpy as np

    from mkpyaw_ros.geometry.contact_geometry import ContactGeometry
    from mkpyaw_ros.geometry.table import TabulatedGeometry, cached_table
    from mkpyaw_ros.geometry.track import TrackSetup, WheelsetPose, parse_cant
    from mkpyaw_ros.materials import STEEL
    from mkpyaw_ros.models import mkp_core as MC
    from mkpyaw_ros.models.hot_path import HotPath
    from mkpyaw_ros.models.mkp_solver import EPSILON_MKP

    cg = ContactGeometry("S1002", "S1002", "60E1", "60E1", TrackSetup(cant_rad=parse_cant("1:40")))
    tg = TabulatedGeometry(cg, cached_table(cg)[0])
    rc = cg.rigid_contact(3.0, 0.02)
    pose = WheelsetPose(3.0, rc.vertical_mm + 0.08, rc.roll_rad, 0.02)
    g = cg.wheel(pose, "right")
    a = g._axis_data
    i = np.nonzero(a[2] < 0.08)[0]
    crop = [np.ascontiguousarray(a[k, i[0] - 2:i[-1] + 3]) for k in range(4)]
    crop[3] = crop[3] / math.cos(g.theta_c_rad)
    leg = MC.legendre_transform(8)
    no_levels = np.zeros(0)
    # trees before 2026-12-25 pass the kernel's six Gauss arrays down the chain (bench_kernel's --old-tree worker)
    gauss = tuple(MC.GAUSS) if "t8" in inspect.signature(MC.mkp_core.py_func).parameters else ()

    def one_patch() -> object:
        return MC.mkp_core(*crop, 0.08, EPSILON_MKP, True, True, True, False, -16.0, 1, 200, True, 5, *leg,
                           STEEL.E_star_MPa, *gauss, no_levels)

    return {"cg": cg, "tg": tg, "hp": HotPath(tg, model), "pose": pose,
            "P": (pose.lateral_mm, pose.vertical_mm, pose.roll_rad, pose.yaw_rad), "crop": crop, "model": one_patch}
