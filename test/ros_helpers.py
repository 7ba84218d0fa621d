"""Spinning real nodes in the test process, with a context and a domain id of their own."""

import contextlib
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from cdpr_fk_ros.robot import read_parameters_file
from cdpr_fk_ros.ros.conversions import wrench_to_msg


def overrides(path, **extra):
    """parameter_overrides for a node from a parameters file plus keyword settings."""
    values = read_parameters_file(path)
    values.update({k.replace('__', '.'): v for k, v in extra.items()})
    return [Parameter(k, value=v) for k, v in values.items()]


@contextlib.contextmanager
def ros_context(domain_id):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = SingleThreadedExecutor(context=context)
    try:
        yield context, executor
    finally:
        executor.shutdown()
        for node in list(executor.get_nodes()):
            node.destroy_node()
        context.try_shutdown()


def spin_until(executor, condition, timeout):
    """Spin until condition() holds or timeout (s) passes; return condition()."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        executor.spin_once(timeout_sec=0.05)
    return condition()


def waypoint_messages(robot, path, i, stamp):
    """(WrenchStamped, JointState) of waypoint i of a GroundTruthPath, both at ``stamp``."""
    joints = JointState(name=list(robot.cable_names),
                        position=[float(v) for v in path.lengths[i]])
    joints.header.stamp = stamp
    return wrench_to_msg(path.wrenches[i], stamp, 'cdpr_base'), joints
