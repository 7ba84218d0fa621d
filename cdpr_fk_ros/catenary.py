"""Irvine's elastic catenary: one cable under its own weight, in its vertical plane.

The arc length runs from the attachment point B (s = 0) to the exit point A (s = L0, the
unstrained length, what the encoder reports). H > 0 and V are the horizontal and vertical
components of the force the cable exerts on the platform at B (V > 0 pulls up), w is the
cable's weight per length (N/m) and EA = E0 A0 (N). The position of A relative to B is

    x = H L0 / EA + (H / w) [asinh((V + w L0) / H) - asinh(V / H)]
    z = (V L0 + w L0^2 / 2) / EA + (1 / w) [sqrt(H^2 + (V + w L0)^2) - sqrt(H^2 + V^2)],

x horizontal, towards A, and z up. The tension is T_B = sqrt(H^2 + V^2) at the platform and
T_A = sqrt(H^2 + (V + w L0)^2) at the exit point (what a winch-side load cell reads).

Written as they stand, both brackets cancel catastrophically for a light cable (w -> 0).
Here they are rewritten exactly, without a division by w:

    (T_A - T_B) / w = L0 (V + V_A) / (T_A + T_B),
    asinh(V_A / H) - asinh(V / H) = asinh(w g),  g = L0 (V + V_A) / (V_A T_B + V T_A),

(V_A = V + w L0; the second from sinh(a - b) = sinh a cosh b - cosh a sinh b), with
(H / w) asinh(w g) = H g asinh(w g) / (w g). When V < 0 < V_A, the lowest point of the
cable lies between its ends, V_A T_B + V T_A may cancel instead, and the asinh difference
is a sum of two positive terms that is evaluated as written. As w -> 0 the formulas tend to
the straight elastic cable, x = (H / T) L0 (1 + T / EA), z = (V / T) L0 (1 + T / EA); as
H -> 0 (a vertical cable) x -> 0 and z -> the hanging elastic rod.
"""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np

from .typing_ import ArrayLike, CableValue, FloatArray

#: |w g| below which asinh(w g) / (w g) is its series 1 - (w g)^2 / 6 (exact to 1e-17).
_SERIES = 1e-5
_NAN_SPAN = (math.nan,) * 7


def cable_span(h: float, v: float, length: float, weight: float,
               stiffness: float) -> tuple[float, ...]:
    """:func:`span` of one cable, in Python floats.

    The per-message residual and stiffness work cable by cable with this: a robot has a
    few cables, and on arrays that small each numpy call costs more than the arithmetic
    (four cables: 3.8 us here against 21 us for the same formulas as array operations).

    Returns
    -------
    tuple of float
        (x, z, F_xH, F_xV = F_zH, F_zV, T_B, T_A): the span (m), the flexibility
        d(x, z)/d(H, V) (m/N) and the tensions (N); NaN where the formulas have no value
        (H = V = 0, a non-finite input).
    """
    va = v + weight * length
    try:
        tb = math.hypot(h, v)
        ta = math.hypot(h, va)
        # (T_A - T_B) / w, exact and free of cancellation.
        rise = length * (v + va) / (ta + tb)
        if v * va >= 0.0:
            # The lowest point is not between the ends: (H / w)(asinh(V_A / H) -
            # asinh(V / H)) = H g asinhc(w g), g > 0 finite.
            g = length * (v + va) / (va * tb + v * ta)
            e = weight * g
            along = g * (math.asinh(e) / e if abs(e) >= _SERIES else 1.0 - e * e / 6.0)
            # k = (V_A / T_A - V / T_B) / w = H^2 g / (T_A T_B).
            k = h * h * g / (ta * tb)
        else:
            safe = h if h > 0.0 else 1e-300
            along = (math.asinh(va / safe) - math.asinh(v / safe)) / weight
            k = (va / ta - v / tb) / weight
        elastic = length / stiffness
        return (h * (elastic + along), 0.5 * (v + va) * elastic + rise, elastic + along - k,
                -h * rise / (ta * tb), elastic + k, tb, ta)
    except (ZeroDivisionError, OverflowError, ValueError):
        return _NAN_SPAN


