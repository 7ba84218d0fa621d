"""Real nodes, spun in the test process without launch: sim -> fk_node -> probe."""

import re
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, WrenchStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from cdpr_fk_ros.csvio import write_path_csv
from cdpr_fk_ros.path import (default_tensions, GroundTruthPath, ground_truth_path,
                              sample_gravity_path, spiral)
from cdpr_fk_ros.report import write_report
from cdpr_fk_ros.robot import (load_robot_file, read_parameters_file, RobotDescriptionError,
                               robot_from_parameters)
from cdpr_fk_ros.ros.conversions import (JointStateReader, msg_to_pose, pose_to_msg, stamp_ns,
                                         wrench_to_msg)
from cdpr_fk_ros.ros.fk_node import FKNode
from cdpr_fk_ros.ros.comparison import Comparison
from cdpr_fk_ros.estimator import Start
from cdpr_fk_ros.ros.contract import COMPARISON_FIELDS, decode, SOLVE_INFO_FIELDS, STARTS
from cdpr_fk_ros.ros.lm_node import LMNode
from cdpr_fk_ros.ros.winch_sim import WinchSim

from conftest import PAPER_YAML, random_robot_parameters, ROOT, write_robot_yaml
from ros_helpers import overrides, ros_context, spin_until, waypoint_messages
from test_equilibria import slack_switch_path, top_heavy_robot, TOP_HEAVY_LENGTHS

NODES_YAML = ROOT / 'config' / 'nodes.yaml'
ROBOT, _ = load_robot_file(PAPER_YAML)


class Probe:
    """Subscribes to an estimator's stamped outputs and files them by stamp."""

    def __init__(self, node, prefix='', cable_names=None):
        reader = JointStateReader(cable_names or ROBOT.cable_names)
        self.poses, self.tensions, self.exit_tensions = {}, {}, {}
        node.create_subscription(PoseStamped, prefix + 'pose', self._pose, 10)
        for topic, store in (('cable_tensions', self.tensions),
                             ('cable_exit_tensions', self.exit_tensions)):
            node.create_subscription(JointState, prefix + topic, lambda m, store=store:
                                     store.__setitem__(stamp_ns(m.header.stamp),
                                                       reader.values(m, m.effort)), 10)

    def _pose(self, msg):
        self.poses[stamp_ns(msg.header.stamp)] = (msg, msg_to_pose(msg))


def spiral_sim(context, params_file, waypoints, subscribers):
    """A winch_sim playing the spiral at 100 Hz once ``subscribers`` listen."""
    return WinchSim(context=context, parameter_overrides=overrides(
        params_file, spiral__waypoints=waypoints, rate=100.0,
        wait_for_subscribers=subscribers))


def test_sim_to_fk_node_answers_every_waypoint_with_ground_truth(domain_id):
    robot, _ = load_robot_file(PAPER_YAML)
    waypoints = 30
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context,
                    parameter_overrides=overrides(PAPER_YAML, base_frame='world'))
        sim = spiral_sim(context, PAPER_YAML, waypoints, 1)
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node)
        truth = {}
        probe_node.create_subscription(
            PoseStamped, 'ground_truth/pose',
            lambda m: truth.__setitem__(stamp_ns(m.header.stamp), msg_to_pose(m)), 10)
        for node in (fk, probe_node):
            executor.add_node(node)
        # Discovery first: the sim starts once every output has its subscriber.
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          fk.cable_tensions_pub.get_subscription_count() and
                          sim.pose_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count() and
                          sim.wrench_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(probe.poses) >= waypoints and len(
                          probe.tensions) >= waypoints and
                          len(truth) >= waypoints, timeout=60)
        assert fk.counts['answered'] == waypoints and fk.counts['rejected'] == 0
    path = ground_truth_path(robot, spiral(waypoints=waypoints), default_tensions(robot))
    assert sorted(probe.poses) == sorted(truth)
    for k, stamp in enumerate(sorted(probe.poses)):
        msg, pose = probe.poses[stamp]
        assert msg.header.frame_id == 'world'
        assert np.abs(pose[:3] - truth[stamp][:3]).max() < 1e-6
        assert np.abs(pose[3:] - truth[stamp][3:]).max() < 1e-6
        assert np.abs(probe.tensions[stamp] - path.tensions[k]).max() < 1e-4


