"""Sensor fusion (cdpr_fk_ros.sensors, cdpr_fk_ros.fusion): the sensor rows and their
Jacobians, validation, the square case untouched, calibration, slip and false alarms, and
the bench with sensor columns end to end."""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import random_robot_parameters, ROOT
from cdpr_fk_ros.csvio import read_results_csv
from cdpr_fk_ros.estimator import Start, Status
from cdpr_fk_ros.fusion import _ratio_of_two, ALARM_P
from cdpr_fk_ros.fusion_bench import bench_robot_parameters, spiral_path
from cdpr_fk_ros.kinematics import attachment_positions, rotation_matrix
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import (default_tensions, ground_truth_path,
                              gravity_path, GroundTruthPath, sample_gravity_path, spiral)
from cdpr_fk_ros.pulley import swivel_angles, swivel_references
from cdpr_fk_ros.residual import make_residual
from cdpr_fk_ros.robot import (load_robot_file, noise_from_parameters, RobotDescriptionError,
                               robot_from_parameters)
from cdpr_fk_ros.sensors import matrix_quaternion, Readings, sensor_model
from cdpr_fk_ros.uncertainty import solution_covariance

CONFIG = ROOT / 'config'
LENGTH_SD = 2e-4
IMU_SD = math.radians(0.5)
LOAD_SD = 0.5
NOISE = {'noise.length_stddev': LENGTH_SD, 'noise.orientation_stddev': IMU_SD,
         'noise.load_stddev': LOAD_SD}
# A non-identity IMU mounting M and IMU world frame W (x, y, z, w).
MOUNT = Rotation.from_euler('xyz', [0.3, -0.2, 1.1]).as_quat().tolist()
WORLD = Rotation.from_euler('xyz', [0.05, 0.1, -0.7]).as_quat().tolist()
FRAMES = {'robot.imu_orientation': MOUNT, 'imu.world_orientation': WORLD}


def _robot(name, **extra):
    robot, params = load_robot_file(CONFIG / name)
    params = {**params, **extra}
    return robot_from_parameters(params), params


def _random(seed=5, **extra):
    params, _ = random_robot_parameters(4, seed)
    params = {**params, **NOISE, **extra}
    return robot_from_parameters(params), params


def _imu_truth(params, pose):
    """W^T R M, built here with scipy (not the package's IMU model)."""
    mount = Rotation.from_quat(params.get('robot.imu_orientation', [0, 0, 0, 1])).as_matrix()
    world = Rotation.from_quat(params.get('imu.world_orientation', [0, 0, 0, 1])).as_matrix()
    return world.T @ rotation_matrix(*pose[3:6]) @ mount


def _state(robot, pose=(0.05, -0.08, 1.2, 0.04, -0.03, 0.2), tensions=(14.0, 19.0, 24.0, 21.0)):
    """(problem, y, x) at an inverse-kinematics point of the robot's model."""
    pose = np.array(pose)
    truth = ground_truth_path(robot, [pose], np.array(tensions))
    problem = make_residual(robot)
    y = problem.unknowns(pose, truth.tensions[0])
    x = np.concatenate([truth.lengths[0], truth.wrenches[0]])
    return problem, y, x


def _check_jacobians(model, problem, y, x, readings, rtol=1e-6):
    """Rows vanish at y (measured == predicted) and jac_y, jac_x match central differences."""
    rows = model.rows(problem, y, x, readings)
    np.testing.assert_allclose(rows.values, 0.0, atol=1e-9)
    scale = max(1.0, np.abs(rows.jac_y).max(), np.abs(rows.jac_x).max())
    for variable, jacobian in ((0, rows.jac_y), (1, rows.jac_x)):
        point = (y, x)[variable]
        numeric = np.empty_like(jacobian)
        for k in range(len(point)):
            step = 1e-6 * max(1.0, abs(point[k]))
            plus, minus = point.copy(), point.copy()
            plus[k] += step
            minus[k] -= step
            args = ((plus, x), (minus, x)) if variable == 0 else ((y, plus), (y, minus))
            numeric[:, k] = (model.rows(problem, *args[0], readings).values
                             - model.rows(problem, *args[1], readings).values) / (2 * step)
        np.testing.assert_allclose(jacobian, numeric, atol=rtol * scale)
    return rows


