"""The bench CSV formats: paths in, solutions out.

Input (header row, comma separated; extra columns are ignored):

* ``l_1..l_m``: encoder readings of the actuated cable lengths, m, in ``robot.cable_names``
  order (the actuated length is the reading plus ``robot.length_offsets``, 0 by default);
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

from __future__ import annotations

from collections.abc import Iterable
import csv
import math
from typing import Any, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .kinematics import readings_from_actuated
# The column names and the path-file reader are the core's (the nodes use them); imported
# from here too.
from .columns import (exit_tension_columns, FUSION_COLUMNS, IMU_FORCE_COLUMNS,  # noqa: F401
                      IMU_ORIENTATION_COLUMNS, IMU_RATE_COLUMNS, length_columns, load_columns,
                      log_columns, measured_swivel_columns, output_columns, POSE_COLUMNS,
                      SENSOR_KINDS, sensor_columns, swivel_columns, tension_columns,
                      TIME_COLUMN, WRENCH_COLUMNS)
from .pathfile import (CsvFormatError, PathRow, read_path_csv,  # noqa: F401
                       read_sensor_columns, SensorColumns)
from .typing_ import StrPath

if TYPE_CHECKING:
    from .robot import Robot
    from .trajectory import GroundTruthPath


def write_path_csv(filename: StrPath, robot: Robot, path: GroundTruthPath) -> None:
    """Write a :class:`~cdpr_fk_ros.trajectory.GroundTruthPath` in the input format, with truth,
    then ``time`` for a timed path and its sensor columns.

    The ``l_i`` columns are what the encoders read: the path's actuated lengths less
    ``robot.length_offsets`` (:func:`cdpr_fk_ros.kinematics.readings_from_actuated`).
    """
    m = robot.m
    header = (length_columns(m) + list(WRENCH_COLUMNS) + list(POSE_COLUMNS)
              + tension_columns(m) + exit_tension_columns(m))
    table = [readings_from_actuated(robot, path.lengths), path.wrenches, path.poses,
             path.tensions, path.exit_tensions]
    if path.motion is not None:
        header.append(TIME_COLUMN)
        table.append(path.motion.time[:, None])
    header += list(path.sensor_columns)
    table += [np.asarray(values, dtype=float)[:, None]
              for values in path.sensor_columns.values()]
    cells = np.hstack(table)
    with open(filename, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows([[repr(float(v)) for v in row] for row in cells])


def write_results_csv(filename: StrPath, m: int, results: Iterable[Any]) -> None:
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


def _fusion_cells(result: Any) -> list[Any]:
    """The fused solve's columns: NaN, 0, NaN, '' without sensor rows or an estimate."""
    fusion = result.fusion
    if fusion is None or not result.converged:
        return [repr(math.nan), 0, repr(math.nan), '']
    return [repr(float(fusion.chi2)), int(fusion.dof), repr(float(fusion.p)), fusion.suspect]


def read_results_csv(filename: StrPath) -> dict[str, npt.NDArray[Any]]:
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
