# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Closed loop over real DDS, every node in its own process: paper-4.3 in real time."""

import json
from pathlib import Path

from procs import domain_processes, own_domain
import pytest

from zcbf_assist.cli import main
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.parameters import spec_of

#: The largest admissible sensor_timeout [s]: the longest the command stream may stall before
#: the assist's own fail-safe would have had to act.
MAX_COMMAND_GAP_S = spec_of(AssistParams, 'sensor_timeout').high


def _leftover_node_processes() -> list[str]:
    # only this run's: other runs on the machine use other DDS domains
    return domain_processes(own_domain(), b'zcbf_assist.nodes.')


def test_paper_43_over_dds_keeps_the_margin(tmp_path: Path, capsys) -> None:
    assert main(['sim', '--scenario', 'paper-4.3', '--mode', 'ros', '--out',
                 str(tmp_path)]) == 0
    summary = json.loads((tmp_path / 'summary.json').read_text())
    # what the chair needs, with slack for a loaded machine (not a count of deliveries, not
    # the offline run's figures: the range bound ages with the live latency, so how much
    # beyond the margin the chair stops depends on the machine's load; docs/RESULTS.md has
    # both): the margin kept, the input limit kept, the command stream from the start and
    # never stalled longer than the largest admissible sensor_timeout
    assert summary['violations'] == 0 and summary['min_h'] > 0.0
    assert summary['min_clearance_m'] >= 0.0
    assert summary['input_limit_violations'] == 0
    assert summary['max_abs_total_input_pct'] <= 100.0
    assert summary['first_command_s'] <= MAX_COMMAND_GAP_S
    assert summary['max_command_gap_s'] <= MAX_COMMAND_GAP_S, summary['max_command_gap_s']
    assert (tmp_path / 'closed_loop.png').stat().st_size > 10_000
    assert not _leftover_node_processes()
    assert 'violations' in capsys.readouterr().out


@pytest.mark.parametrize('name', ['dropoff-ahead', 'mounting-error', 'thin-pole',
                                  'person-approach'])
def test_issue_11_scenarios_hold_their_expectations_over_dds(tmp_path: Path, name: str) -> None:
    # the scene is rendered by sim_driver_node at the true mounting; depth_node gets the
    # configured mounting and the scenario's parameters (mounting-error: the startup floor fit)
    assert main(['sim', '--scenario', name, '--mode', 'ros', '--out', str(tmp_path)]) == 0
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['violations'] == 0 and summary['min_clearance_m'] < 10.0
    assert summary['intervention_fraction'] > 0.0
    assert not _leftover_node_processes()


def test_ctrl_c_stops_every_node_and_writes_the_partial_summary(tmp_path: Path) -> None:
    # issue 24: Ctrl-C on `zcbf-assist sim --mode ros` printed a 27-line traceback and wrote
    # no summary.json
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / 'run'
    run = subprocess.Popen([sys.executable, '-m', 'zcbf_assist.cli', 'sim', '--scenario',
                            'paper-4.3', '--mode', 'ros', '--out', str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True, env=dict(os.environ))
    try:
        # interrupt once the scenario runs (the nodes' logs show the driver started it)
        deadline = time.monotonic() + 90.0
        log = out / 'logs' / 'sim_driver_node.log'
        while time.monotonic() < deadline and not (
                log.exists() and 'scenario paper-4.3 started' in log.read_text(errors='replace')):
            time.sleep(0.2)
        time.sleep(3.0)
        os.killpg(run.pid, signal.SIGINT)                # Ctrl-C in its terminal
        _stdout, stderr = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.communicate()
    assert run.returncode == 130, stderr
    assert 'Traceback' not in stderr, stderr
    lines = [line for line in stderr.splitlines() if line.startswith('zcbf-assist sim:')]
    assert len(lines) == 1 and 'interrupted at t = ' in lines[0], stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert 0.0 < summary['interrupted_at_s'] < 20.0 and summary['violations'] == 0
    assert _leftover_node_processes() == []


def test_the_monitor_keeps_the_commands_sent_before_the_first_truth_arrived() -> None:
    # CI at 3e56c1f..0ec97bb: first_command_s 0.695 s with commands 31 ms apart at most: the
    # monitor dropped every state until the driver's first truth message reached it (its
    # delivery lagged on the loaded machine), so the record began 0.7 s late
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Float64MultiArray

    from zcbf_assist.bringup.monitor import Monitor
    from zcbf_assist.interfaces import STATE_LABELS
    from zcbf_assist.sim.scenario import load_scenario

    monitor = Monitor(load_scenario('paper-4.3'))
    try:
        now = monitor._now()
        monitor._on_odom(Odometry())
        state = Float64MultiArray(data=[50.0] + [0.0] * (len(STATE_LABELS) - 1))
        for _ in range(3):
            monitor._on_state(state)                  # before any truth: kept
        truth = PointStamped()
        start = now - 0.5                             # the scenario started 0.5 s ago
        truth.header.stamp.sec = int(start)
        truth.header.stamp.nanosec = int((start - int(start)) * 1e9)
        truth.point.z = 0.0
        monitor._on_truth(truth)
        times = monitor.record()['cmd_t']
        assert times.size == 3 and 0.4 < times[0] < 1.5, times
    finally:
        monitor.close()
