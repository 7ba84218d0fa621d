"""Reference paths with their ground truth: the poses, tensions, lengths and wrenches.

As in the paper (Sect. 7), a path is a sequence of poses with a fixed tension vector t; the
external wrench at each pose is the one those tensions balance, w_e = W(s) t, and the
actuated lengths follow from the inverse kinematics xi(s, t). The reference spiral
(:data:`PAPER_SPIRAL`) is the simulator's path (:mod:`cdpr_fk_ros.ros.winch_sim`), the
benchmarks' and the tests'. An equilibrium under gravity alone (:func:`gravity_equilibrium`)
is the workspace's and the paths' under gravity; :mod:`cdpr_fk_ros.path` builds those paths
(sampled, timed, with simulated sensors) and writes them to files.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TYPE_CHECKING

import numpy as np

from scipy.optimize import root

from .kinematics import applied_wrench, homogenized_wrench, wrench_matrix
from .residual import make_residual
from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot

#: The reference spiral: vertical, in the middle of the frame, 50 waypoints, like the path
#: of Sect. 7. The paper gives no radius, heights or number of turns: these values are ours.
PAPER_SPIRAL: dict[str, Any] = {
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
    exit_tensions : ndarray, shape (n, m), or None
        Tensions at the exit points, N (those at the platform for straight cables).
    motion : Motion or None
        A timed path's motion (:func:`cdpr_fk_ros.path.moving_path`); None: every waypoint
        at rest.
    sensor_columns : dict
        Simulated sensors, column name -> ndarray (n,)
        (:func:`cdpr_fk_ros.path.simulate_sensors`; names from
        :func:`cdpr_fk_ros.columns.sensor_columns`); empty: none.
    """

    poses: FloatArray
    tensions: FloatArray
    lengths: FloatArray
    wrenches: FloatArray
    # None (the constructor's default) is replaced by __post_init__: an array afterwards.
    exit_tensions: FloatArray = None  # type: ignore[assignment]
    motion: Motion | None = None
    sensor_columns: dict[str, FloatArray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.exit_tensions is None:
            self.exit_tensions = self.tensions

    def __len__(self) -> int:
        return len(self.poses)


def spiral(center: Sequence[float] = PAPER_SPIRAL['center'],
           radius: float = PAPER_SPIRAL['radius'],
           z_start: float = PAPER_SPIRAL['z_start'], z_end: float = PAPER_SPIRAL['z_end'],
           turns: float = PAPER_SPIRAL['turns'], waypoints: int = PAPER_SPIRAL['waypoints'],
           orientation: Sequence[float] = PAPER_SPIRAL['orientation']) -> FloatArray:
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


def default_tensions(robot: Robot) -> FloatArray:
    """The paper's tensions for a 4-cable robot; otherwise m_E g / m * 1.4 each, N."""
    if robot.m == len(PAPER_TENSIONS):
        return np.array(PAPER_TENSIONS)
    return np.full(robot.m, 1.4 * robot.weight / robot.m)


def ground_truth_path(robot: Robot, poses: ArrayLike, tensions: ArrayLike) -> GroundTruthPath:
    """Lengths and wrenches that make ``poses`` and ``tensions`` the exact solution.

    The inverse kinematics of the robot's cable model: Eqs. 3 and 7 for straight cables,
    the elastic catenary for sagging ones (``tensions`` at the platform end).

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
    model = make_residual(robot)
    lengths, wrenches, exit_tensions = (np.array(column) for column in zip(
        *(model.inverse_kinematics(s, t) for s, t in zip(poses, tensions))))
    return GroundTruthPath(poses, np.array(tensions), lengths, wrenches, exit_tensions)


#: Pose components that the statics solve for, in this order: with n taut cables the first
#: 6 - n are unknowns (roll and pitch for 4 taut cables; yaw too for 3), the rest are chosen.
_FREED = (3, 4, 5, 2, 1, 0)
#: Default workspace of :func:`cdpr_fk_ros.path.sample_gravity_path` and
#: :func:`cdpr_fk_ros.workspace.sample_workspace`: the exit points' box less this share of
#: its width on each side, z within these shares of the lowest exit point's height.
WORKSPACE_MARGIN = 0.15
WORKSPACE_HEIGHTS = (0.2, 0.8)
WORKSPACE_YAW = 0.6


def gravity_equilibrium(robot: Robot, pose: ArrayLike, taut: ArrayLike,
                        inertial: Callable[[FloatArray], FloatArray] | None = None
                        ) -> tuple[FloatArray, FloatArray, bool]:
    """Complete ``pose`` into an equilibrium under gravity alone, held by the taut cables.

    The statics W(s)[:, taut] t_taut = w_g (Eq. 4) are 6 equations; with n taut cables
    (n <= 6) the unknowns are the n tensions and the first 6 - n components of
    ``_FREED`` (roll, pitch, yaw, z, y, x); the other pose components keep their values.
    Solved with scipy's hybrid Powell method, independently of the estimators.

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (6,)
        Chosen components, and the initial guess of the others; m and rad.
    taut : array_like of bool, shape (m,)
    inertial : callable, optional
        pose -> the inertial wrench (6,) added to gravity's wrench input at that pose (N and
        N m, :func:`cdpr_fk_ros.dynamics.motion_wrench`): a quasi-dynamic equilibrium.

    Returns
    -------
    pose : ndarray, shape (6,)
    tensions : ndarray, shape (m,)
        N, 0 for the slack cables.
    success : bool
    """
    pose = np.array(pose, dtype=float)
    taut = np.asarray(taut, dtype=bool)
    n = int(taut.sum())
    if not 1 <= n <= 6:
        raise ValueError(f'gravity_equilibrium needs 1 to 6 taut cables, got {n}')
    free = list(_FREED[:6 - n])

    def unbalanced(z: FloatArray) -> FloatArray:
        s = pose.copy()
        s[free] = z[:len(free)]
        # The weight's moment about P turns with the platform (a centre of mass away from P).
        wrench = robot.gravity_wrench() if inertial is None else \
            robot.gravity_wrench() + inertial(s)
        goal = homogenized_wrench(robot, applied_wrench(robot, s, wrench))
        return (wrench_matrix(robot, s)[:, taut] @ z[len(free):] - goal) / robot.weight

    z0 = np.concatenate([pose[free], np.full(n, robot.weight / n)])
    solution = root(unbalanced, z0, method='hybr', options={'xtol': 1e-15})
    pose[free] = solution.x[:len(free)]
    tensions = np.zeros(robot.m)
    tensions[taut] = solution.x[len(free):]
    success = bool(np.abs(unbalanced(solution.x)).max() < 1e-12)
    return pose, tensions, success


@dataclass
class Motion:
    """A timed path's motion, per waypoint (base frame).

    Attributes
    ----------
    time : ndarray, shape (n,)
        s.
    acceleration : ndarray, shape (n, 3)
        P's, m/s^2.
    angular_velocity : ndarray, shape (n, 3)
        rad/s.
    angular_acceleration : ndarray, shape (n, 3)
        rad/s^2.
    """

    time: FloatArray
    acceleration: FloatArray
    angular_velocity: FloatArray
    angular_acceleration: FloatArray
