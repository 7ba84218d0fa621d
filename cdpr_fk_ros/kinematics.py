"""Kinematics and statics of the CDPR (Mishra & Caro, Eqs. 1-7).

Conventions, used throughout the package:

* Base frame F_b: REP-103 (x forward, y left, z up); gravity is -z.
* Pose s = [x, y, z, roll, pitch, yaw] (m, rad): position of the platform origin P in F_b
  and Euler angles with R = Rz(yaw) Ry(pitch) Rx(roll), mapping platform to base frame.
* u_i is the unit vector from exit point A_i to attachment point B_i; a cable pulls the
  platform along -u_i with tension t_i >= 0 (N).
* The external wrench w_e = [f; tau] (N, N m) acts on the platform at P, in F_b. Statics
  (Eq. 4) read W(s) t = [f; tau / r]; gravity alone is f = (0, 0, -m_E g), tau = 0.
* The wrench input includes the platform's weight as a force at P (the paper's w_e). When
  the centre of mass c is away from P, the weight's moment about P, (R c) x (0, 0, -m_E g),
  turns with the platform: the model adds it at the pose (:func:`weight_moment`), so the
  cables balance [f; tau + (R c) x (0, 0, -m_E g)]. With c = 0 it is zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import nnls

from .pulley import pulley_cables
from .rotation import (rotate, rotate_points, rotation_and_derivatives,  # noqa: F401
                       rotation_elements, rotation_matrix)
from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot


def cable_vectors(robot: Robot, pose: ArrayLike) -> FloatArray:
    """Cable vectors l_i u_i = p + R b_i - a_i (Eq. 6), ndarray shape (m, 3), m, base frame."""
    pose = np.asarray(pose, dtype=float)
    rotation = rotation_matrix(*pose[3:6])
    return pose[:3] + rotate_points(robot.attachment_points, rotation) - robot.exit_points


def elongated_lengths(robot: Robot, pose: ArrayLike) -> FloatArray:
    """Elongated (loaded) cable lengths l_i (Eq. 7), ndarray shape (m,), m: from the exit
    point to B_i, over the pulley's arc with swivel pulleys (:mod:`cdpr_fk_ros.pulley`)."""
    if robot.has_pulleys:
        return np.array([cable[0] for cable in _pulley_cables(robot, pose)])
    return np.linalg.norm(cable_vectors(robot, pose), axis=1)


def cable_units(robot: Robot, pose: ArrayLike) -> FloatArray:
    """u_i, each cable's unit vector towards B_i where it reaches the platform, shape
    (m, 3): from A_i, or from the tangent point T_i of a swivel pulley."""
    if robot.has_pulleys:
        return np.array([cable[1:4] for cable in _pulley_cables(robot, pose)])
    vectors = cable_vectors(robot, pose)
    return vectors / np.linalg.norm(vectors, axis=1)[:, None]


def attachment_positions(robot: Robot, pose: ArrayLike) -> FloatArray:
    """B_i = p + R b_i, the attachment points in the base frame, shape (m, 3), m."""
    pose = np.asarray(pose, dtype=float)
    return pose[:3] + rotate_points(robot.attachment_points, rotation_matrix(*pose[3:6]))


def _pulley_cables(robot: Robot, pose: ArrayLike) -> list[tuple[float, ...]]:
    return pulley_cables(robot, attachment_positions(robot, pose))


def actuated_lengths(robot: Robot, pose: ArrayLike, tensions: ArrayLike) -> FloatArray:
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


def wrench_matrix(robot: Robot, pose: ArrayLike) -> FloatArray:
    """Normalized wrench matrix W(s) (Eq. 5), ndarray shape (6, m).

    Column i is [u_i; (R b_i) x u_i / r]; W(s) t is the wrench the cables balance (u_i
    from the tangent point of a swivel pulley, :func:`cable_units`).
    """
    pose = np.asarray(pose, dtype=float)
    rotation = rotation_matrix(*pose[3:6])
    arms = rotate_points(robot.attachment_points, rotation)
    units = cable_units(robot, pose)
    moments = np.cross(arms, units) / robot.characteristic_length
    return np.vstack([units.T, moments.T])


