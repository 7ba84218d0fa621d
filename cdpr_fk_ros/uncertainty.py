"""Uncertainty of a solution: propagation of the measurement noise through the solved
equations, with the slack boundary accounted for.

**Away from the slack boundary** (the usual case) the active set of taut cables does not
change within the noise. At a solution y of r(y, x) = 0 the implicit function theorem
gives dy/dx = -(dr/dy)^-1 dr/dx, and the covariance of the reported [pose; tensions] is

    Sigma = D (dy/dx) Sigma_x (dy/dx)^T D^T,

with Sigma_x the measurement's (:class:`cdpr_fk_ros.robot.NoiseModel`) and D the map from
the solver's unknowns to the reported values (the identity for straight cables; for the
catenary the tensions sqrt(H^2 + V^2)). dr/dy is the residual's Jacobian, dr/dx comes from
the residual's measurement change (:mod:`cdpr_fk_ros.residual`), so the one function
serves both cable models and both estimators. A slack cable far from taut has tension
exactly 0 and no variance.

**Near the slack boundary** that linearization, conditional on the active set, is wrong:
a cable that noise made slack would get sd 0 while its true tension may be as large as
the noise allows, and the other cables' spread would be too small. A cable is near the
boundary when its taut tension tau_i (its tension if held taut; for a slack cable the
negative one that its length row gives, E0 A0 times its ends' shortfall over its length)
lies within NEAR_BOUNDARY standard deviations of 0. Then the covariance is that of a
*truncated Gaussian*:

* the model holds every taut cable and every near-boundary slack cable taut; linearized
  about the estimate, [pose; tensions] is Gaussian, with mean the estimate moved to the
  near slack cables' taut tensions (one Newton step of the model's residual) and covariance
  the model's (dy/dx) Sigma_x (dy/dx)^T;
* a taut cable cannot push: each near-boundary cable's tension is truncated to >= 0, the
  cables in order of nearness, each truncation closed-form and its moments passed on to
  the others by their correlation (one rank-1 update per cable, exact for one cable), and
  the truncations refined together by expectation propagation (:func:`_truncated_gaussian`);
* the reported covariance is the second moment of that distribution about the estimate
  (its covariance plus the outer product of its mean's offset).

This is the distribution of the truth given the estimate when the near-boundary cables
are taut (a tension >= 0, none preferred) and the far slack ones slack. A slack cable's sd
is then the pull it may have if it is taut, not 0; a near-boundary cable that is in fact
slack gets an sd that is conservative. The censored alternative (the estimator's own
output, a tension max(0, tau) with its point mass at 0) puts the truth at 0 N with the
probability that noise makes a cable slack: for a cable of 12 N with an sd of 20 N (20000
draws of one cable), its z-scores have an RMS of 1.6 and reach 56; the truncated model's,
0.86 and 4.

Cost, and when it is paid: only when the covariance is asked for, and beyond the
linearization only when a cable is near the boundary: two more Jacobians, one solve with
m + 6 right-hand sides, and per sweep of expectation propagation (at most EP_SWEEPS) one
rank-1 update of a (6 + m)^2 matrix per near cable. Every near cable is treated, and no
active set is enumerated, so the cost grows with m, not 2^m. Should the model's Jacobian
be singular, the conditional linearization is reported. The catenary keeps every cable
taut (it models no slack cable): no boundary model there.

The residual holds no state (the active set is an argument), so asking for a covariance
never changes what the next solve does. The pose block is in m and rad over [x, y, z, roll,
pitch, yaw] (Euler angles of the package's convention); tensions in N.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import Any, Protocol, TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.special import log_ndtr

from .residual import CableResidual, slack_cables
from .typing_ import ArrayLike, BoolArray, FloatArray

if TYPE_CHECKING:
    from .robot import Robot

#: A cable is near the slack boundary when |tau_i| < NEAR_BOUNDARY sd(tau_i).
NEAR_BOUNDARY = 4.0
#: A tension is not determined by the measurements when its sd exceeds this share of
#: max(tension, m_E g / m) (:func:`undetermined_tensions`).
UNDETERMINED_RATIO = 0.5
#: Expectation propagation over the truncations: at most this many sweeps, ending when
#: no variance changes by more than EP_TOLERANCE of itself in a sweep.
EP_SWEEPS = 10
EP_TOLERANCE = 1e-3


class Solved(Protocol):
    """What the covariance reads of a converged solve (a
    :class:`cdpr_fk_ros.estimator.SolveResult`): ``solution``, the solver's unknowns y
    (ndarray (n,)), and ``taut``, the active set (bool (m,))."""

    @property
    def solution(self) -> Any: ...

    @property
    def taut(self) -> Any: ...


def measurement_jacobian(problem: CableResidual, x: FloatArray, y: FloatArray, target: FloatArray,
                         slack: Sequence[int] = ()) -> FloatArray:
    """dr/dx, shape (rows, m + 6), the cables ``slack`` held slack: the residual is linear
    in the target, and the target in x, so all columns at once."""
    k = len(x)
    old = np.broadcast_to(target, (k, k))
    # The target is linear in x: each unit change moves it by the scale of its entry.
    return problem.measurement_change(old + np.diag(problem.target(np.ones(k))), old,
                                      np.broadcast_to(y, (k, len(y))), slack).T


def _propagation(problem: CableResidual, y: FloatArray, x: FloatArray, target: FloatArray,
                 slack: tuple[int, ...]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """dy/dx, shape (n, m + 6), the cables ``slack`` held slack, and the residual and its
    Jacobian at y."""
    residual, jac = problem.evaluate(y, target, slack)
    return (-np.linalg.solve(jac, measurement_jacobian(problem, x, y, target, slack)),
            residual, jac)


def solution_covariance(problem: CableResidual, result: Solved, x: FloatArray,
                        measurement_covariance: FloatArray, boundary: bool = True) -> FloatArray:
    """Covariance of [pose; tensions] of a converged solution (see the module docstring).

    Parameters
    ----------
    problem : GeometricoStaticResidual or CatenaryResidual
        The estimator's residual (it holds no state: the active set is an argument).
    result : SolveResult
        Converged, with its ``solution`` and ``taut``.
    x : ndarray, shape (m + 6,)
        The measurement [lengths; f; tau] it solves.
    measurement_covariance : ndarray, shape (m + 6, m + 6)
    boundary : bool
        Account for the slack boundary; False: the linearization conditional on the
        active set, always.

    Returns
    -------
    ndarray, shape (6 + m, 6 + m)
    """
    y = result.solution
    target = problem.target(x)
    dy_dx = _propagation(problem, y, x, target, slack_cables(result.taut))[0]
    covariance = None
    if boundary and problem.models_slack:
        try:
            covariance = _truncated_moment(problem, result, x, target, dy_dx,
                                           measurement_covariance)
        except np.linalg.LinAlgError:       # the model's Jacobian is singular
            covariance = None
        if covariance is not None and not np.isfinite(covariance).all():
            covariance = None
    if covariance is None:
        covariance = dy_dx @ measurement_covariance @ dy_dx.T
    d = problem.report_jacobian(y)
    covariance = d @ covariance @ d.T
    return 0.5 * (covariance + covariance.T)


def taut_tensions(problem: CableResidual, result: Solved, x: FloatArray,
                  target: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Each cable's tension if it were taut, N, shape (m,), and its derivatives.

    The tension of a taut cable; for a slack one, the (negative) tension its length row
    gives at the solution's pose. Straight cables (a residual whose active set may hold
    cables slack).

    Parameters
    ----------
    problem : GeometricoStaticResidual
    result : SolveResult
        Converged, with its ``solution`` and ``taut``.
    x : ndarray, shape (m + 6,)
        The measurement it solves.
    target : ndarray, shape (m + 6,), optional
        ``problem.target(x)``, when the caller has it.

    Returns
    -------
    tau : ndarray, shape (m,)
    pose_rate : ndarray, shape (m, 6)
        d tau / d pose at fixed lengths.
    length_rate : ndarray, shape (m, m + 6)
        d tau / dx at fixed pose.
    """
    m = problem.m
    y = result.solution
    target = problem.target(x) if target is None else target
    residual, jac = problem.evaluate(y, target)
    dr_dx = measurement_jacobian(problem, x, y, target)
    # Each length row depends on its own cable's tension only.
    slope = jac[np.arange(m), 6 + np.arange(m)]
    tau = np.where(result.taut, y[6:], y[6:] - residual[:m] / slope)
    return tau, -jac[:m, :6] / slope[:, None], -dr_dx[:m] / slope[:, None]


