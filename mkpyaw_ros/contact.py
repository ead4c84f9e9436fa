"""One entry point for every normal-contact model: pick the model by name.

``solve_wheel(geom, model, approach_mm=... | wheel_load_N=...)`` works for every name in ``MODELS``.
Each model module provides ``solve_wheel(geom, approach_mm, material=STEEL, **options) ->
WheelContactResult`` for ONE contact plane and a prescribed approach (mm).  This module adds, the
same for all models:

* per-patch planes: a model in ``PER_PATCH_PLANE_MODELS`` is called once per contact region of the
  wheel (``WheelGeometry.regions``), each region in its own plane with the approach that follows from
  the wheelset's one rigid motion (``geometry.contact_geometry.region_approach_mm``); the patches are
  collected into one result (docs/kvm.md, "Two-point contact");
* forces in the track frame: every patch gets ``normal_track`` (its plane's unit normal, rail -> wheel)
  if the model did not set it, from its contact angle (``PatchResult.normal``), so
  ``result.force_track_N`` is the vector sum for every model;
* a prescribed vertical wheel load (N): a monotone root search on the approach of O (Sun et al. 2020,
  Sec. 3: N(delta) is monotone); the SUM of the patches' vertical components meets the load.
"""
from __future__ import annotations

import importlib
import math
from typing import TYPE_CHECKING, Any, Callable

from .geometry.regions import region_approach_mm, regions as _regions
from .materials import STEEL, MaterialPair
from .models.wheel import ModelOptionError
from .results import ContactStatus, WheelContactResult, track_normal

if TYPE_CHECKING:
    from .geometry.contact_geometry import WheelGeometry

# model name -> "module:function" (imported on first use, so the core stays light)
MODELS: dict[str, str] = {
    "mkp-yaw": "mkpyaw_ros.models.mkp_yaw:solve_wheel",
    "mkp-yaw-3d": "mkpyaw_ros.models.mkp_yaw_3d:solve_wheel",
    "mkp": "mkpyaw_ros.models.mkp:solve_wheel",
    "kp": "mkpyaw_ros.models.kp:solve_wheel",
    "hertz": "mkpyaw_ros.models.hertz_model:solve_wheel",
    "kvm": "mkpyaw_ros.kvm.wheelrail:solve_wheel",
}

# models solved region by region, every contact region in its own plane (the others: one plane, O's)
PER_PATCH_PLANE_MODELS: set[str] = {"kvm", "mkp-yaw-3d"}
# of those, the models whose planes are turned to the interpenetration-weighted inclination of wide zones
# under the "surface" plane rule (geometry.regions.weighted_plane; docs/kvm.md "Two-point contact")
WEIGHTED_PLANE_MODELS: set[str] = {"kvm"}
# how a per-patch-plane model finds its patches and planes (docs/kvm.md, "CONTACT's patch rule"):
# "contact" = CONTACT's rule (geometry.patch_rule: zones combined within D_SEP with reduced interaction,
# reference angles turned toward each other up to D_TURN, exact normal gap; KVM only), "surface" = every
# region in the plane of its own surface (geometry.regions)
PLANE_RULES: tuple[str, ...] = ("contact", "surface")
DEFAULT_PLANE_RULE: dict[str, str] = {"kvm": "contact"}
# under the "surface" rule, the models whose regions are also merged where they share one of CONTACT's
# interpenetration zones (geometry.regions.regions(zone_merge=True); decided by the full sweeps,
# docs/model-notes.md "Accuracy sweeps", test/test_models_zone_regions.py)
ZONE_REGION_MODELS: set[str] = {"mkp-yaw-3d"}


def model_function(model: str) -> Callable[..., WheelContactResult]:
    """The one-plane ``solve_wheel`` function of a model given by name.

    Parameters
    ----------
    model : str
        A key of ``MODELS``.

    Returns
    -------
    callable
        ``f(geom, approach_mm, material=..., **options) -> WheelContactResult``.
    """
    try:
        target = MODELS[model]
    except KeyError:
        raise ValueError(f"unknown contact model {model!r}; choose one of {', '.join(MODELS)}") from None
    module, func = target.split(":")
    return getattr(importlib.import_module(module), func)


