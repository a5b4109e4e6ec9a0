# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The zone-stop baseline: Nav2 collision monitor's stop and slowdown polygons.

For comparison only (the 2-D loop's `zone-stop` mode, the 2-D campaign): the rider's command
is stopped when hazard points of the newest scan enter a stop polygon and scaled when they
enter a slowdown polygon, as Nav2's collision monitor does with its sources' latest data and
no memory. The polygons and ratio are its tutorial's (docs.nav2.org, "Using Collision
Monitor"); ours are measured from the look-ahead point (the camera), where its base frame is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Stop zone: x in [0, 0.4] m ahead of the look-ahead point, |y| <= 0.3 m.
ZONE_STOP = (0.0, 0.4, 0.3)
#: Slowdown zone: x in [0, 0.6] m, |y| <= 0.4 m; the command scaled by ZONE_SLOWDOWN_RATIO.
ZONE_SLOW = (0.0, 0.6, 0.4)
ZONE_SLOWDOWN_RATIO = 0.3
#: Both zones trigger on this many points or more (the collision monitor's min_points).
ZONE_MIN_POINTS = 4


def points_in_box(points: ArrayLike, box: tuple[float, float, float]) -> int:
    """Return how many points (N x 2 [m]) lie within box (near, far, half width) [m]."""
    pts = np.asarray(points, float).reshape(-1, 2)
    near, far, half = box
    return int(np.count_nonzero((pts[:, 0] >= near) & (pts[:, 0] <= far)
                                & (np.abs(pts[:, 1]) <= half)))


def zone_stop_command(points_ahead: ArrayLike, v_h: float, omega_h: float
                      ) -> tuple[float, float]:
    """Return the baseline's (v [m/s], omega [rad/s]) for the rider's (v_h, omega_h).

    points_ahead: the newest scan's hazard points in the look-ahead point's frame (x ahead,
    y left) [m].
    """
    if points_in_box(points_ahead, ZONE_STOP) >= ZONE_MIN_POINTS:
        return 0.0, 0.0
    if points_in_box(points_ahead, ZONE_SLOW) >= ZONE_MIN_POINTS:
        return ZONE_SLOWDOWN_RATIO * v_h, ZONE_SLOWDOWN_RATIO * omega_h
    return v_h, omega_h


__all__ = ['ZONE_MIN_POINTS', 'ZONE_SLOW', 'ZONE_SLOWDOWN_RATIO', 'ZONE_STOP',
           'points_in_box', 'zone_stop_command']