def rclpy_node(context, name):
    return Node(name, context=context)


def test_pairing_by_stamp_with_shuffled_arrival_and_shuffled_names(domain_id):
    robot, _ = load_robot_file(PAPER_YAML)
    path = ground_truth_path(robot, spiral(waypoints=12), default_tensions(robot))
    rng = np.random.default_rng(5)
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        driver = rclpy_node(context, 'driver')
        joints_pub = driver.create_publisher(JointState, 'joint_states', qos_profile_sensor_data)
        wrench_pub = driver.create_publisher(WrenchStamped, 'wrench', 10)
        probe = Probe(driver)
        for node in (fk, driver):
            executor.add_node(node)
        assert spin_until(executor, lambda: joints_pub.get_subscription_count() and
                          wrench_pub.get_subscription_count() and
                          fk.pose_pub.get_subscription_count() and
                          fk.cable_tensions_pub.get_subscription_count(), timeout=20)
        messages = []
        for i in range(len(path)):
            stamp = Time(sec=100 + i, nanosec=0)
            order = rng.permutation(robot.m)
            joints = JointState(name=[robot.cable_names[j] for j in order],
                                position=[float(path.lengths[i][j]) for j in order])
            joints.header.stamp = stamp
            messages.append((i, joints, wrench_to_msg(path.wrenches[i], stamp, 'cdpr_base')))
        # Wrench first for even waypoints, JointState first for odd ones.
        for i, joints, wrench in messages:
            first, second = ((wrench_pub, wrench), (joints_pub, joints)) if i % 2 == 0 else \
                ((joints_pub, joints), (wrench_pub, wrench))
            first[0].publish(first[1])
            executor.spin_once(timeout_sec=0.01)
            second[0].publish(second[1])
            spin_until(executor, lambda: len(probe.poses) > i, timeout=5)
        assert spin_until(executor, lambda: len(probe.poses) == len(path) and
                          len(probe.tensions) == len(path), timeout=10)
    for i in range(len(path)):
        _, pose = probe.poses[(100 + i) * 1_000_000_000]
        assert np.abs(pose[:3] - path.poses[i, :3]).max() < 1e-6
        assert np.abs(probe.tensions[(100 + i) * 10 ** 9] - path.tensions[i]).max() < 1e-4


@pytest.mark.parametrize('key,value,message', [
    ('robot.platform_mass', -1.0, 'robot.platform_mass must be finite and > 0, got -1.0'),
    ('robot.exit_points', [1.0, 2.0], 'robot.exit_points must have 3 * m = 12 entries'),
])
def test_bad_parameters_are_refused_at_start(domain_id, key, value, message):
    with ros_context(domain_id) as (context, _):
        params = [p for p in overrides(PAPER_YAML) if p.name != key]
        params.append(Parameter(key, value=value))
        with pytest.raises(RobotDescriptionError, match=re.escape(message)):
            FKNode(context=context, parameter_overrides=params)


def test_missing_robot_description_names_the_key(domain_id):
    with ros_context(domain_id) as (context, _):
        with pytest.raises(RobotDescriptionError, match='robot.cable_names is required'):
            FKNode(context=context)


