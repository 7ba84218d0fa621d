"""Simulated sensors and the moving platform: path's sensor columns, their noise, the
quasi-dynamic equilibria, and winch_sim publishing them."""

import dataclasses

import numpy as np
import pytest
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from cdpr_fk_ros.csvio import (CsvFormatError, read_path_csv, read_results_csv,
                               read_sensor_columns, sensor_columns)
from cdpr_fk_ros.dynamics import inertial_wrench
from cdpr_fk_ros.kinematics import attachment_positions, rotation_matrix, wrench_input
from cdpr_fk_ros.path import main as path_main, moving_path
from cdpr_fk_ros.pulley import swivel_angles
from cdpr_fk_ros.residual import make_residual
from cdpr_fk_ros.robot import read_parameters_file, robot_from_parameters
from cdpr_fk_ros.ros import contract
from cdpr_fk_ros.ros.conversions import stamp_ns
from cdpr_fk_ros.ros.winch_sim import WinchSim
from cdpr_fk_ros.sensors import (matrix_quaternion, quaternion_matrix, rotation_vector,
                                 sensors_from_parameters, SensorModel)

from conftest import PAPER_YAML, ROOT, write_robot_yaml
from ros_helpers import overrides, ros_context, spin_until

PULLEYS_YAML = ROOT / 'config' / 'paper_robot_pulleys.yaml'


def unit(q):
    return (np.array(q, dtype=float) / np.linalg.norm(q)).tolist()


#: Frames away from the identity and noise away from the defaults.
FRAMES = {'robot.imu_orientation': unit([0.1, -0.2, 0.3, 0.9]),
          'robot.imu_position': [0.03, -0.02, 0.05],
          'imu.world_orientation': unit([0.0, 0.0, 0.5, 0.85])}
NOISE = {'noise.orientation_stddev': [0.01, 0.02, 0.015], 'noise.acceleration_stddev': 0.08,
         'noise.angular_velocity_stddev': 0.004, 'noise.load_stddev': [0.3, 0.5, 0.7, 0.9],
         'noise.swivel_stddev': 0.002}


def robot_yaml(tmp_path, base, **values):
    params = read_parameters_file(base)
    params.update(values)
    return write_robot_yaml(tmp_path / 'robot.yaml', params), params


def run_path(tmp_path, params_file, *options):
    out = tmp_path / 'path.csv'
    assert path_main(['--params', str(params_file), '--out', str(out), *options]) == 0
    return out


def imu_truth(model, truth):
    return [model.imu_prediction(pose) for pose in truth[:, :6]]


def test_the_column_names_are_the_contracts():
    assert sensor_columns(2) == [
        'imu_qx', 'imu_qy', 'imu_qz', 'imu_qw', 'imu_wx', 'imu_wy', 'imu_wz', 'imu_ax',
        'imu_ay', 'imu_az', 'load_1', 'load_2', 'meas_swivel_1', 'meas_swivel_2']
    assert sensor_columns(3, ('swivels', 'loads')) == [
        'load_1', 'load_2', 'load_3', 'meas_swivel_1', 'meas_swivel_2', 'meas_swivel_3']


