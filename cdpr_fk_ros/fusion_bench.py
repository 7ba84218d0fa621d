"""The sensor-fusion acceptance bench, on robots that no test contains.

    python -m cdpr_fk_ros.fusion_bench [--robots 3] [--rows 400] [--seed 2026]

Each robot is drawn at random (a ring of exit points, 4 cables, 2-10 kg; seeds of their
own). Its data are drawn independently of the estimator: stable equilibria under
gravity (:func:`cdpr_fk_ros.path.sample_gravity_path`, or the equilibria along a spiral for
the slip), then noise at the acceptance's levels: lengths 0.2 mm, IMU orientation 0.5
degrees per axis (a random rotation applied to the truth's), load cells 0.5 N at the exit
ends. It prints, per robot:

* **calibration**: for each sensor set (lengths alone; with IMU; with loads; with both),
  the RMS of z = (estimate - truth) / sd of every pose component and tension, over
  independent rows (each warm-started at its truth: the uncertainty is tested, not the
  cold start), and the median sd of position and orientation;
* **false alarms**: rows below p = 0.001 out of the clean rows (both sensors);
* **slip**: along a spiral, one cable's encoder reads 5 mm long from row k on: the rows
  until chi2_p < 0.001, and the shares of rows from k + 50 on whose ``suspect`` names that
  cable's length alone, and another measurement alone (wrongly);
* **cost**: the median warm solve along that spiral, square and with IMU and loads, lm
  (the baseline) and ufknn in one run;
* **moving**: the spiral traversed with 1 m/s^2 (quasi-dynamic equilibria,
  :func:`cdpr_fk_ros.path.moving_path`), IMU and loads: the z RMS with and without
  ``imu.use_acceleration``, and the errors of the quasi-static estimate.
"""

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from .fusion import ALARM_P, SUSPECT_WINDOW
from .methods import make_estimator
from .csvio import (IMU_FORCE_COLUMNS, IMU_ORIENTATION_COLUMNS, IMU_RATE_COLUMNS,
                    load_columns, SensorColumns)
from .path import gravity_path, moving_path, sample_gravity_path, simulate_sensors
from .robot import noise_from_parameters, robot_from_parameters
from .sensors import sensor_model, sensors_from_parameters
from .uncertainty import solution_covariance

LENGTH_SD = 2e-4
IMU_SD = math.radians(0.5)
LOAD_SD = 0.5
SLIP = 5e-3
SETS = ('lengths', 'imu', 'loads', 'both')
#: The slip path's least tension, as a share of m_E g / m.
SPIRAL_MIN_TENSION = 0.2
#: The slip spiral's radius, as a share of the exit points' least distance from their centre.
SPIRAL_RADIUS = 0.25


def bench_robot_parameters(m, seed):
    """A suspended robot that no test contains: exit points on a ring at the top, at
    heights that vary, attachment points on a smaller ring, both with their own scatter."""
    rng = np.random.default_rng(10_000 + seed)
    angles = np.linspace(0, 2 * np.pi, m, endpoint=False) + rng.uniform(-0.15, 0.15, m)
    radius = rng.uniform(1.8, 4.0)
    height = rng.uniform(2.5, 5.0)
    exits = np.column_stack([radius * np.cos(angles) * rng.uniform(0.8, 1.2, m),
                             radius * np.sin(angles), height + rng.uniform(-0.1, 0.1, m)])
    size = rng.uniform(0.15, 0.4)
    turned = angles + rng.normal(0.0, 0.05, m)
    # Above P, as platforms that hang below their attachment points are built.
    attach = np.column_stack([size * np.cos(turned), size * np.sin(turned),
                              rng.uniform(0.05, 0.15) + rng.uniform(-0.02, 0.02, m)])
    return {
        'robot.cable_names': [f'winch_{i}' for i in range(m)],
        'robot.exit_points': exits.ravel().tolist(),
        'robot.attachment_points': attach.ravel().tolist(),
        'robot.platform_mass': float(rng.uniform(2.0, 10.0)),
        'robot.cable_young_modulus': float(rng.uniform(20e9, 120e9)),
        'robot.cable_diameter': float(rng.uniform(0.002, 0.006)),
        'noise.length_stddev': LENGTH_SD,
        'noise.orientation_stddev': IMU_SD,
        'noise.load_stddev': LOAD_SD,
    }


