"""The package's ROS contract, in one place: topics, QoS, parameters, message layouts.

Every node and test takes its names, QoS profiles, parameter declarations and message
layouts from here; nothing imports a node module for its constants.

Topics (relative names; remap them as usual)
--------------------------------------------
Inputs of an estimator (best effort, keep-last ``input_depth``):

- ``joint_states`` (sensor_msgs/JointState): actuated cable lengths by name, m;
- ``wrench`` (geometry_msgs/WrenchStamped): external wrench on the platform at P, base
  frame, N and N m;
- ``initial_pose`` (geometry_msgs/PoseWithCovarianceStamped, RViz's "2D Pose Estimate"
  type): a pose to start the next solve from;
- the optional sensors, each paired with the JointState by stamp (``<sensor>.pairing``,
  ``<sensor>.stamp_tolerance``) and left out of a solve when none is paired: ``imu``
  (sensor_msgs/Imu: orientation, angular velocity, specific force, IMU frame),
  ``cable_loads`` (sensor_msgs/JointState: ``effort`` = each named cable's measured
  tension, N, any subset of the cable names) and ``swivel_encoders`` (sensor_msgs/JointState:
  ``position`` = swivel angles, rad, named by ``robot.swivel_names``; the driver's
  ``joint_states`` may carry them too).

Outputs of an estimator (reliable, keep-last 10), ``<prefix>`` being ``''`` for fk_node and
``'lm/'`` for the LM baseline; every one carries the JointState's stamp:

- ``pose`` (geometry_msgs/PoseStamped), ``frame_id`` = ``base_frame``;
- ``pose_with_covariance`` (geometry_msgs/PoseWithCovarianceStamped): covariance row-major
  6 x 6 over (x, y, z, rotation about the fixed X, Y, Z axes of the base frame), m^2, m rad
  and rad^2;
- ``cable_tensions`` (sensor_msgs/JointState): ``name`` = cable names, ``effort`` = the
  tensions at the platform, N (0 for a slack cable);
- ``cable_exit_tensions`` (sensor_msgs/JointState): ``effort`` = tensions at the exit
  points, N (larger by a sagging cable's weight);
- ``cable_tension_stddev`` (sensor_msgs/JointState): ``effort`` = one standard deviation
  of each tension at the platform, N;
- ``tensions`` and ``exit_tensions`` (std_msgs/Float64MultiArray, no stamp: the first
  version's form, kept; label = the cable names);
- ``solve_info`` (std_msgs/Float64MultiArray, layout :data:`SOLVE_INFO_FIELDS`);
- ``swivel_angles`` (sensor_msgs/JointState, robots with swivel pulleys only): ``name`` =
  cable names, ``position`` = each pulley's swivel angle, rad (the last defined one while
  the attachment point is on the swivel axis);
- ``markers`` (visualization_msgs/MarkerArray, throttled) and ``/diagnostics``.

An output that nobody subscribes to is not built (the check costs under a microsecond).
Services: ``~/reset`` (std_srvs/Trigger): forget the warm start.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
import textwrap
from typing import Any, cast

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.srv import ListParameters
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..columns import length_columns, load_columns, measured_swivel_columns, WRENCH_COLUMNS
from ..estimator import Start, Status
from ..methods import METHODS, SETTINGS
from ..robot import NOISE_KEYS, Robot, ROBOT_KEYS, robot_from_parameters
from ..sensors import SENSOR_KEYS, Sensors, sensors_from_parameters
from ..trajectory import PAPER_SPIRAL
from .pairing import SENSOR_PAIRINGS
from .scheduler import WRENCH_SOURCES

# -- topics -------------------------------------------------------------------------------

JOINT_STATES = 'joint_states'
WRENCH = 'wrench'
INITIAL_POSE = 'initial_pose'
IMU = 'imu'
CABLE_LOADS = 'cable_loads'
SWIVEL_ENCODERS = 'swivel_encoders'
#: Each optional sensor: its parameter prefix (``<kind>.pairing``, ``<kind>.stamp_tolerance``)
#: and its topic.
SENSOR_TOPICS = {'imu': IMU, 'loads': CABLE_LOADS, 'swivels': SWIVEL_ENCODERS}
POSE = 'pose'
POSE_WITH_COVARIANCE = 'pose_with_covariance'
CABLE_TENSIONS = 'cable_tensions'
CABLE_EXIT_TENSIONS = 'cable_exit_tensions'
CABLE_TENSION_STDDEV = 'cable_tension_stddev'
TENSIONS = 'tensions'
EXIT_TENSIONS = 'exit_tensions'
SOLVE_INFO = 'solve_info'
MARKERS = 'markers'
SWIVEL_ANGLES = 'swivel_angles'
DIAGNOSTICS = '/diagnostics'
RESET = '~/reset'
#: The simulator's ground truth: ``<GROUND_TRUTH>pose`` and so on, laid out as the
#: estimator's outputs of the same name.
GROUND_TRUTH = 'ground_truth/'
PATH_COMPLETE = 'path_complete'
COMPARISON_ERRORS = 'comparison/errors'
#: Output prefix of each estimator the comparison knows.
PREFIXES = {'ufknn': '', 'lm': 'lm/'}

# -- QoS ----------------------------------------------------------------------------------


def input_qos(depth: int) -> QoSProfile:
    """Best effort keep-last ``depth``: matches reliable and best-effort publishers alike."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


