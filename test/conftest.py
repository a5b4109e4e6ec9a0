# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Shared pytest configuration."""

import os
import signal

from domains import claim_domain, remove_leftovers

os.environ.setdefault('MPLBACKEND', 'Agg')
# A shell starts a background job (`make test &`, a CI step, nohup) with SIGINT ignored, and
# every process started from it inherits that: the sims and nodes these tests stop with SIGINT
# (as a rider's Ctrl-C would) then run on to the end (stress run 1 of 10 at 66be8e0: three
# "SIGINT keeps everything recorded" runs recorded the whole scenario). The tests restore
# Python's own handler, so what they start gets the default, as from a terminal.
signal.signal(signal.SIGINT, signal.default_int_handler)
# DDS isolation: a domain of this run's own (free of Fast DDS leftovers, below the ephemeral
# ports, locked against other runs for the run's life: test/domains.py) and localhost discovery.
ROS_DOMAIN_ID, _DOMAIN_LOCK_FD = claim_domain()
os.environ['ROS_DOMAIN_ID'] = str(ROS_DOMAIN_ID)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'



def pytest_sessionfinish(session, exitstatus) -> None:
    """Remove the Fast DDS files this run's participants left (test/domains.py)."""
    remove_leftovers(ROS_DOMAIN_ID)


def pytest_addoption(parser) -> None:
    """--adversary-examples N: examples of the stateful adversary test (test_adversary.py)."""
    parser.addoption('--adversary-examples', type=int, default=30,
                     help='examples of the stateful adversary test (default 30)')


#: Test tiers by file (one place): `make test-fast` runs the unit tier, `make test` all of them.
TIERS = {
    'ros': {'test_nodes', 'test_ros_mode', 'test_faults', 'test_replay_ros', 'test_nothing_lost',
            'test_recorder', 'test_bench', 'test_lifecycle'},
    'slow': {'test_campaign', 'test_reproduce', 'test_faults', 'test_bench', 'test_ros_mode'},
    'linter': {'test_lint'},
}
MARKERS = {
    'unit': 'pure logic and files, no DDS (make test-fast)',
    'ros': 'real rclpy over DDS: nodes, bring-ups, recorder (a private ROS_DOMAIN_ID)',
    'slow': 'more than about 30 s',
    'linter': 'ruff, mypy and the licence headers',
}


def pytest_configure(config) -> None:
    """Register the tiers' markers."""
    for name, text in MARKERS.items():
        config.addinivalue_line('markers', f'{name}: {text}')


def pytest_collection_modifyitems(items) -> None:
    """Mark every test with its tiers; a test in no other tier is 'unit'."""
    import pytest

    for item in items:
        module = item.module.__name__.rsplit('.', 1)[-1]
        tiers = [tier for tier, files in TIERS.items() if module in files]
        for tier in tiers or ['unit']:
            item.add_marker(getattr(pytest.mark, tier))
