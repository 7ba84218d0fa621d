"""Sagging cables: the elastic catenary, its residual, its stiffness and both estimators."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cdpr_fk_ros.catenary import inverse_kinematics, solve_forces, span
from cdpr_fk_ros.equilibrium import CatenaryState, rotation_vector_matrix
from cdpr_fk_ros.kinematics import rotation_matrix
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.residual import CatenaryResidual, GeometricoStaticResidual
from cdpr_fk_ros.robot import RobotDescriptionError, robot_from_parameters

from conftest import assert_jacobian_matches, random_robot_parameters

EA = 1.37e6


def integrated(h, v, length, w, ea):
    """A of the cable by another route: its equilibrium ODE integrated from B to A."""
    def slope(s, _):
        vs = v + w * s
        tension = np.hypot(h, vs)
        return [h / tension * (1 + tension / ea), vs / tension * (1 + tension / ea)]
    return solve_ivp(slope, [0.0, length], [0.0, 0.0], method='DOP853', rtol=1e-13,
                     atol=1e-14).y[:, -1]


# (H, V, L0, w): pulling up, V < 0 (the lowest point between the ends), V = 0, a 13 m
# span, a nearly vertical cable, a light and a heavy rope.
CASES = [(30.0, 20.0, 3.0, 0.98), (30.0, -1.0, 3.0, 0.98), (30.0, -5.0, 3.0, 0.98),
         (12.0, 0.0, 2.0, 0.98), (50.0, -40.0, 13.0, 0.104), (1e-6, 20.0, 3.0, 0.98),
         (20.0, 10.0, 12.0, 0.104), (40.0, 30.0, 3.0, 5.0)]


@pytest.mark.parametrize('h, v, length, w', CASES)
def test_span_is_the_integrated_catenary_and_its_flexibility_the_derivative(h, v, length, w):
    x, z, flex, tb, ta = span(np.array([h]), np.array([v]), np.array([length]), w, EA)
    np.testing.assert_allclose([x[0], z[0]], integrated(h, v, length, w, EA), atol=1e-12)
    assert tb[0] == pytest.approx(np.hypot(h, v)) and ta[0] == pytest.approx(
        np.hypot(h, v + w * length))
    steps = (min(1e-6 * max(1.0, h), 0.1 * h), 1e-6 * max(1.0, abs(v)))
    numeric = np.empty((2, 2))
    for k, (dh, dv) in enumerate(((steps[0], 0.0), (0.0, steps[1]))):
        plus = span(np.array([h + dh]), np.array([v + dv]), np.array([length]), w, EA)
        minus = span(np.array([h - dh]), np.array([v - dv]), np.array([length]), w, EA)
        numeric[:, k] = [(plus[0] - minus[0])[0], (plus[1] - minus[1])[0]]
        numeric[:, k] /= 2 * steps[k]
    # Central differences round off at about eps |span| / step.
    rounding = 4 * np.finfo(float).eps * max(1.0, length) / min(steps)
    np.testing.assert_allclose(flex[0], numeric, rtol=1e-5, atol=rounding)
    np.testing.assert_allclose(flex[0], flex[0].T, rtol=1e-12)
    # The inverse problems find the forces again.
    if h > 1e-3:
        found_h, found_v, converged = solve_forces(x, z, np.array([length]), w, EA)
        assert converged
        np.testing.assert_allclose([found_h[0], found_v[0]], [h, v], rtol=1e-8, atol=1e-8)
        lengths, found_h, found_v = inverse_kinematics(x, z, tb, w, EA)
        np.testing.assert_allclose([lengths[0], found_h[0], found_v[0]], [length, h, v],
                                   rtol=1e-8, atol=1e-8)


def test_a_vertical_cable_spans_no_horizontal_distance():
    for h in (1e-9, 1e-13, 0.0):
        x, z, flex, _, _ = span(np.array([h]), np.array([20.0]), np.array([3.0]), 0.98, EA)
        assert np.all(np.isfinite(flex)) and abs(x[0]) <= 1e-8
        # The hanging elastic rod: z = L0 (1 + (V + w L0 / 2) / EA) when V > 0.
        assert z[0] == pytest.approx(3.0 * (1 + (20.0 + 0.98 * 1.5) / EA), rel=1e-12)


def test_degenerate_or_non_finite_cables_give_nan_not_an_exception(paper_robot):
    # No force at all on a cable of no length, and non-finite inputs: the span has no
    # value, which the solvers see as a non-finite residual.
    for h, v, length in ((0.0, 0.0, 0.0), (np.nan, 20.0, 3.0), (np.inf, 20.0, 3.0),
                         (30.0, -np.inf, 3.0)):
        x, z, flex, tb, ta = span(np.array([h]), np.array([v]), np.array([length]), 0.98, EA)
        assert not np.isfinite(np.concatenate([x, z, flex.ravel(), tb, ta])).all()
    robot = dataclasses.replace(paper_robot, cable_model='catenary',
                                cable_mass_per_length=0.1)
    problem = CatenaryResidual(robot)
    target = problem.target(np.concatenate([np.full(4, 2.0), [0.0, 0.0, -50.0, 0, 0, 0]]))
    for bad in (np.nan, np.inf):
        y = np.concatenate([[0.0, 0.0, 1.0, bad, 0.0, 0.0], np.full(4, 10.0), np.full(4, 5.0)])
        assert not np.isfinite(problem.residual(y, target)).all()
        assert not np.isfinite(problem.evaluate(y, target)[1]).all()
    # B_1 right below A_1 (no horizontal direction), and, straight, B_1 on A_1 (no length).
    a, b = robot.exit_points[0], robot.attachment_points[0]
    x = np.concatenate([np.full(4, 2.0), [0.0, 0.0, -50.0, 0, 0, 0]])
    below = np.concatenate([a - b - [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], np.full(4, 10.0),
                            np.full(4, 5.0)])
    on = np.concatenate([a - b, [0.0, 0.0, 0.0], np.full(4, 20.0)])
    for problem, y in ((problem, below), (GeometricoStaticResidual(paper_robot), on)):
        target = problem.target(x)
        assert not np.isfinite(problem.residual(y, target)).all()
        assert not np.isfinite(problem.evaluate(y, target)[1]).all()
        assert not np.isfinite(problem.stiffness(y, x)).all()


def test_a_light_cable_tends_to_the_straight_elastic_cable_without_cancellation():
    h, v, length = np.array([30.0]), np.array([20.0]), np.array([3.0])
    tension = np.hypot(30.0, 20.0)
    straight = length * (1 + tension / EA) * np.array([30.0, 20.0]) / tension
    for w in (1e-3, 1e-6, 1e-9, 1e-12, 1e-15):
        x, z, flex, _, _ = span(h, v, length, w, EA)
        # The sag is of order w L0^2: the difference shrinks with w down to rounding.
        assert np.abs(np.array([x[0], z[0]]) - straight).max() <= 2 * w * length[0] ** 2 \
            + 1e-15
        assert np.all(np.isfinite(flex))


def catenary_robot(m, seed, mass):
    params, height = random_robot_parameters(m, seed)
    params.update({'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': mass})
    return robot_from_parameters(params), height


def test_catenary_residual_jacobian_and_measurement_change_match_finite_differences():
    robot, height = catenary_robot(5, 2, 0.2)
    problem = CatenaryResidual(robot)
    rng = np.random.default_rng(1)
    y = np.concatenate([[0.1, -0.1, height - 1.5, 0.05, -0.04, 0.1],
                        rng.uniform(5, 20, 5), rng.uniform(-2, 30, 5)])
    x = np.concatenate([rng.uniform(1.5, 2.5, 5), [1.0, 2.0, -50.0, 0.3, -0.2, 0.1]])
    target = problem.target(x)
    residual, _ = assert_jacobian_matches(problem, y, target)
    np.testing.assert_allclose(residual, problem.residual(y, target), atol=1e-14)
    moved = x + np.concatenate([np.full(5, 1e-6), np.full(6, 1e-5)])
    change = problem.measurement_change(problem.target(moved), target, y)
    exact = problem.residual(y, problem.target(moved)) - residual
    np.testing.assert_allclose(change, exact, atol=1e-6 * np.abs(exact).max())


def test_catenary_stiffness_is_the_derivative_of_the_cable_wrench():
    robot, height = catenary_robot(4, 3, 0.5)
    problem = CatenaryResidual(robot)
    pose = np.array([0.1, -0.2, height - 1.4, 0.05, -0.04, 0.1])
    # Each cable a little shorter than its chord: taut, and sagging under 0.5 kg/m.
    lengths = 0.9999 * np.linalg.norm(
        pose[:3] + robot.attachment_points @ rotation_matrix(*pose[3:]).T
        - robot.exit_points, axis=1)

    def wrench(xi):
        rotation = rotation_vector_matrix(xi[3:]) @ rotation_matrix(*pose[3:])
        arms = robot.attachment_points @ rotation.T
        d = pose[:3] + xi[:3] + arms - robot.exit_points
        rho = np.hypot(d[:, 0], d[:, 1])
        h, v, converged = solve_forces(rho, -d[:, 2], lengths, robot.cable_weight,
                                       robot.axial_stiffness)
        assert converged
        pulls = np.column_stack([d[:, :2] * (h / rho)[:, None], -v])
        return np.concatenate([pulls.sum(0), np.cross(arms, pulls).sum(0)]), h, v

    _, h, v = wrench(np.zeros(6))
    stiffness = problem.stiffness(np.concatenate([pose, h, v]), np.concatenate(
        [lengths, np.zeros(6)]))
    numeric = np.array([(wrench(e)[0] - wrench(-e)[0]) / 2e-6 for e in np.eye(6) * 1e-6]).T
    # A dead-load chart: the wrench's derivative is the Hessian up to its skew part.
    np.testing.assert_allclose(stiffness, 0.5 * (numeric + numeric.T),
                               atol=1e-6 * np.abs(stiffness).max())


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('m, seed, mass', [(4, 12, 0.2), (8, 13, 0.05)])
def test_both_estimators_solve_a_sagging_robot_from_a_cold_start(method, m, seed, mass):
    robot, height = catenary_robot(m, seed, mass)
    poses = spiral(center=(0.05, -0.05), radius=0.3, z_start=height - 1.8,
                   z_end=height - 1.0, turns=1.0, waypoints=12,
                   orientation=(0.05, -0.04, 0.1))
    path = ground_truth_path(robot, poses, np.full(m, 1.4 * robot.weight / m))
    assert np.all(path.exit_tensions > path.tensions)          # each cable's own weight
    estimator = make_estimator(method, robot)
    for i in range(len(path)):
        result = estimator.solve(path.lengths[i], path.wrenches[i])
        assert result.converged, result.message
        assert result.recovered == (i == 0)
        assert np.abs(result.pose - path.poses[i]).max() < 1e-6
        assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
        assert np.abs(result.exit_tensions - path.exit_tensions[i]).max() < 1e-4
        assert result.stability_margin > 0


def test_the_catenary_solution_tends_to_the_straight_one_as_the_cable_gets_light(
        paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=3), default_tensions(paper_robot))
    previous = None
    for mass in (1e-2, 1e-4, 1e-6, 1e-8):
        robot = dataclasses.replace(paper_robot, cable_model='catenary',
                                    cable_mass_per_length=mass)
        result = make_estimator('lm', robot).solve(path.lengths[1], path.wrenches[1])
        assert result.converged, result.message
        error = max(np.abs(result.pose - path.poses[1]).max(),
                    np.abs(result.tensions - path.tensions[1]).max() / paper_robot.weight)
        if previous is not None:
            assert error < 0.02 * previous + 1e-9         # first order in the mass
        previous = error
    assert previous < 1e-8


def test_catenary_robot_descriptions_are_checked():
    params, _ = random_robot_parameters(4, 3)
    for extra, message in (
            ({'robot.cable_model': 'catenary'}, 'robot.cable_mass_per_length is required'),
            ({'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': -0.1},
             'robot.cable_mass_per_length must be finite and > 0'),
            ({'robot.cable_model': 'rope'}, 'must be one of elastic, catenary'),
            ({'robot.cable_mass_per_length': 0.1}, 'only for robot.cable_model catenary')):
        with pytest.raises(RobotDescriptionError, match=message):
            robot_from_parameters({**params, **extra})
    robot = robot_from_parameters({**params, 'robot.cable_model': 'catenary',
                                   'robot.cable_mass_per_length': 0.1})
    assert robot.cable_weight == pytest.approx(0.1 * 9.81)
    with pytest.raises(ValueError, match='ufknn_paper solves the straight elastic model'):
        make_estimator('ufknn_paper', robot)


def test_the_catenary_energy_has_the_pull_for_gradient_and_the_stiffness_for_hessian():
    robot, height = catenary_robot(4, 5, 0.5)
    # Soft cables (E0 A0 = 2 kN): every term of the Hessian shows in a finite difference.
    robot = dataclasses.replace(robot, cable_young_modulus=2e3 / (
        np.pi * robot.cable_diameter ** 2 / 4))
    pose = np.array([0.1, -0.2, height - 1.4, 0.05, -0.04, 0.1])
    rotation = rotation_matrix(*pose[3:])
    lengths = 1.0005 * np.linalg.norm(pose[:3] + robot.attachment_points @ rotation.T
                                      - robot.exit_points, axis=1)       # sagging

    def energy(xi):
        return CatenaryState(robot, pose[:3] + xi[:3],
                             rotation_vector_matrix(xi[3:]) @ rotation, lengths).energy()

    state = CatenaryState(robot, pose[:3], rotation, lengths)
    assert state.valid and np.all(state.vertical > 0)
    h = 1e-4
    eye = np.eye(6) * h
    gradient = np.array([(energy(e) - energy(-e)) / (2 * h) for e in eye])
    hessian = np.array([[(energy(a + b) - energy(a - b) - energy(b - a) + energy(-a - b))
                         / (4 * h * h) for b in eye] for a in eye])
    # The energy carries the forces' own convergence (1e-12 m): differences of 1e-4 m see
    # it at 1e-6 of the gradient.
    np.testing.assert_allclose(gradient, state.cable_wrench(),
                               atol=1e-5 * np.abs(gradient).max())
    np.testing.assert_allclose(state.hessian(), hessian, atol=1e-4 * np.abs(hessian).max())


def test_the_check_reuses_the_last_residual_only_where_it_was_evaluated(paper_robot):
    robot = dataclasses.replace(paper_robot, cable_model='catenary',
                                cable_mass_per_length=0.1)
    estimator = make_estimator('ufknn', robot, {})
    path = ground_truth_path(robot, spiral(waypoints=3), default_tensions(robot))
    result = estimator.solve(path.lengths[0], path.wrenches[0])
    problem, x = estimator.problem, np.concatenate([path.lengths[0], path.wrenches[0]])
    fresh = CatenaryState(robot, result.pose[:3], rotation_matrix(*result.pose[3:]),
                          path.lengths[0], forces=np.split(result.solution[6:], 2)).hessian()
    problem.residual(result.solution, problem.target(x))
    np.testing.assert_allclose(problem.stiffness(result.solution, x), fresh, rtol=1e-12,
                               atol=1e-12 * np.abs(fresh).max())
    # Elsewhere (another y, or other lengths) it is computed afresh.
    moved = result.solution + 1e-3
    other = CatenaryState(robot, moved[:3], rotation_matrix(*moved[3:6]), path.lengths[0],
                          forces=np.split(moved[6:], 2)).hessian()
    np.testing.assert_allclose(problem.stiffness(moved, x), other, rtol=1e-12,
                               atol=1e-12 * np.abs(other).max())
    longer = x.copy()
    longer[:robot.m] += 1e-3
    assert not np.allclose(problem.stiffness(result.solution, longer), fresh, rtol=1e-9)


def test_the_residuals_change_with_the_lengths_alike_for_one_measurement_and_a_batch(
        paper_robot):
    robot = dataclasses.replace(paper_robot, cable_model='catenary',
                                cable_mass_per_length=0.1)
    problem = CatenaryResidual(robot)
    path = ground_truth_path(robot, spiral(waypoints=3), default_tensions(robot))
    estimator = make_estimator('lm', robot, {})
    y = estimator.solve(path.lengths[0], path.wrenches[0]).solution
    x = np.concatenate([path.lengths[0], path.wrenches[0]])
    moved = x + np.concatenate([np.full(robot.m, 1e-5), np.full(6, 1e-3)])
    new, old = problem.target(moved), problem.target(x)
    one = problem.measurement_change(new, old, y)
    batch = problem.measurement_change(np.array([new, new]), np.array([old, old]),
                                       np.array([y, y]))
    np.testing.assert_array_equal(batch, [one, one])
    # To first order it is the residual's change.
    step = problem.residual(y, new) - problem.residual(y, old)
    np.testing.assert_allclose(one, step, rtol=1e-3, atol=1e-3 * np.abs(step).max())
