"""Recompute every wheel of a recorded session with KVM and compare it with the fast model.

Pipeline (``mkpyaw kvm-batch``):
1. ``session_cases(session)``: the node's configuration and exact profiles from the recording
   (``ReplaySetup``), and one ``Case`` per recorded result message (mkpyaw_interfaces/WheelsetContact)
   with the input pose it answered (the PoseStamped of the same wheelset with the same header stamp);
   a VehicleContact (the vehicle topics, docs/ros.md) gives one ``Case`` per contained WheelsetContact,
   its pose the wheelset's entry of the PoseArray with that stamp (the recorded inputs and configuration
   versions are read by ``batch/recorded.py``).
2. ``compute_case(case)`` (runs in the executor's workers): the ContactGeometry is rebuilt from the
   setup once per process; the pose is converted exactly as the node does (``ros.convert.pose_from_ros``,
   rclpy-free); both wheels are solved with KVM in the node's mode (``penetration``: the approach of
   the rigid pose; ``fixed_approach``: the configured approach; ``wheel_load``: KVM finds its own
   approach for the configured vertical load, contact.solve_wheel), and the fast model is recomputed
   offline with the same call (its pressure field is needed for the overlap ratios and is not in the
   messages).
3. Comparison per wheel (the paper's Sect. 4, docs/batch.md): e_N = (N_fast - N_KVM)/N_KVM and
   e_p = (p_fast - p_KVM)/p_KVM, with the fast-model values AS RECORDED by the node; patch and pressure
   overlap ratios OR_C, OR_V (Eq. 17-19)
   of the recomputed fast field against KVM (metrics.py); patch-count agreement.  The column
   ``fast_recompute_dN`` = relative difference between the recorded and the recomputed fast force checks
   that the offline geometry is the node's (it is ~1e-12 when it is): recomputed through the node's own
   path, the table path (``geometry: table`` sessions, engine/fast_path.py) where it serves the pose, else
   the general path.  The overlaps use the general path's pressure field (the table path keeps no field;
   on the poses it serves it equals the general path to ~0.2 % in force, docs/table.md).

Units in the rows: mm, N, MPa, s; errors and overlaps as fractions (not %).
"""
from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field
from typing import Any, Optional


from ..results import ContactStatus, WheelContactResult
from ..session.reader import RESULT_TYPE, VEHICLE_RESULT_TYPE, Session, SessionError
from ..errors import MkpyawError
from . import BatchError
from .compare import overlaps, pressure_fields
from .recorded import PoseTuple, setup_configs, stamp_ns, vehicle_steps, wheelset_poses

__all__ = ["ReplaySetup", "Case", "session_cases", "compute_case", "case_rows", "kvm_message", "kvm_messages",
           "DEFAULT_KVM_OPTIONS", "pressure_fields"]

#: KVM options of the batch run (kvm.wheelrail.solve_wheel): element size 0.2 mm (the paper's Delta x_e).
DEFAULT_KVM_OPTIONS: dict[str, Any] = {"grid_mm": 0.2}
SIDES = ("left", "right")


@dataclass(frozen=True)
class ReplaySetup:
    """Everything pose-independent: the node's configuration (YAML text) and profile attachments.

    kvm_options: keyword options of kvm.wheelrail.solve_wheel (mm), e.g. {"grid_mm": 0.2}.
    """

    config_yaml: str
    attachments: tuple[tuple[str, bytes], ...]
    kvm_options: tuple[tuple[str, Any], ...] = tuple(sorted(DEFAULT_KVM_OPTIONS.items()))
    fast_model_override: str = ""

    @property
    def key(self) -> str:
        """Content hash of the set-up (configuration, profile attachments, KVM options, model).

        Returns
        -------
        str
            Hex SHA-256; the per-process geometry cache of the workers is keyed on it.
        """
        h = hashlib.sha256(self.config_yaml.encode())
        for name, data in self.attachments:
            h.update(name.encode() + b"\0" + data)
        h.update(repr(self.kvm_options).encode())
        h.update(self.fast_model_override.encode())
        return h.hexdigest()


