# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Bring-up: node processes, their environment and the monitor of a running graph."""
