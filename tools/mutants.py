#!/usr/bin/env python3
# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Re-run hand mutants of safety lines against the tests: each must be killed.

Each mutant changes one line of zcbf_assist in a temporary copy of the checkout; the tests
(default: the unit tier, `pytest -m unit`) run against the copy. A mutant that survives is a
safety line no test pins. Add a mutant here when a safety line changes.

    .venv/bin/python tools/mutants.py                         # every mutant, the unit tier
    .venv/bin/python tools/mutants.py --tests test/test_mutants.py
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutant:
    """One line of a module and what the mutant makes of it."""

    name: str
    path: str
    line: str
    mutant: str


MUTANTS = (
    Mutant('command limit held for 1.0/rate', 'zcbf_assist/core/logic.py',
           'hold, high = WATCHDOG_HOLD / p.rate, total * WHILL_GAIN_MPS_PER_PCT',
           'hold, high = 1.0 / p.rate, total * WHILL_GAIN_MPS_PER_PCT'),
    Mutant('drop-off range + camera_to_front', 'zcbf_assist/core/depth.py',
           'dropoff = max(edge - p.camera_to_front, 0.0)',
           'dropoff = max(edge + p.camera_to_front, 0.0)'),
    Mutant('close hold timed by the stamps only', 'zcbf_assist/core/close_hold.py',
           'age = age_now if abs(age_stamp - age_now) > CLOCK_SKEW_TOLERANCE_S else age_stamp',
           'age = age_stamp'),
    Mutant('range prediction adds the obstacle velocity', 'zcbf_assist/core/assist_modes.py',
           'closing = lg._last_total * WHILL_GAIN_MPS_PER_PCT - lg._estimate.velocity',
           'closing = lg._last_total * WHILL_GAIN_MPS_PER_PCT + lg._estimate.velocity'),
    Mutant('retreat row on r + shrink', 'zcbf_assist/core/unicycle.py',
           'retreat = self.alpha.eta1 * (self.barrier.margin - (r[ok] - cut[ok]))',
           'retreat = self.alpha.eta1 * (self.barrier.margin - (r[ok] + cut[ok]))'),
)


def run_mutant(mutant: Mutant, tests: list[str], python: str) -> tuple[bool, float]:
    """Return (killed, seconds): the tests fail on a copy of the checkout with the mutant."""
    with tempfile.TemporaryDirectory(prefix='zcbf_mutant_') as tmp:
        copy = Path(tmp) / 'repo'
        shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(
            '.git', '.venv*', '.launch-ws', 'out', '__pycache__', '*.egg-info', 'build',
            'install', 'log', '.pytest_cache', '.ruff_cache', '.hypothesis'))
        target = copy / mutant.path
        text = target.read_text()
        if text.count(mutant.line) != 1:
            raise SystemExit(f'{mutant.name}: the line is not once in {mutant.path} '
                             f'(update tools/mutants.py): {mutant.line!r}')
        target.write_text(text.replace(mutant.line, mutant.mutant))
        env = dict(os.environ, PYTHONPATH=str(copy), PYTHONDONTWRITEBYTECODE='1')
        start = time.monotonic()
        run = subprocess.run([python, '-m', 'pytest', '-x', '-q', '-p', 'no:cacheprovider',
                              *tests], cwd=copy, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        return run.returncode != 0, time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    """Run every mutant; print killed / SURVIVED per mutant; exit 1 if one survived."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--tests', nargs='*', default=['-m', 'unit'],
                        help='pytest arguments (default: -m unit, the unit tier)')
    args = parser.parse_args(argv)
    survived = 0
    for mutant in MUTANTS:
        killed, seconds = run_mutant(mutant, args.tests, sys.executable)
        survived += not killed
        print(f'{"killed  " if killed else "SURVIVED"} {mutant.name} ({mutant.path}, '
              f'{seconds:.0f} s)', flush=True)
    print(f'{len(MUTANTS) - survived} of {len(MUTANTS)} mutants killed')
    return 1 if survived else 0


if __name__ == '__main__':
    raise SystemExit(main())
