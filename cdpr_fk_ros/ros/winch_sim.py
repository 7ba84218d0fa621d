"""winch_sim: plays a ground-truth spiral as winch encoders and a wrench sensor would.

    ros2 run cdpr_fk_ros winch_sim --ros-args --params-file config/paper_robot.yaml
    ros2 run cdpr_fk_ros winch_sim --ros-args --params-file config/paper_robot.yaml \
        -p path_file:=PATH.csv

With ``path_file`` it plays a bench input CSV with ground-truth columns instead (for
example one written by ``python -m cdpr_fk_ros.path --random N --slack 1``).

Publishes, at ``rate`` Hz and with one stamp per waypoint: ``joint_states``
(sensor_msgs/JointState, name = robot.cable_names, position = actuated lengths, m),
``wrench`` (geometry_msgs/WrenchStamped, external wrench on the platform, base frame),
``ground_truth/pose``, ``ground_truth/tensions`` and ``ground_truth/exit_tensions`` (N; for a
catenary robot the sagging robot's, from its inverse kinematics); after the last waypoint of a path
played once, ``path_complete`` (std_msgs/UInt32: number of waypoints).
"""

import sys

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from geometry_msgs.msg import WrenchStamped
from std_msgs.msg import Float64MultiArray, UInt32
from rclpy.node import Node

from ..csvio import read_path_csv
from ..path import GroundTruthPath, PAPER_SPIRAL, default_tensions, ground_truth_path, spiral
from .conversions import array_msg, pose_to_msg, wrench_to_msg
from .estimator_node import declare_robot
from .runner import run_node

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                 reliability=ReliabilityPolicy.RELIABLE)


class WinchSim(Node):
    """Simulated winches and wrench sensor along the paper's spiral."""

    def __init__(self, **kwargs):
        super().__init__('winch_sim', **kwargs)
        self.robot = declare_robot(self)

        def declare(name, default, description, **limits):
            return self.declare_parameter(name, default, ParameterDescriptor(
                description=description, read_only=True, **limits)).value

        positive = [FloatingPointRange(from_value=1e-3, to_value=1e5)]
        center = declare('spiral.center', list(PAPER_SPIRAL['center']), 'axis x, y, m')
        radius = declare('spiral.radius', PAPER_SPIRAL['radius'], 'm')
        z_start = declare('spiral.z_start', PAPER_SPIRAL['z_start'], 'first height, m')
        z_end = declare('spiral.z_end', PAPER_SPIRAL['z_end'], 'last height, m')
        turns = declare('spiral.turns', PAPER_SPIRAL['turns'], 'turns')
        waypoints = declare('spiral.waypoints', PAPER_SPIRAL['waypoints'], 'waypoints',
                            integer_range=[IntegerRange(from_value=1, to_value=10 ** 7,
                                                        step=1)])
        orientation = declare('spiral.orientation', list(PAPER_SPIRAL['orientation']),
                              'roll, pitch, yaw, rad')
        tensions = declare('spiral.tensions', [0.0], 'fixed tensions, N, one per cable; '
                           '[0.0]: the paper\'s for 4 cables, 1.4 m_E g / m otherwise')
        self.rate = declare('rate', 50.0, 'waypoints per second, Hz',
                            floating_point_range=positive)
        self.loop = declare('loop', False, 'play the path again and again')
        self.noise = declare('length_noise', 0.0, 'std of Gaussian noise added to lengths, m',
                             floating_point_range=[FloatingPointRange(from_value=0.0,
                                                                      to_value=1.0)])
        self.wait_for = declare('wait_for_subscribers', 0,
                                'start once joint_states has this many subscribers')
        self.base_frame = declare('base_frame', 'cdpr_base', 'frame_id of the messages')
        path_file = declare('path_file', '', 'bench input CSV with ground truth to play '
                            'instead of the spiral; empty: the spiral')
        if path_file:
            self.path = self._read_path(path_file)
        else:
            tensions = np.array(tensions, dtype=float)
            if tensions.shape == (1,) and tensions[0] == 0.0:
                tensions = default_tensions(self.robot)
            if tensions.shape != (self.robot.m,):
                raise ValueError(f'spiral.tensions needs {self.robot.m} values, got '
                                 f'{tensions.tolist()}')
            self.path = ground_truth_path(self.robot, spiral(center, radius, z_start, z_end,
                                                             turns, waypoints, orientation),
                                          tensions)
        self.rng = np.random.default_rng(0)
        self.index = 0
        self.done = False
        self.joint_pub = self.create_publisher(JointState, 'joint_states', QOS)
        self.wrench_pub = self.create_publisher(WrenchStamped, 'wrench', QOS)
        self.pose_pub = self.create_publisher(PoseStamped, 'ground_truth/pose', QOS)
        self.tensions_pub = self.create_publisher(Float64MultiArray, 'ground_truth/tensions',
                                                  QOS)
        self.exit_tensions_pub = self.create_publisher(
            Float64MultiArray, 'ground_truth/exit_tensions', QOS)
        self.complete_pub = self.create_publisher(UInt32, 'path_complete', QOS)
        self.start = None
        self.timer = self.create_timer(1.0 / self.rate, self._tick)

    def _read_path(self, filename):
        """The path of a bench input CSV; every row must be complete, with ground truth."""
        rows = read_path_csv(filename, self.robot.m)
        bad = next((row.error for row in rows if row.error), None)
        if bad or not rows or any(row.truth is None for row in rows):
            raise ValueError(f'path_file {filename}: '
                             f'{bad or "needs rows with every ground-truth column"}')
        truth = np.array([row.truth for row in rows])
        return GroundTruthPath(truth[:, :6], truth[:, 6:], np.array([r.lengths for r in rows]),
                               np.array([r.wrench for r in rows]),
                               np.array([r.exit_truth for r in rows]))

    def _tick(self):
        if self.done:
            return
        if self.start is None:
            if self.joint_pub.get_subscription_count() < self.wait_for:
                return
            self.start = self.get_clock().now()
        i = self.index % len(self.path)
        # Stamps advance by exactly 1 / rate per waypoint: repeatable pairing downstream.
        stamp = (self.start + Duration(nanoseconds=int(round(self.index * 1e9 / self.rate)))
                 ).to_msg()
        lengths = self.path.lengths[i]
        if self.noise > 0:
            lengths = lengths + self.rng.normal(0.0, self.noise, lengths.shape)
        joints = JointState(name=list(self.robot.cable_names),
                            position=[float(v) for v in lengths])
        joints.header.stamp = stamp
        joints.header.frame_id = self.base_frame
        self.wrench_pub.publish(wrench_to_msg(self.path.wrenches[i], stamp, self.base_frame))
        self.joint_pub.publish(joints)
        self.pose_pub.publish(pose_to_msg(self.path.poses[i], stamp, self.base_frame))
        names = ','.join(self.robot.cable_names)
        self.tensions_pub.publish(array_msg(self.path.tensions[i], names))
        self.exit_tensions_pub.publish(array_msg(self.path.exit_tensions[i], names))
        self.index += 1
        if self.index == len(self.path) and not self.loop:
            self.done = True
            self.complete_pub.publish(UInt32(data=len(self.path)))
            self.get_logger().info(f'path of {len(self.path)} waypoints played')


def main(args=None):
    return run_node(WinchSim, args)


if __name__ == '__main__':
    sys.exit(main())
