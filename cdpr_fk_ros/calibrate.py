"""Calibration from the robot's own log: encoder offsets, centre of mass, points, cables.

    python -m cdpr_fk_ros.calibrate --params R.yaml --log LOG.csv --out R_cal.yaml
        --estimate length_offsets[,center_of_mass,exit_points,attachment_points,
                   pulley_radius,cable_young_modulus,platform_mass]
        [--gravity | --wrench-excludes-weight] [--loss soft_l1] [--max-seconds S]
        [--report REPORT.json]

The log is bench input rows (:mod:`cdpr_fk_ros.csvio`): encoder readings ``l_i``, the
wrench, and any of the sensors' columns (``imu_qx..imu_qw``, ``load_1..load_m``,
``meas_swivel_1..meas_swivel_m``, :mod:`cdpr_fk_ros.sensors`) and reference poses
``ref_x, ref_y, ref_z, ref_roll, ref_pitch, ref_yaw`` from a tracker registered to the base
frame (noise ``noise.reference_position_stddev``, ``noise.reference_orientation_stddev``).

The estimate is a sparse bundle adjustment over every row at once:

* **Unknowns.** Per row r, its true actuated lengths lambda_r (m values); the global
  parameters theta (the requested robot-file values, less the gauge). The row's pose and
  tensions y_r (the cable model's unknowns, :mod:`cdpr_fk_ros.residual`) are not free:
  they are the equilibrium of lambda_r and the wrench under the robot of theta, found by
  Newton's method on the model's residual from the row's last y_r. The model's equations
  (lengths and statics) are thereby *eliminated*, not weighted: they hold to the Newton
  tolerance (1e-12 of m_E g for the statics, printed at the end), and their derivatives
  enter by the implicit function theorem, dy = -J_y^-1 (dr/dlambda dlambda + dr/dtheta
  dtheta). The wrench is taken as exact (gravity's with ``--gravity``, else the columns).
* **Residuals**, each whitened by its declared noise: the encoders, (lambda_r - reading_r -
  offset) / noise.length_stddev; the IMU, load cells and swivel encoders of the row
  (:meth:`cdpr_fk_ros.sensors.SensorModel.rows`, the package's one measurement model); the
  reference pose, (y_r[:6] - ref_r) / sd.
* **Solver.** Gauss-Newton with a Schur complement over the rows
  (:meth:`Calibration.solve`), bundle-adjustment style: each row's block of the Jacobian
  touches its own lambda_r and theta, so each iteration eliminates every row's m x m block
  and solves for theta alone, then back-substitutes each row's step. The robust loss
  (``--loss``, scipy's soft_l1, huber or cauchy, f_scale ``--f-scale`` 3 by default)
  enters as per-residual weights rho' (iteratively reweighted); the step is halved until
  it lowers the robust cost with every row's equilibrium found, and the solve ends when
  the step would move the estimate by about 0.001 of its sd (:data:`STOP_DECREASE`). It
  takes 6-11 iterations where scipy's ``least_squares(trf, lsmr)`` took 15-88
  evaluations on the same logs, to the same estimates. The
  parameter columns are analytic for straight cables without pulleys (length offsets,
  exit and attachment points, centre of mass, platform mass); the cable Young modulus and
  the pulley radii, and every parameter of a catenary or pulley robot, take central
  differences of the model's residual per row, one perturbed robot per parameter.
* **Warm start.** The robot file's values, and each row solved with it: Newton on the
  model from the solutions of the solved rows nearest in readings (milliseconds), kept
  when it is stable and no cable pushes by more than :data:`PUSH_SHARE` of its share of
  the weight (a wrong file makes a nearly slack cable push); else the LM estimator
  (:func:`cdpr_fk_ros.methods.make_estimator`), warm from the row before, then from the
  nearest row's solution (a cold start, seconds, only for the first row). Rows it cannot
  solve
  (with offsets 2 cm off, some rows' tensions fall outside the file's limits) are left
  out, named on stderr. The model keeps every cable taut: a log of static poses with
  slack cables is not modelled.
* **Gauge.** Without reference poses, moving the whole frame (the exit points) or the
  whole platform frame (the attachment points) is unobservable: the command holds the exit
  points' mean and orientation (their centroid and the rotation about it, six
  constraints), and the attachment points' mean and, unless the log has an IMU with yaw,
  their orientation. With reference poses (in the base frame) nothing is held. It prints
  which.
* **Identifiability**, before any estimate: at the warm start the per-row unknowns are
  eliminated (the Schur complement of each row's block) and the parameters' information
  matrix S, scaled by each parameter's plausible range (:data:`PLAUSIBLE_RANGES`), is
  decomposed. A direction whose sd exceeds its plausible range (an eigenvalue of the
  scaled S below 1), or whose relative singular value is below
  :data:`MIN_RELATIVE_SINGULAR_VALUE`, cannot be determined: the command names the
  parameters that make it up and what data would fix it, writes nothing and exits with 2.
* **Output.** The robot file with the estimated keys' values replaced in place (its
  comments kept; a key that is not in the file is added at the end of its
  ``ros__parameters``), under a comment header with the date, the log and each estimated
  value's sd; a table on stdout; with ``--report`` a JSON file (per parameter the prior,
  the estimate and its sd; the most correlated pair; the whitened residual RMS before and
  after) and next to it a PNG of each row's residual RMS before and after (matplotlib), or
  a CSV of them without matplotlib.

Exit status: 0 calibrated (also when ``--max-seconds`` stopped it, which it says), 2 for a
bad file, an option that does not apply, or a parameter the log cannot determine.
"""

import argparse
import csv
import dataclasses
import datetime
import json
import math
import os
import re
import sys
import time

import numpy as np
from scipy.linalg import null_space
import scipy.sparse as sp

from .pathfile import CsvFormatError, read_path_csv, read_rows
from .kinematics import check_weight_convention
from .rotation import rotation_and_derivatives
from .methods import make_estimator
from .residual import DEFAULT_MU, make_residual
from .robot import (load_robot_file, noise_from_parameters, read_parameters_file,
                    robot_from_parameters, RobotDescriptionError)
from .sensors import Readings, SensorModel, sensors_from_parameters

#: The parameters that can be estimated, with their robot-file keys.
PARAMETER_KEYS = {
    'length_offsets': 'robot.length_offsets',
    'center_of_mass': 'robot.center_of_mass',
    'exit_points': 'robot.exit_points',
    'attachment_points': 'robot.attachment_points',
    'pulley_radius': 'robot.pulley_radius',
    'cable_young_modulus': 'robot.cable_young_modulus',
    'platform_mass': 'robot.platform_mass',
}
#: A parameter's plausible range (one value's): an estimate whose sd exceeds it is not
#: determined by the log. In m, or relative to the prior for the modulus and the mass.
PLAUSIBLE_RANGES = {
    'length_offsets': 0.05,
    'center_of_mass': 0.1,
    'exit_points': 0.1,
    'attachment_points': 0.1,
    'pulley_radius': 0.05,
    'cable_young_modulus': 0.5,     # x the prior
    'platform_mass': 0.2,           # x the prior
}
#: Smallest singular value of the range-scaled information matrix, relative to its
#: largest, for a direction to count as determined (below: numerically unobservable).
MIN_RELATIVE_SINGULAR_VALUE = 1e-6
#: What data determines each parameter, for the refusal's message.
ADVICE = {
    'length_offsets': 'length offsets need an IMU, load cells or reference poses: lengths '
                      'and a wrench alone are square',
    'center_of_mass': 'the centre of mass needs an IMU or reference poses, over poses that '
                      'tilt the platform differently',
    'exit_points': 'exit points need reference poses, or an IMU and load cells, over poses '
                   'spread over the workspace',
    'attachment_points': 'attachment points need reference poses, or an IMU and load cells, '
                         'over poses spread over the workspace',
    'pulley_radius': 'pulley radii need swivel encoders or reference poses',
    'cable_young_modulus': 'the cable modulus needs load cells (or reference poses) over a '
                           'range of tensions',
    'platform_mass': 'the platform mass needs load cells (or a wrench sensor)',
}
REFERENCE_COLUMNS = ('ref_x', 'ref_y', 'ref_z', 'ref_roll', 'ref_pitch', 'ref_yaw')
#: Newton's tolerance on the model's residual (homogenized, Eq. 10) per row.
ROW_TOLERANCE = 1e-12
#: The solve ends when a step predicts a cost decrease below this (the cost is half the
#: whitened chi^2: such a step moves the estimate by about 0.0014 of its sd).
STOP_DECREASE = 1e-6
#: A step is halved at most this many times to find a lower cost (then the solve ends).
MAX_HALVINGS = 30
#: At most this many iterations (each: one Jacobian, one or more residual evaluations).
MAX_ITERATIONS = 100
#: The warm start keeps Newton's taut equilibrium of a row while no cable pushes by more
#: than this share of m_E g / m.
PUSH_SHARE = 1.5
#: A row whose whitened residual RMS at the estimate exceeds this is counted an outlier.
OUTLIER_RMS = 3.0
LOSSES = ('linear', 'soft_l1', 'huber', 'cauchy')


