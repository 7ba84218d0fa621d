"""Cable models: the per-cable kernels that every cable computation is built from.

A cable model says, for one cable at one state, its residual rows, its pull on the
platform, their derivatives, its stiffness and its tensions. :class:`CableModel` is the
protocol; :class:`StraightCable` (straight elastic, Eqs. 2-3) and :class:`CatenaryCable`
(the elastic catenary, :mod:`cdpr_fk_ros.catenary`) implement it. The residual and its
Jacobian (:mod:`cdpr_fk_ros.residual`), the stability stiffness, the covariance
(:mod:`cdpr_fk_ros.uncertainty`, through the residual) and the simulator's inverse
kinematics are assembled from these kernels, so a new model is one class.

What the kernels share is not theirs: the arm R b_i and the vector d = B_i - A_i
(:func:`cdpr_fk_ros.rotation.rotate`), the pull's moment (R b_i) x c_i, the statics sums
and the platform's weight are the residual's, written once.

The exit geometry composes with the kernel: a fixed exit point A_i, or a swivel pulley
(:mod:`cdpr_fk_ros.pulley` for a straight cable, :mod:`cdpr_fk_ros.catenary_pulley` for a
sagging one), chosen per cable from the robot.

The per-cable methods work in Python floats: a robot has a few cables, and on arrays of
4-8 values each numpy call costs more than its arithmetic. Where the formulas have no
value they raise ZeroDivisionError or give NaN, which the residual turns into NaN.

Unknowns and rows are laid out by kind: unknown k of cable i is y[6 + k m + i] and row
k of cable i is r[k m + i] (straight: [s; t], rows [lengths; statics]; catenary:
[s; H; V], rows [runs; rises; statics]).
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import Any, Protocol, TYPE_CHECKING, TypeAlias

import numpy as np

from .catenary import cable_span, inverse_kinematics, length_rate
from .catenary_pulley import (pulley_catenary_span, pulley_constants,
                              pulley_inverse_kinematics)
from .equilibrium import catenary_stiffness, straight_stiffness
from .kinematics import actuated_lengths, balanced_wrench, cable_vectors, weight_moment
from .pulley import pulley_span
from .rotation import rotate_points, rotation_matrix
from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot

#: Three Python floats: a point, a vector or a pull (m, N).
Triple: TypeAlias = tuple[float, float, float]
#: One cable's state at one point, as :meth:`CableModel.spans` makes it: the arm R b
#: (three floats) and then what the model keeps, floats (the catenary's F_zH over a
#: pulley, or None).
SpanState: TypeAlias = tuple[Any, ...]
#: :meth:`CableModel.derivatives`: (row gradients, K (nine floats), rows by own, pulls by
#: own, pull).
Derivatives: TypeAlias = tuple[tuple[Triple, ...], tuple[float, ...],
                               tuple[tuple[float, ...], ...], tuple[Triple, ...], Triple]


class CableModel(Protocol):
    """One cable model for one robot: per-cable kernels and the array forms built on them.

    The residual calls its methods with their arguments by position (positional-only
    here: a model names them as it likes).

    Attributes
    ----------
    unknowns : int
        The cable's own unknowns in y (1: t; 2: H and V).
    rows : int
        The cable's residual rows.
    models_slack : bool
        Whether the active set may hold a cable slack (its first row then becomes
        sqrt(mu) q_0 / (m_E g)).
    length_scale : float
        The target's scale of a measured length (1 / r, or 1 when the length enters the
        model itself).
    tensions_need_states : bool
        Whether :meth:`end_tensions` needs the cable states (a tension the unknowns alone
        do not give, as at a catenary's tangent point on a pulley).
    tensions_from_unknowns : bool
        Whether :meth:`end_tensions` reads the unknowns alone, whatever the states (then
        the residual does not check the states it is handed).
    """

    unknowns: int
    rows: int
    models_slack: bool
    length_scale: float
    tensions_need_states: bool
    tensions_from_unknowns: bool

    def spans(self, arms: Sequence[Triple], vectors: Sequence[Triple], values: Sequence[float],
              lengths: Sequence[float], /) -> tuple[list[SpanState], list[float], list[Triple]]:
        """Each cable's state at its arm R b (m), d = B - A (m), the unknowns y (as floats:
        each cable reads its own) and its target length entry: (states, rows, pulls), each
        state a tuple beginning with the arm, ``rows`` the cables' residual rows (row k of
        cable i at k m + i) and ``pulls`` each cable's (c_x, c_y, c_z), its pull c on the
        platform (minus its force on it), N. The per-cable kernel, in a loop over the
        cables: one call per residual."""

    def derivatives(self, i: int, state: SpanState, values: Sequence[float], /) -> Derivatives:
        """Cable i's derivatives at ``state``: (row gradients, K, rows by own, pulls by own,
        pull). Row gradients: per row, d(row)/dd (three floats, d = B - A); K: dc/dd at
        fixed own unknowns, nine floats row by row; rows by own: per row, one float per own
        unknown; pulls by own: per own unknown, dc/dq (a triple); pull: c."""

    def stiffness(self, states: Sequence[SpanState], lengths: FloatArray,
                  load: tuple[float, ...] | None, /) -> FloatArray:
        """The cables' stiffness, shape (6, 6), for their states and measured lengths."""

    def end_tensions(self, y: FloatArray, lengths: FloatArray,
                     states: Sequence[SpanState] | None, /) -> tuple[FloatArray, FloatArray]:
        """Platform-end and exit-end tensions, N (from ``states`` when not None)."""

    def unknowns_for(self, pose: ArrayLike, tensions: ArrayLike, /) -> FloatArray:
        """y for a pose and platform-end tensions (a first guess where the model needs one)."""

    def pulls(self, y: FloatArray, /) -> FloatArray:
        """Per cable, a value > 0 when the cable pulls."""

    def report_jacobian(self, y: FloatArray, /) -> FloatArray:
        """d[pose; tensions]/dy, shape (6 + m, n_unknowns)."""

    def measurement_change(self, new: FloatArray, old: FloatArray, y: FloatArray,
                           slack: Sequence[int], length_scale: float | None = None,
                           /) -> FloatArray:
        """First-order change of the residual at y when the target goes from old to new."""

    def inverse_kinematics(self, pose: ArrayLike,
                           tensions: FloatArray, /) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(lengths, balanced wrench, exit-end tensions) for a pose and tensions."""


class StraightCable:
    """Straight elastic cables (Eqs. 2-3): unknown t_i, row (l_hat_i - l_i / (1 + t_i /
    E0 A0)) / r, pull t_i u_i (u_i from A_i, or from the pulley's tangent point, to B_i).

    Parameters
    ----------
    robot : Robot
    """

    unknowns = 1
    rows = 1
    models_slack = True
    tensions_need_states = False
    tensions_from_unknowns = True
    _pulleys: list[tuple[list[float], float] | None]

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.m = robot.m
        self._r = robot.characteristic_length
        self._inv_r, self._neg_r = 1.0 / self._r, -self._r
        self.length_scale = 1.0 / self._r
        # E0 A0 cable by cable, floats (one value or one per cable in the robot file).
        self._eas = robot.per_cable(robot.axial_stiffness)
        # Per cable, (swivel axis, pulley radius), or None for a fixed exit point.
        self._pulleys = list(zip(robot.pulley_axes.tolist(), robot.per_cable(
            robot.pulley_radius))) if robot.has_pulleys else [None] * robot.m

    def spans(self, arms: Sequence[Triple], vectors: Sequence[Triple], values: Sequence[float],
              goals: Sequence[float]) -> tuple[list[SpanState], list[float], list[Triple]]:
        """Per cable, the state (R b, u, l [, w, e, span, rate over a pulley]), the length
        row l / ((1 + t / E0 A0) (-r)) + l_hat / r and the pull t u."""
        states, rows, pulls = [], [], []
        neg_r = self._neg_r
        for arm, (dx, dy, dz), t, goal, ea, pulley in zip(arms, vectors, values[6:], goals,
                                                          self._eas, self._pulleys):
            if pulley is None:
                length = math.sqrt(dx * dx + dy * dy + dz * dz)
                ux, uy, uz = (dx / length, dy / length, dz / length) if length > 0.0 else \
                    (math.nan,) * 3
                states.append(arm + (ux, uy, uz, length))
            else:
                # Over a swivel pulley: the length includes the arc, u leaves the tangent
                # point, and the turn rates of u follow (:func:`pulley_span`).
                span = pulley_span(dx, dy, dz, *pulley)
                length, ux, uy, uz = span[:4]
                states.append(arm + (ux, uy, uz, length) + span[4:12])
            rows.append(length / ((1.0 + t / ea) * neg_r) + goal)
            pulls.append((t * ux, t * uy, t * uz))
        return states, rows, pulls

    def derivatives(self, i: int, state: SpanState, values: Sequence[float]) -> Derivatives:
        """dl/dd = u and dc/dd = t du/dd = t (I - u u^T) / l (over a pulley u turns in its
        plane, w, and with the plane, e: t (w w^T / span + rate e e^T)); d(row)/dt =
        l / (1 + t / E0 A0)^2 / (E0 A0 r), dc/dt = u."""
        ux, uy, uz, length = state[3:7]
        t = values[6 + i]
        ea = self._eas[i]
        inv_r = self._inv_r
        stretch = 1.0 / (1.0 + t / ea)
        scale = -stretch * inv_r
        if len(state) > 7:
            wx, wy, wz, ex, ey, ez, span, rate = state[7:15]
            a, b = t / span, t * rate
            k = (a * wx * wx + b * ex * ex, a * wx * wy + b * ex * ey, a * wx * wz + b * ex * ez,
                 a * wy * wx + b * ey * ex, a * wy * wy + b * ey * ey, a * wy * wz + b * ey * ez,
                 a * wz * wx + b * ez * ex, a * wz * wy + b * ez * ey, a * wz * wz + b * ez * ez)
        else:
            c = t / length
            k = (c - c * ux * ux, -c * ux * uy, -c * ux * uz,
                 -c * uy * ux, c - c * uy * uy, -c * uy * uz,
                 -c * uz * ux, -c * uz * uy, c - c * uz * uz)
        return (((ux * scale, uy * scale, uz * scale),), k,
                ((length * stretch * stretch * (inv_r / ea),),), ((ux, uy, uz),),
                (t * ux, t * uy, t * uz))

    def stiffness(self, states: Sequence[SpanState], lengths: FloatArray,
                  load: tuple[float, ...] | None) -> FloatArray:
        """:func:`cdpr_fk_ros.equilibrium.straight_stiffness`, tensions from the elastic law
        at the measured lengths."""
        cables = []
        for state, actuated, ea in zip(states, lengths.tolist(), self._eas):
            k = ea / actuated
            cables.append(state + (k, max(k * (state[6] - actuated), 0.0)))
        return straight_stiffness(cables, load)

    def end_tensions(self, y: FloatArray, lengths: FloatArray,
                     states: Sequence[SpanState] | None) -> tuple[FloatArray, FloatArray]:
        """Both y[6:] (one array, twice): a straight cable's tension is one."""
        tensions = y[6:]
        return tensions, tensions

    def unknowns_for(self, pose: ArrayLike, tensions: ArrayLike) -> FloatArray:
        """[pose; tensions]."""
        return np.concatenate([pose, tensions])

    def pulls(self, y: FloatArray) -> FloatArray:
        """t_i."""
        return y[6:]

    def report_jacobian(self, y: FloatArray) -> FloatArray:
        """The identity, shape (6 + m, 6 + m)."""
        return np.eye(6 + self.m)

    def measurement_change(self, new: FloatArray, old: FloatArray, y: FloatArray,
                           slack: Sequence[int], length_scale: float | None = None) -> FloatArray:
        """new - old (the residual is target + model(y)), but for the rows of the cables
        held ``slack``, which do not depend on it."""
        change = new - old
        if slack:
            change[..., list(slack)] = 0.0
        return change

    def inverse_kinematics(self, pose: ArrayLike,
                           tensions: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Lengths (Eqs. 3 and 7), the wrench those tensions balance, and the tensions."""
        return (actuated_lengths(self.robot, pose, tensions),
                balanced_wrench(self.robot, pose, tensions), np.array(tensions, dtype=float))


class CatenaryCable:
    """Sagging cables (the elastic catenary): unknowns (H_i, V_i), the horizontal and
    vertical components of the cable's force on the platform at B_i; rows (rho_i - x_i) / r
    and (z_BA,i - z_i) / r, rho_i the horizontal distance from B_i to A_i, z_BA,i the
    height of A_i above B_i and (x_i, z_i) the catenary's span for L0_i
    (:func:`cdpr_fk_ros.catenary.cable_span`); pull c_i = [H_i e_i; -V_i], e_i the
    horizontal unit vector from A_i towards B_i. Over a vertical-axis swivel pulley A_i is
    D_i, where the cable meets the pulley, and the span the effective one from B_i to D_i
    (:func:`cdpr_fk_ros.catenary_pulley.pulley_catenary_span`).

    Parameters
    ----------
    robot : Robot
        With ``cable_model == 'catenary'``.
    """

    unknowns = 2
    rows = 2
    #: A slack catenary cable (one that piles up or hangs free) is not modelled.
    models_slack = False
    length_scale = 1.0
    #: The states' tensions when given (their T_B and T_A), else from (H, V).
    tensions_from_unknowns = False
    _pulleys: list[tuple[float, float] | None]

    def __init__(self, robot: Robot) -> None:
        if robot.cable_model != 'catenary':
            raise ValueError(f'CatenaryCable needs a catenary robot, got {robot.cable_model}')
        self.robot = robot
        self.m = m = robot.m
        self._r = robot.characteristic_length
        self._inv_r = 1.0 / self._r
        self._w = robot.cable_weight
        self._ea = robot.axial_stiffness
        # w and E0 A0 cable by cable, floats.
        self._constants = list(zip(robot.per_cable(robot.cable_weight),
                                   robot.per_cable(robot.axial_stiffness)))
        # Per cable, (r, sigma) of its vertical-axis swivel pulley, or None for a fixed exit
        # point; the indices of those with a pulley.
        constants = pulley_constants(robot) or [(0.0, 1.0)] * m
        self._pulleys = [None if radius == 0.0 else (radius, sigma)
                         for radius, sigma in constants]
        self._pulley_cables = [i for i, pulley in enumerate(self._pulleys) if pulley]
        self.tensions_need_states = bool(self._pulley_cables)
        self._diag = np.arange(m)

    def spans(self, arms: Sequence[Triple], vectors: Sequence[Triple], values: Sequence[float],
              lengths: Sequence[float]) -> tuple[list[SpanState], list[float], list[Triple]]:
        """Per cable, the state (R b, e, rho, H, V, F_xH, F_xV, F_zV, F_zH over a pulley or
        None, T_B, T_A), the rows (rho - x) / r (all cables') then (-d_z - z) / r, and the
        pull [H e; -V]."""
        m = self.m
        states, runs, rises, pulls = [], [], [], []
        inv_r = self._inv_r
        for arm, (dx, dy, dz), h, v, length, (weight, ea), pulley in zip(
                arms, vectors, values[6:6 + m], values[6 + m:], lengths, self._constants,
                self._pulleys):
            if pulley is None:
                x, z, f00, f01, f11, tb, ta = cable_span(h, v, length, weight, ea)
                crossed = None
            else:
                # Over a swivel pulley: the effective span from B to D (arc and tangent
                # point included) and its flexibility, whose F_zH is kept apart.
                x, z, f00, f01, crossed, f11, tb, ta = pulley_catenary_span(
                    h, v, length, weight, ea, *pulley)[:8]
            rho = math.hypot(dx, dy)
            ex, ey = (dx / rho, dy / rho) if rho > 0.0 else (math.nan, math.nan)
            states.append(arm + (ex, ey, rho, h, v, f00, f01, f11, crossed, tb, ta))
            runs.append((rho - x) * inv_r)
            rises.append((-dz - z) * inv_r)
            pulls.append((h * ex, h * ey, -v))
        return states, runs + rises, pulls

    def derivatives(self, i: int, state: SpanState, values: Sequence[float]) -> Derivatives:
        """rho and e follow d's horizontal part (drho/dd = [e; 0], dc/dd = H (I - e e^T) /
        rho in the horizontal plane), the height of A above B its vertical one; d(x, z)/
        d(H, V) is the flexibility (over a pulley its F_zH, not F_xV, in the rise row), and
        dc/d(H, V) = ([e; 0], -z_hat)."""
        ex, ey, rho, h, v, f00, f01, f11, crossed = state[3:12]
        inv_r = self._inv_r
        c = h / rho
        f_zh = f01 if crossed is None else crossed
        return (((ex * inv_r, ey * inv_r, 0.0), (0.0, 0.0, -inv_r)),
                (c - c * ex * ex, -c * ex * ey, 0.0, -c * ey * ex, c - c * ey * ey, 0.0,
                 0.0, 0.0, 0.0),
                ((-f00 * inv_r, -f01 * inv_r), (-f_zh * inv_r, -f11 * inv_r)),
                ((ex, ey, 0.0), (0.0, 0.0, -1.0)), (h * ex, h * ey, -v))

    def stiffness(self, states: Sequence[SpanState], lengths: FloatArray,
                  load: tuple[float, ...] | None) -> FloatArray:
        """:func:`cdpr_fk_ros.equilibrium.catenary_stiffness` on the states' flexibility.
        Over a pulley the flexibility's F_xV and F_zH differ by ~ w / EA of them (the
        arc's neglected weight): it takes their mean."""
        return catenary_stiffness([
            state[:11] if state[11] is None else
            state[:9] + (0.5 * (state[9] + state[11]), state[10]) for state in states], load)

    def end_tensions(self, y: FloatArray, lengths: FloatArray,
                     states: Sequence[SpanState] | None) -> tuple[FloatArray, FloatArray]:
        """T_B and T_A: the states' (over a pulley T_A is at the tangent point T, which the
        arc carries to the winch), else from (H, V) and w L0."""
        m = self.m
        if states is None and self._pulley_cables:
            raise ValueError('the catenary over pulleys needs its states for the tensions')
        if states is not None:
            return (np.array([state[12] for state in states]),
                    np.array([state[13] for state in states]))
        h, v = y[6:6 + m], y[6 + m:]
        return np.hypot(h, v), np.hypot(h, v + self._w * lengths)

    def unknowns_for(self, pose: ArrayLike, tensions: ArrayLike) -> FloatArray:
        """The force along the chord from B to A (a first guess: the sag turns it), at
        least 1 % of m_E g / m (a catenary cable always pulls)."""
        tensions = np.maximum(tensions, 0.01 * self.robot.weight / self.m)
        d = cable_vectors(self.robot, np.asarray(pose, dtype=float))
        chord = np.linalg.norm(d, axis=1)
        rho = np.hypot(d[:, 0], d[:, 1])
        return np.concatenate([pose, tensions * rho / chord, -tensions * d[:, 2] / chord])

    def pulls(self, y: FloatArray) -> FloatArray:
        """H_i."""
        return y[6:6 + self.m]

    def report_jacobian(self, y: FloatArray) -> FloatArray:
        """T = sqrt(H^2 + V^2): shape (6 + m, 6 + 2m)."""
        m = self.m
        h, v = y[6:6 + m], y[6 + m:]
        tension = np.hypot(h, v)
        out = np.zeros((6 + m, 6 + 2 * m))
        out[:6, :6] = np.eye(6)
        out[6 + self._diag, 6 + self._diag] = h / tension
        out[6 + self._diag, 6 + m + self._diag] = v / tension
        return out

    def measurement_change(self, new: FloatArray, old: FloatArray, y: FloatArray,
                           slack: Sequence[int] = (),
                           length_scale: float | None = None) -> FloatArray:
        """The statics rows change by new - old; the span rows by -(dx, dz)/dL0 dL0 / r
        (:func:`cdpr_fk_ros.catenary.length_rate`)."""
        m = self.m
        if new.ndim == old.ndim == y.ndim == 1:          # one measurement: per message
            diff = (new - old).tolist()
            values = y.tolist()
            scale = -self._r
            runs, rises = [], []
            for h, v, length, change, (weight, ea), pulley in zip(
                    values[6:6 + m], values[6 + m:], old[:m].tolist(), diff,
                    self._constants, self._pulleys):
                if pulley is not None:          # d(x_eff, z_eff)/dL0 over the pulley
                    rate_x, rate_z = pulley_catenary_span(h, v, length, weight, ea,
                                                          *pulley)[8:10]
                else:
                    try:
                        rate_x, rate_z = length_rate(h, v, length, weight, ea)
                    except ZeroDivisionError:       # H = V_A = 0: no tangent
                        rate_x = rate_z = math.nan
                change /= scale
                runs.append(rate_x * change)
                rises.append(rate_z * change)
            return np.array(runs + rises + diff[m:])
        new2, old2, y2 = np.atleast_2d(new, old, y)
        if self._pulley_cables:                 # row by row, as one measurement each
            n = max(len(new2), len(old2), len(y2))
            rows = [np.broadcast_to(a, (n, a.shape[1])) for a in (new2, old2, y2)]
            out = np.array([self.measurement_change(*row) for row in zip(*rows)])
            return out[0] if np.ndim(old) == 1 and np.ndim(y) == 1 else out
        rate_x, rate_z = length_rate(y2[:, 6:6 + m], y2[:, 6 + m:], old2[:, :m], self._w,
                                     self._ea)
        change = (new2 - old2)[:, :m] / -self._r
        out = np.concatenate([rate_x * change, rate_z * change, (new2 - old2)[:, m:]],
                             axis=1)
        return out[0] if np.ndim(old) == 1 and np.ndim(y) == 1 else out

    def inverse_kinematics(self, pose: ArrayLike,
                           tensions: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """L0 (:func:`cdpr_fk_ros.catenary.inverse_kinematics`; over a pulley the span from
        B to D is the effective one, and the exit-end tension the one at T), the wrench
        [sum c_i; sum (R b_i) x c_i] less the weight's moment about P, and T_A."""
        pose = np.asarray(pose, dtype=float)
        robot = self.robot
        arms = rotate_points(robot.attachment_points, rotation_matrix(*pose[3:6]))
        d = arms + (pose[:3] - robot.exit_points)
        rho = np.hypot(d[:, 0], d[:, 1])
        lengths, h, v = inverse_kinematics(rho, -d[:, 2], tensions, self._w, self._ea)
        exit_tensions = np.hypot(h, v + self._w * lengths)
        # (The cables of _pulley_cables have a pulley: not None.)
        for i in self._pulley_cables:
            weight, ea = self._constants[i]
            lengths[i], h[i], v[i] = pulley_inverse_kinematics(
                rho[i], -d[i, 2], float(tensions[i]), weight, ea,
                *self._pulleys[i])  # type: ignore[misc]
            exit_tensions[i] = pulley_catenary_span(
                h[i], v[i], lengths[i], weight, ea, *self._pulleys[i])[7]  # type: ignore[misc]
        pulls = np.column_stack([d[:, :2] * (h / rho)[:, None], -v])
        wrench = np.concatenate([pulls.sum(axis=0), np.cross(arms, pulls).sum(axis=0)
                                 - weight_moment(robot, pose)])
        return lengths, wrench, exit_tensions


def cable_model(robot: Robot) -> CableModel:
    """The robot's cable model: :class:`CatenaryCable` or :class:`StraightCable`."""
    return CatenaryCable(robot) if robot.cable_model == 'catenary' else StraightCable(robot)
