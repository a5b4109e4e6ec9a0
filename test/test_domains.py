# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The test run's DDS domain: below the ephemeral ports, free of Fast DDS leftovers, its own."""

import fcntl
import os
from pathlib import Path

from domains import (
    DOMAIN_GAIN,
    HIGHEST,
    PORT_BASE,
    claim_domain,
    domain_of_port,
    domains_with_leftovers,
    lock_path,
    remove_leftovers,
)
from procs import own_domain
import pytest

pytestmark = pytest.mark.unit


def _ephemeral_ports() -> tuple[int, int]:
    low, high = Path('/proc/sys/net/ipv4/ip_local_port_range').read_text().split()
    return int(low), int(high)


def test_this_runs_domain_has_no_port_in_the_ephemeral_range_and_is_locked():
    """Every RTPS port of the run's domain lies below Linux's ephemeral ports, and it is held."""
    domain = own_domain()
    highest_port = PORT_BASE + DOMAIN_GAIN * (domain + 1) - 1
    assert 1 <= domain <= HIGHEST
    assert highest_port < _ephemeral_ports()[0]
    fd = os.open(lock_path(domain), os.O_RDWR)
    try:
        with pytest.raises(BlockingIOError):          # another run could not take it now
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        os.close(fd)


def _port_file(shm: Path, domain: int, participant: int, name: str = 'fastrtps_port{}') -> None:
    # a participant's user unicast port: PB + DG d + d3 (11) + PG (2) p
    (shm / name.format(PORT_BASE + DOMAIN_GAIN * domain + 11 + 2 * participant)).write_bytes(b'')


def test_a_domain_with_fast_dds_leftovers_or_another_runs_lock_is_never_claimed(tmp_path):
    _port_file(tmp_path, 3, 0)
    _port_file(tmp_path, 5, 7, 'sem.fastrtps_port{}_mutex')
    _port_file(tmp_path, 8, 2, 'fastrtps_port{}_el')
    (tmp_path / 'fastrtps_0a1b2c3d4e5f6a7b').write_bytes(b'')    # a data segment: no port
    assert domains_with_leftovers(tmp_path) == {3, 5, 8}
    assert domain_of_port(PORT_BASE + DOMAIN_GAIN * 9 + 249) == 9
    other_run = os.open(lock_path(6, tmp_path), os.O_CREAT | os.O_RDWR)
    fcntl.flock(other_run, fcntl.LOCK_EX)
    held = []
    try:
        claimed = set()
        for seed in range(40):
            domain, fd = claim_domain(tmp_path, lowest=1, highest=9, seed=seed)
            claimed.add(domain)
            os.close(fd)
        assert claimed == {1, 2, 4, 7, 9}              # every free one, no other
        for _ in range(5):                              # five runs at once take five domains
            held.append(claim_domain(tmp_path, lowest=1, highest=9))
        assert sorted(d for d, _ in held) == [1, 2, 4, 7, 9]
        with pytest.raises(RuntimeError, match=r'no free DDS domain in 1-9'):
            claim_domain(tmp_path, lowest=1, highest=9)
    finally:
        os.close(other_run)
        for _, fd in held:
            os.close(fd)


def test_a_run_removes_its_domains_port_files_and_dead_participants_segments_only(tmp_path):
    _port_file(tmp_path, 4, 0)
    _port_file(tmp_path, 4, 0, 'fastrtps_port{}_el')
    _port_file(tmp_path, 4, 1, 'sem.fastrtps_port{}_mutex')
    _port_file(tmp_path, 5, 0)                                  # another run's domain
    for segment in ('fastrtps_00000000000000aa', 'fastrtps_00000000000000bb'):
        (tmp_path / segment).write_bytes(b'')
        (tmp_path / f'{segment}_el').write_bytes(b'')
    (tmp_path / 'fastrtps_00000000000000cc').write_bytes(b'')  # no lock file: owner unknown
    live_owner = os.open(tmp_path / 'fastrtps_00000000000000bb_el', os.O_RDWR)
    fcntl.flock(live_owner, fcntl.LOCK_EX)
    try:
        removed = remove_leftovers(4, tmp_path)
    finally:
        os.close(live_owner)
    assert sorted(removed) == sorted([
        f'fastrtps_port{PORT_BASE + DOMAIN_GAIN * 4 + 11}',
        f'fastrtps_port{PORT_BASE + DOMAIN_GAIN * 4 + 11}_el',
        f'sem.fastrtps_port{PORT_BASE + DOMAIN_GAIN * 4 + 13}_mutex',
        'fastrtps_00000000000000aa', 'fastrtps_00000000000000aa_el'])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([
        f'fastrtps_port{PORT_BASE + DOMAIN_GAIN * 5 + 11}', 'fastrtps_00000000000000bb',
        'fastrtps_00000000000000bb_el', 'fastrtps_00000000000000cc'])