def test_overrides_are_read_with_public_api_and_a_misspelt_robot_key_is_refused(domain_id):
    with ros_context(domain_id) as (context, _):
        params = overrides(PAPER_YAML) + [Parameter('not_a_parameter', value=1.5),
                                          Parameter('use_sim_time', value=True)]
        fk = FKNode(context=context, parameter_overrides=params)
        # Every override seen; each parameter declared again with its descriptor, the
        # override's value kept; one that nobody declares dropped, as rclpy drops it; and
        # rclpy's own left to rclpy.
        assert fk.overrides['not_a_parameter'] == 1.5 and 'use_sim_time' not in fk.overrides
        assert not fk.has_parameter('not_a_parameter')
        assert fk.get_parameter('use_sim_time').value is True
        assert fk.get_parameter('robot.platform_mass').value == fk.robot.platform_mass
        descriptor = fk.describe_parameter('robot.cable_names')
        assert descriptor.read_only and descriptor.description
        fk.destroy_node()
        params.append(Parameter('robot.min_tensoin', value=1.0))
        with pytest.raises(RobotDescriptionError, match='unknown key robot.min_tensoin'):
            FKNode(context=context, parameter_overrides=params)


def test_sim_to_fk_node_lm_node_and_comparison_writes_the_comparison(domain_id, tmp_path):
    waypoints = 20
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        lm = LMNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        comparison = Comparison(report=write_report, context=context,
                                parameter_overrides=overrides(
                                    PAPER_YAML, report_dir=str(tmp_path / 'report')))
        sim = spiral_sim(context, PAPER_YAML, waypoints, 3)
        errors = []
        probe = rclpy_node(context, 'probe')
        probe.create_subscription(Float64MultiArray, 'comparison/errors',
                                  lambda m: errors.append(decode(m, COMPARISON_FIELDS)), 100)
        lm_probe = Probe(probe, 'lm/')
        for node in (fk, lm, comparison, probe):
            executor.add_node(node)
        assert spin_until(executor, lambda: all(
            pub.get_subscription_count() for node in (fk, lm)
            for pub in (node.pose_pub, node.info_pub, node.cable_tensions_pub,
                        node.cable_exit_pub)) and comparison.errors_pub.get_subscription_count()
            and sim.pose_pub.get_subscription_count() >= 1, timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(errors) >= waypoints and
                          len(lm_probe.poses) >= waypoints, timeout=60), (fk.counts, lm.counts)
        rows = comparison.write_report()
    for e in errors:
        assert e['ufknn_position_m'] < 1e-6 and e['lm_position_m'] < 1e-6
        assert e['ufknn_tension_N'] < 1e-4 and e['lm_tension_N'] < 1e-4
    assert rows['converged waypoints'] == {'ufknn': f'{waypoints}/{waypoints}',
                                           'lm': f'{waypoints}/{waypoints}'}
    for name in ('fig4_time.png', 'fig5_length_error.png', 'fig6_tension_error.png',
                 'cartesian_error.png', 'summary.md', 'per_waypoint.csv'):
        assert (tmp_path / 'report' / name).stat().st_size > 0


def wait_matched(executor, publishers, subscriptions_of, timeout=20):
    return spin_until(executor, lambda: all(p.get_subscription_count() for p in publishers)
                      and all(p.get_subscription_count() for p in subscriptions_of),
                      timeout=timeout)


