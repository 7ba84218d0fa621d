"""A real platform: its centre of mass away from P, in every part of the model."""

import dataclasses

import numpy as np
import pytest

from cdpr_fk_ros.bench import main as bench_main
from cdpr_fk_ros.csvio import write_path_csv
from cdpr_fk_ros.equilibrium import (CableState, CatenaryState, potential_energy,
                                     rotation_vector_matrix, stability_margin,
                                     stiffness_matrix)
from cdpr_fk_ros.estimator import Status
from cdpr_fk_ros.kinematics import (balanced_wrench, elongated_lengths, rotation_matrix,
                                    weight_moment, wrench_input, wrench_matrix)
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import gravity_equilibrium, ground_truth_path, sample_gravity_path
from cdpr_fk_ros.residual import make_residual
from cdpr_fk_ros.robot import robot_fingerprint, robot_from_parameters, RobotDescriptionError

from conftest import (assert_jacobian_matches, assert_path_solved, random_robot_parameters,
                      write_robot_yaml)


def com_robot(m, seed, center, **extra):
    params, height = random_robot_parameters(m, seed)
    params['robot.center_of_mass'] = list(center)
    params.update(extra)
    return robot_from_parameters(params), height


def test_the_centre_of_mass_is_validated_and_defaults_to_p():
    params, _ = random_robot_parameters(4, 1)
    robot = robot_from_parameters(params)
    assert robot.center_of_mass.tolist() == [0.0, 0.0, 0.0] and not robot.offset_mass
    for value, message in (([0.0, 0.1], 'must have 3 entries, got 2'),
                           ([0.0, 'a', 0.0], 'must be a flat list of numbers'),
                           ([0.0, float('nan'), 0.0], 'must be finite')):
        with pytest.raises(RobotDescriptionError, match=f'robot.center_of_mass {message}'):
            robot_from_parameters({**params, 'robot.center_of_mass': value})
    # At P it is the robot of a file without the key, down to its learned weights.
    at_p = robot_from_parameters({**params, 'robot.center_of_mass': [0.0, 0.0, 0.0]})
    assert robot_fingerprint(at_p) == robot_fingerprint(robot)
    assert robot_fingerprint(com_robot(4, 1, (0, 0, -0.1))[0]) != robot_fingerprint(robot)


@pytest.mark.parametrize('model', ['elastic', 'catenary'])
def test_the_residual_jacobian_has_the_weight_moment(model):
    extra = {'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': 0.2} \
        if model == 'catenary' else {}
    robot, height = com_robot(5, 2, (0.03, -0.02, -0.15), **extra)
    problem = make_residual(robot)
    rng = np.random.default_rng(1)
    forces = rng.uniform(5, 20, 5) if model == 'elastic' else np.concatenate(
        [rng.uniform(5, 20, 5), rng.uniform(-2, 30, 5)])
    y = np.concatenate([[0.1, -0.1, height - 1.5, 0.25, -0.3, 0.4], forces])
    x = np.concatenate([rng.uniform(1.5, 2.5, 5), robot.gravity_wrench()])
    target = problem.target(x)
    residual, jac = assert_jacobian_matches(problem, y, target)
    # The statics rows are those of the weight at P plus its moment (R c) x (0, 0, -m g).
    at_p = make_residual(dataclasses.replace(robot, center_of_mass=np.zeros(3)))
    moment = weight_moment(robot, y[:6])
    expected = at_p.residual(y, target)
    expected[-3:] += np.sqrt(problem.mu) / robot.weight * moment / robot.characteristic_length
    np.testing.assert_allclose(residual, expected, atol=1e-12)
    assert np.abs(moment).max() > 0.1 * robot.weight * 0.15


