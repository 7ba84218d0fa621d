"""Quasi-dynamic statics: the platform's inertial wrench, from its motion or from an IMU.

A platform that accelerates is not in static equilibrium: Newton and Euler about its
centre of mass G read

    -W_f t + f_e + m g_vec = m a_G,
    sum of moments about G = I_b alpha + omega x I_b omega,

with g_vec = (0, 0, -g), a_G the acceleration of G, omega and alpha the platform's angular
velocity and acceleration (base frame) and I_b = R I R^T its inertia about G in the base
frame. Moved to P (the arm of G is R c), the cables balance the model's wrench input (at
P, base frame, N and N m: :func:`cdpr_fk_ros.kinematics.wrench_input`, the weight's moment
about P added by the model) plus

    w_inertial = [-m a_G;  (R c) x (-m a_G) - (I_b alpha + omega x I_b omega)],

a d'Alembert wrench. Statics with that wrench added are *quasi-dynamic*: the pose is the
equilibrium of the wrench input plus w_inertial, at each instant.

From an IMU (:mod:`cdpr_fk_ros.sensors`: the IMU frame's rotation in the platform frame M,
its position p_imu in the platform frame) that reads the specific force f (IMU frame, a -
g_vec: +g up at rest) and the rate omega_imu (IMU frame):

    a_IMU = R M f + g_vec,   omega = R M omega_imu,   alpha = R M alpha_imu,
    a_G = a_IMU - alpha x r - omega x (omega x r),   r = R (p_imu - c).

The orientation R is that of the ``pose`` given (the IMU's or the previous estimate's),
not the unknown one: an orientation error d theta (rad) turns the measured specific
force, an error of about m |f| d theta in the force (m g d theta at rest: 0.48 N for the
paper's 5.6 kg platform and 0.5 degree), and turns the arm R c. See docs/method.md,
"Quasi-dynamic statics", for what that does to the pose.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, NamedTuple, TYPE_CHECKING

import numpy as np

from .rotation import rotation_matrix
from .typing_ import ArrayLike, FloatArray, Vector

if TYPE_CHECKING:
    from .robot import Robot
    from .sensors import Sensors


class InertialWrench(NamedTuple):
    """The inertial wrench to add to the wrench input, and its covariance.

    Attributes
    ----------
    wrench : ndarray, shape (6,)
        [f; tau] at P, base frame, N and N m.
    covariance : ndarray, shape (6, 6)
        N^2, N^2 m, N^2 m^2: first order in the IMU's noise.
    """

    wrench: FloatArray
    covariance: FloatArray


def gravity_vector(robot: Robot) -> FloatArray:
    """g_vec = (0, 0, -g), m/s^2, base frame, ndarray (3,)."""
    return np.array([0.0, 0.0, -robot.gravity])


def point_acceleration(acceleration: ArrayLike, arm: Vector, angular_velocity: ArrayLike,
                       angular_acceleration: Vector) -> FloatArray:
    """a + alpha x r + omega x (omega x r): the acceleration of a point at ``arm`` r (m,
    base frame) from one whose acceleration is ``acceleration`` (m/s^2), on a body turning
    at omega (rad/s) with alpha (rad/s^2), all base frame, ndarray (3,)."""
    omega = np.asarray(angular_velocity, dtype=float)
    return (np.asarray(acceleration, dtype=float)
            + _cross(angular_acceleration, arm) + _cross(omega, _cross(omega, arm)))


def body_inertia(rotation: FloatArray, inertia: ArrayLike) -> FloatArray:
    """I_b = R I R^T, kg m^2, ndarray (3, 3), for I about G in the platform frame."""
    return rotation @ np.asarray(inertia, dtype=float) @ rotation.T


def motion_wrench(robot: Robot, pose: ArrayLike, acceleration: ArrayLike,
                  angular_velocity: ArrayLike | None = None,
                  angular_acceleration: ArrayLike | None = None,
                  inertia: ArrayLike | None = None) -> FloatArray:
    """The inertial wrench of a known motion, to add to the wrench input, ndarray (6,).

    [-m a_G; (R c) x (-m a_G) - (I_b alpha + omega x I_b omega)] at P, base frame, N and
    N m (the module docstring); the rotational moment only with ``inertia`` and the rates.

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (6,)
        Gives R, m and rad.
    acceleration : array_like, shape (3,)
        a_G, the centre of mass's acceleration, base frame, m/s^2.
    angular_velocity, angular_acceleration : array_like, shape (3,), optional
        omega (rad/s) and alpha (rad/s^2), base frame; None: zero.
    inertia : array_like, shape (3, 3), optional
        I about G, platform frame, kg m^2 (``Sensors.platform_inertia``); None: no
        rotational moment.
    """
    rotation = rotation_matrix(*np.asarray(pose, dtype=float)[3:6])
    force = -robot.platform_mass * np.asarray(acceleration, dtype=float)
    moment = _cross(rotation @ robot.center_of_mass, force)
    if inertia is not None:
        inertia_b = body_inertia(rotation, inertia)
        omega = np.zeros(3) if angular_velocity is None else \
            np.asarray(angular_velocity, dtype=float)
        alpha = np.zeros(3) if angular_acceleration is None else \
            np.asarray(angular_acceleration, dtype=float)
        moment = moment - inertia_b @ alpha - _cross(omega, inertia_b @ omega)
    return np.concatenate([force, moment])


def _cross(a: Iterable[float], b: Iterable[float]) -> FloatArray:
    """a x b of two 3-vectors, ndarray (3,) (np.cross costs 20 times as much)."""
    a0, a1, a2 = (float(v) for v in a)
    b0, b1, b2 = (float(v) for v in b)
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _centripetal_jacobian(omega: FloatArray, r: FloatArray) -> FloatArray:
    """d/d omega of omega x (omega x r): (omega . r) I + omega r^T - 2 r omega^T, (3, 3)."""
    return (omega @ r) * np.eye(3) + np.outer(omega, r) - 2.0 * np.outer(r, omega)


def _cross_matrix(v: Vector) -> FloatArray:
    """[v]x, shape (3, 3): [v]x u = v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def inertial_wrench(robot: Robot, sensors: Sensors, pose: ArrayLike, specific_force: ArrayLike,
                    angular_velocity: ArrayLike | None = None,
                    angular_acceleration: ArrayLike | None = None,
                    angular_acceleration_stddev: float = 0.0) -> InertialWrench:
    """The inertial wrench that an IMU's readings imply, with its covariance.

    Add ``wrench`` to the model's wrench input (:func:`cdpr_fk_ros.kinematics.wrench_input`)
    so that the cables balance the inertial force and moment too (the module docstring).
    At rest (f = R_imu^T (0, 0, g)) it is zero.

    Parameters
    ----------
    robot : Robot
    sensors : Sensors
        The IMU's rotation M and position p_imu in the platform frame, the platform's
        inertia, ``noise.acceleration_stddev`` and ``noise.angular_velocity_stddev``.
    pose : array_like, shape (6,)
        Where R is taken (the IMU's or the previous estimate's orientation; its position is
        not used), m and rad.
    specific_force : array_like, shape (3,)
        f, m/s^2, IMU frame (a - g_vec: +g up at rest).
    angular_velocity : array_like, shape (3,), optional
        omega_imu, rad/s, IMU frame; None: the lever-arm and gyroscopic terms are left out.
    angular_acceleration : array_like, shape (3,), optional
        alpha_imu, rad/s^2, IMU frame (the gyro differenced by the caller); None: zero.
    angular_acceleration_stddev : float
        Its noise per axis, rad/s^2 (0: taken as exact).

    Returns
    -------
    InertialWrench
        ``wrench`` (6,), N and N m, and ``covariance`` (6, 6): the specific force's noise
        (``noise.acceleration_stddev``), the gyro's (``noise.angular_velocity_stddev``) and
        alpha's, to first order. The orientation's own error is not in it.

    Raises
    ------
    ValueError
        For a reading that is not 3 finite numbers, naming it.
    """
    f = _vector('specific_force', specific_force)
    omega_imu = None if angular_velocity is None else \
        _vector('angular_velocity', angular_velocity)
    alpha_imu = np.zeros(3) if angular_acceleration is None else _vector(
        'angular_acceleration', angular_acceleration)
    rotation = rotation_matrix(*np.asarray(pose, dtype=float)[3:6])
    to_base = rotation @ sensors.imu_rotation
    r = rotation @ (sensors.imu_position - robot.center_of_mass)
    omega = np.zeros(3) if omega_imu is None else to_base @ omega_imu
    alpha = to_base @ alpha_imu
    a_imu = to_base @ f + gravity_vector(robot)
    a_g = point_acceleration(a_imu, -r, omega, alpha)
    wrench = motion_wrench(robot, pose, a_g, omega, alpha, sensors.platform_inertia)
    covariance = _inertial_covariance(robot, sensors, rotation, to_base, r, omega,
                                      omega_imu is not None, float(angular_acceleration_stddev))
    return InertialWrench(wrench, covariance)


