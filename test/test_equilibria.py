"""Slack cables, stability, plausible tensions and the choice among equilibria."""

import dataclasses

import numpy as np
import pytest
from scipy.optimize import least_squares, root

from cdpr_fk_ros.equilibrium import (CableState, potential_energy, relax,
                                     rotation_vector_matrix, stability_margin,
                                     stiffness_matrix)
from cdpr_fk_ros.estimator import seed_guesses, Status
from cdpr_fk_ros.kinematics import (actuated_lengths, elongated_lengths, homogenized_wrench,
                                    rotation_matrix, wrench_matrix)
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import (default_tensions, gravity_equilibrium, ground_truth_path,
                              sample_gravity_path, spiral)
from cdpr_fk_ros.residual import GeometricoStaticResidual

from cdpr_fk_ros.robot import robot_from_parameters

from conftest import random_robot, random_robot_parameters


def soft_robot(m, seed):
    """A random robot whose cables are soft enough (E0 A0 = 1 kN) for every stiffness term
    to show in a finite difference."""
    params, height = random_robot_parameters(m, seed)
    params['robot.cable_young_modulus'] = 1e3 / (np.pi * params['robot.cable_diameter'] ** 2
                                                 / 4)
    return robot_from_parameters(params), height


@pytest.mark.parametrize('m, seed', [(4, 1), (5, 2), (8, 3)])
def test_stiffness_is_the_finite_difference_hessian_of_the_energy(m, seed):
    robot, height = soft_robot(m, seed)
    rng = np.random.default_rng(seed)
    pose = np.array([0.1, -0.1, height - 1.5, 0.1, -0.2, 0.3])
    rotation = rotation_matrix(*pose[3:])
    actuated = elongated_lengths(robot, pose) * rng.uniform(0.95, 1.02, m)
    wrench = rng.normal(0.0, 10.0, 6)

    def energy(xi):
        # U in the chart [dp; theta]: the dead-load wrench's potential is linear there.
        state = CableState(robot, pose[:3] + xi[:3], rotation_vector_matrix(xi[3:]) @ rotation,
                           actuated)
        return state.energy() - wrench @ xi

    state = CableState(robot, pose[:3], rotation, actuated)
    assert state.taut.any() and not state.taut.all()      # both kinds of cable take part
    h = 1e-4
    eye = np.eye(6) * h
    gradient = np.array([(energy(e) - energy(-e)) / (2 * h) for e in eye])
    hessian = np.array([[(energy(a + b) - energy(a - b) - energy(b - a) + energy(-a - b))
                         / (4 * h * h) for b in eye] for a in eye])
    # The gradient of U is the unbalanced wrench W t - [f; tau] (Eq. 4).
    np.testing.assert_allclose(gradient, state.cable_wrench() - wrench,
                               atol=1e-6 * np.abs(gradient).max())
    np.testing.assert_allclose(stiffness_matrix(robot, pose, actuated), hessian,
                               atol=1e-5 * np.abs(hessian).max())
    # Slack cables pull with 0 N; taut ones by Eq. 2.
    assert np.all(state.tensions[~state.taut] == 0)
    np.testing.assert_allclose(state.tensions[state.taut], robot.axial_stiffness * (
        state.lengths / actuated - 1.0)[state.taut])


