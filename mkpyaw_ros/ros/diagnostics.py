"""The node's /diagnostics report (docs/ros.md "Topics"): one DiagnosticStatus per wheelset, the vehicle
input's and the rejected requests', published by the diagnostics timer.  ``DiagnosticsReport`` is a mixin of
``ros/core.ContactCore`` (it reads the core's ``state``, ``vehicle``, ``fast``, ``cfg``, ``rejected_requests``
and ``_pub_diag``, and ``vehicle.VehicleStep._vehicle_status``).
"""
from __future__ import annotations

import math
import time
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

if TYPE_CHECKING:
    from .core import WheelsetState

__all__ = ["DiagnosticsReport"]


def _quantiles(window: deque[float]) -> tuple[float, float]:
    """(median, p99) of a statistics window (s): the values at ranks int(0.5 n) and min(n - 1, int(0.99 n))
    of the sorted window, NaN when empty.  ``np.partition`` instead of ``sorted``: the diagnostics timer
    runs in the callback thread, and sorting eight windows of 2000 floats took ~1 ms of it per report."""
    n = len(window)
    if not n:
        return math.nan, math.nan
    k = (min(n - 1, int(0.5 * n)), min(n - 1, int(0.99 * n)))
    a = np.partition(np.fromiter(window, np.float64, n), k)
    return float(a[k[0]]), float(a[k[1]])


class DiagnosticsReport:
    """Mixin: the diagnostics report (needs ``ros/core.ContactCore`` as ``self``)."""

    def publish_diagnostics(self) -> None:
        """One DiagnosticStatus per wheelset: counts (received / answered / dropped), time jumps, frame
        mismatches, rate, latency, computation time, status counts.  Recorded with the session."""
        now = time.monotonic()
        dt = max(now - self._diag_t, 1e-9)
        self._diag_t = now
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()  # type: ignore[attr-defined]
        for wid, st in self.state.items():
            arr.status.append(self._wheelset_status(wid, st, dt))
        if self.vehicle is not None:
            arr.status.append(self._vehicle_status(self.vehicle))
        if self.rejected_requests:  # requests whose wheelset is not known: counted here, not per wheelset
            new = self.rejected_requests - self._reported_rejected
            self._reported_rejected = self.rejected_requests
            arr.status.append(DiagnosticStatus(
                name=f"{self.get_name()}: requests", hardware_id="",  # type: ignore[attr-defined]
                level=DiagnosticStatus.WARN if new else DiagnosticStatus.OK,
                message=f"{new} rejected ~/compute_contact request(s) since the last report: {self.last_rejected}"
                if new else "ok",
                values=[KeyValue(key="rejected_requests", value=str(self.rejected_requests))]))
        self._pub_diag.publish(arr)

    def _wheelset_status(self, wid: str, st: WheelsetState, dt: float) -> DiagnosticStatus:
        ds = DiagnosticStatus(name=f"{self.get_name()}: wheelset {wid}", hardware_id=wid)  # type: ignore[attr-defined]
        (c50, c99), (l50, l99) = _quantiles(st.comp_s), _quantiles(st.latency_s)
        if st.internal_errors:
            ds.level = DiagnosticStatus.ERROR
            ds.message = f"{st.internal_errors} internal error(s) (a bug; see the node log)"
        elif st.period_events or st.period_bad:
            parts = list(dict.fromkeys(st.period_events))[:3]
            if st.period_bad:
                parts.append(f"{st.period_bad} wheel result(s) rejected since the last report: {st.last_message}")
            ds.level, ds.message = DiagnosticStatus.WARN, "; ".join(parts)
        else:
            ds.level, ds.message = DiagnosticStatus.OK, "ok" if st.period_count else "no input poses"

        values: dict[str, Any] = {
            "received": st.received, "answered": st.answered,
            "dropped": st.dropped if self._message_info else "n/a (events executor; --executor single counts it)",
            "sequence": st.sequence, "time_jumps": st.time_jumps, "resets": st.resets,
            "frame_id_mismatch": st.frame_mismatch, "malformed": st.malformed, "internal_errors": st.internal_errors,
            "geometry": "table" if self.fast is not None else "direct",
            "table_path_poses": st.table_poses, "general_path_poses": st.general_poses,
            "rate_hz": st.period_count / dt, "poses_total": st.answered,
            "computation_median_ms": 1e3 * c50, "computation_p99_ms": 1e3 * c99,
            "latency_stamp_to_publish_median_ms": 1e3 * l50,
            "latency_stamp_to_publish_p99_ms": 1e3 * l99,
            "model": self.cfg.model, "mode": self.cfg.mode, "realtime": self.realtime_text}
        values.update({f"status_{k.lower()}": v for k, v in st.status_counts.items()})
        ds.values = [KeyValue(key=k, value=(f"{v:.6g}" if isinstance(v, float) else str(v))) for k, v in values.items()]
        st.period_count = st.period_bad = 0
        st.period_events = []
        st.comp_s.clear()
        st.latency_s.clear()
        return ds
