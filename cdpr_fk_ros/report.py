"""The paper's comparison (Sect. 7-8, Figs. 4-6), reproduced on a ground-truth path.

    python -m cdpr_fk_ros.report --params config/paper_robot.yaml --out DIR
        [--methods lm ufknn ufknn_paper] [--init-from-truth] [spiral options]

All methods start from the same first waypoint and are run side by side, waypoint by
waypoint (interleaved, so that machine noise hits them alike). DIR receives Fig. 4-6 style
PNG plots, the Cartesian error plot, ``per_waypoint.csv`` and ``summary.md``.

With ``--weights-in WEIGHTS.npz`` (from :mod:`cdpr_fk_ros.train`) the report adds "the
learned map": the network's own prediction, before any update, against reusing the
previous solution, along the path and over random stable equilibria of the workspace, and
cold solves with and without the weights (``learned_map.png``).

For a sagging robot (``robot.cable_model: catenary``) the report adds "what ignoring sag
costs": the straight-cable model (the same robot with massless cables, LM) solves the
sagging robot's measurements, and its errors against the catenary truth are tabulated
and plotted (``sag_cost.png``). ``ufknn_paper`` solves straight cables only and is left
out of the default methods there.
"""


import argparse
import csv
import os
import platform
import sys
import time

import numpy as np

from .bench import run_path
from .csvio import PathRow
from .methods import METHODS, make_estimator
from .path import (add_spiral_arguments, gravity_path, path_from_arguments,
                   sample_gravity_path)
from .residual import make_residual
from .robot import noise_from_parameters, RobotDescriptionError, load_robot_file

PAPER_FIGURES = {
    'max cable length error (mm)': {'lm': '0.6', 'ufknn': '0.6'},
    'mean tension error (N)': {'lm': '0.020', 'ufknn': '0.025'},
    'max tension error (N)': {'lm': '0.035', 'ufknn': '0.04'},
    'mean Cartesian error (mm)': {'lm': '0.5', 'ufknn': '0.6'},
    'mean wrench residual': {'lm': '~1e-5', 'ufknn': '~1e-5'},
    'initial tuning (s)': {'lm': '4', 'ufknn': '90'},
    'median time per waypoint (ms)': {'lm': '~3500', 'ufknn': '< lm'},
}


def machine_description():
    """One line about the machine the report ran on."""
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as stream:
            for line in stream:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return (f'{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, '
            f'numpy {np.__version__}')


def run_methods(robot, path, methods, params=None, init_from_truth=False, covariance=None):
    """Run each method over the path, interleaved per waypoint.

    With ``covariance`` (the measurement's, (m + 6, m + 6)) each solved waypoint carries
    the covariance of its solution.

    Returns
    -------
    dict
        method -> list of BenchResult (:mod:`cdpr_fk_ros.bench`), one per waypoint.
    """
    estimators = {method: make_estimator(method, robot, params) for method in methods}
    rows = [PathRow(path.lengths[i], path.wrenches[i],
                    np.concatenate([path.poses[i], path.tensions[i]]),
                    exit_truth=path.exit_tensions[i])
            for i in range(len(path))]
    results = {method: [] for method in methods}
    for i, row in enumerate(rows):
        for method, estimator in estimators.items():
            results[method] += run_path(estimator, [row], init_from_truth and i == 0,
                                        covariance=covariance)
    return results


