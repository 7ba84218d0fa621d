"""Forward geometrico-static solves: LM and UFKNN, cold and warm, paper and random robots."""

import numpy as np
import pytest

from cdpr_fk_ros.estimator import SolveResult, seed_guesses, Start, Status
from cdpr_fk_ros.lm import LMEstimator
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.ufknn import UFKNNEstimator

from conftest import random_robot

POSITION_TOL, ORIENTATION_TOL, TENSION_TOL = 1e-6, 1e-6, 1e-4


def robot_and_path(case, paper_robot, waypoints=40):
    if case == 'paper':
        return paper_robot, ground_truth_path(paper_robot, spiral(waypoints=waypoints),
                                              default_tensions(paper_robot))
    m, seed = case
    robot, height = random_robot(m, seed)
    rng = np.random.default_rng(seed)
    poses = spiral(center=(0.05, -0.05), radius=0.3, z_start=height - 1.8,
                   z_end=height - 1.0, turns=1.0, waypoints=waypoints,
                   orientation=(0.05, -0.04, 0.1))
    return robot, ground_truth_path(robot, poses, rng.uniform(0.5, 1.5, m) * robot.weight / m)


def assert_matches_truth(result, path, i):
    assert result.converged, result.message
    assert np.abs(result.pose[:3] - path.poses[i, :3]).max() < POSITION_TOL
    assert np.abs(result.pose[3:] - path.poses[i, 3:]).max() < ORIENTATION_TOL
    assert np.abs(result.tensions - path.tensions[i]).max() < TENSION_TOL


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
@pytest.mark.parametrize('case', ['paper', (3, 11), (4, 12), (8, 13)])
def test_cold_start_then_warm_start_reproduce_ground_truth(method, case, paper_robot):
    robot, path = robot_and_path(case, paper_robot)
    estimator = make_estimator(method, robot)
    for i in range(len(path)):
        result = estimator.solve(path.lengths[i], path.wrenches[i])
        assert_matches_truth(result, path, i)
        assert result.recovered or i > 0
        # Only the first is a cold start: then the last solution, or the descent from it.
        assert (result.start is Start.SEEDS) if i == 0 else \
            (result.start in (Start.WARM, Start.RELAX)), (i, result.start)
        assert result.solve_time > 0 and result.iterations >= 0


@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_the_result_says_where_its_solve_started(method, paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=40), default_tensions(paper_robot))
    estimator = make_estimator(method, paper_robot)
    assert estimator.solve(path.lengths[0], path.wrenches[0]).start is Start.SEEDS
    for i in (1, 2):
        assert estimator.solve(path.lengths[i], path.wrenches[i]).start is Start.WARM
    assert estimator.solve(path.lengths[2] * 100, path.wrenches[2]).start is Start.NONE
    # Across the whole spiral: LM's trust region bridges it from the last solution; UFKNN's
    # updates do not, and the energy descent from the last pose does.
    result = estimator.solve(path.lengths[39], path.wrenches[39])
    assert_matches_truth(result, path, 39)
    assert result.start is {'lm': Start.WARM, 'ufknn': Start.RELAX}[method]
    assert not result.recovered


def test_seed_guesses_fit_the_lengths_as_rigid_cables(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=3), default_tensions(paper_robot))
    guess = next(seed_guesses(paper_robot, path.lengths[0], path.wrenches[0]))
    # Orientation 0 is the truth here; elastic stretch is the only difference (~1e-5 m).
    assert np.abs(guess[:3] - path.poses[0, :3]).max() < 1e-3
    assert np.all(guess[6:] > 0)


def test_invalid_measurements_are_refused_and_do_not_poison_the_warm_start(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=5), default_tensions(paper_robot))
    for method in ('lm', 'ufknn'):
        estimator = make_estimator(method, paper_robot)
        assert_matches_truth(estimator.solve(path.lengths[0], path.wrenches[0]), path, 0)
        # Each with the names its refusal gives: the field, the value, the limit.
        too_long = path.lengths[1] * 100
        bad = [(np.array([np.nan, 1, 1, 1.0]), path.wrenches[1], ('lengths', 'nan')),
               (path.lengths[1], np.full(6, np.inf), ('wrench', 'inf')),
               (-path.lengths[1], path.wrenches[1], ('lengths', repr(float(-path.lengths[1][0])))),
               (too_long, path.wrenches[1],
                ('lengths', repr(float(too_long[0])), f'{estimator.max_length:.6g}')),
               (path.lengths[1][:3], path.wrenches[1], ('lengths', '(4,)', '(3,)'))]
        for lengths, wrench, names in bad:
            result = estimator.solve(lengths, wrench)
            assert result.status is Status.INPUT_REFUSED and not result.converged
            assert result.start is Start.NONE
            assert all(name in result.message for name in names), (names, result.message)
            assert np.all(np.isnan(result.y))
        result = estimator.solve(path.lengths[1], path.wrenches[1])
        assert_matches_truth(result, path, 1)
        assert not result.recovered


