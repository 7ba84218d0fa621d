"""Offline bench: run one estimator over a recorded path, row by row, warm-started.

    python -m cdpr_fk_ros.bench --params ROBOT.yaml --path IN.csv --method lm --out OUT.csv

The CSV formats are those of :mod:`cdpr_fk_ros.csvio`; the ``l_i`` columns are encoder
readings, which ``robot.length_offsets`` turns into actuated lengths. The first row is a
cold start from the estimator's own initial guess unless ``--init-from-truth`` seeds it from its
ground-truth columns; with ``--cold`` every row is one (independent measurements). A row
that cannot be solved (not a number, wrong field count, non-positive length) is written
with NaN outputs and converged = 0, a warning naming it goes to stderr, and the run goes
on. Exit status: 0 when every row is read (whether or not
it converged), 2 for a malformed file or robot description.

Each solved row also carries its uncertainty (columns ``sd_*``): first-order propagation
of the noise that the robot file declares (``noise.*``; ``--wrench-known`` for a wrench
that is gravity's, exact) through the solved equations.

A file with sensor columns (``imu_q*``, ``load_*``, ``meas_swivel_*``: :mod:`cdpr_fk_ros.csvio`)
is solved with them (:mod:`cdpr_fk_ros.fusion`, the robot file's sensor keys,
:mod:`cdpr_fk_ros.sensors`): each row's estimate is the weighted solve over every sensor,
its ``sd_*`` are that solve's, and the columns ``chi2``, ``chi2_dof``, ``chi2_p`` and
``suspect`` carry its consistency test.

The wrench columns include the platform's weight as a force at P (the paper's w_e) unless
``--wrench-excludes-weight``: then they are the external wrench other than the weight, and
the model adds the weight at ``robot.center_of_mass``. A robot whose centre of mass is away
from P needs that flag or ``--gravity`` (no external wrench beyond the weight; the columns
are ignored). The noise that ``path`` draws
(``--length-noise`` and the like) is the data's, and separate. With ground truth, the run
prints the RMS of z = (estimate - truth) / sd per value over every converged row (slack
cables included) and the largest |z|: an RMS about 1 when the declared noise is the drawn
one. The branch watch (:mod:`cdpr_fk_ros.branches`) runs inline; its cost is printed as
the ratio of the warm solves' time with it to without it.
"""

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from .csvio import (CsvFormatError, POSE_COLUMNS, read_path_csv, tension_columns,
                    write_results_csv)
from .estimator import SolveResult
from .fusion import ALARM_P
from .kinematics import (actuated_from_readings, attachment_positions,
                         check_weight_convention, wrench_input)
from .pulley import swivel_angles
from .methods import METHODS, make_estimator
from .robot import noise_from_parameters, RobotDescriptionError, load_robot_file
from .sensors import sensor_model
from .uncertainty import solution_covariance, standard_deviations


@dataclasses.dataclass
class BenchResult:
    """A row's :class:`~cdpr_fk_ros.estimator.SolveResult` with what only the bench
    computes beside it; every other attribute is the solve result's (read through).

    Attributes
    ----------
    result : SolveResult
    covariance : ndarray, shape (6 + m, 6 + m), or None
        Of [pose; tensions], when asked for (:func:`cdpr_fk_ros.uncertainty.solution_covariance`,
        or the fused solve's).
    covariance_time : float
        The time that took, s (0 for the fused solve's, paid in the solve).
    predicted : ndarray, shape (6 + m,), or None
        UFKNN: the network's ``prediction`` as [pose; tensions at the platform] (the
        ``p_*`` columns).
    """

    result: SolveResult
    covariance: object = None
    covariance_time: float = 0.0
    predicted: object = None

    def __getattr__(self, name):
        # Called only for a name that is not the record's own: the solve result's fields.
        if name == 'result':
            raise AttributeError(name)
        return getattr(self.result, name)


