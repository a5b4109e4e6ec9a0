# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A DDS domain of its own for a test run: no other run in it, no Fast DDS leftovers, no clash.

Three ways a test run's graph went deaf on this shared machine, each avoided here:

- **Ephemeral ports.** Fast DDS's UDP ports of domain d are 7400 + 250 d + [0, 250)
  (RTPS port mapping: PB 7400, DG 250). Above domain 101 they fall into Linux's ephemeral range
  (32768-60999 by default), where any socket of any process may hold the port a participant
  needs. ROS 2's documentation keeps domains to 0-101 on Linux for this reason; the old choice
  (101 + pid % 100) was above it in 99 of 100 runs.
- **Shared-memory leftovers.** Fast DDS's shared-memory transport names its ports after the same
  numbers (/dev/shm/fastrtps_port<N>, sem.fastrtps_port<N>_mutex, fastrtps_port<N>_el). A killed
  participant leaves them behind, and a participant that later opens the same port can fail
  ("RTPS_TRANSPORT_SHM Failed init_port fastrtps_port<N>: open_and_lock_file failed") and stay
  deaf: a CI run's restarted observer did, and 29 fault tests failed after it. A domain with
  any such file is not used.
- **Two runs in one domain.** Each run holds an exclusive lock on
  /dev/shm/zcbf_assist_domain_<d>.lock for its whole life (released by the kernel when the run's
  process ends, however it ends); a run takes only a domain whose lock it gets.

At its end a run removes what its participants left (remove_leftovers): its domain's port files
and the 32 MB data segments of dead participants, which otherwise fill /dev/shm (RAM) run by run
(1.4 GB of them on this machine when this was written).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
import random
import re
import sys
import time

#: RTPS port mapping (DDSI-RTPS 9.6.1.1): port base and domain gain
PORT_BASE = 7400
DOMAIN_GAIN = 250
#: domains safe from Linux's ephemeral ports (ROS 2 docs, "The ROS_DOMAIN_ID"); 0 is the default
#: every other ROS process on the machine uses, so a test run never takes it
LOWEST, HIGHEST = 1, 101
SHM = Path('/dev/shm')
_PORT_FILE = re.compile(r'fastrtps_port(\d+)')
#: a participant's data segment: fastrtps_ and 16 hex digits
_SEGMENT = re.compile(r'fastrtps_[0-9a-f]{16}')


def domain_of_port(port: int) -> int:
    """Return the DDS domain whose RTPS port range holds port (-1 below the first domain)."""
    return (port - PORT_BASE) // DOMAIN_GAIN if port >= PORT_BASE else -1


def domains_with_leftovers(shm: Path = SHM) -> set[int]:
    """Return the domains that have any Fast DDS shared-memory port file in shm."""
    found = set()
    for entry in shm.iterdir() if shm.is_dir() else ():
        match = _PORT_FILE.search(entry.name)
        if match:
            found.add(domain_of_port(int(match.group(1))))
    return found


def lock_path(domain: int, shm: Path = SHM) -> Path:
    """Return the lock file a test run holds while it uses domain."""
    return shm / f'zcbf_assist_domain_{domain}.lock'


def claim_domain(shm: Path = SHM, lowest: int = LOWEST, highest: int = HIGHEST,
                 seed: int | None = None) -> tuple[int, int]:
    """Return (domain, fd): a domain in [lowest, highest] free of leftovers, locked through fd.

    Keep fd open as long as the run uses the domain. Candidates are tried in a random order (so
    two runs starting together rarely try the same one first); the lock decides between them.
    Raises RuntimeError naming the range when every candidate is taken.
    """
    taken = domains_with_leftovers(shm)
    candidates = [d for d in range(lowest, highest + 1) if d not in taken]
    random.Random(seed if seed is not None else os.getpid() ^ time.time_ns()).shuffle(candidates)
    for domain in candidates:
        fd = os.open(lock_path(domain, shm), os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        if domain in domains_with_leftovers(shm):      # a participant started in between
            os.close(fd)
            continue
        return domain, fd
    raise RuntimeError(f'no free DDS domain in {lowest}-{highest}: each has Fast DDS '
                       f'shared-memory files in {shm} or is locked by another test run')


def remove_leftovers(domain: int, shm: Path = SHM) -> list[str]:
    """Remove what this run's Fast DDS participants left in shm; return the names removed.

    Call it when the run has ended every process it started, holding the domain's lock:

    - every port file of domain (fastrtps_port<N>, its _el lock, sem.fastrtps_port<N>_mutex):
      the domain was free of them when the run claimed it, so each is the run's own;
    - every participant data segment (fastrtps_<id>, 32 MB each with
      config/fastdds_large_data.xml) whose owner is dead: its fastrtps_<id>_el lock file can be
      locked (a live owner holds it). A killed participant leaves its segment in RAM otherwise.
    """
    removed = []
    for entry in sorted(shm.iterdir()) if shm.is_dir() else ():
        match = _PORT_FILE.search(entry.name)
        if match and domain_of_port(int(match.group(1))) == domain:
            entry.unlink(missing_ok=True)
            removed.append(entry.name)
        elif (_SEGMENT.fullmatch(entry.name) and not match
              and _owner_dead(shm / f'{entry.name}_el')):
            entry.unlink(missing_ok=True)
            (shm / f'{entry.name}_el').unlink(missing_ok=True)
            removed += [entry.name, f'{entry.name}_el']
    return removed


def _owner_dead(lock: Path) -> bool:
    """Return whether lock (a Fast DDS _el file) exists and no live process holds it."""
    try:
        fd = os.open(lock, os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    finally:
        os.close(fd)
    return True


if __name__ == '__main__':
    if sys.argv[1:2] == ['--remove-leftovers']:
        # for shell scripts, at their end: python domains.py --remove-leftovers DOMAIN
        remove_leftovers(int(sys.argv[2]))
    else:
        # for shell scripts: free candidates, in the order to try them (the script locks one)
        left = domains_with_leftovers()
        order = [d for d in range(LOWEST, HIGHEST + 1) if d not in left]
        random.Random(os.getpid() ^ time.time_ns()).shuffle(order)
        sys.stdout.write(' '.join(map(str, order)) + '\n')
