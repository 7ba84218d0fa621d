"""lm_comparison: the LM baseline and the comparison recorder, in one process.

    ros2 run cdpr_fk_ros lm_comparison --ros-args --params-file config/paper_robot.yaml

Runs :class:`~cdpr_fk_ros.ros.lm_node.LMNode` (LM on every JointState, in parallel with
fk_node, outputs under ``lm/``) and :class:`~cdpr_fk_ros.ros.comparison.Comparison`
(both estimators against the ground truth, by stamp) in one executor; at shutdown it
writes the report and prints its summary table. Each also runs alone: ``lm_node``, or
``python -m cdpr_fk_ros.ros.comparison``.
"""

import sys

from ..report import format_table
from .comparison import Comparison
from .lm_node import LMNode
from .runner import run_node


def main(args=None):
    def finish(nodes):
        rows = nodes[1].write_report()
        if rows:
            print(format_table(rows))
    return run_node(lambda: [LMNode(), Comparison()], args, on_shutdown=finish)


if __name__ == '__main__':
    sys.exit(main())
