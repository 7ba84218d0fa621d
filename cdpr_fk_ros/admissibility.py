"""Geometric admissibility of a solution: the pose in the workspace, no two cables
crossing, no cable through the platform's body.

The geometrico-static equations balance forces; nothing in them keeps a cable from passing
through another one or through the platform, so a root of them (even a stable one) can be
a pose that the robot cannot take: upside down, with its cables crossed. :class:`Admissibility`
checks a solution, in this order (cheapest first):

* **Workspace.** P lies in the box ``robot.workspace_min <= p <= robot.workspace_max``
  (base frame), when the robot has one.
* **Crossing.** Two cables that share no end point keep their axes at least d0 =
  ``robot.cable_diameter`` apart (the larger of their two diameters), the
  distance taken between the whole cables, segment to segment. Two exit points (or two
  attachment points) closer than d0 are one shared point: such cables are not checked.
* **Body.** No cable passes through the platform's body, the convex hull of the attachment
  points b_i and P shrunk by ``BODY_SHRINK`` (1 mm): a cable may touch the hull only about
  its own attachment point. A flat hull (attachment points and P in one plane) is a
  polygon, shrunk in its plane, and a cable crossing its interior counts. A hull with no
  interior (points on one line) has nothing to pass through.

Straight cables (elastic, taut) are the segments from B_i = p + R b_i to A_i, or over a
swivel pulley (:mod:`cdpr_fk_ros.pulley`) to the tangent point T_i where the cable leaves
it (the plane test below allows T_i's 2 r_i about D_i; the part on the pulley is not
checked). A slack cable's shape is not modelled; it is checked along its chord. A sagging
cable (the catenary, :mod:`cdpr_fk_ros.catenary`) is checked along its curve by branch and bound: a
piece of the curve between unstrained arc lengths s0 and s1 lies within e = M (s1 - s0)^2 / 8
of its chord (the interpolation bound for |d^2 X / ds^2| <= M), with

    M = w / EA + (1 + T_max / EA) w H / T_min^2

(the tension's turn w H / T^2 and its stretch's change; T_min, T_max the least and the
largest tension along the cable). Pieces whose chords clear the check by e are cleared and
the others are halved; once e is below ``CURVE_TOLERANCE`` (0.1 mm) for a pair of pieces
their chords decide, so a sagging cable's clearance is decided (and a distance reported) to
within that tolerance, a straight cable's exactly. The curve points are those of the
residual's own kernel, :func:`cdpr_fk_ros.catenary.cable_span` at arc length s; over a
pulley the curve is the hanging span from T_i, of the span's own unstrained length
(:func:`cdpr_fk_ros.catenary_pulley.pulley_catenary_span`).

The per-message code works in Python floats, cable by cable (on 4-8 values a numpy call
costs more than the arithmetic), and most pairs and cables are cleared by one test each:
a pair by a plane between them (normal to the line between their exit points, fixed per
robot; a sagging cable's sag counts only along the plane's vertical part, since the curve
keeps to the vertical plane of its chord), a cable by a face of the body at its attachment
point that it leaves outward.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import NamedTuple, TYPE_CHECKING, TypeAlias

import numpy as np
from scipy.spatial import ConvexHull

from .catenary import cable_span
from .catenary_pulley import pulley_catenary_span
from .rotation import rotate_each, rotation_elements
from .pulley import pulley_cables
from .typing_ import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .robot import Robot

#: A point or a vector, three Python floats (m), as a tuple or a list.
Point: TypeAlias = Sequence[float]
#: A face of the body, (n_x, n_y, n_z, h): the half-space n . x <= h (:func:`body_faces`).
Face: TypeAlias = tuple[float, ...]
#: A piece of a sagging cable, (s0, s1, X(s0), X(s1), e) (:class:`_Curve`).
Piece: TypeAlias = tuple[float, float, Point, Point, float]

#: The body is the hull shrunk by this (m): a cable may touch the hull near its own
#: attachment point, where it leaves the platform.
BODY_SHRINK = 1e-3
#: A sagging cable's pieces are halved until each lies within this of its chord (m); then
#: the chords decide.
CURVE_TOLERANCE = 1e-4
# A flat hull is a slab this thin (m): numerically, a cable in its plane stays in it.
_FLAT = 1e-9


class Inadmissible(NamedTuple):
    """Why a solution is not a pose the robot can take.

    Attributes
    ----------
    check : {'workspace', 'crossing', 'body'}
        The check that failed.
    cables : tuple of str
        The cables concerned (none for the workspace).
    message : str
        A sentence naming the check, the cables and the values.
    """

    check: str
    cables: tuple[str, ...]
    message: str


def body_faces(points: ArrayLike, shrink: float = BODY_SHRINK) -> list[Face]:
    """Half-spaces n . x <= h of the convex hull of ``points``, each moved in by ``shrink``.

    Parameters
    ----------
    points : ndarray, shape (k, 3)
        The hull's points, m (platform frame: the attachment points and P).
    shrink : float
        m.

    Returns
    -------
    list of tuple
        (n_x, n_y, n_z, h) per face, n a unit outward normal (coplanar facets merged). A
        flat hull has its plane twice (a slab as thick as its points, and 1e-9 m, not
        shrunk) and its edges as faces normal to them, in the plane; a hull with no
        interior has none.
        A hull thinner than 2 ``shrink`` in one direction is flat (projected onto its
        plane), in two it has no interior.
    """
    points = np.asarray(points, dtype=float)
    centre = points.mean(axis=0)
    _, values, axes = np.linalg.svd(points - centre)
    size = max(float(values[0]), 1e-300)
    rank = int((values > 1e-9 * size).sum()) if values[0] > 1e-12 else 0
    # Thinner than twice the shrink along an axis, the shrunk hull would be empty there:
    # the body is flat (a polygon), or has no interior.
    while rank > 0 and np.ptp((points - centre) @ axes[rank - 1]) < 2.0 * shrink:
        rank -= 1
    if rank == 3:
        equations = ConvexHull(points).equations
        faces: list[Face] = [(nx, ny, nz, -offset - shrink) for nx, ny, nz, offset in equations]
    elif rank == 2:
        plane = axes[:2]
        hull = ConvexHull((points - centre) @ plane.T)
        normal = axes[2]
        height = float(normal @ centre)
        # The slab holds the points (a plate thinner than 2 shrink), and a cable in it.
        half = float(np.abs((points - centre) @ normal).max()) + _FLAT
        faces = [tuple(normal) + (height + half,), tuple(-normal) + (-height + half,)]
        for ex, ey, offset in hull.equations:
            n = ex * plane[0] + ey * plane[1]
            faces.append(tuple(n) + (float(n @ centre) - offset - shrink,))
    else:
        return []
    unique: list[Face] = []
    for face in faces:
        if not any(max(abs(a - b) for a, b in zip(face, other)) < 1e-9 for other in unique):
            unique.append(tuple(float(v) for v in face))
    return unique


def clips(faces: Sequence[Face], q0: Point, q1: Point, inflate: float = 0.0) -> bool:
    """Whether the segment q0-q1 meets {x : n . x <= h + inflate for every face}.

    Cyrus-Beck clipping, in Python floats; ``faces`` as :func:`body_faces` returns them
    (the segment in the same frame).
    """
    x0, y0, z0 = q0
    dx, dy, dz = q1[0] - x0, q1[1] - y0, q1[2] - z0
    low, high = 0.0, 1.0
    for nx, ny, nz, h in faces:
        room = h + inflate - (nx * x0 + ny * y0 + nz * z0)
        rate = nx * dx + ny * dy + nz * dz
        if rate > 0.0:
            high = min(high, room / rate)
        elif rate < 0.0:
            low = max(low, room / rate)
        elif room < 0.0:
            return False
        if low > high:
            return False
    return True


def segment_distance(p0: Point, p1: Point, q0: Point, q1: Point) -> float:
    """Shortest distance between the segments p0-p1 and q0-q1 (triples of floats), m.

    The closest points' parameters, clamped to the segments (Ericson, Real-Time Collision
    Detection, 5.1.9), in Python floats.
    """
    ux, uy, uz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    vx, vy, vz = q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]
    rx, ry, rz = p0[0] - q0[0], p0[1] - q0[1], p0[2] - q0[2]
    a = ux * ux + uy * uy + uz * uz
    e = vx * vx + vy * vy + vz * vz
    f = vx * rx + vy * ry + vz * rz
    if a <= 0.0 and e <= 0.0:
        s = t = 0.0
    elif a <= 0.0:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = ux * rx + uy * ry + uz * rz
        if e <= 0.0:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = ux * vx + uy * vy + uz * vz
            denominator = a * e - b * b
            s = min(max((b * f - c * e) / denominator, 0.0), 1.0) if denominator > 0.0 \
                else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    dx, dy, dz = rx + ux * s - vx * t, ry + uy * s - vy * t, rz + uz * s - vz * t
    return math.sqrt(dx * dx + dy * dy + dz * dz)


class _Curve:
    """A sagging cable as a function of its unstrained arc length s from B, base frame."""

    def __init__(self, b: Point, a: Point, h: float, v: float, length: float, weight: float,
                 stiffness: float) -> None:
        self.b, self.a, self.length = b, a, length
        self.h, self.v, self.weight, self.stiffness = h, v, weight, stiffness
        rx, ry = b[0] - a[0], b[1] - a[1]
        rho = math.hypot(rx, ry)
        self.ex, self.ey = (rx / rho, ry / rho) if rho > 0.0 else (0.0, 0.0)
        va = v + weight * length
        tb, ta = math.hypot(h, v), math.hypot(h, va)
        lowest = h if v < 0.0 < va else min(tb, ta)
        bound = weight / stiffness + (1.0 + max(tb, ta) / stiffness) * weight * h / (
            lowest * lowest) if lowest > 0.0 else math.inf
        # A bound with no value (no tension anywhere: not a solution) leaves the chord.
        self.bound = bound if math.isfinite(bound) else 0.0
        #: The whole curve's distance from its chord at most, m.
        self.sag = self.deviation(length)

    def point(self, s: float) -> Point:
        """X(s), base frame: B + x(s) towards A horizontally, z(s) up."""
        if s >= self.length:
            return self.a
        x, z = cable_span(self.h, self.v, s, self.weight, self.stiffness)[:2]
        b = self.b
        return (b[0] - x * self.ex, b[1] - x * self.ey, b[2] + z)

    def pieces(self) -> Piece:
        """The whole cable as one piece (s0, s1, X(s0), X(s1), e)."""
        return (0.0, self.length, self.b, self.a, self.sag)

    def deviation(self, span: float) -> float:
        return self.bound * span * span / 8.0

    def halves(self, piece: Piece) -> tuple[Piece, Piece]:
        s0, s1, p0, p1, e = piece
        middle = 0.5 * (s0 + s1)
        pm = self.point(middle)
        e = self.deviation(0.5 * (s1 - s0))
        return (s0, middle, p0, pm, e), (middle, s1, pm, p1, e)


class _Curves:
    """The sagging cables of one solution, each :class:`_Curve` built when first asked
    for (most messages need none); ``forces`` holds each cable's (H, V, V_A), N."""

    def __init__(self, points: Sequence[Point], exits: Sequence[Point],
                 horizontal: Sequence[float], vertical: Sequence[float],
                 lengths: Sequence[float], weights: Sequence[float],
                 stiffnesses: Sequence[float]) -> None:
        self._cables = list(zip(points, exits, horizontal, vertical, lengths, weights,
                                stiffnesses))
        self._built: list[_Curve | None] = [None] * len(points)
        self.forces = [(h, v, v + weight * length)
                       for h, v, length, weight in zip(horizontal, vertical, lengths, weights)]

    def __getitem__(self, i: int) -> _Curve:
        curve = self._built[i]
        if curve is None:
            curve = self._built[i] = _Curve(*self._cables[i])
        return curve


