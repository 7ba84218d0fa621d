"""Calibration from a log (cdpr_fk_ros.calibrate) on small simulated logs.

The logs come from the true robot by :func:`cdpr_fk_ros.calibrate_bench.simulate_log`
(static gravity poses of :func:`cdpr_fk_ros.path.sample_gravity_path`, readings with
noise), independently of the calibrator; the prior file differs from the truth in the
parameter under test only.
"""

import csv
import json

import numpy as np
import pytest

from cdpr_fk_ros import calibrate
from cdpr_fk_ros.calibrate_bench import LOG_NOISE, robot_label, robot_parameters, simulate_log
from cdpr_fk_ros.fusion_bench import bench_robot_parameters
from cdpr_fk_ros.kinematics import actuated_lengths
from cdpr_fk_ros.pathfile import read_path_csv
from cdpr_fk_ros.robot import load_robot_file, robot_from_parameters
from cdpr_fk_ros.rotation import rotation_matrix, rotation_vector
from cdpr_fk_ros.trajectory import gravity_equilibrium

from conftest import random_robot_parameters, write_robot_yaml

ROWS = 36


@pytest.fixture(scope='module')
def truth(tmp_path_factory):
    """The true robot's parameters and a log with every sensor column."""
    params, _ = random_robot_parameters(4, 21)
    # Fibre-rope stiffness (E0 A0 = 14 kN): the stretch is millimetres, so the modulus shows.
    params.update({'robot.cable_young_modulus': 2e9, 'robot.cable_diameter': 0.003,
                   'noise.length_stddev': 1e-4, 'robot.center_of_mass': [0.01, -0.02, -0.05],
                   'robot.length_offsets': [0.012, -0.018, 0.02, -0.006]})
    robot = robot_from_parameters(params)
    log = tmp_path_factory.mktemp('calibrate') / 'log.csv'
    simulate_log(log, robot, ROWS, np.random.default_rng(5), ('imu', 'loads', 'reference'))
    return params, robot, log


def log_with(source, target, keep):
    """A copy of the log with only the columns whose name starts with one of ``keep``."""
    with open(source, newline='', encoding='utf-8') as stream:
        table = list(csv.reader(stream))
    columns = [i for i, name in enumerate(table[0])
               if any(name.startswith(prefix) for prefix in keep)]
    with open(target, 'w', newline='', encoding='utf-8') as stream:
        csv.writer(stream).writerows([[row[i] for i in columns] for row in table])
    return target


BASIC = ('l_', 'fx', 'fy', 'fz', 'tx', 'ty', 'tz')
IMU_LOADS = BASIC + ('imu_', 'load_')


def run(tmp_path, truth, prior_changes, estimate, keep, extra=()):
    params, robot, log = truth
    prior = write_robot_yaml(tmp_path / 'prior.yaml', {**params, **prior_changes})
    text = prior.read_text()
    prior.write_text(text.replace('/**:', '# the prior, by hand\n/**:', 1))
    out, report = tmp_path / 'calibrated.yaml', tmp_path / 'report.json'
    code = calibrate.main(['--params', str(prior), '--log', str(log_with(
        log, tmp_path / 'log.csv', keep)), '--out', str(out), '--estimate', estimate,
        '--gravity', '--report', str(report), *extra])
    return code, out, report


def check(truth, out, report, key, within=3.5):
    """The estimate within ``within`` sd of the truth; the file reloads with it."""
    _, robot, _ = truth
    data = json.loads(report.read_text())
    entry = data['parameters'][key]
    true = np.ravel(getattr(robot, key.split('.')[1]))
    estimate, sd = np.array(entry['estimate']), np.array(entry['sd'])
    assert np.all(np.abs(estimate - true) < within * sd), (estimate - true) / sd
    assert np.abs(np.array(entry['prior']) - true).max() > 2 * within * sd.max()  # it moved
    reloaded, _ = load_robot_file(out)
    np.testing.assert_allclose(np.ravel(getattr(reloaded, key.split('.')[1])), estimate,
                               rtol=1e-12)
    text = out.read_text()
    assert text.startswith('# Calibrated by python -m cdpr_fk_ros.calibrate')
    assert '# the prior, by hand' in text and f'{key} sd:' in text
    assert data['residual_rms_after'] < 1.2 < data['residual_rms_before']
    assert data['statics_error_over_weight'] < 1e-9
    return estimate, sd


