"""The homogenized loss of Eq. (10) as a residual vector, with its analytic Jacobian.

Both solvers (Levenberg-Marquardt and UFKNN) minimize L_hat(y) = |r(y)|^2 with

    r(y) = [ (l_hat - xi(s, t)) / r ;  sqrt(mu) (w_e - W(s) t) / (m_E g) ],

y = [s; t] (6 + m unknowns) and m + 6 residuals: a square system whose root is the
geometrico-static solution. A cable that the estimator's active set holds slack has its
length row replaced by sqrt(mu) t_i / (m_E g): it carries no tension, whatever its length
(the estimator checks that its ends are then no farther apart than its length). The active
set is an argument, ``slack`` (the indices of the cables held slack, :func:`slack_cables`):
a residual class holds the robot and nothing that changes between calls.

This module is the per-message hot path. A residual is computed cable by cable in Python
floats: a robot has a few cables, and on arrays of 4-8 values each numpy call costs more
than its arithmetic. :meth:`states` returns each cable's state with the residual, as a
:class:`CableStates` value that the caller holds and hands back to the Jacobian
(:meth:`jacobian`), the stability check (:meth:`stiffness`) and the tensions at the same
point, so that they do not compute it again: nothing is cached behind the caller's back.
Where the formulas have no value (a cable of no length, a catenary exactly vertical) the
result is NaN, which the solvers refuse.
"""

import math
from typing import NamedTuple, Optional

import numpy as np

from .catenary import cable_span, inverse_kinematics, length_rate
from .catenary_pulley import (pulley_catenary_span, pulley_constants,
                              pulley_inverse_kinematics)
from .pulley import pulley_span
from .equilibrium import catenary_stiffness, straight_stiffness
from .kinematics import (actuated_lengths, balanced_wrench, platform_weight,
                         rotation_and_derivatives, rotation_elements, rotation_matrix,
                         weight_moment)

DEFAULT_MU = 50.0

# d(B_i - A_i)/d(x, y, z): the position columns of the per-cable Jacobians.
_POSITION_COLUMNS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _columns(attachment_points, y):
    """Per cable, the six columns of d(B_i - A_i)/ds: the identity's for the position,
    dR/dphi_k b_i for the angles (triples of floats)."""
    turns = (attachment_points @ rotation_and_derivatives(y[3], y[4], y[5])[1:]
             .transpose(0, 2, 1)).transpose(1, 0, 2).tolist()
    return [_POSITION_COLUMNS + tuple(turn) for turn in turns]


def _statics(sums, scale, target):
    """The wrench rows, scale * [sum of forces; sum of moments] + target (6 floats)."""
    return [value * k + goal for value, k, goal in zip(sums, scale, target.tolist())]


def slack_cables(taut):
    """The active set as the residuals take it: the indices of the cables held slack
    (tuple of int) where ``taut`` (bool, shape (m,)) is False."""
    return tuple(np.flatnonzero(~np.asarray(taut, dtype=bool)).tolist())


class CableStates(NamedTuple):
    """What a residual computed at one point, for the Jacobian, the stiffness and the
    tensions at the same point: a value the caller holds (from :meth:`states`), valid for
    the y and target it was computed at (``key`` identifies them).

    Attributes
    ----------
    y : ndarray
        The unknowns it was computed at (not copied: do not change it in place).
    key : bytes
        The straight model's pose bytes, the catenary's y and L0 bytes; b'' where the
        residual has no value.
    residual : ndarray
        r(y).
    cables : list of tuple, or None
        Per cable its state (see the residual class); None where the residual has no value.
    load : tuple, or None
        The weight's (pull, arm) for the stiffness forms; None with the centre of mass at P.
    slack : tuple of int
        The cables held slack.
    platform_end, exit_end : list of float, or None
        The catenary's tensions at its two ends, N.
    crossed : dict, or None
        Over pulleys, {cable: F_zH} (catenary).
    """
    y: np.ndarray
    key: bytes
    residual: np.ndarray
    cables: Optional[list]
    load: Optional[tuple]
    slack: tuple = ()
    platform_end: Optional[list] = None
    exit_end: Optional[list] = None
    crossed: Optional[dict] = None


