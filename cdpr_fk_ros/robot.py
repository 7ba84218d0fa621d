"""Robot description: geometry, platform mass and elastic cables, and its one loader.

The description lives in a ROS 2 parameters YAML file, so the same file serves
``--ros-args --params-file`` and the command-line tools::

    /**:
      ros__parameters:
        robot.cable_names: [cable_1, cable_2, cable_3, cable_4]
        robot.exit_points: [x1, y1, z1, x2, ...]        # a_i in the base frame, m
        robot.attachment_points: [x1, y1, z1, ...]      # b_i in the platform frame, m
        robot.platform_mass: 5.6                        # kg
        robot.center_of_mass: [0.0, 0.0, -0.12]         # c, platform frame, m; default P
        robot.gravity: 9.81                             # m/s^2
        robot.characteristic_length: 0.396              # m; 0 or absent: sqrt(mean |b_i|^2)
        robot.cable_young_modulus: 70.0e9               # Pa
        robot.cable_diameter: 0.005                     # m
        robot.cable_model: elastic                      # or catenary (sagging cables)
        robot.cable_mass_per_length: 0.1                # kg/m; catenary only
        robot.min_tension: 1.0                          # N; default 0
        robot.max_tension: 86.0                         # N; default 5 % strain, E0 A0 / 20
        robot.workspace_min: [-2.0, -2.0, 0.0]          # m, base frame; absent: no bound
        robot.workspace_max: [2.0, 2.0, 2.7]            # m, base frame; absent: no bound
        robot.length_offsets: [0.0, 0.0, 0.0, 0.0]      # m; actuated = reading + offset

Arrays are flat (ROS parameters cannot nest lists): row i is x, y, z of cable i.
Every entry point (:func:`load_robot_file` for tools, :func:`robot_from_parameters` for
nodes, which read the same keys as ROS parameters) goes through the same validation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import functools
import json
import math
import re
from typing import Any

import numpy as np
import yaml

from .typing_ import ArrayLike, CableValue, FloatArray, Parameters, StrPath

#: Keys of the robot description: key -> (required, description with unit and default).
#: The one table: the loader, the nodes' parameter descriptions and the README use it.
ROBOT_KEYS = {
    'robot.cable_names': (True, 'cable (winch joint) names, as in JointState.name; m >= 3'),
    'robot.exit_points': (True, 'exit points a_i, base frame, m: x, y, z per cable '
                                '(3 m values)'),
    'robot.attachment_points': (True, 'attachment points b_i, platform frame, m (3 m values)'),
    'robot.platform_mass': (True, 'platform mass m_E, kg'),
    'robot.center_of_mass': (False, "the platform's centre of mass c, platform frame, m: x, y, "
                                    'z (default [0, 0, 0], P); its weight m_E g acts there'),
    'robot.gravity': (False, 'gravity g, m/s^2 (default 9.81)'),
    'robot.characteristic_length': (False, 'r of Eq. 5, m; 0: sqrt(mean |b_i|^2)'),
    'robot.cable_young_modulus': (True, 'cable Young modulus E0, Pa: one value, or one per '
                                        'cable'),
    'robot.cable_diameter': (True, 'cable diameter d0, m: one value, or one per cable'),
    'robot.pulley_radius': (False, 'swivel pulley radius r_i, m: one value or one per cable; '
                                   '0 (the default) keeps a fixed exit point'),
    'robot.pulley_axes': (False, 'swivel axes a_i, base frame, unit: x, y, z per cable (3 m '
                                 'values; default 0, 0, 1 each), the direction in which the '
                                 'cable travels along the axis as it arrives from its winch; '
                                 '0, 0, 1 or 0, 0, -1 for a catenary cable over a pulley'),
    'robot.cable_model': (False, 'elastic (straight elastic cables, the default) or catenary '
                                 "(Irvine's elastic catenary: cables that sag)"),
    'robot.cable_mass_per_length': (False, 'cable mass per length, kg/m, > 0; required for '
                                           'catenary; one value, or one per cable'),
    'robot.min_tension': (False, 'least plausible tension of a taut cable, N (default 0); '
                                 'one value, or one per cable'),
    'robot.max_tension': (False, 'largest plausible tension, N (default: 5 % strain, '
                                 'E0 A0 / 20); one value, or one per cable'),
    'robot.workspace_min': (False, 'lower corner of the workspace box that P must lie in, base '
                                   'frame, m: x, y, z (default: no bound)'),
    'robot.workspace_max': (False, 'upper corner of the workspace box, base frame, m: x, y, z '
                                   '(default: no bound)'),
    'robot.length_offsets': (False, 'encoder offsets o_i, m, one per cable (default 0 each): '
                                    'the actuated length is the encoder reading (the bench\'s '
                                    'l_i, the JointState position) plus o_i'),
}
DEFAULT_GRAVITY = 9.81
CABLE_MODELS = ('elastic', 'catenary')
#: Largest elastic strain t / (E0 A0) of a default ``robot.max_tension``. Steel and fibre
#: ropes break at a few percent; solutions that need more stretch solve the equations, not
#: the robot.
MAX_STRAIN = 0.05


class _ParametersLoader(yaml.SafeLoader):
    """YAML loader that reads numbers as ROS does (``70e9``, ``1.0e9`` are floats)."""


_ParametersLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?'
               r'|\.[0-9_]+(?:[eE][-+]?[0-9]+)?'
               r'|[0-9][0-9_]*[eE][-+]?[0-9]+'
               r'|\.(?:inf|Inf|INF)|[-+]\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$'),
    list('-+0123456789.'))


class RobotDescriptionError(ValueError):
    """A robot description that cannot be used; the message names the key and the value."""


@dataclass(frozen=True)
class Robot:
    """An under-constrained suspended CDPR with massless elastic cables.

    Attributes
    ----------
    cable_names : tuple of str, length m
        Cable (winch joint) names; every per-cable array follows this order.
    exit_points : ndarray, shape (m, 3)
        Cable exit points a_i, base frame, m.
    attachment_points : ndarray, shape (m, 3)
        Cable attachment points b_i, platform frame, m.
    platform_mass : float
        m_E, kg.
    gravity : float
        g, m/s^2.
    characteristic_length : float
        r of Eq. (5), m: divides moments in the wrench matrix and lengths in the loss.
    cable_young_modulus : float or ndarray, shape (m,)
        E0, Pa: one value for every cable, or one per cable (robots mix cables). So are
        ``cable_diameter``, ``cable_mass_per_length``, ``min_tension`` and
        ``max_tension``, and the values derived from them (:meth:`per_cable` gives m
        floats of any of them).
    cable_diameter : float or ndarray, shape (m,)
        d0, m; the cross-section is A0 = pi d0^2 / 4.
    center_of_mass : ndarray, shape (3,)
        c, the platform's centre of mass in the platform frame, m ([0, 0, 0]: at P). The
        weight m_E g acts there: its moment about P, (R c) x (0, 0, -m_E g), turns with the
        platform (:func:`cdpr_fk_ros.kinematics.weight_moment`).
    pulley_radius : float or ndarray, shape (m,)
        r_i of each cable's swivel pulley, m; 0: a fixed exit point (the default).
        ``exit_points`` are then the points D_i where the cables meet their pulleys.
    pulley_axes : ndarray, shape (m, 3)
        a_i, unit swivel axes, base frame (default [0, 0, 1]). A catenary cable over a
        pulley needs a vertical one, [0, 0, 1] or [0, 0, -1]
        (:mod:`cdpr_fk_ros.catenary_pulley`).
    min_tension, max_tension : float or ndarray, shape (m,)
        Plausible tensions of a taut cable, N: a solution outside them is refused. A slack
        cable carries 0 N whatever min_tension says.
    cable_model : {'elastic', 'catenary'}
        Straight elastic cables (Eq. 2), or Irvine's elastic catenary
        (:mod:`cdpr_fk_ros.catenary`).
    cable_mass_per_length : float or ndarray, shape (m,)
        kg/m; 0 for ``elastic``.
    workspace_min, workspace_max : tuple of float, length 3
        The box P must lie in, base frame, m (a solution outside is refused); infinite
        where there is no bound.
    length_offsets : ndarray, shape (m,)
        o_i, m: the actuated length l_a,i is the encoder reading plus o_i (default zeros:
        readings are actuated lengths; :func:`cdpr_fk_ros.kinematics.actuated_from_readings`).
    """

    cable_names: tuple[str, ...]
    exit_points: FloatArray
    attachment_points: FloatArray
    platform_mass: float
    gravity: float
    characteristic_length: float
    cable_young_modulus: CableValue
    cable_diameter: CableValue
    min_tension: CableValue = 0.0
    max_tension: CableValue = math.inf
    cable_model: str = 'elastic'
    cable_mass_per_length: CableValue = 0.0
    center_of_mass: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(3))
    pulley_radius: CableValue = 0.0
    # None (the constructor's default) is replaced by __post_init__: an array afterwards.
    pulley_axes: FloatArray = None  # type: ignore[assignment]
    workspace_min: tuple[float, ...] = (-math.inf,) * 3
    workspace_max: tuple[float, ...] = (math.inf,) * 3
    length_offsets: FloatArray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.pulley_axes is None:
            object.__setattr__(self, 'pulley_axes', np.tile([0.0, 0.0, 1.0], (self.m, 1)))
        if self.length_offsets is None:
            object.__setattr__(self, 'length_offsets', np.zeros(self.m))

    @functools.cached_property
    def has_pulleys(self) -> bool:
        """True when a cable leaves over a swivel pulley (:mod:`cdpr_fk_ros.pulley`)."""
        return bool(np.any(np.asarray(self.pulley_radius) > 0.0))

    @functools.cached_property
    def m(self) -> int:
        """Number of cables (kept once computed: read several times per message)."""
        return len(self.cable_names)

    def per_cable(self, value: ArrayLike) -> list[float]:
        """A cable property (one value or one per cable) as a list of m floats."""
        return np.broadcast_to(np.asarray(value, dtype=float), (self.m,)).tolist()

    @property
    def axial_stiffness(self) -> CableValue:
        """E0 A0, N: tension that would double a cable's length (Eq. 2); a float, or one
        per cable."""
        return self.cable_young_modulus * math.pi * self.cable_diameter ** 2 / 4.0

    def straight(self) -> Robot:
        """The same robot with massless straight elastic cables (itself if it has them)."""
        if self.cable_model == 'elastic':
            return self
        return dataclasses.replace(self, cable_model='elastic', cable_mass_per_length=0.0)

    @property
    def cable_weight(self) -> CableValue:
        """w, the cables' weight per length, N/m (0 for elastic cables); a float, or one
        per cable."""
        return self.cable_mass_per_length * self.gravity

    @functools.cached_property
    def offset_mass(self) -> bool:
        """True when the centre of mass is away from P (the weight has a moment about P)."""
        return bool(np.any(self.center_of_mass != 0.0))

    @property
    def weight(self) -> float:
        """m_E g, N: the force unit of the homogenized loss (Eq. 10)."""
        return self.platform_mass * self.gravity

    def gravity_wrench(self) -> FloatArray:
        """Gravity's wrench input: the weight's force at P, ndarray shape (6,), N and N m.

        Its moment about P from a centre of mass away from P turns with the platform: the
        model adds it at the pose (:func:`cdpr_fk_ros.kinematics.weight_moment`).
        """
        return np.array([0.0, 0.0, -self.weight, 0.0, 0.0, 0.0])


def robot_fingerprint(robot: Robot) -> str:
    """The robot and cable model a learned network was trained for, as a string.

    Names, geometry, mass, gravity, r, cable and model; the tension limits are left out
    (they refuse solutions, they do not change the map). The centre of mass enters only
    when it is away from P, so that files without one keep their weights files.
    """
    def numbers(values: ArrayLike) -> list[float]:
        return [float(f'{v:.12g}') for v in np.ravel(values)]
    extra = {'center_of_mass': numbers(robot.center_of_mass)} if robot.offset_mass else {}
    if robot.has_pulleys:
        extra.update(pulley_radius=numbers(robot.pulley_radius),
                     pulley_axes=numbers(robot.pulley_axes))
    return json.dumps({
        **extra,
        'cable_names': list(robot.cable_names),
        'exit_points': numbers(robot.exit_points),
        'attachment_points': numbers(robot.attachment_points),
        'platform_mass': numbers(robot.platform_mass), 'gravity': numbers(robot.gravity),
        'characteristic_length': numbers(robot.characteristic_length),
        'cable_young_modulus': numbers(robot.cable_young_modulus),
        'cable_diameter': numbers(robot.cable_diameter), 'cable_model': robot.cable_model,
        'cable_mass_per_length': numbers(robot.cable_mass_per_length)}, sort_keys=True)


def _positive(params: Parameters, key: str, default: float | None = None) -> float:
    value = params.get(key, default)
    if value is None:
        raise RobotDescriptionError(f'{key} is required')
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotDescriptionError(f'{key} must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise RobotDescriptionError(f'{key} must be finite and > 0, got {value!r}')
    return value


def _cable_values(params: Parameters, key: str, m: int, default: Any = None,
                  low: float = 0.0, strict: bool = True) -> CableValue:
    """A cable property: one number for every cable (a float) or m numbers (ndarray (m,)),
    each finite and > low (>= low unless ``strict``).

    Raises
    ------
    RobotDescriptionError
        Naming the key and the value.
    """
    value = params.get(key, default)
    if value is None:
        raise RobotDescriptionError(f'{key} is required')
    values = value if isinstance(value, (list, tuple)) else [value]
    bound = f'> {low:g}' if strict else f'>= {low:g}'
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in values):
        raise RobotDescriptionError(f'{key} must be a number or {m} numbers, got {value!r}')
    if len(values) not in (1, m):
        raise RobotDescriptionError(
            f'{key} must have 1 or m = {m} values, got {len(values)}: {value!r}')
    if not all(math.isfinite(v) and (v > low if strict else v >= low) for v in values):
        raise RobotDescriptionError(f'{key} must be finite and {bound}, got {value!r}')
    if isinstance(value, (list, tuple)) and len(values) == m and m > 1:
        return np.array(values, dtype=float)
    return float(values[0])


def _axes(params: Parameters, key: str, m: int) -> FloatArray:
    """Unit vectors, one per cable (3 m values); default [0, 0, 1] each."""
    axes = _points(params, key, m, [0.0, 0.0, 1.0] * m)
    norms = np.linalg.norm(axes, axis=1)
    if not np.all(np.abs(norms - 1.0) < 1e-6):
        i = int(np.argmax(np.abs(norms - 1.0)))
        raise RobotDescriptionError(
            f'{key} must be unit vectors: cable {i + 1} has norm {norms[i]:.6g}')
    return axes / norms[:, None]


def _offsets(params: Parameters, key: str, m: int) -> FloatArray:
    """m finite numbers, one per cable (default zeros), ndarray (m,)."""
    value = params.get(key)
    if value is None:
        return np.zeros(m)
    if not isinstance(value, (list, tuple)) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise RobotDescriptionError(f'{key} must be a list of m = {m} numbers, got {value!r}')
    if len(value) != m:
        raise RobotDescriptionError(f'{key} must have m = {m} values, got {len(value)}')
    offsets = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(offsets)):
        raise RobotDescriptionError(f'{key} must be finite, got {value!r}')
    return offsets


def _points(params: Parameters, key: str, m: int, default: list[float] | None = None
            ) -> FloatArray:
    value = params.get(key, default)
    if value is None:
        raise RobotDescriptionError(f'{key} is required')
    if not isinstance(value, (list, tuple)) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise RobotDescriptionError(f'{key} must be a flat list of numbers, got {value!r}')
    if len(value) != 3 * m:
        expected = f'3 * m = {3 * m} entries (m = {m} cables)' if m > 1 else '3 entries'
        raise RobotDescriptionError(f'{key} must have {expected}, got {len(value)}')
    points = np.asarray(value, dtype=float).reshape(m, 3)
    if not np.all(np.isfinite(points)):
        raise RobotDescriptionError(f'{key} must be finite, got {value!r}')
    return points


def platform_mass_value(params: Parameters) -> float:
    """robot.platform_mass of flat parameters, validated, kg."""
    return _positive(params, 'robot.platform_mass')


def center_of_mass_value(params: Parameters) -> FloatArray:
    """robot.center_of_mass of flat parameters, validated, ndarray (3,), m (default P)."""
    return _points(params, 'robot.center_of_mass', 1, [0.0, 0.0, 0.0])[0]


def robot_from_parameters(params: Parameters) -> Robot:
    """Build and validate a :class:`Robot` from flat ``robot.*`` parameters.

    Parameters
    ----------
    params : mapping
        Keys of :data:`ROBOT_KEYS`; other ``robot.*`` keys are refused (a typo must not
        silently fall back to a default), keys outside ``robot.`` are ignored.

    Returns
    -------
    Robot

    Raises
    ------
    RobotDescriptionError
        Naming the offending key and value.
    """
    # The sensors' robot.* keys (robot.imu_orientation, ...) belong to sensors.py, which
    # imports this module.
    from .sensors import SENSOR_KEYS
    unknown = sorted(key for key in params if isinstance(key, str)
                     and key.startswith('robot.') and key not in ROBOT_KEYS
                     and key not in SENSOR_KEYS)
    if unknown:
        raise RobotDescriptionError(
            f'unknown key {unknown[0]} (known robot keys: {", ".join(ROBOT_KEYS)})')
    names = _cable_names(params)
    m = len(names)
    exit_points = _points(params, 'robot.exit_points', m)
    attachment_points = _points(params, 'robot.attachment_points', m)
    center_of_mass = center_of_mass_value(params)
    mass = platform_mass_value(params)
    gravity = _positive(params, 'robot.gravity', DEFAULT_GRAVITY)
    robot = Robot(
        cable_names=tuple(names),
        exit_points=exit_points,
        attachment_points=attachment_points,
        center_of_mass=center_of_mass,
        platform_mass=mass,
        gravity=gravity,
        characteristic_length=_characteristic_length(params, attachment_points),
        cable_young_modulus=_cable_values(params, 'robot.cable_young_modulus', m),
        cable_diameter=_cable_values(params, 'robot.cable_diameter', m),
        pulley_radius=_cable_values(params, 'robot.pulley_radius', m, 0.0, strict=False),
        pulley_axes=_axes(params, 'robot.pulley_axes', m),
        length_offsets=_offsets(params, 'robot.length_offsets', m),
    )
    _check_derived(robot)
    min_tension, max_tension = _tension_limits(params, robot)
    model, mass_per_length = _cable_model(params, robot)
    low, high = _workspace(params)
    robot = dataclasses.replace(robot, min_tension=min_tension, max_tension=max_tension,
                                cable_model=model, cable_mass_per_length=mass_per_length,
                                workspace_min=low, workspace_max=high)
    return robot


def _cable_names(params: Parameters) -> list[str]:
    """robot.cable_names: m >= 3 distinct non-empty strings."""
    names = params.get('robot.cable_names')
    if names is None:
        raise RobotDescriptionError('robot.cable_names is required')
    if not isinstance(names, (list, tuple)) or not all(
            isinstance(n, str) and n for n in names):
        raise RobotDescriptionError(
            f'robot.cable_names must be a list of non-empty strings, got {names!r}')
    m = len(names)
    if m < 3:
        raise RobotDescriptionError(f'robot.cable_names must name m >= 3 cables, got {m}')
    if len(set(names)) != m:
        raise RobotDescriptionError(f'robot.cable_names has duplicates: {names!r}')
    return list(names)


def _characteristic_length(params: Parameters, attachment_points: FloatArray) -> float:
    """robot.characteristic_length, m; 0 or absent: the RMS distance of the attachment
    points from P."""
    r = params.get('robot.characteristic_length', 0.0)
    if r is None or (isinstance(r, (int, float)) and not isinstance(r, bool) and r == 0):
        r = math.sqrt(float(np.mean(np.sum(attachment_points ** 2, axis=1))))
        if r <= 0.0:
            raise RobotDescriptionError(
                'robot.characteristic_length is 0 and all attachment points are at the '
                'platform origin: set it explicitly (m, > 0)')
        return r
    return _positive(params, 'robot.characteristic_length')


def _check_derived(robot: Robot) -> None:
    """Refuse a robot whose E0 A0, m_E g or 1 / r is not a usable floating-point number:
    the solvers divide by them."""
    derived = {
        'robot.cable_young_modulus and robot.cable_diameter give E0 A0 = ':
            lambda: robot.axial_stiffness,
        'robot.platform_mass and robot.gravity give m_E g = ': lambda: robot.weight,
        'robot.characteristic_length gives 1 / r = ': lambda: 1.0 / robot.characteristic_length,
    }
    for what, value in derived.items():
        try:
            with np.errstate(over='ignore', divide='ignore', invalid='ignore'):
                numbers = np.ravel(value()).tolist()
        except (OverflowError, ZeroDivisionError):
            numbers = [math.inf]
        for number in numbers:
            if not (math.isfinite(number) and 1e-100 < number < 1e100):
                raise RobotDescriptionError(f'{what}{number!r}, out of range (1e-100, 1e100)')


def _tension_limits(params: Parameters, robot: Robot) -> tuple[CableValue, CableValue]:
    """robot.min_tension (default 0) and robot.max_tension (default MAX_STRAIN E0 A0), N,
    the maximum above the minimum."""
    m = robot.m
    min_tension = _cable_values(params, 'robot.min_tension', m, 0.0, strict=False)
    default_max: object = MAX_STRAIN * robot.axial_stiffness
    if isinstance(default_max, np.ndarray):
        default_max = default_max.tolist()
    max_tension = _cable_values(params, 'robot.max_tension', m, default_max)
    if np.any(np.asarray(max_tension) <= np.asarray(min_tension)):
        raise RobotDescriptionError(
            f'robot.max_tension must be > robot.min_tension = {_listed(min_tension)} N, got '
            f'{_listed(max_tension)}')
    return min_tension, max_tension


def _cable_model(params: Parameters, robot: Robot) -> tuple[str, CableValue]:
    """robot.cable_model and its robot.cable_mass_per_length (kg/m; 0 for the elastic
    model), a catenary over a pulley on a vertical swivel axis only."""
    model = params.get('robot.cable_model', 'elastic')
    if model not in CABLE_MODELS:
        raise RobotDescriptionError(
            f'robot.cable_model must be one of {", ".join(CABLE_MODELS)}, got {model!r}')
    mass_per_length: CableValue = 0.0
    gravity = robot.gravity
    if model == 'catenary':
        mass_per_length = _cable_values(params, 'robot.cable_mass_per_length', robot.m)
        if not np.all((1e-100 < np.multiply(mass_per_length, gravity))
                      & (np.multiply(mass_per_length, gravity) < 1e100)):
            raise RobotDescriptionError(
                'robot.cable_mass_per_length gives w = '
                f'{_listed(np.multiply(mass_per_length, gravity))} '
                'N/m, out of range (1e-100, 1e100)')
        # A catenary lies in the vertical plane through its ends: over a swivel pulley it
        # is modelled for vertical axes only (:mod:`cdpr_fk_ros.catenary_pulley`).
        for i, (radius, axis) in enumerate(zip(robot.per_cable(robot.pulley_radius),
                                               robot.pulley_axes.tolist())):
            if radius > 0.0 and abs(abs(axis[2]) - 1.0) > 1e-12:
                raise RobotDescriptionError(
                    f'robot.pulley_axes must be [0, 0, 1] or [0, 0, -1] for a catenary cable '
                    f'over a pulley (robot.cable_model catenary, robot.pulley_radius > 0): '
                    f'cable {i + 1} has {_listed(np.asarray(axis))}; a catenary over a '
                    'tilted swivel axis is not modelled')
    elif 'robot.cable_mass_per_length' in params:
        raise RobotDescriptionError('robot.cable_mass_per_length is only for robot.cable_model '
                                    "catenary; the elastic model's cables are massless")
    return model, mass_per_length


def _workspace(params: Parameters) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """robot.workspace_min and robot.workspace_max, m: the box's corners, min < max."""
    low, high = _corner(params, 'robot.workspace_min', -math.inf), \
        _corner(params, 'robot.workspace_max', math.inf)
    for axis, lo, hi in zip('xyz', low, high):
        if not lo < hi:
            raise RobotDescriptionError(
                f'robot.workspace_max {axis} must be > robot.workspace_min {axis} = {lo!r} m, '
                f'got {hi!r}')
    return low, high