def _inertial_covariance(robot: Robot, sensors: Sensors, rotation: FloatArray,
                         to_base: FloatArray, r: FloatArray, omega: FloatArray,
                         with_omega: bool, alpha_stddev: float) -> FloatArray:
    """The covariance of :func:`inertial_wrench`'s wrench, shape (6, 6), to first order.

    ``rotation``: R; ``to_base``: R M (IMU frame to base); ``r``: R (p_imu - c), m;
    ``omega``: the angular velocity in the base frame, rad/s; ``with_omega``: whether the
    gyro was read; ``alpha_stddev``: alpha's noise per axis, rad/s^2.
    """
    mass = robot.platform_mass
    arm = rotation @ robot.center_of_mass
    # d wrench / d (f, omega_imu, alpha_imu): the force's rows, then (R c) x, then the
    # rotational moment's own.
    arm_cross = _cross_matrix(arm)
    d_force = {'f': -mass * to_base,
               'alpha': -mass * _cross_matrix(r) @ to_base}
    d_moment: dict[str, Any] = {}
    if with_omega:
        d_force['omega'] = mass * _centripetal_jacobian(omega, r) @ to_base
    if sensors.platform_inertia is not None:
        inertia_b = body_inertia(rotation, sensors.platform_inertia)
        d_moment['alpha'] = -inertia_b @ to_base
        if with_omega:
            d_moment['omega'] = -(_cross_matrix(omega) @ inertia_b
                                  - _cross_matrix(inertia_b @ omega)) @ to_base
    sds = {'f': sensors.acceleration_stddev, 'omega': sensors.angular_velocity_stddev,
           'alpha': alpha_stddev}
    covariance = np.zeros((6, 6))
    for name, d in d_force.items():
        jacobian = np.vstack([d, arm_cross @ d + d_moment.get(name, 0.0)])
        covariance += sds[name] ** 2 * jacobian @ jacobian.T
    return covariance


