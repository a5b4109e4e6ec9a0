# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Find the node processes a bring-up of this test process started (by their DDS domain)."""

import os
from pathlib import Path


def own_domain() -> int:
    """Return the ROS_DOMAIN_ID that bring-ups of this test run use (conftest exports it)."""
    return int(os.environ['ROS_DOMAIN_ID'])


def domain_processes(domain: int, word: bytes = b'zcbf_assist') -> list[str]:
    """Return 'pid cmdline' of live processes in that DDS domain whose command has word."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            cmdline = (entry / 'cmdline').read_bytes()
        except OSError:
            continue
        if f'ROS_DOMAIN_ID={domain}'.encode() in environ and word in cmdline:
            command = cmdline.replace(b'\0', b' ').decode(errors='replace')
            found.append(f'{entry.name} {command}')
    return found
