# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Offline closed loop of every shipped scenario: expected outcome and Nav2-style timings."""

from dataclasses import replace

import numpy as np
import pytest

from zcbf_assist.core.assist_params import WATCHDOG_HOLD
from zcbf_assist.interfaces import config_dir
from zcbf_assist.params import dissertation, load_params_file
from zcbf_assist.sim.closed_loop import (
    LoopConfig,
    camera_for,
    capture_frame,
    run_offline,
    summarize,
    verdict,
)
from zcbf_assist.sim.scenario import load_scenario, parse_scenario, shipped_scenarios

_CACHE: dict = {}
CONFIG = config_dir()


def _run(name: str, design: str = 'defaults'):
    """Run a shipped scenario offline in a design: the defaults, corridor or dissertation.

    defaults: the footprint; corridor: the corridor mode as it shipped before them
    (config/corridor.yaml); dissertation: config/dissertation.yaml.
    """
    if (name, design) not in _CACHE:
        scenario = load_scenario(name)
        if design == 'corridor':
            scenario = scenario.with_params(load_params_file(CONFIG / 'corridor.yaml'))
        config = LoopConfig.from_config(scenario)
        if design == 'dissertation':
            config = replace(config, assist=dissertation('assist_node', config.assist),
                             whill=dissertation('whill_sim_node', config.whill))
        record = run_offline(scenario, config)
        _CACHE[name, design] = (scenario, record, summarize(scenario, record, config.assist,
                                                            'offline'))
    return _CACHE[name, design]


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
    # event-driven steps, the watchdog at 100 Hz: never a longer silence than it allows
    assert summary['max_command_gap_s'] <= WATCHDOG_HOLD / 100.0 + 1e-6


@pytest.mark.parametrize('name', ['step-up-kerb', 'dark-stairwell', 'covered-lens'])
def test_what_the_camera_cannot_see_stops_the_chair_in_the_scan_mode_too(name: str) -> None:
    # issue 22, findings 1-3, as shipped scenarios: the scan mode (hazard_scan and its memory)
    # keeps the margin as the corridor mode does (the scan mode hit the wall with the lens
    # covered: its memory cleared every point on the all-NaN scan)
    scenario = load_scenario(name).with_params({'assist_node': {'mode': 'scan'}})
    config = LoopConfig.from_config(scenario)
    assert config.assist.mode == 'scan'
    summary = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    assert summary['violations'] == 0 and summary['min_clearance_m'] > 0.0, summary
    assert summary['final_position_m'] > 1.0          # it drove, then stopped: not a crawl


def test_a_covered_lens_delivers_frames_without_depth() -> None:
    scenario = load_scenario('covered-lens')
    camera = camera_for(scenario)
    rng = np.random.default_rng(0)
    assert capture_frame(camera, scenario, 0.5, 0.0, rng).max() > 0
    assert not capture_frame(camera, scenario, 1.5, 0.0, rng).any()


def test_paper_43_matches_the_dissertation_reproduction() -> None:
    """The node logic with simulated depth reproduces sec4.3 (exact barrier, noisy camera)."""
    _scenario, record, summary = _run('paper-4.3', 'dissertation')
    assert summary['samples'] == 20 * 100 + 1                  # timer-driven at 100 Hz
    assert summary['violations'] == 0
    assert 0.4 < summary['min_clearance_m'] < 0.6      # reproduce sec4.3: 0.50 m (p = 1)
    assert record['cmd_u'].min() == pytest.approx(-45.0, abs=5.0)
    assert record['cmd_total'].max() <= record['cmd_u_h'].max() + 1e-12   # never adds forward


def test_paper_43_with_the_defaults_keeps_the_dissertations_clearance() -> None:
    """Issue 13: the bound and docking cost the sec. 4.3 run no clearance and no early brake."""
    _s, _r, summary = _run('paper-4.3', 'corridor')
    assert summary['violations'] == 0
    assert summary['min_clearance_m'] >= 0.49
    assert summary['first_intervention_s'] >= 3.75
    # docking on the newest z2 alone would dock at the oscillation's turning points
    scenario = load_scenario('paper-4.3').with_params(
        load_params_file(CONFIG / 'corridor.yaml')).with_params(
        {'assist_node': {'docking_still_time': 0.0}})
    config = LoopConfig.from_config(scenario)
    instant = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    assert instant['min_clearance_m'] < summary['min_clearance_m'] - 0.005


def _still_wall(**assist) -> dict:
    """Run a rider holding 40 % toward a wall 2 m ahead (30 Hz noisy camera, 30 ms latency)."""
    scenario = parse_scenario({
        'name': 'still-wall', 'duration': 12.0, 'wheelchair': {'x0': 0.0},
        'obstacle': [{'from': 0.0, 'x': '2.0'}], 'joystick': [{'from': 0.0, 'u': '40'}],
        'camera': {'rate_hz': 30.0, 'width': 212, 'height': 120, 'noise': True,
                   'dropout': 0.0, 'latency': 0.03, 'seed': 3},
        'params': {'assist_node': {'mode': 'corridor', 'docking_error_weight': 0.05,
                                   'late_reading_allowance': 0.0, 'eta1': 1.5, **assist}}})
    config = LoopConfig.from_config(scenario)
    return summarize(scenario, run_offline(scenario, config), config.assist, 'offline')


def test_approaching_a_still_wall_is_not_braked_for_the_bound() -> None:
    """The bound's delta + cbar * age (~0.05 m) does not show in the ride (over_braking_s).

    At eta1 = 1.5 1/s, filtering on r_lb brakes 0.075 m/s (6 %) harder than the filter on
    the true range all the way in; on the predicted range, with the bound as the limit, it
    brakes only at start-up (no range before the first frame) and at the docking point.
    """
    summary = _still_wall()
    assert summary['violations'] == 0 and summary['min_clearance_m'] > 0.03
    assert summary['over_braking_s'] <= 2.5
    assert _still_wall(filter_on_lower_bound=True)['over_braking_s'] > 6.0


