"""The benchmarks, run and written to ``docs/benchmarks.md`` (never edited by hand).

    python -m cdpr_fk_ros.benchmarks [--only load speed sag paper fusion calibrate]
        [--repeats 3]
        [--load-duration 20] [--load-robots config/paper_robot.yaml
        config/large_frame_catenary.yaml config/paper_robot_pulleys.yaml
        config/paper_robot_catenary_pulleys.yaml] [--overload 3] [--overload-duration 10]
        [--bad-stamps 1e-6] [--load-sensors imu loads]
        [--speed-waypoints 1000] [--speed-robots config/paper_robot.yaml random:105]
        [--sag-waypoints 1000] [--paper-waypoints 50]
        [--sag-params config/paper_robot_catenary.yaml] [--fusion-robots 3]
        [--calibrate-rows 500,1000,2000] [--note TEXT]
        [--out docs/benchmarks.md]

Run from the project root (the robot files are taken relative to it). Each benchmark is
repeated ``--repeats`` times and compared with its baseline measured in the same
repetition, so that a ratio is never taken across runs:

- ``load``: the 1 kHz load benchmark (:mod:`cdpr_fk_ros.ros.load_bench`), ``fk_node``
  against the bare ``echo_node`` (the floor rclpy itself sets), each in its own process,
  on each robot of ``--load-robots``; then both at ``--overload`` times the rate. Each run
  is checked against :data:`LOAD_THRESHOLDS`. On the first robot, ``fk_node`` is also fed
  at the overload rate with stamps ``--bad-stamps`` s apart, checked against
  :data:`BAD_STAMPS_P99` and :data:`BAD_STAMPS_SHARE`. With ``--load-sensors``, each
  nominal repetition also feeds ``fk_node`` those optional sensors (an IMU's orientation,
  load cells) with every JointState, checked with CPU at most
  :data:`SENSOR_CPU_FACTOR` x the echo node's.
- ``speed``: ``ufknn`` against ``lm`` (the baseline), interleaved waypoint by waypoint along
  a dense reference spiral, warm-started, on each of ``--speed-robots`` (the paper's robot
  and ``random:105``, a robot that no file and no test holds).
- ``sag``: the catenary model against its straight twin (the baseline), interleaved, for
  ``ufknn`` and ``lm`` (:func:`cdpr_fk_ros.sag_bench.compare`).
- ``paper``: the report's summary rows (accuracy, iterations, times) for ``lm``, ``ufknn``
  and ``ufknn_paper`` on the paper's robot along the reference spiral (50 waypoints).
- ``fusion``: the sensor-fusion acceptance bench (:mod:`cdpr_fk_ros.fusion_bench`) on
  ``--fusion-robots`` robots that no test contains, its printed lines as they are (its
  figures are statistics over its rows, not timings: it is run once, whatever
  ``--repeats`` says).
- ``calibrate``: the calibration command's time on the first ``--calibrate-rows`` rows of
  one simulated log of the paper's robot (:func:`cdpr_fk_ros.calibrate_bench.speed_case`),
  each count ``--repeats`` times, against its target :data:`CALIBRATE_TARGET`.

Each section of the file records the date, the commit (and whether the tree had
uncommitted changes), the machine and its load, and the command that wrote it; a cell
gives the median of the repetitions with their range. With ``--only`` the other sections
of an existing file are kept as they were. Timings are noisy on a shared machine: compare
the figures of one section, never across sections or files.
"""

import argparse
import contextlib
import datetime
import io
import os
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile

import numpy as np

from . import calibrate_bench, fusion_bench
from .methods import make_estimator
from .path import default_tensions, ground_truth_path, spiral
from .report import machine_description, run_methods, summarize, waypoint_errors
from .robot import load_robot_file, robot_from_parameters
from .sag_bench import compare

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_OUT = 'docs/benchmarks.md'
HEADER = ('# Benchmarks\n\n'
          'Written by `python -m cdpr_fk_ros.benchmarks` '
          '(`cdpr_fk_ros/benchmarks.py`, which says what each benchmark does); never edit '
          'it by hand. Each section states the commit, machine and command that produced '
          'it. A cell is the median of the repetitions, with their range (lowest to '
          'highest) in brackets; a ratio is taken within each repetition, against the '
          'baseline measured beside it.')

