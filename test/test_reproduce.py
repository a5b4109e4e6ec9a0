# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Every reproduction ID: the dissertation's claim asserted from the simulated trajectory."""

import json
from pathlib import Path

import numpy as np
import pytest

from zcbf_assist.cli import main
from zcbf_assist.eval import reproduce as rp


@pytest.fixture(scope='module')
def results() -> dict:
    return {}


def _get(results: dict, rid: str) -> rp.Result:
    if rid not in results:
        results[rid] = rp.REPRODUCTIONS[rid].simulate()
    return results[rid]


def test_ex33_safe_but_discontinuous(results: dict) -> None:
    run = _get(results, 'ex3.3').runs['S-ZCBF']
    assert run['x1'].max() < 0.0
    crossing = np.nonzero(np.diff(np.sign(run['x2'])) != 0)[0]
    assert crossing.size > 0
    # u jumps where x2 reaches 0: a step of several units in one sample, not a smooth ramp
    k = crossing[0]
    assert abs(run['u'][k + 1] - run['u'][k]) > 1.0


def test_ex34_zcbf_escapes_szcbf_bounded(results: dict) -> None:
    result = _get(results, 'ex3.4')
    zcbf = result.runs['ZCBF h_a = -x (3.42)']
    assert zcbf['t'][-1] <= 1.0 and zcbf['x'][-1] <= -1e7
    # the analytic solution x = 1/(t - 1) with u = 0
    early = zcbf['t'] < 0.9
    np.testing.assert_allclose(zcbf['x'][early], 1.0 / (zcbf['t'][early] - 1.0), rtol=1e-5)
    szcbf = result.runs['S-ZCBF (3.43)']
    assert szcbf['t'][-1] == pytest.approx(rp.HORIZONS_S['ex3.4'])
    assert np.all(np.isfinite(szcbf['x'])) and np.all(szcbf['x'] < 0.0)
    h = -szcbf['x'] / (1.0 - 0.01 * szcbf['x'] ** 3)
    # Gronwall bound (3.34): h(t) >= h(0) exp(-gamma t)
    assert np.all(h >= h[0] * np.exp(-szcbf['t']) * (1 - 1e-6))


def test_sec343_safe_and_continuous(results: dict) -> None:
    result = _get(results, 'sec3.4.3')
    run = result.runs['S-ZCBF']
    assert run['x1'].max() < 0.0 and run['h'].min() > 0.0
    assert 0.0 < run['g2'].min() and run['g2'].max() < 6.0
    assert result.metrics['u_jump_at_x2_zero'] < 1e-6
    assert result.metrics['convergence_max_abs_dx'] < rp.CONVERGENCE_TOL


def test_ex35_violates_the_input_limit(results: dict) -> None:
    run = _get(results, 'ex3.5').runs['S-ZCBF (3.57)']
    assert run['x1'].max() < 0.0
    assert np.max(np.abs(run['u'] + run['u_h'])) > 10.0


def test_sec353_input_keeps_both_constraints(results: dict) -> None:
    run = _get(results, 'sec3.5.3-input').runs['(3.71)']
    assert run['x1'].max() < 0.0
    assert np.max(np.abs(run['u'] + run['u_h'])) <= 10.0 * rp.LIMIT_TOL
    assert np.min(run['h']) > 0.0


def test_sec353_larger_eta_is_steeper(results: dict) -> None:
    result = _get(results, 'sec3.5.3-eta')
    rise = list(result.metrics['input_rise_time_10_90_s'].values())
    assert rise[0] > rise[1] > rise[2]
    for run in result.runs.values():
        assert run['x1'].max() < 0.0
        assert np.max(np.abs(run['u'] + run['u_h'])) <= 10.0 * rp.LIMIT_TOL


def test_sec353_boundary(results: dict) -> None:
    runs = _get(results, 'sec3.5.3-boundary').runs
    for name in ('x1(0) = -9', 'x1(0) = -7'):
        assert runs[name]['x1'].max() < 0.0 and runs[name]['h'].min() > 0.0
    edge = runs['x1(0) = -5']
    assert abs(edge['h'][0]) < 1e-12                   # starts on the kernel boundary
    assert edge['x1'].max() > -1e-3                    # reaches the boundary of S
    assert np.abs(edge['x2'][-1]) < 1e-2               # having stopped
    for run in runs.values():
        assert np.max(np.abs(run['u'] + run['u_h'])) <= 10.0 * rp.LIMIT_TOL


def test_sec414_tv_zcbf_keeps_the_moving_bound(results: dict) -> None:
    result = _get(results, 'sec4.1.4')
    run = result.runs['Tv-ZCBF (4.34)']
    assert np.all(run['x1'] < run['x_o'])
    assert result.metrics['u_jump_at_x2_eq_xo_dot'] < 1e-6
    assert np.min(run['u']) < 0.0                      # the controller did act


def test_sec43_wheelchair(results: dict) -> None:
    result = _get(results, 'sec4.3')
    for run in result.runs.values():
        assert np.all(run['gap_fine'] > 0.3)           # x + 0.3 < x_o(t) on a 900 Hz grid
        assert np.max(np.abs(run['total'])) <= 100.0
        assert np.min(run['u']) < 0.0
    paper = result.runs['p = 1 (eq. 4.80, dissertation)']
    # the observer estimates the obstacle velocity after its transient
    late = paper['t'] > 5.0
    assert np.max(np.abs(paper['z2'][late] - paper['xo_dot'][late])) < 0.3
    # no intervention while the obstacle is far and still (first second)
    assert np.all(paper['u'][paper['t'] < 1.0] == 0.0)


def test_cli_writes_png_and_json_per_id(tmp_path: Path, capsys) -> None:
    assert main(['reproduce', 'ex3.4', 'sec4.3', '--out', str(tmp_path)]) == 0
    for rid in ('ex3.4', 'sec4.3'):
        assert (tmp_path / f'{rid}.png').stat().st_size > 10_000
        payload = json.loads((tmp_path / f'{rid}.json').read_text())
        assert payload['ok'] is True and payload['id'] == rid
    metrics = json.loads((tmp_path / 'sec4.3.json').read_text())['metrics']
    for key in ('min_h', 't_min_h', 'min_u', 't_min_u', 'violations',
                'max_abs_total_input_pct'):
        assert key in metrics
    assert 'sec4.3' in capsys.readouterr().out


def test_cli_lists_ids_and_rejects_unknown(tmp_path: Path, capsys) -> None:
    assert main(['reproduce', '--list']) == 0
    listed = capsys.readouterr().out
    assert all(rid in listed for rid in rp.REPRODUCTIONS)
    assert main(['reproduce', 'nope', '--out', str(tmp_path)]) == 2
