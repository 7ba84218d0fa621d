"""Swivel pulleys: the exit geometry of a cable that leaves its winch over a pulley.

Cable i reaches its pulley at D_i (``robot.exit_points``), travelling along the unit swivel
axis a_i (``robot.pulley_axes``: the direction in which the cable arrives from its winch).
The pulley, of radius r_i (``robot.pulley_radius``), turns about that axis to face the
attachment point B_i: with n_i the unit vector normal to the axis towards B_i, its centre
is M_i = D_i + r_i n_i and its plane holds a_i and n_i. The cable wraps the pulley by the
angle beta_i from D_i to the tangent point T_i, then leaves straight to B_i:

    T_i = M_i + r_i (-cos beta_i n_i + sin beta_i a_i),
    u_i = (B_i - T_i) / |B_i - T_i| = sin beta_i n_i + cos beta_i a_i,

and its length from D_i to B_i is r_i beta_i + |B_i - T_i| (both parts carry the one
tension of a frictionless pulley, and both stretch). In the pulley's plane, with B_i - M_i
= v_n n_i + v_a a_i at distance d from M_i, beta_i = pi - acos(r_i / d) - atan2(v_a, v_n)
(mod 2 pi). The cable pulls the platform along B_i -> T_i, -u_i.

The length's gradient with respect to B_i is u_i (the tangent's envelope property), and
its Hessian is w w^T / |B_i - T_i| + e e^T sin(beta_i) / rho_i: w = cos beta_i n_i -
sin beta_i a_i turns u_i in the pulley's plane, e = a_i x n_i turns the plane about the
axis, and rho_i is B_i's distance from the axis. With r_i = 0 they are the fixed exit
point's (I - u u^T) / l.

The swivel angle gamma_i is the angle of n_i about a_i, right-handed, in (-pi, pi], from
the projection of the base x axis on the plane normal to a_i (of the base y axis when a_i
is within 0.1 rad of x). When B_i lies on the axis, n_i has no value: the geometry is NaN.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import TYPE_CHECKING

import numpy as np

from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot


def swivel_references(axes: ArrayLike) -> FloatArray:
    """Per axis, the unit vector from which its swivel angle is measured, ndarray (m, 3):
    the base x axis projected on the plane normal to the axis (base y when the axis is
    within 0.1 rad of x)."""
    axes = np.asarray(axes, dtype=float)
    out = []
    for axis in axes:
        base = np.array([1.0, 0.0, 0.0])
        if abs(axis @ base) > math.cos(0.1):
            base = np.array([0.0, 1.0, 0.0])
        projected = base - (base @ axis) * axis
        out.append(projected / np.linalg.norm(projected))
    return np.array(out).reshape(-1, 3)


def pulley_span(dx: float, dy: float, dz: float, axis: Sequence[float],
                radius: float) -> tuple[float, ...]:
    """One cable over its swivel pulley, in Python floats (a per-message path).

    Parameters
    ----------
    dx, dy, dz : float
        B - D, the attachment point relative to the point where the cable meets the
        pulley, base frame, m.
    axis : tuple of 3 floats
        a, the unit swivel axis.
    radius : float
        r, m (>= 0).

    Returns
    -------
    tuple
        (length, ux, uy, uz, wx, wy, wz, ex, ey, ez, span, turn, beta, nx, ny, nz): the
        length from D to B, arc included (m); u, the unit vector from T to B; w and e,
        the directions in which u turns, at rates 1 / span and ``turn`` = sin(beta) / rho
        (1/m) per metre of B's motion along them; the straight span |B - T| (m); the wrap
        angle beta (rad); n, the pulley's unit normal towards B. NaN when B is on the axis
        or within the pulley's circle.
    """
    ax, ay, az = axis
    h = dx * ax + dy * ay + dz * az
    qx, qy, qz = dx - h * ax, dy - h * ay, dz - h * az
    rho = math.sqrt(qx * qx + qy * qy + qz * qz)
    vn = rho - radius
    distance = math.hypot(vn, h)
    if not (rho > 0.0 and distance > radius):
        if radius == 0.0 and distance > 0.0:
            return _on_the_axis(dx, dy, dz, distance, axis)
        return (math.nan,) * 16
    nx, ny, nz = qx / rho, qy / rho, qz / rho
    span = math.sqrt((distance - radius) * (distance + radius))
    beta = (math.pi - math.acos(radius / distance) - math.atan2(h, vn)) % (2.0 * math.pi)
    sb, cb = math.sin(beta), math.cos(beta)
    return (radius * beta + span,
            sb * nx + cb * ax, sb * ny + cb * ay, sb * nz + cb * az,
            cb * nx - sb * ax, cb * ny - sb * ay, cb * nz - sb * az,
            ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx,
            span, sb / rho, beta, nx, ny, nz)


def _on_the_axis(dx: float, dy: float, dz: float, length: float,
                 axis: Sequence[float]) -> tuple[float, ...]:
    """A cable with no pulley whose attachment point lies on its (unused) axis: the fixed
    exit point's geometry (u turns at 1 / l every way); the swivel has no angle (n NaN)."""
    ux, uy, uz = dx / length, dy / length, dz / length
    # Any two unit vectors normal to u, and to each other.
    ax, ay, az = (1.0, 0.0, 0.0) if abs(ux) < 0.9 else (0.0, 1.0, 0.0)
    wx, wy, wz = ay * uz - az * uy, az * ux - ax * uz, ax * uy - ay * ux
    norm = math.sqrt(wx * wx + wy * wy + wz * wz)
    wx, wy, wz = wx / norm, wy / norm, wz / norm
    ex, ey, ez = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    beta = math.acos(max(-1.0, min(1.0, ux * axis[0] + uy * axis[1] + uz * axis[2])))
    return (length, ux, uy, uz, wx, wy, wz, ex, ey, ez, length, 1.0 / length, beta,
            math.nan, math.nan, math.nan)


