"""lm_comparison: the Levenberg-Marquardt baseline on the same inputs, and the comparison.

    ros2 run cdpr_fk_ros lm_comparison --ros-args --params-file config/paper_robot.yaml

Runs LM on every JointState (its own process, in parallel with fk_node) and publishes
``lm/pose``, ``lm/tensions``, ``lm/solve_info``. When fk_node's ``pose`` and the simulator's
``ground_truth/pose`` are present, it pairs them by stamp and publishes
``comparison/errors`` (Float64MultiArray, label below), and writes the comparison report
(as ``python -m cdpr_fk_ros.report`` does) into ``report_dir`` when ``path_complete``
arrives and at shutdown.
"""

import sys

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterDescriptor
from std_msgs.msg import Float64MultiArray, UInt32

from ..estimator import SolveResult
from ..path import GroundTruthPath
from ..report import format_table, write_report
from .conversions import array_msg, msg_to_pose, stamp_ns
from .estimator_node import EstimatorNode, OUTPUT_QOS
from .runner import run_node

ERRORS_LABEL = ('ufknn_position_m,ufknn_orientation_rad,ufknn_tension_N,'
                'lm_position_m,lm_orientation_rad,lm_tension_N,ufknn_solve_time_s,'
                'lm_solve_time_s')


class LMComparison(EstimatorNode):
    """LM baseline node that also compares fk_node's output with the ground truth."""

    def __init__(self, **kwargs):
        super().__init__('lm_comparison', 'lm', 'lm/', **kwargs)
        self.report_dir = self.declare_parameter('report_dir', 'cdpr_fk_report', (
            ParameterDescriptor(description='where the comparison report is written; '
                                            'empty: nowhere'))).value
        self.max_records = self.declare_parameter('report_max_waypoints', 10000, (
            ParameterDescriptor(description='waypoints kept for the report (the newest); '
                                            'bounds memory on endless streams',
                                read_only=True))).value
        self.records = {}          # stamp ns -> dict of what has arrived for that waypoint
        self._truth_stamp = self._fk_stamp = None
        self.errors_pub = self.create_publisher(Float64MultiArray, 'comparison/errors',
                                                OUTPUT_QOS)
        self.create_subscription(PoseStamped, 'ground_truth/pose', self._on_truth_pose, 100)
        self.create_subscription(Float64MultiArray, 'ground_truth/tensions',
                                 self._on_truth_tensions, 100)
        self.create_subscription(
            Float64MultiArray, 'ground_truth/exit_tensions',
            lambda msg: self._on_tensions(msg, self._truth_stamp, 'truth_exit'), 100)
        self.create_subscription(PoseStamped, 'pose', self._on_fk_pose, 100)
        self.create_subscription(Float64MultiArray, 'tensions', self._on_fk_tensions, 100)
        self.create_subscription(
            Float64MultiArray, 'exit_tensions',
            lambda msg: self._on_tensions(msg, self._fk_stamp, 'fk_exit'), 100)
        self.create_subscription(Float64MultiArray, 'solve_info', self._on_fk_info, 100)
        self.create_subscription(UInt32, 'path_complete', self._on_path_complete, 10)
        self.report_rows = None

    def _record(self, stamp):
        record = self.records.get(stamp)
        if record is None:
            record = self.records[stamp] = {}
            while len(self.records) > self.max_records:
                del self.records[next(iter(self.records))]
        return record

    def _on_truth_pose(self, msg):
        self._truth_stamp = stamp_ns(msg.header.stamp)
        self._record(self._truth_stamp)['truth_pose'] = msg_to_pose(msg)

    def _on_truth_tensions(self, msg):
        # Published right after the pose of the same waypoint.
        self._on_tensions(msg, self._truth_stamp, 'truth_tensions')

    def _on_tensions(self, msg, stamp, key):
        """Tensions of the pose received last (their publisher sends them right after)."""
        if stamp is not None:
            self._record(stamp)[key] = np.array(msg.data)
            self._compare(stamp)

    def _on_fk_pose(self, msg):
        self._fk_stamp = stamp_ns(msg.header.stamp)
        self._record(self._fk_stamp)['fk_pose'] = msg_to_pose(msg)

    def _on_fk_tensions(self, msg):
        self._on_tensions(msg, self._fk_stamp, 'fk_tensions')

    def _on_fk_info(self, msg):
        stamp = int(msg.data[0]) * 1_000_000_000 + int(msg.data[1])
        self._record(stamp)['fk_info'] = np.array(msg.data[2:])
        self._compare(stamp)

    def on_solved(self, stamp, lengths, wrench, result):
        record = self._record(stamp)
        record.update(lengths=lengths, wrench=wrench, lm=result)
        self._compare(stamp)

    def _compare(self, stamp):
        record = self.records.get(stamp, {})
        keys = ('truth_pose', 'truth_tensions', 'truth_exit', 'fk_pose', 'fk_tensions',
                'fk_exit', 'fk_info', 'lm')
        if record.get('published') or not all(k in record for k in keys):
            return
        record['published'] = True
        truth, lm = record['truth_pose'], record['lm']
        errors = []
        for pose, tensions in ((record['fk_pose'], record['fk_tensions']),
                               (lm.pose, lm.tensions)):
            errors += [np.linalg.norm(pose[:3] - truth[:3]),
                       np.abs(pose[3:] - truth[3:]).max(),
                       np.abs(tensions - record['truth_tensions']).max()]
        errors += [record['fk_info'][0], lm.solve_time]
        self.errors_pub.publish(array_msg(errors, ERRORS_LABEL))

    def complete_records(self):
        """Waypoints with everything, in stamp order."""
        return [self.records[s] for s in sorted(self.records)
                if self.records[s].get('published')]

    def write_report(self, out_dir=None):
        """Write the report of the waypoints compared so far; return the summary rows."""
        out_dir = out_dir or self.report_dir
        records = self.complete_records()
        if not out_dir or not records:
            return None
        path = GroundTruthPath(
            poses=np.array([r['truth_pose'] for r in records]),
            tensions=np.array([r['truth_tensions'] for r in records]),
            lengths=np.array([r['lengths'] for r in records]),
            wrenches=np.array([r['wrench'] for r in records]),
            exit_tensions=np.array([r['truth_exit'] for r in records]))
        fk = [SolveResult(r['fk_pose'], r['fk_tensions'], float(r['fk_info'][2]),
                          int(r['fk_info'][1]), bool(r['fk_info'][3]), float(r['fk_info'][0]),
                          exit_tensions=r['fk_exit'])
              for r in records]
        lm = [r['lm'] for r in records]
        self.report_rows = write_report(out_dir, self.robot, path, {'ufknn': fk, 'lm': lm},
                                        'Measured on ROS messages, fk_node and lm_comparison.')
        self.get_logger().info(f'comparison of {len(records)} waypoints written to {out_dir}')
        return self.report_rows

    def _on_path_complete(self, msg):
        self.write_report()


def main(args=None):
    def finish(node):
        rows = node.write_report()
        if rows:
            print(format_table(rows))
    return run_node(LMComparison, args, on_shutdown=finish)


if __name__ == '__main__':
    sys.exit(main())
