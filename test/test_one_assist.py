# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""One assist, driven everywhere (issue 23 item 1): every loop's command is AssistLogic's.

The offline loops are a plant, simulated sensors and message-level inputs around GraphLogic;
a figure they produce describes what assist_node runs, because the chair they move follows
the commands AssistLogic.step returned and nothing else.
"""

from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from zcbf_assist.core.assist_command import AssistCommand
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.sim.closed_loop_2d import Loop2DConfig, run_2d
from zcbf_assist.sim.scenarios2d import parse_scenario_2d

PACKAGE = Path(__file__).resolve().parents[1] / 'zcbf_assist'


def _count_steps(monkeypatch) -> list[AssistCommand]:
    """Record every command AssistLogic.step returns from now on."""
    commands: list[AssistCommand] = []
    original = AssistLogic.step

    def counted(self: AssistLogic, now: float) -> AssistCommand:
        command = original(self, now)
        commands.append(command)
        return command

    monkeypatch.setattr(AssistLogic, 'step', counted)
    return commands


def _wall_ahead() -> object:
    # full stick toward a wall 1.6 m ahead of the camera: the assist must slow the chair
    return parse_scenario_2d({
        'name': 'wall-ahead', 'duration': 3.0, 'start': {'x': -2.0, 'y': 0.0},
        'joystick': [{'from': 0.0, 'v': 1.0, 'omega': 0.2}],
        'world': {'room': 6.0, 'walls': [{'from': [0.1, -2.0], 'to': [0.1, 2.0]}]}})


@pytest.mark.parametrize('mode', ['corridor', 'scan'])
def test_the_2d_loop_moves_the_chair_only_by_the_assists_commands(monkeypatch, mode) -> None:
    commands = _count_steps(monkeypatch)
    record = run_2d(_wall_ahead(), mode)['record']
    assert len(commands) >= len(record['t'])      # the watchdog steps it every 10 ms at least
    speeds = np.array([c.total * WHILL_GAIN_MPS_PER_PCT for c in commands])
    turns = np.array([c.turn * AssistParams().turn_rate_full_scale for c in commands])
    moving = record['v'] != 0.0
    assert np.all(np.isin(record['v'][moving], speeds))
    assert np.all(np.isin(record['omega'][record['omega'] != 0.0], turns))
    # and it is the assist, not the rider, who drove: it slowed the chair before the wall
    assert np.min(record['v'] - record['v_h']) < -0.5


def test_the_1d_loop_and_the_campaigns_run_the_assists_step(monkeypatch) -> None:
    from zcbf_assist.eval.campaign2d import run_case_2d
    from zcbf_assist.sim.closed_loop import run_offline
    from zcbf_assist.sim.scenario import load_scenario

    commands = _count_steps(monkeypatch)
    record = run_offline(load_scenario('stationary-stop'))
    assert len(commands) >= record['cmd_total'].size > 0
    assert np.all(np.isin(record['cmd_total'], [c.total for c in commands]))
    commands.clear()
    row = run_case_2d(3, 0, ('scan', 'corridor'))
    assert 'scan' in row and 'corridor' in row and len(commands) > 2 * 500


def test_the_2d_loop_copies_none_of_the_assists_parameters() -> None:
    # Loop2DConfig held 11 copies of AssistParams fields (eta2 0, margin, curvature and the
    # turn limit not carried over): the loop now holds assist_node's AssistParams itself
    loop = {f.name for f in fields(Loop2DConfig)}
    assert not loop & {f.name for f in fields(AssistParams)}
    assert not loop & {'lookahead', 'error_weight', 'max_reverse', 'command_hold',
                       'memory_s', 'memory_near_s', 'track', 'closing_speed'}
    assert Loop2DConfig().assist == AssistParams()
    assert Loop2DConfig().lookahead == AssistParams().camera_ahead


#: Modules outside core that may call a filter directly, and why: neither moves a chair.
FILTER_CALLERS = {
    'eval/reproduce.py': "the dissertation's own sec. 3-4 simulations of the bare filter",
    'eval/bench.py': "the filter's cost per call, beside AssistLogic's",
    'sim/closed_loop.py': 'the ideal filter on the true state, to judge the record',
}


def test_no_module_outside_core_computes_a_command() -> None:
    filters = ('WheelchairAssist(', 'TwoInputAssist(', 'ScanAssist(', 'HazardMemory(',
               '.evaluate_one(', '.two_input_assist(', '.scan_assist(', '.controller()')
    offenders = []
    for path in sorted(PACKAGE.rglob('*.py')):
        relative = path.relative_to(PACKAGE).as_posix()
        if relative.startswith('core/') or relative in FILTER_CALLERS:
            continue
        text = path.read_text()
        offenders += [f'{relative}: {name}' for name in filters if name in text]
    assert offenders == []