def swivel_angle(normal: Sequence[float], axis: Sequence[float],
                 reference: Sequence[float]) -> float:
    """gamma: the angle of the pulley's normal n about its axis a from ``reference``, rad,
    in (-pi, pi] (three floats each)."""
    nx, ny, nz = normal
    ax, ay, az = axis
    rx, ry, rz = reference
    cross = (ry * nz - rz * ny) * ax + (rz * nx - rx * nz) * ay + (rx * ny - ry * nx) * az
    return math.atan2(cross, rx * nx + ry * ny + rz * nz)


def pulley_cables(robot: Robot, points: ArrayLike) -> list[tuple[float, ...]]:
    """Every cable's pulley geometry, as :func:`pulley_span` gives it.

    Parameters
    ----------
    robot : Robot
    points : ndarray, shape (m, 3)
        The attachment points B_i = p + R b_i, base frame, m.

    Returns
    -------
    list of tuple, length m
    """
    d = np.asarray(points, dtype=float) - robot.exit_points
    return [pulley_span(dx, dy, dz, axis, radius) for (dx, dy, dz), axis, radius in zip(
        d.tolist(), robot.pulley_axes.tolist(), robot.per_cable(robot.pulley_radius))]


def tangent_points(robot: Robot, points: ArrayLike) -> FloatArray:
    """T_i, where each cable leaves its pulley, ndarray shape (m, 3), base frame, m, for
    the attachment points B_i (m, 3)."""
    return np.array([b - cable[10] * np.array(cable[1:4]) for b, cable in zip(
        np.asarray(points, dtype=float), pulley_cables(robot, points))]).reshape(-1, 3)


def swivel_angles(robot: Robot, points: ArrayLike,
                  references: Sequence[Sequence[float]] | None = None) -> FloatArray:
    """gamma_i, each pulley's swivel angle, ndarray shape (m,), rad (NaN where B_i is on
    the axis), for the attachment points B_i (m, 3). ``references``: the robot's
    :func:`swivel_references` as lists, when the caller keeps them (a per-message path)."""
    if references is None:
        references = swivel_references(robot.pulley_axes).tolist()
    return np.array([swivel_angle(cable[13:16], axis, reference) for cable, axis, reference
                     in zip(pulley_cables(robot, points), robot.pulley_axes.tolist(),
                            references)])
