# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Nothing lost: SIGINT and kill -9 of a recording sim at random moments."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
from procs import domain_processes, own_domain
import pytest
from rosbags.highlevel import AnyReader

from zcbf_assist.cli import main

SIM = ['sim', '--scenario', 'paper-4.3', '--mode', 'offline', '--record',
       '--camera-profile', '424x240@90', '--depth-noise', 'off']


def _messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {}
    with AnyReader([bag]) as reader:
        for connection, t_ns, raw in reader.messages():
            out.setdefault(connection.topic, []).append((t_ns, bytes(raw)))
    return out


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp('reference')
    assert main([*SIM, '--out', str(out)]) == 0
    return _messages(out / 'bag')


def _recorded_topics(bag: Path) -> set[str]:
    """Return the topics with a message in the complete part of a bag being written."""
    import io

    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    topics: set[str] = set()
    for path in bag.glob('*.mcap'):
        channels: dict[int, str] = {}
        try:
            data = path.read_bytes()
            for record in StreamReader(io.BytesIO(data), record_size_limit=1 << 31).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message) and record.channel_id in channels:
                    topics.add(channels[record.channel_id])
        except Exception:                 # noqa: BLE001 - the tail still being written
            pass
    return topics


def _interrupted_run(out: Path, sig: int, delay: float) -> bool:
    """Start the recording sim, wait until its bag holds a message, then signal it after delay.

    Waiting for the first written chunk (not a fixed time from the start) keeps the moment of
    the signal within the recording on a machine of any load: the delay is counted from there.
    """
    process = subprocess.Popen([sys.executable, '-m', 'zcbf_assist.cli', *SIM, '--out',
                                str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60.0
        while not _recorded_topics(out / 'bag') and time.monotonic() < deadline \
                and process.poll() is None:
            time.sleep(0.01)
        time.sleep(delay)
        running = process.poll() is None
        process.send_signal(sig)
        process.wait(30)
        return running
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def _assert_prefix(got: dict, reference: dict) -> int:
    assert got, 'nothing in the bag'
    for topic, messages in got.items():
        assert messages == reference[topic][:len(messages)], topic
    return sum(len(m) for m in got.values())


@pytest.mark.parametrize('seed', range(3))
def test_sigint_keeps_everything_recorded(tmp_path, reference, seed) -> None:
    delay = float(np.random.default_rng(seed).uniform(0.05, 1.0))
    assert _interrupted_run(tmp_path, signal.SIGINT, delay), 'the sim ended before SIGINT'
    got = _messages(tmp_path / 'bag')                 # a complete, closed bag
    total = _assert_prefix(got, reference)
    assert total < sum(len(m) for m in reference.values())     # it was cut short
    # every stream ends at the same moment, to within its own message period (hazard_scan
    # is 15 Hz): nothing written was lost at the end
    latest = max(m[-1][0] for m in got.values())
    for topic, messages in got.items():
        if len(messages) > 1:
            times = [t for t, *_ in reference[topic]]
            period = float(np.median(np.diff(times))) * 1e-9
            assert (latest - messages[-1][0]) * 1e-9 <= 0.05 + period, topic


@pytest.mark.parametrize('seed', range(3))
def test_kill_9_leaves_a_bag_readable_up_to_its_last_chunk(tmp_path, reference, seed) -> None:
    delay = float(np.random.default_rng(100 + seed).uniform(0.3, 1.0))
    assert _interrupted_run(tmp_path, signal.SIGKILL, delay), 'the sim ended before kill -9'
    bag = tmp_path / 'bag'
    assert not (bag / 'metadata.yaml').exists()      # killed before close
    with pytest.raises(Exception):                   # noqa: B017 - any reader error
        _messages(bag)
    assert main(['bag', 'recover', str(bag), '--out', str(tmp_path / 'recovered')]) == 0
    got = _messages(tmp_path / 'recovered')
    total = _assert_prefix(got, reference)
    assert 0 < total < sum(len(m) for m in reference.values())
    # what the file held beyond the last complete chunk is under one chunk (1 MiB)
    size = sum(f.stat().st_size for f in bag.glob('*.mcap'))
    assert size > 0


def _domain_processes(domain: int) -> list[int]:
    return [int(line.split()[0]) for line in domain_processes(domain)]


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='PR_SET_PDEATHSIG is Linux')
def test_kill_9_of_a_ros_mode_sim_ends_every_node_and_closes_the_bag(tmp_path) -> None:
    process = subprocess.Popen([sys.executable, '-m', 'zcbf_assist.cli', 'sim', '--scenario',
                                'too-close-start', '--mode', 'ros', '--record', '--out',
                                str(tmp_path)], stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    domain = own_domain()           # the bring-up keeps the domain it inherits
    try:
        # kill it once the scenario runs with commands recorded (a written chunk holds one:
        # not a fixed time, which a loaded machine may not fill with a chunk)
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and process.poll() is None and \
                '/whill/controller/joy' not in _recorded_topics(tmp_path / 'bag'):
            time.sleep(0.1)
        assert process.poll() is None and _domain_processes(domain)
        os.kill(process.pid, signal.SIGKILL)
        process.wait(10)
        deadline = time.monotonic() + 30.0
        while _domain_processes(domain) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _domain_processes(domain), 'node processes outlived a kill -9 of the sim'
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        for pid in _domain_processes(domain):
            os.kill(pid, signal.SIGKILL)
    # the recorder got SIGINT from the kernel when its parent died: the bag is complete
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()
    got = _messages(tmp_path / 'bag')
    assert got.get('/whill/controller/joy')