@dataclass(frozen=True)
class Case:
    """One recorded result (a wheelset at one pose) and what the node answered (SI, as recorded)."""

    setup: ReplaySetup
    session: str
    topic: str               # result topic
    index: int               # position among the session's result messages
    wheelset_id: str
    stamp_ns: int            # header stamp (ns)
    log_time_ns: int
    position_m: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]
    model: str
    mode: str
    node_time_s: float
    recorded: tuple[tuple[str, int, float, float, float, int], ...]
    # per side: (side, status, approach_m, normal_force_N, max_pressure_Pa, n_patches)
    frame_id: str = ""
    sequence: int = 0
    vehicle_sequence: int = -1   # >= 0: an element of the VehicleContact with this sequence (on ``topic``)

    def cache_content(self) -> tuple:
        """What determines ``compute_case``'s numbers (the executor's cache key).

        Not the file name, position or log time, so a copied or re-read session hits the cache.

        Returns
        -------
        tuple
            Set-up, topic, wheelset, stamp, pose, model, mode, node time and the recorded values.
        """
        return (self.setup, self.topic, self.wheelset_id, self.stamp_ns, self.position_m, self.quaternion_xyzw,
                self.model, self.mode, self.node_time_s, self.recorded)


# ------------------------------------------------------------------------------------------------
# reading the cases of a session

