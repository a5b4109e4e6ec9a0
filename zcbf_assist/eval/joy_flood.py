# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The bench's joystick flood: sensor_msgs/Joy on /joy at RATE Hz, as its own process.

`python -m zcbf_assist.eval.joy_flood RATE OUT [--ros-args ...]` publishes forward 30 % at
RATE Hz (in bursts of 1 ms, as fast as rclpy allows) until SIGINT / SIGTERM, then writes the
count and the rate achieved to OUT (JSON). Its own process, so the flood does not wait on the
bench's player of depth frames.
"""

from __future__ import annotations

import json
from pathlib import Path
import signal
import time

from zcbf_assist.eval.latency_probe import split_arguments


def main(argv: list[str] | None = None) -> int:
    """Flood until SIGINT / SIGTERM, then write OUT; return 0."""
    split = split_arguments(argv, 'joy_flood', 'RATE OUT')
    if split is None:
        return 2
    own, ros_args = split
    rate, out = float(own[0]), Path(own[1])
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import Joy

    from zcbf_assist.interfaces import TOPICS

    rclpy.init(args=['joy_flood', *ros_args],
               signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, lambda *_: stop.append(1))
    node = rclpy.create_node('zcbf_bench_joy_flood')
    joys = node.create_publisher(Joy, TOPICS['joy'].name, 10)
    message = Joy(axes=[0.0, 0.3])
    sent = 0
    start = time.monotonic()
    try:
        while not stop:
            due = int((time.monotonic() - start) * rate)
            while sent < due and not stop:
                joys.publish(message)
                sent += 1
            time.sleep(0.001)
    finally:
        elapsed = time.monotonic() - start
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({'sent': sent, 'rate_hz': sent / max(elapsed, 1e-9)}))
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
