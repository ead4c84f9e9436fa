"""The hot path for several wheelsets in ONE compiled call (docs/ros.md "Vehicle topics"): the elements of a
mkpyaw_interfaces/VehicleContact, each the WheelsetContact that ``HotPath.encode_into`` writes for its pose,
one after the other into the message buffer, each with its own computation time (``clock.monotonic_s``,
the clock of ``time.perf_counter``).  The loop stops at the first wheelset the hot path does not serve
(``hot_path.FALLBACK``): the caller answers it by the general path and goes on with the next.  No rclpy.

What it saves against one ``HotPath.encode_into`` per wheelset: the Python of each call (the header and the
strings copied from Python, the computation time packed, numba's dispatch of 18 arguments), ~8 us per
wheelset in the node's callback (benchmarks/bench_vehicle.py).
"""
from __future__ import annotations

from time import perf_counter
from typing import Any

import numpy as np
from numba import njit

from .clock import PERF_COUNTER_IS_MONOTONIC, monotonic_s
from .hot_path import FALLBACK, RES_SIZE, W_MSG, W_STATUS, WARM_UP_POSE, _f64, wheelset_step

#: the compiled loop times its elements itself: only where its clock is perf_counter's
BATCH_CLOCK = PERF_COUNTER_IS_MONOTONIC

__all__ = ["wheelsets_into", "VehicleBatch", "BATCH_CLOCK"]


@njit(cache=True)
def wheelsets_into(arena_l, tab_l, arena_r, tab_r, lay, fixed_delta, mp, gl_t, gl_w, leg_T, scratch, poses, seqs,
                   buf, pos, hdr, pre, pre_len, k0, k1, t_start, ends, out):
    """Elements k0 .. k1-1 into ``buf`` from byte ``pos`` (4-aligned, relative to the encapsulation at 0).

    Element k: ``hdr`` (the Header bytes), ``pre[k, :pre_len[k]]`` (the three strings after a header of
    that length), then ``hot_path.wheelset_step``'s tail for ``poses[k]`` = (Y, Z, phi, psi) (mm, rad) with
    sequence ``seqs[k]``; its computation_time = the clock at its end minus the end of element k - 1
    (``t_start``, a perf_counter value, for k0).  Elements start 4-aligned.

    Returns
    -------
    int
        The first k not served (FALLBACK; bytes from ``ends[k - 1]`` on are to be overwritten), k1 when all
        were.  For each served k: ``ends[k]`` its end, ``out[k]`` = (computation time s, left status,
        left message index, right status, right message index).
    """
    t_prev = t_start
    nh = hdr.shape[0]
    for k in range(k0, k1):
        pos += (-pos) % 4
        for i in range(nh):
            buf[pos + i] = hdr[i]
        end = pos + nh
        for i in range(pre_len[k]):
            buf[end + i] = pre[k, i]
        end += pre_len[k]
        m = wheelset_step(arena_l, tab_l, arena_r, tab_r, lay, poses[k, 0], poses[k, 1], poses[k, 2], poses[k, 3],
                          fixed_delta, mp, gl_t, gl_w, leg_T, buf, end, seqs[k], scratch)
        if m == FALLBACK:
            return k
        t = monotonic_s()
        _f64(buf, end + ((4 - end) % 8), t - t_prev, scratch, scratch.view(np.uint8))   # its computation_time
        resL = arena_l[lay[0, 13]:lay[0, 13] + RES_SIZE]
        resR = arena_r[lay[1, 13]:lay[1, 13] + RES_SIZE]
        out[k, 0] = t - t_prev
        out[k, 1] = resL[W_STATUS]
        out[k, 2] = resL[W_MSG]
        out[k, 3] = resR[W_STATUS]
        out[k, 4] = resR[W_MSG]
        ends[k] = m
        pos = m
        t_prev = t
    return k1