def session_cases(session: Session, *, kvm_options: Optional[dict[str, Any]] = None,
                  fast_model: str = "") -> tuple[ReplaySetup, list[Case]]:
    """The replay set-up(s) and all cases of a session: result messages matched to their input poses.

    Parameters
    ----------
    session : Session
        A recording (docs/recording.md).
    kvm_options : dict, optional
        Keyword options of kvm.wheelrail.solve_wheel (mm), default ``DEFAULT_KVM_OPTIONS``.
    fast_model : str
        Recompute this fast model instead of the recorded one ("" = as recorded).

    Returns
    -------
    (ReplaySetup, list of Case)
        The start-up set-up and the cases; a case recorded after a runtime parameter change carries the
        set-up of the configuration then in force.

    Raises
    ------
    SessionError
        An invalid embedded configuration or missing profile attachments.
    """
    import bisect

    import yaml

    from ..engine.config import VEHICLE_REJECTED, NodeConfig, output_topics, unwrap_ros_params

    opts = tuple(sorted(dict(DEFAULT_KVM_OPTIONS if kvm_options is None else kvm_options).items()))
    atts = tuple(sorted((k, v) for k, v in session.attachments.items() if k.startswith("profiles/")))
    versions = setup_configs(session)
    setups: list[ReplaySetup] = []
    cfgs = []
    for t, text in versions:
        try:
            cfg = NodeConfig.from_dict(unwrap_ros_params(yaml.safe_load(text) or {}))
        except ValueError as exc:
            raise SessionError(f"{session.path}: the embedded configuration{' change' if t else ''} "
                               f"is invalid: {exc}") from exc
        missing = [v for v in cfg.profiles.values() if v.startswith("profiles/") and v not in session.attachments]
        if missing:
            raise SessionError(f"{session.path}: profile attachment(s) missing: {', '.join(missing)}")
        cfgs.append(cfg)
        setups.append(ReplaySetup(config_yaml=text, attachments=atts, kvm_options=opts, fast_model_override=fast_model))
    times = [t for t, _ in versions]
    # input poses per wheelset: its pose topic and the poses of its ~/compute_contact requests
    # (``service_pose``), of every config version; names as recorded (absolute)
    topics_of: dict[str, set[str]] = {}
    vehicle_inputs: dict[str, list[str]] = {}   # PoseArray topic -> the wheelset ids of its poses
    for cfg in cfgs:
        outs = output_topics(cfg)
        for ws, topic in zip(cfg.wheelset_ids, cfg.pose_topics):
            topics_of.setdefault(ws, set()).update("/" + t.lstrip("/") for t in (topic, outs[ws]["service_pose"]))
        if cfg.vehicle_pose_topic:
            vehicle_inputs["/" + cfg.vehicle_pose_topic.lstrip("/")] = list(cfg.wheelset_ids)
    # stamp -> [(log time, pose), ...]: a result is matched to the latest pose with its stamp received before it
    poses: dict[str, dict[int, list[tuple[int, PoseTuple]]]] = {}
    malformed = 0
    for ws, topics in topics_of.items():
        poses[ws], bad = wheelset_poses(session, topics)
        malformed += bad
    # the vehicle steps: stamp -> [(log time, its poses or None: a PoseArray the node rejected as a whole)]
    arrays, bad = vehicle_steps(session, vehicle_inputs)
    malformed += bad
    result_topics = [t for t in session.topics(RESULT_TYPE) + session.topics(VEHICLE_RESULT_TYPE)
                     if not t.startswith("/kvm/")]
    cases: list[Case] = []
    unmatched = 0
    for m in session.iter_messages(result_topics):
        msg = session.decode(m)
        vehicle = session.channels[m.topic].schema_name == VEHICLE_RESULT_TYPE
        for k, r in enumerate(msg.wheelsets if vehicle else (msg,)):
            ws = str(r.wheelset_id)
            stamp = stamp_ns(r.header)
            if vehicle:
                # pose k of a PoseArray with that stamp the node took as a whole; the answer to one it rejected
                # as a whole (whose stamp may be another step's) has no pose
                cands = [] if r.left.message.startswith(VEHICLE_REJECTED) else \
                    [(t, ps[k]) for t, ps in arrays.get(stamp, []) if ps is not None and k < len(ps)]
            else:
                cands = poses.get(ws, {}).get(stamp)
            if not cands:
                unmatched += 1
                continue
            before = [c for c in cands if c[0] <= m.log_time_ns]
            pose = (before[-1] if before else cands[0])[1]
            setup = setups[max(0, bisect.bisect_right(times, m.log_time_ns) - 1)]
            rec = tuple((side, int(w.status), float(w.approach), float(w.normal_force), float(w.max_pressure),
                         len(w.patches)) for side, w in (("left", r.left), ("right", r.right)))
            cases.append(Case(setup=setup, session=str(session.path), topic=m.topic, index=len(cases),
                              wheelset_id=ws, stamp_ns=stamp, log_time_ns=m.log_time_ns, position_m=pose[0],
                              quaternion_xyzw=pose[1], model=str(r.model), mode=str(r.mode),
                              node_time_s=float(r.computation_time), recorded=rec,
                              frame_id=str(r.header.frame_id), sequence=int(r.sequence),
                              vehicle_sequence=int(msg.sequence) if vehicle else -1))
    if malformed:
        session.warnings.append(f"{session.path.name}: {malformed} undecodable input pose message(s) skipped "
                                "(recorded as sent; the node answered them INVALID_INPUT)")
    if unmatched:
        session.warnings.append(f"{session.path.name}: {unmatched} result message(s) without a recorded input "
                                "pose were skipped")
    if len(setups) > 1:
        session.warnings.append(f"{session.path.name}: {len(setups) - 1} runtime configuration change(s) applied")
    return setups[0], cases


# ------------------------------------------------------------------------------------------------
# the per-case computation (worker side)

_ENGINES: dict[str, Any] = {}
_TABLE_PATHS: dict[str, Any] = {}


def _engine(setup: ReplaySetup) -> Any:
    """The node's own ``ros.engine.ContactEngine`` (rclpy-free) for a setup, built once per process."""
    eng = _ENGINES.get(setup.key)
    if eng is None:
        import yaml

        from ..engine.config import NodeConfig, unwrap_ros_params
        from ..engine.contact_engine import ContactEngine

        raw = unwrap_ros_params(yaml.safe_load(setup.config_yaml) or {})
        cfg = NodeConfig.from_dict(raw)
        eng = ContactEngine(cfg, dict(setup.attachments), warm_up=False)
        _ENGINES.clear()  # one session setup at a time per worker keeps memory flat
        _ENGINES[setup.key] = eng
        _TABLE_PATHS.clear()
        if raw.get("geometry") == "table":   # a session recorded before the parameter existed ran direct
            from ..engine.fast_path import FastPath, cache_dir

            _TABLE_PATHS[setup.key] = FastPath.for_engine(eng, cache_dir(cfg))[0]
    return eng


