# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Simulation: scenarios, the simulated D435i and chair, the offline graph and closed loop."""