class CalibrationError(ValueError):
    """A log or a request that cannot be calibrated; the message says why."""


class Unobservable(CalibrationError):
    """The log cannot determine a requested parameter (or combination)."""


class _Timeout(Exception):
    pass


@dataclasses.dataclass
class LogRow:
    """One usable row of a calibration log.

    Attributes
    ----------
    line : int
        Its line in the file.
    readings : ndarray, shape (m,)
        Encoder readings, m.
    external : ndarray, shape (6,)
        The wrench on the platform other than its weight, at P, base frame, N and N m.
    sensors : Readings
    reference : ndarray, shape (6,), or None
        A reference pose, m and rad.
    """

    line: int
    readings: np.ndarray
    external: np.ndarray
    sensors: Readings
    reference: object = None


def _floats(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_log(filename, robot, wrench_mode='includes'):
    """Read a calibration log (see the module docstring).

    Parameters
    ----------
    filename : str or path-like
    robot : Robot
        The prior robot (for the cable count, and for ``wrench_mode`` ``includes`` the
        weight its columns carry).
    wrench_mode : {'gravity', 'excludes', 'includes'}
        The wrench columns ignored (gravity alone), the external wrench other than the
        weight, or the wrench including the weight at P (the bench's default).

    Returns
    -------
    rows : list of LogRow
    skipped : list of str
        Why each unreadable row was left out.
    """
    m = robot.m
    path_rows = read_path_csv(filename, m)
    table = read_rows(filename)
    header = [name.strip() for name in table[0]]
    index = {name: i for i, name in enumerate(header)}
    lines = [number for number, row in enumerate(table[1:], start=2) if row]
    has_reference = all(name in index for name in REFERENCE_COLUMNS)
    rows, skipped = [], []
    for line, row, fields in zip(lines, path_rows, (r for r in table[1:] if r)):
        if row.error:
            skipped.append(row.error)
            continue

        def values(names):
            return np.array([_floats(fields[index[name]]) for name in names])
        if wrench_mode == 'gravity':
            external = np.zeros(6)
        elif wrench_mode == 'excludes':
            external = row.wrench
        else:
            external = row.wrench - robot.gravity_wrench()
        # The sensors as the one path-file reader gives them (cdpr_fk_ros.pathfile).
        readings = Readings() if row.readings is None else Readings(
            imu_quaternion=row.readings.imu_quaternion, loads=row.readings.loads,
            swivels=row.readings.swivels)
        reference = None
        if has_reference:
            reference = values(REFERENCE_COLUMNS)
            reference = reference if np.isfinite(reference).all() else None
        rows.append(LogRow(line, row.lengths, external, readings, reference))
    return rows, skipped


@dataclasses.dataclass
class Block:
    """A requested parameter: its values = prior + basis @ delta.

    Attributes
    ----------
    name : str
        A key of :data:`PARAMETER_KEYS`.
    prior : ndarray, shape (k,)
        The robot file's values, flat.
    basis : ndarray, shape (k, q)
        Orthonormal columns: the directions estimated (fewer than k where a gauge is held).
    scale : float
        The plausible range of one value, in its unit.
    labels : list of str, length k
    """

    name: str
    prior: np.ndarray
    basis: np.ndarray
    scale: float
    labels: list

    @property
    def key(self):
        return PARAMETER_KEYS[self.name]


def _per_cable_values(robot, value):
    return np.asarray(robot.per_cable(value), dtype=float)


def _gauge_basis(points, rotation):
    """Directions of a point set's change (3 k) that keep its mean, and with ``rotation``
    its orientation (the rotation about the centroid to first order), orthonormal."""
    k = len(points)
    rows = [np.tile(np.eye(3)[j], k) for j in range(3)]
    if rotation:
        centred = points - points.mean(axis=0)
        for j in range(3):
            row = np.zeros(3 * k)
            for i in range(k):
                # e_j . (c_i x d_i) = d_i . (e_j x c_i)
                row[3 * i:3 * i + 3] = np.cross(np.eye(3)[j], centred[i])
            rows.append(row)
    return null_space(np.array(rows))


def make_blocks(robot, names, has_reference, imu_yaw):
    """The :class:`Block` of each requested parameter, and the gauge held (text).

    Raises
    ------
    CalibrationError
        For a parameter that does not apply to the robot.
    """
    blocks, gauge = [], []
    m = robot.m
    cables = list(robot.cable_names)
    xyz = [f'{c}.{axis}' for c in cables for axis in 'xyz']
    for name in names:
        scale = PLAUSIBLE_RANGES[name]
        if name == 'length_offsets':
            prior, labels = robot.length_offsets.copy(), cables
        elif name == 'center_of_mass':
            prior, labels = robot.center_of_mass.copy(), ['x', 'y', 'z']
        elif name in ('exit_points', 'attachment_points'):
            prior, labels = getattr(robot, name).ravel().copy(), xyz
        elif name == 'pulley_radius':
            if not robot.has_pulleys:
                raise CalibrationError('pulley_radius: the robot has no swivel pulleys '
                                       '(robot.pulley_radius 0)')
            prior, labels = _per_cable_values(robot, robot.pulley_radius), cables
        elif name == 'cable_young_modulus':
            prior = np.atleast_1d(np.asarray(robot.cable_young_modulus, dtype=float)).copy()
            labels = cables if len(prior) == m else ['all cables']
            scale *= float(prior.mean())
        else:
            prior, labels = np.array([robot.platform_mass]), ['kg']
            scale *= robot.platform_mass
        basis = np.eye(len(prior))
        if name == 'exit_points' and not has_reference:
            basis = _gauge_basis(robot.exit_points, True)
            gauge.append('exit points: their mean and orientation held at the file\'s '
                         '(no reference poses fix the base frame)')
        elif name == 'attachment_points' and not has_reference:
            basis = _gauge_basis(robot.attachment_points, not imu_yaw)
            gauge.append('attachment points: their mean' + (
                '' if imu_yaw else ' and orientation') + ' held at the file\'s (no '
                'reference poses fix the platform frame' + (
                    '; the IMU fixes its orientation)' if imu_yaw else ')'))
        blocks.append(Block(name, prior, basis, scale, labels))
    if not gauge:
        gauge.append('none held' + (': the reference poses fix the base frame'
                                    if has_reference else ''))
    return blocks, gauge


def robot_with(robot, blocks, values):
    """The robot with each block's values (flat arrays, one per block); the
    characteristic length kept (it scales the residual, not the solution)."""
    changes = {'characteristic_length': robot.characteristic_length}
    m = robot.m
    for block, value in zip(blocks, values):
        if block.name in ('exit_points', 'attachment_points'):
            changes[block.name] = value.reshape(m, 3)
        elif block.name == 'platform_mass':
            changes[block.name] = float(value[0])
        elif block.name == 'cable_young_modulus':
            changes[block.name] = float(value[0]) if len(value) == 1 else value.copy()
        else:
            changes[block.name] = value.copy()
    return dataclasses.replace(robot, **changes)


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _skew_many(vectors):
    """[v]x of each row of ``vectors`` (k, 3), shape (k, 3, 3)."""
    out = np.zeros((len(vectors), 3, 3))
    out[:, 0, 1], out[:, 0, 2] = -vectors[:, 2], vectors[:, 1]
    out[:, 1, 0], out[:, 1, 2] = vectors[:, 2], -vectors[:, 0]
    out[:, 2, 0], out[:, 2, 1] = -vectors[:, 1], vectors[:, 0]
    return out


def _robust(loss, f_scale):
    """The loss's weight rho'(e^2 / f^2) per residual and its cost 0.5 f^2 sum rho(e^2 /
    f^2), as functions of the whitened residuals e (scipy.optimize.least_squares' losses).
    """
    f2 = f_scale ** 2
    rho = {'linear': (lambda s: s, lambda s: np.ones_like(s)),
           'soft_l1': (lambda s: 2.0 * (np.sqrt(1.0 + s) - 1.0),
                       lambda s: 1.0 / np.sqrt(1.0 + s)),
           'huber': (lambda s: np.where(s <= 1.0, s, 2.0 * np.sqrt(s) - 1.0),
                     lambda s: np.where(s <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(s, 1.0)))),
           'cauchy': (lambda s: np.log1p(s), lambda s: 1.0 / (1.0 + s))}
    if loss not in rho:
        raise CalibrationError(f'loss {loss!r}: choose from {", ".join(LOSSES)}')
    value, slope = rho[loss]
    return (lambda e: slope(e * e / f2),
            lambda e: 0.5 * f2 * float(np.sum(value(e * e / f2))))