def homogenized_wrench(robot: Robot, wrench: ArrayLike) -> FloatArray:
    """w_e = [f; tau / r] of Eq. (4) from a wrench [f; tau] in N and N m, shape (6,)."""
    wrench = np.asarray(wrench, dtype=float)
    return np.concatenate([wrench[:3], wrench[3:] / robot.characteristic_length])


def weight_arm(center: Sequence[float],
               rotation: Sequence[float]) -> tuple[float, float, float]:
    """R c: the centre of mass relative to P in the base frame, m, as three floats.

    ``center`` is c (three floats, platform frame, m), ``rotation`` R's nine elements row
    by row (:func:`rotation_elements`).
    """
    return rotate(rotation, *center)


class PlatformWeight:
    """The platform's weight when its centre of mass c is away from P, for code that works
    in Python floats (the residuals, the cable states).

    Its moment about P, (R c) x (0, 0, -m_E g), turns with the platform and is part of the
    statics (the wrench input carries the weight's force at P). As a pull (minus its force
    on the platform) it is (0, 0, m_E g) at the arm R c: the stiffness takes it like a
    cable's, and its potential beyond the force's at P is m_E g (R c)_z.
    """

    def __init__(self, robot: Robot) -> None:
        self.center: list[float] = robot.center_of_mass.tolist()
        self.weight = robot.weight

    def arm(self, rotation: Sequence[float]) -> tuple[float, float, float]:
        """R c, three floats, for R's nine elements row by row."""
        return weight_arm(self.center, rotation)

    def add_moment(self, sums: Sequence[float],
                   arm: Sequence[float]) -> tuple[float, float, float, float, float, float]:
        """sums (6 floats: the cables' pulls, forces then moments) plus the weight's pull's
        moment (R c) x (0, 0, m_E g)."""
        fx, fy, fz, mx, my, mz = sums
        return fx, fy, fz, mx + self.weight * arm[1], my - self.weight * arm[0], mz

    def add_jacobian(self, statics: list[list[float]], y: FloatArray) -> None:
        """Add d/d(roll, pitch, yaw) of that moment to the six rows ``statics`` (lists of
        floats, columns y: the angles are columns 3-5)."""
        turns = rotation_and_derivatives(y[3], y[4], y[5])[1:] @ np.array(self.center)
        for j, (dx, dy, _) in enumerate(turns.tolist(), start=3):
            statics[3][j] += self.weight * dy
            statics[4][j] -= self.weight * dx

    def load(self, arm: Sequence[float]) -> tuple[float, ...]:
        """(pull, arm), six floats, as the stiffness forms take a load
        (:func:`cdpr_fk_ros.equilibrium.straight_stiffness`)."""
        return (0.0, 0.0, self.weight) + tuple(arm)

    def energy(self, arm: Sequence[float]) -> float:
        """m_E g (R c)_z, J: the weight's potential beyond that of its force at P."""
        return self.weight * arm[2]


def platform_weight(robot: Robot) -> PlatformWeight | None:
    """A :class:`PlatformWeight` when the centre of mass is away from P, else None: with c at
    P there is nothing to add, and the results are those of a weight at P to the last bit."""
    return PlatformWeight(robot) if robot.offset_mass else None


def weight_moment(robot: Robot, pose: ArrayLike) -> FloatArray:
    """(R c) x (0, 0, -m_E g): the platform weight's moment about P, base frame, shape (3,),
    N m; zeros when the centre of mass is at P. The model adds it to the wrench input."""
    if not robot.offset_mass:
        return np.zeros(3)
    angles = np.asarray(pose, dtype=float)[3:6]
    gx, gy, _ = weight_arm(robot.center_of_mass.tolist(), rotation_elements(*angles))
    return np.array([-robot.weight * gy, robot.weight * gx, 0.0])


