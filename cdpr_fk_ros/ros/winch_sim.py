"""winch_sim: plays a ground-truth spiral as winch encoders and a wrench sensor would.

    ros2 run cdpr_fk_ros winch_sim --ros-args --params-file config/paper_robot.yaml
    ros2 run cdpr_fk_ros winch_sim --ros-args --params-file config/paper_robot.yaml \
        -p path_file:=PATH.csv

With ``path_file`` it plays a bench input CSV with ground-truth columns instead (for
example one written by ``python -m cdpr_fk_ros.path --random N --slack 1``).

Publishes, at ``rate`` Hz and with one stamp per waypoint (topics and QoS in
:mod:`cdpr_fk_ros.ros.contract`): ``joint_states`` (sensor_msgs/JointState, name =
robot.cable_names, position = encoder readings: actuated lengths less robot.length_offsets,
m), ``wrench`` (geometry_msgs/WrenchStamped,
the wrench on the platform at P, base frame: with the weight's force unless
``wrench_includes_weight`` is false, as it must be for a centre of mass away from P), and
the ground truth laid out as an estimator's outputs: ``ground_truth/pose``,
``ground_truth/cable_tensions`` and
``ground_truth/cable_exit_tensions`` (JointState effort, N; for a catenary robot the sagging
robot's, from its inverse kinematics); after the last waypoint of a path played once,
``path_complete`` (std_msgs/UInt32: number of waypoints).

A ``path_file`` with sensor columns (``python -m cdpr_fk_ros.path --sensors
imu,loads,swivels``, :mod:`cdpr_fk_ros.csvio`, read by :mod:`cdpr_fk_ros.pathfile`) is also
played as those sensors, each row with its JointState's stamp: ``imu`` (sensor_msgs/Imu:
orientation, the covariances' diagonals from ``noise.orientation_stddev``,
``noise.angular_velocity_stddev`` and ``noise.acceleration_stddev``, angular velocity, linear
acceleration = the specific force; ``frame_id`` = ``imu_frame``), ``cable_loads`` (JointState,
``effort`` = loads, N, names = the cable names) and ``swivel_encoders`` (JointState,
``position`` = swivel angles, rad, names = ``robot.swivel_names``); ``publish_imu``,
``publish_loads`` and ``publish_swivels`` turn them off. A timed path (a ``time`` column:
``path --moving``) is stamped by its times (plus a whole path's duration per pass) rather
than by 1 / ``rate``; ``rate`` still sets how fast it is played (1 / its time step: real
time).
"""

from __future__ import annotations

import sys
from typing import Any, cast

from geometry_msgs.msg import PoseStamped, WrenchStamped
import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.time import Time
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import UInt32

from ..kinematics import (actuated_from_readings, check_weight_convention,
                          readings_from_actuated, wrench_input)
from ..pathfile import read_path_csv, read_sensor_columns, SensorColumns
from ..trajectory import GroundTruthPath, default_tensions, ground_truth_path, spiral
from ..typing_ import FloatArray
from . import contract
from .conversions import imu_to_msg, pose_to_msg, wrench_to_msg
from .runner import run_node


