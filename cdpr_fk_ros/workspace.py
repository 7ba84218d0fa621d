"""The trainer's workspace sampler: measurements with their equilibria, for any robot.

Any cable model (straight elastic or sagging), any number of cables. Each try:

1. a pose is drawn in the workspace: x, y in the exit points' box less ``margin`` of its
   width on each side, z within ``heights`` of the lowest exit point's height, yaw within
   +/- ``yaw``, level;
2. tensions for it, as straight cables: with m <= 6 cables, the statics under gravity
   solved for the tensions and 6 - m orientation components (roll, pitch; yaw too for 3:
   :func:`gravity_completion`, gravity_equilibrium's solve on the residual's statics); with
   m > 6, the tensions of the
   statics nearest a draw of 0.5-1.5 m_E g / m each (m - 6 of them are free). Where no
   tensions all pull, those that best balance gravity's force, at least 5 % of
   m_E g / m: not an equilibrium, but lengths from which the solve finds one (not with
   ``taut_only``: the drawn poses then stay uniform over the workspace, as
   :func:`cdpr_fk_ros.path.sample_gravity_path`'s);
3. the lengths that make this pose and these tensions, by the robot's own cable model
   (its inverse kinematics);
4. the measurement, those lengths under gravity, solved: the first kept sample and then
   every :data:`AUDIT_EVERY`-th by a cold start (the seed search, which reports the
   lowest-energy stable, plausible equilibrium, and how many it met: an **audited**
   sample), the others by the estimator's solve from the pose and tensions of step 2 (a
   few iterations instead of the seed search's hundreds of milliseconds: with straight
   cables and m <= 6 that pose is an exact equilibrium of the lengths, the one the solve
   returns). Where that solve fails, the estimator's own cold start runs (audited too).

A try is **kept** when the solve converged (stable, plausible tensions, every check of
:mod:`cdpr_fk_ros.estimator`), z lies between 0 and the lowest exit point and |roll|,
|pitch| <= 1 rad; slack cables are kept unless ``taut_only`` (a robot of more than 4
cables often hangs with some slack). No ground truth enters: the equilibrium is the
model's answer for the measurement, and the trainer learns it. The share kept is reported
(``WorkspaceSamples.kept_share``), and which samples were audited
(``WorkspaceSamples.audited``): only those say whether several equilibria were met.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Any, TYPE_CHECKING

import numpy as np
from scipy.optimize import root

from .kinematics import homogenized_wrench, wrench_matrix
from .residual import CableResidual, GeometricoStaticResidual
from .trajectory import _FREED, WORKSPACE_HEIGHTS, WORKSPACE_MARGIN, WORKSPACE_YAW
from .typing_ import ArrayLike, BoolArray, FloatArray

if TYPE_CHECKING:
    from .estimator import Estimator
    from .robot import Robot

#: The first kept sample and every AUDIT_EVERY-th one after it are solved by the seed
#: search (the lowest-energy equilibrium, and whether there were several); the others from
#: the equilibrium they were drawn at. On 4-cable robots the seed search costs about as
#: much as the 25 or so tries a kept sample takes, so sampling runs about 1.6 times faster.
AUDIT_EVERY = 4


@dataclass
class WorkspaceSamples:
    """Kept samples.

    Attributes
    ----------
    inputs : ndarray, shape (N, m + 6)
        Measurements [lengths; wrench], m, N and N m.
    solutions : ndarray, shape (N, n_unknowns)
        The solver's unknowns at the equilibrium (``SolveResult.solution``).
    poses : ndarray, shape (N, 6)
    tensions : ndarray, shape (N, m)
        At the platform, N.
    multiple : ndarray of bool, shape (N,)
        More than one stable, plausible equilibrium was met (``SolveResult.solutions``);
        False where not audited.
    audited : ndarray of bool, shape (N,)
        Solved by the seed search (see the module docstring, step 4).
    tried : int
        Tries made; ``len(inputs)`` of them were kept.
    seconds : float
    """

    inputs: FloatArray
    solutions: FloatArray
    poses: FloatArray
    tensions: FloatArray
    multiple: BoolArray
    audited: BoolArray
    tried: int
    seconds: float

    def __len__(self) -> int:
        return len(self.inputs)

    @property
    def kept_share(self) -> float:
        """Kept / tried (0 when nothing was tried)."""
        return len(self.inputs) / self.tried if self.tried else 0.0


def gravity_completion(robot: Robot, pose: ArrayLike) -> tuple[FloatArray, FloatArray, bool]:
    """:func:`cdpr_fk_ros.trajectory.gravity_equilibrium` with every cable taut (m <= 6), its
    statics those of the straight-cable residual (:class:`cdpr_fk_ros.residual.
    GeometricoStaticResidual`, cable by cable in Python floats, pulleys and the centre of
    mass included): the same equations, unknowns, start, solver (hybrid Powell) and test, a
    few times faster (most of a 4-cable robot's tries have no equilibrium that all its
    cables hold, and each costs the solver a hundred evaluations).

    Returns
    -------
    pose : ndarray, shape (6,)
    tensions : ndarray, shape (m,)
        N.
    success : bool
    """
    m = robot.m
    free = list(_FREED[:6 - m])
    k = len(free)
    pose = np.array(pose, dtype=float)
    problem = GeometricoStaticResidual(robot)
    # The residual's statics rows are sqrt(mu) (w_g - W t) / (m_E g), moments over r; the
    # lengths' rows are not used (any lengths will do).
    target = problem.target(np.concatenate([np.ones(m), robot.gravity_wrench()]))
    scale = -1.0 / math.sqrt(problem.mu)
    y = np.concatenate([pose, np.zeros(m)])

    def unbalanced(z: FloatArray) -> FloatArray:
        y[free] = z[:k]
        y[6:] = z[k:]
        return problem.residual(y, target)[m:] * scale

    z0 = np.concatenate([pose[free], np.full(m, robot.weight / m)])
    solution = root(unbalanced, z0, method='hybr', options={'xtol': 1e-15})
    pose[free] = solution.x[:k]
    success = bool(np.abs(unbalanced(solution.x)).max() < 1e-12)
    return pose, solution.x[k:].copy(), success


def candidate_measurement(robot: Robot, problem: CableResidual, pose: FloatArray,
                          rng: np.random.Generator,
                          fallback: bool = True) -> tuple[FloatArray, FloatArray] | None:
    """Lengths (m, shape (m,)) that hold a pose near equilibrium under gravity, and that
    pose with its tensions, [pose; tensions] (m and rad, N; shape (6 + m,)); see the module
    docstring (steps 2-3). None when the pose cannot be reached (or, without ``fallback``,
    when no tensions that all pull balance gravity there)."""
    m = robot.m
    straight = robot.straight()
    share = robot.weight / m
    tensions: FloatArray | None = None
    if m <= 6:
        # The straight cables' exact equilibrium, freeing roll and pitch (and yaw for 3).
        solved, t, success = gravity_completion(straight, pose)
        if success and (t > 0.0).all() and np.abs(solved[3:5]).max() <= 1.0:
            pose, tensions = solved, t
    else:
        w = wrench_matrix(straight, pose)
        goal = homogenized_wrench(straight, robot.gravity_wrench())
        reference = rng.uniform(0.5, 1.5, m) * share
        t = reference + np.linalg.lstsq(w, goal - w @ reference, rcond=None)[0]
        if (t > 0.0).all():
            tensions = t
    if tensions is None and not fallback:
        return None
    if tensions is None:
        # No equilibrium with every cable pulling here: the force's least squares,
        # pulling; the solve finds where these lengths hang (tilted, or a cable slack).
        w = wrench_matrix(straight, pose)[:3]
        tensions = np.maximum(np.linalg.lstsq(w, robot.gravity_wrench()[:3], rcond=None)[0],
                              0.05 * share)
    try:
        lengths = problem.inverse_kinematics(pose, tensions)[0]
    except (ValueError, ArithmeticError):
        return None
    lengths = np.asarray(lengths, dtype=float)
    if not (np.isfinite(lengths).all() and (lengths > 0).all()):
        return None
    return lengths, np.concatenate([pose, tensions])


def sample_workspace(estimator: Estimator, count: int, rng: np.random.Generator | None = None,
                     margin: float = WORKSPACE_MARGIN,
                     heights: tuple[float, float] = WORKSPACE_HEIGHTS,
                     yaw: float = WORKSPACE_YAW, max_seconds: float | None = None,
                     taut_only: bool = False) -> WorkspaceSamples:
    """Measurements over the workspace and their equilibria (module docstring).

    Parameters
    ----------
    estimator : Estimator
        Solves each candidate from a cold start (it is reset before each); with no
        learned map, so that the seed search ranks the equilibria.
    count : int
        Samples wanted, >= 1.
    rng : numpy.random.Generator, optional
    margin, heights, yaw : float, (float, float), float
        The workspace (module docstring): a share of the box width, shares of the lowest
        exit point's height, rad.
    max_seconds : float, optional
        Stop after this time with what was found.
    taut_only : bool
        Keep only equilibria with every cable taut (else slack cables are kept too).

    Returns
    -------
    WorkspaceSamples

    Raises
    ------
    ValueError
        When nothing was kept (after 200 tries per sample, or in ``max_seconds``).
    """
    if int(count) < 1:
        raise ValueError(f'count must be >= 1, got {count!r}')
    robot, problem = estimator.robot, estimator.problem
    rng = np.random.default_rng(0) if rng is None else rng
    gravity = robot.gravity_wrench()
    low, high = robot.exit_points.min(axis=0), robot.exit_points.max(axis=0)
    width = high - low
    top = float(low[2])
    start = time.monotonic()
    kept: list[tuple[Any, ...]] = []
    tried = 0
    while len(kept) < count and tried < 200 * count:
        if max_seconds is not None and time.monotonic() - start > max_seconds:
            break
        tried += 1
        pose = _draw_pose(rng, low, high, width, top, margin, heights, yaw)
        sample = _try(estimator, robot, problem, pose, rng, gravity, top, taut_only,
                      bool(len(kept) % AUDIT_EVERY))
        if sample is not None:
            kept.append(sample)
    estimator.reset()
    if not kept:
        raise ValueError(f'found 0 of {count} stable, plausible equilibria in the workspace '
                         f'in {tried} tries')
    return _samples(kept, tried, start)


def _draw_pose(rng: np.random.Generator, low: FloatArray, high: FloatArray, width: FloatArray,
               top: float, margin: float, heights: tuple[float, float],
               yaw: float) -> FloatArray:
    """A try's pose (module docstring, step 1), shape (6,): x, y in the exit points' box
    [low, high] (``width`` = high - low) less ``margin`` of its width on each side, z
    within ``heights`` of ``top`` (the lowest exit point's height), yaw within +/- ``yaw``,
    level."""
    pose = np.zeros(6)
    pose[:2] = rng.uniform(low[:2] + margin * width[:2], high[:2] - margin * width[:2])
    pose[2] = rng.uniform(*(np.array(heights) * top))
    pose[5] = rng.uniform(-yaw, yaw)
    return pose


def _try(estimator: Estimator, robot: Robot, problem: CableResidual, pose: FloatArray,
         rng: np.random.Generator, gravity: FloatArray, top: float, taut_only: bool,
         seeded: bool) -> tuple[Any, ...] | None:
    """One try from a drawn pose (module docstring, steps 2-4): the sample (its input,
    solution, pose, tensions, whether several equilibria were met and whether it was
    audited), or None when it is not kept. ``seeded``: solved from the pose and tensions
    it was drawn at, else by a cold start."""
    candidate = candidate_measurement(robot, problem, pose, rng, fallback=not taut_only)
    if candidate is None:
        return None
    lengths, start_y = candidate
    estimator.reset()
    if seeded:
        estimator.seed(start_y)
    result = estimator.solve(lengths, gravity)
    # Kept: converged, every cable taut if taut_only, 0 < z < top, |roll|, |pitch| <= 1.
    if not result.converged or (taut_only and not result.taut.all()) or \
            not 0.0 < result.pose[2] < top or np.abs(result.pose[3:5]).max() > 1.0:
        return None
    return (np.concatenate([lengths, gravity]), result.solution.copy(), result.pose.copy(),
            result.tensions.copy(), result.solutions > 1, result.recovered)


def _samples(kept: list[tuple[Any, ...]], tried: int, start: float) -> WorkspaceSamples:
    """The kept samples (per sample its input, solution, pose, tensions, whether several
    equilibria were met and whether it was audited) as :class:`WorkspaceSamples`, after
    ``tried`` tries that began at ``start`` (``time.monotonic()``, s)."""
    inputs, solutions, poses, tensions, multiple, audited = (np.array(c) for c in zip(*kept))
    return WorkspaceSamples(inputs, solutions, poses, tensions, multiple.astype(bool),
                            audited.astype(bool), tried, time.monotonic() - start)
