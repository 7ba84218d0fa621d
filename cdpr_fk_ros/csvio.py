"""The bench CSV formats: paths in, solutions out.

Input (header row, comma separated; extra columns are ignored):

* ``l_1..l_m``: actuated cable lengths, m, in ``robot.cable_names`` order;
* ``fx,fy,fz,tx,ty,tz``: external wrench on the platform at P, base frame, N and N m;
* optional ground truth ``x,y,z,roll,pitch,yaw,t_1..t_m`` (m, rad, N; tensions at the
  platform), and ``te_1..te_m`` (N, tensions at the exit points; the same as ``t_i`` for
  straight cables, taken as such when absent);
* optional ``time`` (s, a timed path: ``path --moving``);
* optional simulated or logged sensors (:func:`sensor_columns`, read by
  :func:`read_sensor_columns`), each group whole or absent:

  - ``imu_qx,imu_qy,imu_qz,imu_qw``: the IMU's orientation, the IMU frame in the IMU's world
    frame (W^T R M of :mod:`cdpr_fk_ros.sensors`), as ``sensor_msgs/Imu`` writes it;
  - ``imu_wx,imu_wy,imu_wz``: its angular rate (gyro), rad/s, IMU frame;
  - ``imu_ax,imu_ay,imu_az``: its specific force a - g_vec, m/s^2, IMU frame (+9.81 up at
    rest);
  - ``load_1..load_m``: load cells, N, at the exit end (or the platform end with
    ``loads.end: platform``);
  - ``meas_swivel_1..meas_swivel_m``: swivel encoders, rad (robots with swivel pulleys).

A calibration log (fk_node's ``log_file``) is input rows in the columns of
:func:`log_columns`: the lengths as the encoders read them, the wrench used, ``time`` (the
JointState's stamp, s) and the sensors.

Output, one row per input row, in order:
``x,y,z,roll,pitch,yaw,t_1..t_m,te_1..te_m,solve_time_s,iterations,loss,converged,slack,
stability_margin,solutions,solutions_complete,energy_gap,branch_excess,sd_x,sd_y,sd_z,
sd_roll,sd_pitch,sd_yaw,sd_t_1..sd_t_m,p_x,p_y,p_z,p_roll,p_pitch,p_yaw,p_t_1..p_t_m,
swivel_1..swivel_m,chi2,chi2_dof,chi2_p,suspect``:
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
(:func:`cdpr_fk_ros.pulley.swivel_angles`; NaN without pulleys or for a row not solved);
``chi2``, ``chi2_dof`` and ``chi2_p`` are the fused solve's consistency test and
``suspect`` the measurement(s) an alarm is ascribed to, by these input column names
(:mod:`cdpr_fk_ros.fusion`; NaN, 0 and empty without sensor rows: a square problem has no
chi^2).
"""

import csv
from dataclasses import dataclass
import math

import numpy as np

from .sensors import Readings

WRENCH_COLUMNS = ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')
POSE_COLUMNS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')
TIME_COLUMN = 'time'
#: The IMU's columns: orientation (x, y, z, w), angular rate (rad/s), specific force (m/s^2).
IMU_ORIENTATION_COLUMNS = ('imu_qx', 'imu_qy', 'imu_qz', 'imu_qw')
IMU_RATE_COLUMNS = ('imu_wx', 'imu_wy', 'imu_wz')
IMU_FORCE_COLUMNS = ('imu_ax', 'imu_ay', 'imu_az')
#: The sensors a path can carry, as ``path --sensors`` names them.
SENSOR_KINDS = ('imu', 'loads', 'swivels')
FUSION_COLUMNS = ('chi2', 'chi2_dof', 'chi2_p', 'suspect')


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


def load_columns(m):
    """``load_1..load_m``."""
    return [f'load_{i + 1}' for i in range(m)]


def measured_swivel_columns(m):
    """``meas_swivel_1..meas_swivel_m``."""
    return [f'meas_swivel_{i + 1}' for i in range(m)]


def sensor_columns(m, kinds=SENSOR_KINDS):
    """The columns of the sensors ``kinds`` (a subset of :data:`SENSOR_KINDS`), in order."""
    unknown = [kind for kind in kinds if kind not in SENSOR_KINDS]
    if unknown:
        raise ValueError(f'unknown sensor(s) {", ".join(unknown)}: choose among '
                         f'{", ".join(SENSOR_KINDS)}')
    columns = {'imu': list(IMU_ORIENTATION_COLUMNS + IMU_RATE_COLUMNS + IMU_FORCE_COLUMNS),
               'loads': load_columns(m), 'swivels': measured_swivel_columns(m)}
    return [name for kind in SENSOR_KINDS if kind in kinds for name in columns[kind]]


def log_columns(m):
    """Columns of a calibration log: ``l_1..l_m, fx..tz, time``, then :func:`sensor_columns`."""
    return length_columns(m) + list(WRENCH_COLUMNS) + [TIME_COLUMN] + sensor_columns(m)


