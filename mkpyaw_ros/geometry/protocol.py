"""What the fast models need from a wheel's contact geometry: the typed contract between ``geometry/``
and ``models/`` (docs/architecture.md, docs/model-notes.md).

``WheelGeometryLike`` lists exactly the attributes and methods that ``mkpyaw_ros.models`` reads;
``geometry.contact_geometry.WheelGeometry`` implements it.  The models never read a private attribute of
the geometry.  Units: mm, rad.
"""
from __future__ import annotations

from typing import Optional, Protocol, Sequence, runtime_checkable

import numpy as np

from ..results import ContactStatus
from .mainaxis import MainAxis

__all__ = ["ContactPointLike", "WheelGeometryLike"]


@runtime_checkable
class ContactPointLike(Protocol):
    """A contact point of the geometry, as the models read it (``geometry.contact_geometry.ContactPoint``)."""

    @property
    def y_plane_mm(self) -> float:
        """Lateral coordinate in the contact plane of O (mm)."""
        ...

    @property
    def on_flange(self) -> bool:
        """True when the point lies on the flange (|contact angle| above the flange threshold)."""
        ...


@runtime_checkable
class WheelGeometryLike(Protocol):
    """The per-pose geometry of one wheel that MKP-YAW, MKP, KP and Hertz consume.

    The scalar attributes and ``main_axis`` are the seed's Eqs. (8)-(10), (30)-(31) (Sun et al. 2020);
    the kernel-frame accessors feed the compiled hot path (``models.mkp_wheel.mkp_wheel``), which
    evaluates the 3-D gap (``geometry.gap``) for R(y) (docs/model-notes.md, decision 1).
    """

    @property
    def status(self) -> ContactStatus:
        """OK / FLANGE_CONTACT (numbers valid), OUT_OF_RANGE / INVALID_INPUT (no numbers)."""
        ...

    @property
    def message(self) -> str:
        """Why the status is not OK (empty otherwise)."""
        ...

    @property
    def theta_c_rad(self) -> float:
        """Signed inclination of the contact plane at O (rad)."""
        ...

    @property
    def main_axis(self) -> Optional[MainAxis]:
        """x_d(y), f(y), R(y) = R_w / cos(theta_c) on the lateral grid (mm); None without numbers."""
        ...

    @property
    def contact_points(self) -> Sequence[ContactPointLike]:
        """The contact points (local minima of the separation), the initial one first."""
        ...

    @property
    def axis_data(self) -> Optional[np.ndarray]:
        """The main-axis table [6, m]: y, x_d, f, R_w (mm), tan(delta_w), y_w (kernel frame); None without numbers."""
        ...

    @property
    def mirror(self) -> bool:
        """True when the numbers come from the mirrored (right-hand) kernel frame (left wheel)."""
        ...

    @property
    def origin(self) -> tuple:
        """(x0, y0, z0, dz) of O in the kernel frame (mm)."""
        ...

    @property
    def sign(self) -> float:
        """+1 (right wheel) or -1 (left wheel, mirrored kernel frame)."""
        ...

    @property
    def kernel_pose(self) -> tuple:
        """(Y, Zc, phi, psi) of the kernel frame (mm, mm, rad, rad)."""
        ...

    @property
    def lateral_limits_mm(self) -> Optional[tuple[float, float]]:
        """(y_lo, y_hi) (mm) of the contact plane outside which no patch may extend (a contact region's
        basin, docs/geometry.md "Contact regions"); None for a wheel's full geometry."""
        ...

    def gap_kernel_args(self) -> tuple:
        """Arguments of the compiled gap kernels after the grid (``geometry.gap``), kernel frame."""
        ...

    def gap_x_curvature(self, x_mm: np.ndarray, y_mm: np.ndarray, h_mm: float = 1.5) -> np.ndarray:
        """x-curvature (1/mm) of the 3-D gap at the contact-plane points (x_mm[i], y_mm[i])."""
        ...

    def point_properties(self, x_mm: float, y_mm: float) -> tuple[tuple[float, float, float], float, float]:
        """((x0, y0, z0) track mm, rolling radius mm, signed contact angle rad) of a contact-plane point."""
        ...
