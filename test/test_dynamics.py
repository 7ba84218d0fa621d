"""The inertial wrench of quasi-dynamic statics (dynamics.py): at rest, translating, turning,
and its covariance against a Monte Carlo."""

import dataclasses

import numpy as np
import pytest

from cdpr_fk_ros.dynamics import (gravity_vector, imu_readings, inertial_wrench,
                                  motion_wrench, point_acceleration,
                                  specific_force_prediction)
from cdpr_fk_ros.kinematics import rotation_matrix
from cdpr_fk_ros.rotation import rotation_and_derivatives
from cdpr_fk_ros.robot import robot_from_parameters
from cdpr_fk_ros.sensors import sensors_from_parameters

from conftest import random_robot_parameters

POSE = np.array([0.1, -0.2, 1.2, 0.3, -0.2, 0.7])


def unit(q):
    return (np.array(q) / np.linalg.norm(q)).tolist()


IMU = {'robot.imu_orientation': unit([0.2, -0.3, 0.5, 0.78]),
       'robot.imu_position': [0.05, -0.03, 0.1],
       'robot.platform_inertia': [0.08, 0.1, 0.12, 0.01, -0.005, 0.002],
       'imu.world_orientation': unit([0.0, 0.0, 0.38, 0.92])}


def offset_robot(**extra):
    params, _ = random_robot_parameters(4, 3)
    params['robot.center_of_mass'] = [0.02, -0.01, -0.04]
    params.update(extra)
    robot = robot_from_parameters(params)
    return robot, sensors_from_parameters({**params, **IMU}, robot)


def imu_to_base(sensors, pose):
    return rotation_matrix(*pose[3:6]) @ sensors.imu_rotation


def test_at_rest_the_inertial_wrench_is_zero():
    robot, sensors = offset_robot()
    for seed in range(5):
        pose = POSE + np.random.default_rng(seed).normal(0.0, 0.5, 6)
        f = imu_to_base(sensors, pose).T @ np.array([0.0, 0.0, robot.gravity])
        wrench, covariance = inertial_wrench(robot, sensors, pose, f, np.zeros(3),
                                             np.zeros(3))
        assert np.abs(wrench).max() < 1e-12
        assert covariance.shape == (6, 6)
        assert np.linalg.eigvalsh(covariance)[-1] > 0


def test_a_translating_platform_gives_minus_m_a_at_p_and_its_moment():
    robot, sensors = offset_robot()
    a = np.array([0.7, -0.4, 1.1])
    f = imu_to_base(sensors, POSE).T @ (a - gravity_vector(robot))
    wrench, _ = inertial_wrench(robot, sensors, POSE, f)
    force = -robot.platform_mass * a
    arm = rotation_matrix(*POSE[3:6]) @ robot.center_of_mass
    assert np.allclose(wrench[:3], force, atol=1e-12)
    assert np.allclose(wrench[3:], np.cross(arm, force), atol=1e-12)
    # The same with a gyro that reads zero and no angular acceleration.
    assert np.allclose(inertial_wrench(robot, sensors, POSE, f, np.zeros(3))[0], wrench)


def test_a_turning_platform_the_imu_readings_give_back_the_motion_wrench():
    robot, sensors = offset_robot()
    rotation = rotation_matrix(*POSE[3:6])
    a_p, omega, alpha = np.array([0.3, 0.5, -0.2]), np.array([0.4, -0.7, 1.1]), \
        np.array([-0.9, 0.6, 0.3])
    f, gyro = imu_readings(robot, sensors, POSE, a_p, omega, alpha)
    alpha_imu = imu_to_base(sensors, POSE).T @ alpha
    wrench, _ = inertial_wrench(robot, sensors, POSE, f, gyro, alpha_imu)
    a_g = point_acceleration(a_p, rotation @ robot.center_of_mass, omega, alpha)
    expected = motion_wrench(robot, POSE, a_g, omega, alpha, sensors.platform_inertia)
    assert np.allclose(wrench, expected, atol=1e-12)
    inertia_b = rotation @ sensors.platform_inertia @ rotation.T
    rotational = inertia_b @ alpha + np.cross(omega, inertia_b @ omega)
    assert np.abs(rotational).max() > 0.05
    assert np.allclose(expected[3:], np.cross(rotation @ robot.center_of_mass, expected[:3])
                       - rotational)


