"""A real platform over DDS: swivel pulleys and a centre of mass, winch_sim -> fk_node."""

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from cdpr_fk_ros.csvio import write_path_csv
from cdpr_fk_ros.kinematics import attachment_positions
from cdpr_fk_ros.path import gravity_path, spiral
from cdpr_fk_ros.pulley import swivel_angles
from cdpr_fk_ros.robot import load_robot_file, read_parameters_file
from cdpr_fk_ros.ros.conversions import JointStateReader, stamp_ns
from cdpr_fk_ros.ros.fk_node import FKNode
from cdpr_fk_ros.ros.lm_node import LMNode
from cdpr_fk_ros.ros.winch_sim import WinchSim

from conftest import PAPER_YAML, ROOT, write_robot_yaml
from ros_helpers import overrides, ros_context, spin_until
from test_nodes import Probe, rclpy_node


def test_fk_node_answers_a_pulley_robots_gravity_path_exactly(domain_id, tmp_path):
    # The paper's robot over 20-45 mm swivel pulleys (vertical axes, one leaning), its
    # centre of mass 8 cm below P and off to the side.
    params = read_parameters_file(PAPER_YAML)
    params.update({'robot.pulley_radius': [0.02, 0.03, 0.045, 0.025],
                   'robot.pulley_axes': [0.0, 0.0, 1.0] * 3 + [0.1, 0.0, 0.99498744],
                   'robot.center_of_mass': [0.01, -0.005, -0.08]})
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    robot, _ = load_robot_file(robot_yaml)
    path = gravity_path(robot, spiral(waypoints=20))
    assert len(path) >= 15
    path.wrenches = path.wrenches - robot.gravity_wrench()     # external: none
    path_csv = tmp_path / 'path.csv'
    write_path_csv(path_csv, robot, path)
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(
            robot_yaml, wrench_source='gravity'))
        swivels = {}
        fk.on_solved = lambda stamp, lengths, wrench, result: swivels.__setitem__(
            stamp, result.swivel_angles)
        sim = WinchSim(context=context, parameter_overrides=overrides(
            robot_yaml, path_file=str(path_csv), rate=100.0, wait_for_subscribers=1,
            wrench_includes_weight=False))
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node, cable_names=robot.cable_names)
        published = {}
        reader = JointStateReader(robot.cable_names)
        probe_node.create_subscription(
            JointState, 'swivel_angles', lambda msg: published.__setitem__(
                stamp_ns(msg.header.stamp), reader.values(msg, msg.position)), 10)
        for node in (fk, probe_node):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          fk.cable_tensions_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(probe.poses) >= len(path) and
                          len(probe.tensions) >= len(path) and len(published) >= len(path),
                          timeout=60)
        assert fk.counts['answered'] == len(path)
    for k, stamp in enumerate(sorted(probe.poses)):
        _, pose = probe.poses[stamp]
        assert np.abs(pose - path.poses[k]).max() < 1e-6
        assert np.abs(probe.tensions[stamp] - path.tensions[k]).max() < 1e-4
        truth = swivel_angles(robot, attachment_positions(robot, path.poses[k]))
        assert np.abs(swivels[stamp] - truth).max() < 1e-6
        assert np.abs(published[stamp] - truth).max() < 1e-6


def test_winch_sim_refuses_a_wrench_with_the_weight_at_p_for_an_offset_mass(
        domain_id, tmp_path):
    params = read_parameters_file(PAPER_YAML)
    params['robot.center_of_mass'] = [0.0, 0.0, -0.1]
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    with ros_context(domain_id) as (context, _):
        with pytest.raises(ValueError, match='robot.center_of_mass is .* away from P'):
            WinchSim(context=context, parameter_overrides=overrides(robot_yaml))
        assert WinchSim(context=context, parameter_overrides=overrides(
            robot_yaml, wrench_includes_weight=False)).includes_weight is False


def com_yaml(tmp_path, center=(0.0, 0.0, -0.1)):
    params = read_parameters_file(PAPER_YAML)
    params['robot.center_of_mass'] = list(center)
    return write_robot_yaml(tmp_path / 'robot.yaml', params)


