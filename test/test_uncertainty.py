"""The noise model and the covariance of a solution: first order, and calibrated."""

import numpy as np
import pytest

from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import ground_truth_path, sample_gravity_path, spiral
from cdpr_fk_ros.robot import noise_from_parameters, RobotDescriptionError, robot_from_parameters
from cdpr_fk_ros.uncertainty import solution_covariance, standard_deviations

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
