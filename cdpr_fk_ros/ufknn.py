"""Unsupervised forward-kinematics neural network, UFKNN (Mishra & Caro, Sect. 6).

The network (Eqs. 11, 18-19) maps the input x = [l_hat_a; w_e] (m + 6) to the output
y = [s; t] (6 + m) through h sigmoid hidden units,

    y = offset + scale * (V sigma(W x_n + B)),    x_n = (x - x_ref) / x_scale,

and is trained without labels on the homogenized loss L_hat = |r(y)|^2 of Eq. (10), with
the analytic back-propagation of Eqs. (12-22). Its weights carry over from one measurement
to the next: that is the warm start. Two training rules:

* ``ufknn_paper``, the paper's recipe: no output scaling (offset 0, scale 1), the input
  x = [l_hat; f; tau / r] as the paper's (homogenized torque), plain gradient descent
  W <- W - alpha dL/dW (Eqs. 15-17) until L_hat < 1e-4. Its initial W is divided per
  input by the input's typical size, so that its sigmoids do not start saturated.
* ``ufknn``, the same network and loss with input/output scaling and a second-order weight
  update: each update is the smallest change of the weights (W, B, V) whose linearized
  effect on y is a (damped) Newton step of the loss. With the network's tangent kernel
  K = dy/dtheta dy/dtheta^T (an (6+m) x (6+m) matrix, in closed form below), that change
  is dtheta = dy/dtheta^T K^-1 dy, back-propagated exactly like Eqs. (20-22). A warm
  solve starts with a continuation predictor (the network moved to the extrapolation of
  the last solutions), and stops when L_hat <= 1e-12 and the remaining error, estimated
  by the Newton step, is within 1e-9 m, 1e-9 rad and 1e-6 N (see ``_newton``).

The network's own output for a new input, before any update there, is returned as
``SolveResult.prediction``: the report compares it with reusing the previous solution.
"""

import contextlib
from dataclasses import dataclass
import itertools
import math
import operator

import numpy as np
from scipy.linalg.blas import dger
from scipy.linalg.lapack import dgesv, dgetrf, dgetrs, dpotrf, dpotrs
from scipy.special import expit

from .equilibrium import potential_energy, relax
from .estimator import Estimator, SAME_EQUILIBRIUM, SolveResult, Start
from .kinematics import statics_tensions
from .learned import LEARNED_ITERATIONS, LearnedSites
from .lm import LMEstimator
from .residual import DEFAULT_MU
from .robot import robot_fingerprint

PAPER_THRESHOLD = 1e-4
PAPER_ALPHA = 1e-5
DEFAULT_HIDDEN = 64
#: A warm solve whose measurement changed by more than this many times the largest step
#: of the predictor's history (per second, with stamps) starts a new segment.
JUMP_FACTOR = 4.0
#: A hidden unit is saturated when its activation is within this of 0 or 1 (|z| >= 3.9:
#: its slope is below 8 % of the sigmoid's largest, so its weights barely learn).
SATURATION = 0.02
#: The warm network is re-anchored (see UFKNNEstimator._anchor) when more than this share
#: of its hidden units is saturated at a solution ...
SATURATED_SHARE = 0.25
#: ... and, within a solve, when the corrector has taken this many updates.
ANCHOR_ITERATIONS = 10
#: The predictor's candidates (each extrapolation order, and the learned map's) are scored
#: on every SCORE_EVERY-th predicted solve only (see UFKNNEstimator._score_candidates):
#: scoring solves one more linear system per order, as much work as the rest of a
#: converged warm solve's bookkeeping, and the scores change slowly.
SCORE_EVERY = 4
#: A score is an exponential mean of the log error: each new error weighs this much (the
#: last few scorings, about 1 / SCORE_SMOOTHING, make it).
SCORE_SMOOTHING = 0.3
#: Added to an error before its log, so that an exact prediction scores finitely.
SCORE_FLOOR = 1e-30
#: A learned map that just served a cold start starts this far (log error) below the best
#: order's score: the warm solves take its candidate first, until the scores say otherwise.
LEARNED_HEAD_START = 1.0
#: The corrector keeps its Jacobian (chord steps) while each update lowers the loss by at
#: least this factor (a hundredfold, as Newton's steps do near a root); otherwise the
#: Jacobian is evaluated afresh at the next update.
CHORD_DECREASE = 1e-2
#: The corrector's Levenberg-Marquardt damping, once even a fresh Newton step failed to
#: lower the loss: it starts at FIRST_DAMPING, grows DAMPING_INCREASE-fold at each failed
#: update (beyond MAX_DAMPING the solve gives up), and shrinks DAMPING_DECREASE-fold at
#: each successful one, until at or below MIN_DAMPING it is dropped (Newton steps again);
#: a damped step uses at least MIN_DAMPING.
FIRST_DAMPING = 1e-3
DAMPING_INCREASE = 10.0
DAMPING_DECREASE = 0.1
MIN_DAMPING = 1e-6
MAX_DAMPING = 1e12
#: From a seed (not a warm start), a full step may leap to another root of the equations
#: (an unstable equilibrium): an update moves the platform at most COLD_STEP_POSITION (m)
#: along each axis and turns it at most COLD_STEP_ANGLE (rad) per Euler angle.
COLD_STEP_POSITION = 0.05
COLD_STEP_ANGLE = 0.1
#: Solves over which the diagnostics' iteration averages are taken (exponential means).
RECENT_SOLVES, BASELINE_SOLVES = 50, 1000
# Polynomial extrapolation one step ahead from the last n equally spaced samples, newest
# first: y_next = sum_k (-1)^(k+1) C(n, k) y_k, exact for polynomials of degree n - 1.
# Row n - 1 holds the coefficients for n samples.
_EXTRAPOLATION = np.array([[(-1.0) ** (k + 1) * math.comb(n, k) if k <= n else 0.0
                            for k in range(1, 7)] for n in range(1, 7)])
# Its leading k x k blocks (views), by k: the weights of up to k samples.
_LEADING = [_EXTRAPOLATION[:k, :k] for k in range(len(_EXTRAPOLATION) + 1)]