def test_graph_faults_publisher_restart_wrench_dropout_and_fk_node_restart(domain_id,
                                                                           tmp_path):
    robot, _ = load_robot_file(PAPER_YAML)
    path = ground_truth_path(robot, spiral(waypoints=60), default_tensions(robot))
    weights = str(tmp_path / 'weights.npz')
    with ros_context(domain_id) as (context, executor):
        params = overrides(PAPER_YAML, weights_file=weights, wrench_timeout=0.2)
        fk = FKNode(context=context, parameter_overrides=params)
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node)
        executor.add_node(fk)
        executor.add_node(probe_node)

        def driver():
            node = rclpy_node(context, 'driver')
            executor.add_node(node)
            return (node.create_publisher(JointState, 'joint_states', 10),
                    node.create_publisher(WrenchStamped, 'wrench', 10), node)

        def send(pubs, i, with_wrench=True):
            stamp = Time(sec=10 + i)
            wrench, joints = waypoint_messages(robot, path, i, stamp)
            if with_wrench:
                pubs[1].publish(wrench)
            pubs[0].publish(joints)
            return stamp_ns(stamp)

        def answered(pubs, i):
            # Right after a (re)connection fk_node may not have matched the publisher yet
            # (we see it first): a message it never got is sent again.
            for _ in range(10):
                stamp = send(pubs, i)
                if spin_until(executor, lambda: stamp in probe.poses, timeout=2):
                    break
            assert stamp in probe.poses, i
            assert np.abs(probe.poses[stamp][1] - path.poses[i]).max() < 1e-6, i

        first = driver()
        assert wait_matched(executor, first[:2], [fk.pose_pub])
        for i in range(0, 10):
            answered(first, i)
        # The publisher goes away and another one comes.
        executor.remove_node(first[2])
        first[2].destroy_node()
        second = driver()
        assert wait_matched(executor, second[:2], [fk.pose_pub])
        for i in range(10, 20):
            answered(second, i)
        # The wrench stream drops out: no pose, rejected after wrench_timeout...
        rejected = fk.counts['rejected.wrench']
        lost = [send(second, i, with_wrench=False) for i in range(20, 25)]
        assert spin_until(executor, lambda: fk.counts['rejected.wrench'] == rejected + 5,
                          timeout=5)
        assert not any(stamp in probe.poses for stamp in lost)
        # ... and returns.
        for i in range(25, 35):
            answered(second, i)
        # fk_node restarts and reloads what it learned: warm at once, no cold start.
        executor.remove_node(fk)
        fk.save_weights()
        fk.destroy_node()
        fk = FKNode(context=context, parameter_overrides=params)
        executor.add_node(fk)
        assert fk.estimator.trained
        assert wait_matched(executor, second[:2], [fk.pose_pub])
        for i in range(35, 45):
            answered(second, i)
        assert fk.last_result.recovered is False
        assert fk.counts['answered'] == 10


@pytest.mark.parametrize('node_class', [FKNode, LMNode, Comparison, WinchSim])
def test_config_nodes_yaml_documents_the_defaults(domain_id, node_class):
    with ros_context(domain_id) as (context, _):
        node = node_class(context=context, parameter_overrides=overrides(PAPER_YAML))
        documented = read_parameters_file(NODES_YAML, node.get_name())
        assert documented
        for key, default in documented.items():
            value = node.get_parameter(key).value
            if not isinstance(value, (str, bool, int, float)):
                value = list(value)
            assert value == default, key


def test_a_cable_going_slack_and_taut_again_from_winch_sim_to_fk_node(domain_id, tmp_path):
    robot, _ = load_robot_file(PAPER_YAML)
    poses, tensions, lengths = slack_switch_path(robot)
    path_csv = tmp_path / 'slack.csv'
    write_path_csv(path_csv, robot, GroundTruthPath(
        poses, tensions, lengths, np.tile(robot.gravity_wrench(), (len(poses), 1))))
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(
            PAPER_YAML, wrench_source='gravity'))
        slack = {}
        fk.on_solved = lambda stamp, lengths, wrench, result: slack.__setitem__(
            stamp, (result.slack, result.recovered))
        sim = WinchSim(context=context, parameter_overrides=overrides(
            PAPER_YAML, path_file=str(path_csv), rate=100.0, wait_for_subscribers=1))
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node)
        for node in (fk, probe_node):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          fk.cable_tensions_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(probe.poses) >= len(poses) and
                          len(probe.tensions) >= len(poses), timeout=60)
        assert fk.counts['answered'] == len(poses) and fk.counts['rejected'] == 0
    for k, stamp in enumerate(sorted(probe.poses)):
        _, pose = probe.poses[stamp]
        assert np.abs(pose - poses[k]).max() < 1e-6
        assert np.abs(probe.tensions[stamp] - tensions[k]).max() < 1e-4
        cables, recovered = slack[stamp]
        assert recovered == (k == 0)          # the warm start follows both switches
        if 8 <= k < 16:
            assert cables == [1] and probe.tensions[stamp][1] == 0.0
        else:
            assert cables == []