def _corner(params: Parameters, key: str, default: float) -> tuple[float, ...]:
    """A corner of the workspace box: 3 numbers, not NaN (an infinite one: no bound)."""
    value = params.get(key)
    if value is None:
        return (default,) * 3
    if not isinstance(value, (list, tuple)) or len(value) != 3 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v)
            for v in value):
        raise RobotDescriptionError(f'{key} must be 3 numbers x, y, z (m), got {value!r}')
    return tuple(float(v) for v in value)


def _listed(value: ArrayLike) -> str:
    """A cable property for a message: one number, or the list of them."""
    return repr(np.asarray(value).tolist())


#: The measurement noise model: key -> (default, description). One standard deviation.
NOISE_KEYS = {
    'noise.length_stddev': (1e-5, 'encoder noise on each actuated length, m; one value, or '
                                  'one per cable (default 10 um)'),
    'noise.force_stddev': (0.1, 'wrench sensor noise on each force component, N '
                                '(default 0.1); unused with wrench_source gravity'),
    'noise.torque_stddev': (0.01, 'wrench sensor noise on each torque component, N m '
                                  '(default 0.01); unused with wrench_source gravity'),
    'noise.reference_position_stddev': (1e-4, 'reference-pose (tracker) noise on each '
                                              'position component, m (default 0.1 mm); '
                                              'calibration logs only'),
    'noise.reference_orientation_stddev': (1e-3, 'reference-pose noise on each Euler angle, '
                                                 'rad (default 0.001); calibration logs only'),
}


