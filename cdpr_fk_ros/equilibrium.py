"""Potential energy, stiffness and stable equilibria at fixed unstrained cable lengths.

The platform's potential energy, for the measured (unstrained) lengths l_hat_a, is

    U(s) = sum_i  E0 A0 (l_i(s) - l_hat_i)^2 / (2 l_hat_i)   over taut cables (l_i > l_hat_i)
           - f . p  (- tau . theta)  + m_E g (R c)_z,

the elastic energy of the straight elastic cables (Eq. 2: t_i = E0 A0 (l_i / l_hat_i - 1))
plus the potential of the wrench input [f; tau] treated as a dead load acting at P (the
weight's force included), plus that of the weight's offset from P when the centre of mass
c is away from P (a true potential: its moment turns with the platform, and its Hessian
is part of the stiffness). A
slack cable (l_i <= l_hat_i) stores nothing and pulls with 0 N. For sagging cables
(:class:`CatenaryState`) each cable's term is its strain energy and its weight's potential
(:func:`cdpr_fk_ros.catenary.cable_energy`). Either way the gradient of U is the unbalanced
wrench, [sum c_i; sum (R b_i) x c_i] - [f; tau] with c_i each cable's pull (W t for straight
cables, Eq. 4), so equilibria are its stationary points, and an equilibrium is **stable**
when the Hessian of U, the stiffness matrix, is positive definite (:func:`straight_stiffness`,
:func:`catenary_stiffness`: sum_i D_i^T K_i D_i plus the arms' own turn, with each cable's
stiffness K_i).

Derivatives are taken in the local chart xi = [dp; theta] at a pose: the platform moved by
dp and turned by the rotation vector theta about P, in the base frame (R -> exp([theta]x) R).
In that chart the force's potential -f . dp is exact and the torque's, -tau . theta, is its
first-order form: a dead-load torque has no global potential, so it adds nothing to the
stiffness and is left out of the energy used to rank equilibria (:func:`potential_energy`).
With gravity alone (tau = 0) U is the exact potential energy.

The stability margin is the smallest eigenvalue of S K S with S = diag(1, 1, 1, 1/r, 1/r,
1/r) (r the characteristic length), in N/m: rotations count as arcs of radius r.
"""

from __future__ import annotations

from collections.abc import Sequence
import functools
import math
import struct
from typing import Protocol, TYPE_CHECKING

import numpy as np

from .catenary import cable_energy, solve_forces, span
from .catenary_pulley import (pulley_cable_energy, pulley_catenary_span, pulley_constants,
                              pulley_solve_forces)
from .kinematics import platform_weight
from .rotation import (euler_angles, rotate_points, rotation_matrix,  # noqa: F401
                       rotation_vector_matrix)
from .pulley import pulley_cables
from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot

# Nine floats as C doubles, for np.frombuffer (:func:`_hessian`).
_PACK9 = struct.Struct('9d').pack
# (a[:, :, None] * b[:, None, :]).reshape(n, 9) @ _CROSS is the row-wise cross product a x b.
_CROSS = np.zeros((9, 3))
_CROSS[5, 0] = _CROSS[6, 1] = _CROSS[1, 2] = 1.0
_CROSS[7, 0] = _CROSS[2, 1] = _CROSS[3, 2] = -1.0


