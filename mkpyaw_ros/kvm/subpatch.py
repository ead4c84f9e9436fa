"""Reduced elastic interaction between the sub-patches of one combined contact patch (docs/kvm.md).

CONTACT (``m_wr_solvecp.wr_setup_cp``, planform IPLAN = 4; ``normcg_matvec``) solves two interpenetration
zones between D_COMB and D_SEP apart as one patch in one plane whose elements are split into sub-patches
by lateral boundaries; the displacement caused in sub-patch i by the pressure of sub-patch j is
multiplied by F_ij (1 on the diagonal; CONTACT's ``f_sep2``: the combination factor of the two sub-patches'
boxes for every pair, ``geometry.patch_rule``).  This
operator wraps an ``InfluenceOperator``: u = sum_ij F_ij M_i A (M_j p), one FFT product per sub-patch.
"""
from __future__ import annotations

import numpy as np

from .influence import InfluenceOperator

__all__ = ["SubpatchOperator", "interaction_matrix"]


def interaction_matrix(factors) -> np.ndarray:
    """The interaction factors F (n x n) of n sub-patches in lateral order.

    Parameters
    ----------
    factors : sequence of float, or (n, n) array_like
        Either the n - 1 factors between lateral neighbours (sub-patches that are not neighbours do not
        interact: CONTACT's former rule) or the full symmetric matrix with unit diagonal (CONTACT's
        ``f_sep2``: every pair of sub-patches its own factor, from the distance of their boxes).

    Returns
    -------
    ndarray
        F, shape (n, n), entries in [0, 1].

    Raises
    ------
    ValueError
        For a matrix that is not square and symmetric with unit diagonal, other shapes, or factors outside
        [0, 1] (NaN included).
    """
    a = np.asarray(factors, dtype=float)
    if a.ndim not in (1, 2):
        raise ValueError(f"sub-patch factors must be a sequence or an n x n matrix, got shape {a.shape}")
    if a.ndim == 2:
        n = a.shape[0]
        if a.shape != (n, n) or not np.allclose(a, a.T) or not np.allclose(np.diag(a), 1.0):
            raise ValueError("a sub-patch interaction matrix must be square, symmetric, with unit diagonal")
        F = a.copy()
    else:
        n = a.size + 1
        F = np.eye(n)
        for k, f in enumerate(a):
            F[k, k + 1] = F[k + 1, k] = float(f)
    if not (np.all(np.isfinite(F)) and F.min() >= 0.0 and F.max() <= 1.0):
        raise ValueError(f"sub-patch interaction factors must lie in [0, 1], got {F.tolist()}")
    return F


class SubpatchOperator(InfluenceOperator):
    """``InfluenceOperator`` with the interaction between sub-patches scaled (module docstring).

    Parameters
    ----------
    op : InfluenceOperator
        The grid's operator.
    column_label : ndarray of int
        Sub-patch index of every grid column (lateral position), shape (ny,).
    F : ndarray
        Interaction factors (n x n), ``interaction_matrix``.
    """

    exact_sparse = False   # bccg's sparse update uses Love's table unscaled: not valid here

    def __init__(self, op: InfluenceOperator, column_label: np.ndarray, F: np.ndarray) -> None:  # noqa: D107
        # no super().__init__: every table is the wrapped operator's
        self._op = op
        self.shape = op.shape
        self.material = op.material
        self.dx_mm, self.dy_mm = op.dx_mm, op.dy_mm
        self.coef = op.coef
        self.coef_full = op.coef_full
        self.self_coefficient = op.self_coefficient
        self._F = np.asarray(F, dtype=float)
        lab = np.asarray(column_label, dtype=int)
        self._masks = [np.broadcast_to(lab == k, self.shape) for k in range(self._F.shape[0])]
        self.matvecs = 0
        self.precs = 0

    def matvec(self, p_MPa: np.ndarray) -> np.ndarray:
        """u = sum_ij F_ij M_i A M_j p (mm) for the pressure p (MPa), shape (nx, ny)."""
        p = np.asarray(p_MPa, dtype=float)
        u = np.zeros(self.shape)
        for j, mj in enumerate(self._masks):
            if not mj.any():
                continue
            self.matvecs += 1
            Aj = self._op.matvec(np.where(mj, p, 0.0))
            for i, mi in enumerate(self._masks):
                f = self._F[i, j]
                if f != 0.0:
                    u += np.where(mi, f * Aj, 0.0)
        return u

    def precondition(self, r_mm: np.ndarray, kind: str = "padded") -> np.ndarray:
        """The unscaled operator's preconditioner (an approximation of the inverse either way)."""
        out = self._op.precondition(r_mm, kind)
        if kind == "periodic":
            self.precs += 1
        else:
            self.matvecs += 1
        return out

    def dense(self) -> np.ndarray:
        """The full matrix (small grids only), C order over (i, j)."""
        A = self._op.dense()
        lab = np.broadcast_to(np.argmax(np.stack(self._masks), axis=0), self.shape).ravel()
        return A * self._F[lab[:, None], lab[None, :]]
