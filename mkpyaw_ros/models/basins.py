"""Runs and basins of a gap f(y) below a level on a main axis (grid index space), compiled: the patches'
intervals of the secondary rules (``mkp_levels.coupled_levels``, ``mkp_solver``) and the runs f < delta on which
R(y) is sampled (``mkp_core.gap_radius_scale``, ``hot_plane.solve_plane``).  f in mm on a uniform grid.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from numba import njit

from ..geometry.locus import FASTMATH   # LLVM fast-math flags that keep NaN / inf semantics
from .workspace import mark, release, take_int


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def runs_below(f: np.ndarray, level: float, ws: Optional[np.ndarray] = None) -> np.ndarray:
    """Maximal runs of f < level: rows (first index, last index, index of the minimum); in ``ws``
    (``models.workspace``) when given."""
    n = f.shape[0]
    out = take_int(ws, 3 * n).reshape((n, 3))
    m = 0
    i = 0
    while i < n:
        if f[i] < level:
            j = i
            k = i
            while j + 1 < n and f[j + 1] < level:
                j += 1
                if f[j] < f[k]:
                    k = j
            out[m, 0] = i
            out[m, 1] = j
            out[m, 2] = k
            m += 1
            i = j + 1
        else:
            i += 1
    return out[:m]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def basins_below(f: np.ndarray, level: float, prominence: float, merge_below: float = -np.inf,
                 merge_span: float = np.inf, ws: Optional[np.ndarray] = None) -> np.ndarray:
    """Basins of f < level: rows (first index, end index (exclusive), index of the minimum).  Every
    maximal run of f < level is split at the highest point between neighbouring local minima; a minimum
    whose separating maximum rises less than ``prominence`` above the shallower of the two, or stays
    below ``merge_below`` while the two minima lie fewer than ``merge_span`` grid points apart, is merged
    into its neighbour (the deeper one is kept).  (The ``secondary`` extensions of models.mkp_solver.)  In
    ``ws`` (``models.workspace``) when given."""
    n = f.shape[0]
    out = take_int(ws, 3 * n).reshape((n, 3))
    mk = mark(ws)
    kept = take_int(ws, n)
    nb = 0
    i = 0
    while i < n:
        if not f[i] < level:
            i += 1
            continue
        j = i
        while j + 1 < n and f[j + 1] < level:
            j += 1
        nk = 0
        for m in range(i, j + 1):
            if (m == i or f[m] <= f[m - 1]) and (m == j or f[m] < f[m + 1]):
                if nk == 0:
                    kept[0] = m
                    nk = 1
                    continue
                a = kept[nk - 1]
                barrier = f[a]
                for q in range(a, m + 1):
                    if f[q] > barrier:
                        barrier = f[q]
                if barrier - max(f[a], f[m]) < prominence or (barrier < merge_below and m - a < merge_span):
                    if f[m] < f[a]:
                        kept[nk - 1] = m
                else:
                    kept[nk] = m
                    nk += 1
        start = i
        for k in range(nk):
            if k < nk - 1:
                a, b = kept[k], kept[k + 1]
                e = a
                for q in range(a, b + 1):
                    if f[q] > f[e]:
                        e = q
            else:
                e = j + 1
            out[nb, 0] = start
            out[nb, 1] = e
            out[nb, 2] = kept[k]
            nb += 1
            start = e
        i = j + 1
    release(ws, mk)
    return out[:nb]


__all__ = ["runs_below", "basins_below"]
