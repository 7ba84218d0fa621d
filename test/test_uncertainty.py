"""The noise model and the covariance of a solution: first order, and calibrated."""

import numpy as np
import pytest

from cdpr_fk_ros.kinematics import balanced_wrench
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import ground_truth_path, sample_gravity_path, spiral
from cdpr_fk_ros.robot import noise_from_parameters, RobotDescriptionError, robot_from_parameters
from cdpr_fk_ros.uncertainty import (solution_covariance, standard_deviations,
                                     taut_tensions, undetermined_tensions)

from conftest import random_robot_parameters

NOISE = {'noise.length_stddev': 5e-5, 'noise.force_stddev': 0.1, 'noise.torque_stddev': 0.01}


def noisy_run(robot, params, method, waypoints):
    """z = (estimate - truth) / sd over a noisy spiral, drawn with the declared noise."""
    height = robot.exit_points[:, 2].min()
    poses = spiral(center=(0.05, -0.05), radius=0.3, z_start=height - 1.8,
                   z_end=height - 1.0, turns=1.0, waypoints=waypoints,
                   orientation=(0.05, -0.04, 0.1))
    path = ground_truth_path(robot, poses, np.full(robot.m, 1.4 * robot.weight / robot.m))
    noise = noise_from_parameters(params, robot)
    rng = np.random.default_rng(7)
    lengths = path.lengths + rng.normal(0.0, 1.0, path.lengths.shape) * noise.length_stddev
    wrenches = path.wrenches + rng.normal(0.0, 1.0, path.wrenches.shape) * np.repeat(
        [noise.force_stddev, noise.torque_stddev], 3)
    estimator = make_estimator(method, robot, params)
    z = []
    for i in range(waypoints):
        result = estimator.solve(lengths[i], wrenches[i])
        assert result.converged, result.message
        covariance = solution_covariance(estimator.problem, result,
                                         np.concatenate([lengths[i], wrenches[i]]),
                                         noise.covariance())
        assert np.allclose(covariance, covariance.T)
        assert np.linalg.eigvalsh(covariance).min() > -1e-12 * np.abs(covariance).max()
        truth = np.concatenate([path.poses[i], path.tensions[i]])
        z.append((result.y - truth) / standard_deviations(covariance))
    return np.sqrt(np.mean(np.array(z) ** 2, axis=0))


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('m, seed, catenary', [(4, 41, False), (6, 42, False), (4, 43, True)])
def test_the_covariance_is_calibrated(method, m, seed, catenary):
    params, _ = random_robot_parameters(m, seed)
    params.update(NOISE)
    if catenary:
        params.update({'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': 0.2})
    robot = robot_from_parameters(params)
    rms = noisy_run(robot, params, method, 150)
    # 150 waypoints: each RMS is within about 0.1 of 1 (a wrong covariance is off by far).
    assert np.all((rms > 0.75) & (rms < 1.3)), rms


def test_a_slack_cable_has_no_variance_and_a_known_wrench_none_either(paper_robot):
    path = sample_gravity_path(paper_robot, 2, slack=1, rng=np.random.default_rng(9))
    noise = noise_from_parameters(NOISE, paper_robot)
    estimator = make_estimator('lm', paper_robot)
    for i in range(len(path)):
        result = estimator.solve(path.lengths[i], path.wrenches[i])
        x = np.concatenate([path.lengths[i], path.wrenches[i]])
        known = solution_covariance(estimator.problem, result, x, noise.covariance(True))
        sensed = solution_covariance(estimator.problem, result, x, noise.covariance())
        slack = 6 + np.array(result.slack)
        assert np.all(known[slack] == 0) and np.all(sensed[slack] == 0)
        # Far from the slack boundary (2-8 cm of slack): the conditional linearization.
        np.testing.assert_array_equal(sensed, solution_covariance(
            estimator.problem, result, x, noise.covariance(), boundary=False))
        assert np.all(np.diag(sensed) >= np.diag(known) - 1e-18)
        assert np.all(np.diag(known)[:6] > 0)


