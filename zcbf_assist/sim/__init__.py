# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Simulations: the dissertation's reproductions and the closed-loop scenarios."""
