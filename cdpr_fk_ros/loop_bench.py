"""Loop bench: a spiral played again and again, warm-started throughout (no drift check).

    python -m cdpr_fk_ros.loop_bench --params ROBOT.yaml [--method ufknn] [--passes 40]
        [spiral options]

Each pass plays the spiral from its first waypoint, so every pass but the first begins
with the jump back from the last waypoint to the first, as a robot looping its path does.
Prints per pass the median and largest iterations and the median solve time, then the
median iterations and solve time of the last 5 passes over those of passes 2-5 (above 1:
the estimator drifts), the rows within 1e-6 m, 1e-6 rad and 1e-4 N of the truth, and for
ufknn the network's health (:meth:`cdpr_fk_ros.ufknn.UFKNNEstimator.health`).
Exit status: 0 when every row is exact, 1 otherwise, 2 for a bad robot description.
"""

import argparse
import sys

import numpy as np

from .methods import METHODS, make_estimator
from .path import add_spiral_arguments, path_from_arguments
from .robot import load_robot_file, RobotDescriptionError


def run_loops(estimator, path, passes):
    """Play ``path`` ``passes`` times; iterations, solve times (s) and exactness per row.

    Returns
    -------
    iterations, times : ndarray, shape (passes, len(path))
    exact : ndarray of bool, shape (passes, len(path))
    """
    shape = (passes, len(path))
    iterations, times = np.zeros(shape, dtype=int), np.zeros(shape)
    exact = np.zeros(shape, dtype=bool)
    truth = np.hstack([path.poses, path.tensions])
    for n in range(passes):
        for k in range(len(path)):
            result = estimator.solve(path.lengths[k], path.wrenches[k])
            error = np.abs(result.y - truth[k])
            iterations[n, k], times[n, k] = result.iterations, result.solve_time
            exact[n, k] = result.converged and error[:3].max() <= 1e-6 and \
                error[3:6].max() <= 1e-6 and error[6:].max() <= 1e-4
    return iterations, times, exact


def main(argv=None):
    """Command line; see the module docstring."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.loop_bench',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file')
    parser.add_argument('--method', choices=METHODS, default='ufknn')
    parser.add_argument('--passes', type=int, default=40, help='passes of the spiral (>= 6)')
    add_spiral_arguments(parser)
    args = parser.parse_args(argv)
    if args.passes < 6:
        parser.error(f'--passes must be >= 6, got {args.passes}')
    try:
        robot, params = load_robot_file(args.params)
        estimator = make_estimator(args.method, robot, params)
        path = path_from_arguments(robot, args)
    except (RobotDescriptionError, ValueError) as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    iterations, times, exact = run_loops(estimator, path, args.passes)
    print('pass  iterations median / max  solve median (ms)  exact rows')
    for n in range(args.passes):
        print(f'{n + 1:4d}  {np.median(iterations[n]):10.1f} / {iterations[n].max():3d}'
              f'  {np.median(times[n]) * 1e3:17.3f}  {exact[n].sum():4d}/{len(path)}')
    early, late = slice(1, 5), slice(-5, None)
    for name, values, scale, unit in (('iterations', iterations, 1.0, ''),
                                      ('solve time', times, 1e3, ' ms')):
        a, b = np.median(values[early]) * scale, np.median(values[late]) * scale
        print(f'{name}: passes 2-5 median {a:.3g}{unit}, last 5 median {b:.3g}{unit}, '
              f'ratio {b / a:.3f}')
    print(f'rows within 1e-6 m, 1e-6 rad and 1e-4 N of the truth: {exact.sum()}/{exact.size}')
    if hasattr(estimator, 'health'):
        print('network health: ' + ', '.join(
            f'{key} {value:.3g}' if isinstance(value, float) else f'{key} {value}'
            for key, value in estimator.health().items()))
    return 0 if exact.all() else 1


if __name__ == '__main__':
    sys.exit(main())