def noisy_rows(robot, params, path, rng, kinds=('imu', 'loads')):
    """Per waypoint (lengths with the bench's noise, Readings of the simulated sensors:
    :func:`cdpr_fk_ros.path.simulate_sensors` with the robot file's noise)."""
    sensors = sensors_from_parameters(params, robot)
    columns = simulate_sensors(robot, sensors, path, kinds, rng)
    table = SensorColumns(**{field: np.column_stack([columns[c] for c in names])
                             for field, names in (
                                 ('imu_quaternion', IMU_ORIENTATION_COLUMNS),
                                 ('angular_velocity', IMU_RATE_COLUMNS),
                                 ('specific_force', IMU_FORCE_COLUMNS),
                                 ('loads', load_columns(robot.m)))
                             if names[0] in columns})
    lengths = path.lengths + rng.normal(0.0, LENGTH_SD, path.lengths.shape)
    return [(lengths[k], table.readings(k)) for k in range(len(path))]


def _readings(kind, readings):
    """The readings of one sensor set (:data:`SETS`)."""
    return dataclasses.replace(
        readings, imu_quaternion=readings.imu_quaternion if kind in ('imu', 'both') else None,
        loads=readings.loads if kind in ('loads', 'both') else None)


def calibration(robot, params, path, rows, method):
    """Per sensor set: (z RMS per value, median position sd m, median orientation sd rad,
    alarms, rows used)."""
    noise = noise_from_parameters(params, robot)
    covariance = noise.covariance(wrench_known=True)
    model = sensor_model(params, robot)
    wrench = robot.gravity_wrench()
    out = {}
    for kind in SETS:
        estimator = make_estimator(method, robot, params)
        estimator.set_fusion(model, covariance)
        z, position, orientation, alarms = [], [], [], 0
        for truth_pose, truth_t, (lengths, readings) in zip(path.poses, path.tensions, rows):
            # Seeded at the truth: this is the uncertainty's test, not the cold start's.
            estimator.seed(np.concatenate([truth_pose, truth_t]))
            result = estimator.solve(lengths, wrench, readings=_readings(kind, readings))
            if not result.converged:
                continue
            if result.fusion is not None:
                cov = result.fusion.covariance
                alarms += bool(result.fusion.alarm)
            else:
                cov = solution_covariance(estimator.problem, result,
                                          np.concatenate([lengths, wrench]), covariance)
            sd = np.sqrt(np.diag(cov))
            z.append((result.y - np.concatenate([truth_pose, truth_t])) / sd)
            position.append(sd[:3].max())
            orientation.append(sd[3:6].max())
        z = np.array(z)
        out[kind] = (np.sqrt((z ** 2).mean(axis=0)), float(np.median(position)),
                     float(np.median(orientation)), alarms, len(z))
    return out


def spiral_path(robot, count):
    """Gravity equilibria along a spiral about the workspace's middle (2 turns of radius
    SPIRAL_RADIUS, count waypoints, from 0.3 to 0.6 of the lowest exit point's height),
    every cable taut.

    Each waypoint keeps its x, y and z; its yaw is the one nearest the previous waypoint's,
    on a 0.02 rad grid within +/-0.6 rad, at which a stable equilibrium exists with every
    tension at least SPIRAL_MIN_TENSION of m_E g / m (statics fix roll, pitch and the
    tensions: :func:`cdpr_fk_ros.path.gravity_path`): a path inside the static workspace,
    not along its slack boundary, where a 5 mm slip changes which cables are taut. A
    waypoint with none is left out.
    """
    inside = dataclasses.replace(robot, min_tension=SPIRAL_MIN_TENSION * robot.weight / robot.m)
    centre = robot.exit_points[:, :2].mean(axis=0)
    reach = np.linalg.norm(robot.exit_points[:, :2] - centre, axis=1).min()
    low = robot.exit_points[:, 2].min()
    grid = np.linspace(-0.6, 0.6, 61)
    poses, yaw = [], 0.0
    for s in np.linspace(0.0, 1.0, count):
        pose = np.array([centre[0] + SPIRAL_RADIUS * reach * math.cos(4 * math.pi * s),
                         centre[1] + SPIRAL_RADIUS * reach * math.sin(4 * math.pi * s),
                         low * (0.3 + 0.3 * s), 0.0, 0.0, 0.0])
        for candidate in grid[np.argsort(np.abs(grid - yaw))]:
            pose[5] = candidate
            try:
                gravity_path(inside, [pose])
            except ValueError:
                continue
            yaw = candidate
            poses.append(pose.copy())
            break
    return gravity_path(robot, poses)