class _Residual:
    """What both residual classes do alike: the residual, the Jacobian and (r, J) from one
    :class:`CableStates` each, NaN where they have no value (no geometry, a division by
    zero)."""

    def states(self, y, target, slack=()):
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

    def residual(self, y, target, slack=()):
        """r(y), ndarray shape (n_rows,); see :meth:`states` and :meth:`evaluate`."""
        return self.states(y, target, slack).residual

    def jacobian(self, states):
        """dr/dy at the point of ``states`` (from :meth:`states`), on its cable states (not
        computed again), shape (n_rows, n_unknowns); NaN where it has no value."""
        if states.cables is not None:
            try:
                return self._jacobian(states)
            except ZeroDivisionError:
                pass
        return np.full((self.n_rows, self.n_unknowns), math.nan)

    def evaluate(self, y, target, slack=()):
        """(r(y), dr/dy): :meth:`residual` and :meth:`jacobian` at y (see the class's
        ``_jacobian`` for the formulas)."""
        states = self.states(y, target, slack)
        return states.residual, self.jacobian(states)


class GeometricoStaticResidual(_Residual):
    """Residual r(y) and Jacobian dr/dy of the homogenized loss (Eq. 10) for one robot.

    Parameters
    ----------
    robot : Robot
    mu : float
        Penalty weight of the static-equilibrium term (Table 1: 50), > 0.
    """

    def __init__(self, robot, mu=DEFAULT_MU):
        if not np.isfinite(mu) or mu <= 0:
            raise ValueError(f'mu must be finite and > 0, got {mu!r}')
        self.robot = robot
        self.mu = float(mu)
        self.m = robot.m
        self.n_unknowns = 6 + robot.m
        self.n_rows = robot.m + 6
        self._a = robot.exit_points
        self._b = robot.attachment_points
        self._r = robot.characteristic_length
        # E0 A0 cable by cable, floats (one value or one per cable in the robot file).
        self._eas = robot.per_cable(robot.axial_stiffness)
        # Per cable, (swivel axis, pulley radius), or None for a fixed exit point.
        self._pulleys = list(zip(robot.pulley_axes.tolist(), robot.per_cable(
            robot.pulley_radius))) if robot.has_pulleys else [None] * robot.m
        self._sw = np.sqrt(self.mu) / robot.weight
        # Per-row scale of the wrench residual: forces / (m_E g), moments / (r m_E g).
        self._wscale = -self._sw * np.array([1.0, 1.0, 1.0] + [1.0 / self._r] * 3)
        self._target_scale = np.concatenate([np.full(self.m, 1.0 / self._r),
                                             -self._wscale])
        # The per-message residual and stiffness work cable by cable in Python floats
        # (see CatenaryResidual): the robot as floats.
        self._cable_points = list(zip(self._b.tolist(), self._a.tolist()))
        self._statics_scale = self._wscale.tolist()
        self._weight = platform_weight(robot)

    #: The active set may hold cables slack.
    models_slack = True

    def tensions(self, y, x, states=None):
        """Platform-end and exit-end tensions of a solution y, N: both y[6:] here (one
        array, twice; ``states`` is not needed)."""
        tensions = y[6:]
        return tensions, tensions

    def unknowns(self, pose, tensions):
        """The unknowns y for a pose and platform-end tensions: [pose; tensions]."""
        return np.concatenate([pose, tensions])

    def pulls(self, y):
        """Per cable, a value > 0 when the cable pulls: its tension t_i."""
        return y[6:]

    def inverse_kinematics(self, pose, tensions):
        """Lengths, balanced wrench and exit-end tensions for a pose and tensions.

        Returns
        -------
        lengths : ndarray, shape (m,)
            Unstrained lengths (Eqs. 3 and 7), m.
        wrench : ndarray, shape (6,)
            The wrench input [f; tau] (N, N m) those tensions balance at the pose.
        exit_tensions : ndarray, shape (m,)
            N (the tensions here).
        """
        return (actuated_lengths(self.robot, pose, tensions),
                balanced_wrench(self.robot, pose, tensions), np.array(tensions, dtype=float))

    def measurement_change(self, new, old, y, slack=()):
        """First-order change of the residual at y when the target goes from old to new.

        The residual is target + model(y) here, so it is new - old (rows of 2-D arrays
        alike), but for the rows of the cables held ``slack``, which do not depend on it.
        """
        change = new - old
        if slack:
            change[..., list(slack)] = 0.0
        return change

    def report_jacobian(self, y):
        """d[pose; tensions]/dy: the identity, shape (6 + m, 6 + m)."""
        return np.eye(self.n_unknowns)

    def stiffness(self, y, x, states=None):
        """Stiffness of the solution y for the measurement x, shape (6, 6) (see
        :func:`cdpr_fk_ros.equilibrium.stiffness_matrix`; tensions from the elastic law).

        On the cables' geometry in ``states`` when they were computed at y's pose (a
        solver's last step), so that the per-message check does not compute it again;
        otherwise a residual at y computes it.
        """
        if states is None or states.key != y[:6].tobytes():
            states = self.states(y, self.target(x))
            if states.cables is None:               # a residual with no value
                return np.full((6, 6), math.nan)
        cables = []
        for cable, actuated, ea in zip(states.cables, x[:self.m].tolist(), self._eas):
            k = ea / actuated
            cables.append(cable + (k, max(k * (cable[6] - actuated), 0.0)))
        return straight_stiffness(cables, states.load)

    def target(self, x):
        """Constant part of the residual for one measurement.

        Parameters
        ----------
        x : ndarray, shape (m + 6,)
            [l_hat; f; tau]: measured actuated cable lengths (m), then the external wrench
            on the platform at P, base frame (N, N m).

        Returns
        -------
        ndarray, shape (m + 6,)
            [l_hat / r ; sqrt(mu) w_e / (m_E g)] with w_e = [f; tau / r].
        """
        return x * self._target_scale

    def _states(self, y, target, slack):
        """The residual and, per cable, (R b_i, u_i, l_i) and over a pulley the turn rates
        of u (:func:`cdpr_fk_ros.pulley.pulley_span`), cable by cable in Python floats (a
        per-message path). NaN where it has no value (a cable of no length, t = -E0 A0)."""
        m = self.m
        values = y.tolist()
        px, py, pz = values[:3]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_elements(*values[3:6])
        scale = -self._r
        rows, cables = [], []
        fx = fy = fz = mx = my = mz = 0.0
        for ((bx, by, bz), (ax, ay, az)), t, goal, ea, pulley in zip(
                self._cable_points, values[6:], target[:m].tolist(), self._eas,
                self._pulleys):
            arm_x = r00 * bx + r01 * by + r02 * bz
            arm_y = r10 * bx + r11 * by + r12 * bz
            arm_z = r20 * bx + r21 * by + r22 * bz
            dx, dy, dz = px + arm_x - ax, py + arm_y - ay, pz + arm_z - az
            if pulley is None:
                length = math.sqrt(dx * dx + dy * dy + dz * dz)
                ux, uy, uz = (dx / length, dy / length, dz / length) if length > 0.0 else \
                    (math.nan,) * 3
                cable = (arm_x, arm_y, arm_z, ux, uy, uz, length)
            else:
                # Over a swivel pulley: the length includes the arc, u leaves the tangent
                # point, and the turn rates of u follow (:func:`pulley_span`).
                span = pulley_span(dx, dy, dz, *pulley)
                length, ux, uy, uz = span[:4]
                cable = (arm_x, arm_y, arm_z, ux, uy, uz, length) + span[4:12]
            fx += t * ux
            fy += t * uy
            fz += t * uz
            mx += t * (arm_y * uz - arm_z * uy)
            my += t * (arm_z * ux - arm_x * uz)
            mz += t * (arm_x * uy - arm_y * ux)
            rows.append(length / ((1.0 + t / ea) * scale) + goal)
            cables.append(cable)
        sums, load = (fx, fy, fz, mx, my, mz), None
        if self._weight is not None:
            arm = self._weight.arm((r00, r01, r02, r10, r11, r12, r20, r21, r22))
            sums, load = self._weight.add_moment(sums, arm), self._weight.load(arm)
        for i in slack:
            rows[i] = values[6 + i] * self._sw
        return CableStates(y, y[:6].tobytes(),
                           np.array(rows + _statics(sums, self._statics_scale, target[m:])),
                           cables, load, slack)

    def evaluate(self, y, target, slack=()):
        """Residual and Jacobian at y.

        Parameters
        ----------
        y : ndarray, shape (6 + m,)
            [x, y, z, roll, pitch, yaw, t_1..t_m] in m, rad and N.
        target : ndarray, shape (m + 6,)
            From :meth:`target`.
        slack : tuple of int
            The cables held slack (:func:`slack_cables`).

        Returns
        -------
        residual : ndarray, shape (m + 6,)
        jacobian : ndarray, shape (m + 6, 6 + m)
            dr/dy.

        Cable by cable in Python floats, on the residual's geometry (a noisy measurement
        needs a Jacobian on every message): per cable, d(B - A)/ds is the identity for the
        position and dR/dphi_k b for the angles, dl/ds = u . dd and du/ds = (dd - u (u .
        dd)) / l.
        """
        return super().evaluate(y, target, slack)

    def _jacobian(self, states):
        y = states.y
        m = self.m
        n = 6 + m
        inv_r = 1.0 / self._r
        rows = []
        statics = [[0.0] * n for _ in range(6)]
        fx, fy, fz, mx, my, mz = statics
        for i, (cable, columns, t, ea) in enumerate(
                zip(states.cables, _columns(self._b, y), y[6:].tolist(), self._eas)):
            ax, ay, az, ux, uy, uz, length = cable[:7]
            turns = cable[7:]
            stretch = 1.0 / (1.0 + t / ea)
            row = [0.0] * n
            scale = -stretch * inv_r
            for j, (qx, qy, qz) in enumerate(columns):
                dl = ux * qx + uy * qy + uz * qz
                row[j] = dl * scale
                # t du/ds, and its moment's change t (d(R b)/ds x u + (R b) x du/ds).
                if turns:
                    # Over a pulley u turns in its plane (w) and with the plane (e).
                    wx, wy, wz, ex, ey, ez, span, rate = turns
                    dw = t * (wx * qx + wy * qy + wz * qz) / span
                    de = t * (ex * qx + ey * qy + ez * qz) * rate
                    dux, duy, duz = dw * wx + de * ex, dw * wy + de * ey, dw * wz + de * ez
                else:
                    dux = t * (qx - ux * dl) / length
                    duy = t * (qy - uy * dl) / length
                    duz = t * (qz - uz * dl) / length
                fx[j] += dux
                fy[j] += duy
                fz[j] += duz
                mx[j] += ay * duz - az * duy
                my[j] += az * dux - ax * duz
                mz[j] += ax * duy - ay * dux
                if j >= 3:
                    mx[j] += t * (qy * uz - qz * uy)
                    my[j] += t * (qz * ux - qx * uz)
                    mz[j] += t * (qx * uy - qy * ux)
            ti = 6 + i
            row[ti] = length * stretch * stretch * (inv_r / ea)
            rows.append(row)
            fx[ti], fy[ti], fz[ti] = ux, uy, uz
            mx[ti], my[ti], mz[ti] = ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux
        for i in states.slack:
            rows[i] = [0.0] * n
            rows[i][6 + i] = self._sw
        if self._weight is not None:
            self._weight.add_jacobian(statics, y)
        return np.array(rows + [[value * k for value in row]
                                for row, k in zip(statics, self._statics_scale)])


