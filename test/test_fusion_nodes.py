"""fk_node with the optional sensors over DDS: IMU and load cells paired by stamp, the chi^2
test in solve_info and diagnostics, a missing sensor that holds nothing up, the calibration
log."""

import csv
import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray

from cdpr_fk_ros.csvio import log_columns, read_path_csv
from cdpr_fk_ros.kinematics import rotation_matrix
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import default_tensions, ground_truth_path, sample_gravity_path, spiral
from cdpr_fk_ros.robot import load_robot_file, RobotDescriptionError
from cdpr_fk_ros.ros.contract import decode, SOLVE_INFO_FIELDS, suspect_names
from cdpr_fk_ros.ros.conversions import stamp_ns, wrench_to_msg
from cdpr_fk_ros.ros.fk_node import FKNode
from cdpr_fk_ros.ros.lm_node import LMNode
from cdpr_fk_ros.sensors import matrix_quaternion

from conftest import PAPER_YAML
from ros_helpers import overrides, ros_context, spin_until

ROBOT, _ = load_robot_file(PAPER_YAML)
#: Equilibria under gravity over the workspace: the geometry changes from row to row, which
#: is what lets the consistency test tell one cable's slip from another's.
PATH = sample_gravity_path(ROBOT, 10, rng=np.random.default_rng(3))
SLIP = 0.005            # m, on cable_2's encoder from row SLIP_FROM on
SLIP_FROM = 3


def imu_msg(pose, stamp):
    """An Imu reading the true orientation (IMU and world frames at identity), its
    covariance unknown (zero: noise.orientation_stddev), no rate nor acceleration (-1)."""
    msg = Imu()
    msg.header.stamp = stamp
    q = matrix_quaternion(rotation_matrix(*pose[3:6]))
    o = msg.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    msg.angular_velocity_covariance[0] = -1.0
    msg.linear_acceleration_covariance[0] = -1.0
    return msg


def loads_msg(tensions, stamp, cables=range(4)):
    msg = JointState(name=[ROBOT.cable_names[i] for i in cables],
                     effort=[float(tensions[i]) for i in cables])
    msg.header.stamp = stamp
    return msg


def joints_msg(lengths, stamp):
    msg = JointState(name=list(ROBOT.cable_names), position=[float(v) for v in lengths])
    msg.header.stamp = stamp
    return msg


class Driver:
    """Publishes the robot's topics and files fk_node's solve_info by stamp."""

    def __init__(self, context, executor, fk):
        self.node = Node('driver', context=context)
        self.fk = fk
        self.executor = executor
        self.joints = self.node.create_publisher(JointState, 'joint_states',
                                                 qos_profile_sensor_data)
        self.imu = self.node.create_publisher(Imu, 'imu', 10)
        self.loads = self.node.create_publisher(JointState, 'cable_loads', 10)
        self.infos = {}
        self.node.create_subscription(Float64MultiArray, 'solve_info', self._info, 100)
        for node in (fk, self.node):
            executor.add_node(node)
        assert spin_until(executor, lambda: self.joints.get_subscription_count() and
                          self.imu.get_subscription_count() and
                          self.loads.get_subscription_count() and
                          fk.info_pub.get_subscription_count(), timeout=20)

    def _info(self, msg):
        info = decode(msg, SOLVE_INFO_FIELDS)
        self.infos[int(info['stamp_sec']) * 10 ** 9 + int(info['stamp_nanosec'])] = info

    def sensors(self, imu=(), loads=()):
        """Publish Imu and cable_loads messages and wait until fk_node has taken them all."""
        counts = self.fk.counts
        want = (counts['imu received'] + len(imu), counts['loads received'] + len(loads))
        for msg in imu:
            self.imu.publish(msg)
        for msg in loads:
            self.loads.publish(msg)
        assert spin_until(self.executor, lambda: (counts['imu received'],
                                                  counts['loads received']) == want, 10)

    def solve(self, lengths, stamp):
        """Publish a JointState; its solve_info (waited for)."""
        self.joints.publish(joints_msg(lengths, stamp))
        key = stamp_ns(stamp)
        assert spin_until(self.executor, lambda: key in self.infos, timeout=20)
        return self.infos[key]


def fk_node(context, **extra):
    return FKNode(context=context, parameter_overrides=overrides(
        PAPER_YAML, wrench_source='gravity', max_age=0.0, **extra))


