"""UFKNN over many loops of a path: no drift, a reset that is a fresh start, a healthy save."""

import re

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import load_robot_file
from cdpr_fk_ros.ros.contract import decode, SOLVE_INFO_FIELDS
from cdpr_fk_ros.ros.conversions import JointStateReader, msg_to_pose, stamp_ns
from cdpr_fk_ros.ros.fk_node import FKNode
from cdpr_fk_ros.ros.winch_sim import WinchSim
from cdpr_fk_ros.ufknn import SATURATED_SHARE, UFKNNEstimator

from conftest import PAPER_YAML, random_robot
from ros_helpers import overrides, ros_context, spin_until

PASSES = 40


def looped_spiral(case):
    """The robot and its 50-waypoint spiral: the paper's, or one of a robot no other test
    has (random_robot(4, 13)), whose spiral fits its frame."""
    if case == 'paper':
        return load_robot_file(PAPER_YAML)[0], spiral()
    robot, height = random_robot(4, 13)
    return robot, spiral(radius=0.4, z_start=0.35 * height, z_end=0.65 * height)


def exact(result, path, k):
    error = np.abs(result.y - np.concatenate([path.poses[k], path.tensions[k]]))
    return bool(result.converged and error[:3].max() <= 1e-6 and error[3:6].max() <= 1e-6
                and error[6:].max() <= 1e-4)


def trend(iterations):
    """Median iterations of the last 5 passes over that of passes 2-5 (rows: passes)."""
    iterations = np.asarray(iterations)
    return np.median(iterations[-5:]) / np.median(iterations[1:5])


@pytest.mark.parametrize('case', ['paper', 'random 13'])
def test_a_spiral_played_in_a_loop_does_not_drift(case):
    robot, poses = looped_spiral(case)
    path = ground_truth_path(robot, poses, default_tensions(robot))
    estimator = UFKNNEstimator(robot)
    iterations = np.zeros((PASSES, len(path)), dtype=int)
    for n in range(PASSES):
        for k in range(len(path)):
            result = estimator.solve(path.lengths[k], path.wrenches[k])
            assert exact(result, path, k), (n, k, result.message)
            iterations[n, k] = result.iterations
    # Before the fix: 5-7 iterations, then 42 from the 16th pass on (the paper's robot).
    assert trend(iterations) <= 1.5, iterations
    health = estimator.health()
    # Each return to the start is a jump: a new segment of the predictor's history.
    assert health['segments'] == PASSES - 1, health
    assert health['saturated_share'] <= SATURATED_SHARE, health
    assert health['iterations_recent'] <= 1.5 * np.mean(iterations[1:5]), health


def test_a_saturated_network_heals_and_saves_its_healthy_state(tmp_path, paper_robot):
    path = ground_truth_path(paper_robot, spiral(), default_tensions(paper_robot))
    estimator = UFKNNEstimator(paper_robot)
    for k in range(10):
        assert exact(estimator.solve(path.lengths[k], path.wrenches[k]), path, k)
    fresh = UFKNNEstimator(paper_robot).net
    # What drift does: every hidden unit pushed off (sigma ~ 3e-4).
    estimator.net.bias[:] = -8.0
    estimator.save(tmp_path / 'w.npz')
    with np.load(tmp_path / 'w.npz') as saved:
        # The file holds the fresh weights anchored at the last solution, not the drifted.
        np.testing.assert_array_equal(saved['B'], fresh.bias)
        np.testing.assert_array_equal(saved['W'], fresh.weights)
        np.testing.assert_array_equal(saved['offset'], estimator.last)
    restarted = UFKNNEstimator(paper_robot)
    restarted.load(tmp_path / 'w.npz')
    result = restarted.solve(path.lengths[10], path.wrenches[10])
    assert exact(result, path, 10) and not result.recovered
    iterations = []
    for k in range(10, 30):
        result = estimator.solve(path.lengths[k], path.wrenches[k])
        assert exact(result, path, k), (k, result.message)
        iterations.append(result.iterations)
    health = estimator.health()
    assert health['anchors'] >= 1 and health['saturated_share'] <= SATURATED_SHARE, health
    assert np.abs(estimator.net.bias).max() < 1.0
    assert np.median(iterations) <= 8, iterations


def test_reset_returns_to_the_state_of_a_fresh_start(paper_robot):
    path = ground_truth_path(paper_robot, spiral(), default_tensions(paper_robot))
    used = UFKNNEstimator(paper_robot)
    for _ in range(3):
        for k in range(len(path)):
            used.solve(path.lengths[k], path.wrenches[k])
    used.net.bias[:] = -8.0
    used.reset()
    fresh = UFKNNEstimator(paper_robot)
    for k in range(len(path)):
        a = used.solve(path.lengths[k], path.wrenches[k])
        b = fresh.solve(path.lengths[k], path.wrenches[k])
        assert np.array_equal(a.y, b.y) and a.iterations == b.iterations, k
    for key, value in fresh.net.state().items():
        np.testing.assert_array_equal(used.net.state()[key], value, err_msg=key)


