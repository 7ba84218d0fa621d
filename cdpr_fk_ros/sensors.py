"""The robot's sensors beyond the winch encoders: their configuration and measurement models.

Three optional sensors (each message may carry any of them, or none):

* an **IMU** on the platform: its orientation (a unit quaternion, the IMU frame in the
  IMU's own world frame, as ``sensor_msgs/Imu`` writes it), its specific force and its
  angular rate (IMU frame);
* **load cells**, one per cable, that read its tension at the exit end (at the winch or
  pulley) or at the platform end (``loads.end``);
* **swivel encoders**, one per swivel pulley, that read its swivel angle gamma_i
  (:mod:`cdpr_fk_ros.pulley`).

Frames. R is the platform's rotation in the base frame (the pose's Euler angles). The IMU
frame's rotation in the platform frame is M (``robot.imu_orientation``), the IMU's world
frame's rotation in the base frame is W (``imu.world_orientation``), so the IMU reads

    R_imu = W^T R M.

Each sensor row is a *whitened residual*, (predicted - measured) / sd, so that a solve
over all of them is weighted least squares (:mod:`cdpr_fk_ros.fusion`):

* IMU: rho = log(R_meas^T R_imu), the rotation vector (IMU frame) that takes the measured
  orientation to the estimated one, whitened by the message's covariance or
  ``noise.orientation_stddev``; with ``imu.use_yaw`` false, only its two components normal
  to the world's vertical (the tilt) enter. Its derivative is taken to first order in rho
  (the right Jacobian of SO(3) is the identity to within |rho| / 2, 0.4 % at 0.5 degrees);
* load cell i: (T_i - load_i) / sd, T_i the model's tension at that end;
* swivel encoder i: wrap(gamma_i - meas_i) / sd, wrapped to [-pi, pi);
* accelerometer, with ``imu.use_acceleration`` (and the message's wrench in the readings):
  f(R, F) - f_meas, whitened by its covariance, f(R, F) the specific force that the
  inertial force F (the fused wrench's force less the message's) implies at the pose's R
  (:func:`cdpr_fk_ros.dynamics.specific_force_prediction`): three rows, ``accel.x``,
  ``accel.y``, ``accel.z``.

Every row comes with its derivatives with respect to the solver's unknowns y and the
measurement x = [lengths; f; tau] (a sagging cable's exit-end tension depends on its
length), so the fused solve, its covariance and its consistency test take them as they
take the cable equations.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
import math
from typing import Any, cast, Protocol, TypeGuard

import numpy as np

from .rotation import (body_rates, matrix_quaternion,  # noqa: F401 (exported)
                       quaternion_matrix, rotation_and_derivatives,
                       rotation_matrix, rotation_vector)
from .dynamics import specific_force_prediction
from .pulley import swivel_references
from .robot import Robot, RobotDescriptionError
from .typing_ import ArrayLike, FloatArray, Parameters, Vector

IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)
LOAD_ENDS = ('exit', 'platform')

#: The sensors' keys in the robot file (and the nodes' parameters of the same name):
#: key -> (default, description with unit).
SENSOR_KEYS = {
    'robot.imu_orientation': (list(IDENTITY_QUATERNION), "the IMU frame's rotation in the "
                              'platform frame, quaternion x, y, z, w (default identity)'),
    'robot.imu_position': ([0.0, 0.0, 0.0], 'where the IMU sits, platform frame, m: x, y, z '
                           '(default [0, 0, 0], P)'),
    'robot.platform_inertia': ([], 'the platform\'s inertia about its centre of mass, '
                               'platform frame, kg m^2: Ixx, Iyy, Izz, Ixy, Ixz, Iyz (default '
                               'empty: no rotational inertial term)'),
    'robot.swivel_names': ([], 'JointState names of the swivel encoders, one per cable, in '
                           'cable order (default: each cable name with the suffix _swivel)'),
    'imu.world_orientation': (list(IDENTITY_QUATERNION), "the rotation of the IMU's own world "
                              'frame (ENU, or whatever its filter uses) in the base frame, '
                              'quaternion x, y, z, w (default identity)'),
    'imu.use_yaw': (True, 'use the IMU\'s yaw; false for an IMU without a magnetometer: only '
                    'its tilt enters'),
    'imu.use_acceleration': (False, "use the IMU's specific force (and, with "
                             'robot.platform_inertia, its angular rate) for the platform\'s '
                             'inertial wrench: quasi-dynamic statics'),
    'loads.end': ('exit', 'where the load cells read the tension: exit (at the winch or '
                  'pulley, the default) or platform'),
    'noise.orientation_stddev': (math.radians(0.5), 'IMU orientation noise, rad, per axis: '
                                 'one value or 3 (IMU frame; default 0.5 degrees), when the '
                                 'message gives no covariance'),
    'noise.acceleration_stddev': (0.05, 'IMU specific-force noise per axis, m/s^2 (default '
                                  '0.05)'),
    'noise.angular_velocity_stddev': (0.005, 'IMU angular-rate noise per axis, rad/s (default '
                                      '0.005)'),
    'noise.load_stddev': (0.5, 'load-cell noise, N: one value or one per cable (default 0.5)'),
    'noise.swivel_stddev': (1e-3, 'swivel-encoder noise, rad: one value or one per cable '
                            '(default 0.001)'),
}


def _numbers(params: Parameters, key: str, count: tuple[int, ...], default: Any,
             low: float | None = None) -> FloatArray:
    value = params.get(key, default)
    array = list(value) if isinstance(value, (list, tuple)) else [value]
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in array) or \
            not all(math.isfinite(v) for v in array):
        raise RobotDescriptionError(f'{key} must be finite numbers, got {value!r}')
    if len(array) not in count:
        wanted = ' or '.join(str(c) for c in count)
        raise RobotDescriptionError(f'{key} must have {wanted} values, got {len(array)}')
    if low is not None and any(v < low for v in array):
        raise RobotDescriptionError(f'{key} must be >= {low}, got {value!r}')
    return np.asarray(array, dtype=float)


def _quaternion(params: Parameters, key: str) -> FloatArray:
    q = _numbers(params, key, (4,), SENSOR_KEYS[key][0])
    if abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise RobotDescriptionError(
            f'{key} must be a unit quaternion x, y, z, w, got {q.tolist()!r} '
            f'(norm {np.linalg.norm(q):.6g})')
    return quaternion_matrix(q)


def _flag(params: Parameters, key: str) -> bool:
    value = params.get(key, SENSOR_KEYS[key][0])
    if not isinstance(value, bool):
        raise RobotDescriptionError(f'{key} must be true or false, got {value!r}')
    return value


@dataclass(frozen=True)
class Sensors:
    """The sensors' configuration (:data:`SENSOR_KEYS`).

    Attributes
    ----------
    imu_rotation : ndarray, shape (3, 3)
        M, the IMU frame's rotation in the platform frame.
    imu_position : ndarray, shape (3,)
        The IMU's position in the platform frame, m.
    world_rotation : ndarray, shape (3, 3)
        W, the IMU's world frame's rotation in the base frame.
    use_yaw, use_acceleration : bool
    load_end : str
        'exit' or 'platform'.
    platform_inertia : ndarray, shape (3, 3), or None
        About the centre of mass, platform frame, kg m^2.
    swivel_names : tuple of str, length m
    orientation_stddev : ndarray, shape (3,)
        rad, IMU frame.
    acceleration_stddev, angular_velocity_stddev : float
        m/s^2 and rad/s, per axis.
    load_stddev, swivel_stddev : ndarray, shape (m,)
        N and rad.
    """

    imu_rotation: FloatArray
    imu_position: FloatArray
    world_rotation: FloatArray
    use_yaw: bool
    use_acceleration: bool
    load_end: str
    platform_inertia: FloatArray | None
    swivel_names: tuple[str, ...]
    orientation_stddev: FloatArray
    acceleration_stddev: float
    angular_velocity_stddev: float
    load_stddev: FloatArray
    swivel_stddev: FloatArray


def sensors_from_parameters(params: Parameters, robot: Robot) -> Sensors:
    """The :class:`Sensors` of flat parameters (:data:`SENSOR_KEYS`; defaults for those
    absent).

    Raises
    ------
    RobotDescriptionError
        Naming the key and the value.
    """
    m = robot.m
    end = params.get('loads.end', 'exit')
    if end not in LOAD_ENDS:
        raise RobotDescriptionError(f'loads.end must be exit or platform, got {end!r}')
    inertia = _numbers(params, 'robot.platform_inertia', (0, 6), [])
    platform_inertia: FloatArray | None = None
    if inertia.size:
        ixx, iyy, izz, ixy, ixz, iyz = inertia.tolist()
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if np.linalg.eigvalsh(inertia)[0] <= 0.0:
            raise RobotDescriptionError(
                f'robot.platform_inertia must be positive definite, got '
                f'{params["robot.platform_inertia"]!r}')
        platform_inertia = inertia
    names = params.get('robot.swivel_names', [])
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) and n
                                                       for n in names):
        raise RobotDescriptionError(f'robot.swivel_names must be names, got {names!r}')
    if names and len(names) != m:
        raise RobotDescriptionError(
            f'robot.swivel_names must have m = {m} names, got {len(names)}')
    if not names:
        names = [f'{name}_swivel' for name in robot.cable_names]
    return Sensors(
        imu_rotation=_quaternion(params, 'robot.imu_orientation'),
        imu_position=_numbers(params, 'robot.imu_position', (3,), [0.0] * 3),
        world_rotation=_quaternion(params, 'imu.world_orientation'),
        use_yaw=_flag(params, 'imu.use_yaw'),
        use_acceleration=_flag(params, 'imu.use_acceleration'),
        load_end=end,
        platform_inertia=platform_inertia,
        swivel_names=tuple(names),
        orientation_stddev=np.broadcast_to(_numbers(
            params, 'noise.orientation_stddev', (1, 3),
            SENSOR_KEYS['noise.orientation_stddev'][0], low=0.0), (3,)).copy(),
        acceleration_stddev=float(_numbers(
            params, 'noise.acceleration_stddev', (1,),
            SENSOR_KEYS['noise.acceleration_stddev'][0], low=0.0)[0]),
        angular_velocity_stddev=float(_numbers(
            params, 'noise.angular_velocity_stddev', (1,),
            SENSOR_KEYS['noise.angular_velocity_stddev'][0], low=0.0)[0]),
        load_stddev=np.broadcast_to(_numbers(
            params, 'noise.load_stddev', (1, m), SENSOR_KEYS['noise.load_stddev'][0],
            low=0.0), (m,)).copy(),
        swivel_stddev=np.broadcast_to(_numbers(
            params, 'noise.swivel_stddev', (1, m), SENSOR_KEYS['noise.swivel_stddev'][0],
            low=0.0), (m,)).copy())


@dataclass
class Readings:
    """One message's optional measurements; None (or NaN entries) where absent.

    Attributes
    ----------
    imu_quaternion : array_like, shape (4,), or None
        The IMU frame in its world frame, x, y, z, w.
    imu_covariance : array_like, shape (3, 3), or None
        Of the orientation, rad^2, IMU frame; None: ``noise.orientation_stddev``.
    specific_force : array_like, shape (3,), or None
        m/s^2, IMU frame (what an accelerometer reads: a - g; +g up at rest).
    angular_velocity : array_like, shape (3,), or None
        rad/s, IMU frame.
    loads : array_like, shape (m,), or None
        Load cells, N, in cable order; NaN: no reading for that cable.
    swivels : array_like, shape (m,), or None
        Swivel encoders, rad, in cable order; NaN: no reading.
    wrench : array_like, shape (6,), or None
        The message's wrench input without the inertial wrench, N and N m (base frame, at
        P): set by the estimator with ``imu.use_acceleration`` so that the specific force
        gives rows (:meth:`SensorModel.rows`); None: it gives none.
    """

    imu_quaternion: Vector | None = None
    imu_covariance: ArrayLike | None = None
    specific_force: Vector | None = None
    angular_velocity: Vector | None = None
    loads: Vector | None = None
    swivels: Vector | None = None
    wrench: Vector | None = None

    def empty(self) -> bool:
        """True when no row-giving sensor (IMU orientation, load, swivel) is present."""
        return self.imu_quaternion is None and not _present(self.loads) and \
            not _present(self.swivels)


def _present(values: ArrayLike | None) -> TypeGuard[ArrayLike]:
    return values is not None and bool(np.isfinite(np.asarray(values, dtype=float)).any())


@dataclass
class SensorRows:
    """Whitened residual rows of the optional sensors at one solution.

    Attributes
    ----------
    values : ndarray, shape (k,)
        (predicted - measured) / sd.
    jac_y : ndarray, shape (k, n)
        d values / dy (the solver's unknowns).
    jac_x : ndarray, shape (k, m + 6)
        d values / dx (the measurement [lengths; f; tau]).
    groups : list of (str, list of int)
        Per measurement, its bench column name (``imu``, ``load_3``, ``meas_swivel_1``) and
        its rows: the units a fault is ascribed to.
    """

    values: FloatArray
    jac_y: FloatArray
    jac_x: FloatArray
    groups: list[tuple[str, list[int]]] = field(default_factory=list)


def _whitener(covariance: ArrayLike) -> FloatArray:
    """L^-1 for covariance = L L^T (the rows it whitens), or ValueError."""
    covariance = np.asarray(covariance, dtype=float)
    k = len(covariance)
    if covariance.shape != (k, k) or not np.isfinite(covariance).all():
        raise ValueError(f'imu_covariance must be a finite 3 x 3 matrix, got {covariance!r}')
    try:
        return np.linalg.inv(np.linalg.cholesky(0.5 * (covariance + covariance.T)))
    except np.linalg.LinAlgError:
        raise ValueError('imu_covariance must be positive definite, got '
                         f'{covariance.tolist()!r}') from None


def _tilt_basis(vertical: FloatArray) -> FloatArray:
    """Two unit vectors normal to ``vertical`` (unit, shape (3,)), rows of (2, 3)."""
    helper = np.eye(3)[int(np.argmin(np.abs(vertical)))]
    u1 = np.cross(vertical, helper)
    u1 /= np.linalg.norm(u1)
    return np.array([u1, np.cross(vertical, u1)])


class TensionModel(Protocol):
    """What :meth:`SensorModel.rows` needs of a cable model (``make_residual``'s): the
    tensions at both ends of each cable at a solution y of a measurement x,
    (at the platform (m,), at the exit (m,)), N."""

    def tensions(self, y: FloatArray, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        ...


class SensorModel:
    """Whitened residual rows of a message's optional sensors (see the module docstring).

    Parameters
    ----------
    robot : Robot
    sensors : Sensors
    """

    def __init__(self, robot: Robot, sensors: Sensors) -> None:
        self.robot = robot
        self.sensors = sensors
        self.m = robot.m
        self._references = swivel_references(robot.pulley_axes)
        # W^T and M^T (robot.imu_orientation, imu.world_orientation).
        self._world_t = sensors.world_rotation.T.copy()
        self._imu_t = sensors.imu_rotation.T.copy()
        self._orientation_whitener = np.diag(1.0 / np.where(
            sensors.orientation_stddev > 0, sensors.orientation_stddev, np.inf))

    def validate(self, readings: Readings) -> None:
        """Refuse readings of the wrong shape or value, naming the field.

        Raises
        ------
        ValueError
        """
        m = self.m
        if readings.imu_quaternion is not None:
            q = np.asarray(readings.imu_quaternion, dtype=float)
            if q.shape != (4,) or not np.isfinite(q).all() or \
                    abs(np.linalg.norm(q) - 1.0) > 1e-2:
                raise ValueError(f'imu orientation must be a unit quaternion x, y, z, w, got '
                                 f'{q.tolist()!r}')
            if readings.imu_covariance is not None:
                covariance = np.asarray(readings.imu_covariance, dtype=float)
                if covariance.shape != (3, 3):
                    raise ValueError(f'imu_covariance must be 3 x 3, got shape '
                                     f'{covariance.shape}')
                _whitener(covariance)
            elif (self.sensors.orientation_stddev <= 0).any():
                raise ValueError('noise.orientation_stddev must be > 0 to use an IMU '
                                 'orientation without a covariance')
        for name, values, sd in (('loads', readings.loads, self.sensors.load_stddev),
                                 ('swivels', readings.swivels, self.sensors.swivel_stddev)):
            if values is None:
                continue
            values = np.asarray(values, dtype=float)
            if values.shape != (m,):
                raise ValueError(f'{name} must have m = {m} values, got shape {values.shape}')
            if np.isinf(values).any():
                raise ValueError(f'{name} must be finite or NaN (absent), got '
                                 f'{values.tolist()!r}')
            given = np.isfinite(values)
            if (sd[given] <= 0).any():
                raise ValueError(f'noise.{name[:-1]}_stddev must be > 0 for a {name[:-1]} '
                                 'reading')
        if _present(readings.swivels) and not self.robot.has_pulleys:
            raise ValueError('swivel readings need a robot with swivel pulleys '
                             '(robot.pulley_radius > 0)')

    def imu_prediction(self, pose: ArrayLike) -> FloatArray:
        """R_imu = W^T R M: the IMU frame in its world frame at the pose, ndarray (3, 3)."""
        roll, pitch, yaw = np.asarray(pose, dtype=float)[3:6].tolist()
        return self._world_t.dot(rotation_matrix(roll, pitch, yaw)).dot(self.sensors.imu_rotation)

    def rows(self, problem: TensionModel, y: FloatArray, x: FloatArray,
             readings: Readings) -> SensorRows:
        """The whitened rows of ``readings`` at the solution y of the measurement x.

        Parameters
        ----------
        problem : GeometricoStaticResidual or CatenaryResidual
            Gives the tensions at both ends.
        y : ndarray, shape (n,)
        x : ndarray, shape (m + 6,)
        readings : Readings

        Returns
        -------
        SensorRows
        """
        n = len(y)
        m = self.m
        values: list[float] = []
        jac_y: list[Any] = []
        jac_x: list[Any] = []
        groups: list[tuple[str, list[int]]] = []

        def add(name: str, rows: Iterable[float], dy: Iterable[Any],
                dx: Iterable[Any]) -> None:
            start = len(values)
            values.extend(rows)
            jac_y.extend(dy)
            jac_x.extend(dx)
            groups.append((name, list(range(start, len(values)))))

        if readings.imu_quaternion is not None:
            add('imu', *self._imu_rows(y, readings))
        if _present(readings.loads):
            platform, exit_end = problem.tensions(y, x)
            model = platform if self.sensors.load_end == 'platform' or \
                self.robot.cable_model != 'catenary' else exit_end
            loads = np.asarray(readings.loads, dtype=float)
            for i in np.flatnonzero(np.isfinite(loads)).tolist():
                sd = self.sensors.load_stddev[i]
                dy, dx = self._load_derivatives(problem, y, x, i)
                add(f'load_{i + 1}', [(model[i] - loads[i]) / sd], [dy / sd], [dx / sd])
        if readings.wrench is not None and readings.specific_force is not None and \
                self.sensors.use_acceleration:
            for name, value, dy, dx in self._force_rows(y, x, readings):
                add(name, [value], [dy], [dx])
        if _present(readings.swivels):
            for i, value, dy in self._swivel_rows(y, readings.swivels):
                sd = self.sensors.swivel_stddev[i]
                add(f'meas_swivel_{i + 1}', [value / sd], [dy / sd], [np.zeros(m + 6)])
        return SensorRows(np.array(values, dtype=float),
                          np.array(jac_y, dtype=float).reshape(-1, n),
                          np.array(jac_x, dtype=float).reshape(-1, m + 6), groups)

    def _imu_rows(self, y: FloatArray, readings: Readings
                  ) -> tuple[list[float], FloatArray, FloatArray]:
        n = len(y)
        # Not None: rows() asks only then.
        measured = quaternion_matrix(cast('Iterable[float]', readings.imu_quaternion))
        predicted = self.imu_prediction(y)
        roll, pitch = y[3:5].tolist()
        rho = rotation_vector(measured.T.dot(predicted))
        # d rho / d angle_j: the IMU-frame rotation that the angle's change makes,
        # M^T vee(R^T dR/dangle_j) (first order in rho).
        dangle = self._imu_t.dot(body_rates(roll, pitch))
        whitener = self._orientation_whitener if readings.imu_covariance is None else \
            _whitener(readings.imu_covariance)
        if not self.sensors.use_yaw:
            # The world's vertical in the IMU frame; only rotations normal to it (tilt).
            basis = _tilt_basis(predicted[2])
            covariance = np.linalg.inv(whitener.T @ whitener)
            whitener = _whitener(basis @ covariance @ basis.T) @ basis
        k = len(whitener)
        dy = np.zeros((k, n))
        dy[:, 3:6] = whitener.dot(dangle)
        return whitener.dot(rho).tolist(), dy, np.zeros((k, self.m + 6))

    def _force_rows(self, y: FloatArray, x: FloatArray, readings: Readings
                    ) -> list[tuple[str, float, FloatArray, FloatArray]]:
        """(name, whitened row, d/dy, d/dx) of the accelerometer's three rows."""
        m = self.m
        # Not None: rows() asks only then.
        wrench = np.asarray(cast('ArrayLike', readings.wrench), dtype=float)
        measured = np.asarray(cast('ArrayLike', readings.specific_force), dtype=float)
        prediction = specific_force_prediction(
            self.robot, self.sensors, rotation_and_derivatives(*y[3:6]),
            x[m:m + 3] - wrench[:3], readings.angular_velocity)
        whitener = _whitener(prediction.covariance)
        dy = np.zeros((3, len(y)))
        dy[:, 3:6] = whitener @ prediction.d_angles
        dx = np.zeros((3, m + 6))
        dx[:, m:m + 3] = whitener @ prediction.d_force
        values = whitener @ (prediction.force - measured)
        return [(f'accel.{axis}', float(values[k]), dy[k], dx[k])
                for k, axis in enumerate('xyz')]

    def _load_derivatives(self, problem: TensionModel, y: FloatArray, x: FloatArray,
                          i: int) -> tuple[FloatArray, FloatArray]:
        """d T_i / dy and d T_i / dx of cable i's tension at the load cell's end."""
        n, m = len(y), self.m
        dy, dx = np.zeros(n), np.zeros(m + 6)
        if self.robot.cable_model != 'catenary':
            dy[6 + i] = 1.0
            return dy, dx
        h, v = float(y[6 + i]), float(y[6 + m + i])
        platform = self.sensors.load_end == 'platform'
        if platform or not self.robot.has_pulleys or \
                self.robot.per_cable(self.robot.pulley_radius)[i] == 0.0:
            weight = 0.0 if platform else self.robot.per_cable(self.robot.cable_weight)[i]
            vertical = v + weight * float(x[i])
            tension = math.hypot(h, vertical)
            dy[6 + i], dy[6 + m + i] = h / tension, vertical / tension
            dx[i] = weight * vertical / tension
            return dy, dx
        # Over a swivel pulley the exit-end tension is the one at the tangent point: its
        # derivatives by central differences in (H, V, L0), three of its own values each.
        for column, (index, target) in enumerate(((6 + i, dy), (6 + m + i, dy), (i, dx))):
            step = 1e-6 * max(1.0, abs(float((y if column < 2 else x)[index])))
            values: list[float] = []
            for sign in (1.0, -1.0):
                yy, xx = y.copy(), x.copy()
                if column < 2:
                    yy[index] += sign * step
                else:
                    xx[index] += sign * step
                values.append(problem.tensions(yy, xx)[1][i])
            target[index] = (values[0] - values[1]) / (2.0 * step)
        return dy, dx

    def _swivel_rows(self, y: FloatArray, measured: ArrayLike
                     ) -> list[tuple[int, float, FloatArray]]:
        """(cable, wrapped predicted - measured, d gamma / dy) per swivel reading."""
        n = len(y)
        turns = rotation_and_derivatives(*y[3:6])
        rotation = turns[0]
        b = self.robot.attachment_points
        d = y[:3] + b @ rotation.T - self.robot.exit_points
        out: list[tuple[int, float, FloatArray]] = []
        measured = np.asarray(measured, dtype=float)
        for i in np.flatnonzero(np.isfinite(measured)).tolist():
            axis = self.robot.pulley_axes[i]
            q = d[i] - (d[i] @ axis) * axis
            rho = float(np.linalg.norm(q))
            normal = q / rho
            reference = self._references[i]
            gamma = math.atan2(float(np.cross(reference, normal) @ axis),
                               float(reference @ normal))
            value = (gamma - measured[i] + math.pi) % (2.0 * math.pi) - math.pi
            # d gamma / dB = (a x n) / rho; dB/ds: the identity, then dR/dangle b_i.
            gradient = np.cross(axis, normal) / rho
            dy = np.zeros(n)
            dy[:3] = gradient
            dy[3:6] = [gradient @ (turn @ b[i]) for turn in turns[1:]]
            out.append((i, value, dy))
        return out


def sensor_model(params: Parameters, robot: Robot) -> SensorModel:
    """The :class:`SensorModel` of flat parameters (:func:`sensors_from_parameters`)."""
    return SensorModel(robot, sensors_from_parameters(params, robot))
