"""The equilibrium count and its completeness, the energy gap, the lowest-energy rule at a
cold start, and the branch watch of warm starts."""

import dataclasses
import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.serialization import serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from cdpr_fk_ros.branches import BranchWatch
from cdpr_fk_ros.equilibrium import potential_energy, relax
from cdpr_fk_ros.estimator import COMPLETE_HITS, drain, SEED_ORIENTATIONS, WIDE_ORIENTATIONS
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import sample_gravity_path
from cdpr_fk_ros.ros.contract import decode, SOLVE_INFO_FIELDS
from cdpr_fk_ros.ros.fk_node import FKNode

from conftest import PAPER_YAML
from ros_helpers import overrides, ros_context, spin_until
from test_equilibria import top_heavy_robot, TOP_HEAVY_LENGTHS


def tied_below(robot, bz):
    """The robot with its cables tied ``bz`` (m, < 0) below P: it hangs upside down."""
    points = robot.attachment_points.copy()
    points[:, 2] = bz
    return dataclasses.replace(robot, attachment_points=points)


LOW_LENGTHS = np.array([3.05, 3.22, 3.11, 3.30])


def independent_minima(robot, lengths, wrench, starts, seed):
    """Energies of the distinct stable, plausible equilibria that relax + LM reach from
    random positions and uniformly random rotations (not the cold start's seeds)."""
    rng = np.random.default_rng(seed)
    energies = []
    for _ in range(starts):
        rotation = Rotation.random(random_state=rng)
        position = rng.uniform([-1.0, -1.0, 0.2], [1.0, 1.0, 2.0])
        start = np.concatenate([position, rotation.as_euler('ZYX')[::-1]])
        pose, tensions, _ = relax(robot, lengths, wrench, start, max_iterations=200)
        estimator = make_estimator('lm', robot)
        estimator.seed(np.concatenate([pose, tensions]))
        result = estimator.solve(lengths, wrench)
        if result.converged and not result.recovered:
            energy = potential_energy(robot, result.pose, lengths, wrench)
            if all(abs(energy - e) > 1e-6 for e in energies):
                energies.append(energy)
    return sorted(energies)


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_a_cold_start_counts_the_flipped_equilibria_and_reports_the_lowest(
        method, paper_robot):
    robot = tied_below(paper_robot, -0.2)
    wrench = robot.gravity_wrench()
    result = make_estimator(method, robot).solve(LOW_LENGTHS, wrench)
    others = independent_minima(robot, LOW_LENGTHS, wrench, 20, seed=3)
    assert len(others) >= 2
    assert result.converged and result.recovered
    assert result.solutions >= len(others) or result.solutions_complete == 0
    energy = potential_energy(robot, result.pose, LOW_LENGTHS, wrench)
    assert energy == pytest.approx(others[0], abs=1e-6)          # the lowest
    assert abs(result.pose[3]) > 2.5                             # upside down
    assert result.energy_gap == pytest.approx(others[1] - others[0], abs=1e-6)
    assert result.branch_excess == 0.0


def test_complete_only_when_every_seed_ran_and_no_equilibrium_was_found_once(paper_robot):
    robot = tied_below(paper_robot, -0.2)
    estimator = make_estimator('lm', robot)
    x = np.concatenate([LOW_LENGTHS, robot.gravity_wrench()])
    target = estimator.problem.target(x)
    search = drain(estimator._equilibria(target, x))
    hits = [entry[2] for entry in search.found]
    assert search.tried == len(SEED_ORIENTATIONS) + len(WIDE_ORIENTATIONS)
    assert search.complete == (min(hits) >= COMPLETE_HITS)
    energies = [entry[1] for entry in search.found]
    assert energies == sorted(energies) and search.energy_gap == energies[1] - energies[0]
    # One seed alone: whatever it finds was found once, a lower bound.
    alone = drain(estimator._equilibria(target, x, orientations=[(math.pi, 0.0, 0.0)]))
    assert len(alone.found) == 1 and not alone.complete and math.isnan(alone.energy_gap)


