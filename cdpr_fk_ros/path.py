"""Reference paths with ground truth (the paper's Sect. 7), and the path generator CLI.

As in the paper, a path is a sequence of poses with a fixed tension vector t; the external
wrench at each pose is the one those tensions balance, w_e = W(s) t, and the actuated
lengths follow from the inverse kinematics xi(s, t). The reference spiral, the ground truth's
types and these paths are the core's :mod:`cdpr_fk_ros.trajectory` (imported from here too).

A second kind of path is sampled over the workspace under gravity alone: for each sample
some pose components are chosen at random and the statics W(s) t = w_g fix the others and
the tensions of the taut cables (:func:`gravity_equilibrium`); a slack cable is given 2-8 cm
more length than the distance between its ends.

A third is timed (:func:`moving_path`): the spiral traversed with a given acceleration, each
waypoint the quasi-dynamic equilibrium (:mod:`cdpr_fk_ros.dynamics`) of gravity and the
platform's inertial wrench. Any path can carry simulated sensors (:func:`simulate_sensors`:
an IMU, load cells, swivel encoders) with the noise that the robot file declares.

    python -m cdpr_fk_ros.path --params ROBOT.yaml --out PATH.csv [spiral options]
    python -m cdpr_fk_ros.path --params ROBOT.yaml --out PATH.csv --random N [--slack K]
    python -m cdpr_fk_ros.path --params ROBOT.yaml --out PATH.csv --moving [--acceleration A]
        [--sensors imu,loads,swivels] [--seed N]
"""

import argparse
import math
import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation

from .csvio import SENSOR_KINDS, sensor_columns, write_path_csv
from .dynamics import imu_readings, motion_wrench, point_acceleration
from .equilibrium import stability_margin
from .kinematics import (actuated_lengths, attachment_positions, check_weight_convention,
                         elongated_lengths)
from .pulley import swivel_angles
from .robot import RobotDescriptionError, load_robot_file
from .rotation import matrix_quaternion, rotation_matrix, rotation_vector
from .sensors import SensorModel, sensors_from_parameters
# The reference spiral, the ground truth's types and the equilibrium under gravity live in
# the core (the simulator node and the workspace need them); imported from here too.
from .trajectory import (default_tensions, gravity_equilibrium,  # noqa: F401
                         ground_truth_path, GroundTruthPath, Motion, PAPER_SPIRAL,
                         PAPER_TENSIONS, spiral, WORKSPACE_HEIGHTS, WORKSPACE_MARGIN,
                         WORKSPACE_YAW)


def _gravity_sample(robot, pose, taut, extra):
    """Complete ``pose`` to a stable, plausible equilibrium under gravity, or (None,) * 3.

    Slack cables get ``extra()`` (m, one per slack cable, drawn once the tensions pass)
    more length than their ends' distance. Returns the pose, the tensions (N) and the
    actuated lengths (m).
    """
    pose, t, success = gravity_equilibrium(robot, pose, taut)
    # A solved z or tilt may run off to where the cables hang vertical: out of bounds.
    if not success or np.abs(pose[3:5]).max() > 1.0 or \
            not 0.0 < pose[2] < robot.exit_points[:, 2].min():
        return None, None, None
    if (t[taut] <= 0).any() or (t < robot.min_tension)[taut].any() or \
            (t > robot.max_tension).any():
        return None, None, None
    actuated = actuated_lengths(robot, pose, t)
    actuated[~taut] = elongated_lengths(robot, pose)[~taut] + extra()
    if not stability_margin(robot, pose, actuated) > 0:
        return None, None, None
    return pose, t, actuated


def gravity_path(robot, poses):
    """The equilibria under gravity alone nearest a path's poses, every cable taut.

    Each pose keeps its x, y, z and yaw; the statics fix roll, pitch and the tensions
    (4 cables; see :func:`gravity_equilibrium`). Poses with no stable, plausible
    equilibrium are left out.

    Returns
    -------
    GroundTruthPath
        Its wrenches are gravity's.
    """
    taut = np.ones(robot.m, dtype=bool)
    kept = [_gravity_sample(robot, pose, taut, lambda: 0.0) for pose in poses]
    kept = [k for k in kept if k[0] is not None]
    if not kept:
        raise ValueError('no pose of the path has a stable equilibrium under gravity')
    pose, tensions, lengths = (np.array(column) for column in zip(*kept))
    return GroundTruthPath(pose, tensions, lengths,
                           np.tile(robot.gravity_wrench(), (len(kept), 1)))