def imu_readings(robot: Robot, sensors: Sensors, pose: ArrayLike, acceleration: ArrayLike,
                 angular_velocity: ArrayLike, angular_acceleration: Vector
                 ) -> tuple[FloatArray, FloatArray]:
    """What a perfect IMU reads on a platform in motion: its specific force and rate.

    Parameters
    ----------
    robot : Robot
    sensors : Sensors
        The IMU's rotation M and position p_imu in the platform frame.
    pose : array_like, shape (6,)
        m and rad.
    acceleration : array_like, shape (3,)
        P's acceleration, base frame, m/s^2.
    angular_velocity, angular_acceleration : array_like, shape (3,)
        omega (rad/s) and alpha (rad/s^2), base frame.

    Returns
    -------
    specific_force : ndarray, shape (3,)
        (R M)^T (a_IMU - g_vec), m/s^2, IMU frame, a_IMU that of the point p_imu.
    angular_velocity : ndarray, shape (3,)
        (R M)^T omega, rad/s, IMU frame.
    """
    rotation = rotation_matrix(*np.asarray(pose, dtype=float)[3:6])
    to_base = rotation @ sensors.imu_rotation
    a_imu = point_acceleration(acceleration, rotation @ sensors.imu_position,
                               angular_velocity, angular_acceleration)
    return (to_base.T @ (a_imu - gravity_vector(robot)),
            to_base.T @ np.asarray(angular_velocity, dtype=float))


