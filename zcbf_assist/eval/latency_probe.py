# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The bench's chair-side probe: when ranges and WHILL commands reach a reader on the chair.

Run as its own process (`python -m zcbf_assist.eval.latency_probe OUT PRIORITY --ros-args
...`), where the WHILL driver's reader would be, its threads at the assist's thread_priority so
that it and assist_node receive each range alike. It records the middleware's
received_timestamp and source_timestamp [ns, system clock] of every obstacle_range and
command Joy, and the range_stamp and source_timestamp of every assist/state (published right
after the Joy of the same step, it names the range the command answers), and writes them to
OUT (JSON) when it is stopped (SIGINT / SIGTERM).
"""

from __future__ import annotations

import json
from pathlib import Path
import signal
import sys
from typing import Any


def split_arguments(argv: list[str] | None, module: str, names: str
                    ) -> tuple[list[str], list[str]] | None:
    """Return (own arguments, ROS arguments) of a bench helper process, or None (usage said).

    names: the own arguments' names, e.g. 'OUT PRIORITY': that many are expected.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    own = args[:args.index('--ros-args')] if '--ros-args' in args else args
    if len(own) != len(names.split()):
        print(f'usage: python -m zcbf_assist.eval.{module} {names} [--ros-args ...]',
              file=sys.stderr)
        return None
    return own, args[len(own):]


def main(argv: list[str] | None = None) -> int:
    """Record until SIGINT / SIGTERM, then write OUT; return 0."""
    split = split_arguments(argv, 'latency_probe', 'OUT PRIORITY')
    if split is None:
        return 2
    own, ros_args = split
    out, priority = Path(own[0]), int(own[1])
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from sensor_msgs.msg import Joy, Range
    from std_msgs.msg import Float64MultiArray

    from zcbf_assist.interfaces import STATE_INDEX, TOPICS
    from zcbf_assist.nodes.common import set_thread_priority

    rclpy.init(args=['latency_probe', *ros_args])
    node = rclpy.create_node('zcbf_bench_chair_probe')
    scheduling = set_thread_priority(priority)
    ranges: list[list[int]] = []       # frame stamp, received, source [ns]
    commands: list[list[int]] = []     # received, source [ns]
    states: list[list[float]] = []     # range_stamp [s], source [ns]

    def on_range(msg: Any, info: dict[str, Any]) -> None:
        ranges.append([msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                       info['received_timestamp'], info['source_timestamp']])

    def on_command(_msg: Any, info: dict[str, Any]) -> None:
        commands.append([info['received_timestamp'], info['source_timestamp']])
    def on_state(msg: Any, info: dict[str, Any]) -> None:
        if len(msg.data) > STATE_INDEX['range_stamp']:
            states.append([float(msg.data[STATE_INDEX['range_stamp']]),
                           info['source_timestamp']])
    node.create_subscription(Float64MultiArray, TOPICS['state'].name,
                             on_state, 1000)  # type: ignore[arg-type]
    node.create_subscription(Range, TOPICS['range'].name, on_range, 1000)  # type: ignore[arg-type]
    node.create_subscription(Joy, TOPICS['command_joy'].name, on_command,  # type: ignore[arg-type]
                             1000)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({'scheduling': scheduling, 'ranges': ranges,
                                   'commands': commands, 'states': states}))
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
