"""Sagging cables over vertical-axis swivel pulleys: the kernel, the residual, the energy
and both estimators on exact paths."""

import dataclasses
import math

import numpy as np
import pytest

from cdpr_fk_ros.catenary import cable_span
from cdpr_fk_ros.catenary_pulley import (pulley_catenary_span, pulley_inverse_kinematics,
                                         pulley_solve_forces)
from cdpr_fk_ros.equilibrium import CatenaryState, rotation_vector_matrix
from cdpr_fk_ros.kinematics import attachment_positions, rotation_matrix
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import ground_truth_path
from cdpr_fk_ros.pulley import swivel_angles
from cdpr_fk_ros.residual import CatenaryResidual
from cdpr_fk_ros.robot import robot_from_parameters, RobotDescriptionError

from conftest import assert_jacobian_matches, random_robot_parameters
from test_pulley import pulley_robot

CATENARY = {'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': 0.3}
CASES = [(20.0, -5.0, 3.0, 1.0, 5e4, 0.04), (8.0, 3.0, 6.0, 2.0, 2e3, 0.05),
         (50.0, -30.0, 2.0, 0.5, 1e5, 0.015)]


def catenary_pulley_robot(m, seed, sigma=1.0, **extra):
    robot, height = pulley_robot(m, seed, center=(0.015, -0.01, -0.1), **{**CATENARY, **extra})
    if sigma < 0:
        robot = dataclasses.replace(robot, pulley_axes=-robot.pulley_axes)
    return robot, height


