"""echo_node: the floor rclpy itself sets. Receives joint_states, publishes an empty pose.

Subscribes ``joint_states`` with rclpy's stock sensor-data QoS and publishes ``pose``
(PoseStamped with the JointState's stamp, reliable, depth 10): no checks, no solve. The
load benchmark runs it next to ``fk_node`` to tell the node's cost from rclpy's.
"""

import sys
from typing import Any

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from .contract import JOINT_STATES, OUTPUT_QOS, POSE
from .runner import run_node


class EchoNode(Node):
    """JointState in, PoseStamped with the same stamp out."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('echo_node', **kwargs)
        self.publisher = self.create_publisher(PoseStamped, POSE, OUTPUT_QOS)
        self.create_subscription(JointState, JOINT_STATES, self._echo,
                                 qos_profile_sensor_data)

    def _echo(self, msg: JointState) -> None:
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.orientation.w = 1.0
        self.publisher.publish(pose)


def main(args: list[str] | None = None) -> int:
    return run_node(EchoNode, args)


if __name__ == '__main__':
    sys.exit(main())
