#!/usr/bin/env python3
# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Put modes of several `zcbf-assist campaign2d` runs side by side on the cases all ran.

Each column is LABEL=DIR:MODE, DIR a campaign's --out folder (its journal.jsonl, a finished or
stopped run) and MODE one of the modes that run ran. Only the cases that every column ran
(not skipped, not failed) are counted, so a column's figures are on the same worlds as the
others'. Body contact is then paired case by case, the first column against each other one:
the cases where only one of the two touched, and the exact two-sided McNemar (binomial) test
of those discordant counts. docs/TURNING.md's moving-person table is

    .venv/bin/python tools/campaign2d_paired.py default=out-moving:scan \
        zone-stop=out-moving:zone-stop 'point barrier=out-point:scan'
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
from math import comb
from pathlib import Path
import sys
from typing import Any

# the campaign's own per-mode figures (what campaign2d.json reports), so a column reads as
# that run's table does
from zcbf_assist.eval.campaign2d import _mode_figures

Row = dict[str, Any]
#: The columns of the table: campaign2d's per-mode figures (report_2d's).
FIGURES = ('cases', 'violating', 'body_contact_cases', 'cases_with_a_full_stop',
           'median_changed_fraction', 'median_progress')


@dataclass(frozen=True)
class Column:
    """One mode of one campaign run: its label, journal and mode name."""

    label: str
    journal: Path
    mode: str


def parse_column(text: str) -> Column:
    """Parse LABEL=DIR:MODE (ValueError naming what is missing)."""
    label, sep, rest = text.partition('=')
    folder, sep2, mode = rest.rpartition(':')
    if not sep or not sep2 or not label or not folder or not mode:
        raise ValueError(f'column {text!r}: expected LABEL=DIR:MODE')
    return Column(label, Path(folder) / 'journal.jsonl', mode)


def read_journal(path: Path) -> dict[int, Row]:
    """Return the journal's rows that ran (by case id); a torn last line is left out.

    Read only: eval.jobs.Journal reads a journal to resume it (it checks the run's key and
    rewrites the file without a torn line), which a table of finished runs must not do.
    """
    lines = path.read_text().splitlines()
    rows: dict[int, Row] = {}
    for number, line in enumerate(lines[1:], start=2):
        try:
            batch = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):
                break
            raise ValueError(f'{path} line {number} is not JSON') from None
        for row in batch:
            if 'skipped' not in row and 'error' not in row:
                rows[int(row['id'])] = row
    return rows


def mcnemar_exact(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar p: 2 P(X <= min) for X ~ Binomial(b + c, 1/2), at most 1."""
    n = only_first + only_second
    if n == 0:
        return 1.0
    k = min(only_first, only_second)
    return min(1.0, 2 * sum(comb(n, i) for i in range(k + 1)) / float(2 ** n))


def side_by_side(columns: list[Column]) -> str:
    """Return the markdown table of the columns on their common cases and the paired tests."""
    journals = {c.journal: read_journal(c.journal) for c in columns}
    for c in columns:
        missing = [i for i, row in journals[c.journal].items() if c.mode not in row]
        if missing:
            raise ValueError(f'column {c.label!r}: {c.journal} has no mode {c.mode!r} '
                             f'(case {missing[0]})')
    common = sorted(set.intersection(*(set(journals[c.journal]) for c in columns)))
    runs = {c.label: [journals[c.journal][i][c.mode] for i in common] for c in columns}
    table = [f'{len(common)} cases that every column ran', '']
    table += ['| mode | ' + ' | '.join(FIGURES) + ' |', '|---' * (len(FIGURES) + 1) + '|']
    for c in columns:
        values = _mode_figures([journals[c.journal][i] for i in common], c.mode)
        table.append(f'| {c.label} | ' + ' | '.join(
            '-' if values.get(k) is None else
            f'{values[k]:.3f}' if isinstance(values[k], float) else str(values[k])
            for k in FIGURES) + ' |')
    first = columns[0]
    for other in columns[1:]:
        pairs = list(zip(runs[first.label], runs[other.label]))
        only_first = sum(bool(x['body_contact']) and not y['body_contact'] for x, y in pairs)
        only_other = sum(bool(y['body_contact']) and not x['body_contact'] for x, y in pairs)
        table.append(f'\nbody contact only with {first.label}: {only_first}, only with '
                     f'{other.label}: {only_other}, exact McNemar p = '
                     f'{mcnemar_exact(only_first, only_other):.2g}')
    return '\n'.join(table)


def main(argv: list[str] | None = None) -> int:
    """Print the side-by-side table; exit 2 on a bad column or journal."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('columns', nargs='+', metavar='LABEL=DIR:MODE')
    args = parser.parse_args(argv)
    try:
        print(side_by_side([parse_column(text) for text in args.columns]))
    except (OSError, ValueError, KeyError) as error:
        print(f'campaign2d_paired: {error}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