class Calibration:
    """The bundle adjustment of one log (see the module docstring).

    Parameters
    ----------
    robot : Robot
        The prior.
    params : dict
        The robot file's flat parameters (noise, sensors, solver settings).
    rows : list of LogRow
    names : list of str
        Parameters to estimate (keys of :data:`PARAMETER_KEYS`).
    mu : float
        The model residual's statics weight (its scaling only: the statics are eliminated).
    """

    def __init__(self, robot, params, rows, names, mu=DEFAULT_MU, progress=None):
        self.prior = robot
        self.m = robot.m
        self.rows = rows
        self.n = len(rows)
        self.noise = noise_from_parameters(params, robot)
        self.sensors = sensors_from_parameters(params, robot)
        self.mu = mu
        self.progress = progress
        if (self.noise.length_stddev <= 0).any():
            raise CalibrationError('noise.length_stddev must be > 0 to calibrate')
        self.has_reference = any(row.reference is not None for row in rows)
        imu = any(row.sensors.imu_quaternion is not None for row in rows)
        self.blocks, self.gauge = make_blocks(robot, names, self.has_reference,
                                              imu and self.sensors.use_yaw)
        self.sizes = [block.basis.shape[1] for block in self.blocks]
        self.p = sum(self.sizes)
        self.starts = np.cumsum([0] + self.sizes)
        names = [block.name for block in self.blocks]
        self.analytic = robot.cable_model == 'elastic' and not robot.has_pulleys
        self.finite = [k for k, block in enumerate(self.blocks) if not self.analytic or
                       block.name in ('cable_young_modulus', 'pulley_radius')]
        self.swivel_geometry = any(row.sensors.swivels is not None for row in rows) and any(
            name in names for name in ('exit_points', 'attachment_points', 'pulley_radius'))
        self.y = self.y0 = self.y_last = None
        self._cache = None
        self.evaluations = 0
        self.iterations = 0
        #: How the last solve ended: 'converged', or why not.
        self.ending = ''
        #: The lowest whitened cost evaluated with every row solved (its rows' y: self.y).
        self.best = math.inf
        self.deadline = None
        self._last_progress = time.monotonic()

    # -- parameters ------------------------------------------------------------------

    def values(self, theta):
        """Each block's flat values for the parameter vector theta (shape (p,))."""
        return [block.prior + block.basis @ theta[a:b]
                for block, a, b in zip(self.blocks, self.starts[:-1], self.starts[1:])]

    def robot(self, theta):
        return robot_with(self.prior, self.blocks, self.values(theta))

    def wrench(self, robot, row):
        return row.external + robot.gravity_wrench()

    # -- warm start -------------------------------------------------------------------

    def warm_start(self, params, warn=None):
        """Solve each row with the prior robot (LM, warm from the row before, cold where
        that fails); rows not solved with every cable taut are dropped. Returns z0."""
        estimator = make_estimator('lm', self.prior, params)
        estimator.watch = None
        problem = make_residual(self.prior, self.mu)
        solutions = {}
        readings = np.array([row.readings for row in self.rows])
        for r, row in enumerate(self.rows):
            lengths = row.readings + self.prior.length_offsets
            wrench = self.wrench(self.prior, row)
            x = np.concatenate([lengths, wrench])
            # Newton from the solved rows nearest in readings (milliseconds), kept when
            # the equilibrium is stable and no cable pushes by more than PUSH_SHARE of
            # its share of the weight (a wrong file makes a nearly slack cable push a
            # little; the estimate moves it); else the estimator (seconds, with its own
            # cold start).
            y = self._from_nearest(problem, solutions, readings, r, x)
            if y is not None and (problem.pulls(y) > -PUSH_SHARE * self.prior.weight
                                  / self.m).all() and \
                    np.linalg.eigvalsh(problem.stiffness(y, x))[0] > 0.0:
                solutions[r] = y
                continue
            result = estimator.solve(lengths, wrench)
            if not result.converged and solutions:
                # Warm from the nearest row's solution; a cold start (seconds) only while
                # no row is solved.
                nearest = min(solutions, key=lambda k: float(np.abs(
                    readings[k] - readings[r]).max()))
                y = solutions[nearest]
                estimator.seed(np.concatenate([y[:6], problem.tensions(y, x)[0]]))
                result = estimator.solve(lengths, wrench)
            elif not result.converged:
                estimator.reset()
                result = estimator.solve(lengths, wrench)
            if result.converged:
                solutions[r] = result.solution.copy()
            elif warn is not None:
                warn(f'line {row.line}: left out: {result.message}')
        kept = [row for r, row in enumerate(self.rows) if r in solutions]
        ys = [solutions[r] for r in range(len(self.rows)) if r in solutions]
        if len(kept) < 2:
            raise CalibrationError(f'only {len(kept)} rows of the log could be solved with '
                                   'the robot file')
        self.rows, self.n = kept, len(kept)
        self.y = np.array(ys)
        self.y0, self.y_last = self.y.copy(), self.y.copy()
        self.readings = np.array([row.readings for row in kept])
        lengths = np.array([row.readings for row in kept]) + self.prior.length_offsets
        return np.concatenate([lengths.ravel(), np.zeros(self.p)])

    def _from_nearest(self, problem, solutions, readings, r, x, count=3):
        """Newton from the ``count`` solved rows nearest row r in readings: y, or None."""
        if not solutions:
            return None
        solved = np.fromiter(solutions, dtype=int)
        distance = np.abs(readings[solved] - readings[r]).max(axis=1)
        for k in solved[np.argsort(distance)[:count]].tolist():
            try:
                return self._solve_row(problem, solutions[k].copy(), problem.target(x))[0]
            except ArithmeticError:
                continue
        return None

    # -- per-row model ----------------------------------------------------------------

    def _solve_row(self, problem, y, target):
        """Newton on the model's square residual from y, with a backtracking line search
        on |r|: (y, J_y) at the solution. A trial point is judged on its residual alone;
        the Jacobian is computed on the cable states of the point accepted."""
        states = problem.states(y, target)
        residual, jac = states.residual, problem.jacobian(states)
        for _ in range(40):
            if not np.isfinite(residual).all() or not np.isfinite(jac).all():
                break
            norm = float(residual @ residual)
            if np.abs(residual).max() < ROW_TOLERANCE:
                return y, jac
            try:
                step = np.linalg.solve(jac, residual)
            except np.linalg.LinAlgError:
                break
            fraction = 1.0
            while fraction > 1e-4:
                trial = y - fraction * step
                states = problem.states(trial, target)
                residual = states.residual
                if np.isfinite(residual).all() and float(residual @ residual) < norm:
                    break
                fraction *= 0.5
            else:
                break
            y = trial
            jac = problem.jacobian(states)
        raise ArithmeticError('no equilibrium')

    def _state(self, z):
        """Robot, model, per-row solutions and Jacobians at z (cached for fun and jac)."""
        key = z.tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        m = self.m
        theta = z[self.n * m:]
        robot = self.robot(theta)
        problem = make_residual(robot, self.mu)
        lengths = z[:self.n * m].reshape(self.n, m)
        ys, jacs = np.empty_like(self.y), []
        failed = 0
        for r, row in enumerate(self.rows):
            x = np.concatenate([lengths[r], self.wrench(robot, row)])
            target = problem.target(x)
            jac = None
            # From the best evaluation's solution (the solver's iterate), else the last
            # evaluation's, else the warm start's.
            for start in (self.y[r], self.y_last[r], self.y0[r]):
                try:
                    ys[r], jac = self._solve_row(problem, start.copy(), target)
                    break
                except ArithmeticError:
                    continue
            jacs.append(jac)
        # A row lost from its own starts: from the rows nearest in readings, solved here.
        solved = [r for r, jac in enumerate(jacs) if jac is not None]
        for r in [r for r, jac in enumerate(jacs) if jac is None]:
            x = np.concatenate([lengths[r], self.wrench(robot, self.rows[r])])
            distance = np.abs(self.readings[solved] - self.readings[r]).max(axis=1) \
                if solved else np.zeros(0)
            for k in np.asarray(solved)[np.argsort(distance)[:3]].tolist():
                try:
                    ys[r], jacs[r] = self._solve_row(problem, ys[k].copy(), problem.target(x))
                    break
                except ArithmeticError:
                    continue
            if jacs[r] is None:
                ys[r] = self.y[r]
                failed += 1
        self.y_last = np.where(np.array([jac is None for jac in jacs])[:, None],
                               self.y_last, ys)
        state = {'robot': robot, 'problem': problem, 'y': ys, 'jac': jacs,
                 'lengths': lengths, 'theta': theta, 'failed': failed,
                 'sensors': SensorModel(robot, self.sensors)}
        self._cache = (key, state)
        return state

    def _sensor_rows(self, state, r, y, x):
        row = self.rows[r]
        rows = state['sensors'].rows(state['problem'], y, x, row.sensors)
        return rows

    def _row_values(self, state, r, sensor=None):
        """Row r's whitened residuals: encoders, sensors (``sensor``: its rows if known),
        reference pose."""
        row = self.rows[r]
        robot, y = state['robot'], state['y'][r]
        if sensor is None:
            x = np.concatenate([state['lengths'][r], self.wrench(robot, row)])
            sensor = self._sensor_rows(state, r, y, x)
        parts = [(state['lengths'][r] - row.readings - robot.length_offsets)
                 / self.noise.length_stddev, sensor.values]
        if row.reference is not None:
            parts.append(self._reference_rows(y, row.reference))
        out = np.concatenate(parts)
        if state['jac'][r] is None:
            out = out + 1e3             # no equilibrium at this theta: a step to reject
        return out

    def _reference_sd(self):
        return np.repeat([self.noise.reference_position_stddev,
                          self.noise.reference_orientation_stddev], 3)

    def _reference_rows(self, y, reference):
        error = y[:6] - reference
        error[3:] = (error[3:] + math.pi) % (2.0 * math.pi) - math.pi
        return error / self._reference_sd()

    def residuals(self, z):
        """Whitened residuals at z, ndarray (k,)."""
        state = self._state(z)
        values = np.concatenate([self._row_values(state, r) for r in range(self.n)])
        self._track(values)
        return values

    def _track(self, values):
        self.evaluations += 1
        cost = 0.5 * float(values @ values)
        if cost < self.best and self._cache[1]['failed'] == 0:
            self.best = cost
            self.y = self._cache[1]['y'].copy()
        now = time.monotonic()
        if self.progress is not None and now - self._last_progress > 5.0:
            self._last_progress = now
            self.progress(f'evaluation {self.evaluations}: cost {cost:.6g}, best '
                          f'{self.best:.6g}')
        if self.deadline is not None and now > self.deadline:
            raise _Timeout()

    # -- derivatives ------------------------------------------------------------------

    def _model_parameter_columns(self, state, r, y, x):
        """d(model residual)/dtheta at row r's solution, shape (rows, p): analytic columns
        for straight cables without pulleys, central differences for the rest."""
        robot, problem = state['robot'], state['problem']
        rows = problem.n_unknowns
        out = np.zeros((rows, self.p))
        if self.analytic:
            full = self._analytic_columns(robot, problem, y)
            for k, block in enumerate(self.blocks):
                if k not in self.finite and block.name in full:
                    out[:, self.starts[k]:self.starts[k + 1]] = full[block.name] @ block.basis
        for k in self.finite:
            for j in range(self.starts[k], self.starts[k + 1]):
                plus, minus = state['perturbed'][j]
                values = []
                for robot_h, problem_h in (plus, minus):
                    x_h = np.concatenate([x[:self.m], self.wrench(robot_h, self.rows[r])])
                    values.append(problem_h.residual(y, problem_h.target(x_h)))
                out[:, j] = (values[0] - values[1]) / (2.0 * state['steps'][j])
        return out

    def _analytic_columns(self, robot, problem, y):
        """Per block name, d r / d(values) of the straight cable model at y (see the
        module docstring; the residual's own scaling: lengths / r, statics sqrt(mu) / (m_E
        g), moments also / r)."""
        m = self.m
        r = robot.characteristic_length
        weight = robot.weight
        sw = math.sqrt(self.mu) / weight
        turns = rotation_and_derivatives(*y[3:6])
        rotation = turns[0]
        arms = robot.attachment_points @ rotation.T
        d = y[:3] + arms - robot.exit_points
        length = np.linalg.norm(d, axis=1)
        u = d / length[:, None]
        t = y[6:6 + m]
        ea = _per_cable_values(robot, robot.axial_stiffness)
        stretch = ea / (ea + t)
        out = {}
        rows = m + 6
        # Per cable: P_i = (I - u u^T) / l_i, [R b_i]x and [u_i]x, shape (m, 3, 3).
        proj = (np.eye(3) - u[:, :, None] * u[:, None, :]) / length[:, None, None]
        arm = _skew_many(arms)
        t_proj = t[:, None, None] * proj
        da_force = sw * t_proj
        db_force = -sw * t_proj @ rotation
        da_moment = sw / r * arm @ t_proj
        db_moment = -sw / r * t[:, None, None] * (arm @ proj @ rotation
                                                  - _skew_many(u) @ rotation)
        da = np.zeros((rows, m, 3))
        db = np.zeros((rows, m, 3))
        cables = np.arange(m)
        da[cables, cables] = (stretch / r)[:, None] * u
        db[cables, cables] = -(stretch / r)[:, None] * (u @ rotation)
        da[m:m + 3] = da_force.transpose(1, 0, 2)
        db[m:m + 3] = db_force.transpose(1, 0, 2)
        da[m + 3:] = da_moment.transpose(1, 0, 2)
        db[m + 3:] = db_moment.transpose(1, 0, 2)
        da = da.reshape(rows, 3 * m)
        db = db.reshape(rows, 3 * m)
        out['exit_points'] = da
        out['attachment_points'] = db
        gravity_pull = np.array([0.0, 0.0, weight])
        com = np.zeros((rows, 3))
        com[m + 3:] = sw / r * _skew(gravity_pull) @ rotation
        out['center_of_mass'] = com
        mass = np.zeros((rows, 1))
        mass[m + 2, 0] = -sw * robot.gravity
        arm_c = rotation @ robot.center_of_mass
        mass[m + 3:, 0] = -sw / r * np.cross(arm_c, [0.0, 0.0, robot.gravity])
        out['platform_mass'] = mass
        out['length_offsets'] = np.zeros((rows, m))
        return out

    def _perturbations(self, state):
        """One robot (and model) per finite-difference parameter and sign."""
        perturbed, steps = {}, {}
        theta = state['theta']
        for k in self.finite:
            block = self.blocks[k]
            for j in range(self.starts[k], self.starts[k + 1]):
                step = 1e-6 * (block.scale if block.name != 'cable_young_modulus'
                               else block.scale)
                pair = []
                for sign in (1.0, -1.0):
                    moved = theta.copy()
                    moved[j] += sign * step
                    robot = self.robot(moved)
                    pair.append((robot, make_residual(robot, self.mu)))
                perturbed[j], steps[j] = pair, step
        state['perturbed'], state['steps'] = perturbed, steps

    def row_blocks(self, z):
        """Per row, its residuals and their derivatives: (values (k,), d/dlambda_r (k, m),
        d/dtheta (k, p))."""
        state = self._state(z)
        if 'perturbed' not in state:
            self._perturbations(state)
        m = self.m
        out = []
        offsets = [k for k, block in enumerate(self.blocks) if block.name == 'length_offsets']
        unit = np.eye(m + 6)[:m]
        for r, row in enumerate(self.rows):
            robot, problem, y = state['robot'], state['problem'], state['y'][r]
            x = np.concatenate([state['lengths'][r], self.wrench(robot, row)])
            jac_y = state['jac'][r]
            sensor = self._sensor_rows(state, r, y, x)
            values = self._row_values(state, r, sensor)
            if jac_y is None:
                out.append((values, np.zeros((len(values), m)),
                            np.zeros((len(values), self.p))))
                continue
            # dy = -J_y^-1 (dr/dlambda dlambda + dr/dtheta dtheta)
            g_lambda = problem.measurement_change(problem.target(x + unit), problem.target(x),
                                                  y).T
            g_theta = self._model_parameter_columns(state, r, y, x)
            dy = -np.linalg.solve(jac_y, np.hstack([g_lambda, g_theta]))
            dy_lambda, dy_theta = dy[:, :m], dy[:, m:]
            sd = self.noise.length_stddev
            a_parts = [np.diag(1.0 / sd)]
            b_enc = np.zeros((m, self.p))
            for k in offsets:
                b_enc[:, self.starts[k]:self.starts[k + 1]] = -np.diag(1.0 / sd) @ \
                    self.blocks[k].basis
            b_parts = [b_enc]
            a_parts.append(sensor.jac_y @ dy_lambda + sensor.jac_x[:, :m])
            b_sensor = sensor.jac_y @ dy_theta
            if self.swivel_geometry and len(sensor.values):
                b_sensor = b_sensor + self._sensor_parameter_columns(state, r, y, x)
            b_parts.append(b_sensor)
            if row.reference is not None:
                scale = 1.0 / self._reference_sd()[:, None]
                a_parts.append(dy_lambda[:6] * scale)
                b_parts.append(dy_theta[:6] * scale)
            out.append((values, np.vstack(a_parts), np.vstack(b_parts)))
        return out

    def _sensor_parameter_columns(self, state, r, y, x):
        """The sensor rows' own dependence on theta at fixed y (swivels on the geometry),
        by central differences."""
        row = self.rows[r]
        out = np.zeros((len(self._sensor_rows(state, r, y, x).values), self.p))
        theta = state['theta']
        for j in range(self.p):
            values = []
            step = 1e-7
            for sign in (1.0, -1.0):
                moved = theta.copy()
                moved[j] += sign * step
                robot = self.robot(moved)
                model = SensorModel(robot, self.sensors)
                values.append(model.rows(make_residual(robot, self.mu), y, x,
                                         row.sensors).values)
            out[:, j] = (values[0] - values[1]) / (2.0 * step)
        return out

    def jacobian(self, z):
        """The sparse Jacobian of :meth:`residuals` at z, csr (k, n m + p)."""
        blocks = self.row_blocks(z)
        m = self.m
        data, rows, cols = [], [], []
        start = 0
        theta_cols = self.n * m + np.arange(self.p)
        for r, (values, a, b) in enumerate(blocks):
            k = len(values)
            block = np.hstack([a, b])
            columns = np.concatenate([r * m + np.arange(m), theta_cols])
            rr, cc = np.meshgrid(start + np.arange(k), columns, indexing='ij')
            data.append(block.ravel())
            rows.append(rr.ravel())
            cols.append(cc.ravel())
            start += k
        return sp.csr_matrix((np.concatenate(data), (np.concatenate(rows),
                                                     np.concatenate(cols))),
                             shape=(start, self.n * m + self.p))

    # -- information ------------------------------------------------------------------

    def information(self, z):
        """The parameters' information matrix with each row's lengths eliminated (Schur
        complement), shape (p, p), in theta's units; and per-row residual RMS."""
        info = np.zeros((self.p, self.p))
        rms = []
        for values, a, b in self.row_blocks(z):
            rms.append(math.sqrt(float(np.mean(values ** 2))))
            if not a.any():             # no equilibrium at z: no information
                continue
            ata = a.T @ a
            atb = a.T @ b
            info += b.T @ b - atb.T @ np.linalg.solve(ata, atb)
        return 0.5 * (info + info.T), np.array(rms)

    def scales(self):
        """Each theta coordinate's plausible range, shape (p,)."""
        return np.concatenate([np.full(size, block.scale)
                               for block, size in zip(self.blocks, self.sizes)])

    def expand(self, cov_theta):
        """Covariance of every block's values (flat, all blocks), from theta's."""
        basis = sp.block_diag([block.basis for block in self.blocks]).toarray()
        return basis @ cov_theta @ basis.T

    def labels(self):
        return [(block, i, label) for block in self.blocks
                for i, label in enumerate(block.labels)]

    def check_identifiable(self, info):
        """Refuse (:class:`Unobservable`) when a direction of theta is not determined.

        The information scaled by the plausible ranges, D S D, is decomposed: each
        eigenvector is a combination; its sd, in units of the ranges, is 1 / sqrt of its
        eigenvalue. Above 1 (the sd exceeds the plausible range), or an eigenvalue below
        MIN_RELATIVE_SINGULAR_VALUE^2 of the largest, it is unobservable.
        """
        scale = self.scales()
        scaled = info * np.outer(scale, scale)
        eigenvalues, vectors = np.linalg.eigh(scaled)
        top = max(float(eigenvalues[-1]), 0.0)
        bad = [k for k, value in enumerate(eigenvalues)
               if value < 1.0 or value < MIN_RELATIVE_SINGULAR_VALUE ** 2 * top]
        if not bad:
            return
        basis = sp.block_diag([block.basis for block in self.blocks]).toarray()
        labels = self.labels()
        named, advice = [], []
        for k in bad:
            entries = basis @ vectors[:, k]
            share = entries ** 2 / float(entries @ entries)
            parts = [f'{block.key}[{label}]' for (block, _, label), s in zip(labels, share)
                     if s > 0.05]
            sd = math.inf if eigenvalues[k] <= 0 else 1.0 / math.sqrt(eigenvalues[k])
            named.append(' + '.join(parts[:6]) + (' + ...' if len(parts) > 6 else '') +
                         (f' (sd {sd:.3g} x its plausible range)' if math.isfinite(sd) and
                          sd < 1e6 else ' (no information at all)'))
            for block in {block.name for (block, _, _), s in zip(labels, share) if s > 0.05}:
                if ADVICE[block] not in advice:
                    advice.append(ADVICE[block])
        raise Unobservable(
            f'cannot determine {len(bad)} of {self.p} parameter combinations from this log: '
            + '; '.join(named[:8]) + ('; ...' if len(named) > 8 else '') + '. '
            + '; '.join(advice) + '.')

    # -- the solve --------------------------------------------------------------------

    def solve(self, z0, loss='soft_l1', f_scale=3.0, max_seconds=None,
              max_iterations=MAX_ITERATIONS):
        """Gauss-Newton with a line search on the robust cost from z0, each row's lengths
        eliminated.

        The cost is 0.5 f^2 sum rho(e^2 / f^2) over the whitened residuals e (``loss``,
        f = ``f_scale``). Each iteration weighs the residuals by rho'(e^2 / f^2)
        (iteratively reweighted least squares), builds the normal equations from
        :meth:`row_blocks`, eliminates each row's lambda_r (its m x m block: the Schur
        complement, so the solve is over theta alone) and back-substitutes each row's step
        (:meth:`_step`). The step is halved until its point has a lower cost with every
        row's equilibrium found. The solve ends when the step predicts a decrease below
        :data:`STOP_DECREASE` (it would move the estimate by about 0.001 of its sd), when
        :data:`MAX_HALVINGS` halvings find no lower cost, or after ``max_iterations``;
        :attr:`ending` says which.

        The identifiability check has made sure that theta's Schur complement is well
        conditioned, so the undamped step exists; a Marquardt damping of the whole
        diagonal would damp theta through the lambdas (an offset and a row's lengths move
        the same encoder residual) by orders of magnitude more than its information.

        Returns
        -------
        z : ndarray (n m + p,)
            The estimate, or with ``max_seconds`` reached the last point kept (the lowest
            cost so far).
        stopped : bool
            ``max_seconds`` ended the solve.
        """
        self.deadline = None if max_seconds is None else time.monotonic() + max_seconds
        weight_of, cost_of = _robust(loss, f_scale)
        z = z0.copy()               # the last point kept: the lowest robust cost so far
        self.ending = f'{max_iterations} iterations without converging'
        try:
            cost = cost_of(self.residuals(z))
            for _ in range(max_iterations):
                self.iterations += 1
                step, predicted = self._step(self._normal_equations(self.row_blocks(z),
                                                                    weight_of))
                if not predicted > STOP_DECREASE:
                    self.ending = 'converged'
                    break
                for _ in range(MAX_HALVINGS):
                    trial_cost = cost_of(self.residuals(z + step))
                    if self._cache[1]['failed'] == 0 and trial_cost < cost:
                        z, cost = z + step, trial_cost
                        break
                    step = 0.5 * step
                else:
                    self.ending = (f'no lower cost along the step after {MAX_HALVINGS} '
                                   'halvings, without converging')
                    break
        except _Timeout:
            self.deadline = None
            self.ending = 'stopped by max_seconds'
            return z, True
        self.deadline = None
        return z, False

    def _normal_equations(self, blocks, weight_of):
        """The reweighted normal equations' pieces from :meth:`row_blocks`' output.

        Returns
        -------
        dict
            ``aa`` (n, m, m), ``ab`` (n, m, p), ``ga`` (n, m): each row's blocks of
            J^T W J and J^T W e on its lambda_r; ``bb`` (p, p), ``gb`` (p,): theta's, summed
            over the rows. W = rho'(e^2 / f^2).
        """
        n, m, p = len(blocks), self.m, self.p
        aa, ab, ga = np.zeros((n, m, m)), np.zeros((n, m, p)), np.zeros((n, m))
        bb, gb = np.zeros((p, p)), np.zeros(p)
        for r, (values, a, b) in enumerate(blocks):
            w = weight_of(values)
            wa, wb = w[:, None] * a, w[:, None] * b
            aa[r], ab[r], ga[r] = a.T @ wa, a.T @ wb, wa.T @ values
            bb += b.T @ wb
            gb += wb.T @ values
        return {'aa': aa, 'ab': ab, 'ga': ga, 'bb': bb, 'gb': gb}

    def _step(self, system):
        """The Gauss-Newton step, H dz = -g solved by the Schur complement over the rows'
        lambda blocks, and the decrease it predicts, -(g dz + dz H dz / 2).
        """
        aa, ab, ga = system['aa'], system['ab'], system['ga']
        bb, gb = system['bb'], system['gb']
        both = np.linalg.solve(aa, np.concatenate([ab, ga[:, :, None]], axis=2))
        x_ab, x_g = both[:, :, :-1], both[:, :, -1]
        schur = bb - np.einsum('rmp,rmq->pq', ab, x_ab)
        rhs = gb - np.einsum('rmp,rm->p', ab, x_g)
        d_theta = -np.linalg.solve(schur, rhs)
        d_lambda = -(x_g + x_ab @ d_theta)
        gradient = float(np.einsum('rm,rm->', ga, d_lambda) + gb @ d_theta)
        curvature = float(np.einsum('rm,rmk,rk->', d_lambda, aa, d_lambda)
                          + 2.0 * np.einsum('rm,rmp,p->', d_lambda, ab, d_theta)
                          + d_theta @ bb @ d_theta)
        return np.concatenate([d_lambda.ravel(), d_theta]), -(gradient + 0.5 * curvature)

    def statics_error(self, z):
        """Largest |statics residual| over the rows, relative to m_E g."""
        state = self._state(z)
        problem, robot = state['problem'], state['robot']
        worst = 0.0
        for r, row in enumerate(self.rows):
            x = np.concatenate([state['lengths'][r], self.wrench(robot, row)])
            res = problem.residual(state['y'][r], problem.target(x))
            worst = max(worst, float(np.abs(res[-6:]).max()) / math.sqrt(self.mu))
        return worst


