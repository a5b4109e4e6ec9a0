# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Replay a rosbag2 bag through the node logic (offline mode) and check it against the bag.

Inputs (depth images, camera_info, joystick, odometry) are fed in log-time order into the same
logic the nodes run (GraphLogic); the assist timer ticks at the times of the bag's recorded
commands, or at its rate when the bag has none. Every output goes into a new bag, and where the
bag holds recorded outputs the largest deviation per topic is checked against a tolerance.
"""

from __future__ import annotations

from dataclasses import asdict
import json
import math
from pathlib import Path
import time
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader
import yaml

from zcbf_assist.bag.format import TYPESTORE, BagError, BagRecorder, BagWriter, stamp_ns
from zcbf_assist.bag.replay_events import ORDER, BagEvents, apply, deliver_pipelined
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.observer_logic import ObserverParams
from zcbf_assist.core.sources import SourceParams
from zcbf_assist.interfaces import STATE_LABELS, TOPICS
from zcbf_assist.output import write_json
from zcbf_assist.params import apply_overrides, load_node_params
from zcbf_assist.sim.closed_loop import FloatArray, LoopConfig, run_offline
from zcbf_assist.sim.closed_loop_2d import Loop2DConfig, Scenario2D, node_params_2d, run_2d
from zcbf_assist.sim.graph import GraphLogic, GraphOutputs
from zcbf_assist.sim.scenario import Scenario

CONFIG_KEY = 'zcbf_assist.config'
#: Largest accepted |replayed - recorded| per output topic in offline mode (same logic, same
#: inputs, same order: the outputs are expected to be bit-identical).
OFFLINE_TOLERANCE = 1e-9


def config_json(depth: DepthParams, observer: ObserverParams, assist: AssistParams) -> str:
    """Return the node parameters of a recording as JSON (stored in the bag's custom_data)."""
    return json.dumps({'depth': asdict(depth), 'observer': asdict(observer),
                       'assist': asdict(assist)})


#: assist_node's defaults before the footprint-aware scan mode became the default (issue 23
#: item 6), for the parameters a bag's stored config may lack (the corridor mode as shipped
#: then: config/corridor.yaml); a bag stores every parameter it was recorded with since.
BEFORE_FOOTPRINT_DEFAULT = {'mode': 'corridor', 'footprint': 'point', 'eta1': 0.5,
                            'approach_eta1': 0.0, 'docking_error_weight': 0.05,
                            'late_reading_allowance': 0.0}


def _bag_config(bag: Path) -> tuple[DepthParams, ObserverParams, AssistParams]:
    """Return the parameters stored in the bag, else config/*.yaml."""
    meta = None
    if bag.is_dir():
        path = bag / 'metadata.yaml'
        try:
            # libyaml's loader where PyYAML has it: 0.1 s less per replay of a 9-topic bag
            meta = yaml.load(path.read_text(),  # noqa: S506 - a safe loader either way
                             Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
        except FileNotFoundError:
            raise BagError(f'{path}: missing. A bag whose writer was killed has none: '
                           f'`zcbf-assist bag recover {bag} --out NEW` rewrites it') from None
        except (OSError, yaml.YAMLError) as error:
            problem = str(error).splitlines()[0]
            raise BagError(f'{path}: not a rosbag2 metadata file ({problem})') from None
        if not isinstance(meta, dict):
            raise BagError(f'{path}: not a rosbag2 metadata file (no mapping)')
    custom = ((meta or {}).get('rosbag2_bagfile_information', {}).get('custom_data') or {})
    if CONFIG_KEY in custom:
        data = json.loads(custom[CONFIG_KEY])
        observer = dict(data['observer'])
        if observer.get('initial_state') is not None:
            observer['initial_state'] = tuple(observer['initial_state'])
        # a bag recorded before a parameter existed ran without it, or (for the parameters
        # whose default the switch to the footprint changed) with the default of its day
        assist = {**BEFORE_FOOTPRINT_DEFAULT, **dict(data['assist'])}
        # the observation sources' groups, (name, fields) pairs in the JSON
        assist['sources'] = tuple((str(name), SourceParams(**group))
                                  for name, group in assist.get('sources', ()))
        return (DepthParams(**data['depth']), ObserverParams(**observer),
                AssistParams(**assist))
    return (load_node_params('depth_node'), load_node_params('observer_node'),
            load_node_params('assist_node'))


def _floats(values: Any) -> list[float]:
    """Return an array field as Python floats (float(v) of each, through float64)."""
    out: list[float] = np.asarray(values, dtype=np.float64).tolist()
    return out


def _values(role: str, msg: Any) -> list[float]:
    """Return the compared values of an output message."""
    if role in ('range', 'range_solid', 'range_dropoff', 'range_free'):
        return [float(np.float32(msg.range))]      # float32 on the wire
    if role == 'range_own':
        return [float(msg.point.x)]
    if role == 'hazard_scan':
        return _floats(msg.ranges)
    if role == 'estimate':
        return [float(msg.pose.pose.position.x), float(msg.twist.twist.linear.x),
                float(msg.twist.covariance[0])]
    if role == 'command_joy':
        return _floats(msg.axes)
    if role == 'command_twist':
        return [float(msg.linear.x), float(msg.angular.z)]
    return _floats(msg.data)


def _row(role: str, msg: Any, t_ns: int) -> tuple[int, list[float]]:
    """Return (stamp [ns]: the header's, else the log time, compared values) of an output."""
    return (stamp_ns(msg.header) if hasattr(msg, 'header') else t_ns), _values(role, msg)


def _labels(msg: Any) -> list[str]:
    """Return the labels of an assist/state message (its layout's first dimension)."""
    dims = getattr(getattr(msg, 'layout', None), 'dim', None) or []
    return str(dims[0].label).split(',') if dims else []


def _deviation(a: list[list[float]], b: list[list[float]]) -> float:
    """Return max |a - b| over aligned messages; equal non-finite values deviate by 0."""
    if len(a) != len(b):
        return math.inf
    worst = 0.0
    for row_a, row_b in zip(a, b):
        if len(row_a) != len(row_b):
            return math.inf
        for x, y in zip(row_a, row_b):
            if x == y or (math.isnan(x) and math.isnan(y)):
                continue
            worst = max(worst, abs(x - y))
    return worst


def bag_config(bag: Path, overrides: dict[str, dict[str, Any]] | None = None
               ) -> tuple[DepthParams, ObserverParams, AssistParams]:
    """Return the node parameters a bag was recorded with, with overrides (--params) on top."""
    depth, observer, assist = _bag_config(bag)
    overrides = overrides or {}
    return (apply_overrides('depth_node', depth, overrides),
            apply_overrides('observer_node', observer, overrides),
            apply_overrides('assist_node', assist, overrides))


def judge(summary: dict[str, Any], overrides: dict[str, dict[str, Any]] | None) -> None:
    """Set the replay summary's outcome (and ok) from its per-topic deviations.

    Without overrides a replay is a regression check: ok when every compared topic is within
    its tolerance of the recording. With a --params file the outputs are expected to move: the
    outcome lists the topics the parameters changed, and ok only says the replay ran.
    """
    failed = sorted(t for t, d in summary['deviation'].items() if d.get('pass') is False)
    if overrides:
        summary['changed_by_params'] = failed
        summary['outcome'] = 'changed by the parameters' if failed else \
            'unchanged by the parameters'
        summary['ok'] = bool(summary['outputs'])
    else:
        summary['outcome'] = 'differs from the recording' if failed or not summary['ok'] \
            else 'matches the recording'


def replay_offline(bag: Path, out_dir: Path, remaps: dict[str, str] | None = None,
                   overrides: dict[str, dict[str, Any]] | None = None,
                   pipelined: bool = True) -> dict[str, Any]:
    """Replay bag through the node logic; write out_dir/replay (bag) and summary.json.

    overrides {node: {ros_name: value}} (a --params file) go over the recorded parameters.
    pipelined: depth_node's part in a child process that runs ahead (replay_events.py: the
    same outputs, on two cores); False: all in this process.
    """
    bag = Path(bag)
    if not bag.exists():
        raise BagError(f'{bag}: no such bag')
    remaps = remaps or {}
    by_topic = {spec.name: role for role, spec in TOPICS.items()}
    depth, observer, assist = bag_config(bag, overrides)
    out_dir.mkdir(parents=True, exist_ok=True)
    out_bag = out_dir / 'replay'
    if out_bag.exists():
        raise BagError(f'{out_bag}: already exists')
    replayed: dict[str, list[tuple[int, list[float]]]] = {}
    # the recorded outputs and the state's labels, from this one pass, for the comparison
    kept: dict[str, Any] = {'recorded': {}, 'state_labels': {}}
    start = time.perf_counter()
    try:
        reader_cm = AnyReader([bag], default_typestore=TYPESTORE)
        reader = reader_cm.__enter__()
    except Exception as error:  # rosbags raises several types for unreadable bags
        raise BagError(f'{bag}: cannot read: {error}. If its writer was killed (a truncated '
                       f'MCAP), `zcbf-assist bag recover {bag} --out NEW` keeps what it '
                       'holds') from None
    try:
        roles = {by_topic.get(remaps.get(c.topic, c.topic)) for c in reader.connections}
        if not roles & {role for role in ORDER if role != 'tick'}:
            raise BagError(f'{bag}: no input topics (depth, camera_info, joy, odom); use '
                           '--remap FROM:=TO for other names')
        # the assist's steps: at the recorded commands' log times, else at its rate from the
        # first input to the last
        recorded_ticks = 'command_joy' in roles
        period = int(round(1e9 / assist.rate))

        outputs_of = {role for role, spec in TOPICS.items() if spec.output}

        def written(role: str, topic: str, t_ns: int, msg: Any) -> None:
            if role in outputs_of:
                replayed.setdefault(topic, []).append(_row(role, msg, t_ns))

        def recorded_output(role: str, topic: str, t_ns: int, msg: Any) -> None:
            # the recorded outputs, kept from this one pass for the comparison below
            kept['recorded'].setdefault(topic, []).append(_row(role, msg, t_ns))
            if role == 'state' and topic not in kept['state_labels']:
                kept['state_labels'][topic] = _labels(msg)

        events = BagEvents(reader, remaps, recorded_ticks, period, recorded_output)
        with BagWriter(out_bag) as writer:
            writer.tap = written
            writer.writer.set_custom_data(CONFIG_KEY, config_json(depth, observer, assist))
            recorder = BagRecorder(writer, depth, assist.turn_rate_full_scale)
            graph = GraphLogic(depth, observer, assist, GraphOutputs(
                on_range=recorder.range, on_scan=recorder.scan, on_estimate=recorder.estimate,
                on_command=recorder.command))
            if pipelined:
                deliver_pipelined(events, graph)
            else:
                for role, t_ns, msg in events:
                    apply(graph, role, t_ns, msg)
            outputs = dict(writer.counts)
    finally:
        reader_cm.__exit__(None, None, None)
    elapsed = time.perf_counter() - start
    recorded: dict[str, list[tuple[int, list[float]]]] = kept['recorded']
    state_labels: dict[str, list[str]] = kept['state_labels']
    deviations = {}
    for topic, messages in recorded.items():
        rows = [v for _t, v in replayed.get(topic, [])]
        labels = state_labels.get(topic)
        if labels is not None and len(labels) < len(STATE_LABELS) and \
                tuple(labels) == STATE_LABELS[:len(labels)]:
            # a bag of an earlier version: its state has the first labels of today's
            rows = [row[:len(labels)] for row in rows]
        worst = _deviation(rows, [v for _t, v in messages])
        deviation: dict[str, Any] = {'max_abs': worst, 'tolerance': OFFLINE_TOLERANCE,
                                     'pass': bool(worst <= OFFLINE_TOLERANCE)}
        if labels is not None:
            deviation['labels'] = list(labels)       # what was compared
        deviations[topic] = deviation
    span_s = ((events.span[1] or 0) - (events.span[0] or 0)) * 1e-9
    summary = {'bag': str(bag), 'mode': 'offline', 'inputs': events.inputs, 'outputs': outputs,
               'deviation': deviations, 'bag_duration_s': span_s, 'replay_wall_s': elapsed,
               'x_realtime': span_s / elapsed if elapsed > 0 else math.inf,
               'ok': all(d['pass'] for d in deviations.values()) and bool(outputs)}
    judge(summary, overrides)
    write_json(out_dir / 'summary.json', summary)
    return summary


def _replay_one(job: tuple[Path, Path, dict[str, str], dict[str, dict[str, Any]]]
                ) -> dict[str, Any]:
    """Replay one bag (a worker process's job); a BagError becomes the summary's error."""
    bag, out_dir, remaps, overrides = job
    try:
        return replay_offline(bag, out_dir, remaps, overrides)
    except BagError as error:
        return {'bag': str(bag), 'ok': False, 'outcome': f'error: {error}', 'outputs': {},
                'deviation': {}}


def replay_many(bags: list[Path], out_dir: Path, remaps: dict[str, str] | None = None,
                overrides: dict[str, dict[str, Any]] | None = None, workers: int = 1
                ) -> dict[str, Any]:
    """Replay several bags offline, each into out_dir/<bag folder name>, on workers processes.

    Each replay is replay_offline's, independent of the others (the node logic holds no state
    across bags), so the bags replay in parallel, one process each at a time. Returns
    {'bags': [summary, ...] in the given order, 'ok', 'wall_s', 'bag_s_per_wall_s'}: the
    bag-seconds replayed per wall-clock second over all of them.

    Raises:
        BagError: two bags share a folder name (their outputs would collide), or workers < 1.
    """
    if workers < 1:
        raise BagError(f'--workers must be >= 1, got {workers}')
    names = [Path(bag).name for bag in bags]
    shared = sorted({name for name in names if names.count(name) > 1})
    if shared:
        raise BagError(f'bags share the folder name {", ".join(shared)}: their replays would '
                       'be written to the same place')
    jobs = [(Path(bag), Path(out_dir) / name, remaps or {}, overrides or {})
            for bag, name in zip(bags, names)]
    start = time.perf_counter()
    if workers == 1 or len(jobs) == 1:
        summaries = [_replay_one(job) for job in jobs]
    else:
        import concurrent.futures
        import multiprocessing

        context = multiprocessing.get_context('spawn')      # no rclpy state is forked
        with concurrent.futures.ProcessPoolExecutor(min(workers, len(jobs)),
                                                    mp_context=context) as pool:
            summaries = list(pool.map(_replay_one, jobs))
    wall = time.perf_counter() - start
    replayed = sum(float(s.get('bag_duration_s', 0.0)) for s in summaries)
    return {'bags': summaries, 'ok': all(s['ok'] for s in summaries), 'wall_s': wall,
            'bag_s_per_wall_s': replayed / wall if wall > 0 else math.inf, 'workers': workers}


def read_outputs(bag: Path, remaps: dict[str, str] | None = None
                 ) -> dict[str, list[tuple[int, list[float]]]]:
    """Return (stamp [ns], compared values) of every output message of a bag, per topic.

    The stamp is the header stamp where the message has one, else the log time.
    """
    remaps = remaps or {}
    by_topic = {spec.name: role for role, spec in TOPICS.items() if spec.output}
    out: dict[str, list[tuple[int, list[float]]]] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for connection, t_ns, raw in reader.messages():
            topic = remaps.get(connection.topic, connection.topic)
            role = by_topic.get(topic)
            if role:
                msg = reader.deserialize(raw, connection.msgtype)
                out.setdefault(topic, []).append(_row(role, msg, t_ns))
    return out


def bag_clearance(bag: Path, margin: float = 0.3) -> tuple[float, int]:
    """Return (min clearance [m], samples) of a simulation bag.

    Each /whill/odom sample is paired with the latest /sim/obstacle ground truth before it.
    """
    truth_x = math.nan
    clearance = math.inf
    samples = 0
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in (TOPICS['truth'].name, TOPICS['odom'].name)]
        for connection, _t, raw in reader.messages(connections=wanted):
            msg: Any = reader.deserialize(raw, connection.msgtype)
            if connection.topic == TOPICS['truth'].name:
                truth_x = float(msg.point.x)
            elif math.isfinite(truth_x):
                clearance = min(clearance, truth_x - float(msg.pose.pose.position.x) - margin)
                samples += 1
    return clearance, samples


def bag_scenario(bag: Path) -> str | None:
    """Return the scenario name stored in a recorded bag, if any."""
    meta = yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())
    custom = meta.get('rosbag2_bagfile_information', {}).get('custom_data') or {}
    return custom.get('zcbf_assist.scenario')


