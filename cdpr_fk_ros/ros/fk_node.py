"""fk_node: warm-started UFKNN forward geometrico-static estimation on every JointState.

    ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/paper_robot.yaml

See :mod:`cdpr_fk_ros.ros.contract` for topics, parameters and QoS, and
:mod:`cdpr_fk_ros.ros.estimator_node` for what happens per message.
"""

import sys
from typing import Any

from .estimator_node import EstimatorNode
from .runner import run_node


class FKNode(EstimatorNode):
    """The package's estimator node (default method ``ufknn``)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('fk_node', 'ufknn', '', **kwargs)


def main(args: list[str] | None = None) -> int:
    return run_node(FKNode, args, on_shutdown=lambda node: node.save_weights())


if __name__ == '__main__':
    sys.exit(main())