def test_unreachable_measurement_is_flagged_and_the_next_good_one_recovers(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=4), default_tensions(paper_robot))
    estimator = UFKNNEstimator(paper_robot)
    estimator.solve(path.lengths[0], path.wrenches[0])
    # Lengths no pose can have: exit points 1 and 2 are 4.24 m apart.
    impossible = np.array([0.2, 0.2, 3.0, 3.0])
    result = estimator.solve(impossible, path.wrenches[1])
    assert not result.converged
    assert_matches_truth(estimator.solve(path.lengths[1], path.wrenches[1]), path, 1)


def test_ufknn_is_deterministic_and_weights_round_trip(tmp_path, paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=10), default_tensions(paper_robot))
    first, second = UFKNNEstimator(paper_robot), UFKNNEstimator(paper_robot)
    for i in range(6):
        a = first.solve(path.lengths[i], path.wrenches[i])
        b = second.solve(path.lengths[i], path.wrenches[i])
        assert np.array_equal(a.y, b.y)
    first.save(tmp_path / 'w.npz')
    restarted = UFKNNEstimator(paper_robot)
    restarted.load(tmp_path / 'w.npz')
    result = restarted.solve(path.lengths[6], path.wrenches[6])
    assert_matches_truth(result, path, 6)
    assert not result.recovered            # warm at once: no cold start after a restart
    other = UFKNNEstimator(paper_robot, hidden=8)
    with pytest.raises(ValueError, match='h = 64; this estimator has m = 4, h = 8'):
        other.load(tmp_path / 'w.npz')


def test_ufknn_paper_mode_stops_at_the_paper_threshold(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=50), default_tensions(paper_robot))
    estimator = make_estimator('ufknn_paper', paper_robot)
    estimator.seed(np.concatenate([path.poses[0], path.tensions[0]]))
    for i in range(3):
        result = estimator.solve(path.lengths[i], path.wrenches[i])
        assert result.converged, result.message
        assert result.loss < 1e-4
        assert result.iterations < estimator.max_iterations


def test_lm_uses_table_1_tolerances_by_default(paper_robot):
    estimator = LMEstimator(paper_robot)
    assert estimator.tolerance == 1e-8 and estimator.max_evaluations == 50000
    with pytest.raises(ValueError, match='tolerance must be in \\(0, 1\\), got 2'):
        LMEstimator(paper_robot, tolerance=2)


def test_failed_result_has_nan_outputs():
    result = SolveResult.failed(4, 'why')
    assert result.y.shape == (10,) and np.all(np.isnan(result.y)) and not result.converged


def test_absurd_wrench_is_refused_naming_the_limit(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=2), default_tensions(paper_robot))
    estimator = make_estimator('lm', paper_robot)
    result = estimator.solve(path.lengths[0], [0, 0, -1e200, 0, 0, 0])
    assert result.status is Status.INPUT_REFUSED and result.input_error
    names = ('wrench', '-1e+200', f'{estimator.max_wrench:.6g}')
    assert all(name in result.message for name in names), result.message


def test_the_predictor_counts_a_skip_as_a_gap_and_jitter_as_one_step():
    from cdpr_fk_ros.ufknn import _EXTRAPOLATION, extrapolation_weights
    times = [5.0, 4.0, 3.0, 2.0, 1.0, 0.0]
    np.testing.assert_array_equal(extrapolation_weights(times, 6.0), _EXTRAPOLATION)
    jitter = [t + dt for t, dt in zip(times, (0.1, -0.05, 0.08, 0.0, -0.1, 0.03))]
    np.testing.assert_array_equal(extrapolation_weights(jitter, 6.02), _EXTRAPOLATION)
    # Three steps skipped: linear extrapolation over the true four steps, no higher order.
    gap = extrapolation_weights(times, 9.0)
    np.testing.assert_allclose(gap[1], [5.0, -4.0, 0, 0, 0, 0])
    np.testing.assert_allclose(gap[2:], np.tile(gap[1], (4, 1)))
    # A gap inside the history: the samples are placed at their true step counts.
    np.testing.assert_allclose(extrapolation_weights([5.0, 2.0, 1.0], 6.0)[1],
                               [4 / 3, -1 / 3, 0.0])


