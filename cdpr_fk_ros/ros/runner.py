"""main() of every node: init, build, spin, and a quiet, clean shutdown; the config files."""

from __future__ import annotations

from collections.abc import Callable
import gc
import os
import sys
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from ..robot import RobotDescriptionError

try:
    # rclpy's events executor (C++ event queue; in Jazzy's rclpy as experimental): it does
    # not rebuild a wait set for every callback, which is most of the cost at 1 kHz, and it
    # runs events in arrival order, which the estimator's freshness rule relies on.
    from rclpy.experimental import EventsExecutor
except ImportError:
    EventsExecutor = None  # type: ignore[assignment]


def config_file(name: str) -> str:
    """A file of the package's ``config/``: the installed one (``share/cdpr_fk_ros/config``
    under a prefix of ``AMENT_PREFIX_PATH``, as ``colcon build`` installs it), else the
    source tree's."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        candidate = os.path.join(prefix, 'share', 'cdpr_fk_ros', 'config', name)
        if prefix and os.path.exists(candidate):
            return candidate
    return os.path.normpath(os.path.join(os.path.dirname(__file__), '..', '..', 'config',
                                         name))


def make_executor(context: Context | None = None) -> Executor:
    """The fastest executor this rclpy has."""
    if EventsExecutor is not None:
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin(executor: Executor) -> None:
    """Spin until shutdown, in slices of 0.1 s: signals are handled between two.

    The events executor runs a slice in C++ (waiting on a future that never completes),
    not one Python call per event; another executor, one ``spin_once`` per event.
    """
    if EventsExecutor is not None and not isinstance(executor, SingleThreadedExecutor):
        never = Future()
        while rclpy.ok():
            executor.spin_until_future_complete(never, timeout_sec=0.1)
    else:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)


def run_node(factory: Callable[[], Node | list[Node]], args: list[str] | None = None,
             on_shutdown: Callable[[Any], object] | None = None) -> int:
    """Spin the node(s) made by ``factory()`` until shutdown; return a process exit status.

    ``factory`` returns a node or a list of nodes (spun by one executor). A node that
    cannot start (invalid parameters) logs why and returns 2; an error raised while
    spinning is not caught here.
    """
    rclpy.init(args=args)
    nodes: list[Node] = []
    try:
        try:
            made = factory()
        except (RobotDescriptionError, ValueError, ParameterException) as error:
            print(f'error: invalid parameters: {error}', file=sys.stderr)
            return 2
        nodes = made if isinstance(made, list) else [made]
        # What exists now lives as long as the node: keep it out of the collector's scans,
        # which otherwise grow with it and pause the node.
        gc.collect()
        gc.freeze()
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if on_shutdown is not None and nodes:
            on_shutdown(made)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
