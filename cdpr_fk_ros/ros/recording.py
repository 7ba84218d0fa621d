"""The estimator node's calibration log: bench input rows appended to a CSV file.

One row per logged measurement, in the columns of :func:`cdpr_fk_ros.columns.log_columns`:
the lengths as the encoders read them, the wrench the model used (the platform's weight
included, as the bench's ``fx..tz`` default), ``time`` (the JointState's stamp, s) and every
optional sensor paired with it, an empty cell where there was none. The file is opened
once, buffered, and written by the operating system when the buffer fills or on
:meth:`CalibrationLog.flush` (the node's timer, and at shutdown): a row costs its
formatting and a copy into the buffer, never a write or an fsync in the callback.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..columns import log_columns
from ..sensors import Readings
from ..typing_ import StrPath

#: Bytes buffered before the operating system is handed them.
BUFFER_SIZE = 1 << 16


def _cells(values: Iterable[float] | None, count: int) -> str:
    """``count`` CSV cells of ``values`` (None: all empty; NaN: that one empty)."""
    if values is None:
        return ',' * (count - 1)
    values = values.tolist() if hasattr(values, 'tolist') else [float(v) for v in values]
    # NaN is the one value unequal to itself.
    return ','.join([repr(v) if v == v else '' for v in values])


class CalibrationLog:
    """Appends bench input rows to ``path``.

    Parameters
    ----------
    path : str or path-like
        Created with its header; an existing file is appended to when its header is the
        same.
    m : int
        Number of cables.

    Raises
    ------
    ValueError
        Naming the file, when it exists with another header or cannot be opened.
    """

    def __init__(self, path: StrPath, m: int) -> None:
        self.path = str(path)
        self.m = m
        self.columns = log_columns(m)
        header = ','.join(self.columns)
        try:
            with open(self.path, 'a+', encoding='utf-8', newline='') as stream:
                stream.seek(0)
                first = stream.readline().rstrip('\r\n')
                if first and first != header:
                    raise ValueError(f'log_file {self.path} has another header: {first!r} '
                                     f'(expected {header!r}); choose another file')
                if not first:
                    stream.write(header + '\n')
            self._stream = open(self.path, 'a', encoding='utf-8', newline='',
                                buffering=BUFFER_SIZE)
        except OSError as error:
            raise ValueError(f'log_file {self.path}: cannot open: {error}') from None
        self.rows = 0

    def write(self, lengths: Iterable[float], wrench: Iterable[float], time: float,
              readings: Readings | None = None) -> None:
        """Append one row.

        Parameters
        ----------
        lengths : array_like, shape (m,)
            m, as received.
        wrench : array_like, shape (6,)
            N and N m.
        time : float
            s.
        readings : cdpr_fk_ros.sensors.Readings, optional
            The optional sensors paired with it.
        """
        m = self.m
        if readings is None:
            sensors = ',' * (10 + 2 * m - 1)
        else:
            sensors = ','.join((_cells(readings.imu_quaternion, 4),
                                _cells(readings.angular_velocity, 3),
                                _cells(readings.specific_force, 3),
                                _cells(readings.loads, m), _cells(readings.swivels, m)))
        self._stream.write(','.join((_cells(lengths, m), _cells(wrench, 6), repr(float(time)),
                                     sensors)) + '\n')
        self.rows += 1

    def flush(self) -> None:
        """Hand the buffered rows to the operating system (no fsync)."""
        if not self._stream.closed:
            self._stream.flush()

    def close(self) -> None:
        """Flush and close; later writes raise ValueError."""
        if not self._stream.closed:
            self._stream.close()
