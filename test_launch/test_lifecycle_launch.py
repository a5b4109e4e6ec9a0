# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`ros2 launch zcbf_assist zcbf_assist.launch.py sim:=false autostart:=false`.

The managed nodes come up unconfigured, publishing no command, and wait for a lifecycle
manager; this test is that manager (as nav2_lifecycle_manager does with node_names [depth_node,
observer_node, assist_node]: configure then activate each, in order, through the lifecycle
services). Once active the assist commands the WHILL; SIGINT stops every node with exit 0.
"""

import os
import sys
import unittest

import launch_testing
import launch_testing.asserts
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
import pytest
import rclpy

sys.path.insert(0, os.path.dirname(__file__))
from graph_checks import BRING_UP_S, graph_launch, node_names, tracebacks, wait_for  # noqa: E402

MANAGED = ('depth_node', 'observer_node', 'assist_node')


@pytest.mark.launch_test
def generate_test_description():
    return graph_launch(sim='false', autostart='false')


class TestLifecycleManagedGraph(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rclpy.init()
        cls.node = rclpy.create_node('zcbf_launch_test_lifecycle')

    @classmethod
    def tearDownClass(cls):
        cls.node.destroy_node()
        rclpy.shutdown()

    def _call(self, service_type, name, request):
        client = self.node.create_client(service_type, name)
        self.assertTrue(client.wait_for_service(timeout_sec=BRING_UP_S), name)
        future = client.call_async(request)
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=BRING_UP_S)
        self.assertTrue(future.done(), name)
        return future.result()

    def _state(self, name):
        return self._call(GetState, f'/{name}/get_state', GetState.Request()).current_state.label

    def _set(self, name, transition):
        request = ChangeState.Request(transition=Transition(id=transition))
        return self._call(ChangeState, f'/{name}/change_state', request).success

    def test_the_nodes_wait_unconfigured_then_a_manager_brings_them_up(self):
        self.assertTrue(wait_for(lambda: {f'/{n}' for n in MANAGED} <= node_names(self.node)),
                        f'up: {sorted(node_names(self.node))}')
        for name in MANAGED:
            self.assertEqual(self._state(name), 'unconfigured', name)
        self.assertEqual(self.node.count_publishers('/whill/controller/joy'), 0)
        for name in MANAGED:
            self.assertTrue(self._set(name, Transition.TRANSITION_CONFIGURE), name)
            self.assertTrue(self._set(name, Transition.TRANSITION_ACTIVATE), name)
            self.assertEqual(self._state(name), 'active', name)
        self.assertTrue(wait_for(
            lambda: self.node.count_publishers('/whill/controller/joy') == 1, node=self.node))


@launch_testing.post_shutdown_test()
class TestLifecycleShutdown(unittest.TestCase):

    def test_sigint_stops_every_node_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

    def test_no_traceback(self, proc_output):
        self.assertEqual(tracebacks(proc_output), [])