def test_fk_node_takes_the_external_wrench_of_a_platform_whose_weight_is_off_p(
        domain_id, tmp_path):
    robot_yaml = com_yaml(tmp_path, (0.01, 0.0, -0.12))
    robot, _ = load_robot_file(robot_yaml)
    with ros_context(domain_id) as (context, executor):
        with pytest.raises(ValueError, match='robot.center_of_mass is .* away from P'):
            FKNode(context=context, parameter_overrides=overrides(robot_yaml))
        fk = FKNode(context=context, parameter_overrides=overrides(
            robot_yaml, wrench_includes_weight=False))
        # A change of source that would read a wrench with the weight at P is refused.
        fk_gravity = LMNode(context=context, parameter_overrides=overrides(
            robot_yaml, wrench_source='gravity'))
        done = fk_gravity.set_parameters([Parameter('wrench_source', value='stamped')])
        assert not done[0].successful and 'robot.center_of_mass' in done[0].reason
        sim = WinchSim(context=context, parameter_overrides=overrides(
            robot_yaml, spiral__waypoints=12, rate=100.0, wait_for_subscribers=1,
            wrench_includes_weight=False))
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node)
        for node in (fk, probe_node):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(probe.poses) >= 12 and
                          len(probe.tensions) >= 12, timeout=60)
    # The spiral's truth balances its wrench and the weight at its centre of mass.
    for k, stamp in enumerate(sorted(probe.poses)):
        _, pose = probe.poses[stamp]
        assert np.abs(pose - sim.path.poses[k]).max() < 1e-6
        assert np.abs(probe.tensions[stamp] - sim.path.tensions[k]).max() < 1e-4


def test_a_payload_changes_the_platform_at_run_time_and_bad_values_are_refused(
        domain_id, tmp_path):
    robot_yaml = com_yaml(tmp_path)
    with ros_context(domain_id) as (context, _):
        fk = FKNode(context=context, parameter_overrides=overrides(
            robot_yaml, wrench_source='gravity'))
        done = fk.set_parameters([Parameter('robot.platform_mass', value=7.1),
                                  Parameter('robot.center_of_mass', value=[0.0, 0.02, -0.15])])
        assert all(result.successful for result in done)
        assert fk.estimator.robot.platform_mass == 7.1 == fk.robot.platform_mass
        assert fk.estimator.robot.center_of_mass.tolist() == [0.0, 0.02, -0.15]
        np.testing.assert_array_equal(fk.scheduler.gravity_wrench,
                                      [0, 0, -7.1 * fk.robot.gravity, 0, 0, 0])
        for name, value, message in (('robot.platform_mass', -1.0, 'must be finite and > 0'),
                                     ('robot.center_of_mass', [0.0, 0.1], 'must have 3')):
            done = fk.set_parameters([Parameter(name, value=value)])
            assert not done[0].successful and f'{name} {message}' in done[0].reason
        assert fk.robot.platform_mass == 7.1
        done = fk.set_parameters([Parameter('robot.exit_points', value=[0.0] * 12)])
        assert not done[0].successful                     # the rest stays read-only


def test_winch_sim_to_fk_node_over_pulleys_with_sagging_cables(domain_id, tmp_path):
    params = read_parameters_file(ROOT / 'config' / 'paper_robot_catenary.yaml')
    params.update({'robot.pulley_radius': [0.02, 0.035, 0.05, 0.03],
                   'robot.pulley_axes': [0.0, 0.0, 1.0] * 4})
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    robot, _ = load_robot_file(robot_yaml)
    assert robot.cable_model == 'catenary' and robot.has_pulleys
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(robot_yaml))
        sim = WinchSim(context=context, parameter_overrides=overrides(
            robot_yaml, spiral__waypoints=15, rate=100.0, wait_for_subscribers=1))
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node)
        for node in (fk, probe_node):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          fk.cable_exit_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(probe.poses) >= 15 and
                          len(probe.exit_tensions) >= 15, timeout=60)
    for k, stamp in enumerate(sorted(probe.poses)):
        _, pose = probe.poses[stamp]
        assert np.abs(pose - sim.path.poses[k]).max() < 1e-6
        assert np.abs(probe.tensions[stamp] - sim.path.tensions[k]).max() < 1e-4
        assert np.abs(probe.exit_tensions[stamp] - sim.path.exit_tensions[k]).max() < 1e-4
