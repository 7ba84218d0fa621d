"""Kinematics and statics of the CDPR (Mishra & Caro, Eqs. 1-7).

Conventions, used throughout the package:

* Base frame F_b: REP-103 (x forward, y left, z up); gravity is -z.
* Pose s = [x, y, z, roll, pitch, yaw] (m, rad): position of the platform origin P in F_b
  and Euler angles with R = Rz(yaw) Ry(pitch) Rx(roll), mapping platform to base frame.
* u_i is the unit vector from exit point A_i to attachment point B_i; a cable pulls the
  platform along -u_i with tension t_i >= 0 (N).
* The external wrench w_e = [f; tau] (N, N m) acts on the platform at P, in F_b. Statics
  (Eq. 4) read W(s) t = [f; tau / r]; gravity alone is f = (0, 0, -m_E g), tau = 0.
"""

import math

import numpy as np
from scipy.optimize import nnls


def rotation_elements(roll, pitch, yaw):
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


def rotation_matrix(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), ndarray shape (3, 3); angles in rad (NaN if not finite)."""
    # One flat tuple: half the cost of nested lists on a per-message path.
    return np.array(rotation_elements(roll, pitch, yaw)).reshape(3, 3)


def rotation_and_derivatives(roll, pitch, yaw):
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


def cable_vectors(robot, pose):
    """Cable vectors l_i u_i = p + R b_i - a_i (Eq. 6), ndarray shape (m, 3), m, base frame."""
    pose = np.asarray(pose, dtype=float)
    rotation = rotation_matrix(*pose[3:6])
    return pose[:3] + robot.attachment_points @ rotation.T - robot.exit_points


def elongated_lengths(robot, pose):
    """Elongated (loaded) cable lengths l_i (Eq. 7), ndarray shape (m,), m."""
    return np.linalg.norm(cable_vectors(robot, pose), axis=1)


def actuated_lengths(robot, pose, tensions):
    """Inverse kinematics xi(s, t): undeformed lengths l_a (Eqs. 3 and 7), shape (m,), m.

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (6,)
        s = [x, y, z, roll, pitch, yaw], m and rad.
    tensions : array_like, shape (m,)
        Cable tensions t, N.
    """
    tensions = np.asarray(tensions, dtype=float)
    return elongated_lengths(robot, pose) / (1.0 + tensions / robot.axial_stiffness)


def wrench_matrix(robot, pose):
    """Normalized wrench matrix W(s) (Eq. 5), ndarray shape (6, m).

    Column i is [u_i; (R b_i) x u_i / r]; W(s) t is the wrench the cables balance.
    """
    pose = np.asarray(pose, dtype=float)
    rotation = rotation_matrix(*pose[3:6])
    arms = robot.attachment_points @ rotation.T
    vectors = pose[:3] + arms - robot.exit_points
    units = vectors / np.linalg.norm(vectors, axis=1)[:, None]
    moments = np.cross(arms, units) / robot.characteristic_length
    return np.vstack([units.T, moments.T])


def homogenized_wrench(robot, wrench):
    """w_e = [f; tau / r] of Eq. (4) from a wrench [f; tau] in N and N m, shape (6,)."""
    wrench = np.asarray(wrench, dtype=float)
    return np.concatenate([wrench[:3], wrench[3:] / robot.characteristic_length])


def balanced_wrench(robot, pose, tensions):
    """External wrench [f; tau] (N, N m) in equilibrium with tensions t at pose s, shape (6,)."""
    w = wrench_matrix(robot, pose) @ np.asarray(tensions, dtype=float)
    return np.concatenate([w[:3], w[3:] * robot.characteristic_length])


def statics_tensions(robot, pose, wrench):
    """Tensions t >= 0 that best balance a wrench at a pose: min |W(s) t - w_e| (Eq. 4).

    Non-negative least squares: exact when the pose is an equilibrium of ``wrench``; else
    the nearest pulls, a starting point for a solver.

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (6,)
        m and rad.
    wrench : array_like, shape (6,)
        External wrench [f; tau], N and N m.

    Returns
    -------
    ndarray, shape (m,)
        N.
    """
    return nnls(wrench_matrix(robot, pose), homogenized_wrench(robot, wrench))[0]
