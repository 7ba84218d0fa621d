"""robot.length_offsets: encoder readings + offsets = actuated lengths, in one place."""

import numpy as np
import pytest

from cdpr_fk_ros import bench
from cdpr_fk_ros.csvio import read_path_csv, read_results_csv, write_path_csv
from cdpr_fk_ros.kinematics import actuated_from_readings, readings_from_actuated
from cdpr_fk_ros.path import ground_truth_path, spiral
from cdpr_fk_ros.robot import robot_from_parameters, RobotDescriptionError

from conftest import random_robot_parameters, write_robot_yaml

OFFSETS = [0.012, -0.02, 0.005, 0.0]


def test_default_is_zero_and_validated():
    params, _ = random_robot_parameters(4, 3)
    assert np.array_equal(robot_from_parameters(params).length_offsets, np.zeros(4))
    robot = robot_from_parameters({**params, 'robot.length_offsets': OFFSETS})
    np.testing.assert_array_equal(robot.length_offsets, OFFSETS)
    readings = np.array([[1.0, 2.0, 3.0, 4.0]])
    np.testing.assert_allclose(readings_from_actuated(
        robot, actuated_from_readings(robot, readings)), readings)
    for bad, what in (([0.0] * 3, 'm = 4 values'), (0.01, 'list of m = 4'),
                      ([0.0, 0.0, float('nan'), 0.0], 'finite')):
        with pytest.raises(RobotDescriptionError, match=f'robot.length_offsets.*{what}'):
            robot_from_parameters({**params, 'robot.length_offsets': bad})


def test_path_writes_readings_and_bench_solves_them(tmp_path):
    """A path written for a robot with offsets carries readings (actuated - offset); the
    bench adds the offsets back and solves the true poses; without offsets, as before."""
    params, height = random_robot_parameters(4, 3)
    robot = robot_from_parameters({**params, 'robot.length_offsets': OFFSETS})
    path = ground_truth_path(robot, spiral((0.0, 0.0), 0.2, 0.4 * height, 0.5 * height,
                                           0.5, 5), np.full(4, robot.weight / 3))
    log = tmp_path / 'path.csv'
    write_path_csv(log, robot, path)
    rows = read_path_csv(log, 4)
    np.testing.assert_allclose([r.lengths for r in rows], path.lengths - OFFSETS, atol=1e-15)
    np.testing.assert_allclose([r.lengths for r in bench.model_rows(robot, rows)],
                               path.lengths, atol=1e-15)
    for with_offsets, expected in ((True, 1e-6), (False, None)):
        file_params = {**params, 'robot.length_offsets': OFFSETS} if with_offsets else params
        robot_file = write_robot_yaml(tmp_path / f'r{with_offsets}.yaml', file_params)
        out = tmp_path / f'out{with_offsets}.csv'
        assert bench.main(['--params', str(robot_file), '--path', str(log), '--method', 'lm',
                           '--out', str(out), '--init-from-truth']) == 0
        result = read_results_csv(out)
        error = np.abs(np.column_stack([result[c] for c in ('x', 'y', 'z')])
                       - path.poses[:, :3]).max()
        if expected:
            assert error < expected
        else:
            assert error > 1e-3          # the readings are not the actuated lengths