def test_offsets_with_imu_and_loads(tmp_path, truth):
    code, out, report = run(tmp_path, truth, {'robot.length_offsets': [0.0] * 4},
                            'length_offsets', IMU_LOADS)
    assert code == 0
    _, sd = check(truth, out, report, 'robot.length_offsets')
    assert sd.max() < 2e-3
    assert (tmp_path / 'report_rows.png').exists()


def test_max_seconds_stops_with_the_best_so_far(tmp_path, truth, capsys):
    # 0 s: the warm start has spent the budget, so the solve stops at its first evaluation
    # whatever the machine's speed (the 36-row log converges in under 0.5 s).
    code, out, report = run(tmp_path, truth, {'robot.length_offsets': [0.0] * 4},
                            'length_offsets', IMU_LOADS, ('--max-seconds', '0'))
    assert code == 0
    assert '--max-seconds 0 reached: the best estimate so far' in capsys.readouterr().err
    data = json.loads(report.read_text())
    assert data['stopped_by_max_seconds']
    assert 'stopped by --max-seconds' in out.read_text()
    load_robot_file(out)


def test_center_of_mass_with_imu_and_loads(tmp_path, truth):
    com = np.array(truth[0]['robot.center_of_mass']) + [0.02, -0.02, 0.02]
    code, out, report = run(tmp_path, truth, {'robot.center_of_mass': com.tolist()},
                            'center_of_mass', IMU_LOADS)
    assert code == 0
    check(truth, out, report, 'robot.center_of_mass')


def test_exit_points_with_reference_poses(tmp_path, truth, capsys):
    capsys.readouterr()
    exits = np.array(truth[0]['robot.exit_points']) + \
        np.random.default_rng(1).normal(0.0, 0.01, 12)
    code, out, report = run(tmp_path, truth, {'robot.exit_points': exits.tolist()},
                            'exit_points', BASIC + ('ref_',))
    assert code == 0
    assert 'the reference poses fix the base frame' in capsys.readouterr().out
    check(truth, out, report, 'robot.exit_points')


def test_platform_mass_with_loads(tmp_path, truth):
    code, out, report = run(tmp_path, truth, {'robot.platform_mass':
                                              truth[0]['robot.platform_mass'] * 1.05},
                            'platform_mass', BASIC + ('load_',))
    assert code == 0
    check(truth, out, report, 'robot.platform_mass')


def test_young_modulus_with_loads(tmp_path, truth):
    code, out, report = run(tmp_path, truth, {'robot.cable_young_modulus':
                                              truth[0]['robot.cable_young_modulus'] * 0.7},
                            'cable_young_modulus', IMU_LOADS)
    data = json.loads(report.read_text()) if code == 0 else None
    assert code == 0, data
    entry = data['parameters']['robot.cable_young_modulus']
    z = (entry['estimate'][0] - truth[1].cable_young_modulus) / entry['sd'][0]
    assert abs(z) < 3.5


def test_offsets_from_lengths_alone_are_refused(tmp_path, truth, capsys):
    code, out, report = run(tmp_path, truth, {'robot.length_offsets': [0.0] * 4},
                            'length_offsets', BASIC)
    assert code == 2
    message = capsys.readouterr().err
    assert 'length offsets need an IMU, load cells or reference poses: lengths and a wrench ' \
        'alone are square' in message
    assert 'robot.length_offsets[' in message
    assert not out.exists() and not report.exists()