def sample_gravity_path(robot, count, slack=0, rng=None, extra=(0.02, 0.08),
                        margin=WORKSPACE_MARGIN, heights=WORKSPACE_HEIGHTS, yaw=WORKSPACE_YAW,
                        max_seconds=None):
    """Random stable equilibria under gravity alone, with ``slack`` cables slack.

    Poses are drawn with x and y in the exit points' box less ``margin`` of its width on
    each side, z within ``heights`` of the lowest exit point's height and yaw within
    +/-``yaw`` rad; :func:`gravity_equilibrium` fixes the rest. A sample is kept when it
    converged, every taut tension lies within [robot.min_tension, robot.max_tension]
    and > 0, and the equilibrium is stable. Each slack cable (drawn at random) is given
    ``extra`` (m, uniform in the range) more length than the distance between its ends.

    With ``max_seconds`` the search stops after that time and returns what it found (at
    least one sample).

    Returns
    -------
    GroundTruthPath
        Its wrenches are gravity's.

    Raises
    ------
    ValueError
        If fewer than ``count`` samples are found in 200 tries per sample (without
        ``max_seconds``), or none at all.
    """
    if robot.cable_model != 'elastic':
        raise ValueError('sample_gravity_path samples straight elastic cables only, not '
                         f'robot.cable_model {robot.cable_model}')
    rng = np.random.default_rng(0) if rng is None else rng
    m = robot.m
    low, high = robot.exit_points.min(axis=0), robot.exit_points.max(axis=0)
    width = high - low
    poses, tensions, lengths = [], [], []
    deadline = None if max_seconds is None else time.monotonic() + max_seconds
    for _ in range(200 * count):
        if len(poses) == count or (deadline is not None and time.monotonic() > deadline):
            break
        pose = np.zeros(6)
        pose[:2] = rng.uniform(low[:2] + margin * width[:2], high[:2] - margin * width[:2])
        pose[2] = rng.uniform(*(np.array(heights) * low[2]))
        pose[5] = rng.uniform(-yaw, yaw)
        taut = np.ones(m, dtype=bool)
        taut[rng.choice(m, size=slack, replace=False)] = False
        pose, t, actuated = _gravity_sample(robot, pose, taut,
                                            lambda: rng.uniform(*extra, size=slack))
        if pose is None:
            continue
        poses.append(pose)
        tensions.append(t)
        lengths.append(actuated)
    if len(poses) < count and (max_seconds is None or not poses):
        raise ValueError(f'found {len(poses)} of {count} stable equilibria in the workspace')
    return GroundTruthPath(np.array(poses), np.array(tensions), np.array(lengths),
                           np.tile(robot.gravity_wrench(), (len(poses), 1)))


#: The least time span of the moving path's central differences, s: finer ones amplify an
#: orientation's change into alpha by 1 / span^2, and the statics' fixed point diverges.
RATE_SPAN = 0.1


def _rates(poses, dt, stride):
    """omega and alpha (base frame) of each pose by central differences of R over rows
    ``stride`` apart (dt, s, between rows), ndarrays (n, 3); rows within ``stride`` (2
    stride for alpha) of an end copy their neighbours'."""
    rotations = [rotation_matrix(*pose[3:6]) for pose in poses]
    n, h = len(poses), 2.0 * stride * dt
    omega = np.zeros((n, 3))
    for k in range(stride, n - stride):
        # R(t + h/2) R(t - h/2)^T = exp([omega] h) to second order.
        omega[k] = rotation_vector(rotations[k + stride] @ rotations[k - stride].T) / h
    alpha = np.zeros_like(omega)
    alpha[stride:n - stride] = (omega[2 * stride:] - omega[:n - 2 * stride]) / h
    for rates, edge in ((omega, stride), (alpha, 2 * stride)):
        rates[:edge], rates[n - edge:] = rates[edge], rates[n - edge - 1]
    return omega, alpha


