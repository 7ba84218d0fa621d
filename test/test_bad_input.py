"""fk_node in its own process, fed every kind of bad input followed by good messages.

For each case the bad message(s) get a stamp of their own and a good message follows: no
pose may come for the bad stamp, the good one must be answered with the ground truth, and
the node must still run at the end, with every rejection counted in its diagnostics.
"""

import math
import os
import subprocess
import sys

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import load_robot_file
from cdpr_fk_ros.ros.conversions import msg_to_pose, stamp_ns, wrench_to_msg

from conftest import PAPER_YAML, ROOT
from ros_helpers import ros_context, spin_until

WRENCH_TIMEOUT = 0.3


def stamp_of(k):
    return Time(sec=1000 + k // 10, nanosec=(k % 10) * 100_000_000)


class Driver:
    """Publishes inputs for fk_node and records what comes back."""

    def __init__(self, context, robot, path):
        self.node = Node('bad_input_driver', context=context)
        self.robot, self.path = robot, path
        self.joints = self.node.create_publisher(JointState, 'joint_states', 10)
        self.wrench = self.node.create_publisher(WrenchStamped, 'wrench', 10)
        self.poses = {}
        self.diagnostics = []
        self.node.create_subscription(PoseStamped, 'pose', self._pose, 100)
        self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      lambda m: self.diagnostics.append(m), 10)
        self.waypoint = 0

    def _pose(self, msg):
        self.poses.setdefault(stamp_ns(msg.header.stamp), []).append(msg_to_pose(msg))

    def joint_state(self, stamp, lengths, names=None):
        msg = JointState(name=list(names or self.robot.cable_names),
                         position=[float(v) for v in lengths])
        msg.header.stamp = stamp
        return msg

    def send(self, stamp, lengths, wrench, names=None):
        if wrench is not None:
            self.wrench.publish(wrench_to_msg(wrench, stamp, 'cdpr_base'))
        self.joints.publish(self.joint_state(stamp, lengths, names))

    def good(self, k):
        i = self.waypoint
        self.waypoint += 1
        self.send(stamp_of(k), self.path.lengths[i], self.path.wrenches[i])
        return i