class CableState:
    """Straight elastic cables at one pose, for given unstrained lengths.

    Attributes
    ----------
    arms : ndarray, shape (m, 3)
        R b_i, base frame, m.
    units : ndarray, shape (m, 3)
        u_i, unit vectors from A_i to B_i.
    lengths : ndarray, shape (m,)
        Distances |A_i B_i|, m.
    stiffness : ndarray, shape (m,)
        E0 A0 / l_hat_i, N/m.
    tensions : ndarray, shape (m,)
        E0 A0 (l_i / l_hat_i - 1) for a taut cable, 0 for a slack one, N.
    taut : ndarray of bool, shape (m,)
        l_i > l_hat_i.
    """

    def __init__(self, robot: Robot, position: FloatArray, rotation: FloatArray,
                 actuated: FloatArray) -> None:
        self._weight = _WeightState(robot, rotation)
        self.arms = rotate_points(robot.attachment_points, rotation)
        self._pulleys: list[tuple[float, ...]] | None = None
        if robot.has_pulleys:
            self._pulleys = pulley_cables(robot, position + self.arms)
            self.lengths = np.array([cable[0] for cable in self._pulleys])
            self.units = np.array([cable[1:4] for cable in self._pulleys])
        else:
            d = position + self.arms - robot.exit_points
            self.lengths = np.sqrt(np.einsum('ij,ij->i', d, d))
            self.units = d / self.lengths[:, None]
        self.stiffness = robot.axial_stiffness / actuated
        self.stretch = self.lengths - actuated
        self.taut = self.stretch > 0.0
        self.tensions = np.maximum(self.stiffness * self.stretch, 0.0)

    def energy(self) -> float:
        """sum_i E0 A0 (l_i - l_hat_i)^2 / (2 l_hat_i) over taut cables, J, plus the
        weight's potential beyond its force's at P (:class:`_WeightState`)."""
        return 0.5 * float(self.stiffness @ (np.where(self.taut, self.stretch, 0.0) ** 2)) \
            + self._weight.energy()

    def cable_wrench(self) -> FloatArray:
        """sum_i t_i [u_i; R b_i x u_i], shape (6,), N and N m, plus the weight's moment
        about P as a pull: the gradient of the energy."""
        m = len(self.tensions)
        moments = (self.arms[:, :, None] * self.units[:, None, :]).reshape(m, 9) @ _CROSS
        return self._weight.add(
            np.concatenate([self.tensions @ self.units, self.tensions @ moments]))

    def hessian(self) -> FloatArray:
        """Hessian of the energy in the chart [dp; theta], shape (6, 6)
        (:func:`straight_stiffness`)."""
        stiffness = np.broadcast_to(self.stiffness, self.lengths.shape).tolist()
        turns = [()] * len(self.lengths) if self._pulleys is None else \
            [cable[4:12] for cable in self._pulleys]
        return straight_stiffness([
            (*arm, *unit, length, *turn, k, t) for arm, unit, length, turn, k, t in zip(
                self.arms.tolist(), self.units.tolist(), self.lengths.tolist(), turns,
                stiffness, self.tensions.tolist())], self._weight.load)


class _StiffnessForm(Protocol):
    """A stiffness form: the cables (per cable a tuple of floats) and a load -> (6, 6)."""

    def __call__(self, cables: Sequence[tuple[float, ...]],
                 load: tuple[float, ...] | None = None) -> FloatArray: ...


def _guarded(stiffness: _StiffnessForm) -> _StiffnessForm:
    """A stiffness form that returns NaN (6, 6) where it has no value (a division by
    zero: a cable of no length, an exactly vertical catenary) instead of raising."""
    @functools.wraps(stiffness)
    def guarded(cables: Sequence[tuple[float, ...]],
                load: tuple[float, ...] | None = None) -> FloatArray:
        try:
            return stiffness(cables, load)
        except ZeroDivisionError:
            return np.full((6, 6), math.nan)
    return guarded