@dataclass(frozen=True)
class NoiseModel:
    """Independent Gaussian noise on the measurement x = [lengths; f; tau].

    Attributes
    ----------
    length_stddev : ndarray, shape (m,)
        m.
    force_stddev, torque_stddev : float
        N and N m, per component.
    reference_position_stddev, reference_orientation_stddev : float
        m and rad, per component, of a reference pose (a tracker's; calibration logs).
    """

    length_stddev: FloatArray
    force_stddev: float
    torque_stddev: float
    reference_position_stddev: float = NOISE_KEYS['noise.reference_position_stddev'][0]
    reference_orientation_stddev: float = NOISE_KEYS['noise.reference_orientation_stddev'][0]

    def covariance(self, wrench_known: bool = False) -> FloatArray:
        """Covariance of x, ndarray shape (m + 6, m + 6), diagonal.

        With ``wrench_known`` (gravity alone, no sensor) the wrench has no noise: the
        platform's weight is taken as exact.
        """
        wrench = np.zeros(6) if wrench_known else np.repeat(
            [self.force_stddev, self.torque_stddev], 3)
        return np.diag(np.concatenate([self.length_stddev, wrench]) ** 2)


def noise_from_parameters(params: Parameters, robot: Robot) -> NoiseModel:
    """The :class:`NoiseModel` of flat parameters (:data:`NOISE_KEYS`, defaults elsewhere).

    Raises
    ------
    RobotDescriptionError
        Naming the key and value.
    """
    values: dict[str, Any] = {}
    for key, (default, _) in NOISE_KEYS.items():
        value = params.get(key, default)
        array = value if isinstance(value, (list, tuple)) else [value]
        if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in array) or \
                not all(math.isfinite(v) and v >= 0 for v in array):
            raise RobotDescriptionError(f'{key} must be finite numbers >= 0, got {value!r}')
        if key != 'noise.length_stddev' and len(array) != 1:
            raise RobotDescriptionError(f'{key} must be one number, got {value!r}')
        if len(array) not in (1, robot.m):
            raise RobotDescriptionError(
                f'{key} must have 1 or m = {robot.m} values, got {len(array)}')
        values[key] = np.broadcast_to(np.asarray(array, dtype=float), (robot.m,)).copy() \
            if key == 'noise.length_stddev' else float(array[0])
    return NoiseModel(values['noise.length_stddev'], values['noise.force_stddev'],
                      values['noise.torque_stddev'], values['noise.reference_position_stddev'],
                      values['noise.reference_orientation_stddev'])


