"""The calibration's acceptance bench, and the simulated calibration logs it runs on.

    python -m cdpr_fk_ros.calibrate_bench [--rows 300] [--held-out 100]
        [--speed 500,1000,2000] [--cases offsets,geometry] [--robots A.yaml,B.yaml]
        [--random-robots 101,102] [--seed 7] [--out RESULTS.json]

A log is made independently of the calibrator: the true robot's static equilibria under
gravity over the workspace (:func:`cdpr_fk_ros.path.sample_gravity_path`), and from each the
encoder readings (actuated length less the true offset, plus noise), the IMU's orientation
(the platform's, turned by a random rotation of the declared sd per axis), the load cells
(tensions plus noise) and reference poses (pose plus noise), as the columns of a bench
input CSV (:mod:`cdpr_fk_ros.calibrate`). The calibrator gets a prior robot file whose
parameters differ from the truth. ``--random-robots`` adds robots that no file and no test
holds: :func:`cdpr_fk_ros.fusion_bench.bench_robot_parameters` (4 cables) of each seed,
named ``random:SEED``. The end of the output is a table of every accuracy case.
"""

import argparse
import csv
import json
import math
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

from . import calibrate
from .bench import model_rows
from .csvio import length_columns, read_path_csv, WRENCH_COLUMNS
from .fusion_bench import bench_robot_parameters
from .rotation import rotation_matrix
from .methods import make_estimator
from .path import GroundTruthPath, ground_truth_path, sample_gravity_path
from .robot import load_robot_file, read_parameters_file, robot_from_parameters
from .rotation import matrix_quaternion

#: Distinct poses of the speed runs' log (repeated, with fresh noise, to the row count).
SPEED_POSES = 300
#: The bench's robots (none of them in test_calibrate), in config/.
ROBOTS = ('paper_robot.yaml', 'large_frame_com.yaml')
CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'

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


def simulate_log(filename, robot, count, rng, sensors=('imu', 'loads'), noise=None,
                 path=None):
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
    path : GroundTruthPath, optional
        The poses and tensions to use (its rows repeated to ``count``) instead of new
        samples: fresh noise on the same poses.

    Returns
    -------
    GroundTruthPath
        The true poses and tensions.
    """
    noise = {**LOG_NOISE, **(noise or {})}
    if path is None:
        path = sample_gravity_path(robot, count, rng=rng)
    else:
        index = np.arange(count) % len(path)
        path = GroundTruthPath(path.poses[index], path.tensions[index], path.lengths[index],
                               path.wrenches[index])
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


def _noise_parameters(noise):
    """The robot-file noise keys that declare the log's noise."""
    return {'noise.length_stddev': noise['length'], 'noise.orientation_stddev': noise['imu'],
            'noise.load_stddev': noise['load'],
            'noise.reference_position_stddev': noise['position'],
            'noise.reference_orientation_stddev': noise['orientation']}


def write_parameters(path, params):
    """A ROS 2 parameters file of flat ``params``."""
    lines = ['# written by cdpr_fk_ros.calibrate_bench', '/**:', '  ros__parameters:']
    for key, value in params.items():
        if isinstance(value, np.ndarray):
            value = value.tolist()
        lines.append(f'    {key}: {json.dumps(value)}')
    pathlib.Path(path).write_text('\n'.join(lines) + '\n')
    return path


#: A robot name of the form ``random:SEED``: 4-cable bench_robot_parameters of that seed.
RANDOM_PREFIX = 'random:'


def robot_parameters(name):
    """The flat robot and noise keys of a config file (or of ``random:SEED``, the fusion
    bench's random 4-cable robot of that seed), without the solver settings."""
    if name.startswith(RANDOM_PREFIX):
        params = bench_robot_parameters(4, int(name[len(RANDOM_PREFIX):]))
    else:
        params = read_parameters_file(CONFIG / name)
    return {key: value for key, value in params.items()
            if key.startswith(('robot.', 'noise.'))}


def robot_label(name):
    """A robot name as it appears in the case names and file names."""
    if name.startswith(RANDOM_PREFIX):
        return 'random_' + name[len(RANDOM_PREFIX):]
    return pathlib.Path(name).stem


def held_out_errors(robot, log):
    """Per row of a log with ground truth, the FK position error (m) with ``robot``: LM,
    warm from the row before, cold where that fails (NaN: not solved)."""
    rows = model_rows(robot, read_path_csv(log, robot.m), gravity=True)
    estimator = make_estimator('lm', robot)
    estimator.watch = None
    errors = []
    for row in rows:
        result = estimator.solve(row.lengths, row.wrench)
        if not result.converged:
            estimator.reset()
            result = estimator.solve(row.lengths, row.wrench)
        errors.append(np.abs(result.pose[:3] - row.truth[:3]).max() if result.converged
                      else math.nan)
    return np.array(errors)


