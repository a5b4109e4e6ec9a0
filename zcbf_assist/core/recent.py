# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Running figures over time: the largest value of a window, and a message rate."""

from __future__ import annotations

from collections import deque
import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class RecentMax:
    """The largest value added over the last `window` seconds (monotonic deque).

    add() and value() are O(1) amortised; times must not go back (clear() after a clock
    jump). Empty: NaN.
    """

    def __init__(self, window: float) -> None:
        self.window = float(window)
        self._items: deque[tuple[float, float]] = deque()

    def clear(self) -> None:
        """Forget every value."""
        self._items.clear()

    def add(self, t: float, value: float) -> None:
        """Add value at time t [s]."""
        while self._items and self._items[-1][1] <= value:
            self._items.pop()
        self._items.append((t, value))
        self._expire(t)

    def value(self, now: float) -> float:
        """Return the largest value added in [now - window, now] (the newest one always)."""
        self._expire(now)
        return self._items[0][1] if self._items else math.nan

    def _expire(self, now: float) -> None:
        while len(self._items) > 1 and self._items[0][0] < now - self.window:
            self._items.popleft()


def recent_max(t: FloatArray, values: FloatArray, window: float) -> FloatArray:
    """Return RecentMax(window).value at each t of values added at t (t increasing)."""
    keeper = RecentMax(window)
    out = np.empty(len(t))
    for k, (time, value) in enumerate(zip(np.asarray(t, float).tolist(),
                                          np.asarray(values, float).tolist())):
        keeper.add(time, value)
        out[k] = keeper.value(time)
    return out


class MessageRate:
    """Messages per second over the last whole second [Hz]."""

    def __init__(self) -> None:
        """Start with no message."""
        self._window_start = -math.inf
        self._count = 0
        self.hz = 0.0

    def add(self, now: float) -> None:
        """Count a message received at now [s]."""
        if now - self._window_start >= 1.0:
            elapsed = now - self._window_start
            self.hz = self._count / elapsed if math.isfinite(elapsed) and elapsed < 2.0 \
                else 0.0
            self._window_start, self._count = now, 0
        self._count += 1


__all__ = ['MessageRate', 'RecentMax', 'recent_max']