def run_path(estimator, rows, init_from_truth=False, warn=None, cold=False,
             covariance=None):
    """Solve every row in order; return one :class:`BenchResult` per row.

    Parameters
    ----------
    estimator : Estimator
    rows : list of PathRow
    init_from_truth : bool
        Seed the warm start from the first row's ground truth.
    warn : callable, optional
        Called with a message for each row that is not solved.
    cold : bool
        Forget the warm start before every row: each row is a cold start.
    covariance : ndarray, shape (m + 6, m + 6), optional
        The measurement's: each converged result gets its ``covariance``, and
        ``covariance_time`` (s) the time that took.
    """
    results = []
    m = estimator.robot.m
    for number, row in enumerate(rows, start=1):
        if cold:
            estimator.reset()
        if init_from_truth and number == 1 and row.truth is not None \
                and np.all(np.isfinite(row.truth)):
            estimator.seed(row.truth)
        if row.error:
            result = SolveResult.failed(m, row.error)
        else:
            result = estimator.solve(row.lengths, row.wrench, readings=row.readings)
        record = BenchResult(result)
        if result.prediction is not None and not row.error:
            x = np.concatenate([row.lengths, row.wrench])
            record.predicted = np.concatenate([
                result.prediction[:6],
                estimator.problem.tensions(result.prediction, x)[0]])
        if result.fusion is not None and result.converged:
            record.covariance = result.fusion.covariance     # paid in the solve
        elif covariance is not None and result.converged:
            start = time.perf_counter()
            record.covariance = solution_covariance(
                estimator.problem, result, np.concatenate([row.lengths, row.wrench]),
                covariance)
            record.covariance_time = time.perf_counter() - start
        if not result.converged and warn is not None:
            warn(f'row {number}: not solved: {result.message}')
        results.append(record)
    return results


def model_rows(robot, rows, gravity=False, includes_weight=True):
    """The rows as the model takes them: actuated lengths from the encoder readings
    (:func:`cdpr_fk_ros.kinematics.actuated_from_readings`, ``robot.length_offsets``) and the
    wrench input of :func:`wrench_rows`."""
    return [row if row.error else dataclasses.replace(
        row, lengths=actuated_from_readings(robot, row.lengths))
        for row in wrench_rows(robot, rows, gravity, includes_weight)]


def wrench_rows(robot, rows, gravity=False, includes_weight=True):
    """The rows with the model's wrench input (:func:`cdpr_fk_ros.kinematics.wrench_input`):
    gravity's alone with ``gravity`` (the columns ignored), else the columns as they are
    (``includes_weight``) or plus the weight's force.

    Raises
    ------
    ValueError
        For columns that include the weight at P on a robot whose centre of mass is not.
    """
    if gravity:
        return [dataclasses.replace(row, wrench=robot.gravity_wrench()) for row in rows]
    check_weight_convention(robot, includes_weight)
    if includes_weight:
        return rows
    return [row if row.error else dataclasses.replace(
        row, wrench=wrench_input(robot, row.wrench, False)) for row in rows]


def swivel_errors(robot, rows, results):
    """Per converged row with a ground-truth pose, the largest |swivel angle - the truth
    pose's| (rad, wrapped), ndarray; empty for a robot without pulleys."""
    if not robot.has_pulleys:
        return np.zeros(0)
    out = []
    for row, result in zip(rows, results):
        if result.converged and row.truth is not None and result.swivel_angles is not None:
            truth = swivel_angles(robot, attachment_positions(robot, row.truth[:6]))
            out.append(np.abs(np.angle(np.exp(1j * (result.swivel_angles - truth)))).max())
    return np.array(out)


def truth_errors(rows, results):
    """Absolute errors against ground truth, ndarray shape (rows, 4), the largest of each:
    position (m), orientation (rad), platform-end and exit-end tension (N)."""
    errors = []
    for row, result in zip(rows, results):
        if row.truth is None:
            errors.append([np.nan] * 4)
            continue
        error = np.abs(result.y - row.truth)
        exit_error = np.abs(result.exit_tensions - row.exit_truth).max()
        errors.append([error[:3].max(), error[3:6].max(), error[6:].max(), exit_error])
    return np.array(errors).reshape(-1, 4)


