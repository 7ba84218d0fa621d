"""Levenberg-Marquardt baseline: the paper's lsqnonlin comparison, with scipy.

``scipy.optimize.least_squares(method='lm')`` (MINPACK) on the residual of Eq. (10) with its
analytic Jacobian, warm-started from the previous solution; Table 1 tolerances by default.
"""

import numpy as np
from scipy.optimize import least_squares

from .estimator import Estimator, SolveResult
from .residual import DEFAULT_MU

DEFAULT_TOLERANCE = 1e-8
DEFAULT_MAX_EVALUATIONS = 50000
#: Evaluations allowed from each cold-start seed: a seed that needs more is a bad seed.
COLD_START_EVALUATIONS = 300


class LMEstimator(Estimator):
    """Warm-started Levenberg-Marquardt forward geometrico-static solver.

    Parameters
    ----------
    robot : Robot
    mu : float
        Penalty weight of Eq. (10) (Table 1: 50).
    tolerance : float
        ftol, xtol and gtol of least_squares (Table 1: 1e-8).
    max_evaluations : int
        max_nfev of least_squares (Table 1: 5e4).
    loss_threshold : float
        Largest loss L_hat accepted as converged.
    """

    method = 'lm'

    def __init__(self, robot, mu=DEFAULT_MU, tolerance=DEFAULT_TOLERANCE,
                 max_evaluations=DEFAULT_MAX_EVALUATIONS, loss_threshold=1e-14):
        super().__init__(robot, mu, loss_threshold)
        if not (0 < tolerance < 1):
            raise ValueError(f'tolerance must be in (0, 1), got {tolerance!r}')
        if int(max_evaluations) < 1:
            raise ValueError(f'max_evaluations must be >= 1, got {max_evaluations!r}')
        self.tolerance = float(tolerance)
        self.max_evaluations = int(max_evaluations)

    def _solve_from(self, y0, target, x, warm, slack=(), stamp=None):
        problem = self.problem
        if not np.all(np.isfinite(y0)):
            return SolveResult(y0[:6], y0[6:], np.inf, 0, False, message='seed not finite',
                               solution=y0)
        # The cable states of the last evaluation, handed to the check with the result (it
        # uses them when they are the solution's: the residual compares their key). MINPACK
        # asks for the Jacobian at the point it last evaluated (and least_squares evaluates
        # y0 twice): those states are used again, by their key (y's bytes when they were
        # computed, and the target's lengths), not computed twice.
        last = []
        m = self.robot.m

        def states_at(y, tg, held):
            if last and last[0].key == y.tobytes() + tg[:m].tobytes():
                return last[0]
            states = problem.states(y, tg, held)
            last[:] = [states]
            return states

        def residual(y, tg, held):
            return states_at(y, tg, held).residual

        def jacobian(y, tg, held):
            return problem.jacobian(states_at(y, tg, held))

        fit = least_squares(
            residual, y0, jac=jacobian,
            method='lm', ftol=self.tolerance, xtol=self.tolerance, gtol=self.tolerance,
            max_nfev=self.max_evaluations if warm else min(self.max_evaluations,
                                                           COLD_START_EVALUATIONS),
            args=(target, slack))
        loss = float(fit.fun @ fit.fun)
        y = fit.x
        return SolveResult(
            pose=y[:6], tensions=y[6:], loss=loss,
            iterations=int(fit.njev if fit.njev is not None else fit.nfev),
            converged=bool(fit.status > 0) and self._solved(y, loss),
            message=str(fit.message), solution=y, cable_states=last[0] if last else None)


def solve_lm(robot, lengths, wrench, y0=None, **settings):
    """One LM solve, cold-started unless y0 is given; see :class:`LMEstimator`.

    Returns
    -------
    SolveResult
    """
    estimator = LMEstimator(robot, **settings)
    if y0 is not None:
        estimator.seed(np.asarray(y0, dtype=float))
    return estimator.solve(lengths, wrench)