def record_offline(scenario: Scenario, config: LoopConfig, bag: Path,
                   compress: bool = True) -> dict[str, FloatArray]:
    """Run the scenario offline and write every topic into the bag folder; return the record.

    The bag carries the node parameters (CONFIG_KEY) and the scenario name, so that a replay
    uses the parameters it was recorded with.
    """
    with BagWriter(bag, compress=compress) as writer:
        writer.writer.set_custom_data(
            CONFIG_KEY, config_json(config.depth, config.observer, config.assist))
        writer.writer.set_custom_data('zcbf_assist.scenario', scenario.name)
        return run_offline(scenario, config, BagRecorder(writer, config.depth,
                                                         config.assist.turn_rate_full_scale))


#: The 2-D modes a bag can hold: assist_node's (the zone-stop baseline moves the chair by
#: commands no node publishes).
RECORDED_2D_MODES = ('scan', 'corridor')


def record_offline_2d(scenario: Scenario2D, mode: str, bag: Path,
                      config: Loop2DConfig | None = None, compress: bool = True
                      ) -> dict[str, Any]:
    """Run a 2-D scenario in an assist mode and write every topic into the bag folder.

    Returns run_2d's record and summary. The bag carries the node parameters (CONFIG_KEY) and
    the scenario name, so `zcbf-assist replay` uses the parameters it was recorded with.
    """
    if mode not in RECORDED_2D_MODES:
        raise BagError(f'mode {mode!r} cannot be recorded: a bag holds what the nodes publish '
                       f'({", ".join(RECORDED_2D_MODES)})')
    cfg = config or Loop2DConfig()
    params = node_params_2d(cfg, mode)
    with BagWriter(bag, compress=compress) as writer:
        writer.writer.set_custom_data(CONFIG_KEY, config_json(cfg.depth, ObserverParams(),
                                                              params))
        writer.writer.set_custom_data('zcbf_assist.scenario', scenario.name)
        return run_2d(scenario, mode, cfg, BagRecorder(writer, cfg.depth,
                                                      params.turn_rate_full_scale))