def test_fk_node_pairs_imu_and_loads_by_stamp_and_names_a_slipping_encoder(domain_id):
    with ros_context(domain_id) as (context, executor):
        fk = fk_node(context)
        driver = Driver(context, executor, fk)
        infos = []
        for i in range(len(PATH)):
            stamp = Time(sec=100 + i)
            # Each sensor also sends a wrong reading 5 ms later, beyond the tolerance of
            # 1 ms: pairing by stamp takes the one of the JointState's stamp.
            later = Time(sec=100 + i, nanosec=5_000_000)
            wrong_pose = PATH.poses[i] + np.array([0, 0, 0, 0.05, -0.05, 0.1])
            driver.sensors(imu=[imu_msg(PATH.poses[i], stamp), imu_msg(wrong_pose, later)],
                           loads=[loads_msg(PATH.exit_tensions[i], stamp),
                                  loads_msg(PATH.exit_tensions[i] + 20.0, later)])
            lengths = PATH.lengths[i] + (SLIP * np.eye(4)[1] if i >= SLIP_FROM else 0.0)
            infos.append(driver.solve(lengths, stamp))
            if i == SLIP_FROM:
                status = fk.diagnostic_status()
        assert fk.counts['imu paired'] == fk.counts['loads paired'] == len(PATH)
    clean, slipped = infos[:SLIP_FROM], infos[SLIP_FROM:]
    for info in clean:
        # IMU (3 rows) and 4 load cells on a square problem: 7 redundant rows.
        assert info['converged'] == 1.0 and info['chi2_dof'] == 7.0
        assert info['chi2_p'] > 0.001 and info['suspect'] == 0.0
    assert all(info['chi2_p'] < 0.001 for info in slipped if info['converged'])
    named = [suspect_names(info['suspect'], 4) for info in slipped if info['converged']]
    assert 'l_2' in named[0]                    # at once, among the candidates
    assert sum(names == ['l_2'] for names in named) >= len(named) // 2, named
    assert status.level == DiagnosticStatus.WARN and 'l_2' in status.message
    assert 'chi2' in status.message and 'suspect' in status.message


def test_a_missing_imu_or_load_cell_does_not_hold_up_the_solve(domain_id):
    with ros_context(domain_id) as (context, executor):
        fk = fk_node(context)
        driver = Driver(context, executor, fk)
        # Nothing but the JointState: today's square solve, no chi^2.
        alone = driver.solve(PATH.lengths[0], Time(sec=10))
        square = fk.diagnostic_status()
        # Two of the four load cells, no IMU: 2 redundant rows.
        stamp = Time(sec=11)
        driver.sensors(loads=[loads_msg(PATH.exit_tensions[1], stamp, cables=(0, 2))])
        partial = driver.solve(PATH.lengths[1], stamp)
        # An IMU whose stamp is 0.5 s off is not paired, and not waited for.
        stamp = Time(sec=12)
        driver.sensors(imu=[imu_msg(PATH.poses[2], Time(sec=12, nanosec=500_000_000))])
        late = driver.solve(PATH.lengths[2], stamp)
        assert fk.counts['imu missing'] == 3 and fk.counts['imu paired'] == 0
        assert fk.counts['loads paired'] == 1
    assert alone['converged'] == 1.0 and alone['chi2_dof'] == 0.0
    assert math.isnan(alone['chi2']) and math.isnan(alone['chi2_p'])
    values = {v.key: v.value for v in square.values}
    assert values['chi2'] == 'no chi2: no redundant measurement'
    assert 'platform acceleration from the last three poses (g)' in values
    assert partial['converged'] == 1.0 and partial['chi2_dof'] == 2.0
    assert partial['chi2_p'] > 0.001
    assert late['converged'] == 1.0 and late['chi2_dof'] == 0.0