def test_the_columns_exist_and_carry_the_declared_noise(tmp_path):
    yaml, params = robot_yaml(tmp_path, PULLEYS_YAML, **FRAMES, **NOISE,
                              **{'loads.end': 'platform'})
    robot = robot_from_parameters(params)
    sensors = sensors_from_parameters(params, robot)
    out = run_path(tmp_path, yaml, '--waypoints', '400', '--sensors', 'imu,loads,swivels',
                   '--seed', '7')
    header = read_results_csv(out)
    assert set(sensor_columns(4)) <= set(header) and 'time' not in header
    columns = read_sensor_columns(out, robot.m)
    truth = np.array([row.truth for row in read_path_csv(out, robot.m)])

    def rms(values):
        return np.sqrt(np.mean(np.square(values), axis=0))
    measured = [quaternion_matrix(q) for q in columns.imu_quaternion]
    turns = np.array([rotation_vector(r.T @ m) for r, m in
                      zip(imu_truth(SensorModel(robot, sensors), truth), measured)])
    assert np.allclose(rms(turns), NOISE['noise.orientation_stddev'], rtol=0.15)
    assert np.allclose(rms(columns.angular_velocity), 0.004, rtol=0.15)
    at_rest = np.array([(rotation_matrix(*pose[3:6]) @ sensors.imu_rotation).T
                        @ [0.0, 0.0, robot.gravity] for pose in truth[:, :6]])
    assert np.allclose(rms(columns.specific_force - at_rest), 0.08, rtol=0.15)
    assert np.allclose(rms(columns.loads - truth[:, 6:]), NOISE['noise.load_stddev'],
                       rtol=0.15)
    swivels = np.array([swivel_angles(robot, attachment_positions(robot, pose))
                        for pose in truth[:, :6]])
    wrapped = (columns.swivels - swivels + np.pi) % (2 * np.pi) - np.pi
    assert np.allclose(rms(wrapped), 0.002, rtol=0.15)
    # The sensors draw from a stream of their own: the lengths are those without them.
    plain = tmp_path / 'plain'
    plain.mkdir()
    assert np.array_equal([row.lengths for row in read_path_csv(out, robot.m)],
                          [row.lengths for row in read_path_csv(run_path(
                              plain, yaml, '--waypoints', '400', '--seed', '7',
                              '--length-noise', '0.0'), robot.m)])


def test_without_noise_the_imu_reads_the_truths_frames(tmp_path):
    yaml, params = robot_yaml(tmp_path, PAPER_YAML, **FRAMES, **{
        'noise.orientation_stddev': 0.0, 'noise.acceleration_stddev': 0.0,
        'noise.angular_velocity_stddev': 0.0, 'noise.load_stddev': 0.0})
    robot = robot_from_parameters(params)
    out = run_path(tmp_path, yaml, '--waypoints', '20', '--orientation', '0.1', '-0.2', '0.4',
                   '--sensors', 'loads,imu')
    columns = read_sensor_columns(out, robot.m)
    rows = read_path_csv(out, robot.m)
    world = quaternion_matrix(FRAMES['imu.world_orientation'])
    mount = quaternion_matrix(FRAMES['robot.imu_orientation'])
    for row, q, f in zip(rows, columns.imu_quaternion, columns.specific_force):
        rotation = rotation_matrix(*row.truth[3:6])
        assert np.allclose(q, matrix_quaternion(world.T @ rotation @ mount), atol=1e-12)
        assert np.allclose(rotation @ mount @ f, [0.0, 0.0, 9.81], atol=1e-12)
    assert np.array_equal(columns.loads, np.array([row.exit_truth for row in rows]))
    assert np.array_equal(columns.angular_velocity, np.zeros((20, 3)))
    assert columns.swivels is None and columns.time is None
    readings = columns.readings(3)
    SensorModel(robot, sensors_from_parameters(FRAMES, robot)).validate(readings)
    assert np.array_equal(readings.loads, columns.loads[3])


def test_sensor_options_are_refused_by_name(tmp_path, capsys):
    out = str(tmp_path / 'p.csv')
    assert path_main(['--params', str(PAPER_YAML), '--out', out, '--sensors', 'imu,gps']) == 2
    assert 'gps' in capsys.readouterr().err
    assert path_main(['--params', str(PAPER_YAML), '--out', out, '--sensors', 'swivels']) == 2
    assert 'swivel pulleys' in capsys.readouterr().err
    assert path_main(['--params', str(PAPER_YAML), '--out', out, '--moving',
                      '--radius', '0']) == 2
    assert 'radius' in capsys.readouterr().err


def test_a_partial_group_of_sensor_columns_is_refused(tmp_path):
    path = tmp_path / 'p.csv'
    path.write_text('l_1,imu_qx,imu_qy\n1,0,0\n')
    with pytest.raises(CsvFormatError, match='imu_qz'):
        read_sensor_columns(path, 1)