@dataclasses.dataclass
class CalibrationResult:
    """What :func:`calibrate` found.

    Attributes
    ----------
    robot : Robot
        The calibrated robot.
    blocks : list of Block
    estimates : list of ndarray
        Per block, its values.
    sd : list of ndarray
        Per block, each value's standard deviation.
    covariance : ndarray
        Of every block's values, flat.
    worst_pair : tuple
        (label, label, correlation) of the most correlated pair, or None.
    rms_before, rms_after : float
        Whitened residual RMS over every residual at the warm start and at the estimate.
    row_rms_before, row_rms_after : ndarray
    stopped : bool
        ``max_seconds`` stopped the solve (the best estimate so far is kept).
    gauge : list of str
    statics_error : float
        Largest statics residual at the estimate over the rows, in units of m_E g.
    rows : int
    seconds : float
    evaluations : int
        Residual evaluations (each solves every row's equilibrium).
    iterations : int
        The solver's iterations (each differentiates every row).
    ending : str
        How the solve ended: ``converged``, or why not.
    """

    robot: object
    blocks: list
    estimates: list
    sd: list
    covariance: np.ndarray
    worst_pair: object
    rms_before: float
    rms_after: float
    row_rms_before: np.ndarray
    row_rms_after: np.ndarray
    stopped: bool
    gauge: list
    statics_error: float
    rows: int
    seconds: float
    evaluations: int
    iterations: int
    ending: str