@pytest.mark.parametrize('sigma', [1.0, -1.0])
@pytest.mark.parametrize('h, v, length, w, ea, radius', CASES)
def test_the_kernel_is_tangent_to_the_pulley_and_its_derivatives_match(
        sigma, h, v, length, w, ea, radius):
    out = pulley_catenary_span(h, v, length, w, ea, radius, sigma)
    x_eff, z_eff, f00, f01, f10, f11, tb, ta, rate_x, rate_z, s, beta = out
    # The span from B to T is the catenary of S; T - D is on the pulley, and the cable
    # leaves T along the pulley's tangent there.
    x, z, _, _, _, _, ta_span = cable_span(h, v, s, w, ea)
    assert ta == ta_span and tb == math.hypot(h, v)
    va = v + w * s
    assert x_eff == pytest.approx(x + radius * (1 - math.cos(beta)), abs=1e-15)
    assert z_eff == pytest.approx(z - sigma * radius * math.sin(beta), abs=1e-15)
    assert math.sin(beta) == pytest.approx(h / ta, abs=1e-15)
    assert math.cos(beta) == pytest.approx(-sigma * va / ta, abs=1e-15)
    assert s + radius * beta / (1 + ta / ea) == pytest.approx(length, abs=1e-14)
    # Against central differences.
    e, el = 1e-5, 1e-6

    def eff(*args):
        return np.array(pulley_catenary_span(*args, w, ea, radius, sigma)[:2])

    numeric = np.column_stack([(eff(h + e, v, length) - eff(h - e, v, length)) / (2 * e),
                               (eff(h, v + e, length) - eff(h, v - e, length)) / (2 * e),
                               (eff(h, v, length + el) - eff(h, v, length - el)) / (2 * el)])
    np.testing.assert_allclose([[f00, f01, rate_x], [f10, f11, rate_z]], numeric,
                               rtol=1e-7, atol=1e-9)
    # Symmetric to (w r / T)(T / EA) (the arc's neglected weight).
    assert abs(f01 - f10) <= 2e-6 * abs(f01)
    # The inverses: forces from the span, lengths from the span and T_B.
    found = pulley_solve_forces(x_eff, z_eff, length, w, ea, radius, sigma)
    assert found[2]
    np.testing.assert_allclose(found[:2], [h, v], rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(pulley_inverse_kinematics(x_eff, z_eff, tb, w, ea, radius,
                                                         sigma), [length, h, v], rtol=1e-9)


def test_a_pulley_of_no_radius_is_the_fixed_exit_catenary_bit_for_bit():
    for h, v, length, w, ea, _ in CASES:
        out = pulley_catenary_span(h, v, length, w, ea, 0.0, 1.0)
        x, z, f00, f01, f11, tb, ta = cable_span(h, v, length, w, ea)
        assert out[:8] == (x, z, f00, f01, f01, f11, tb, ta)


@pytest.mark.parametrize('sigma', [1.0, -1.0])
def test_the_residual_jacobian_stiffness_and_measurement_change_match_finite_differences(
        sigma):
    robot, height = catenary_pulley_robot(4, 5, sigma)
    problem = CatenaryResidual(robot)
    pose = np.array([0.1, -0.1, height - 1.5, 0.1, -0.2, 0.3])
    path = ground_truth_path(robot, pose, np.full(4, 1.4 * robot.weight / 4))
    rng = np.random.default_rng(4)
    y = problem.unknowns(pose, path.tensions[0]) * np.concatenate(
        [np.ones(6), rng.uniform(0.9, 1.1, 8)])
    x = np.concatenate([path.lengths[0], path.wrenches[0]])
    target = problem.target(x)
    residual, jac = assert_jacobian_matches(problem, y, target)
    moved = x + np.concatenate([np.full(4, 1e-6), np.full(6, 1e-5)])
    change = problem.measurement_change(problem.target(moved), target, y)
    exact = problem.residual(y, problem.target(moved)) - residual
    np.testing.assert_allclose(change, exact, atol=1e-6 * np.abs(exact).max())
    batch = problem.measurement_change(np.array([problem.target(moved)] * 2),
                                       np.array([target] * 2), np.array([y, y]))
    np.testing.assert_array_equal(batch, [change, change])

    # The stiffness at the solution: the derivative of the cables' wrench, the forces
    # solved at each displaced pose (its symmetric part: a dead-load chart).
    lengths, rotation = path.lengths[0], rotation_matrix(*pose[3:])

    def wrench(xi):
        state = CatenaryState(robot, pose[:3] + xi[:3],
                              rotation_vector_matrix(xi[3:]) @ rotation, lengths)
        assert state.valid
        return state.cable_wrench()

    solution = problem.unknowns(pose, path.tensions[0])
    state = CatenaryState(robot, pose[:3], rotation, lengths)
    solution[6:] = np.concatenate([state.horizontal, state.vertical])
    np.testing.assert_allclose(state.tensions, path.tensions[0], rtol=1e-9)
    stiffness = problem.stiffness(solution, x)
    derivative = np.array([(wrench(e) - wrench(-e)) / 2e-6 for e in np.eye(6) * 1e-6]).T
    np.testing.assert_allclose(stiffness, 0.5 * (derivative + derivative.T),
                               atol=1e-6 * np.abs(stiffness).max())
    np.testing.assert_allclose(state.hessian(), stiffness, atol=1e-12 * np.abs(
        stiffness).max())


def test_the_energy_has_the_pull_for_gradient_and_the_stiffness_for_hessian():
    robot, height = catenary_pulley_robot(4, 5, **{'robot.cable_mass_per_length': 0.5})
    # E0 A0 = 20 kN: the cables sag, and the neglected arc weight stays below 1e-5.
    robot = dataclasses.replace(robot, cable_young_modulus=2e4 / (
        np.pi * robot.cable_diameter ** 2 / 4))
    pose = np.array([0.1, -0.2, height - 1.4, 0.05, -0.04, 0.1])
    rotation = rotation_matrix(*pose[3:])
    lengths = 1.0005 * np.linalg.norm(pose[:3] + robot.attachment_points @ rotation.T
                                      - robot.exit_points, axis=1)

    def energy(xi):
        return CatenaryState(robot, pose[:3] + xi[:3],
                             rotation_vector_matrix(xi[3:]) @ rotation, lengths).energy()

    state = CatenaryState(robot, pose[:3], rotation, lengths)
    assert state.valid
    h = 1e-4
    eye = np.eye(6) * h
    gradient = np.array([(energy(e) - energy(-e)) / (2 * h) for e in eye])
    hessian = np.array([[(energy(a + b) - energy(a - b) - energy(b - a) + energy(-a - b))
                         / (4 * h * h) for b in eye] for a in eye])
    np.testing.assert_allclose(gradient, state.cable_wrench(),
                               atol=1e-5 * np.abs(gradient).max())
    np.testing.assert_allclose(state.hessian(), hessian, atol=1e-4 * np.abs(hessian).max())


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('m, seed, sigma', [(4, 44, 1.0), (3, 43, 1.0), (4, 45, -1.0)])
def test_both_estimators_solve_a_path_over_pulleys_cold_and_warm(method, m, seed, sigma):
    robot, height = catenary_pulley_robot(m, seed, sigma)
    poses = np.array([[0.2 * np.cos(a), 0.2 * np.sin(a), height - 1.6, 0.02, -0.03, 0.1]
                      for a in np.linspace(0, 3, 8)])
    path = ground_truth_path(robot, poses, np.full(m, 1.4 * robot.weight / m))
    assert np.all(path.exit_tensions > path.tensions)
    # The pulleys move the lengths by millimetres.
    fixed = dataclasses.replace(robot, pulley_radius=0.0)
    assert np.abs(ground_truth_path(fixed, poses, path.tensions).lengths
                  - path.lengths).max() > 1e-3
    estimator = make_estimator(method, robot)
    for cold in (True, False):
        for i in range(len(path)):
            if cold:
                estimator.reset()
            result = estimator.solve(path.lengths[i], path.wrenches[i])
            assert result.converged, result.message
            assert np.abs(result.pose - path.poses[i]).max() < 1e-6
            assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
            assert np.abs(result.exit_tensions - path.exit_tensions[i]).max() < 1e-4
            truth = swivel_angles(robot, attachment_positions(robot, path.poses[i]))
            np.testing.assert_allclose(result.swivel_angles, truth, atol=1e-6)
            assert result.stability_margin > 0


def test_catenary_pulleys_need_vertical_axes():
    params, _ = random_robot_parameters(4, 2)
    params.update(CATENARY)
    tilted = [0.0, 0.0, 1.0] * 3 + [0.1, 0.0, math.sqrt(0.99)]
    with pytest.raises(RobotDescriptionError,
                       match=r'robot.pulley_axes must be \[0, 0, 1\] or \[0, 0, -1\].*'
                             'cable 4'):
        robot_from_parameters({**params, 'robot.pulley_radius': 0.03,
                               'robot.pulley_axes': tilted})
    # A tilted axis is fine where the radius is 0, and -z is modelled.
    robot_from_parameters({**params, 'robot.pulley_radius': [0.03, 0.03, 0.03, 0.0],
                           'robot.pulley_axes': tilted})
    robot_from_parameters({**params, 'robot.pulley_radius': 0.03,
                           'robot.pulley_axes': [0.0, 0.0, -1.0] * 4})
