# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Clock facts shared by the nodes' logic: the skew tolerance of stamps and clock-step detection.

Times are seconds (float).
"""

from __future__ import annotations

import math

#: A stamp up to this far ahead of the receiving node's clock counts as now [s]: clock skew
#: between the camera driver and the node, and rounding of header stamps.
CLOCK_SKEW_TOLERANCE_S = 0.05


class ClockJumpDetector:
    """Detect steps of a wall clock against a monotonic one (no rcl callback covers them).

    update(wall, monotonic) [s] returns the step [s] (negative: back) when wall - monotonic
    changed by more than threshold since the last call, else 0.0. NTP/chrony slewing (at most
    0.5 ms/s) stays far below the threshold; a step of the system clock does not.
    """

    def __init__(self, threshold: float = CLOCK_SKEW_TOLERANCE_S) -> None:
        """Start without a reference offset."""
        self.threshold = threshold
        self._offset = math.nan

    def update(self, wall: float, monotonic: float) -> float:
        """Return the clock step since the last call [s], or 0.0."""
        offset = wall - monotonic
        previous, self._offset = self._offset, offset
        if math.isfinite(previous) and abs(offset - previous) > self.threshold:
            return offset - previous
        return 0.0


__all__ = ['CLOCK_SKEW_TOLERANCE_S', 'ClockJumpDetector']
