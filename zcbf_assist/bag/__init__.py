# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Bags: the graph's rosbag2 MCAP format, record, replay (offline, over DDS), recover, from-png."""
