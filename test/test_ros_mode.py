# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Closed loop over real DDS, every node in its own process: paper-4.3 in real time."""

import json
from pathlib import Path

from procs import domain_processes, own_domain
import pytest

from zcbf_assist.cli import main
from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
from zcbf_assist.sim.scenario import load_scenario

#: ros mode runs on wall time with real scheduling; the offline run is the reference.
MIN_H_TOLERANCE_M = 0.03


def _leftover_node_processes() -> list[str]:
    # only this run's: other runs on the machine use other DDS domains
    return domain_processes(own_domain(), b'zcbf_assist.nodes.')


def test_paper_43_over_dds_is_safe_and_matches_offline(tmp_path: Path, capsys) -> None:
    assert main(['sim', '--scenario', 'paper-4.3', '--mode', 'ros', '--out',
                 str(tmp_path)]) == 0
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['violations'] == 0
    # what the chair needs, with slack for a loaded machine (not a count of deliveries): the
    # command stream keeps the assist's rate (99 % of gaps within 0.1 s) and never stalls
    # longer than the largest admissible sensor_timeout (measured with one core busy: 0.34 s)
    assert summary['command_gap_p99_s'] <= 0.1, summary['command_gap_p99_s']
    assert summary['max_command_gap_s'] <= 0.5, summary['max_command_gap_s']
    assert summary['first_command_s'] <= 0.5
    scenario = load_scenario('paper-4.3')
    config = LoopConfig.from_config(scenario)
    offline = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    # never closer than offline (beyond the tolerance); more careful by up to 0.1 m: the range
    # bound ages with the live latency, which offline has not (docs/BOUND.md)
    assert offline['min_h'] - MIN_H_TOLERANCE_M <= summary['min_h'] <= offline['min_h'] + 0.1
    assert summary['max_abs_total_input_pct'] <= 100.0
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