class Admissibility:
    """The geometric checks of the module docstring, for one robot.

    What depends only on the robot (pairs to check with their separating planes, the
    body's faces and each cable's face at its attachment point) is computed here.

    An attachment point inside the body (more than BODY_SHRINK inside the hull of the
    others and P, or inside a flat hull's polygon) leaves its cable unchecked against the
    body: that cable touches the body at every pose, and where it may pass is the robot
    designer's to say.

    Parameters
    ----------
    robot : Robot
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._names = robot.cable_names
        diameters = robot.per_cable(robot.cable_diameter)
        a, b = robot.exit_points, robot.attachment_points
        self._exits, self._arms = a.tolist(), b.tolist()
        self._box = tuple(zip('xyz', robot.workspace_min, robot.workspace_max))
        self._has_box = any(math.isfinite(v) for v in robot.workspace_min + robot.workspace_max)
        self._catenary = robot.cable_model == 'catenary'
        # Over a swivel pulley a cable is free from its tangent point T_i, within 2 r_i of
        # D_i: the planes' test allows for it, and the exact checks take T_i (straight
        # cables), or the hanging span from T_i (sagging ones).
        radii = robot.per_cable(robot.pulley_radius)
        self._pulleys = robot.has_pulleys
        self._sigmas = robot.pulley_axes[:, 2].tolist()
        self._radii = radii
        self._weight = robot.per_cable(robot.cable_weight)
        self._stiffness = robot.per_cable(robot.axial_stiffness)
        # Pairs that share no end point, each with the unit normal n of a plane between
        # their exit points and n . a_i, n . a_j: the pair is apart when
        # max(n . A_i, n . B_i) + d0 <= min(n . A_j, n . B_j), d0 the larger diameter.
        self._pairs: list[tuple[int, int, float, float, float, float, float, float]] = []
        m = robot.m
        for i in range(m):
            for j in range(i + 1, m):
                d = max(diameters[i], diameters[j])
                gap = a[j] - a[i]
                if np.linalg.norm(gap) < d or np.linalg.norm(b[j] - b[i]) < d:
                    continue
                n = gap / np.linalg.norm(gap)
                if abs(n[2]) < 1e-12:           # exit points at one height: n horizontal
                    n[2] = 0.0
                nx, ny, nz = n.tolist()
                self._pairs.append((i, j, d, nx, ny, nz, float(n @ a[i]) + 2.0 * radii[i],
                                    float(n @ a[j]) - 2.0 * radii[j]))
        self._faces = body_faces(np.vstack([b, np.zeros(3)]))
        guards = [self._guard(i) for i in range(m)] if self._faces else [None] * m
        # The guard faces' normals, once each; per cable, its guard's place among them.
        used = sorted({k for k in guards if k is not None})
        self._guard_normals = [self._faces[k][:3] for k in used]
        self._guards = [None if k is None else used.index(k) for k in guards]

    def _guard(self, i: int) -> int | None:
        """The face that cable i most likely leaves outward, of those b_i is not inside
        (None when b_i is inside them all: see the class docstring)."""
        robot = self.robot
        b = robot.attachment_points[i]
        outside = [k for k, (nx, ny, nz, h) in enumerate(self._faces)
                   if nx * b[0] + ny * b[1] + nz * b[2] >= h]
        if not outside:
            return None
        # A typical pose: level, P below the exit points' centre, cables at about 45 deg.
        a = robot.exit_points
        centre = a.mean(axis=0)
        reach = float(np.linalg.norm(a[:, :2] - centre[:2], axis=1).mean())
        direction = a[i] - (centre - [0.0, 0.0, reach]) - b
        return max(outside, key=lambda k: float(np.dot(self._faces[k][:3], direction)))

    def check(self, solution: FloatArray, lengths: FloatArray) -> Inadmissible | None:
        """The first check that a solution fails, or None when it is admissible.

        Parameters
        ----------
        solution : ndarray, shape (6 + m,) or (6 + 2m,)
            The solver's unknowns: [pose; tensions] (straight cables) or [pose; H; V]
            (catenary; see :mod:`cdpr_fk_ros.residual`); pose [x, y, z, roll, pitch,
            yaw], m and rad.
        lengths : ndarray, shape (m,)
            The unstrained lengths L0, m (the catenary's curves need them).

        Returns
        -------
        Inadmissible or None
        """
        values = solution.tolist()
        px, py, pz = values[:3]
        if self._has_box:
            for (axis, low, high), value in zip(self._box, (px, py, pz)):
                if not low <= value <= high:
                    side, key, bound = ('below', 'min', low) if value < low else \
                        ('above', 'max', high)
                    return Inadmissible('workspace', (), (
                        f'outside the workspace: P {axis} = {value:.6g} m is {side} '
                        f'robot.workspace_{key} {axis} = {bound:.6g} m'))
        rotation = rotation_elements(*values[3:6])
        points = [(px + arm_x, py + arm_y, pz + arm_z)
                  for arm_x, arm_y, arm_z in rotate_each(rotation, self._arms)]
        curves = None
        ends, spans = self._exits, lengths.tolist()
        if self._pulleys:
            ends, spans = self._free_ends(points, values, spans)
        if self._catenary:
            m = len(points)
            curves = _Curves(points, ends, values[6:6 + m], values[6 + m:], spans,
                             self._weight, self._stiffness)
        refusal = self._crossing(points, curves, ends)
        if refusal is None and self._guard_normals:
            refusal = self._body(points, curves, (px, py, pz), rotation, ends)
        return refusal

    def _free_ends(self, points: Sequence[Point], values: list[float],
                   lengths: list[float]) -> tuple[Sequence[Point], list[float]]:
        """Where each cable leaves its pulley (T_i; D_i without a pulley), and the unstrained
        length of its free part (a sagging cable's span from T_i; the rest is on the arc)."""
        robot, m = self.robot, len(points)
        ends: list[Point] = []
        spans: list[float] = []
        if not self._catenary:
            for b, cable in zip(points, pulley_cables(robot, np.array(points))):
                span, ux, uy, uz = cable[10], cable[1], cable[2], cable[3]
                ends.append((b[0] - span * ux, b[1] - span * uy, b[2] - span * uz))
            return ends, lengths
        for i, (b, a) in enumerate(zip(points, self._exits)):
            radius = self._radii[i]
            if radius == 0.0:
                ends.append(a)
                spans.append(lengths[i])
                continue
            sigma = 1.0 if self._sigmas[i] > 0.0 else -1.0
            h, v = values[6 + i], values[6 + m + i]
            *_, span, beta = pulley_catenary_span(h, v, lengths[i], self._weight[i],
                                                  self._stiffness[i], radius, sigma)
            # T - D = r (1 - cos beta) n + sigma r sin beta z, n horizontal towards B.
            dx, dy = b[0] - a[0], b[1] - a[1]
            rho = math.hypot(dx, dy)
            out = radius * (1.0 - math.cos(beta)) / rho if rho > 0.0 else 0.0
            ends.append((a[0] + out * dx, a[1] + out * dy,
                         a[2] + sigma * radius * math.sin(beta)))
            spans.append(span)
        return ends, spans

    def _crossing(self, points: Sequence[Point], curves: _Curves | None,
                  exits: Sequence[Point]) -> Inadmissible | None:
        for i, j, d, nx, ny, nz, ai, aj in self._pairs:
            bi, bj = points[i], points[j]
            far_i = nx * bi[0] + ny * bi[1] + nz * bi[2]
            near_j = nx * bj[0] + ny * bj[1] + nz * bj[2]
            if curves is None or nz == 0.0:
                # A sagging cable keeps to the vertical plane of its chord, its horizontal
                # place moving from B's to A's: along a horizontal n it is its chord.
                if (far_i if far_i > ai else ai) + d <= (near_j if near_j < aj else aj):
                    continue
            elif _curve_extent(far_i, ai, nz, bi[2], exits[i][2], curves[i].sag, 1.0) + d <= \
                    _curve_extent(near_j, aj, nz, bj[2], exits[j][2], curves[j].sag, -1.0):
                continue
            if curves is None:
                distance = segment_distance(bi, exits[i], bj, exits[j])
            else:
                # Seen from above a sagging cable is the straight segment from B to A:
                # projections d apart are curves d apart, whatever the sag.
                ei, ej = exits[i], exits[j]
                if segment_distance((bi[0], bi[1], 0.0), (ei[0], ei[1], 0.0),
                                    (bj[0], bj[1], 0.0), (ej[0], ej[1], 0.0)) >= d:
                    continue
                distance = _curves_distance(curves[i], curves[j], d)
            if distance < d:
                names = (self._names[i], self._names[j])
                return Inadmissible('crossing', names, (
                    f'cables cross: {names[0]} and {names[1]} are {distance:.3g} m apart, '
                    f'closer than robot.cable_diameter = {d:.6g} m'))
        return None

    def _body(self, points: Sequence[Point], curves: _Curves | None, position: Point,
              rotation: Sequence[float], exits: Sequence[Point]) -> Inadmissible | None:
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation
        # Each guard face's outward normal in the base frame (R n), once per message.
        normals = [(r00 * nx + r01 * ny + r02 * nz, r10 * nx + r11 * ny + r12 * nz,
                    r20 * nx + r21 * ny + r22 * nz) for nx, ny, nz in self._guard_normals]
        for i, (b, a, k) in enumerate(zip(points, exits, self._guards)):
            if k is None:
                continue
            nx, ny, nz = normals[k]
            # The cable leaves b_i through a face that b_i is not inside: if it moves
            # outward there all along (both end tangents; a catenary turns monotonically
            # between them), it never enters the body.
            if curves is None:
                if nx * (a[0] - b[0]) + ny * (a[1] - b[1]) + nz * (a[2] - b[2]) >= 0.0:
                    continue
                inside = clips(self._faces, self._arms[i],
                               _to_platform(a, position, rotation))
            else:
                # The end tangents towards A, times rho / H > 0: (B - A)_xy horizontally,
                # V rho / H and V_A rho / H up.
                h, v, va = curves.forces[i]
                dx, dy = b[0] - a[0], b[1] - a[1]
                across = -(nx * dx + ny * dy)
                rise = nz * math.hypot(dx, dy) / h if h > 0.0 else math.inf * nz
                if across + rise * v >= 0.0 and across + rise * va >= 0.0:
                    continue
                inside = _curve_in_body(curves[i], self._faces, position, rotation)
            if inside:
                return Inadmissible('body', (self._names[i],), (
                    f'{self._names[i]} passes through the platform body (the hull of the '
                    f'attachment points and P, {BODY_SHRINK * 1e3:g} mm in)'))
        return None


def _curve_extent(at_b: float, at_a: float, nz: float, zb: float, za: float, sag: float,
                  side: float) -> float:
    """The largest (side 1) or least (side -1) n . X over a sagging cable, bounded: n . B
    and n . A given, nz the normal's vertical part, zb and za the ends' heights. The curve
    lies in the vertical plane of its chord, its horizontal place moving from B's to A's,
    its height between min(zb, za) - sag and max(zb, za): only n's vertical part sees the
    sag."""
    horizontal_b, horizontal_a = at_b - nz * zb, at_a - nz * za
    top, bottom = (za, zb) if za > zb else (zb, za)
    if side > 0.0:
        return max(horizontal_b, horizontal_a) + (nz * top if nz >= 0.0
                                                  else nz * (bottom - sag))
    return min(horizontal_b, horizontal_a) + (nz * (bottom - sag) if nz >= 0.0
                                              else nz * top)


def _to_platform(q: Point, position: Point,
                 rotation: Sequence[float]) -> tuple[float, float, float]:
    """A base-frame point in the platform frame: R^T (q - p) (floats)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation
    x, y, z = q[0] - position[0], q[1] - position[1], q[2] - position[2]
    return (r00 * x + r10 * y + r20 * z, r01 * x + r11 * y + r21 * z,
            r02 * x + r12 * y + r22 * z)


def _curves_distance(first: _Curve, second: _Curve, diameter: float) -> float:
    """Distance between two sagging cables, decided against ``diameter`` (module docstring):
    when they are closer, the chord distance of two pieces that are (to CURVE_TOLERANCE,
    the curves' distance there), else a value >= it."""
    stack = [(first.pieces(), second.pieces())]
    least = math.inf
    while stack:
        p, q = stack.pop()
        distance = segment_distance(p[2], p[3], q[2], q[3])
        slack = p[4] + q[4]
        if distance - slack >= diameter:
            least = min(least, distance - slack)
            continue
        # Pieces that are surely closer are refined too, so that the distance reported
        # is the curves'.
        if slack <= CURVE_TOLERANCE:
            if distance < diameter:
                return distance
            least = min(least, distance)
            continue
        if p[4] >= q[4]:
            stack += [(half, q) for half in first.halves(p)]
        else:
            stack += [(p, half) for half in second.halves(q)]
    return least


def _curve_in_body(curve: _Curve, faces: Sequence[Face], position: Point,
                   rotation: Sequence[float]) -> bool:
    """Whether a sagging cable enters the body (module docstring), its pieces' chords in
    the platform frame."""
    stack = [curve.pieces()]
    while stack:
        piece = stack.pop()
        q0, q1 = _to_platform(piece[2], position, rotation), \
            _to_platform(piece[3], position, rotation)
        e = piece[4]
        if not clips(faces, q0, q1, e):
            continue
        if e <= CURVE_TOLERANCE or clips(faces, q0, q1, -e):
            if clips(faces, q0, q1):
                return True
            continue
        stack += curve.halves(piece)
    return False
