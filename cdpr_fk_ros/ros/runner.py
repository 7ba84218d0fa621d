"""main() of every node: init, build, spin, and a quiet, clean shutdown."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from ..robot import RobotDescriptionError


def run_node(factory, args=None, on_shutdown=None):
    """Spin the node made by ``factory()`` until shutdown; return a process exit status.

    A node that cannot start (invalid parameters) logs why and returns 2.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except (RobotDescriptionError, ValueError) as error:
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
