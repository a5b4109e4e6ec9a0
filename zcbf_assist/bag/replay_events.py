# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A bag's inputs in the order the offline replay delivers them, and the two ways to deliver.

BagEvents reads a bag once, a message at a time (a 20 s bag at 848x480 and 90 Hz is 1.5 GB),
and yields each input (depth, camera_info, joy, odom) and each assist step ('tick') in log
time; what shares a log time comes in ORDER, then in the bag's order, as a sort of the whole
bag would. apply() delivers one to GraphLogic. deliver_pipelined() does the same with
depth_node's part (GraphLogic.depth_stage, with the bag's reading and decompression, the image
decode, the range and the hazard scan) in a child process that runs ahead: that part takes
nothing from the other nodes (as the live depth_node), so every node sees the same inputs in
the same order and the outputs are bit-identical to apply()'s, on two cores at once.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
import multiprocessing
from multiprocessing.connection import Connection
import pickle
import signal
from typing import Any

import numpy as np

from zcbf_assist.bag.format import BagError, stamp_ns
from zcbf_assist.core.unicycle import heading_of
from zcbf_assist.interfaces import TOPICS
from zcbf_assist.sim.graph import GraphLogic, from_ns

#: What shares a log time is delivered in this order (the live graph's callbacks would race).
ORDER = {'depth': 0, 'camera_info': 0, 'joy': 1, 'odom': 2, 'tick': 3}
#: Events the depth process sends at a time (one pipe message per event would cost about
#: 0.1 s per 5 s bag)
BATCH = 64
#: Recorded outputs deserialized per check that the depth process has sent nothing new
OUTPUTS_PER_POLL = 16


class BagEvents:
    """The inputs of an open bag (rosbags AnyReader) in delivery order: (role, t_ns, msg).

    remaps: recorded topic -> the graph's topic; recorded_ticks: the assist steps at the bag's
    recorded commands' log times, else every period_ns from the first input to the last.
    on_output(role, topic, t_ns, msg) gets every recorded output message. After the
    iteration: inputs (messages per recorded input topic) and span (first and last input log
    time [ns]).
    """

    def __init__(self, reader: Any, remaps: dict[str, str], recorded_ticks: bool,
                 period_ns: int, on_output: Callable[[str, str, int, Any], None]) -> None:
        self.reader = reader
        self.remaps = remaps
        self.recorded_ticks = recorded_ticks
        self.period_ns = period_ns
        self.on_output = on_output
        #: yield each recorded output as ('output', t_ns, (role, topic, cdr, msgtype)) instead
        #: of deserializing it for on_output (deliver_pipelined does that where it idles)
        self.defer_outputs = False
        self.inputs: dict[str, int] = {}
        self.span: list[int | None] = [None, None]
        self._by_topic = {spec.name: role for role, spec in TOPICS.items()}

    def __iter__(self) -> Iterator[tuple[str, int, Any]]:
        """Yield (role, t_ns, msg) in delivery order (msg None for a tick)."""
        reader = self.reader
        group: list[tuple[int, int, str, Any]] = []
        group_t = -1
        seq = 0
        next_tick: int | None = None
        for connection, t_ns, raw in reader.messages():
            topic = self.remaps.get(connection.topic, connection.topic)
            role = self._by_topic.get(topic)
            if role is None or role == 'truth':
                continue
            if t_ns != group_t:
                group.sort(key=lambda e: (e[0], e[1]))
                for _order, _seq, kind, msg in group:
                    yield kind, group_t, msg
                group.clear()
                group_t = t_ns
            if TOPICS[role].output:
                if self.defer_outputs:
                    yield 'output', t_ns, (role, topic, bytes(raw), connection.msgtype)
                else:
                    self.on_output(role, topic, t_ns,
                                   reader.deserialize(raw, connection.msgtype))
                if role == 'command_joy':
                    group.append((ORDER['tick'], seq, 'tick', None))
                    seq += 1
                continue
            msg = reader.deserialize(raw, connection.msgtype)
            self.inputs[connection.topic] = self.inputs.get(connection.topic, 0) + 1
            if self.span[0] is None:
                self.span[0] = t_ns
            self.span[1] = t_ns
            if not self.recorded_ticks:
                if next_tick is None:
                    next_tick = t_ns
                while next_tick < t_ns:        # steps between the last log time and this one
                    yield 'tick', next_tick, None
                    next_tick += self.period_ns
                if next_tick == t_ns:
                    group.append((ORDER['tick'], seq, 'tick', None))
                    seq += 1
                    next_tick += self.period_ns
            group.append((ORDER[role], seq, role, msg))
            seq += 1
        group.sort(key=lambda e: (e[0], e[1]))
        for _order, _seq, kind, msg in group:
            yield kind, group_t, msg


def apply(graph: GraphLogic, role: str, t_ns: int, msg: Any) -> None:
    """Deliver one input of a bag (or an assist step) to the graph at t_ns."""
    now = from_ns(t_ns)
    if role == 'depth':
        graph.depth_image(*_image_fields(msg))
    elif role == 'camera_info':
        graph.camera_info(*_camera_info_fields(msg))
    elif role == 'joy':
        graph.joy(now, [float(a) for a in msg.axes], [int(b) for b in msg.buttons])
    elif role == 'odom':
        graph.odom(*_odom_fields(msg))
    else:
        graph.watchdog(now)


