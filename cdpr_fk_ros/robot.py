"""Robot description: geometry, platform mass and elastic cables, and its one loader.

The description lives in a ROS 2 parameters YAML file, so the same file serves
``--ros-args --params-file`` and the command-line tools::

    /**:
      ros__parameters:
        robot.cable_names: [cable_1, cable_2, cable_3, cable_4]
        robot.exit_points: [x1, y1, z1, x2, ...]        # a_i in the base frame, m
        robot.attachment_points: [x1, y1, z1, ...]      # b_i in the platform frame, m
        robot.platform_mass: 5.6                        # kg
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

Arrays are flat (ROS parameters cannot nest lists): row i is x, y, z of cable i.
Every entry point (:func:`load_robot_file` for tools, :func:`robot_from_parameters` for
nodes, which read the same keys as ROS parameters) goes through the same validation.
"""

import dataclasses
from dataclasses import dataclass
import json
import math
import re

import numpy as np
import yaml

#: Keys of the robot description: key -> (required, description with unit and default).
#: The one table: the loader, the nodes' parameter descriptions and the README use it.
ROBOT_KEYS = {
    'robot.cable_names': (True, 'cable (winch joint) names, as in JointState.name; m >= 3'),
    'robot.exit_points': (True, 'exit points a_i, base frame, m: x, y, z per cable '
                                '(3 m values)'),
    'robot.attachment_points': (True, 'attachment points b_i, platform frame, m (3 m values)'),
    'robot.platform_mass': (True, 'platform mass m_E, kg'),
    'robot.gravity': (False, 'gravity g, m/s^2 (default 9.81)'),
    'robot.characteristic_length': (False, 'r of Eq. 5, m; 0: sqrt(mean |b_i|^2)'),
    'robot.cable_young_modulus': (True, 'cable Young modulus E0, Pa'),
    'robot.cable_diameter': (True, 'cable diameter d0, m'),
    'robot.cable_model': (False, 'elastic (straight elastic cables, the default) or catenary '
                                 "(Irvine's elastic catenary: cables that sag)"),
    'robot.cable_mass_per_length': (False, 'cable mass per length, kg/m, > 0; required for '
                                           'catenary'),
    'robot.min_tension': (False, 'least plausible tension of a taut cable, N (default 0)'),
    'robot.max_tension': (False, 'largest plausible tension, N (default: 5 % strain, '
                                 'E0 A0 / 20)'),
    'robot.workspace_min': (False, 'lower corner of the workspace box that P must lie in, base '
                                   'frame, m: x, y, z (default: no bound)'),
    'robot.workspace_max': (False, 'upper corner of the workspace box, base frame, m: x, y, z '
                                   '(default: no bound)'),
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
    cable_young_modulus : float
        E0, Pa.
    cable_diameter : float
        d0, m; the cross-section is A0 = pi d0^2 / 4.
    min_tension, max_tension : float
        Plausible tensions of a taut cable, N: a solution outside them is refused. A slack
        cable carries 0 N whatever min_tension says.
    cable_model : {'elastic', 'catenary'}
        Straight elastic cables (Eq. 2), or Irvine's elastic catenary
        (:mod:`cdpr_fk_ros.catenary`).
    cable_mass_per_length : float
        kg/m; 0 for ``elastic``.
    workspace_min, workspace_max : tuple of float, length 3
        The box P must lie in, base frame, m (a solution outside is refused); infinite
        where there is no bound.
    """

    cable_names: tuple
    exit_points: np.ndarray
    attachment_points: np.ndarray
    platform_mass: float
    gravity: float
    characteristic_length: float
    cable_young_modulus: float
    cable_diameter: float
    min_tension: float = 0.0
    max_tension: float = math.inf
    cable_model: str = 'elastic'
    cable_mass_per_length: float = 0.0
    workspace_min: tuple = (-math.inf,) * 3
    workspace_max: tuple = (math.inf,) * 3

    @property
    def m(self):
        """Number of cables."""
        return len(self.cable_names)

    @property
    def axial_stiffness(self):
        """E0 A0, N: tension that would double a cable's length (Eq. 2)."""
        return self.cable_young_modulus * math.pi * self.cable_diameter ** 2 / 4.0

    def straight(self):
        """The same robot with massless straight elastic cables (itself if it has them)."""
        if self.cable_model == 'elastic':
            return self
        return dataclasses.replace(self, cable_model='elastic', cable_mass_per_length=0.0)

    @property
    def cable_weight(self):
        """w, the cables' weight per length, N/m (0 for elastic cables)."""
        return self.cable_mass_per_length * self.gravity

    @property
    def weight(self):
        """m_E g, N: the force unit of the homogenized loss (Eq. 10)."""
        return self.platform_mass * self.gravity

    def gravity_wrench(self):
        """Wrench of gravity alone at the platform origin, ndarray shape (6,), N and N m."""
        return np.array([0.0, 0.0, -self.weight, 0.0, 0.0, 0.0])


def robot_fingerprint(robot):
    """The robot and cable model a learned network was trained for, as a string.

    Names, geometry, mass, gravity, r, cable and model; the tension limits are left out
    (they refuse solutions, they do not change the map).
    """
    def numbers(values):
        return [float(f'{v:.12g}') for v in np.ravel(values)]
    return json.dumps({
        'cable_names': list(robot.cable_names),
        'exit_points': numbers(robot.exit_points),
        'attachment_points': numbers(robot.attachment_points),
        'platform_mass': numbers(robot.platform_mass), 'gravity': numbers(robot.gravity),
        'characteristic_length': numbers(robot.characteristic_length),
        'cable_young_modulus': numbers(robot.cable_young_modulus),
        'cable_diameter': numbers(robot.cable_diameter), 'cable_model': robot.cable_model,
        'cable_mass_per_length': numbers(robot.cable_mass_per_length)}, sort_keys=True)


def _positive(params, key, default=None):
    value = params.get(key, default)
    if value is None:
        raise RobotDescriptionError(f'{key} is required')
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotDescriptionError(f'{key} must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise RobotDescriptionError(f'{key} must be finite and > 0, got {value!r}')
    return value


def _points(params, key, m):
    value = params.get(key)
    if value is None:
        raise RobotDescriptionError(f'{key} is required')
    if not isinstance(value, (list, tuple)) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise RobotDescriptionError(f'{key} must be a flat list of numbers, got {value!r}')
    if len(value) != 3 * m:
        raise RobotDescriptionError(
            f'{key} must have 3 * m = {3 * m} entries (m = {m} cables), got {len(value)}')
    points = np.asarray(value, dtype=float).reshape(m, 3)
    if not np.all(np.isfinite(points)):
        raise RobotDescriptionError(f'{key} must be finite, got {value!r}')
    return points


def robot_from_parameters(params):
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
    unknown = sorted(key for key in params if isinstance(key, str)
                     and key.startswith('robot.') and key not in ROBOT_KEYS)
    if unknown:
        raise RobotDescriptionError(
            f'unknown key {unknown[0]} (known robot keys: {", ".join(ROBOT_KEYS)})')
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
    exit_points = _points(params, 'robot.exit_points', m)
    attachment_points = _points(params, 'robot.attachment_points', m)
    mass = _positive(params, 'robot.platform_mass')
    gravity = _positive(params, 'robot.gravity', DEFAULT_GRAVITY)
    r = params.get('robot.characteristic_length', 0.0)
    if r is None or (isinstance(r, (int, float)) and not isinstance(r, bool) and r == 0):
        r = math.sqrt(float(np.mean(np.sum(attachment_points ** 2, axis=1))))
        if r <= 0.0:
            raise RobotDescriptionError(
                'robot.characteristic_length is 0 and all attachment points are at the '
                'platform origin: set it explicitly (m, > 0)')
    else:
        r = _positive(params, 'robot.characteristic_length')
    robot = Robot(
        cable_names=tuple(names),
        exit_points=exit_points,
        attachment_points=attachment_points,
        platform_mass=mass,
        gravity=gravity,
        characteristic_length=r,
        cable_young_modulus=_positive(params, 'robot.cable_young_modulus'),
        cable_diameter=_positive(params, 'robot.cable_diameter'),
    )
    # The solvers divide by these: they must be usable floating-point numbers.
    derived = {
        'robot.cable_young_modulus and robot.cable_diameter give E0 A0 = ':
            lambda: robot.axial_stiffness,
        'robot.platform_mass and robot.gravity give m_E g = ': lambda: robot.weight,
        'robot.characteristic_length gives 1 / r = ': lambda: 1.0 / robot.characteristic_length,
    }
    for what, value in derived.items():
        try:
            number = value()
        except (OverflowError, ZeroDivisionError):
            number = math.inf
        if not (math.isfinite(number) and 1e-100 < number < 1e100):
            raise RobotDescriptionError(f'{what}{number!r}, out of range (1e-100, 1e100)')
    min_tension = params.get('robot.min_tension', 0.0)
    if isinstance(min_tension, bool) or not isinstance(min_tension, (int, float)) or not (
            math.isfinite(min_tension) and min_tension >= 0.0):
        raise RobotDescriptionError(
            f'robot.min_tension must be a finite number >= 0 N, got {min_tension!r}')
    default_max = MAX_STRAIN * robot.axial_stiffness
    max_tension = _positive(params, 'robot.max_tension', default_max)
    if max_tension <= min_tension:
        raise RobotDescriptionError(
            f'robot.max_tension must be > robot.min_tension = {float(min_tension)!r} N, got '
            f'{max_tension!r}')
    model = params.get('robot.cable_model', 'elastic')
    if model not in CABLE_MODELS:
        raise RobotDescriptionError(
            f'robot.cable_model must be one of {", ".join(CABLE_MODELS)}, got {model!r}')
    mass = 0.0
    if model == 'catenary':
        mass = _positive(params, 'robot.cable_mass_per_length')
        if not 1e-100 < mass * gravity < 1e100:
            raise RobotDescriptionError(f'robot.cable_mass_per_length gives w = '
                                        f'{mass * gravity!r} N/m, out of range (1e-100, 1e100)')
    elif 'robot.cable_mass_per_length' in params:
        raise RobotDescriptionError('robot.cable_mass_per_length is only for robot.cable_model '
                                    "catenary; the elastic model's cables are massless")
    low, high = _corner(params, 'robot.workspace_min', -math.inf), \
        _corner(params, 'robot.workspace_max', math.inf)
    for axis, lo, hi in zip('xyz', low, high):
        if not lo < hi:
            raise RobotDescriptionError(
                f'robot.workspace_max {axis} must be > robot.workspace_min {axis} = {lo!r} m, '
                f'got {hi!r}')
    robot = dataclasses.replace(robot, min_tension=float(min_tension), max_tension=max_tension,
                                cable_model=model, cable_mass_per_length=mass,
                                workspace_min=low, workspace_max=high)
    return robot


def _corner(params, key, default):
    """A corner of the workspace box: 3 numbers, not NaN (an infinite one: no bound)."""
    value = params.get(key)
    if value is None:
        return (default,) * 3
    if not isinstance(value, (list, tuple)) or len(value) != 3 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v)
            for v in value):
        raise RobotDescriptionError(f'{key} must be 3 numbers x, y, z (m), got {value!r}')
    return tuple(float(v) for v in value)