def _truncated_moment(problem: CableResidual, result: Solved, x: FloatArray, target: FloatArray,
                      dy_dx: FloatArray, measurement_covariance: FloatArray) -> FloatArray | None:
    """Second moment about the estimate of the truncated model (module docstring), of
    the solver's unknowns; None when no cable is near the slack boundary."""
    y = result.solution
    tau, pose_rate, length_rate = taut_tensions(problem, result, x, target)
    rate = pose_rate @ dy_dx[:6] + length_rate
    spread = np.sqrt(np.maximum(np.einsum('ij,jk,ik->i', rate, measurement_covariance,
                                          rate), 0.0))
    near = np.abs(tau) < NEAR_BOUNDARY * spread
    if not near.any():
        return None
    taut = np.asarray(result.taut, dtype=bool)
    model = taut | near
    mean = y.copy()
    if not (model == taut).all():
        dy_dx, residual, jac = _propagation(problem, y, x, target, slack_cables(model))
        # One Newton step from the estimate, on the rows of the cables newly held taut.
        step = np.zeros_like(residual)
        step[:problem.m][model & ~taut] = residual[:problem.m][model & ~taut]
        mean = mean - np.linalg.solve(jac, step)
    covariance = dy_dx @ measurement_covariance @ dy_dx.T
    order = np.flatnonzero(near)
    order = 6 + order[np.argsort(tau[order] / spread[order])]
    mean, covariance = _truncated_gaussian(mean, covariance, order)
    offset = mean - y
    return covariance + np.outer(offset, offset)


