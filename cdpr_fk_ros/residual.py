"""The homogenized loss of Eq. (10) as a residual vector, with its analytic Jacobian.

Both solvers (Levenberg-Marquardt and UFKNN) minimize L_hat(y) = |r(y)|^2 with

    r(y) = [ (l_hat - xi(s, t)) / r ;  sqrt(mu) (w_e - W(s) t) / (m_E g) ],

y = [s; t] (6 + m unknowns) and m + 6 residuals: a square system whose root is the
geometrico-static solution. A cable that the estimator's active set holds slack has its
length row replaced by sqrt(mu) t_i / (m_E g): it carries no tension, whatever its length
(the estimator checks that its ends are then no farther apart than its length). This module
is the per-message hot path: one call computes the residual and the Jacobian with a few
fused array operations.
"""

import numpy as np

from .kinematics import rotation_and_derivatives, rotation_matrix

DEFAULT_MU = 50.0

# Levi-Civita symbol arranged so that (v @ _SKEW).reshape(n, 3, 3) is [v]x for each row v.
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
_SKEW = _EPS.transpose(1, 0, 2).reshape(3, 9)
# ... and (a[:, :, None] * b[:, None, :]).reshape(n, 9) @ _CROSS is the row-wise a x b.
_CROSS = _EPS.transpose(1, 2, 0).reshape(9, 3)


class GeometricoStaticResidual:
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
        self._a = robot.exit_points
        self._b = robot.attachment_points
        self._r = robot.characteristic_length
        self._ea = robot.axial_stiffness
        self._sw = np.sqrt(self.mu) / robot.weight
        # Derivative of the cable vectors d_i with respect to s: the position part is I.
        self._dd = np.zeros((self.m, 3, 6))
        self._dd[:, :, :3] = np.eye(3)
        self._jac = np.zeros((self.m + 6, self.n_unknowns))
        self._diag_t = (np.arange(self.m), 6 + np.arange(self.m))
        # Per-row scale of the wrench residual: forces / (m_E g), moments / (r m_E g).
        self._wscale = -self._sw * np.array([1.0, 1.0, 1.0] + [1.0 / self._r] * 3)
        self._target_scale = np.concatenate([np.full(self.m, 1.0 / self._r),
                                             -self._wscale])
        self.taut = np.ones(self.m, dtype=bool)
        self._slack = np.zeros(0, dtype=int)

    def set_taut(self, taut):
        """Hold the cables where ``taut`` (bool, shape (m,)) is False slack: t_i = 0."""
        self.taut = np.array(taut, dtype=bool)
        self._slack = np.flatnonzero(~self.taut)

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

    def residual(self, y, target):
        """r(y), ndarray shape (m + 6,); see :meth:`evaluate`."""
        t = y[6:]
        arms = self._b @ rotation_matrix(y[3], y[4], y[5]).T
        d = arms + (y[:3] - self._a)
        lengths = np.sqrt(np.einsum('ij,ij->i', d, d))
        u = d / lengths[:, None]
        cu = (arms[:, :, None] * u[:, None, :]).reshape(self.m, 9) @ _CROSS
        m = self.m
        model = np.empty(m + 6)
        model[:m] = lengths / ((1.0 + t / self._ea) * -self._r)
        model[m:m + 3] = t @ u
        model[m + 3:] = t @ cu
        model[m:] *= self._wscale
        model += target
        if self._slack.size:
            model[self._slack] = t[self._slack] * self._sw
        return model

    @staticmethod
    def _skew(v):
        return (v @ _SKEW).reshape(-1, 3, 3)

    def evaluate(self, y, target):
        """Residual and Jacobian at y.

        Parameters
        ----------
        y : ndarray, shape (6 + m,)
            [x, y, z, roll, pitch, yaw, t_1..t_m] in m, rad and N.
        target : ndarray, shape (m + 6,)
            From :meth:`target`.

        Returns
        -------
        residual : ndarray, shape (m + 6,)
        jacobian : ndarray, shape (m + 6, 6 + m)
            dr/dy; the returned array is reused by the next call (copy it to keep it).
        """
        m = self.m
        p, t = y[:3], y[6:]
        rd = rotation_and_derivatives(y[3], y[4], y[5])
        cd = self._b @ rd.transpose(0, 2, 1)            # (4, m, 3): R b_i and dR/dphi_k b_i
        arms = cd[0]
        d = p + arms - self._a
        lengths = np.sqrt(np.einsum('ij,ij->i', d, d))
        u = d / lengths[:, None]
        dd = self._dd
        dd[:, :, 3:] = cd[1:].transpose(1, 2, 0)        # (m, 3, 6): d(d_i)/ds
        dl = (u[:, None, :] @ dd)[:, 0, :]              # (m, 6): d(l_i)/ds
        du = (dd - u[:, :, None] * dl[:, None, :]) / lengths[:, None, None]
        skews = self._skew(np.concatenate([arms, u]))   # [R b_i]x and [u_i]x
        cu = (skews[:m] @ u[:, :, None])[:, :, 0]       # (R b_i) x u_i
        dmoment = skews[:m] @ du                        # d((R b_i) x u_i)/ds ...
        dmoment[:, :, 3:] -= skews[m:] @ dd[:, :, 3:]   # ... + d(R b_i)/ds x u_i
        stretch = 1.0 / (1.0 + t / self._ea)
        inv_r = 1.0 / self._r
        residual = np.empty(m + 6)
        residual[:m] = lengths * (stretch * -inv_r)
        residual[m:m + 3] = t @ u
        residual[m + 3:] = t @ cu
        residual[m:] *= self._wscale
        residual += target
        jac = self._jac
        jac[:m, :6] = dl * (-stretch * inv_r)[:, None]
        jac[self._diag_t] = lengths * stretch ** 2 * (inv_r / self._ea)
        jac[m:m + 3, :6] = (t @ du.reshape(m, 18)).reshape(3, 6)
        jac[m + 3:, :6] = (t @ dmoment.reshape(m, 18)).reshape(3, 6)
        jac[m:m + 3, 6:] = u.T
        jac[m + 3:, 6:] = cu.T
        jac[m:] *= self._wscale[:, None]
        if self._slack.size:
            slack = self._slack
            residual[slack] = t[slack] * self._sw
            jac[slack] = 0.0
            jac[slack, 6 + slack] = self._sw
        return residual, jac
