# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Managed lifecycle nodes (issue 24): transitions through the lifecycle services over DDS."""

import math
import os
import signal
import subprocess
import sys
import time

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
from profiles import CONFIG, ros_parameters
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Joy, Range
from test_nodes import _collect, _feed, _t, ros_session, spin_for, spin_until

from zcbf_assist.nodes.assist_node import AssistNode
from zcbf_assist.nodes.depth_node import DepthNode
from zcbf_assist.nodes.observer_node import ObserverNode


@pytest.fixture()
def unstarted():
    """Start rclpy with autostart:=false for every node (as a lifecycle manager's)."""
    # the nodes renamed: a node of an earlier test in this process (same name) may linger in
    # the graph for a while, and the checks below ask the graph about this one
    yield from ros_session(['--ros-args', '-p', 'autostart:=false',
                            *[arg for name in ('assist', 'depth', 'observer')
                              for arg in ('-r', f'{name}_node:__node:={name}_lifecycle')]],
                           'zcbf_lifecycle_probe')


def _call(executor, client, request):
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(request)
    assert spin_until(executor, future.done, timeout=20.0)
    return future.result()


class _Lifecycle:
    """`ros2 lifecycle get/set NODE` through the node's services."""

    def __init__(self, executor, probe, name: str) -> None:
        self.executor = executor
        self.get = probe.create_client(GetState, f'/{name}/get_state')
        self.change = probe.create_client(ChangeState, f'/{name}/change_state')

    def state(self) -> str:
        return _call(self.executor, self.get, GetState.Request()).current_state.label

    def set(self, transition: int) -> bool:
        return _call(self.executor, self.change,
                     ChangeState.Request(transition=Transition(id=transition))).success


#: what every node has, managed or not, in any state
OWN_TOPICS = ('/rosout', '/parameter_events')


def _topics(probe, name: str) -> set[str]:
    """Return the topics node `name` publishes or subscribes besides its own lifecycle's."""
    endpoints = (probe.get_publisher_names_and_types_by_node(name, '/') +
                 probe.get_subscriber_names_and_types_by_node(name, '/'))
    return {topic for topic, _ in endpoints
            if topic not in OWN_TOPICS and topic != f'/{name}/transition_event'}


def _pubs(probe):
    return {'joy': probe.create_publisher(Joy, _t('joy'), 10),
            'range': probe.create_publisher(Range, _t('obstacle_range'), 10),
            'estimate': probe.create_publisher(Odometry, _t('obstacle_estimate'), 10)}


def _passed(commands) -> bool:
    return bool(commands) and commands[-1].axes[1] == pytest.approx(0.6)