def slip(robot, params, path, rows, cable, start, method):
    """(rows until the alarm, shares of rows from start + SUSPECT_WINDOW named l_cable
    alone and another measurement alone, alarms before the slip)."""
    noise = noise_from_parameters(params, robot)
    estimator = make_estimator(method, robot, params)
    estimator.set_fusion(sensor_model(params, robot), noise.covariance(wrench_known=True))
    wrench = robot.gravity_wrench()
    first, named, wrong, counted, before = None, 0, 0, 0, 0
    for k, (lengths, readings) in enumerate(rows):
        lengths = lengths.copy()
        if k >= start:
            lengths[cable] += SLIP
        result = estimator.solve(lengths, wrench, readings=_readings('both', readings))
        fusion = result.fusion
        alarm = fusion is not None and fusion.alarm
        if k < start:
            before += alarm
        elif first is None and alarm:
            first = k - start
        if k >= start + SUSPECT_WINDOW:
            counted += 1
            suspect = '' if fusion is None else fusion.suspect
            named += suspect == f'l_{cable + 1}'
            wrong += suspect not in ('', f'l_{cable + 1}') and ';' not in suspect
    return first, named / max(counted, 1), wrong / max(counted, 1), before


def moving(robot, params, rng, yaw=0.0, acceleration=1.0, waypoints=200, method='ufknn'):
    """The spiral traversed with ``acceleration`` (:func:`cdpr_fk_ros.path.moving_path`),
    at a constant ``yaw``, IMU and loads simulated: per imu.use_acceleration (False, True),
    (z RMS per value, median and largest position error m, median and largest orientation
    error rad, rows converged, rows)."""
    sensors = sensors_from_parameters(params, robot)
    centre = robot.exit_points[:, :2].mean(axis=0)
    reach = np.linalg.norm(robot.exit_points[:, :2] - centre, axis=1).min()
    low = robot.exit_points[:, 2].min()
    path, reason = None, ''
    # The first spiral (radius, heights as shares of the reach and height) that has a
    # quasi-dynamic equilibrium at every waypoint.
    for radius, low_share, high_share in ((0.15, 0.3, 0.45), (0.1, 0.4, 0.5),
                                          (0.05, 0.4, 0.5)):
        try:
            path = moving_path(robot, sensors, acceleration, center=tuple(centre),
                               radius=radius * reach, z_start=low_share * low,
                               z_end=high_share * low, turns=2.0, waypoints=waypoints,
                               orientation=(0.0, 0.0, yaw))
            break
        except ValueError as error:
            reason = str(error)
    if path is None:
        raise ValueError(reason)
    rows = noisy_rows(robot, params, path, rng)
    out = {}
    for use in (False, True):
        flagged = dict(params, **{'imu.use_acceleration': use})
        estimator = make_estimator(method, robot, flagged)
        estimator.set_fusion(sensor_model(flagged, robot),
                             noise_from_parameters(flagged, robot).covariance(True))
        z, position, orientation = [], [], []
        for (lengths, readings), pose, tensions in zip(rows, path.poses, path.tensions):
            result = estimator.solve(lengths, robot.gravity_wrench(),
                                     readings=_readings('both', readings))
            if not result.converged:
                continue
            deviation = result.y - np.concatenate([pose, tensions])
            z.append(deviation / np.sqrt(np.diag(result.fusion.covariance)))
            position.append(np.abs(deviation[:3]).max())
            orientation.append(np.abs(deviation[3:6]).max())
        out[use] = (np.sqrt((np.array(z) ** 2).mean(axis=0)), np.median(position),
                    np.max(position), np.median(orientation), np.max(orientation), len(z),
                    len(path))
    return out


def cost(robot, params, path, rows):
    """Median warm solve time along ``path``, s: {(method, fused): median}, with the IMU
    and loads (fused) and without (the square solve), both methods in one run."""
    noise = noise_from_parameters(params, robot)
    out = {}
    for method in ('ufknn', 'lm'):
        for fused in (False, True):
            estimator = make_estimator(method, robot, params)
            estimator.set_fusion(sensor_model(params, robot), noise.covariance(True))
            times = []
            for lengths, readings in rows:
                start = time.perf_counter()
                estimator.solve(lengths, robot.gravity_wrench(),
                                readings=_readings('both', readings) if fused else None)
                times.append(time.perf_counter() - start)
            out[method, fused] = float(np.median(times[1:]))
    return out