def z_scores(rows, results):
    """z = (estimate - truth) / sd per value, ndarray shape (rows, 6 + m), over the
    converged rows with ground truth, slack cables included: a value exact and claimed
    exact (sd 0) has z = 0, a wrong one claimed exact z = inf."""
    pairs = [(r, row) for r, row in zip(results, rows)
             if r.converged and r.covariance is not None and row.truth is not None]
    if not pairs:
        return np.zeros((0, 0))
    error = np.array([r.y - row.truth for r, row in pairs])
    sd = np.array([standard_deviations(r.covariance) for r, _ in pairs])
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(error == 0.0, 0.0, error / sd)


def _parser():
    """The command line's options (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.bench',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file')
    parser.add_argument('--path', required=True, help='input CSV (lengths and wrench)')
    parser.add_argument('--method', choices=METHODS, default='ufknn')
    parser.add_argument('--out', required=True, help='output CSV')
    parser.add_argument('--init-from-truth', action='store_true',
                        help='seed the first row from its ground-truth columns')
    parser.add_argument('--wrench-known', action='store_true',
                        help='the wrench is gravity alone, exact: no wrench noise')
    parser.add_argument('--gravity', action='store_true',
                        help='no external wrench beyond the weight, which acts at '
                             'robot.center_of_mass: the wrench columns are ignored and the '
                             'weight is exact (as --wrench-known)')
    parser.add_argument('--wrench-excludes-weight', action='store_true',
                        help='the wrench columns are the external wrench other than the '
                             "platform's weight (needed with a centre of mass away from P "
                             'unless --gravity); default: they include the weight at P')
    parser.add_argument('--cold', action='store_true',
                        help='solve every row from a cold start (no warm start)')
    parser.add_argument('--weights-in', help='ufknn: load learned weights (.npz) first')
    parser.add_argument('--weights-out', help='ufknn: save learned weights (.npz) at the end')
    return parser


def _print_truth(robot, rows, results):
    """Print the errors against the ground truth: the largest, the rows converged to it,
    the swivel angles' and the z-scores (nothing for rows without truth)."""
    errors = truth_errors(rows, results)
    if not (len(errors) and np.isfinite(errors).any()):
        return
    worst = np.nanmax(errors, axis=0)
    print(f'max error vs ground truth: position {worst[0]:.3g} m, '
          f'orientation {worst[1]:.3g} rad, tension {worst[2]:.3g} N, '
          f'exit-end tension {worst[3]:.3g} N')
    exact = sum(bool(r.converged and e[0] <= 1e-6 and e[1] <= 1e-6 and e[2] <= 1e-4
                     and e[3] <= 1e-4) for r, e in zip(results, errors))
    wrong = sum(bool(r.converged and e[0] > 1e-3) for r, e in zip(results, errors))
    print(f'rows converged to the truth (1e-6 m, 1e-6 rad, 1e-4 N at both ends): '
          f'{exact}/{len(rows)}; '
          f'converged but more than 1 mm off: {wrong}')
    swivel = swivel_errors(robot, rows, results)
    if len(swivel):
        print(f'swivel angles vs the truth pose\'s: largest error {swivel.max():.3g} rad '
              f'over {len(swivel)} converged rows')
    z = z_scores(rows, results)
    if len(z):
        names = list(POSE_COLUMNS) + tension_columns(robot.m)
        rms = np.sqrt(np.mean(z ** 2, axis=0))
        print(f'z-score RMS, (estimate - truth) / sd over {len(z)} rows: ' + ', '.join(
            f'{name} {value:.3f}' for name, value in zip(names, rms)))
        print('z-score largest |z|: ' + ', '.join(
            f'{name} {value:.3g}' for name, value in zip(names, np.abs(z).max(axis=0))))


