"""Swivel pulleys: their geometry, its derivatives, and exact solves over them."""

import dataclasses
import math

import numpy as np
import pytest

from cdpr_fk_ros.equilibrium import (CableState, rotation_vector_matrix, stability_margin,
                                     stiffness_matrix)
from cdpr_fk_ros.kinematics import attachment_positions, elongated_lengths, rotation_matrix
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import ground_truth_path, sample_gravity_path
from cdpr_fk_ros.pulley import pulley_span, swivel_angles, tangent_points
from cdpr_fk_ros.residual import make_residual
from cdpr_fk_ros.robot import robot_from_parameters, RobotDescriptionError

from conftest import assert_jacobian_matches, assert_path_solved, random_robot_parameters


def pulley_robot(m, seed, center=(0.0, 0.0, 0.0), tilt=0.0, **extra):
    """A random robot whose cables leave over pulleys of 15-50 mm; with ``tilt`` the swivel
    axes lean by that angle (rad) towards the frame's centre."""
    params, height = random_robot_parameters(m, seed)
    rng = np.random.default_rng(seed + 100)
    exits = np.array(params['robot.exit_points']).reshape(m, 3)
    inward = -exits[:, :2] / np.linalg.norm(exits[:, :2], axis=1)[:, None]
    axes = np.column_stack([inward * math.sin(tilt), np.full(m, math.cos(tilt))])
    params.update({'robot.pulley_radius': rng.uniform(0.015, 0.05, m).tolist(),
                   'robot.pulley_axes': axes.ravel().tolist(),
                   'robot.center_of_mass': list(center), 'robot.min_tension': 0.1})
    params.update(extra)
    return robot_from_parameters(params), height


def span_of(d, axis, radius):
    return pulley_span(*d, tuple(axis), radius)


@pytest.mark.parametrize('axis', [(0.0, 0.0, 1.0), (0.3, -0.2, 0.933), (1.0, 0.0, 0.0)])
def test_the_pulley_geometry_is_tangent_and_its_length_has_u_for_gradient(axis):
    axis = np.array(axis) / np.linalg.norm(axis)
    radius = 0.04
    rng = np.random.default_rng(3)
    for _ in range(5):
        d = rng.normal(0.0, 1.0, 3)
        d -= 2.0 * abs(d @ axis) * axis             # below the pulley, as a platform hangs
        cable = span_of(d, axis, radius)
        length, u, w, e = cable[0], np.array(cable[1:4]), np.array(cable[4:7]), np.array(
            cable[7:10])
        span, rate, beta, normal = cable[10], cable[11], cable[12], np.array(cable[13:16])
        # T on the circle about M = D + r n in the plane (a, n), the cable tangent there.
        tangent = d - span * u
        centre = radius * normal
        assert abs(np.linalg.norm(tangent - centre) - radius) < 1e-12
        assert abs((tangent - centre) @ u) < 1e-12
        assert abs(np.cross(axis, normal) @ u) < 1e-12 and abs(normal @ axis) < 1e-12
        assert length == pytest.approx(radius * beta + span, abs=1e-12)
        # Leaving D along a, the arc turns by beta: T = M + r (-cos b n + sin b a).
        np.testing.assert_allclose(tangent, centre + radius * (
            -math.cos(beta) * normal + math.sin(beta) * axis), atol=1e-12)
        # dL/dB = u, and du/dB = w w^T / span + e e^T rate (symmetric: L's Hessian).
        h = 1e-6
        gradient = np.array([(span_of(d + k, axis, radius)[0]
                              - span_of(d - k, axis, radius)[0]) / (2 * h)
                             for k in np.eye(3) * h])
        np.testing.assert_allclose(gradient, u, atol=1e-8)
        jac = np.array([(np.array(span_of(d + k, axis, radius)[1:4])
                         - np.array(span_of(d - k, axis, radius)[1:4])) / (2 * h)
                        for k in np.eye(3) * h]).T
        np.testing.assert_allclose(jac, np.outer(w, w) / span + rate * np.outer(e, e),
                                   atol=1e-6 * np.abs(jac).max())


