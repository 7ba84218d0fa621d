"""The ROS side of an estimator: parameters, inputs, pairing, checks, outputs, diagnostics.

``fk_node`` (UFKNN) and ``lm_comparison`` (Levenberg-Marquardt) are this node with another
method and output prefix. Per message: convert, check, call the core, publish. Nothing here
does numerics.

Inputs (best effort, keep-last ``input_depth``): ``joint_states`` (cable lengths by name, m)
and ``wrench`` (external wrench on the platform at P, base frame, N and N m). Outputs
(reliable, depth 10): ``<prefix>pose``, ``<prefix>tensions`` (at the platform),
``<prefix>exit_tensions`` (at the exit points: equal for straight cables, larger by a
sagging cable's weight), ``<prefix>solve_info``,
``markers`` and ``/diagnostics``. A message that is rejected, or whose solve does not
converge, publishes no pose: it is counted, logged (throttled) and shown in diagnostics,
and ``solve_info`` carries converged = 0 for a failed solve. A slack cable's tension is
0 N; diagnostics name the slack cables, give the stability margin and WARN while the last
cold start found more than one stable equilibrium (the lowest in energy is followed).
"""

import collections
import math
import os
import re
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, WrenchStamped
import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from ..kinematics import rotation_matrix
from ..methods import METHODS, SETTINGS, make_estimator
from ..robot import ROBOT_KEYS, robot_from_parameters
from .conversions import (array_msg, JointStateReader, msg_to_wrench, pose_to_msg,
                          stamp_ns)
from .pairing import WrenchPairing

WRENCH_SOURCES = ('stamped', 'latest', 'gravity')
_NUMBERS = re.compile(r'[-+]?[0-9][0-9.e+-]*|nan|inf')
#: solve_info fields: stability_margin in N/m (NaN when not computed); solutions, the
#: stable plausible equilibria found (a cold start's count; 1 for a warm start).
SOLVE_INFO_LABEL = ('stamp_sec,stamp_nanosec,solve_time_s,iterations,loss,converged,'
                    'stability_margin,solutions')