def waypoint_errors(robot, path, results):
    """Per-waypoint errors of one method against the ground truth.

    Returns
    -------
    dict of ndarray
        length (n, m) m, tension (n, m) N, exit_tension (n, m) N, cartesian (n,) m,
        orientation (n,) rad, wrench (n,) ||w(s, t) - w_e|| / (m_E g) (moments / r),
        time (n,) s, iterations (n,), converged (n,). Lengths and wrench come from the
        robot's cable model at the solution (its inverse kinematics).
    """
    n, m = len(path), robot.m
    model = make_residual(robot)
    out = {key: np.full((n, m), np.nan) for key in ('length', 'tension', 'exit_tension')}
    out.update({key: np.full(n, np.nan) for key in
                ('cartesian', 'orientation', 'wrench', 'time', 'iterations', 'converged')})
    for i, result in enumerate(results):
        out['time'][i] = result.solve_time
        out['iterations'][i] = result.iterations
        out['converged'][i] = float(result.converged)
        if not np.all(np.isfinite(result.y)):
            continue
        try:
            lengths, wrench, _ = model.inverse_kinematics(result.pose, result.tensions)
        except ValueError:                      # no catenary with those tensions
            lengths, wrench = np.full(m, np.nan), np.full(6, np.nan)
        out['length'][i] = lengths - path.lengths[i]
        out['tension'][i] = result.tensions - path.tensions[i]
        out['exit_tension'][i] = result.exit_tensions - path.exit_tensions[i]
        out['cartesian'][i] = np.linalg.norm(result.pose[:3] - path.poses[i, :3])
        out['orientation'][i] = np.abs(result.pose[3:] - path.poses[i, 3:]).max()
        residual = wrench - path.wrenches[i]
        residual[3:] /= robot.characteristic_length
        out['wrench'][i] = np.linalg.norm(residual) / robot.weight
    return out


def _plot(errors, key, ylabel, title, filename, per_cable=False, log=False):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    first = next(iter(errors.values()))[key]
    panels = first.shape[1] if per_cable else 1
    fig, axes = plt.subplots(1, panels, figsize=(4.2 * panels, 3.6), squeeze=False)
    for p, ax in enumerate(axes[0]):
        for method, err in errors.items():
            values = err[key][:, p] if per_cable else err[key]
            waypoints = np.arange(1, len(values) + 1)
            ax.plot(waypoints, np.abs(values) if log else values, marker='.', label=method)
        ax.set_xlabel('waypoint')
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale('log')
        ax.set_title(f'{title}, cable {p + 1}' if per_cable else title)
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(filename, dpi=110)
    plt.close(fig)


def summarize(errors, results):
    """Summary rows: metric -> {method: formatted value}."""
    rows = {}
    for method, err in errors.items():
        first = results[method][0]
        later = err['time'][1:] if len(err['time']) > 1 else err['time']
        values = {
            'converged waypoints': f'{int(np.nansum(err["converged"]))}/{len(err["time"])}',
            'max cable length error (mm)': f'{np.nanmax(np.abs(err["length"])) * 1e3:.3g}',
            'mean tension error (N)': f'{np.nanmean(np.abs(err["tension"])):.3g}',
            'max tension error (N)': f'{np.nanmax(np.abs(err["tension"])):.3g}',
            'max exit-end tension error (N)': f'{np.nanmax(np.abs(err["exit_tension"])):.3g}',
            'mean Cartesian error (mm)': f'{np.nanmean(err["cartesian"]) * 1e3:.3g}',
            'max orientation error (rad)': f'{np.nanmax(err["orientation"]):.3g}',
            'mean wrench residual': f'{np.nanmean(err["wrench"]):.3g}',
            'initial tuning (s)': f'{first.solve_time:.3g}',
            'median time per waypoint (ms)': f'{np.median(later) * 1e3:.3g}',
            'total time (s)': f'{np.sum(err["time"]):.3g}',
            'median iterations': f'{np.median(err["iterations"][1:]):.3g}',
        }
        for key, value in values.items():
            rows.setdefault(key, {})[method] = value
    return rows