def _vector(name: str, value: ArrayLike) -> FloatArray:
    value = np.asarray(value, dtype=float)
    if value.shape != (3,) or not np.isfinite(value).all():
        raise ValueError(f'{name} must be 3 finite numbers, got {value.tolist()!r}')
    return value


class ForcePrediction(NamedTuple):
    """The specific force that an inertial force implies at an orientation, with its
    derivatives and the covariance of the IMU's reading about it.

    Attributes
    ----------
    force : ndarray, shape (3,)
        f, m/s^2, IMU frame.
    d_angles : ndarray, shape (3, 3)
        df / d(roll, pitch, yaw), columns, m/s^2 per rad.
    d_force : ndarray, shape (3, 3)
        df / dF, F the inertial force (base frame), m/s^2 per N.
    covariance : ndarray, shape (3, 3)
        Of the reading minus ``force``, (m/s^2)^2: ``noise.acceleration_stddev`` and, through
        the lever arm's centripetal term, ``noise.angular_velocity_stddev``.
    """

    force: FloatArray
    d_angles: FloatArray
    d_force: FloatArray
    covariance: FloatArray


def specific_force_prediction(robot: Robot, sensors: Sensors, turns: FloatArray,
                              inertial_force: Vector,
                              angular_velocity: Vector | None = None) -> ForcePrediction:
    """What the IMU's accelerometer reads when the inertial force is F = -m a_G.

    Newton's law read backwards (the module docstring): a_G = -F / m, a_IMU = a_G +
    omega x (omega x r), f = (R M)^T (a_IMU - g_vec). In the platform frame the lever arm's
    term, omega_b x (omega_b x (p_imu - c)) with omega_b = M omega_imu, does not depend on
    R, so

        f = M^T omega_b x (omega_b x (p_imu - c)) - (R M)^T (F / m + g_vec),

    a function of the unknown orientation R and the inertial force that the fused solve
    weighs against the reading (:meth:`cdpr_fk_ros.sensors.SensorModel.rows`): the
    orientation's own error turns the reading where the solve turns R, not as a fixed
    inertial wrench would. The angular acceleration is left out, as
    :meth:`cdpr_fk_ros.estimator.Estimator._inertial` leaves it out.

    Parameters
    ----------
    robot : Robot
    sensors : Sensors
    turns : ndarray, shape (4, 3, 3)
        R and its derivatives by roll, pitch and yaw
        (:func:`cdpr_fk_ros.rotation.rotation_and_derivatives`).
    inertial_force : array_like, shape (3,)
        F, N, base frame.
    angular_velocity : array_like, shape (3,), optional
        omega_imu, rad/s, IMU frame; None: no lever-arm term.

    Returns
    -------
    ForcePrediction
    """
    rotation = turns[0]
    m_t = sensors.imu_rotation.T
    v = np.asarray(inertial_force, dtype=float) / robot.platform_mass + gravity_vector(robot)
    force = -m_t @ (rotation.T @ v)
    covariance = sensors.acceleration_stddev ** 2 * np.eye(3)
    if angular_velocity is not None:
        omega = sensors.imu_rotation @ np.asarray(angular_velocity, dtype=float)
        r = sensors.imu_position - robot.center_of_mass
        force = force + m_t @ _cross(omega, _cross(omega, r))
        d_omega = m_t @ _centripetal_jacobian(omega, r) @ sensors.imu_rotation
        covariance = covariance + sensors.angular_velocity_stddev ** 2 * d_omega @ d_omega.T
    d_angles = np.column_stack([-m_t @ (turn.T @ v) for turn in turns[1:]])
    return ForcePrediction(force, d_angles, -m_t @ rotation.T / robot.platform_mass,
                           covariance)
