"""Uncertainty of a solution: first-order propagation through the solved equations.

At a solution y of r(y, x) = 0 the implicit function theorem gives
dy/dx = -(dr/dy)^-1 dr/dx, and the covariance of the reported [pose; tensions] is

    Sigma = D (dy/dx) Sigma_x (dy/dx)^T D^T,

with Sigma_x the measurement's (:class:`cdpr_fk_ros.robot.NoiseModel`) and D the map from
the solver's unknowns to the reported values (the identity for straight cables; for the
catenary the tensions sqrt(H^2 + V^2)). dr/dy is the residual's Jacobian, dr/dx comes from
the residual's measurement change (:mod:`cdpr_fk_ros.residual`), so the one function
serves both cable models and both estimators. A slack cable's tension is exactly 0 and has
no variance. The pose block is in m and rad over [x, y, z, roll, pitch, yaw] (Euler
angles of the package's convention); tensions in N.
"""

import numpy as np


def solution_covariance(problem, result, x, measurement_covariance):
    """Covariance of [pose; tensions] of a converged solution.

    Parameters
    ----------
    problem : GeometricoStaticResidual or CatenaryResidual
        The estimator's residual.
    result : SolveResult
        Converged, with its ``solution`` and ``taut``.
    x : ndarray, shape (m + 6,)
        The measurement [lengths; f; tau] it solves.
    measurement_covariance : ndarray, shape (m + 6, m + 6)

    Returns
    -------
    ndarray, shape (6 + m, 6 + m)
    """
    y = result.solution
    problem.set_taut(result.taut)
    target = problem.target(x)
    _, jac = problem.evaluate(y, target)
    k = len(x)
    # dr/dx, column by column: the residual is linear in the target, and the target in x.
    moved = np.array([problem.target(x + e) for e in np.eye(k)])
    dr_dx = problem.measurement_change(moved, np.broadcast_to(target, moved.shape),
                                       np.broadcast_to(y, (k, len(y)))).T
    dy_dx = -np.linalg.solve(jac, dr_dx)
    d = problem.report_jacobian(y) @ dy_dx
    covariance = d @ measurement_covariance @ d.T
    return 0.5 * (covariance + covariance.T)


def standard_deviations(covariance):
    """One standard deviation of each value, ndarray shape (n,), from a covariance (n, n)."""
    return np.sqrt(np.maximum(np.diag(covariance), 0.0))