@pytest.mark.parametrize('design', ['defaults', 'corridor'])
def test_no_false_intervention_while_the_path_is_clear(design: str) -> None:
    # the scan mode (the defaults) fails safe for its first command at t = 0 only: the Joy
    # comes before the first odometry it needs
    start = 0.0 if design == 'corridor' else 0.005
    _s, record, _sum = _run('paper-4.3', design)
    clear = (record['cmd_t'] < 3.0) & (record['cmd_t'] >= start)   # obstacle at 2 m, far
    assert np.all(record['cmd_u'][clear] == 0.0)
    _s, record, _sum = _run('appear-from-out-of-range', design)
    clear = (record['cmd_t'] < 2.0) & (record['cmd_t'] >= start)   # nothing in view
    assert np.all(record['cmd_u'][clear] == 0.0)
    assert np.all(record['cmd_failsafe'][clear] == 0.0)


def test_time_from_appearance_to_reaction() -> None:
    """An obstacle appearing 2.2 m ahead: the filter has it within two camera frames.

    The command is not stopped for the observer to settle (issue 13: no stall on appearance).
    """
    _s, record, summary = _run('appear-from-out-of-range', 'corridor')
    t = record['cmd_t']
    seen = t[(t >= 2.0) & np.isfinite(record['cmd_h'])]
    assert seen.size and seen[0] - 2.0 <= 2.0 / 90.0 + 0.01
    assert summary['failsafe_events'] == 0 and summary['over_braking_s'] <= 0.2
    _s, record, old = _run('appear-from-out-of-range', 'dissertation')
    assert old['failsafe_events'] == 1 and old['over_braking_s'] > 1.0     # the old stall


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
    assert np.all(np.diff(record['truth_x'][record['truth_t'] > 2.0]) >= -1e-3)  # no backing
    # it docks: at rest within 0.15 m of the margin (the dissertation's design: 0.5 m)
    assert summary['standoff_m'] is not None and 0.05 <= summary['standoff_m'] <= 0.15
    _s, _r, old = _run('stationary-stop', 'dissertation')
    assert old['standoff_m'] > 0.45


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

    scenario = load_scenario('sensor-dropout').with_params(
        load_params_file(CONFIG / 'corridor.yaml'))
    scenario = replace(scenario, duration=4.0)
    config = LoopConfig.from_config(scenario)
    config = replace(config, assist=replace(config.assist, margin=0.45, input_limit=70.0))
    record = run_offline(scenario, config)
    summary = summarize(scenario, record, config.assist, 'offline')
    assert summary['margin_m'] == summary['keep_out_m'] == 0.45
    assert summary['input_limit_pct'] == 70.0
    filter_only = (record['cmd_intervening'] > 0.5) & (record['cmd_failsafe'] < 0.5)
    assert summary['intervention_fraction'] == float(filter_only.mean())
    write_outputs(tmp_path, scenario, record, summary)
    assert (tmp_path / 'closed_loop.png').stat().st_size > 10_000


def test_a_dropoff_is_approached_without_docking_into_its_blind_zone() -> None:
    # a kerb: closer than the near edge of the visible floor it cannot be seen (-Inf); the
    # chair rests short of it instead of docking, hunting in and out and backing off blind
    _s, record, summary = _run('dropoff-ahead', 'corridor')
    assert summary['violations'] == 0 and summary['failsafe_events'] == 0
    assert summary['max_reverse_mps'] < 0.01
    assert not np.any(np.isneginf(record['sensing_range']))


def _attendant(obstacle: str, u: str, x0: float = 0.0):
    from zcbf_assist.sim.closed_loop import attendant_path

    scenario = parse_scenario({'name': 'a', 'duration': 10.0, 'wheelchair': {'x0': x0},
                               'obstacle': [{'from': 0.0, 'x': obstacle}],
                               'joystick': [{'from': 0.0, 'u': u}]})
    t = np.arange(0.0, 10.0, 0.01)
    record = {'truth_t': t, 'truth_x': np.full(t.size, x0), 'cmd_t': t,
              'cmd_u_h': np.full(t.size, float(u))}
    return t, attendant_path(scenario, record, 0.2925)


def test_the_attendant_follows_the_rider_and_stops_dead_its_clearance_short() -> None:
    # 60 % (0.75 m/s) at a wall 3 m ahead: the body's front (0.2925 m ahead of the camera)
    # stops 0.05 m from it, at 3 - 0.3425 m, reached at 2.6575 / 0.75 s
    t, x = _attendant('3.0', '60')
    v = 60.0 * 0.0125
    expected = np.minimum(v * t, 3.0 - 0.3425)
    assert np.max(np.abs(x - expected)) < v * 0.01 + 1e-9
    # an obstacle approaching at 0.5 m/s from 4 m: the attendant meets the line, then backs
    # off with it
    t, x = _attendant('4.0 - 0.5*t', '30')
    line = 4.0 - 0.5 * t - 0.3425
    meet = (4.0 - 0.3425) / (0.375 + 0.5)
    after = t > meet + 0.05
    assert np.allclose(x[after], line[after], atol=0.01)
    assert np.allclose(x[t < meet - 0.05], 0.375 * t[t < meet - 0.05], atol=0.005)
    # a wall 0.3 m ahead of the camera, inside the line from the start: the attendant does
    # not jump back, it stays put
    _, x = _attendant('0.3', '30')
    assert np.all(x == 0.0)