class VehicleBatch:
    """``wheelsets_into`` on one ``HotPath``'s state, for up to ``n`` wheelsets per call.

    Parameters
    ----------
    hp : HotPath
        The hot path (its model, mode, tables and approach limit).
    ids : sequence of bytes
        The wheelset ids, in element order (ASCII).
    """

    def __init__(self, hp: Any, ids: list[bytes]) -> None:
        self.hp = hp
        self.ids = list(ids)
        n = len(self.ids)
        self.poses = np.zeros((n, 4))
        self.seqs = np.zeros(n, np.int64)
        self.ends = np.zeros(n, np.int64)
        self.out = np.zeros((n, 5))
        self._pre: dict[int, tuple[np.ndarray, np.ndarray]] = {}   # by len(header) % 4
        self._state: tuple[Any, ...] = hp.loop_state + (self.poses, self.seqs)   # the leading arguments, fixed
        self._room = 4 + hp.max_message      # bytes an element may take after its header (alignment included)
        if n:       # compile / load the cache now, not in the first callback
            self.poses[0] = WARM_UP_POSE
            self.into(np.zeros(64 + hp.max_message, np.uint8), 0, bytes(8), 0, 1, perf_counter())
            hp.reset_whole_profile_runs()

    def _prefixes(self, align: int) -> tuple[np.ndarray, np.ndarray]:
        """The strings' bytes of every wheelset after a header ending at ``align`` mod 4 (``HotPath.prefix``),
        as one uint8 array and their lengths."""
        got = self._pre.get(align)
        if got is None:
            rows = [self.hp.prefix(w, align) for w in self.ids]
            pre = np.zeros((len(rows), max((len(r) for r in rows), default=0)), np.uint8)
            for k, r in enumerate(rows):
                pre[k, :len(r)] = np.frombuffer(r, np.uint8)
            got = self._pre[align] = (pre, np.array([len(r) for r in rows], np.int64))
        return got

    def into(self, buf: np.ndarray, pos: int, header: bytes, k0: int, k1: int, t_start: float) -> int:
        """Elements k0 .. k1-1 (poses in ``poses[k]`` = Y, Z mm, phi, psi rad; sequences in ``seqs``) into
        ``buf`` from ``pos`` (``wheelsets_into``).  ``header``: the elements' Header bytes (no encapsulation);
        ``buf`` a uint8 array of at least ``pos + (k1 - k0) * (len(header) + 4 + max_message)`` bytes.

        Returns
        -------
        int
            The first wheelset not served (k1: all); ``ends`` and ``out`` of the served ones.

        Raises
        ------
        ValueError
            ``0 <= k0 <= k1 <= len(ids)`` does not hold, ``pos`` < 0, or ``buf`` is not a uint8 array of that
            size (the compiled loop checks no bounds)."""
        if not (0 <= k0 <= k1 <= self.seqs.shape[0] and pos >= 0 and isinstance(buf, np.ndarray)
                and buf.dtype == np.uint8 and buf.ndim == 1
                and buf.shape[0] >= pos + (k1 - k0) * (len(header) + self._room)):
            raise ValueError(f"VehicleBatch.into: elements {k0}..{k1} of {self.seqs.shape[0]} from byte {pos} of "
                             f"{getattr(buf, 'shape', type(buf).__name__)} (uint8, >= {len(header) + self._room} "
                             "bytes per element)")
        got = self._pre.get(len(header) % 4)      # every element starts 4-aligned
        pre, plen = got if got is not None else self._prefixes(len(header) % 4)
        return wheelsets_into(*self._state, buf, pos, np.frombuffer(header, np.uint8),  # type: ignore[call-arg]  # numba's Dispatcher.__call__ stub takes no *args
                              pre, plen, k0, k1, t_start, self.ends, self.out)

    def set(self, k: int, Y: float, Z: float, phi: float, psi: float, seq: int) -> None:
        """Pose (mm, rad) and sequence number of element ``k``."""
        p = self.poses
        p[k, 0] = Y
        p[k, 1] = Z
        p[k, 2] = phi
        p[k, 3] = psi
        self.seqs[k] = seq
