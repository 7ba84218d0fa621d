"""Reading a path file (the input format of :mod:`cdpr_fk_ros.csvio`): rows and sensors.

In the core because the simulator node plays path files (:mod:`cdpr_fk_ros.ros.winch_sim`)
as the bench and the trainer read them.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import math

import numpy as np

from .columns import (exit_tension_columns, IMU_FORCE_COLUMNS, IMU_ORIENTATION_COLUMNS,
                      IMU_RATE_COLUMNS, length_columns, load_columns, measured_swivel_columns,
                      POSE_COLUMNS, sensor_columns, tension_columns, TIME_COLUMN,
                      WRENCH_COLUMNS)
from .sensors import Readings
from .typing_ import FloatArray, StrPath


class CsvFormatError(ValueError):
    """A file that cannot be read as a path: unreadable, or a required column missing."""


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

    lengths: FloatArray
    wrench: FloatArray
    truth: FloatArray | None = None
    error: str = ''
    exit_truth: FloatArray | None = None
    readings: Readings | None = None


def _number(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_path_csv(filename: StrPath, m: int) -> list[PathRow]:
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
    rows = read_rows(filename)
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
    parsed: list[PathRow] = []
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

    time: FloatArray | None = None
    imu_quaternion: FloatArray | None = None
    angular_velocity: FloatArray | None = None
    specific_force: FloatArray | None = None
    loads: FloatArray | None = None
    swivels: FloatArray | None = None

    def readings(self, i: int) -> Readings:
        """Row i as :class:`~cdpr_fk_ros.sensors.Readings` (a group all empty in the row, or an
        orientation with NaN: None)."""
        def row(values: FloatArray | None) -> FloatArray | None:
            # A group whose cells are all empty in this row: no reading.
            return None if values is None or not np.isfinite(values[i]).any() else values[i]
        quaternion = row(self.imu_quaternion)
        if quaternion is not None and not np.isfinite(quaternion).all():
            quaternion = None
        return Readings(imu_quaternion=quaternion, specific_force=row(self.specific_force),
                        angular_velocity=row(self.angular_velocity), loads=row(self.loads),
                        swivels=row(self.swivels))


def read_sensor_columns(filename: StrPath, m: int) -> SensorColumns:
    """Read a path file's ``time`` and sensor columns (see :mod:`cdpr_fk_ros.csvio`).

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
    out: dict[str, FloatArray] = {}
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


def read_rows(filename: StrPath) -> list[list[str]]:
    """Every row of a CSV file, the header first (empty rows kept, for line numbers), or
    CsvFormatError."""
    try:
        with open(filename, newline='', encoding='utf-8') as stream:
            rows = list(csv.reader(stream))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise CsvFormatError(f'cannot read {filename}: {error}') from None
    if not rows:
        raise CsvFormatError(f'{filename} is empty: expected a header row')
    return rows


def _read_table(filename: StrPath) -> tuple[list[str], list[list[str]]]:
    """(header, non-empty rows) of a CSV file, or CsvFormatError."""
    rows = read_rows(filename)
    return [name.strip() for name in rows[0]], [row for row in rows[1:] if row]
