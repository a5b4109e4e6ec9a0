# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Shared pytest configuration."""

import os

os.environ.setdefault('MPLBACKEND', 'Agg')
