"""Robot description, kinematics, residual and Jacobian."""

import numpy as np
import pytest

from cdpr_fk_ros.kinematics import (actuated_lengths, balanced_wrench, elongated_lengths,
                                    rotation_and_derivatives, rotation_matrix,
                                    wrench_matrix)
from cdpr_fk_ros.residual import GeometricoStaticResidual
from cdpr_fk_ros.robot import RobotDescriptionError, load_robot_file, robot_from_parameters

from conftest import PAPER_YAML, random_robot, random_robot_parameters, write_robot_yaml


def test_paper_robot_matches_table_1(paper_robot):
    assert paper_robot.m == 4
    assert paper_robot.platform_mass == 5.6
    assert paper_robot.characteristic_length == 0.396
    assert paper_robot.axial_stiffness == pytest.approx(70e9 * np.pi * 0.005 ** 2 / 4)
    assert paper_robot.exit_points[:, 2].tolist() == [2.76] * 4
    spans = paper_robot.exit_points.max(axis=0) - paper_robot.exit_points.min(axis=0)
    assert spans[:2] == pytest.approx([4.24, 3.67])


def test_rotation_is_zyx_and_derivatives_match_finite_differences():
    roll, pitch, yaw = 0.3, -0.2, 1.1
    rz = rotation_matrix(0, 0, yaw)
    ry = rotation_matrix(0, pitch, 0)
    rx = rotation_matrix(roll, 0, 0)
    assert np.allclose(rotation_matrix(roll, pitch, yaw), rz @ ry @ rx)
    assert np.allclose(rz[:2, :2], [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    d = rotation_and_derivatives(roll, pitch, yaw)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        numeric = (rotation_matrix(*(np.array([roll, pitch, yaw]) + e))
                   - rotation_matrix(*(np.array([roll, pitch, yaw]) - e))) / (2 * h)
        assert np.allclose(d[k + 1], numeric, atol=1e-8)


def test_elastic_cables_stretch_by_eq_2(paper_robot):
    pose = np.array([0.1, 0.2, 1.2, 0.0, 0.0, 0.0])
    tensions = np.array([15.0, 18.0, 25.0, 20.0])
    loaded = elongated_lengths(paper_robot, pose)
    actuated = actuated_lengths(paper_robot, pose, tensions)
    assert np.allclose(loaded - actuated,
                       tensions * actuated / paper_robot.axial_stiffness, rtol=1e-12)


def test_gravity_alone_is_balanced_by_upward_pull(paper_robot):
    pose = np.array([0.0, 0.0, 1.2, 0.0, 0.0, 0.0])
    w = wrench_matrix(paper_robot, pose)
    t = np.linalg.lstsq(w, -paper_robot.gravity_wrench() * -1, rcond=None)[0]
    # Symmetric robot under its own weight: all four cables share the load equally.
    assert np.allclose(t, t.mean()) and t.mean() > 0
    assert np.allclose(balanced_wrench(paper_robot, pose, t), paper_robot.gravity_wrench(),
                       atol=1e-9)


@pytest.mark.parametrize('m,seed', [(4, 0), (3, 1), (4, 2), (8, 3)])
def test_residual_is_zero_at_truth_and_jacobian_matches_finite_differences(
        m, seed, paper_robot):
    robot = paper_robot if seed == 0 else random_robot(m, seed)[0]
    rng = np.random.default_rng(seed)
    pose = np.array([0.1, -0.2, 1.0, 0.05, -0.03, 0.2])
    tensions = rng.uniform(5, 30, m)
    problem = GeometricoStaticResidual(robot, mu=50.0)
    x = np.concatenate([actuated_lengths(robot, pose, tensions),
                        balanced_wrench(robot, pose, tensions)])
    target = problem.target(x)
    y = np.concatenate([pose, tensions])
    residual, _ = problem.evaluate(y, target)
    assert np.abs(residual).max() < 1e-12
    assert np.abs(problem.residual(y, target)).max() < 1e-12

    y = y + rng.normal(0, 0.05, y.shape)
    residual, jac = problem.evaluate(y, target)
    assert np.allclose(residual, problem.residual(y, target), atol=1e-14)
    numeric = np.empty_like(jac)
    h = 1e-6
    for j in range(len(y)):
        e = np.zeros_like(y)
        e[j] = h
        numeric[:, j] = (problem.residual(y + e, target)
                         - problem.residual(y - e, target)) / (2 * h)
    assert np.abs(jac - numeric).max() < 1e-7 * max(1.0, np.abs(jac).max())


def test_residual_is_the_homogenized_loss_of_eq_10(paper_robot):
    pose = np.array([0.0, 0.1, 1.1, 0.0, 0.02, 0.0])
    t = np.array([15.0, 18.0, 25.0, 20.0])
    lengths = actuated_lengths(paper_robot, pose, t) + 0.001
    wrench = balanced_wrench(paper_robot, pose, t) + np.array([0, 0, 0.5, 0.1, 0, 0])
    problem = GeometricoStaticResidual(paper_robot, mu=50.0)
    r = problem.residual(np.concatenate([pose, t]), problem.target(
        np.concatenate([lengths, wrench])))
    r_char, weight = paper_robot.characteristic_length, paper_robot.weight
    homogenized = np.concatenate([wrench[:3], wrench[3:] / r_char])
    expected = (np.sum((lengths - actuated_lengths(paper_robot, pose, t)) ** 2) / r_char ** 2
                + 50.0 * (np.linalg.norm(
                    -wrench_matrix(paper_robot, pose) @ t + homogenized) / weight) ** 2)
    assert r @ r == pytest.approx(expected, rel=1e-12)


def test_robot_file_loads_with_ros_style_floats(tmp_path):
    params, _ = random_robot_parameters(5, 7)
    params['robot.cable_young_modulus'] = '70e9'
    path = write_robot_yaml(tmp_path / 'r.yaml', params)
    text = path.read_text().replace('"70e9"', '70e9')
    path.write_text(text)
    robot, _ = load_robot_file(path)
    assert robot.cable_young_modulus == 70e9
    assert robot.m == 5
    # r = 0: sqrt(mean |b_i|^2).
    b = np.array(params['robot.attachment_points']).reshape(5, 3)
    assert robot.characteristic_length == pytest.approx(np.sqrt(np.mean(np.sum(b ** 2, 1))))


@pytest.mark.parametrize('key,value,message', [
    ('robot.exit_points', [0.0] * 11, 'robot.exit_points must have 3 * m = 12 entries'),
    ('robot.attachment_points', [0.0] * 13, 'robot.attachment_points must have 3 * m = 12'),
    ('robot.cable_names', ['a', 'b'], 'robot.cable_names must name m >= 3 cables, got 2'),
    ('robot.cable_names', ['a', 'b', 'a', 'c'], 'robot.cable_names has duplicates'),
    ('robot.platform_mass', -1.0, 'robot.platform_mass must be finite and > 0, got -1.0'),
    ('robot.platform_mass', 0.0, 'robot.platform_mass must be finite and > 0, got 0.0'),
    ('robot.cable_young_modulus', 0.0, 'robot.cable_young_modulus must be finite and > 0'),
    ('robot.cable_diameter', float('nan'), 'robot.cable_diameter must be finite and > 0'),
    ('robot.platform_mass', 'heavy', "robot.platform_mass must be a number, got 'heavy'"),
    ('robot.exit_points', [float('nan')] * 12, 'robot.exit_points must be finite'),
    ('robot.gravity', -9.81, 'robot.gravity must be finite and > 0, got -9.81'),
    ('robot.cable_modle', 'catenary', 'unknown key robot.cable_modle'),
    ('robot.min_tension', -1.0, 'robot.min_tension must be finite and >= 0, got -1.0'),
    ('robot.max_tension', 0.0, 'robot.max_tension must be finite and > 0, got 0.0'),
    ('robot.min_tension', 1e12, 'robot.max_tension must be > robot.min_tension'),
])
def test_invalid_robot_descriptions_are_refused_naming_key_and_value(key, value, message):
    params, _ = random_robot_parameters(4, 3)
    params[key] = value
    with pytest.raises(RobotDescriptionError) as error:
        robot_from_parameters(params)
    assert message in str(error.value)


def test_missing_keys_and_bad_files_are_refused(tmp_path):
    params, _ = random_robot_parameters(4, 3)
    del params['robot.platform_mass']
    with pytest.raises(RobotDescriptionError, match='robot.platform_mass is required'):
        robot_from_parameters(params)
    with pytest.raises(RobotDescriptionError, match='cannot read parameters file'):
        load_robot_file(tmp_path / 'missing.yaml')
    (tmp_path / 'x.yaml').write_text('other:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(RobotDescriptionError, match="no '/\\*\\*' section"):
        load_robot_file(tmp_path / 'x.yaml')


def test_node_section_overrides_wildcard(tmp_path):
    text = PAPER_YAML.read_text() + (
        '\nfk_node:\n  ros__parameters:\n    robot.platform_mass: 7.0\n')
    (tmp_path / 'p.yaml').write_text(text)
    assert load_robot_file(tmp_path / 'p.yaml')[0].platform_mass == 5.6
    assert load_robot_file(tmp_path / 'p.yaml', 'fk_node')[0].platform_mass == 7.0
