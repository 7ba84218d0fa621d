"""The calibration's acceptance bench, and the simulated calibration logs it runs on.

    python -m cdpr_fk_ros.calibrate_bench [--rows 300] [--speed 500,1000,2000]

A log is made independently of the calibrator: the true robot's static equilibria under
gravity over the workspace (:func:`cdpr_fk_ros.path.sample_gravity_path`), and from each the
encoder readings (actuated length less the true offset, plus noise), the IMU's orientation
(the platform's, turned by a random rotation of the declared sd per axis), the load cells
(tensions plus noise) and reference poses (pose plus noise), as the columns of a bench
input CSV (:mod:`cdpr_fk_ros.calibrate`). The calibrator gets a prior robot file whose
parameters differ from the truth.
"""

import argparse
import csv
import math
import sys
import time

import numpy as np

from .csvio import length_columns, WRENCH_COLUMNS
from .kinematics import rotation_matrix
from .path import sample_gravity_path
from .sensors import matrix_quaternion

#: The acceptance's noise: lengths 0.1 mm, IMU 0.5 degrees, loads 0.5 N; a tracker 0.1 mm
#: and 0.001 rad.
LOG_NOISE = {'length': 1e-4, 'imu': math.radians(0.5), 'load': 0.5, 'position': 1e-4,
             'orientation': 1e-3}


def _rotation_of_vector(v):
    angle = float(np.linalg.norm(v))
    if angle == 0.0:
        return np.eye(3)
    k = v / angle
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * cross @ cross


def simulate_log(filename, robot, count, rng, sensors=('imu', 'loads'), noise=None):
    """Write a calibration log of ``count`` static gravity poses of the true ``robot``.

    Parameters
    ----------
    filename : str or path-like
    robot : Robot
        The truth (its ``length_offsets`` are what the encoders miss).
    count : int
    rng : numpy.random.Generator
    sensors : iterable of {'imu', 'loads', 'reference'}
    noise : dict, optional
        :data:`LOG_NOISE`'s keys.

    Returns
    -------
    GroundTruthPath
        The true poses and tensions.
    """
    noise = {**LOG_NOISE, **(noise or {})}
    path = sample_gravity_path(robot, count, rng=rng)
    m = robot.m
    header = length_columns(m) + list(WRENCH_COLUMNS)
    if 'imu' in sensors:
        header += ['imu_qx', 'imu_qy', 'imu_qz', 'imu_qw']
    if 'loads' in sensors:
        header += [f'load_{i + 1}' for i in range(m)]
    if 'reference' in sensors:
        header += ['ref_x', 'ref_y', 'ref_z', 'ref_roll', 'ref_pitch', 'ref_yaw']
    header += ['x', 'y', 'z', 'roll', 'pitch', 'yaw'] + [f't_{i + 1}' for i in range(m)]
    with open(filename, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        for pose, tensions, lengths, wrench in zip(path.poses, path.tensions, path.lengths,
                                                   path.wrenches):
            row = list(lengths - robot.length_offsets + rng.normal(0.0, noise['length'], m))
            row += list(wrench)
            if 'imu' in sensors:
                turn = _rotation_of_vector(rng.normal(0.0, noise['imu'], 3))
                row += list(matrix_quaternion(rotation_matrix(*pose[3:6]) @ turn))
            if 'loads' in sensors:
                row += list(tensions + rng.normal(0.0, noise['load'], m))
            if 'reference' in sensors:
                row += list(pose[:3] + rng.normal(0.0, noise['position'], 3))
                row += list(pose[3:6] + rng.normal(0.0, noise['orientation'], 3))
            row += list(pose) + list(tensions)
            writer.writerow([repr(float(v)) for v in row])
    return path