#: The measurement noise model: key -> (default, description). One standard deviation.
NOISE_KEYS = {
    'noise.length_stddev': (1e-5, 'encoder noise on each actuated length, m; one value, or '
                                  'one per cable (default 10 um)'),
    'noise.force_stddev': (0.1, 'wrench sensor noise on each force component, N '
                                '(default 0.1); unused with wrench_source gravity'),
    'noise.torque_stddev': (0.01, 'wrench sensor noise on each torque component, N m '
                                  '(default 0.01); unused with wrench_source gravity'),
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
    """

    length_stddev: np.ndarray
    force_stddev: float
    torque_stddev: float

    def covariance(self, wrench_known=False):
        """Covariance of x, ndarray shape (m + 6, m + 6), diagonal.

        With ``wrench_known`` (gravity alone, no sensor) the wrench has no noise: the
        platform's weight is taken as exact.
        """
        wrench = np.zeros(6) if wrench_known else np.repeat(
            [self.force_stddev, self.torque_stddev], 3)
        return np.diag(np.concatenate([self.length_stddev, wrench]) ** 2)


def noise_from_parameters(params, robot):
    """The :class:`NoiseModel` of flat parameters (:data:`NOISE_KEYS`, defaults elsewhere).

    Raises
    ------
    RobotDescriptionError
        Naming the key and value.
    """
    values = {}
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
                      values['noise.torque_stddev'])


def _flatten(tree, prefix=''):
    flat = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(_flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def read_parameters_file(path, node_name=None):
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
    flat = {}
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


def load_robot_file(path, node_name=None):
    """Load and validate the robot description of a ROS 2 parameters YAML file.

    Returns
    -------
    robot : Robot
    parameters : dict
        All flat parameters of the file (solver settings live there too).
    """
    params = read_parameters_file(path, node_name)
    return robot_from_parameters(params), params
