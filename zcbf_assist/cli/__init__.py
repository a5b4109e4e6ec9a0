# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The `zcbf-assist` command line: it only parses arguments and calls the library."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from zcbf_assist.sim.scenario import Scenario


def _reproduce(args: argparse.Namespace) -> int:
    from zcbf_assist.eval import reproduce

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


def _camera_override(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """Apply --camera-profile WxH@HZ and --depth-noise (offline mode) to the scenario."""
    from dataclasses import replace

    from zcbf_assist.core.errors import ParameterError

    if args.camera_profile is None and args.depth_noise is None:
        return scenario
    if args.mode != 'offline':
        raise ParameterError('--camera-profile/--depth-noise', 'only with --mode offline')
    camera = scenario.camera
    if args.camera_profile is not None:
        try:
            size, rate = args.camera_profile.split('@')
            width, height = (int(v) for v in size.lower().split('x'))
            rate_hz = float(rate)
        except ValueError:
            raise ParameterError('--camera-profile', f'{args.camera_profile!r}: expected '
                                 'WxH@HZ, e.g. 424x240@30') from None
        if not (16 <= width <= 1920 and 16 <= height <= 1080 and 1.0 <= rate_hz <= 300.0):
            raise ParameterError('--camera-profile', f'{args.camera_profile!r}: out of range')
        camera = replace(camera, width=width, height=height, rate_hz=rate_hz)
    if args.depth_noise is not None:
        camera = replace(camera, noise=args.depth_noise == 'on')
    return replace(scenario, camera=camera)


def _sim2d(args: argparse.Namespace) -> int:
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.sim.closed_loop_2d import MODES, run_2d, write_2d
    from zcbf_assist.sim.scenarios2d import load_scenario_2d

    try:
        scenario = load_scenario_2d(args.scenario)
        from zcbf_assist.sim.closed_loop_2d import Loop2DConfig
        config = Loop2DConfig.from_params_file(getattr(args, 'params', None))
    except (ZcbfError, ValueError) as error:
        print(f'zcbf-assist sim2d: {error}', file=sys.stderr)
        return 2
    modes = MODES if args.mode in ('all', None) else (args.mode,)
    out = Path(args.out)
    record = getattr(args, 'record', False)
    if record:
        from zcbf_assist.bag.format import BagError
        from zcbf_assist.bag.replay import RECORDED_2D_MODES, record_offline_2d
        bags = {mode: out / f'bag-{mode}' for mode in modes if mode in RECORDED_2D_MODES}
        taken = [str(bag) for bag in bags.values() if bag.exists()]
        if taken or not bags:
            why = (f'{", ".join(taken)} already exist(s)' if taken else
                   f'--mode {args.mode} has no node mode to record '
                   f'({", ".join(RECORDED_2D_MODES)})')
            print(f'zcbf-assist sim2d: --record: {why}', file=sys.stderr)
            return 2
        runs = {}
        for mode in modes:
            try:
                runs[mode] = record_offline_2d(scenario, mode, bags[mode], config) \
                    if mode in bags else run_2d(scenario, mode, config)
            except BagError as error:
                print(f'zcbf-assist sim2d: {error}', file=sys.stderr)
                return 2
    else:
        runs = {mode: run_2d(scenario, mode, config) for mode in modes}
    write_2d(out, scenario, runs, config)
    print(f'{"mode":<13} {"violations":>10} {"min clearance":>14} {"body clearance":>15} '
          f'{"full stops":>10} {"changed":>8} {"pass [s]":>9} {"reverse":>9}')
    for mode, run in runs.items():
        s = run['summary']
        passed = 'n/a' if s['pass_time_s'] is None else f'{s["pass_time_s"]:.2f}'
        print(f'{mode:<13} {s["violations"]:>10} {s["min_clearance_m"]:>12.3f} m '
              f'{s["min_body_clearance_m"]:>13.3f} m {s["full_stops"]:>10} '
              f'{100 * s["changed_fraction"]:>7.1f}% {passed:>9} '
              f'{1000 * s["reverse_m"]:>6.0f} mm')
    print(f'\nsummary: {(out / "summary.json").resolve()}\nfigure:  '
          f'{(out / "world.png").resolve()}')
    if record:
        for mode, bag in bags.items():
            print(f'bag ({mode}): {bag.resolve()}  (replay: zcbf-assist replay {bag})')
    ok, line = _verdict_2d(scenario.pass_x is not None or scenario.pass_y is not None,
                           {mode: run['summary'] for mode, run in runs.items()})
    print(line)
    return 0 if ok else 1


def _verdict_2d(has_pass_line: bool, summaries: dict[str, dict[str, Any]]) -> tuple[bool, str]:
    """Return (ok, line) of a 2-D run: the assist modes' verdict.

    ok: scan and corridor have no violation, and where the scenario has a pass line the scan
    mode passes it without a full stop on the way (stops_before_pass: resting at the wall
    beyond is no stop in the passage). zone-stop is the baseline: reported, not judged.
    """
    problems = [f'{mode}: {s["violations"]} violating steps' for mode, s in summaries.items()
                if mode != 'zone-stop' and s['violations']]
    scan = summaries.get('scan')
    if scan is not None and has_pass_line:
        if scan['pass_time_s'] is None:
            problems.append('scan: never passed')
        elif scan['stops_before_pass']:
            problems.append(f'scan: {scan["stops_before_pass"]} full stops before passing')
    if problems:
        return False, 'FAILED: ' + '; '.join(problems)
    return True, 'ok: no violation in the assist modes' + (
        ', the scan mode passed without a full stop' if scan is not None and has_pass_line
        else '')


def _sim(args: argparse.Namespace) -> int:
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.sim import closed_loop
    from zcbf_assist.sim.scenario import load_scenario, shipped_scenarios
    from zcbf_assist.sim.scenarios2d import shipped_scenarios_2d

    if args.scenario in shipped_scenarios_2d() and args.scenario not in shipped_scenarios():
        # a 2-D world: the offline 2-D loop (there is no 2-D node graph yet); what it cannot
        # do is refused, not ignored (a --record wrote no bag and said nothing)
        unsupported = [flag for flag, given in (
            ('--camera-profile', bool(args.camera_profile)),
            ('--depth-noise', bool(args.depth_noise))) if given]
        if unsupported:
            print(f'zcbf-assist sim: {args.scenario} is a 2-D world, run offline by the 2-D '
                  f'loop, which has no {", ".join(unsupported)} yet (issue 23)',
                  file=sys.stderr)
            return 2
        print(f'{args.scenario} is a 2-D scenario: run offline in the scan, corridor and '
              'zone-stop modes (as `zcbf-assist sim2d`)', file=sys.stderr)
        return _sim2d(argparse.Namespace(scenario=args.scenario, mode='all', out=args.out,
                                         record=args.record, params=args.params))

    try:
        scenario = load_scenario(args.scenario)
        if args.params:
            from zcbf_assist.params import load_params_file
            scenario = scenario.with_params(load_params_file(Path(args.params)))
        config = closed_loop.LoopConfig.from_config(scenario)
        scenario = _camera_override(scenario, args)
    except (ZcbfError, ValueError) as error:
        print(f'zcbf-assist sim: {error}', file=sys.stderr)
        return 2
    out = Path(args.out)
    interrupted = False
    if args.mode == 'offline':
        if args.record:
            from zcbf_assist.bag.replay import record_offline
            record = record_offline(scenario, config, out / 'bag')
        else:
            record = closed_loop.run_offline(scenario, config)
    else:
        from zcbf_assist.bringup.processes import run_ros
        from zcbf_assist.core.errors import BringupError, RunInterruptedError
        try:
            record = run_ros(scenario, args.scenario, out,
                             record_to=out / 'bag' if args.record else None)
        except RunInterruptedError as stop:
            # Ctrl-C: every node is stopped; what was recorded is summarized, marked partial
            if not (stop.record['cmd_t'].size and stop.record['truth_t'].size):
                print('zcbf-assist sim: interrupted before the scenario started; nothing '
                      'written', file=sys.stderr)
                return 130
            record, interrupted = stop.record, True
        except BringupError as error:
            print(f'zcbf-assist sim: {error}', file=sys.stderr)
            return 1
    summary = closed_loop.summarize(scenario, record, config.assist, args.mode)
    if interrupted:
        summary['interrupted_at_s'] = float(record['truth_t'][-1])
    closed_loop.write_outputs(out, scenario, record, summary)
    if interrupted:
        print(f'zcbf-assist sim: interrupted at t = {summary["interrupted_at_s"]:.1f} s of '
              f'{scenario.duration:g} s; partial summary: {(out / "summary.json").resolve()}',
              file=sys.stderr)
        return 130
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        shown = f'{value:.4f}' if isinstance(value, float) else value
        print(f'{key:<{width}}  {shown}')
    print(f'\nsummary: {(out / "summary.json").resolve()}\nfigure:  '
          f'{(out / "closed_loop.png").resolve()}')
    ok, line = closed_loop.verdict(scenario, summary)
    print(line)
    return 0 if ok else 1


def _replay(args: argparse.Namespace) -> int:
    from zcbf_assist.bag.replay import replay_offline
    from zcbf_assist.core.errors import ZcbfError

    remaps = {}
    for item in args.remap:
        source, sep, target = item.partition(':=')
        if not sep or not source or not target:
            print(f'zcbf-assist replay: --remap {item!r}: expected FROM:=TO', file=sys.stderr)
            return 2
        remaps[source] = target
    try:
        overrides = {}
        if args.params:
            from zcbf_assist.params import load_params_file
            overrides = load_params_file(Path(args.params))
        if len(args.bag) > 1 or args.workers != 1:
            if args.mode != 'offline':
                print('zcbf-assist replay: several bags or --workers: offline mode only',
                      file=sys.stderr)
                return 2
            return _replay_many(args, remaps, overrides)
        if args.mode == 'offline':
            summary = replay_offline(Path(args.bag[0]), Path(args.out), remaps, overrides)
        else:
            from zcbf_assist.bag.replay_ros import replay_ros
            summary = replay_ros(Path(args.bag[0]), Path(args.out), remaps, args.rate,
                                 overrides=overrides)
    except (ZcbfError, RuntimeError) as error:
        print(f'zcbf-assist replay: {error}', file=sys.stderr)
        return 2
    changed = summary.get('changed_by_params')
    for topic, count in summary['outputs'].items():
        deviation = summary['deviation'].get(topic)
        check = _deviation_line(deviation)
        if changed is not None and deviation and 'pass' in deviation:
            # with --params the recording is a reference, not an expectation
            verdict = 'changed by the parameters' if topic in changed else 'unchanged'
            check = f"max |dev| {deviation['max_abs']:.3g} from the recording: {verdict}"
        print(f'{topic:<32} {count:>7}  {check}')
    speed = f"x real time: {summary['x_realtime']:.1f}; " if 'x_realtime' in summary else ''
    print(f"{speed}{summary['outcome']}; ok: {summary['ok']}; "
          f"summary: {(Path(args.out) / 'summary.json').resolve()}")
    return 0 if summary['ok'] else 1


def _replay_many(args: argparse.Namespace, remaps: dict[str, str],
                 overrides: dict[str, dict[str, Any]]) -> int:
    """Replay every bag of args offline on args.workers processes; one line per bag."""
    from zcbf_assist.bag.replay import replay_many

    result = replay_many([Path(bag) for bag in args.bag], Path(args.out), remaps, overrides,
                         args.workers)
    for summary in result['bags']:
        speed = f"{summary['x_realtime']:7.1f}x" if 'x_realtime' in summary else '      -'
        print(f"{Path(summary['bag']).name:<28} {speed}  {summary['outcome']}; "
              f"ok: {summary['ok']}")
    print(f"{len(result['bags'])} bags on {args.workers} worker(s): "
          f"{result['wall_s']:.1f} s, {result['bag_s_per_wall_s']:.1f} bag-s per s; "
          f"ok: {result['ok']}; summaries: {Path(args.out).resolve()}/<bag>/summary.json")
    return 0 if result['ok'] else 1


def _deviation_line(deviation: dict[str, Any] | None) -> str:
    """Return one line on a replayed topic's deviation from its recording."""
    if not deviation:
        return 'no reference'
    if 'pass' not in deviation:
        return f"max |dev| {deviation['max_abs']:.3g} (measured: {deviation['measured']})"
    verdict = 'pass' if deviation['pass'] else 'FAIL'
    if 'max_forward_excess' in deviation:
        return (f"max |dev| {deviation['max_abs']:.3g}; more forward than the recording "
                f"within {deviation['window_s']:g} s: {deviation['max_forward_excess']:.3g} "
                f"<= {deviation['tolerance']:g}: {verdict}")
    return f"max |dev| {deviation['max_abs']:.3g} <= {deviation['tolerance']:g}: {verdict}"


def _print_bag(counts: dict[str, int], bag: Path) -> int:
    """Print the messages per topic of a written bag and its path; return 0."""
    for topic, count in counts.items():
        print(f'{topic:<40} {count:>7}')
    print(f'bag: {bag.resolve()}')
    return 0


def _bag_from_png(args: argparse.Namespace) -> int:
    from zcbf_assist.bag.tools import from_png
    from zcbf_assist.core.errors import ZcbfError

    try:
        counts = from_png(Path(args.folder), args.rate, Path(args.out),
                          Path(args.camera_info) if args.camera_info else None)
    except ZcbfError as error:
        print(f'zcbf-assist bag from-png: {error}', file=sys.stderr)
        return 2
    return _print_bag(counts, Path(args.out))


def _bag_recover(args: argparse.Namespace) -> int:
    from zcbf_assist.bag.tools import recover
    from zcbf_assist.core.errors import ZcbfError

    try:
        counts = recover(Path(args.bag), Path(args.out))
    except ZcbfError as error:
        print(f'zcbf-assist bag recover: {error}', file=sys.stderr)
        return 2
    return _print_bag(counts, Path(args.out))


def _record(args: argparse.Namespace) -> int:
    from zcbf_assist.bag.record import record
    from zcbf_assist.core.errors import ZcbfError

    try:
        counts = record(args.topics, Path(args.out), args.duration)
    except ZcbfError as error:
        print(f'zcbf-assist record: {error}', file=sys.stderr)
        return 2
    for topic in args.topics:
        count = counts.get(topic, 0)
        print(f'{topic:<40} {count:>7}' + ('  (no publisher was seen: nothing recorded)'
                                           if count == 0 else ''))
    silent = [t for t in args.topics if not counts.get(t)]
    if silent:
        print(f'zcbf-assist record: no message on {", ".join(silent)}', file=sys.stderr)
    print(f'bag: {Path(args.out).resolve()}')
    return 0


def _bench(args: argparse.Namespace) -> int:
    from zcbf_assist.eval import bench

    if args.soak or args.flood:
        results = bench.run_load(Path(args.out), args.soak or args.flood, args.busy,
                                 flood=bool(args.flood))
    else:
        results = bench.run(Path(args.out), quick=args.quick)
    print(bench.table(results))
    print(f'bench.json: {(Path(args.out) / "bench.json").resolve()}')
    return 0


def _campaign(args: argparse.Namespace) -> int:
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.eval import campaign
    from zcbf_assist.eval.jobs import JOURNAL_NAME, Journal
    from zcbf_assist.params import load_params_file

    out = Path(args.out)
    overrides = load_params_file(Path(args.params)) if args.params else None
    if args.replay_case is not None:
        path, summary = campaign.replay_case(args.replay_case, args.seed, out, overrides)
        print(f'case {args.replay_case} (seed {args.seed}): '
              f'{"feasible" if summary["feasible"] else "infeasible"} '
              f'({summary["classification"]}); '
              f'min_h {summary["min_h"]:.4f} m, violations {summary["violations"]}')
        print(f'scenario: {path.resolve()}  (rerun: zcbf-assist sim --mode offline '
              f'--scenario {path})')
        return 0
    if args.n < 1:
        print('zcbf-assist campaign: --n must be >= 1', file=sys.stderr)
        return 2
    try:
        journal = Journal(out / JOURNAL_NAME, campaign.campaign_key(args.seed, overrides),
                          args.resume)
    except ZcbfError as error:
        print(f'zcbf-assist campaign: {error}', file=sys.stderr)
        return 2
    rows = campaign.run_campaign(args.n, args.seed, args.workers, args.scheduler, overrides,
                                 journal)
    result = campaign.report(rows, args.n, args.seed)
    campaign.write_campaign(out, rows, result)
    print(campaign.table(result))
    print(f'campaign.json: {(out / "campaign.json").resolve()}')
    return 0


def _campaign2d(args: argparse.Namespace) -> int:
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.eval import campaign2d
    from zcbf_assist.eval.jobs import JOURNAL_NAME, Journal

    out = Path(args.out)
    source_sets = tuple(campaign2d.SOURCE_SETS) if args.source_sets is None else \
        tuple(args.source_sets.split(','))
    if not source_sets or not set(source_sets) <= set(campaign2d.SOURCE_SETS):
        print(f'zcbf-assist campaign2d: --source-sets must be among '
              f'{",".join(campaign2d.SOURCE_SETS)}, got {args.source_sets!r}', file=sys.stderr)
        return 2
    if args.replay_case is not None:
        out.mkdir(parents=True, exist_ok=True)
        path = out / f'case2d-{args.seed}-{args.replay_case}.yaml'
        path.write_text(campaign2d.case_yaml_2d(args.replay_case, args.seed, source_sets))
        params = f' --params {args.params}' if args.params else ''
        print(f'scenario: {path.resolve()}  (run: zcbf-assist sim2d --scenario {path}'
              f'{params})')
        return 0
    if args.n < 1:
        print('zcbf-assist campaign2d: --n must be >= 1', file=sys.stderr)
        return 2
    modes = tuple(args.modes.split(','))
    if 'scan' not in modes or not set(modes) <= set(campaign2d.MODES):
        print(f'zcbf-assist campaign2d: --modes must be among {",".join(campaign2d.MODES)} '
              f'and include scan, got {args.modes!r}', file=sys.stderr)
        return 2
    try:
        if args.params:
            from zcbf_assist.sim.closed_loop_2d import Loop2DConfig
            Loop2DConfig.from_params_file(args.params)
        journal = Journal(out / JOURNAL_NAME, campaign2d.campaign_key_2d(
            args.seed, modes, args.params, source_sets, args.worlds), args.resume)
    except (ZcbfError, ValueError) as error:
        print(f'zcbf-assist campaign2d: {error}', file=sys.stderr)
        return 2
    rows = campaign2d.run_campaign_2d(args.n, args.seed, args.workers, args.scheduler,
                                      modes, args.params, source_sets, args.worlds, journal)
    result = campaign2d.report_2d(rows, args.n, args.seed)
    campaign2d.write_campaign_2d(out, rows, result)
    print(campaign2d.table_2d(result))
    print(f'campaign2d.json: {(out / "campaign2d.json").resolve()}')
    return 0


def _faults(args: argparse.Namespace) -> int:
    from zcbf_assist.eval import faults

    if args.offline:
        from zcbf_assist.sim.harness import finding_cases

        print(f'{"closed-loop case (joystick +100 %, point-mass chair)":<75} min gap [m]')
        for name, gap in finding_cases():
            print(f'{name:<75} {gap:11.3f}')
        return 0
    try:
        results = faults.run_faults(Path(args.out), args.only or None)
    except RuntimeError as error:
        print(f'zcbf-assist faults: {error}', file=sys.stderr)
        return 1
    faults.write_faults(Path(args.out), results)
    print(faults.table(results))
    print(f'faults.json: {(Path(args.out) / "faults.json").resolve()}')
    ok = all(r.survived and r.safe_within_s is not None and r.recovered_within_s is not None
             for r in results)
    return 0 if ok else 1


def _calibrate(args: argparse.Namespace) -> int:
    from zcbf_assist.bag.calibrate import calibrate
    from zcbf_assist.core.errors import ZcbfError

    try:
        result = calibrate(Path(args.source), Path(args.out), args.intrinsics,
                           Path(args.camera_info) if args.camera_info else None, args.topic)
    except ZcbfError as error:
        print(f'zcbf-assist calibrate: {error}', file=sys.stderr)
        return 2
    print(result.report())
    print(f'params: {Path(args.out).resolve()} (use: --params-file for depth_node, or '
          '`zcbf-assist replay BAG --params FILE`)')
    return 0


def _perception(args: argparse.Namespace) -> int:
    from zcbf_assist.bag.calibrate import parse_intrinsics
    from zcbf_assist.core.errors import ZcbfError
    from zcbf_assist.eval.perception import run

    try:
        result = run(Path(args.data), parse_intrinsics(args.intrinsics), Path(args.out))
    except ZcbfError as error:
        print(f'zcbf-assist perception: {error}', file=sys.stderr)
        return 2
    print(result['calibration'])
    for key in ('real_floor', 'real_floor_fx_360', 'real_floor_fx_410_shifted'):
        print(key, result[key])
    for row in result['thin_poles']:
        print('pole', row)
    print('speckle 3x (m nearer than the wall):', result['speckle_3x'])
    for row in result['dropoffs']:
        print('drop-off', row)
    print(f'perception.json: {(Path(args.out) / "perception.json").resolve()}')
    return 0


def _params(args: argparse.Namespace) -> int:
    from zcbf_assist.params import parameter_table

    print(parameter_table())
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of `zcbf-assist`."""
    parser = argparse.ArgumentParser(prog='zcbf-assist', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    dds = argparse.ArgumentParser(add_help=False)
    dds.add_argument('--domain-id', type=int, metavar='N',
                     help='ROS_DOMAIN_ID of the nodes it starts (default: the exported one, '
                     'else 0)')
    rep = sub.add_parser('reproduce', help='rerun the simulations of chapters 3-4')
    rep.add_argument('ids', nargs='*', metavar='ID', help='reproduction IDs (default: all)')
    rep.add_argument('--out', default='out/reproduce', help='output folder (default: %(default)s)')
    rep.add_argument('--list', action='store_true', help='print the IDs and exit')
    rep.set_defaults(func=_reproduce)
    sim2d = sub.add_parser('sim2d', help='run a 2-D scenario (issue 14: turning) offline '
                           "through the nodes' logic (GraphLogic) in assist_node's scan and "
                           'corridor modes, beside the zone-stop baseline')
    sim2d.add_argument('--scenario', default='doorway',
                       help='shipped name (a file in config/scenarios2d, without .yaml) or '
                            'YAML file')
    sim2d.add_argument('--mode', choices=('all', 'scan', 'corridor', 'zone-stop'), default='all',
                       help='all: the three modes (default: %(default)s)')
    sim2d.add_argument('--out', default='out/sim2d', help='output folder (default: %(default)s)')
    sim2d.add_argument('--record', action='store_true',
                       help="also write each node mode's run as a bag (OUT/bag-MODE: the "
                            'topics as the live nodes carry them), for `zcbf-assist replay`')
    sim2d.add_argument('--params', metavar='FILE',
                       help='ROS 2 params file: its depth_node and assist_node sections on '
                            "top of the parameters' defaults (e.g. config/corridor.yaml)")
    sim2d.set_defaults(func=_sim2d)
    sim = sub.add_parser('sim', parents=[dds], help='run a scenario through the node graph')
    sim.add_argument('--scenario', default='paper-4.3', help='shipped name or YAML file')
    sim.add_argument('--out', default='out/sim', help='output folder (default: %(default)s)')
    sim.add_argument('--mode', choices=('ros', 'offline'), default='ros',
                     help='ros: every node in its own process over DDS (default); offline: '
                     'the same node logic in one process, deterministic')
    sim.add_argument('--camera-profile', metavar='WxH@HZ',
                     help="override the scenario's depth stream, e.g. 424x240@30 (offline)")
    sim.add_argument('--depth-noise', choices=('on', 'off'),
                     help="override the scenario's depth noise (offline)")
    sim.add_argument('--record', action='store_true',
                     help='also write every topic into DIR/bag (rosbag2 MCAP)')
    sim.add_argument('--params', metavar='FILE',
                     help="ROS 2 params file (any node's section, e.g. from `zcbf-assist "
                     "calibrate`) over the shipped and the scenario's parameters")
    sim.set_defaults(func=_sim)
    rep_bag = sub.add_parser('replay', parents=[dds],
                             help='replay a bag through the node logic')
    rep_bag.add_argument('bag', nargs='+', help='rosbag2 folder (metadata.yaml + .mcap); '
                         'several: each replays into OUT/<its folder name> (offline)')
    rep_bag.add_argument('--out', required=True, help='output folder')
    rep_bag.add_argument('--workers', type=int, default=1,
                         help='offline: replay the bags on this many processes at once '
                         '(default: %(default)s)')
    rep_bag.add_argument('--mode', choices=('offline', 'ros'), default='offline',
                         help='offline: node logic in bag-time order; ros: a player over DDS '
                         'with /clock into the node processes (use_sim_time)')
    rep_bag.add_argument('--rate', type=float, default=1.0, help='ros mode playback rate')
    rep_bag.add_argument('--remap', action='append', default=[], metavar='FROM:=TO',
                         help="take the bag's topic FROM as TO (repeatable)")
    rep_bag.add_argument('--params', metavar='FILE',
                         help="ROS 2 params file (any node's section) over the parameters the "
                         'bag was recorded with, e.g. a calibration')
    rep_bag.set_defaults(func=_replay)
    rec = sub.add_parser('record', parents=[dds],
                         help='record live topics into a rosbag2 MCAP bag')
    rec.add_argument('topics', nargs='+', metavar='TOPIC')
    rec.add_argument('--out', required=True, help='bag folder to create')
    rec.add_argument('--duration', type=float, help='stop after this many seconds '
                     '(default: at SIGINT/SIGTERM)')
    rec.set_defaults(func=_record)
    ben = sub.add_parser('bench', parents=[dds],
                         help='measure speed against the usual alternatives')
    ben.add_argument('--quick', action='store_true', help='fewer samples (under 3 minutes)')
    load = ben.add_mutually_exclusive_group()
    load.add_argument('--soak', type=float, metavar='MIN',
                      help='only the graph over DDS for MIN minutes: command gap p99 / p99.9 / '
                      'max, RSS and latency growth per hour')
    load.add_argument('--flood', type=float, metavar='MIN',
                      help='as --soak with a 5 kHz joystick and a 20,000-bin scan (scan mode)')
    ben.add_argument('--busy', type=int, default=0, metavar='N',
                     help='N processes spinning a core each beside the graph (with --soak or '
                     '--flood; default: %(default)s)')
    ben.add_argument('--out', default='out/bench', help='output folder (default: %(default)s)')
    ben.set_defaults(func=_bench)
    # the options of both campaigns' case runner (eval/campaign.py run_jobs)
    cluster = argparse.ArgumentParser(add_help=False)
    cluster.add_argument('--seed', type=int, default=0,
                         help='campaign seed (default: %(default)s)')
    cluster.add_argument('--workers', type=int,
                         help='LocalCluster worker processes (default: one per core; 1: this '
                              'process, no dask)')
    cluster.add_argument('--scheduler', metavar='ADDRESS',
                         help='run on an existing dask.distributed cluster (tcp://host:8786)')
    cluster.add_argument('--resume', action='store_true',
                         help="keep the finished cases of OUT/journal.jsonl (a stopped run's) "
                              'and run only the rest; refused if the code, seed or options '
                              'differ (without it the journal starts anew)')
    camp = sub.add_parser('campaign', parents=[cluster],
                          help='randomized closed-loop scenarios, classified')
    camp.add_argument('--n', type=int, default=500, help='number of cases (default: %(default)s)')
    camp.add_argument('--params', metavar='FILE',
                      help='ROS 2 params file on top of every case (e.g. '
                           'config/dissertation.yaml)')
    camp.add_argument('--replay-case', type=int, metavar='ID',
                      help='write case ID as scenario YAML into DIR and rerun it')
    camp.add_argument('--out', default='out/campaign', help='output folder (default: %(default)s)')
    camp.set_defaults(func=_campaign)
    camp2 = sub.add_parser('campaign2d', parents=[cluster],
                           help='randomized 2-D worlds (issue 14): the scan assist beside the '
                                'corridor and zone-stop modes, classified')
    camp2.add_argument('--n', type=int, default=200, help='number of cases (default: %(default)s)')
    camp2.add_argument('--replay-case', type=int, metavar='ID',
                       help='write case ID as a 2-D scenario YAML into DIR')
    camp2.add_argument('--modes', default='scan,corridor,zone-stop',
                       help='comma-separated modes to run, scan among them '
                            '(default: %(default)s)')
    camp2.add_argument('--params', metavar='FILE',
                       help='ROS 2 params file every case runs with: its depth_node and '
                            'assist_node sections (e.g. config/corridor.yaml)')
    camp2.add_argument('--source-sets', metavar='SETS',
                       help='the chair sources each case is drawn from, comma-separated '
                            'names of campaign2d.SOURCE_SETS (default: every set; camera: '
                            'the front camera alone, the campaigns before issue 25)')
    camp2.add_argument('--worlds', default='all', choices=('all', 'still', 'moving'),
                       help='the cases run: all, those without a person (still) or those '
                            'with one walking (moving) (default: %(default)s)')
    camp2.add_argument('--out', default='out/campaign2d',
                       help='output folder (default: %(default)s)')
    camp2.set_defaults(func=_campaign2d)
    flt = sub.add_parser('faults', parents=[dds],
                         help='inject faults into the live node graph over DDS')
    flt.add_argument('--out', default='out/faults', help='output folder (default: %(default)s)')
    flt.add_argument('--only', action='append', metavar='FAULT',
                     help='run only this fault (repeatable; names as in the table)')
    flt.add_argument('--offline', action='store_true',
                     help="instead: issue 10's closed-loop cases through the node logic "
                     '(sim/harness.py), min true gap of each')
    flt.set_defaults(func=_faults)
    cal = sub.add_parser('calibrate', help='fit the floor plane: the camera mounting '
                         '(camera_height, camera_pitch, camera_roll) as a depth_node params file')
    cal.add_argument('source', help='rosbag2 bag or folder of 16-bit depth PNGs (mm)')
    cal.add_argument('--out', required=True, help='params file to write (YAML)')
    source = cal.add_mutually_exclusive_group()
    source.add_argument('--intrinsics', metavar='FX,FY,CX,CY',
                        help='pinhole intrinsics [px] (default: the camera_info in the bag)')
    source.add_argument('--camera-info', metavar='FILE', help='ROS camera calibration YAML')
    cal.add_argument('--topic', help='depth image topic of the bag (default: the only one, or '
                     '/camera/camera/depth/image_rect_raw)')
    cal.set_defaults(func=_calibrate)
    per = sub.add_parser('perception', help='measure the depth front end: real D4xx floor '
                         'frames, thin poles, speckle, drop-offs (docs/RESULTS.md)')
    per.add_argument('--data', default='test/data/aims_slam_d4xx_floor/depth',
                     help='16-bit depth PNGs of a camera over a floor (default: %(default)s)')
    per.add_argument('--intrinsics', default='383,383,320,240', metavar='FX,FY,CX,CY',
                     help='their intrinsics [px] (default: %(default)s)')
    per.add_argument('--out', default='out/perception', help='output folder (default: '
                     '%(default)s)')
    per.set_defaults(func=_perception)
    par = sub.add_parser('params', help="print every node's parameters, defaults and bounds "
                         '(docs/PARAMETERS.md, markdown)')
    par.set_defaults(func=_params)
    bag = sub.add_parser('bag', help='bag tools').add_subparsers(dest='bag_command',
                                                                 required=True)
    png = bag.add_parser('from-png', help='pack 16-bit depth PNGs into a rosbag2 bag')
    png.add_argument('folder', help='folder of *.png (16-bit, mm), sorted by name')
    png.add_argument('--rate', type=float, required=True, help='frame rate [Hz]')
    png.add_argument('--camera-info', help='ROS camera calibration YAML')
    png.add_argument('--out', required=True, help='bag folder to create')
    png.set_defaults(func=_bag_from_png)
    rec_bag = bag.add_parser('recover', help='rewrite an unclosed bag (e.g. after kill -9) '
                             'up to its last complete chunk as a complete bag')
    rec_bag.add_argument('bag', help='rosbag2 folder with the .mcap file')
    rec_bag.add_argument('--out', required=True, help='bag folder to create')
    rec_bag.set_defaults(func=_bag_recover)
    return parser


#: verbs whose --out is a file (every other verb writes into a folder)
OUT_IS_A_FILE = frozenset({'calibrate'})


def main(argv: list[str] | None = None) -> int:
    """Run `zcbf-assist`; return the exit code."""
    args = build_parser().parse_args(argv)
    domain_id = getattr(args, 'domain_id', None)
    if domain_id is not None:
        if not 0 <= domain_id <= 232:
            print(f'zcbf-assist: --domain-id {domain_id}: must be in [0, 232]', file=sys.stderr)
            return 2
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    verb = ' '.join(str(v) for v in (args.command, getattr(args, 'bag_command', None)) if v)
    out = getattr(args, 'out', None)
    if isinstance(out, str) and args.command not in OUT_IS_A_FILE and Path(out).exists() \
            and not Path(out).is_dir():
        # before the work, not after it: `--out` is a folder the command writes into
        print(f'zcbf-assist {verb}: --out {out}: exists and is not a folder', file=sys.stderr)
        return 2
    from zcbf_assist.core.errors import ZcbfError

    try:
        return int(args.func(args))
    except (ZcbfError, OSError) as error:
        # a bad file or parameter a verb did not catch itself: one line, not a traceback
        print(f'zcbf-assist {verb}: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