def run_case(directory, name, truth_params, prior_params, estimate, sensors, rows, held_out,
             rng):
    """Calibrate ``estimate`` of a prior from a log of the truth; the report's numbers,
    the truth, and the held-out FK errors with the prior, the calibrated and the true file."""
    truth = robot_from_parameters(truth_params)
    log = os.path.join(directory, f'{name}_log.csv')
    simulate_log(log, truth, rows, rng, sensors)
    prior_file = write_parameters(os.path.join(directory, f'{name}_prior.yaml'), prior_params)
    out = os.path.join(directory, f'{name}_calibrated.yaml')
    report = os.path.join(directory, f'{name}_report.json')
    began = time.monotonic()
    code = calibrate.main(['--params', str(prior_file), '--log', log, '--out', out,
                           '--estimate', ','.join(estimate), '--gravity', '--report', report])
    seconds = time.monotonic() - began
    if code != 0:
        return {'name': name, 'exit': code}
    data = json.loads(pathlib.Path(report).read_text())
    case = {'name': name, 'rows': rows, 'rows_kept': data['rows'], 'sensors': list(sensors),
            'seconds': seconds,
            'residual_rms_before': data['residual_rms_before'],
            'residual_rms_after': data['residual_rms_after'],
            'statics_error_over_weight': data['statics_error_over_weight'],
            'worst_correlation': data['worst_correlation'], 'gauge': data['gauge'],
            'parameters': {}}
    for key, entry in data['parameters'].items():
        true = np.ravel(np.asarray(getattr(truth, key.split('.')[1]), dtype=float))
        estimate_values, sd = np.array(entry['estimate']), np.array(entry['sd'])
        case['parameters'][key] = {
            'truth': true.tolist(), 'prior': entry['prior'], 'estimate': entry['estimate'],
            'sd': entry['sd'], 'error': (estimate_values - true).tolist(),
            'max_abs_error': float(np.abs(estimate_values - true).max()),
            'max_abs_z': float(np.abs((estimate_values - true) / sd).max()),
            'prior_max_abs_error': float(np.abs(np.array(entry['prior']) - true).max())}
    if held_out:
        held = os.path.join(directory, f'{name}_held_out.csv')
        simulate_log(held, truth, held_out, rng, ())
        for label, robot in (('prior', load_robot_file(prior_file)[0]),
                             ('calibrated', load_robot_file(out)[0]), ('truth', truth)):
            errors = held_out_errors(robot, held)
            case[f'held_out_{label}_mm'] = {
                'median': float(np.nanmedian(errors) * 1e3),
                'max': float(np.nanmax(errors) * 1e3),
                'unsolved': int(np.isnan(errors).sum())}
    return case


def offsets_case(directory, robot_file, rows, held_out, rng, noise=LOG_NOISE):
    """Offsets of +-20 mm, IMU and load cells."""
    truth = {**robot_parameters(robot_file), **_noise_parameters(noise)}
    m = len(truth['robot.cable_names'])
    truth['robot.length_offsets'] = rng.uniform(-0.02, 0.02, m).tolist()
    prior = {**truth, 'robot.length_offsets': [0.0] * m}
    return run_case(directory, f'offsets_{robot_label(robot_file)}', truth, prior,
                    ['length_offsets'], ('imu', 'loads'), rows, held_out, rng)


def geometry_case(directory, robot_file, rows, held_out, rng, noise=LOG_NOISE):
    """The centre of mass 2 cm off and the exit points 1 cm off (each coordinate), with
    reference poses, an IMU and load cells."""
    truth = {**robot_parameters(robot_file), **_noise_parameters(noise)}
    m = len(truth['robot.cable_names'])
    com = np.array(truth.get('robot.center_of_mass', [0.0, 0.0, 0.0]), dtype=float)
    direction = rng.normal(size=3)
    exits = np.array(truth['robot.exit_points'], dtype=float)
    prior = {**truth, 'robot.center_of_mass': (com + 0.02 * direction
                                               / np.linalg.norm(direction)).tolist(),
             'robot.exit_points': (exits + rng.choice([-0.01, 0.01], 3 * m)).tolist()}
    return run_case(directory, f'geometry_{robot_label(robot_file)}', truth, prior,
                    ['center_of_mass', 'exit_points'], ('imu', 'loads', 'reference'), rows,
                    held_out, rng)


