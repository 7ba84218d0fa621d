"""The lifecycle fk_node, driven over DDS: configure, activate, answer, deactivate, cleanup."""

from geometry_msgs.msg import PoseStamped, WrenchStamped
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import load_robot_file
from cdpr_fk_ros.ros.conversions import msg_to_pose, stamp_ns
from cdpr_fk_ros.ros.managed import ManagedFKNode

from builtin_interfaces.msg import Time
from conftest import PAPER_YAML
from ros_helpers import overrides, ros_context, spin_until, waypoint_messages

ROBOT, _ = load_robot_file(PAPER_YAML)


class Manager:
    """What a launch system does: lifecycle services over DDS, inputs, outputs."""

    def __init__(self, context, executor):
        self.node = Node('manager', context=context)
        self.executor = executor
        self.change = self.node.create_client(ChangeState, 'fk_node/change_state')
        self.get = self.node.create_client(GetState, 'fk_node/get_state')
        self.joints = self.node.create_publisher(JointState, 'joint_states',
                                                 qos_profile_sensor_data)
        self.wrench = self.node.create_publisher(WrenchStamped, 'wrench',
                                                 qos_profile_sensor_data)
        self.poses = {}
        self.node.create_subscription(PoseStamped, 'pose', lambda m: self.poses.__setitem__(
            stamp_ns(m.header.stamp), msg_to_pose(m)), 10)
        executor.add_node(self.node)

    def call(self, client, request):
        assert client.wait_for_service(timeout_sec=20)
        future = client.call_async(request)
        assert spin_until(self.executor, future.done, timeout=20)
        return future.result()

    def transition(self, transition_id):
        return self.call(self.change, ChangeState.Request(
            transition=Transition(id=transition_id))).success

    def state(self):
        return self.call(self.get, GetState.Request()).current_state.id

    def send(self, path, i, stamp):
        wrench, joints = waypoint_messages(ROBOT, path, i, stamp)
        self.wrench.publish(wrench)
        self.joints.publish(joints)


def test_lifecycle_fk_node_configures_answers_only_when_active_and_forgets(domain_id):
    path = ground_truth_path(ROBOT, spiral(waypoints=40), default_tensions(ROBOT))
    with ros_context(domain_id) as (context, executor):
        fk = ManagedFKNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        executor.add_node(fk)
        manager = Manager(context, executor)
        assert manager.state() == State.PRIMARY_STATE_UNCONFIGURED
        # Nothing subscribed yet (asked of the node itself: another run on the same domain
        # may have subscribers of its own).
        assert not fk.configured and not any(
            sub.topic_name.endswith('joint_states') for sub in fk.subscriptions)

        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.state() == State.PRIMARY_STATE_INACTIVE
        assert fk.robot.m == 4
        # The node publishes once it knows of the subscription (its matched event).
        assert spin_until(executor, lambda: manager.joints.get_subscription_count()
                          and manager.wrench.get_subscription_count()
                          and manager.node.count_publishers('pose')
                          and fk.subscriber_count('pose'), timeout=20)

        def answered_or_ignored(i, answered):
            """Send waypoint i until fk_node has taken a JointState (answered or not)."""
            stamp = Time(sec=100 + i)
            seen = fk.counts['received'] + fk.counts['ignored inactive']
            for _ in range(20):
                manager.send(path, i, stamp)
                if spin_until(executor, lambda: fk.counts['received']
                              + fk.counts['ignored inactive'] > seen, timeout=0.5):
                    break
            if answered:
                assert spin_until(executor, lambda: stamp_ns(stamp) in manager.poses, 10)
            return stamp_ns(stamp)

        # Inactive: taken and ignored, nothing solved.
        answered_or_ignored(0, answered=False)
        assert fk.counts['ignored inactive'] >= 1 and fk.counts['answered'] == 0

        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        assert manager.state() == State.PRIMARY_STATE_ACTIVE
        for i in range(1, 4):
            stamp = answered_or_ignored(i, answered=True)
            assert np.abs(manager.poses[stamp] - path.poses[i]).max() < 1e-6
        answered = fk.counts['answered']
        assert answered >= 3

        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        assert manager.state() == State.PRIMARY_STATE_INACTIVE
        ignored = fk.counts['ignored inactive']
        stamp = answered_or_ignored(10, answered=False)
        assert fk.counts['ignored inactive'] > ignored
        assert fk.counts['answered'] == answered and stamp not in manager.poses

        assert manager.transition(Transition.TRANSITION_CLEANUP)
        assert manager.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert not fk.configured and not hasattr(fk, 'robot') and not hasattr(fk, 'estimator')
        assert spin_until(executor, lambda: not manager.joints.get_subscription_count()
                          and not manager.node.count_publishers('pose'), timeout=20)

        # Configured again from the same parameters, it answers again, from a cold start.
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        assert spin_until(executor, lambda: manager.joints.get_subscription_count()
                          and fk.subscriber_count('pose'), 20)
        stamp = answered_or_ignored(20, answered=True)
        assert np.abs(manager.poses[stamp] - path.poses[20]).max() < 1e-6
        assert fk.counts['answered'] >= 1 and fk.last_result.recovered


def test_lifecycle_configure_fails_on_an_invalid_robot_and_stays_unconfigured(domain_id):
    with ros_context(domain_id) as (context, executor):
        params = [p for p in overrides(PAPER_YAML) if p.name != 'robot.platform_mass']
        params.append(Parameter('robot.platform_mass', value=-1.0))
        fk = ManagedFKNode(context=context, parameter_overrides=params)
        executor.add_node(fk)
        manager = Manager(context, executor)
        assert not manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert not fk.configured
        assert not any(p.topic_name.endswith('/pose') for p in fk.publishers)


def test_lifecycle_cleanup_flushes_and_closes_the_calibration_log(domain_id, tmp_path):
    log = tmp_path / 'log.csv'
    path = ground_truth_path(ROBOT, spiral(waypoints=3), default_tensions(ROBOT))
    with ros_context(domain_id) as (context, executor):
        fk = ManagedFKNode(context=context, parameter_overrides=overrides(
            PAPER_YAML, max_age=0.0, log_file=str(log)))
        executor.add_node(fk)
        manager = Manager(context, executor)
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert log.read_text().count('\n') == 1                  # the header, at configure
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        assert spin_until(executor, lambda: manager.joints.get_subscription_count() and
                          manager.wrench.get_subscription_count()
                          and fk.subscriber_count('pose'), timeout=20)
        for i in range(len(path)):
            manager.send(path, i, Time(sec=50 + i))
            assert spin_until(executor, lambda: len(manager.poses) > i, timeout=20)
        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        assert manager.transition(Transition.TRANSITION_CLEANUP)
        assert fk.log is None
        lines = log.read_text().splitlines()
        assert len(lines) == 1 + len(path)
        # A configure after cleanup appends to the same file under the same header.
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert fk.log is not None and fk.log.path == str(log)
