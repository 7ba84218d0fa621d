"""What every forward geometrico-static estimator shares: its result, input checks, cold start.

An estimator keeps a warm start from one measurement to the next. ``solve`` takes the
measured actuated lengths and the external wrench and returns a :class:`SolveResult`; a
failed solve never replaces the warm start, so one bad message cannot poison the next.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from .kinematics import homogenized_wrench, rotation_matrix, wrench_matrix
from .residual import DEFAULT_MU, GeometricoStaticResidual


#: Largest elastic strain t / (E0 A0) of an accepted solution. Steel and fibre ropes break
#: at a few percent; solutions that need more stretch solve the equations, not the robot.
MAX_STRAIN = 0.05


class MeasurementError(ValueError):
    """A measurement that cannot be solved; the message names the field and the value."""


@dataclass
class SolveResult:
    """Outcome of one forward geometrico-static solve.

    Attributes
    ----------
    pose : ndarray, shape (6,)
        [x, y, z, roll, pitch, yaw], m and rad (base frame, R = Rz Ry Rx).
    tensions : ndarray, shape (m,)
        Cable tensions, N, in ``robot.cable_names`` order.
    loss : float
        Homogenized loss L_hat of Eq. (10) at the solution (dimensionless).
    iterations : int
        Solver iterations (weight updates for UFKNN, Jacobian evaluations for LM).
    converged : bool
        True when loss is at most the estimator's threshold, every tension is in
        [0, MAX_STRAIN E0 A0] and every attachment point hangs below its exit point (the
        cable pulls upward).
    solve_time : float
        Wall time of the solve, s.
    message : str
        Why the solver stopped, or what was recovered.
    recovered : bool
        True when the estimator had to leave its warm start (cold start or re-seed).
    input_error : bool
        True when the measurement itself was refused (nothing was solved).
    prediction : ndarray, shape (6 + m,), or None
        UFKNN: the network's own output for this input, before any update for it.
    """

    pose: np.ndarray
    tensions: np.ndarray
    loss: float
    iterations: int
    converged: bool
    solve_time: float = 0.0
    message: str = ''
    recovered: bool = False
    input_error: bool = False
    prediction: object = None

    @property
    def y(self):
        """[pose; tensions], ndarray shape (6 + m,)."""
        return np.concatenate([self.pose, self.tensions])

    @classmethod
    def failed(cls, m, message):
        """A result with NaN outputs, for a measurement that was not solved."""
        return cls(np.full(6, np.nan), np.full(m, np.nan), math.nan, 0, False, 0.0, message,
                   input_error=True)


def check_measurement(robot, lengths, wrench, max_length=None, max_wrench=None):
    """Validate one measurement before any work.

    Parameters
    ----------
    robot : Robot
    lengths : array_like, shape (m,)
        Actuated cable lengths, m, finite and > 0.
    wrench : array_like, shape (6,)
        External wrench [f; tau], N and N m, finite.
    max_length : float, optional
        Longest plausible cable, m; longer lengths are refused as absurd.
    max_wrench : float, optional
        Largest plausible force (N) or torque (N m) component; larger ones are absurd.

    Returns
    -------
    ndarray, shape (m + 6,)
        x = [lengths; wrench], the input of the estimators.

    Raises
    ------
    MeasurementError
    """
    lengths = np.asarray(lengths, dtype=float)
    wrench = np.asarray(wrench, dtype=float)
    if lengths.shape != (robot.m,):
        raise MeasurementError(f'lengths must have shape ({robot.m},), got {lengths.shape}')
    if wrench.shape != (6,):
        raise MeasurementError(f'wrench must have shape (6,), got {wrench.shape}')
    x = np.concatenate([lengths, wrench])
    if not np.isfinite(x).all():
        for name, value in (('lengths', lengths), ('wrench', wrench)):
            if not np.isfinite(value).all():
                raise MeasurementError(f'{name} must be finite, got {value.tolist()}')
    if lengths.min() <= 0.0:
        raise MeasurementError(f'lengths must be > 0 m, got {lengths.tolist()}')
    if max_length is not None and lengths.max() > max_length:
        raise MeasurementError(
            f'lengths must be <= {max_length:.6g} m for this robot, got {lengths.tolist()}')
    if max_wrench is not None and np.abs(wrench).max() > max_wrench:
        raise MeasurementError(f'wrench components must be <= {max_wrench:.6g} N or N m in '
                               f'magnitude for this robot, got {wrench.tolist()}')
    return x


def _span(robot):
    points = np.vstack([robot.exit_points, robot.attachment_points])
    return np.linalg.norm(points.max(axis=0) - points.min(axis=0))


def plausible_max_length(robot, factor=2.0):
    """A generous upper bound on any cable length, m: factor x the robot's largest span."""
    return factor * (_span(robot) + np.linalg.norm(robot.attachment_points, axis=1).max())