def _parser():
    """The command line's options (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.fusion_bench',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--robots', type=int, default=3)
    parser.add_argument('--first', type=int, default=1, help='number of the first robot')
    parser.add_argument('--rows', type=int, default=400, help='calibration rows per robot')
    parser.add_argument('--spiral', type=int, default=200, help='slip path waypoints')
    parser.add_argument('--seed', type=int, default=2026)
    parser.add_argument('--method', default='ufknn')
    return parser


def bench_robot(args, number, rng):
    """Run the bench on robot ``number`` (0-based) and print its lines: the calibration per
    sensor set, the cost of the fused warm solve, a slipping encoder, a moving platform.
    ``args``: the command line's; ``rng``: the run's generator, drawn from in that order."""
    m = 4
    params = bench_robot_parameters(m, args.seed + number)
    robot = robot_from_parameters(params)
    path = sample_gravity_path(robot, args.rows, rng=rng)
    rows = noisy_rows(robot, params, path, rng)
    print(f'robot {number + 1}: m = {m}, {robot.platform_mass:.2f} kg, exit points up to '
          f'{np.abs(robot.exit_points[:, :2]).max():.2f} m out, '
          f'{robot.exit_points[:, 2].min():.2f}-{robot.exit_points[:, 2].max():.2f} m '
          f'high; {len(path)} random gravity equilibria')
    for kind, (rms, position, orientation, alarms, used) in calibration(
            robot, params, path, rows, args.method).items():
        print(f'  {kind:8s} z RMS {rms.min():.3f}-{rms.max():.3f} (pose '
              + ' '.join(f'{v:.2f}' for v in rms[:6]) + '; tensions '
              + ' '.join(f'{v:.2f}' for v in rms[6:]) + f') over {used} rows; sd '
              f'position {position * 1e3:.3f} mm, orientation '
              f'{math.degrees(orientation):.4f} deg'
              + (f'; alarms {alarms}/{used} (p < {ALARM_P:g})' if kind != 'lengths'
                 else ''))
    spiral = spiral_path(robot, args.spiral)
    spiral_rows = noisy_rows(robot, params, spiral, rng)
    times = cost(robot, params, spiral, spiral_rows)
    print('  warm solve along the spiral, median: ' + '; '.join(
        f'{method} {times[method, False] * 1e3:.3f} ms square, '
        f'{times[method, True] * 1e3:.3f} ms with IMU and loads '
        f'({times[method, True] / times[method, False]:.2f}x)' for method in ('lm', 'ufknn')))
    start = len(spiral) // 4
    for cable in range(0, m, max(1, m // 4)):
        first, share, wrong, before = slip(robot, params, spiral, spiral_rows, cable, start,
                                           args.method)
        print(f'  slip of l_{cable + 1} (+{SLIP * 1e3:g} mm from row {start} of '
              f'{len(spiral)}): alarm after {first} rows; named alone on '
              f'{100 * share:.0f} % of rows from {SUSPECT_WINDOW} rows after (another measurement '
              f'alone on {100 * wrong:.0f} %); '
              f'alarms before the slip {before}/{start}')
    try:
        motion = moving(robot, params, rng, float(np.median(spiral.poses[:, 5])),
                        method=args.method)
    except ValueError as error:
        print(f'  moving at 1 m/s^2: no path ({error})')
        motion = {}
    for use, (rms, p50, pmax, o50, omax, used, total) in motion.items():
        print(f'  moving at 1 m/s^2, imu.use_acceleration {str(use).lower()}: z RMS '
              f'{rms.min():.3f}-{rms.max():.3f} (pose ' + ' '.join(
                  f'{v:.2f}' for v in rms[:6]) + f'); error position median '
              f'{p50 * 1e3:.3f} mm, max {pmax * 1e3:.3f} mm; orientation median '
              f'{math.degrees(o50):.3f} deg, max {math.degrees(omax):.3f} deg; '
              f'{used}/{total} rows')


def main(argv=None):
    """Command line; see the module docstring."""
    args = _parser().parse_args(argv)
    rng = np.random.default_rng(args.seed)
    start_time = time.perf_counter()
    for number in range(args.first - 1, args.first - 1 + args.robots):
        bench_robot(args, number, rng)
    print(f'total {time.perf_counter() - start_time:.0f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