@pytest.mark.parametrize('model', ['elastic', 'catenary'])
def test_the_stiffness_is_the_hessian_of_the_energy_with_the_weight_offset(model):
    extra = {'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': 0.3} \
        if model == 'catenary' else {}
    robot, height = com_robot(4, 3, (0.02, 0.04, -0.2), **extra)
    # Soft cables (E0 A0 = 2 kN): every term of the Hessian shows in a finite difference.
    robot = dataclasses.replace(robot, cable_young_modulus=2e3 / (
        np.pi * robot.cable_diameter ** 2 / 4))
    pose = np.array([0.1, -0.2, height - 1.4, 0.15, -0.1, 0.2])
    rotation = rotation_matrix(*pose[3:])
    lengths = elongated_lengths(robot, pose) * np.array([0.995, 0.999, 0.997, 1.0005])
    wrench = robot.gravity_wrench()
    state_class = CatenaryState if model == 'catenary' else CableState

    def energy(xi):
        turned = rotation_vector_matrix(xi[3:]) @ rotation
        return state_class(robot, pose[:3] + xi[:3], turned, lengths).energy() \
            - wrench[:3] @ xi[:3]

    h = 1e-4
    eye = np.eye(6) * h
    gradient = np.array([(energy(e) - energy(-e)) / (2 * h) for e in eye])
    hessian = np.array([[(energy(a + b) - energy(a - b) - energy(b - a) + energy(-a - b))
                         / (4 * h * h) for b in eye] for a in eye])
    state = state_class(robot, pose[:3], rotation, lengths)
    np.testing.assert_allclose(gradient, state.cable_wrench() - wrench,
                               atol=1e-5 * np.abs(gradient).max())
    stiffness = stiffness_matrix(robot, pose, lengths)
    np.testing.assert_allclose(stiffness, hessian, atol=1e-4 * np.abs(hessian).max())
    # The weight's own term: m g [[-c_z, 0, c_x / 2], [0, -c_z, c_y / 2], [., ., 0]] in R c.
    at_p = stiffness_matrix(dataclasses.replace(robot, center_of_mass=np.zeros(3)), pose,
                            lengths)
    arm = rotation @ robot.center_of_mass
    own = robot.weight * np.array([[-arm[2], 0, arm[0] / 2], [0, -arm[2], arm[1] / 2],
                                   [arm[0] / 2, arm[1] / 2, 0]])
    np.testing.assert_allclose(stiffness[3:, 3:] - at_p[3:, 3:], own, atol=1e-9)
    # The solver's check takes the same stiffness.
    problem = make_residual(robot)
    unknowns = problem.unknowns(pose, state.tensions) if model == 'elastic' else \
        np.concatenate([pose, state.horizontal, state.vertical])
    if model == 'elastic':
        unknowns[6:] = state.tensions
    np.testing.assert_allclose(problem.stiffness(unknowns, np.concatenate([lengths, wrench])),
                               stiffness, atol=1e-9 * np.abs(stiffness).max())


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('m, seed, center', [(4, 11, (0.015, 0.0, -0.12)),
                                             (4, 12, (-0.02, 0.03, 0.03)),
                                             (4, 13, (0.0, 0.02, -0.2))])
def test_gravity_equilibria_with_the_centre_of_mass_are_solved_exactly(method, m, seed,
                                                                       center):
    robot, _ = com_robot(m, seed, center, **{'robot.min_tension': 0.1})
    path = sample_gravity_path(robot, 6, rng=np.random.default_rng(seed))
    # The truth balances the weight at its centre of mass, and nothing else.
    for pose, tensions in zip(path.poses, path.tensions):
        np.testing.assert_allclose(balanced_wrench(robot, pose, tensions),
                                   robot.gravity_wrench(), atol=1e-9 * robot.weight)
    estimator = make_estimator(method, robot)
    gravity = robot.gravity_wrench()
    exact = 0
    for i in range(len(path)):
        estimator.reset()
        result = estimator.solve(path.lengths[i], gravity)
        assert result.converged, result.message
        if np.abs(result.pose - path.poses[i]).max() < 1e-6:
            assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
            exact += 1
        else:
            # The sampled equilibrium is not always the lowest in energy: the cold start
            # reports the lowest one it found.
            assert potential_energy(robot, result.pose, path.lengths[i], gravity) < \
                potential_energy(robot, path.poses[i], path.lengths[i], gravity) - 1e-6
        # Warm from the truth, the solve stays on it.
        estimator.seed(np.concatenate([path.poses[i], path.tensions[i]]))
        result = estimator.solve(path.lengths[i], gravity)
        assert result.converged, result.message
        assert np.abs(result.pose - path.poses[i]).max() < 1e-6
        assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
    assert exact >= len(path) // 2


