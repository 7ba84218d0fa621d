"""The homogenized loss of Eq. (10) as a residual vector, with its analytic Jacobian.

Both solvers (Levenberg-Marquardt and UFKNN) minimize L_hat(y) = |r(y)|^2 with

    r(y) = [ (l_hat - xi(s, t)) / r ;  sqrt(mu) (w_e - W(s) t) / (m_E g) ],

y = [s; t] (6 + m unknowns) and m + 6 residuals: a square system whose root is the
geometrico-static solution. A cable that the estimator's active set holds slack has its
length row replaced by sqrt(mu) t_i / (m_E g): it carries no tension, whatever its length
(the estimator checks that its ends are then no farther apart than its length). The active
set is an argument, ``slack`` (the indices of the cables held slack, :func:`slack_cables`):
a residual class holds the robot and nothing that changes between calls.

The residual is assembled from the robot's cable model (:mod:`cdpr_fk_ros.cable_models`):
per cable the model gives its rows, its pull and their derivatives; this module adds what
every model shares, once: the arm R b_i and d = B_i - A_i, the pulls' sums and moments
about P, the platform's weight, the slack rows and the homogenization.

This module is the per-message hot path. A residual is computed cable by cable in Python
floats: a robot has a few cables, and on arrays of 4-8 values each numpy call costs more
than its arithmetic. :meth:`states` returns each cable's state with the residual, as a
:class:`CableStates` value that the caller holds and hands back to the Jacobian
(:meth:`jacobian`), the stability check (:meth:`stiffness`) and the tensions at the same
point, so that they do not compute it again: nothing is cached behind the caller's back.
Where the formulas have no value (a cable of no length, a catenary exactly vertical) the
result is NaN, which the solvers refuse.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import NamedTuple, TYPE_CHECKING

import numpy as np

from .cable_models import CableModel, CatenaryCable, SpanState, StraightCable, cable_model
from .kinematics import platform_weight
from .rotation import rotate_each, rotation_and_derivatives, rotation_elements
from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot

DEFAULT_MU = 50.0


def _turns(attachment_points: FloatArray, y: FloatArray) -> list[list[list[float]]]:
    """Per cable, dR/dphi_k b_i for the three angles: the angle columns of d(B_i - A_i)/ds
    (triples of floats; the position columns are the identity's)."""
    return (attachment_points @ rotation_and_derivatives(y[3], y[4], y[5])[1:]
            .transpose(0, 2, 1)).transpose(1, 0, 2).tolist()


def slack_cables(taut: ArrayLike) -> tuple[int, ...]:
    """The active set as the residuals take it: the indices of the cables held slack
    (tuple of int) where ``taut`` (bool, shape (m,)) is False."""
    flags: Sequence[bool] = taut.tolist() if isinstance(taut, np.ndarray) else \
        list(taut)  # type: ignore[arg-type]
    return tuple(i for i, held in enumerate(flags) if not held)


class CableStates(NamedTuple):
    """What a residual computed at one point, for the Jacobian, the stiffness and the
    tensions at the same point: a value the caller holds (from :meth:`states`), valid for
    the y and target it was computed at (``key`` identifies them).

    Attributes
    ----------
    y : ndarray
        The unknowns it was computed at (not copied: do not change it in place).
    key : bytes
        y's bytes and the target's lengths' bytes; b'' where the residual has no value.
    residual : ndarray
        r(y).
    cables : list of tuple, or None
        Per cable its state (the cable model's :meth:`spans`: it begins with the arm R b;
        the catenary's holds its tensions at both ends); None where the residual has no
        value.
    load : tuple, or None
        The weight's (pull, arm) for the stiffness forms; None with the centre of mass at P.
    slack : tuple of int
        The cables held slack.
    """
    y: FloatArray
    key: bytes
    residual: FloatArray
    cables: list[SpanState] | None
    load: tuple[float, ...] | None
    slack: tuple[int, ...] = ()


class CableResidual:
    """Residual r(y) and Jacobian dr/dy of the homogenized loss (Eq. 10) for one robot and
    one cable model.

    Unknowns y = [s; q] (6 + k m: the pose, then each cable's own unknowns, k per cable,
    by kind); rows [the cables' rows (by kind); sqrt(mu) (w_e - [sum c_i; sum (R b_i) x
    c_i / r]) / (m_E g)], c_i each cable's pull, with the weight's moment about P when the
    centre of mass is away from P: a square system whose root is the geometrico-static
    solution.

    Parameters
    ----------
    robot : Robot
    mu : float
        Penalty weight of the static-equilibrium term (Table 1: 50), > 0.
    model : CableModel, optional
        The cable model (:mod:`cdpr_fk_ros.cable_models`); default the robot's.
    """

    def __init__(self, robot: Robot, mu: float = DEFAULT_MU,
                 model: CableModel | None = None) -> None:
        if not np.isfinite(mu) or mu <= 0:
            raise ValueError(f'mu must be finite and > 0, got {mu!r}')
        self.robot = robot
        self.mu = float(mu)
        self.m = m = robot.m
        self.model: CableModel = cable_model(robot) if model is None else model
        self.n_unknowns = 6 + self.model.unknowns * m
        self.n_rows = self.model.rows * m + 6
        self._b = robot.attachment_points
        self._r = robot.characteristic_length
        self._sw = np.sqrt(self.mu) / robot.weight
        # Per-row scale of the wrench residual: forces / (m_E g), moments / (r m_E g).
        self._wscale = -self._sw * np.array([1.0, 1.0, 1.0] + [1.0 / self._r] * 3)
        self._target_scale = np.concatenate([np.full(m, self.model.length_scale),
                                             -self._wscale])
        # The robot as floats, cable by cable (the per-message path).
        self._attachments = self._b.tolist()
        self._exits = robot.exit_points.tolist()
        self._statics_scale = self._wscale.tolist()
        self._weight = platform_weight(robot)
        self.models_slack = self.model.models_slack

    def target(self, x: FloatArray) -> FloatArray:
        """Constant part of the residual for one measurement.

        Parameters
        ----------
        x : ndarray, shape (m + 6,)
            [l_hat; f; tau]: measured actuated cable lengths (m), then the wrench input on
            the platform at P, base frame (N, N m).

        Returns
        -------
        ndarray, shape (m + 6,)
            [l_hat * length_scale; sqrt(mu) w_e / (m_E g)] with w_e = [f; tau / r].
        """
        return x * self._target_scale

    def _key(self, y: FloatArray, x: FloatArray) -> bytes:
        """The key of states computed at y for the measurement x."""
        return y.tobytes() + (x[:self.m] * self._target_scale[:self.m]).tobytes()

    def states(self, y: FloatArray, target: FloatArray,
               slack: tuple[int, ...] = ()) -> CableStates:
        """The residual at y and each cable's state (:class:`CableStates`).

        Parameters
        ----------
        y : ndarray, shape (n_unknowns,)
        target : ndarray, shape (m + 6,)
            From :meth:`target`.
        slack : tuple of int
            The cables held slack (:func:`slack_cables`); () for all taut.
        """
        try:
            return self._states(y, target, slack)
        except ZeroDivisionError:
            return CableStates(y, b'', np.full(self.n_rows, math.nan), None, None, slack)

    def _states(self, y: FloatArray, target: FloatArray,
                slack: tuple[int, ...]) -> CableStates:
        m = self.m
        values = y.tolist()
        px, py, pz = values[:3]
        rotation = rotation_elements(*values[3:6])
        arms = rotate_each(rotation, self._attachments)
        cables, rows, pulls = self.model.spans(
            arms, [(px + arm_x - ax, py + arm_y - ay, pz + arm_z - az) for (arm_x, arm_y, arm_z),
                   (ax, ay, az) in zip(arms, self._exits)], values, target[:m].tolist())
        # The pulls c and their moments (R b) x c.
        fx = fy = fz = mx = my = mz = 0.0
        for (arm_x, arm_y, arm_z), (cx, cy, cz) in zip(arms, pulls):
            fx += cx
            fy += cy
            fz += cz
            mx += arm_y * cz - arm_z * cy
            my += arm_z * cx - arm_x * cz
            mz += arm_x * cy - arm_y * cx
        sums, load = (fx, fy, fz, mx, my, mz), None
        if self._weight is not None:
            arm = self._weight.arm(rotation)
            sums, load = self._weight.add_moment(sums, arm), self._weight.load(arm)
        for i in slack:
            rows[i] = values[6 + i] * self._sw
        # The wrench rows, scale * [sum of forces; sum of moments] + target.
        rows += [value * k + goal for value, k, goal in
                 zip(sums, self._statics_scale, target[m:].tolist())]
        return CableStates(y, y.tobytes() + target[:m].tobytes(), np.array(rows), cables,
                           load, slack)

    def residual(self, y: FloatArray, target: FloatArray,
                 slack: tuple[int, ...] = ()) -> FloatArray:
        """r(y), ndarray shape (n_rows,); see :meth:`states`."""
        return self.states(y, target, slack).residual

    def jacobian(self, states: CableStates) -> FloatArray:
        """dr/dy at the point of ``states`` (from :meth:`states`), on its cable states (not
        computed again), shape (n_rows, n_unknowns); NaN where it has no value.

        Per cable, d(B - A)/ds is the identity for the position and dR/dphi_k b for the
        angles; the model gives its rows' and its pull's derivatives along them and along
        its own unknowns, and the pull's moment changes by d(R b)/ds x c + (R b) x dc/ds.
        """
        if states.cables is not None:
            try:
                return self._jacobian(states)
            except ZeroDivisionError:
                pass
        return np.full((self.n_rows, self.n_unknowns), math.nan)

    def _jacobian(self, states: CableStates) -> FloatArray:
        """The Jacobian on ``states``' cables. Long, as its sums are written out in local
        floats, column by column: it runs on every message, and list updates cost more
        than the arithmetic."""
        y = states.y
        m, n = self.m, self.n_unknowns
        derivatives = self.model.derivatives
        values = y.tolist()
        rows = [[0.0] * n for _ in range(self.n_rows - 6)]
        statics = [[0.0] * n for _ in range(6)]
        # Sums over the cables of dc/ds (forces, f) and of the moments' change (g), for the
        # position columns (0-2: dd/dp = I, so dc/dp = K and the moment's (R b) x K) and the
        # angle columns (3-5: dd/dphi = t = dR/dphi b, dc = K t, and the moment's
        # t x c + (R b) x K t).
        f00 = f01 = f02 = f03 = f04 = f05 = 0.0
        f10 = f11 = f12 = f13 = f14 = f15 = 0.0
        f20 = f21 = f22 = f23 = f24 = f25 = 0.0
        g00 = g01 = g02 = g03 = g04 = g05 = 0.0
        g10 = g11 = g12 = g13 = g14 = g15 = 0.0
        g20 = g21 = g22 = g23 = g24 = g25 = 0.0
        # (states.cables is not None: :meth:`jacobian` sees to it.)
        for i, (cable, ((ux, uy, uz), (vx, vy, vz), (wx, wy, wz))) in enumerate(
                zip(states.cables, _turns(self._b, y))):  # type: ignore[arg-type]
            ax, ay, az = cable[:3]
            gradients, (k00, k01, k02, k10, k11, k12, k20, k21, k22), by_own, own_pulls, \
                (cx, cy, cz) = derivatives(i, cable, values)
            for k, ((gx, gy, gz), own_part) in enumerate(zip(gradients, by_own)):
                row = rows[k * m + i]
                row[:6] = (gx, gy, gz, gx * ux + gy * uy + gz * uz, gx * vx + gy * vy + gz * vz,
                           gx * wx + gy * wy + gz * wz)
                for j, value in enumerate(own_part):
                    row[6 + j * m + i] = value
            f00 += k00
            f01 += k01
            f02 += k02
            f10 += k10
            f11 += k11
            f12 += k12
            f20 += k20
            f21 += k21
            f22 += k22
            g00 += ay * k20 - az * k10
            g01 += ay * k21 - az * k11
            g02 += ay * k22 - az * k12
            g10 += az * k00 - ax * k20
            g11 += az * k01 - ax * k21
            g12 += az * k02 - ax * k22
            g20 += ax * k10 - ay * k00
            g21 += ax * k11 - ay * k01
            g22 += ax * k12 - ay * k02
            dx, dy, dz = k00 * ux + k01 * uy + k02 * uz, k10 * ux + k11 * uy + k12 * uz, \
                k20 * ux + k21 * uy + k22 * uz
            f03 += dx
            f13 += dy
            f23 += dz
            g03 += ay * dz - az * dy + uy * cz - uz * cy
            g13 += az * dx - ax * dz + uz * cx - ux * cz
            g23 += ax * dy - ay * dx + ux * cy - uy * cx
            dx, dy, dz = k00 * vx + k01 * vy + k02 * vz, k10 * vx + k11 * vy + k12 * vz, \
                k20 * vx + k21 * vy + k22 * vz
            f04 += dx
            f14 += dy
            f24 += dz
            g04 += ay * dz - az * dy + vy * cz - vz * cy
            g14 += az * dx - ax * dz + vz * cx - vx * cz
            g24 += ax * dy - ay * dx + vx * cy - vy * cx
            dx, dy, dz = k00 * wx + k01 * wy + k02 * wz, k10 * wx + k11 * wy + k12 * wz, \
                k20 * wx + k21 * wy + k22 * wz
            f05 += dx
            f15 += dy
            f25 += dz
            g05 += ay * dz - az * dy + wy * cz - wz * cy
            g15 += az * dx - ax * dz + wz * cx - wx * cz
            g25 += ax * dy - ay * dx + wx * cy - wy * cx
            # The cable's own unknowns: dc/dq, and its moment (R b) x dc/dq.
            for j, (dx, dy, dz) in enumerate(own_pulls):
                col = 6 + j * m + i
                statics[0][col], statics[1][col], statics[2][col] = dx, dy, dz
                statics[3][col] = ay * dz - az * dy
                statics[4][col] = az * dx - ax * dz
                statics[5][col] = ax * dy - ay * dx
        for row, block in zip(statics, ((f00, f01, f02, f03, f04, f05),
                                        (f10, f11, f12, f13, f14, f15),
                                        (f20, f21, f22, f23, f24, f25),
                                        (g00, g01, g02, g03, g04, g05),
                                        (g10, g11, g12, g13, g14, g15),
                                        (g20, g21, g22, g23, g24, g25))):
            row[:6] = block
        for i in states.slack:
            rows[i] = [0.0] * n
            rows[i][6 + i] = self._sw
        if self._weight is not None:
            self._weight.add_jacobian(statics, y)
        return np.array(rows + [[value * k for value in row]
                                for row, k in zip(statics, self._statics_scale)])

    def evaluate(self, y: FloatArray, target: FloatArray,
                 slack: tuple[int, ...] = ()) -> tuple[FloatArray, FloatArray]:
        """Residual and Jacobian at y.

        Parameters
        ----------
        y : ndarray, shape (n_unknowns,)
            [x, y, z, roll, pitch, yaw, then each cable's own unknowns] in m, rad and N.
        target : ndarray, shape (m + 6,)
            From :meth:`target`.
        slack : tuple of int
            The cables held slack (:func:`slack_cables`).

        Returns
        -------
        residual : ndarray, shape (n_rows,)
        jacobian : ndarray, shape (n_rows, n_unknowns)
            dr/dy (a noisy measurement needs one on every message).
        """
        states = self.states(y, target, slack)
        return states.residual, self.jacobian(states)

    def stiffness(self, y: FloatArray, x: FloatArray,
                  states: CableStates | None = None) -> FloatArray:
        """Stiffness of the solution y for the measurement x, shape (6, 6): the Hessian of
        the cables' energy (see :func:`cdpr_fk_ros.equilibrium.stiffness_matrix`).

        On the cable states of ``states`` when they were computed at y and these lengths
        (a solver's last step), so that the per-message check does not compute them
        again; otherwise a residual at y computes them.
        """
        if states is None or states.key != self._key(y, x):
            states = self.states(y, self.target(x))
        if states.cables is None:                   # a residual with no value
            return np.full((6, 6), math.nan)
        return self.model.stiffness(states.cables, x[:self.m], states.load)

    def tensions(self, y: FloatArray, x: FloatArray,
                 states: CableStates | None = None) -> tuple[FloatArray, FloatArray]:
        """Platform-end and exit-end tensions of a solution y for the measurement x, N
        (from ``states`` when it was computed at y and these lengths)."""
        if self.model.tensions_from_unknowns:
            # The unknowns alone give them (straight cables): no states to check.
            return self.model.end_tensions(y, x[:self.m], None)
        if states is not None and states.key != self._key(y, x):
            states = None
        if states is None and self.model.tensions_need_states:
            states = self.states(y, self.target(x))
        return self.model.end_tensions(y, x[:self.m],
                                       None if states is None else states.cables)

    def unknowns(self, pose: ArrayLike, tensions: ArrayLike) -> FloatArray:
        """The unknowns y for a pose and platform-end tensions (the model's)."""
        return self.model.unknowns_for(pose, tensions)

    def pulls(self, y: FloatArray) -> FloatArray:
        """Per cable, a value > 0 when the cable pulls (t_i; H_i)."""
        return self.model.pulls(y)

    def report_jacobian(self, y: FloatArray) -> FloatArray:
        """d[pose; tensions]/dy, shape (6 + m, n_unknowns)."""
        return self.model.report_jacobian(y)

    def measurement_change(self, new: FloatArray, old: FloatArray, y: FloatArray,
                           slack: Sequence[int] = ()) -> FloatArray:
        """First-order change of the residual at y when the target goes from old to new
        (rows of 2-D arrays alike), the cables ``slack`` held slack."""
        return self.model.measurement_change(new, old, y, slack)

    def inverse_kinematics(self, pose: ArrayLike,
                           tensions: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Lengths, balanced wrench and exit-end tensions for a pose and platform-end
        tensions.

        Returns
        -------
        lengths : ndarray, shape (m,)
            Unstrained lengths, m.
        wrench : ndarray, shape (6,)
            The wrench input [f; tau] (N, N m) those tensions balance at the pose.
        exit_tensions : ndarray, shape (m,)
            N.
        """
        return self.model.inverse_kinematics(pose, tensions)


class GeometricoStaticResidual(CableResidual):
    """The straight elastic cables' residual (:class:`cdpr_fk_ros.cable_models.
    StraightCable`): y = [s; t], rows [(l_hat - xi(s, t)) / r; statics].

    Parameters
    ----------
    robot : Robot
        Its cables taken as straight, whatever its ``cable_model``.
    mu : float
    """

    def __init__(self, robot: Robot, mu: float = DEFAULT_MU) -> None:
        super().__init__(robot, mu, StraightCable(robot))


class CatenaryResidual(CableResidual):
    """The sagging cables' residual (:class:`cdpr_fk_ros.cable_models.CatenaryCable`):
    y = [s; H; V], rows [(rho - x) / r; (z_BA - z) / r; statics]. The lengths enter
    through the catenary, so the target keeps them as they are: [L0; sqrt(mu) w_e /
    (m_E g)].

    Parameters
    ----------
    robot : Robot
        With ``cable_model == 'catenary'``.
    mu : float
    """

    def __init__(self, robot: Robot, mu: float = DEFAULT_MU) -> None:
        if not np.isfinite(mu) or mu <= 0:
            raise ValueError(f'mu must be finite and > 0, got {mu!r}')
        super().__init__(robot, mu, CatenaryCable(robot))


def make_residual(robot: Robot, mu: float = DEFAULT_MU) -> CableResidual:
    """The residual of the robot's cable model: straight elastic or catenary."""
    return CableResidual(robot, mu)
