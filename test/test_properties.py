"""Property-based tests: whatever arrives, nothing raises and no bad pose goes out."""

import itertools
import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, WrenchStamped
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from cdpr_fk_ros.estimator import SolveResult
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import load_robot_file, RobotDescriptionError, robot_from_parameters
from cdpr_fk_ros.ros.fk_node import FKNode
from cdpr_fk_ros.ros.contract import decode, POSE, SOLVE_INFO, SOLVE_INFO_FIELDS

from conftest import PAPER_YAML, random_robot_parameters
from ros_helpers import overrides, ros_context

ROBOT, _ = load_robot_file(PAPER_YAML)
PATH = ground_truth_path(ROBOT, spiral(waypoints=20), default_tensions(ROBOT))
NAMES = list(ROBOT.cable_names)
_EXAMPLE_START = itertools.count(1000, 10)

wild_floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                        st.floats(-5.0, 10.0), st.sampled_from([0.0, -0.0, 1e308, -1e-300]))


@st.composite
def joint_states(draw):
    i = draw(st.integers(0, len(PATH) - 1))
    names = draw(st.one_of(st.just(NAMES), st.permutations(NAMES),
                           st.lists(st.sampled_from(NAMES + ['other', '']), max_size=6)))
    if draw(st.booleans()):
        lengths = {n: float(v) for n, v in zip(NAMES, PATH.lengths[i])}
        noise = draw(st.floats(-0.05, 0.05))
        positions = [lengths.get(n, 1.0) + noise for n in names]
    else:
        positions = draw(st.lists(wild_floats, min_size=len(names), max_size=len(names)))
    if draw(st.booleans()):
        positions = positions[:draw(st.integers(0, len(positions)))]
    return i, names, positions


@st.composite
def events(draw):
    kind = draw(st.sampled_from(['joint', 'wrench', 'both']))
    # Seconds after the example's start: stamps may repeat and go back within an example.
    stamp = (draw(st.integers(0, 5)), draw(st.sampled_from([0, 5, 10 ** 8])))
    i, names, positions = draw(joint_states())
    if draw(st.booleans()):
        wrench = [float(v) for v in PATH.wrenches[i]]
    else:
        wrench = draw(st.lists(wild_floats, min_size=6, max_size=6))
    return kind, stamp, names, positions, wrench


class Recorder:
    def __init__(self, node):
        self.node = node
        self.poses = []
        self.infos = []
        # As if somebody subscribed: the node builds only what is subscribed (it keeps
        # each output's count from its publisher's matched events).
        for topic in (POSE, SOLVE_INFO):
            node._subscribed[topic] = 1
        node.pose_pub.publish = self._pose
        node.info_pub.publish = lambda msg: self.infos.append(
            decode(msg, SOLVE_INFO_FIELDS))

    def _pose(self, data):
        # The node publishes the pose serialized (its own writer).
        result = self.node.last_result
        self.poses.append((deserialize_message(data, PoseStamped), result))


@pytest.fixture(scope='module')
def fk(request):
    with ros_context(150 + request.config.getoption('verbose', 0)) as (context, _):
        node = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        yield node, Recorder(node)


@settings(max_examples=300, deadline=None, suppress_health_check=[
    HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(events(), min_size=1, max_size=6))
def test_no_callback_raises_and_no_unflagged_or_nonfinite_pose_is_published(fk, sequence):
    node, recorder = fk
    before = len(recorder.poses)
    start = next(_EXAMPLE_START)
    for kind, (seconds, nanoseconds), names, positions, wrench in sequence:
        stamp = Time(sec=start + seconds, nanosec=nanoseconds)
        if kind in ('wrench', 'both'):
            msg = WrenchStamped()
            msg.header.stamp = stamp
            (msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z,
             msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z) = wrench
            node._on_wrench(serialize_message(msg))
        if kind in ('joint', 'both'):
            msg = JointState(name=names, position=positions)
            msg.header.stamp = stamp
            node._on_joint_state(serialize_message(msg))
    while node.scheduler.pending:
        node._solve_pending()
    node._expire()
    for msg, result in recorder.poses[before:]:
        p, o = msg.pose.position, msg.pose.orientation
        values = [p.x, p.y, p.z, o.x, o.y, o.z, o.w]
        assert all(math.isfinite(v) for v in values)
        assert abs(o.x ** 2 + o.y ** 2 + o.z ** 2 + o.w ** 2 - 1.0) < 1e-9
        assert result.converged and np.all(np.isfinite(result.y))
        assert np.all(result.tensions >= 0)
    for info in recorder.infos:
        # A converged solve is a stable equilibrium: its margin is positive.
        assert info['converged'] == 0.0 or info['stability_margin'] > 0.0
    # Every JointState is answered, rejected (failed solves included), skipped as stale or
    # still waiting for its wrench: none is lost silently.
    counts = node.counts
    assert counts['received'] == counts['answered'] + counts['rejected'] + len(
        node.scheduler.pairing) + counts['skipped stale']


def test_the_recorder_sees_what_the_node_publishes(fk):
    """The property above checks what was published: a waypoint sent as the examples send
    them is published and recorded (were the node's outputs not subscribed, it would build
    nothing, and the property would hold vacuously)."""
    node, recorder = fk
    poses, infos = len(recorder.poses), len(recorder.infos)
    stamp = Time(sec=next(_EXAMPLE_START) + 100)
    wrench = WrenchStamped()
    wrench.header.stamp = stamp
    (wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z,
     wrench.wrench.torque.x, wrench.wrench.torque.y, wrench.wrench.torque.z) = (
        float(v) for v in PATH.wrenches[3])
    joints = JointState(name=NAMES, position=[float(v) for v in PATH.lengths[3]])
    joints.header.stamp = stamp
    node._on_wrench(serialize_message(wrench))
    node._on_joint_state(serialize_message(joints))
    while node.scheduler.pending:
        node._solve_pending()
    assert len(recorder.poses) == poses + 1 and len(recorder.infos) == infos + 1
    msg, result = recorder.poses[-1]
    assert recorder.infos[-1]['converged'] == 1.0 and result.converged
    p = msg.pose.position
    assert np.abs(np.array([p.x, p.y, p.z]) - PATH.poses[3][:3]).max() < 1e-6


robot_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(),
                         st.text(max_size=3), st.none(), st.booleans(),
                         st.lists(st.floats(-3, 3), max_size=14))


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from(list(random_robot_parameters(4, 0)[0])),
                       robot_values, max_size=4), st.integers(3, 6), st.integers(0, 1000))
def test_any_robot_file_either_loads_or_is_refused_with_a_description_error(
        changes, m, seed):
    params, height = random_robot_parameters(m, seed)
    params.update(changes)
    try:
        robot = robot_from_parameters(params)
    except RobotDescriptionError as error:
        assert str(error).startswith('robot.')
        return
    estimator = make_estimator('ufknn', robot)
    result = estimator.solve(np.full(robot.m, height * 0.8), robot.gravity_wrench())
    assert isinstance(result, SolveResult)
    if result.converged:
        assert np.all(np.isfinite(result.y)) and np.all(result.tensions >= 0)
    else:
        assert result.message