#: Every estimator output, the comparison's and the ground truth's subscriptions.
OUTPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE)
#: The simulator's publishers: reliable, 2 s at its default rate.
SIMULATOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                           reliability=ReliabilityPolicy.RELIABLE)

#: The comparison's subscriptions: reliable and deep, a recorder must miss nothing of a path.
RECORDER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE)

# -- message layouts ----------------------------------------------------------------------

#: ``solve_info``, one value each, in this order (the label of its one dimension):
#: the JointState's stamp; wall time of the solve, s; solver iterations; loss L_hat;
#: 1 if a pose was published; the stability margin, N/m (NaN when not computed); the stable
#: equilibria found (a cold start's count; 1 for a warm start); 1 when that count is complete
#: (else it is a lower bound); the energy gap between the lowest two, J (NaN: fewer found);
#: how far the warm branch was above the lowest equilibrium at the last branch watch, J (0:
#: the lowest; NaN: none yet); 1 for a cold start; JointStates skipped as stale since the
#: previous solve; the consistency test of a solve with redundant measurements
#: (:mod:`cdpr_fk_ros.fusion`): the normalized residual chi^2, its degrees of freedom and
#: p-value (NaN, 0, NaN for a square problem: no chi^2), and the suspect measurements as a
#: bit mask over :func:`measurement_names` (:func:`suspect_code`; 0: no alarm); the outcome,
#: the index of ``result.status`` in :data:`STATUSES`; where the reported solve started,
#: the index of ``result.start`` in :data:`STARTS`. See ``SolveResult`` in
#: :mod:`cdpr_fk_ros.estimator`.
SOLVE_INFO_FIELDS = ('stamp_sec', 'stamp_nanosec', 'solve_time_s', 'iterations', 'loss',
                     'converged', 'stability_margin', 'solutions',
                     'solutions_complete', 'energy_gap', 'branch_excess',
                     'cold_start', 'skipped_stale', 'chi2', 'chi2_dof', 'chi2_p', 'suspect',
                     'status', 'start')
#: ``solve_info``'s ``status`` codes: a :class:`~cdpr_fk_ros.estimator.Status` by index.
STATUSES = tuple(Status)
#: ``solve_info``'s ``start`` codes: a :class:`~cdpr_fk_ros.estimator.Start` by index.
STARTS = tuple(Start)
#: ``comparison/errors``: for each estimator, position (m, norm), orientation (rad, largest
#: Euler angle), tension (N, largest) error against the ground truth, and its solve time.
COMPARISON_FIELDS = tuple(f'{method}_{what}' for method in PREFIXES for what in (
    'position_m', 'orientation_rad', 'tension_N', 'solve_time_s'))


def measurement_names(m: int) -> tuple[str, ...]:
    """Every measurement a fault can be ascribed to, by bench column name, in the order of
    ``solve_info``'s ``suspect`` bits: ``l_1..l_m, fx, fy, fz, tx, ty, tz, imu,
    load_1..load_m, meas_swivel_1..meas_swivel_m``, then ``other`` (a name not listed)."""
    return tuple(length_columns(m) + list(WRENCH_COLUMNS) + ['imu'] + load_columns(m)
                 + measured_swivel_columns(m) + ['other'])