def test_bad_sensor_messages_are_counted_and_left_out_naming_the_field(domain_id):
    with ros_context(domain_id) as (context, executor):
        fk = fk_node(context)
        driver = Driver(context, executor, fk)
        stamp = Time(sec=20)
        bad_imu = imu_msg(PATH.poses[0], stamp)
        bad_imu.orientation.x = math.nan
        unknown = loads_msg(PATH.exit_tensions[0], stamp)
        unknown.name[3] = 'cable_9'
        driver.sensors(imu=[bad_imu], loads=[unknown])
        info = driver.solve(PATH.lengths[0], stamp)
        status = fk.diagnostic_status()
        assert fk.counts['imu rejected'] == 1 and fk.counts['loads rejected'] == 1
    assert info['converged'] == 1.0 and info['chi2_dof'] == 0.0
    assert status.level == DiagnosticStatus.WARN
    values = {v.key: v.value for v in status.values}
    assert 'cable_9' in values['last sensor rejection'] or 'orientation' in \
        values['last sensor rejection']
    assert values['imu rejected'] == '1' and values['cable_loads rejected'] == '1'


def test_the_calibration_log_has_the_bench_input_columns_every_log_every_th_row(
        domain_id, tmp_path):
    log = tmp_path / 'calibration.csv'
    rows = 5
    with ros_context(domain_id) as (context, executor):
        fk = fk_node(context, log_file=str(log), log_every=2)
        driver = Driver(context, executor, fk)
        for i in range(rows):
            stamp = Time(sec=30 + i, nanosec=250_000_000)
            if i % 2 == 0:              # the IMU on rows 0, 2, 4; load cells on row 2 only
                driver.sensors(imu=[imu_msg(PATH.poses[i], stamp)],
                               loads=[loads_msg(PATH.exit_tensions[i], stamp, cables=(1,))]
                               if i == 2 else [])
            driver.solve(PATH.lengths[i], stamp)
        fk.close_log()
    with open(log, newline='') as stream:
        table = list(csv.reader(stream))
    assert table[0] == log_columns(4)
    assert len(table) == 1 + 3                  # rows 0, 2 and 4
    columns = {name: k for k, name in enumerate(table[0])}
    for row, i in zip(table[1:], (0, 2, 4)):
        assert [float(row[columns[f'l_{k + 1}']]) for k in range(4)] == \
            PATH.lengths[i].tolist()
        assert [float(row[columns[c]]) for c in ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')] == \
            ROBOT.gravity_wrench().tolist()
        assert float(row[columns['time']]) == 30 + i + 0.25
        q = matrix_quaternion(rotation_matrix(*PATH.poses[i][3:6]))
        assert np.allclose([float(row[columns[c]]) for c in ('imu_qx', 'imu_qy', 'imu_qz',
                                                             'imu_qw')], q, atol=1e-15)
        assert row[columns['imu_wx']] == row[columns['imu_ax']] == ''     # absent (-1)
        loads = [row[columns[f'load_{k + 1}']] for k in range(4)]
        assert loads == (['', repr(float(PATH.exit_tensions[2][1])), '', ''] if i == 2
                         else [''] * 4)
        assert all(row[columns[f'meas_swivel_{k + 1}']] == '' for k in range(4))
    # The log is bench input: the bench reads it, sensors and all.
    rows = read_path_csv(log, 4)
    assert [row.error for row in rows] == [''] * 3
    assert rows[1].readings.loads[1] == PATH.exit_tensions[2][1]
    assert rows[0].readings.loads is None and rows[0].readings.imu_quaternion is not None


def test_a_log_file_with_another_header_is_refused_naming_it(domain_id, tmp_path):
    log = tmp_path / 'other.csv'
    log.write_text('a,b,c\n1,2,3\n')
    with ros_context(domain_id) as (context, _):
        with pytest.raises(ValueError, match='other.csv has another header'):
            fk_node(context, log_file=str(log))
    assert log.read_text() == 'a,b,c\n1,2,3\n'


def test_swivel_angles_in_joint_states_or_swivel_encoders_are_fused(domain_id):
    pulleys = PAPER_YAML.parent / 'paper_robot_pulleys.yaml'
    robot, params = load_robot_file(pulleys)
    path = ground_truth_path(robot, spiral(waypoints=3), default_tensions(robot))
    truth = make_estimator('ufknn', robot, params)
    angles = [truth.solve(path.lengths[i], path.wrenches[i]).swivel_angles
              for i in range(len(path))]
    names = [f'{name}_swivel' for name in robot.cable_names]      # the default names
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(pulleys, max_age=0.0))
        driver = Driver(context, executor, fk)
        encoders = driver.node.create_publisher(JointState, 'swivel_encoders', 10)
        wrenches = driver.node.create_publisher(WrenchStamped, 'wrench', 10)
        assert spin_until(executor, lambda: encoders.get_subscription_count() and
                          wrenches.get_subscription_count(), timeout=20)
        infos = []
        # Row 0: all four inside joint_states; row 1: two inside, cable_4's on
        # swivel_encoders; row 2: a wrong swivel_encoders reading that joint_states' wins over.
        for i in range(len(path)):
            stamp = Time(sec=40 + i)
            inside = range(4) if i != 1 else (0, 2)
            if i:
                msg = JointState(name=[names[3 if i == 1 else 0]],
                                 position=[float(angles[i][3 if i == 1 else 0]) + (i - 1)])
                msg.header.stamp = stamp
                encoders.publish(msg)
                assert spin_until(executor, lambda: fk.counts['swivels received'] == i, 10)
            joints = JointState(name=list(robot.cable_names) + [names[k] for k in inside],
                                position=path.lengths[i].tolist()
                                + [float(angles[i][k]) for k in inside])
            joints.header.stamp = stamp
            wrenches.publish(wrench_to_msg(path.wrenches[i], stamp, 'cdpr_base'))
            driver.joints.publish(joints)
            key = stamp_ns(stamp)
            assert spin_until(executor, lambda: key in driver.infos, timeout=20)
            infos.append(driver.infos[key])
    assert [info['chi2_dof'] for info in infos] == [4.0, 3.0, 4.0]
    # Exact readings: chi^2 near 0; the wrong reading of row 2 (1 rad off) was not used.
    assert all(info['converged'] == 1.0 and info['chi2'] < 1e-6 for info in infos), infos


