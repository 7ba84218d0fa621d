"""A query never changes what the next solve does (issue 18's acceptance).

A path is solved twice, by two fresh estimators of each method and each cable model. The
second time every query the package offers on a result runs after every message: the
covariance (boundary-aware, and the conditional one), the stability margin, the
undetermined tensions, the swivel angles, the UFKNN health. Both runs must give
bit-identical solutions and iteration counts. With sensors, the fused solve's own
covariance and suspect are part of the result; the queries run on it too.
"""

import numpy as np
import pytest

from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import load_robot_file, noise_from_parameters
from cdpr_fk_ros.sensors import matrix_quaternion, Readings, sensor_model
from cdpr_fk_ros.uncertainty import (solution_covariance, standard_deviations,
                                     undetermined_tensions)

from conftest import ROOT

CASES = [('paper_robot.yaml', 'ufknn'), ('paper_robot.yaml', 'lm'),
         ('paper_robot_catenary.yaml', 'ufknn'), ('paper_robot_pulleys.yaml', 'lm')]


def _query(estimator, result, x, covariance):
    """Every query on a result, for its side effects only."""
    if not result.converged:
        return
    for boundary in (True, False):
        sd = standard_deviations(solution_covariance(estimator.problem, result, x, covariance,
                                                     boundary=boundary))
        undetermined_tensions(estimator.robot, result.tensions, sd[6:])
    assert np.isfinite(result.stability_margin)
    if result.fusion is not None:
        standard_deviations(result.fusion.covariance)
    if hasattr(estimator, 'health'):
        estimator.health()


def _run(robot, params, path, method, queries, sensors):
    estimator = make_estimator(method, robot, params)
    noise = noise_from_parameters(params, robot)
    covariance = noise.covariance()
    model = sensor_model(params, robot) if sensors else None
    if sensors:
        estimator.set_fusion(model, covariance)
    rng = np.random.default_rng(4)
    out = []
    for k in range(len(path)):
        lengths = path.lengths[k] + rng.normal(0.0, 1e-5, robot.m)
        wrench = path.wrenches[k]
        readings = None
        if sensors:
            readings = Readings(imu_quaternion=matrix_quaternion(
                model.imu_prediction(path.poses[k])), loads=path.exit_tensions[k] + 0.3)
        result = estimator.solve(lengths, wrench, stamp=0.02 * k, readings=readings)
        if queries:
            _query(estimator, result, np.concatenate([lengths, wrench]), covariance)
        out.append((result.y.copy(), result.iterations, result.converged,
                    None if result.fusion is None else (result.fusion.chi2,
                                                        result.fusion.suspect)))
    return out


@pytest.mark.parametrize('name, method', CASES)
@pytest.mark.parametrize('sensors', [False, True])
def test_queries_after_every_message_change_nothing(name, method, sensors):
    robot, params = load_robot_file(ROOT / 'config' / name)
    path = ground_truth_path(robot, spiral(waypoints=25), default_tensions(robot))
    plain = _run(robot, params, path, method, False, sensors)
    queried = _run(robot, params, path, method, True, sensors)
    assert sum(converged for _, _, converged, _ in plain) >= 20
    for (y, iterations, converged, fusion), (y2, iterations2, converged2, fusion2) in zip(
            plain, queried):
        assert converged == converged2 and iterations == iterations2
        assert np.array_equal(y, y2, equal_nan=True)
        assert (fusion is None) == (fusion2 is None)
        if fusion is not None:
            assert fusion[1] == fusion2[1]
            assert fusion[0] == fusion2[0] or (np.isnan(fusion[0]) and np.isnan(fusion2[0]))