def _drive(executor, pubs, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        _feed(pubs, 0.6, math.inf)
        spin_for(executor, 0.02)


def test_the_assist_goes_through_its_lifecycle_and_leaves_active_with_a_stop(unstarted) -> None:
    # the corridor mode (config/corridor.yaml): the test feeds obstacle_range
    executor, probe = unstarted
    node = AssistNode(parameter_overrides=ros_parameters('corridor'))
    executor.add_node(node)
    lifecycle = _Lifecycle(executor, probe, 'assist_lifecycle')
    commands = _collect(probe, Joy, '/whill/controller/joy')
    pubs = _pubs(probe)
    # unconfigured: no command publisher at all, nothing subscribed
    assert lifecycle.state() == 'unconfigured'
    assert _topics(probe, 'assist_lifecycle') == set()
    # configure validates and creates the topics; inactive publishes nothing
    assert lifecycle.set(Transition.TRANSITION_CONFIGURE)
    assert lifecycle.state() == 'inactive'
    assert spin_until(executor, lambda: all(p.get_subscription_count() for p in pubs.values()))
    _drive(executor, pubs, 0.5)
    assert commands == []
    # active: the rider's 60 % passes (nothing ahead)
    assert lifecycle.set(Transition.TRANSITION_ACTIVATE)
    assert lifecycle.state() == 'active'
    assert spin_until(executor, lambda: (_feed(pubs, 0.6, math.inf) or
                                         _passed(commands)))
    # deactivate: one stop, then nothing (the WHILL holds its last command)
    assert lifecycle.set(Transition.TRANSITION_DEACTIVATE)
    assert lifecycle.state() == 'inactive'
    spin_for(executor, 0.3)
    stopped = len(commands)
    assert list(commands[-1].axes) == [0.0, 0.0]
    _drive(executor, pubs, 0.5)
    assert len(commands) == stopped
    # cleanup: the topics are gone; a new configure brings them back
    assert lifecycle.set(Transition.TRANSITION_CLEANUP)
    assert lifecycle.state() == 'unconfigured'
    assert spin_until(executor, lambda: _topics(probe, 'assist_lifecycle') == set())
    assert lifecycle.set(Transition.TRANSITION_CONFIGURE)
    assert lifecycle.set(Transition.TRANSITION_ACTIVATE)
    assert spin_until(executor, lambda: (_feed(pubs, 0.6, math.inf) or
                                         (len(commands) > stopped and
                                          _passed(commands))))
    # shutdown from active: a stop first
    assert lifecycle.set(Transition.TRANSITION_ACTIVE_SHUTDOWN)
    assert lifecycle.state() == 'finalized'
    spin_for(executor, 0.3)
    assert list(commands[-1].axes) == [0.0, 0.0]


def test_configure_refuses_a_setting_that_would_switch_safety_off(unstarted) -> None:
    # an assist that reverses slower than the obstacle it must escape keeps no margin: the
    # transition fails, the node stays unconfigured and publishes nothing
    executor, probe = unstarted
    node = AssistNode()
    executor.add_node(node)
    lifecycle = _Lifecycle(executor, probe, 'assist_lifecycle')
    # each value alone is inside its declared range; the core refuses the pair
    assert node.set_parameters([rclpy.parameter.Parameter('closing_speed_bound', value=0.35)])[
        0].successful
    assert not node.set_parameters([rclpy.parameter.Parameter('input_limit', value=20.0)])[
        0].successful                         # checked on set too, while unconfigured
    assert lifecycle.state() == 'unconfigured'
    assert lifecycle.set(Transition.TRANSITION_CONFIGURE)
    assert lifecycle.set(Transition.TRANSITION_CLEANUP)
    node.destroy_node()
    refused = subprocess.run(
        [sys.executable, '-c', 'import rclpy\n'
         'from zcbf_assist.nodes.assist_node import AssistNode\n'
         "rclpy.init(args=['--ros-args', '-p', 'autostart:=false', '-p',"
         " 'closing_speed_bound:=0.6'])\n"
         'node = AssistNode()\n'
         'print(node.trigger_configure(), node.configure_error)\n'],
        capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert 'FAILURE invalid parameter closing_speed_bound' in refused.stdout, refused


@pytest.mark.parametrize('factory, name', [(DepthNode, 'depth_lifecycle'),
                                           (ObserverNode, 'observer_lifecycle')])
def test_the_other_nodes_are_managed_too(unstarted, factory, name: str) -> None:
    executor, probe = unstarted
    node = factory()
    executor.add_node(node)
    lifecycle = _Lifecycle(executor, probe, name)
    assert lifecycle.state() == 'unconfigured'
    assert _topics(probe, name) == set()
    assert lifecycle.set(Transition.TRANSITION_CONFIGURE)
    assert lifecycle.set(Transition.TRANSITION_ACTIVATE)
    assert lifecycle.state() == 'active'
    assert spin_until(executor, lambda: _t('obstacle_range') in _topics(probe, name))
    assert lifecycle.set(Transition.TRANSITION_DEACTIVATE)
    assert lifecycle.set(Transition.TRANSITION_CLEANUP)
    assert lifecycle.state() == 'unconfigured'
    assert spin_until(executor, lambda: _topics(probe, name) == set())


def test_sigint_on_the_assist_process_sends_a_stop_before_it_exits() -> None:
    # the WHILL holds its last command: an assist killed mid-drive left the chair going
    rclpy.init()
    executor = SingleThreadedExecutor()
    probe = rclpy.create_node('zcbf_sigint_probe')
    executor.add_node(probe)
    commands = _collect(probe, Joy, '/whill/controller/joy')
    pubs = _pubs(probe)
    process = subprocess.Popen([sys.executable, '-m', 'zcbf_assist.nodes.assist_node',
                                '--ros-args', '--params-file', str(CONFIG / 'corridor.yaml')],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               env=dict(os.environ), start_new_session=True)
    try:
        assert spin_until(executor, lambda: (_feed(pubs, 0.6, math.inf) or
                                             _passed(commands)),
                          timeout=30.0)
        process.send_signal(signal.SIGINT)
        end = time.monotonic() + 20.0
        while process.poll() is None and time.monotonic() < end:
            _feed(pubs, 0.6, math.inf)
            spin_for(executor, 0.02)
        spin_for(executor, 0.3)
        output = process.communicate(timeout=20)[0]
        assert process.returncode == 0 and b'Traceback' not in output, output
        assert list(commands[-1].axes) == [0.0, 0.0], (commands[-3:], output)
        assert b'leaving active: sent a stop' in output, output
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
        executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown()