def unstable_root(robot, lengths, wrench, truth):
    """An all-taut root of the equations, away from the truth, as the package's first
    version reported it: least squares from the cold-start seeds."""
    problem = GeometricoStaticResidual(robot)
    target = problem.target(np.concatenate([lengths, wrench]))
    for guess in seed_guesses(robot, lengths, wrench):
        fit = least_squares(problem.residual, guess, jac=lambda y, t: problem.evaluate(y, t)[1],
                            method='lm', args=(target,), xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if 2 * fit.cost < 1e-20 and (fit.x[6:] > 0).all() and \
                np.abs(fit.x[:3] - truth[:3]).max() > 0.1:
            return fit.x
    return None


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_an_unstable_equilibrium_is_refused_even_as_a_warm_start(method, paper_robot):
    # No tension limit here: stability alone must refuse it.
    robot = dataclasses.replace(paper_robot, min_tension=0.0, max_tension=1e9)
    path = sample_gravity_path(robot, 8, slack=1, rng=np.random.default_rng(3))
    rows = [(i, unstable_root(robot, path.lengths[i], path.wrenches[i], path.poses[i]))
            for i in range(len(path))]
    rows = [(i, y) for i, y in rows if y is not None]
    assert rows, 'expected an all-taut root away from the truth on one of these rows'
    for i, unstable in rows:
        assert stability_margin(robot, unstable[:6], path.lengths[i]) < 0
        estimator = make_estimator(method, robot)
        estimator.seed(unstable)
        result = estimator.solve(path.lengths[i], path.wrenches[i])
        assert result.converged and result.recovered
        assert result.recovered_from is Status.UNSTABLE
        assert np.abs(result.pose - path.poses[i]).max() < 1e-6
        assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
        assert result.stability_margin > 0


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('case', ['paper', (5, 4)])
def test_cold_start_with_a_slack_cable_finds_the_true_pose(method, case, paper_robot):
    robot = paper_robot if case == 'paper' else random_robot(*case)[0]
    path = sample_gravity_path(robot, 6, slack=1, rng=np.random.default_rng(11))
    for i in range(len(path)):
        estimator = make_estimator(method, robot)
        result = estimator.solve(path.lengths[i], path.wrenches[i])
        assert result.converged, result.message
        assert np.abs(result.pose - path.poses[i]).max() < 1e-6
        assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
        slack = np.flatnonzero(path.tensions[i] == 0).tolist()
        assert result.slack == slack and np.all(result.tensions[slack] == 0.0)
        assert result.stability_margin > 0 and result.solutions >= 1


def hanging_pose(robot, lengths, taut, guess):
    """Ground truth by another route: the equations of a known set of taut cables (elastic
    lengths and statics under gravity), solved by scipy's hybrid Powell method."""
    goal = homogenized_wrench(robot, robot.gravity_wrench())

    def equations(z):
        pose, t = z[:6], z[6:]
        stretch = elongated_lengths(robot, pose)[taut] - lengths[taut] * (
            1.0 + t / robot.axial_stiffness)
        return np.concatenate([stretch / robot.characteristic_length,
                               (wrench_matrix(robot, pose)[:, taut] @ t - goal) / robot.weight])

    solution = root(equations, np.concatenate([guess[:6], guess[6:][taut]]), method='hybr',
                    options={'xtol': 1e-15})
    assert np.abs(equations(solution.x)).max() < 1e-12
    tensions = np.zeros(robot.m)
    tensions[taut] = solution.x[6:]
    return solution.x[:6], tensions


def slack_switch_path(robot, waypoints=24, extra=0.02):
    """Gravity equilibria along a line; cable_4 is paid out by ``extra`` (m) in the middle
    third. There the paper's platform swings until the longer cable_4 holds it again, at a
    lower tension, and cable_2 goes slack."""
    poses, tensions, lengths = [], [], []
    for k in range(waypoints):
        pose, t, success = gravity_equilibrium(
            robot, [-0.3 + 0.6 * k / (waypoints - 1), 0.2, 1.2, 0.0, 0.0, 0.0],
            np.ones(robot.m, dtype=bool))
        assert success and np.all(t > 0)
        actuated = actuated_lengths(robot, pose, t)
        if waypoints // 3 <= k < 2 * waypoints // 3:
            actuated[3] += extra
            taut = np.array([True, False, True, True])
            pose, t = hanging_pose(robot, actuated, taut, np.concatenate([pose, t]))
            assert np.all(t[taut] > 0)
            assert np.all(elongated_lengths(robot, pose)[~taut] < actuated[~taut])
        assert stability_margin(robot, pose, actuated) > 0
        poses.append(pose)
        tensions.append(t)
        lengths.append(actuated)
    return np.array(poses), np.array(tensions), np.array(lengths)


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_warm_start_carries_the_taut_set_and_lets_it_change(method, paper_robot):
    poses, tensions, lengths = slack_switch_path(paper_robot)
    estimator = make_estimator(method, paper_robot)
    slack_rows = []
    for i in range(len(poses)):
        result = estimator.solve(lengths[i], paper_robot.gravity_wrench())
        assert result.converged, result.message
        assert np.abs(result.pose - poses[i]).max() < 1e-6
        assert np.abs(result.tensions - tensions[i]).max() < 1e-4
        if result.slack:
            assert result.slack == [1] and result.tensions[1] == 0.0
            slack_rows.append(i)
        assert result.recovered == (i == 0)       # the switches need no cold start
    assert slack_rows == list(range(8, 16))


def test_tensions_outside_the_robot_limits_are_refused(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=4), default_tensions(paper_robot))
    for limits, names in (({'max_tension': 20.0}, ('cable_3', '25 N', 'robot.max_tension', '20')),
                          ({'min_tension': 16.0}, ('cable_1', '15 N', 'robot.min_tension', '16'))):
        robot = dataclasses.replace(paper_robot, **limits)
        for method in ('lm', 'ufknn'):
            result = make_estimator(method, robot).solve(path.lengths[0], path.wrenches[0])
            assert not result.converged
            assert Status.IMPLAUSIBLE_TENSION in (result.status, result.cause)
            # The message names the cable, its tension and the limit.
            assert all(name in result.message for name in names), result.message
    # Within the paper's 1-86 N the same measurement is solved.
    assert make_estimator('lm', paper_robot).solve(path.lengths[0], path.wrenches[0]).converged


