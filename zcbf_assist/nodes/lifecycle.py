# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Managed lifecycle nodes (ROS 2 design "Managed nodes"; Nav2's lifecycle conventions).

A ManagedNode declares its parameters in its constructor and builds everything else in
on_configure: configure validates the parameters (a bad one fails the transition with one
line naming the key), creates the publishers, subscriptions and timers; activate enables the
publishers (lifecycle publishers: an inactive node publishes nothing); deactivate disables
them; cleanup destroys what configure created; shutdown from any state ends publishing.

As Nav2's servers do, a node brings itself up when `autostart` is true (the default), so
`ros2 run` and the launch file just work; with autostart:=false it waits unconfigured for a
lifecycle manager (nav2_lifecycle_manager with node_names [depth_node, observer_node,
assist_node]; the nodes have no bond, so its bond_timeout must be 0) or `ros2 lifecycle set`.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from zcbf_assist.core.errors import ConfigureError, ParameterError, ZcbfError
from zcbf_assist.interfaces import AUTOSTART
from zcbf_assist.nodes.common import UnpublishedInputs, refuse_unknown, startup_line

AUTOSTART_HELP = (AUTOSTART, True, 'configure and activate at start (false: wait for a '
                  'lifecycle manager or `ros2 lifecycle set`)')


class ManagedNode(LifecycleNode):
    """A lifecycle node whose configure() builds what it publishes, subscribes and times.

    Subclasses implement configure() (raise ParameterError on a bad parameter) and may
    implement leaving_active() (called while the publishers are still enabled, before a
    deactivate or a shutdown from active: assist_node's stop command). What configure()
    creates is recorded and destroyed by cleanup; a publisher created by it is a lifecycle
    publisher.
    """

    #: parameters besides PARAMS, listed by --help (nodes/common.py: node_help)
    HELP_PARAMETERS: tuple[tuple[str, Any, str], ...] = (AUTOSTART_HELP,)

    def __init__(self, name: str, **options: Any) -> None:
        """Create the node (options: rclpy Node's, e.g. parameter_overrides); declare autostart."""
        super().__init__(name, **options)
        self.declare_parameter(AUTOSTART, True, ParameterDescriptor(
            description=AUTOSTART_HELP[2]))
        self.active = False
        self.configure_error = ''
        self._error: Exception | None = None
        self._configuring = False
        self._starting = False
        self._created: list[tuple[str, Any]] = []
        self._watch: UnpublishedInputs | None = None

    # -- what configure creates -------------------------------------------------------------
    def create_publisher(self, *args: Any, **kwargs: Any) -> Any:
        """Inside configure(): a lifecycle publisher (silent unless active), recorded."""
        if not getattr(self, '_configuring', False):     # rclpy's own (parameter events)
            return super().create_publisher(*args, **kwargs)
        publisher = self.create_lifecycle_publisher(*args, **kwargs)
        self._created.append(('publisher', publisher))
        return publisher

    def create_subscription(self, *args: Any, **kwargs: Any) -> Any:
        """Create a subscription; recorded when inside configure()."""
        subscription = super().create_subscription(*args, **kwargs)
        if getattr(self, '_configuring', False):
            self._created.append(('subscription', subscription))
        return subscription

    def create_timer(self, *args: Any, **kwargs: Any) -> Any:
        """Create a timer; recorded when inside configure()."""
        timer = super().create_timer(*args, **kwargs)
        if getattr(self, '_configuring', False):
            self._created.append(('timer', timer))
        return timer

    def own(self, kind: str, entity: Any) -> Any:
        """Record an entity created after configure (a parameter change): cleanup ends it."""
        self._created.append((kind, entity))
        return entity

    def _destroy_created(self) -> None:
        self._end_watch()
        for kind, entity in reversed(self._created):
            if kind == 'publisher':
                self.destroy_lifecycle_publisher(entity)
            elif kind == 'subscription':
                self.destroy_subscription(entity)
            else:
                self.destroy_timer(entity)
        self._created = []
        self.unconfigure()

    # -- what a node implements -------------------------------------------------------------
    def configure(self) -> None:
        """Load the parameters and create the node's entities (raise ParameterError)."""
        raise ConfigureError(f'{type(self).__name__} does not implement configure()')

    def unconfigure(self) -> None:
        """Release what configure() holds besides its entities: the clock's jump callback."""
        clock = getattr(self, 'clock', None)
        if clock is not None:
            clock.close()

    def leaving_active(self) -> None:
        """Act before the publishers are disabled (deactivate, shutdown from active)."""

    # -- transitions ------------------------------------------------------------------------
    def start(self) -> None:
        """End of the constructor: with autostart, configure and activate.

        Raise ParameterError (the one line) when the configuration is refused, so `ros2 run`
        ends with it (spin_node: exit 2).
        """
        refuse_unknown(self)
        if not self.get_parameter(AUTOSTART).value:
            self.get_logger().info('unconfigured: waiting for a lifecycle manager '
                                   f'({AUTOSTART}:=false)')
            return
        self._starting = True
        try:
            configured = self.trigger_configure()
        finally:
            self._starting = False
        if configured != TransitionCallbackReturn.SUCCESS:
            if isinstance(self._error, ZcbfError):
                error = self._error
                raise error
            raise ConfigureError(self.configure_error) from self._error
        self.trigger_activate()

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Validate the parameters and create the entities; FAILURE with one line if refused."""
        self._error = None
        self._configuring = True
        try:
            self.configure()
        except Exception as error:      # noqa: BLE001 - rclpy would swallow it unlogged
            self._error = error
            refused = isinstance(error, ParameterError)
            self.configure_error = (f'invalid parameter {error}' if refused else
                                    f'{type(error).__name__}: {error}')
            if not self._starting:          # autostart: spin_node prints the one line
                self.get_logger().error(f'configure failed: {self.configure_error}')
            self._configuring = False
            self._destroy_created()
            return TransitionCallbackReturn.FAILURE if refused else \
                TransitionCallbackReturn.ERROR
        finally:
            self._configuring = False
        self.configure_error = ''
        params = getattr(getattr(self, 'params', None), 'value', None)
        if params is not None:
            startup_line(self, params, getattr(self, 'KEY_PARAMS', ()), 'configured')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Enable the publishers."""
        result = super().on_activate(state)
        self.active = result == TransitionCallbackReturn.SUCCESS
        self.get_logger().info('active' if self.active else 'activation failed')
        if self.active:
            self._watch = UnpublishedInputs(self)      # names an input nobody publishes
        return result

    def _end_watch(self) -> None:
        if self._watch is not None and self._watch._timer is not None:
            self.destroy_timer(self._watch._timer)
        self._watch = None

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Run leaving_active(), then disable the publishers."""
        self.leaving_active()
        self.active = False
        self._end_watch()
        self.get_logger().info('inactive: publishing nothing')
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy what configure created."""
        self._destroy_created()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """From active: leaving_active() first; then destroy what configure created."""
        if self.active:
            self.leaving_active()
            self.active = False
        self._destroy_created()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Handle an error in a transition: unconfigured, with nothing left running."""
        self.active = False
        self._destroy_created()
        return TransitionCallbackReturn.SUCCESS