def moving_path(robot, sensors, peak_acceleration, center=PAPER_SPIRAL['center'],
                radius=PAPER_SPIRAL['radius'], z_start=PAPER_SPIRAL['z_start'],
                z_end=PAPER_SPIRAL['z_end'], turns=PAPER_SPIRAL['turns'],
                waypoints=PAPER_SPIRAL['waypoints'], orientation=PAPER_SPIRAL['orientation'],
                max_iterations=20):
    """The spiral traversed in time, each waypoint the quasi-dynamic equilibrium under
    gravity alone.

    P runs along the spiral (:func:`spiral`) at the constant angular rate
    Omega = sqrt(A / radius) about its axis and rises at a constant speed, so that its
    acceleration is the centripetal A (``peak_acceleration``), horizontal, at every
    waypoint; the waypoints are equally spaced in time. At each, x, y, z (and yaw, with 4
    cables) are prescribed and :func:`gravity_equilibrium` solves the rest of the pose and
    the tensions with the inertial wrench added (:func:`cdpr_fk_ros.dynamics.motion_wrench`:
    -m a_G at the centre of mass, and -(I_b alpha + omega x I_b omega) with
    ``sensors.platform_inertia``). The platform's omega and alpha are central differences of
    the solved orientations over at least :data:`RATE_SPAN` (second order in it: 0.1-0.3 % of
    the rates on the reference spiral at 1 m/s^2); when the statics depend on them (a
    centre of mass away from P, or an inertia) the solve is repeated with new rates
    (Anderson mixing) until the orientations' rates are those the statics used, to 1e-7
    (relative). The differences' span of waypoints is solved beyond each end, then dropped.

    Parameters
    ----------
    robot : Robot
        Straight cables.
    sensors : Sensors
        Gives the platform's inertia.
    peak_acceleration : float
        A, m/s^2, > 0.
    center, radius, z_start, z_end, turns, waypoints, orientation
        As :func:`spiral`; radius > 0, turns > 0, waypoints >= 2; roll and pitch are the
        first guess, yaw is kept (4 cables).

    Returns
    -------
    GroundTruthPath
        Its wrenches are gravity's; ``motion`` the waypoints' times (from 0), P's
        acceleration and the rates the statics used.

    Raises
    ------
    ValueError
        For an argument out of range, or a waypoint with no equilibrium, naming its time.
    """
    _check_moving_arguments(robot, peak_acceleration, radius, turns, waypoints)
    times, positions, accelerations, dt, stride = _spiral_in_time(
        peak_acceleration, center, radius, z_start, z_end, turns, int(waypoints))
    poses, tensions, omega, alpha = _settled_equilibria(
        robot, sensors, times, positions, accelerations, orientation, dt, stride,
        max_iterations)
    pad = 2 * stride
    keep = slice(pad, -pad)
    poses, tensions = poses[keep], tensions[keep]
    lengths = np.array([actuated_lengths(robot, pose, t) for pose, t in zip(poses, tensions)])
    return GroundTruthPath(poses, tensions, lengths,
                           np.tile(robot.gravity_wrench(), (len(poses), 1)),
                           motion=Motion(times[keep] - times[pad], accelerations[keep],
                                         omega[keep], alpha[keep]))


def _check_moving_arguments(robot, peak_acceleration, radius, turns, waypoints):
    """Refuse what :func:`moving_path` cannot take (ValueError, naming it)."""
    if robot.cable_model != 'elastic':
        raise ValueError('moving_path takes straight elastic cables only, not '
                         f'robot.cable_model {robot.cable_model}')
    for name, value in (('peak_acceleration', peak_acceleration), ('radius', radius),
                        ('turns', turns)):
        if not value > 0:
            raise ValueError(f'{name} must be > 0 for a moving path, got {value!r}')
    if int(waypoints) < 2:
        raise ValueError(f'waypoints must be >= 2 for a moving path, got {waypoints}')


def _spiral_in_time(peak_acceleration, center, radius, z_start, z_end, turns, waypoints):
    """P's motion along the spiral of :func:`moving_path`, its waypoints padded with
    2 ``stride`` beyond each end for the rates' central differences.

    Returns
    -------
    times : ndarray, shape (waypoints + 4 stride,)
        s, 0 at the first waypoint kept.
    positions, accelerations : ndarray, shape (waypoints + 4 stride, 3)
        P's, m and m/s^2, base frame.
    dt : float
        The waypoints' spacing, s.
    stride : int
        The differences' half span, in waypoints (:data:`RATE_SPAN`).
    """
    rate = math.sqrt(peak_acceleration / radius)
    duration = 2.0 * math.pi * turns / rate
    dt = duration / (waypoints - 1)
    stride = max(1, math.ceil(RATE_SPAN / (2.0 * dt)))
    pad = 2 * stride
    times = np.arange(-pad, waypoints + pad) * dt
    angle = rate * times
    positions = np.column_stack([center[0] + radius * np.cos(angle),
                                 center[1] + radius * np.sin(angle),
                                 z_start + (z_end - z_start) * times / duration])
    accelerations = -peak_acceleration * np.column_stack(
        [np.cos(angle), np.sin(angle), np.zeros_like(angle)])
    return times, positions, accelerations, dt, stride