def output_columns(m):
    """Columns of the bench output."""
    return list(POSE_COLUMNS) + tension_columns(m) + exit_tension_columns(m) + [
        'solve_time_s', 'iterations', 'loss', 'converged', 'slack', 'stability_margin',
        'solutions', 'solutions_complete', 'energy_gap', 'branch_excess'] + [
        f'sd_{name}' for name in list(POSE_COLUMNS) + tension_columns(m)] + [
        f'p_{name}' for name in list(POSE_COLUMNS) + tension_columns(m)] + swivel_columns(m) + \
        list(FUSION_COLUMNS)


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
    readings : Readings, or None
        The row's optional sensors (:mod:`cdpr_fk_ros.sensors`); None: none.
    """

    lengths: np.ndarray
    wrench: np.ndarray
    truth: object = None
    error: str = ''
    exit_truth: object = None
    readings: object = None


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
    sensors = read_sensor_columns(filename, m) if any(
        name in index for name in sensor_columns(m)) else None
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
        readings = sensors.readings(len(parsed)) if sensors is not None else None
        lengths = np.array([values[name] for name in length_columns(m)])
        wrench = np.array([values[name] for name in WRENCH_COLUMNS])
        truth = np.array([values[name] for name in truth_names]) if has_truth else None
        exit_truth = np.array([values[name] for name in exit_names]) if has_truth else None
        bad = [name for name in required if not math.isfinite(values[name])]
        error = f'line {number}: not a finite number in {", ".join(bad)}' if bad else ''
        parsed.append(PathRow(lengths, wrench, truth, error, exit_truth, readings))
    return parsed


@dataclass
class SensorColumns:
    """A path file's optional columns (:func:`read_sensor_columns`), one row per line;
    each None when its columns are absent, NaN where a field is not a number.

    Attributes
    ----------
    time : ndarray, shape (n,), or None
        s.
    imu_quaternion : ndarray, shape (n, 4), or None
        x, y, z, w.
    angular_velocity, specific_force : ndarray, shape (n, 3), or None
        rad/s and m/s^2, IMU frame.
    loads, swivels : ndarray, shape (n, m), or None
        N and rad.
    """

    time: object = None
    imu_quaternion: object = None
    angular_velocity: object = None
    specific_force: object = None
    loads: object = None
    swivels: object = None

    def readings(self, i):
        """Row i as :class:`~cdpr_fk_ros.sensors.Readings` (a group all empty in the row, or an
        orientation with NaN: None)."""
        def row(values):
            # A group whose cells are all empty in this row: no reading.
            return None if values is None or not np.isfinite(values[i]).any() else values[i]
        quaternion = row(self.imu_quaternion)
        if quaternion is not None and not np.isfinite(quaternion).all():
            quaternion = None
        return Readings(imu_quaternion=quaternion, specific_force=row(self.specific_force),
                        angular_velocity=row(self.angular_velocity), loads=row(self.loads),
                        swivels=row(self.swivels))


def read_sensor_columns(filename, m):
    """Read a path file's ``time`` and sensor columns (see the module docstring).

    Rows as :func:`read_path_csv` returns them (a row with the wrong number of fields is
    all NaN).

    Returns
    -------
    SensorColumns

    Raises
    ------
    CsvFormatError
        Unreadable file, or a group of columns in part (``imu_qx`` without ``imu_qw``).
    """
    header, rows = _read_table(filename)
    index = {name: i for i, name in enumerate(header)}
    groups = {'time': [TIME_COLUMN], 'imu_quaternion': list(IMU_ORIENTATION_COLUMNS),
              'angular_velocity': list(IMU_RATE_COLUMNS),
              'specific_force': list(IMU_FORCE_COLUMNS), 'loads': load_columns(m),
              'swivels': measured_swivel_columns(m)}
    out = {}
    for field_name, names in groups.items():
        present = [name for name in names if name in index]
        if not present:
            continue
        if len(present) != len(names):
            missing = [name for name in names if name not in index]
            raise CsvFormatError(f'{filename} has {", ".join(present)} but lacks '
                                 f'{", ".join(missing)}')
        table = np.array([[_number(row[index[name]]) if len(row) == len(header) else math.nan
                           for name in names] for row in rows]).reshape(len(rows), len(names))
        out[field_name] = table[:, 0] if field_name == 'time' else table
    return SensorColumns(**out)


def _read_table(filename):
    """(header, non-empty rows) of a CSV file, or CsvFormatError."""
    try:
        with open(filename, newline='', encoding='utf-8') as stream:
            rows = list(csv.reader(stream))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise CsvFormatError(f'cannot read {filename}: {error}') from None
    if not rows:
        raise CsvFormatError(f'{filename} is empty: expected a header row')
    return [name.strip() for name in rows[0]], [row for row in rows[1:] if row]


def write_path_csv(filename, robot, path):
    """Write a :class:`~cdpr_fk_ros.path.GroundTruthPath` in the input format, with truth,
    then ``time`` for a timed path and its sensor columns."""
    m = robot.m
    header = (length_columns(m) + list(WRENCH_COLUMNS) + list(POSE_COLUMNS)
              + tension_columns(m) + exit_tension_columns(m))
    table = [path.lengths, path.wrenches, path.poses, path.tensions, path.exit_tensions]
    if path.motion is not None:
        header.append(TIME_COLUMN)
        table.append(path.motion.time[:, None])
    header += list(path.sensor_columns)
    table += [np.asarray(values, dtype=float)[:, None]
              for values in path.sensor_columns.values()]
    table = np.hstack(table)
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
                                         else result.swivel_angles)] + _fusion_cells(result))


def _fusion_cells(result):
    fusion = result.fusion
    if fusion is None:
        return [repr(math.nan), 0, repr(math.nan), '']
    return [repr(float(fusion.chi2)), int(fusion.dof), repr(float(fusion.p)), fusion.suspect]


def read_results_csv(filename):
    """Read a bench output file into a dict of column name -> ndarray.

    The ``slack`` and ``suspect`` columns stay text (ndarrays of str); every other column
    is float.
    """
    with open(filename, newline='', encoding='utf-8') as stream:
        rows = list(csv.reader(stream))
    header = rows[0]
    columns = list(zip(*rows[1:])) if len(rows) > 1 else [()] * len(header)
    return {name: np.array(values, dtype=str if name in ('slack', 'suspect') else float)
            for name, values in zip(header, columns)}