def test_exit_points_without_references_hold_the_gauge(truth):
    """Without reference poses the exit points' mean and orientation are held: the
    estimate keeps them, whatever it moves."""
    params, robot, log = truth
    exits = robot.exit_points + np.random.default_rng(2).normal(0.0, 0.002, (4, 3))
    prior = robot_from_parameters({**params, 'robot.exit_points': exits.ravel().tolist()})
    rows, _ = calibrate.read_log(log, prior, 'gravity')
    for row in rows:
        row.reference = None
    calibration = calibrate.Calibration(prior, params, rows, ['exit_points'])
    assert 'mean and orientation held' in calibration.gauge[0]
    assert calibration.p == 12 - 6
    theta = np.random.default_rng(3).normal(0.0, 0.01, calibration.p)
    moved = calibration.values(theta)[0].reshape(4, 3)
    np.testing.assert_allclose(moved.mean(axis=0), exits.mean(axis=0), atol=1e-12)
    centred = exits - exits.mean(axis=0)
    np.testing.assert_allclose(np.cross(centred, moved - exits).sum(axis=0), 0.0, atol=1e-12)


def test_jacobian_matches_finite_differences(truth):
    """The sparse Jacobian (lengths, and the analytic parameter columns) against central
    differences of the residuals, on rows with loads and reference poses."""
    params, robot, log = truth
    rows, _ = calibrate.read_log(log, robot, 'gravity')
    rows = rows[:5]
    for row in rows:
        row.sensors.imu_quaternion = None       # its derivative is first order in rho
    names = ['length_offsets', 'center_of_mass', 'exit_points', 'attachment_points',
             'platform_mass']
    calibration = calibrate.Calibration(robot, params, rows, names)
    z = calibration.warm_start(params)
    z[-calibration.p:] += 1e-3
    jac = calibration.jacobian(z).toarray()
    numeric = np.empty_like(jac)
    for k in range(len(z)):
        step = np.zeros(len(z))
        step[k] = 1e-7
        numeric[:, k] = (calibration.residuals(z + step) - calibration.residuals(z - step)) \
            / 2e-7
    np.testing.assert_allclose(jac, numeric, atol=1e-6 * np.abs(jac).max())


def test_schur_step_is_the_dense_gauss_newton_step(truth):
    """The solver's step (each row's lengths eliminated) solves the reweighted normal
    equations of the whole sparse Jacobian and predicts the decrease of their quadratic
    model; at the solve's end the Gauss-Newton step left is far below the sd."""
    params, robot, log = truth
    rows, _ = calibrate.read_log(log, robot, 'gravity')
    calibration = calibrate.Calibration(robot, {**params, 'robot.length_offsets': [0.0] * 4},
                                        rows[:12], ['length_offsets', 'center_of_mass'])
    z = calibration.warm_start(params)
    weight_of, cost_of = calibrate._robust('soft_l1', 3.0)
    values = calibration.residuals(z)
    jac = calibration.jacobian(z).toarray()
    w = weight_of(values)
    hessian = jac.T @ (w[:, None] * jac)
    gradient = jac.T @ (w * values)
    system = calibration._normal_equations(calibration.row_blocks(z), weight_of)
    step, predicted = calibration._step(system)
    dense = -np.linalg.solve(hessian, gradient)
    np.testing.assert_allclose(step, dense, rtol=1e-7, atol=1e-9 * np.abs(dense).max())
    model = -(gradient @ dense + 0.5 * dense @ hessian @ dense)
    assert predicted == pytest.approx(model, rel=1e-7)
    assert cost_of(values) > 100.0                  # offsets 6-20 mm off: far from the optimum
    calibration.solve(z, max_iterations=1)
    assert calibration.ending == '1 iterations without converging'
    end, stopped = calibration.solve(z)
    assert not stopped and calibration.ending == 'converged' and calibration.iterations < 20
    values = calibration.residuals(end)
    jac = calibration.jacobian(end).toarray()
    w = weight_of(values)
    step = np.linalg.solve(jac.T @ (w[:, None] * jac), jac.T @ (w * values))
    # The Gauss-Newton step left is far below the estimate's sd (0.001 of it, by the rule).
    cov = np.linalg.inv(jac.T @ jac)
    assert (np.abs(step) / np.sqrt(np.diag(cov))).max() < 0.01