#: The load benchmark's thresholds at the nominal rate, fk_node against the echo node of
#: the same repetition: name -> (text, test(fk_node row, echo row)). Shares in [0, 1],
#: times in s.
LOAD_THRESHOLDS = {
    'share': ('>= echo - 0.1 point', lambda f, e, c=2.5: f['share'] >= e['share'] - 0.001),
    'p50': ('<= 2 x echo', lambda f, e, c=2.5: f['p50'] <= 2.0 * e['p50']),
    'p99': ('<= max(5 ms, 3 x echo)',
            lambda f, e, c=2.5: f['p99'] <= max(5e-3, 3.0 * e['p99'])),
    'cpu_per_message': ('<= {c:g} x echo',
                        lambda f, e, c=2.5: f['cpu_per_message'] <= c * e['cpu_per_message']),
}
#: The CPU threshold of fk_node fed the optional sensors too (``--load-sensors``): a third
#: subscription, so 3 x the echo node's (the sensor-fusion issue's).
SENSOR_CPU_FACTOR = 3.0
#: The bad-stamps run (stamps that advance by ``--bad-stamps`` s, at the overload rate):
#: its p99 latency at most this (s), with at least this share answered.
BAD_STAMPS_P99 = 0.05
BAD_STAMPS_SHARE = 0.2
#: The speed benchmark's methods, the baseline first, and its default robots: the paper's
#: and a random one that no file and no test holds.
SPEED_METHODS = ('lm', 'ufknn')
SPEED_ROBOTS = ('config/paper_robot.yaml', 'random:105')
#: Columns of the load table: key -> (label, scale to the unit shown).
LOAD_MEASURES = {'share': ('share %', 100.0), 'p50': ('p50 ms', 1e3),
                 'p99': ('p99 ms', 1e3), 'cpu_per_message': ('CPU ms/msg', 1e3),
                 'rate': ('driver sent, Hz', 1.0),
                 'driver_cpu_per_message': ('driver CPU ms/msg', 1e3)}


def spread(values, form='.3g'):
    """``median (min-max)`` of ``values``, each in the format ``form``; one value if equal."""
    values = np.asarray(values, dtype=float)
    low, mid, high = np.min(values), np.median(values), np.max(values)
    if f'{low:{form}}' == f'{high:{form}}':
        return f'{mid:{form}}'
    return f'{mid:{form}} ({low:{form}} to {high:{form}})'


def provenance(argv, note='', out=None):
    """Markdown lines: date, commit, machine and load, command. Changes to ``out`` (the
    file being written, which an earlier section of the same run has just changed) do not
    count as uncommitted changes."""
    def git(*args):
        try:
            done = subprocess.run(['git', *args], cwd=ROOT, capture_output=True, text=True,
                                  timeout=30)
        except OSError:
            return ''
        return done.stdout.strip() if done.returncode == 0 else ''

    commit = git('rev-parse', '--short=12', 'HEAD') or 'unknown (not a git checkout)'
    written = None if out is None else pathlib.Path(out).resolve()
    # A path outside the checkout would make git refuse the whole pathspec.
    exclude = [f':(exclude){written}'] if written is not None and \
        written.is_relative_to(ROOT.resolve()) else []
    if git('status', '--porcelain', '--untracked-files=no', '--', '.', *exclude):
        commit += ' with uncommitted changes'
    load = ', '.join(f'{v:.2f}' for v in os.getloadavg())
    date = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    lines = [f'- Date: {date}; commit: {commit}',
             f'- Machine: {machine_description()}; load average at start {load}',
             f'- Command: `{shlex.join(["python", "-m", "cdpr_fk_ros.benchmarks", *argv])}`']
    if note:
        lines.append(f'- Note: {note}')
    return lines


def _load_pair(load_bench, params_file, rate, duration, domain, sensors=()):
    """One repetition: the echo node, fk_node, and with ``sensors`` fk_node fed them too
    (key ``fk_node+imu`` and so on), each on its own domain id from ``domain``."""
    runs = [('echo', 'echo', ()), ('fk_node', 'fk_node', ())]
    if sensors:
        runs.append((_sensor_label(sensors), 'fk_node', tuple(sensors)))
    rows = {}
    for k, (label, target, used) in enumerate(runs):
        print(f'  {label} at {rate:g} Hz for {duration:g} s ({params_file})', flush=True)
        rows[label] = load_bench.run_target(target, rate, duration, domain + k, params_file,
                                            sensors=used)
    return rows