@_guarded
def straight_stiffness(cables: Sequence[tuple[float, ...]],
                       load: tuple[float, ...] | None = None) -> FloatArray:
    """Hessian of the straight elastic cables' energy in the chart [dp; theta], (6, 6).

    sum_i D_i^T K_i D_i plus the arms' own turn (as :func:`catenary_stiffness`), with each
    taut cable's pull t u and stiffness K = a u u^T + c I, a = E0 A0 / l_hat - c, c = t / l
    (its stretch and its turn; a slack cable, t = 0, has neither): a weighted sum of g g^T
    over the rows g = [u; R b x u] (weight a) and the three rows of D = [I, -[R b]x]
    (weight c), plus (p + p^T) / 2 - tr(p) I in the rotation block, p = sum_i t_i u_i
    (R b_i)^T. The rows are built cable by cable in Python floats (a per-message path).

    Parameters
    ----------
    cables : sequence of tuple
        Per cable (R b_x, R b_y, R b_z, u_x, u_y, u_z, l, E0 A0 / l_hat, t), as floats:
        the arm (m), the unit vector from A to B, the distance |A B| (m), the axial
        stiffness (N/m) and the elastic tension (N, 0 for a slack cable). A cable over a
        swivel pulley has (w, e, span, rate) of :func:`cdpr_fk_ros.pulley.pulley_span`
        after l (its length over the arc): K = a u u^T + t (w w^T / span + e e^T rate).
    load : tuple of 6 floats, optional
        A constant force that turns with the platform (its weight at a centre of mass away
        from P), as (pull, arm): minus the force (N) and R c (m). It adds its arm's turn
        (the rotation block's term above, with p = pull (R c)^T) and nothing else.

    Returns
    -------
    ndarray, shape (6, 6)
        N/m, N and N m / rad blocks.
    """
    rows: list[float] = []
    weights: list[float] = []
    pulls: list[tuple[float, ...]] = []
    for cable in cables:
        ax, ay, az, ux, uy, uz, length = cable[:7]
        k, t = cable[-2:]
        rows += (ux, uy, uz, ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux)
        if len(cable) > 9:
            # Over a swivel pulley u turns at its own rates in and with the pulley's plane
            # (:mod:`cdpr_fk_ros.pulley`): rows g_w and g_e, weights t / span and t rate.
            wx, wy, wz, ex, ey, ez, span, rate = cable[7:15]
            rows += (wx, wy, wz, ay * wz - az * wy, az * wx - ax * wz, ax * wy - ay * wx,
                     ex, ey, ez, ay * ez - az * ey, az * ex - ax * ez, ax * ey - ay * ex)
            weights += (k if t > 0.0 else 0.0, t / span, t * rate)
        else:
            c = t / length
            rows += _d_rows(ax, ay, az)
            weights += ((k if t > 0.0 else 0.0) - c, c, c, c)
        pulls.append((t * ux, t * uy, t * uz, ax, ay, az))
    return _hessian(rows, weights, pulls, load)


def _d_rows(ax: float, ay: float, az: float) -> tuple[float, ...]:
    """The three rows of D = [I, -[R b]x] for the arm R b = (ax, ay, az), flat."""
    return (1.0, 0.0, 0.0, 0.0, az, -ay,
            0.0, 1.0, 0.0, -az, 0.0, ax,
            0.0, 0.0, 1.0, ay, -ax, 0.0)


def _hessian(rows: list[float], weights: list[float], pulls: list[tuple[float, ...]],
             load: tuple[float, ...] | None) -> FloatArray:
    """sum_k weights_k g_k g_k^T over the rows g_k (a flat list of 6 floats each), plus the
    arms' own turn (p + p^T) / 2 - tr(p) I in the rotation block, p = sum c (R b)^T over the
    ``pulls`` (c, R b) (six floats each) and the ``load`` (one more, or None): what every
    cable model's stiffness form shares."""
    # The floats packed as C doubles and read as one array: the same values as np.array of
    # the lists, at a fraction of its per-element cost (a per-message path).
    count = len(rows)
    values = np.frombuffer(struct.pack(f'{count + len(weights)}d', *rows, *weights))
    matrix = values[:count].reshape(-1, 6)
    # ndarray.dot: the same BLAS product as @, with less of its dispatch.
    hess = (matrix.T * values[count:]).dot(matrix)
    p00 = p01 = p02 = p10 = p11 = p12 = p20 = p21 = p22 = 0.0
    for cx, cy, cz, ax, ay, az in pulls if load is None else [load] + pulls:
        p00 += cx * ax
        p01 += cx * ay
        p02 += cx * az
        p10 += cy * ax
        p11 += cy * ay
        p12 += cy * az
        p20 += cz * ax
        p21 += cz * ay
        p22 += cz * az
    trace = p00 + p11 + p22
    hess[3:, 3:] += np.frombuffer(_PACK9(
        p00 - trace, 0.5 * (p01 + p10), 0.5 * (p02 + p20),
        0.5 * (p01 + p10), p11 - trace, 0.5 * (p12 + p21),
        0.5 * (p02 + p20), 0.5 * (p12 + p21), p22 - trace)).reshape(3, 3)
    return hess


