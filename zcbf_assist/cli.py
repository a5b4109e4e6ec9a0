# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The `zcbf-assist` command line: it only parses arguments and calls the library."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys


def _reproduce(args: argparse.Namespace) -> int:
    from zcbf_assist.sim import reproduce

    if args.list:
        for rid, repro in reproduce.REPRODUCTIONS.items():
            print(f'{rid:<18} {repro.figures:<16} {repro.claim}')
        return 0
    ids = args.ids or list(reproduce.REPRODUCTIONS)
    try:
        results = reproduce.run(ids, Path(args.out))
    except KeyError as error:
        print(f'zcbf-assist reproduce: {error.args[0]}', file=sys.stderr)
        return 2
    print(reproduce.table(results))
    print(f'\nfigures and metrics: {Path(args.out).resolve()}/<ID>.png, <ID>.json')
    return 0 if all(all(r.checks.values()) for r in results.values()) else 1


def _sim(args: argparse.Namespace) -> int:
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.core.scenario import load_scenario
    from zcbf_assist.sim import closed_loop

    try:
        scenario = load_scenario(args.scenario)
        config = closed_loop.LoopConfig.from_config(scenario)
    except ZcbfError as error:
        print(f'zcbf-assist sim: {error}', file=sys.stderr)
        return 2
    out = Path(args.out)
    if args.mode == 'offline':
        record = closed_loop.run_offline(scenario, config)
    else:
        from zcbf_assist.sim.ros_mode import run_ros
        try:
            record = run_ros(scenario, args.scenario, out)
        except (RuntimeError, TimeoutError) as error:
            print(f'zcbf-assist sim: {error}', file=sys.stderr)
            return 1
    summary = closed_loop.summarize(scenario, record, config.assist, args.mode)
    closed_loop.write_outputs(out, scenario, record, summary)
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        shown = f'{value:.4f}' if isinstance(value, float) else value
        print(f'{key:<{width}}  {shown}')
    print(f'\nsummary: {(out / "summary.json").resolve()}\nfigure:  '
          f'{(out / "closed_loop.png").resolve()}')
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of `zcbf-assist`."""
    parser = argparse.ArgumentParser(prog='zcbf-assist', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    rep = sub.add_parser('reproduce', help='rerun the simulations of chapters 3-4')
    rep.add_argument('ids', nargs='*', metavar='ID', help='reproduction IDs (default: all)')
    rep.add_argument('--out', default='out/reproduce', help='output folder (default: %(default)s)')
    rep.add_argument('--list', action='store_true', help='print the IDs and exit')
    rep.set_defaults(func=_reproduce)
    sim = sub.add_parser('sim', help='run a scenario through the node graph')
    sim.add_argument('--scenario', default='paper-4.3', help='shipped name or YAML file')
    sim.add_argument('--out', default='out/sim', help='output folder (default: %(default)s)')
    sim.add_argument('--mode', choices=('ros', 'offline'), default='ros',
                     help='ros: every node in its own process over DDS (default); offline: '
                     'the same node logic in one process, deterministic')
    sim.set_defaults(func=_sim)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run `zcbf-assist`; return the exit code."""
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == '__main__':
    sys.exit(main())
