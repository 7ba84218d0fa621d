"""The unsupervised trainer: it learns the map from measurements alone, and uses it."""

import json
import re

import numpy as np
import pytest

from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import sample_gravity_path
from cdpr_fk_ros.robot import read_parameters_file, robot_from_parameters
from cdpr_fk_ros.train import train

from conftest import PAPER_YAML, random_robot, random_robot_parameters, write_robot_yaml
from test_bench import run
from test_learned import FROM_THE_MAP


def _prediction_errors(estimator, path):
    net = estimator.net
    xn = np.array([net.normalize(x) for x in np.hstack([path.lengths, path.wrenches])])
    outputs = net.forward(xn)[1]
    return np.linalg.norm(outputs[:, :3] - path.poses[:, :3], axis=1)


def test_training_on_measurements_alone_learns_the_map_and_starts_cold_solves(tmp_path):
    robot, _ = random_robot(4, 11)
    rng = np.random.default_rng(1)
    workspace, held_out = (sample_gravity_path(robot, n, rng=rng) for n in (100, 25))
    estimator = make_estimator('ufknn', robot, {'ufknn.hidden': 16})
    # Only lengths and wrenches go in: the truth of the samples is never passed.
    summary = train(estimator, np.hstack([workspace.lengths, workspace.wrenches]),
                    max_seconds=60.0, max_steps=200)
    assert summary['loss'] < 1e-2 * summary['loss_start'] and summary['steps'] > 10
    errors = _prediction_errors(estimator, held_out)
    # Against a network that outputs one solution everywhere (where training starts).
    spread = np.linalg.norm(held_out.poses[:, :3] - held_out.poses[:, :3].mean(axis=0),
                            axis=1)
    assert np.median(errors) < 0.2 * np.median(spread), (np.median(errors),
                                                         np.median(spread))
    weights = tmp_path / 'learned.npz'
    estimator.save(weights, workspace='test')
    fresh = make_estimator('ufknn', robot, {'ufknn.hidden': 16})
    fresh.load(weights)
    seeded = make_estimator('ufknn', robot, {'ufknn.hidden': 16})
    learned_starts = 0
    for i in range(len(held_out)):
        x = (held_out.lengths[i], held_out.wrenches[i])
        fresh.reset()
        result = fresh.solve(*x)
        # Right either way: from the prediction, or from the seeds where it fell short.
        assert result.converged and np.abs(result.pose - held_out.poses[i]).max() < 1e-6
        if result.start in FROM_THE_MAP:
            learned_starts += 1
            seeded.reset()
            assert result.iterations < seeded.solve(*x).iterations, i
    assert learned_starts >= 0.6 * len(held_out), learned_starts
    # Warm solves along a jumpy sequence (each equilibrium far from the last): the learned
    # map, as the predictor's candidate or as the cold start, saves most of the work.
    iterations = {}
    for name, estimator in (('learned', fresh), ('plain', seeded)):
        estimator.reset()
        total = 0
        for i in range(len(held_out)):
            result = estimator.solve(held_out.lengths[i], held_out.wrenches[i])
            assert result.converged and np.abs(result.pose - held_out.poses[i]).max() < 1e-6
            total += result.iterations
        iterations[name] = total
    assert iterations['learned'] < 0.5 * iterations['plain'], iterations
    # Another robot refuses the file, naming why.
    params, _ = random_robot_parameters(4, 12)
    other = make_estimator('ufknn', robot_from_parameters(params), {'ufknn.hidden': 16})
    with pytest.raises(ValueError, match='trained for another robot'):
        other.load(weights)


def test_the_trainer_command_runs_on_the_workspace_and_on_a_log(tmp_path):
    params, _ = random_robot_parameters(4, 11)
    params['ufknn.hidden'] = 16                     # read by the trainer and the bench
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    done = run('cdpr_fk_ros.train', '--params', str(robot_yaml), '--out',
               str(tmp_path / 'w.npz'), '--max-seconds', '6', '--samples', '40',
               '--summary', str(tmp_path / 'summary.json'))
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    # Sampling gets 60 % of the budget: it may find fewer than asked, and says so.
    found = summary['samples']
    assert 0 < found <= 40 and summary['kept'] == found and summary['tried'] >= found
    assert summary['kept_share'] == pytest.approx(found / summary['tried'])
    assert summary['loss'] < summary['loss_start'] and 'loss' in done.stderr
    assert (found == 40) == ('warning: found' not in done.stderr)
    log = tmp_path / 'log.csv'
    assert run('cdpr_fk_ros.path', '--params', str(robot_yaml), '--out', str(log),
               '--random', '30').returncode == 0
    done = run('cdpr_fk_ros.train', '--params', str(robot_yaml), '--out',
               str(tmp_path / 'w2.npz'), '--max-seconds', '40', '--from-log', str(log),
               '--summary', str(tmp_path / 'summary2.json'))
    assert done.returncode == 0, done.stderr
    # Each row of the log is solved (the model's own answer, a full cold start: about
    # 0.2 s a row here) before training.
    assert json.loads((tmp_path / 'summary2.json').read_text())['samples'] == 30
    # The bench uses the learned map for its cold solves.
    done = run('cdpr_fk_ros.bench', '--params', str(robot_yaml), '--path', str(log),
               '--method', 'ufknn', '--out', str(tmp_path / 'o.csv'), '--cold',
               '--weights-in', str(tmp_path / 'w2.npz'))
    assert done.returncode == 0 and '30/30 rows converged' in done.stdout, done.stderr