def test_diagnostics_name_slack_cables_and_warn_of_several_equilibria(domain_id, paper_robot):
    robot = top_heavy_robot(paper_robot)
    with ros_context(domain_id) as (context, _):
        fk = FKNode(context=context, parameter_overrides=overrides(
            PAPER_YAML, wrench_source='gravity',
            robot__attachment_points=robot.attachment_points.ravel().tolist()))

        def send(seconds, lengths):
            msg = JointState(name=list(robot.cable_names), position=[float(v) for v in lengths])
            msg.header.stamp = Time(sec=seconds)
            fk._on_joint_state(serialize_message(msg))
            fk._solve_pending()
            status = fk.diagnostic_status()
            return status, {kv.key: kv.value for kv in status.values}

        status, values = send(1, TOP_HEAVY_LENGTHS)
        assert fk.last_result.converged and fk.last_result.solutions == 2
        assert status.level == DiagnosticStatus.WARN and '2 stable equilibria' in status.message
        assert values['equilibria found (last cold start)'] == '2'
        assert float(values['stability margin (N/m)']) > 0
        assert values['slack cables'] == 'none'
        # The paper's robot with a slack cable: its name is reported, and one equilibrium.
        fk = FKNode(context=context, parameter_overrides=overrides(
            PAPER_YAML, wrench_source='gravity'))
        path = sample_gravity_path(paper_robot, 1, slack=1, rng=np.random.default_rng(4))
        status, values = send(1, path.lengths[0])
        name = paper_robot.cable_names[int(np.flatnonzero(path.tensions[0] == 0)[0])]
        assert status.level == DiagnosticStatus.OK and values['slack cables'] == name


def test_sim_to_fk_node_on_a_sagging_robot(domain_id):
    robot_yaml = ROOT / 'config' / 'paper_robot_catenary.yaml'
    robot, _ = load_robot_file(robot_yaml)
    waypoints = 20
    path = ground_truth_path(robot, spiral(waypoints=waypoints), default_tensions(robot))
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(robot_yaml))
        sim = spiral_sim(context, robot_yaml, waypoints, 1)
        probe_node = rclpy_node(context, 'probe')
        probe = Probe(probe_node)
        truth = {}
        reader = JointStateReader(robot.cable_names)
        probe_node.create_subscription(
            JointState, 'ground_truth/cable_exit_tensions', lambda m: truth.__setitem__(
                stamp_ns(m.header.stamp), reader.values(m, m.effort)), 10)
        for node in (fk, probe_node):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          fk.cable_exit_pub.get_subscription_count() and
                          sim.exit_tensions_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: len(probe.poses) >= waypoints and len(
                          probe.exit_tensions) >= waypoints and len(truth) >= waypoints,
                          timeout=60)
        assert fk.counts['answered'] == waypoints and fk.counts['rejected'] == 0
    for k, stamp in enumerate(sorted(probe.poses)):
        _, pose = probe.poses[stamp]
        assert np.abs(pose - path.poses[k]).max() < 1e-6
        assert np.abs(probe.tensions[stamp] - path.tensions[k]).max() < 1e-4
        # The winch-side tension is larger by the weight the cable carries.
        assert np.abs(probe.exit_tensions[stamp] - path.exit_tensions[k]).max() < 1e-4
        assert np.abs(truth[stamp] - path.exit_tensions[k]).max() < 1e-9
        assert np.all(probe.exit_tensions[stamp] - probe.tensions[stamp] > 0.5)


def _info_by_stamp(infos):
    def on_info(msg):
        info = decode(msg, SOLVE_INFO_FIELDS)
        infos[int(info['stamp_sec']) * 10 ** 9 + int(info['stamp_nanosec'])] = info
    return on_info


