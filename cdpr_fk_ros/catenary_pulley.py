"""The elastic catenary leaving a swivel pulley with a vertical axis.

Cable i meets its pulley at D_i (``robot.exit_points``), travelling along the swivel axis
a = sigma z_hat (sigma = +1: arriving upwards, from a winch below; -1: downwards). The
pulley (radius r) turns to face the attachment point B: its plane is vertical and holds
D and B, so the horizontal unit vector n from the axis towards B and B's distance rho from
the axis are those of a catenary from a fixed exit point at D (:mod:`cdpr_fk_ros.catenary`,
with e = -n the horizontal direction from B towards the pulley). The cable wraps by beta
from D to the tangent point T, then hangs as a catenary of unstrained length S from T to
B, tangent to the pulley at T. With (H, V) the force on the platform at B and
V_A = V + w S, T_A = sqrt(H^2 + V_A^2) at T, the cable's direction from T towards B is
(H n - V_A z_hat) / T_A = sin beta n + cos beta a, so

    beta = atan2(H, -sigma V_A),    T - D = r (1 - cos beta) n + r sin beta a.

The catenary's span from B to T is (x, z) (:func:`cdpr_fk_ros.catenary.cable_span` at S),
so the span from B to D is the *effective span*

    x_eff = x + r (1 - cos beta),    z_eff = z - sigma r sin beta,

which takes the place of the fixed exit point's (x, z) in the residual, the stiffness and
the inverses. The pulley is frictionless and the arc's own weight is neglected (about
w r beta, under 0.2 N for a 50 mm pulley and 1 N/m of cable): the arc carries the exit-end
tension T_A throughout and stretches as a straight cable. The encoder length is the
unstrained length from D to B, arc included,

    L0 = S + r beta / (1 + T_A / EA),

which fixes S for given (H, V, L0); it is solved per cable by Newton's method (dg/dS = 1 to
within r w / T_A, so a few steps reach rounding), and the derivatives of S follow by the
implicit function theorem. The flexibility d(x_eff, z_eff)/d(H, V) at fixed L0 is
nearly symmetric: to first order the arc's own turn (r sin beta dbeta, -sigma r cos beta
dbeta) and the span's change of length (dS = -r dbeta) cancel. What remains comes from the
neglected weight of the arc together with its stretch: it is proportional to w / EA, 0 for
an inextensible cable, 6e-11 of F_xV on config/large_frame_catenary_pulleys.yaml and
1.5e-6 on a very soft, heavy cable (EA = 2 kN, w = 2 N/m, r = 50 mm). Both off-diagonal
terms are returned: the residual's Jacobian uses each, the stiffness (which assumes a
symmetric flexibility) their mean.

The cable's potential energy (:func:`pulley_cable_energy`) is the span's strain and weight
energy (:func:`cdpr_fk_ros.catenary.cable_energy` at S), the arc's strain energy
T_A^2 (L0 - S) / (2 EA), and the arc's cable counted at the height of T; its gradient is
the cable's pull to the same order in w / EA.
"""

import math

import numpy as np

from .catenary import cable_energy, cable_span

_NAN = (math.nan,) * 12