class CatenaryState:
    """Sagging cables (:mod:`cdpr_fk_ros.catenary`) at one pose, for given unstrained lengths.

    The forces (H, V) come from the span by Newton's method (``guess``: a nearby state,
    whose forces start it), unless ``forces`` gives them (a solver's solution). When no
    catenary spans a cable's ends ``valid`` is False and the energy infinite. Over swivel
    pulleys (vertical axes) each cable spans from B_i to D_i over its pulley
    (:mod:`cdpr_fk_ros.catenary_pulley`), its energy with the arc's strain.

    Attributes
    ----------
    arms : ndarray, shape (m, 3)
        R b_i, m.
    horizontal, vertical : ndarray, shape (m,)
        H_i and V_i, N.
    tensions : ndarray, shape (m,)
        At the platform, N.
    valid : bool
    """

    def __init__(self, robot: Robot, position: FloatArray, rotation: FloatArray,
                 actuated: FloatArray, guess: CatenaryState | None = None,
                 forces: Sequence[FloatArray] | None = None) -> None:
        self._robot, self._actuated = robot, actuated
        self._weight = _WeightState(robot, rotation)
        self.arms = rotate_points(robot.attachment_points, rotation)
        self._b = position + self.arms
        d = self._b - robot.exit_points
        self._rho = np.hypot(d[:, 0], d[:, 1])
        self._unit = d[:, :2] / self._rho[:, None]
        # Over swivel pulleys, per cable (:mod:`cdpr_fk_ros.catenary_pulley`).
        self._pulleys = pulley_constants(robot)
        if forces is not None:
            (self.horizontal, self.vertical), self.valid = forces, True
        elif self._pulleys is not None:
            self._solve_over_pulleys(d, guess)
        else:
            start = (None, None) if guess is None else (guess.horizontal, guess.vertical)
            self.horizontal, self.vertical, self.valid = solve_forces(
                self._rho, -d[:, 2], actuated, robot.cable_weight, robot.axial_stiffness,
                *start)
        self.tensions = np.hypot(self.horizontal, self.vertical)
        self._pulls = np.column_stack([self._unit * self.horizontal[:, None],
                                       -self.vertical])

    def _solve_over_pulleys(self, d: FloatArray, guess: CatenaryState | None) -> None:
        robot = self._robot
        forces, valid = [], True
        for i, (rho, z, length, w, ea, (radius, sigma)) in enumerate(zip(
                self._rho.tolist(), (-d[:, 2]).tolist(), self._actuated.tolist(),
                robot.per_cable(robot.cable_weight), robot.per_cable(robot.axial_stiffness),
                self._pulleys)):
            start = (None, None) if guess is None else (float(guess.horizontal[i]),
                                                        float(guess.vertical[i]))
            h, v, ok = pulley_solve_forces(rho, z, length, w, ea, radius, sigma, *start)
            forces.append((h, v))
            valid = valid and ok
        self.horizontal, self.vertical = (np.array(column) for column in zip(*forces))
        self.valid = valid

    def _pulley_spans(self) -> list[tuple[float, ...]]:
        robot = self._robot
        return [pulley_catenary_span(h, v, length, w, ea, radius, sigma)
                for h, v, length, w, ea, (radius, sigma) in zip(
                    self.horizontal.tolist(), self.vertical.tolist(), self._actuated.tolist(),
                    robot.per_cable(robot.cable_weight), robot.per_cable(robot.axial_stiffness),
                    self._pulleys)]

    def energy(self) -> float:
        """Strain and weight energy of the cables (their weight's from z = 0), J; over a
        pulley the arc's strain energy too (its weight neglected)."""
        if not self.valid:
            return math.inf
        robot = self._robot
        w = robot.cable_weight
        if self._pulleys is not None:
            return sum(pulley_cable_energy(h, v, length, wi, ea, radius, sigma)
                       + wi * length * bz
                       for h, v, length, wi, ea, (radius, sigma), bz in zip(
                           self.horizontal.tolist(), self.vertical.tolist(),
                           self._actuated.tolist(), robot.per_cable(w),
                           robot.per_cable(robot.axial_stiffness), self._pulleys,
                           self._b[:, 2].tolist())) + self._weight.energy()
        return float(np.sum(cable_energy(self.horizontal, self.vertical, self._actuated, w,
                                         robot.axial_stiffness)
                            + w * self._actuated * self._b[:, 2])) + self._weight.energy()

    def cable_wrench(self) -> FloatArray:
        """sum_i [c_i; R b_i x c_i], shape (6,), plus the weight's moment about P as a
        pull: the gradient of the energy."""
        pulls = self._pulls
        return self._weight.add(
            np.concatenate([pulls.sum(axis=0), (self.arms.T @ pulls).ravel() @ _CROSS]))

    def hessian(self) -> FloatArray:
        """Hessian of the energy in the chart [dp; theta] (:func:`catenary_stiffness`)."""
        robot = self._robot
        if self._pulleys is not None:
            # The flexibility over a pulley, its off-diagonal terms averaged (they differ
            # by ~ w / EA of them, :mod:`cdpr_fk_ros.catenary_pulley`).
            spans = np.array([span[2:6] for span in self._pulley_spans()]).reshape(-1, 4)
            flex = np.stack([spans[:, 0], 0.5 * (spans[:, 1] + spans[:, 2]), spans[:, 3]],
                            axis=1)[:, [0, 1, 1, 2]].reshape(-1, 2, 2)
        else:
            _, _, flex, _, _ = span(self.horizontal, self.vertical, self._actuated,
                                    robot.cable_weight, robot.axial_stiffness)
        return catenary_stiffness(list(zip(
            *self.arms.T.tolist(), *self._unit.T.tolist(), self._rho.tolist(),
            self.horizontal.tolist(), self.vertical.tolist(), flex[:, 0, 0].tolist(),
            flex[:, 0, 1].tolist(), flex[:, 1, 1].tolist())), self._weight.load)


