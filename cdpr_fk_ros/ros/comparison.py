"""comparison: records both estimators and the ground truth by stamp, and reports.

    ros2 run cdpr_fk_ros comparison --ros-args --params-file config/paper_robot.yaml
    ros2 run cdpr_fk_ros lm_comparison --ros-args --params-file config/paper_robot.yaml

Subscribes to the inputs (``joint_states``, ``wrench``), to the simulator's ground truth
(``ground_truth/pose``, ``ground_truth/cable_tensions``, ``ground_truth/cable_exit_tensions``)
and, alike for each estimator of :data:`~cdpr_fk_ros.ros.contract.PREFIXES` (fk_node's
UFKNN, lm_node's LM), to its ``pose``, ``cable_tensions``, ``cable_exit_tensions`` and
``solve_info``. Every message is filed under its stamp; once a waypoint has them all it
publishes ``comparison/errors`` (layout :data:`~cdpr_fk_ros.ros.contract.COMPARISON_FIELDS`).
Given a ``report`` writer (:func:`cdpr_fk_ros.report.write_report`, as the programs of
:mod:`cdpr_fk_ros.lm_comparison` and :mod:`cdpr_fk_ros.demo` give it), it writes the comparison
report (as ``python -m cdpr_fk_ros.report`` does) into ``report_dir`` when ``path_complete``
arrives and at shutdown. The writer is a tool: it is passed in, not imported here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, UInt32

from ..estimator import SolveResult
from ..trajectory import GroundTruthPath
from ..typing_ import FloatArray
from . import contract
from .conversions import JointStateReader, msg_to_pose, msg_to_wrench, stamp_ns


class Comparison(Node):
    """Pairs both estimators' outputs with the ground truth by stamp.

    Parameters
    ----------
    report : callable, optional
        ``report(out_dir, robot, path, results, note)`` -> summary rows (dict), e.g.
        :func:`cdpr_fk_ros.report.write_report`: writes the report of the waypoints compared
        (``path`` a :class:`~cdpr_fk_ros.trajectory.GroundTruthPath`, ``results`` method ->
        list of :class:`~cdpr_fk_ros.estimator.SolveResult`). None: no report is written.
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``).
    """

    def __init__(self, report: Callable[..., Any] | None = None, **kwargs: Any) -> None:
        super().__init__('comparison', **contract.node_options(kwargs))
        self.report = report
        self.robot, _ = contract.declare_robot(self, contract.take_overrides(self))
        params = contract.declare(self, contract.COMPARISON_PARAMETERS)
        self.report_dir = params['report_dir']
        self.max_records = params['report_max_waypoints']
        self.reader = JointStateReader(self.robot.cable_names)
        # stamp ns -> what has arrived for that waypoint
        self.records: dict[int, dict[str, Any]] = {}
        self.keys = ['lengths', 'wrench', 'truth_pose', 'truth_tensions', 'truth_exit']
        self.report_rows: Any = None
        self.errors_pub = self.create_publisher(Float64MultiArray, contract.COMPARISON_ERRORS,
                                                contract.OUTPUT_QOS)

        def subscribe(kind: Any, topic: str, key: str, read: Callable[[Any], object]) -> None:
            def on_message(msg: Any) -> None:
                self._file(stamp_ns(msg.header.stamp), key, read(msg))
            self.create_subscription(kind, topic, on_message, contract.RECORDER_QOS)

        def efforts(msg: JointState) -> FloatArray:
            return self.reader.values(msg, msg.effort)

        subscribe(JointState, contract.JOINT_STATES, 'lengths', self.reader.lengths)
        subscribe(WrenchStamped, contract.WRENCH, 'wrench', msg_to_wrench)
        truth = contract.GROUND_TRUTH
        subscribe(PoseStamped, truth + contract.POSE, 'truth_pose', msg_to_pose)
        subscribe(JointState, truth + contract.CABLE_TENSIONS, 'truth_tensions', efforts)
        subscribe(JointState, truth + contract.CABLE_EXIT_TENSIONS, 'truth_exit', efforts)
        for method, prefix in contract.PREFIXES.items():
            subscribe(PoseStamped, prefix + contract.POSE, method + '_pose', msg_to_pose)
            subscribe(JointState, prefix + contract.CABLE_TENSIONS, method + '_tensions',
                      efforts)
            subscribe(JointState, prefix + contract.CABLE_EXIT_TENSIONS, method + '_exit',
                      efforts)

            def on_info(msg: Float64MultiArray, key: str = method + '_info') -> None:
                self._on_info(msg, key)
            self.create_subscription(Float64MultiArray, prefix + contract.SOLVE_INFO, on_info,
                                     contract.RECORDER_QOS)
            self.keys += [method + k for k in ('_pose', '_tensions', '_exit', '_info')]
        self.create_subscription(UInt32, contract.PATH_COMPLETE, self._on_path_complete, 10)

    def _on_info(self, msg: Float64MultiArray, key: str) -> None:
        info = contract.decode(msg, contract.SOLVE_INFO_FIELDS)
        stamp = int(info['stamp_sec']) * 1_000_000_000 + int(info['stamp_nanosec'])
        if info['converged']:
            self._file(stamp, key, info)

    def _file(self, stamp: int, key: str, value: object) -> None:
        record = self.records.get(stamp)
        if record is None:
            record = self.records[stamp] = {}
            while len(self.records) > self.max_records:
                del self.records[next(iter(self.records))]
        record[key] = value
        if not record.get('published') and all(k in record for k in self.keys):
            record['published'] = True
            self.errors_pub.publish(contract.encode(contract.COMPARISON_FIELDS,
                                                    self._errors(record)))

    def _errors(self, record: Mapping[str, Any]) -> list[Any]:
        truth = record['truth_pose']
        errors: list[Any] = []
        for method in contract.PREFIXES:
            pose = record[method + '_pose']
            errors += [np.linalg.norm(pose[:3] - truth[:3]), np.abs(pose[3:] - truth[3:]).max(),
                       np.abs(record[method + '_tensions'] - record['truth_tensions']).max(),
                       record[method + '_info']['solve_time_s']]
        return errors

    def complete_records(self) -> list[dict[str, Any]]:
        """Waypoints with everything, in stamp order."""
        return [self.records[s] for s in sorted(self.records)
                if self.records[s].get('published')]

    def write_report(self, out_dir: str | None = None) -> Any:
        """Write the report of the waypoints compared so far; return the summary rows (None
        without a ``report`` writer, a directory or a waypoint compared)."""
        out_dir = out_dir or self.report_dir
        records = self.complete_records()
        if self.report is None or not out_dir or not records:
            return None
        path = GroundTruthPath(
            poses=np.array([r['truth_pose'] for r in records]),
            tensions=np.array([r['truth_tensions'] for r in records]),
            lengths=np.array([r['lengths'] for r in records]),
            wrenches=np.array([r['wrench'] for r in records]),
            exit_tensions=np.array([r['truth_exit'] for r in records]))
        results: dict[str, list[SolveResult]] = {}
        for method in contract.PREFIXES:
            results[method] = [SolveResult(
                r[method + '_pose'], r[method + '_tensions'], r[method + '_info']['loss'],
                int(r[method + '_info']['iterations']), True,
                r[method + '_info']['solve_time_s'], exit_tensions=r[method + '_exit'])
                for r in records]
        self.report_rows = self.report(out_dir, self.robot, path, results,
                                       'Measured on ROS messages, fk_node and lm_node.')
        self.get_logger().info(f'comparison of {len(records)} waypoints written to {out_dir}')
        return self.report_rows

    def _on_path_complete(self, msg: UInt32) -> None:
        self.write_report()