def test_every_bad_input_is_rejected_and_the_next_good_message_is_solved(domain_id):
    robot, _ = load_robot_file(PAPER_YAML)
    path = ground_truth_path(robot, spiral(waypoints=200), default_tensions(robot))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONPATH=str(ROOT))
    process = subprocess.Popen(
        [sys.executable, '-m', 'cdpr_fk_ros.ros.fk_node', '--ros-args', '--params-file',
         str(PAPER_YAML), '-p', f'wrench_timeout:={WRENCH_TIMEOUT}'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with ros_context(domain_id) as (context, executor):
            driver = Driver(context, robot, path)
            executor.add_node(driver.node)
            assert spin_until(executor, lambda: driver.joints.get_subscription_count() and
                              driver.wrench.get_subscription_count() and
                              driver.node.count_publishers('pose'), timeout=30)
            # The node may match its subscriptions after we see it: send until answered.
            k = 0
            while not driver.poses and k < 50:
                driver.good(k)
                spin_until(executor, lambda: driver.poses, timeout=0.5)
                k += 1
            assert driver.poses, 'fk_node never answered'
            driver.waypoint = 0
            driver.poses.clear()

            lengths, wrench = path.lengths[0], path.wrenches[0]
            names = list(robot.cable_names)
            previous = {}

            def repeat(stamp):
                driver.send(previous['stamp'], lengths, wrench)

            def backwards(stamp):
                earlier = previous['stamp']
                driver.send(Time(sec=earlier.sec - 1, nanosec=earlier.nanosec), lengths,
                            wrench)

            cases = {
                'nan length': lambda s: driver.send(s, [math.nan, *lengths[1:]], wrench),
                'inf length': lambda s: driver.send(s, [*lengths[:3], math.inf], wrench),
                'negative length': lambda s: driver.send(s, [-1.0, *lengths[1:]], wrench),
                'zero length': lambda s: driver.send(s, [0.0, *lengths[1:]], wrench),
                'absurd length': lambda s: driver.send(s, [1000.0, *lengths[1:]], wrench),
                'lengths no pose has': lambda s: driver.send(s, [0.2, 0.2, 3.0, 3.0],
                                                             wrench),
                'missing name': lambda s: driver.send(s, lengths[:3], wrench, names[:3]),
                'unknown name': lambda s: driver.send(s, lengths, wrench,
                                                      names[:3] + ['cable_9']),
                'duplicated name': lambda s: driver.send(s, lengths, wrench,
                                                         names[:3] + [names[0]]),
                'wrong count': lambda s: driver.send(s, lengths[:3], wrench, names),
                'nan wrench': lambda s: driver.send(s, lengths, [math.nan] * 6),
                'inf wrench': lambda s: driver.send(s, lengths, [0, 0, -math.inf, 0, 0, 0]),
                'absurd wrench': lambda s: driver.send(s, lengths, [0, 0, -1e9, 0, 0, 0]),
                'missing wrench': lambda s: driver.send(s, lengths, None),
                'stale wrench': lambda s: (
                    driver.wrench.publish(wrench_to_msg(wrench, Time(sec=s.sec - 5),
                                                        'cdpr_base')),
                    driver.joints.publish(driver.joint_state(s, lengths))),
                'repeated stamp': repeat,
                'stamp going backwards': backwards,
            }
            k += 1
            for name, send_bad in cases.items():
                bad_stamp = stamp_of(k)
                send_bad(bad_stamp)
                executor.spin_once(timeout_sec=0.01)
                good_stamp = stamp_of(k + 1)
                i = driver.good(k + 1)
                assert spin_until(executor, lambda: stamp_ns(good_stamp) in driver.poses,
                                  timeout=10), f'{name}: the next good message had no pose'
                pose = driver.poses[stamp_ns(good_stamp)][-1]
                assert np.abs(pose - path.poses[i]).max() < 1e-6, name
                if name not in ('repeated stamp', 'stamp going backwards'):
                    assert stamp_ns(bad_stamp) not in driver.poses, f'{name}: pose published'
                previous['stamp'] = good_stamp
                k += 2
            # Rejections that wait for a wrench come late: wait until all are counted.

            def diagnostics():
                if not driver.diagnostics:
                    return {}
                return {kv.key: kv.value for kv in driver.diagnostics[-1].status[0].values}

            assert spin_until(executor, lambda: diagnostics().get('rejected') == str(
                len(cases)), timeout=10), diagnostics()
            values = diagnostics()
            assert int(values['answered']) >= len(cases)
            # The two non-finite wrench messages themselves.
            assert int(values['wrench messages rejected']) == 2
            assert all(len(poses) == 1 for poses in driver.poses.values())
            assert len(driver.poses) == len(cases)
        assert process.poll() is None, 'fk_node died'
    finally:
        process.terminate()
        output = process.communicate(timeout=30)[0]
    for needle in ('must be finite', 'lengths must be > 0 m', 'lengths must be <=',
                   'lacks cable(s)', 'unknown cable name', 'more than once',
                   '4 names but 3 positions', 'wrench rejected: not finite',
                   'no wrench with its stamp', 'repeats', 'goes backwards',
                   'lengths cannot both hold', 'wrench components must be <='):
        assert needle in output, f'no log line with {needle!r}:\n{output}'


def test_an_invalid_parameters_file_stops_fk_node_at_start_naming_the_key(tmp_path,
                                                                          domain_id):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(PAPER_YAML.read_text().replace('robot.cable_diameter: 0.005',
                                                  'robot.cable_diameter: -0.005'))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONPATH=str(ROOT))
    done = subprocess.run(
        [sys.executable, '-m', 'cdpr_fk_ros.ros.fk_node', '--ros-args', '--params-file',
         str(bad)], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert 'robot.cable_diameter must be finite and > 0, got -0.005' in done.stderr
    done = subprocess.run(
        [sys.executable, '-m', 'cdpr_fk_ros.ros.fk_node', '--ros-args', '--params-file',
         str(PAPER_YAML), '-p', 'ufknn.predictor:=3'], env=env, capture_output=True,
        text=True, timeout=60)
    assert done.returncode == 2
    assert 'ufknn.predictor must be of type bool, got 3' in done.stderr
    # A misspelt robot key is refused too, by fk_node as by the bench.
    bad.write_text(PAPER_YAML.read_text().replace('robot.min_tension:', 'robot.min_tensoin:'))
    done = subprocess.run(
        [sys.executable, '-m', 'cdpr_fk_ros.ros.fk_node', '--ros-args', '--params-file',
         str(bad)], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert 'unknown key robot.min_tensoin' in done.stderr
    done = subprocess.run(
        [sys.executable, '-m', 'cdpr_fk_ros.bench', '--params', str(bad), '--path', 'x.csv',
         '--method', 'lm', '--out', str(tmp_path / 'o.csv')], env=env, capture_output=True,
        text=True, timeout=60)
    assert done.returncode == 2
    assert 'unknown key robot.min_tensoin' in done.stderr