class _WeightState:
    """The platform's weight at a centre of mass away from P, at one rotation, for the
    cable states (:class:`cdpr_fk_ros.kinematics.PlatformWeight`); nothing with c at P."""

    def __init__(self, robot: Robot, rotation: FloatArray) -> None:
        self._weight = platform_weight(robot)
        # R c (unused with c at P).
        self._arm = (0.0, 0.0, 0.0) if self._weight is None else \
            self._weight.arm(rotation.ravel().tolist())
        #: (pull, arm) for the stiffness forms, or None.
        self.load = None if self._weight is None else self._weight.load(self._arm)

    def energy(self) -> float:
        """m_E g (R c)_z, J (0 with c at P)."""
        return 0.0 if self._weight is None else self._weight.energy(self._arm)

    def add(self, wrench: FloatArray) -> FloatArray:
        """``wrench`` (6,) plus the weight's pull's moment about P."""
        if self._weight is None:
            return wrench
        return np.array(self._weight.add_moment(wrench.tolist(), self._arm))


def cable_state(robot: Robot, position: FloatArray, rotation: FloatArray, actuated: FloatArray,
                guess: CableState | CatenaryState | None = None) -> CableState | CatenaryState:
    """The cables' state by the robot's model: :class:`CableState` (straight elastic) or
    :class:`CatenaryState` (whose forces a catenary ``guess`` starts)."""
    if robot.cable_model == 'catenary':
        return CatenaryState(robot, position, rotation, actuated,
                             guess if isinstance(guess, CatenaryState) else None)
    return CableState(robot, position, rotation, actuated)


@functools.lru_cache(maxsize=16)
def _scales(characteristic_length: float) -> tuple[FloatArray, FloatArray]:
    """S = diag(1, 1, 1, 1/r, 1/r, 1/r) as a vector, and S_i S_j as a matrix."""
    scales = np.repeat([1.0, 1.0 / characteristic_length], 3)
    return scales, np.outer(scales, scales)


def potential_energy(robot: Robot, pose: ArrayLike, actuated: ArrayLike,
                     wrench: ArrayLike) -> float:
    """U(s) = elastic energy of the taut cables - f . p + m_E g (R c)_z, J (the rule that
    ranks equilibria; the last term is the weight's offset from P, 0 with c at P).

    Parameters
    ----------
    robot : Robot
    pose : array_like, shape (6,)
        [x, y, z, roll, pitch, yaw], m and rad.
    actuated : array_like, shape (m,)
        Unstrained cable lengths l_hat_a, m.
    wrench : array_like, shape (6,)
        Wrench input [f; tau] at P, base frame, N and N m (tau does not enter), the
        weight's force included.
    """
    pose = np.asarray(pose, dtype=float)
    state = cable_state(robot, pose[:3], rotation_matrix(*pose[3:6]),
                        np.asarray(actuated, dtype=float))
    return state.energy() - float(np.asarray(wrench, dtype=float)[:3] @ pose[:3])


def stiffness_matrix(robot: Robot, pose: ArrayLike, actuated: ArrayLike) -> FloatArray:
    """Stiffness K = Hessian of U in the chart [dp; theta] at ``pose``, shape (6, 6).

    Units: N/m (translation block), N (cross blocks), N m / rad (rotation block). The
    dead-load wrench adds nothing in this chart (see the module docstring).
    """
    pose = np.asarray(pose, dtype=float)
    return cable_state(robot, pose[:3], rotation_matrix(*pose[3:6]),
                       np.asarray(actuated, dtype=float)).hessian()


