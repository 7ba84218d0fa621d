"""A moving platform: with imu.use_acceleration the fused estimate's uncertainty holds; without,
the quasi-static estimate is off by many of its standard deviations (issue 22)."""

import numpy as np

from cdpr_fk_ros.fusion_bench import _readings, bench_robot_parameters, moving, noisy_rows
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.path import moving_path
from cdpr_fk_ros.robot import load_robot_file, noise_from_parameters, robot_from_parameters
from cdpr_fk_ros.sensors import sensor_model, sensors_from_parameters

from conftest import PAPER_YAML


def test_the_inertial_wrench_keeps_the_moving_estimate_calibrated():
    robot, params = load_robot_file(PAPER_YAML)
    params = dict(params, **{'noise.length_stddev': 2e-4, 'noise.load_stddev': 0.5,
                             'noise.orientation_stddev': np.radians(0.5)})
    out = moving(robot, params, np.random.default_rng(11), waypoints=120)
    static, dynamic = out[False], out[True]
    assert dynamic[5] == dynamic[6] == static[5] == 120         # every row converged
    # Quasi-static: the 1 m/s^2 tilts the apparent gravity by 6 degrees, far beyond the sd.
    assert static[0][3:5].max() > 10.0
    # Quasi-dynamic: calibrated (120 rows: the RMS of a true z has a spread of about 7 %).
    assert 0.75 < dynamic[0].min() and dynamic[0].max() < 1.3, dynamic[0]
    assert dynamic[1] < static[1] and dynamic[3] < static[3]    # median errors shrink


def test_with_exact_imu_readings_the_moving_estimate_is_the_truth():
    # The accelerometer enters the fused solve as rows at the unknown orientation: with
    # every optional sensor exact (the lengths too), the truth explains every row (chi2 0),
    # whatever orientation the inertial wrench was first taken at (the last row's).
    robot, params = load_robot_file(PAPER_YAML)
    params = dict(params, **{'noise.length_stddev': 2e-4, 'noise.load_stddev': 0.5,
                             'noise.orientation_stddev': np.radians(0.5),
                             'imu.use_acceleration': True})
    sensors = sensors_from_parameters(params, robot)
    path = moving_path(robot, sensors, 1.0, waypoints=30)
    exact = dict(params, **{'noise.acceleration_stddev': 0.0,
                            'noise.angular_velocity_stddev': 0.0,
                            'noise.orientation_stddev': 0.0, 'noise.load_stddev': 0.0})
    rows = noisy_rows(robot, exact, path, np.random.default_rng(3))
    estimator = make_estimator('ufknn', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    for k, ((_, readings), pose) in enumerate(zip(rows, path.poses)):
        result = estimator.solve(path.lengths[k], robot.gravity_wrench(),
                                 readings=_readings('both', readings))
        assert result.converged
        fusion = result.fusion
        # IMU 3, loads 4, accelerometer 3, less the wrench's 3 forces that it fixes.
        assert fusion.dof == 7 and 'accel.x' in fusion.residuals
        # To the fused solve's convergence (its last step is taken to first order): far
        # below the sd (about 3e-4 rad and 1e-4 m here).
        assert fusion.chi2 < 1e-5, (k, fusion.chi2)
        assert np.abs(result.pose - pose).max() < 1e-6, (k, result.pose - pose)


def test_the_moving_chi2_has_its_degrees_of_freedom():
    # With the noise of the acceptance, chi2 / dof averages 1 (60 rows of 7 dof: its mean
    # has an sd of about 0.07); counting the accelerometer's rows alone would give 0.7.
    robot, params = load_robot_file(PAPER_YAML)
    params = dict(params, **{'noise.length_stddev': 2e-4, 'noise.load_stddev': 0.5,
                             'noise.orientation_stddev': np.radians(0.5),
                             'imu.use_acceleration': True})
    path = moving_path(robot, sensors_from_parameters(params, robot), 1.0, waypoints=60)
    rows = noisy_rows(robot, params, path, np.random.default_rng(5))
    estimator = make_estimator('ufknn', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    ratios = []
    for lengths, readings in rows:
        fusion = estimator.solve(lengths, robot.gravity_wrench(),
                                 readings=_readings('both', readings)).fusion
        ratios.append(fusion.chi2 / fusion.dof)
    assert 0.8 < np.mean(ratios) < 1.25, np.mean(ratios)


def test_a_compliant_robot_keeps_track_when_moving():
    # fusion_bench's robot 11 (seed 2036: 2.33 kg, stability margin 20-28 N/m along the
    # spiral, a quarter of the other bench robots'). Its square solve turns by more than
    # the orientation error of the inertial wrench it is given: taken at the last square
    # solution's orientation, that error grew by about -1.3 a row (0.1, 0.45, ..., 25
    # degrees over 18 rows) until the fused solve had no solution near the truth (30 of
    # the first 40 rows converged, 1.6 m off). Taken at the last fused orientation, which
    # the IMU holds, every row converges and the estimate stays calibrated.
    params = dict(bench_robot_parameters(4, 2036), **{'imu.use_acceleration': True})
    robot = robot_from_parameters(params)
    centre = robot.exit_points[:, :2].mean(axis=0)
    reach = np.linalg.norm(robot.exit_points[:, :2] - centre, axis=1).min()
    low = robot.exit_points[:, 2].min()
    # fusion_bench.moving's first spiral, at the yaw its slip spiral has for this robot.
    path = moving_path(robot, sensors_from_parameters(params, robot), 1.0,
                       center=tuple(centre), radius=0.15 * reach, z_start=0.3 * low,
                       z_end=0.45 * low, turns=2.0, waypoints=200,
                       orientation=(0.0, 0.0, 0.04))
    rows = noisy_rows(robot, params, path, np.random.default_rng(0))
    estimator = make_estimator('ufknn', robot, params)
    estimator.set_fusion(sensor_model(params, robot),
                         noise_from_parameters(params, robot).covariance(True))
    z = []
    for k, ((lengths, readings), pose, tensions) in enumerate(
            zip(rows, path.poses, path.tensions)):
        result = estimator.solve(lengths, robot.gravity_wrench(),
                                 readings=_readings('both', readings))
        assert result.converged, (k, result.message)
        deviation = result.y - np.concatenate([pose, tensions])
        assert np.abs(deviation[:3]).max() < 0.01, (k, deviation[:3])
        z.append(deviation / np.sqrt(np.diag(result.fusion.covariance)))
    # 200 rows: the RMS of a true z has a spread of about 5 %.
    rms = np.sqrt((np.array(z) ** 2).mean(axis=0))
    assert 0.8 < rms.min() and rms.max() < 1.25, rms