def suspect_code(suspect: str, m: int) -> float:
    """``suspect`` text (names joined by ``;``, '' for none) -> ``solve_info``'s bit mask,
    a float: bit k set for :func:`measurement_names` ``(m)[k]`` (exact up to 52 names)."""
    names = measurement_names(m)
    code = 0
    for name in filter(None, suspect.split(';')):
        code |= 1 << (names.index(name) if name in names else len(names) - 1)
    return float(code)


def suspect_names(code: float, m: int) -> list[str]:
    """``solve_info``'s ``suspect`` bit mask -> the names, a list (:func:`suspect_code`)."""
    code = int(code)
    return [name for k, name in enumerate(measurement_names(m)) if code >> k & 1]


def array_msg(values: Sequence[float], label: str) -> Float64MultiArray:
    """Values -> std_msgs/Float64MultiArray with one dimension labelled ``label``."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=label, size=len(values), stride=len(values))]
    msg.data = [float(v) for v in values]
    return msg


def encode(fields: Sequence[str], values: Sequence[float]) -> Float64MultiArray:
    """A Float64MultiArray of ``values`` in the layout ``fields`` (a tuple of names)."""
    if len(values) != len(fields):
        raise ValueError(f'{len(fields)} values expected ({",".join(fields)}), '
                         f'got {len(values)}')
    return array_msg(values, ','.join(fields))


def decode(msg: Float64MultiArray, fields: Iterable[str]) -> dict[str, float]:
    """A Float64MultiArray of layout ``fields`` -> dict name -> float, read by label.

    Raises
    ------
    ValueError
        When the label lacks a field or the sizes differ.
    """
    label = msg.layout.dim[0].label.split(',') if msg.layout.dim else []
    if len(label) != len(msg.data):
        raise ValueError(f'label has {len(label)} names for {len(msg.data)} values')
    values = dict(zip(label, msg.data))
    missing = [f for f in fields if f not in values]
    if missing:
        raise ValueError(f'layout lacks {missing}: label {",".join(label)!r}')
    return {f: values[f] for f in fields}


# -- parameters ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """One node parameter: default, meaning with its unit, range, whether it can change."""

    default: Any
    description: str
    read_only: bool = True
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def descriptor(self) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(description=self.description,
                                         read_only=self.read_only)
        if self.low is not None and isinstance(self.default, int):
            descriptor.integer_range = [IntegerRange(from_value=self.low, to_value=self.high,
                                                     step=1)]
        elif self.low is not None:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(self.low), to_value=float(cast(float, self.high)))]
        if self.choices:
            descriptor.additional_constraints = 'one of: ' + ', '.join(self.choices)
        return descriptor

    def check(self, name: str, value: object) -> None:
        """Raise ValueError naming the parameter when a string is not among ``choices``."""
        if self.choices and value not in self.choices:
            raise ValueError(f'{name} must be one of {", ".join(self.choices)}, '
                             f'got {value!r}')


#: Parameters of every estimator node (fk_node, lm_node), besides the robot file's.
ESTIMATOR_PARAMETERS = {
    'estimator.method': Param('ufknn', 'solver: ' + ', '.join(METHODS), choices=METHODS),
    'base_frame': Param('cdpr_base', 'frame_id of every output: the base frame F_b'),
    'wrench_source': Param('stamped', 'stamped: the wrench with the JointState stamp; '
                           'latest: the newest wrench; gravity: no sensor, gravity alone',
                           read_only=False, choices=WRENCH_SOURCES),
    'wrench_includes_weight': Param(True, "the wrench input includes the platform's weight "
                                    'as a force at P (the paper\'s w_e); false: it is the '
                                    'external wrench other than the weight, which the model '
                                    'adds at robot.center_of_mass (required with a centre of '
                                    'mass away from P unless wrench_source is gravity)'),
    'stamp_tolerance': Param(1e-4, 'largest |wrench stamp - JointState stamp| paired, s',
                             read_only=False, low=0.0, high=10.0),
    'wrench_timeout': Param(0.5, 'a wrench older than this is not used; a JointState waits '
                            'at most this for its wrench, s', read_only=False, low=0.0,
                            high=60.0),
    'max_age': Param(0.01, 'a JointState whose stamp is more than this older than the '
                     'newest one received, or that has waited more than this in the node '
                     '(steady clock), is skipped as stale, not answered, s; 0: answer every '
                     'one',
                     read_only=False, low=0.0, high=60.0),
    'input_depth': Param(1000, 'keep-last depth of the input subscriptions', low=1,
                         high=10000),
    'marker_period': Param(0.1, 'least time between two markers messages, s; 0: none',
                           low=0.0, high=60.0),
    'weights_file': Param('', 'ufknn: learned weights (.npz), loaded at start if present '
                          'and saved at shutdown; empty: none'),
    'diagnostics.max_position_stddev': Param(
        0.005, 'diagnostics WARN when the position standard deviation (largest axis) '
        'exceeds this, m', read_only=False, low=0.0, high=1e3),
    'diagnostics.max_orientation_stddev': Param(
        0.02, 'diagnostics WARN when the orientation standard deviation (largest axis) '
        'exceeds this, rad', read_only=False, low=0.0, high=10.0),
    **{f'{kind}.{key}': param for kind, topic in SENSOR_TOPICS.items() for key, param in (
        ('pairing', Param('stamped', f'how a {topic} message is paired with a JointState: '
                          'stamped: the one whose stamp is nearest, within '
                          f'{kind}.stamp_tolerance; latest: the one received last, if it '
                          f'arrived within {kind}.stamp_tolerance of the JointState (steady '
                          'clock: stamps on another clock); off: not subscribed',
                          choices=SENSOR_PAIRINGS)),
        ('stamp_tolerance', Param(1e-3, f'largest |{topic} stamp - JointState stamp| paired '
                                  '(latest: |difference of arrival|), s; none within it: '
                                  'the solve goes without', read_only=False, low=0.0,
                                  high=10.0)))},
    'log_file': Param('', 'calibration log: append the bench input columns (lengths as '
                      'received, the wrench used, time and every sensor paired) of every '
                      'log_every-th solved JointState to this CSV file; empty: no log'),
    'log_every': Param(1, 'log one solved JointState in this many', low=1, high=10 ** 6),
}

#: The comparison recorder's.
COMPARISON_PARAMETERS = {
    'report_dir': Param('cdpr_fk_report', 'where the comparison report is written; '
                        'empty: nowhere', read_only=False),
    'report_max_waypoints': Param(10000, 'waypoints kept for the report (the newest)',
                                  low=1, high=10 ** 7),
}

#: The simulator's.
SIMULATOR_PARAMETERS = {
    'spiral.center': Param(list(PAPER_SPIRAL['center']), 'axis x, y, m'),
    'spiral.radius': Param(PAPER_SPIRAL['radius'], 'm'),
    'spiral.z_start': Param(PAPER_SPIRAL['z_start'], 'first height, m'),
    'spiral.z_end': Param(PAPER_SPIRAL['z_end'], 'last height, m'),
    'spiral.turns': Param(PAPER_SPIRAL['turns'], 'turns'),
    'spiral.waypoints': Param(PAPER_SPIRAL['waypoints'], 'waypoints', low=1, high=10 ** 7),
    'spiral.orientation': Param(list(PAPER_SPIRAL['orientation']), 'roll, pitch, yaw, rad'),
    'spiral.tensions': Param([0.0], "fixed tensions, N, one per cable; [0.0]: the paper's "
                             'for 4 cables, 1.4 m_E g / m otherwise'),
    'path_file': Param('', 'bench input CSV with ground truth to play instead of the spiral '
                       '(e.g. python -m cdpr_fk_ros.path --random N); empty: the spiral'),
    'rate': Param(50.0, 'waypoints per second, Hz', low=1e-3, high=1e5),
    'loop': Param(False, 'play the path again and again'),
    'length_noise': Param(0.0, 'std of Gaussian noise drawn on the lengths, m', low=0.0,
                          high=1.0),
    'wait_for_subscribers': Param(0, 'start once joint_states has this many subscribers',
                                  low=0, high=1000),
    'wrench_includes_weight': Param(True, "the published wrench (and path_file's wrench "
                                    "columns) include the platform's weight as a force at P; "
                                    'false: the external wrench other than the weight '
                                    '(required with robot.center_of_mass away from P)'),
    'publish_imu': Param(True, "publish imu (sensor_msgs/Imu) from path_file's imu_* "
                         'columns, when it has them'),
    'publish_loads': Param(True, "publish cable_loads (JointState effort, N) from path_file's "
                           'load_* columns, when it has them'),
    'publish_swivels': Param(True, 'publish swivel_encoders (JointState position, rad, names '
                             "robot.swivel_names) from path_file's meas_swivel_* columns, "
                             'when it has them'),
    'imu_frame': Param('cdpr_imu', 'frame_id of the imu messages: the IMU frame'),
    'base_frame': ESTIMATOR_PARAMETERS['base_frame'],
}


def declare(node: Node, table: Mapping[str, Param]) -> dict[str, Any]:
    """Declare every parameter of ``table`` on ``node``; return name -> value.

    Raises
    ------
    ValueError
        Naming the parameter, for a string outside its choices.
    """
    values: dict[str, Any] = {}
    for name, param in table.items():
        values[name] = node.declare_parameter(name, param.default, param.descriptor()).value
        param.check(name, values[name])
    return values


#: Robot keys an estimator node takes at run time (a payload picked up changes them); the
#: others are read-only.
LIVE_ROBOT_KEYS = ('robot.platform_mass', 'robot.center_of_mass')


#: Parameters rclpy declares on every node itself: an override of one is rclpy's, not ours.
RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')


def node_options(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments for rclpy's Node: ``kwargs`` with every parameter override declared
    by the Node's constructor (``automatically_declare_parameters_from_overrides``), which
    :func:`take_overrides` then reads."""
    return {**kwargs, 'automatically_declare_parameters_from_overrides': True}


