# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Run a pytest tier N times with busy processes beside it and count the passing runs.

`make test-stress` (defaults: the ros and slow tiers, 10 runs, 2 busy processes):

    python test/stress.py --runs 10 --busy 2 -- -m 'ros or slow'

Each busy process spins one CPU-bound Python loop (the other jobs of a shared 2-core machine).
The busy processes live in their own process group and end with this command, also on a
failure, SIGTERM or Ctrl-C. Each run is a fresh pytest process (so a fresh ROS_DOMAIN_ID); the
names of the failing tests of each run and the count are printed and written as JSON (--out),
each run's whole pytest output beside it (OUT-runK.log).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

BUSY_LOOP = 'while True:\n    pass\n'
FAILED = re.compile(r'^(?:FAILED|ERROR) (\S+)', re.MULTILINE)


def start_busy(count: int) -> list[subprocess.Popen[bytes]]:
    """Start count CPU-bound processes, each in a process group of its own."""
    return [subprocess.Popen([sys.executable, '-c', BUSY_LOOP], start_new_session=True)
            for _ in range(count)]


def stop_all(processes: list[subprocess.Popen[bytes]]) -> None:
    """Kill the processes' groups and reap them."""
    for process in processes:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    for process in processes:
        process.wait()


#: The pytest run under way (ended with SIGINT, as Ctrl-C would, when this command is stopped).
RUNNING: list[subprocess.Popen[str]] = []


def run_once(pytest_args: list[str], log: Path | None = None) -> tuple[bool, float, list[str]]:
    """Run pytest once; return whether it passed, its wall time [s] and the failed test ids.

    log: where pytest's whole output is written (the console gets its last 4000 characters).
    """
    start = time.monotonic()
    # -rfE lists every failure and error by id in the short summary
    process = subprocess.Popen([sys.executable, '-m', 'pytest', '-q', '-rfE', *pytest_args],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    RUNNING.append(process)
    try:
        output, _ = process.communicate()
    finally:
        RUNNING.remove(process)
    elapsed = time.monotonic() - start
    if log is not None:
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_text(output)
    sys.stdout.write(output[-4000:])
    return process.returncode == 0, elapsed, FAILED.findall(output)


def stop_pytest() -> None:
    """End a running pytest as Ctrl-C does (its fixtures stop the nodes), then for sure."""
    for process in list(RUNNING):
        process.send_signal(signal.SIGINT)
        try:
            process.wait(60.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run, print the count; exit 0 only when every run passed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=10, help='pytest runs (default 10)')
    parser.add_argument('--busy', type=int, default=2,
                        help='CPU-bound processes beside the tests (default 2)')
    parser.add_argument('--out', type=Path, default=None, help='write the counts as JSON')
    parser.add_argument('pytest_args', nargs='*', help="pytest's arguments (after --)")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.busy < 0:
        parser.error('--runs must be >= 1 and --busy >= 0')

    # launched as a background job SIGINT is ignored, and pytest would inherit that: then
    # stop_pytest's SIGINT does nothing (conftest.py restores it for the tests' processes)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    busy = start_busy(args.busy)

    def _terminate(signum: int, _frame: object) -> None:
        stop_pytest()
        stop_all(busy)
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _terminate)
    rows = []
    try:
        for k in range(args.runs):
            log = args.out.with_name(f'{args.out.stem}-run{k + 1}.log') if args.out else None
            passed, elapsed, failed = run_once(args.pytest_args, log)
            rows.append({'run': k + 1, 'passed': passed, 'seconds': round(elapsed, 1),
                         'failed': failed})
            print(f'stress run {k + 1}/{args.runs}: {"pass" if passed else "FAIL"} in '
                  f'{elapsed:.0f} s{"" if passed else ": " + ", ".join(failed)}', flush=True)
    finally:
        stop_all(busy)
    count = sum(row['passed'] for row in rows)
    print(f'stress: {count} of {len(rows)} runs passed with {args.busy} busy processes '
          f'beside `pytest {" ".join(args.pytest_args)}`')
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({'busy': args.busy, 'pytest_args': args.pytest_args,
                                        'passed': count, 'runs': rows}, indent=2) + '\n')
    return 0 if count == len(rows) else 1


if __name__ == '__main__':
    sys.exit(main())