def test_a_pulley_of_no_radius_is_the_fixed_exit_point():
    d = np.array([0.7, -0.4, -2.1])
    cable = span_of(d, (0.0, 0.0, 1.0), 0.0)
    assert cable[0] == pytest.approx(np.linalg.norm(d), rel=1e-15)
    np.testing.assert_allclose(cable[1:4], d / np.linalg.norm(d), atol=1e-15)
    params, _ = random_robot_parameters(4, 2)
    fixed = robot_from_parameters(params)
    zero = robot_from_parameters({**params, 'robot.pulley_radius': 0.0})
    assert not zero.has_pulleys
    pose = np.array([0.1, 0.0, 1.0, 0.05, 0.0, 0.1])
    np.testing.assert_array_equal(elongated_lengths(zero, pose), elongated_lengths(fixed, pose))


def test_pulley_keys_are_validated():
    params, _ = random_robot_parameters(4, 2)
    for key, value, message in (
            ('robot.pulley_radius', -0.01, 'must be finite and >= 0'),
            ('robot.pulley_radius', [0.01, 0.02], 'must have 1 or m = 4 values'),
            ('robot.pulley_axes', [0.0, 0.0, 2.0] * 4, 'must be unit vectors: cable 1'),
            ('robot.pulley_axes', [0.0, 0.0, 1.0], 'must have 3 \\* m = 12 entries')):
        with pytest.raises(RobotDescriptionError, match=f'{key} {message}'):
            robot_from_parameters({**params, key: value})
    # A catenary over a pulley needs a vertical axis (test/test_catenary_pulley.py).
    with pytest.raises(RobotDescriptionError, match='robot.pulley_axes must be'):
        robot_from_parameters({**params, 'robot.pulley_radius': 0.02,
                               'robot.pulley_axes': [0.0, 0.6, 0.8] * 4,
                               'robot.cable_model': 'catenary',
                               'robot.cable_mass_per_length': 0.1})


def test_swivel_angles_follow_the_convention():
    params, _ = random_robot_parameters(4, 2)
    robot = robot_from_parameters({
        **params, 'robot.exit_points': [0.0] * 12, 'robot.pulley_radius': 0.03,
        'robot.pulley_axes': [0, 0, 1, 0, 0, -1, 1, 0, 0, 0, 0, 1]})
    points = np.array([[1.0, 1.0, -2.0], [1.0, 1.0, -2.0], [0.5, 1.0, 1.0], [-1.0, -0.01, -1]])
    angles = swivel_angles(robot, points)
    # About +z from x: 45 degrees; about -z the same direction is -45 degrees; an axis
    # along x measures from y: the normal (0, 1, 1)/sqrt(2) is at 45 degrees about x.
    np.testing.assert_allclose(angles[:3], [math.pi / 4, -math.pi / 4, math.pi / 4],
                               atol=1e-12)
    assert -math.pi < angles[3] <= math.pi and abs(abs(angles[3]) - math.pi) < 0.02
    points[0] = [0.0, 0.0, -2.0]                      # on the axis: no angle
    assert np.isnan(swivel_angles(robot, points)[0])


