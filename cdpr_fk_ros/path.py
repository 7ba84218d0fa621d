"""Reference paths with ground truth (the paper's Sect. 7), and the path generator CLI.

As in the paper, a path is a sequence of poses with a fixed tension vector t; the external
wrench at each pose is the one those tensions balance, w_e = W(s) t, and the actuated
lengths follow from the inverse kinematics xi(s, t).

    python -m cdpr_fk_ros.path --params ROBOT.yaml --out PATH.csv [spiral options]
"""

import argparse
from dataclasses import dataclass
import sys

import numpy as np

from .csvio import write_path_csv
from .kinematics import actuated_lengths, balanced_wrench
from .robot import RobotDescriptionError, load_robot_file

#: The paper's spiral (Sect. 7): vertical, in the middle of the frame, 50 waypoints.
PAPER_SPIRAL = {
    'center': (0.0, 0.0),
    'radius': 0.5,
    'z_start': 0.8,
    'z_end': 1.8,
    'turns': 2.0,
    'waypoints': 50,
    'orientation': (0.0, 0.0, 0.0),
}
#: The paper's fixed tension vector (Table 1), N.
PAPER_TENSIONS = (15.0, 18.0, 25.0, 20.0)


@dataclass
class GroundTruthPath:
    """Waypoints with their ground truth.

    Attributes
    ----------
    poses : ndarray, shape (n, 6)
        [x, y, z, roll, pitch, yaw], m and rad.
    tensions : ndarray, shape (n, m)
        N.
    lengths : ndarray, shape (n, m)
        Actuated (undeformed) cable lengths, m.
    wrenches : ndarray, shape (n, 6)
        External wrench [f; tau] on the platform at P, base frame, N and N m.
    """

    poses: np.ndarray
    tensions: np.ndarray
    lengths: np.ndarray
    wrenches: np.ndarray

    def __len__(self):
        return len(self.poses)


def spiral(center=PAPER_SPIRAL['center'], radius=PAPER_SPIRAL['radius'],
           z_start=PAPER_SPIRAL['z_start'], z_end=PAPER_SPIRAL['z_end'],
           turns=PAPER_SPIRAL['turns'], waypoints=PAPER_SPIRAL['waypoints'],
           orientation=PAPER_SPIRAL['orientation']):
    """Poses along a vertical spiral at constant orientation.

    Parameters
    ----------
    center : (float, float)
        Axis of the spiral, x and y in the base frame, m.
    radius : float
        m, >= 0.
    z_start, z_end : float
        Heights of the first and last waypoint, m.
    turns : float
        Number of turns from first to last waypoint.
    waypoints : int
        Number of poses, >= 1.
    orientation : (float, float, float)
        roll, pitch, yaw, rad.

    Returns
    -------
    ndarray, shape (waypoints, 6)
    """
    waypoints = int(waypoints)
    if waypoints < 1:
        raise ValueError(f'waypoints must be >= 1, got {waypoints}')
    if not radius >= 0:
        raise ValueError(f'radius must be >= 0 m, got {radius!r}')
    fraction = np.linspace(0.0, 1.0, waypoints)
    angle = 2.0 * np.pi * turns * fraction
    poses = np.empty((waypoints, 6))
    poses[:, 0] = center[0] + radius * np.cos(angle)
    poses[:, 1] = center[1] + radius * np.sin(angle)
    poses[:, 2] = z_start + (z_end - z_start) * fraction
    poses[:, 3:] = orientation
    return poses


def default_tensions(robot):
    """The paper's tensions for a 4-cable robot; otherwise m_E g / m * 1.4 each, N."""
    if robot.m == len(PAPER_TENSIONS):
        return np.array(PAPER_TENSIONS)
    return np.full(robot.m, 1.4 * robot.weight / robot.m)


def ground_truth_path(robot, poses, tensions):
    """Lengths and wrenches that make ``poses`` and ``tensions`` the exact solution.

    Parameters
    ----------
    robot : Robot
    poses : array_like, shape (n, 6)
    tensions : array_like, shape (m,) or (n, m)
        N, > 0.

    Returns
    -------
    GroundTruthPath
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    tensions = np.broadcast_to(np.asarray(tensions, dtype=float), (len(poses), robot.m))
    if np.any(tensions <= 0):
        raise ValueError(f'tensions must be > 0 N, got {tensions[0].tolist()}')
    lengths = np.array([actuated_lengths(robot, s, t) for s, t in zip(poses, tensions)])
    wrenches = np.array([balanced_wrench(robot, s, t) for s, t in zip(poses, tensions)])
    return GroundTruthPath(poses, np.array(tensions), lengths, wrenches)


def add_spiral_arguments(parser):
    """The spiral options shared by the path generator, the report and the demo."""
    group = parser.add_argument_group('spiral (defaults: the paper\'s)')
    group.add_argument('--center', type=float, nargs=2, default=PAPER_SPIRAL['center'],
                       metavar=('X', 'Y'), help='spiral axis, m')
    group.add_argument('--radius', type=float, default=PAPER_SPIRAL['radius'], help='m')
    group.add_argument('--z-start', type=float, default=PAPER_SPIRAL['z_start'], help='m')
    group.add_argument('--z-end', type=float, default=PAPER_SPIRAL['z_end'], help='m')
    group.add_argument('--turns', type=float, default=PAPER_SPIRAL['turns'])
    group.add_argument('--waypoints', type=int, default=PAPER_SPIRAL['waypoints'])
    group.add_argument('--orientation', type=float, nargs=3,
                       default=PAPER_SPIRAL['orientation'],
                       metavar=('ROLL', 'PITCH', 'YAW'), help='rad')
    group.add_argument('--tensions', type=float, nargs='+', default=None,
                       help='fixed tension vector, N, one per cable '
                            '(default: the paper\'s 15 18 25 20 for 4 cables)')
    group.add_argument('--length-noise', type=float, default=0.0, metavar='STD',
                       help='Gaussian noise added to the lengths (seeded), m; the ground '
                            'truth stays noise-free')


def path_from_arguments(robot, args):
    """Build the ground-truth spiral described by :func:`add_spiral_arguments` options."""
    tensions = default_tensions(robot) if args.tensions is None else np.array(args.tensions)
    if tensions.shape != (robot.m,):
        raise ValueError(f'--tensions needs {robot.m} values, got {len(tensions)}')
    poses = spiral(args.center, args.radius, args.z_start, args.z_end, args.turns,
                   args.waypoints, args.orientation)
    path = ground_truth_path(robot, poses, tensions)
    if args.length_noise < 0:
        raise ValueError(f'--length-noise must be >= 0 m, got {args.length_noise}')
    if args.length_noise > 0:
        rng = np.random.default_rng(0)
        path.lengths = path.lengths + rng.normal(0.0, args.length_noise, path.lengths.shape)
    return path


def main(argv=None):
    """Command line: write a ground-truth spiral in the bench CSV format."""
    parser = argparse.ArgumentParser(
        prog='python -m cdpr_fk_ros.path', description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file')
    parser.add_argument('--out', required=True, help='output CSV')
    add_spiral_arguments(parser)
    args = parser.parse_args(argv)
    try:
        robot, _ = load_robot_file(args.params)
        path = path_from_arguments(robot, args)
    except (RobotDescriptionError, ValueError) as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    write_path_csv(args.out, robot, path)
    print(f'wrote {len(path)} waypoints to {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
