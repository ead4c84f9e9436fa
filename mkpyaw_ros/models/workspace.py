"""Scratch memory of the compiled hot path: one preallocated float64 array ``ws`` used as a stack, so that a
pose allocates nothing on the numba heap (issue 12: "nothing allocated per pose that could be reused").

``ws[0]`` holds the index of the first free element (a float, exact far beyond any size used here); the
arrays ``take`` / ``take_int`` / ``take_zeros`` hand out are views of ``ws``.  A function that needs
temporary arrays notes ``mark(ws)`` and gives them back with ``release(ws, m)`` once it is done with them
(arrays it returns are taken before its mark, or by the caller's).  ``ws is None`` (the default of every
numerical function that accepts a workspace) or a full workspace: the arrays are allocated as before, so
a workspace that is too small costs speed, never a wrong number.
Sizes are element counts (float64 / int64: 8 bytes each).
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from numba import njit

#: elements of a hot-path wheel's workspace (8 bytes each: 256 KiB); a wheel's peak use is 4096-8192 (S1002,
#: Car7216, hollow 0.72, mkp-yaw-3d, Y = -8 ... 8 mm, psi 0 ... 0.05, approach 0.08 and 0.3 mm: no allocation
#: with 8192, some with 4096; the index arrays of a group's whole restricted axis dominate), so 4x that
#: (``test_models_workspace``: the hot path allocates nothing over the paper's pose grid with this size)
HOT_PATH_WORKSPACE = 32768


def new_workspace(size: int = HOT_PATH_WORKSPACE) -> np.ndarray:
    """An empty workspace of ``size`` elements (plus the one that holds the stack top)."""
    ws = np.zeros(int(size) + 1)
    ws[0] = 1.0
    return ws


@njit(cache=True, inline="always")
def reset(ws: Optional[np.ndarray]) -> None:
    """Free everything ``ws`` has handed out."""
    if ws is not None:
        ws[0] = 1.0


@njit(cache=True, inline="always")
def mark(ws: Optional[np.ndarray]) -> int:
    """The stack top, to give back what is taken after it with ``release``."""
    if ws is None:
        return 0
    return int(ws[0])


@njit(cache=True, inline="always")
def release(ws: Optional[np.ndarray], m: int) -> None:
    """Give back every array taken since ``mark`` returned m (views of them must no longer be used)."""
    if ws is not None and m >= 1:
        ws[0] = float(m)


@njit(cache=True, inline="always")
def _bump(ws: np.ndarray, n: int) -> int:
    """Start index of n free elements of ``ws``, taken (the stack top moved past them); -1 when they do not fit."""
    top = int(ws[0])
    if n < 0 or top + n > ws.shape[0]:
        return -1
    ws[0] = float(top + n)
    return top


@njit(cache=True, inline="always")
def take(ws: Optional[np.ndarray], n: int) -> np.ndarray:
    """n float64 elements (uninitialised) from ``ws``; a new array when ws is None or full."""
    if ws is None:
        return np.empty(n)
    top = _bump(ws, n)
    if top < 0:
        return np.empty(n)
    return ws[top:top + n]


@njit(cache=True, inline="always")
def take_zeros(ws: Optional[np.ndarray], n: int) -> np.ndarray:
    """``take`` filled with 0."""
    a = take(ws, n)
    a[:] = 0.0
    return a


@njit(cache=True, inline="always")
def take_int(ws: Optional[np.ndarray], n: int) -> np.ndarray:
    """n int64 elements (uninitialised) from ``ws`` (the same storage viewed as int64); a new array when
    ws is None or full."""
    if ws is None:
        return np.empty(n, np.int64)
    top = _bump(ws, n)
    if top < 0:
        return np.empty(n, np.int64)
    return ws[top:top + n].view(np.int64)


__all__ = ["HOT_PATH_WORKSPACE", "new_workspace", "reset", "mark", "release", "take", "take_zeros", "take_int"]