def test_a_node_saves_the_learned_map_back_not_the_weights_it_moved(tmp_path):
    robot, _ = random_robot(4, 11)
    path = sample_gravity_path(robot, 30, rng=np.random.default_rng(2))
    estimator = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    train(estimator, np.hstack([path.lengths, path.wrenches]), max_seconds=30, max_steps=20)
    first = tmp_path / 'a.npz'
    estimator.save(first, workspace='sampled')
    loaded = make_estimator('ufknn', robot, {'ufknn.hidden': 8})
    loaded.load(first)
    for i in range(10):                          # warm solves move the live weights
        assert loaded.solve(path.lengths[i], path.wrenches[i]).converged
    second = tmp_path / 'b.npz'
    loaded.save(second)
    with np.load(first) as a, np.load(second) as b:
        for key in ('W', 'B', 'V', 'x_ref', 'offset'):
            np.testing.assert_array_equal(a[key], b[key])
        assert str(b['workspace']) == 'sampled'


def test_the_workspace_sampler_stops_at_its_time_budget_with_what_it_found():
    robot, _ = random_robot(4, 11)
    path = sample_gravity_path(robot, 100000, rng=np.random.default_rng(3), max_seconds=2.0)
    assert 0 < len(path) < 100000
    with pytest.raises(ValueError, match='found 0 of 5'):
        sample_gravity_path(robot, 5, max_seconds=0.0)


def test_the_report_shows_the_learned_map_with_and_without_its_weights(tmp_path):
    params = read_parameters_file(PAPER_YAML)
    params['ufknn.hidden'] = 16
    robot_yaml = write_robot_yaml(tmp_path / 'robot.yaml', params)
    weights = tmp_path / 'w.npz'
    assert run('cdpr_fk_ros.train', '--params', str(robot_yaml), '--out', str(weights),
               '--max-seconds', '4', '--samples', '30').returncode == 0
    out = tmp_path / 'report'
    done = run('cdpr_fk_ros.report', '--params', str(robot_yaml), '--out', str(out),
               '--methods', 'ufknn', '--waypoints', '6', '--weights-in', str(weights),
               '--learned-samples', '6')
    assert done.returncode == 0, done.stderr
    summary = (out / 'summary.md').read_text()
    assert '## The learned map' in summary and (out / 'learned_map.png').stat().st_size
    rows = re.findall(r'^\| (reference path under gravity|random workspace) \((\d+)\) \| '
                      r'([0-9.e+-]+) / [0-9.e+-]+ \| ([0-9.e+-]+) / [0-9.e+-]+ \| (\d+)/(\d+) / '
                      r'(\d+)/\d+ \|', summary, re.M)
    assert [name for name, *_ in rows] == ['reference path under gravity',
                                           'random workspace'], summary
    assert int(rows[1][1]) == 6 and 1 <= int(rows[0][1]) <= 6
    for _, n, prediction, reuse, right_with, count, right_without in rows:
        assert float(prediction) > 0 and float(reuse) > 0
        # Cold solves reach the truth, with the weights and without.
        assert int(right_with) == int(right_without) == int(count) == int(n)
    # Weights of another robot are refused before any work, naming why.
    other = tmp_path / 'other.yaml'
    other_params = dict(params, **{'robot.platform_mass': params['robot.platform_mass'] * 2})
    write_robot_yaml(other, other_params)
    done = run('cdpr_fk_ros.report', '--params', str(other), '--out', str(out),
               '--methods', 'ufknn', '--waypoints', '6', '--weights-in', str(weights))
    assert done.returncode == 2 and 'trained for another robot' in done.stderr