def write_report(out_dir, robot, path, results, note='', learned=None):
    """Write plots, per_waypoint.csv and summary.md; return the summary rows."""
    os.makedirs(out_dir, exist_ok=True)
    errors = {method: waypoint_errors(robot, path, r) for method, r in results.items()}
    _plot(errors, 'time', 'solve time (s)', 'Computation time per waypoint (Fig. 4)',
          os.path.join(out_dir, 'fig4_time.png'), log=True)
    _plot({k: {'length': v['length'] * 1e3} for k, v in errors.items()}, 'length',
          'cable length error (mm)', 'Cable length error (Fig. 5)',
          os.path.join(out_dir, 'fig5_length_error.png'), per_cable=True)
    # Log scale: UFKNN's 1e-8 N and LM's 0.1 N are both readable.
    _plot(errors, 'tension', '|tension error| (N)', 'Tension error (Fig. 6)',
          os.path.join(out_dir, 'fig6_tension_error.png'), per_cable=True, log=True)
    _plot({k: {'cartesian': v['cartesian'] * 1e3} for k, v in errors.items()}, 'cartesian',
          'Cartesian error (mm)', 'Cartesian pose error',
          os.path.join(out_dir, 'cartesian_error.png'), log=True)
    _write_per_waypoint(os.path.join(out_dir, 'per_waypoint.csv'), robot.m, path, errors)
    rows = summarize(errors, results)
    _add_prediction_rows(rows, path, results)
    methods = list(results)
    lines = ['# UFKNN vs Levenberg-Marquardt on the reference path', '',
             f'Machine: {machine_description()}. {len(path)} waypoints. {note}', '',
             '| metric | ' + ' | '.join(methods) + ' | paper (LM / UFKNN) |',
             '|---|' + '---|' * len(methods) + '---|']
    for key, values in rows.items():
        paper = PAPER_FIGURES.get(key)
        paper_text = f'{paper["lm"]} / {paper["ufknn"]}' if paper else ''
        lines.append(f'| {key} | ' + ' | '.join(values.get(k, '') for k in methods) +
                     f' | {paper_text} |')
    lines += ['', 'Paper figures: MATLAB on an i7-7500U (lsqnonlin about 3.5 s per waypoint, '
              'UFKNN initial tuning about 1.5 min).']
    if robot.cable_model == 'catenary':
        lines += ['', *sag_cost(out_dir, robot, path)]
    # The bench's records carry covariances (cdpr_fk_ros.bench.BenchResult); solve results
    # alone (the comparison node's) have none.
    if all(getattr(r, 'covariance', None) is not None
           for r in next(iter(results.values())) if r.converged):
        lines += ['', *calibration(out_dir, robot, path, results)]
    if learned:
        lines += ['', *learned_map(out_dir, robot, path, **learned)]
    with open(os.path.join(out_dir, 'summary.md'), 'w', encoding='utf-8') as stream:
        stream.write('\n'.join(lines) + '\n')
    return rows


