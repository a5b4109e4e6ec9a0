# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Replay a bag over DDS into the real node processes, on the bag's time.

A player publishes the bag's inputs with their original timing (or --rate) and /clock, the
nodes run with use_sim_time, and a recorder keeps their outputs.
"""

from __future__ import annotations

import bisect
import math
from pathlib import Path
import time
from typing import Any

import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from zcbf_assist.bag.format import TYPESTORE, BagError
from zcbf_assist.bag.record import Recorder, message_class
from zcbf_assist.bag.replay import bag_config, judge, read_outputs
from zcbf_assist.bringup.processes import (
    ProcessGroup,
    node_arguments,
    ros_environment,
    share_environment,
)
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.errors import BringupError
from zcbf_assist.interfaces import GRAPH, TOPICS
from zcbf_assist.output import write_json
from zcbf_assist.params import ros_values

#: What a replay over DDS is checked against its recording. Ranges are computed from the same
#: frames: exact, message by message (by header stamp). Estimates and commands depend on when
#: a message arrives and a timer fires, which the machine's load shifts: their deviation is a
#: measured figure (summary.json), not a verdict. The verdict on the commands is what the chair
#: needs: never more forward than the recording was within COMMAND_WINDOW_NS of the same bag
#: time (a live assist acts on inputs at most sensor_timeout old; older, its fail-safe stops
#: the chair), to COMMAND_TOLERANCE (the Joy axes are float32).
ROS_TOLERANCE = {TOPICS['range'].name: 1e-6, TOPICS['range_solid'].name: 1e-6,
                 TOPICS['range_dropoff'].name: 1e-6, TOPICS['range_free'].name: 1e-6}
MEASURED = (TOPICS['estimate'].name, TOPICS['command_joy'].name)
COMMAND_WINDOW_NS = int(round(AssistParams().sensor_timeout * 1e9))
COMMAND_TOLERANCE = 1e-6
INPUT_ROLES = ('depth', 'camera_info', 'joy', 'odom')
RANGE_TOPICS = {TOPICS[r].name for r in ('range', 'range_solid', 'range_dropoff',
                                         'range_free')}
EDGE_NS = 500_000_000
WINDOW_NS = 15_000_000


def _load_inputs(bag: Path, remaps: dict[str, str]) -> list[tuple[int, str, str, bytes]]:
    """Return the bag's input messages as (log time [ns], topic, type, CDR bytes)."""
    by_topic = {spec.name: role for role, spec in TOPICS.items()}
    inputs: list[tuple[int, str, str, bytes]] = []
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for connection, t_ns, raw in reader.messages():
            topic = remaps.get(connection.topic, connection.topic)
            if by_topic.get(topic) in INPUT_ROLES:
                inputs.append((t_ns, topic, connection.msgtype, bytes(raw)))
    return inputs


def _nearest_deviation(replayed: list[tuple[int, list[float]]],
                       recorded: list[tuple[int, list[float]]], by_order: bool,
                       forward_only: bool = False, window_ns: int = WINDOW_NS) -> float:
    if not replayed or not recorded:
        return math.inf
    if by_order:
        # same frames, same stamps: pair exactly by header stamp (dropped frames are counted
        # separately)
        stamped = {t: values for t, values in recorded}
        pairs = [((t, v), (t, stamped[t])) for t, v in replayed if t in stamped]
        if not pairs:
            return math.inf
    else:
        # the timer phase differs from the recording: compare with the recorded commands
        # within one timer period (+ jitter) and take the closest, so that a step between two
        # ticks is not counted as a deviation
        times = [t for t, _v in recorded]
        worst = 0.0
        for t, values in replayed:
            low = bisect.bisect_left(times, t - window_ns)
            high = bisect.bisect_right(times, t + window_ns)
            if low == high:
                continue
            if forward_only:
                # how much more forward than every recorded command nearby (the forward axis)
                excess = values[1] - max(recorded[k][1][1] for k in range(low, high))
                worst = max(worst, excess)
            else:
                worst = max(worst, min(_max_abs(values, recorded[k][1])
                                       for k in range(low, high)))
        return worst
    return max(_max_abs(a, b) for (_ta, a), (_tb, b) in pairs)


def _max_abs(a: list[float], b: list[float]) -> float:
    worst = 0.0
    for x, y in zip(a, b):
        if x == y or (math.isnan(x) and math.isnan(y)):
            continue
        worst = max(worst, abs(x - y))
    return worst


