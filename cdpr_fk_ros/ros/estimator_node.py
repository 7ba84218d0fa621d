"""An estimator node: convert the inputs, call the core, publish. Nothing here does numerics.

``fk_node`` (UFKNN) and ``lm_node`` (Levenberg-Marquardt) are this node with another
method and output prefix. Topics, QoS, parameters and layouts are in
:mod:`cdpr_fk_ros.ros.contract`.

Per JointState: read its stamp and names and hand it, with the steady clock at take, to
the :class:`~cdpr_fk_ros.ros.scheduler.Scheduler`, which checks the stamp, pairs it with
its wrench (``wrench_source``) and queues it. The queue is solved after the executor has
taken every message that had arrived (an executor task, queued again per solve, whose turn
comes after the messages already queued in rclpy's events executor): the oldest fresh
measurement is solved, and the stale ones (stamp more than ``max_age`` older than the
newest, or waited more than ``max_age`` in the node) are skipped and counted. Caught up,
every message is answered; behind, the node answers the freshest and drops the backlog,
never falling further behind. The solve gets the scheduler's predictor clock (the stamps,
while they advance as time does), so a warm start's predictor sees a skip as a gap. When
the queue is empty the estimator's branch watch (:mod:`cdpr_fk_ros.branches`) runs one
slice of its search; diagnostics warn when it finds the followed equilibrium above
another.

The arrival time is the node's steady clock when the callback runs, right after rclpy
takes the message: Jazzy's rclpy has the rmw's ``received_timestamp`` (message info) only
for a callback taking two arguments, which its events executor does not support, and that
timestamp is the system clock's, not the steady clock's.

Optional sensors (``imu``, ``cable_loads``, ``swivel_encoders``, and swivel entries of
``joint_states``): each message is converted, validated by the sensor model and kept by the
scheduler, which pairs the readings with a JointState when it hands it out for its solve
(:class:`~cdpr_fk_ros.ros.pairing.SensorPairing`); a sensor with no reading paired is left
out of that solve, never waited for. The solve is the estimator's fused one
(:meth:`~cdpr_fk_ros.estimator.Estimator.set_fusion`, configured at build); its chi^2 test
goes to ``solve_info`` and the diagnostics. With ``log_file`` set, every ``log_every``-th
solved measurement is appended to a calibration log (:mod:`.recording`), flushed once a
second and at shutdown.

A message that is rejected, or whose solve does not converge, publishes no pose: it is
counted, logged (throttled) and shown in diagnostics, and ``solve_info`` carries converged
= 0 for a failed solve. Outputs that nobody subscribes to are not built; the covariance is
computed only for ``pose_with_covariance``, ``cable_tension_stddev`` and the diagnostics.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Mapping
import dataclasses
import functools
import math
import os
import re
import time
from typing import Any, cast

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (Point, PoseStamped, PoseWithCovarianceStamped,
                               WrenchStamped)
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, QoSPublisherMatchedInfo
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from ..kinematics import (actuated_from_readings, attachment_positions,
                          check_weight_convention, readings_from_actuated, statics_tensions)
from ..pulley import pulley_cables, tangent_points
from ..methods import make_estimator
from ..motion import second_difference_acceleration
from ..robot import center_of_mass_value, noise_from_parameters, platform_mass_value, Robot
from ..sensors import Readings, sensor_model
from ..typing_ import FloatArray
from ..uncertainty import (solution_covariance, standard_deviations,
                           undetermined_tensions)
from . import contract
from .conversions import (fill_pose, JointStateReader, msg_to_pose, NamedReader,
                          PoseStampedWriter, read_serialized_imu, read_serialized_wrench,
                          ros_pose_covariance, stamp_ns)
from .recording import CalibrationLog
from .scheduler import Measurement, Scheduler

_NUMBERS = re.compile(r'[-+]?[0-9][0-9.e+-]*|nan|inf')
#: How often the calibration log is handed to the operating system, s (steady clock).
LOG_FLUSH_PERIOD = 1.0
#: :class:`NodeSettings` field of each parameter of ``contract.ESTIMATOR_PARAMETERS`` (the
#: sensors' ``<kind>.*`` aside, kept by kind).
_FIELDS = {'estimator.method': 'method', 'base_frame': 'base_frame',
           'wrench_source': 'wrench_source', 'wrench_includes_weight': 'wrench_includes_weight',
           'stamp_tolerance': 'stamp_tolerance', 'wrench_timeout': 'wrench_timeout',
           'max_age': 'max_age', 'input_depth': 'input_depth',
           'marker_period': 'marker_period', 'weights_file': 'weights_file',
           'diagnostics.max_position_stddev': 'max_position_stddev',
           'diagnostics.max_orientation_stddev': 'max_orientation_stddev',
           'log_file': 'log_file', 'log_every': 'log_every'}


@dataclasses.dataclass(frozen=True)
class NodeSettings:
    """The estimator node's own parameter values (``contract.ESTIMATOR_PARAMETERS``), as
    last applied: read at build, replaced by the post-set callback when a live one changes.
    Units as in the contract (s, m, rad).
    """

    method: str
    base_frame: str
    wrench_source: str
    wrench_includes_weight: bool
    stamp_tolerance: float
    wrench_timeout: float
    max_age: float
    input_depth: int
    marker_period: float
    weights_file: str
    max_position_stddev: float
    max_orientation_stddev: float
    log_file: str
    log_every: int
    #: Each optional sensor's ``<kind>.pairing`` and ``<kind>.stamp_tolerance`` (s), by kind.
    pairing: Mapping[str, str]
    sensor_tolerance: Mapping[str, float]

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> NodeSettings:
        """The settings of ``values``: parameter name -> value, every one of the table."""
        return cls(**{field: values[name] for name, field in _FIELDS.items()},
                   pairing={kind: values[f'{kind}.pairing'] for kind in contract.SENSOR_TOPICS},
                   sensor_tolerance={kind: values[f'{kind}.stamp_tolerance']
                                     for kind in contract.SENSOR_TOPICS})

    def updated(self, new: Mapping[str, Any]) -> NodeSettings:
        """These settings with the values of ``new`` (parameter name -> value; names that
        are not the node's own, the robot's for one, are left out)."""
        tolerance = dict(self.sensor_tolerance)
        for name, value in new.items():
            kind, _, key = name.partition('.')
            if key == 'stamp_tolerance' and kind in tolerance:
                tolerance[kind] = value
        return dataclasses.replace(self, sensor_tolerance=tolerance, **{
            _FIELDS[name]: value for name, value in new.items() if name in _FIELDS})


class SubscriberCounts:
    """How many subscriptions each output has, kept up to date by its publisher's matched
    events, by topic (without the node's prefix).

    Asked of every output on every solve: a dict read, where the publisher's
    ``get_subscription_count()`` costs over a microsecond (its handle guard and the
    middleware's call). rclpy calls a publisher's ``matched`` event callback
    (:class:`rclpy.event_handler.PublisherEventCallbacks`) from the executor whenever a
    subscription matches or leaves, with the current count: a subscription is seen once the
    executor has run that callback, an executor turn after the middleware matched it.

    A message taken before that turn (a driver that starts publishing as soon as it sees
    the node, before the node's executor has handled the matched event) would go
    unanswered: :meth:`refresh`, once per solve, asks the publishers whose count is 0 for
    their public ``get_subscription_count()``, at most every REFRESH_PERIOD.
    """

    #: Steady-clock seconds between two asks of an output counted 0.
    REFRESH_PERIOD = 0.01

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.publishers: dict[str, Publisher] = {}
        self._asked = time.monotonic()

    def callbacks(self, topic: str) -> PublisherEventCallbacks:
        """The event callbacks of ``topic``'s publisher (rclpy's default ones besides)."""
        self.counts[topic] = 0

        def matched(info: QoSPublisherMatchedInfo) -> None:
            self.counts[topic] = info.current_count
        return PublisherEventCallbacks(matched=matched)

    def add(self, topic: str, pub: Publisher) -> None:
        """Count ``topic``'s publisher from now on (its count as the middleware has it)."""
        self.publishers[topic] = pub
        self.counts[topic] = pub.get_subscription_count()

    def refresh(self) -> None:
        """Ask the publishers counted 0 for their count, at most every REFRESH_PERIOD."""
        now = time.monotonic()
        if now - self._asked < self.REFRESH_PERIOD:
            return
        self._asked = now
        counts = self.counts
        for topic, pub in self.publishers.items():
            if not counts[topic]:
                counts[topic] = pub.get_subscription_count()


class EstimatorNode(Node):
    """Solves the forward geometrico-static problem on every JointState.

    Parameters
    ----------
    name : str
        Node name.
    default_method : str
        Default of the ``estimator.method`` parameter.
    prefix : str
        Prefix of the output topics (``''`` or ``'lm/'``).
    **kwargs
        Passed to rclpy's Node (``context``, ``parameter_overrides``, ...).
    """

    def __init__(self, name: str, default_method: str, prefix: str = '',
                 **kwargs: Any) -> None:
        super().__init__(name, **contract.node_options(kwargs))
        #: The parameter overrides given, by name (read once: a later build reads them too).
        self.overrides = contract.take_overrides(self)
        self.active = True      # answering (the lifecycle variant starts inactive)
        self._build(default_method, prefix)

    def _build(self, default_method: str, prefix: str) -> None:
        """Load and validate the robot and settings; make the estimator, scheduler,
        publishers, subscriptions, timers and services (:mod:`.managed` undoes it)."""
        self._declare(default_method)
        settings = self.settings
        # Swivel encoders exist on swivel pulleys only: without, no subscription, and the
        # swivel entries of joint_states are read but not used.
        self.sensor_kinds = tuple(
            kind for kind in contract.SENSOR_TOPICS if settings.pairing[kind] != 'off'
            and (kind != 'swivels' or self.robot.has_pulleys))
        self.scheduler = Scheduler(settings.input_depth, self.robot.gravity_wrench(),
                                   warn=self._warn,
                                   sensors={kind: (settings.pairing[kind],
                                                   settings.sensor_tolerance[kind])
                                            for kind in self.sensor_kinds},
                                   max_age=settings.max_age,
                                   wrench_source=settings.wrench_source,
                                   stamp_tolerance=settings.stamp_tolerance,
                                   wrench_timeout=settings.wrench_timeout)
        self.counts = self.scheduler.counts      # the node counts its own kinds there too
        if settings.wrench_source != 'gravity':
            check_weight_convention(self.robot, settings.wrench_includes_weight)
        # Validate in the on-set callback, apply in the post-set one.
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._load_weights()
        self._set_fusion()
        self._state()
        self._make_publishers(prefix)
        self._messages()
        self._inputs()
        self.get_logger().info(
            f'{self.estimator.method} estimator for {self.robot.m} cables '
            f'{list(self.robot.cable_names)}; wrench source {settings.wrench_source}; '
            f'sensors {", ".join(contract.SENSOR_TOPICS[k] for k in self.sensor_kinds) or "none"}'
            + (f'; logging to {self.log.path}' if self.log is not None else ''))

    def _declare(self, default_method: str) -> None:
        """Declare the parameters: the robot, its noise and sensors, the node's settings and
        the solver's; make the estimator."""
        self.robot, robot_values = contract.declare_robot(self, self.overrides)
        self.noise = noise_from_parameters(robot_values, self.robot)
        self.sensor_model = sensor_model(robot_values, self.robot)
        table = dict(contract.ESTIMATOR_PARAMETERS)
        table['estimator.method'] = dataclasses.replace(table['estimator.method'],
                                                        default=default_method)
        self.settings = NodeSettings.from_parameters(contract.declare(self, table))
        self.estimator = make_estimator(self.settings.method, self.robot,
                                        contract.declare_settings(self))

    def _state(self) -> None:
        """The readers of the inputs, the calibration log, and what the node keeps between
        messages for its diagnostics."""
        swivel_names = self.sensor_model.sensors.swivel_names
        self.reader = JointStateReader(self.robot.cable_names, swivel_names)
        self.load_reader = NamedReader(self.robot.cable_names, contract.CABLE_LOADS, 'effort')
        self.swivel_reader = NamedReader(swivel_names, contract.SWIVEL_ENCODERS, 'position')
        self.log = CalibrationLog(self.settings.log_file, self.robot.m) \
            if self.settings.log_file else None
        self.logged = 0                 # measurements that could be logged, so far
        # The last three solved positions (the scheduler's clock, ns: the stamps while they
        # are trusted; m): how far from quasi-static.
        self.positions: collections.deque[tuple[int, FloatArray]] = collections.deque(maxlen=3)
        self.last_readings: Readings | None = None
        self.last_sensor_rejection = ''

        self.last_result: Any = None        # SolveResult
        self.last_x: tuple[FloatArray, FloatArray] | None = None
        self.cold_start_solutions = 0
        self.cold_start_complete = 0
        self.cold_start_gap = math.nan
        if self.estimator.watch is not None:
            # The branch watch's slices run when the queue is empty, not after each solve.
            self.estimator.watch.inline = False
        self.solve_times: collections.deque[float] = collections.deque(maxlen=1000)
        self.answered_times: collections.deque[float] = collections.deque(maxlen=1000)
        self._last_marker = 0.0
        self._last_warning: dict[str, float] = {}
        # The swivel angles last defined (an attachment point on its axis has none).
        self.swivel_angles = np.zeros(self.robot.m)

    def _make_publishers(self, prefix: str) -> None:
        """The outputs, each with its subscription count kept by :class:`SubscriberCounts`
        (an output nobody subscribes to is not built)."""
        self.prefix = prefix
        subscribers = self._subscribers = SubscriberCounts()
        # Is an output subscribed? A dict read, asked of each output on every solve.
        self._subscribed = subscribers.counts

        def publisher(kind: Any, topic: str, full_name: str | None = None) -> Publisher:
            pub = self.create_publisher(kind, prefix + topic if full_name is None
                                        else full_name, contract.OUTPUT_QOS,
                                        event_callbacks=subscribers.callbacks(topic))
            subscribers.add(topic, pub)
            return pub
        self.pose_pub = publisher(PoseStamped, contract.POSE)
        self.pose_cov_pub = publisher(PoseWithCovarianceStamped,
                                      contract.POSE_WITH_COVARIANCE)
        self.cable_tensions_pub = publisher(JointState, contract.CABLE_TENSIONS)
        self.cable_exit_pub = publisher(JointState, contract.CABLE_EXIT_TENSIONS)
        self.stddev_pub = publisher(JointState, contract.CABLE_TENSION_STDDEV)
        self.tensions_pub = publisher(Float64MultiArray, contract.TENSIONS)
        self.exit_tensions_pub = publisher(Float64MultiArray, contract.EXIT_TENSIONS)
        self.info_pub = publisher(Float64MultiArray, contract.SOLVE_INFO)
        self.swivel_pub = publisher(JointState, contract.SWIVEL_ANGLES) \
            if self.robot.has_pulleys else None
        self.marker_pub = publisher(MarkerArray, contract.MARKERS, contract.MARKERS) \
            if self.settings.marker_period > 0 else None
        self.diagnostics_pub = publisher(DiagnosticArray, contract.DIAGNOSTICS,
                                         contract.DIAGNOSTICS)

    def subscriber_count(self, topic: str) -> int:
        """The subscriptions output ``topic`` (its name without the node's prefix) has, as
        the node knows them: the count of its publisher's last matched event, which the
        executor hands the node after the middleware has matched the subscription. What the
        node publishes follows this count: a test that calls the node's callbacks itself
        waits for it, not for the publisher's ``get_subscription_count()``."""
        return self._subscribed[topic]

    def _inputs(self) -> None:
        """The subscriptions, the reset service and the timers."""
        depth = self.settings.input_depth
        # Inputs serialized: read by conversions without a Python message each.
        self.create_subscription(JointState, contract.JOINT_STATES, self._on_joint_state,
                                 contract.input_qos(depth), raw=True)
        self.create_subscription(WrenchStamped, contract.WRENCH, self._on_wrench,
                                 contract.input_qos(depth), raw=True)
        self.create_subscription(PoseWithCovarianceStamped, contract.INITIAL_POSE,
                                 self._on_initial_pose, contract.OUTPUT_QOS)
        for kind, read in (('imu', self._read_imu), ('loads', self._read_loads),
                           ('swivels', self._read_swivels)):
            if kind in self.sensor_kinds:
                # The IMU serialized, read from its bytes as the JointState is.
                self.create_subscription(Imu if kind == 'imu' else JointState,
                                         contract.SENSOR_TOPICS[kind],
                                         functools.partial(self._on_sensor, kind, read),
                                         contract.input_qos(depth), raw=kind == 'imu')
        self.create_service(Trigger, contract.RESET, self._on_reset)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._scheduled = False
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.create_timer(0.05, self._expire, clock=steady)
        if self.log is not None:
            self.create_timer(LOG_FLUSH_PERIOD, self.log.flush, clock=steady)

    def _set_fusion(self) -> None:
        """Give the estimator the sensor model and the noise of the measurement x (the
        wrench exact with ``wrench_source`` gravity)."""
        self.estimator.set_fusion(self.sensor_model, self.noise.covariance(
            wrench_known=self.settings.wrench_source == 'gravity'))

    def close_log(self) -> None:
        """Flush and close the calibration log, if any."""
        log = getattr(self, 'log', None)
        if log is not None:
            log.close()
            self.get_logger().info(f'{log.rows} rows logged to {log.path}')
            self.log = None

    def destroy_node(self) -> None:
        self.close_log()
        return super().destroy_node()

    def _messages(self) -> None:
        """The output messages, built once and filled per solve (rclpy serializes on
        publish, so a message can be reused)."""
        names = list(self.robot.cable_names)
        self._label = ','.join(names)
        self._pose_writer = PoseStampedWriter(self.settings.base_frame)     # written as bytes
        self._pose_cov_msg = PoseWithCovarianceStamped()
        self._joint_msgs: dict[Publisher, JointState] = {}
        for pub in (self.cable_tensions_pub, self.cable_exit_pub, self.stddev_pub,
                    self.swivel_pub):
            if pub is not None:
                self._joint_msgs[pub] = JointState(name=names)
        for msg in (self._pose_cov_msg, *self._joint_msgs.values()):
            msg.header.frame_id = self.settings.base_frame

    # -- parameters -------------------------------------------------------------------

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate new values (nothing is applied here: see :meth:`_after_set_parameters`)."""
        new = {parameter.name: parameter.value for parameter in parameters}
        try:
            for name, value in new.items():
                if name in contract.ESTIMATOR_PARAMETERS:
                    contract.ESTIMATOR_PARAMETERS[name].check(name, value)
            robot = self._platform(new)
            if new.get('wrench_source', self.settings.wrench_source) != 'gravity':
                check_weight_convention(robot, self.settings.wrench_includes_weight)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters: list[Parameter]) -> None:
        """Apply values the on-set callback accepted: the settings, the scheduler's, the
        platform's."""
        new = {parameter.name: parameter.value for parameter in parameters}
        self.settings = settings = self.settings.updated(new)
        scheduler = self.scheduler
        scheduler.wrench_source = settings.wrench_source
        scheduler.stamp_tolerance = settings.stamp_tolerance
        scheduler.wrench_timeout = settings.wrench_timeout
        scheduler.max_age = settings.max_age
        for kind, sensor in scheduler.sensors.items():
            sensor.tolerance = settings.sensor_tolerance[kind]
        platform = any(name in contract.LIVE_ROBOT_KEYS for name in new)
        if platform:
            robot = self._platform(new)
            self.estimator.set_platform(robot.platform_mass, robot.center_of_mass)
            self.robot = self.estimator.robot
            scheduler.gravity_wrench = self.robot.gravity_wrench()
            # set_platform gave the fused solve a sensor model of the new robot.
            self.sensor_model = self.estimator.fusion.model
        if 'wrench_source' in new:
            self._set_fusion()          # the wrench's noise: none for gravity
        if platform:
            self.get_logger().info(
                f'platform now {self.robot.platform_mass:g} kg, centre of mass '
                f'{self.robot.center_of_mass.tolist()} m (warm start kept)')

    def _platform(self, new: Mapping[str, Any]) -> Robot:
        """The robot with the platform's mass and centre of mass of ``new`` (flat parameter
        values), validated: RobotDescriptionError names the key and the value."""
        if not any(name in contract.LIVE_ROBOT_KEYS for name in new):
            return self.robot
        params = {'robot.platform_mass': self.robot.platform_mass,
                  'robot.center_of_mass': self.robot.center_of_mass.tolist()}
        params.update({name: value if isinstance(value, (int, float)) else list(value)
                       for name, value in new.items() if name in contract.LIVE_ROBOT_KEYS})
        return dataclasses.replace(self.robot, platform_mass=platform_mass_value(params),
                                   center_of_mass=center_of_mass_value(params))

    def _load_weights(self) -> None:
        if not self.settings.weights_file or not hasattr(self.estimator, 'load'):
            return
        if os.path.exists(self.settings.weights_file):
            try:
                self.estimator.load(self.settings.weights_file)
                self.get_logger().info(f'loaded learned weights from {self.settings.weights_file}')
            except (OSError, KeyError, ValueError) as error:
                self.get_logger().warning(f'ignoring weights file: {error}')

    def save_weights(self) -> None:
        """Save the learned weights to ``weights_file`` (ufknn, when set and trained)."""
        if self.settings.weights_file and getattr(self.estimator, 'trained', False):
            self.estimator.save(self.settings.weights_file)
            self.get_logger().info(f'saved learned weights to {self.settings.weights_file}')

    # -- inputs -----------------------------------------------------------------------

    def _warn(self, message: str) -> None:
        """Log a warning at most once a second for each kind of problem."""
        key = _NUMBERS.sub('#', message)
        now = time.monotonic()
        if now - self._last_warning.get(key, -math.inf) >= 1.0:
            self._last_warning[key] = now
            self.get_logger().warning(message)

    def _schedule(self) -> None:
        """Queue the solve as an executor task: it runs after the events already queued."""
        if not self._scheduled and self.executor is not None:
            self._scheduled = True
            self.executor.create_task(self._solve_pending)

    def _on_wrench(self, data: bytes) -> None:
        if not self.active:
            return
        stamp, wrench = read_serialized_wrench(data)
        if not self.settings.wrench_includes_weight:
            # The external wrench: the model's input has the weight's force at P too.
            wrench = wrench + self.scheduler.gravity_wrench
        if self.scheduler.wrench(stamp, wrench):
            self._schedule()

    def _on_joint_state(self, data: bytes) -> None:
        arrival = time.monotonic_ns()
        if not self.active:
            self.counts['ignored inactive'] += 1
            return
        try:
            header_stamp, lengths, swivels = self.reader.read_serialized(data)
        except ValueError as error:
            self.scheduler.unreadable(f'joint_states rejected: {error}')
            return
        if swivels is not None and 'swivels' not in self.sensor_kinds:
            swivels = None
            self.counts['swivels ignored'] += 1
        # Encoder readings -> actuated lengths (robot.length_offsets).
        lengths = actuated_from_readings(self.robot, lengths)
        if self.scheduler.joint_state(stamp_ns(header_stamp), header_stamp, lengths, arrival,
                                      swivels):
            self._schedule()

    def _reject_sensor(self, kind: str, error: Exception) -> None:
        self.counts[kind + ' rejected'] += 1
        self.counts['sensor rejected'] += 1
        self.last_sensor_rejection = f'{contract.SENSOR_TOPICS[kind]} rejected: {error}'
        self._warn(self.last_sensor_rejection)

    def _read_imu(self, data: bytes) -> tuple[int, Readings, Readings]:
        """(stamp ns, Readings, value for the scheduler) of a serialized Imu."""
        stamp, readings = read_serialized_imu(data)
        return stamp, readings, readings

    def _read_loads(self, msg: JointState) -> tuple[int, Readings, FloatArray]:
        loads = self.load_reader.read_msg(msg)
        return stamp_ns(msg.header.stamp), Readings(loads=loads), loads

    def _read_swivels(self, msg: JointState) -> tuple[int, Readings, FloatArray]:
        swivels = self.swivel_reader.read_msg(msg)
        return stamp_ns(msg.header.stamp), Readings(swivels=swivels), swivels

    def _on_sensor(self, kind: str, read: Callable[[Any], tuple[int, Readings, object]],
                   msg: Any) -> None:
        """One optional sensor's message: read (``read`` gives its stamp, its Readings for
        the sensor model's validation and the value for the scheduler), validated and
        handed to the scheduler; a bad one is counted and logged, naming why."""
        arrival = time.monotonic_ns()
        if not self.active:
            return
        self.counts[kind + ' received'] += 1
        try:
            stamp, readings, value = read(msg)
            self.sensor_model.validate(readings)
        except ValueError as error:
            self._reject_sensor(kind, error)
            return
        self.scheduler.sensor(kind, stamp, arrival, value)

    def _expire(self) -> None:
        """Reject the JointStates that waited ``wrench_timeout`` for their wrench."""
        self.scheduler.expire(time.monotonic_ns())

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response
                  ) -> Trigger.Response:
        self.estimator.reset()
        self.counts['resets'] += 1
        response.success = True
        response.message = 'warm start forgotten: the next measurement is a cold start'
        self.get_logger().info(response.message)
        return response

    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        """Start the next solve from this pose, tensions from the statics there."""
        if msg.header.frame_id not in ('', self.settings.base_frame):
            self._warn(f'initial_pose ignored: frame_id {msg.header.frame_id!r} is not '
                       f'base_frame {self.settings.base_frame!r}')
            return
        pose = msg_to_pose(msg.pose)
        latest = self.scheduler.latest_wrench()
        gravity = self.settings.wrench_source == 'gravity'
        wrench = latest[1] if not gravity and latest is not None \
            else self.robot.gravity_wrench()
        if not np.isfinite(pose).all():
            self._warn(f'initial_pose ignored: not finite {pose.tolist()}')
            return
        tensions = statics_tensions(self.robot, pose, wrench)
        self.estimator.seed(np.concatenate([pose, tensions]))
        self.counts['initial poses'] += 1
        self.get_logger().info(f'next solve starts from initial_pose {np.round(pose, 4)}')

    # -- solve and publish ------------------------------------------------------------

    def _solve_pending(self) -> None:
        """Solve the oldest fresh measurement (the scheduler skips the stale); queue again
        while any is left."""
        self._scheduled = False
        if not self.active:
            return              # kept: on activation the freshness rules judge them
        measurement = self.scheduler.next(time.monotonic_ns())
        if measurement is not None:
            self._solve(measurement)
        if self.scheduler.pending:
            self._schedule()
        elif self.estimator.watch is not None:
            self.estimator.watch.step()

    @staticmethod
    def readings(measurement: Measurement) -> Readings | None:
        """The optional sensors paired with ``measurement`` as one
        :class:`~cdpr_fk_ros.sensors.Readings`, or None when it has none. Swivel angles
        the JointState carried win over the ``swivel_encoders`` paired with it."""
        sensors = measurement.sensors or {}
        imu, loads, swivels = sensors.get('imu'), sensors.get('loads'), sensors.get('swivels')
        own = measurement.swivels
        if own is not None:
            swivels = own if swivels is None else np.where(np.isnan(own), swivels, own)
        if imu is None and loads is None and swivels is None:
            return None
        readings = Readings(loads=loads, swivels=swivels)
        if imu is not None:
            readings.imu_quaternion = imu.imu_quaternion
            readings.imu_covariance = imu.imu_covariance
            readings.specific_force = imu.specific_force
            readings.angular_velocity = imu.angular_velocity
        return readings

    def _solve(self, measurement: Measurement) -> None:
        # The wrench is set: the scheduler hands out complete measurements only.
        lengths, wrench = measurement.lengths, cast(FloatArray, measurement.wrench)
        readings = self.readings(measurement)
        result = self.estimator.solve(lengths, wrench, measurement.time * 1e-9,
                                      readings=readings)
        self._subscribers.refresh()
        if result.input_error:
            self.scheduler.reject('measurement', f'joint_states rejected: {result.message}')
            return
        if self.log is not None:
            if self.logged % self.settings.log_every == 0:
                stamp = measurement.header_stamp
                # The log holds what the encoders read (robot.length_offsets taken off).
                self.log.write(readings_from_actuated(self.robot, lengths), wrench,
                               stamp.sec + stamp.nanosec * 1e-9, readings)
            self.logged += 1
        self.last_result = result
        self.last_x = (lengths, wrench)
        self.last_readings = readings
        fusion = result.fusion
        if fusion is not None and fusion.alarm:
            self.counts['chi2 alarms'] += 1
        if result.recovered:
            self.cold_start_solutions = result.solutions
            self.cold_start_complete = result.solutions_complete
            self.cold_start_gap = result.energy_gap
        self.solve_times.append(result.solve_time)
        stamp = measurement.header_stamp
        if self._subscribed[contract.SOLVE_INFO]:
            self.info_pub.publish(contract.encode(contract.SOLVE_INFO_FIELDS, (
                stamp.sec, stamp.nanosec, result.solve_time, result.iterations, result.loss,
                float(result.converged), result.stability_margin, float(result.solutions),
                float(result.solutions_complete), result.energy_gap, result.branch_excess,
                float(result.recovered), float(measurement.skipped),
                *((math.nan, 0.0, math.nan, 0.0) if fusion is None else (
                    fusion.chi2, float(fusion.dof), fusion.p,
                    contract.suspect_code(fusion.suspect, self.robot.m))),
                float(contract.STATUSES.index(result.status)),
                float(contract.STARTS.index(result.start)))))
        if not result.converged:
            self.counts['failed'] += 1
            self.counts['rejected'] += 1
            self.scheduler.last_rejection = f'solve failed: {result.message}'
            self._warn(f'joint_states at {measurement.stamp * 1e-9:.9f} s: no pose '
                       f'published, solve failed: {result.message}')
            return
        self.counts['answered'] += 1
        self.answered_times.append(time.monotonic())
        self.positions.append((measurement.time, result.pose[:3]))
        self._publish(result, stamp)
        self.on_solved(measurement.stamp, lengths, wrench, result)

    def _publish(self, result: Any, stamp: Any) -> None:
        """Fill and publish each output somebody subscribes to."""
        pose = result.pose
        subscribed = self._subscribed
        if subscribed[contract.POSE]:
            self.pose_pub.publish(self._pose_writer.serialize(stamp, pose))
        covariance = None
        if subscribed[contract.POSE_WITH_COVARIANCE]:
            covariance = self.covariance(result)
            msg = self._pose_cov_msg
            msg.header.stamp = stamp
            fill_pose(msg.pose.pose, pose)
            msg.pose.covariance = ros_pose_covariance(pose, covariance[:6, :6]).ravel()
            self.pose_cov_pub.publish(msg)
        if subscribed[contract.CABLE_TENSION_STDDEV]:
            if covariance is None:
                covariance = self.covariance(result)
            self._publish_joints(self.stddev_pub, stamp,
                                 standard_deviations(covariance)[6:])
        for topic, pub, values in (
                (contract.CABLE_TENSIONS, self.cable_tensions_pub, result.tensions),
                (contract.CABLE_EXIT_TENSIONS, self.cable_exit_pub, result.exit_tensions)):
            if subscribed[topic]:
                self._publish_joints(pub, stamp, values)
        if subscribed[contract.TENSIONS]:
            self.tensions_pub.publish(contract.array_msg(result.tensions, self._label))
        if subscribed[contract.EXIT_TENSIONS]:
            self.exit_tensions_pub.publish(contract.array_msg(result.exit_tensions,
                                                              self._label))
        if self.swivel_pub is not None and result.swivel_angles is not None:
            defined = np.isfinite(result.swivel_angles)
            if not defined.all():
                self.counts['swivel undefined'] += int((~defined).sum())
            self.swivel_angles = np.where(defined, result.swivel_angles, self.swivel_angles)
            if subscribed[contract.SWIVEL_ANGLES]:
                msg = self._joint_msgs[self.swivel_pub]
                msg.header.stamp = stamp
                msg.position = self.swivel_angles.tolist()
                self.swivel_pub.publish(msg)
        if self.marker_pub is not None and subscribed[contract.MARKERS]:
            now = time.monotonic()
            if now - self._last_marker >= self.settings.marker_period:
                self._last_marker = now
                self.marker_pub.publish(self._markers(result, stamp))

    def _publish_joints(self, pub: Publisher, stamp: Any, values: FloatArray) -> None:
        """Publish ``values`` (one per cable) as the effort of ``pub``'s reused JointState."""
        msg = self._joint_msgs[pub]
        msg.header.stamp = stamp
        msg.effort = values.tolist()
        pub.publish(msg)

    def covariance(self, result: Any) -> FloatArray:
        """Covariance of [pose; tensions] of the last solved measurement, shape (6 + m,) * 2.

        From the robot file's noise model (``noise.*``); with ``wrench_source`` gravity
        the wrench is known exactly. A fused solve's (optional sensors present) is the
        estimator's, over every measurement.
        """
        if result.fusion is not None:
            return result.fusion.covariance
        # Set: the result is that of the last solve.
        lengths, wrench = cast('tuple[FloatArray, FloatArray]', self.last_x)
        return solution_covariance(
            self.estimator.problem, result, np.concatenate([lengths, wrench]),
            self.noise.covariance(wrench_known=self.settings.wrench_source == 'gravity'))

    def on_solved(self, stamp: int, lengths: FloatArray, wrench: FloatArray,
                  result: Any) -> None:
        """Hook for subclasses and tests: called after each published solution."""

    def _markers(self, result: Any, header_stamp: Any) -> MarkerArray:
        points = attachment_positions(self.robot, result.pose)
        # Straight from where each cable leaves: its exit point, or its pulley's tangent.
        exits = tangent_points(self.robot, points) if self.robot.has_pulleys else \
            self.robot.exit_points
        cables = Marker(ns=self.prefix + 'cables', id=0, type=Marker.LINE_LIST,
                        action=Marker.ADD)
        cables.header.frame_id = self.settings.base_frame
        cables.header.stamp = header_stamp
        cables.scale.x = 0.01
        cables.color.r, cables.color.g, cables.color.b, cables.color.a = 0.9, 0.6, 0.1, 1.0
        cables.pose.orientation.w = 1.0
        for a, b in zip(exits, points):
            cables.points.append(Point(x=float(a[0]), y=float(a[1]), z=float(a[2])))
            cables.points.append(Point(x=float(b[0]), y=float(b[1]), z=float(b[2])))
        platform = Marker(ns=self.prefix + 'platform', id=1, type=Marker.TRIANGLE_LIST,
                          action=Marker.ADD)
        platform.header = cables.header
        platform.scale.x = platform.scale.y = platform.scale.z = 1.0
        platform.color.r, platform.color.g, platform.color.b, platform.color.a = \
            0.2, 0.4, 0.9, 0.8
        platform.pose.orientation.w = 1.0
        for i in range(1, len(points) - 1):
            for p in (points[0], points[i], points[i + 1]):
                platform.points.append(Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))
        return MarkerArray(markers=[cables, platform])

    # -- diagnostics ------------------------------------------------------------------

    def _publish_diagnostics(self) -> None:
        # Like every output, built only when somebody subscribes: it costs 1-2 ms (the
        # covariance), which would hold up the messages arriving meanwhile.
        if not self._subscribed[contract.DIAGNOSTICS]:
            return
        msg = DiagnosticArray(status=[self.diagnostic_status()])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(msg)

    def _pulley_values(self, result: Any) -> dict[str, object]:
        """Diagnostics of the swivel pulleys: angles, wrap angles, undefined swivels."""
        values: dict[str, object] = {
            'swivel angles (rad)': ', '.join(f'{v:.6g}' for v in self.swivel_angles),
            'swivel angle undefined (attachment point on the axis)':
                self.counts['swivel undefined']}
        if result is not None and result.converged:
            cables = pulley_cables(self.robot, attachment_positions(self.robot, result.pose))
            values['wrap angles (rad)'] = ', '.join(f'{cable[12]:.6g}' for cable in cables)
        return values

    def _consistency_values(self, result: Any) -> dict[str, object]:
        """Diagnostics of the last solve's chi^2 test, or why there is none."""
        fusion = result.fusion
        values: dict[str, object]
        if fusion is None or fusion.dof == 0:
            values = {'chi2': 'no chi2: no redundant measurement'}
        else:
            values = {'chi2': f'{fusion.chi2:.6g}', 'chi2 dof': fusion.dof,
                      'chi2 p': f'{fusion.p:.4g}',
                      'suspect': fusion.suspect.replace(';', ', ') or 'none'}
        values['chi2 alarms (p < 0.001)'] = self.counts['chi2 alarms']
        readings = self.last_readings
        if readings is None or readings.specific_force is None:
            acceleration = self.platform_acceleration()
            values['platform acceleration from the last three poses (g)'] = \
                'not yet' if acceleration is None else f'{acceleration:.3g}'
        return values

    def platform_acceleration(self) -> float | None:
        """|a| / g of the last three solved positions (second difference), or None."""
        if len(self.positions) < 3:
            return None
        stamps, positions = zip(*self.positions)
        try:
            acceleration = second_difference_acceleration(np.array(stamps) * 1e-9, positions)
        except ValueError:
            return None
        return float(np.linalg.norm(acceleration)) / self.robot.gravity

    def _sensor_values(self) -> dict[str, object]:
        """Diagnostics of the optional sensors: messages received, rejected, and solves
        with and without one paired."""
        values: dict[str, object] = {}
        for kind, topic in contract.SENSOR_TOPICS.items():
            if kind not in self.sensor_kinds:
                values[f'{topic}'] = 'not subscribed'
                continue
            sensor = self.scheduler.sensors[kind]
            values[f'{topic} pairing'] = (f'{sensor.pairing}, tolerance '
                                          f'{sensor.tolerance:g} s')
            for what in ('received', 'rejected', 'paired', 'missing'):
                values[f'{topic} {what}'] = self.counts[f'{kind} {what}']
        if self.counts['swivels ignored']:
            values['joint_states swivel entries ignored (no swivel pulleys, or '
                   'swivels.pairing off)'] = \
                self.counts['swivels ignored']
        values['last sensor rejection'] = self.last_sensor_rejection
        if self.log is not None:
            values['log file'] = self.log.path
            values['log rows'] = self.log.rows
        return values

    def diagnostic_status(self) -> DiagnosticStatus:
        """The node's DiagnosticStatus now: level, message and values (README, Nodes)."""
        status = DiagnosticStatus(name=f'{self.get_name()}: forward kinematics',
                                  hardware_id=','.join(self.robot.cable_names))
        result = self.last_result
        sd: Any = None
        undetermined = ''
        if result is not None and result.converged:
            sd = standard_deviations(self.covariance(result))
            undetermined = ', '.join(self.robot.cable_names[i] for i in np.flatnonzero(
                undetermined_tensions(self.robot, result.tensions, sd[6:])))
        status.level, status.message = self._level(result, sd, undetermined)
        values = self._count_values()
        if result is not None:
            values.update(self._result_values(result))
            values.update(self._consistency_values(result))
        values.update(self._sensor_values())
        if self.robot.has_pulleys:
            values.update(self._pulley_values(result))
        if hasattr(self.estimator, 'health'):
            values.update({f'network {key.replace("_", " ")}': f'{value:.3g}'
                           if isinstance(value, float) else value
                           for key, value in self.estimator.health().items()})
        if sd is not None:
            values.update({
                'position stddev x, y, z (mm)': ', '.join(f'{v * 1e3:.4g}' for v in sd[:3]),
                'orientation stddev roll, pitch, yaw (mrad)':
                    ', '.join(f'{v * 1e3:.4g}' for v in sd[3:6]),
                'tension stddev (N)': ', '.join(f'{v:.4g}' for v in sd[6:]),
                'tensions not determined': undetermined or 'none',
            })
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        return status

    def _level(self, result: Any, sd: Any, undetermined: str) -> tuple[bytes, str]:
        """The diagnostics' level and message: the first problem, in order of gravity.
        ``sd``: the standard deviations of a converged result; ``undetermined``: the names
        of its tensions the measurements do not determine."""
        last_rejection = self.scheduler.last_rejection
        if result is None:
            return DiagnosticStatus.WARN, 'no measurement solved yet'
        if not result.converged:
            return DiagnosticStatus.ERROR, last_rejection
        if result.fusion is not None and result.fusion.alarm:
            fusion = result.fusion
            return DiagnosticStatus.WARN, (
                f'measurements inconsistent: chi2 {fusion.chi2:.4g} on {fusion.dof} dof, '
                f'p = {fusion.p:.3g} < 0.001; suspect: '
                f'{fusion.suspect.replace(";", ", ") or "not identified"}')
        if self.counts['rejected']:
            return DiagnosticStatus.WARN, f'rejected {self.counts["rejected"]}: {last_rejection}'
        if self.counts['sensor rejected']:
            return DiagnosticStatus.WARN, (
                f'{self.counts["sensor rejected"]} sensor messages rejected (left out of the '
                f'solves): {self.last_sensor_rejection}')
        if result.branch_excess > 0.0:
            return DiagnosticStatus.WARN, (
                f'the followed equilibrium was {result.branch_excess:.4g} J above another '
                'stable one at the last branch watch: keeping the warm pose')
        if self.counts['stamp suspect']:
            return DiagnosticStatus.WARN, (
                f'{self.counts["stamp suspect"]} joint_states stamps advanced by less than a '
                'tenth of the arrival interval: freshness and the predictor use arrival time '
                'for them')
        if self.cold_start_solutions > 1:
            return DiagnosticStatus.WARN, (
                f'{"" if self.cold_start_complete else "at least "}'
                f'{self.cold_start_solutions} stable equilibria fit the last cold start (the '
                f'next {self.cold_start_gap:.4g} J higher): following the lowest in potential '
                'energy')
        settings = self.settings
        if sd[:3].max() > settings.max_position_stddev:
            return DiagnosticStatus.WARN, (
                f'position standard deviation {sd[:3].max():.3g} m exceeds '
                f'diagnostics.max_position_stddev = {settings.max_position_stddev:g} m')
        if sd[3:6].max() > settings.max_orientation_stddev:
            return DiagnosticStatus.WARN, (
                f'orientation standard deviation {sd[3:6].max():.3g} rad exceeds '
                f'diagnostics.max_orientation_stddev = {settings.max_orientation_stddev:g} rad')
        if undetermined:
            return DiagnosticStatus.WARN, (
                f'tensions not determined by the measurements: {undetermined} (sd more than '
                'half the tension; stiff cables on a redundant robot)')
        return DiagnosticStatus.OK, 'solving'

    def _count_values(self) -> dict[str, object]:
        """Diagnostics of the inputs: what was received, answered, skipped and rejected."""
        now = time.monotonic()
        rate = sum(1 for t in self.answered_times if now - t <= 1.0)
        return {
            'method': self.estimator.method,
            'received': self.counts['received'],
            'answered': self.counts['answered'],
            'skipped stale': self.counts['skipped stale'],
            'skipped stale: waited over max_age': self.counts['skipped stale.waited'],
            'rejected': self.counts['rejected'],
            'failed solves': self.counts['failed'],
            'rejected bad stamps': self.counts['rejected.stamp'],
            'stamps repeated (rejected)': self.counts['stamp repeated'],
            'stamps going backwards (rejected)': self.counts['stamp backwards'],
            'stamps advancing under a tenth of the arrival interval (arrival time used)':
                self.counts['stamp suspect'],
            'rejected bad names': self.counts['rejected.names'],
            'rejected no wrench in time': self.counts['rejected.wrench'],
            'wrench messages rejected': self.counts['wrench rejected'],
            'rejected bad lengths or wrench values': self.counts['rejected.measurement'],
            'resets': self.counts['resets'],
            'initial poses': self.counts['initial poses'],
            'last rejection': self.scheduler.last_rejection,
            'output rate (Hz)': rate,
        }

    def _result_values(self, result: Any) -> dict[str, object]:
        """Diagnostics of the last solve: its times, iterations, slack cables, equilibria."""
        times = np.array(self.solve_times)
        return {
            'solve time last (ms)': f'{result.solve_time * 1e3:.3f}',
            'solve time median (ms)': f'{np.median(times) * 1e3:.3f}',
            'solve time max (ms)': f'{times.max() * 1e3:.3f}',
            'iterations': result.iterations,
            'loss': f'{result.loss:.3g}',
            'converged': result.converged,
            'slack cables': ', '.join(self.robot.cable_names[i] for i in result.slack)
            or 'none',
            'stability margin (N/m)': f'{result.stability_margin:.6g}',
            'equilibria found (last cold start)': self.cold_start_solutions,
            'equilibrium count complete (last cold start)': self.cold_start_complete,
            'energy gap to the next equilibrium (J, last cold start)':
                f'{self.cold_start_gap:.6g}',
            'branch watch: followed equilibrium above the lowest (J)':
                f'{result.branch_excess:.6g}',
        }