def _sensor_label(sensors):
    return 'fk_node' + ''.join('+' + sensor for sensor in sensors)


def load_section(args):
    """The load benchmark: markdown lines of its section."""
    from .ros import load_bench            # ROS only for this benchmark

    domain = 1 + os.getpid() % 50            # 1-58: clear of load_bench's and the tests'
    lines = ['Each repetition runs `echo_node`, then `fk_node`, in a process of its own fed '
             f'`joint_states` and `wrench` at {args.rate:g} Hz for {args.load_duration:g} s '
             '(`cdpr_fk_ros/ros/load_bench.py`), then both at '
             f'{args.overload:g} x the rate for {args.overload_duration:g} s (the overload '
             'runs). Share: stamps answered with a pose; p50 and p99: latency publish -> '
             'pose received; CPU: the target process\'s user + system time per message '
             'sent; driver sent: the rate the driver achieved (below the nominal one, the '
             'machine was too busy for the run to mean much); driver CPU: the driver\'s own, '
             'per message (it serializes every message before the run and takes the poses '
             'with a wait set, not an executor, to leave the target the machine). "Within" '
             'counts the '
             'repetitions that meet the threshold, fk_node against the echo of the same '
             'repetition.' + (
                 f' With the sensors, `fk_node` runs a third time, fed '
                 f'{" and ".join(args.load_sensors)} messages at each JointState\'s stamp '
                 '(`load_bench --sensors`; the echo node does not subscribe to them), '
                 f'checked with CPU at most {SENSOR_CPU_FACTOR:g} x the echo\'s.'
                 if args.load_sensors else ''), '',
             '| robot, rate | measure | echo (baseline) | fk_node | fk_node / echo '
             '| threshold | within |', '|---|---|---|---|---|---|---|']
    verdicts = []
    for params_file in args.load_robots:
        nominal, overload = [], []
        for repeat in range(args.repeats):
            print(f'load, {params_file}, repetition {repeat + 1}', flush=True)
            nominal.append(_load_pair(load_bench, params_file, args.rate, args.load_duration,
                                      domain, args.load_sensors))
            domain = 1 + (domain + 2) % 56
            if args.overload > 0:
                overload.append(_load_pair(load_bench, params_file, args.overload * args.rate,
                                           args.overload_duration, domain))
                domain = 1 + (domain + 1) % 58
        robot = os.path.basename(params_file)
        held = [all(test(r['fk_node'], r['echo']) for _, test in LOAD_THRESHOLDS.values())
                for r in nominal]
        lines += _load_rows(f'{robot}, {args.rate:g} Hz', nominal, True)
        lines.append(f'| | all four thresholds | | | | | {sum(held)}/{len(held)} |')
        if overload:
            lines += _load_rows(f'{robot}, {args.overload * args.rate:g} Hz', overload, False)
        verdicts.append(f'- {robot}: the four thresholds hold together in {sum(held)} of '
                        f'{len(held)} repetitions.')
        if args.load_sensors:
            label = _sensor_label(args.load_sensors)
            held_sensors = [all(test(r[label], r['echo'], SENSOR_CPU_FACTOR) for _, test in
                                LOAD_THRESHOLDS.values()) for r in nominal]
            lines += _load_rows(f'{robot}, {args.rate:g} Hz, {label}', nominal, True, label,
                                SENSOR_CPU_FACTOR)
            lines.append(f'| | all four thresholds (CPU <= {SENSOR_CPU_FACTOR:g} x) | | | | | '
                         f'{sum(held_sensors)}/{len(held_sensors)} |')
            verdicts.append(f'- {robot}, {label} (its sensors at the JointState\'s rate, CPU '
                            f'<= {SENSOR_CPU_FACTOR:g} x echo): the four thresholds hold '
                            f'together in {sum(held_sensors)} of {len(held_sensors)} '
                            'repetitions.')
        if args.bad_stamps > 0 and args.overload > 0 and params_file == args.load_robots[0]:
            line, verdict, domain = _bad_stamps(load_bench, args, params_file, domain)
            lines.append(line)
            verdicts.append(verdict)
    return lines + [''] + verdicts