def replay_ros(bag: Path, out_dir: Path, remaps: dict[str, str] | None = None,
               rate: float = 1.0, startup_timeout: float = 30.0,
               overrides: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """Publish the bag's inputs over DDS into the node processes; record and compare outputs."""
    bag = Path(bag)
    if not bag.exists():
        raise BagError(f'{bag}: no such bag')
    if not rate > 0:
        raise BagError(f'--rate: must be > 0, got {rate}')
    inputs = _load_inputs(bag, remaps or {})
    recorded = read_outputs(bag, remaps)
    if not inputs:
        raise BagError(f'{bag}: no input topics; use --remap FROM:=TO')
    out_dir.mkdir(parents=True, exist_ok=True)
    env = ros_environment()
    share_environment(env)
    group = ProcessGroup(env, out_dir / 'logs')
    outputs = [TOPICS[r].name for r in ('range', 'range_solid', 'range_dropoff', 'range_free',
                                         'estimate', 'command_joy', 'command_twist', 'state')]
    recorder = None
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    player = rclpy.create_node('zcbf_player', context=context)
    try:
        configs = dict(zip(('depth_node', 'observer_node', 'assist_node'),
                           bag_config(bag, overrides)))
        for name, config_file, remap in GRAPH:
            if name not in configs:
                continue
            # the parameters the bag was recorded with, over config/*.yaml
            overrides = ros_values(configs[name])
            args = node_arguments(name, config_file, remap, overrides) + [
                '-p', 'use_sim_time:=true']
            group.start(name, f'zcbf_assist.nodes.{name}', args)
        recorder = Recorder(outputs, out_dir / 'replay', parameter_overrides=[
            Parameter('use_sim_time', value=True)])
        clock = player.create_publisher(Clock, '/clock', 10)
        publishers = {}
        for _t, topic, msgtype, _raw in inputs:
            if topic not in publishers:
                role = next(r for r, s in TOPICS.items() if s.name == topic)
                qos = qos_profile_sensor_data if TOPICS[role].sensor_qos else QoSProfile(
                    depth=100, reliability=ReliabilityPolicy.RELIABLE)
                publishers[topic] = player.create_publisher(message_class(msgtype), topic, qos)
        deadline = time.monotonic() + startup_timeout
        ready = False
        while time.monotonic() < deadline:
            recorder.spin(0.1)
            ready = (all(p.get_subscription_count() > 0 for p in publishers.values()) and
                     len(recorder.subscriptions) >= 3)
            if ready or group.failed():
                break
        if not ready:
            raise BringupError(f'graph not connected after {startup_timeout} s; see '
                               f'{group.log_dir}')
        # discovery completes on the subscriber side a little after the publisher sees the
        # match; best-effort depth frames sent before that are lost
        settle_end = time.monotonic() + 1.0
        while time.monotonic() < settle_end:
            recorder.spin(0.05)
        t0 = inputs[0][0]
        start = time.monotonic()
        next_clock = t0

        def publish_clock(t_ns: int) -> None:
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 10**9)
            clock.publish(msg)

        for t_ns, topic, _msgtype, raw in inputs:
            due = start + (t_ns - t0) * 1e-9 / rate
            while time.monotonic() < due:
                if next_clock <= t0 + (time.monotonic() - start) * rate * 1e9:
                    publish_clock(next_clock)
                    next_clock += 10**7
                recorder.spin(0.0005)
            publish_clock(t_ns)
            publishers[topic].publish(raw)
        end = inputs[-1][0]
        for _ in range(20):
            end += 10**7
            publish_clock(end)
            recorder.spin(0.01)
        recorder.spin(0.5)
    finally:
        group.stop()
        if recorder is not None:
            counts = recorder.close()
        else:
            counts = {}
        player.destroy_node()
        rclpy.try_shutdown(context=context)
    replayed = read_outputs(out_dir / 'replay') if (out_dir / 'replay').exists() else {}
    deviation: dict[str, dict[str, Any]] = {}
    first, last = inputs[0][0], inputs[-1][0]
    for topic in [*ROS_TOLERANCE, *MEASURED]:
        if topic not in recorded:
            continue
        candidates = replayed.get(topic, [])
        joy = topic == TOPICS['command_joy'].name
        if joy:
            # the live graph fills its inputs during the first frames and times out after
            # the last: commands within EDGE_NS of either end are not compared
            candidates = [c for c in candidates if first + EDGE_NS <= c[0] <= last - EDGE_NS]
        worst = _nearest_deviation(candidates, recorded[topic],
                                   by_order=topic in RANGE_TOPICS)
        if topic in ROS_TOLERANCE:
            deviation[topic] = {'max_abs': worst, 'tolerance': ROS_TOLERANCE[topic],
                                'pass': bool(worst <= ROS_TOLERANCE[topic])}
            continue
        deviation[topic] = {'max_abs': worst, 'measured': 'load-dependent, no verdict'}
        if joy:
            # the range bound ages with the live latency (docs/BOUND.md): a replay under load
            # may command more carefully than its recording, never more forward
            forward = _nearest_deviation(candidates, recorded[topic], by_order=False,
                                         forward_only=True, window_ns=COMMAND_WINDOW_NS)
            deviation[topic] = {'max_abs': worst, 'max_forward_excess': forward,
                                'window_s': COMMAND_WINDOW_NS * 1e-9,
                                'tolerance': COMMAND_TOLERANCE,
                                'pass': bool(forward <= COMMAND_TOLERANCE)}
    range_topic = TOPICS['range'].name
    dropped = len(recorded.get(range_topic, [])) - len(replayed.get(range_topic, []))
    summary = {'bag': str(bag), 'mode': 'ros', 'rate': rate, 'frames_dropped': dropped,
               'inputs': {t: sum(1 for i in inputs if i[1] == t) for t in publishers},
               'outputs': counts, 'deviation': deviation,
               'ok': bool(counts) and all(d['pass'] for d in deviation.values() if 'pass' in d)}
    judge(summary, overrides)
    write_json(out_dir / 'summary.json', summary)
    return summary