def span(horizontal: ArrayLike, vertical: ArrayLike, lengths: ArrayLike, weight: CableValue,
         stiffness: CableValue) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                         FloatArray]:
    """Position of A relative to B, the flexibility and the tensions at both ends.

    Parameters
    ----------
    horizontal, vertical : ndarray, shape (m,)
        H (> 0) and V of the cable's force on the platform at B, N.
    lengths : ndarray, shape (m,)
        Unstrained lengths L0, m, > 0.
    weight : float or ndarray, shape (m,)
        w, weight per length, N/m, > 0.
    stiffness : float or ndarray, shape (m,)
        EA = E0 A0, N.

    Returns
    -------
    x, z : ndarray, shape (m,)
        Horizontal span (towards A) and height of A above B, m.
    flexibility : ndarray, shape (m, 2, 2)
        d(x, z) / d(H, V), m/N; symmetric (the catenary is conservative).
    tension_b, tension_a : ndarray, shape (m,)
        Tension at B (platform) and at A (exit point), N.
    """
    lengths = np.asarray(lengths, dtype=float)
    weights, stiffnesses = (np.broadcast_to(np.asarray(value, dtype=float), lengths.shape)
                            for value in (weight, stiffness))
    values = np.array([cable_span(h, v, length, w, ea) for h, v, length, w, ea in zip(
        np.asarray(horizontal, dtype=float).tolist(), np.asarray(vertical, dtype=float).tolist(),
        lengths.tolist(), weights.tolist(), stiffnesses.tolist())]).reshape(-1, 7).T
    x, z, f00, f01, f11, tb, ta = values
    flexibility = np.empty((len(x), 2, 2))
    flexibility[:, 0, 0] = f00
    flexibility[:, 0, 1] = flexibility[:, 1, 0] = f01
    flexibility[:, 1, 1] = f11
    return x, z, flexibility, tb, ta


@overload
def length_rate(horizontal: float, vertical: float, lengths: float, weight: float,
                stiffness: float) -> tuple[float, float]: ...


@overload
def length_rate(horizontal: FloatArray, vertical: FloatArray, lengths: FloatArray,
                weight: CableValue, stiffness: CableValue) -> tuple[FloatArray, FloatArray]: ...


def length_rate(horizontal: CableValue, vertical: CableValue, lengths: CableValue,
                weight: CableValue, stiffness: CableValue) -> tuple[Any, Any]:
    """d(x, z)/dL0 at fixed forces: the stretched unit tangent at A, (H, V_A) / T_A
    (1 + T_A / EA). Python floats (one cable) or arrays of any matching shape; returns the
    pair."""
    va = vertical + weight * lengths
    ta = (horizontal * horizontal + va * va) ** 0.5
    stretch = (1.0 + ta / stiffness) / ta
    return horizontal * stretch, va * stretch


def solve_forces(x: ArrayLike, z: ArrayLike, lengths: ArrayLike, weight: CableValue,
                 stiffness: CableValue, horizontal: ArrayLike | None = None,
                 vertical: ArrayLike | None = None,
                 iterations: int = 50) -> tuple[FloatArray, FloatArray, bool]:
    """The forces (H, V) for which a cable of unstrained length L0 spans (x, z).

    Newton's method on :func:`span`, from the straight cable along the chord unless a
    guess is given; H is kept positive.

    Parameters
    ----------
    x, z : ndarray, shape (m,)
        Horizontal span (> 0) and height of A above B, m.
    lengths : ndarray, shape (m,)
        L0, m.
    weight, stiffness : float or ndarray, shape (m,)
        w (N/m) and EA (N), one value or one per cable.
    horizontal, vertical : ndarray, shape (m,), optional
        Initial guess, N.

    Returns
    -------
    horizontal, vertical : ndarray, shape (m,)
        N.
    converged : bool
        Whether the span is met to 1e-12 m on every cable.
    """
    x, z, lengths = (np.asarray(a, dtype=float) for a in (x, z, lengths))
    if horizontal is None:
        horizontal, vertical = _chord_forces(x, z, lengths, weight, stiffness)
    h, v = np.array(horizontal, dtype=float), np.array(vertical, dtype=float)
    sx, sz, flex, _, _ = span(h, v, lengths, weight, stiffness)
    error = np.hypot(sx - x, sz - z)
    # Met to 1e-12 m, or to rounding on a long cable.
    tolerance = 1e-12 * np.maximum(1.0, lengths)
    for _ in range(iterations):
        if (error < tolerance).all():
            return h, v, True
        det = flex[:, 0, 0] * flex[:, 1, 1] - flex[:, 0, 1] * flex[:, 1, 0]
        dh = (flex[:, 1, 1] * (sx - x) - flex[:, 0, 1] * (sz - z)) / det
        dv = (flex[:, 0, 0] * (sz - z) - flex[:, 1, 0] * (sx - x)) / det
        # Damped: a cable whose span error does not shrink halves its step (H stays > 0);
        # one already met keeps its forces.
        alpha = np.where(error < tolerance, 0.0, 1.0)
        for _ in range(30):
            trial_h = np.maximum(h - alpha * dh, 0.1 * h)
            trial_v = v - alpha * dv
            tx, tz, tflex, _, _ = span(trial_h, trial_v, lengths, weight, stiffness)
            trial_error = np.hypot(tx - x, tz - z)
            worse = ~(trial_error < error) & (alpha > 0.0)
            if not worse.any():
                break
            alpha = np.where(worse, 0.5 * alpha, alpha)
        else:
            break                               # no cable gets any closer: stagnation
        h, v, sx, sz, flex, error = trial_h, trial_v, tx, tz, tflex, trial_error
    return h, v, bool((error < tolerance).all())