def plausible_max_wrench(robot, factor=1000.0):
    """A generous upper bound on a wrench component: factor x m_E g (x span for torques)."""
    return factor * robot.weight * max(1.0, _span(robot))


def seed_guesses(robot, lengths, wrench):
    """Initial guesses y = [s; t] for a cold start, best first.

    Orientation candidates (identity first, then tilts and turns); for each, the position
    that best fits the lengths as rigid cables (a few Gauss-Newton steps from under the
    exit points) and the least-squares tensions of the statics, clipped positive.

    Returns
    -------
    list of ndarray, each shape (6 + m,)
    """
    a, b = robot.exit_points, robot.attachment_points
    lengths = np.asarray(lengths, dtype=float)
    w_h = homogenized_wrench(robot, wrench)
    angles = [(0.0, 0.0, 0.0)]
    for step in (0.4, 0.8, 1.6, 3.0):
        angles += [(0.0, 0.0, step), (0.0, 0.0, -step)]
    for step in (0.3, 0.6):
        angles += [(step, 0.0, 0.0), (-step, 0.0, 0.0), (0.0, step, 0.0), (0.0, -step, 0.0)]
    seeds = []
    for roll, pitch, yaw in angles:
        rot = rotation_matrix(roll, pitch, yaw)
        arms = b @ rot.T
        offsets = arms - a
        p = a.mean(axis=0) - arms.mean(axis=0) - np.array([0.0, 0.0, lengths.mean() * 0.7])
        for _ in range(30):
            d = p + offsets
            dist = np.linalg.norm(d, axis=1)
            jac = d / dist[:, None]
            step = np.linalg.lstsq(jac, lengths - dist, rcond=None)[0]
            p = p + step
            if np.linalg.norm(step) < 1e-12:
                break
        if not np.all(np.isfinite(p)):
            continue
        pose = np.concatenate([p, [roll, pitch, yaw]])
        tensions = np.linalg.lstsq(wrench_matrix(robot, pose), w_h, rcond=None)[0]
        floor = 0.05 * robot.weight / robot.m
        tensions = np.where(np.isfinite(tensions), np.maximum(tensions, floor), floor)
        seeds.append(np.concatenate([pose, tensions]))
    return seeds