class CatenaryResidual(_Residual):
    """Residual and Jacobian of the elastic-catenary model, homogenized as Eq. (10).

    Unknowns y = [s; H; V] (6 + 2m): the pose and, per cable, the horizontal and vertical
    components of its force on the platform at B (:mod:`cdpr_fk_ros.catenary`). Residual,
    2m + 6 rows, a square system:

        [ (rho_i(s) - x_i(H, V, L0)) / r ;  (z_BA,i(s) - z_i(H, V, L0)) / r ;
          sqrt(mu) (w_e - [sum c_i; sum (R b_i) x c_i / r]) / (m_E g) ],

    rho_i the horizontal distance from B_i to A_i, z_BA,i the height of A_i above B_i, and
    c_i = H_i e_i' - V_i z_hat the cable's pull (minus its force on the platform; e_i' the
    horizontal unit vector from A_i towards B_i). The lengths enter through the catenary,
    so the target keeps them as they are: [L0; sqrt(mu) w_e / (m_E g)]. A cable over a
    vertical-axis swivel pulley has A_i = D_i, where it meets the pulley, and the effective
    span from B_i to D_i, arc and tangent point included, in place of (x_i, z_i)
    (:func:`cdpr_fk_ros.catenary_pulley.pulley_catenary_span`); its L0 is the unstrained
    length from D_i to B_i.

    Parameters
    ----------
    robot : Robot
        With ``cable_model == 'catenary'``.
    mu : float
    """

    def __init__(self, robot, mu=DEFAULT_MU):
        if not np.isfinite(mu) or mu <= 0:
            raise ValueError(f'mu must be finite and > 0, got {mu!r}')
        if robot.cable_model != 'catenary':
            raise ValueError(f'CatenaryResidual needs a catenary robot, got {robot.cable_model}')
        self.robot = robot
        self.mu = float(mu)
        self.m = m = robot.m
        self.n_unknowns = 6 + 2 * m
        self.n_rows = 2 * m + 6
        self._a = robot.exit_points
        self._b = robot.attachment_points
        self._r = robot.characteristic_length
        self._ea = robot.axial_stiffness
        self._w = robot.cable_weight
        # w and E0 A0 cable by cable, floats.
        self._cable_constants = list(zip(robot.per_cable(robot.cable_weight),
                                         robot.per_cable(robot.axial_stiffness)))
        self._sw = np.sqrt(self.mu) / robot.weight
        self._wscale = -self._sw * np.array([1.0, 1.0, 1.0] + [1.0 / self._r] * 3)
        self._target_scale = np.concatenate([np.ones(m), -self._wscale])
        self._diag = np.arange(m)
        # The per-message residual, stiffness and length rates work cable by cable in
        # Python floats (:func:`cdpr_fk_ros.catenary.cable_span`): the robot as floats.
        self._cable_points = list(zip(self._b.tolist(), self._a.tolist()))
        self._statics_scale = self._wscale.tolist()
        self._weight = platform_weight(robot)
        # Per cable, (r, sigma) of its vertical-axis swivel pulley, or None for a fixed exit
        # point (:mod:`cdpr_fk_ros.catenary_pulley`); the indices of those with a pulley.
        constants = pulley_constants(robot) or [(0.0, 1.0)] * m
        self._pulleys = [None if radius == 0.0 else (radius, sigma)
                         for radius, sigma in constants]
        self._pulley_cables = [i for i, pulley in enumerate(self._pulleys) if pulley]

    #: A slack catenary cable (one that piles up or hangs free) is not modelled: every
    #: method's ``slack`` is ().
    models_slack = False

    def target(self, x):
        """[L0; sqrt(mu) w_e / (m_E g)], shape (m + 6,), for x = [lengths; f; tau]."""
        return x * self._target_scale

    def tensions(self, y, x, states=None):
        """Platform-end and exit-end tensions of a solution y for the measurement x, N
        (those of ``states`` when it was computed at y and these lengths)."""
        m = self.m
        if states is not None and states.key == y.tobytes() + x[:m].tobytes():
            return np.array(states.platform_end), np.array(states.exit_end)
        if self._pulley_cables:                 # the exit end is at T: the catenaries'
            states = self.states(y, self.target(x))
            return np.array(states.platform_end), np.array(states.exit_end)
        h, v = y[6:6 + m], y[6 + m:]
        return np.hypot(h, v), np.hypot(h, v + self._w * x[:m])

    def unknowns(self, pose, tensions):
        """Unknowns y for a pose and platform-end tensions, the force along the chord from
        B to A (a first guess: the sag turns it), at least 1 % of m_E g / m (a catenary
        cable always pulls)."""
        tensions = np.maximum(tensions, 0.01 * self.robot.weight / self.m)
        d = self._vectors(np.asarray(pose, dtype=float))
        chord = np.linalg.norm(d, axis=1)
        rho = np.hypot(d[:, 0], d[:, 1])
        return np.concatenate([pose, tensions * rho / chord, -tensions * d[:, 2] / chord])

    def pulls(self, y):
        """Per cable, a value > 0 when the cable pulls: H_i."""
        return y[6:6 + self.m]

    def inverse_kinematics(self, pose, tensions):
        """Lengths, balanced wrench and exit-end tensions for a pose and platform-end
        tensions (:func:`cdpr_fk_ros.catenary.inverse_kinematics`).

        Returns
        -------
        lengths : ndarray, shape (m,)
            L0, m.
        wrench : ndarray, shape (6,)
            [sum c_i; sum (R b_i) x c_i] less the weight's moment about P, N and N m: the
            wrench input they balance.
        exit_tensions : ndarray, shape (m,)
            N.
        """
        pose = np.asarray(pose, dtype=float)
        rotation = rotation_matrix(pose[3], pose[4], pose[5])
        arms = self._b @ rotation.T
        d = arms + (pose[:3] - self._a)
        rho = np.hypot(d[:, 0], d[:, 1])
        lengths, h, v = inverse_kinematics(rho, -d[:, 2], tensions, self._w, self._ea)
        exit_tensions = np.hypot(h, v + self._w * lengths)
        for i in self._pulley_cables:
            # Over a pulley: the span from B to D is the effective one, and the exit-end
            # tension the one at T (which the arc carries to the winch).
            weight, ea = self._cable_constants[i]
            lengths[i], h[i], v[i] = pulley_inverse_kinematics(
                rho[i], -d[i, 2], float(tensions[i]), weight, ea, *self._pulleys[i])
            exit_tensions[i] = pulley_catenary_span(h[i], v[i], lengths[i], weight, ea,
                                                    *self._pulleys[i])[7]
        pulls = np.column_stack([d[:, :2] * (h / rho)[:, None], -v])
        wrench = np.concatenate([pulls.sum(axis=0), np.cross(arms, pulls).sum(axis=0)
                                 - weight_moment(self.robot, pose)])
        return lengths, wrench, exit_tensions

    def _vectors(self, pose):
        rotation = rotation_matrix(pose[3], pose[4], pose[5])
        return pose[:3] + self._b @ rotation.T - self._a

    def _states(self, y, target, slack):
        """The residual and, per cable, (R b_i, e_i, rho_i, H_i, V_i, flexibility), its
        tensions at both ends, the weight's load (or None) and over pulleys {cable: F_zH}
        (the flexibility's F_xV is in the cable's tuple), cable by cable in Python floats
        (a per-message path)."""
        m = self.m
        values = y.tolist()
        px, py, pz = values[:3]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_elements(*values[3:6])
        inv_r = 1.0 / self._r
        runs, rises, cables, platform_end, exit_end = [], [], [], [], []
        crossed = {}
        fx = fy = fz = mx = my = mz = 0.0
        for i, (((bx, by, bz), (ax, ay, az)), h, v, length, (weight, ea), pulley) in enumerate(
                zip(self._cable_points, values[6:6 + m], values[6 + m:], target[:m].tolist(),
                    self._cable_constants, self._pulleys)):
            if pulley is None:
                x, z, f00, f01, f11, tb, ta = cable_span(h, v, length, weight, ea)
            else:
                # Over a swivel pulley: the effective span from B to D (arc and tangent
                # point included) and its flexibility, whose F_zH is kept apart.
                x, z, f00, f01, crossed[i], f11, tb, ta = pulley_catenary_span(
                    h, v, length, weight, ea, *pulley)[:8]
            arm_x = r00 * bx + r01 * by + r02 * bz
            arm_y = r10 * bx + r11 * by + r12 * bz
            arm_z = r20 * bx + r21 * by + r22 * bz
            dx, dy = px + arm_x - ax, py + arm_y - ay
            rho = math.hypot(dx, dy)
            ex, ey = (dx / rho, dy / rho) if rho > 0.0 else (math.nan, math.nan)
            cx, cy = h * ex, h * ey
            # The pull c = [H e; -V] and its moment (R b) x c.
            fx += cx
            fy += cy
            fz -= v
            mx -= arm_y * v + arm_z * cy
            my += arm_z * cx + arm_x * v
            mz += arm_x * cy - arm_y * cx
            runs.append((rho - x) * inv_r)
            rises.append((az - pz - arm_z - z) * inv_r)
            cables.append((arm_x, arm_y, arm_z, ex, ey, rho, h, v, f00, f01, f11))
            platform_end.append(tb)
            exit_end.append(ta)
        sums, load = (fx, fy, fz, mx, my, mz), None
        if self._weight is not None:
            arm = self._weight.arm((r00, r01, r02, r10, r11, r12, r20, r21, r22))
            sums, load = self._weight.add_moment(sums, arm), self._weight.load(arm)
        return CableStates(
            y, y.tobytes() + target[:m].tobytes(),
            np.array(runs + rises + _statics(sums, self._statics_scale, target[m:])),
            cables, load, (), platform_end, exit_end, crossed)

    def evaluate(self, y, target, slack=()):
        """Residual and Jacobian at y.

        Parameters
        ----------
        y : ndarray, shape (6 + 2m,)
            [x, y, z, roll, pitch, yaw, H_1..H_m, V_1..V_m] in m, rad and N.
        target : ndarray, shape (m + 6,)
            From :meth:`target`.

        Returns
        -------
        residual : ndarray, shape (2m + 6,)
        jacobian : ndarray, shape (2m + 6, 6 + 2m)
            dr/dy.

        Cable by cable in Python floats, on the residual's cable states (a noisy
        measurement needs a Jacobian on every message). Per cable, d(B - A)/ds is the
        identity for the position and dR/dphi_k b for the angles; rho and e follow from its
        horizontal part, the height of A above B from its vertical one, and the pull
        c = [H e; -V] and its moment (R b) x c from both.
        """
        return super().evaluate(y, target, slack)

    def _jacobian(self, states):
        y = states.y
        m = self.m
        n = 6 + 2 * m
        inv_r = 1.0 / self._r
        runs, rises = [], []
        statics = [[0.0] * n for _ in range(6)]
        fx, fy, fz, mx, my, mz = statics
        for i, ((ax, ay, az, ex, ey, rho, h, v, f00, f01, f11), columns) in enumerate(
                zip(states.cables, _columns(self._b, y))):
            run, rise = [0.0] * n, [0.0] * n
            cz = -v
            for j, (qx, qy, qz) in enumerate(columns):
                drho = ex * qx + ey * qy
                run[j] = drho * inv_r
                rise[j] = -qz * inv_r
                # dc/ds = H de/ds, de/ds = (I - e e^T) dd_xy / rho; its moment's change
                # d(R b)/ds x c + (R b) x dc/ds (the first only for the angles).
                dcx = h * (qx - ex * drho) / rho
                dcy = h * (qy - ey * drho) / rho
                fx[j] += dcx
                fy[j] += dcy
                mx[j] -= az * dcy
                my[j] += az * dcx
                mz[j] += ax * dcy - ay * dcx
                if j >= 3:
                    mx[j] += qy * cz - qz * h * ey
                    my[j] += qz * h * ex - qx * cz
                    mz[j] += h * (qx * ey - qy * ex)
            hi, vi = 6 + i, 6 + m + i
            run[hi], run[vi], rise[hi], rise[vi] = (-f00 * inv_r, -f01 * inv_r, -f01 * inv_r,
                                                    -f11 * inv_r)
            runs.append(run)
            rises.append(rise)
            # dc/dH = [e; 0] and dc/dV = -z_hat, with their moments (R b) x dc.
            fx[hi], fy[hi], mx[hi], my[hi], mz[hi] = ex, ey, -az * ey, az * ex, ax * ey - ay * ex
            fz[vi], mx[vi], my[vi] = -1.0, -ay, ax
        for i, crossed in states.crossed.items():      # over a pulley: F_zH, not F_xV
            rises[i][6 + i] = -crossed * inv_r
        if self._weight is not None:
            self._weight.add_jacobian(statics, y)
        return np.array(runs + rises + [[value * k for value in row]
                                        for row, k in zip(statics, self._statics_scale)])

    def measurement_change(self, new, old, y, slack=()):
        """First-order change of the residual at y when the target goes from old to new.

        The statics rows change by new - old; the span rows by -(dx, dz)/dL0 dL0 / r
        (:func:`cdpr_fk_ros.catenary.length_rate`).
        """
        m = self.m
        if new.ndim == old.ndim == y.ndim == 1:          # one measurement: per message
            diff = (new - old).tolist()
            values = y.tolist()
            scale = -self._r
            runs, rises = [], []
            for h, v, length, change, (weight, ea), pulley in zip(
                    values[6:6 + m], values[6 + m:], old[:m].tolist(), diff,
                    self._cable_constants, self._pulleys):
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
            out = np.array([self.measurement_change(*row, slack) for row in zip(*rows)])
            return out[0] if np.ndim(old) == 1 and np.ndim(y) == 1 else out
        rate_x, rate_z = length_rate(y2[:, 6:6 + m], y2[:, 6 + m:], old2[:, :m], self._w,
                                     self._ea)
        change = (new2 - old2)[:, :m] / -self._r
        out = np.concatenate([rate_x * change, rate_z * change, (new2 - old2)[:, m:]],
                             axis=1)
        return out[0] if np.ndim(old) == 1 and np.ndim(y) == 1 else out

    def report_jacobian(self, y):
        """d[pose; tensions]/dy, shape (6 + m, 6 + 2m): T = sqrt(H^2 + V^2)."""
        m = self.m
        h, v = y[6:6 + m], y[6 + m:]
        tension = np.hypot(h, v)
        out = np.zeros((6 + m, 6 + 2 * m))
        out[:6, :6] = np.eye(6)
        out[6 + self._diag, 6 + self._diag] = h / tension
        out[6 + self._diag, 6 + m + self._diag] = v / tension
        return out

    def stiffness(self, y, x, states=None):
        """Stiffness of the solution y for the measurement x, shape (6, 6): the Hessian of
        the cables' energy at its forces (:class:`cdpr_fk_ros.equilibrium.CatenaryState`).

        On the geometry and the flexibility of ``states`` when they were computed at this
        y and these lengths (a solver's last step), so that the per-message check does not
        compute the catenaries again; otherwise a residual at y computes them.
        """
        m = self.m
        if states is None or states.key != y.tobytes() + x[:m].tobytes():
            states = self.states(y, self.target(x))
        if states.cables is None:                   # a residual with no value
            return np.full((6, 6), math.nan)
        cables, crossed = states.cables, states.crossed
        if crossed:
            # Over a pulley the flexibility's F_xV and F_zH differ by ~ w / EA of them
            # (the arc's neglected weight): the stiffness takes their mean.
            cables = [cable if i not in crossed else
                      cable[:9] + (0.5 * (cable[9] + crossed[i]), cable[10])
                      for i, cable in enumerate(cables)]
        return catenary_stiffness(cables, states.load)


def make_residual(robot, mu=DEFAULT_MU):
    """The residual of the robot's cable model: straight elastic or catenary."""
    if robot.cable_model == 'catenary':
        return CatenaryResidual(robot, mu)
    return GeometricoStaticResidual(robot, mu)