def calibrate(robot, params, rows, names, loss='soft_l1', f_scale=3.0, max_seconds=None,
              progress=None, warn=None):
    """Estimate ``names`` from log rows (see the module docstring).

    Raises
    ------
    Unobservable
        When the log cannot determine a requested parameter, before any estimate.
    CalibrationError
    """
    began = time.monotonic()
    calibration = Calibration(robot, params, rows, names, progress=progress)
    for line in calibration.gauge:
        if progress is not None:
            progress(f'gauge: {line}')
    z0 = calibration.warm_start(params, warn)
    if progress is not None:
        progress(f'warm start: {calibration.n} rows solved with the robot file '
                 f'({time.monotonic() - began:.1f} s)')
    info, rms_rows_before = calibration.information(z0)
    calibration.check_identifiable(info)
    before = calibration.residuals(z0)
    budget = None if max_seconds is None else max(max_seconds - (time.monotonic() - began),
                                                  0.0)
    z, stopped = calibration.solve(z0, loss, f_scale, budget)
    after = calibration.residuals(z)
    info, rms_rows_after = calibration.information(z)
    cov_theta = np.linalg.pinv(info)
    cov = calibration.expand(cov_theta)
    sd_all = np.sqrt(np.maximum(np.diag(cov), 0.0))
    theta = z[calibration.n * calibration.m:]
    estimates = calibration.values(theta)
    sds, start = [], 0
    for block in calibration.blocks:
        sds.append(sd_all[start:start + len(block.prior)])
        start += len(block.prior)
    worst = None
    labels = [f'{block.key}[{label}]' for block, _, label in calibration.labels()]
    if len(labels) > 1:
        with np.errstate(divide='ignore', invalid='ignore'):
            corr = cov / np.outer(sd_all, sd_all)
        np.fill_diagonal(corr, 0.0)
        corr = np.nan_to_num(corr)
        i, j = np.unravel_index(np.argmax(np.abs(corr)), corr.shape)
        worst = (labels[i], labels[j], float(corr[i, j]))
    return CalibrationResult(
        robot=calibration.robot(theta), blocks=calibration.blocks, estimates=estimates,
        sd=sds, covariance=cov, worst_pair=worst,
        rms_before=float(np.sqrt(np.mean(before ** 2))),
        rms_after=float(np.sqrt(np.mean(after ** 2))), row_rms_before=rms_rows_before,
        row_rms_after=rms_rows_after, stopped=stopped, gauge=calibration.gauge,
        statics_error=calibration.statics_error(z), rows=calibration.n,
        seconds=time.monotonic() - began, evaluations=calibration.evaluations,
        iterations=calibration.iterations, ending=calibration.ending)