def _settled_equilibria(robot, sensors, times, positions, accelerations, orientation, dt,
                        stride, max_iterations):
    """The quasi-dynamic equilibria at ``positions`` (:func:`_moving_equilibria`) with the
    platform's rates those of the solved orientations: repeated, by Anderson mixing, until
    they settle to 1e-7 (relative) when the statics depend on them; once otherwise.

    Returns
    -------
    poses : ndarray, shape (n, 6)
    tensions : ndarray, shape (n, m)
    omega, alpha : ndarray, shape (n, 3)
        The rates, rad/s and rad/s^2, base frame.

    Raises
    ------
    ValueError
        When the rates do not settle in ``max_iterations`` passes.
    """
    taut = np.ones(robot.m, dtype=bool)
    depends = robot.offset_mass or sensors.platform_inertia is not None
    rates = np.zeros(2 * positions.size)
    guesses = None
    history = []
    for _ in range(max_iterations):
        omega, alpha = rates.reshape(2, -1, 3)
        poses, tensions = _moving_equilibria(robot, sensors, positions, orientation,
                                             accelerations, omega, alpha, taut, times, guesses)
        if not depends:
            omega, alpha = _rates(poses, dt, stride)
            break
        image = np.concatenate(_rates(poses, dt, stride)).ravel()
        change = np.abs(image - rates).max()
        if change <= 1e-7 * (1.0 + np.abs(image).max()):
            break
        rates, guesses = _anderson_step(history, rates, image), poses
    else:
        raise ValueError(f'the quasi-dynamic rates did not settle in {max_iterations} '
                         f'passes (last change {change:.3g})')
    return poses, tensions, omega, alpha


def _anderson_step(history, x, image, depth=5):
    """The next iterate of the fixed point x = g(x) by Anderson mixing over the last
    ``depth`` (x, g(x)) pairs (``history``, a list this appends to): the plain iteration
    contracts by about 0.65 a pass with a rotational inertia, this in a few passes."""
    history.append((x, image))
    del history[:-depth - 1]
    if len(history) == 1:
        return image
    residuals = np.array([g - x for x, g in history])
    images = np.array([g for _, g in history])
    d_residual = np.diff(residuals, axis=0).T
    gamma = np.linalg.lstsq(d_residual, residuals[-1], rcond=None)[0]
    return image - np.diff(images, axis=0).T @ gamma


def _moving_equilibria(robot, sensors, positions, orientation, accelerations, omega, alpha,
                       taut, times, guesses=None):
    """The quasi-dynamic equilibria of :func:`moving_path` at given rates: poses (n, 6),
    tensions (n, m); each solve starts from ``guesses`` (n, 6) or the previous row's."""
    poses, tensions = [], []
    guess = np.concatenate([positions[0], orientation])
    for k, position in enumerate(positions):
        if guesses is not None:
            guess = guesses[k].copy()

        def inertial(s, k=k):
            arm = rotation_matrix(*s[3:6]) @ robot.center_of_mass
            a_g = point_acceleration(accelerations[k], arm, omega[k], alpha[k])
            return motion_wrench(robot, s, a_g, omega[k], alpha[k], sensors.platform_inertia)
        guess[:3] = position
        pose, t, success = gravity_equilibrium(robot, guess, taut, inertial)
        # The solver may land a whole number of turns away.
        pose[3:6] = np.pi - (np.pi - pose[3:6]) % (2.0 * np.pi)
        if not success or (t <= 0).any() or (t < robot.min_tension).any() or \
                (t > robot.max_tension).any():
            raise ValueError(f'no quasi-dynamic equilibrium with plausible tensions at t = '
                             f'{times[k]:.3f} s (pose {np.round(pose, 4).tolist()}, tensions '
                             f'{np.round(t, 3).tolist()} N)')
        poses.append(pose)
        tensions.append(t)
        guess = pose.copy()
    return np.array(poses), np.array(tensions)