@pytest.fixture(scope='module')
def moving(tmp_path_factory):
    """A moving path (CLI) of a robot with an offset centre of mass and an inertia."""
    tmp_path = tmp_path_factory.mktemp('moving')
    yaml, params = robot_yaml(tmp_path, PAPER_YAML, **FRAMES, **{
        'robot.center_of_mass': [0.01, -0.02, -0.05],
        'robot.platform_inertia': [0.06, 0.07, 0.09, 0.005, 0.0, -0.003],
        'noise.orientation_stddev': 0.0, 'noise.acceleration_stddev': 0.0,
        'noise.angular_velocity_stddev': 0.0})
    robot = robot_from_parameters(params)
    sensors = sensors_from_parameters(params, robot)
    out = run_path(tmp_path, yaml, '--moving', '--acceleration', '1.0', '--waypoints', '40',
                   '--sensors', 'imu', '--wrench-excludes-weight')
    return robot, sensors, out, moving_path(robot, sensors, 1.0, waypoints=40)


def test_moving_rows_are_quasi_dynamic_equilibria(moving):
    robot, sensors, out, path = moving
    rows = read_path_csv(out, robot.m)
    columns = read_sensor_columns(out, robot.m)
    assert np.allclose(np.array([row.truth for row in rows])[:, :6], path.poses)
    # P's acceleration is 1 m/s^2, and the time column's second differences give it.
    times = columns.time
    dt = np.diff(times)
    assert np.allclose(dt, dt[0]) and times[0] == 0.0
    assert np.allclose(np.linalg.norm(path.motion.acceleration, axis=1), 1.0)
    second = (path.poses[2:, :3] - 2 * path.poses[1:-1, :3] + path.poses[:-2, :3]) / dt[0] ** 2
    assert np.abs(second - path.motion.acceleration[1:-1]).max() < 0.05
    assert np.abs(path.poses[:, 3:5]).max() > 0.1          # it swings
    problem = make_residual(robot)
    largest, static = 0.0, 0.0
    for k, row in enumerate(rows):
        pose = row.truth[:6]
        to_imu = (rotation_matrix(*pose[3:6]) @ sensors.imu_rotation).T
        wrench = wrench_input(robot, row.wrench, includes_weight=False)
        added = inertial_wrench(robot, sensors, pose, columns.specific_force[k],
                                columns.angular_velocity[k],
                                to_imu @ path.motion.angular_acceleration[k]).wrench
        y = problem.unknowns(pose, row.truth[6:])
        x = np.concatenate([row.lengths, wrench + added])
        largest = max(largest, np.abs(problem.residual(y, problem.target(x))).max())
        static = max(static, np.abs(problem.residual(y, problem.target(
            np.concatenate([row.lengths, wrench])))).max())
    assert largest < 1e-9
    assert static > 1e-2


def test_the_moving_mode_rates_match_the_orientations_and_the_gyro(moving):
    robot, sensors, out, path = moving
    without = moving_path(robot, dataclasses.replace(sensors, platform_inertia=None), 1.0,
                          waypoints=40)
    # The inertia changes the pose, a little.
    assert 1e-6 < np.abs(path.poses - without.poses).max() < 1e-2
    columns = read_sensor_columns(out, robot.m)
    rotations = [rotation_matrix(*pose[3:6]) @ sensors.imu_rotation for pose in path.poses]
    dt = columns.time[1]
    assert np.abs(columns.angular_velocity).max() > 0.1
    for k in range(1, len(rotations) - 1):
        # The path's rates are differences over 0.1 s or more, the test's over 2 dt.
        gyro = rotation_vector(rotations[k - 1].T @ rotations[k + 1]) / (2 * dt)
        assert np.allclose(gyro, columns.angular_velocity[k], atol=0.01)


