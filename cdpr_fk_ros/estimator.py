"""What every forward geometrico-static estimator shares: its result, input checks, the
active set of taut cables, the physical checks of a solution and the cold start.

An estimator keeps a warm start from one measurement to the next. ``solve`` takes the
measured actuated lengths and the external wrench and returns a :class:`SolveResult`; a
failed solve never replaces the warm start, so one bad message cannot poison the next.

A solution is reported as converged only when it is the robot's: the solver's loss is
below threshold, every taut cable pulls (t_i >= 0) and every slack cable's ends are no
farther apart than its length (complementarity), each taut tension lies within
[robot.min_tension, robot.max_tension], every attachment point hangs below its exit point,
the equilibrium is stable (:mod:`cdpr_fk_ros.equilibrium`), and the pose is one the robot
can take: in its workspace box, no two cables crossing, no cable through the platform's
body (:mod:`cdpr_fk_ros.admissibility`). Otherwise ``message`` says which check failed.
"""

import dataclasses
from dataclasses import dataclass, field
import enum
import itertools
import math
import operator
import time

import numpy as np
from scipy.linalg.lapack import dpotrf

from .admissibility import Admissibility
from .branches import BranchWatch
from .dynamics import inertial_wrench
from .equilibrium import potential_energy, relax, scale_stiffness
from .fusion import FaultTracker, Fusion
from .kinematics import (applied_wrench, attachment_positions, elongated_lengths,
                         homogenized_wrench, wrench_matrix)
from .pulley import swivel_angles, swivel_references
from .residual import DEFAULT_MU, make_residual, slack_cables
from .rotation import euler_angles, quaternion_matrix, rotation_matrix
from .sensors import SensorModel
from .robot import center_of_mass_value, MAX_STRAIN, platform_mass_value

#: A slack cable whose ends are farther apart than its length by more than this (m) must
#: be taut: the active set takes it back.
SLACK_TOLERANCE = 1e-9
#: An equilibrium whose scaled stiffness has its smallest eigenvalue below this share of
#: its largest diagonal entry is neutral to rounding: it is refused as not stable (its
#: margin could come out <= 0 when it is computed).
NEUTRAL_MARGIN = 1e-9
#: The identity that the margin's shift scales.
_EYE6 = np.eye(6)
#: With the accelerometer's rows (:meth:`Estimator._inertial`) the wrench's force is a soft
#: input whose prior is the inertial force at a reference orientation with this many times
#: its standard deviation m noise.acceleration_stddev: the rows, not the prior, weigh it
#: (the prior's information is 1e-6 of theirs).
VAGUE_FORCE = 1e3
#: The accelerometer's rows' names (:meth:`cdpr_fk_ros.sensors.SensorModel.rows`).
ACCEL_CHANNELS = ('accel.x', 'accel.y', 'accel.z')
#: Cold start: the orientations (roll, pitch, yaw) of the seeds, rad, in the order tried:
#: level first, then a tilt each way and turns each way, before the larger ones, so that
#: the first few seeds already reach the basins of the likely equilibria.
SEED_ORIENTATIONS = (
    [(0.0, 0.0, 0.0)]
    + [(0.3, 0.0, 0.0), (-0.3, 0.0, 0.0), (0.0, 0.3, 0.0), (0.0, -0.3, 0.0)]
    + [(0.0, 0.0, 0.8), (0.0, 0.0, -0.8)]
    + [(0.6, 0.0, 0.0), (-0.6, 0.0, 0.0), (0.0, 0.6, 0.0), (0.0, -0.6, 0.0)]
    + [(0.0, 0.0, s * step) for step in (0.4, 1.6, 3.0) for s in (1.0, -1.0)])


def _cube_turns():
    """The 23 rotations of a cube other than the identity, as (roll, pitch, yaw), rad."""
    turns = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            rotation = np.zeros((3, 3))
            rotation[range(3), perm] = signs
            if np.linalg.det(rotation) > 0.0 and not np.allclose(rotation, np.eye(3)):
                turns.append(tuple(round(a, 12) for a in euler_angles(rotation)))
    return turns


#: Cold start, after SEED_ORIENTATIONS: the other rotations of a cube (half turns about
#: each axis, quarter turns, third turns about the diagonals), so that the platform is
#: seeded upside down and on each side too; a platform tied below its centre hangs so.
WIDE_ORIENTATIONS = _cube_turns()
#: Cold start: a seed is relaxed by this many steps at a time, at most RELAX_STEPS in all,
#: and stops once within BASIN_TOLERANCE (m, and rad) of an equilibrium already found.
RELAX_CHUNK = 5
RELAX_STEPS = 60
BASIN_TOLERANCE = 1e-3
#: Cold start: stop once the lowest-energy equilibrium found has been reached from this
#: many seeds, unless there is a sign of others: two found, or the lowest tilted beyond
#: WIDE_TILT (rad, the largest tilt of SEED_ORIENTATIONS), a landscape that reaches beyond
#: the first seeds. Then every seed is tried.
CONFIRMATIONS = 3
WIDE_TILT = 0.6
#: Cold start: the count is complete (``solutions_complete``) when every seed was tried and
#: each equilibrium found was reached from at least this many seeds.
COMPLETE_HITS = 2
#: Cold start: two equilibria closer than this (m, and rad) are the same one.
SAME_EQUILIBRIUM = 1e-5