def simulate_sensors(robot, sensors, path, kinds, rng):
    """The readings of simulated sensors along a path, with the declared noise.

    Parameters
    ----------
    robot : Robot
    sensors : Sensors
        The IMU's frames and every ``noise.*`` standard deviation.
    path : GroundTruthPath
        At rest at every waypoint unless it has a ``motion``.
    kinds : iterable of str
        A subset of :data:`cdpr_fk_ros.columns.SENSOR_KINDS`:

        - ``imu``: the orientation W^T R M turned by a random rotation exp(e), e ~ N(0,
          noise.orientation_stddev^2) per axis of the IMU frame; the rate and the specific
          force (:func:`cdpr_fk_ros.dynamics.imu_readings`) plus noise.angular_velocity_stddev
          and noise.acceleration_stddev per axis;
        - ``loads``: the tensions at the load cells' end (``loads.end``: the exit-end
          ``te_i``, or the platform-end ``t_i``) plus noise.load_stddev;
        - ``swivels``: the truth's swivel angles (:func:`cdpr_fk_ros.pulley.swivel_angles`)
          plus noise.swivel_stddev, wrapped to (-pi, pi]; robots with swivel pulleys only.
    rng : numpy.random.Generator

    Returns
    -------
    dict
        Column name (:func:`cdpr_fk_ros.columns.sensor_columns`) -> ndarray (n,).
    """
    m, n = robot.m, len(path)
    kinds = set(kinds)
    names = sensor_columns(m, kinds)
    if 'swivels' in kinds and not robot.has_pulleys:
        raise ValueError('swivel encoders need a robot with swivel pulleys '
                         '(robot.pulley_radius > 0)')
    table = []
    if 'imu' in kinds:
        motion = path.motion or Motion(np.zeros(n), *np.zeros((3, n, 3)))
        model = SensorModel(robot, sensors)
        for k, pose in enumerate(path.poses):
            measured = model.imu_prediction(pose) @ Rotation.from_rotvec(
                rng.normal(0.0, 1.0, 3) * sensors.orientation_stddev).as_matrix()
            force, gyro = imu_readings(robot, sensors, pose, motion.acceleration[k],
                                       motion.angular_velocity[k],
                                       motion.angular_acceleration[k])
            table.append(np.concatenate([
                matrix_quaternion(measured),
                gyro + rng.normal(0.0, sensors.angular_velocity_stddev, 3),
                force + rng.normal(0.0, sensors.acceleration_stddev, 3)]))
        table = [np.array(table)]
    if 'loads' in kinds:
        truth = path.tensions if sensors.load_end == 'platform' else path.exit_tensions
        table.append(truth + rng.normal(0.0, 1.0, (n, m)) * sensors.load_stddev)
    if 'swivels' in kinds:
        truth = np.array([swivel_angles(robot, attachment_positions(robot, pose))
                          for pose in path.poses])
        noisy = truth + rng.normal(0.0, 1.0, (n, m)) * sensors.swivel_stddev
        table.append(np.pi - (np.pi - noisy) % (2.0 * np.pi))
    table = np.hstack(table)
    return {name: table[:, j] for j, name in enumerate(names)}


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
    group.add_argument('--force-noise', type=float, default=0.0, metavar='STD',
                       help='Gaussian noise added to each force component (seeded), N')
    group.add_argument('--torque-noise', type=float, default=0.0, metavar='STD',
                       help='Gaussian noise added to each torque component (seeded), N m')


def path_from_arguments(robot, args, seed=0):
    """Build the ground-truth spiral described by :func:`add_spiral_arguments` options,
    with their noise drawn from ``seed``."""
    tensions = default_tensions(robot) if args.tensions is None else np.array(args.tensions)
    if tensions.shape != (robot.m,):
        raise ValueError(f'--tensions needs {robot.m} values, got {len(tensions)}')
    poses = spiral(args.center, args.radius, args.z_start, args.z_end, args.turns,
                   args.waypoints, args.orientation)
    path = ground_truth_path(robot, poses, tensions)
    add_data_noise(path, args, np.random.default_rng(seed))
    return path


