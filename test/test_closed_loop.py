# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Offline closed loop of every shipped scenario: expected outcome and Nav2-style timings."""

import numpy as np
import pytest

from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize, verdict
from zcbf_assist.sim.scenario import load_scenario, shipped_scenarios

_CACHE: dict = {}


def _run(name: str):
    if name not in _CACHE:
        scenario = load_scenario(name)
        config = LoopConfig.from_config(scenario)
        record = run_offline(scenario, config)
        _CACHE[name] = (scenario, record, summarize(scenario, record, config.assist,
                                                    'offline'))
    return _CACHE[name]


@pytest.mark.parametrize('name', shipped_scenarios())
def test_scenario_meets_its_expected_outcome(name: str) -> None:
    scenario, record, summary = _run(name)
    expect = scenario.expect
    if expect.safe:
        assert summary['violations'] == 0, summary
        assert summary['min_h'] > 0.0
    else:
        assert summary['violations'] > 0, 'an infeasible scenario must be reported as such'
    if expect.intervenes is not None:
        assert (summary['intervention_fraction'] > 0.0) == expect.intervenes
    if expect.failsafe is not None:
        assert (summary['failsafe_events'] > 0) == expect.failsafe
    if expect.min_clearance_m_at_least is not None:
        assert summary['min_clearance_m'] >= expect.min_clearance_m_at_least
    assert summary['input_limit_violations'] == 0
    assert summary['max_abs_total_input_pct'] <= 100.0
    ok, line = verdict(scenario, summary)
    assert ok and line.startswith('PASS'), line
    assert summary['samples'] == int(scenario.duration * 100) + 1


def test_paper_43_matches_the_dissertation_reproduction() -> None:
    """The node logic with simulated depth reproduces sec4.3 (exact barrier, noisy camera)."""
    _scenario, record, summary = _run('paper-4.3')
    assert summary['violations'] == 0
    assert 0.4 < summary['min_clearance_m'] < 0.6      # reproduce sec4.3: 0.50 m (p = 1)
    assert record['cmd_u'].min() == pytest.approx(-45.0, abs=5.0)
    assert record['cmd_total'].max() <= record['cmd_u_h'].max() + 1e-12   # never adds forward


def test_no_false_intervention_while_the_path_is_clear() -> None:
    _s, record, _sum = _run('paper-4.3')
    clear = record['cmd_t'] < 3.0                      # obstacle still at 2 m, chair far
    assert np.all(record['cmd_u'][clear] == 0.0)
    _s, record, _sum = _run('appear-from-out-of-range')
    clear = record['cmd_t'] < 2.0                      # nothing in view
    assert np.all(record['cmd_u'][clear] == 0.0)
    assert np.all(record['cmd_failsafe'][clear] == 0.0)


def test_time_from_appearance_to_reaction() -> None:
    """An obstacle appearing 2.2 m ahead: the command reacts within two camera frames."""
    _s, record, _sum = _run('appear-from-out-of-range')
    t = record['cmd_t']
    reacted = t[(t >= 2.0) & ((record['cmd_u'] < 0.0) | (record['cmd_failsafe'] > 0))]
    assert reacted.size and reacted[0] - 2.0 <= 2.0 / 90.0 + 0.01


def test_time_to_resume_after_the_user_reverses() -> None:
    """The user reverses at t = 6 s: the assist lets go (u = 0) within 0.1 s."""
    _s, record, _sum = _run('joystick-reversing')
    t = record['cmd_t']
    before = (t > 4.0) & (t < 6.0)
    assert np.any(record['cmd_u'][before] < 0.0)        # it was holding the chair back
    after = t >= 6.02                                   # one joystick period later
    released = t[after & (record['cmd_u'] == 0.0) & (np.abs(record['cmd_total'] + 30.0) < 1e-5)]
    assert released.size and released[0] - 6.0 <= 0.1
    assert np.all(record['cmd_u'][t > 6.5] == 0.0)


def test_stationary_obstacle_stops_the_chair_without_oscillation() -> None:
    _s, record, summary = _run('stationary-stop')
    # the ISCSf equilibrium (I = J at u + u_h = 0) is approached exponentially (rate ~eta1)
    late = record['truth_t'] > 11.0
    assert np.max(np.abs(record['truth_v'][late])) < 0.01
    assert summary['min_clearance_m'] >= 0.2
    assert np.all(np.diff(record['truth_x'][record['truth_t'] > 2.0]) >= -1e-3)  # no backing


def test_offline_mode_is_deterministic() -> None:
    scenario = load_scenario('too-close-start')
    config = LoopConfig.from_config(scenario)
    first = run_offline(scenario, config)
    second = run_offline(scenario, config)
    assert first.keys() == second.keys()
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])


def test_summary_and_plot_use_the_runs_margin_limit_and_filter_interventions(tmp_path) -> None:
    # the plot drew the margin at 0.3 m and the limits at +-100 % whatever the run used, and
    # fail-safe ramps counted as interventions of the filter
    from dataclasses import replace

    from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize, write_outputs
    from zcbf_assist.sim.scenario import load_scenario

    scenario = load_scenario('sensor-dropout')
    scenario = replace(scenario, duration=4.0)
    config = LoopConfig.from_config(scenario)
    config = replace(config, assist=replace(config.assist, margin=0.45, input_limit=70.0))
    record = run_offline(scenario, config)
    summary = summarize(scenario, record, config.assist, 'offline')
    assert summary['margin_m'] == 0.45 and summary['input_limit_pct'] == 70.0
    filter_only = (record['cmd_intervening'] > 0.5) & (record['cmd_failsafe'] < 0.5)
    assert summary['intervention_fraction'] == float(filter_only.mean())
    write_outputs(tmp_path, scenario, record, summary)
    assert (tmp_path / 'closed_loop.png').stat().st_size > 10_000