def vertical_load_N(result: WheelContactResult) -> float:
    """Vertical load of a wheel: minus the z component (track z down) of the vector sum of its patches'
    forces, each along its own normal (``force_track_N``).

    Parameters
    ----------
    result : WheelContactResult
        A wheel's result; patches without ``normal_track`` count with their contact angle
        (``PatchResult.normal``).

    Returns
    -------
    float
        Vertical load (N, > 0 upward on the wheel).
    """
    return float(-sum(p.force_track_N[2] for p in result.patches))


def _with_track_vectors(res: WheelContactResult) -> WheelContactResult:
    """Fill ``normal_track`` of every patch the model left without one (from its contact angle)."""
    for p in res.patches:
        p.normal_track = p.normal
    return res


def _per_region(solve: Callable[..., WheelContactResult], geom: "WheelGeometry", delta: float,
                material: MaterialPair, model: str, options: dict[str, Any],
                weighted: bool = False, zone_merge: bool = False) -> WheelContactResult:
    """Solve every contact region of ``geom`` in its own plane at approach ``delta`` of O and collect
    the patches (docs/kvm.md, "Two-point contact").  One region -> the model's own result unchanged."""
    if zone_merge:   # the rule of geometry.regions with CONTACT's zones (a profile geometry)
        regions = _regions(geom, delta, weighted_planes=weighted, zone_merge=True)
    else:
        regions = geom.regions(delta, weighted_planes=weighted) if weighted else geom.regions(delta)
    if len(regions) == 1 and regions[0] is geom:
        return solve(geom, delta, material=material, **options)
    results = []
    for g in regions:
        d = region_approach_mm(geom, g, delta)
        if d > 0.0:
            r = solve(g, d, material=material, **options)
            r.region_geometry = g  # type: ignore[attr-defined]  # the plane this result lives in
            if getattr(g, "zone_region", False):   # one zone in one plane: forces along its normal (CONTACT)
                for p in r.patches:
                    p.contact_angle_rad = g.theta_c_rad
                    p.normal_track = track_normal(g.theta_c_rad)
            results.append(r)
    if len(results) == 1 and results[0].approach_mm == delta:
        return results[0]   # one region in O's plane: the model's own result (e.g. KVM's ``.kvm``)
    out = _merge(results, model, delta)
    if len(results) == 1 and getattr(results[0], "kvm", None) is not None:
        out.kvm = results[0].kvm  # type: ignore[attr-defined]  # the whole solution, in the region's plane
    live = [g for g in regions if region_approach_mm(geom, g, delta) > 0.0]
    if out.patches:
        out.pressure_fn = _pressure_in_plane_of(geom, list(zip(live, results)))
    return out


def _per_contact_patch(geom: "WheelGeometry", delta: float, material: MaterialPair,
                       options: dict[str, Any]) -> WheelContactResult:
    """KVM on CONTACT's patches at approach ``delta`` of O: every patch in its own reference plane with the
    exact normal gap of the one rigid pose (``geometry.patch_rule``, ``kvm.wheelrail.solve_patch``)."""
    from .geometry.patch_rule import contact_patches
    from .kvm.wheelrail import solve_patch

    try:
        planes = contact_patches(geom, delta)
    except ValueError as exc:
        raise ModelOptionError(f"plane_rule 'contact': {exc}; use plane_rule='surface'") from exc
    results = []
    for pl in planes:
        r = solve_patch(pl, material=material, **options)
        r.region_geometry = pl  # type: ignore[attr-defined]  # the plane this result lives in
        results.append(r)
    out = _merge(results, "kvm", delta)
    if len(results) == 1 and getattr(results[0], "kvm", None) is not None:
        out.kvm = results[0].kvm  # type: ignore[attr-defined]  # the whole solution, in the patch's plane
    if out.patches:
        out.pressure_fn = _pressure_in_plane_of(geom, list(zip(planes, results)))
    return out