def take_overrides(node: Node) -> dict[str, Any]:
    """The parameter overrides ``node`` was given (parameter files, ``-p``,
    ``parameter_overrides``), read through rclpy's public API, and undeclared again.

    Call it right after the construction of a Node made with :func:`node_options`: its
    constructor declared every override, undescribed (rclpy's own parameters,
    :data:`RCLPY_PARAMETERS`, aside). Undeclared here, each is declared again with its
    descriptor by :func:`declare` and the others, which take the override's value as
    before; an override that nobody declares again is dropped, as rclpy drops it.

    Returns
    -------
    dict
        Name -> value of every override, for :func:`declare_robot` (which refuses a robot
        key it does not know).
    """
    names = [name for name in node.list_parameters(
        [], ListParameters.Request.DEPTH_RECURSIVE).names if name not in RCLPY_PARAMETERS]
    values = {name: node.get_parameter_or(name).value for name in names}
    for name in names:
        node.undeclare_parameter(name)
    return values


def declare_robot(node: Node, overrides: Mapping[str, Any]) -> tuple[Robot, dict[str, Any]]:
    """Declare the robot file's parameters (``robot.*``, ``noise.*`` and the sensors' keys,
    :data:`~cdpr_fk_ros.sensors.SENSOR_KEYS`), read-only but for :data:`LIVE_ROBOT_KEYS`.

    Parameters
    ----------
    node : Node
    overrides : mapping
        The node's parameter overrides by name (:func:`take_overrides`): a ``robot.*`` one
        that is not a robot key is refused.

    Returns
    -------
    robot : Robot
    values : dict
        The flat values given (``noise.*`` among them, for
        :func:`~cdpr_fk_ros.robot.noise_from_parameters`, and the sensors' keys, for
        :func:`~cdpr_fk_ros.sensors.sensor_model`).

    Raises
    ------
    RobotDescriptionError
        Naming the key and value, when the parameters do not describe a robot.
    """
    # rclpy ignores an override nobody declares: a misspelt robot key would fall back to
    # its default unseen. Hand every robot.* override to the loader, which refuses it.
    values: dict[str, Any] = {
        key: None for key in overrides
        if key.startswith('robot.') and key not in ROBOT_KEYS and key not in SENSOR_KEYS}
    for key, (_, description) in list(ROBOT_KEYS.items()) + list(NOISE_KEYS.items()) + [
            (key, (None, description)) for key, (_, description) in SENSOR_KEYS.items()
            if key not in ROBOT_KEYS and key not in NOISE_KEYS]:
        descriptor = ParameterDescriptor(description=description,
                                         read_only=key not in LIVE_ROBOT_KEYS,
                                         dynamic_typing=True)
        value = node.declare_parameter(key, None, descriptor).value
        if value is not None:
            # Arrays come back as array.array or list: the validation takes lists.
            values[key] = value if isinstance(value, (str, bool, int, float)) else list(value)
    # The sensors' keys are read by sensors.sensor_model, not by the robot's loader.
    return robot_from_parameters({key: value for key, value in values.items()
                                  if key not in SENSOR_KEYS or key in ROBOT_KEYS}), values