def input_qos(depth):
    """Best effort keep-last: matches reliable and best-effort publishers alike."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


OUTPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE)


def declare_robot(node):
    """Declare the read-only ``robot.*`` parameters and build the Robot from them.

    Raises
    ------
    RobotDescriptionError
        Naming the key and value, when the parameters do not describe a robot.
    """
    # rclpy ignores an override nobody declares: a misspelt robot key would fall back to
    # its default unseen. Hand every robot.* override to the loader, which refuses it.
    values = {key: None for key in getattr(node, '_parameter_overrides', {})
              if key.startswith('robot.') and key not in ROBOT_KEYS}
    for key, (_, description) in ROBOT_KEYS.items():
        descriptor = ParameterDescriptor(description=description,
                                         read_only=True, dynamic_typing=True)
        value = node.declare_parameter(key, None, descriptor).value
        if value is not None:
            # Arrays come back as array.array or list: the validation takes lists.
            values[key] = value if isinstance(value, (str, bool, int, float)) else list(value)
    return robot_from_parameters(values)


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

    def __init__(self, name, default_method, prefix='', **kwargs):
        super().__init__(name, **kwargs)
        self.robot = declare_robot(self)
        self.prefix = prefix
        method = self.declare_parameter('estimator.method', default_method, ParameterDescriptor(
            description=f'solver: {", ".join(METHODS)}', read_only=True)).value
        settings = {}
        for key, (default, _) in SETTINGS.items():
            # Typed by settings_from_parameters (which takes 50 for 50.0), not by rclpy.
            descriptor = ParameterDescriptor(description=f'see cdpr_fk_ros.methods; default '
                                             f'{default}', read_only=True, dynamic_typing=True)
            settings[key] = self.declare_parameter(key, default, descriptor).value
        self.estimator = make_estimator(method, self.robot, settings)
        self.base_frame = self.declare_parameter('base_frame', 'cdpr_base', ParameterDescriptor(
            description='frame_id of the published pose (the base frame F_b)',
            read_only=True)).value
        depth = self.declare_parameter('input_depth', 1000, ParameterDescriptor(
            description='keep-last depth of the input subscriptions (1 s at 1 kHz)',
            integer_range=[IntegerRange(from_value=1, to_value=10000, step=1)],
            read_only=True)).value
        self.declare_parameter('wrench_source', 'stamped', ParameterDescriptor(
            description='stamped: the wrench with the JointState stamp; latest: the newest '
                        'wrench; gravity: no wrench sensor, gravity alone'))
        self.declare_parameter('stamp_tolerance', 1e-4, ParameterDescriptor(
            description='largest |wrench stamp - joint_states stamp| to pair them, s',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=10.0)]))
        self.declare_parameter('wrench_timeout', 0.5, ParameterDescriptor(
            description='a wrench older than this is not used; a JointState waits at most '
                        'this for its wrench, s',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=60.0)]))
        self.weights_file = self.declare_parameter('weights_file', '', ParameterDescriptor(
            description='ufknn: learned weights (.npz), loaded at start if present and saved '
                        'at shutdown; empty: none', read_only=True)).value
        period = self.declare_parameter('marker_period', 0.1, ParameterDescriptor(
            description='least time between two markers messages, s; 0: no markers',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=60.0)],
            read_only=True)).value
        # Read on every message: kept here, updated by _on_set_parameters.
        self.wrench_source = self.get_parameter('wrench_source').value
        self._check_wrench_source(self.wrench_source)
        self.stamp_tolerance = self.get_parameter('stamp_tolerance').value
        self.wrench_timeout = self.get_parameter('wrench_timeout').value
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._load_weights()

        self.reader = JointStateReader(self.robot.cable_names)
        # Waiting JointStates carry (header stamp, lengths, arrival monotonic time).
        self.pairing = WrenchPairing(depth)
        self.last_stamp = None
        self.newest_stamp = 0
        self.counts = collections.Counter()
        self.last_rejection = ''
        self.last_result = None
        self.cold_start_solutions = 0
        self.solve_times = collections.deque(maxlen=1000)
        self.answered_times = collections.deque(maxlen=1000)
        self._last_marker = 0.0
        self._last_warning = {}
        self.pose_pub = self.create_publisher(PoseStamped, prefix + 'pose', OUTPUT_QOS)
        self.tensions_pub = self.create_publisher(Float64MultiArray, prefix + 'tensions',
                                                  OUTPUT_QOS)
        self.exit_tensions_pub = self.create_publisher(
            Float64MultiArray, prefix + 'exit_tensions', OUTPUT_QOS)
        self.info_pub = self.create_publisher(Float64MultiArray, prefix + 'solve_info',
                                              OUTPUT_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, 'markers', OUTPUT_QOS) \
            if period > 0 else None
        self.marker_period = period
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics',
                                                     OUTPUT_QOS)
        self.create_subscription(JointState, 'joint_states', self._on_joint_state,
                                 input_qos(depth))
        self.create_subscription(WrenchStamped, 'wrench', self._on_wrench, input_qos(depth))
        self.create_timer(1.0, self._publish_diagnostics)
        self.create_timer(0.05, self._expire)

        self.get_logger().info(
            f'{method} estimator for {self.robot.m} cables {list(self.robot.cable_names)}; '
            f'wrench source {self.wrench_source}')

    # -- parameters -------------------------------------------------------------------

    @staticmethod
    def _check_wrench_source(value):
        if value not in WRENCH_SOURCES:
            raise ValueError(f'wrench_source must be one of {", ".join(WRENCH_SOURCES)}, '
                             f'got {value!r}')

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == 'wrench_source':
                try:
                    self._check_wrench_source(parameter.value)
                except ValueError as error:
                    return SetParametersResult(successful=False, reason=str(error))
        for parameter in parameters:
            if parameter.name in ('wrench_source', 'stamp_tolerance', 'wrench_timeout'):
                setattr(self, parameter.name, parameter.value)
        return SetParametersResult(successful=True)

    def _load_weights(self):
        if not self.weights_file or not hasattr(self.estimator, 'load'):
            return
        if os.path.exists(self.weights_file):
            try:
                self.estimator.load(self.weights_file)
                self.get_logger().info(f'loaded learned weights from {self.weights_file}')
            except (OSError, KeyError, ValueError) as error:
                self.get_logger().warning(f'ignoring weights file: {error}')

    def save_weights(self):
        """Save the learned weights to ``weights_file`` (ufknn, when set and trained)."""
        if self.weights_file and getattr(self.estimator, 'trained', False):
            self.estimator.save(self.weights_file)
            self.get_logger().info(f'saved learned weights to {self.weights_file}')

    # -- inputs -----------------------------------------------------------------------

    def _reject(self, kind, message):
        """Count (by kind) and log a JointState that gets no pose."""
        self.counts['rejected'] += 1
        self.counts['rejected.' + kind] += 1
        self.last_rejection = message
        self._warn(message)

    def _warn(self, message):
        """Log a warning at most once a second for each kind of problem."""
        key = _NUMBERS.sub('#', message)
        now = time.monotonic()
        if now - self._last_warning.get(key, -math.inf) >= 1.0:
            self._last_warning[key] = now
            self.get_logger().warning(message)

    def _on_wrench(self, msg):
        wrench = msg_to_wrench(msg)
        if not np.isfinite(wrench).all():
            self.counts['wrench rejected'] += 1
            self.last_rejection = f'wrench rejected: not finite {wrench.tolist()}'
            self._warn(self.last_rejection)
            return
        stamp = stamp_ns(msg.header.stamp)
        self.newest_stamp = max(self.newest_stamp, stamp)
        for joint_stamp, (header_stamp, lengths, _), match in self.pairing.add_wrench(
                stamp, wrench, self.stamp_tolerance * 1e9):
            self._solve(joint_stamp, header_stamp, lengths, match)
        self._expire()

    def _on_joint_state(self, msg):
        self.counts['received'] += 1
        stamp = stamp_ns(msg.header.stamp)
        if self.last_stamp is not None and stamp <= self.last_stamp:
            what = 'repeats' if stamp == self.last_stamp else 'goes backwards'
            self._reject('stamp', f'joint_states rejected: stamp {stamp * 1e-9:.9f} s {what} '
                         f'(last {self.last_stamp * 1e-9:.9f} s)')
            return
        try:
            lengths = self.reader.lengths(msg)
        except ValueError as error:
            self._reject('names', f'joint_states rejected: {error}')
            return
        self.last_stamp = stamp
        self.newest_stamp = max(self.newest_stamp, stamp)
        source = self.wrench_source
        if source == 'gravity':
            self._solve(stamp, msg.header.stamp, lengths, self.robot.gravity_wrench())
        elif source == 'latest':
            latest = self.pairing.latest()
            if latest is None or stamp - latest[0] > self.wrench_timeout * 1e9:
                self._reject('wrench', 'joint_states rejected: no wrench within '
                             f'wrench_timeout = {self.wrench_timeout:g} s')
                return
            self._solve(stamp, msg.header.stamp, lengths, latest[1])
        else:
            match, dropped = self.pairing.add_joint_state(
                stamp, (msg.header.stamp, lengths, time.monotonic()),
                self.stamp_tolerance * 1e9)
            for old, _ in dropped:
                self._reject('wrench', f'joint_states at {old * 1e-9:.9f} s rejected: no '
                             'wrench with its stamp before input_depth newer messages')
            if match is not None:
                self._solve(stamp, msg.header.stamp, lengths, match)
            self._expire()

    def _expire(self):
        """Reject the JointStates that waited ``wrench_timeout`` for their wrench.

        The wait is measured in stamps (newer messages have come) or in wall time (nothing
        has come), whichever ends first.
        """
        timeout = self.wrench_timeout
        now = time.monotonic()
        for stamp, _ in self.pairing.expire(
                lambda stamp, payload: self.newest_stamp - stamp > timeout * 1e9
                or now - payload[2] > timeout):
            self._reject('wrench', f'joint_states at {stamp * 1e-9:.9f} s rejected: no '
                         f'wrench with its stamp within wrench_timeout = {timeout:g} s')

    # -- solve and publish ------------------------------------------------------------

    def _solve(self, stamp, header_stamp, lengths, wrench):
        result = self.estimator.solve(lengths, wrench)
        if result.input_error:
            self._reject('measurement', f'joint_states rejected: {result.message}')
            return
        self.last_result = result
        if result.recovered:
            self.cold_start_solutions = result.solutions
        self.solve_times.append(result.solve_time)
        self.info_pub.publish(array_msg(
            [header_stamp.sec, header_stamp.nanosec, result.solve_time, result.iterations,
             result.loss, float(result.converged), result.stability_margin,
             float(result.solutions)], SOLVE_INFO_LABEL))
        if not result.converged:
            self.counts['failed'] += 1
            self.counts['rejected'] += 1
            self.last_rejection = f'solve failed: {result.message}'
            self._warn(f'joint_states at {stamp * 1e-9:.9f} s: no pose published, solve '
                       f'failed: {result.message}')
            return
        self.counts['answered'] += 1
        self.answered_times.append(time.monotonic())
        self.pose_pub.publish(pose_to_msg(result.pose, header_stamp, self.base_frame))
        names = ','.join(self.robot.cable_names)
        self.tensions_pub.publish(array_msg(result.tensions, names))
        self.exit_tensions_pub.publish(array_msg(result.exit_tensions, names))
        self.on_solved(stamp, lengths, wrench, result)
        if self.marker_pub is not None and \
                time.monotonic() - self._last_marker >= self.marker_period:
            self._last_marker = time.monotonic()
            self.marker_pub.publish(self._markers(result, header_stamp))

    def on_solved(self, stamp, lengths, wrench, result):
        """Hook for subclasses: called after each published solution."""

    def _markers(self, result, header_stamp):
        rot = rotation_matrix(*result.pose[3:6])
        points = result.pose[:3] + self.robot.attachment_points @ rot.T
        cables = Marker(ns=self.prefix + 'cables', id=0, type=Marker.LINE_LIST,
                        action=Marker.ADD)
        cables.header.frame_id = self.base_frame
        cables.header.stamp = header_stamp
        cables.scale.x = 0.01
        cables.color.r, cables.color.g, cables.color.b, cables.color.a = 0.9, 0.6, 0.1, 1.0
        cables.pose.orientation.w = 1.0
        for a, b in zip(self.robot.exit_points, points):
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

    def _publish_diagnostics(self):
        status = DiagnosticStatus(name=f'{self.get_name()}: forward kinematics',
                                  hardware_id=','.join(self.robot.cable_names))
        result = self.last_result
        if result is None:
            status.level, status.message = DiagnosticStatus.WARN, 'no measurement solved yet'
        elif not result.converged:
            status.level, status.message = DiagnosticStatus.ERROR, self.last_rejection
        elif self.counts['rejected']:
            status.level = DiagnosticStatus.WARN
            status.message = f'rejected {self.counts["rejected"]}: {self.last_rejection}'
        elif self.cold_start_solutions > 1:
            status.level = DiagnosticStatus.WARN
            status.message = (f'{self.cold_start_solutions} stable equilibria fit the last '
                              'cold start: following the lowest in potential energy')
        else:
            status.level, status.message = DiagnosticStatus.OK, 'solving'
        now = time.monotonic()
        rate = sum(1 for t in self.answered_times if now - t <= 1.0)
        values = {
            'method': self.estimator.method,
            'received': self.counts['received'],
            'answered': self.counts['answered'],
            'rejected': self.counts['rejected'],
            'failed solves': self.counts['failed'],
            'rejected bad stamps': self.counts['rejected.stamp'],
            'rejected bad names': self.counts['rejected.names'],
            'rejected no wrench in time': self.counts['rejected.wrench'],
            'wrench messages rejected': self.counts['wrench rejected'],
            'rejected bad lengths or wrench values': self.counts['rejected.measurement'],
            'last rejection': self.last_rejection,
            'output rate (Hz)': rate,
        }
        if result is not None:
            times = np.array(self.solve_times)
            values.update({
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
            })
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(msg)
