"""lm_node: the Levenberg-Marquardt baseline on the same inputs, outputs under ``lm/``.

    ros2 run cdpr_fk_ros lm_node --ros-args --params-file config/paper_robot.yaml

The estimator node of :mod:`cdpr_fk_ros.ros.estimator_node` with ``estimator.method`` lm:
``lm/pose``, ``lm/cable_tensions``, ``lm/solve_info`` and the rest of
:mod:`cdpr_fk_ros.ros.contract`'s outputs.
"""

import sys
from typing import Any

from .estimator_node import EstimatorNode
from .runner import run_node


class LMNode(EstimatorNode):
    """The baseline estimator node (default method ``lm``)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('lm_node', 'lm', 'lm/', **kwargs)


def main(args: list[str] | None = None) -> int:
    return run_node(LMNode, args)


if __name__ == '__main__':
    sys.exit(main())