def test_a_search_that_stopped_early_says_its_count_is_a_lower_bound(paper_robot):
    path = sample_gravity_path(paper_robot, 2, rng=np.random.default_rng(21))
    estimator = make_estimator('lm', paper_robot)
    result = estimator.solve(path.lengths[0], path.wrenches[0])
    assert result.converged and result.solutions == 1 and result.solutions_complete == 0
    assert np.abs(result.pose - path.poses[0]).max() < 1e-6 and math.isnan(result.energy_gap)
    # A warm start follows continuity: one solution, no count claimed.
    warm = estimator.solve(path.lengths[1], path.wrenches[1])
    assert warm.converged and not warm.recovered
    assert warm.solutions == 1 and warm.solutions_complete == 0 and math.isnan(warm.energy_gap)


def two_branches(robot):
    """The top-heavy robot's two equilibria at TOP_HEAVY_LENGTHS: (low, high) as
    (y, energy)."""
    estimator = make_estimator('lm', robot)
    x = np.concatenate([TOP_HEAVY_LENGTHS, robot.gravity_wrench()])
    search = drain(estimator._equilibria(estimator.problem.target(x), x))
    assert len(search.found) == 2
    return [(entry[0].y, entry[1]) for entry in search.found]


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_the_branch_watch_says_the_warm_branch_is_above_and_keeps_its_pose(
        method, paper_robot):
    robot = top_heavy_robot(paper_robot)
    wrench = robot.gravity_wrench()
    (low, low_energy), (high, high_energy) = two_branches(robot)
    for start, excess in ((high, high_energy - low_energy), (low, 0.0)):
        estimator = make_estimator(method, robot)
        # No time budget (share 1e9): a slice with every solve.
        estimator.watch = BranchWatch(robot, estimator.problem.mu, period=3, share=1e9)
        estimator.seed(start)
        results = []
        for _ in range(3000):
            results.append(estimator.solve(TOP_HEAVY_LENGTHS, wrench))
            if estimator.watch.watches:
                break
        assert estimator.watch.watches == 1
        assert all(r.converged and not r.recovered for r in results)
        # The pose stays the warm one throughout.
        assert max(np.abs(r.pose - start[:6]).max() for r in results) < 1e-7
        assert all(math.isnan(r.branch_excess) for r in results[:-1])
        assert estimator.watch.excess == pytest.approx(excess, abs=1e-6)
        following = estimator.solve(TOP_HEAVY_LENGTHS, wrench)
        assert following.branch_excess == estimator.watch.excess
        if excess > 0:
            assert np.abs(estimator.watch.lower_pose - low[:6]).max() < 1e-6
        else:
            assert estimator.watch.lower_pose is None
        # The next watch follows the equilibria the first found: one solve from each.
        for count in range(1, 20):
            estimator.solve(TOP_HEAVY_LENGTHS, wrench)
            if estimator.watch.watches == 2:
                break
        assert estimator.watch.watches == 2 and count <= 3 + 2 + 1
        assert estimator.watch.excess == pytest.approx(excess, abs=1e-6)


def test_the_watch_keeps_to_its_share_and_starts_when_the_margin_falls(paper_robot):
    robot = top_heavy_robot(paper_robot)
    wrench = robot.gravity_wrench()
    (_, _), (high, _) = two_branches(robot)
    estimator = make_estimator('lm', robot)
    # A share that one slice already exceeds: after it, no slice runs.
    estimator.watch = BranchWatch(robot, estimator.problem.mu, period=1, share=1e-12)
    estimator.seed(high)
    for _ in range(20):
        estimator.solve(TOP_HEAVY_LENGTHS, wrench)
    assert estimator.watch.running and estimator.watch.watches == 0
    spent = estimator.watch.watch_time
    estimator.solve(TOP_HEAVY_LENGTHS, wrench)
    assert estimator.watch.watch_time == spent
    # The margin trigger: never by period, but at the margin check after a cold start
    # whose margin the warm branch's is below (margin_drop just above 1: any margin below
    # the reference's).
    estimator = make_estimator('lm', robot)
    estimator.watch = BranchWatch(robot, estimator.problem.mu, period=10 ** 9,
                                  margin_every=4, margin_drop=1.0 + 1e-9, share=1e9)
    cold = estimator.solve(TOP_HEAVY_LENGTHS, wrench)
    assert cold.recovered and cold.branch_excess == 0.0
    estimator.seed(high)
    started = []
    for _ in range(8):
        result = estimator.solve(TOP_HEAVY_LENGTHS, wrench)
        started.append(estimator.watch.running or estimator.watch.watches > 0)
        assert result.stability_margin < cold.stability_margin
    assert started.index(True) == 3                  # the 4th warm solve


