# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A shipped bag replayed over DDS into the node processes on the bag's time (use_sim_time)."""

from pathlib import Path

from procs import domain_processes, own_domain

from zcbf_assist.bag.replay import read_outputs
from zcbf_assist.cli import main
from zcbf_assist.core.assist_params import AssistParams

BAGS = Path(__file__).parents[1] / 'bags'


def test_too_close_start_bag_replays_in_ros_mode(tmp_path: Path) -> None:
    code = main(['replay', str(BAGS / 'too-close-start'), '--mode', 'ros', '--out',
                 str(tmp_path)])
    import json
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert code == 0 and summary['ok'], (summary['deviation'], summary.get('outputs'))
    # scheduling-independent, message by message: every range the depth node computed from a
    # replayed frame is the recorded one for that frame (how many frames a loaded machine
    # delivers is not the chair's concern: a silent range is the fail-safe's)
    assert summary['outputs']['/zcbf/obstacle_range'] > 0
    assert summary['deviation']['/zcbf/obstacle_range']['max_abs'] == 0.0
    # what the chair needs of the commands: never more forward than the recording within
    # sensor_timeout of the same bag time (the live assist acts on inputs at most that old),
    # never backed off faster than the assist's reverse limit (0.4 m/s = 32 % of full scale)
    joy = summary['deviation']['/whill/controller/joy']
    assert joy['max_forward_excess'] <= 1e-6 and joy['window_s'] == 0.2
    commands = read_outputs(tmp_path / 'replay')['/whill/controller/joy']
    reverse = AssistParams().max_assist_reverse / 1.25
    assert commands and min(values[1] for _t, values in commands) >= -reverse - 1e-6
    assert not domain_processes(own_domain(), b'zcbf_assist.nodes.')   # this run's only
