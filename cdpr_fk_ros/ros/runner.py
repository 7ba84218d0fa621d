"""main() of every node: init, build, spin, and a quiet, clean shutdown."""

import gc
import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from ..robot import RobotDescriptionError

try:
    # rclpy's events executor (C++ event queue; in Jazzy's rclpy as experimental): it does
    # not rebuild a wait set for every callback, which is most of the cost at 1 kHz.
    from rclpy.experimental import EventsExecutor
except ImportError:
    EventsExecutor = None


def make_executor(context=None):
    """The fastest executor this rclpy has."""
    if EventsExecutor is not None:
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def run_node(factory, args=None, on_shutdown=None):
    """Spin the node made by ``factory()`` until shutdown; return a process exit status.

    A node that cannot start (invalid parameters) logs why and returns 2.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        # What exists now lives as long as the node: keep it out of the collector's scans,
        # which otherwise grow with it and pause the node.
        gc.collect()
        gc.freeze()
        executor = make_executor()
        executor.add_node(node)
        # spin_once in a loop, not spin(): signals are handled between two calls.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (RobotDescriptionError, ValueError, ParameterException) as error:
        print(f'error: invalid parameters: {error}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if on_shutdown is not None:
                on_shutdown(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