def test_a_warm_start_across_skipped_measurements_with_stamps_stays_quick(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=400),
                             default_tensions(paper_robot))
    skipped = list(range(0, 40)) + list(range(60, 70))
    after, segments = {}, {}
    for stamps in (True, False):
        estimator = make_estimator('ufknn', paper_robot)
        iterations = []
        for i in skipped:
            result = estimator.solve(path.lengths[i], path.wrenches[i],
                                     i * 1e-3 if stamps else None)
            assert result.converged and (i == 0 or not result.recovered)
            assert np.abs(result.pose - path.poses[i]).max() < 1e-8
            iterations.append(result.iterations)
        after[stamps] = iterations[40:]
        segments[stamps] = estimator.health()['segments']
    # With stamps the gap is a gap: the predictor extrapolates over its true length. Without
    # them it is a jump, a new segment started from the newest sample alone: a few more
    # iterations, but no extrapolation across it (which misled the predictor).
    assert segments == {True: 0, False: 1}, segments
    assert max(after[True]) <= 8 and max(after[False]) <= 8, after
    assert sum(after[True]) < sum(after[False]), after


@pytest.mark.parametrize('mode', ['ufknn', 'ufknn_paper'])
def test_backpropagate_is_the_gradient_of_the_loss_for_w_b_and_v(paper_robot, mode):
    path = ground_truth_path(paper_robot, spiral(waypoints=5), default_tensions(paper_robot))
    estimator = make_estimator(mode, paper_robot)
    net, problem = estimator.net, estimator.problem
    rng = np.random.default_rng(3)
    net.output[...] = rng.normal(0.0, 0.1, net.output.shape)     # away from V = 0
    x = np.concatenate([path.lengths[2], path.wrenches[2]])
    target = problem.target(x)
    xn = net.normalize(x)

    def loss():
        residual = problem.residual(net.forward(xn)[1], target)
        return residual @ residual

    hidden, y = net.forward(xn)
    residual, jac = problem.evaluate(y, target)
    before = net.copy_weights()
    net.backpropagate(xn, hidden, 2.0 * jac.T @ residual, 1.0)       # theta -= dL/dtheta
    after = net.copy_weights()
    net.restore_weights(before)
    for k, (old, new) in enumerate(zip(before, after)):
        gradient = old - new
        array = net._weights_and_bias if k == 0 else net.output
        for index in [tuple(rng.integers(0, n) for n in array.shape) for _ in range(12)]:
            step = 1e-6 * max(1.0, abs(array[index]))
            array[index] += step
            up = loss()
            array[index] -= 2 * step
            down = loss()
            array[index] += step
            numeric = (up - down) / (2 * step)
            assert abs(gradient[index] - numeric) <= 1e-6 * max(1.0, abs(numeric)), (
                k, index, gradient[index], numeric)


def test_the_paper_modes_sigmoids_do_not_start_saturated(paper_robot):
    path = ground_truth_path(paper_robot, spiral(waypoints=50), default_tensions(paper_robot))
    inputs = np.hstack([path.lengths, path.wrenches])

    def saturated(net, weights):
        net.weights[...] = weights
        hidden = np.array([net.forward(net.normalize(x))[0] for x in inputs])
        return np.mean(hidden * (1 - hidden) < 0.01)           # sigma' below 1 % of its top

    net = make_estimator('ufknn_paper', paper_robot).net
    assert saturated(net, net.weights.copy()) < 0.02
    # W ~ N(0, 1/n) on the raw inputs, as before: most units start saturated.
    raw = np.random.default_rng(0).normal(0.0, 1.0 / np.sqrt(inputs.shape[1]),
                                          net.weights.shape)
    net.x_scale[:] = 1.0
    assert saturated(net, raw) > 0.3
