# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`ros2 launch zcbf_assist zcbf_assist.launch.py sim:=false`: the chair's own graph.

The depth, observer and assist nodes come up and no simulator does (the real WHILL driver and
camera provide what the simulator would); SIGINT stops them with exit code 0.
"""

import os
import sys
import time
import unittest

import launch_testing
import launch_testing.asserts
import pytest
import rclpy

sys.path.insert(0, os.path.dirname(__file__))
from graph_checks import graph_launch, node_names, tracebacks, wait_for  # noqa: E402

CHAIR_NODES = {'/depth_node', '/observer_node', '/assist_node'}
SIM_NODES = {'/whill_sim_node', '/sim_driver_node'}


@pytest.mark.launch_test
def generate_test_description():
    return graph_launch(sim='false')


class TestRealChairGraph(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rclpy.init()
        cls.node = rclpy.create_node('zcbf_launch_test_chair')

    @classmethod
    def tearDownClass(cls):
        cls.node.destroy_node()
        rclpy.shutdown()

    def test_the_chair_nodes_and_no_simulator_come_up(self):
        self.assertTrue(wait_for(lambda: CHAIR_NODES <= node_names(self.node)),
                        f'up: {sorted(node_names(self.node))}')
        time.sleep(3.0)                     # a simulator started with them would be seen by now
        self.assertEqual(node_names(self.node) & SIM_NODES, set())


@launch_testing.post_shutdown_test()
class TestRealChairShutdown(unittest.TestCase):

    def test_sigint_stops_every_node_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
        self.assertEqual(sorted(info.process_name.split('-')[0] for info in proc_info),
                         ['assist_node', 'depth_node', 'observer_node'])

    def test_no_traceback(self, proc_output):
        self.assertEqual(tracebacks(proc_output), [])
