# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`ros2 launch zcbf_assist zcbf_assist.launch.py` with the simulated chair (launch_testing).

Every node up; every subscription served by a publisher of its type; launch arguments (a
remapped joy topic, an assist params file) reach the nodes; the assist commands the chair;
SIGINT at the end stops every node with exit code 0 and no traceback.
"""

import os
import sys
import unittest

import launch_testing
import launch_testing.asserts
import pytest
import rclpy
from sensor_msgs.msg import Joy

sys.path.insert(0, os.path.dirname(__file__))
from graph_checks import (  # noqa: E402
    graph_launch,
    node_names,
    parameter,
    params_file,
    subscriptions,
    tracebacks,
    unmatched_subscriptions,
    wait_for,
)
from zcbf_assist.interfaces import NODE_TOPICS, TOPICS  # noqa: E402

NODES = sorted(NODE_TOPICS)
#: inputs a stack may leave unpublished: a navigation stack's velocity for the assist to filter
OPTIONAL_INPUTS = {'assist_node: /cmd_vel_in'}
JOY = '/launch_test/joy'
MARGIN = 0.35


@pytest.mark.launch_test
def generate_test_description():
    assist = params_file(f'assist_node:\n  ros__parameters:\n    margin: {MARGIN}\n')
    return graph_launch(sim='true', joy_topic=JOY, assist_params=assist)


class TestSimGraph(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rclpy.init()
        cls.node = rclpy.create_node('zcbf_launch_test')

    @classmethod
    def tearDownClass(cls):
        cls.node.destroy_node()
        rclpy.shutdown()

    def test_every_node_comes_up(self):
        want = {'/' + name for name in NODES}
        found = wait_for(lambda: want <= node_names(self.node))
        self.assertTrue(found, f'missing: {sorted(want - node_names(self.node))}')

    def test_every_subscription_has_a_publisher_of_its_type(self):
        wait_for(lambda: {'/' + n for n in NODES} <= node_names(self.node))
        def unmatched():
            return [s for s in unmatched_subscriptions(self.node, NODES)
                    if s.split(' [')[0] not in OPTIONAL_INPUTS]
        wait_for(lambda: not unmatched())
        self.assertEqual(unmatched(), [])

    def test_the_joy_topic_argument_reaches_the_assist_and_the_driver(self):
        def joy_wired():
            return ['sensor_msgs/msg/Joy'] == subscriptions(self.node, 'assist_node').get(JOY) \
                and any(i.node_name == 'sim_driver_node'
                        for i in self.node.get_publishers_info_by_topic(JOY))
        self.assertTrue(wait_for(joy_wired), subscriptions(self.node, 'assist_node'))
        self.assertNotIn(TOPICS['joy'].name, subscriptions(self.node, 'assist_node'))

    def test_the_params_file_argument_reaches_the_assist(self):
        wait_for(lambda: '/assist_node' in node_names(self.node))
        self.assertEqual(parameter(self.node, 'assist_node', 'margin'), MARGIN)

    def test_the_assist_commands_the_chair(self):
        received = []
        sub = self.node.create_subscription(Joy, TOPICS['command_joy'].name,
                                            received.append, 10)
        try:
            self.assertTrue(wait_for(lambda: received, node=self.node),
                            f'no command on {TOPICS["command_joy"].name}')
        finally:
            self.node.destroy_subscription(sub)


@launch_testing.post_shutdown_test()
class TestSimGraphShutdown(unittest.TestCase):

    def test_sigint_stops_every_node_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

    def test_no_traceback(self, proc_output):
        self.assertEqual(tracebacks(proc_output), [])