def test_relax_descends_to_the_stable_equilibrium_with_a_slack_cable(paper_robot):
    path = sample_gravity_path(paper_robot, 3, slack=1, rng=np.random.default_rng(5))
    for i in range(len(path)):
        guess = next(seed_guesses(paper_robot, path.lengths[i], path.wrenches[i]))
        pose, tensions, _ = relax(paper_robot, path.lengths[i], path.wrenches[i], guess[:6])
        assert np.abs(pose - path.poses[i]).max() < 1e-5
        assert np.all(tensions[path.tensions[i] == 0] == 0)
        assert potential_energy(paper_robot, pose, path.lengths[i], path.wrenches[i]) <= \
            potential_energy(paper_robot, guess[:6], path.lengths[i], path.wrenches[i])


def top_heavy_robot(paper_robot):
    """The paper's robot with its cables tied 10 cm below P: hanging level, the platform
    is top-heavy, and it comes to rest tilted one way or the other."""
    points = paper_robot.attachment_points.copy()
    points[:, 2] = -0.1
    return dataclasses.replace(paper_robot, attachment_points=points)


TOP_HEAVY_LENGTHS = np.array([3.1, 3.0, 3.12, 2.98])


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_a_cold_start_reports_every_equilibrium_it_found_and_the_lowest(method, paper_robot):
    robot = top_heavy_robot(paper_robot)
    wrench = robot.gravity_wrench()
    result = make_estimator(method, robot).solve(TOP_HEAVY_LENGTHS, wrench)
    assert result.converged and result.solutions == 2 and result.stability_margin > 0
    # Every seed, relaxed and solved on its own: the distinct stable equilibria.
    energies = []
    for guess in seed_guesses(robot, TOP_HEAVY_LENGTHS, wrench):
        pose, tensions, _ = relax(robot, TOP_HEAVY_LENGTHS, wrench, guess[:6])
        estimator = make_estimator('lm', robot)
        estimator.seed(np.concatenate([pose, tensions]))
        other = estimator.solve(TOP_HEAVY_LENGTHS, wrench)
        if other.converged and not other.recovered:
            energy = potential_energy(robot, other.pose, TOP_HEAVY_LENGTHS, wrench)
            if all(abs(energy - e) > 1e-6 for e in energies):
                energies.append(energy)
    assert len(energies) == 2 and np.ptp(energies) > 0.01        # two, not one twice
    assert potential_energy(robot, result.pose, TOP_HEAVY_LENGTHS, wrench) == \
        pytest.approx(min(energies), abs=1e-9)


def test_the_check_reuses_the_last_residual_only_at_its_pose(paper_robot):
    estimator = make_estimator('ufknn', paper_robot, {})
    path = ground_truth_path(paper_robot, spiral(waypoints=3), default_tensions(paper_robot))
    result = estimator.solve(path.lengths[0], path.wrenches[0])
    problem, x = estimator.problem, np.concatenate([path.lengths[0], path.wrenches[0]])
    y = result.solution
    fresh = stiffness_matrix(paper_robot, y[:6], path.lengths[0])
    for evaluate in (problem.residual, problem.evaluate):
        evaluate(y, problem.target(x))
        np.testing.assert_allclose(problem.stiffness(y, x), fresh, rtol=1e-12,
                                   atol=1e-12 * np.abs(fresh).max())
    moved = y + 1e-3
    np.testing.assert_allclose(problem.stiffness(moved, x),
                               stiffness_matrix(paper_robot, moved[:6], path.lengths[0]),
                               rtol=1e-12, atol=1e-12 * np.abs(fresh).max())
