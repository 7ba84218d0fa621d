"""The names of the CSV columns: the path files, the calibration log and the bench output.

The formats themselves are described in :mod:`cdpr_fk_ros.csvio`; the names are here, in
the core, because the nodes log and read them too (:mod:`cdpr_fk_ros.ros.recording`,
:mod:`cdpr_fk_ros.ros.winch_sim`, the parameter tables of :mod:`cdpr_fk_ros.ros.contract`).
"""

from collections.abc import Collection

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


def length_columns(m: int) -> list[str]:
    """``l_1..l_m``."""
    return [f'l_{i + 1}' for i in range(m)]


def tension_columns(m: int) -> list[str]:
    """``t_1..t_m``."""
    return [f't_{i + 1}' for i in range(m)]


def exit_tension_columns(m: int) -> list[str]:
    """``te_1..te_m``."""
    return [f'te_{i + 1}' for i in range(m)]


def load_columns(m: int) -> list[str]:
    """``load_1..load_m``."""
    return [f'load_{i + 1}' for i in range(m)]


def measured_swivel_columns(m: int) -> list[str]:
    """``meas_swivel_1..meas_swivel_m``."""
    return [f'meas_swivel_{i + 1}' for i in range(m)]


def sensor_columns(m: int, kinds: Collection[str] = SENSOR_KINDS) -> list[str]:
    """The columns of the sensors ``kinds`` (a subset of :data:`SENSOR_KINDS`), in order."""
    unknown = [kind for kind in kinds if kind not in SENSOR_KINDS]
    if unknown:
        raise ValueError(f'unknown sensor(s) {", ".join(unknown)}: choose among '
                         f'{", ".join(SENSOR_KINDS)}')
    columns = {'imu': list(IMU_ORIENTATION_COLUMNS + IMU_RATE_COLUMNS + IMU_FORCE_COLUMNS),
               'loads': load_columns(m), 'swivels': measured_swivel_columns(m)}
    return [name for kind in SENSOR_KINDS if kind in kinds for name in columns[kind]]


def log_columns(m: int) -> list[str]:
    """Columns of a calibration log: ``l_1..l_m, fx..tz, time``, then :func:`sensor_columns`."""
    return length_columns(m) + list(WRENCH_COLUMNS) + [TIME_COLUMN] + sensor_columns(m)


def output_columns(m: int) -> list[str]:
    """Columns of the bench output."""
    return list(POSE_COLUMNS) + tension_columns(m) + exit_tension_columns(m) + [
        'solve_time_s', 'iterations', 'loss', 'converged', 'slack', 'stability_margin',
        'solutions', 'solutions_complete', 'energy_gap', 'branch_excess'] + [
        f'sd_{name}' for name in list(POSE_COLUMNS) + tension_columns(m)] + [
        f'p_{name}' for name in list(POSE_COLUMNS) + tension_columns(m)] + swivel_columns(m) + \
        list(FUSION_COLUMNS)


def swivel_columns(m: int) -> list[str]:
    """``swivel_1..swivel_m``."""
    return [f'swivel_{i + 1}' for i in range(m)]
