"""The bench CSV formats: paths in, solutions out.

Input (header row, comma separated; extra columns are ignored):

* ``l_1..l_m``: encoder readings of the actuated cable lengths, m, in ``robot.cable_names``
  order (the actuated length is the reading plus ``robot.length_offsets``, 0 by default);
* ``fx,fy,fz,tx,ty,tz``: external wrench on the platform at P, base frame, N and N m;
* optional ground truth ``x,y,z,roll,pitch,yaw,t_1..t_m`` (m, rad, N; tensions at the
  platform), and ``te_1..te_m`` (N, tensions at the exit points; the same as ``t_i`` for
  straight cables, taken as such when absent).

Output, one row per input row, in order:
``x,y,z,roll,pitch,yaw,t_1..t_m,te_1..te_m,solve_time_s,iterations,loss,converged,slack,
stability_margin,solutions,solutions_complete,energy_gap,branch_excess,sd_x,sd_y,sd_z,
sd_roll,sd_pitch,sd_yaw,sd_t_1..sd_t_m,p_x,p_y,p_z,p_roll,p_pitch,p_yaw,p_t_1..p_t_m,
swivel_1..swivel_m``:
``slack`` lists the slack cables' 1-based indices joined by ``;`` (empty if none),
``stability_margin`` is in N/m (NaN when not computed) and
``solutions`` counts the distinct stable, plausible equilibria found, ``solutions_complete``
is 1 when that count is complete (0: a lower bound), ``energy_gap`` is the energy between
the lowest two (J, NaN with fewer) and ``branch_excess`` how far the warm branch was above
the lowest equilibrium at the last branch watch (J, NaN before one; see
:class:`~cdpr_fk_ros.estimator.SolveResult`); ``sd_*`` are one standard deviation of each
value, in its unit, from the declared noise (:mod:`cdpr_fk_ros.uncertainty`), NaN for a
row not solved; ``p_*`` are what the UFKNN network itself output for the row before any
update there (NaN for lm); ``swivel_1..swivel_m`` are the swivel pulleys' angles, rad
(:func:`cdpr_fk_ros.pulley.swivel_angles`; NaN without pulleys or for a row not solved).
"""

import csv
from dataclasses import dataclass
import math

import numpy as np

from .kinematics import readings_from_actuated

WRENCH_COLUMNS = ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')
POSE_COLUMNS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')


class CsvFormatError(ValueError):
    """A file that cannot be read as a path: unreadable, or a required column missing."""


def length_columns(m):
    """``l_1..l_m``."""
    return [f'l_{i + 1}' for i in range(m)]


def tension_columns(m):
    """``t_1..t_m``."""
    return [f't_{i + 1}' for i in range(m)]


def exit_tension_columns(m):
    """``te_1..te_m``."""
    return [f'te_{i + 1}' for i in range(m)]


def output_columns(m):
    """Columns of the bench output."""
    return list(POSE_COLUMNS) + tension_columns(m) + exit_tension_columns(m) + [
        'solve_time_s', 'iterations', 'loss', 'converged', 'slack', 'stability_margin',
        'solutions', 'solutions_complete', 'energy_gap', 'branch_excess'] + [
        f'sd_{name}' for name in list(POSE_COLUMNS) + tension_columns(m)] + [
        f'p_{name}' for name in list(POSE_COLUMNS) + tension_columns(m)] + swivel_columns(m)


def swivel_columns(m):
    """``swivel_1..swivel_m``."""
    return [f'swivel_{i + 1}' for i in range(m)]


@dataclass
class PathRow:
    """One input row.

    Attributes
    ----------
    lengths : ndarray, shape (m,)
    wrench : ndarray, shape (6,)
    truth : ndarray, shape (6 + m,) or None
        [pose; tensions] when the file has every ground-truth column.
    exit_truth : ndarray, shape (m,) or None
        Exit-end tensions (``te_i``, or ``t_i`` when the file has none) with ``truth``.
    error : str
        Empty for a readable row; otherwise why the row cannot be used.
    """

    lengths: np.ndarray
    wrench: np.ndarray
    truth: object = None
    error: str = ''
    exit_truth: object = None


