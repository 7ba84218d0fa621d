"""Every sensor in one weighted solve, and a consistency test that names the faulty one.

**The estimate.** The cable equations r(y, x) = 0 (:mod:`cdpr_fk_ros.residual`) fix the
solver's unknowns y (pose and tensions) from the measurement x = [lengths; f; tau]: with
lengths and a wrench alone the problem is square, and its solution is the estimators'.
Optional sensors (an IMU's orientation, load cells, swivel encoders:
:mod:`cdpr_fk_ros.sensors`) add rows h(y, x) that the same y must explain. The fused
estimate is the weighted least-squares one over the *true* inputs x:

    minimize  |L^-1 (x_S - x_hat_S)|^2 + |(h(y(x), x) - z) / sd|^2,   r(y(x), x) = 0,

with x_hat the measured inputs, Sigma_S = L L^T the covariance of those with noise (the
lengths; the wrench from a sensor), and the others held exact (a wrench that is gravity
alone stays a hard equation, as in the square solve). Every candidate x is solved exactly
by the cable model, so the estimate satisfies the model's equations, slack cables and all,
and with no extra sensor it is the square solve's, to the last bit (nothing is done).

It is found by Gauss-Newton on x_S, starting from the square solution (the warm-started
UFKNN or LM solve of the measured inputs): per step, dy/dx = -(dr/dy)^-1 dr/dx (the
implicit function theorem, as :mod:`cdpr_fk_ros.uncertainty` uses it), the whitened
Jacobian A = [L^-1; (dh/dy dy/dx + dh/dx) / sd], the step from A's least squares, and y
re-solved by Newton on r at the new inputs from its first-order prediction. The active set
of taut cables is the square solve's. When that estimate raises the alarm, a second start
is tried: the last message's fused estimate, its active set and its inputs' correction
(a persistent fault, such as a slipped encoder, can move the square solve of the faulty
inputs to another branch, or make slack a cable that a load cell sees pull); the one with
the lower chi^2 is kept. When the estimate kept still raises the alarm and holds cables
slack, a third is tried with every cable taut, from that estimate: an encoder that reads
a lightly loaded cable long makes it slack in the square solve, and in every estimate
carried from there, while the truth's stays taut (a slack cable's length explains nothing,
so the slack estimate absorbs the fault and never returns to the taut branch, and its
rows hold evidence of no common bias). It is kept when its chi^2 is lower and every
tension it finds is plausible (positive, within robot.min_tension and
robot.max_tension).

**What it reports** (:class:`FusionResult`): the weighted cost chi^2 = |rho|^2 at the
estimate with its degrees of freedom (the sensor rows: each soft input adds a row and an
unknown) and its p-value; the covariance (A^T A)^-1 of x_S, the inputs' posterior, mapped
through the model as the square solve's measurement covariance is (near the slack
boundary too: :mod:`cdpr_fk_ros.uncertainty`); the paper's
loss (Eq. 10) stays that of the cable equations at the fused inputs. A square problem has
no chi^2: it is NaN with 0 degrees of freedom.

**Which measurement is wrong.** A fault in measurement g (its rows d_g) biases rho by
P d_g b, P = I - A (A^T A)^-1 A^T the projection on what the estimate cannot absorb. Its
generalized likelihood ratio is T_g = s_g^T M_g^-1 s_g with s_g = d_g^T P rho and
M_g = d_g^T P d_g. One row rarely tells (a 5 mm slip of one cable is mimicked by faults of
other measurements), so the evidence is summed over the last SUSPECT_WINDOW rows, one
common bias per candidate: s_g and M_g are sums over the window, and as the geometry
changes along a path only the right candidate explains every row. The candidates are
ranked by T_g less their number of rows (their expected T without a fault); the best is
named alone when it leads the next by NAMING_MARGIN (a likelihood ratio of 1000), else
every candidate within that margin is listed (joined by ``;``). A row names a suspect only
when it raises the alarm, p < ALARM_P. When the estimate kept holds cables slack and the
every-cable-taut one (above) was plausible but had the higher chi^2, the tracker is given
the taut one's evidence: the slack estimate makes the slack cable's length explain
nothing, so it hides the one fault, that length read long, that made the cable slack
(a lightly loaded cable), and its rows would be evidence of no common bias.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
import functools
from dataclasses import dataclass, field
import math
from types import SimpleNamespace
from typing import Any, cast, TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt
from scipy.linalg.lapack import dgesv
from scipy.special import chdtrc

from .columns import length_columns, WRENCH_COLUMNS
from .residual import CableResidual, slack_cables
from .typing_ import ArrayLike, BoolArray, FloatArray
from .uncertainty import measurement_jacobian, solution_covariance

if TYPE_CHECKING:
    from .sensors import Readings, SensorModel, SensorRows

#: Indices into an array.
IndexArray: TypeAlias = npt.NDArray[np.intp]
#: The index of a matrix's block (``np.ix_(rows, columns)``).
Block: TypeAlias = tuple[npt.NDArray[Any], ...]
#: (soft, L^-1, their names, free inputs, the soft block's index) of an input covariance
#: (:meth:`Fusion._weights`).
Weights: TypeAlias = tuple[IndexArray, FloatArray, list[str], int, 'Block']
#: What :meth:`Fusion._descend` finds: (y, inputs, loss, dy/dx, A, rho, rows, steps, chi2,
#: p, (A^T A)^-1).
Descent: TypeAlias = tuple[FloatArray, FloatArray, float, FloatArray, FloatArray, FloatArray,
                           'SensorRows', int, float, float, FloatArray]
#: (s, M, scores) of :meth:`FaultTracker._evidence`.
Evidence: TypeAlias = tuple[FloatArray, FloatArray, list[tuple[str, float]]]

#: A row raises the alarm when its chi^2 p-value is below this.
ALARM_P = 1e-3
#: Rows of evidence summed to name a persistent fault, at most.
SUSPECT_WINDOW = 50
#: The numbers of recent rows over which a fault that began among them is judged.
SUFFIXES = (1, 2, 3, 5, 8, 12, 18, 27, 40, 50)
#: The lead, in 2 log(likelihood ratio), of a candidate named alone: 2 ln 1000.
NAMING_MARGIN = 2.0 * math.log(1000.0)
#: Gauss-Newton steps at most; it stops when no input moves by more than STEP_TOLERANCE
#: of its standard deviation.
MAX_STEPS = 6
STEP_TOLERANCE = 1e-6
#: Newton steps at most to re-solve the cable equations at new inputs.
MAX_NEWTON = 6
#: A step that moved no whitened row (an input's prior or a sensor's) by more than this
#: many standard deviations, to first order, is the last: the problem is linear enough
#: over it that a further step would move them by a small fraction of that; the rows and
#: the covariance are those of its start, the residual's change along it is taken to first
#: order. (A step's size in the inputs alone is not enough: a small change of the lengths
#: can move a sensor's row by several standard deviations.)
LINEAR_STEP = 1.0


@dataclass
class FusionResult:
    """The fused solve's consistency and uncertainty (see the module docstring).

    Attributes
    ----------
    chi2 : float
        Weighted cost |rho|^2 at the estimate; NaN when ``dof`` is 0.
    dof : int
        Degrees of freedom: the sensor rows.
    p : float
        P(chi^2_dof >= chi2); NaN when ``dof`` is 0.
    alarm : bool
        p < ALARM_P.
    suspect : str
        Bench column names of the measurement(s) the alarm is ascribed to, ``;``-joined;
        '' without an alarm.
    inputs : ndarray, shape (m + 6,)
        The fused estimate of the true inputs x.
    input_covariance : ndarray, shape (m + 6, m + 6)
        Of ``inputs`` (zero for those held exact).
    covariance : ndarray, shape (6 + m, 6 + m)
        Of the reported [pose; tensions]: computed when first asked for (a query: it
        changes nothing else).
    residuals : dict
        Measurement name -> its whitened residual(s) at the estimate (tuple of floats).
    steps : int
        Gauss-Newton steps taken.
    """

    chi2: float
    dof: int
    p: float
    alarm: bool
    suspect: str
    inputs: FloatArray
    input_covariance: FloatArray
    residuals: dict[str, tuple[float, ...]] = field(default_factory=dict)
    steps: int = 0
    #: (problem, y, taut): the fused solution, for the covariance.
    solution: tuple[CableResidual, FloatArray, BoolArray] | None = field(
        default=None, repr=False)

    @functools.cached_property
    def covariance(self) -> FloatArray:
        """See the class docstring."""
        if self.solution is None:
            raise ValueError('a FusionResult without its solution has no covariance')
        problem, y, taut = self.solution
        return solution_covariance(problem, SimpleNamespace(solution=y, taut=taut),
                                   self.inputs, self.input_covariance)


def _dof(rows: SensorRows, weights: Weights) -> int:
    """chi^2's degrees of freedom: the sensor rows less the soft inputs that they fix alone
    (``weights``' free inputs), at least 0."""
    return max(len(rows.values) - weights[3], 0)


def _p_value(chi2: float, dof: int) -> float:
    """P(chi^2_dof >= chi2); NaN without degrees of freedom."""
    return float(chdtrc(dof, chi2)) if dof > 0 else math.nan


class FaultTracker:
    """The evidence for one common bias per measurement over the last ``window`` rows.

    Each row's evidence is P rho and P, on the measurements' rows (``channels``: every row
    that a message can have, by name). Summed over the rows since a fault began, they give,
    for a set G of candidate measurements, the likelihood ratio T_G = s_G^T M_GG^+ s_G of a
    common bias in each (see the module docstring). A fault begins at an unknown row: the
    sums are taken over the last k rows for k in :data:`SUFFIXES` (up to the window), and
    the k where a single candidate explains most is the one judged.

    Parameters
    ----------
    channels : list of str
        Every measurement row a message can carry, in a fixed order.
    candidates : dict
        Measurement name -> indices of its channels.
    window : int
    """

    def __init__(self, channels: Sequence[str], candidates: Mapping[str, Sequence[int]],
                 window: int = SUSPECT_WINDOW) -> None:
        self.window = int(window)
        self.channels = {name: i for i, name in enumerate(channels)}
        self.candidates: dict[str, IndexArray] = {name: np.array(index)
                                                  for name, index in candidates.items()}
        self._single = [(name, int(index[0])) for name, index in self.candidates.items()
                        if len(index) == 1]
        self._rows: deque[tuple[FloatArray, FloatArray]] = deque(maxlen=self.window)
        self._size = len(channels)
        # Per list of channels (a row's), their indices and their block's (np.ix_).
        self._index: dict[tuple[str, ...], tuple[npt.NDArray[Any], Block]] = {}

    def reset(self) -> None:
        """Forget the evidence (a new segment, another robot)."""
        self._rows.clear()

    def add(self, channels: Sequence[str], projected: FloatArray,
            projection: FloatArray) -> None:
        """Keep one row's evidence: ``projected`` (P rho) and ``projection`` (P) on its
        ``channels`` (names, in the order of its rows)."""
        key = tuple(channels)
        index = self._index.get(key)
        if index is None:
            # Once per set of channels (a message's sensors rarely change).
            rows = np.array([self.channels[name] for name in channels], dtype=int)
            index = self._index[key] = (rows, np.ix_(rows, rows))
        s = np.zeros(self._size)
        m = np.zeros((self._size, self._size))
        s[index[0]] = projected
        m[index[1]] = projection
        self._rows.append((s, m))

    @staticmethod
    def _ratio(s: FloatArray, m: FloatArray, index: IndexArray) -> float:
        """s_G^T M_GG^+ s_G over the channels ``index`` (the pseudo-inverse drops the
        eigenvalues within 1e-9 of the largest; two channels, the most asked for, in
        Python floats: :func:`_ratio_of_two`)."""
        if len(index) == 2:
            i, j = index.tolist()
            return _ratio_of_two(float(s[i]), float(s[j]), float(m[i, i]), float(m[i, j]),
                                 float(m[j, j]))
        s, m = s[index], m[np.ix_(index, index)]
        return float(s @ np.linalg.pinv(m, rcond=1e-9, hermitian=True) @ s)

    def _evidence(self) -> Evidence | None:
        """(s, M) summed over the suffix whose best single candidate scores highest, and
        the candidates' scores there [(name, T_g - its rows)], best first; None without
        a score (no rows)."""
        if not self._rows:
            return None
        rows = list(self._rows)[::-1]
        sums = np.cumsum(np.array([s for s, _ in rows]), axis=0)
        informations = np.cumsum(np.array([m for _, m in rows]), axis=0)
        best: Evidence | None = None
        for k in SUFFIXES:
            if k > len(rows):
                k = len(rows)
            s, m = sums[k - 1], informations[k - 1]
            diagonal = np.diag(m)
            scores = [(name, s[i] * s[i] / diagonal[i] - 1.0)
                      for name, i in self._single if diagonal[i] > 0.0]
            scores += [(name, self._ratio(s, m, index) - len(index))
                       for name, index in self.candidates.items()
                       if len(index) > 1 and (diagonal[index] > 0.0).any()]
            scores.sort(key=lambda item: -item[1])
            if scores and (best is None or scores[0][1] > best[2][0][1]):
                best = (s, m, scores)
            if k == len(rows):
                break
        return best

    def scores(self) -> list[tuple[str, float]]:
        """[(name, T_g - its rows)], best first, over the judged suffix."""
        evidence = self._evidence()
        return [] if evidence is None else evidence[2]

    def suspect(self) -> str:
        """The best candidate alone when it is separated from every other: for each other
        h, adding the best to h explains the judged rows better by NAMING_MARGIN
        (T_{best,h} - T_h); else the best and those not yet separated from it, best first."""
        evidence = self._evidence()
        if evidence is None:
            return ''
        s, m, scores = evidence
        best = scores[0][0]
        tied = []
        for name, score in scores[1:]:
            index = np.concatenate([self.candidates[best], self.candidates[name]])
            if self._ratio(s, m, index) - (score + len(self.candidates[name])) < \
                    NAMING_MARGIN:
                tied.append(name)
        return ';'.join([best] + tied)


def _ratio_of_two(s0: float, s1: float, a: float, b: float, c: float) -> float:
    """s^T M^+ s for s = (s0, s1) and the symmetric M = [[a, b], [b, c]], as
    ``np.linalg.pinv(M, rcond=1e-9, hermitian=True)`` gives it: over M's eigenvectors, the
    eigenvalues within 1e-9 of the largest (in magnitude) dropped."""
    mean, disc = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
    angle = 0.5 * math.atan2(2.0 * b, a - c)
    cos, sin = math.cos(angle), math.sin(angle)
    cutoff = 1e-9 * (abs(mean) + disc)
    total = 0.0
    for value, projection in ((mean + disc, cos * s0 + sin * s1),
                              (mean - disc, cos * s1 - sin * s0)):
        if abs(value) > cutoff:
            total += projection * projection / value
    return total


def _plausible(problem: CableResidual, found: Descent) -> bool:
    """Every tension of an estimate, both ends, positive and within the robot's limits."""
    robot = problem.robot
    ends = np.concatenate(problem.tensions(found[0], found[1]))
    m = len(ends) // 2
    low = np.tile(np.broadcast_to(robot.min_tension, m), 2)
    high = np.tile(np.broadcast_to(robot.max_tension, m), 2)
    return bool(((ends > 0.0) & (ends >= low) & (ends <= high)).all())


class Fusion:
    """The fused solve of one estimator (see the module docstring).

    Parameters
    ----------
    sensor_model : SensorModel
    measurement_covariance : ndarray, shape (m + 6, m + 6)
        Of the measured inputs [lengths; f; tau]; zero rows and columns for inputs held
        exact (a wrench that is gravity's).
    window : int
        Rows of evidence for naming a persistent fault.
    """

    def __init__(self, sensor_model: SensorModel, measurement_covariance: ArrayLike,
                 window: int = SUSPECT_WINDOW) -> None:
        self.model = sensor_model
        m = sensor_model.m
        covariance = np.asarray(measurement_covariance, dtype=float)
        if covariance.shape != (m + 6, m + 6) or not np.isfinite(covariance).all():
            raise ValueError(f'measurement_covariance must be a finite {m + 6} x {m + 6} '
                             f'matrix, got shape {covariance.shape}')
        self._inputs = length_columns(m) + list(WRENCH_COLUMNS)
        self.covariance = covariance
        self.weights = self._weights(covariance)
        # Every measurement row a message can carry, and each measurement's rows.
        sensor_rows = [('imu', ['imu.x', 'imu.y', 'imu.z'])] + [
            (f'{kind}_{i + 1}', [f'{kind}_{i + 1}']) for kind in ('load', 'meas_swivel')
            for i in range(m)]
        channels = self._inputs + [c for _, rows in sensor_rows for c in rows]
        candidates = {name: [i] for i, name in enumerate(self._inputs)}
        for name, rows in sensor_rows:
            candidates[name] = [channels.index(c) for c in rows]
        self.tracker = FaultTracker(channels, candidates, window)
        # The last fused estimate: (y, its soft inputs' correction, active set), or None;
        # and whether it raised the alarm.
        self._carry: tuple[FloatArray, FloatArray, BoolArray] | None = None
        self._alarm = False

    def _weights(self, covariance: FloatArray, free_inputs: int = 0) -> Weights:
        """(soft, L^-1, their names, free inputs, block) of an input covariance: the inputs
        with noise, the whitener of their block, their bench column names, how many of them
        have a prior that holds no information (``free_inputs``: chi^2 has that many
        degrees of freedom fewer than the sensor rows), and their block's index
        (``np.ix_(soft, soft)``)."""
        soft = np.flatnonzero(np.diag(covariance) > 0.0)
        block = covariance[np.ix_(soft, soft)]
        try:
            whitener = np.linalg.inv(np.linalg.cholesky(0.5 * (block + block.T)))
        except np.linalg.LinAlgError:
            raise ValueError('the measurement covariance must be positive definite on the '
                             'inputs with noise') from None
        return soft, whitener, [self._inputs[i] for i in soft], free_inputs, np.ix_(soft, soft)

    def last_estimate(self) -> tuple[FloatArray, BoolArray] | None:
        """(y, active set) of the last message's fused estimate, or None."""
        return None if self._carry is None else (self._carry[0], self._carry[2])

    def fault_persists(self) -> bool:
        """Whether the last message's fused estimate raised the alarm (p < ALARM_P)."""
        return self._carry is not None and self._alarm

    def reset(self) -> None:
        """Forget the evidence of past rows and the last estimate."""
        self.tracker.reset()
        self._carry = None

    def fuse(self, problem: CableResidual, solution: FloatArray, taut: BoolArray, x: FloatArray,
             readings: Readings, loss_threshold: float = 1e-14,
             covariance: ArrayLike | None = None, track: bool = True, free_inputs: int = 0
             ) -> tuple[FloatArray | None, FloatArray, FusionResult | None, float, BoolArray]:
        """The fused estimate for one message, from the square solution.

        Parameters
        ----------
        problem : GeometricoStaticResidual or CatenaryResidual
            The estimator's; not changed (a copy holds the active set).
        solution : ndarray, shape (n,)
            The square solve's unknowns y for the measured x.
        taut : ndarray of bool, shape (m,)
        x : ndarray, shape (m + 6,)
            The measured inputs.
        readings : Readings
        loss_threshold : float
            The cable equations hold when their loss |r|^2 is at most this.
        covariance : ndarray, shape (m + 6, m + 6), optional
            This message's input covariance, when it is not the one given at construction
            (an inertial wrench adds its own to the wrench's).
        track : bool
            Add this message's evidence to the fault tracker (False for a solve done again).
        free_inputs : int
            Soft inputs whose prior holds no information (the force the accelerometer's
            rows fix): chi^2 has that many degrees of freedom fewer than the sensor rows.

        Returns
        -------
        y : ndarray, shape (n,)
            The fused unknowns (None if the cable equations could not be re-solved).
        inputs : ndarray, shape (m + 6,)
        info : FusionResult, or None
        loss : float
            The cable equations' loss at (y, inputs).
        taut : ndarray of bool, shape (m,)
            The estimate's active set: the square solve's, or the last message's (when its
            estimate explains the readings better).
        """
        weights = self.weights if covariance is None and not free_inputs else self._weights(
            self.covariance if covariance is None else np.asarray(covariance, float), free_inputs)
        found = self._descend(problem, slack_cables(taut), solution, x, x, readings,
                              loss_threshold, weights)
        carry, self._carry = self._carry, None
        if (found is None or found[9] < ALARM_P) and carry is not None:
            found, taut = self._from_carry(problem, found, taut, carry, x, readings,
                                           loss_threshold, weights)
        evidence = None
        if (found is None or found[9] < ALARM_P) and not taut.all():
            found, taut, evidence = self._every_cable_taut(problem, found, taut, solution, x,
                                                           readings, loss_threshold, weights)
        if found is None:
            return None, np.array(x, dtype=float), None, math.nan, taut
        y, inputs, loss = found[:3]
        self._carry = (y, inputs - x, np.array(taut))
        if track and evidence is not None:
            self._track(evidence[4], evidence[5], evidence[6], weights[2], evidence[10])
            track = False
        info = self._result(problem, taut, found, weights, track)
        return y, inputs, info, loss, np.array(taut)

    def _from_carry(self, problem: CableResidual, found: Descent | None, taut: BoolArray,
                    carry: tuple[FloatArray, FloatArray, BoolArray], x: FloatArray,
                    readings: Readings, loss_threshold: float, weights: Weights
                    ) -> tuple[Descent | None, BoolArray]:
        """(estimate, active set): the estimate from the last message's (``carry``) when
        its chi^2 is lower than ``found``'s; else ``found`` and ``taut`` as they were."""
        # A persistent fault: from the last message's fused estimate, with its active set
        # and its inputs' correction carried over (the square solve of faulty inputs may
        # have left the branch that the true inputs' solution follows, or made a cable
        # slack that a load cell sees pull).
        start = np.array(x, dtype=float)
        start[weights[0]] += carry[1][weights[0]]
        other = self._descend(problem, slack_cables(carry[2]), carry[0], start, x, readings,
                              loss_threshold, weights)
        if other is not None and (found is None or other[8] < found[8]):
            return other, carry[2]
        return found, taut

    def _every_cable_taut(self, problem: CableResidual, found: Descent | None, taut: BoolArray,
                          solution: FloatArray, x: FloatArray, readings: Readings,
                          loss_threshold: float, weights: Weights
                          ) -> tuple[Descent | None, BoolArray, Descent | None]:
        """(estimate, active set, evidence): the estimate with every cable taut, from
        ``found`` (or the square ``solution`` at ``x``), when its chi^2 is lower than
        ``found``'s and its tensions are plausible, with no evidence; else ``found`` and
        ``taut`` as they were, with the taut estimate as the evidence for the fault tracker
        when it was plausible (None when it was not)."""
        y, start = (solution, np.array(x, dtype=float)) if found is None else found[:2]
        # The inputs at which y solves every cable's equation taut: each slack cable's
        # length (when it has noise) moved to what its taut row asks at y, where it pulls
        # 0 N (the row is linear in the length: one step). The taut solution may be far
        # from y at the inputs themselves (a tension of 20 N from 0 N, near a
        # neutral equilibrium), not in input space.
        held = [i for i in slack_cables(taut) if i in set(weights[0].tolist())]
        if held:
            start = np.array(start, dtype=float)
            target = problem.target(start)
            residual = problem.residual(y, target, ())
            change = measurement_jacobian(problem, start, y, target, ())
            start[held] -= residual[held] / change[held, held]
        other = self._descend(problem, (), y, start, x, readings, loss_threshold, weights)
        if other is None or not _plausible(problem, other):
            return found, taut, None
        if found is not None and other[8] >= found[8]:
            return found, taut, other
        return other, np.ones(len(taut), dtype=bool), None

    def _descend(self, problem: CableResidual, slack: tuple[int, ...], solution: FloatArray,
                 start: FloatArray, x: FloatArray, readings: Readings, loss_threshold: float,
                 weights: Weights) -> Descent | None:
        """Gauss-Newton over the soft inputs from ``start`` (y ``solution`` near its
        root), the cables ``slack`` held slack: (y, inputs, loss, dy/dx, A, rho, rows,
        steps, chi2, p, (A^T A)^-1), or None when the cable equations could not be solved
        along the way."""
        soft, whitener = weights[:2]
        y, inputs = np.array(solution, dtype=float), np.array(start, dtype=float)
        steps, last = 0, math.inf
        while True:
            solved = self._resolve(problem, slack, y, inputs, loss_threshold)
            if solved is None:
                return None
            y, loss = solved[:2]
            jacobian = cast(FloatArray, solved[2])
            target = problem.target(inputs)
            dy_dx = -dgesv(jacobian, measurement_jacobian(problem, inputs, y, target,
                                                          slack))[2]
            rows = self.model.rows(problem, y, inputs, readings)
            a = np.concatenate((whitener, (rows.jac_y @ dy_dx + rows.jac_x)[:, soft]))
            rho = np.concatenate([whitener @ (inputs[soft] - x[soft]), rows.values])
            # (A^T A)^-1: the step's, and the estimate's covariance (:meth:`_result`).
            inverse = np.linalg.inv(a.T @ a)
            step = -inverse.dot(a.T @ rho)
            last = np.abs(whitener @ step).max(initial=0.0)
            if steps >= MAX_STEPS or last <= STEP_TOLERANCE:
                break
            inputs[soft] += step
            y = y + dy_dx[:, soft] @ step
            steps += 1
            if np.abs(a @ step).max(initial=0.0) <= LINEAR_STEP:
                # The last step: y solved at its end; the rows, A and dy/dx those of its
                # start, rho moved along it to first order (LINEAR_STEP).
                solved = self._resolve(problem, slack, y, inputs, loss_threshold, False)
                if solved is None:
                    return None
                y, loss = solved[:2]
                rho = rho + a @ step
                break
        chi2 = float(rho @ rho)
        return (y, inputs, loss, dy_dx, a, rho, rows, steps, chi2,
                _p_value(chi2, _dof(rows, weights)), inverse)

    def _resolve(self, problem: CableResidual, slack: tuple[int, ...], y: FloatArray,
                 inputs: FloatArray, loss_threshold: float, jacobian: bool = True
                 ) -> tuple[FloatArray, float, FloatArray | None] | None:
        """(y, loss, dr/dy) solving the cable equations at ``inputs`` by Newton from y (the
        cables ``slack`` held slack), or None. Without ``jacobian`` dr/dy is None when y
        already solves them: it is computed only for a Newton step (a per-message path)."""
        target = problem.target(inputs)
        for _ in range(MAX_NEWTON + 1):
            states = problem.states(y, target, slack)
            residual = states.residual
            if not np.isfinite(residual).all():
                return None
            loss = float(residual @ residual)
            if loss <= loss_threshold and not jacobian:
                return y, loss, None
            matrix = problem.jacobian(states)
            if loss <= loss_threshold:
                return y, loss, matrix
            lu, _, step, info = dgesv(matrix, residual)
            if info != 0:
                return None
            y = y - step
        return None

    def _track(self, a: FloatArray, rho: FloatArray, rows: SensorRows, names: list[str],
               inverse: FloatArray) -> None:
        """Add one estimate's evidence (P rho, P) to the fault tracker; ``inverse`` is its
        (A^T A)^-1."""
        projection = np.eye(len(rho)) - a @ inverse @ a.T
        # The rows by channel: an IMU's are its axes (its tilt's two, the first two).
        channels = list(names)
        for name, index in rows.groups:
            channels += ['imu.x', 'imu.y', 'imu.z'][:len(index)] if name == 'imu' else [name]
        self.tracker.add(channels, projection @ rho, projection)

    def _result(self, problem: CableResidual, taut: BoolArray, found: Descent,
                weights: Weights, track: bool = True) -> FusionResult:
        """The FusionResult of the estimate ``found`` (:meth:`_descend`'s)."""
        soft, _, names, _, block = weights
        y, inputs, _, _, a, rho, rows, steps = found[:8]
        inverse = found[10]
        # The inputs' posterior; [pose; tensions]' covariance follows from it through the
        # model as the square solve's does from the measurement's, slack boundary and all
        # (:func:`cdpr_fk_ros.uncertainty.solution_covariance`).
        input_covariance = np.zeros((len(inputs), len(inputs)))
        input_covariance[block] = 0.5 * (inverse + inverse.T)
        chi2 = float(rho @ rho)
        dof = _dof(rows, weights)
        p = _p_value(chi2, dof)
        if dof == 0:
            chi2 = math.nan
        # Every measurement's rows: the soft inputs first, then the sensors'.
        groups = [(name, [i]) for i, name in enumerate(names)] + [
            (name, [len(soft) + j for j in index]) for name, index in rows.groups]
        alarm = self._alarm = dof > 0 and p < ALARM_P
        if dof > 0 and track:
            self._track(a, rho, rows, names, inverse)
        suspect = self.tracker.suspect() if alarm else ''
        values = rho.tolist()
        residuals = {name: tuple(values[i] for i in index) for name, index in groups}
        return FusionResult(chi2, dof, p, alarm, suspect, inputs.copy(), input_covariance,
                            residuals, steps, (problem, y.copy(), np.array(taut)))