@pytest.mark.parametrize('inertia, sd_f, sd_omega', [(True, 0.05, 0.02), (False, 0.05, 0.02),
                                                     (True, 1e-3, 0.05)])
def test_the_covariance_matches_a_monte_carlo(inertia, sd_f, sd_omega):
    """2000 draws; the last case is the gyro's and alpha's terms almost alone."""
    robot, sensors = offset_robot()
    sensors = dataclasses.replace(
        sensors, acceleration_stddev=sd_f, angular_velocity_stddev=sd_omega,
        platform_inertia=sensors.platform_inertia if inertia else None)
    f, gyro = imu_readings(robot, sensors, POSE, np.array([0.5, -0.3, 0.2]),
                           np.array([1.5, -1.0, 2.0]), np.array([0.5, 0.2, -0.4]))
    alpha = np.array([0.3, -0.2, 0.1])
    wrench, covariance = inertial_wrench(robot, sensors, POSE, f, gyro, alpha, 0.1)
    rng = np.random.default_rng(22)
    draws = np.array([inertial_wrench(
        robot, sensors, POSE, f + rng.normal(0.0, sd_f, 3), gyro + rng.normal(0.0, sd_omega, 3),
        alpha + rng.normal(0.0, 0.1, 3))[0] for _ in range(2000)])
    sampled = np.cov(draws.T)
    assert np.allclose(draws.mean(axis=0), wrench, atol=4 * np.sqrt(np.diag(covariance) / 2000)
                       + 1e-3 * np.abs(wrench))
    ratio = np.diag(sampled) / np.diag(covariance)
    assert np.all(np.abs(ratio - 1.0) < 0.1), ratio
    # The correlations too (without inertia the moment is normal to R c: singular).
    scale = np.sqrt(np.outer(np.diag(covariance), np.diag(covariance)))
    assert np.abs(sampled - covariance).max() < 0.1 * scale.max()
    assert np.all(np.abs(sampled - covariance) <= 0.1 * scale + 1e-12)


def test_bad_readings_are_refused_by_name():
    robot, sensors = offset_robot()
    with pytest.raises(ValueError, match='specific_force'):
        inertial_wrench(robot, sensors, POSE, [0.0, np.nan, 9.81])
    with pytest.raises(ValueError, match='angular_velocity'):
        inertial_wrench(robot, sensors, POSE, [0.0, 0.0, 9.81], [0.0, 1.0])


def test_the_specific_force_predicted_from_the_inertial_force_is_the_imus_reading():
    # The accelerometer's rows: the prediction inverts inertial_wrench's force (same pose,
    # same rate), and its derivatives are those of central differences.
    robot, sensors = offset_robot()
    rng = np.random.default_rng(4)
    for _ in range(3):
        pose = POSE + rng.normal(0.0, 0.3, 6)
        f, gyro = rng.normal(0.0, 3.0, 3) + [0.0, 0.0, 9.0], rng.normal(0.0, 1.0, 3)
        force = inertial_wrench(robot, sensors, pose, f, gyro).wrench[:3]
        prediction = specific_force_prediction(robot, sensors, rotation_and_derivatives(
            *pose[3:6]), force, gyro)
        assert np.allclose(prediction.force, f, atol=1e-12)
        step = 1e-6
        for j in range(3):
            turned = [pose + sign * step * np.eye(6)[3 + j] for sign in (1.0, -1.0)]
            ends = [specific_force_prediction(robot, sensors, rotation_and_derivatives(
                *p[3:6]), force, gyro).force for p in turned]
            assert np.allclose((ends[0] - ends[1]) / (2 * step), prediction.d_angles[:, j],
                               atol=1e-7)
            pushed = [specific_force_prediction(robot, sensors, rotation_and_derivatives(
                *pose[3:6]), force + sign * step * np.eye(3)[j], gyro).force
                      for sign in (1.0, -1.0)]
            assert np.allclose((pushed[0] - pushed[1]) / (2 * step),
                               prediction.d_force[:, j], atol=1e-7)
        # The reading's covariance: the accelerometer's noise, and the gyro's through the
        # lever arm (exactly the accelerometer's without a rate).
        assert np.linalg.eigvalsh(prediction.covariance - sensors.acceleration_stddev ** 2
                                  * np.eye(3))[0] > -1e-15
        bare = specific_force_prediction(robot, sensors, rotation_and_derivatives(
            *pose[3:6]), force)
        assert np.array_equal(bare.covariance, sensors.acceleration_stddev ** 2 * np.eye(3))
