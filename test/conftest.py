# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Shared pytest configuration."""

import os

os.environ.setdefault('MPLBACKEND', 'Agg')
# DDS isolation: a private domain id per test run and localhost-only discovery.
os.environ['ROS_DOMAIN_ID'] = str(101 + os.getpid() % 100)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def pytest_addoption(parser) -> None:
    """--adversary-examples N: examples of the stateful adversary test (test_adversary.py)."""
    parser.addoption('--adversary-examples', type=int, default=30,
                     help='examples of the stateful adversary test (default 30)')