# -- the robot file ---------------------------------------------------------------------

def _value_text(block, values):
    if block.name == 'platform_mass' or (block.name == 'cable_young_modulus'
                                         and len(values) == 1):
        return repr(float(values[0]))
    return '[' + ', '.join(repr(float(v)) for v in values) + ']'


def _key_lines(indent, block, values):
    """A key's lines: points one cable (x, y, z) a line, aligned, as the config files."""
    if block.name not in ('exit_points', 'attachment_points'):
        return [f'{indent}{block.key}: {_value_text(block, values)}']
    head = f'{indent}{block.key}: ['
    rows = [', '.join(repr(float(v)) for v in point) for point in values.reshape(-1, 3)]
    return [(head if i == 0 else ' ' * len(head)) + row + (',' if i < len(rows) - 1 else ']')
            for i, row in enumerate(rows)]


def _ending_note(result):
    """The header's note on how the solve ended: '' when it converged."""
    if result.stopped:
        return '; stopped by --max-seconds'
    return '' if result.ending == 'converged' else f'; not converged ({result.ending})'


def write_robot_file(source, out, result, log):
    """Write the calibrated robot file: ``source``'s text with the estimated keys' values
    replaced (comments kept), a key it lacks added after its last ``robot.`` key, and a
    comment header. Returns the text. The result is read back and checked.

    Raises
    ------
    CalibrationError
        If a key cannot be found in the file's flat layout (a nested file).
    """
    with open(source, encoding='utf-8') as stream:
        lines = stream.read().splitlines()
    for block, values in zip(result.blocks, result.estimates):
        pattern = re.compile(r'^(\s*)' + re.escape(block.key) + r'\s*:')
        found = [i for i, line in enumerate(lines) if pattern.match(line)]
        if len(found) > 1:
            raise CalibrationError(f'{source}: {block.key} appears {len(found)} times')
        if found:
            i = found[0]
            indent = pattern.match(lines[i]).group(1)
            end = i
            depth = lines[i].split('#')[0].count('[') - lines[i].split('#')[0].count(']')
            while depth > 0 and end + 1 < len(lines):
                end += 1
                code = lines[end].split('#')[0]
                depth += code.count('[') - code.count(']')
            lines[i:end + 1] = _key_lines(indent, block, values)
            continue
        keys = [i for i, line in enumerate(lines) if re.match(r'^\s*robot\.\w+\s*:', line)]
        if not keys:
            raise CalibrationError(f'{source}: no flat robot.* keys to add {block.key} next '
                                   'to (a nested file is not rewritten)')
        last = keys[-1]
        indent = re.match(r'^(\s*)', lines[last]).group(1)
        depth = 0
        for j in range(keys[-1], len(lines)):
            code = lines[j].split('#')[0]
            depth += code.count('[') - code.count(']')
            if depth <= 0:
                last = j
                break
        lines[last + 1:last + 1] = [f'{indent}# Added by the calibration.'] + _key_lines(
            indent, block, values)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M:%S UTC')
    header = [f'# Calibrated by python -m cdpr_fk_ros.calibrate on {stamp} from {log} '
              f'({result.rows} rows){_ending_note(result)}.',
              f'# Whitened residual RMS {result.rms_before:.4g} before, '
              f'{result.rms_after:.4g} after. Standard deviations:']
    for block, sd in zip(result.blocks, result.sd):
        header.append(f'#   {block.key} sd: ' + ', '.join(f'{v:.3g}' for v in sd))
    text = '\n'.join(header + lines) + '\n'
    with open(out, 'w', encoding='utf-8') as stream:
        stream.write(text)
    reloaded = robot_from_parameters(read_parameters_file(out))
    for block, values in zip(result.blocks, result.estimates):
        got = np.ravel(np.asarray(robot_param(reloaded, block.name), dtype=float))
        if not np.allclose(np.broadcast_to(got, values.shape), values, rtol=1e-12, atol=0):
            raise CalibrationError(f'{out}: {block.key} did not read back as written')
    return text