def actuated_from_readings(robot: Robot, readings: ArrayLike) -> FloatArray:
    """The model's actuated lengths from encoder readings: reading + ``robot.length_offsets``.

    The one place where readings (the bench's ``l_i`` columns, the JointState positions)
    become the lengths the model takes.

    Parameters
    ----------
    robot : Robot
    readings : array_like, shape (..., m)
        m.

    Returns
    -------
    ndarray, shape (..., m)
        m.
    """
    return np.asarray(readings, dtype=float) + robot.length_offsets


def readings_from_actuated(robot: Robot, actuated: ArrayLike) -> FloatArray:
    """What the encoders read for actuated lengths, shape (..., m), m: the inverse of
    :func:`actuated_from_readings` (simulators and path writers write readings)."""
    return np.asarray(actuated, dtype=float) - robot.length_offsets


def wrench_input(robot: Robot, wrench: ArrayLike, includes_weight: bool = True) -> FloatArray:
    """The model's wrench input from a measured or logged wrench, shape (6,), N and N m.

    Parameters
    ----------
    robot : Robot
    wrench : array_like, shape (6,)
        At P, base frame. With ``includes_weight`` (the paper's w_e) it includes the
        platform's weight as a force at P, and is taken as it is: that convention holds
        only with the centre of mass at P. Otherwise it is the external wrench other than
        the weight (a payload or contact force, often zero), and the weight's force is
        added (the model adds its moment at the pose).

    Raises
    ------
    ValueError
        With ``includes_weight`` and a centre of mass away from P: a wrench input cannot
        carry the weight's moment about P, which turns with the unknown pose.
    """
    wrench = np.asarray(wrench, dtype=float)
    if includes_weight:
        check_weight_convention(robot, True)
        return wrench
    return wrench + robot.gravity_wrench()


def check_weight_convention(robot: Robot, includes_weight: bool) -> None:
    """Refuse a wrench that includes the weight at P when the centre of mass is not at P.

    Raises
    ------
    ValueError
        Naming robot.center_of_mass and what to use instead.
    """
    if includes_weight and robot.offset_mass:
        raise ValueError(
            f'robot.center_of_mass is {robot.center_of_mass.tolist()} m, away from P: a '
            'wrench that includes the weight at P cannot carry its moment about P, which '
            'turns with the platform. Give the external wrench without the weight '
            '(wrench_includes_weight false, bench --wrench-excludes-weight) or gravity '
            'alone (wrench_source gravity, bench --gravity)')


def applied_wrench(robot: Robot, pose: ArrayLike, wrench: ArrayLike) -> FloatArray:
    """The wrench the cables balance at a pose: the input plus the weight's moment about P
    (:func:`weight_moment`), [f; tau], shape (6,), N and N m."""
    wrench = np.asarray(wrench, dtype=float)
    if not robot.offset_mass:
        return wrench
    return np.concatenate([wrench[:3], wrench[3:] + weight_moment(robot, pose)])


def balanced_wrench(robot: Robot, pose: ArrayLike, tensions: ArrayLike) -> FloatArray:
    """The wrench input [f; tau] (N, N m) in equilibrium with tensions t at pose s, shape (6,).

    W(s) t less the weight's moment about P (:func:`weight_moment`), which the model adds.
    """
    w = wrench_matrix(robot, pose) @ np.asarray(tensions, dtype=float)
    return np.concatenate([w[:3], w[3:] * robot.characteristic_length
                           - weight_moment(robot, pose)])


def statics_tensions(robot: Robot, pose: ArrayLike, wrench: ArrayLike) -> FloatArray:
    """Tensions t >= 0 that best balance a wrench at a pose: min |W(s) t - w_e| (Eq. 4).

    Non-negative least squares: exact when the pose is an equilibrium of ``wrench``; else
    the nearest pulls, a starting point for a solver.

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (6,)
        m and rad.
    wrench : array_like, shape (6,)
        Wrench input [f; tau], N and N m (the model adds the weight's moment about P).

    Returns
    -------
    ndarray, shape (m,)
        N.
    """
    return nnls(wrench_matrix(robot, pose),
                homogenized_wrench(robot, applied_wrench(robot, pose, wrench)))[0]