def _write_per_waypoint(filename, m, path, errors):
    """Write ``per_waypoint.csv``: one row per waypoint and method, from
    :func:`waypoint_errors`'s ``errors`` ({method: errors}) on an m-cable robot."""
    with open(filename, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        header = ['waypoint', 'method', 'solve_time_s', 'iterations', 'converged',
                  'cartesian_error_m', 'orientation_error_rad', 'wrench_residual'] + \
            [f'length_error_{i + 1}_m' for i in range(m)] + \
            [f'tension_error_{i + 1}_N' for i in range(m)]
        writer.writerow(header)
        for method, err in errors.items():
            for i in range(len(path)):
                writer.writerow([i + 1, method, err['time'][i], int(err['iterations'][i]),
                                 int(err['converged'][i]), err['cartesian'][i],
                                 err['orientation'][i], err['wrench'][i],
                                 *err['length'][i], *err['tension'][i]])


def _add_prediction_rows(rows, path, results):
    """Add to the summary ``rows`` (in place), for each method with a network, its
    prediction error and that of reusing the previous solution, medians in mm."""
    for method, method_results in results.items():
        # Does the network learn the map along the path? Its own output for waypoint k,
        # before any update there, against simply reusing the solution of waypoint k - 1.
        predicted = [np.linalg.norm(r.prediction[:3] - path.poses[k, :3])
                     for k, r in enumerate(method_results)
                     if k > 0 and r.prediction is not None]
        if predicted:
            reuse = [np.linalg.norm(path.poses[k - 1, :3] - path.poses[k, :3])
                     for k in range(1, len(path))]
            rows.setdefault('network prediction error, median (mm)', {})[method] = \
                f'{np.median(predicted) * 1e3:.3g}'
            rows.setdefault('previous-solution error, median (mm)', {})[method] = \
                f'{np.median(reuse) * 1e3:.3g}'


def sag_cost(out_dir, robot, path):
    """What ignoring sag costs: the straight model on a sagging robot's measurements.

    Writes ``sag_cost.png``; returns the markdown lines of its section.
    """
    estimator = make_estimator('lm', robot.straight())
    results = [estimator.solve(path.lengths[i], path.wrenches[i]) for i in range(len(path))]
    solved = np.array([r.converged for r in results])
    poses = np.array([r.pose for r in results])
    tensions = np.array([r.tensions for r in results])
    position = np.linalg.norm(poses[:, :3] - path.poses[:, :3], axis=1)
    orientation = np.abs(poses[:, 3:] - path.poses[:, 3:]).max(axis=1)
    tension = np.abs(tensions - path.tensions).max(axis=1)
    exit_tension = np.abs(tensions - path.exit_tensions).max(axis=1)
    relative = (np.abs(tensions - path.tensions) / path.tensions).max(axis=1)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12.6, 3.6))
    waypoints = np.arange(1, len(path) + 1)
    for ax, values, label in ((axes[0], position * 1e3, 'position error (mm)'),
                              (axes[1], orientation * 1e3, 'orientation error (mrad)'),
                              (axes[2], tension, 'tension error at the platform (N)')):
        ax.plot(waypoints, values, marker='.')
        ax.set_xlabel('waypoint')
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    fig.suptitle('What ignoring sag costs: straight cables on a sagging robot')
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, 'sag_cost.png'), dpi=110)
    plt.close(fig)

    def worst(values):
        return np.nanmax(np.where(solved, values, np.nan)) if solved.any() else np.nan

    return ['## What ignoring sag costs', '',
            f'The straight elastic model (massless cables, LM) on the measurements of this '
            f'robot, whose cables weigh {np.asarray(robot.cable_mass_per_length).tolist()} '
            f'kg/m; errors against '
            f'the catenary ground truth ({int(solved.sum())}/{len(path)} waypoints solved).',
            '', '| error | max | median |', '|---|---|---|',
            f'| position (mm) | {worst(position) * 1e3:.3g} | '
            f'{np.nanmedian(position[solved]) * 1e3:.3g} |',
            f'| orientation (mrad) | {worst(orientation) * 1e3:.3g} | '
            f'{np.nanmedian(orientation[solved]) * 1e3:.3g} |',
            f'| tension at the platform (N) | {worst(tension):.3g} | '
            f'{np.nanmedian(tension[solved]):.3g} |',
            f'| tension at the platform (%) | {worst(relative) * 100:.3g} | '
            f'{np.nanmedian(relative[solved]) * 100:.3g} |',
            f'| tension at the exit point (N) | {worst(exit_tension):.3g} | '
            f'{np.nanmedian(exit_tension[solved]):.3g} |', '',
            'Figure: `sag_cost.png`.']


def learned_map(out_dir, robot, path, weights_file, params=None, samples=200, rng_seed=1):
    """With and without learned weights: prediction error and cold solves.

    The network's prediction for a measurement (its output before any update for it) is
    compared with what an estimator without a learned map starts from, the previous
    solution: the previous waypoint along the path, the previous sample over ``samples``
    random stable equilibria of the workspace (:func:`sample_gravity_path`, the trainer's
    default workspace). The path is ``path`` under gravity alone (:func:`gravity_path`:
    its x, y, z and yaw, the statics fixing the rest), the measurements the trainer's
    workspace holds; ``path`` itself carries a wrench other than gravity's. Every
    measurement is then solved cold with and without the weights, interleaved. Writes
    ``learned_map.png``; returns the markdown lines.
    """
    if robot.cable_model != 'elastic':
        return ['## The learned map', '', 'Not measured: the workspace sampler and the '
                f'path under gravity are for straight cables, not robot.cable_model '
                f'{robot.cable_model}.']
    learned = make_estimator('ufknn', robot, params)
    learned.load(weights_file)
    plain = make_estimator('ufknn', robot, params)
    workspace = sample_gravity_path(robot, samples, rng=np.random.default_rng(rng_seed))
    lines = ['## The learned map', '',
             f'Weights `{os.path.basename(weights_file)}` (workspace '
             f'{learned.learned_workspace or "not recorded"}). Prediction: the network\'s '
             'own output for a measurement, before any update for it. Without weights an '
             'estimator starts from the previous solution. The reference path is taken '
             'under gravity alone, as the trainer\'s workspace (its x, y, z and yaw; the '
             'statics fix roll, pitch and the tensions). Cold: the warm start forgotten '
             'before every measurement; converged means within 1e-6 m of the truth.', '',
             '| measurements | prediction error, median / p95 (mm) | previous solution, '
             'median / p95 (mm) | cold solves converged, with / without | cold solve '
             'median with / without (ms) |', '|---|---|---|---|---|']
    errors = {}
    for name, sampled in (('reference path under gravity', gravity_path(robot, path.poses)),
                          ('random workspace', workspace)):
        line, error = _learned_row(name, sampled, learned, plain)
        errors[name] = (sampled, error)
        lines.append(line)
    _learned_figure(os.path.join(out_dir, 'learned_map.png'), robot, errors)
    return lines + ['', 'Figure: `learned_map.png`.']