@pytest.mark.parametrize('tilt', [0.0, 0.3])
def test_the_pulley_residual_jacobian_and_stiffness_match_finite_differences(tilt):
    robot, height = pulley_robot(4, 5, center=(0.02, -0.01, -0.1), tilt=tilt)
    problem = make_residual(robot)
    rng = np.random.default_rng(4)
    y = np.concatenate([[0.1, -0.1, height - 1.5, 0.1, -0.2, 0.3], rng.uniform(5, 20, 4)])
    x = np.concatenate([rng.uniform(1.5, 2.5, 4), robot.gravity_wrench()])
    target = problem.target(x)
    residual, jac = assert_jacobian_matches(problem, y, target)
    # The stiffness, against the energy's Hessian (soft cables: every term shows).
    soft = dataclasses.replace(robot, cable_young_modulus=2e3 / (
        np.pi * robot.cable_diameter ** 2 / 4))
    pose = y[:6]
    rotation = rotation_matrix(*pose[3:])
    lengths = elongated_lengths(soft, pose) * np.array([0.995, 0.999, 0.997, 1.0005])

    def energy(xi):
        return CableState(soft, pose[:3] + xi[:3], rotation_vector_matrix(xi[3:]) @ rotation,
                          lengths).energy() - soft.gravity_wrench()[:3] @ xi[:3]

    h = 1e-4
    eye = np.eye(6) * h
    gradient = np.array([(energy(e) - energy(-e)) / (2 * h) for e in eye])
    hessian = np.array([[(energy(a + b) - energy(a - b) - energy(b - a) + energy(-a - b))
                         / (4 * h * h) for b in eye] for a in eye])
    state = CableState(soft, pose[:3], rotation, lengths)
    np.testing.assert_allclose(gradient, state.cable_wrench() - soft.gravity_wrench(),
                               atol=1e-5 * np.abs(gradient).max())
    np.testing.assert_allclose(stiffness_matrix(soft, pose, lengths), hessian,
                               atol=1e-4 * np.abs(hessian).max())
    soft_problem = make_residual(soft)
    np.testing.assert_allclose(
        soft_problem.stiffness(np.concatenate([pose, state.tensions]),
                               np.concatenate([lengths, soft.gravity_wrench()])),
        stiffness_matrix(soft, pose, lengths), atol=1e-9 * np.abs(hessian).max())


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('m, seed, slack', [(4, 41, 0), (4, 42, 1), (3, 43, 0)])
def test_gravity_equilibria_over_pulleys_are_solved_exactly(method, m, seed, slack):
    robot, _ = pulley_robot(m, seed, center=(0.01, 0.0, -0.08))
    path = sample_gravity_path(robot, 6, slack=slack, rng=np.random.default_rng(seed))
    gravity = robot.gravity_wrench()
    estimator = make_estimator(method, robot)
    exact = 0
    for i in range(len(path)):
        truth_angles = swivel_angles(robot, attachment_positions(robot, path.poses[i]))
        estimator.reset()
        result = estimator.solve(path.lengths[i], gravity)
        assert result.converged, result.message
        if np.abs(result.pose - path.poses[i]).max() < 1e-6:
            exact += 1
            assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
            np.testing.assert_allclose(result.swivel_angles, truth_angles, atol=1e-6)
        estimator.seed(np.concatenate([path.poses[i], path.tensions[i]]))
        result = estimator.solve(path.lengths[i], gravity)
        assert result.converged, result.message
        assert np.abs(result.pose - path.poses[i]).max() < 1e-6
        assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
        np.testing.assert_allclose(result.swivel_angles, truth_angles, atol=1e-6)
    assert exact >= len(path) // 2


def test_a_spiral_over_pulleys_round_trips_warm_and_the_pulley_matters():
    robot, height = pulley_robot(4, 44, center=(0.0, 0.01, -0.1), tilt=0.2)
    poses = np.array([[0.2 * np.cos(a), 0.2 * np.sin(a), height - 1.6, 0.02, -0.03, 0.1]
                      for a in np.linspace(0, 3, 12)])
    path = ground_truth_path(robot, poses, np.full(4, 1.4 * robot.weight / 4))
    fixed = dataclasses.replace(robot, pulley_radius=0.0)
    # The arc and the moving tangent point change the lengths by millimetres.
    assert np.abs(ground_truth_path(fixed, poses, np.full(4, 1.4 * robot.weight / 4)).lengths
                  - path.lengths).max() > 1e-3
    for results in assert_path_solved(robot, path).values():
        assert all(result.stability_margin > 0 for result in results)
    points = attachment_positions(robot, path.poses[0])
    tangent = tangent_points(robot, points)
    assert np.all(np.linalg.norm(tangent - robot.exit_points, axis=1) < 0.11)
    assert stability_margin(robot, path.poses[0], path.lengths[0]) > 0


def test_a_cable_without_a_pulley_on_a_pulley_robot_may_hang_on_its_axis():
    # Straight below its exit point (on the default vertical axis), a cable of radius 0
    # keeps the fixed exit point's geometry; with a pulley it has no swivel angle (NaN).
    d = (0.0, 0.0, -2.0)
    cable = pulley_span(*d, (0.0, 0.0, 1.0), 0.0)
    assert cable[0] == 2.0 and cable[1:4] == (0.0, 0.0, -1.0)
    w, e = np.array(cable[4:7]), np.array(cable[7:10])
    np.testing.assert_allclose(np.outer(w, w) / cable[10] + cable[11] * np.outer(e, e),
                               (np.eye(3) - np.outer(cable[1:4], cable[1:4])) / 2.0,
                               atol=1e-15)
    assert np.isnan(cable[13:16]).all()
    assert np.isnan(pulley_span(*d, (0.0, 0.0, 1.0), 0.03)[0])
