"""MKP-YAW-3D: the project's variant of MKP-YAW (the model named "mkp-yaw-3d"), measured against KVM
in docs/model-notes.md.  The published model is ``mkp_yaw``; this one differs in four points:

* R(y) of Eq. (24) from the x-curvature of the 3-D gap (``radius="gap3d"``; docs/model-notes.md,
  decision 1): at yaw on the steep flange the fixed-y section crosses the profile's transverse
  curvature and R_w / cos(theta_c) is up to 2x too large;
* the coupled secondary-patch rule (``secondary="coupled"``, decision 10): a further basin of the gap
  gets the paper's eps-rule on its local approach delta - u_p - f_o (u_p = the displacement the primary
  patch causes there), so a basin whose minimum lies just above eps*delta is not lost; one basin = the
  paper's rule exactly;
* every separate contact region in its own contact plane: ``contact.solve_wheel`` solves this model
  region by region in the region's own plane (``contact.PER_PATCH_PLANE_MODELS``, docs/geometry.md),
  where the published model keeps all patches in the plane of O; contact points on one connected
  interpenetration zone (CONTACT's zone) are one region whatever their planes, solved with the coupled
  rule on one main axis (``contact.ZONE_REGION_MODELS``, docs/model-notes.md "Accuracy sweeps");
* the residual-level rule (``residual_level=True``, decision 11): where the patches of one basin leave the
  surfaces overlapping outside them by more than 0.05 delta (their own MKP displacement measured a quarter
  along each tail, ``mkp_levels.mkp_solve``), the eps*delta level of Eq. (23) is raised by eps times that
  excess; the flat tread-to-flange transitions no longer lose 5-9 % of the force.

Everything else (Eqs. (23)-(35), the correction (A1)-(A5), the clip, the kernel) is the published
model's (``mkp_yaw``).  Options as ``mkp_solver.solve_axis``.  Units: mm, N, MPa, rad.
"""
from __future__ import annotations

import functools

from . import mkp_solver
from .mkp_solver import MkpModel

MODEL = MkpModel(name="mkp-yaw-3d", yaw_axis=True, radius="gap3d", secondary="coupled", residual_level=True)

solve_axis = functools.partial(mkp_solver.solve_axis, MODEL)
solve_axis.__doc__ = ("MKP-YAW-3D on a main axis (R(y) used as given, coupled secondary rule, residual-level rule): "
                      "``mkp_solver.solve_axis(MODEL, axis, approach_mm, material, **options)``.")
solve_wheel = functools.partial(mkp_solver.solve_wheel, MODEL)
solve_wheel.__doc__ = ("MKP-YAW-3D for one wheel (R(y) from the 3-D gap, coupled secondary rule, residual-level "
                       "rule): "
                       "``mkp_solver.solve_wheel(MODEL, geom, approach_mm, material, **options)``.")