def _imu_reading(model, y, **extra):
    return Readings(imu_quaternion=matrix_quaternion(model.imu_prediction(y[:6])), **extra)


# -- the rows and their Jacobians ------------------------------------------------------------

@pytest.mark.parametrize('extra', [{}, FRAMES, {**FRAMES, 'imu.use_yaw': False},
                                   {'imu.use_yaw': False}],
                         ids=['identity', 'frames', 'frames-no-yaw', 'no-yaw'])
def test_imu_rows_jacobians(extra):
    robot, params = _random(**extra)
    model = sensor_model(params, robot)
    problem, y, x = _state(robot)
    np.testing.assert_allclose(model.imu_prediction(y[:6]), _imu_truth(params, y), atol=1e-12)
    rows = _check_jacobians(model, problem, y, x, _imu_reading(model, y))
    assert len(rows.values) == (2 if extra.get('imu.use_yaw') is False else 3)
    assert rows.groups == [('imu', list(range(len(rows.values))))]
    assert not rows.jac_x.any() and not rows.jac_y[:, :3].any()


@pytest.mark.parametrize('use_yaw', [True, False])
def test_imu_rows_with_a_message_covariance(use_yaw):
    robot, params = _random(**FRAMES, **{'imu.use_yaw': use_yaw})
    model = sensor_model(params, robot)
    problem, y, x = _state(robot)
    root = np.array([[0.01, 0.0, 0.0], [0.004, 0.02, 0.0], [-0.003, 0.005, 0.015]])
    covariance = root @ root.T
    reading = _imu_reading(model, y, imu_covariance=covariance)
    _check_jacobians(model, problem, y, x, reading)
    # Off the truth the squared rows are the Mahalanobis norm of the rotation vector.
    delta = np.array([0.004, -0.006, 0.003])
    measured = model.imu_prediction(y[:6]) @ Rotation.from_rotvec(-delta).as_matrix()
    rows = model.rows(problem, y, x, Readings(imu_quaternion=matrix_quaternion(measured),
                                              imu_covariance=covariance))
    if use_yaw:
        expected = delta @ np.linalg.solve(covariance, delta)
    else:
        # Tilt only: the rotation's components normal to the world's vertical (IMU frame).
        vertical = model.imu_prediction(y[:6])[2]
        basis = np.linalg.svd(np.eye(3) - np.outer(vertical, vertical))[0][:, :2].T
        tilt = basis @ delta
        expected = tilt @ np.linalg.solve(basis @ covariance @ basis.T, tilt)
    assert rows.values @ rows.values == pytest.approx(expected, rel=2e-3)


def test_imu_row_is_the_rotation_vector():
    """The docstring: rho = log(R_meas^T R_imu), IMU frame, whitened per axis: an estimate
    turned by 0.01 rad about the IMU's x axis from the measurement gives (0.01, 0, 0) / sd."""
    sd = np.array([0.01, 0.02, 0.04])
    robot, params = _random(**FRAMES, **{'noise.orientation_stddev': sd.tolist()})
    model = sensor_model(params, robot)
    problem, y, x = _state(robot)
    predicted = model.imu_prediction(y[:6])
    for axis in range(3):
        delta = 0.01 * np.eye(3)[axis]
        measured = predicted @ Rotation.from_rotvec(-delta).as_matrix()
        rows = model.rows(problem, y, x, Readings(imu_quaternion=matrix_quaternion(measured)))
        np.testing.assert_allclose(rows.values, delta / sd, atol=1e-9)
    # Without yaw, a turn about the world's vertical is not seen; one about a horizontal
    # axis is, in full.
    robot, params = _random(**FRAMES, **{'imu.use_yaw': False})
    model = sensor_model(params, robot)
    for turn, seen in (([0.0, 0.0, 0.05], 0.0), ([0.05, 0.0, 0.0], 0.05 / IMU_SD)):
        measured = Rotation.from_rotvec(turn).as_matrix() @ predicted
        rows = model.rows(problem, y, x, Readings(imu_quaternion=matrix_quaternion(measured)))
        assert len(rows.values) == 2
        assert np.linalg.norm(rows.values) == pytest.approx(seen, abs=1e-7)


@pytest.mark.parametrize('name, end', [('paper_robot.yaml', 'exit'),
                                       ('paper_robot.yaml', 'platform'),
                                       ('paper_robot_catenary.yaml', 'exit'),
                                       ('paper_robot_catenary.yaml', 'platform'),
                                       ('paper_robot_catenary_pulleys.yaml', 'exit'),
                                       ('paper_robot_pulleys.yaml', 'exit')])
