# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A shipped bag replayed over DDS into the node processes on the bag's time (use_sim_time)."""

from pathlib import Path

from procs import domain_processes, own_domain

from zcbf_assist.cli import main

BAGS = Path(__file__).parents[1] / 'bags'


def test_too_close_start_bag_replays_in_ros_mode(tmp_path: Path) -> None:
    code = main(['replay', str(BAGS / 'too-close-start'), '--mode', 'ros', '--out',
                 str(tmp_path)])
    import json
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert code == 0 and summary['ok'], (summary['deviation'], summary.get('outputs'))
    assert summary['outputs']['/zcbf/obstacle_range'] >= 150          # of 181 frames
    assert summary['deviation']['/zcbf/obstacle_range']['max_abs'] == 0.0
    # never more forward than the recording (more careful under load is allowed: the range
    # bound ages with the live latency), and never backed off faster than the reverse limit
    joy = summary['deviation']['/whill/controller/joy']
    assert joy['max_forward_excess'] <= 0.1 and joy['max_abs'] <= 0.4 / 1.25 + 0.1
    assert not domain_processes(own_domain(), b'zcbf_assist.nodes.')   # this run's only