class Estimator:
    """Base of the warm-started estimators; subclasses implement :meth:`_solve_from`.

    Parameters
    ----------
    robot : Robot
    mu : float
        Penalty weight of Eq. (10).
    loss_threshold : float
        Largest loss L_hat accepted as converged.
    """

    #: Name used by the bench, the report and the nodes.
    method = ''

    def __init__(self, robot, mu=DEFAULT_MU, loss_threshold=1e-14):
        if not (loss_threshold > 0 and math.isfinite(loss_threshold)):
            raise ValueError(f'loss_threshold must be finite and > 0, got {loss_threshold!r}')
        self.robot = robot
        self.problem = GeometricoStaticResidual(robot, mu)
        self.loss_threshold = float(loss_threshold)
        self.max_length = plausible_max_length(robot)
        self.max_wrench = plausible_max_wrench(robot)
        # Two cables cannot span more than their exit points' distance less the
        # attachment points' distance (triangle inequality), even at MAX_STRAIN.
        a, b = robot.exit_points, robot.attachment_points
        self._span = (np.linalg.norm(a[:, None] - a[None], axis=2)
                      - np.linalg.norm(b[:, None] - b[None], axis=2)) / (1.0 + MAX_STRAIN)
        self._max_tension = MAX_STRAIN * robot.axial_stiffness
        self._exit_z = robot.exit_points[:, 2]
        self.last = None

    def reset(self):
        """Forget the warm start: the next solve is a cold start."""
        self.last = None

    def seed(self, y):
        """Warm-start from a known solution y = [s; t], shape (6 + m,)."""
        self.last = np.array(y, dtype=float)

    def solve(self, lengths, wrench):
        """Solve one measurement, warm-started from the previous good solution.

        Parameters
        ----------
        lengths : array_like, shape (m,)
            Actuated cable lengths l_hat, m, in ``robot.cable_names`` order.
        wrench : array_like, shape (6,)
            External wrench [f; tau] on the platform at P, base frame, N and N m.

        Returns
        -------
        SolveResult
            With NaN outputs and converged False for an invalid measurement.
        """
        start = time.perf_counter()
        try:
            x = check_measurement(self.robot, lengths, wrench, self.max_length,
                                  self.max_wrench)
        except MeasurementError as error:
            return SolveResult.failed(self.robot.m, str(error))
        lengths = x[:self.robot.m]
        gap = self._span - (lengths[:, None] + lengths[None])
        if gap.max() > 0.0:
            i, j = np.unravel_index(np.argmax(gap), gap.shape)
            return SolveResult.failed(self.robot.m, (
                f'lengths cannot both hold: {self.robot.cable_names[i]} ({lengths[i]:.6g} m) '
                f'and {self.robot.cable_names[j]} ({lengths[j]:.6g} m) are too short to '
                f'span their exit points'))
        target = self.problem.target(x)
        result = None
        if self.last is not None:
            result = self._solve_from(self.last, target, x, warm=True)
        if result is None or not result.converged:
            iterations = result.iterations if result is not None else 0
            result = self._cold_start(target, x, iterations)
        if np.abs(result.pose[3:]).max() > math.pi:
            # Report Euler angles in [-pi, pi); the solvers may wander off by whole turns.
            result.pose = np.concatenate([
                result.pose[:3], (result.pose[3:] + math.pi) % (2 * math.pi) - math.pi])
        if result.converged:
            self.last = result.y
        result.solve_time = time.perf_counter() - start
        return result

    def _accept(self, y, loss):
        """Converged: loss below threshold, tensions in [0, MAX_STRAIN E0 A0], cables up.

        A suspended robot hangs below its exit points; equilibria above them (the platform
        flipped over its exit points) solve the equations but are not this robot's.
        """
        tensions = y[6:]
        if not (loss <= self.loss_threshold and tensions.min() >= 0.0
                and tensions.max() <= self._max_tension):
            return False
        if not np.isfinite(y).all():
            return False
        roll, pitch = float(y[3]), float(y[4])
        cp = math.cos(pitch)
        # Height of B_i above A_i: z + (R b_i)_z - a_iz, with R's last row.
        heights = self.robot.attachment_points @ (
            -math.sin(pitch), cp * math.sin(roll), cp * math.cos(roll)) - self._exit_z
        return heights.max() < -y[2]

    def _cold_start(self, target, x, iterations):
        best = None
        m = self.robot.m
        for guess in seed_guesses(self.robot, x[:m], x[m:]):
            result = self._solve_from(guess, target, x, warm=False)
            iterations += result.iterations
            if result.converged:
                best = result
                break
            if best is None or result.loss < best.loss:
                best = result
        best.iterations = iterations
        best.recovered = True
        if not best.converged:
            best.message = f'no seed converged: {best.message}'
        return best

    def _solve_from(self, y0, target, x, warm):
        """Solve from y0 for input x = [lengths; wrench]; return a SolveResult.

        ``warm`` says whether y0 is the previous solution; solve_time is set by solve.
        """
        raise NotImplementedError
