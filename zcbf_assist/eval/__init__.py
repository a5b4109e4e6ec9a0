# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Evaluation: the dissertation's reproductions, the campaign, fault injection, benchmarks."""
