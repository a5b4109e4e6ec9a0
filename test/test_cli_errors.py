# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A bad file a user gives a `zcbf-assist` verb: one line naming it, exit 2, no traceback."""

from pathlib import Path

import pytest

from zcbf_assist.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize('verb', [
    ['sim', '--scenario', 'paper-4.3', '--mode', 'offline'],
    ['replay', str(ROOT / 'bags' / 'paper-4.3')],
    ['sim2d', '--scenario', 'doorway'],
    ['campaign', '--n', '2'],
])
def test_out_that_is_an_existing_file_is_refused_before_the_work(verb, tmp_path, capsys) -> None:
    # issue 24: sim and replay ran, then ended in FileExistsError's traceback
    taken = tmp_path / 'taken'
    taken.write_text('a file the user keeps\n')
    assert main([*verb, '--out', str(taken)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f'zcbf-assist {verb[0]}: --out {taken}: exists and is not a folder']
    assert taken.read_text() == 'a file the user keeps\n'


def test_a_params_file_that_does_not_exist_is_one_line(tmp_path, capsys) -> None:
    # issue 24: `campaign --params /nonexistent.yaml` ended in a ParameterError traceback
    missing = tmp_path / 'nonexistent.yaml'
    assert main(['campaign', '--n', '2', '--params', str(missing),
                 '--out', str(tmp_path / 'c')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f'zcbf-assist campaign: {missing}: cannot read')


def test_calibrate_may_overwrite_its_params_file(tmp_path, capsys) -> None:
    # calibrate's --out is a file: an existing one is not refused as a folder would be
    out = tmp_path / 'mounting.yaml'
    out.write_text('{}\n')
    code = main(['calibrate', str(tmp_path / 'no_bag'), '--out', str(out)])
    assert 'exists and is not a folder' not in capsys.readouterr().err
    assert code != 0                                    # the bag is missing: its own error


@pytest.mark.parametrize('flag', [['--camera-profile', '424x240@30'], ['--depth-noise', 'off']])
def test_a_2d_world_refuses_what_its_loop_cannot_do(flag, tmp_path, capsys) -> None:
    # issue 23 finding 3: `sim --scenario doorway --record` ran and silently wrote no bag
    # (it writes the bags now: test_node_loop_2d.py)
    assert main(['sim', '--scenario', 'doorway', *flag, '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f'no {flag[0]} yet' in err[0], err
    assert not (tmp_path / 'o' / 'bag').exists()


def test_a_2d_world_runs_with_a_params_file_and_names_a_missing_one(tmp_path, capsys) -> None:
    # `sim --scenario <2-D world> --params FILE` refused --params until the 2-D loop took a
    # params file (`sim2d --params`, stop 35); a file that is not there is named
    from pathlib import Path

    config = Path(__file__).resolve().parents[1] / 'config'
    assert main(['sim', '--scenario', 'turn-toward-wall', '--params',
                 str(config / 'point.yaml'), '--out', str(tmp_path / 'o')]) == 0
    assert 'body clearance' in capsys.readouterr().out
    assert main(['sim', '--scenario', 'turn-toward-wall', '--params', str(tmp_path / 'x.yaml'),
                 '--out', str(tmp_path / 'p')]) == 2
    err = capsys.readouterr().err
    assert 'x.yaml' in err and 'cannot read' in err
