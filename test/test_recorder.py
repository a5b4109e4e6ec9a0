# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`zcbf-assist record` beside a live graph: SIGINT/SIGTERM leave a complete bag."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Joy, Range


@pytest.mark.parametrize('stop_signal', [signal.SIGINT, signal.SIGTERM])
def test_recorder_stopped_by_a_signal_keeps_every_message(tmp_path: Path,
                                                          stop_signal: int) -> None:
    out = tmp_path / 'bag'
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'zcbf_assist.cli', 'record', '/rec_test/joy', '/rec_test/range',
         '--out', str(out)], env=dict(os.environ), stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, start_new_session=True)
    rclpy.init()
    try:
        node = rclpy.create_node('rec_test_publisher')
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        joy = node.create_publisher(Joy, '/rec_test/joy', 100)
        rng = node.create_publisher(Range, '/rec_test/range', 100)
        deadline = time.monotonic() + 20.0
        while (joy.get_subscription_count() == 0 or rng.get_subscription_count() == 0):
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() < deadline, 'recorder did not subscribe'
        sent = 200
        for k in range(sent):
            joy.publish(Joy(axes=[0.0, k / sent]))
            rng.publish(Range(range=float(k)))
            executor.spin_once(timeout_sec=0.005)
        time.sleep(0.5)
        os.killpg(recorder.pid, stop_signal)
        output, _ = recorder.communicate(timeout=20)
    finally:
        if recorder.poll() is None:
            os.killpg(recorder.pid, signal.SIGKILL)
        rclpy.try_shutdown()
    assert recorder.returncode == 0, output.decode()
    with AnyReader([out]) as reader:
        counts: dict[str, int] = {}
        ranges = []
        for connection, _t, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            if connection.topic == '/rec_test/range':
                ranges.append(msg.range)
    assert counts == {'/rec_test/joy': sent, '/rec_test/range': sent}
    assert ranges == [float(k) for k in range(sent)]


def test_recorder_says_so_when_a_topic_had_no_publisher(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, '-m', 'zcbf_assist.cli', 'record', '/rec_test/nobody', '--duration',
         '1.0', '--out', str(tmp_path / 'bag')], env=dict(os.environ), capture_output=True,
        text=True, timeout=60)
    assert result.returncode == 0
    assert 'no publisher was seen' in result.stdout
    assert '/rec_test/nobody' in result.stderr
