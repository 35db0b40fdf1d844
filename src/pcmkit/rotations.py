"""Small rotation helpers (NumPy, public): quaternions are unit and scalar first (w, x, y, z).

Naming follows pytransform3d's habit of saying what converts into what.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "matrix_from_quaternion",
    "quaternion_from_matrix",
    "quaternion_multiply",
    "quaternion_from_rotation_vector",
    "rotation_vector_from_matrix",
    "matrix_from_rotation_vector",
    "parasitic_angle",
    "tilt_angle",
]


def matrix_from_quaternion(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix of a unit quaternion (scalar first).

    Examples
    --------
    >>> import numpy as np
    >>> R = matrix_from_quaternion([np.cos(0.25), 0, 0, np.sin(0.25)])  # 0.5 rad about z
    >>> bool(np.isclose(R[1, 0], np.sin(0.5)))
    True
    """
    w, x, y, z = np.asarray(q, dtype=float)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_matrix(R: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (scalar first, w >= 0) of a rotation matrix (Shepperd's method).

    Examples
    --------
    >>> import numpy as np
    >>> q = quaternion_from_matrix(np.eye(3))
    >>> q.tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    R = np.asarray(R, dtype=float)
    t = np.trace(R)
    if t > max(R[0, 0], R[1, 1], R[2, 2]):
        w = 0.5 * np.sqrt(1.0 + t)
        q = np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                      (R[1, 0] - R[0, 1]) / (4 * w)])
    else:
        i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = np.empty(4)
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


def quaternion_multiply(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product a (x) b (scalar first).

    Examples
    --------
    >>> quaternion_multiply([0, 1, 0, 0], [0, 1, 0, 0]).tolist()
    [-1.0, 0.0, 0.0, 0.0]
    """
    a0, a1, a2, a3 = np.asarray(a, dtype=float)
    b0, b1, b2, b3 = np.asarray(b, dtype=float)
    return np.array([
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    ])


def quaternion_from_rotation_vector(v: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion of a rotation vector (axis * angle, rad).

    Examples
    --------
    >>> import numpy as np
    >>> q = quaternion_from_rotation_vector([0, 0, np.pi])
    >>> bool(np.allclose(q, [0, 0, 0, 1]))
    True
    """
    v = np.asarray(v, dtype=float)
    th = float(np.linalg.norm(v))
    if th < 1e-12:
        return np.array([1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]]) / np.sqrt(1 + 0.25 * th * th)
    return np.concatenate([[np.cos(th / 2)], np.sin(th / 2) * v / th])


def matrix_from_rotation_vector(v: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix exp(hat(v)) of a rotation vector (rad).

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.allclose(matrix_from_rotation_vector([0, 0, np.pi / 2]) @ [1, 0, 0], [0, 1, 0]))
    True
    """
    return matrix_from_quaternion(quaternion_from_rotation_vector(v))


def rotation_vector_from_matrix(R: ArrayLike) -> NDArray[np.float64]:
    """Rotation vector (axis * angle, rad, angle in [0, pi]) of a rotation matrix.

    Examples
    --------
    >>> import numpy as np
    >>> v = rotation_vector_from_matrix(matrix_from_rotation_vector([0.1, -0.2, 0.3]))
    >>> bool(np.allclose(v, [0.1, -0.2, 0.3]))
    True
    """
    q = quaternion_from_matrix(R)
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-15:
        return 2.0 * q[1:]
    return 2.0 * np.arctan2(s, q[0]) * q[1:] / s


def parasitic_angle(q: ArrayLike) -> float:
    """Rotation angle about the Euler axis, 2 acos(|e0|), in rad (docs/model.md section 1).

    Examples
    --------
    >>> import numpy as np
    >>> round(float(np.degrees(parasitic_angle([np.cos(0.05), np.sin(0.05), 0, 0]))), 6)
    5.729578
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    # 2*atan2(|v|, |w|) is the same angle, accurate also for tiny rotations
    return float(2.0 * np.arctan2(np.linalg.norm(q[1:]), abs(q[0])))


def tilt_angle(R: ArrayLike) -> float:
    """Angle between the platform normal R e3 and the vertical axis e3, in rad.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(tilt_angle(matrix_from_rotation_vector([0.1, 0, 0]))), 12)
    0.1
    """
    R = np.asarray(R, dtype=float)
    # atan2 form: accurate near 0 where acos(R[2, 2]) loses half the digits
    return float(np.arctan2(np.hypot(R[0, 2], R[1, 2]), R[2, 2]))