def test_load_rows_jacobians(name, end):
    robot, params = _robot(name, **{'loads.end': end, **NOISE})
    model = sensor_model(params, robot)
    problem, y, x = _state(robot)
    platform, exit_end = problem.tensions(y, x)
    expected = platform if end == 'platform' else exit_end
    if robot.cable_model == 'catenary' and not robot.has_pulleys:
        # Irvine's catenary, written here: |(H, V)| at B, |(H, V + w L0)| at A.
        h, v = y[6:10], y[10:14]
        weight = 0.1 * robot.gravity
        expected_here = np.hypot(h, v) if end == 'platform' else np.hypot(h, v + weight * x[:4])
        np.testing.assert_allclose(expected, expected_here, rtol=1e-12)
    loads = expected.copy()
    loads[2] = np.nan
    # The pulley catenary's exit end is differentiated numerically in the core: looser.
    rtol = 1e-4 if robot.has_pulleys and robot.cable_model == 'catenary' else 1e-6
    rows = _check_jacobians(model, problem, y, x, Readings(loads=loads), rtol=rtol)
    assert [name for name, _ in rows.groups] == ['load_1', 'load_2', 'load_4']
    if robot.cable_model == 'catenary' and end == 'exit':
        assert np.abs(rows.jac_x[:, :4]).max() > 1e-3     # the exit end depends on L0
    else:
        assert not rows.jac_x.any()
    offset = np.where(np.isfinite(loads), loads + 0.25, np.nan)
    np.testing.assert_allclose(model.rows(problem, y, x, Readings(loads=offset)).values,
                               -0.25 / LOAD_SD, atol=1e-9)


def test_swivel_rows_jacobians():
    robot, params = _robot('paper_robot_pulleys.yaml', **{'noise.swivel_stddev': 2e-3})
    model = sensor_model(params, robot)
    problem, y, x = _state(robot)
    truth = np.array(swivel_angles(robot, attachment_positions(robot, y[:6]),
                                   swivel_references(robot.pulley_axes).tolist()))
    measured = truth.copy()
    measured[0] = np.nan
    rows = _check_jacobians(model, problem, y, x, Readings(swivels=measured))
    assert [name for name, _ in rows.groups] == ['meas_swivel_2', 'meas_swivel_3',
                                                 'meas_swivel_4']
    assert np.abs(rows.jac_y[:, :6]).max() > 1.0 and not rows.jac_x.any()
    # Wrapped: a reading a whole turn off is the same reading.
    turned = model.rows(problem, y, x, Readings(swivels=measured + 2 * math.pi - 1e-3))
    np.testing.assert_allclose(turned.values, 1e-3 / 2e-3, atol=1e-6)


# -- validation ------------------------------------------------------------------------------

@pytest.mark.parametrize('readings, message', [
    (Readings(imu_quaternion=[0.0, 0.0, 1.0]), 'imu orientation must be a unit quaternion'),
    (Readings(imu_quaternion=[0.0, 0.0, 0.0, 2.0]), 'imu orientation must be a unit quat'),
    (Readings(imu_quaternion=[0.0, 0.0, np.nan, 1.0]), 'imu orientation'),
    (Readings(loads=[10.0] * 5), 'loads must have m = 4 values, got shape (5,)'),
    (Readings(loads=[[10.0] * 4]), 'loads must have m = 4 values'),
    (Readings(loads=[10.0, np.inf, 10.0, 10.0]), 'loads must be finite or NaN'),
    (Readings(loads=[10.0, 11.0, 12.0, 13.0]), 'noise.load_stddev must be > 0'),
    (Readings(swivels=[0.1, 0.2, 0.3, 0.4]), 'swivel readings need a robot with swivel '
                                             'pulleys'),
    (Readings(swivels=[0.1, 0.2]), 'swivels must have m = 4 values'),
])
def test_bad_readings_refused(readings, message):
    robot, params = _random(**{'noise.load_stddev': [0.5, 0.0, 0.5, 0.5]})
    model = sensor_model(params, robot)
    with pytest.raises(ValueError) as error:
        model.validate(readings)
    assert message in str(error.value)
    # The estimator refuses it the same way, as a refused input, saying what validate said.
    estimator = make_estimator('lm', robot, params)
    estimator.set_fusion(model, noise_from_parameters(params, robot).covariance(True))
    problem, y, x = _state(robot)
    result = estimator.solve(x[:4], x[4:], readings=readings)
    assert result.status is Status.INPUT_REFUSED and not result.converged
    assert result.message == str(error.value)