def declare_sensors(node: Node, robot: Robot) -> Sensors:
    """Declare the sensors' keys of the robot file (:data:`~cdpr_fk_ros.sensors.SENSOR_KEYS`)
    that ``declare_robot`` does not, read-only.

    Returns
    -------
    Sensors

    Raises
    ------
    RobotDescriptionError
        Naming the key and value.
    """
    values: dict[str, Any] = {}
    for key, (_, description) in SENSOR_KEYS.items():
        if node.has_parameter(key):
            value = node.get_parameter(key).value
        else:
            value = node.declare_parameter(key, None, ParameterDescriptor(
                description=description, read_only=True, dynamic_typing=True)).value
        if value is not None:
            values[key] = value if isinstance(value, (str, bool, int, float)) else list(value)
    return sensors_from_parameters(values, robot)


def declare_settings(node: Node) -> dict[str, Any]:
    """Declare the read-only solver settings (:data:`~cdpr_fk_ros.methods.SETTINGS`).

    Returns
    -------
    dict
        Name -> value, typed later by ``settings_from_parameters``.
    """
    values: dict[str, Any] = {}
    for key, (default, _, description) in SETTINGS.items():
        # Typed by settings_from_parameters (which takes 50 for 50.0), not by rclpy.
        values[key] = node.declare_parameter(key, default, ParameterDescriptor(
            description=description, read_only=True, dynamic_typing=True)).value
    return values