class WinchSim(Node):
    """Simulated winches and wrench sensor along the reference spiral (trajectory.PAPER_SPIRAL)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('winch_sim', **contract.node_options(kwargs))
        self.robot, _ = contract.declare_robot(self, contract.take_overrides(self))
        p = contract.declare(self, contract.SIMULATOR_PARAMETERS)
        self.rate, self.loop, self.noise = p['rate'], p['loop'], p['length_noise']
        self.wait_for, self.base_frame = p['wait_for_subscribers'], p['base_frame']
        self.includes_weight = p['wrench_includes_weight']
        check_weight_convention(self.robot, self.includes_weight)
        self.sensors = contract.declare_sensors(self, self.robot)
        self.imu_frame = p['imu_frame']
        path_file, tensions = p['path_file'], p['spiral.tensions']
        self.columns = SensorColumns()
        if path_file:
            self.path = self._read_path(path_file)
            self.columns = read_sensor_columns(path_file, self.robot.m)
        else:
            tensions = np.array(tensions, dtype=float)
            if tensions.shape == (1,) and tensions[0] == 0.0:
                tensions = default_tensions(self.robot)
            if tensions.shape != (self.robot.m,):
                raise ValueError(f'spiral.tensions needs {self.robot.m} values, got '
                                 f'{tensions.tolist()}')
            self.path = ground_truth_path(self.robot, spiral(
                p['spiral.center'], p['spiral.radius'], p['spiral.z_start'], p['spiral.z_end'],
                p['spiral.turns'], p['spiral.waypoints'], p['spiral.orientation']), tensions)
        self.rng = np.random.default_rng(0)
        self.index = 0
        self.done = False

        def publisher(kind: Any, topic: str) -> Publisher:
            return self.create_publisher(kind, topic, contract.SIMULATOR_QOS)
        truth = contract.GROUND_TRUTH
        self.joint_pub = publisher(JointState, contract.JOINT_STATES)
        self.wrench_pub = publisher(WrenchStamped, contract.WRENCH)
        self.pose_pub = publisher(PoseStamped, truth + contract.POSE)
        self.tensions_pub = publisher(JointState, truth + contract.CABLE_TENSIONS)
        self.exit_tensions_pub = publisher(JointState, truth + contract.CABLE_EXIT_TENSIONS)
        self.complete_pub = publisher(UInt32, contract.PATH_COMPLETE)
        columns = self.columns
        has_imu = columns.imu_quaternion is not None and \
            columns.angular_velocity is not None and columns.specific_force is not None
        self.imu_pub = publisher(Imu, contract.IMU) if p['publish_imu'] and has_imu else None
        self.loads_pub = publisher(JointState, contract.CABLE_LOADS) \
            if p['publish_loads'] and columns.loads is not None else None
        self.swivel_pub = publisher(JointState, contract.SWIVEL_ENCODERS) \
            if p['publish_swivels'] and columns.swivels is not None else None
        self.start: Time | None = None
        self.timer = self.create_timer(1.0 / self.rate, self._tick)

    def _read_path(self, filename: str) -> GroundTruthPath:
        """The path of a bench input CSV; every row must be complete, with ground truth."""
        rows = read_path_csv(filename, self.robot.m)
        bad = next((row.error for row in rows if row.error), None)
        if bad or not rows or any(row.truth is None for row in rows):
            raise ValueError(f'path_file {filename}: '
                             f'{bad or "needs rows with every ground-truth column"}')
        truth = np.array([row.truth for row in rows])
        return GroundTruthPath(truth[:, :6], truth[:, 6:],
                               actuated_from_readings(self.robot, [r.lengths for r in rows]),
                               np.array([wrench_input(self.robot, r.wrench,
                                                      self.includes_weight) for r in rows]),
                               np.array([r.exit_truth for r in rows]))

    def _tick(self) -> None:
        if self.done:
            return
        if self.start is None:
            if self.joint_pub.get_subscription_count() < self.wait_for:
                return
            self.start = self.get_clock().now()
        i = self.index % len(self.path)
        stamp = (self.start + Duration(nanoseconds=self._offset_ns(self.index))).to_msg()
        lengths = readings_from_actuated(self.robot, self.path.lengths[i])
        if self.noise > 0:
            lengths = lengths + self.rng.normal(0.0, self.noise, lengths.shape)
        joints = JointState(name=list(self.robot.cable_names),
                            position=[float(v) for v in lengths])
        joints.header.stamp = stamp
        joints.header.frame_id = self.base_frame
        wrench = self.path.wrenches[i]
        if not self.includes_weight:
            wrench = wrench - self.robot.gravity_wrench()
        self.wrench_pub.publish(wrench_to_msg(wrench, stamp, self.base_frame))
        # Like the wrench, before the JointState: a node that pairs at the JointState has
        # them.
        self._publish_sensors(i, joints.header)
        self.joint_pub.publish(joints)
        self.pose_pub.publish(pose_to_msg(self.path.poses[i], stamp, self.base_frame))
        for pub, values in ((self.tensions_pub, self.path.tensions[i]),
                            (self.exit_tensions_pub, self.path.exit_tensions[i])):
            msg = JointState(name=list(self.robot.cable_names), effort=values.tolist())
            msg.header = joints.header
            pub.publish(msg)
        self.index += 1
        if self.index == len(self.path) and not self.loop:
            self.done = True
            self.complete_pub.publish(UInt32(data=len(self.path)))
            self.get_logger().info(f'path of {len(self.path)} waypoints played')

    def _offset_ns(self, index: int) -> int:
        """The stamp of the index-th waypoint played, ns after the start: exactly index /
        rate (repeatable pairing downstream), or a timed path's own times."""
        times = self.columns.time
        if times is None:
            return int(round(index * 1e9 / self.rate))
        count = len(times)
        step = (times[-1] - times[0]) / (count - 1) if count > 1 else 1.0 / self.rate
        passes, i = divmod(index, count)
        return int(round((passes * (times[-1] - times[0] + step) + times[i] - times[0]) * 1e9))

    def _publish_sensors(self, i: int, header: Any) -> None:
        """Row i's sensor columns, stamped as its JointState."""
        # A sensor's publisher exists only when the path file has its columns.
        columns, sensors = self.columns, self.sensors
        if self.imu_pub is not None:
            self.imu_pub.publish(imu_to_msg(
                cast(FloatArray, columns.imu_quaternion)[i],
                cast(FloatArray, columns.angular_velocity)[i],
                cast(FloatArray, columns.specific_force)[i],
                (sensors.orientation_stddev, sensors.angular_velocity_stddev,
                 sensors.acceleration_stddev),
                header.stamp, self.imu_frame))
        if self.loads_pub is not None:
            msg = JointState(name=list(self.robot.cable_names),
                             effort=[float(v) for v in cast(FloatArray, columns.loads)[i]])
            msg.header = header
            self.loads_pub.publish(msg)
        if self.swivel_pub is not None:
            msg = JointState(name=list(sensors.swivel_names),
                             position=[float(v) for v in cast(FloatArray, columns.swivels)[i]])
            msg.header = header
            self.swivel_pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    return run_node(WinchSim, args)


if __name__ == '__main__':
    sys.exit(main())