def _table_recompute_N(case: Case, eng: Any) -> Optional[dict[str, float]]:
    """The normal force per wheel (N) recomputed through the node's own table path (``geometry: table``
    sessions; engine/fast_path.py), or None when the session ran direct or the table path does not serve
    the pose (the node then answered it from the general path, which ``_solve`` recomputes)."""
    from ..engine.convert import pose_from_ros
    from ..session.cdr import EMPTY_HEADER

    fp = _TABLE_PATHS.get(case.setup.key)
    if fp is None or fp.cfg.mode != case.mode or fp.cfg.model != case.model:  # a runtime change: general path
        return None
    chk = pose_from_ros(case.position_m, case.quaternion_xyzw, eng.cfg.limits)
    if chk.pose is None or fp.encode(EMPTY_HEADER, b"", 0, chk.pose) is None:
        return None
    return {w.side: w.normal_force_N for w in fp.wheels}


def _wheel_geometries(case: Case, eng: Any) -> tuple[dict[str, Any], Optional[tuple[ContactStatus, str]]]:
    """Pose conversion and geometry exactly as the node (ros.convert.pose_from_ros, engine.pose)."""
    from ..engine.convert import pose_from_ros

    chk = pose_from_ros(case.position_m, case.quaternion_xyzw, eng.cfg.limits)
    if chk.pose is None:
        return {}, (chk.status, chk.message)
    try:
        return eng.geometry.evaluate(eng.pose(chk.pose)), None
    except (MkpyawError, ValueError) as exc:  # the geometry rejects the pose, as the node reports it
        return {}, (ContactStatus.INVALID_INPUT, f"geometry failed: {type(exc).__name__}: {exc}")


#: statuses with which the node computed no force (its input was rejected): not re-solved, since a
#: reason only the node knew (e.g. an out-of-order stamp) would otherwise show as a -100 % error
REJECTED = (int(ContactStatus.OUT_OF_RANGE), int(ContactStatus.INVALID_INPUT))


def _solve(geoms: dict[str, Any], model: str, case: Case, eng: Any, options: dict[str, Any],
           reject: Optional[tuple[ContactStatus, str]]) -> tuple[dict[str, WheelContactResult], float]:
    from ..contact import solve_wheel
    from ..engine.contact_engine import mode_kwargs

    t0 = time.perf_counter()
    out: dict[str, WheelContactResult] = {}
    recorded = {r[0]: r[1] for r in case.recorded}
    for side in SIDES:
        if reject is None and recorded.get(side) in REJECTED:
            out[side] = WheelContactResult.empty(model, ContactStatus(recorded[side]),
                                                 message="input rejected by the node; not re-solved")
            continue
        if reject is not None:
            out[side] = WheelContactResult.empty(model, reject[0], message=reject[1])
            continue
        try:
            out[side] = solve_wheel(geoms[side], model, material=eng.material,
                                    **mode_kwargs(eng.cfg, case.mode), **options)
        except (MkpyawError, ValueError) as exc:  # the model rejects the input; a bug stops the batch (resumable)
            out[side] = WheelContactResult.empty(model, ContactStatus.INVALID_INPUT,
                                                 message=f"{type(exc).__name__}: {exc}")
    return out, time.perf_counter() - t0


def _rel(a: float, b: float) -> float:
    """(a - b)/b, metrics.relative_error (0 if both are 0, NaN if only b is 0)."""
    from .. import metrics

    if not (math.isfinite(a) and math.isfinite(b)):
        return float("nan")
    return float(metrics.relative_error(a, b))