def _bad_stamps(load_bench, args, params_file, domain):
    """The bad-stamps runs of :func:`load_section` (fk_node alone, at the overload rate,
    stamps ``--bad-stamps`` s apart): its table row, its verdict line and the next domain
    id."""
    robot = os.path.basename(params_file)
    bad = []
    for repeat in range(args.repeats):
        print(f'load, {params_file}, stamps {args.bad_stamps:g} s apart, repetition '
              f'{repeat + 1}', flush=True)
        bad.append(load_bench.run_target(
            'fk_node', args.overload * args.rate, args.overload_duration, domain,
            params_file, stamp_step=args.bad_stamps))
        domain = 1 + (domain + 1) % 58
    met = [r['p99'] <= BAD_STAMPS_P99 and r['share'] >= BAD_STAMPS_SHARE for r in bad]
    line = (f'| {robot}, {args.overload * args.rate:g} Hz, stamps '
            f'{args.bad_stamps:g} s apart | share % / p50 ms / p99 ms | | '
            f'{spread([100 * r["share"] for r in bad], ".1f")} / '
            f'{spread([1e3 * r["p50"] for r in bad])} / '
            f'{spread([1e3 * r["p99"] for r in bad])} | | p99 <= '
            f'{BAD_STAMPS_P99 * 1e3:g} ms, share >= {BAD_STAMPS_SHARE * 100:g} % '
            f'| {sum(met)}/{len(met)} |')
    verdict = (f'- {robot}, stamps {args.bad_stamps:g} s apart at '
               f'{args.overload * args.rate:g} Hz: p99 <= '
               f'{BAD_STAMPS_P99 * 1e3:g} ms with at least '
               f'{BAD_STAMPS_SHARE * 100:g} % answered in {sum(met)} of '
               f'{len(met)} repetitions.')
    return line, verdict, domain


def _load_rows(title, runs, thresholds, target='fk_node', cpu_factor=2.5):
    """Table rows of the runs' ``target`` against the echo node; with ``thresholds``, each
    measure's test (CPU at most ``cpu_factor`` x the echo's)."""
    rows = []
    for key, (label, scale) in LOAD_MEASURES.items():
        echo = [r['echo'][key] * scale for r in runs]
        fk = [r[target][key] * scale for r in runs]
        if key == 'share':
            relative = spread(np.subtract(fk, echo), '+.2f') + ' points'
        elif key in ('rate', 'driver_cpu_per_message'):
            relative = ''
        else:
            relative = spread(np.divide(fk, echo)) + ' x'
        text, within = '', ''
        if thresholds and key in LOAD_THRESHOLDS:
            text, test = LOAD_THRESHOLDS[key]
            text = text.format(c=cpu_factor)
            within = f'{sum(test(r[target], r["echo"], cpu_factor) for r in runs)}/{len(runs)}'
        form = {'share': '.2f', 'rate': '.0f'}.get(key, '.3g')
        rows.append(f'| {title if key == "share" else ""} | {label} | {spread(echo, form)} '
                    f'| {spread(fk, form)} | {relative} | {text} | {within} |')
    return rows


def speed_robot(name):
    """(label, Robot, parameters) of a ``--speed-robots`` entry: a robot file, or
    ``random:SEED``, the fusion bench's random 4-cable robot of that seed (no file and no
    test holds it)."""
    if name.startswith(calibrate_bench.RANDOM_PREFIX):
        params = calibrate_bench.robot_parameters(name)
        return name, robot_from_parameters(params), params
    robot, params = load_robot_file(name)
    return os.path.basename(name), robot, params


def _speed_runs(label, robot, params, path, repeats):
    """Per repetition, per method: median warm solve and iterations, converged count and
    the largest errors against ``path``, both methods interleaved waypoint by waypoint."""
    runs = []
    for repeat in range(repeats):
        print(f'speed, {label}, repetition {repeat + 1}', flush=True)
        estimators = {method: make_estimator(method, robot, params)
                      for method in SPEED_METHODS}
        results = {method: [] for method in SPEED_METHODS}
        for i in range(len(path)):
            for method, estimator in estimators.items():
                results[method].append(estimator.solve(path.lengths[i], path.wrenches[i]))
        run = {}
        for method, solved in results.items():
            warm = solved[1:]                  # the first is the cold start
            run[method] = {
                'median': float(np.median([r.solve_time for r in warm])),
                'iterations': float(np.median([r.iterations for r in warm])),
                'converged': sum(bool(r.converged) for r in solved),
                'position': max(float(np.linalg.norm(r.pose[:3] - path.poses[i, :3]))
                                for i, r in enumerate(solved)),
                'tension': max(float(np.abs(r.tensions - path.tensions[i]).max())
                               for i, r in enumerate(solved)),
            }
        runs.append(run)
    return runs