def deliver_pipelined(events: BagEvents, graph: GraphLogic) -> None:
    """Deliver events as apply() does, with depth_node's part in a child process.

    The child (forked, so it starts at once with the open bag and the fresh depth stage)
    iterates events, runs GraphLogic.depth_stage on depth, camera_info and odometry and sends
    its outputs and the other inputs in batches; this process delivers them to the other
    nodes in the same order. The recorded outputs come as CDR and are deserialized for
    events.on_output here, while the child has nothing ready (the child was the longer side);
    events.inputs and events.span are the child's when this returns. An error in the child is
    raised here as a BagError naming it; the child ends with this call, also on an error or
    Ctrl-C.
    """
    context = multiprocessing.get_context('fork')
    receive, send = context.Pipe(duplex=False)
    events.defer_outputs = True
    outputs: deque[tuple[str, str, int, bytes, str]] = deque()

    def take_outputs(count: int) -> None:
        for _ in range(min(count, len(outputs))):
            role, topic, t_ns, data, msgtype = outputs.popleft()
            events.on_output(role, topic, t_ns, events.reader.deserialize(data, msgtype))

    child = context.Process(target=_depth_side, args=(events, graph, send),
                            name='replay-depth', daemon=True)
    child.start()
    send.close()
    try:
        while True:
            if outputs and not receive.poll():
                take_outputs(OUTPUTS_PER_POLL)
                continue
            try:
                item = receive.recv()
            except EOFError:
                raise BagError("the replay's depth process ended without its results "
                               f'(exit code {child.exitcode})') from None
            if isinstance(item, _Done):
                events.inputs.update(item.inputs)
                events.span[:] = item.span
                take_outputs(len(outputs))
                break
            if isinstance(item, BaseException):
                raise BagError(f"the replay's depth process failed: {item!r}") from item
            for kind, value in item:
                if kind == 'depth':
                    graph.deliver_depth(value)
                elif kind == 'odom':
                    graph.odom_others(*value)
                elif kind == 'joy':
                    graph.joy(*value)
                elif kind == 'output':
                    outputs.append(value)
                else:
                    graph.watchdog(value)
    finally:
        receive.close()
        child.join(timeout=5.0)
        if child.is_alive():
            child.kill()
            child.join()


@dataclass(frozen=True)
class _Done:
    """The depth process's last message: what it read besides the inputs it sent."""

    inputs: dict[str, int]
    span: list[int | None]


def _depth_side(events: BagEvents, graph: GraphLogic, send: Connection) -> None:
    """Run in the child: iterate events, run the depth stage, send the rest (batched)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # the parent ends it (its finally)
    stage = graph.depth_stage
    batch: list[tuple[str, Any]] = []
    try:
        for role, t_ns, msg in events:
            if role == 'depth':
                batch.append(('depth', stage.image(*_image_fields(msg))))
            elif role == 'camera_info':
                stage.camera_info(*_camera_info_fields(msg))
            elif role == 'odom':
                fields = _odom_fields(msg)
                stage.odom(*fields)
                batch.append(('odom', fields))
            elif role == 'joy':
                batch.append(('joy', (from_ns(t_ns), [float(a) for a in msg.axes],
                                      [int(b) for b in msg.buttons])))
            elif role == 'output':
                output_role, topic, data, msgtype = msg
                batch.append(('output', (output_role, topic, t_ns, data, msgtype)))
            else:
                batch.append(('tick', from_ns(t_ns)))
            if len(batch) >= BATCH:
                send.send(batch)
                batch = []
        if batch:
            send.send(batch)
        send.send(_Done(events.inputs, events.span))
    except BrokenPipeError:
        pass                                   # the parent stopped listening: it failed
    except BaseException as error:  # noqa: BLE001 - handed to the parent, which raises it
        try:
            try:
                send.send(error)
            except (pickle.PicklingError, TypeError, AttributeError):
                send.send(RuntimeError(f'replay depth process: {error!r}'))
        except (BrokenPipeError, OSError):
            pass
    finally:
        send.close()


def _image_fields(msg: Any) -> tuple[float, str, int, int, int, int, memoryview]:
    """Return GraphLogic.depth_image's arguments of a sensor_msgs/Image."""
    return (from_ns(stamp_ns(msg.header)), msg.encoding, int(msg.width), int(msg.height),
            int(msg.step), int(msg.is_bigendian),
            np.ascontiguousarray(msg.data, dtype=np.uint8).data)


def _camera_info_fields(msg: Any) -> tuple[list[float], int, int]:
    return [float(v) for v in msg.k], int(msg.width), int(msg.height)


def _odom_fields(msg: Any) -> tuple[float, float, float, float, float, float]:
    """Return GraphLogic.odom's arguments of a nav_msgs/Odometry."""
    pose = msg.pose.pose
    return (from_ns(stamp_ns(msg.header)), float(pose.position.x),
            float(msg.twist.twist.linear.x), float(pose.position.y),
            heading_of(pose.orientation), float(msg.twist.twist.angular.z))


__all__ = ['BATCH', 'BagEvents', 'ORDER', 'apply', 'deliver_pipelined']