# Stamps 0.1 s apart and max_age 1 s: the wait rule (a measurement that waited over max_age
# is stale too) leaves the 11 fresh ones a second to be solved, which a loaded machine has.
@pytest.mark.parametrize('max_age,answered', [(1.0, 11), (0.0, 30)])
def test_behind_the_node_answers_the_freshest_and_counts_the_stale(domain_id, max_age,
                                                                   answered):
    path = ground_truth_path(ROBOT, spiral(waypoints=400), default_tensions(ROBOT))
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML, max_age=max_age))
        probe_node = rclpy_node(context, 'probe')
        probe, infos = Probe(probe_node), {}
        probe_node.create_subscription(Float64MultiArray, 'solve_info', _info_by_stamp(infos),
                                       100)
        for node in (fk, probe_node):
            executor.add_node(node)
        # The node's callbacks are called here, not by the executor: wait until the node
        # knows of the subscriptions (its matched events handled).
        assert spin_until(executor, lambda: fk.subscriber_count('pose') and
                          fk.subscriber_count('solve_info'), timeout=20)

        def arrive(i):
            """What the executor does with one waypoint's messages: take them."""
            stamp = Time(sec=50 + i // 10, nanosec=(i % 10) * 100_000_000)
            wrench, joints = waypoint_messages(ROBOT, path, i, stamp)
            fk._on_wrench(serialize_message(wrench))
            fk._on_joint_state(serialize_message(joints))
            return stamp_ns(stamp)

        # Caught up: each waypoint is solved before the next one comes.
        for i in range(5):
            stamp = arrive(i)
            assert spin_until(executor, lambda: stamp in probe.poses, timeout=10)
        # Behind: 30 waypoints are taken before the node's solve gets its turn.
        burst = [arrive(i) for i in range(5, 35)]
        assert spin_until(executor, lambda: not fk.scheduler.pending
                          and len(probe.poses) == 5 + answered and len(infos) == 5 + answered,
                          timeout=20)
        status = fk.diagnostic_status()
    fresh = burst[len(burst) - answered:]
    assert sorted(probe.poses)[5:] == fresh                   # the newest, in order
    assert fk.counts['skipped stale'] == 30 - answered
    assert {kv.key: kv.value for kv in status.values}['skipped stale'] == str(30 - answered)
    assert infos[fresh[0]]['skipped_stale'] == 30 - answered
    for k, stamp in enumerate(fresh):
        # The warm start bridges the skip: right, and no cold start.
        assert infos[stamp]['cold_start'] == 0.0
        assert np.abs(probe.poses[stamp][1] - path.poses[35 - answered + k]).max() < 1e-6


def test_stamps_a_microsecond_apart_go_stale_by_wait_or_arrival_clock_and_are_counted(
        domain_id):
    """A driver stamping with a counter: the stamps never say a message is old, its wait does."""
    path = ground_truth_path(ROBOT, spiral(waypoints=400), default_tensions(ROBOT))
    max_age = 0.05
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML, max_age=max_age))
        probe_node = rclpy_node(context, 'probe')
        probe, infos = Probe(probe_node), {}
        probe_node.create_subscription(Float64MultiArray, 'solve_info', _info_by_stamp(infos),
                                       100)
        for node in (fk, probe_node):
            executor.add_node(node)
        # The node's callbacks are called here, not by the executor: wait until the node
        # knows of the subscriptions (its matched events handled).
        assert spin_until(executor, lambda: fk.subscriber_count('pose') and
                          fk.subscriber_count('solve_info'), timeout=20)

        def arrive(i):
            stamp = Time(sec=50, nanosec=i * 1000)
            wrench, joints = waypoint_messages(ROBOT, path, i, stamp)
            fk._on_wrench(serialize_message(wrench))
            fk._on_joint_state(serialize_message(joints))
            return stamp_ns(stamp)

        for i in range(5):
            stamp = arrive(i)
            assert spin_until(executor, lambda: stamp in probe.poses, timeout=10)
        # 30 taken, then not solved before they have waited max_age (the executor does not
        # spin meanwhile); their stamps span 29 us, far under max_age.
        burst = [arrive(i) for i in range(5, 35)]
        deadline = fk.scheduler.pending[-1].arrival + max_age * 1e9
        while time.monotonic_ns() <= deadline:
            time.sleep(max_age / 10)
        last = arrive(35)
        assert spin_until(executor, lambda: last in probe.poses and last in infos
                          and not fk.scheduler.pending, timeout=20)
        status = fk.diagnostic_status()
    assert not set(burst) & set(probe.poses)
    # Skipped for their wait, or on the arrival clock (30 mean intervals of the caught-up
    # phase, a few ms each): by either, not by their stamps.
    assert fk.counts['skipped stale'] == 30
    assert infos[last]['skipped_stale'] == 30
    # Every stamp after the first advanced by 1 us, under a tenth of the arrival interval.
    assert fk.counts['stamp suspect'] == 35 and fk.counts['rejected'] == 0
    values = {kv.key: kv.value for kv in status.values}
    assert values['stamps advancing under a tenth of the arrival interval (arrival time used)'] \
        == '35'
    assert values['skipped stale'] == '30'
    assert status.level == DiagnosticStatus.WARN and 'arrival time' in status.message
    # The predictor ran on the arrival clock: the warm start bridged the skip.
    assert infos[last]['cold_start'] == 0.0
    assert np.abs(probe.poses[last][1] - path.poses[35]).max() < 1e-6