def speed_section(args):
    """ufknn against lm, interleaved, on each of ``--speed-robots``: markdown lines of its
    section."""
    lines = [f'Each robot of `--speed-robots` along the reference spiral with '
             f'{args.speed_waypoints} waypoints (the paper\'s tensions), both methods in one '
             'process, interleaved waypoint by waypoint and warm-started; the first '
             '(cold) solve is left out of the median. Errors are the largest against the '
             'ground truth over the path and the repetitions. `random:SEED` is the fusion '
             'bench\'s random 4-cable robot of that seed, which no file and no test holds.',
             '', '| robot | method | converged | median iterations | median solve ms '
             '| / lm | max position error m | max tension error N |',
             '|---|---|---|---|---|---|---|---|']
    for name in args.speed_robots:
        label, robot, params = speed_robot(name)
        path = ground_truth_path(robot, spiral(waypoints=args.speed_waypoints),
                                 default_tensions(robot))
        runs = _speed_runs(label, robot, params, path, args.repeats)
        for method in SPEED_METHODS:
            rows = [run[method] for run in runs]
            ratio = spread([run[method]['median'] / run['lm']['median'] for run in runs])
            lines.append(
                f'| {label if method == SPEED_METHODS[0] else ""} | '
                f'{method}{" (baseline)" if method == "lm" else ""} | '
                f'{min(r["converged"] for r in rows)}/{len(path)} | '
                f'{spread([r["iterations"] for r in rows])} | '
                f'{spread([r["median"] * 1e3 for r in rows])} | {ratio} | '
                f'{max(r["position"] for r in rows):.3g} | '
                f'{max(r["tension"] for r in rows):.3g} |')
    return lines


def sag_section(args):
    """The catenary against its straight twin: markdown lines of its section."""
    robot, params = load_robot_file(args.sag_params)
    lines = [f'`{os.path.basename(args.sag_params)}` and its straight twin (the same robot '
             'with massless straight cables), each from its own ground truth along the '
             f'reference spiral with {args.sag_waypoints} waypoints, interleaved waypoint by '
             'waypoint (`cdpr_fk_ros/sag_bench.py`); median warm solve.', '',
             '| method | straight ms (baseline) | catenary ms | catenary / straight |',
             '|---|---|---|---|']
    for method in ('ufknn', 'lm'):
        runs = []
        for repeat in range(args.repeats):
            print(f'sag, {method}, repetition {repeat + 1}', flush=True)
            runs.append(compare(robot, params, method, args.sag_waypoints))
        lines.append(f'| {method} | {spread([r["straight"] * 1e3 for r in runs])} | '
                     f'{spread([r["catenary"] * 1e3 for r in runs])} | '
                     f'{spread([r["catenary"] / r["straight"] for r in runs])} |')
    return lines


def paper_section(args):
    """The paper's comparison (the report's summary rows): markdown lines of its section."""
    params_file = 'config/paper_robot.yaml'
    robot, params = load_robot_file(params_file)
    path = ground_truth_path(robot, spiral(waypoints=args.paper_waypoints),
                             default_tensions(robot))
    methods = ('lm', 'ufknn', 'ufknn_paper')
    runs = []
    for repeat in range(args.repeats):
        print(f'paper, repetition {repeat + 1}', flush=True)
        results = run_methods(robot, path, methods, params)
        errors = {method: waypoint_errors(robot, path, r) for method, r in results.items()}
        runs.append(summarize(errors, results))
    lines = [f'`python -m cdpr_fk_ros.report --params {params_file} --waypoints '
             f'{args.paper_waypoints}`\'s summary rows (`report.summarize`), the three methods '
             'from the same cold start, interleaved waypoint by waypoint. A row without a '
             'range was the same in every repetition.', '',
             '| | ' + ' | '.join(methods) + ' |', '|---|' + '---|' * len(methods)]
    for key in runs[0]:
        cells = []
        for method in methods:
            values = [run[key].get(method, '') for run in runs]
            try:
                cells.append(spread([float(v) for v in values]))
            except ValueError:
                cells.append(values[0] if len(set(values)) == 1 else ', '.join(values))
        lines.append(f'| {key} | ' + ' | '.join(cells) + ' |')
    key = 'median time per waypoint (ms)'
    lines.append('| median time / lm | ' + ' | '.join(
        spread([float(run[key][method]) / float(run[key]['lm']) for run in runs])
        for method in methods) + ' |')
    return lines


