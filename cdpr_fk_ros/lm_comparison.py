"""lm_comparison and comparison: the comparison recorder with its report, as programs.

    ros2 run cdpr_fk_ros lm_comparison --ros-args --params-file config/paper_robot.yaml
    ros2 run cdpr_fk_ros comparison --ros-args --params-file config/paper_robot.yaml

``lm_comparison`` (:func:`main`) runs :class:`~cdpr_fk_ros.ros.lm_node.LMNode` (LM on every
JointState, in parallel with fk_node, outputs under ``lm/``) and
:class:`~cdpr_fk_ros.ros.comparison.Comparison` (both estimators against the ground truth,
by stamp) in one executor; ``comparison`` (:func:`comparison_main`) runs the comparison
alone (``lm_node`` then runs on its own). Both give the comparison the report writer
(:func:`cdpr_fk_ros.report.write_report`): it writes the report into ``report_dir`` when
``path_complete`` arrives, and at shutdown the program writes it and prints its summary
table. Programs, not nodes: they live with the tools, so that ``cdpr_fk_ros.ros`` imports
none of them.
"""

import sys

from .report import format_table, write_report
from .ros.comparison import Comparison
from .ros.lm_node import LMNode
from .ros.runner import run_node


def _print_report(comparison):
    rows = comparison.write_report()
    if rows:
        print(format_table(rows))


def main(args=None):
    """lm_node and the comparison in one process."""
    return run_node(lambda: [LMNode(), Comparison(report=write_report)], args,
                    on_shutdown=lambda nodes: _print_report(nodes[1]))


def comparison_main(args=None):
    """The comparison alone."""
    return run_node(lambda: Comparison(report=write_report), args, on_shutdown=_print_report)


if __name__ == '__main__':
    sys.exit(main())
