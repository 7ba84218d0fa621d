"""The learned cold start: robust to a poor prediction, counted when it falls back, the
lowest-energy rule where the trainer met several equilibria; the workspace sampler."""

import dataclasses

import numpy as np
import pytest

from cdpr_fk_ros.equilibrium import potential_energy, relax
from cdpr_fk_ros.estimator import Start, Status, seed_guesses
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import gravity_equilibrium, sample_gravity_path
from cdpr_fk_ros.robot import load_robot_file
from cdpr_fk_ros.train import train
from cdpr_fk_ros.workspace import gravity_completion, sample_workspace

from conftest import PAPER_YAML, random_robot

CONFIG_DIR = PAPER_YAML.parent


#: Where a learned cold start's solve starts when the map's answer stands unchecked: its
#: predicted pose with the statics' tensions, or the energy descent from that pose.
FROM_THE_MAP = (Start.LEARNED, Start.LEARNED_DESCENT)


def _trained(robot, samples=40, hidden=8, steps=30):
    estimator = make_estimator('ufknn', robot, {'ufknn.hidden': hidden})
    found = sample_workspace(estimator, samples, rng=np.random.default_rng(5), taut_only=True)
    train(estimator, found.inputs, max_seconds=60.0, max_steps=steps,
          solutions=found.solutions, multiple=found.multiple)
    return estimator


def _exact(result, path, i):
    return result.converged and np.abs(result.pose - path.poses[i]).max() < 1e-6 and \
        np.abs(result.tensions - path.tensions[i]).max() < 1e-4


def test_a_learned_cold_start_does_not_need_the_predicted_tensions():
    robot, _ = random_robot(4, 21)
    estimator = _trained(robot)
    held_out = sample_gravity_path(robot, 12, rng=np.random.default_rng(6))
    # Spoil the map: every predicted tension 20 N high and every angle 0.05 rad off.
    estimator.learned.offset[6:] += 20.0
    estimator.learned.offset[3:6] += 0.05
    for i in range(len(held_out)):
        estimator.reset()
        x = np.concatenate([held_out.lengths[i], held_out.wrenches[i]])
        prediction = estimator.learned.forward(estimator.learned.normalize(x))[1]
        assert np.abs(prediction[6:] - held_out.tensions[i]).max() > 10.0
        result = estimator.solve(held_out.lengths[i], held_out.wrenches[i])
        assert _exact(result, held_out, i) and result.start in FROM_THE_MAP, \
            (i, result.status, result.start)
        assert result.status is Status.CONVERGED and result.recovered
        np.testing.assert_allclose(result.prediction, prediction)
    assert estimator.learned_cold_starts == len(held_out)
    assert estimator.learned_fallbacks == 0 and estimator.learned_seed_checks == 0


def test_a_learned_cold_start_that_fails_falls_back_to_the_seeds_and_is_counted(tmp_path):
    robot, _ = random_robot(4, 21)
    estimator = _trained(robot)
    held_out = sample_gravity_path(robot, 4, rng=np.random.default_rng(7))
    estimator.learned.offset[:3] += 1000.0          # a map that predicts a kilometre off
    for i in range(len(held_out)):
        estimator.reset()
        result = estimator.solve(held_out.lengths[i], held_out.wrenches[i])
        assert _exact(result, held_out, i) and result.start is Start.SEEDS, (i, result.start)
        assert result.status is Status.CONVERGED and result.recovered
        assert estimator.learned_fallbacks == i + 1
    assert estimator.learned_cold_starts == len(held_out)
    # The counters are the estimator's, not the weights file's.
    estimator.save(tmp_path / 'w.npz')
    fresh = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    fresh.load(tmp_path / 'w.npz')
    assert fresh.learned_fallbacks == 0 and fresh.learned_sites is not None


def _two_equilibria():
    """The paper's robot with its cables tied 0.2 m below P, lengths with two stable,
    plausible equilibria: (robot, lengths, low solution, high solution)."""
    robot, _ = load_robot_file(CONFIG_DIR / 'paper_robot.yaml')
    tied = robot.attachment_points.copy()
    tied[:, 2] -= 0.2
    robot = dataclasses.replace(robot, attachment_points=tied)
    lengths = np.array([3.3618416239840374, 3.1207130952225404, 3.1559184710044903,
                        3.348106050238749])
    gravity = robot.gravity_wrench()
    estimator = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    found = []
    for guess in seed_guesses(robot, lengths, gravity):
        pose, tensions, _ = relax(robot, lengths, gravity, guess[:6])
        estimator.reset()
        estimator.seed(np.concatenate([pose, tensions]))
        result = estimator.solve(lengths, gravity)
        if result.converged and not any(np.abs(result.pose - y[:6]).max() < 1e-5
                                        for y in found):
            found.append(result.y)
    energies = [potential_energy(robot, y[:6], lengths, gravity) for y in found]
    assert len(found) >= 2, found
    order = np.argsort(energies)
    return robot, lengths, found[order[0]], found[order[-1]]