def compute_case(case: Case) -> dict[str, Any]:
    """KVM and the recomputed fast model for one recorded pose (runs in the executor's workers).

    The comparison of docs/batch.md: e_N, e_p against the values as recorded, the overlap ratios OR_C,
    OR_V (Eqs. (17)-(19)) of the recomputed fast field against KVM, patch counts.

    Parameters
    ----------
    case : Case
        One recorded pose with its set-up.

    Returns
    -------
    dict
        ``rows``: one dict per wheel (mm, N, MPa, s; errors as fractions), ``kvm_time_s`` and the KVM
        results for the MCAP output.
    """
    from ..engine.convert import wheel_to_si

    eng = _engine(case.setup)
    t0 = time.perf_counter()
    geoms, reject = _wheel_geometries(case, eng)
    t_geom = time.perf_counter() - t0
    kvm_opts = dict(case.setup.kvm_options)
    fast_model = case.setup.fast_model_override or case.model
    kvm, t_kvm = _solve(geoms, "kvm", case, eng, kvm_opts, reject)
    fast, t_fast = _solve(geoms, fast_model, case, eng, dict(eng.cfg.model_options), reject)
    table_N = _table_recompute_N(case, eng) if fast_model == case.model and reject is None else None
    step = 0.5 * float(kvm_opts.get("grid_mm", 0.2))
    rows = []
    si = {}
    for side, status, approach_m, n_rec, p_rec, np_rec in case.recorded:
        k, f = kvm[side], fast[side]
        si[side] = wheel_to_si(k, side)
        orc, orv = overlaps(geoms.get(side), f, k, step)
        n_kvm = float(sum(p.normal_force_N for p in k.patches))
        p_kvm = float(k.max_pressure_MPa)
        n_fast = float(sum(p.normal_force_N for p in f.patches))
        # the node's own path: the table path where it served the pose, else the general path
        check = _rel(table_N[side] if table_N is not None else n_fast, n_rec)
        if fast_model != case.model:  # --model: compare the recomputed model, not what the node published
            status, n_rec = int(wheel_to_si(f, side).status), n_fast
            p_rec, np_rec = f.max_pressure_MPa * 1e6, len(f.patches)
            check = float("nan")
        rows.append({
            "session": case.session, "topic": case.topic, "index": case.index, "wheelset": case.wheelset_id,
            "side": side, "stamp_s": case.stamp_ns * 1e-9, "model": fast_model, "mode": case.mode,
            "fast_status": status, "kvm_status": int(si[side].status),
            "approach_mm": approach_m * 1000.0, "kvm_approach_mm": float(k.approach_mm),
            "fast_N": n_rec, "kvm_N": n_kvm, "fast_pmax_MPa": p_rec * 1e-6, "kvm_pmax_MPa": p_kvm,
            "err_N": _rel(n_rec, n_kvm), "err_pmax": _rel(p_rec * 1e-6, p_kvm),
            "or_patch": orc, "or_pressure": orv,
            "fast_patches": np_rec, "kvm_patches": len(k.patches), "patch_count_agree": int(np_rec == len(k.patches)),
            "fast_recompute_dN": check,
            "kvm_iterations": int(k.iterations), "kvm_message": k.message,
            "node_time_s": case.node_time_s / 2.0, "fast_time_s": t_fast / 2.0, "kvm_time_s": (t_kvm + t_geom) / 2.0,
        })
    return {"rows": rows, "kvm_si": si, "kvm_time_s": t_kvm + t_geom}