class Status(enum.Enum):
    """A solve's outcome (:attr:`SolveResult.status`); its ``message`` says it in words,
    with the values."""

    #: Converged, and every check passed.
    CONVERGED = 'converged'
    #: The measurement (or a sensor reading) was refused before any solve.
    INPUT_REFUSED = 'input refused'
    #: The solver stopped without reaching the loss threshold.
    NOT_CONVERGED = 'not converged'
    #: The set of taut cables cannot be made consistent (it cycles, or a catenary cable
    #: would be slack).
    ACTIVE_SET = 'inconsistent active set'
    #: The platform is above an exit point.
    ABOVE_EXIT = 'above an exit point'
    #: A taut cable's tension is outside its robot.min_tension..robot.max_tension.
    IMPLAUSIBLE_TENSION = 'implausible tension'
    #: The equilibrium is unstable.
    UNSTABLE = 'unstable equilibrium'
    #: A stable equilibrium the robot cannot take (:mod:`cdpr_fk_ros.admissibility`).
    INADMISSIBLE = 'inadmissible pose'
    #: A cold start found no stable, plausible equilibrium (``cause``: the last seed's).
    NO_EQUILIBRIUM = 'no stable, plausible equilibrium'
    #: The fused solve (:mod:`cdpr_fk_ros.fusion`) could not solve the cable equations.
    FUSION_FAILED = 'fused solve failed'


class Start(enum.Enum):
    """Where the solve of a reported solution started (:attr:`SolveResult.start`)."""

    #: Nothing was solved: the measurement was refused.
    NONE = 'none'
    #: The previous message's solution (the warm start).
    WARM = 'warm start'
    #: The energy descent from the previous pose, after the warm start failed.
    RELAX = 'descent from the last pose'
    #: The cold start's seed search (:meth:`Estimator._cold_start`).
    SEEDS = 'seeds'
    #: UFKNN: the learned map's predicted pose with the statics' tensions there.
    LEARNED = 'learned prediction'
    #: UFKNN: the energy descent from the learned map's predicted pose.
    LEARNED_DESCENT = 'descent from the learned prediction'
    #: UFKNN: a learned start checked by the seed search (where the trainer met several
    #: equilibria), which found none lower: the learned start's solution stands.
    LEARNED_CHECKED = 'learned prediction, checked by the seeds'
    #: UFKNN: the seed search that checked a learned start reached its equilibrium: the
    #: seeds' solve is reported.
    LEARNED_SAME_SEED = 'seeds, the learned prediction\'s equilibrium'
    #: UFKNN: the seed search that checked a learned start found a lower equilibrium.
    LEARNED_LOWER_SEED = 'seeds, lower than the learned prediction'
    #: UFKNN: Levenberg-Marquardt's solution, after the seeds failed.
    LM = 'Levenberg-Marquardt re-seed'
    #: With fusion: the last message's fused estimate, the square solve refused.
    LAST_FUSED = 'last fused estimate'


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
        Cable tensions at the platform, N, in ``robot.cable_names`` order; exactly 0 for a
        slack cable.
    loss : float
        Homogenized loss L_hat of Eq. (10) at the solution (dimensionless).
    iterations : int
        Solver iterations (weight updates for UFKNN, Jacobian evaluations for LM).
    converged : bool
        True when the solution passes every check of the module docstring.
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
    taut : ndarray of bool, shape (m,), or None
        The active set: True for a taut cable, False for a slack one.
    stability_margin : float
        Smallest eigenvalue of the scaled stiffness at the solution, N/m (> 0: stable;
        see :mod:`cdpr_fk_ros.equilibrium`); NaN when not computed. Computed from
        ``scaled_stiffness`` when asked for.
    scaled_stiffness : ndarray, shape (6, 6), or None
        S K S at the solution (N/m), when the stability check was reached.
    solutions : int
        Distinct stable, plausible equilibria a cold start found for this measurement (the
        lowest in potential energy is reported); 1 for a warm start, which follows
        continuity; 0 when none was accepted. A lower bound unless ``solutions_complete``.
    solutions_complete : int
        1 when a cold start's count is complete by the test of :meth:`Estimator._cold_start`
        (every seed tried, each equilibrium reached from COMPLETE_HITS seeds or more), else 0
        (always 0 for a warm start).
    energy_gap : float
        A cold start: potential energy of the second-lowest equilibrium found less the
        lowest's, J (how far a branch jump is); NaN when fewer than two were found.
    branch_excess : float
        A warm start: how far the branch it follows was above the lowest equilibrium that
        the last branch watch found, J, at the measurement that watch solved (0: it is the
        lowest; > 0: another equilibrium is lower); NaN before any watch has finished
        (:mod:`cdpr_fk_ros.branches`).
    solution : ndarray, or None
        The solver's own unknowns: [pose; tensions] for straight cables, [pose; H; V] for
        the catenary (see :mod:`cdpr_fk_ros.residual`).
    exit_tensions : ndarray, shape (m,)
        Tensions at the exit points, N (a winch-side load cell reads them); ``tensions``
        when not given, as for straight cables.
    swivel_angles : ndarray, shape (m,), or None
        Each swivel pulley's angle gamma_i at the solution, rad
        (:func:`cdpr_fk_ros.pulley.swivel_angles`); None for a robot without pulleys or a
        solve that did not converge.
    inadmissible : Inadmissible, or None
        A stable equilibrium that is not a pose the robot can take: which geometric check
        failed, and the cables (:mod:`cdpr_fk_ros.admissibility`).
    fusion : FusionResult, or None
        With optional sensors (:mod:`cdpr_fk_ros.fusion`): the weighted solve's chi^2, its
        degrees of freedom and p-value, the suspect measurement and the covariance; the
        pose and tensions are then the fused estimate. None without sensor rows.
    status : Status
        The outcome: CONVERGED, INPUT_REFUSED or NOT_CONVERGED unless a check refused the
        solution, which sets its own (:meth:`refuse`).
    cause : Status, or None
        NO_EQUILIBRIUM: why the last seed's solution was refused.
    recovered_from : Status, or None
        A cold start after the warm start failed: the warm start's status.
    start : Start
        Where the solve of the reported solution started: the warm start, a descent, the
        seeds, the learned map, ... (NONE: nothing was solved).
    cable_states : CableStates, or None
        The residual's cable states at ``solution`` when the solver computed them there
        (:meth:`cdpr_fk_ros.residual.GeometricoStaticResidual.states`), which the check and
        the tensions reuse; None: computed when needed.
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
    taut: object = None
    scaled_stiffness: object = None
    solutions: int = 0
    solution: object = None
    solutions_complete: int = 0
    energy_gap: float = math.nan
    branch_excess: float = math.nan
    exit_tensions: object = None
    swivel_angles: object = None
    inadmissible: object = None
    fusion: object = None
    status: object = None
    cause: object = None
    recovered_from: object = None
    cable_states: object = None
    start: Start = Start.NONE

    def __post_init__(self):
        if self.exit_tensions is None:
            self.exit_tensions = self.tensions
        if self.status is None:
            self.status = Status.CONVERGED if self.converged else (
                Status.INPUT_REFUSED if self.input_error else Status.NOT_CONVERGED)

    @property
    def stability_margin(self):
        """See the class docstring."""
        if self.scaled_stiffness is None:
            return math.nan
        return float(np.linalg.eigvalsh(self.scaled_stiffness)[0])

    @property
    def y(self):
        """[pose; tensions], ndarray shape (6 + m,)."""
        return np.concatenate([self.pose, self.tensions])

    @property
    def slack(self):
        """0-based indices of the slack cables, list of int."""
        return [] if self.taut is None else np.flatnonzero(~self.taut).tolist()

    def refuse(self, status, message):
        """Mark the solution as not the robot's: its :class:`Status`, and why in words."""
        self.converged = False
        self.status = status
        self.message = message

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
    # On a per-message path: a few values, checked as Python floats.
    values = x.tolist()
    if not all(map(math.isfinite, values)):
        for name, value in (('lengths', lengths), ('wrench', wrench)):
            if not np.isfinite(value).all():
                raise MeasurementError(f'{name} must be finite, got {value.tolist()}')
    m = robot.m
    if min(values[:m]) <= 0.0:
        raise MeasurementError(f'lengths must be > 0 m, got {lengths.tolist()}')
    if max_length is not None and max(values[:m]) > max_length:
        raise MeasurementError(
            f'lengths must be <= {max_length:.6g} m for this robot, got {lengths.tolist()}')
    if max_wrench is not None and max(map(abs, values[m:])) > max_wrench:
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


