"""robot.length_offsets: encoder readings + offsets = actuated lengths, in one place."""

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from sensor_msgs.msg import JointState

from cdpr_fk_ros import bench
from cdpr_fk_ros.csvio import read_path_csv, read_results_csv, write_path_csv
from cdpr_fk_ros.kinematics import actuated_from_readings, readings_from_actuated
from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import (load_robot_file, read_parameters_file, robot_from_parameters,
                               RobotDescriptionError)
from cdpr_fk_ros.ros.conversions import JointStateReader, msg_to_pose, stamp_ns
from cdpr_fk_ros.ros.fk_node import FKNode
from cdpr_fk_ros.ros.winch_sim import WinchSim

from conftest import PAPER_YAML, random_robot_parameters, write_robot_yaml
from ros_helpers import overrides, ros_context, spin_until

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


def test_winch_sim_publishes_readings_and_fk_node_adds_the_offsets(domain_id, tmp_path):
    """winch_sim of a robot with offsets publishes actuated lengths less the offsets;
    fk_node with the same file answers the true poses; its JointState positions are the
    readings."""
    params = read_parameters_file(PAPER_YAML)
    params['robot.length_offsets'] = OFFSETS
    robot_file = write_robot_yaml(tmp_path / 'robot.yaml', params)
    robot, _ = load_robot_file(robot_file)
    waypoints = 10
    path = ground_truth_path(robot, spiral(waypoints=waypoints), default_tensions(robot))
    reader = JointStateReader(robot.cable_names)
    readings, poses = {}, {}
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(robot_file))
        sim = WinchSim(context=context, parameter_overrides=overrides(
            robot_file, spiral__waypoints=waypoints, rate=100.0, wait_for_subscribers=1))
        probe = Node('probe', context=context)
        probe.create_subscription(JointState, 'joint_states', lambda m: readings.__setitem__(
            stamp_ns(m.header.stamp), reader.lengths(m)), 10)
        probe.create_subscription(PoseStamped, 'pose', lambda m: poses.__setitem__(
            stamp_ns(m.header.stamp), msg_to_pose(m)), 10)
        for node in (fk, probe):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count() >= 2, timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(poses) >= waypoints and
                          len(readings) >= waypoints, timeout=60)
    stamps = sorted(poses)
    np.testing.assert_allclose([readings[s] for s in stamps], path.lengths - OFFSETS,
                               atol=1e-12)
    np.testing.assert_allclose([poses[s][:3] for s in stamps], path.poses[:, :3], atol=1e-6)