def _chord_forces(x: FloatArray, z: FloatArray, lengths: FloatArray, weight: CableValue,
                  stiffness: CableValue) -> tuple[FloatArray, FloatArray]:
    """(H, V), N, shape (m,): the start of :func:`solve_forces` without a guess."""
    chord = np.hypot(x, z)
    # Along the chord, at the tension that stretches L0 to it, and at least the
    # cable's own weight (a sagging cable's chord can be shorter than L0).
    tension = np.maximum(stiffness * (chord / lengths - 1.0), weight * lengths)
    return tension * x / chord, tension * z / chord - 0.5 * weight * lengths


def inverse_kinematics(x: ArrayLike, z: ArrayLike, tensions: ArrayLike, weight: CableValue,
                       stiffness: CableValue,
                       iterations: int = 50) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Unstrained lengths and forces of cables that span (x, z) with platform tension t.

    Newton's method on the angle phi of the force at B (H = t cos phi, V = t sin phi) and
    L0, from the straight cable along the chord.

    Parameters
    ----------
    x, z : ndarray, shape (m,)
        Horizontal span (> 0) and height of A above B, m.
    tensions : ndarray, shape (m,)
        T_B, N, > 0.
    weight, stiffness : float or ndarray, shape (m,)
        w (N/m) and EA (N), one value or one per cable.

    Returns
    -------
    lengths, horizontal, vertical : ndarray, shape (m,)
        L0 (m), H and V (N).

    Raises
    ------
    ValueError
        If no such cable is found (the span out of reach of that tension).
    """
    x, z, tensions = (np.asarray(a, dtype=float) for a in (x, z, tensions))
    phi = np.arctan2(z, x)
    lengths = np.hypot(x, z) / (1.0 + tensions / stiffness)
    for _ in range(iterations):
        h, v = tensions * np.cos(phi), tensions * np.sin(phi)
        sx, sz, flex, _, _ = span(h, v, lengths, weight, stiffness)
        ex, ez = sx - x, sz - z
        if max(np.abs(ex).max(), np.abs(ez).max()) < 1e-13 * max(1.0, np.abs(x).max()):
            return lengths, h, v
        # d(x, z)/dphi = F [-V, H]; d(x, z)/dL0 from length_rate.
        a00 = flex[:, 0, 0] * -v + flex[:, 0, 1] * h
        a10 = flex[:, 1, 0] * -v + flex[:, 1, 1] * h
        a01, a11 = length_rate(h, v, lengths, weight, stiffness)
        det = a00 * a11 - a01 * a10
        phi = phi - (a11 * ex - a01 * ez) / det
        lengths = np.maximum(lengths - (a00 * ez - a10 * ex) / det, 0.5 * lengths)
    raise ValueError('no catenary of that tension spans the cable ends')


# Gauss-Legendre nodes and weights on [0, 1]: the integral of the cable's height (smooth in
# s) to rounding with 12 points.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(12)
_NODES, _WEIGHTS = 0.5 * (_NODES + 1.0), 0.5 * _WEIGHTS


def cable_energy(horizontal: FloatArray, vertical: FloatArray, lengths: FloatArray,
                 weight: CableValue, stiffness: CableValue) -> FloatArray:
    """Potential energy of each cable, its end B at height 0, J.

    The strain energy, the integral of T(s)^2 / (2 EA) over the unstrained length,
    [H^2 L0 + L0 (V_A^2 + V_A V + V^2) / 3] / (2 EA), plus the weight's, w times the
    integral of the height z(s) of each point above B,
    z(s) = (V s + w s^2 / 2) / EA + s (2 V + w s) / (T(s) + T_B) (Gauss-Legendre). With
    the weight's w L0 z_B for B's height, its gradient with respect to B is the cable's
    pull c = -f (the end force, by virtual work).

    Returns
    -------
    ndarray, shape (m,)
    """
    h, v, length = horizontal, vertical, lengths
    va = v + weight * length
    strain = (h * h * length + length * (va * va + va * v + v * v) / 3.0) / (2.0 * stiffness)
    s = length[:, None] * _NODES
    # One value or one per cable, against the quadrature nodes.
    w_s, ea_s = (np.asarray(value, dtype=float).reshape(-1, 1) for value in (weight, stiffness))
    vs = v[:, None] + w_s * s
    height = (v[:, None] * s + 0.5 * w_s * s * s) / ea_s + s * (v[:, None] + vs) / (
        np.hypot(h[:, None], vs) + np.hypot(h, v)[:, None])
    return strain + weight * length * (height @ _WEIGHTS)