#: The solver settings config/nodes.yaml lists for each method's node (by prefix).
SETTING_PREFIXES = {'ufknn': ('solver', 'ufknn'), 'lm': ('solver', 'lm')}


def nodes_yaml() -> str:
    """The text of ``config/nodes.yaml``: every node parameter at its default, described."""
    def lines(table: Mapping[str, Param]) -> list[str]:
        out: list[str] = []
        for name, param in table.items():
            value = param.default
            text = ('""' if value == '' else str(value).lower() if isinstance(value, bool)
                    else repr(value).replace("'", '"'))
            comment = param.description + (' (read-only)' if param.read_only else '')
            out += textwrap.wrap(comment, 95, initial_indent='    # ',
                                 subsequent_indent='    #   ')
            out.append(f'    {name}: {text}')
        return out

    def settings(method: str) -> dict[str, Param]:
        return {key: Param(default, description) for key, (default, _, description)
                in SETTINGS.items() if key.split('.')[0] in SETTING_PREFIXES[method]}

    text = ['# Node settings, each at its default (written by',
            '#   python -m cdpr_fk_ros.ros.contract > config/nodes.yaml',
            '# from cdpr_fk_ros/ros/contract.py and cdpr_fk_ros/methods.py). Pass it after the',
            '# robot file:',
            '#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/paper_robot.yaml \\',
            '#       --params-file config/nodes.yaml',
            '# Units are SI (m, N, rad, s). Read-only ones cannot change while the node runs.']
    lm = dict(ESTIMATOR_PARAMETERS)
    lm['estimator.method'] = Param('lm', ESTIMATOR_PARAMETERS['estimator.method'].description)
    for node, table in (('fk_node', {**ESTIMATOR_PARAMETERS, **settings('ufknn')}),
                        ('lm_node', {**lm, **settings('lm')}),
                        ('comparison', COMPARISON_PARAMETERS),
                        ('winch_sim', SIMULATOR_PARAMETERS)):
        text += [f'{node}:', '  ros__parameters:'] + lines(table)
    return '\n'.join(text) + '\n'


if __name__ == '__main__':
    print(nodes_yaml(), end='')