def extrapolation_weights(times, t):
    """Weights of the predictor's extrapolations to stamp t from samples at ``times``.

    Stamps are counted in steps of the history's (lower) median spacing and rounded: jitter
    leaves the samples one step apart (:data:`_EXTRAPOLATION`, evenly spaced), while
    skipped measurements make a gap of several steps. Across a gap the polynomials are
    evaluated at the true step counts, and only the orders 1 and 2 are offered: a high
    order amplifies noise by the gap to its power.

    Parameters
    ----------
    times : sequence of float, length k
        Stamps of the samples, newest first, s.
    t : float
        Stamp of the measurement to predict, s.

    Returns
    -------
    ndarray, shape (k, k), lower triangular
        Row n - 1: the weights of the polynomial through the n newest samples.
    """
    k = len(times)
    steps = sorted(times[j] - times[j + 1] for j in range(k - 1))
    step = steps[(len(steps) - 1) // 2] if steps else 0.0      # the lower median
    if not step > 0:
        return _EXTRAPOLATION[:k, :k]
    counts = [round((t - time) / step) for time in times]
    if counts == list(range(1, k + 1)):
        return _EXTRAPOLATION[:k, :k]
    if counts[0] < 1 or any(a >= b for a, b in zip(counts, counts[1:])):
        return _EXTRAPOLATION[:1, :1]          # out of order: the newest sample alone
    positions = -np.array(counts, dtype=float)      # the samples' places, t at 0
    diff = positions[:, None] - positions[None, :]
    np.fill_diagonal(diff, 1.0)
    ratios = -positions[None, :] / diff
    np.fill_diagonal(ratios, 1.0)
    weights = np.tril(np.cumprod(ratios, axis=1).T)
    if counts[0] > 1:
        weights[2:] = weights[1]
    return weights


class Network:
    """Two-layer sigmoid network y = offset + scale * V sigma(W x_n + B) (Eq. 18).

    Parameters
    ----------
    n_in, n_out : int
        m + 6 and 6 + m.
    hidden : int
        h, number of sigmoid units.
    rng : numpy.random.Generator
        For the initial input weights W ~ N(0, 1/n_in); B and V start at 0.
    """

    def __init__(self, n_in, n_out, hidden, rng):
        # [W B] in one array: the bias is the weight of a constant input 1 (x_n[-1] below).
        self._weights_and_bias = np.zeros((hidden, n_in + 1))
        self.weights = self._weights_and_bias[:, :n_in]                           # W
        self.bias = self._weights_and_bias[:, n_in]                               # B
        self.weights[...] = rng.normal(0.0, 1.0 / math.sqrt(n_in), (hidden, n_in))
        self.output = np.zeros((n_out, hidden))                                   # V
        self._output_t = self.output.T       # V^T, Fortran-ordered: BLAS updates it in place
        self.x_ref = np.zeros(n_in)
        self.x_scale = np.ones(n_in)
        self.offset = np.zeros(n_out)
        self.scale = np.ones(n_out)
        self._scale_outer = np.ones((n_out, n_out))

    def set_scale(self, scale):
        """Set the output scale (per output, in y's units)."""
        self.scale[:] = scale
        self._scale_outer[:] = np.outer(self.scale, self.scale)

    def state(self):
        """All arrays, for saving (names are the keys of the weights file)."""
        return {'W': self.weights, 'B': self.bias, 'V': self.output, 'x_ref': self.x_ref,
                'x_scale': self.x_scale, 'offset': self.offset, 'scale': self.scale}

    def load_state(self, arrays):
        """Copy arrays saved by :meth:`state`, checking their shapes."""
        for key, current in self.state().items():
            value = np.asarray(arrays[key], dtype=float)
            if value.shape != current.shape:
                raise ValueError(f'weights file: {key} has shape {value.shape}, '
                                 f'expected {current.shape}')
            if not np.all(np.isfinite(value)):
                raise ValueError(f'weights file: {key} is not finite')
            current[...] = value
        self.set_scale(self.scale)

    def copy_weights(self):
        """(W, B, V) copies, to undo a rejected update."""
        return self._weights_and_bias.copy(), self.output.copy()

    def restore_weights(self, saved):
        """Undo: put back what :meth:`copy_weights` returned."""
        self._weights_and_bias[...], self.output[...] = saved

    def normalize(self, x):
        """x_n = [(x - x_ref) / x_scale; 1], ndarray shape (n_in + 1,) (a new array)."""
        xn = np.empty(len(self.x_ref) + 1)
        inputs = xn[:-1]
        np.subtract(x, self.x_ref, inputs)          # out by position: cheaper
        np.divide(inputs, self.x_scale, inputs)
        xn[-1] = 1.0
        return xn

    def forward(self, xn):
        """Hidden activations sigma and output y for a normalized input (Eqs. 18-19).

        ``xn`` is one input, shape (n_in + 1,), or a batch, shape (N, n_in + 1).
        """
        if xn.ndim == 1:
            # One input (per message): matrix-vector products (ndarray.dot: the same BLAS
            # product as @, with less of its dispatch), the output made in place.
            hidden = expit(self._weights_and_bias.dot(xn))
            y = self.output.dot(hidden)
            y *= self.scale
            y += self.offset
            return hidden, y
        hidden = expit(xn @ self._weights_and_bias.T)
        return hidden, self.offset + self.scale * (hidden @ self.output.T)

    def copy(self):
        """An independent network with the same arrays."""
        n_out, hidden = self.output.shape
        twin = Network(len(self.x_ref), n_out, hidden, np.random.default_rng(0))
        twin.load_state(self.state())
        return twin

    def backpropagate(self, xn, hidden, grad_y, rate):
        """theta <- theta - rate * dy/dtheta^T grad_y for W, B, V (Eqs. 15-17, 20-22).

        With grad_y = dL/dy this is the paper's gradient-descent update.
        """
        gz = self.scale * grad_y if rate == 1.0 else (rate * self.scale) * grad_y
        gh = (self.output.T @ gz) * (hidden * (1.0 - hidden))
        self.output -= gz[:, None] * hidden
        self._weights_and_bias -= gh[:, None] * xn

    def shift_output(self, hidden, dy):
        """Move y by exactly dy with the smallest change of V alone (W, B unchanged).

        V += (dy / scale) sigma^T / |sigma|^2, one BLAS rank-1 update (in place on V^T,
        which is Fortran-ordered; per message).
        """
        # dger(alpha, x, y, incx, incy, a, overwrite_x, overwrite_y, overwrite_a), by position
        # (f2py parses keywords at several times the cost of the update itself).
        updated = dger(1.0 / hidden.dot(hidden), hidden, dy / self.scale, 1, 1, self._output_t,
                       1, 1, 1)
        if updated is not self._output_t:           # not in place after all: copy it back
            self._output_t[...] = updated

    def tangent_kernel(self, xn, hidden):
        """K = dy/dtheta dy/dtheta^T at one input, ndarray shape (n_out, n_out).

        dy_u/dV(k, j) = scale_u delta_uk sigma_j and dy_u/dW(j, i) = scale_u V(u, j)
        sigma'_j x_i (dB: x_i = 1) give K = S (|sigma|^2 I + (|x|^2 + 1) V D V^T) S with
        D = diag(sigma'^2), S = diag(scale).
        """
        slope = hidden * (1.0 - hidden)
        slope *= slope * (xn @ xn)                  # |x_n|^2 includes the bias input 1
        kernel = (self.output * slope) @ self.output.T
        kernel.flat[::len(kernel) + 1] += hidden @ hidden
        kernel *= self._scale_outer
        return kernel


def _check_settings(hidden, alpha, max_iterations, tolerances):
    """Refuse UFKNNEstimator settings out of range (ValueError, naming the setting)."""
    if int(hidden) < 1:
        raise ValueError(f'hidden must be >= 1, got {hidden!r}')
    if not (alpha > 0 and math.isfinite(alpha)):
        raise ValueError(f'alpha must be finite and > 0, got {alpha!r}')
    if int(max_iterations) < 1:
        raise ValueError(f'max_iterations must be >= 1, got {max_iterations!r}')
    if not all(t > 0 and math.isfinite(t) for t in tolerances):
        raise ValueError(f'tolerances must be finite and > 0, got {tolerances!r}')


def _damped_step(jac, residual, damping):
    """The Levenberg-Marquardt step (J^T J + damping diag(J^T J)) dy = J^T r."""
    lhs = jac.T @ jac
    lhs.flat[::len(lhs) + 1] *= 1.0 + damping
    return dgesv(lhs, jac.T @ residual)[2]


def _bounded_step(step):
    """``step`` scaled down to move at most COLD_STEP_POSITION (m) and COLD_STEP_ANGLE
    (rad) per component."""
    return step / max(1.0, np.abs(step[:3]).max() / COLD_STEP_POSITION,
                      np.abs(step[3:6]).max() / COLD_STEP_ANGLE)


@dataclass(slots=True)
class _Iterate:
    """The point of one UFKNN solve: the network's normalized input ``xn`` (shape
    (n_in + 1,)) and hidden activations there, its output ``y`` (6 + m), the cable states
    at y with their ``residual`` and ``loss`` (``known``: evaluated at this y and not used
    for a Jacobian yet), the weight updates so far, and the Cholesky factor of the tangent
    kernel at xn once computed (None: not yet).

    And what the predictor leaves for the end of the solve (UFKNNEstimator._converged):
    its ``candidates`` (one [y; target] row per extrapolation order, shape (k, 6 + m +
    m + 6), or None), the ``learned_candidate`` ([y; target], or None), the target's
    ``change`` from the newest sample (homogenized, when _jumped measured it) and whether
    this solve starts a ``new_segment``."""

    xn: np.ndarray
    hidden: np.ndarray
    y: np.ndarray
    states: object = None
    residual: object = None
    loss: float = math.nan
    known: bool = False
    iterations: int = 0
    kernel: object = None
    candidates: object = None
    learned_candidate: object = None
    change: object = None
    new_segment: bool = False

    def evaluate(self, problem, target, slack):
        """The cable states, residual and loss at y."""
        self.states = problem.states(self.y, target, slack)
        self.residual = self.states.residual
        self.loss = self.residual.dot(self.residual)
        self.known = True


class UFKNNEstimator(Estimator):
    """Warm-started UFKNN forward geometrico-static estimator.

    Parameters
    ----------
    robot : Robot
    mode : {'ufknn', 'ufknn_paper'}
        Training rule (see the module docstring).
    mu : float
        Penalty weight of Eq. (10) (Table 1: 50).
    hidden : int
        h (Table 1: 64).
    alpha : float
        Learning rate of ``ufknn_paper`` (Table 1: 1e-5).
    loss_threshold : float, optional
        Stop and accept at L_hat <= this (default 1e-4 for ufknn_paper, 1e-12 for ufknn).
    max_iterations : int, optional
        Weight updates allowed per solve (default 100000 for ufknn_paper, 30 for ufknn).
    seed : int
        Seed of the initial weights (solves are deterministic).
    predictor : bool
        ``ufknn`` only: start each warm solve with the continuation predictor (see
        :meth:`_newton`); without it the first update starts from the network's output.
    position_tolerance, orientation_tolerance, tension_tolerance : float
        ``ufknn`` only: converged also requires the remaining error, estimated by the
        Newton step, within these (m, rad, N).
    """

    def __init__(self, robot, mode='ufknn', mu=DEFAULT_MU, hidden=DEFAULT_HIDDEN,
                 alpha=PAPER_ALPHA, loss_threshold=None, max_iterations=None, seed=0,
                 predictor=True, position_tolerance=1e-9, orientation_tolerance=1e-9,
                 tension_tolerance=1e-6):
        if mode not in ('ufknn', 'ufknn_paper'):
            raise ValueError(f"mode must be 'ufknn' or 'ufknn_paper', got {mode!r}")
        paper = mode == 'ufknn_paper'
        if paper and robot.cable_model != 'elastic':
            raise ValueError('ufknn_paper solves the straight elastic model only (the '
                             f"paper's); robot.cable_model is {robot.cable_model}: use ufknn")
        if loss_threshold is None:
            loss_threshold = PAPER_THRESHOLD if paper else 1e-12
        super().__init__(robot, mu, loss_threshold)
        if max_iterations is None:
            max_iterations = 100000 if paper else 30
        tolerances = (position_tolerance, orientation_tolerance, tension_tolerance)
        _check_settings(hidden, alpha, max_iterations, tolerances)
        n_out = self.problem.n_unknowns
        self.tolerances = np.repeat(tolerances, [3, 3, n_out - 6]).astype(float)
        self.method = mode
        self.paper = paper
        self.hidden = int(hidden)
        self.alpha = float(alpha)
        self.max_iterations = int(max_iterations)
        self.seed_value = int(seed)
        self.predictor = bool(predictor)
        self.net = self._initial_network()
        # The state a fresh start has: what reset() and re-anchoring return to.
        self._fresh = {key: value.copy() for key, value in self.net.state().items()}
        self._init_learned()
        self._init_warm_state()

    def _initial_network(self):
        """The network before any solve: random W, zero B and V, and the input and output
        scaling of the mode."""
        robot, n_out = self.robot, self.problem.n_unknowns
        net = Network(robot.m + 6, n_out, self.hidden, np.random.default_rng(self.seed_value))
        if not self.paper:
            net.x_scale[:] = np.concatenate([
                np.full(robot.m, robot.characteristic_length),
                np.full(3, robot.weight), np.full(3, robot.weight * robot.characteristic_length)])
            net.set_scale(np.concatenate([
                np.full(3, robot.characteristic_length), np.ones(3),
                np.full(n_out - 6, robot.weight / robot.m)]))
            return net
        # The paper's input w_e is homogenized: [f; tau / r] (Eq. 4), so the torques
        # enter divided by r. Its unscaled inputs (lengths of metres, |f_z| = m_E g of
        # tens of newtons) put W ~ N(0, 1/n) sigmoids deep in saturation (40-60 % of
        # them on the paper's robot): each input's column starts divided by its typical
        # size instead (the frame's half-width for lengths, m_E g for the wrench), so
        # that the units start where they can learn. The rule itself is the paper's.
        net.x_scale[robot.m + 3:] = robot.characteristic_length
        spread = np.linalg.norm(robot.exit_points - robot.exit_points.mean(axis=0),
                                axis=1).mean()
        net.weights /= np.concatenate([np.full(robot.m, max(1.0, spread)),
                                       np.full(6, max(1.0, robot.weight))])
        return net

    def _init_learned(self):
        """No learned map yet, and the learned cold starts' counters at 0."""
        # The map a trainer learned (cdpr_fk_ros.train): a Network of its own, apart from
        # the weights the warm solves move. A cold solve starts from its prediction.
        self.learned = None
        self.learned_workspace = ''
        # Where the trainer met several equilibria (LearnedSites), and the learned cold
        # starts' counts (the node's diagnostics read them; see cdpr_fk_ros.learned).
        self.learned_sites = None
        # The robot a learned map was trained for, once the platform has changed since.
        self._learned_for = None
        self.learned_cold_starts = 0
        self.learned_fallbacks = 0
        self.learned_seed_checks = 0
        self.learned_descents = 0
        self._learned_score = 0.0                # log error of late, like _scores

    def _init_warm_state(self):
        """What the warm solves carry: the predictor's history, its scores, the counters."""
        n_out, n_in = self.problem.n_unknowns, self.robot.m + 6
        self._stash = None
        self._saturated = 0.0
        self._last_x = None
        self.counters = dict.fromkeys(('solves', 'segments', 'anchors'), 0)
        self._iterations = [math.nan, math.nan]          # recent and baseline means
        self.trained = False
        self._pending_seed = None
        self._factors = None
        self._solves = 0
        # The last solutions and targets, newest first, for the predictor.
        self._history = np.zeros((len(_EXTRAPOLATION), n_out + n_in))
        # Views of it (the history moves in place): the newest sample's y and target, and
        # the one before's target.
        self._newest = self._history[0, :n_out], self._history[0, n_out:]
        self._previous_target = self._history[1, n_out:]
        # Their stamps, s (NaN: none), as floats (a list: per message it moves by one).
        self._times = [0.0] * len(_EXTRAPOLATION)
        self._count = 0
        self._rates = []            # per step of the history, newest first (see _jumped)
        # Predictor order (samples used) and how well each order did of late (log error).
        self._order = 1
        self._scores = np.zeros(len(_EXTRAPOLATION))
        self._lm = None

    # -- warm start -------------------------------------------------------------------

    def reset(self):
        """Forget the warm start and return to the state a fresh start has: the initial
        weights (a learned map stays, for the next cold start), no predictor history."""
        super().reset()
        self.net.load_state(self._fresh)
        self.trained = False
        self._pending_seed = self._factors = self._last_x = None
        self._count = self._solves = 0
        self._order = 1
        self._scores[:] = 0.0
        self._learned_score = 0.0
        self._saturated = 0.0

    def solve(self, lengths, wrench, stamp=None, readings=None):
        result = super().solve(lengths, wrench, stamp, readings)
        if not result.input_error:
            self.counters['solves'] += 1
            for k, solves in enumerate((RECENT_SOLVES, BASELINE_SOLVES)):
                mean = self._iterations[k]
                self._iterations[k] = result.iterations if math.isnan(mean) else \
                    mean + (result.iterations - mean) / min(solves, self.counters['solves'])
        return result

    solve.__doc__ = Estimator.solve.__doc__

    def health(self):
        """The warm network's health, for diagnostics.

        Returns
        -------
        dict
            ``saturated_share``: share of hidden units saturated (activation within
            SATURATION of 0 or 1) at the input of the last solution whose corrector moved
            the weights (before any re-anchoring there); ``iterations_recent`` and
            ``iterations_baseline``: mean iterations per solve over about the last
            RECENT_SOLVES and BASELINE_SOLVES solves (their ratio is the trend: above 1,
            solves are getting harder); the counters: ``solves``, ``segments`` (jumps
            treated as a new segment), ``anchors`` (re-anchorings of the warm network),
            ``learned_starts`` (cold starts from the learned map), ``learned_descents``
            (of those, the ones that went on to the energy descent), ``learned_fallbacks`` (the
            ones that fell back to the seed search) and ``learned_seed_checks`` (the ones
            the seeds checked, where the trainer met several equilibria).
        """
        recent, baseline = self._iterations
        return {'saturated_share': self._saturated, 'iterations_recent': recent,
                'iterations_baseline': baseline, **self.counters,
                'learned_starts': self.learned_cold_starts,
                'learned_descents': self.learned_descents,
                'learned_fallbacks': self.learned_fallbacks,
                'learned_seed_checks': self.learned_seed_checks}

    def seed(self, y):
        """Make the network output y for the next input (warm start from a known solution):
        the solver's unknowns for it (for the catenary [pose; H; V], not y itself)."""
        super().seed(y)
        self._pending_seed = self.last.copy()

    def save(self, filename, workspace=None):
        """Save the weights and the warm start to an ``.npz`` file (no pickle).

        With a learned map (:mod:`cdpr_fk_ros.train`) the learned weights are saved, with
        the robot they were trained for and ``workspace`` (a description, text); else the
        current ones, which a restarted node resumes from.
        """
        if not self.trained:
            raise ValueError('nothing learned yet: solve at least one measurement first')
        extra = {}
        state = self.net.state()
        if not self.paper and self._last_x is not None and self.last is not None and \
                len(self.last) == self.problem.n_unknowns:
            # Never the carried weights, which may have drifted: the fresh network,
            # anchored at the last solution (the same output there, so a restart is warm).
            state = dict(self._fresh, x_ref=self._last_x, offset=self.last)
        if self.learned is not None:
            state = self.learned.state()
            self.learned_workspace = workspace or self.learned_workspace
            trained_for = self._learned_for or robot_fingerprint(self.robot)
            extra = {'trained_for': np.array(trained_for),
                     'workspace': np.array(self.learned_workspace)}
            if self.learned_sites is not None:
                extra.update(self.learned_sites.arrays())
        last = self.last if self.last is not None else np.full(self.problem.n_unknowns,
                                                               np.nan)
        np.savez(filename, method=np.array(self.method), hidden=np.array(self.hidden),
                 m=np.array(self.robot.m), last=last, **state, **extra)

    def load(self, filename):
        """Load weights saved by :meth:`save` (``allow_pickle=False``); checks they fit.

        Raises
        ------
        ValueError
            When the file is for another size, method, or (a learned map) another robot or
            cable model.
        """
        with np.load(filename, allow_pickle=False) as data:
            if int(data['m']) != self.robot.m or int(data['hidden']) != self.hidden:
                raise ValueError(
                    f'weights file {filename}: m = {int(data["m"])}, h = {int(data["hidden"])}'
                    f'; this estimator has m = {self.robot.m}, h = {self.hidden}')
            if str(data['method']) != self.method:
                raise ValueError(f'weights file {filename} is for {str(data["method"])}, '
                                 f'not {self.method}')
            learned = 'trained_for' in data.files
            if learned and str(data['trained_for']) != robot_fingerprint(self.robot):
                raise ValueError(f'weights file {filename} was trained for another robot or '
                                 f'cable model: {str(data["trained_for"])}')
            self.net.load_state(data)
            last = np.array(data['last'], dtype=float)
            self.last = last if np.isfinite(last).all() else None
            workspace = str(data['workspace']) if 'workspace' in data.files else ''
            sites = None
            if learned and 'sites' in data.files:
                sites = LearnedSites(data['sites'], data['sites_multiple'], self.net.x_ref,
                                     self.net.x_scale)
        self.trained = True
        self._factors, self._count = None, 0
        if learned:
            self.learned = self.net.copy()
            self.learned_workspace = workspace
            self.learned_sites = sites
            self._learned_for = None

    # -- the trainer's (cdpr_fk_ros.train) ------------------------------------------------

    def fresh_network(self):
        """A network for a trainer to fit: an independent copy of the one a fresh start has
        (what :meth:`reset` returns to); the estimator's own networks are not touched."""
        n_out, hidden = self.net.output.shape
        net = Network(len(self.net.x_ref), n_out, hidden, np.random.default_rng(0))
        net.load_state(self._fresh)
        return net

    def adopt_learned_map(self, net, inputs, multiple):
        """Make the trained network ``net`` (a :class:`Network` of this estimator's sizes)
        the learned map, which cold solves start from (:mod:`cdpr_fk_ros.learned`); the
        warm network starts from it too, as after loading its weights file, and the warm
        start is forgotten.

        Parameters
        ----------
        net : Network
        inputs : array_like, shape (N, m + 6)
            The measurements it was trained on, [lengths; wrench], m, N and N m.
        multiple : array_like of bool, shape (N,)
            True where the trainer met several stable, plausible equilibria.
        """
        self.net.load_state(net.state())
        self.trained = True
        self.last = None
        self.learned = self.net.copy()
        self.learned_sites = LearnedSites(inputs, multiple, self.net.x_ref, self.net.x_scale)

    @contextlib.contextmanager
    def learned_map_set_aside(self):
        """A context in which the estimator has no learned map (cold starts from the seeds
        alone, as a trainer's labels need); the map is back after it."""
        learned, self.learned = self.learned, None
        try:
            yield self
        finally:
            self.learned = learned

    # -- solving ----------------------------------------------------------------------

    def _solve_from(self, y0, target, x, warm, slack=(), stamp=None):
        pending = self._pending_seed
        if not warm or not self.trained or pending is not None:
            self._fit_output(x, y0 if pending is None else pending)
            self._pending_seed = None
        saved = self.net.copy_weights()
        self._stash = None
        result, result.prediction = self._train(x, target, warm, slack, stamp)
        if not result.converged:
            # Never carry weights that failed into the next message.
            if self._stash is not None:
                self.net.load_state(self._stash)
            else:
                self.net.restore_weights(saved)
        elif not self.paper:
            self._last_x = x
        return result

    def _anchor(self, x, y, learned=False):
        """Re-anchor the warm network to output y at x: a fresh fit (:meth:`_fresh_fit`),
        or with ``learned`` the learned map, when there is one, moved to y.

        The network only carries the warm start from one measurement to the next (the
        predictor has its own history), so this loses nothing; it undoes the drift that
        weight updates along a path accumulate, which pushes the hidden units into
        saturation, where the updates no longer realize the corrector's steps.
        Returns the normalized input and hidden activations at x.
        """
        net = self.net
        if self._stash is None:
            self._stash = {key: value.copy() for key, value in net.state().items()}
        self.counters['anchors'] += 1
        if learned and self.learned is not None:
            net.load_state(self.learned.state())
            xn = net.normalize(x)
            hidden, output = net.forward(xn)
            net.shift_output(hidden, y - output)
            return xn, hidden
        self._fresh_fit(x, y)
        xn = net.normalize(x)
        return xn, net.forward(xn)[0]

    def _fresh_fit(self, x, y):
        """The reference weights W, B (the learned map's features if there is one, else
        the initial ones), with V = 0 and the offset y: the network outputs y at x."""
        net = self.net
        net.load_state(self._fresh if self.learned is None else self.learned.state())
        net.x_ref[:] = x
        net.offset[:] = y
        net.output[:] = 0.0

    def _fit_output(self, x, y):
        """Set the network so that it outputs y at x: first weights, or a re-seed."""
        net = self.net
        if not self.paper:
            self._fresh_fit(x, y)
            self._factors = None
            self._count = 0
        else:
            hidden, _ = net.forward(net.normalize(x))
            net.output[:] = np.outer(y, hidden) / (hidden @ hidden)
        self.trained = True

    def _finish(self, states, iterations, message, loss=None):
        """The SolveResult of the y of ``states`` (its cable states, for the check and the
        tensions); ``loss``, when given, is its residual @ residual."""
        y, residual = states.y, states.residual
        loss = float(residual.dot(residual) if loss is None else loss)
        # pose, tensions, loss, iterations and converged by position (cheaper).
        return SolveResult(y[:6], y[6:], loss, iterations, self._solved(y, loss),
                           message=message, solution=y, cable_states=states)

    def _newton(self, x, target, warm, slack, stamp):
        """Second-order weight updates: Newton steps on y realized in weight space.

        Each corrector update chooses a step dy of the output, then changes the weights by
        the smallest amount whose first-order effect on y is dy: dtheta = dy/dtheta^T K^-1
        dy with the tangent kernel K (factorized once per measurement, when first needed).
        A warm solve starts with the predictor (:meth:`_predict`, with the learned map's
        candidate, :meth:`_learned_goal`), which may already be within tolerance; the
        corrector (:meth:`_correct`) goes on from there.
        Stop: when the loss is below threshold and the Newton step J^-1 r, the estimate
        of the remaining error, is within the tolerances in m, rad and N.

        Returns
        -------
        (SolveResult, ndarray shape (6 + m,))
            The result, and the network's own output at x before any update (its
            prediction).
        """
        xn = self.net.normalize(x)
        hidden, y = self.net.forward(xn)
        point = _Iterate(xn, hidden, y)
        # A jump (a re-home, a loop's return, a stream resumed elsewhere): the history
        # belongs to another segment, and extrapolating across the jump would predict
        # nonsense for the next few measurements. Only the newest sample is used now, and
        # the history restarts at this solution (see _converged). With a learned map its
        # candidate is the predictor's answer to a jump (when it has scored better).
        point.new_segment = warm and self._count > 1 and self.learned is None and \
            self._jumped(point, target, stamp)
        if point.new_segment:
            self._count = 1
            self.counters['segments'] += 1
        if warm and self._factors is not None and self.predictor and self._count:
            result = self._predict(point, x, target, slack, stamp)
            if result is not None:
                return result, y
        return self._correct(point, x, target, warm, slack, stamp), y

    def _predict(self, point, x, target, slack, stamp):
        """The predictor: move ``point`` (an :class:`_Iterate`) to the point that continues
        the last solutions along the path.

        That is the polynomial extrapolation Y_c of up to six past solutions (of the order
        that has predicted best of late, or the learned map's candidate), corrected to
        first order for the measurement's departure from the extrapolated input T_c, i.e.
        y_goal = Y_c - J^-1 (T - T_c), with the previous measurement's Jacobian. It moves
        the output layer alone, which realizes the step exactly (y is linear in V). On a
        densely sampled path the prediction may already be within tolerance: that is
        checked with the previous Jacobian, and then the converged result is returned;
        else None, and the residual there is the corrector's first.
        """
        # Extrapolations of every order the history allows; the one that has predicted
        # best of late is used (high orders for smooth dense paths, low ones for noise).
        count = self._count
        times = None if stamp is None else self._times[:count]
        if times is None or not all(map(math.isfinite, times)):
            weights = _LEADING[count]                     # no stamps: evenly spaced
        else:
            weights = extrapolation_weights(times, stamp)
        count = len(weights)
        point.candidates = weights.dot(self._history[:count])
        past = point.candidates[min(self._order, count) - 1]
        if self.learned is not None:
            past = self._learned_goal(point, x, target, count, past)
        y = point.y
        n = len(y)
        # y_goal - y = (Y_c - y) - J^-1 (T - T_c); the output layer alone moves y there
        # exactly (y is linear in V), so no tangent kernel is needed for this step.
        goal = past[:n]
        step = (goal - y) - dgetrs(*self._factors, self.problem.measurement_change(
            target, past[n:], goal, slack))[0]
        self.net.shift_output(point.hidden, step)
        point.y = y + step
        point.iterations = 1
        self._solves += 1
        point.evaluate(self.problem, target, slack)
        if point.loss <= self.loss_threshold:
            step = dgetrs(*self._factors, point.residual)[0]
            if self._within_tolerances(step):
                # The predictor extrapolates the history: give it the step-refined point.
                return self._converged(point, target, True, point.y - step, slack, stamp)
        return None

    def _learned_goal(self, point, x, target, count, past):
        """The learned candidate: the learned map's output at x, with the target, is the
        predictor's goal instead of the extrapolation ``past`` (that of the best of the
        ``count`` orders) when it has predicted better of late (a sparse or jumpy path).
        It is evaluated then, and on the solves that score the candidates (every
        SCORE_EVERY-th, :meth:`_score_candidates`). Returns the goal, [y; target]."""
        better = self._learned_score < self._scores[min(self._order, count) - 1]
        if better or (self._solves + 1) % SCORE_EVERY == 0:
            learned = self.learned
            point.learned_candidate = np.concatenate([
                learned.forward(learned.normalize(x))[1], target])
            if better:
                return point.learned_candidate
        return past

    def _correct(self, point, x, target, warm, slack, stamp):
        """The corrector, from ``point`` (an :class:`_Iterate`; its residual known when the
        predictor moved it).

        The Jacobian J = dr/dy is evaluated at the point and Newton steps dy = -J^-1 r are
        taken with it (chord steps) while the loss falls by CHORD_DECREASE per step;
        otherwise it is evaluated afresh, and if even a fresh step fails the steps are
        damped (Levenberg-Marquardt, :func:`_damped_step`) until one lowers the loss. From a
        seed (not ``warm``) each step is bounded (:func:`_bounded_step`). Each step is
        realized in weight space by :meth:`_update`. Returns the SolveResult.
        """
        problem = self.problem
        chord = fresh = False
        damping = 0.0
        while True:
            if not chord:
                if not point.known:
                    point.evaluate(problem, target, slack)
                jac, point.known = problem.jacobian(point.states), False
                lu, piv, info = dgetrf(jac)
                self._factors = (lu, piv) if info == 0 else None
                chord = fresh = True
            if damping == 0.0 and self._factors is not None:
                step = dgetrs(*self._factors, point.residual)[0]    # y - y* to first order
                if point.loss <= self.loss_threshold and self._within_tolerances(step):
                    break
            else:
                damping = max(damping, MIN_DAMPING)
                step = _damped_step(jac, point.residual, damping)
            if point.iterations >= self.max_iterations:
                return self._finish(point.states, point.iterations, 'iteration budget exhausted')
            if point.iterations == ANCHOR_ITERATIONS and warm and \
                    self._saturation(point.hidden) > SATURATED_SHARE:
                # Slow, and saturated units: the updates no longer realize the steps. Go on
                # from the learned map or a fresh fit, at the same output.
                point.xn, point.hidden = self._anchor(x, point.y, learned=True)
                point.kernel = None
            point.iterations += 1
            if not warm:
                step = _bounded_step(step)
            loss = point.loss
            if self._update(point, step, target, slack):
                chord = point.loss < CHORD_DECREASE * loss
                fresh = False
                damping = 0.0 if damping <= MIN_DAMPING else damping * DAMPING_DECREASE
                continue
            if fresh:
                damping = FIRST_DAMPING if damping == 0.0 else damping * DAMPING_INCREASE
                if damping > MAX_DAMPING:
                    return self._finish(point.states, point.iterations, 'damping exhausted')
            else:
                chord = False
        if point.kernel is not None:
            # The weights moved (not only the output layer): are the hidden units healthy?
            self._saturated = self._saturation(point.hidden)
            if self._saturated > SATURATED_SHARE and warm:
                self._anchor(x, point.y)
        return self._converged(point, target, warm, point.y - step, slack, stamp)

    def _update(self, point, step, target, slack):
        """Change the weights by the smallest amount whose first-order effect on the output
        at ``point`` is ``step`` (dtheta = dy/dtheta^T K^-1 step, the tangent kernel K
        factorized at the point's input once); keep it, moving the point, when it lowers
        the loss (returns True), else undo it (False)."""
        net = self.net
        if point.kernel is None:
            point.kernel = dpotrf(net.tangent_kernel(point.xn, point.hidden))[0]
        saved = net.copy_weights()
        net.backpropagate(point.xn, point.hidden, dpotrs(point.kernel, step)[0], 1.0)
        hidden, y = net.forward(point.xn)
        states = self.problem.states(y, target, slack)
        residual = states.residual
        loss = residual.dot(residual)
        if loss < point.loss:
            point.hidden, point.y, point.residual, point.loss = hidden, y, residual, loss
            point.states = states
            return True
        net.restore_weights(saved)
        return False

    def _jumped(self, point, target, stamp):
        """Whether the target moved from the newest sample by more than JUMP_FACTOR times
        the largest step between the samples of the history (homogenized, so comparable
        across components; with stamps, per second, so that a gap is not a jump)."""
        change = target - self._newest[1]
        change = point.change = math.sqrt(change.dot(change))
        if stamp is not None and stamp > self._times[0]:    # NaN: no stamp
            # A message stamped early (jitter) is allowed the last step's change.
            change /= max(stamp - self._times[0], self._times[0] - self._times[1])
        return change > JUMP_FACTOR * max(self._rates[:self._count - 1])

    @staticmethod
    def _saturation(hidden):
        """Share of the hidden activations within SATURATION of 0 or 1."""
        return np.count_nonzero(np.abs(hidden - 0.5) >= 0.5 - SATURATION) / len(hidden)

    def _within_tolerances(self, step):
        """|step| within the tolerances in m, rad and N, component by component (|step_k| /
        tolerance_k <= 1 for every k; False for a NaN), in Python floats: a per-message
        check of a few values."""
        return all(map(operator.le, map(operator.truediv, map(abs, step.tolist()),
                                        self.tolerances.tolist()), itertools.repeat(1.0)))

    def _converged(self, point, target, warm, refined, slack, stamp):
        """Report the y of ``point`` (an :class:`_Iterate`); remember ``refined`` (y less its
        last Newton step) for the predictor, at ``stamp`` (s, or None)."""
        if point.candidates is not None and self._factors is not None and \
                self._solves % SCORE_EVERY == 0:
            self._score_candidates(point, target, refined, slack)
        if not warm or point.new_segment:
            self._count = 0
        self._history[1:] = self._history[:-1]
        self._times.pop()
        self._times.insert(0, math.nan if stamp is None else stamp)
        if self._count:
            # The step from the newest sample, for _jumped (per second when both stamped);
            # _jumped has measured it when it ran in this solve.
            step = point.change
            if step is None:
                step = target - self._previous_target
                step = math.sqrt(step.dot(step))
            spacing = self._times[0] - self._times[1]
            self._rates.insert(0, step / spacing if spacing > 0.0 else step)
            del self._rates[len(self._history):]
        newest_y, newest_target = self._newest
        newest_y[:] = refined
        newest_target[:] = target
        self._count = min(self._count + 1, len(self._history))
        return self._finish(point.states, point.iterations, 'converged', point.loss)

    def _score_candidates(self, point, target, refined, slack):
        """Score every order, and the learned candidate, by what it would have predicted
        here: the log of its largest error against ``refined`` in tolerances, smoothed
        (SCORE_SMOOTHING); the best order is the predictor's next."""
        n = len(refined)
        candidates = point.candidates
        change = self.problem.measurement_change(target, candidates[:, n:], candidates[:, :n],
                                                 slack)
        goals = candidates[:, :n] - dgetrs(*self._factors, change.T)[0].T
        errors = (np.abs(goals - refined) / self.tolerances).max(axis=1)
        scores = self._scores[:len(errors)]
        scores += SCORE_SMOOTHING * (np.log(errors + SCORE_FLOOR) - scores)
        self._order = int(np.argmin(scores)) + 1
        if point.learned_candidate is not None:
            # Same input: its goal is the candidate itself (no measurement change).
            error = (np.abs(point.learned_candidate[:n] - refined) / self.tolerances).max()
            self._learned_score += SCORE_SMOOTHING * (math.log(error + SCORE_FLOOR)
                                                      - self._learned_score)

    def _train(self, x, target, warm, slack, stamp):
        """The solve of one rule: (SolveResult, the network's prediction at x)."""
        return self._descend(x, target, slack) if self.paper else \
            self._newton(x, target, warm, slack, stamp)

    def _descend(self, x, target, slack):
        """The paper's rule: gradient descent on L_hat with learning rate alpha; returns
        (SolveResult, the network's prediction at x)."""
        net, problem = self.net, self.problem
        xn = net.normalize(x)
        hidden, y = net.forward(xn)
        prediction = y
        iterations = 0
        while True:
            states = problem.states(y, target, slack)
            residual = states.residual
            loss = residual @ residual
            if loss < self.loss_threshold or iterations >= self.max_iterations:
                break
            if not math.isfinite(loss):
                return self._finish(states, iterations, 'diverged'), prediction
            jac = problem.jacobian(states)
            net.backpropagate(xn, hidden, 2.0 * (jac.T @ residual), self.alpha)
            hidden, y = net.forward(xn)
            iterations += 1
        message = 'converged' if loss < self.loss_threshold else 'iteration budget exhausted'
        return self._finish(states, iterations, message), prediction

    def _platform_changed(self, previous):
        """The recovery's LM estimator was built for the previous platform. A learned map
        stays (its cold starts do not trust its tensions), and stays labelled with the
        robot it was trained for, which a weights file written now still names."""
        self._lm = None
        if self.learned is not None and self._learned_for is None:
            self._learned_for = robot_fingerprint(previous)

    def _learned_start(self, target, x, iterations, stamp):
        """A cold start from the learned map (:mod:`cdpr_fk_ros.learned`).

        The prediction's pose with the statics' tensions there, then the corrector; if that
        fails, the energy descent from the predicted pose, then the corrector (the
        prediction's tensions are not used). Near a measurement where the trainer met
        several equilibria, the seed search too, and the lowest in energy is reported.
        """
        self.learned_cold_starts += 1
        net, m = self.learned, self.robot.m
        prediction = net.forward(net.normalize(x))[1]
        # 1. The statics' tensions at the predicted pose, then the corrector with its step
        # bound (a trust region), on a short budget.
        tensions = np.maximum(statics_tensions(self.robot, prediction[:6], x[m:]),
                              0.05 * self.robot.weight / m)
        budget = self.max_iterations
        self.max_iterations = min(budget, LEARNED_ITERATIONS)
        try:
            result = self._solve_active(self.problem.unknowns(prediction[:6], tensions),
                                        np.ones(m, dtype=bool), target, x, warm=False,
                                        stamp=stamp)
        finally:
            self.max_iterations = budget
        result.start = Start.LEARNED
        steps = 0
        if not result.converged:
            # 2. The energy descent from the predicted pose, then the corrector.
            pose, tensions, steps = relax(self.robot, x[:m], x[m:], prediction[:6])
            iterations += result.iterations
            self.learned_descents += 1
            result = self._solve_active(self.problem.unknowns(pose, tensions),
                                        tensions > 0.0, target, x, warm=False, stamp=stamp)
            result.start = Start.LEARNED_DESCENT
        result.iterations += iterations + steps
        result.prediction = prediction
        if not result.converged:
            return result
        result.recovered, result.solutions = True, 1
        result.message = 'cold start from the learned prediction'
        if self.learned_sites is None or not self.learned_sites.near_multiple(x):
            return self._carry_learned(x, result)
        return self._check_learned(result, target, x, stamp)

    def _check_learned(self, result, target, x, stamp):
        """Where the trainer met several equilibria: the lowest-energy rule, by the seeds.

        The seed search runs after the learned start's converged ``result``; its solution
        is reported when it is the same equilibrium or a lower one, else the learned one
        stands. Either way the learned map carries on (:meth:`_carry_learned`).
        """
        m = self.robot.m
        self.learned_seed_checks += 1
        search = super()._cold_start(target, x, result.iterations, stamp)
        search.prediction = result.prediction
        if search.converged and self._known([[search]], result.pose,
                                            SAME_EQUILIBRIUM) is not None:
            search.message = result.message
            search.start = Start.LEARNED_SAME_SEED
            return self._carry_learned(x, search)
        if search.converged:
            search.solutions += 1
            if potential_energy(self.robot, search.pose, x[:m], x[m:]) <= \
                    potential_energy(self.robot, result.pose, x[:m], x[m:]):
                search.message = 'cold start from the seeds (lower than the learned prediction)'
                search.start = Start.LEARNED_LOWER_SEED
                return self._carry_learned(x, search)
            result.solutions = search.solutions
        # The learned one stands: the seeds' solves left their state, which is not its.
        result.iterations = search.iterations
        result.start = Start.LEARNED_CHECKED
        self._factors, self._count = None, 0
        return self._carry_learned(x, result)

    def _carry_learned(self, x, result):
        """The learned network, moved to output ``result``'s solution at x, is the one the
        warm solves carry on (as at the first solve after loading it)."""
        net = self.net
        net.load_state(self.learned.state())
        hidden, y = net.forward(net.normalize(x))
        net.shift_output(hidden, result.solution - y)
        self.trained = True
        # The map just served a cold start: the warm solves take its candidate first,
        # until the scores say otherwise.
        self._learned_score = min(self._learned_score,
                                  float(self._scores.min()) - LEARNED_HEAD_START)
        return result

    def _cold_start(self, target, x, iterations, stamp=None):
        if self.learned is not None:
            result = self._learned_start(target, x, iterations, stamp)
            if result.converged:
                return result
            self.learned_fallbacks += 1
            iterations = result.iterations
        result = super()._cold_start(target, x, iterations, stamp)
        if result.converged:
            return result
        # Recovery: Levenberg-Marquardt's trust region finds what the Newton updates from
        # the seeds did not (a heavy, far sagging cable); the network then starts there.
        if self._lm is None:
            self._lm = LMEstimator(self.robot, self.problem.mu)
        self._lm.reset()
        lm = self._lm.solve(x[:self.robot.m], x[self.robot.m:])
        if not lm.converged:
            return result
        final = self._solve_active(lm.solution, lm.taut, target, x, warm=False, stamp=stamp)
        final.iterations += result.iterations + lm.iterations
        final.recovered = True
        final.start = Start.LM
        final.solutions = lm.solutions
        if final.converged:
            final.message = f're-seeded from LM after: {result.message}'
        return final