def robot_param(robot, name):
    value = getattr(robot, name)
    if name == 'pulley_radius':
        return robot.per_cable(value)
    return value


# -- command line -----------------------------------------------------------------------

def format_table(result):
    """The estimates as a text table: parameter, value, prior, estimate, sd, change / sd."""
    lines = [f'{"parameter":40s} {"prior":>14s} {"estimate":>14s} {"sd":>10s} {"z":>7s}']
    for block, values, sd in zip(result.blocks, result.estimates, result.sd):
        for label, prior, value, s in zip(block.labels, block.prior, values, sd):
            z = (value - prior) / s if s > 0 else math.nan
            lines.append(f'{block.key + "[" + label + "]":40s} {prior:14.6g} {value:14.6g} '
                         f'{s:10.3g} {z:7.2f}')
    return '\n'.join(lines)


def _inlier_rms(result):
    """The residual RMS over the rows that are not outliers (row RMS <= OUTLIER_RMS)."""
    rows = result.row_rms_after[result.row_rms_after <= OUTLIER_RMS]
    return float(np.sqrt(np.mean(rows ** 2))) if len(rows) else math.nan


def report_dict(result, log):
    return {
        'log': str(log), 'rows': result.rows, 'seconds': result.seconds,
        'evaluations': result.evaluations, 'iterations': result.iterations,
        'ending': result.ending,
        'stopped_by_max_seconds': result.stopped,
        'gauge': result.gauge, 'statics_error_over_weight': result.statics_error,
        'residual_rms_before': result.rms_before, 'residual_rms_after': result.rms_after,
        'outlier_rows': int((result.row_rms_after > OUTLIER_RMS).sum()),
        'residual_rms_after_inliers': _inlier_rms(result),
        'worst_correlation': None if result.worst_pair is None else {
            'first': result.worst_pair[0], 'second': result.worst_pair[1],
            'correlation': result.worst_pair[2]},
        'parameters': {block.key: {'labels': list(block.labels),
                                   'prior': block.prior.tolist(), 'estimate': values.tolist(),
                                   'sd': sd.tolist()}
                       for block, values, sd in zip(result.blocks, result.estimates,
                                                    result.sd)},
    }


