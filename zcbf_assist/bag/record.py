# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`zcbf-assist record`: a recorder beside a live stack, writing a rosbag2 MCAP bag.

Topics are subscribed as they appear in the graph (serialized, raw=True), with the publisher's
reliability; messages are written with their receive time. SIGINT or SIGTERM close the bag
cleanly, so nothing received is lost.
"""

from __future__ import annotations

import importlib
from pathlib import Path
import signal
import time
from typing import Any

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from zcbf_assist.bag.format import BagError, BagWriter


def message_class(type_name: str) -> Any:
    """Return the rclpy message class of 'pkg/msg/Name'."""
    package, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


class Recorder:
    """Record topics of the live graph into a new bag until stop() or a signal."""

    def __init__(self, topics: list[str], out: Path,
                 parameter_overrides: list[Any] | None = None) -> None:
        """Create the node (its own context) and open the bag."""
        self.topics = topics
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=rclpy.SignalHandlerOptions.NO)
        self.node = rclpy.create_node('zcbf_recorder', context=self.context,
                                      parameter_overrides=parameter_overrides or [])
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.writer = BagWriter(out).__enter__()
        self.subscriptions: dict[str, Any] = {}
        self.stopping = False
        self._last_discovery = 0.0

    def spin(self, timeout: float) -> None:
        """Discover new topics (every 0.5 s) and process callbacks for up to timeout [s]."""
        if time.monotonic() - self._last_discovery > 0.5:
            self._discover()
            self._last_discovery = time.monotonic()
        self.executor.spin_once(timeout_sec=timeout)

    def close(self) -> dict[str, int]:
        """Drain what already arrived, close the bag and the node; return counts per topic."""
        for _ in range(1000):
            before = sum(self.writer.counts.values())
            self.executor.spin_once(timeout_sec=0.01)
            if sum(self.writer.counts.values()) == before:
                break
        counts = dict(self.writer.counts)
        self.writer.__exit__(None, None, None)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        return counts

    def _discover(self) -> None:
        types = dict(self.node.get_topic_names_and_types())
        for topic in self.topics:
            if topic in self.subscriptions or topic not in types:
                continue
            type_name = types[topic][0]
            publishers = self.node.get_publishers_info_by_topic(topic)
            best_effort = any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                              for p in publishers)
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT if
                             best_effort else ReliabilityPolicy.RELIABLE)

            def write(data: bytes, topic: str = topic, type_name: str = type_name,
                      best_effort: bool = best_effort) -> None:
                self.writer.write_raw(topic, type_name, self.node.get_clock().now().nanoseconds,
                                      bytes(data), sensor_qos=best_effort)

            self.subscriptions[topic] = self.node.create_subscription(
                message_class(type_name), topic, write, qos, raw=True)

    def run(self, duration: float | None = None) -> dict[str, int]:
        """Record until a signal (or duration [s]); close the bag; return counts per topic."""
        previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

        def stop(_signum: int, _frame: Any) -> None:
            self.stopping = True

        for sig in previous:
            signal.signal(sig, stop)
        end = None if duration is None else time.monotonic() + duration
        try:
            while not self.stopping and (end is None or time.monotonic() < end):
                self.spin(0.05)
        finally:
            counts = self.close()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        return counts


def record(topics: list[str], out: Path, duration: float | None = None) -> dict[str, int]:
    """Record topics into out until SIGINT/SIGTERM or duration; return counts per topic."""
    if not topics:
        raise BagError('record: name at least one topic')
    return Recorder(topics, out).run(duration)