def _pressure_in_plane_of(base: Any, parts: list) -> Callable:
    """p(x, y) (MPa) of a multi-region result seen in the plane of O: each region's pressure at the
    point of its own plane with the same track x0 and y0 (every plane's lateral coordinate is
    y = (y0 - y_origin) / cos(theta), Eq. (10)), summed.  For overlap figures against one-plane models
    (batch/metrics); the force of each patch is in its ``PatchResult`` (its own plane's area element)."""
    import numpy as np

    def p(x_mm, y_mm):
        x, y = np.broadcast_arrays(np.asarray(x_mm, float), np.asarray(y_mm, float))
        x0, y0, _ = base.plane_to_track(x, y)
        tot = np.zeros(x.shape)
        for g, r in parts:
            if r.pressure_fn is None:
                continue
            gx, gy, _ = g.plane_to_track(0.0, 0.0)
            xr = x0 - float(gx)
            yr = (y0 - float(gy)) / math.cos(g.theta_c_rad)
            tot += r.pressure(xr, yr)
        return tot
    return p


def _merge(results: list[WheelContactResult], model: str, delta: float) -> WheelContactResult:
    """One wheel result from the results of its regions (each in its own plane)."""
    if not results:
        return WheelContactResult.empty(model, ContactStatus.NO_CONTACT, approach_mm=delta)
    bad = [r for r in results if r.status in (ContactStatus.INVALID_INPUT, ContactStatus.OUT_OF_RANGE)]
    if bad:
        return WheelContactResult.empty(model, bad[0].status, approach_mm=delta, message=bad[0].message)
    patches = [p for r in results for p in r.patches]
    patches.sort(key=lambda p: -p.normal_force_N)
    if any(r.status == ContactStatus.NOT_CONVERGED for r in results):
        st = ContactStatus.NOT_CONVERGED
    elif not patches:
        st = ContactStatus.NO_CONTACT
    elif any(r.status == ContactStatus.FLANGE_CONTACT for r in results) or any(p.on_flange for p in patches):
        st = ContactStatus.FLANGE_CONTACT
    else:
        st = ContactStatus.OK
    out = WheelContactResult(model=model, status=st, approach_mm=delta,
                             normal_force_N=float(sum(p.normal_force_N for p in patches)),
                             max_pressure_MPa=float(max(r.max_pressure_MPa for r in results)),
                             patches=patches, message="; ".join(r.message for r in results if r.message),
                             iterations=max(r.iterations for r in results),
                             residual=max(r.residual for r in results), pressure_fn=None)
    out.regions = results  # type: ignore[attr-defined]
    return out


