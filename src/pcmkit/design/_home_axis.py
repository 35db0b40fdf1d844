"""The tip tangent of a Delta rod at the unloaded, symmetric home pose (pure NumPy).

Used by ``joint_axis = "home"`` of the ``[delta]`` shorthand (docs/model.md section 2.3): a
spherical joint mounted along its rod as the robot stands at home. With three identical
chains 120 deg apart, no load and a massless platform, the home platform is centred and
level and every rod carries a horizontal tip force and no tip moment (the only loads that
balance by symmetry). Such a rod, clamped with its tangent vertical, is a planar elastica
in the vertical plane through its horizontal offset w (tip minus base): with phi the
tangent's angle from the vertical, EI phi'' = -P cos phi, phi(0) = 0, phi'(L) = 0, so

    L = c I0(phi_L),   |w| = c I1(phi_L),   c = sqrt(EI / (2 P)),
    I0 = int_0^phi_L dphi / sqrt(sin phi_L - sin phi),  I1 = same with sin phi on top,

and the tip angle phi_L follows from |w| / L = I1 / I0 alone (no stiffness, no force). The
substitution sin phi = sin phi_L (1 - v^2) removes the square-root singularity, so
Gauss-Legendre quadrature is exact to rounding for phi_L below ~80 deg.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["home_tip_angle", "home_joint_axis", "MAX_TIP_ANGLE"]

#: Largest tip angle solved for (rad); beyond it the quadrature loses digits.
MAX_TIP_ANGLE = math.radians(80.0)
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(64)
_V = 0.5 * (_NODES + 1.0)  # Gauss-Legendre on [0, 1]
_W = 0.5 * _WEIGHTS


def _offset_ratio(tip_angle: float) -> float:
    """|w| / L of the elastica with the given tip angle (rad)."""
    s = math.sin(tip_angle)
    sin_phi = s * (1.0 - _V * _V)
    inv_cos = 1.0 / np.sqrt(1.0 - sin_phi * sin_phi)
    return float(np.dot(_W, sin_phi * inv_cos) / np.dot(_W, inv_cos))


def home_tip_angle(offset_ratio: float) -> float:
    """Tip angle (rad) from the vertical of a rod whose tip is ``offset_ratio`` L off its base.

    Parameters
    ----------
    offset_ratio : float
        Horizontal distance of the tip from the base over the rod length, >= 0.

    Returns
    -------
    float
        phi_L in [0, MAX_TIP_ANGLE].

    Raises
    ------
    ValueError
        If the offset needs a tip angle above :data:`MAX_TIP_ANGLE`.

    Examples
    --------
    >>> round(math.degrees(home_tip_angle(0.24 / 0.7)), 1)  # vertical-delta's home rod
    30.2
    >>> abs(home_tip_angle(1e-6) - 1.5e-6) < 1e-15  # linear beam: slope = 1.5 offset / L
    True
    """
    if not offset_ratio >= 0.0:
        raise ValueError(f"offset ratio must be >= 0, got {offset_ratio!r}")
    if offset_ratio == 0.0:
        return 0.0
    hi = MAX_TIP_ANGLE
    if offset_ratio > _offset_ratio(hi):
        raise ValueError(
            f"a tip {offset_ratio:.4g} rod lengths off its base needs a tip angle above "
            f"{math.degrees(hi):g} deg")
    lo = 0.0
    for _ in range(200):  # bisection: the ratio grows with the angle
        mid = 0.5 * (lo + hi)
        if _offset_ratio(mid) < offset_ratio:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-16:
            break
    return 0.5 * (lo + hi)


def home_joint_axis(base: ArrayLike, tip: ArrayLike, length: float) -> NDArray[np.float64]:
    """Unit tip tangent of a rod clamped along +z at ``base`` whose tip is at ``tip`` (home).

    Parameters
    ----------
    base, tip : array_like, shape (3,)
        m, rod base and tip at home; only the horizontal (x, y) offset between them counts.
    length : float
        m, the rod's length.

    Returns
    -------
    ndarray, shape (3,)
        sin(phi_L) w / |w| + cos(phi_L) e_z, w the horizontal offset.

    Examples
    --------
    >>> home_joint_axis([0.3, 0.05, -0.3], [0.06, 0.05, 0.3], 0.7).round(4).tolist()
    [-0.5032, 0.0, 0.8642]
    """
    w = np.asarray(tip, dtype=float)[:2] - np.asarray(base, dtype=float)[:2]
    d = math.hypot(w[0], w[1])
    angle = home_tip_angle(d / float(length))
    axis = np.array([0.0, 0.0, math.cos(angle)])
    if d > 0.0:
        axis[:2] = math.sin(angle) * w / d
    return axis