def test_zero_sd_only_matters_where_a_reading_is():
    robot, params = _random(**{'noise.load_stddev': [0.5, 0.0, 0.5, 0.5],
                               'noise.orientation_stddev': 0.0})
    model = sensor_model(params, robot)
    model.validate(Readings(loads=[10.0, np.nan, 12.0, 13.0]))
    with pytest.raises(ValueError, match='noise.orientation_stddev must be > 0'):
        model.validate(Readings(imu_quaternion=[0.0, 0.0, 0.0, 1.0]))
    model.validate(Readings(imu_quaternion=[0.0, 0.0, 0.0, 1.0], imu_covariance=np.eye(3)))
    robot, params = _robot('paper_robot_pulleys.yaml', **{'noise.swivel_stddev': 0.0})
    with pytest.raises(ValueError, match='noise.swivel_stddev must be > 0'):
        sensor_model(params, robot).validate(Readings(swivels=[0.1, 0.2, 0.3, 0.4]))


@pytest.mark.parametrize('covariance', [np.eye(2) * 1e-4, -np.eye(3) * 1e-4,
                                        np.full((3, 3), np.nan)], ids=['2x2', 'negative', 'nan'])
def test_bad_imu_covariance_refused(covariance):
    robot, params = _random()
    model = sensor_model(params, robot)
    estimator = make_estimator('lm', robot, params)
    estimator.set_fusion(model, noise_from_parameters(params, robot).covariance(True))
    problem, y, x = _state(robot)
    estimator.seed(np.concatenate([y[:6], y[6:]]))
    readings = _imu_reading(model, y, imu_covariance=covariance)
    result = estimator.solve(x[:4], x[4:], readings=readings)
    assert result.status is Status.INPUT_REFUSED and not result.converged
    assert 'imu_covariance' in result.message                   # it names the field


@pytest.mark.parametrize('key, value, message', [
    ('robot.imu_orientation', [0.0, 0.0, 0.5, 0.5], 'robot.imu_orientation must be a unit'),
    ('imu.world_orientation', [0.0, 0.0, 1.0], 'imu.world_orientation must have 4 values'),
    ('imu.use_yaw', 'no', 'imu.use_yaw must be true or false'),
    ('loads.end', 'middle', 'loads.end must be exit or platform'),
    ('noise.load_stddev', [0.5, 0.5], 'noise.load_stddev must have 1 or 4 values'),
    ('noise.orientation_stddev', -0.1, 'noise.orientation_stddev must be >= 0'),
    ('robot.swivel_names', ['a', 'b'], 'robot.swivel_names must have m = 4 names'),
])
def test_bad_sensor_keys_refused(key, value, message):
    robot, params = _random()
    with pytest.raises(RobotDescriptionError, match=message.replace('.', r'\.')):
        sensor_model({**params, key: value}, robot)


# -- no sensor rows: the square solve, bit for bit -------------------------------------------

@pytest.mark.parametrize('method', ['lm', 'ufknn'])
def test_no_sensor_rows_is_the_square_solve(method):
    robot, params = _robot('paper_robot.yaml', **NOISE)
    path = gravity_path(robot, spiral(waypoints=8))
    covariance = noise_from_parameters(params, robot).covariance(True)
    wrench = robot.gravity_wrench()
    nan = [math.nan] * 4
    for readings in (None, Readings(), Readings(loads=nan), Readings(loads=nan, swivels=nan)):
        plain = make_estimator(method, robot, params)
        fused = make_estimator(method, robot, params)
        fused.set_fusion(sensor_model(params, robot), covariance)
        for lengths in path.lengths:
            a = plain.solve(lengths, wrench)
            b = fused.solve(lengths, wrench, readings=readings)
            assert a.converged and b.converged and b.fusion is None
            for name in ('pose', 'tensions', 'exit_tensions', 'solution'):
                assert np.array_equal(getattr(a, name), getattr(b, name)), name
            assert a.loss == b.loss