def test_a_spiral_with_a_centre_of_mass_round_trips_for_both_cable_models():
    for extra in ({}, {'robot.cable_model': 'catenary', 'robot.cable_mass_per_length': 0.1}):
        robot, height = com_robot(4, 21, (0.01, -0.01, -0.1), **extra)
        poses = np.array([[0.1 * np.cos(a), 0.1 * np.sin(a), height - 1.5, 0.02, -0.03, 0.1]
                          for a in np.linspace(0, 2, 8)])
        path = ground_truth_path(robot, poses, np.full(4, 1.4 * robot.weight / 4))
        assert_path_solved(robot, path, ('ufknn',))


def test_a_centre_of_mass_high_above_the_attachment_points_is_unstable(paper_robot):
    # Level at the centre, the paper robot's weight balances at any height of c (by
    # symmetry), but 0.6 m above P it tips over: an inverted pendulum.
    robot = dataclasses.replace(paper_robot, center_of_mass=np.array([0.0, 0.0, 0.6]))
    pose, tensions, success = gravity_equilibrium(robot, np.array([0, 0, 1.2, 0, 0, 0.0]),
                                                  np.ones(4, dtype=bool))
    assert success and (tensions > 0).all() and np.abs(pose[3:]).max() < 1e-9
    lengths = elongated_lengths(robot, pose) / (1 + tensions / robot.axial_stiffness)
    assert stability_margin(robot, pose, lengths) < 0
    assert stability_margin(paper_robot, pose, lengths) > 0
    low = dataclasses.replace(robot, center_of_mass=np.array([0.0, 0.0, 0.1]))
    assert stability_margin(low, pose, lengths) > 0
    # A solver started at the equilibrium itself refuses it, and a cold start finds the
    # platform tipped over instead.
    for method in ('lm', 'ufknn'):
        estimator = make_estimator(method, robot)
        estimator.seed(np.concatenate([pose, tensions]))
        result = estimator.solve(lengths, robot.gravity_wrench())
        if result.converged:
            assert np.abs(result.pose - pose).max() > 1e-3
            assert result.stability_margin > 0
    np.testing.assert_allclose(wrench_matrix(robot, pose) @ tensions,
                               np.concatenate([robot.gravity_wrench()[:3], weight_moment(
                                   robot, pose) / robot.characteristic_length]),
                               atol=1e-9 * robot.weight)


def test_the_wrench_convention_refuses_the_weight_at_p_with_an_offset_mass(tmp_path):
    robot, _ = com_robot(4, 7, (0.0, 0.01, -0.1))
    with pytest.raises(ValueError, match=r'robot.center_of_mass is \[0.0, 0.01, -0.1\] m'):
        wrench_input(robot, np.zeros(6), includes_weight=True)
    np.testing.assert_array_equal(wrench_input(robot, np.zeros(6), includes_weight=False),
                                  robot.gravity_wrench())
    params, _ = random_robot_parameters(4, 7)
    params['robot.center_of_mass'] = [0.0, 0.01, -0.1]
    yaml_file = write_robot_yaml(tmp_path / 'robot.yaml', params)
    path = sample_gravity_path(robot, 3, rng=np.random.default_rng(1))
    csv_in = tmp_path / 'in.csv'
    write_path_csv(csv_in, robot, path)
    common = ['--params', str(yaml_file), '--path', str(csv_in), '--method', 'lm', '--cold']
    assert bench_main(common + ['--out', str(tmp_path / 'a.csv')]) == 2
    assert not (tmp_path / 'a.csv').exists()
    # The columns hold gravity's wrench (the weight at P): --gravity ignores them, and as an
    # external wrench less the weight they are zero.
    assert bench_main(common + ['--gravity', '--out', str(tmp_path / 'b.csv')]) == 0
    path.wrenches = path.wrenches - robot.gravity_wrench()
    write_path_csv(csv_in, robot, path)
    assert bench_main(common + ['--wrench-excludes-weight', '--out',
                                str(tmp_path / 'c.csv')]) == 0
    b, c = (np.genfromtxt(tmp_path / name, delimiter=',', names=True)
            for name in ('b.csv', 'c.csv'))
    assert b['converged'].all() and c['converged'].all()
    for k, column in enumerate(('x', 'y', 'z', 'roll', 'pitch', 'yaw')):
        np.testing.assert_allclose(b[column], path.poses[:, k], atol=1e-6)
        np.testing.assert_allclose(c[column], b[column], atol=1e-9)