def solve_wheel(geom: "WheelGeometry", model: str = "mkp-yaw", *, approach_mm: float | None = None,
                wheel_load_N: float | None = None, material: MaterialPair = STEEL,
                load_rtol: float = 1e-4, max_iter: int = 60, per_patch_planes: bool | None = None,
                plane_rule: str | None = None, zone_regions: bool | None = None,
                **options: Any) -> WheelContactResult:
    """Normal contact of one wheel with its rail.

    Parameters
    ----------
    geom : WheelGeometry
        The wheel's geometry at its pose (``mkpyaw_ros.geometry.contact_geometry``).
    model : str
        A key of ``MODELS``; models in ``PER_PATCH_PLANE_MODELS`` solve every contact region in its
        own plane.
    approach_mm : float, optional
        Prescribed approach delta of the initial point O (mm, along O's normal); the other regions
        follow from the same rigid motion.  None -> ``geom.approach_mm`` (penetration from the full
        pose) unless ``wheel_load_N`` is given.
    wheel_load_N : float, optional
        Prescribed vertical wheel load Q (N, > 0): the approach of O is solved for so that the sum of
        the patches' vertical force components equals Q.
    per_patch_planes : bool, optional
        True: every contact region in its own plane; False: one plane (O's) for all patches, as the
        published one-plane models do (e.g. to compare such a model with KVM in its own terms);
        None: the model's default (``PER_PATCH_PLANE_MODELS``).
    plane_rule : str, optional
        With per-patch planes, how patches and planes are found (``PLANE_RULES``): "contact" = CONTACT's
        rule (KVM's default; KVM only, on profile geometries), "surface" = each region in the plane of its
        own surface (the other models' default); docs/kvm.md, "CONTACT's patch rule".
    zone_regions : bool, optional
        Under the "surface" rule with per-patch planes: regions on one of CONTACT's interpenetration zones
        (connected interpenetration) are one region, whatever their planes (``geometry.regions.regions``,
        ``zone_merge``); None: the model's default (``ZONE_REGION_MODELS``).
    material, load_rtol, max_iter, **options
        Elastic constants; relative tolerance and iteration limit of the load search; model options.

    Returns
    -------
    WheelContactResult
        Every patch with ``normal_track`` set; for a multi-region wheel the patches of all regions
        (``result.regions`` holds the per-region results, each in its own plane with its geometry as
        ``region_geometry`` and, for KVM, its grid solution as ``.kvm``; ``pressure`` is the field seen
        in the plane of O, ``_pressure_in_plane_of``).  Comparisons of pressure fields (overlaps) belong
        per region: a multi-region result has no single ``.kvm`` grid.
    """
    solve = model_function(model)
    status = geom.status
    if status in (ContactStatus.INVALID_INPUT, ContactStatus.OUT_OF_RANGE):
        return WheelContactResult.empty(model, status, message=geom.message)
    if approach_mm is not None and wheel_load_N is not None:
        raise ValueError("prescribe either approach_mm or wheel_load_N, not both")
    if per_patch_planes is None:
        per_patch_planes = model in PER_PATCH_PLANE_MODELS
    rule = DEFAULT_PLANE_RULE.get(model, "surface") if plane_rule is None else plane_rule
    if zone_regions not in (None, True, False):
        raise ModelOptionError(f"zone_regions must be true or false, got {zone_regions!r}")
    zone_merge = model in ZONE_REGION_MODELS if zone_regions is None else bool(zone_regions)
    if rule not in PLANE_RULES:
        raise ModelOptionError(f"plane_rule must be one of {', '.join(PLANE_RULES)}, got {plane_rule!r}")
    if zone_regions and not (per_patch_planes and rule == "surface"):
        raise ModelOptionError("zone_regions applies to per-patch planes under plane_rule='surface' "
                               "(CONTACT's rule already works on its zones; one plane has no regions)")
    if per_patch_planes and rule == "contact":
        if model != "kvm":
            raise ModelOptionError(f"plane_rule 'contact' is KVM's (exact normal gap, sub-patch interaction); "
                                   f"model {model!r} takes plane_rule='surface'")

        def run(g: Any, d: float, material: MaterialPair = material, **opts: Any) -> WheelContactResult:
            return _with_track_vectors(_per_contact_patch(g, d, material, opts))
    elif per_patch_planes:
        def run(g: Any, d: float, material: MaterialPair = material, **opts: Any) -> WheelContactResult:
            return _with_track_vectors(_per_region(solve, g, d, material, model, opts,
                                                   model in WEIGHTED_PLANE_MODELS, zone_merge))
    else:
        def run(g: Any, d: float, material: MaterialPair = material, **opts: Any) -> WheelContactResult:
            return _with_track_vectors(solve(g, d, material=material, **opts))
    if wheel_load_N is None:
        delta = geom.approach_mm if approach_mm is None else approach_mm
        if not math.isfinite(delta):
            return WheelContactResult.empty(model, ContactStatus.INVALID_INPUT,
                                            message=f"approach {delta} mm is not finite")
        if delta <= 0.0:
            out = WheelContactResult.empty(model, ContactStatus.NO_CONTACT, approach_mm=float(delta))
        else:
            out = run(geom, float(delta), material=material, **options)
    else:
        out = _solve_for_load(run, geom, float(wheel_load_N), material, load_rtol, max_iter, model, options)
    return _with_geometry_message(out, geom)


def _with_geometry_message(res: WheelContactResult, geom: "WheelGeometry") -> WheelContactResult:
    """``res`` carrying the geometry's warning (``geom.message`` of a valid geometry: flange climbing, the
    contact beyond the steepest flange point, docs/geometry.md) after its own message, so that it reaches the
    published WheelContact and the recorded session; a result with the same text already is left."""
    note = geom.message or ""
    if note and note not in res.message:
        res.message = f"{res.message}; {note}" if res.message else note
    return res