def case_rows(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Flatten ``compute_case`` outputs into CSV rows.

    Parameters
    ----------
    results : list of dict
        Outputs of :func:`compute_case`.

    Returns
    -------
    list of dict
        Two rows (left, right) per case.
    """
    return [row for r in results for row in r["rows"]]


def kvm_message(case: Case, result: dict[str, Any]) -> dict[str, Any]:
    """The WheelsetContact message (dict) of the KVM result, header and sequence of the original (wheel
    fields from ``session.cdr.wheel_dict``, the same source as the node's own messages)."""
    from ..session import cdr

    header = {"stamp": {"sec": case.stamp_ns // 1_000_000_000, "nanosec": case.stamp_ns % 1_000_000_000},
              "frame_id": case.frame_id}

    return {"header": header, "wheelset_id": case.wheelset_id, "model": "kvm", "mode": case.mode,
            "computation_time": float(result["kvm_time_s"]),
            "sequence": case.sequence,
            "left": cdr.wheel_dict(result["kvm_si"]["left"]), "right": cdr.wheel_dict(result["kvm_si"]["right"])}


def kvm_messages(cases: list[Case], results: list[dict[str, Any]]) -> list[tuple[str, int, int, dict[str, Any]]]:
    """The KVM results as messages of the recorded result topics (``mcapout.write_kvm_mcap``):
    (topic, log_time_ns, publish_time_ns, message) with a WheelsetContact per wheelset-topic case and ONE
    VehicleContact per recorded vehicle step (its cases' ``kvm_message`` as ``wheelsets``, sequence of the
    original, computation_time the sum of the KVM times)."""
    out: list[tuple[str, int, int, dict[str, Any]]] = []
    step: Optional[tuple[str, int, int]] = None
    for c, r in zip(cases, results):
        m = kvm_message(c, r)
        if c.vehicle_sequence < 0:
            out.append((c.topic, c.log_time_ns, c.stamp_ns, m))
            step = None
            continue
        key = (c.topic, c.log_time_ns, c.vehicle_sequence)
        if key != step:   # the first kept wheelset of a new vehicle step
            step = key
            out.append((c.topic, c.log_time_ns, c.stamp_ns,
                        {"header": m["header"], "computation_time": 0.0, "sequence": c.vehicle_sequence,
                         "wheelsets": []}))
        v = out[-1][3]
        v["wheelsets"].append(m)
        v["computation_time"] += m["computation_time"]
    return out


# ------------------------------------------------------------------------------------------------
# the whole batch: sessions -> executor -> CSV, MCAP, HTML

def case_fields(case: Case, side: str, step_mm: Optional[float] = None):
    """Pressure fields of one wheel of a case, recomputed for the report (main process).

    Parameters
    ----------
    case : Case
        The case.
    side : str
        ``"left"`` or ``"right"``.
    step_mm : float, optional
        Grid step, mm (default: half the KVM element size).

    Returns
    -------
    (x_mm, y_mm, p_fast_MPa, p_kvm_MPa) or None
        As :func:`pressure_fields`; None when the node rejected the pose.
    """
    eng = _engine(case.setup)
    geoms, reject = _wheel_geometries(case, eng)
    if reject is not None:
        return None
    one = {side: geoms[side]}
    kvm_opts = dict(case.setup.kvm_options)
    fast_model = case.setup.fast_model_override or case.model
    from ..contact import solve_wheel
    from ..engine.contact_engine import mode_kwargs

    kw = mode_kwargs(eng.cfg, case.mode)
    k = solve_wheel(one[side], "kvm", material=eng.material, **kw, **kvm_opts)
    f = solve_wheel(one[side], fast_model, material=eng.material, **kw, **dict(eng.cfg.model_options))
    return pressure_fields(f, k, step_mm or 0.5 * float(kvm_opts.get("grid_mm", 0.2)))


@dataclass
class BatchOutput:
    """Paths and figures of one ``run_kvm_batch``."""

    out_dir: Any
    csv: Any
    html: Any
    mcaps: list[Any]
    rows: list[dict[str, Any]]
    summary: dict[str, Any]
    stats: Any
    notes: list[str] = field(default_factory=list)


def run_kvm_batch(paths: list[Any], out_dir: Any, executor: Any = None, *, kvm_options: Optional[dict[str, Any]] = None,
                  fast_model: str = "", worst: int = 3, write_mcap: bool = True, log: Any = None,
                  every: int = 1) -> BatchOutput:
    """Read the sessions, recompute every case with KVM in ``executor``, write CSV, MCAP and HTML.

    Parameters
    ----------
    paths : list of path
        Session files.
    out_dir : path
        Output folder (created).
    executor : CaseExecutor, optional
        Where the cases run (default: all local cores, no cache).
    kvm_options : dict, optional
        KVM options (mm), default ``DEFAULT_KVM_OPTIONS``.
    fast_model : str
        Compare this fast model instead of the recorded one ("" = as recorded).
    worst : int
        Worst cases drawn in the report.
    write_mcap : bool
        Write ``<session>.kvm.mcap`` (the recording plus /kvm/... topics).
    log : callable, optional
        Receives progress lines.
    every : int
        Keep every N-th recorded pose of each wheelset (long logs); 1 = all.

    Returns
    -------
    BatchOutput
        Paths, rows, summary and executor statistics.

    Raises
    ------
    BatchError
        ``every`` < 1, or no recorded result with a matching input pose.
    SessionError
        A file that is not a usable session.
    """
    if int(every) < 1:
        raise BatchError(f"every must be >= 1, got {every}")
    from pathlib import Path

    from . import report
    from .executor import CaseExecutor
    from .mcapout import write_kvm_mcap
    from ..session.reader import read_session

    say = log or (lambda s: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    executor = executor or CaseExecutor()
    sessions, all_cases, notes = [], [], []
    for p in paths:
        s = read_session(p)
        setup, cases = session_cases(s, kvm_options=kvm_options, fast_model=fast_model)
        if every > 1:
            seen: dict[str, int] = {}
            kept = []
            for c in cases:
                k = seen.get(c.wheelset_id, 0)
                seen[c.wheelset_id] = k + 1
                if k % every == 0:
                    kept.append(c)
            s.warnings.append(f"{s.path.name}: every {every}th pose per wheelset: {len(kept)} of {len(cases)}")
            cases = kept
        notes += s.warnings
        say(f"{s.path}: {len(cases)} recorded poses ({2 * len(cases)} wheel cases)"
            f"{' [truncated]' if s.truncated else ''}")
        sessions.append((s, cases))
        all_cases += cases
    if not all_cases:
        raise BatchError("no recorded results with a matching input pose in " + ", ".join(map(str, paths)))
    results = executor.map(compute_case, all_cases, desc="KVM")
    for c, r in zip(all_cases, results):  # a cached result may come from a copy of the session
        for row in r["rows"]:
            row["session"], row["index"] = c.session, c.index
    rows = case_rows(results)
    summary = report.summarize(rows)
    summary["cases"] = len(all_cases)
    csv_path = report.write_csv(rows, out / "cases.csv")
    mcaps = []
    if write_mcap:
        by_case = dict(zip((id(c) for c in all_cases), results))
        used: set[str] = set()
        for s, cases in sessions:
            msgs = kvm_messages(cases, [by_case[id(c)] for c in cases])
            stem, k = Path(s.path).stem, 1
            name = f"{stem}.kvm.mcap"
            while name in used:  # two sessions with the same file name from different directories
                k += 1
                name = f"{stem}-{k}.kvm.mcap"
            used.add(name)
            mcaps.append(write_kvm_mcap(s, out / name, msgs))
    fields = []
    case_of_row = [c for c in all_cases for _ in SIDES]
    for i in report.worst_indices(rows, worst):
        try:
            fields.append((rows[i], case_fields(case_of_row[i], rows[i]["side"])))
        except (MkpyawError, ValueError) as exc:  # a rejected re-solve costs only its figure
            notes.append(f"pressure field of row {i} not drawn: {exc}")
    stats = executor.stats
    html_path = report.write_html(rows, summary, out / "report.html", fields=fields,
                                  notes=notes + [f"executor: {stats.backend}, {stats.computed} computed, "
                                                 f"{stats.cached} from cache, {stats.wall_s:.1f} s"])
    return BatchOutput(out_dir=out, csv=csv_path, html=html_path, mcaps=mcaps, rows=rows, summary=summary,
                       stats=executor.stats, notes=notes)