def mixed_cable_robot(model):
    """Four cables of three kinds: E0, d0, the mass per length and the limits per cable."""
    extra = {'robot.cable_young_modulus': [70e9, 70e9, 30e9, 120e9],
             'robot.cable_diameter': [0.005, 0.004, 0.006, 0.003],
             'robot.min_tension': [0.5, 0.5, 1.0, 0.2],
             'robot.max_tension': [400.0, 300.0, 500.0, 200.0]}
    if model == 'catenary':
        extra.update({'robot.cable_model': 'catenary',
                      'robot.cable_mass_per_length': [0.1, 0.05, 0.2, 0.02]})
    return com_robot(4, 31, (0.0, 0.0, 0.0), **extra)


def test_cable_properties_take_one_value_or_one_per_cable():
    params, _ = random_robot_parameters(4, 1)
    one = robot_from_parameters(params)
    assert isinstance(one.cable_young_modulus, float) and isinstance(one.axial_stiffness, float)
    robot, _ = mixed_cable_robot('catenary')
    assert robot.axial_stiffness.shape == (4,) and robot.cable_weight.shape == (4,)
    assert robot.per_cable(one.cable_diameter) == [one.cable_diameter] * 4
    for key, value, message in (
            ('robot.cable_diameter', [0.005, 0.004], 'must have 1 or m = 4 values, got 2'),
            ('robot.cable_young_modulus', [70e9, 0.0, 70e9, 70e9], 'must be finite and > 0'),
            ('robot.min_tension', [1.0, -1.0, 1.0, 1.0], 'must be finite and >= 0'),
            ('robot.max_tension', [1.0, 100.0, 100.0, 100.0],
             r'must be > robot.min_tension = \[2.0, 0.0, 0.0, 0.0\]')):
        bad = {**params, key: value}
        if key == 'robot.max_tension':
            bad['robot.min_tension'] = [2.0, 0.0, 0.0, 0.0]
        pattern = message if key == 'robot.max_tension' else f'{key} {message}'
        with pytest.raises(RobotDescriptionError, match=pattern):
            robot_from_parameters(bad)


