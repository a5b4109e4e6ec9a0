# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`ros2 run zcbf_assist NODE` of each of the five nodes, no arguments: a working sim graph.

No remaps and no params files: the nodes' default topics are the real stack's, so they find
each other; the simulated chair runs paper-4.3 (sim_driver_node's default scenario) and the
run, recorded from the assist's state, the odometry and the ground truth, is a PASS of the
scenario with the defaults. Each `ros2 run` is started as from its own terminal (its own
process group) and stopped as Ctrl-C there stops it: SIGINT to the group.
"""

import os
import signal
import subprocess
import sys
import time
import unittest

import launch_testing.actions
import launch_testing.markers
import pytest

from launch import LaunchDescription

sys.path.insert(0, os.path.dirname(__file__))
from graph_checks import BRING_UP_S  # noqa: E402
from zcbf_assist.bringup.monitor import Monitor  # noqa: E402
from zcbf_assist.core.logic import AssistParams  # noqa: E402
from zcbf_assist.interfaces import NODE_TOPICS  # noqa: E402
from zcbf_assist.sim.closed_loop import summarize, verdict  # noqa: E402
from zcbf_assist.sim.scenario import load_scenario  # noqa: E402

SCENARIO = 'paper-4.3'


@pytest.mark.launch_test
@launch_testing.markers.keep_alive            # nothing to launch: the test starts the runs
def generate_test_description():
    return LaunchDescription([launch_testing.actions.ReadyToTest()])


class TestRos2RunGraph(unittest.TestCase):

    def setUp(self):
        self.runs = {name: subprocess.Popen(['ros2', 'run', 'zcbf_assist', name],
                                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                            start_new_session=True)
                     for name in sorted(NODE_TOPICS)}

    def tearDown(self):
        try:                                   # the driver ends itself with its scenario
            self.runs['sim_driver_node'].wait(timeout=30)
        except subprocess.TimeoutExpired:
            pass
        for run in self.runs.values():
            if run.poll() is None:
                os.killpg(run.pid, signal.SIGINT)          # Ctrl-C in its terminal
        self.outputs = {}
        for name, run in self.runs.items():
            try:
                out, _ = run.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(run.pid, signal.SIGKILL)
                out, _ = run.communicate()
            self.outputs[name] = (run.returncode, out.decode(errors='replace'))
        for name, (code, out) in self.outputs.items():
            self.assertEqual(code, 0, f'{name} exited with {code}:\n{out[-2000:]}')
            self.assertNotIn('Traceback', out, f'{name}:\n{out[-2000:]}')

    def test_the_graph_of_five_ros2_runs_passes_the_scenario(self):
        scenario = load_scenario(SCENARIO)
        monitor = Monitor(scenario)
        try:
            # the driver starts the scenario once the monitor subscribes to the truth; the
            # record ends when the truth has reached the scenario's end
            deadline = time.monotonic() + BRING_UP_S + scenario.duration + 30.0
            done = False
            while not done and time.monotonic() < deadline:
                monitor.spin_once(0.05)
                truth_t = monitor.truth.data.get('t', [])
                done = bool(truth_t) and truth_t[-1] >= scenario.duration - 0.2
            monitor.spin_for(0.3)
            record = monitor.record()
        finally:
            monitor.close()
        self.assertTrue(done, 'the scenario did not run to its end over the five ros2 runs')
        self.assertGreater(record['cmd_t'].size, 0, 'no assist state received')
        summary = summarize(scenario, record, AssistParams(), 'ros')
        ok, line = verdict(scenario, summary)
        print(line)
        self.assertTrue(ok, line)