# -- calibration -----------------------------------------------------------------------------

def _poses(robot, count, rng):
    """Random poses in the exit points' box less 20 % on each side (x, y, z, yaw; the
    statics fix the tilt)."""
    low, high = robot.exit_points[:, :2].min(axis=0), robot.exit_points[:, :2].max(axis=0)
    margin = 0.2 * (high - low)
    height = robot.exit_points[:, 2].min()
    return np.column_stack([rng.uniform(low + margin, high - margin, (count, 2)),
                            rng.uniform(0.3, 0.7, count) * height, np.zeros((count, 2)),
                            rng.uniform(-0.05, 0.05, count)])


def _truths(case, count, seed):
    """(robot, params, truth path) of a calibration case: its wrenches are exact."""
    rng = np.random.default_rng(seed)
    if case == 'random':
        robot, params = _random(seed=11, **FRAMES)
        # Poses with a small tilt and tensions at random: the wrench input that balances
        # them is the measurement's, exact (as gravity's would be).
        poses = _poses(robot, count, rng)
        poses[:, 3:5] = rng.uniform(-0.1, 0.1, (count, 2))
        tensions = rng.uniform(0.15, 0.45, (count, 4)) * robot.weight
        return robot, params, ground_truth_path(robot, poses, tensions)
    straight, _ = _robot('paper_robot.yaml')
    robot, params = _robot('paper_robot_catenary.yaml', **NOISE)
    # The straight robot's gravity equilibria, completed by the catenary model: their
    # wrench is near gravity's, and exact (cables of a few newtons sag beyond the straight
    # chord: left out).
    near = gravity_path(straight, _poses(straight, 2 * count, rng))
    keep = np.flatnonzero(near.tensions.min(axis=1) > 8.0)[:count]
    return robot, params, ground_truth_path(robot, near.poses[keep], near.tensions[keep])


def _noisy(params, path, rng):
    """Per waypoint (lengths, IMU quaternion, loads at the exit end) at the noise levels."""
    rows = []
    for pose, lengths, loads in zip(path.poses, path.lengths, path.exit_tensions):
        imu = _imu_truth(params, pose) @ Rotation.from_rotvec(rng.normal(0, IMU_SD, 3)).as_matrix()
        rows.append((lengths + rng.normal(0.0, LENGTH_SD, len(lengths)),
                     Rotation.from_matrix(imu).as_quat(),
                     loads + rng.normal(0.0, LOAD_SD, len(loads))))
    return rows


@pytest.mark.parametrize('case', ['random', 'catenary'])
def test_calibration(case):
    robot, params, path = _truths(case, 120, seed=3)
    assert len(path) >= 100
    rng = np.random.default_rng(4)
    covariance = noise_from_parameters(params, robot).covariance(True)
    fused = make_estimator('lm', robot, params)
    fused.set_fusion(sensor_model(params, robot), covariance)
    square = make_estimator('lm', robot, params)
    z, ratio, orientation, chi2 = [], [], [], []
    for k, (lengths, quaternion, loads) in enumerate(_noisy(params, path, rng)):
        truth = np.concatenate([path.poses[k], path.tensions[k]])
        wrench = path.wrenches[k]
        fused.seed(truth)
        square.seed(truth)
        result = fused.solve(lengths, wrench, readings=Readings(imu_quaternion=quaternion,
                                                                loads=loads))
        plain = square.solve(lengths, wrench)
        assert result.converged and plain.converged, result.message
        info = result.fusion
        assert info.dof == 7 and np.isfinite(info.chi2)
        sd = np.sqrt(np.diag(info.covariance))
        sd_square = np.sqrt(np.diag(solution_covariance(
            square.problem, plain, np.concatenate([lengths, wrench]), covariance)))
        z.append((np.concatenate([result.pose, result.tensions]) - truth) / sd)
        ratio.append(sd[:3] / sd_square[:3])
        orientation.append(sd[3:6])
        chi2.append(info.chi2 / info.dof)
    rms = np.sqrt(np.mean(np.array(z) ** 2, axis=0))
    assert ((0.75 <= rms) & (rms <= 1.3)).all(), rms
    assert 0.8 <= np.mean(chi2) <= 1.2, np.mean(chi2)
    # Each sd is evaluated at its own estimate: the fused one may exceed the square one's
    # by what the two points' difference makes (0.4 % seen), never more than 1 %.
    assert np.max(ratio) <= 1.01, np.max(ratio)
    assert np.median(ratio) < 0.99, np.median(ratio)
    assert np.max(orientation) <= IMU_SD


