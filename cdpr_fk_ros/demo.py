"""demo: winch_sim, fk_node, lm_node and comparison in one process, the reference spiral once.

    ros2 run cdpr_fk_ros demo [--ros-args --params-file config/paper_robot.yaml]
    python -m cdpr_fk_ros.demo [--out DIR] [--waypoints N] [--rate HZ]

Without a parameters file the paper's robot (config/paper_robot.yaml) is used. Prints the
summary table (errors and timings of UFKNN and LM) and writes the report to DIR
(:func:`cdpr_fk_ros.report.write_report`). A program, not a node: it lives with the tools,
so that ``cdpr_fk_ros.ros`` imports none of them.
"""

import argparse
import sys
import time

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from .report import format_table, write_report
from .robot import RobotDescriptionError, read_parameters_file
from .ros.comparison import Comparison
from .ros.fk_node import FKNode
from .ros.lm_node import LMNode
from .ros.runner import config_file
from .ros.winch_sim import WinchSim


def _parser():
    """The command line's options (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', default=None, help='robot parameters YAML file')
    parser.add_argument('--out', default='cdpr_fk_report', help='report directory')
    parser.add_argument('--waypoints', type=int, default=50)
    parser.add_argument('--rate', type=float, default=50.0, help='Hz')
    parser.add_argument('--timeout', type=float, default=120.0, help='s')
    return parser


def main(args=None):
    """Run the demo (see the module docstring); ``args``: the command line with any ROS
    arguments, ``sys.argv`` by default. Returns the exit status."""
    argv = rclpy.utilities.remove_ros_args(args if args is not None else sys.argv)[1:]
    options = _parser().parse_args(argv)
    params_file = options.params or config_file('paper_robot.yaml')
    try:
        values = read_parameters_file(params_file)
    except RobotDescriptionError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    robot_params = [Parameter(k, value=v) for k, v in values.items()]
    sim_params = robot_params + [Parameter('spiral.waypoints', value=options.waypoints),
                                 Parameter('rate', value=options.rate),
                                 Parameter('wait_for_subscribers', value=2)]
    rclpy.init(args=args)
    executor = SingleThreadedExecutor()
    nodes = []
    try:
        fk = FKNode(parameter_overrides=robot_params)
        lm = LMNode(parameter_overrides=robot_params)
        comparison = Comparison(report=write_report, parameter_overrides=robot_params + [
            Parameter('report_dir', value=options.out)])
        nodes = [fk, lm, comparison]
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + options.timeout
        # Discovery first, so that the first waypoint is not lost.
        while time.monotonic() < deadline and not all(
                pub.get_subscription_count() for node in (fk, lm)
                for pub in (node.pose_pub, node.info_pub, node.cable_tensions_pub,
                            node.cable_exit_pub)):
            executor.spin_once(timeout_sec=0.05)
        sim = WinchSim(parameter_overrides=sim_params)
        nodes.append(sim)
        executor.add_node(sim)
        while time.monotonic() < deadline and not (
                sim.done and len(comparison.complete_records()) >= options.waypoints):
            executor.spin_once(timeout_sec=0.05)
        rows = comparison.write_report(options.out)
        if rows is None:
            print('error: no waypoint was compared', file=sys.stderr)
            return 1
        print(f'{len(comparison.complete_records())}/{options.waypoints} waypoints answered '
              'by both fk_node (ufknn) and lm_node (lm)')
        print(format_table(rows))
        print(f'report written to {options.out}')
        return 0
    except (RobotDescriptionError, ValueError, ParameterException) as error:
        print(f'error: invalid parameters: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        for node in nodes:
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
