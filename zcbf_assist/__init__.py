# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""zcbf_assist: a ZCBF safety assist between a joystick and a WHILL Model CR wheelchair."""

__version__ = '0.1.0'