# -- slip and false alarms -------------------------------------------------------------------

SLIP = 5e-3
SLIP_START = 20


@pytest.fixture(scope='module')
def paper_spiral():
    robot, params = _robot('paper_robot.yaml', **NOISE)
    path = gravity_path(robot, spiral(waypoints=100))
    return robot, params, path, _noisy(params, path, np.random.default_rng(8))


# Seen on this spiral (100 rows, slip from row 20), every cable: the alarm at the first
# faulty row, and from row 70 on the slipped cable named alone on 30 of 30 rows. (On 130
# rows, slip from row 30, one row of cables 1 and 3 had no estimate: its square solve was
# refused, a cable below robot.min_tension at the faulty lengths, and the fused solve
# starts from the square one. Such a row counts as not named.)
@pytest.mark.parametrize('cable', range(4))
def test_slip_detected_and_named(paper_spiral, cable):
    robot, params, path, rows = paper_spiral
    estimator = make_estimator('lm', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    wrench = robot.gravity_wrench()
    alarms, suspects = [], []
    for k, (lengths, quaternion, loads) in enumerate(rows):
        lengths = lengths + SLIP * (k >= SLIP_START) * np.eye(robot.m)[cable]
        result = estimator.solve(lengths, wrench, readings=Readings(imu_quaternion=quaternion,
                                                                    loads=loads))
        if k < SLIP_START:
            assert result.converged, (k, result.message)
        if not result.converged:
            alarms.append(False)
            suspects.append('')
            continue
        alarms.append(result.fusion.p < ALARM_P)
        assert result.fusion.alarm == alarms[-1]
        suspects.append(result.fusion.suspect)
        assert (result.fusion.suspect != '') == alarms[-1]
    assert sum(alarms[:SLIP_START]) <= 1
    assert any(alarms[SLIP_START:SLIP_START + 10])
    named = [s == f'l_{cable + 1}' for s in suspects[SLIP_START + 50:]]
    assert np.mean(named) >= 0.8, (np.mean(named), sorted(set(suspects[SLIP_START + 50:])))


# Seen (fusion_bench's fourth robot, 200 waypoints, l_4 +5 mm from row 50, these draws): the
# alarm at the first faulty row; from row 100 on l_4 named alone on 92 of 100 rows, no other
# measurement alone; 4 rows with a cable slack (cable 4 at 1.6-3.1 N, where that estimate
# has the lower chi2; the tracker takes the taut one's evidence: 87 of 100 without). Before
# the every-cable-taut start: 41 of 100, l_3 alone on 16, l_1 and l_2 on 6 each; 16 rows
# with cable 4 held slack where it pulls 1.6-6.5 N (chi2 up to 627): the square solve of
# the long reading made it slack, and every estimate carried from there kept it so.
def test_slip_named_on_a_bench_robot():
    """fusion_bench's fourth robot (a random ring, built here from its generator)."""
    params = bench_robot_parameters(4, 2029)
    robot = robot_from_parameters(params)
    path = spiral_path(robot, 200)
    rows = _noisy(params, path, np.random.default_rng(5))
    estimator = make_estimator('lm', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    start, cable = 50, 3
    alarms, suspects, slack = [], [], 0
    for k, (lengths, quaternion, loads) in enumerate(rows):
        lengths = lengths + SLIP * (k >= start) * np.eye(4)[cable]
        result = estimator.solve(lengths, robot.gravity_wrench(),
                                 readings=Readings(imu_quaternion=quaternion, loads=loads))
        assert result.converged, (k, result.message)
        alarms.append(result.fusion.alarm)
        suspects.append(result.fusion.suspect)
        slack += k >= start and not result.taut.all()
    assert len(path) == 200 and path.tensions.min() > 0.2 * robot.weight / 4
    assert any(alarms[start:start + 10])
    later = suspects[start + 50:]
    assert np.mean([s == 'l_4' for s in later]) >= 0.8, sorted(set(later))
    assert sum(s not in ('l_4', '') and ';' not in s for s in later) <= 2, sorted(set(later))
    assert slack <= 6, slack


# Seen (this path and these draws, 2026-12-20), before: the warm start failed on rows 41,
# 91-93 and 106-108 (no stable, plausible solution of the slipped lengths), and each time
# the cold start's seed search ran for 0.7-1.0 s before the fused solve took the last fused
# estimate; l_1 was named alone on 43 of 43 rows from row 81.
def test_a_large_slip_on_a_precise_encoder():
    """The paper robot with its file's 10 um length noise, l_1 reading 4 mm long (400 sd)
    from row 31, IMU and load cells: once the alarm is raised a warm start that fails goes
    to the fused solve from the last fused estimate, not to the seed search; and l_1 is
    named, no other measurement alone."""
    robot, params = _robot('paper_robot.yaml')
    path = ground_truth_path(robot, spiral(waypoints=124), default_tensions(robot))
    estimator = make_estimator('ufknn', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(False))
    searches = []
    cold_start = estimator._cold_start
    estimator._cold_start = lambda *args: searches.append(args) or cold_start(*args)
    rng = np.random.default_rng(0)
    alarmed, taken, suspects = False, 0, []
    for k in range(len(path)):
        quaternion = matrix_quaternion(rotation_matrix(*(path.poses[k][3:] + rng.normal(
            0.0, IMU_SD, 3))))
        loads = path.exit_tensions[k] + rng.normal(0.0, LOAD_SD, robot.m)
        lengths = path.lengths[k] + rng.normal(0.0, 1e-5, robot.m) + 4e-3 * (k >= 31) * \
            np.eye(robot.m)[0]
        searches.clear()
        result = estimator.solve(lengths, path.wrenches[k], stamp=k * 1e-3,
                                 readings=Readings(imu_quaternion=quaternion, loads=loads))
        assert result.converged, (k, result.message)
        if alarmed:
            assert not searches, k
        taken += result.start == Start.LAST_FUSED
        alarmed = result.fusion.alarm
        suspects.append(result.fusion.suspect)
    assert taken >= 3
    later = suspects[81:]
    assert np.mean([s == 'l_1' for s in later]) >= 0.8, sorted(set(later))
    assert not [s for s in later if s not in ('', 'l_1') and ';' not in s], sorted(set(later))


def test_a_slack_cable_is_not_blamed_for_a_fault_elsewhere():
    """Gravity equilibria of the paper robot with one cable slack each, the IMU's roll
    biased by 0.05 rad: the slack cable's length, which explains nothing there, is never
    named."""
    robot, params = _robot('paper_robot.yaml', **NOISE)
    path = sample_gravity_path(robot, 60, slack=1, rng=np.random.default_rng(4))
    estimator = make_estimator('lm', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    rng = np.random.default_rng(1)
    named = []
    for k in range(len(path)):
        slack = np.flatnonzero(path.tensions[k] == 0.0).tolist()
        assert len(slack) == 1
        quaternion = matrix_quaternion(rotation_matrix(*(path.poses[k][3:] + rng.normal(
            0.0, IMU_SD, 3) + [0.05, 0.0, 0.0])))
        loads = path.exit_tensions[k] + rng.normal(0.0, LOAD_SD, robot.m)
        result = estimator.solve(path.lengths[k] + rng.normal(0.0, LENGTH_SD, robot.m),
                                 robot.gravity_wrench(),
                                 readings=Readings(imu_quaternion=quaternion, loads=loads))
        assert result.converged, (k, result.message)
        named.append(result.fusion.suspect)
        assert f'l_{slack[0] + 1}' not in result.fusion.suspect.split(';'), (k, named[-1])
    assert np.mean([s == 'imu' for s in named]) >= 0.8, sorted(set(named))


def test_the_ratio_of_two_channels_is_the_pseudo_inverse_s():
    """The fault tracker's two-channel likelihood ratio in floats against numpy's pinv
    (rcond 1e-9, hermitian): full rank, rank one, a zero channel, scales from 1e-6 to 1e6."""
    rng = np.random.default_rng(3)
    for k in range(3000):
        factor = rng.normal(size=(2, 3)) if k % 3 else rng.normal(size=(2, 1))
        matrix = factor @ factor.T * 10.0 ** rng.uniform(-6, 6)
        if k % 7 == 0:
            matrix = np.diag([rng.uniform(0.0, 5.0), 0.0])
        s = rng.normal(size=2) * 10.0 ** rng.uniform(-3, 3)
        expected = float(s @ np.linalg.pinv(matrix, rcond=1e-9, hermitian=True) @ s)
        got = _ratio_of_two(s[0], s[1], matrix[0, 0], matrix[0, 1], matrix[1, 1])
        assert got == pytest.approx(expected, rel=1e-6, abs=1e-300), (k, matrix)


def test_no_false_alarms():
    """400 clean rows: 100 gravity equilibria of the paper robot (a non-identity IMU
    mounting and world frame), four independent noise draws each."""
    robot, params = _robot('paper_robot.yaml', **NOISE, **FRAMES)
    path = gravity_path(robot, _poses(robot, 220, np.random.default_rng(21)))
    # Cables of a few newtons would be refused (robot.min_tension, 1 N) at noisy lengths.
    keep = np.flatnonzero(path.tensions.min(axis=1) > 3.0)[:100]
    assert len(keep) == 100
    path = GroundTruthPath(path.poses[keep], path.tensions[keep], path.lengths[keep],
                           path.wrenches[keep])
    estimator = make_estimator('lm', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    rng = np.random.default_rng(22)
    alarms = chi2 = 0
    for draw in range(4):
        for k, (lengths, quaternion, loads) in enumerate(_noisy(params, path, rng)):
            estimator.seed(np.concatenate([path.poses[k], path.tensions[k]]))
            result = estimator.solve(lengths, robot.gravity_wrench(),
                                     readings=Readings(imu_quaternion=quaternion, loads=loads))
            assert result.converged, result.message
            alarms += result.fusion.alarm
            chi2 += result.fusion.chi2 / result.fusion.dof / 400
    assert alarms <= 3
    assert 0.85 <= chi2 <= 1.15


# -- the bench end to end --------------------------------------------------------------------

def _run(*args):
    done = subprocess.run([sys.executable, '-m', *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_bench_with_sensor_columns(tmp_path):
    params = tmp_path / 'robot.yaml'
    params.write_text((CONFIG / 'paper_robot.yaml').read_text() + ''.join(
        f'    {key}: {value!r}\n' for key, value in NOISE.items()))
    path = tmp_path / 'path.csv'
    _run('cdpr_fk_ros.path', '--params', str(params), '--out', str(path), '--waypoints', '40',
         '--sensors', 'imu,loads', '--length-noise', str(LENGTH_SD), '--seed', '3')
    header = path.read_text().splitlines()[0].split(',')
    assert {'imu_qx', 'imu_qw', 'load_1', 'load_4'} <= set(header)
    # A 5 mm slip of cable 2 from row 20 on.
    lines = path.read_text().splitlines()
    column = header.index('l_2')
    for k in range(21, len(lines)):
        cells = lines[k].split(',')
        cells[column] = repr(float(cells[column]) + SLIP)
        lines[k] = ','.join(cells)
    path.write_text('\n'.join(lines) + '\n')
    out = tmp_path / 'out.csv'
    printed = _run('cdpr_fk_ros.bench', '--params', str(params), '--path', str(path),
                   '--method', 'lm', '--out', str(out), '--wrench-known', '--init-from-truth')
    results = read_results_csv(out)
    # A row whose square solve the slip makes implausible has no estimate (NaN).
    solved = np.isfinite(results['chi2_p'])
    assert solved[:20].all() and solved[20:].sum() >= 15, results['chi2_p']
    assert f'fused rows: {solved.sum()}; with a chi2 test: {solved.sum()} (dof 7-7)' in printed
    assert (results['chi2_dof'][solved] == 7).all()
    assert (results['chi2'][solved] >= 0).all()
    assert ((0 <= results['chi2_p'][solved]) & (results['chi2_p'][solved] <= 1)).all()
    alarms = results['chi2_p'] < ALARM_P
    assert alarms[:20].sum() <= 1 and alarms[20:][solved[20:]].all(), results['chi2_p']
    assert all((s != '') == a for s, a in zip(results['suspect'], alarms))
    assert f'alarms (p < {ALARM_P:g}): {alarms.sum()}' in printed


def test_every_fusion_bench_robot_has_gravity_samples():
    for number in range(3):
        robot = robot_from_parameters(bench_robot_parameters(4, 2026 + number))
        assert len(sample_gravity_path(robot, 5, rng=np.random.default_rng(0))) == 5