def test_the_node_warns_and_says_in_solve_info_that_the_branch_is_above(
        domain_id, paper_robot):
    robot = top_heavy_robot(paper_robot)
    (low, low_energy), (high, high_energy) = two_branches(robot)
    infos = []
    with ros_context(domain_id) as (context, executor):
        fk = FKNode(context=context, parameter_overrides=overrides(
            PAPER_YAML, wrench_source='gravity',
            robot__attachment_points=robot.attachment_points.ravel().tolist()))
        assert not fk.estimator.watch.inline        # the node runs slices when idle
        fk.estimator.watch = BranchWatch(robot, fk.estimator.problem.mu, period=3,
                                         share=1e9)
        fk.estimator.watch.inline = False
        probe = Node('probe', context=context)
        probe.create_subscription(Float64MultiArray, 'solve_info',
                                  lambda msg: infos.append(decode(msg, SOLVE_INFO_FIELDS)),
                                  1000)
        for node in (fk, probe):
            executor.add_node(node)
        # The node's callbacks are called here: wait until it knows of the subscription.
        assert spin_until(executor, lambda: fk.subscriber_count('solve_info'), timeout=20)
        fk.estimator.seed(high)
        msg = JointState(name=list(robot.cable_names),
                         position=[float(v) for v in TOP_HEAVY_LENGTHS])
        for k in range(1, 3001):
            msg.header.stamp = Time(sec=k)
            fk._on_joint_state(serialize_message(msg))
            fk._solve_pending()
            if fk.estimator.watch.watches and fk.last_result.branch_excess > 0:
                break
        result = fk.last_result
        assert result.converged and np.abs(result.pose - high[:6]).max() < 1e-7
        assert result.branch_excess == pytest.approx(high_energy - low_energy, abs=1e-6)
        status = fk.diagnostic_status()
        values = {kv.key: kv.value for kv in status.values}
        assert status.level == DiagnosticStatus.WARN
        assert 'above another stable one' in status.message
        assert float(values['branch watch: followed equilibrium above the lowest (J)']) == \
            pytest.approx(result.branch_excess, rel=1e-5)
        assert spin_until(executor, lambda: infos and infos[-1]['stamp_sec'] == k, timeout=20)
        assert infos[-1]['branch_excess'] == pytest.approx(result.branch_excess)
        assert infos[-1]['solutions'] == 1 and infos[-1]['solutions_complete'] == 0
        assert math.isnan(infos[0]['branch_excess'])


def test_after_a_cold_start_the_watch_follows_the_equilibria_it_found(paper_robot):
    robot = top_heavy_robot(paper_robot)
    wrench = robot.gravity_wrench()
    (low, low_energy), (high, high_energy) = two_branches(robot)
    estimator = make_estimator('lm', robot)
    estimator.watch = BranchWatch(robot, estimator.problem.mu, period=3, share=1e9)
    cold = estimator.solve(TOP_HEAVY_LENGTHS, wrench)
    assert cold.solutions == 2 and len(estimator.found_equilibria) == 2
    estimator.seed(high)                  # as if the robot had been on the other branch
    for count in range(1, 20):
        result = estimator.solve(TOP_HEAVY_LENGTHS, wrench)
        if estimator.watch.watches:
            break
    # Three warm solves, then one slice per branch and one to finish: no seed search.
    assert count <= 3 + 2 + 1 and np.abs(result.pose - high[:6]).max() < 1e-7
    assert estimator.watch.excess == pytest.approx(high_energy - low_energy, abs=1e-6)