def test_noise_parameters_are_checked(paper_robot):
    noise = noise_from_parameters({}, paper_robot)
    assert np.all(noise.length_stddev == 1e-5) and noise.force_stddev == 0.1
    per_cable = noise_from_parameters({'noise.length_stddev': [1e-5, 2e-5, 3e-5, 4e-5]},
                                      paper_robot)
    np.testing.assert_array_equal(np.diag(per_cable.covariance())[:4],
                                  np.array([1e-5, 2e-5, 3e-5, 4e-5]) ** 2)
    for params, message in (({'noise.length_stddev': -1.0}, 'finite numbers >= 0'),
                            ({'noise.length_stddev': [1e-5, 2e-5]}, '1 or m = 4 values'),
                            ({'noise.force_stddev': [0.1, 0.2]}, 'must be one number'),
                            ({'noise.torque_stddev': 'big'}, 'finite numbers >= 0')):
        with pytest.raises(RobotDescriptionError, match=message):
            noise_from_parameters(params, paper_robot)


def near_boundary_case():
    """A 7-cable robot of stiff cables (E0 A0 = 0.63 MN, 50 um of length noise) at a pose
    where two cables carry 3.0 and 3.7 N, against a tension sd of 7-9 N: a third of the
    noisy measurements make a cable slack."""
    params, height = random_robot_parameters(7, 1)
    params.update({'robot.cable_young_modulus': 200e9, 'robot.cable_diameter': 0.002,
                   'noise.length_stddev': 5e-5})
    robot = robot_from_parameters(params)
    pose = np.array([0.05, -0.03, height - 1.5, 0.02, -0.03, 0.05])
    # The tensions move along the wrench matrix's null space until cable 3 carries 3 N.
    matrix = np.array([balanced_wrench(robot, pose, e) for e in np.eye(robot.m)]).T
    null = np.linalg.svd(matrix)[2][-1]
    tensions = np.full(robot.m, 1.4 * robot.weight / robot.m)
    tensions += (3.0 - tensions[2]) / null[2] * null
    path = ground_truth_path(robot, pose[None], tensions)
    x = np.concatenate([path.lengths[0], path.wrenches[0]])
    return robot, params, np.concatenate([pose, tensions]), x


def solve_seeded(estimator, x, seed):
    estimator.seed(seed)
    m = estimator.robot.m
    return estimator.solve(x[:m], x[m:])


@pytest.mark.parametrize('slack', [False, True])
def test_near_the_slack_boundary_the_covariance_is_the_monte_carlo_one(slack):
    """The covariance is the second moment, about the estimate, of the truth given the
    estimate when its cables are taut: Monte Carlo with the estimator itself, measurements
    drawn about the estimate's, kept when every cable is taut."""
    robot, params, truth, x = near_boundary_case()
    noise = noise_from_parameters(params, robot)
    covariance = noise.covariance()
    estimator = make_estimator('lm', robot, params)
    rng = np.random.default_rng(3)
    if slack:
        # A noisy measurement that the estimate holds one cable slack for, less than 5 N
        # from taut (about half an sd; further, few draws are taut and the test is slow).
        while True:
            measured = x + rng.normal(0.0, 1.0, x.shape) * np.sqrt(np.diag(covariance))
            result = solve_seeded(estimator, measured, truth)
            if result.converged and len(result.slack) == 1 and taut_tensions(
                    estimator.problem, result, measured)[0][result.slack[0]] > -5.0:
                x = measured
                break
    else:
        result = solve_seeded(estimator, x, truth)
    assert result.converged and bool(result.slack) == slack
    sd = standard_deviations(solution_covariance(estimator.problem, result, x, covariance))
    conditional = standard_deviations(solution_covariance(estimator.problem, result, x,
                                                          covariance, boundary=False))
    deviations = []
    while len(deviations) < 200:
        drawn = solve_seeded(estimator, x + rng.normal(0.0, 1.0, x.shape) * np.sqrt(
            np.diag(covariance)), result.y)
        if drawn.converged and not drawn.slack:
            deviations.append(drawn.y - result.y)
    monte_carlo = np.sqrt(np.mean(np.square(deviations), axis=0))
    # 200 draws: each Monte Carlo sd is within about 5 % of its limit.
    ratio = sd / monte_carlo
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio
    # The linearization conditional on the active set is not: a slack cable gets sd 0.
    assert np.any(np.abs(conditional / monte_carlo - 1.0) > 0.3), conditional / monte_carlo