def speed_case(directory, robot_file, counts, rng, noise=LOG_NOISE, repeats=1):
    """Calibration time of length offsets (IMU and loads) for each row count, on the first
    rows of one log (:data:`SPEED_POSES` poses repeated, each time with fresh noise); each
    count ``repeats`` times on the same rows."""
    truth = {**robot_parameters(robot_file), **_noise_parameters(noise)}
    m = len(truth['robot.cable_names'])
    truth['robot.length_offsets'] = rng.uniform(-0.02, 0.02, m).tolist()
    log = os.path.join(directory, 'speed_log.csv')
    began = time.monotonic()
    robot = robot_from_parameters(truth)
    # Sampling is the slow part (about 0.1 s a pose): poses repeat, the noise is fresh.
    poses = sample_gravity_path(robot, min(max(counts), SPEED_POSES), rng=rng)
    simulate_log(log, robot, max(counts), rng, ('imu', 'loads'), path=ground_truth_path(
        robot, poses.poses, poses.tensions))
    generation = time.monotonic() - began
    prior = write_parameters(os.path.join(directory, 'speed_prior.yaml'),
                             {**truth, 'robot.length_offsets': [0.0] * m})
    lines = pathlib.Path(log).read_text().splitlines()
    out = {'generation_seconds': generation, 'runs': []}
    for count in [count for count in counts for _ in range(repeats)]:
        subset = os.path.join(directory, f'speed_{count}.csv')
        pathlib.Path(subset).write_text('\n'.join(lines[:count + 1]) + '\n')
        report = os.path.join(directory, f'speed_{count}.json')
        began = time.monotonic()
        code = calibrate.main(['--params', str(prior), '--log', subset, '--out',
                               os.path.join(directory, f'speed_{count}.yaml'), '--estimate',
                               'length_offsets', '--gravity', '--report', report])
        seconds = time.monotonic() - began
        run = {'rows': count, 'exit': code, 'seconds': seconds}
        if code == 0:
            data = json.loads(pathlib.Path(report).read_text())
            run.update(evaluations=data['evaluations'], iterations=data['iterations'],
                       max_abs_error_mm=1e3 * float(np.abs(
                           np.array(data['parameters']['robot.length_offsets']['estimate'])
                           - truth['robot.length_offsets']).max()))
        out['runs'].append(run)
    return out


def summary_table(cases):
    """The accuracy cases as a text table: per case and parameter (all in m here, shown in
    mm) the largest |estimate - truth|, the largest |z| and the largest sd, and the held-out
    FK position error (median / max, mm) with the prior, the calibrated and the true file."""
    lines = [f'{"case":28s} {"parameter":26s} {"rows":>7s} {"max|err|":>9s} {"max|z|":>7s} '
             f'{"max sd":>8s}  held-out FK mm (median/max): prior | calibrated | truth']
    for case in cases:
        if 'parameters' not in case:
            lines.append(f'{case["name"]:28s} exit status {case.get("exit")}')
            continue
        held = ' | '.join(f'{case[key]["median"]:.3g}/{case[key]["max"]:.3g}'
                          for key in ('held_out_prior_mm', 'held_out_calibrated_mm',
                                      'held_out_truth_mm') if key in case)
        for key, entry in case['parameters'].items():
            lines.append(f'{case["name"]:28s} {key:26s} {case["rows_kept"]:>7d} '
                         f'{1e3 * entry["max_abs_error"]:9.3f} {entry["max_abs_z"]:7.2f} '
                         f'{1e3 * max(entry["sd"]):8.3f}  {held}')
    return '\n'.join(lines)


def main(argv=None):
    """Command line; see the module docstring."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.calibrate_bench',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--rows', type=int, default=300)
    parser.add_argument('--held-out', type=int, default=100)
    parser.add_argument('--speed', default='500,1000,2000',
                        help='row counts of the speed runs (comma list; empty: none)')
    parser.add_argument('--robots', default=','.join(ROBOTS),
                        help='config files, or random:SEED (comma list; empty: none)')
    parser.add_argument('--random-robots', default='',
                        help='seeds of random 4-cable robots (fusion_bench.'
                             'bench_robot_parameters) to add to --robots (comma list)')
    parser.add_argument('--cases', default='offsets,geometry',
                        help='accuracy cases to run (comma list of offsets, geometry; empty: '
                             'none)')
    parser.add_argument('--seed', type=int, default=7)
    parser.add_argument('--out', help='JSON file of the results')
    parser.add_argument('--dir', help='where the logs and files go (default: a temporary '
                                      'directory)')
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    directory = args.dir or tempfile.mkdtemp(prefix='calibrate_bench_')
    os.makedirs(directory, exist_ok=True)
    results = {'noise': LOG_NOISE, 'cases': []}
    cases = {'offsets': offsets_case, 'geometry': geometry_case}
    robots = [name for name in args.robots.split(',') if name.strip()] + [
        f'{RANDOM_PREFIX}{int(seed)}' for seed in args.random_robots.split(',') if seed.strip()]
    for robot_file in robots:
        for case in [cases[name] for name in args.cases.split(',') if name]:
            result = case(directory, robot_file, args.rows, args.held_out, rng)
            results['cases'].append(result)
            print(json.dumps(result, indent=1), flush=True)
    counts = [int(c) for c in args.speed.split(',') if c.strip()]
    if counts:
        results['speed'] = speed_case(directory, robots[0], counts, rng)
        print(json.dumps(results['speed'], indent=1), flush=True)
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(results, indent=1))
    if results['cases']:
        print(summary_table(results['cases']))
    print(f'files in {directory}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