def pulley_catenary_span(h, v, length, weight, stiffness, radius, sigma):
    """The effective span of a catenary over a vertical-axis swivel pulley, in floats.

    One function over 60 lines long, on purpose: it runs for every cable at every Newton
    iteration of every message, and the Newton loop for S as a function of its own costs
    4 % more per call (0.1 us of 2.9 us, a Python call).

    Parameters
    ----------
    h, v : float
        H (> 0) and V of the cable's force on the platform at B, N.
    length : float
        L0, the unstrained length from D to B, arc included, m.
    weight, stiffness : float
        w (N/m) and EA (N).
    radius : float
        r, m (> 0).
    sigma : float
        +1 or -1: the swivel axis a = sigma z_hat.

    Returns
    -------
    tuple of float
        (x_eff, z_eff, F_xH, F_xV, F_zH, F_zV, T_B, T_A, X_L, Z_L, S, beta): the span from
        B to D (horizontal, towards D, and height of D above B, m); its flexibility at fixed
        L0 (m/N; F_xV and F_zH differ by ~ w / EA of them); the tensions at B and at T (= on the
        arc and at the winch), N; d(x_eff, z_eff)/dL0 at fixed forces; the catenary's
        unstrained length S (m) and the wrap angle beta (rad). NaN where it has no value.
    """
    try:
        # S from g(S) = S + r beta / (1 + T_A / EA) - L0 = 0, from the wrap at S = L0.
        s = length
        for _ in range(30):
            va = v + weight * s
            ta = math.hypot(h, va)
            beta = math.atan2(h, -sigma * va)
            c = 1.0 + ta / stiffness
            g = s + radius * beta / c - length
            # dbeta/dV_A = sigma H / T_A^2; dT_A/dV_A = V_A / T_A.
            g_s = 1.0 + radius * weight * (sigma * h / (ta * ta) * c
                                           - beta * va / (ta * stiffness)) / (c * c)
            step = g / g_s
            s -= step
            if abs(step) <= 1e-15 * length:
                break
        if not s > 0.0:
            return _NAN
        va = v + weight * s
        ta = math.hypot(h, va)
        beta = math.atan2(h, -sigma * va)
        x, z, f00, f01, f11, tb, ta = cable_span(h, v, s, weight, stiffness)
        c = 1.0 + ta / stiffness
        ta2 = ta * ta
        sin_b, cos_b = h / ta, -sigma * va / ta
        # Partials of beta and T_A in (H, V, S) (V_A = V + w S).
        b_h, b_v = -sigma * va / ta2, sigma * h / ta2
        t_h, t_v = h / ta, va / ta
        inv_c2 = radius / (c * c)
        g_h = (b_h * c - beta * t_h / stiffness) * inv_c2
        g_v = (b_v * c - beta * t_v / stiffness) * inv_c2
        g_s = 1.0 + weight * g_v
        s_h, s_v, s_l = -g_h / g_s, -g_v / g_s, 1.0 / g_s
        # Explicit partials of x_eff = x + r (1 - cos beta), z_eff = z - sigma r sin beta.
        px, pz = radius * sin_b, -sigma * radius * cos_b
        x_s = h * c / ta + px * weight * b_v
        z_s = va * c / ta + pz * weight * b_v
        return (x + radius * (1.0 - cos_b), z - sigma * radius * sin_b,
                f00 + px * b_h + x_s * s_h, f01 + px * b_v + x_s * s_v,
                f01 + pz * b_h + z_s * s_h, f11 + pz * b_v + z_s * s_v,
                tb, ta, x_s * s_l, z_s * s_l, s, beta)
    except (ZeroDivisionError, OverflowError, ValueError):
        return _NAN


def pulley_solve_forces(x, z, length, weight, stiffness, radius, sigma, h=None, v=None,
                        iterations=50):
    """The forces (H, V) for which one cable over its pulley spans (x, z) from B to D.

    Newton's method on :func:`pulley_catenary_span` (its full flexibility), damped, H kept
    positive; from the straight cable along the chord unless a guess (h, v) is given.

    Returns
    -------
    h, v : float
        N.
    converged : bool
        Whether the span is met to 1e-12 m (to rounding on a long cable).
    """
    if h is None or v is None:
        chord = math.hypot(x, z)
        tension = max(stiffness * (chord / length - 1.0), weight * length)
        h, v = tension * x / chord, tension * z / chord - 0.5 * weight * length
    tolerance = 1e-12 * max(1.0, length)
    out = pulley_catenary_span(h, v, length, weight, stiffness, radius, sigma)
    error = math.hypot(out[0] - x, out[1] - z)
    for _ in range(iterations):
        if error < tolerance:
            return h, v, True
        f00, f01, f10, f11 = out[2:6]
        det = f00 * f11 - f01 * f10
        dh = (f11 * (out[0] - x) - f01 * (out[1] - z)) / det
        dv = (f00 * (out[1] - z) - f10 * (out[0] - x)) / det
        alpha = 1.0
        for _ in range(30):
            th, tv = max(h - alpha * dh, 0.1 * h), v - alpha * dv
            trial = pulley_catenary_span(th, tv, length, weight, stiffness, radius, sigma)
            trial_error = math.hypot(trial[0] - x, trial[1] - z)
            if trial_error < error:
                break
            alpha *= 0.5
        else:
            break                               # no closer: stagnation
        h, v, out, error = th, tv, trial, trial_error
    return h, v, bool(error < tolerance)