@pytest.mark.parametrize('multiple', [False, True])
def test_where_the_trainer_met_several_equilibria_the_lowest_in_energy_is_reported(multiple):
    robot, lengths, low, high = _two_equilibria()
    gravity = robot.gravity_wrench()
    x = np.concatenate([lengths, gravity])
    estimator = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    # A learned map that predicts the higher equilibrium here.
    net = estimator.fresh_network()
    net.x_ref[:] = x
    net.offset[:] = high
    net.output[:] = 0.0
    estimator.adopt_learned_map(net, [x + 0.01, x - 0.01], [multiple, False])
    estimator.reset()
    result = estimator.solve(lengths, gravity)
    assert result.converged
    expected = low if multiple else high
    np.testing.assert_allclose(result.y, expected, atol=1e-6)
    assert result.start is (Start.LEARNED_LOWER_SEED if multiple else Start.LEARNED)
    assert estimator.learned_seed_checks == int(multiple)
    assert result.solutions >= (2 if multiple else 1)
    if multiple:
        assert potential_energy(robot, result.pose, lengths, gravity) < \
            potential_energy(robot, high[:6], lengths, gravity)


def test_the_trainer_records_the_sites_in_the_weights_file(tmp_path):
    robot, _ = random_robot(4, 21)
    estimator = _trained(robot, samples=20, steps=5)
    sites = estimator.learned_sites
    sites.multiple[3] = True                         # as if met there
    estimator.save(tmp_path / 'w.npz', workspace='test')
    loaded = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    loaded.load(tmp_path / 'w.npz')
    np.testing.assert_array_equal(loaded.learned_sites.inputs, sites.inputs)
    np.testing.assert_array_equal(loaded.learned_sites.multiple, sites.multiple)
    assert loaded.learned_sites.near_multiple(sites.inputs[3])


@pytest.mark.parametrize('case', ['catenary', 'six cables'])
def test_the_workspace_sampler_handles_a_catenary_and_a_six_cable_robot(case):
    if case == 'catenary':
        robot, _ = load_robot_file(CONFIG_DIR / 'paper_robot_catenary.yaml')
    else:
        robot, _ = random_robot(6, 31)
    estimator = make_estimator('ufknn', robot, {})
    found = sample_workspace(estimator, 6, rng=np.random.default_rng(2), max_seconds=60)
    assert len(found) == 6 and 0 < found.kept_share <= 1 and found.tried >= 6
    assert found.inputs.shape == (6, robot.m + 6)
    assert found.solutions.shape == (6, estimator.problem.n_unknowns)
    low = robot.exit_points[:, 2].min()
    assert ((found.poses[:, 2] > 0) & (found.poses[:, 2] < low)).all()
    if case == 'catenary':
        assert (found.tensions > 0).all()          # the catenary keeps every cable taut
    # Each sample is the solver's own answer for its measurement.
    check = make_estimator('lm', robot, {})
    for x, pose in zip(found.inputs, found.poses):
        result = check.solve(x[:robot.m], x[robot.m:])
        assert result.converged and np.abs(result.pose - pose).max() < 1e-6
        check.reset()


@pytest.mark.parametrize('case', ['random', 'centre of mass'])
def test_the_samplers_completion_is_the_gravity_equilibrium(case):
    if case == 'random':
        robot, _ = random_robot(4, 11)
    else:
        robot, _ = load_robot_file(CONFIG_DIR / 'large_frame_com.yaml')
    assert robot.offset_mass == (case == 'centre of mass')
    rng = np.random.default_rng(4)
    low, high = robot.exit_points.min(axis=0), robot.exit_points.max(axis=0)
    held = 0
    for _ in range(150):
        pose = np.zeros(6)
        pose[:3] = rng.uniform(low + 0.15 * (high - low), high - 0.15 * (high - low))
        pose[2] = rng.uniform(0.2, 0.8) * low[2]
        pose[5] = rng.uniform(-0.6, 0.6)
        expected = gravity_equilibrium(robot, pose, np.ones(robot.m, dtype=bool))
        got = gravity_completion(robot, pose)
        assert got[2] == expected[2]
        if expected[2]:
            held += 1
            np.testing.assert_allclose(got[0], expected[0], atol=1e-9)
            np.testing.assert_allclose(got[1], expected[1], atol=1e-6)
    assert held >= 2, held


def test_the_workspace_sampler_audits_a_share_by_the_seed_search():
    robot, _ = random_robot(4, 11)
    estimator = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    found = sample_workspace(estimator, 9, rng=np.random.default_rng(5), taut_only=True)
    # The first and every 4th kept sample (or one whose solve from its draw failed).
    assert found.audited[[0, 4, 8]].all() and found.audited.sum() < len(found)
    assert not found.multiple[~found.audited].any()
    check = make_estimator('lm', robot, {})
    for x, y in zip(found.inputs, found.solutions):
        check.reset()
        result = check.solve(x[:robot.m], x[robot.m:])
        assert result.converged and np.abs(result.solution - y).max() < 1e-6