def scale_stiffness(stiffness: FloatArray, characteristic_length: float) -> FloatArray:
    """S K S for a stiffness K (6, 6), N/m: rotations as arcs of radius r (module docstring)."""
    return stiffness * _scales(characteristic_length)[1]


def margin(stiffness: FloatArray, characteristic_length: float) -> float:
    """Smallest eigenvalue of S K S for a stiffness K (6, 6), N/m (module docstring)."""
    return float(np.linalg.eigvalsh(scale_stiffness(stiffness, characteristic_length))[0])


def stability_margin(robot: Robot, pose: ArrayLike, actuated: ArrayLike) -> float:
    """Smallest eigenvalue of S K S, N/m; > 0 for a stable equilibrium (module docstring).

    Forces from the robot's cable model at ``pose`` (the elastic law, or the catenary).
    """
    return margin(stiffness_matrix(robot, pose, actuated), robot.characteristic_length)


def relax(robot: Robot, actuated: ArrayLike, wrench: ArrayLike, pose: ArrayLike,
          max_iterations: int = 60) -> tuple[FloatArray, FloatArray, int]:
    """Descend the potential energy from ``pose`` to a stable equilibrium (a local minimum).

    Damped Newton steps in the chart [dp; theta], with the stiffness's eigenvalues taken
    in absolute value (so that a saddle or a maximum repels instead of attracting) and an
    Armijo backtracking line search on U. Slack cables need no special case: they store no
    energy. Steps are bounded (0.2 m, 0.5 rad) so that a far seed moves by stages. A
    sagging robot's cables (:class:`CatenaryState`) first descend as straight ones, the
    cheap part of the way, then as catenaries.

    Parameters
    ----------
    robot : Robot
    actuated : array_like, shape (m,)
        Unstrained cable lengths l_hat_a, m, > 0.
    wrench : array_like, shape (6,)
        External wrench [f; tau] at P, base frame, N and N m.
    pose : array_like, shape (6,)
        Starting pose [x, y, z, roll, pitch, yaw], m and rad.
    max_iterations : int

    Returns
    -------
    pose : ndarray, shape (6,)
    tensions : ndarray, shape (m,)
        Elastic tensions there, N (0 for slack cables).
    iterations : int
    """
    actuated = np.asarray(actuated, dtype=float)
    wrench = np.asarray(wrench, dtype=float)
    pose = np.asarray(pose, dtype=float)
    iterations = 0
    if robot.cable_model != 'elastic':
        pose, _, iterations = relax(robot.straight(), actuated, wrench, pose, max_iterations)
    position, rotation = pose[:3].copy(), rotation_matrix(*pose[3:6])
    scales, outer = _scales(robot.characteristic_length)
    # Stop once the step is below a micrometre: the estimator's solver takes it from there.
    small = 1e-6
    state = cable_state(robot, position, rotation, actuated)
    energy = state.energy()
    steps = 0
    # No catenary spans the ends at the start (B beyond a cable's reach): nothing to descend.
    for steps in range(1, max_iterations + 1 if math.isfinite(energy) else 1):
        gradient, step = _descent_step(state, wrench, scales, outer)
        alpha, position, rotation, state, energy = _line_search(
            robot, actuated, wrench, position, rotation, state, energy, step,
            float(gradient @ step))
        if alpha * np.abs(step / scales).max() < small:
            break
    return (np.concatenate([position, euler_angles(rotation)]), state.tensions.copy(),
            iterations + steps)