def fusion_section(args):
    """The sensor-fusion acceptance bench: markdown lines of its section."""
    print('fusion', flush=True)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        fusion_bench.main(['--robots', str(args.fusion_robots)])
    return [f'`python -m cdpr_fk_ros.fusion_bench --robots {args.fusion_robots}` '
            '(`cdpr_fk_ros/fusion_bench.py`, which says what it measures): per robot, the '
            'z-score RMS (estimate - truth) / sd of each pose component and tension and the '
            'median sd for each sensor set, the false alarms (p < 0.001) over its clean rows, '
            'and a 5 mm slip of one cable\'s encoder along a spiral: the rows until the alarm '
            'and the share of rows, from 50 rows after the slip on, whose `suspect` is that '
            'cable alone (and another measurement alone). Noise: lengths 0.2 mm, IMU 0.5 '
            'degrees per axis, load cells 0.5 N.',
            '', '```', *printed.getvalue().rstrip('\n').split('\n'), '```']


def calibrate_section(args):
    """The calibration's speed: markdown lines of its section."""
    counts = [int(count) for count in args.calibrate_rows.split(',')]
    print(f'calibrate, {counts} rows, {args.repeats} repetitions', flush=True)
    with tempfile.TemporaryDirectory(prefix='calibrate_speed_') as directory, \
            contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        result = calibrate_bench.speed_case(directory, 'paper_robot.yaml', counts,
                                            np.random.default_rng(7), repeats=args.repeats)
    lines = ['`python -m cdpr_fk_ros.calibrate` estimating the length offsets of '
             '`config/paper_robot.yaml` (offsets +-20 mm, IMU and load cells; lengths 0.1 '
             'mm, IMU 0.5 degrees, loads 0.5 N) from the first rows of one simulated log '
             f'(`calibrate_bench.speed_case`, seed 7: {calibrate_bench.SPEED_POSES} static '
             'poses repeated with fresh noise), each row count run '
             f'{args.repeats} times on the same rows. Time: the whole command, reading the '
             'log and the warm start (each row\'s FK with the file) included. The target '
             f'is {CALIBRATE_TARGET[1]:g} s for {CALIBRATE_TARGET[0]} rows.', '',
             '| rows | time, s | per row, ms | iterations | evaluations | max offset error, '
             'mm | exit |', '|---|---|---|---|---|---|---|']
    verdicts = []
    for count in counts:
        runs = [run for run in result['runs'] if run['rows'] == count]
        good = [run for run in runs if run['exit'] == 0]
        seconds = [run['seconds'] for run in runs]
        lines.append(
            f'| {count} | {spread(seconds)} | {spread(np.divide(seconds, count) * 1e3)} | '
            + (f'{spread([run["iterations"] for run in good], "g")} | '
               f'{spread([run["evaluations"] for run in good], "g")} | '
               f'{spread([run["max_abs_error_mm"] for run in good])} | ' if good else
               '| | | ') + f'{", ".join(str(run["exit"]) for run in runs)} |')
        if count == CALIBRATE_TARGET[0]:
            met = sum(run['exit'] == 0 and run['seconds'] <= CALIBRATE_TARGET[1]
                      for run in runs)
            verdicts.append(f'- {count} rows within {CALIBRATE_TARGET[1]:g} s in {met} of '
                            f'{len(runs)} runs.')
    return lines + [''] + verdicts + [f'- Log generation (sampling the poses, once): '
                                      f'{result["generation_seconds"]:.1f} s.']


#: The calibration's speed target: (rows, s) (the calibration issue's).
CALIBRATE_TARGET = (2000, 120.0)