def write_row_residuals(report, result):
    """The per-row residual RMS before and after: a PNG next to the report (matplotlib),
    else a CSV. Returns the file written."""
    stem = os.path.splitext(str(report))[0]
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError:
        name = stem + '_rows.csv'
        with open(name, 'w', newline='', encoding='utf-8') as stream:
            writer = csv.writer(stream)
            writer.writerow(['row', 'rms_before', 'rms_after'])
            for i, (a, b) in enumerate(zip(result.row_rms_before, result.row_rms_after)):
                writer.writerow([i, repr(float(a)), repr(float(b))])
        return name
    name = stem + '_rows.png'
    figure, axes = plt.subplots(figsize=(8, 3.5))
    rows = np.arange(len(result.row_rms_before))
    axes.semilogy(rows, result.row_rms_before, '.', label='before (robot file)')
    axes.semilogy(rows, result.row_rms_after, '.', label='after (calibrated)')
    axes.set_xlabel('row')
    axes.set_ylabel('whitened residual RMS')
    axes.legend()
    figure.tight_layout()
    figure.savefig(name, dpi=100)
    plt.close(figure)
    return name


def _parser():
    """The command line's options (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.calibrate',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file (prior)')
    parser.add_argument('--log', required=True, help='calibration log CSV (bench input rows)')
    parser.add_argument('--out', required=True, help='calibrated robot file to write')
    parser.add_argument('--estimate', required=True,
                        help='comma list of: ' + ', '.join(PARAMETER_KEYS))
    weight = parser.add_mutually_exclusive_group()
    weight.add_argument('--gravity', action='store_true',
                        help='no external wrench beyond the weight (the columns ignored)')
    weight.add_argument('--wrench-excludes-weight', action='store_true',
                        help='the wrench columns exclude the weight (as the bench option)')
    parser.add_argument('--loss', choices=LOSSES, default='soft_l1',
                        help='robust loss (default soft_l1)')
    parser.add_argument('--f-scale', type=float, default=3.0,
                        help='the loss\'s soft margin, in sd (default 3)')
    parser.add_argument('--max-seconds', type=float, help='stop with the best estimate so far')
    parser.add_argument('--report', help='JSON report to write (and the per-row residuals)')
    return parser


def _print_result(args, result):
    """Print the estimate (the table, the gauge, the residuals, the most correlated pair)
    and write the ``--report`` files, saying which files were written."""
    print(format_table(result))
    print(f'gauge: {"; ".join(result.gauge)}')
    print(f'{result.rows} rows, {result.iterations} iterations, {result.evaluations} '
          f'evaluations, {result.seconds:.1f} s; '
          f'whitened residual RMS {result.rms_before:.4g} -> {result.rms_after:.4g}; '
          f'statics hold to {result.statics_error:.2g} m_E g; rows with a residual RMS '
          f'above {OUTLIER_RMS:g} (outliers, down-weighted by the loss): '
          f'{int((result.row_rms_after > OUTLIER_RMS).sum())}, the others\' RMS '
          f'{_inlier_rms(result):.4g}')
    if result.worst_pair is not None:
        print(f'most correlated: {result.worst_pair[0]} and {result.worst_pair[1]}, '
              f'{result.worst_pair[2]:+.3f}')
    print(f'wrote {args.out}')
    if args.report:
        with open(args.report, 'w', encoding='utf-8') as stream:
            json.dump(report_dict(result, args.log), stream, indent=2)
        rows_file = write_row_residuals(args.report, result)
        print(f'wrote {args.report} and {rows_file}')


def main(argv=None):
    """Command line; see the module docstring."""
    args = _parser().parse_args(argv)

    def fail(message):
        print(f'error: {message}', file=sys.stderr)
        return 2

    def progress(message):
        print(f'calibrate: {message}', file=sys.stderr)

    names = [name.strip() for name in args.estimate.split(',') if name.strip()]
    unknown = [name for name in names if name not in PARAMETER_KEYS]
    if unknown or not names:
        return fail(f'--estimate: unknown {", ".join(unknown) or "(empty)"}; choose from '
                    f'{", ".join(PARAMETER_KEYS)}')
    names = list(dict.fromkeys(names))
    mode = 'gravity' if args.gravity else 'excludes' if args.wrench_excludes_weight \
        else 'includes'
    try:
        robot, params = load_robot_file(args.params)
        if mode == 'includes':
            check_weight_convention(robot, True)
            if {'platform_mass', 'center_of_mass'} & set(names):
                raise CalibrationError(
                    'platform_mass and center_of_mass need --gravity or '
                    '--wrench-excludes-weight: a wrench that includes the weight at P '
                    'carries the old mass and cannot carry the moment of a centre of mass')
        rows, skipped = read_log(args.log, robot, mode)
        for message in skipped:
            print(f'warning: {message}: left out', file=sys.stderr)
        result = calibrate(robot, params, rows, names, args.loss, args.f_scale,
                           args.max_seconds, progress,
                           warn=lambda message: print(f'warning: {message}', file=sys.stderr))
    except Unobservable as error:
        return fail(f'{error} Nothing written.')
    except (RobotDescriptionError, CsvFormatError, CalibrationError, ValueError,
            OSError) as error:
        return fail(error)
    if result.stopped:
        print(f'--max-seconds {args.max_seconds:g} reached: the best estimate so far '
              f'(after {result.evaluations} evaluations) is written', file=sys.stderr)
    elif result.ending != 'converged':
        print(f'warning: the solve ended with {result.ending} ({result.iterations} '
              'iterations): the estimate written is the lowest cost found, not a minimum',
              file=sys.stderr)
    try:
        write_robot_file(args.params, args.out, result, args.log)
    except (CalibrationError, RobotDescriptionError, OSError) as error:
        return fail(error)
    _print_result(args, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
