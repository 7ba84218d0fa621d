"""Speed of the catenary model against the straight one, in one run (a benchmark, not a test).

    python -m cdpr_fk_ros.sag_bench --params config/paper_robot_catenary.yaml
        [--waypoints 1000] [--repeat 3] [--methods ufknn lm]

The robot file must describe a catenary robot; its straight twin is the same robot with
massless elastic cables. Both follow the same dense spiral (the paper's, with the paper's
tensions for 4 cables), each from its own ground truth, interleaved waypoint by waypoint so
that machine noise hits them alike. Printed per method and repetition: the median warm
solve time of each model and their ratio.
"""

import argparse
import sys

import numpy as np

from .methods import make_estimator
from .path import default_tensions, ground_truth_path, spiral
from .robot import RobotDescriptionError, load_robot_file


def compare(robot, params, method, waypoints):
    """Median warm solve times (s) of the straight twin and the catenary robot."""
    twins = {'straight': robot.straight(), 'catenary': robot}
    poses = spiral(waypoints=waypoints)
    paths = {k: ground_truth_path(r, poses, default_tensions(r)) for k, r in twins.items()}
    estimators = {k: make_estimator(method, r, params) for k, r in twins.items()}
    times = {k: [] for k in twins}
    for i in range(waypoints):
        for key, estimator in estimators.items():
            result = estimator.solve(paths[key].lengths[i], paths[key].wrenches[i])
            if not result.converged:
                raise RuntimeError(f'{method} on the {key} model, waypoint {i + 1}: '
                                   f'{result.message}')
            times[key].append(result.solve_time)
    return {key: float(np.median(values[1:])) for key, values in times.items()}


def main(argv=None):
    """Command line; see the module docstring."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.sag_bench',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='catenary robot parameters YAML')
    parser.add_argument('--waypoints', type=int, default=1000)
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--methods', nargs='+', choices=('ufknn', 'lm'), default=['ufknn'])
    args = parser.parse_args(argv)
    try:
        robot, params = load_robot_file(args.params)
    except RobotDescriptionError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    if robot.cable_model != 'catenary':
        print(f'error: {args.params} is not a catenary robot (robot.cable_model)',
              file=sys.stderr)
        return 2
    print(f'{"method":>8} {"run":>4} {"straight ms":>12} {"catenary ms":>12} {"ratio":>6}')
    for method in args.methods:
        for run in range(1, args.repeat + 1):
            medians = compare(robot, params, method, args.waypoints)
            print(f'{method:>8} {run:>4} {medians["straight"] * 1e3:12.4f} '
                  f'{medians["catenary"] * 1e3:12.4f} '
                  f'{medians["catenary"] / medians["straight"]:6.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