def add_data_noise(path, args, rng):
    """Add the ``--length-noise``, ``--force-noise`` and ``--torque-noise`` of
    :func:`add_spiral_arguments` to a path's lengths and wrenches (its truth stays)."""
    for name, value in (('--length-noise', args.length_noise),
                        ('--force-noise', args.force_noise),
                        ('--torque-noise', args.torque_noise)):
        if not value >= 0:
            raise ValueError(f'{name} must be >= 0, got {value}')
    if args.length_noise > 0:
        path.lengths = path.lengths + rng.normal(0.0, args.length_noise, path.lengths.shape)
    if args.force_noise > 0 or args.torque_noise > 0:
        path.wrenches = path.wrenches + rng.normal(0.0, 1.0, path.wrenches.shape) * np.repeat(
            [args.force_noise, args.torque_noise], 3)


def sensor_kinds(text):
    """The sensors of a ``--sensors`` list (comma separated, :data:`SENSOR_KINDS`), tuple.

    Raises
    ------
    ValueError
        Naming an unknown one.
    """
    kinds = tuple(kind.strip() for kind in text.split(',') if kind.strip())
    sensor_columns(1, kinds)
    return kinds


def _parser():
    """The command line's options (see the module docstring and :func:`main`)."""
    parser = argparse.ArgumentParser(
        prog='python -m cdpr_fk_ros.path', description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file')
    parser.add_argument('--out', required=True, help='output CSV')
    add_spiral_arguments(parser)
    group = parser.add_argument_group('random stable poses under gravity alone')
    group.add_argument('--random', type=int, metavar='N',
                       help='N poses sampled over the workspace instead of the spiral')
    group.add_argument('--slack', type=int, default=0, metavar='K',
                       help='cables slack in each pose (2-8 cm longer than their span)')
    group.add_argument('--rng-seed', type=int, default=0, help='seed of the samples')
    group = parser.add_argument_group('a moving platform and simulated sensors')
    group.add_argument('--moving', action='store_true',
                       help='the spiral traversed in time (a time column), each waypoint the '
                            'quasi-dynamic equilibrium under gravity of its acceleration')
    group.add_argument('--acceleration', type=float, default=1.0, metavar='A',
                       help="--moving: P's acceleration, m/s^2 (centripetal, constant: its "
                            'peak)')
    group.add_argument('--sensors', default='', metavar='LIST',
                       help='simulated sensor columns, any of ' + ','.join(SENSOR_KINDS)
                            + ', with the noise of the robot file (noise.*)')
    group.add_argument('--seed', type=int, default=0,
                       help='seed of the noise drawn (lengths, wrench, sensors)')
    parser.add_argument('--wrench-excludes-weight', action='store_true',
                        help="write the external wrench other than the platform's weight "
                             '(needed with a centre of mass away from P); default: the '
                             'wrench includes the weight at P')
    return parser


def main(argv=None):
    """Command line: write a ground-truth spiral in the bench CSV format."""
    args = _parser().parse_args(argv)
    try:
        robot, params = load_robot_file(args.params)
        sensors = sensors_from_parameters(params, robot)
        kinds = sensor_kinds(args.sensors)
        if args.slack and args.random is None:
            raise ValueError('--slack needs --random N (the spiral keeps every cable taut)')
        if args.moving and (args.random is not None or args.tensions is not None):
            raise ValueError('--moving does not take --random or --tensions (its statics '
                             'fix the tensions)')
        if args.random is not None or args.moving:
            path = moving_path(
                robot, sensors, args.acceleration, args.center, args.radius, args.z_start,
                args.z_end, args.turns, args.waypoints, args.orientation) if args.moving \
                else sample_gravity_path(robot, args.random, args.slack,
                                         np.random.default_rng(args.rng_seed))
            add_data_noise(path, args, np.random.default_rng(args.seed))
        else:
            path = path_from_arguments(robot, args, args.seed)
        if kinds:
            # A stream of its own: the lengths' noise is the same with or without sensors.
            path.sensor_columns = simulate_sensors(robot, sensors, path, kinds,
                                                   np.random.default_rng([args.seed, 1]))
        check_weight_convention(robot, not args.wrench_excludes_weight)
        if args.wrench_excludes_weight:
            path.wrenches = path.wrenches - robot.gravity_wrench()
    except (RobotDescriptionError, ValueError) as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    write_path_csv(args.out, robot, path)
    print(f'wrote {len(path)} waypoints to {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