def test_winch_sim_publishes_the_imu_and_the_loads_of_a_path_file(tmp_path, domain_id):
    yaml, params = robot_yaml(tmp_path, PAPER_YAML, **FRAMES, **{
        'noise.orientation_stddev': [0.01, 0.02, 0.03]})
    robot = robot_from_parameters(params)
    out = run_path(tmp_path, yaml, '--moving', '--waypoints', '40', '--sensors', 'imu,loads')
    columns = read_sensor_columns(out, robot.m)
    with ros_context(domain_id) as (context, executor):
        sim = WinchSim(context=context, parameter_overrides=overrides(
            yaml, path_file=str(out), rate=200.0, wait_for_subscribers=1))
        probe = Node('probe', context=context)
        got = {'imu': [], 'loads': [], 'joints': []}
        probe.create_subscription(Imu, contract.IMU, got['imu'].append,
                                  contract.SIMULATOR_QOS)
        probe.create_subscription(JointState, contract.CABLE_LOADS, got['loads'].append,
                                  contract.SIMULATOR_QOS)
        probe.create_subscription(JointState, contract.JOINT_STATES, got['joints'].append,
                                  contract.SIMULATOR_QOS)
        for node in (sim, probe):
            executor.add_node(node)
        assert spin_until(executor, lambda: len(got['imu']) >= 40 and
                          len(got['loads']) >= 40 and len(got['joints']) >= 40, 20.0)
    assert sim.swivel_pub is None
    joints = {stamp_ns(m.header.stamp): i for i, m in enumerate(got['joints'])}
    for msg in got['imu']:
        k = joints[stamp_ns(msg.header.stamp)]
        q = msg.orientation
        assert np.allclose([q.x, q.y, q.z, q.w], columns.imu_quaternion[k])
        v, a = msg.angular_velocity, msg.linear_acceleration
        assert np.allclose([v.x, v.y, v.z], columns.angular_velocity[k])
        assert np.allclose([a.x, a.y, a.z], columns.specific_force[k])
        assert np.allclose(np.reshape(msg.orientation_covariance, (3, 3)),
                           np.diag([1e-4, 4e-4, 9e-4]))
        assert np.allclose(np.diag(np.reshape(msg.linear_acceleration_covariance, (3, 3))),
                           0.05 ** 2)
    for msg in got['loads']:
        k = joints[stamp_ns(msg.header.stamp)]
        assert list(msg.name) == list(robot.cable_names)
        assert np.allclose(msg.effort, columns.loads[k])
    # A timed path is stamped with its times.
    stamps = np.array(sorted(joints))
    assert np.abs(np.diff(stamps) - columns.time[1] * 1e9).max() <= 1


def test_winch_sim_publishes_the_swivel_encoders(tmp_path, domain_id):
    names = ['s1', 's2', 's3', 's4']
    yaml, params = robot_yaml(tmp_path, PULLEYS_YAML, **{'robot.swivel_names': names})
    robot = robot_from_parameters(params)
    out = run_path(tmp_path, yaml, '--waypoints', '10', '--sensors', 'swivels')
    columns = read_sensor_columns(out, robot.m)
    with ros_context(domain_id) as (context, executor):
        sim = WinchSim(context=context, parameter_overrides=overrides(
            yaml, path_file=str(out), rate=200.0, wait_for_subscribers=1))
        probe = Node('probe', context=context)
        got = []
        probe.create_subscription(JointState, contract.SWIVEL_ENCODERS, got.append,
                                  contract.SIMULATOR_QOS)
        probe.create_subscription(JointState, contract.JOINT_STATES, lambda m: None,
                                  contract.SIMULATOR_QOS)
        for node in (sim, probe):
            executor.add_node(node)
        assert spin_until(executor, lambda: len(got) >= 10, 20.0)
    assert sim.imu_pub is None and sim.loads_pub is None
    for k, msg in enumerate(got):
        assert list(msg.name) == names
        assert np.allclose(msg.position, columns.swivels[k])