#: The benchmarks in the file's order: name -> (title, function(args) -> markdown lines).
BENCHMARKS = {
    'load': ('Load: fk_node at 1 kHz beside the echo node', load_section),
    'speed': ('Speed: ufknn against lm', speed_section),
    'sag': ('Sag: the catenary against the straight model', sag_section),
    'paper': ("The paper's comparison: accuracy and time", paper_section),
    'fusion': ('Sensor fusion: calibration, false alarms and a slipping encoder',
               fusion_section),
    'calibrate': ('Calibration: its time by the log\'s rows', calibrate_section),
}


def _marker(name, end=False):
    return f'<!-- {"end " if end else ""}benchmark: {name} -->'


def existing_sections(text):
    """name -> the text of each section of an existing file, markers included."""
    found = {}
    for name in BENCHMARKS:
        match = re.search(re.escape(_marker(name)) + '.*?' + re.escape(_marker(name, True)),
                          text, re.S)
        if match:
            found[name] = match.group(0)
    return found


def assemble(sections):
    """The file's text from name -> section text (a missing one: not run yet)."""
    parts = [HEADER]
    for name, (title, _) in BENCHMARKS.items():
        parts.append(sections.get(name) or '\n'.join(
            [_marker(name), f'## {title}', '', 'Not run yet.', _marker(name, True)]))
    return '\n\n'.join(parts) + '\n'


def main(argv=None):
    """Command line; see the module docstring."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.benchmarks',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--only', nargs='+', choices=list(BENCHMARKS),
                        default=list(BENCHMARKS), help='benchmarks to run (default: all)')
    parser.add_argument('--repeats', type=int, default=3, help='repetitions of each')
    parser.add_argument('--out', default=DEFAULT_OUT, help='markdown file to (re)write')
    parser.add_argument('--note', default='', help='a line for each section written')
    group = parser.add_argument_group('load')
    group.add_argument('--load-robots', nargs='+',
                       default=['config/paper_robot.yaml', 'config/large_frame_catenary.yaml',
                                'config/paper_robot_pulleys.yaml',
                                'config/paper_robot_catenary_pulleys.yaml'],
                       help='robot files, one table block each')
    group.add_argument('--rate', type=float, default=1000.0, help='nominal rate, Hz')
    group.add_argument('--load-duration', type=float, default=20.0, help='s per target')
    group.add_argument('--overload', type=float, default=3.0,
                       help='rate factor of the overload runs (0: none)')
    group.add_argument('--overload-duration', type=float, default=10.0, help='s per target')
    group.add_argument('--load-sensors', nargs='+', choices=('imu', 'loads'), default=[],
                       help='also run fk_node fed these optional sensors with every '
                            'JointState, against the thresholds with CPU at most '
                            f'{SENSOR_CPU_FACTOR:g} x the echo node\'s')
    group.add_argument('--bad-stamps', type=float, default=1e-6, metavar='STEP',
                       help='also feed fk_node at the overload rate with stamps STEP s apart '
                            '(a driver stamping with a counter), on the first robot; 0: not')
    group = parser.add_argument_group('speed, sag and paper')
    group.add_argument('--speed-waypoints', type=int, default=1000)
    group.add_argument('--speed-robots', nargs='+', default=list(SPEED_ROBOTS),
                       help='robot files or random:SEED, one block of the speed table each')
    group.add_argument('--sag-waypoints', type=int, default=1000)
    group.add_argument('--paper-waypoints', type=int, default=50)
    group.add_argument('--sag-params', default='config/paper_robot_catenary.yaml',
                       help='a catenary robot file')
    group = parser.add_argument_group('calibrate')
    group.add_argument('--calibrate-rows', default='500,1000,2000',
                       help='row counts of the calibration runs (comma list)')
    group = parser.add_argument_group('fusion')
    group.add_argument('--fusion-robots', type=int, default=3,
                       help='robots of the sensor-fusion bench')
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error('--repeats must be at least 1')
    out = pathlib.Path(args.out)
    sections = existing_sections(out.read_text(encoding='utf-8')) if out.exists() else {}
    for name in args.only:
        title, function = BENCHMARKS[name]
        head = provenance(argv, args.note, out)
        body = function(args)
        sections[name] = '\n'.join([_marker(name), f'## {title}', '', *head, '', *body,
                                    _marker(name, True)])
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(assemble(sections), encoding='utf-8')    # each as soon as it is done
        print(f'{name}: written to {out}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
