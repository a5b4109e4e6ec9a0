# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""tools/campaign2d_paired.py: the side-by-side table of the 2-D campaign in docs/TURNING.md."""

import importlib.util
import json
from pathlib import Path
import sys
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool() -> ModuleType:
    spec = importlib.util.spec_from_file_location('campaign2d_paired',
                                                  ROOT / 'tools' / 'campaign2d_paired.py')
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules['campaign2d_paired'] = module      # its dataclass looks itself up there
    spec.loader.exec_module(module)
    return module


def _figures(contact: bool, progress: float) -> dict:
    return {'violation': contact, 'body_contact': contact, 'full_stops': int(contact),
            'changed_fraction': 0.5, 'progress': progress, 'min_clearance_m': 0.1,
            'min_body_clearance_m': 0.0 if contact else 0.2}


def _journal(folder: Path, rows: list[dict]) -> None:
    folder.mkdir()
    header = json.dumps({'journal': {'seed': 0}})
    batches = [json.dumps(rows[:2]), json.dumps(rows[2:])]
    (folder / 'journal.jsonl').write_text('\n'.join([header, *batches]) + '\n')


def test_exact_mcnemar_is_the_two_sided_binomial_tail() -> None:
    tool = _tool()
    assert tool.mcnemar_exact(0, 5) == pytest.approx(2 / 32)         # 2 x (1/2)^5
    assert tool.mcnemar_exact(1, 9) == pytest.approx(2 * 11 / 1024)  # 2 x (1 + 10) / 2^10
    assert tool.mcnemar_exact(9, 1) == tool.mcnemar_exact(1, 9)
    assert tool.mcnemar_exact(3, 3) == 1.0 and tool.mcnemar_exact(0, 0) == 1.0


def test_columns_count_only_the_cases_every_run_ran_and_pair_them(tmp_path: Path) -> None:
    tool = _tool()
    # run a: cases 1-4 (case 4 skipped); run b: cases 1-4 (case 3 failed): common cases 1, 2
    _journal(tmp_path / 'a', [
        {'id': 1, 'scan': _figures(True, 0.5), 'zone-stop': _figures(True, 0.4)},
        {'id': 2, 'scan': _figures(False, 0.9), 'zone-stop': _figures(True, 0.6)},
        {'id': 3, 'scan': _figures(True, 0.1), 'zone-stop': _figures(True, 0.1)},
        {'id': 4, 'skipped': 'a still world (--worlds moving)'}])
    _journal(tmp_path / 'b', [
        {'id': 1, 'scan': _figures(False, 0.7)},
        {'id': 2, 'scan': _figures(False, 0.8)},
        {'id': 3, 'error': 'RuntimeError: boom'},
        {'id': 4, 'scan': _figures(True, 0.2)}])
    text = tool.side_by_side([tool.parse_column(f'default={tmp_path / "a"}:scan'),
                              tool.parse_column(f'zone={tmp_path / "a"}:zone-stop'),
                              tool.parse_column(f'point={tmp_path / "b"}:scan')])
    assert text.startswith('2 cases that every column ran')
    assert '| default | 2 | 1 | 1 | 1 | 0.500 | 0.700 |' in text
    assert '| zone | 2 | 2 | 2 | 2 | 0.500 | 0.500 |' in text
    assert '| point | 2 | 0 | 0 | 0 | 0.500 | 0.750 |' in text
    assert 'only with default: 0, only with zone: 1, exact McNemar p = 1' in text
    assert 'only with default: 1, only with point: 0, exact McNemar p = 1' in text


def test_a_mode_the_run_did_not_run_or_a_bad_column_is_refused(tmp_path: Path, capsys) -> None:
    tool = _tool()
    _journal(tmp_path / 'a', [{'id': 1, 'scan': _figures(False, 1.0)},
                              {'id': 2, 'scan': _figures(False, 1.0)}])
    assert tool.main([f'x={tmp_path / "a"}:corridor']) == 2
    assert "has no mode 'corridor'" in capsys.readouterr().err
    assert tool.main(['no-folder-or-mode']) == 2
    assert 'expected LABEL=DIR:MODE' in capsys.readouterr().err
    assert tool.main([f'x={tmp_path / "missing"}:scan']) == 2