def pulley_inverse_kinematics(x, z, tension, weight, stiffness, radius, sigma,
                              iterations=50):
    """L0, H and V of one cable over its pulley that spans (x, z) from B to D with the
    platform-end tension T_B (N): Newton's method on the force's angle phi at B
    (H = T_B cos phi, V = T_B sin phi) and L0, from the straight cable along the chord.

    Raises
    ------
    ValueError
        If no such cable is found.
    """
    phi = math.atan2(z, x)
    length = math.hypot(x, z) / (1.0 + tension / stiffness)
    for _ in range(iterations):
        h, v = tension * math.cos(phi), tension * math.sin(phi)
        out = pulley_catenary_span(h, v, length, weight, stiffness, radius, sigma)
        ex, ez = out[0] - x, out[1] - z
        if max(abs(ex), abs(ez)) < 1e-13 * max(1.0, abs(x)):
            return length, h, v
        f00, f01, f10, f11, _, _, a01, a11 = out[2:10]
        a00, a10 = f00 * -v + f01 * h, f10 * -v + f11 * h
        det = a00 * a11 - a01 * a10
        if not math.isfinite(det) or det == 0.0:
            break
        phi -= (a11 * ex - a01 * ez) / det
        length = max(length - (a00 * ez - a10 * ex) / det, 0.5 * length)
    raise ValueError('no catenary of that tension spans the cable ends over the pulley')


def pulley_cable_energy(h, v, length, weight, stiffness, radius, sigma):
    """The cable's potential energy, its end B at height 0, J.

    The span's strain and weight energy (:func:`cdpr_fk_ros.catenary.cable_energy` at S),
    the arc's strain energy T_A^2 (L0 - S) / (2 EA), and the arc's cable counted at the
    height of T, w (L0 - S) z_T: the arc's weight is neglected in the statics, and so cable
    that passes from the arc to the span at T does no work. The gradient of this energy
    with respect to B is the cable's pull to within (w r / T)(T / EA) of it (the neglected
    weight; exact for an inextensible cable). Add w L0 z_B for B's height.
    """
    out = pulley_catenary_span(h, v, length, weight, stiffness, radius, sigma)
    s, ta, beta = out[10], out[7], out[11]
    rise = out[1] + sigma * radius * math.sin(beta)          # T's height above B
    span_energy = float(cable_energy(np.array([h]), np.array([v]), np.array([s]), weight,
                                     stiffness)[0])
    return span_energy + (length - s) * (ta * ta / (2.0 * stiffness) + weight * rise)


def pulley_constants(robot):
    """Per cable (r, sigma) for the catenary over a vertical-axis pulley (r = 0: a fixed
    exit point, which the kernel then reproduces exactly), or None for a robot without
    pulleys. The robot's validation has already refused any other axis."""
    if not robot.has_pulleys:
        return None
    return [(radius, 1.0 if axis[2] > 0.0 else -1.0) for radius, axis in zip(
        robot.per_cable(robot.pulley_radius), robot.pulley_axes.tolist())]
