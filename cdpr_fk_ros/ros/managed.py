"""fk_node and lm_node as ROS 2 lifecycle (managed) nodes.

    ros2 run cdpr_fk_ros fk_lifecycle_node --ros-args --params-file config/paper_robot.yaml
    ros2 lifecycle set /fk_node configure     # loads and validates the robot
    ros2 lifecycle set /fk_node activate      # answers every JointState
    ros2 lifecycle set /fk_node deactivate    # stops answering (inputs ignored)
    ros2 lifecycle set /fk_node cleanup       # forgets the robot, the estimator, the queue

The same node as :mod:`.fk_node` and :mod:`.lm_node` (same name, topics, parameters and
outputs), built by the ``configure`` transition instead of the constructor. Unconfigured,
it has only its parameters and the lifecycle services; configured but inactive, it has its
publishers, subscriptions, diagnostics and ``~/reset``, and ignores the inputs (counted as
``ignored inactive``); active, it answers. ``configure`` fails, leaving the node
unconfigured, when the parameters do not describe a robot, with the error logged.
``cleanup`` destroys what ``configure`` made; a later ``configure`` reads the parameters
again. The plain nodes stay the default.
"""

from __future__ import annotations

import sys
from typing import Any

from rclpy.exceptions import ParameterException
from rclpy.lifecycle import LifecycleNodeMixin, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..robot import RobotDescriptionError
from . import contract
from .estimator_node import EstimatorNode
from .runner import run_node

#: What ``configure`` makes, by kind: the Node property listing them and its destroyer.
_ENTITIES = (('publishers', 'destroy_publisher'), ('subscriptions', 'destroy_subscription'),
             ('timers', 'destroy_timer'), ('services', 'destroy_service'))


class ManagedEstimatorNode(LifecycleNodeMixin, EstimatorNode):
    """An :class:`EstimatorNode` driven by the lifecycle transitions.

    Parameters
    ----------
    name, default_method, prefix
        As :class:`EstimatorNode`'s.
    **kwargs
        Passed to rclpy's Node (``context``, ``parameter_overrides``, ...).
    """

    def __init__(self, name: str, default_method: str, prefix: str = '',
                 **kwargs: Any) -> None:
        Node.__init__(self, name, **contract.node_options(kwargs))
        #: The parameter overrides given, by name: each configure reads them.
        self.overrides = contract.take_overrides(self)
        LifecycleNodeMixin.__init__(self)
        self.active = False
        self._setup = (default_method, prefix)
        # What configure made: {kind: [entities]}.
        self._built: dict[str, list[Any]] | None = None

    def declare_parameter(self, name: str, *args: Any, **kwargs: Any) -> Parameter:
        """Declare once: a configure after cleanup reads the parameters already declared."""
        if self.has_parameter(name):
            return self.get_parameter(name)
        return super().declare_parameter(name, *args, **kwargs)

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        before = {kind: set(getattr(self, kind)) for kind, _ in _ENTITIES}
        try:
            self._build(*self._setup)
        except (RobotDescriptionError, ValueError, ParameterException) as error:
            self.get_logger().error(f'configure failed: invalid parameters: {error}')
            self._built = {kind: [e for e in getattr(self, kind) if e not in before[kind]]
                           for kind, _ in _ENTITIES}
            self._forget()
            return TransitionCallbackReturn.FAILURE
        self._built = {kind: [e for e in getattr(self, kind) if e not in before[kind]]
                       for kind, _ in _ENTITIES}
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        if self.scheduler.pending:
            self._schedule()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._forget()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        if self._built is not None:
            self.save_weights()
            self._forget()
        return TransitionCallbackReturn.SUCCESS

    def _forget(self) -> None:
        """Destroy what configure made; drop the robot, estimator and scheduler."""
        self.active = False
        self.close_log()
        if self._built is not None:
            for kind, destroy in _ENTITIES:
                for entity in self._built[kind]:
                    getattr(self, destroy)(entity)
        for remove, callback in ((self.remove_on_set_parameters_callback,
                                  self._on_set_parameters),
                                 (self.remove_post_set_parameters_callback,
                                  self._after_set_parameters)):
            try:
                remove(callback)
            except ValueError:
                pass                    # configure failed before adding it
        self._built = None
        for attribute in ('robot', 'noise', 'estimator', 'scheduler', 'counts', 'last_result',
                          'last_x', 'sensor_model', 'settings'):
            self.__dict__.pop(attribute, None)

    @property
    def configured(self) -> bool:
        """True between a successful configure and the next cleanup."""
        return self._built is not None


class ManagedFKNode(ManagedEstimatorNode):
    """fk_node (UFKNN) as a lifecycle node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('fk_node', 'ufknn', '', **kwargs)


class ManagedLMNode(ManagedEstimatorNode):
    """lm_node (Levenberg-Marquardt) as a lifecycle node, outputs under ``lm/``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('lm_node', 'lm', 'lm/', **kwargs)


def fk_main(args: list[str] | None = None) -> int:
    return run_node(ManagedFKNode, args, on_shutdown=lambda node: node.configured
                    and node.save_weights())


def lm_main(args: list[str] | None = None) -> int:
    return run_node(ManagedLMNode, args)


if __name__ == '__main__':
    sys.exit(fk_main())