def test_pose_with_covariance_and_stamped_tensions_come_with_every_pose(domain_id):
    waypoints = 15
    path = ground_truth_path(ROBOT, spiral(waypoints=waypoints), default_tensions(ROBOT))
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context,
                    parameter_overrides=overrides(PAPER_YAML, base_frame='world'))
        sim = spiral_sim(context, PAPER_YAML, waypoints, 1)
        probe_node = rclpy_node(context, 'probe')
        probe, covariances, stddevs = Probe(probe_node), {}, {}
        probe_node.create_subscription(
            PoseWithCovarianceStamped, 'pose_with_covariance',
            lambda m: covariances.__setitem__(stamp_ns(m.header.stamp), m), 10)
        reader = JointStateReader(ROBOT.cable_names)
        probe_node.create_subscription(
            JointState, 'cable_tension_stddev', lambda m: stddevs.__setitem__(
                stamp_ns(m.header.stamp), reader.values(m, m.effort)), 10)
        for node in (fk, probe_node):
            executor.add_node(node)
        assert spin_until(executor, lambda: all(pub.get_subscription_count() for pub in (
            fk.pose_pub, fk.pose_cov_pub, fk.cable_tensions_pub, fk.stddev_pub))
            and sim.joint_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: min(len(probe.poses), len(covariances),
                                                len(probe.tensions), len(stddevs))
                          >= waypoints, timeout=60)
    assert sorted(probe.poses) == sorted(covariances) == sorted(probe.tensions) == \
        sorted(stddevs)
    for k, stamp in enumerate(sorted(probe.poses)):
        msg = covariances[stamp]
        assert msg.header.frame_id == 'world'
        assert np.abs(msg_to_pose(msg.pose) - path.poses[k]).max() < 1e-6
        covariance = np.array(msg.pose.covariance).reshape(6, 6)
        np.testing.assert_allclose(covariance, covariance.T, atol=1e-15)
        eigenvalues = np.linalg.eigvalsh(covariance)
        assert eigenvalues.min() >= -1e-12 * eigenvalues.max() and eigenvalues.max() > 0
        assert np.abs(probe.tensions[stamp] - path.tensions[k]).max() < 1e-4
        assert np.all(stddevs[stamp] > 0)


