# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Thin rclpy adapters over the core: message conversion, parameters, diagnostics."""