def test_near_the_slack_boundary_the_z_scores_are_calibrated():
    """Noisy measurements of a pose near the boundary, slack estimates included."""
    robot, params, truth, x = near_boundary_case()
    noise = noise_from_parameters(params, robot)
    covariance = noise.covariance()
    estimator = make_estimator('lm', robot, params)
    rng = np.random.default_rng(5)
    z, slack = [], 0
    for _ in range(150):
        measured = x + rng.normal(0.0, 1.0, x.shape) * np.sqrt(np.diag(covariance))
        result = solve_seeded(estimator, measured, truth)
        assert result.converged, result.message
        slack += bool(result.slack)
        sd = standard_deviations(solution_covariance(estimator.problem, result, measured,
                                                     covariance))
        z.append((result.y - truth) / sd)
    rms = np.sqrt(np.mean(np.square(z), axis=0))
    assert slack >= 30, slack
    assert np.all((rms > 0.7) & (rms < 1.4)), rms
    assert np.abs(z).max() < 10.0


def test_asking_for_the_covariance_changes_nothing():
    """Two estimators on the same noisy measurements, one asked for the covariance after
    every solve: the same solutions, and the residual's state is untouched."""
    robot, params, truth, x = near_boundary_case()
    covariance = noise_from_parameters(params, robot).covariance()
    quiet, asked = (make_estimator(method, robot, params) for method in ('lm', 'lm'))
    for estimator in (quiet, asked):
        estimator.seed(truth)
    rng = np.random.default_rng(8)
    for _ in range(30):
        measured = x + rng.normal(0.0, 1.0, x.shape) * np.sqrt(np.diag(covariance))
        one = quiet.solve(measured[:robot.m], measured[robot.m:])
        two = asked.solve(measured[:robot.m], measured[robot.m:])
        state = dict(vars(asked.problem))
        solution_covariance(asked.problem, two, measured, covariance)
        assert all(vars(asked.problem)[key] is value for key, value in state.items())
        np.testing.assert_array_equal(one.solution, two.solution)
        np.testing.assert_array_equal(one.taut, two.taut)
        assert one.iterations == two.iterations


def test_undetermined_tensions_are_flagged(paper_robot):
    """Stiff cables on a redundant robot: the tensions follow the length noise."""
    robot, params, truth, x = near_boundary_case()
    covariance = noise_from_parameters(params, robot).covariance()
    result = solve_seeded(make_estimator('lm', robot, params), x, truth)
    sd = standard_deviations(solution_covariance(
        make_estimator('lm', robot, params).problem, result, x, covariance))
    # Cables 3 and 6, at 3.0 and 3.7 N, have an sd of 5.1 and 4.3 N.
    assert undetermined_tensions(robot, result.tensions, sd[6:])[[2, 5]].all()
    # The paper's robot, 4 cables: its tensions are fixed by the statics.
    path = ground_truth_path(paper_robot, spiral(waypoints=3), (15.0, 18.0, 25.0, 20.0))
    estimator = make_estimator('lm', paper_robot)
    noise = noise_from_parameters(NOISE, paper_robot)
    for lengths, wrench in zip(path.lengths, path.wrenches):
        result = estimator.solve(lengths, wrench)
        sd = standard_deviations(solution_covariance(
            estimator.problem, result, np.concatenate([lengths, wrench]), noise.covariance()))
        assert not undetermined_tensions(paper_robot, result.tensions, sd[6:]).any()