def _descent_step(state: CableState | CatenaryState, wrench: FloatArray, scales: FloatArray,
                  outer: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(gradient, step) of one step of :func:`relax` at ``state``: the damped Newton step
    in the chart [dp; theta], the stiffness's eigenvalues in absolute value, bounded."""
    gradient = state.cable_wrench() - wrench
    values, vectors = np.linalg.eigh(state.hessian() * outer)
    values = np.maximum(np.abs(values), 1e-9 * max(1.0, float(np.abs(values).max())))
    step = -scales * (vectors @ ((vectors.T @ (scales * gradient)) / values))
    # Bound the step: 0.2 m in translation, 0.5 rad in rotation.
    bound = max(1.0, np.abs(step[:3]).max() / 0.2, np.abs(step[3:]).max() / 0.5)
    step /= bound
    return gradient, step


def _line_search(robot: Robot, actuated: FloatArray, wrench: FloatArray, position: FloatArray,
                 rotation: FloatArray, state: CableState | CatenaryState, energy: float,
                 step: FloatArray, slope: float
                 ) -> tuple[float, FloatArray, FloatArray, CableState | CatenaryState, float]:
    """Armijo backtracking on U along ``step`` from ``state`` (its energy ``energy``,
    ``slope`` the gradient along the step): (alpha, position, rotation, state, energy)
    where it stops."""
    alpha = 1.0
    while True:
        trial_position = position + alpha * step[:3]
        trial_rotation = rotation_vector_matrix(alpha * step[3:]) @ rotation
        trial = cable_state(robot, trial_position, trial_rotation, actuated, state)
        trial_energy = trial.energy()
        # U changes by the elastic energy less the dead-load wrench's work.
        change = trial_energy - energy - alpha * float(wrench @ step)
        if change <= 1e-4 * alpha * slope or alpha < 1e-10:
            return alpha, trial_position, trial_rotation, trial, trial_energy
        alpha *= 0.5


@_guarded
def catenary_stiffness(cables: Sequence[tuple[float, ...]],
                       load: tuple[float, ...] | None = None) -> FloatArray:
    """Hessian of sagging cables' energy in the chart [dp; theta], (6, 6).

    Cable i, attached at B_i = p + R b_i, pulls the platform with -c_i, c_i = H e - V z_hat
    (e the horizontal unit vector from A_i towards B_i), and (H, V) follow B_i through the
    span: d(H, V) = F^-1 P dB with F the flexibility and P = d(rho, z_BA)/dB =
    [[e, 0], [0, 0, -1]]. So its stiffness at fixed L0 is K = dc/dB = P^T F^-1 P +
    (H / rho)(I - e e^T) in the horizontal plane; with F^-1 = [[a, -b], [-b, c]],
    a = F_zV / det, b = F_xV / det, c = F_xH / det and t = H / rho,

        K = (a - t - b) E E^T + (c - t - b) Z Z^T + b (E + Z)(E + Z)^T + t I,

    E = [e; 0], Z = z_hat. With D = [I, -[R b]x] and g_w = D^T w = [w; R b x w], the
    Hessian is sum_i D^T K D, a weighted sum of g g^T over the rows g_E, g_E + g_Z and the
    three rows of D (weights a - t - b, b, t, t and c - b), plus, in the rotation block,
    the arms' own turn (p + p^T) / 2 - tr(p) I, p = sum_i c_i (R b_i)^T. The rows are
    built cable by cable in Python floats (a per-message path).

    Parameters
    ----------
    cables : sequence of tuple
        Per cable (R b_x, R b_y, R b_z, e_x, e_y, rho, H, V, F_xH, F_xV, F_zV), as floats:
        the arm (m), e, the horizontal distance from A to B (m), the forces (N) and the
        flexibility of :func:`cdpr_fk_ros.catenary.cable_span` (m/N). Over a vertical-axis
        swivel pulley, A is D (where the cable meets it) and the flexibility the effective
        span's (:func:`cdpr_fk_ros.catenary_pulley.pulley_catenary_span`, F_xV and F_zH
        averaged).
    load : tuple of 6 floats, optional
        As :func:`straight_stiffness`'s.

    Returns
    -------
    ndarray, shape (6, 6)
        N/m, N and N m / rad blocks.
    """
    rows: list[float] = []
    weights: list[float] = []
    pulls: list[tuple[float, ...]] = []
    for ax, ay, az, ex, ey, rho, h, v, f00, f01, f11 in cables:
        det = f00 * f11 - f01 * f01
        a, b, c, t = f11 / det, f01 / det, f00 / det, h / rho
        moment = ax * ey - ay * ex
        rows += (ex, ey, 0.0, -az * ey, az * ex, moment,
                 ex, ey, 1.0, ay - az * ey, az * ex - ax, moment)
        rows += _d_rows(ax, ay, az)
        weights += (a - t - b, b, t, t, c - b)
        pulls.append((h * ex, h * ey, -v, ax, ay, az))
    return _hessian(rows, weights, pulls, load)