def test_fk_node_following_the_sim_in_a_loop_keeps_its_pace(domain_id):
    """winch_sim loop:=true through fk_node over DDS, 40 passes of the paper's spiral."""
    robot, _ = load_robot_file(PAPER_YAML)
    path = ground_truth_path(robot, spiral(), default_tensions(robot))
    total = PASSES * len(path)
    rate = 200.0
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(PAPER_YAML))
        sim = WinchSim(context=context, parameter_overrides=overrides(
            PAPER_YAML, loop=True, rate=rate, wait_for_subscribers=1))
        probe = Node('probe', context=context)
        reader = JointStateReader(robot.cable_names)
        poses, tensions, infos = {}, {}, {}
        probe.create_subscription(PoseStamped, 'pose', lambda m: poses.__setitem__(
            stamp_ns(m.header.stamp), msg_to_pose(m)), 100)
        probe.create_subscription(JointState, 'cable_tensions', lambda m: tensions.__setitem__(
            stamp_ns(m.header.stamp), reader.values(m, m.effort)), 100)

        def on_info(msg):
            info = decode(msg, SOLVE_INFO_FIELDS)
            infos[int(info['stamp_sec']) * 10 ** 9 + int(info['stamp_nanosec'])] = info
        probe.create_subscription(Float64MultiArray, 'solve_info', on_info, 100)
        for node in (fk, probe):
            executor.add_node(node)
        assert spin_until(executor, lambda: fk.pose_pub.get_subscription_count() and
                          fk.cable_tensions_pub.get_subscription_count() and
                          fk.info_pub.get_subscription_count() and
                          sim.joint_pub.get_subscription_count() and
                          sim.wrench_pub.get_subscription_count(), timeout=20)
        executor.add_node(sim)
        assert spin_until(executor, lambda: sim.index >= total, timeout=total / rate * 6 + 30)
        sim.timer.cancel()
        start = sim.start.nanoseconds
        last = start + int(round((total - 1) * 1e9 / rate))
        # Every waypoint is answered (or counted as skipped stale): wait for the last one.
        assert spin_until(executor, lambda: max(infos, default=0) >= last and
                          max(poses, default=0) >= last, timeout=30)
        health = fk.estimator.health()
        status = {v.key: v.value for v in fk.diagnostic_status().values}
    assert status['network segments'] == str(health['segments'])
    iterations = [[] for _ in range(PASSES)]
    for stamp, info in infos.items():
        index = int(round((stamp - start) * rate / 1e9))
        assert info['converged'] == 1.0, index
        iterations[index // len(path)].append(info['iterations'])
    # Every output that arrived is the truth's.
    for stamp in set(poses) | set(tensions):
        k = int(round((stamp - start) * rate / 1e9)) % len(path)
        if stamp in poses:
            assert np.abs(poses[stamp] - path.poses[k]).max() <= 1e-6, stamp
        if stamp in tensions:
            assert np.abs(tensions[stamp] - path.tensions[k]).max() <= 1e-4, stamp
    # Most waypoints are solved and their outputs received (on a loaded machine the node may
    # skip a few stale measurements, the probe miss a few messages).
    assert min(len(infos), len(poses), len(tensions)) >= 0.8 * total, (len(infos), len(poses))
    medians = [np.median(i) for i in iterations]
    assert np.median(medians[-5:]) <= 1.5 * np.median(medians[1:5]), medians
    assert health['saturated_share'] <= SATURATED_SHARE, health


def test_the_loop_bench_reports_the_trend_and_the_health(capsys):
    from cdpr_fk_ros.loop_bench import main
    assert main(['--params', str(PAPER_YAML), '--passes', '6']) == 0
    out = capsys.readouterr().out
    assert re.search(r'iterations: passes 2-5 median [\d.]+, last 5 median [\d.]+, ratio', out)
    assert 'rows within 1e-6 m, 1e-6 rad and 1e-4 N of the truth: 300/300' in out
    assert 'segments 5' in out and 'saturated_share' in out
    with pytest.raises(SystemExit):
        main(['--params', str(PAPER_YAML), '--passes', '3'])


def test_a_gap_or_an_early_stamp_is_not_a_jump_but_a_return_to_the_start_is(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=400), default_tensions(paper_robot))
    # 20 ms apart; waypoint 50 stamped 2 ms after 49; 40 waypoints skipped (a gap in time
    # as well); then back to the start, 20 ms after the last.
    played = [(i, 0.02 * i) for i in range(100)] + [(i, 0.02 * i) for i in range(140, 200)]
    played[50] = (50, 0.02 * 49 + 0.002)
    played += [(i, 0.02 * (200 + i)) for i in range(3)]
    estimator = UFKNNEstimator(paper_robot)
    for n, (i, stamp) in enumerate(played):
        result = estimator.solve(path.lengths[i], path.wrenches[i], stamp)
        assert exact(result, path, i), i
        assert estimator.health()['segments'] == (n >= len(played) - 3), (n, i)
