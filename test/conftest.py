"""Shared fixtures: the paper robot and random robots, all built in memory."""

import os
import pathlib

import numpy as np
import pytest

from cdpr_fk_ros.robot import load_robot_file, robot_from_parameters

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAPER_YAML = ROOT / 'config' / 'paper_robot.yaml'
# Before any participant exists (see the file); node processes the tests start inherit it.
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE',
                      str(ROOT / 'test' / 'fastdds_no_intraprocess.xml'))


@pytest.fixture(scope='session')
def paper_robot():
    return load_robot_file(PAPER_YAML)[0]


def random_robot_parameters(m, seed):
    """A suspended robot: exit points on a ring at the top, platform points near P."""
    rng = np.random.default_rng(seed)
    angles = np.linspace(0, 2 * np.pi, m, endpoint=False) + rng.uniform(-0.3, 0.3, m)
    radius = rng.uniform(1.5, 3.0)
    height = rng.uniform(2.0, 3.5)
    exits = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                             height + rng.uniform(-0.2, 0.2, m)])
    size = rng.uniform(0.1, 0.3)
    attach = np.column_stack([size * np.cos(angles), size * np.sin(angles),
                              rng.uniform(0.0, 0.1, m)])
    return {
        'robot.cable_names': [f'w{i}' for i in rng.permutation(m)],
        'robot.exit_points': exits.ravel().tolist(),
        'robot.attachment_points': attach.ravel().tolist(),
        'robot.platform_mass': float(rng.uniform(2.0, 10.0)),
        'robot.characteristic_length': 0.0,
        'robot.cable_young_modulus': float(rng.uniform(20e9, 100e9)),
        'robot.cable_diameter': float(rng.uniform(0.002, 0.006)),
    }, height


def random_robot(m, seed):
    params, height = random_robot_parameters(m, seed)
    return robot_from_parameters(params), height


def write_robot_yaml(path, params):
    """A ROS 2 parameters file for ``params``."""
    lines = ['/**:', '  ros__parameters:']
    for key, value in params.items():
        lines.append(f'    {key}: {value!r}'.replace("'", '"'))
    pathlib.Path(path).write_text('\n'.join(lines) + '\n')
    return path


@pytest.fixture
def domain_id():
    """A ROS domain id of this test run's own (isolates concurrent runs)."""
    return int(os.environ.get('CDPR_TEST_DOMAIN_ID', 100 + os.getpid() % 100))


def assert_jacobian_matches(problem, y, target):
    """A residual's analytic Jacobian at y against central differences (steps 1e-6 of each
    unknown, at least 1e-6), to 1e-7 of its largest entry; returns (residual, Jacobian)."""
    residual, jac = problem.evaluate(y, target)
    numeric = np.empty_like(jac)
    for k in range(len(y)):
        e = np.zeros(len(y))
        e[k] = 1e-6 * max(1.0, abs(y[k]))
        numeric[:, k] = (problem.residual(y + e, target) - problem.residual(y - e, target)) \
            / (2 * e[k])
    np.testing.assert_allclose(jac, numeric, atol=1e-7 * np.abs(jac).max())
    return residual, jac


def assert_path_solved(robot, path, methods=('lm', 'ufknn')):
    """Each method, warm along ``path`` from a cold start, gives every waypoint's pose
    within 1e-6 m / rad and tensions within 1e-4 N; returns {method: [SolveResult]}."""
    from cdpr_fk_ros.methods import make_estimator
    solved = {}
    for method in methods:
        estimator = make_estimator(method, robot)
        solved[method] = []
        for i in range(len(path)):
            result = estimator.solve(path.lengths[i], path.wrenches[i])
            assert result.converged, result.message
            assert np.abs(result.pose - path.poses[i]).max() < 1e-6
            assert np.abs(result.tensions - path.tensions[i]).max() < 1e-4
            solved[method].append(result)
    return solved