def _pose_derivatives(robot, pose, h=1e-5):
    """Central differences, in the x, y, z and yaw that the log's simulator draws, of the
    actuated lengths, the platform-frame rotation vector and the tensions of the gravity
    equilibrium (:func:`gravity_equilibrium`, the simulator's solver): (m + 3 + m, 4)."""
    taut = np.ones(robot.m, dtype=bool)
    base, _, ok = gravity_equilibrium(robot, pose, taut)
    assert ok
    turned = rotation_matrix(*base[3:6]).T
    columns = []
    for i in (0, 1, 2, 5):
        values = []
        for sign in (1.0, -1.0):
            moved = base.copy()
            moved[i] += sign * h
            solved, tensions, ok = gravity_equilibrium(robot, moved, taut)
            assert ok
            values.append(np.concatenate([actuated_lengths(robot, solved, tensions),
                                          rotation_vector(turned @ rotation_matrix(
                                              *solved[3:6])), tensions]))
        columns.append((values[0] - values[1]) / (2.0 * h))
    return np.array(columns).T


def test_offsets_sd_is_the_cramer_rao_bound_of_the_log(truth):
    """The offsets' information is the log's Cramer-Rao bound, computed here without the
    calibrator's model: per row, readings = lambda(q) - offsets + noise, IMU and loads of q,
    q the row's x, y, z, yaw (:func:`_pose_derivatives`), eliminated per row (Schur
    complement). At the truth they agree; the sd reported at the estimate is near it."""
    params, robot, log = truth
    rows, _ = calibrate.read_log(log, robot, 'gravity')
    for row in rows:
        row.reference = None
    prior = robot_from_parameters({**params, 'robot.length_offsets': [0.0] * 4})
    m = robot.m
    whiten = 1.0 / np.concatenate([np.full(m, params['noise.length_stddev']),
                                   np.full(3, LOG_NOISE['imu']), np.full(m, LOG_NOISE['load'])])
    offsets = np.vstack([-np.eye(m), np.zeros((3 + m, m))]) * whiten[:, None]
    bound, lengths = np.zeros((m, m)), []
    for row in read_path_csv(log, m):
        a = _pose_derivatives(robot, row.truth[:6]) * whiten[:, None]
        bound += offsets.T @ offsets - offsets.T @ a @ np.linalg.solve(a.T @ a, a.T @ offsets)
        lengths.append(actuated_lengths(robot, row.truth[:6], row.truth[6:]))
    calibration = calibrate.Calibration(prior, params, rows, ['length_offsets'])
    calibration.warm_start(params)
    assert calibration.n == ROWS
    at_truth, _ = calibration.information(np.concatenate([np.ravel(lengths),
                                                          robot.length_offsets]))
    np.testing.assert_allclose(at_truth, bound, rtol=1e-5)
    result = calibrate.calibrate(prior, params, rows, ['length_offsets'])
    np.testing.assert_allclose(result.sd[0], np.sqrt(np.diag(np.linalg.inv(bound))),
                               rtol=0.05)


def test_the_bench_names_random_robots_by_their_seed():
    params = robot_parameters('random:3')
    expected = bench_robot_parameters(4, 3)
    assert params['robot.exit_points'] == expected['robot.exit_points']
    assert all(key.startswith(('robot.', 'noise.')) for key in params)
    assert robot_label('random:3') == 'random_3'
    assert robot_label('large_frame_com.yaml') == 'large_frame_com'