def test_the_sensor_keys_are_node_parameters_and_bad_ones_are_refused_by_name(domain_id):
    with ros_context(domain_id) as (context, _):
        fk = fk_node(context, robot__imu_orientation=[0.0, 0.0, 0.0, 1.0],
                     imu__use_yaw=False, noise__load_stddev=[0.5, 0.6, 0.7, 0.8],
                     imu__pairing='latest', loads__pairing='off')
        sensors = fk.sensor_model.sensors
        assert sensors.use_yaw is False
        assert sensors.load_stddev.tolist() == [0.5, 0.6, 0.7, 0.8]
        assert fk.estimator.fusion.model is fk.sensor_model
        assert fk.sensor_kinds == ('imu',)                  # no pulleys: no swivels
        assert fk.scheduler.sensors['imu'].pairing == 'latest'
        assert not any(s.topic_name.endswith('cable_loads') for s in fk.subscriptions)
        fk.destroy_node()
        with pytest.raises(RobotDescriptionError, match='robot.imu_orientation must be a unit'):
            fk_node(context, robot__imu_orientation=[0.0, 0.0, 0.0, 2.0])
        with pytest.raises(ValueError, match='imu.pairing must be one of'):
            fk_node(context, imu__pairing='nearest')


def test_lm_node_takes_the_sensors_too(domain_id):
    with ros_context(domain_id) as (context, executor):
        lm = LMNode(context=context, parameter_overrides=overrides(
            PAPER_YAML, wrench_source='gravity', max_age=0.0, imu__use_yaw=False))
        driver = Node('driver', context=context)
        joints = driver.create_publisher(JointState, 'joint_states', qos_profile_sensor_data)
        imu = driver.create_publisher(Imu, 'imu', 10)
        infos = {}
        driver.create_subscription(Float64MultiArray, 'lm/solve_info', lambda msg: infos.update(
            {decode(msg, SOLVE_INFO_FIELDS)['stamp_sec']: decode(msg, SOLVE_INFO_FIELDS)}), 10)
        for node in (lm, driver):
            executor.add_node(node)
        assert spin_until(executor, lambda: joints.get_subscription_count() and
                          imu.get_subscription_count() and
                          lm.info_pub.get_subscription_count(), timeout=20)
        stamp = Time(sec=60)
        imu.publish(imu_msg(PATH.poses[0], stamp))
        assert spin_until(executor, lambda: lm.counts['imu received'] == 1, timeout=10)
        joints.publish(joints_msg(PATH.lengths[0], stamp))
        assert spin_until(executor, lambda: 60.0 in infos, timeout=20)
    # Without yaw only the tilt enters: 2 rows.
    assert infos[60.0]['converged'] == 1.0 and infos[60.0]['chi2_dof'] == 2.0
    assert infos[60.0]['chi2_p'] > 0.001