def test_reset_makes_a_cold_start_and_a_far_initial_pose_is_recovered_from(domain_id):
    path = ground_truth_path(ROBOT, spiral(waypoints=40), default_tensions(ROBOT))
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        driver = rclpy_node(context, 'driver')
        joints_pub = driver.create_publisher(JointState, 'joint_states', 10)
        wrench_pub = driver.create_publisher(WrenchStamped, 'wrench', 10)
        initial_pub = driver.create_publisher(PoseWithCovarianceStamped, 'initial_pose', 10)
        reset = driver.create_client(Trigger, 'fk_node/reset')
        probe, infos = Probe(driver), {}
        driver.create_subscription(Float64MultiArray, 'solve_info', _info_by_stamp(infos), 100)
        for node in (fk, driver):
            executor.add_node(node)
        assert spin_until(executor, lambda: reset.service_is_ready() and all(
            p.get_subscription_count() for p in (joints_pub, wrench_pub, initial_pub,
                                                 fk.pose_pub, fk.info_pub)), timeout=20)

        def answer(i):
            stamp = Time(sec=60, nanosec=i * 10_000_000)
            wrench, joints = waypoint_messages(ROBOT, path, i, stamp)
            wrench_pub.publish(wrench)
            joints_pub.publish(joints)
            key = stamp_ns(stamp)
            assert spin_until(executor, lambda: key in probe.poses and key in infos,
                              timeout=10), i
            assert np.abs(probe.poses[key][1] - path.poses[i]).max() < 1e-6, i
            return infos[key]

        seeds, warm = STARTS.index(Start.SEEDS), STARTS.index(Start.WARM)
        first = answer(0)
        assert first['cold_start'] == 1.0 and first['start'] == seeds
        assert all(info['cold_start'] == 0.0 and info['start'] == warm
                   for info in (answer(i) for i in range(1, 5)))
        future = reset.call_async(Trigger.Request())
        assert spin_until(executor, future.done, timeout=10) and future.result().success
        after = answer(5)                                     # and right (answer checks)
        assert after['cold_start'] == 1.0 and after['start'] == seeds
        assert answer(6)['cold_start'] == 0.0
        # A seed 40 cm and 0.5 rad away from the truth: the next answer is still right.
        seed = PoseWithCovarianceStamped()
        seed.header.frame_id = 'cdpr_base'
        far = path.poses[7] + [0.4, -0.3, 0.2, 0.3, -0.2, 0.5]
        seed.pose.pose = pose_to_msg(far, Time(), 'cdpr_base').pose
        initial_pub.publish(seed)
        assert spin_until(executor, lambda: fk.counts['initial poses'] == 1, timeout=10)
        answer(7)
        assert all(answer(i)['cold_start'] == 0.0 for i in range(8, 11))


def test_diagnostics_warn_of_tensions_the_measurements_do_not_determine(domain_id, tmp_path):
    """Seven stiff cables (E0 A0 = 0.63 MN) and 50 um of length noise: the null space of
    the wrench matrix leaves the tensions to the cables' stretch, which the noise hides."""
    params, height = random_robot_parameters(7, 1)
    params.update({'robot.cable_young_modulus': 200e9, 'robot.cable_diameter': 0.002,
                   'noise.length_stddev': 5e-5})
    robot = robot_from_parameters(params)
    pose = np.array([0.05, -0.03, height - 1.5, 0.0, 0.0, 0.0])
    path = ground_truth_path(robot, pose[None], default_tensions(robot))
    with ros_context(domain_id) as (context, _):
        fk = FKNode(context=context, parameter_overrides=overrides(
            write_robot_yaml(tmp_path / 'robot.yaml', params)))
        fk._on_wrench(serialize_message(wrench_to_msg(path.wrenches[0], Time(sec=1),
                                                      'cdpr_base')))
        msg = JointState(name=list(robot.cable_names),
                         position=[float(v) for v in path.lengths[0]])
        msg.header.stamp = Time(sec=1)
        fk._on_joint_state(serialize_message(msg))
        fk._solve_pending()
        status = fk.diagnostic_status()
    values = {kv.key: kv.value for kv in status.values}
    assert fk.last_result.converged
    assert status.level == DiagnosticStatus.WARN, status.message
    assert 'not determined by the measurements' in status.message
    assert values['tensions not determined'] != 'none'
    assert values['tensions not determined'] in status.message