def _truncated_gaussian(mean: FloatArray, covariance: FloatArray,
                        components: npt.NDArray[np.intp]) -> tuple[FloatArray, FloatArray]:
    """Moment-matched Gaussian of N(mean, covariance) truncated to the ``components`` >= 0.

    Expectation propagation: each truncation is a site, a Gaussian factor on its component
    whose moments match the truncated cavity's (closed form); the first sweep is assumed-
    density filtering, the next ones refine the sites for the truncations' correlation
    (EP_SWEEPS, EP_TOLERANCE). Every site is log-concave, so its precision is >= 0 and
    the covariance stays positive semi-definite.
    """
    mean, covariance = mean.copy(), covariance.copy()
    precision = np.zeros(len(components))      # the sites' natural parameters
    shift = np.zeros(len(components))
    for _ in range(EP_SWEEPS):
        before = np.diag(covariance).copy()
        for k, j in enumerate(components.tolist()):
            variance = covariance[j, j]
            if not variance > 0.0:
                continue
            # The cavity: the posterior without this site.
            cavity_variance = 1.0 / (1.0 / variance - precision[k])
            cavity_mean = cavity_variance * (mean[j] / variance - shift[k])
            sd = math.sqrt(cavity_variance)
            alpha = -cavity_mean / sd
            # Inverse Mills ratio phi(alpha) / (1 - Phi(alpha)), stable for any alpha.
            ratio = math.exp(-0.5 * alpha * alpha - float(log_ndtr(-alpha))) / \
                math.sqrt(2.0 * math.pi)
            new_mean = cavity_mean + sd * ratio
            new_variance = cavity_variance * max(1.0 - ratio * (ratio - alpha), 1e-12)
            new_precision = max(1.0 / new_variance - 1.0 / cavity_variance, 0.0)
            new_shift = new_mean / new_variance - cavity_mean / cavity_variance
            d_precision, d_shift = new_precision - precision[k], new_shift - shift[k]
            column = covariance[:, j].copy()
            denominator = 1.0 + d_precision * variance
            mean += (d_shift - d_precision * mean[j]) / denominator * column
            covariance -= d_precision / denominator * np.outer(column, column)
            precision[k], shift[k] = new_precision, new_shift
        if np.all(np.abs(np.diag(covariance) - before) <= EP_TOLERANCE * before):
            break
    return mean, covariance


def standard_deviations(covariance: FloatArray) -> FloatArray:
    """One standard deviation of each value, ndarray shape (n,), from a covariance (n, n)."""
    return np.sqrt(np.maximum(np.diag(covariance), 0.0))


def undetermined_tensions(robot: Robot, tensions: ArrayLike, stddevs: ArrayLike,
                          ratio: float = UNDETERMINED_RATIO) -> BoolArray:
    """Cables whose tension the measurements do not determine.

    A tension is undetermined when its standard deviation exceeds ``ratio`` times the
    larger of the tension and the platform's weight share m_E g / m. It happens on a
    redundant robot (m > 6) with stiff cables: the statics W(s) t = w_e fix only 6
    combinations of the m tensions, the other m - 6 (W's null space) only the cables'
    elasticity, t_i = E0 A0 (d_i / l_i - 1), so that a length error dl moves a tension by
    E0 A0 dl / l_i (50 um on a 3 m steel cable of E0 A0 = 1.26 MN: 21 N). Likewise near a
    singular W (cables that nearly meet in a line). The pose is then still well
    determined; the tensions are not.

    Parameters
    ----------
    robot : Robot
    tensions : ndarray, shape (m,)
        N.
    stddevs : ndarray, shape (m,)
        Their standard deviations, N.
    ratio : float

    Returns
    -------
    ndarray of bool, shape (m,)
    """
    share = robot.weight / robot.m
    return np.asarray(stddevs) > ratio * np.maximum(np.asarray(tensions), share)
