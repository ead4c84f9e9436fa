"""Driver for instruction counts of the per-pose work (valgrind callgrind; docs/table.md "Profile").

``python benchmarks/profile_table.py PATH N`` runs N wheelset poses of one path after all set-up and
warm-up: PATH = "hot" (``HotPath.encode``: both wheels + CDR bytes), "hot_step" (``HotPath.step``, no
encoding) or "direct" (two ``ContactGeometry.wheel`` + ``solve_wheel`` + ``wheel_to_si`` + ``session.cdr``
encoding: the general path's per-pose work, without ROS), all for MODEL ("mkp-yaw-3d"); the parts of the
hot path alone: "geometry" (the hot path's geometry of one wheel: ``hot_path._window``, i.e. the bounded
window search ``locus_window.window_scan``, then ``locus_window.fill_range`` + ``locus.wheel_analysis`` on the
window), "kernel" (``locus.wheel_kernel``, one wheel, whole profile: the general path's geometry kernel) and
"model" (``mkp_core.mkp_core`` on that wheel's cropped axis).  Per-pose instructions = (Ir(N) - Ir(0)) / N:

    valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.hot.%p python benchmarks/profile_table.py hot 200
    valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.hot0.%p python benchmarks/profile_table.py hot 0

The table comes from the cache (``cached_table``), the numba functions from numba's on-disk cache.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from mkpyaw_ros.contact import solve_wheel  # noqa: E402
from mkpyaw_ros.engine.convert import wheel_to_si  # noqa: E402
from mkpyaw_ros.session import cdr  # noqa: E402
from timing import profile_pose  # noqa: E402

MODEL = "mkp-yaw-3d"
HEADER = cdr.ENCAPSULATION + b"\x01\x00\x00\x00\x02\x00\x00\x00\x06\x00\x00\x00track\x00"


def main(path: str, n: int) -> None:
    case = profile_pose(MODEL)
    cg, hp, pose, P = case["cg"], case["hp"], case["pose"], case["P"]

    def direct() -> bytes:
        w = [wheel_to_si(solve_wheel(cg.wheel(pose, s), MODEL), s) for s in ("left", "right")]
        return cdr.encode_wheelset_contact(HEADER, b"ws0", MODEL.encode(), b"penetration", 0.0, 1, w[0], w[1])

    from mkpyaw_ros.geometry.locus import wheel_analysis, wheel_kernel
    from mkpyaw_ros.geometry.locus_window import fill_range
    from mkpyaw_ros.models.hot_path import WINDOW_MARGIN_MM, _window

    tb = cg._tables["right"]
    model = case["model"]   # one patch: the coupled rule adds no levels; R = R_w / cos(theta_c) (same cost)

    S = hp._part["right"]    # views of the hot path's right-wheel state (after hp.step: its pose in par)
    hp.step(*P)

    def geometry() -> None:
        a, b, _ = _window(S["prof"], S["rz"], S["par"], S["work"], S["seg"], S["rmin"], S["lb"], S["done"], 0.0,
                          WINDOW_MARGIN_MM, 2.0)
        fill_range(S["prof"], S["rz"], S["par"], S["work"], S["seg"], S["done"], a, b)
        wheel_analysis(S["prof"], S["par"], S["work"], a, b, S["axis"], S["mins"], S["info"])

    fn = {"hot": lambda: hp.encode(HEADER, b"ws0", 1, *P), "hot_step": lambda: hp.step(*P), "direct": direct,
          "geometry": geometry,
          "kernel": lambda: wheel_kernel(tb.prof, tb.rail.z_mm, tb.par, tb.work, tb.axis, tb.mins, tb.info),
          "model": model}[path]
    for _ in range(3):      # warm-up (caches, first-call paths)
        fn()
    for _ in range(n):
        fn()


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