def _learned_row(name, sampled, learned, plain):
    """One row of :func:`learned_map`'s table: the ``learned`` estimator's prediction error
    over the measurements ``sampled`` (a GroundTruthPath) against reusing the previous
    solution, and both estimators' cold solves, interleaved. Returns the markdown line and
    the prediction errors (m, ndarray)."""
    x = np.hstack([sampled.lengths, sampled.wrenches])
    predicted = np.array([learned.learned.forward(learned.learned.normalize(row))[1][:3]
                          for row in x])
    error = np.linalg.norm(predicted - sampled.poses[:, :3], axis=1)
    reuse = np.linalg.norm(sampled.poses[:-1, :3] - sampled.poses[1:, :3], axis=1)
    times = {'with': [], 'without': []}
    right = {'with': 0, 'without': 0}
    for k in range(len(sampled)):
        for key, estimator in (('with', learned), ('without', plain)):
            estimator.reset()
            start = time.perf_counter()
            result = estimator.solve(sampled.lengths[k], sampled.wrenches[k])
            times[key].append(time.perf_counter() - start)
            right[key] += bool(result.converged and np.linalg.norm(
                result.pose[:3] - sampled.poses[k, :3]) <= 1e-6)
    n = len(sampled)
    line = (f'| {name} ({n}) | {np.median(error) * 1e3:.3g} / '
            f'{np.percentile(error, 95) * 1e3:.3g} | {np.median(reuse) * 1e3:.3g} / '
            f'{np.percentile(reuse, 95) * 1e3:.3g} | {right["with"]}/{n} / '
            f'{right["without"]}/{n} | {np.median(times["with"]) * 1e3:.3g} / '
            f'{np.median(times["without"]) * 1e3:.3g} |')
    return line, error


