"""Every SO(3) convention of the package, in one place.

* R = Rz(yaw) Ry(pitch) Rx(roll) maps the platform frame to the base frame; a pose's
  angles are [roll, pitch, yaw] in rad (:func:`rotation_matrix`, :func:`euler_angles`).
* R b, a platform-frame point b turned into the base frame: :func:`rotate_each` (Python
  floats, for code that works cable by cable; :func:`rotate` for one point) and
  :func:`rotate_points` (arrays).
* Quaternions are (x, y, z, w), as ROS writes them (:func:`quaternion_matrix`,
  :func:`matrix_quaternion`, :func:`euler_to_quaternion`, :func:`quaternion_to_euler`).
* The platform-frame angular velocity of angle rates: :func:`body_rates`.
* A small turn theta (rad, base frame) is the rotation vector of exp([theta]x) R
  (:func:`rotation_vector_matrix`; the log of a rotation is :func:`rotation_vector`): the
  chart of the stiffness and the energy descent.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
import math

import numpy as np

from .typing_ import ArrayLike, FloatArray

_I3 = np.eye(3)
# (w @ _SKEW).reshape(3, 3) is [w]x.
_SKEW = np.zeros((3, 9))
_SKEW[2, 1] = _SKEW[0, 5] = _SKEW[1, 6] = -1.0
_SKEW[1, 2] = _SKEW[2, 3] = _SKEW[0, 7] = 1.0


def rotation_elements(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """The nine elements of R = Rz(yaw) Ry(pitch) Rx(roll), row by row, as Python floats
    (NaN if an angle is not finite): for code that works cable by cable."""
    try:
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
    except ValueError:          # an infinite angle: a solver step that diverged
        return (math.nan,) * 9
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def rotation_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), ndarray shape (3, 3); angles in rad (NaN if not finite)."""
    # One flat tuple: half the cost of nested lists on a per-message path.
    return np.array(rotation_elements(roll, pitch, yaw)).reshape(3, 3)


def rotation_and_derivatives(roll: float, pitch: float, yaw: float) -> FloatArray:
    """R and its derivatives with respect to roll, pitch and yaw.

    Returns
    -------
    ndarray, shape (4, 3, 3)
        R, dR/droll, dR/dpitch, dR/dyaw (NaN if an angle is not finite).
    """
    try:
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
    except ValueError:
        return np.full((4, 3, 3), np.nan)
    return np.array([
        [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
         [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
         [-sp, cp * sr, cp * cr]],
        [[0.0, cy * sp * cr + sy * sr, -cy * sp * sr + sy * cr],
         [0.0, sy * sp * cr - cy * sr, -sy * sp * sr - cy * cr],
         [0.0, cp * cr, -cp * sr]],
        [[-cy * sp, cy * cp * sr, cy * cp * cr],
         [-sy * sp, sy * cp * sr, sy * cp * cr],
         [-cp, -sp * sr, -sp * cr]],
        [[-sy * cp, -sy * sp * sr - cy * cr, -sy * sp * cr + cy * sr],
         [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
         [0.0, 0.0, 0.0]],
    ])


def body_rates(roll: float, pitch: float) -> FloatArray:
    """vee(R^T dR/dangle) for roll, pitch and yaw, as columns: the platform-frame angular
    velocity per unit rate of each angle, ndarray shape (3, 3), rad / rad (NaN if an angle
    is not finite)."""
    try:
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
    except ValueError:
        return np.full((3, 3), np.nan)
    return np.array([[1.0, 0.0, -sp], [0.0, cr, sr * cp], [0.0, -sr, cr * cp]])


def rotate_each(rotation: Sequence[float],
                points: Iterable[Sequence[float]]) -> list[tuple[float, float, float]]:
    """R b_i for R's nine elements row by row (:func:`rotation_elements`) and each b_i of
    ``points`` (triples of floats, m), as a list of triples of Python floats (m): the arms
    of the attachment points, for code that works cable by cable."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation
    return [(r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z,
             r20 * x + r21 * y + r22 * z) for x, y, z in points]


def rotate(rotation: Sequence[float], x: float, y: float,
           z: float) -> tuple[float, float, float]:
    """R b for R's nine elements row by row and b = (x, y, z), as three Python floats
    (:func:`rotate_each` of one point)."""
    return rotate_each(rotation, ((x, y, z),))[0]


def rotate_points(points: ArrayLike, rotation: FloatArray) -> FloatArray:
    """R b_i for each row b_i of ``points`` (shape (k, 3), platform frame) and R (3, 3),
    shape (k, 3), base frame."""
    return np.asarray(points, dtype=float) @ rotation.T


def rotation_vector_matrix(theta: ArrayLike) -> FloatArray:
    """exp([theta]x) (Rodrigues), ndarray shape (3, 3); theta in rad, shape (3,)."""
    theta = np.asarray(theta, dtype=float)
    angle = math.sqrt(float(theta @ theta))
    k = (theta @ _SKEW).reshape(3, 3)
    if angle < 1e-8:
        return _I3 + k + 0.5 * (k @ k)
    return _I3 + (math.sin(angle) / angle) * k + ((1.0 - math.cos(angle)) / angle ** 2) * (k @ k)


def euler_angles(rotation: FloatArray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll), rad."""
    return (math.atan2(rotation[2, 1], rotation[2, 2]),
            math.asin(max(-1.0, min(1.0, -rotation[2, 0]))),
            math.atan2(rotation[1, 0], rotation[0, 0]))


def quaternion_matrix(q: Iterable[float]) -> FloatArray:
    """Rotation matrix of a quaternion (x, y, z, w), ndarray (3, 3) (normalized first)."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_quaternion(rotation: ArrayLike) -> FloatArray:
    """Quaternion (x, y, z, w) of a rotation matrix, w >= 0, ndarray (4,)."""
    r = np.asarray(rotation, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    q: list[float] | FloatArray
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0] * 4
        q[i] = s / 4
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        q[3] = (r[k, j] - r[j, k]) / s
    q = np.array(q)
    return -q if q[3] < 0 else q


def rotation_vector(rotation: ArrayLike) -> FloatArray:
    """log of a rotation matrix: the rotation vector (axis times angle, rad), ndarray (3,)."""
    r = np.asarray(rotation, dtype=float)
    cos = max(-1.0, min(1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))
    angle = math.acos(cos)
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-6:
        return 0.5 * vee
    if angle > math.pi - 1e-6:
        # Near a half turn: the axis from the symmetric part.
        axis = np.sqrt(np.maximum((np.diag(r) + 1.0) / 2.0, 0.0))
        i = int(np.argmax(axis))
        for j in range(3):
            if j != i:
                axis[j] = math.copysign(axis[j], r[i, j] + r[j, i])
        return angle * axis / np.linalg.norm(axis)
    return angle / (2.0 * math.sin(angle)) * vee


def euler_to_quaternion(roll: float, pitch: float,
                        yaw: float) -> tuple[float, float, float, float]:
    """ZYX Euler angles (rad) -> unit quaternion (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def quaternion_to_euler(x: float, y: float, z: float,
                        w: float) -> tuple[float, float, float]:
    """Unit quaternion (x, y, z, w) -> ZYX Euler angles (roll, pitch, yaw), rad."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw
