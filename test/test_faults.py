# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Fault injection over real DDS: every fault is survived, diagnosed, made safe and recovered."""

import json

import pytest

from zcbf_assist.cli import main
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.eval import faults

ASSIST = AssistParams()
#: time for the fail-safe ramp to take the normal 30 % forward command to 0 (1.33 m/s^2)
RAMP_S = faults.NORMAL_PCT / 80.0 / ASSIST.failsafe_deceleration
#: transport and scheduling allowance of a loaded 2-core machine (DDS, Python timers)
SLACK_S = 0.3
FRAME_S = 1.0 / faults.CAMERA_HZ

#: the deadline of each 'stop' fault, from the parameters that define it
DEADLINES = {
    'joystick stops': ASSIST.joy_timeout,
    'Joy with 0 axes': ASSIST.joy_timeout, 'Joy with 1 axis': ASSIST.joy_timeout,
    'Joy NaN axes': ASSIST.joy_timeout,
    'range -Inf': RAMP_S,          # immediate: the guard on min_range retreats
    'range NaN': RAMP_S,
    'image all zeros': RAMP_S + FRAME_S, 'image all 65535': RAMP_S + FRAME_S,
    'person under the minimum depth': RAMP_S + FRAME_S,
    'range -Inf with min_range 5 m': RAMP_S,      # min(5, camera_min_depth): full retreat
}
#: words one of the diagnostics during each fault must contain
WORDS = {
    'depth stream stops': 'range silent', 'joystick stops': 'joystick silent',
    'observer node killed and restarted': 'estimate silent', 'range NaN': 'NaN',
    'range -Inf': '-inf', 'range +Inf (nothing in view)': 'nothing in view',
    'image wrong encoding': 'encoding', 'image wrong step': 'step',
    'image truncated data': 'bytes', 'image zero size': 'width x height',
    # in front of the obstacle at the docking standoff (issue 13) the last reading was close:
    # a frame without data is then the dark near corridor of issue 10's finding 1
    'image all zeros': ('valid pixels', 'dark'), 'image all 65535': ('valid pixels', 'dark'),
    'Joy with 0 axes': '0 axes', 'Joy with 1 axis': '1 axes', 'Joy NaN axes': 'not finite',
    'duplicate stamps': 'not newer', 'out-of-order stamps': 'not newer',
    'backward stamps': 'not newer', 'invalid parameter set at run time': 'rejected',
    'second publisher on the command topic': 'bypass',
    'person under the minimum depth': 'too close',
    'Range stamped 1000 s in the future': 'future',
    'cmd_vel_in with the enable button released': 'enable button',
    'cmd_vel_in against a Joy at rest': 'priority', 'odometry silent': 'odometry silent',
    'odometry jumps 0.4 m': 'odometry jumped',
    'unsafe parameter set (sensor_timeout 10 s)': 'rejected',
    'valid parameter set keeps the estimate': 'accepted',
    'range -Inf with min_range 5 m': '-inf',
    'frame over the pixel budget (2000 x 1500)': 'max_pixels',
    '/clock steps back 5 s': 'clock jumped',
}
ALL_FAULTS = faults.FAULTS + faults.SIM_TIME_FAULTS


@pytest.fixture(scope='module')
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp('faults')
    code = main(['faults', '--out', str(out)])
    payload = json.loads((out / 'faults.json').read_text())
    return code, {row['fault']: row for row in payload['faults']}


def test_every_listed_fault_is_injected(results) -> None:
    code, rows = results
    assert set(rows) == {f.name for f in ALL_FAULTS} == set(WORDS)
    assert code == 0


@pytest.mark.parametrize('fault', ALL_FAULTS, ids=lambda f: f.name)
def test_fault_is_survived_diagnosed_safe_and_recovered(results, fault) -> None:
    row = results[1][fault.name]
    assert row['survived'], f'a node died or the assist stopped publishing: {row}'
    words = WORDS[fault.name]
    words = words if isinstance(words, tuple) else (words,)
    assert any(w in m for w in words for m in [row['diagnostic'], *row['diagnostics']]), row
    assert row['recovered_within_s'] is not None, row
    if fault.expect in ('ride-through', 'steady'):
        assert row['safe_within_s'] == 0.0       # never more forward than normal (or steady)
        assert row['max_command_pct'] <= faults.NORMAL_PCT + 1.0
    else:
        deadline = DEADLINES.get(fault.name, ASSIST.sensor_timeout + RAMP_S + FRAME_S)
        assert row['safe_within_s'] is not None, row
        # slack: transport and the injector's own step (SLACK_S), and the longest the command
        # stream stalled during the fault (a loaded machine delays the assist's action by as
        # much; measured, not guessed)
        assert row['safe_within_s'] <= deadline + SLACK_S + row['max_command_gap_s'], row