@pytest.mark.parametrize('model', ['elastic', 'catenary'])
def test_mixed_cables_round_trip_and_keep_their_own_limits(model):
    robot, height = mixed_cable_robot(model)
    problem = make_residual(robot)
    rng = np.random.default_rng(2)
    forces = rng.uniform(5, 20, 4) if model == 'elastic' else np.concatenate(
        [rng.uniform(5, 20, 4), rng.uniform(-2, 30, 4)])
    y = np.concatenate([[0.1, -0.1, height - 1.5, 0.05, -0.04, 0.1], forces])
    x = np.concatenate([rng.uniform(1.5, 2.5, 4), robot.gravity_wrench()])
    target = problem.target(x)
    assert_jacobian_matches(problem, y, target)
    poses = np.array([[0.1 * np.cos(a), 0.1 * np.sin(a), height - 1.5, 0.02, -0.03, 0.1]
                      for a in np.linspace(0, 2, 6)])
    tensions = np.array([1.4, 1.0, 1.6, 1.2]) * robot.weight / 4
    path = ground_truth_path(robot, poses, tensions)
    # Each cable stretches by its own stiffness: the same tension, other lengths.
    uniform = ground_truth_path(dataclasses.replace(
        robot, cable_young_modulus=70e9, cable_diameter=0.005,
        cable_mass_per_length=0.1 if model == 'catenary' else 0.0), poses, tensions)
    assert np.abs(path.lengths - uniform.lengths).max() > 1e-5
    assert_path_solved(robot, path)
    # The limits are each cable's: the fourth cable's, below its tension, refuses the truth
    # that the others' limits allow; the answer is another equilibrium within every
    # cable's limits, or none, saying which limit.
    limit = 0.9 * tensions[3]
    low = dataclasses.replace(robot, max_tension=np.array([400.0, 300.0, 500.0, limit]))
    estimator = make_estimator('lm', low)
    estimator.seed(np.concatenate([path.poses[0], path.tensions[0]]))
    result = estimator.solve(path.lengths[0], path.wrenches[0])
    if result.converged:
        assert np.abs(result.pose - path.poses[0]).max() > 1e-3
        assert np.all(np.maximum(result.tensions, result.exit_tensions)
                      <= low.max_tension + 1e-9)
    else:
        assert Status.IMPLAUSIBLE_TENSION in (result.status, result.cause), result.status
        assert 'robot.max_tension' in result.message, result.message    # it names the limit


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_a_payload_changes_mass_and_centre_of_mass_at_run_time_warm(method):
    robot, height = com_robot(4, 51, (0.0, 0.0, -0.05))
    poses = np.array([[0.1 * np.cos(a), 0.1 * np.sin(a), height - 1.5, 0.02, -0.03, 0.1]
                      for a in np.linspace(0, 2, 8)])
    tensions = np.full(4, 1.4 * robot.weight / 4)
    heavy = dataclasses.replace(robot, platform_mass=robot.platform_mass + 1.5,
                                center_of_mass=np.array([0.01, 0.0, -0.12]))
    before = ground_truth_path(robot, poses[:4], tensions)
    after = ground_truth_path(heavy, poses[4:], tensions * 1.3)
    estimator = make_estimator(method, robot)
    for i in range(4):
        assert estimator.solve(before.lengths[i], before.wrenches[i]).converged
    estimator.set_platform(heavy.platform_mass, heavy.center_of_mass)
    for i in range(4):
        result = estimator.solve(after.lengths[i], after.wrenches[i])
        assert result.converged, result.message
        assert not result.recovered                        # the warm start was kept
        assert np.abs(result.pose - after.poses[i]).max() < 1e-6
        assert np.abs(result.tensions - after.tensions[i]).max() < 1e-4
    with pytest.raises(RobotDescriptionError, match='robot.platform_mass must be finite'):
        estimator.set_platform(-1.0)
    with pytest.raises(RobotDescriptionError, match='robot.center_of_mass must have 3'):
        estimator.set_platform(center_of_mass=[0.0, 0.1])
    assert estimator.robot.platform_mass == heavy.platform_mass


def test_the_trainer_reads_a_log_in_the_wrench_convention_of_the_bench(tmp_path):
    from cdpr_fk_ros.train import main as train_main
    params, _ = random_robot_parameters(4, 7)
    params['robot.center_of_mass'] = [0.0, 0.01, -0.1]
    yaml_file = write_robot_yaml(tmp_path / 'robot.yaml', params)
    robot = robot_from_parameters(params)
    path = sample_gravity_path(robot, 3, rng=np.random.default_rng(1))
    log = tmp_path / 'log.csv'
    write_path_csv(log, robot, path)
    out = tmp_path / 'w.npz'
    # Wrench columns with the weight at P cannot hold for this robot: refused, no file.
    assert train_main(['--params', str(yaml_file), '--out', str(out), '--from-log',
                       str(log), '--max-seconds', '1']) == 2
    assert not out.exists()