def _print_fusion(results):
    """Print the fused rows' consistency test: chi2 per dof, the alarms and their suspects
    (nothing without sensor rows)."""
    fused = [r.fusion for r in results if r.converged and r.fusion is not None]
    if not fused:
        return
    tested = [f for f in fused if f.dof > 0]
    alarms = [f for f in tested if f.alarm]
    named = {}
    for f in alarms:
        named[f.suspect] = named.get(f.suspect, 0) + 1
    print(f'fused rows: {len(fused)}; with a chi2 test: {len(tested)} (dof '
          f'{min(f.dof for f in tested) if tested else 0}-'
          f'{max(f.dof for f in tested) if tested else 0}), mean chi2 / dof '
          f'{np.mean([f.chi2 / f.dof for f in tested]) if tested else math.nan:.3f}; '
          f'alarms (p < {ALARM_P:g}): {len(alarms)}' + (
              '; suspects: ' + ', '.join(f'{name} x{count}' for name, count in sorted(
                  named.items(), key=lambda item: -item[1])[:5]) if named else ''))


def _print_summary(method, robot, estimator, rows, results):
    """Print the run's summary to stdout: converged rows and solve times, the errors
    against the truth, the fused rows', the branch watch's cost, solve plus covariance."""
    times = np.array([r.solve_time for r in results if r.converged])
    converged = sum(r.converged for r in results)
    median, p95 = (np.percentile(times, [50, 95]) * 1e3 if len(times)
                   else (float('nan'),) * 2)
    print(f'{method}: {converged}/{len(results)} rows converged; '
          f'solve time median {median:.3f} ms, p95 {p95:.3f} ms, total {times.sum():.3f} s')
    _print_truth(robot, rows, results)
    _print_fusion(results)
    watch = estimator.watch
    if watch is not None and watch.solve_time > 0.0:
        above = sum(bool(r.branch_excess > 0.0) for r in results)
        print(f'branch watch: {watch.watches} watches; time {watch.watch_time:.3f} s, '
              f'(warm solves + watch) / warm solves = '
              f'{1.0 + watch.watch_time / watch.solve_time:.4f}; rows whose branch was above '
              f'another equilibrium: {above}')
    both = np.array([r.solve_time + r.covariance_time for r in results if r.converged])
    if len(both):
        print(f'solve + covariance: median {np.median(both) * 1e3:.3f} ms, p99 '
              f'{np.percentile(both, 99) * 1e3:.3f} ms; solve alone: median {median:.3f} ms, '
              f'p99 {np.percentile(times, 99) * 1e3:.3f} ms')


def main(argv=None):
    """Command line; see the module docstring."""
    args = _parser().parse_args(argv)

    def fail(message):
        print(f'error: {message}', file=sys.stderr)
        return 2

    try:
        robot, params = load_robot_file(args.params)
        noise = noise_from_parameters(params, robot)
        estimator = make_estimator(args.method, robot, params)
        rows = read_path_csv(args.path, robot.m)
        rows = model_rows(robot, rows, args.gravity, not args.wrench_excludes_weight)
        measurement_covariance = noise.covariance(args.wrench_known or args.gravity)
        if any(row.readings is not None for row in rows):
            estimator.set_fusion(sensor_model(params, robot), measurement_covariance)
    except (RobotDescriptionError, CsvFormatError, ValueError) as error:
        return fail(error)
    if (args.weights_in or args.weights_out) and not hasattr(estimator, 'save'):
        return fail(f'--weights-in/--weights-out need a ufknn method, not {args.method}')
    if args.weights_in:
        try:
            estimator.load(args.weights_in)
        except (OSError, KeyError, ValueError) as error:
            return fail(f'cannot load weights {args.weights_in}: {error}')

    results = run_path(estimator, rows, args.init_from_truth,
                       warn=lambda message: print(f'warning: {message}', file=sys.stderr),
                       cold=args.cold, covariance=measurement_covariance)
    write_results_csv(args.out, robot.m, results)
    if args.weights_out and estimator.trained:
        estimator.save(args.weights_out)
    _print_summary(args.method, robot, estimator, rows, results)
    return 0


if __name__ == '__main__':
    sys.exit(main())
