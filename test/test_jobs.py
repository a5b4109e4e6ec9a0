# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The campaigns' case runner: a stopped campaign resumes from its journal (eval/jobs.py)."""

import json

import pytest

from zcbf_assist.cli import main
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.eval.jobs import Journal, run_jobs

RAN: list[int] = []


def _square(jobs):
    RAN.extend(job[0] for job in jobs)
    return [{'id': job[0], 'value': job[0] ** 2 + job[1]} for job in jobs]


class StopError(Exception):
    pass


def _stops_at_six(jobs):
    if any(job[0] >= 6 for job in jobs):
        raise StopError                          # the run ends here (Ctrl-C, a lost machine)
    return _square(jobs)


def test_a_stopped_run_resumes_with_only_the_cases_it_lacks(tmp_path) -> None:
    jobs = [(k, 7) for k in range(10)]
    whole = run_jobs(_square, jobs, 3, 1, None)
    path = tmp_path / 'journal.jsonl'
    with pytest.raises(StopError):
        run_jobs(_stops_at_six, jobs, 3, 1, None, Journal(path, {'seed': 7}, resume=False))
    RAN.clear()
    resumed = run_jobs(_square, jobs, 3, 1, None, Journal(path, {'seed': 7}, resume=True))
    assert resumed == whole
    assert sorted(RAN) == [6, 7, 8, 9]          # the two batches before the stop were kept
    # a longer campaign of the same key grows the journal: only the new cases run
    RAN.clear()
    more = run_jobs(_square, [(k, 7) for k in range(12)], 3, 1, None,
                    Journal(path, {'seed': 7}, resume=True))
    assert sorted(RAN) == [10, 11] and [r['id'] for r in more] == list(range(12))
    # a shorter one returns only its own cases
    assert run_jobs(_square, jobs[:4], 3, 1, None,
                    Journal(path, {'seed': 7}, resume=True)) == whole[:4]


def test_a_line_torn_by_the_stop_is_dropped_and_its_cases_run_again(tmp_path) -> None:
    path = tmp_path / 'journal.jsonl'
    run_jobs(_square, [(k, 0) for k in range(4)], 2, 1, None,
             Journal(path, {'seed': 0}, resume=False))
    text = path.read_text()
    path.write_text(text[:-9])                            # the last batch half written
    RAN.clear()
    rows = run_jobs(_square, [(k, 0) for k in range(4)], 2, 1, None,
                    Journal(path, {'seed': 0}, resume=True))
    assert sorted(RAN) == [2, 3] and [r['value'] for r in rows] == [0, 1, 4, 9]
    assert len(path.read_text().splitlines()) == 3        # the header and two whole batches


def test_a_journal_of_other_settings_or_other_code_is_refused_naming_what_differs(
        tmp_path) -> None:
    path = tmp_path / 'journal.jsonl'
    run_jobs(_square, [(0, 0)], 1, 1, None, Journal(path, {'seed': 0}, resume=False))
    with pytest.raises(ParameterError, match='seed'):
        Journal(path, {'seed': 1}, resume=True)
    header = json.loads(path.read_text().splitlines()[0])
    header['journal']['code_sha256'] = '0' * 64          # written by other code
    path.write_text(json.dumps(header) + '\n' + '\n'.join(path.read_text().splitlines()[1:]))
    with pytest.raises(ParameterError, match='code_sha256'):
        Journal(path, {'seed': 0}, resume=True)
    (tmp_path / 'other.jsonl').write_text('[{"id": 0}]\n')
    with pytest.raises(ParameterError, match='not a campaign journal'):
        Journal(tmp_path / 'other.jsonl', {'seed': 0}, resume=True)
    # without --resume the journal starts anew
    assert Journal(path, {'seed': 1}, resume=False).rows == []
    assert len(path.read_text().splitlines()) == 1


def test_the_campaign_command_resumes_to_the_rows_of_an_uninterrupted_run(tmp_path) -> None:
    fresh, resumed = tmp_path / 'fresh', tmp_path / 'resumed'
    assert main(['campaign', '--n', '3', '--seed', '5', '--workers', '1',
                 '--out', str(fresh)]) == 0
    assert main(['campaign', '--n', '2', '--seed', '5', '--workers', '1',
                 '--out', str(resumed)]) == 0
    assert main(['campaign', '--n', '3', '--seed', '5', '--workers', '1', '--resume',
                 '--out', str(resumed)]) == 0
    assert json.loads((resumed / 'cases.json').read_text()) == \
        json.loads((fresh / 'cases.json').read_text())
    # another seed on the same journal is refused, exit 2
    assert main(['campaign', '--n', '3', '--seed', '6', '--workers', '1', '--resume',
                 '--out', str(resumed)]) == 2