def seed_guesses(robot, lengths, wrench, orientations=None):
    """Initial guesses y = [s; t] for a cold start, best first, made as they are asked for.

    Orientation candidates (``orientations``, (roll, pitch, yaw) rad; by default
    SEED_ORIENTATIONS then WIDE_ORIENTATIONS: identity first, then tilts and turns, then
    the cube's turns); for each, the position
    that best fits the lengths as rigid cables (a few Gauss-Newton steps from under the
    exit points) and the least-squares tensions of the statics, clipped positive.

    Yields
    ------
    ndarray, shape (6 + m,)
    """
    a, b = robot.exit_points, robot.attachment_points
    lengths = np.asarray(lengths, dtype=float)
    if orientations is None:
        orientations = SEED_ORIENTATIONS + WIDE_ORIENTATIONS
    for roll, pitch, yaw in orientations:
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
        w_h = homogenized_wrench(robot, applied_wrench(robot, pose, wrench))
        tensions = np.linalg.lstsq(wrench_matrix(robot, pose), w_h, rcond=None)[0]
        floor = 0.05 * robot.weight / robot.m
        tensions = np.where(np.isfinite(tensions), np.maximum(tensions, floor), floor)
        yield np.concatenate([pose, tensions])


@dataclass
class EquilibriumSearch:
    """What a cold start's search found (:meth:`Estimator._equilibria`).

    Attributes
    ----------
    found : list of [SolveResult, float, int]
        Each distinct stable, plausible equilibrium, its potential energy (J) and the
        seeds that reached it, lowest energy first.
    tried, failures : int
        Seeds tried, and those whose solve was not accepted.
    complete : bool
        See ``SolveResult.solutions_complete``.
    energy_gap : float
        Second-lowest energy less the lowest, J; NaN with fewer than two.
    failure, last : SolveResult or None
        The failed solve of least loss, and the last solve.
    iterations : int
        Relax steps and solver iterations.
    """

    found: list = field(default_factory=list)
    tried: int = 0
    failures: int = 0
    complete: bool = False
    energy_gap: float = math.nan
    failure: object = None
    last: object = None
    iterations: int = 0


def _tilt(pose):
    """Angle between the platform's z axis and the base's, rad."""
    return math.acos(max(-1.0, min(1.0, math.cos(pose[3]) * math.cos(pose[4]))))