def _learned_figure(filename, robot, errors):
    """Draw :func:`learned_map`'s figure to ``filename``: the prediction error over the
    workspace and along the path (``errors``: {row name: (sampled, error)})."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.colors import LogNorm
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4.2))
    sampled, error = errors['random workspace']
    dots = axes[0].scatter(sampled.poses[:, 0], sampled.poses[:, 1], c=error * 1e3,
                           norm=LogNorm(), cmap='viridis', s=18)
    axes[0].plot(robot.exit_points[:, 0], robot.exit_points[:, 1], 'k^', label='exit points')
    fig.colorbar(dots, ax=axes[0], label='prediction error (mm)')
    axes[0].set_xlabel('x (m)')
    axes[0].set_ylabel('y (m)')
    axes[0].set_title('Network prediction error over the workspace')
    axes[0].legend(fontsize=7)
    sampled, error = errors['reference path under gravity']
    waypoints = np.arange(1, len(sampled) + 1)
    axes[1].semilogy(waypoints, error * 1e3, '.', label='network prediction')
    axes[1].semilogy(waypoints[1:], np.linalg.norm(
        sampled.poses[:-1, :3] - sampled.poses[1:, :3], axis=1) * 1e3, '.',
        label='previous solution')
    axes[1].set_xlabel('waypoint')
    axes[1].set_ylabel('position error (mm)')
    axes[1].set_title('Along the reference path, under gravity')
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(filename, dpi=110)
    plt.close(fig)


def calibration(out_dir, robot, path, results):
    """The estimate's error against its declared uncertainty: ``uncertainty.png`` (error
    with a +/- 3 sd band along the path) and the markdown lines of a calibration table."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    names = ['x (mm)', 'y (mm)', 'z (mm)', 'roll (mrad)', 'pitch (mrad)', 'yaw (mrad)'] + [
        f't_{i + 1} (N)' for i in range(robot.m)]
    units = np.array([1e3] * 6 + [1.0] * robot.m)
    truth = np.hstack([path.poses, path.tensions])
    lines = ['## Uncertainty: calibration', '',
             'z = (estimate - truth) / sd per value, sd from the declared noise (robot '
             'file `noise.*`): its RMS is about 1, and |z| > 3 rare, when the declared noise '
             'is the drawn one. Figure: `uncertainty.png`.', '',
             '| method | ' + ' | '.join(name.split()[0] for name in names) +
             ' | share within 3 sd |',
             '|---|' + '---|' * (len(names) + 1)]
    shown = (0, 2, 5, 6)
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 3.6), squeeze=False)
    for method, method_results in results.items():
        solved = [k for k, r in enumerate(method_results) if r.converged]
        estimate = np.array([method_results[k].y for k in solved])
        sd = np.array([np.sqrt(np.diag(method_results[k].covariance)) for k in solved])
        error = estimate - truth[solved]
        # A value exact and claimed exact (a slack cable far from taut) has z = 0; a wrong
        # one claimed exact, z = inf.
        with np.errstate(divide='ignore', invalid='ignore'):
            z = np.where(error == 0.0, 0.0, error / sd)
        rms = np.sqrt(np.mean(z ** 2, axis=0))
        lines.append(f'| {method} | ' + ' | '.join(f'{v:.3f}' for v in rms) +
                     f' | {np.mean(np.abs(z) <= 3):.4f} |')
        for ax, j in zip(axes[0], shown):
            waypoints = np.array(solved) + 1
            ax.plot(waypoints, error[:, j] * units[j], '.', label=f'{method}: error')
            ax.fill_between(waypoints, -3 * sd[:, j] * units[j], 3 * sd[:, j] * units[j],
                            alpha=0.2, label=f'{method}: +/- 3 sd')
            ax.set_title(f'{names[j]}: estimate - truth')
            ax.set_xlabel('waypoint')
            ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, 'uncertainty.png'), dpi=110)
    plt.close(fig)
    return lines


def format_table(rows):
    """Plain-text table of summary rows."""
    methods = list(next(iter(rows.values())))
    width = max(len(k) for k in rows)
    out = [f'{"":{width}}  ' + '  '.join(f'{m:>12}' for m in methods)]
    for key, values in rows.items():
        out.append(f'{key:{width}}  ' + '  '.join(f'{values.get(m, ""):>12}' for m in methods))
    return '\n'.join(out)


def main(argv=None):
    """Command line; see the module docstring."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.report',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file')
    parser.add_argument('--out', required=True, help='output directory')
    parser.add_argument('--methods', nargs='+', choices=METHODS,
                        help='default: all (less ufknn_paper for a catenary robot)')
    parser.add_argument('--init-from-truth', action='store_true',
                        help='seed the first waypoint from the ground truth, as the paper')
    parser.add_argument('--weights-in', help='learned weights (.npz, from '
                        'cdpr_fk_ros.train): adds the section "the learned map"')
    parser.add_argument('--learned-samples', type=int, default=200,
                        help='random workspace equilibria of that section')
    add_spiral_arguments(parser)
    args = parser.parse_args(argv)
    try:
        robot, params = load_robot_file(args.params)
        path = path_from_arguments(robot, args)
        methods = args.methods or [m for m in METHODS if robot.cable_model == 'elastic'
                                   or m != 'ufknn_paper']
        for method in methods:
            make_estimator(method, robot, params)       # refuses what cannot run, at once
        if args.weights_in:
            make_estimator('ufknn', robot, params).load(args.weights_in)   # a mismatch, now
    except (RobotDescriptionError, ValueError, OSError) as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    covariance = noise_from_parameters(params, robot).covariance()
    results = run_methods(robot, path, methods, params, args.init_from_truth, covariance)
    note = 'Start: ' + ('ground truth of waypoint 1.' if args.init_from_truth
                        else 'cold (each estimator\'s own initial guess).')
    learned = args.weights_in and {'weights_file': args.weights_in, 'params': params,
                                   'samples': args.learned_samples}
    rows = write_report(args.out, robot, path, results, note, learned)
    print(format_table(rows))
    print(f'report written to {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