#: the load search's bracket width (mm of approach) below which it stops: an approach this close to the other
#: side that still misses the load lies at a jump of the vertical load (``_solve_for_load``)
LOAD_BRACKET_MM = 1e-9


def _solve_for_load(solve: Callable[..., WheelContactResult], geom: "WheelGeometry", load_N: float,
                    material: MaterialPair, rtol: float, max_iter: int, model: str,
                    options: dict[str, Any]) -> WheelContactResult:
    """Approach for a prescribed vertical load: bracket, then safeguarded secant (Illinois) on Q(delta).

    Q(delta) is continuous for one patch, but a rule that changes the patches with the approach can make it
    jump (KVM's CONTACT rule at D_SEP across an x gap, docs/kvm.md "Continuity": S1002 MBench / UIC60 1:40,
    Y = 5.8 mm, yaw 0.05, 80 kN lies between 67 kN at 0.150 mm and 99 kN at 0.155 mm of approach).  When
    the bracket shrinks to ``LOAD_BRACKET_MM`` around such a jump no approach gives the load: the search
    stops there with NOT_CONVERGED and the side nearer the load, its message giving both sides.
    """
    if not math.isfinite(load_N) or load_N <= 0.0:
        return WheelContactResult.empty(model, ContactStatus.INVALID_INPUT,
                                        message=f"prescribed wheel load must be finite and > 0 N, got {load_N}")
    lo, q_lo = 0.0, -load_N
    hi = 0.02
    res = solve(geom, hi, material=material, **options)
    res_lo = None
    for _ in range(40):
        q_hi = vertical_load_N(res) - load_N
        if q_hi >= 0.0:
            break
        lo, q_lo, res_lo = hi, q_hi, res
        hi *= 2.0
        if hi > 10.0:
            return WheelContactResult.empty(model, ContactStatus.OUT_OF_RANGE,
                                            message=f"wheel load {load_N} N not reached below 10 mm approach")
        res = solve(geom, hi, material=material, **options)
    best = res
    side = 0
    for it in range(max_iter):
        if abs(q_hi) <= rtol * load_N:
            best.iterations = max(best.iterations, it)
            return best
        if hi - lo <= LOAD_BRACKET_MM:
            return _load_jump(best, res_lo, lo, hi, load_N, it)
        mid = hi - q_hi * (hi - lo) / (q_hi - q_lo)
        if not (lo < mid < hi):
            mid = 0.5 * (lo + hi)
        res = solve(geom, mid, material=material, **options)
        q = vertical_load_N(res) - load_N
        if q >= 0.0:
            hi, q_hi, best = mid, q, res
            if side == 1:
                q_lo *= 0.5
            side = 1
        else:
            lo, q_lo, res_lo = mid, q, res
            if side == -1:
                q_hi *= 0.5
            side = -1
        if abs(q) <= rtol * load_N:
            res.iterations = max(res.iterations, it + 1)
            return res
    best.status = ContactStatus.NOT_CONVERGED
    best.message = f"wheel-load iteration stopped after {max_iter} steps"
    return best


def _load_jump(res_hi: WheelContactResult, res_lo: "WheelContactResult | None", lo: float, hi: float,
               load_N: float, iterations: int) -> WheelContactResult:
    """The load search's answer at a jump of Q(delta) between approaches lo and hi (mm): the side nearer the
    load (the upper one without a lower result), NOT_CONVERGED, the message naming both sides."""
    v_hi = vertical_load_N(res_hi)
    v_lo = vertical_load_N(res_lo) if res_lo is not None else 0.0
    lower = res_lo is not None and load_N - v_lo < v_hi - load_N
    out = res_lo if lower and res_lo is not None else res_hi
    out.status = ContactStatus.NOT_CONVERGED
    out.iterations = max(out.iterations, iterations)
    out.message = (f"no approach gives the wheel load {load_N:.6g} N: the vertical load jumps from {v_lo:.6g} N "
                   f"({len(res_lo.patches) if res_lo is not None else 0} patch(es)) to {v_hi:.6g} N "
                   f"({len(res_hi.patches)} patch(es)) at approach {0.5 * (lo + hi):.6f} mm (the contact "
                   f"patches change there); returned: the side nearer the load, {v_lo if lower else v_hi:.6g} N")
    return out