def drain(steps):
    """Run a generator to its end; return its return value."""
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value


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
        self.problem = make_residual(robot, mu)
        self.loss_threshold = float(loss_threshold)
        self.max_length = plausible_max_length(robot)
        self.max_wrench = plausible_max_wrench(robot)
        # Two cables cannot span more than their exit points' distance less the
        # attachment points' distance (triangle inequality), even at MAX_STRAIN.
        a, b = robot.exit_points, robot.attachment_points
        self._span = (np.linalg.norm(a[:, None] - a[None], axis=2)
                      - np.linalg.norm(b[:, None] - b[None], axis=2)) / (1.0 + MAX_STRAIN)
        self._widest = float(self._span.max())
        # b_i and a_iz, for the check that each B_i is below its A_i (floats, per message).
        self._heights = list(zip(robot.attachment_points.tolist(),
                                 robot.exit_points[:, 2].tolist()))
        # Each cable's tension limits, at its platform end then its exit end (floats).
        self._tension_limits = (robot.per_cable(robot.max_tension) * 2,
                                robot.per_cable(robot.min_tension) * 2)
        self._admissibility = Admissibility(robot)
        # Where each swivel angle is measured from (robot-fixed), as lists.
        self._swivel_references = swivel_references(robot.pulley_axes).tolist()
        self.last = None
        self.taut = np.ones(robot.m, dtype=bool)
        #: The branch watch (:mod:`cdpr_fk_ros.branches`); None: no watch.
        self.watch = BranchWatch(robot, mu)
        #: The equilibria the last cold start's search found, [(solution, taut)], lowest
        #: energy first: the branches the watch follows.
        self.found_equilibria = []
        #: The fused solve of optional sensors (:meth:`set_fusion`); None: none.
        self.fusion = None
        #: The last message's fused pose, shape (6,), where the next message's inertial
        #: wrench is taken (:meth:`_inertial`); None: none since the last reset or seed.
        self.fused_pose = None

    def set_fusion(self, sensor_model, measurement_covariance):
        """Fuse optional sensors (:mod:`cdpr_fk_ros.sensors`) with the measurement, whose
        covariance (shape (m + 6, m + 6); zero for inputs held exact) weighs it; None for
        ``sensor_model``: no fusion."""
        self.fusion = None if sensor_model is None else Fusion(sensor_model,
                                                               measurement_covariance)
        if sensor_model is not None and sensor_model.sensors.use_acceleration:
            # The accelerometer's rows are a measurement of their own to the fault tracker.
            tracker = self.fusion.tracker
            channels = list(tracker.channels) + list(ACCEL_CHANNELS)
            candidates = dict(tracker.candidates)
            candidates['accel'] = [channels.index(c) for c in ACCEL_CHANNELS]
            self.fusion.tracker = FaultTracker(channels, candidates, tracker.window)

    def set_platform(self, mass=None, center_of_mass=None):
        """Change the platform's mass (kg) and centre of mass (platform frame, m, shape
        (3,)), for example when it picks up a payload; the warm start is kept.

        Raises
        ------
        RobotDescriptionError
            Naming robot.platform_mass or robot.center_of_mass and the value.
        """
        params = {'robot.platform_mass': self.robot.platform_mass if mass is None else mass,
                  'robot.center_of_mass': (self.robot.center_of_mass if center_of_mass is None
                                           else np.asarray(center_of_mass)).tolist()}
        robot = dataclasses.replace(
            self.robot, platform_mass=platform_mass_value(params),
            center_of_mass=center_of_mass_value(params))
        previous, self.robot = self.robot, robot
        self.problem = make_residual(robot, self.problem.mu)
        self.max_wrench = plausible_max_wrench(robot)
        # The branch watch and the equilibria it follows were the previous platform's.
        if self.watch is not None:
            self.watch.set_robot(robot)
        self.found_equilibria = []
        if self.fusion is not None:
            self.fusion.model = SensorModel(robot, self.fusion.model.sensors)
        self._platform_changed(previous)

    def _platform_changed(self, previous):
        """Hook: a subclass drops what it built for the ``previous`` robot."""

    def reset(self):
        """Forget the warm start: the next solve is a cold start (and the fused solve's
        evidence of past rows)."""
        self.last = None
        self.fused_pose = None
        self.taut = np.ones(self.robot.m, dtype=bool)
        if self.fusion is not None:
            self.fusion.reset()

    def seed(self, y):
        """Warm-start from a known solution y = [s; t], shape (6 + m,); t_i = 0: slack."""
        y = np.array(y, dtype=float)
        self.last = self.problem.unknowns(y[:6], y[6:])
        self.taut = y[6:] > 0.0
        # The seed's orientation, not an older fused one, for the next inertial wrench.
        self.fused_pose = None

    def solve(self, lengths, wrench, stamp=None, readings=None):
        """Solve one measurement, warm-started from the previous good solution.

        The phases: validate (:meth:`_validate`), warm start (:meth:`_warm_start`, relaxing,
        :meth:`_relax`, when it fails), cold start (:meth:`_recover`), each changing its
        active set (:meth:`_solve_active`), commit (:meth:`_commit`), and with sensors the
        fusion step (:meth:`_fusion_step`; before the cold start when a fault persists).

        Parameters
        ----------
        lengths : array_like, shape (m,)
            Actuated cable lengths l_hat, m, in ``robot.cable_names`` order.
        wrench : array_like, shape (6,)
            Wrench input [f; tau] on the platform at P, base frame, N and N m: the external
            wrench with the platform's weight as a force at P (the paper's w_e). With a
            centre of mass away from P the model adds the weight's moment about P, which
            turns with the platform (:func:`cdpr_fk_ros.kinematics.weight_moment`).
        stamp : float, optional
            Time of the measurement, s. A warm start's predictor extrapolates at the true
            times, so skipped measurements are a gap, not one step; without stamps the
            measurements are taken as evenly spaced.
        readings : Readings, optional
            The optional sensors' readings for this measurement (:mod:`cdpr_fk_ros.sensors`):
            with :meth:`set_fusion`, the result is the weighted solve over all of them
            (:mod:`cdpr_fk_ros.fusion`), from the square solve of lengths and wrench, which
            the warm start follows.

        Returns
        -------
        SolveResult
            With NaN outputs and converged False for an invalid measurement.
        """
        start = time.perf_counter()
        stamp = None if stamp is None else float(stamp)
        try:
            x, covariance, readings = self._validate(lengths, wrench, readings)
        except MeasurementError as error:
            return SolveResult.failed(self.robot.m, str(error))
        target = self.problem.target(x)
        result = self._warm_start(target, x, stamp) if self.last is not None else None
        if result is not None and not result.converged and self._fault_persists(readings):
            fused = self._fusion_step(result, x, wrench, readings, covariance)
            if fused.fusion is not None:            # see _fusion_step's docstring
                fused.solve_time = time.perf_counter() - start
                return fused
        if result is None or not result.converged:
            result = self._recover(result, target, x, stamp)
        self._commit(result)
        # The branch watch budgets its time as a share of the solves' (the fused solve's
        # time is added below).
        result.solve_time = time.perf_counter() - start
        if result.converged and self.watch is not None:
            self.watch.after(result, x, stamp, self.found_equilibria)
        if readings is not None and self.fusion is not None and \
                (covariance is not None or not readings.empty()):
            result = self._fusion_step(result, x, wrench, readings, covariance)
        else:
            self.fused_pose = None
        result.solve_time = time.perf_counter() - start
        return result

    def _fault_persists(self, readings):
        """Whether this message has readings and the last fused estimate raised the alarm."""
        return readings is not None and self.fusion is not None and \
            self.fusion.fault_persists()

    def _validate(self, lengths, wrench, readings):
        """Phase 1, validate: the measurement (and the sensors' readings, with fusion) before
        any work.

        Returns
        -------
        x : ndarray, shape (m + 6,)
            [lengths; wrench], the inertial wrench added with ``imu.use_acceleration``
            (:meth:`_inertial`).
        covariance : ndarray, shape (m + 6, m + 6), or None
            This message's input covariance when the inertial wrench was added.
        readings : Readings or None
            ``readings``, with the message's wrench when the accelerometer gives rows.

        Raises
        ------
        MeasurementError
            The message says which field, and its value.
        """
        covariance = None
        try:
            if readings is not None and self.fusion is not None:
                self.fusion.model.validate(readings)
                wrench, covariance, readings = self._inertial(wrench, readings)
            x = check_measurement(self.robot, lengths, wrench, self.max_length,
                                  self.max_wrench)
        except ValueError as error:                 # MeasurementError is one too
            raise MeasurementError(str(error)) from error
        lengths = x[:self.robot.m]
        # Cables all at least half the widest span long reach across every pair of exit
        # points: the pairs need checking only when one is shorter.
        if 2.0 * min(lengths.tolist()) < self._widest and \
                (gap := self._span - (lengths[:, None] + lengths[None])).max() > 0.0:
            i, j = np.unravel_index(np.argmax(gap), gap.shape)
            raise MeasurementError(
                f'lengths cannot both hold: {self.robot.cable_names[i]} ({lengths[i]:.6g} m) '
                f'and {self.robot.cable_names[j]} ({lengths[j]:.6g} m) are too short to '
                f'span their exit points')
        return x, covariance, readings

    def _warm_start(self, target, x, stamp):
        """Phase 2, warm start: solve from the last solution with its active set; when that
        fails, from the energy descent from the last pose (:meth:`_relax`)."""
        result = self._solve_active(self.last, self.taut, target, x, warm=True, stamp=stamp)
        result.start = Start.WARM
        if not result.converged:
            result = self._relax(result, target, x, stamp)
        result.solutions = int(result.converged)
        return result

    def _relax(self, failed, target, x, stamp):
        """Phase 3, relax: before a cold start, descend the energy from the last pose and
        solve from there with the active set found there; it bridges a change of taut
        cables or a long step that the solver's own steps did not. Returns that solve when
        it converged, else the ``failed`` warm start, its iterations counting both."""
        m = self.robot.m
        pose, tensions, steps = relax(self.robot, x[:m], x[m:], self.last[:6])
        retry = self._solve_active(self.problem.unknowns(pose, tensions), tensions > 0.0,
                                   target, x, warm=False, stamp=stamp)
        if retry.converged:
            retry.iterations += failed.iterations + steps
            retry.start = Start.RELAX
            return retry
        failed.iterations += retry.iterations + steps
        return failed

    def _recover(self, warm, target, x, stamp):
        """Phase 4, cold start (:meth:`_cold_start`), with no warm start or after it failed
        (``warm``, None: none was tried; its iterations count, and its message and status
        say what the cold start recovered from)."""
        iterations = warm.iterations if warm is not None else 0
        self.found_equilibria = []
        result = self._cold_start(target, x, iterations, stamp)
        if warm is not None and warm.message and result.converged:
            result.message = f'cold start after the warm start failed: {warm.message}'
            result.recovered_from = warm.status
        return result

    def _commit(self, result):
        """Phase 5, commit: the angles reported in their ranges; a converged solution becomes
        the warm start of the next message (with a robot's pulleys, its swivel angles)."""
        roll, pitch, yaw = result.pose[3:].tolist()
        if (abs(roll) > math.pi or abs(yaw) > math.pi or abs(pitch) > math.pi / 2) and \
                np.isfinite(result.pose).all():
            # The solvers may wander off by whole turns, or to the other Euler angles of the
            # same rotation: report roll and yaw in [-pi, pi], pitch in [-pi/2, pi/2].
            result.pose = np.concatenate([
                result.pose[:3], euler_angles(rotation_matrix(*result.pose[3:]))])
            result.solution[3:6] = result.pose[3:]
        if result.converged:
            self.last = result.solution
            self.taut = result.taut
            if self.robot.has_pulleys:
                result.swivel_angles = swivel_angles(self.robot, attachment_positions(
                    self.robot, result.pose), self._swivel_references)

    def _fusion_step(self, result, x, wrench, readings, covariance):
        """Phase 6, with optional sensors: the fused estimate from the square solve's
        ``result`` (:meth:`_fuse`); ``wrench`` is the message's, before any inertial wrench,
        ``covariance`` the message's input covariance (None: the fusion's own).

        When a fault persists (the last message's fused estimate raised the alarm) and the
        warm start failed, :meth:`solve` takes this step before the cold start: the faulty
        inputs' square solve may have no stable, plausible solution where the readings still
        fix the pose, and the cold start's seed search (up to a second a message) would find
        none. The fused estimate from the last one then stands (refused or not, once found);
        the cold start follows only when none was found."""
        if not result.converged and self.fusion.last_estimate() is not None:
            # The square solve of faulty inputs may be refused (a slipped encoder makes a
            # tension implausible) where the readings still fix the pose: fuse from the last
            # message's fused estimate.
            y, taut = self.fusion.last_estimate()
            refused = result
            result = SolveResult(y[:6].copy(), y[6:6 + self.robot.m].copy(), refused.loss,
                                 refused.iterations, True, solution=y.copy(), taut=taut.copy(),
                                 message=f'fused from the last estimate: the square solve '
                                         f'was refused: {refused.message}',
                                 start=Start.LAST_FUSED)
        if result.converged:
            # Twice with the inertial wrench: the second from the fused orientation (with the
            # accelerometer's rows, a start nearer the estimate than the last row's).
            again = covariance is not None
            self._fuse(result, x, readings, covariance, track=not again)
            if again and result.converged:
                wrench, covariance, readings = self._inertial(wrench, readings, result.pose)
                x = np.concatenate([x[:self.robot.m], wrench])
                self._fuse(result, x, readings, covariance)
        self.fused_pose = result.pose.copy() if result.converged else None
        return result

    def _inertial(self, wrench, readings, pose=None):
        """With ``imu.use_acceleration`` and a specific force in ``readings``: the wrench
        input plus the platform's inertial wrench (:func:`cdpr_fk_ros.dynamics.inertial_wrench`),
        this message's input covariance and the readings; else (wrench, None, readings).
        The inertial wrench is taken at ``pose``'s orientation, by default the last
        message's fused estimate's (:attr:`fused_pose`), else the last solution's (the
        IMU's own for a first message); without any it is left out. Not the last square
        solution's when there is a fused one: an orientation error dR there is a force
        error m g |dR| in the next square solve, which turns that solve's orientation by
        the robot's compliance, on a compliant robot by more than dR; so the error grew
        from message to message (robot 11 of ``python -m cdpr_fk_ros.fusion_bench``,
        stability margin 20 N/m: the square solve's roll off by 0.1, then 0.45, ..., 25
        degrees in 18 rows, alternating in sign, until the fused solve found no solution
        near the truth). The fused orientation is held by the IMU's.

        The inertial force turns with the orientation that it is taken at (m g |dR|, 0.5 N
        for 0.5 degrees), and that orientation's error is the estimate's own. With the
        centre of mass at P, no ``robot.platform_inertia`` and noise.acceleration_stddev > 0
        (the inertial moment is then zero) the accelerometer enters as rows instead
        (:meth:`cdpr_fk_ros.sensors.SensorModel.rows`: the specific force predicted at the
        unknown orientation from the fused wrench's force), which the readings returned
        carry the message's wrench for; the wrench's force is soft, with a prior
        VAGUE_FORCE times wider than the rows. Otherwise the inertial wrench is a fixed
        input with its covariance (the orientation's error left out). Either way
        :meth:`solve` fuses again from the fused estimate's orientation."""
        sensors = self.fusion.model.sensors
        if not sensors.use_acceleration or readings.specific_force is None:
            return wrench, None, readings
        if pose is None and self.fused_pose is not None:
            pose = self.fused_pose
        elif pose is None and self.last is not None:
            pose = self.last[:6]
        elif pose is None and readings.imu_quaternion is not None:
            rotation = sensors.world_rotation @ quaternion_matrix(readings.imu_quaternion) @ \
                sensors.imu_rotation.T
            pose = np.concatenate([np.zeros(3), euler_angles(rotation)])
        elif pose is None:
            return wrench, None, readings
        m = self.robot.m
        covariance = self.fusion.covariance.copy()
        rows = sensors.acceleration_stddev > 0.0 and sensors.platform_inertia is None and \
            not self.robot.center_of_mass.any()
        inertial = inertial_wrench(self.robot, sensors, pose, readings.specific_force,
                                   readings.angular_velocity)
        if rows:
            sd = VAGUE_FORCE * self.robot.platform_mass * sensors.acceleration_stddev
            covariance[m:m + 3, m:m + 3] += sd ** 2 * np.eye(3)
            readings = dataclasses.replace(readings, wrench=np.asarray(wrench, dtype=float))
        else:
            covariance[m:, m:] += inertial.covariance
        return np.asarray(wrench, dtype=float) + inertial.wrench, covariance, readings

    def _fuse(self, result, x, readings, covariance=None, track=True):
        """Replace a converged result by the fused estimate from it, checked again (with
        ``track``, its evidence goes to the fault tracker)."""
        # The accelerometer's rows fix the wrench's force (a soft input with a vague
        # prior, :meth:`_inertial`): three inputs free, chi^2 3 degrees of freedom fewer.
        free = len(ACCEL_CHANNELS) if readings.wrench is not None else 0
        y, inputs, info, result.loss, taut = self.fusion.fuse(
            self.problem, result.solution, result.taut, x, readings, self.loss_threshold,
            covariance, track, free)
        if info is None:
            result.refuse(Status.FUSION_FAILED, 'the fused solve failed: the cable '
                          'equations could not be solved at the fused inputs')
            return
        result.solution = y
        result.pose = y[:6].copy()
        result.taut = taut
        result.cable_states = None
        result.tensions, result.exit_tensions = self.problem.tensions(y, inputs)
        result.fusion = info
        result.scaled_stiffness = result.inadmissible = None
        self._check(result, inputs)
        if result.converged and self.robot.has_pulleys:
            result.swivel_angles = swivel_angles(self.robot, attachment_positions(
                self.robot, result.pose), self._swivel_references)

    def _solved(self, y, loss):
        """The solver's own test: loss at most the threshold, every unknown finite."""
        # Their sum is finite when each is, and NaN or infinite when one is not (a sum that
        # overflowed 1e308 would be refused too: no robot's unknowns come near that).
        return bool(loss <= self.loss_threshold) and math.isfinite(sum(y.tolist()))

    def _solve_active(self, y0, taut, target, x, warm, stamp=None):
        """Solve from y0 with the active set ``taut``, changing it until it is consistent.

        A taut cable found pulling with a negative tension is dropped (the most negative
        first) and a slack cable whose ends are found farther apart than its length is taken
        back (:meth:`_flip`); the system is re-solved from the last solution each time. A
        solve that fails with a taut cable pushing (a negative tension, often the sign of a
        cable gone slack far from y0) drops that cable too, and starts again from y0; a
        slack cable whose ends are already too far apart at y0 is taken back before the
        first solve (:meth:`_take_back`). The solution of a consistent set then goes through
        :meth:`_check`. ``stamp`` is the measurement's (s, or None), for the solver.
        """
        taut, y0, warm = self._take_back(y0, taut, x, warm)
        seen = [taut]
        iterations = 0
        while True:
            result = self._solve_from(y0, target, x, warm, slack_cables(taut), stamp=stamp)
            iterations += result.iterations
            result.taut = taut
            result.solution = result.solution.copy()
            result.tensions, result.exit_tensions = self.problem.tensions(
                result.solution, x, result.cable_states)
            flip = self._flip(result, x)
            if flip is None:
                break
            taut = taut.copy()
            taut[flip] = not taut[flip]
            if any((taut == before).all() for before in seen):
                result.refuse(Status.ACTIVE_SET,
                              f'the set of taut cables cycles at {self._names(~taut)} slack')
                break
            seen.append(taut)
            y0 = result.solution if result.converged else np.array(y0, dtype=float)
            # A dropped cable restarts at 0 N, a cable taken back at 5 % of its share.
            y0[6 + flip] = 0.0 if not taut[flip] else 0.05 * self.robot.weight / self.robot.m
            warm = False
        result.iterations = iterations
        return result

    def _take_back(self, y0, taut, x, warm):
        """The active set a solve from y0 starts with: every cable taut for a model without
        slack cables (the catenary), and a slack cable whose ends are farther apart at y0
        than its length taken back, at 5 % of its share of the weight (y0 is then copied,
        and no longer the warm start). Returns (taut, y0, warm)."""
        m = self.robot.m
        if not self.problem.models_slack:
            return np.ones(m, dtype=bool), y0, warm
        taut = np.array(taut, dtype=bool)
        if not all(taut.tolist()):
            y0 = np.array(y0, dtype=float)
            back = ~taut & (elongated_lengths(self.robot, y0[:6]) - x[:m] > SLACK_TOLERANCE)
            if back.any():
                taut = taut | back
                y0[6:][back] = 0.05 * self.robot.weight / m
                warm = False
        return taut, y0, warm

    def _flip(self, result, x):
        """The cable whose state the active set changes after the solve ``result`` (its
        ``taut`` the set solved), or None when the set is settled: the solve failed with no
        cable pushing, a catenary cable would be slack (refused), or the set is consistent:
        the solution then goes through :meth:`_check`, a slack cable's tensions set to 0."""
        taut = result.taut
        pulls = self.problem.pulls(result.solution)
        # As bool(taut.all()) and bool(pulls[taut].min(initial=0.0) < 0.0) (a NaN: not
        # pushing), in Python floats: numpy's reductions cost more on a few values.
        all_taut = all(taut.tolist())
        held = (pulls if all_taut else pulls[taut]).tolist()
        pushing = min(held, default=0.0) < 0.0 and not any(map(math.isnan, held))
        if not result.converged and not (pushing and self.problem.models_slack
                                         and np.isfinite(result.y).all()):
            return None
        flip = None
        if pushing:
            flip = int(np.argmin(np.where(taut, pulls, np.inf)))
        elif not all_taut:
            excess = np.where(taut, -np.inf,
                              elongated_lengths(self.robot, result.pose) - x[:self.robot.m])
            if excess.max() > SLACK_TOLERANCE:
                flip = int(np.argmax(excess))
        if flip is not None and not self.problem.models_slack:
            result.refuse(Status.ACTIVE_SET,
                          f'{self.robot.cable_names[flip]} would be slack: slack cables '
                          'are not modelled with robot.cable_model catenary')
            return None
        if flip is None:
            if not all_taut:
                result.tensions = np.where(taut, result.tensions, 0.0)
                result.exit_tensions = np.where(taut, result.exit_tensions, 0.0)
            self._check(result, x)
        return flip

    def _names(self, mask):
        names = [self.robot.cable_names[i] for i in np.flatnonzero(mask)]
        return ', '.join(names) if names else 'none'

    def _check(self, result, x):
        """Refuse a solution that is not the robot's: see the module docstring."""
        robot = self.robot
        _, _, z, roll, pitch, _ = result.pose.tolist()
        cp = math.cos(pitch)
        # Height of B_i above A_i: z + (R b_i)_z - a_iz, with R's last row.
        r20, r21, r22 = -math.sin(pitch), cp * math.sin(roll), cp * math.cos(roll)
        if max(bx * r20 + by * r21 + bz * r22 - az for (bx, by, bz), az in self._heights) \
                >= -z:
            result.refuse(Status.ABOVE_EXIT,
                          'the platform is above an exit point (not a suspended pose)')
            return
        # The limits hold at both ends of a cable (they differ by a sagging cable's weight),
        # checked as Python floats (a per-message path).
        ends = result.tensions.tolist()
        if result.exit_tensions is not result.tensions:
            ends += result.exit_tensions.tolist()
        taut = result.taut.tolist()
        top, bottom = self._tension_limits
        if all(taut):
            # Every cable taut (the usual case): the comparisons as C loops over the ends.
            beyond = any(map(operator.gt, ends, top)) or any(map(operator.lt, ends, bottom))
        else:
            beyond = any(t > high or t < low for t, high, low, held in zip(
                ends, top, bottom, taut * 2) if held)
        if beyond:
            top, bottom = (np.broadcast_to(robot.max_tension, robot.m),
                           np.broadcast_to(robot.min_tension, robot.m))
            high = result.taut & (np.maximum(result.tensions, result.exit_tensions) > top)
            low = result.taut & (np.minimum(result.tensions, result.exit_tensions) < bottom)
            i = int(np.argmax(high | low))
            key, bound = ('max', top[i]) if high[i] else ('min', bottom[i])
            value = max(result.tensions[i], result.exit_tensions[i]) if high[i] else \
                min(result.tensions[i], result.exit_tensions[i])
            result.refuse(Status.IMPLAUSIBLE_TENSION,
                          f'implausible tension: {robot.cable_names[i]} at '
                          f'{value:.6g} N, robot.{key}_tension = {bound:.6g} N')
            return
        # Stable when S K S is positive definite, beyond rounding: the Cholesky factorization
        # of S K S less NEUTRAL_MARGIN times its largest diagonal entry exists (the margin,
        # its smallest eigenvalue, is computed when it is asked for, and is then > 0).
        scaled = result.scaled_stiffness = scale_stiffness(
            self.problem.stiffness(result.solution, x, result.cable_states),
            robot.characteristic_length)
        shift = NEUTRAL_MARGIN * max(map(abs, scaled.diagonal().tolist()))
        # dpotrf(a, lower, clean, overwrite_a) by position: f2py's keywords cost more.
        if dpotrf(scaled - shift * _EYE6, 0, 1, 1)[1] != 0:
            result.refuse(Status.UNSTABLE, f'unstable equilibrium: stability margin '
                          f'{result.stability_margin:.6g} N/m')
            return
        result.inadmissible = self._admissibility.check(result.solution, x[:robot.m])
        if result.inadmissible is not None:
            result.refuse(Status.INADMISSIBLE, result.inadmissible.message)

    def _cold_start(self, target, x, iterations, stamp=None):
        """Find the stable equilibria from the seeds; report the lowest in energy.

        Each seed of :func:`seed_guesses` (SEED_ORIENTATIONS, then WIDE_ORIENTATIONS) is
        relaxed down the potential energy towards a local minimum
        (:func:`~cdpr_fk_ros.equilibrium.relax`, slack cables included, RELAX_CHUNK steps
        at a time up to RELAX_STEPS), which the estimator's own solver then solves exactly
        with the active set found there; a seed that comes within BASIN_TOLERANCE of an
        equilibrium already found is counted as reaching it and stops. Distinct accepted
        solutions are kept. The search stops once the lowest in energy has been reached
        from CONFIRMATIONS seeds, unless another was found or the lowest is tilted beyond
        WIDE_TILT: then every seed is tried. The lowest in energy is reported
        with the count (``solutions``), the energy gap to the second lowest
        (``energy_gap``), and ``solutions_complete`` = 1 when every seed was tried and each
        equilibrium was reached from COMPLETE_HITS seeds or more: none was found by one seed
        alone, the sign (Good-Turing's estimate of the seeds' unseen share) that no basin is
        left to find. It is evidence from the seeds, not a proof; a search that stopped
        early says 0, a lower bound.
        """
        robot = self.robot
        m = robot.m
        search = drain(self._equilibria(target, x, stamp=stamp))
        iterations += search.iterations
        found = search.found
        if not found:
            failure = search.failure or SolveResult(
                np.full(6, np.nan), np.full(m, np.nan), math.inf, 0, False, message='no seed')
            cause = failure.status
            failure.refuse(Status.NO_EQUILIBRIUM, f'no stable, plausible equilibrium from '
                           f'{search.tried} seeds: {failure.message}')
            failure.cause = cause
            best = failure
        else:
            best = found[0][0]
            if best is not search.last:
                # The estimator's state (UFKNN's network) holds the last solve: redo this one.
                best = self._solve_active(best.solution, best.taut, target, x, warm=False,
                                          stamp=stamp)
            best.solutions = len(found)
            self.found_equilibria = [(entry[0].solution.copy(), entry[0].taut.copy())
                                     for entry in found]
            best.solutions_complete = int(search.complete)
            best.energy_gap = search.energy_gap
        best.iterations = iterations
        best.recovered = True
        best.start = Start.SEEDS
        return best

    def _equilibria(self, target, x, orientations=None, stamp=None):
        """The cold start's search, one piece of work per step (a generator).

        Yields None after each relax chunk and each solve, so that a caller can spread the
        search over time (:mod:`cdpr_fk_ros.branches`); returns an
        :class:`EquilibriumSearch` (``drain`` runs it through).
        """
        robot = self.robot
        m = robot.m
        lengths, wrench = x[:m], x[m:]
        search = EquilibriumSearch()
        found = search.found          # [result, energy, seeds that reached it], by energy
        for guess in seed_guesses(robot, lengths, wrench, orientations):
            search.tried += 1
            pose, known = guess[:6], None
            for _ in range(0, RELAX_STEPS, RELAX_CHUNK):
                pose, tensions, steps = relax(robot, lengths, wrench, pose, RELAX_CHUNK)
                search.iterations += steps
                yield
                known = self._known(found, pose, BASIN_TOLERANCE)
                if known is not None or steps < RELAX_CHUNK:
                    break
            if known is None:
                result = self._solve_active(self.problem.unknowns(pose, tensions),
                                            tensions > 0.0, target, x, warm=False,
                                            stamp=stamp)
                search.iterations += result.iterations
                search.last = result
                yield
                if not result.converged:
                    search.failures += 1
                    # A stable equilibrium refused as inadmissible says most of why.
                    if search.failure is None or (result.inadmissible is None, result.loss) < \
                            (search.failure.inadmissible is None, search.failure.loss):
                        search.failure = result
                    continue
                known = self._known(found, result.pose, SAME_EQUILIBRIUM)
                if known is None:
                    energy = potential_energy(robot, result.pose, lengths, wrench)
                    found.append(known := [result, energy, 0])
                    found.sort(key=lambda entry: entry[1])
            known[2] += 1
            if found[0][2] >= CONFIRMATIONS and len(found) == 1 \
                    and _tilt(found[0][0].pose) <= WIDE_TILT:
                return search
        search.complete = bool(found) and min(entry[2] for entry in found) >= COMPLETE_HITS
        if len(found) > 1:
            search.energy_gap = float(found[1][1] - found[0][1])
        return search

    @staticmethod
    def _known(found, pose, tolerance):
        """The entry of ``found`` whose pose is within tolerance of ``pose``.

        Positions are compared in m and orientations by their rotation matrices (about rad
        for small differences), so that two Euler triples of one rotation are one pose.
        """
        rotation = rotation_matrix(*pose[3:])
        for entry in found:
            other = entry[0].pose
            if np.abs(other[:3] - pose[:3]).max() <= tolerance and \
                    np.abs(rotation_matrix(*other[3:]) - rotation).max() <= tolerance:
                return entry
        return None

    def _solve_from(self, y0, target, x, warm, slack=(), stamp=None):
        """Solve from y0 for input x = [lengths; wrench]; return a SolveResult.

        ``warm`` says whether y0 is the previous solution; ``slack`` the cables held slack
        (:func:`cdpr_fk_ros.residual.slack_cables`); ``stamp`` the measurement's time (s, or
        None); solve_time is set by solve.
        """
        raise NotImplementedError