def _number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_path_csv(filename, m):
    """Read a path file.

    Parameters
    ----------
    filename : str or path-like
    m : int
        Number of cables.

    Returns
    -------
    list of PathRow
        A row with the wrong number of fields or a field that is not a number has ``error``
        set; it is still returned, so that output rows stay aligned with input rows.

    Raises
    ------
    CsvFormatError
        Unreadable file, no header, or a required column missing.
    """
    try:
        with open(filename, newline='', encoding='utf-8') as stream:
            rows = list(csv.reader(stream))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise CsvFormatError(f'cannot read {filename}: {error}') from None
    if not rows:
        raise CsvFormatError(f'{filename} is empty: expected a header row')
    header = [name.strip() for name in rows[0]]
    required = length_columns(m) + list(WRENCH_COLUMNS)
    missing = [name for name in required if name not in header]
    if missing:
        raise CsvFormatError(
            f'{filename} lacks required column(s) {", ".join(missing)} '
            f'(a robot with m = {m} cables needs {", ".join(required)})')
    index = {name: i for i, name in enumerate(header)}
    truth_names = list(POSE_COLUMNS) + tension_columns(m)
    has_truth = all(name in index for name in truth_names)
    exit_names = exit_tension_columns(m)
    if not all(name in index for name in exit_names):
        exit_names = tension_columns(m)
    parsed = []
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            parsed.append(PathRow(np.full(m, np.nan), np.full(6, np.nan), None,
                                  f'line {number}: {len(row)} fields, header has '
                                  f'{len(header)}'))
            continue
        values = {name: _number(row[i]) for name, i in index.items()}
        lengths = np.array([values[name] for name in length_columns(m)])
        wrench = np.array([values[name] for name in WRENCH_COLUMNS])
        truth = np.array([values[name] for name in truth_names]) if has_truth else None
        exit_truth = np.array([values[name] for name in exit_names]) if has_truth else None
        bad = [name for name in required if not math.isfinite(values[name])]
        error = f'line {number}: not a finite number in {", ".join(bad)}' if bad else ''
        parsed.append(PathRow(lengths, wrench, truth, error, exit_truth))
    return parsed


def write_path_csv(filename, robot, path):
    """Write a :class:`~cdpr_fk_ros.path.GroundTruthPath` in the input format, with truth.

    The ``l_i`` columns are what the encoders read: the path's actuated lengths less
    ``robot.length_offsets`` (:func:`cdpr_fk_ros.kinematics.readings_from_actuated`).
    """
    m = robot.m
    header = (length_columns(m) + list(WRENCH_COLUMNS) + list(POSE_COLUMNS)
              + tension_columns(m) + exit_tension_columns(m))
    table = np.hstack([readings_from_actuated(robot, path.lengths), path.wrenches, path.poses,
                       path.tensions, path.exit_tensions])
    with open(filename, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows([[repr(float(v)) for v in row] for row in table])


def write_results_csv(filename, m, results):
    """Write solve results (:class:`~cdpr_fk_ros.estimator.SolveResult`) in the output format."""
    with open(filename, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(output_columns(m))
        for result in results:
            writer.writerow([repr(float(v)) for v in result.y] + [
                repr(float(v)) for v in result.exit_tensions] + [
                repr(float(result.solve_time)), int(result.iterations),
                repr(float(result.loss)), int(bool(result.converged)),
                ';'.join(str(i + 1) for i in result.slack),
                repr(float(result.stability_margin)), int(result.solutions),
                int(result.solutions_complete), repr(float(result.energy_gap)),
                repr(float(result.branch_excess))] + [
                repr(float(v)) for v in (np.full(6 + m, np.nan) if result.covariance is None
                                         else np.sqrt(np.diag(result.covariance)))] + [
                repr(float(v)) for v in (np.full(6 + m, np.nan) if result.predicted is None
                                         else result.predicted)] + [
                repr(float(v)) for v in (np.full(m, np.nan) if result.swivel_angles is None
                                         else result.swivel_angles)])


def read_results_csv(filename):
    """Read a bench output file into a dict of column name -> ndarray.

    The ``slack`` column stays text (an ndarray of str); every other column is float.
    """
    with open(filename, newline='', encoding='utf-8') as stream:
        rows = list(csv.reader(stream))
    header = rows[0]
    columns = list(zip(*rows[1:])) if len(rows) > 1 else [()] * len(header)
    return {name: np.array(values, dtype=str if name == 'slack' else float)
            for name, values in zip(header, columns)}