def _flatten(tree: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(_flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def read_parameters_file(path: StrPath, node_name: str | None = None) -> dict[str, Any]:
    """Read the flat ROS parameters of a ROS 2 parameters YAML file.

    Parameters of the wildcard section ``/**`` are read first, then those of the section
    named ``node_name`` (with or without leading slash), which override them, as ROS does.
    Nested mappings are flattened with dots, as ROS does.

    Parameters
    ----------
    path : str or path-like
    node_name : str, optional

    Returns
    -------
    dict
        Flat parameter name -> value.

    Raises
    ------
    RobotDescriptionError
        If the file cannot be read or has no ``ros__parameters`` section.
    """
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.load(stream, Loader=_ParametersLoader)
    except (OSError, yaml.YAMLError) as error:
        raise RobotDescriptionError(f'cannot read parameters file {path}: {error}') from None
    if not isinstance(document, dict):
        raise RobotDescriptionError(f'parameters file {path} is not a YAML mapping')
    sections = ['/**']
    if node_name:
        sections += [node_name.lstrip('/'), '/' + node_name.lstrip('/')]
    flat: dict[str, Any] = {}
    found = False
    for section in sections:
        body = document.get(section)
        if isinstance(body, dict) and isinstance(body.get('ros__parameters'), dict):
            flat.update(_flatten(body['ros__parameters']))
            found = True
    if not found:
        wanted = ' or '.join(repr(s) for s in sections)
        raise RobotDescriptionError(
            f'parameters file {path} has no {wanted} section with ros__parameters')
    return flat


def load_robot_file(path: StrPath, node_name: str | None = None
                    ) -> tuple[Robot, dict[str, Any]]:
    """Load and validate the robot description of a ROS 2 parameters YAML file.

    Returns
    -------
    robot : Robot
    parameters : dict
        All flat parameters of the file (solver settings live there too).
    """
    params = read_parameters_file(path, node_name)
    return robot_from_parameters(params), params
