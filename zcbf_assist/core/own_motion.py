# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""How far the chair's own motion closed on the nearest hazard: the observer's chair coordinate.

The observer (4.69) estimates the hazard's velocity from x_o = r + x, with r the corridor
range and x the chair's coordinate along the range's axis (ObserverLogic). For a still world
x_o must stay still, so x must grow by exactly what the chair's own motion took off r. Two
things broke that when x was the odometry pose's x:

* the chair drives along its heading, not along the odometry frame's x axis: a chair turned
  90 deg from where odometry started drove toward a still wall with x unchanged, and the
  observer read the wall closing at the chair's speed (TravelAlongHeading fixes it);
* a turn changes the range of a still world: turning away from a wall the corridor's corner
  swings toward it first (range 0.448 -> 0.417 m in the 2-D world), then the wall leaves the
  corridor; the observer read an obstacle walking up, the ISSf weight went to the moving
  obstacle's and the assist reversed 208 mm at up to 0.24 m/s (issue 27).

A first-order term for the turn (the nearest points' forward rate omega y) is not enough:
the corridor is a window that moves with the chair, and as the turn slides the nearest points
out of it the range grows faster than any of them moves (measured: a spurious receding
estimate of 0.15 m/s). So depth_node predicts the range a still world would show
(StillWorldClosing): the previous frame's hazard points (solid points in the corridor's
height band across the whole view, and the drop-off edge), fixed in the odometry frame as the
close hold's are (core/close_hold.py), are moved into the new frame's camera by the chair's
motion between the two captures, and

    x_k = x_{k-1} + s(P_{k-1} at pose_{k-1}) - s(P_{k-1} at pose_k)

with s the STILL_K-th nearest forward distance of the points inside the corridor and the
camera's horizontal view (robust to a few speckles; what the turn took out of the view is
not in the measured range either; the same statistic both times, so a chair at rest gives
exactly 0). Where the
corridor holds no hazard point before or after, the camera's travel along its heading stands
in. This is the visibility reasoning of the close hold applied to the estimate: a still world
reads still whatever the chair's motion. The observer uses depth_node's coordinate for the
interval between two ranges that both carry one (obstacle_range/own_closing) and its own
odometry's travel otherwise (ObserverLogic). Units: m, rad.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Pose = tuple[float, float, float]

#: Hazard points of a frame kept for the next frame's prediction (evenly subsampled).
STILL_POINTS_MAX = 4096
#: The statistic s: the STILL_K-th nearest forward distance of the points in the corridor.
STILL_K = 8


def travel_along(start: Pose, end: Pose) -> float:
    """Return the travel [m] from pose start to end along the mean heading (x, y [m], rad)."""
    turn = math.remainder(end[2] - start[2], math.tau)
    mid = start[2] + 0.5 * turn
    return (end[0] - start[0]) * math.cos(mid) + (end[1] - start[1]) * math.sin(mid)


class TravelAlongHeading:
    """The chair's travel along its heading [m], from odometry poses (x, y, heading).

    Starts at the first pose's position projected on its heading (x for a chair heading along
    the odometry's x axis, so the 1-D rule is unchanged there).
    """

    def __init__(self) -> None:
        """Start with no pose."""
        self._pose: Pose | None = None
        self.value = 0.0

    def add(self, x: float, y: float, heading: float) -> float:
        """Take an odometry pose [m, m, rad]; return the travel at it [m]."""
        pose = (float(x), float(y), float(heading))
        if self._pose is None:
            self.value = x * math.cos(heading) + y * math.sin(heading)
        else:
            self.value += travel_along(self._pose, pose)
        self._pose = pose
        return self.value


def corridor_statistic(forward: FloatArray, right: FloatArray, half_width: float,
                       view_tan: float = math.inf) -> float:
    """Return the STILL_K-th nearest forward distance [m] of the points the range can see.

    forward, right [m] in a camera floor frame; seen: in the corridor (forward > 0, |right| <=
    half_width) and in the camera's horizontal view (|right| <= forward view_tan: what left the
    view is not in the measured range either). +Inf when fewer than STILL_K points are seen.
    """
    lateral = np.abs(right)
    inside = forward[(forward > 0.0) & (lateral <= half_width) & (lateral <= forward * view_tan)]
    if inside.size < STILL_K:
        return math.inf
    return float(np.partition(inside, STILL_K - 1)[STILL_K - 1])


def subsample(points: NDArray[Any], limit: int) -> NDArray[Any]:
    """Return at most limit rows of points, evenly spaced (all when fewer)."""
    if points.shape[0] <= limit:
        return points
    return points[np.linspace(0, points.shape[0] - 1, limit).astype(np.intp)]


def to_odom(pose: Pose, forward: FloatArray, right: FloatArray) -> FloatArray:
    """Return floor-frame points (forward, right [m]) of a camera at pose as odometry (N x 2)."""
    x, y, heading = pose
    c, s = math.cos(heading), math.sin(heading)
    return np.stack([x + c * forward + s * right, y + s * forward - c * right], axis=1)


def to_floor(pose: Pose, points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return odometry points (N x 2) in the floor frame of a camera at pose (forward, right)."""
    x, y, heading = pose
    c, s = math.cos(heading), math.sin(heading)
    dx, dy = points[:, 0] - x, points[:, 1] - y
    return c * dx + s * dy, s * dx - c * dy


class StillWorldClosing:
    """depth_node's chair coordinate along the range's axis [m], frame to frame.

    See the module docstring. The points of one frame are kept in the odometry frame of its
    epoch (OdomHistory.epoch): across a break of odometry (a jump, a gap) nothing is moved and
    that frame has no coordinate (the observer takes its own odometry for the interval).
    """

    def __init__(self) -> None:
        """Start with no frame."""
        self.value = 0.0
        self._points: FloatArray | None = None
        self._statistic = math.inf
        self._pose: Pose | None = None
        self._epoch = -1
        #: how the last coordinate was advanced: 'still world', 'travel', 'new epoch'
        self.how = ''

    def reset(self) -> None:
        """Forget the kept frame (the coordinate goes on from where it is)."""
        self._points = None
        self._pose = None

    def update(self, pose: Pose | None, epoch: int, forward: FloatArray, right: FloatArray,
               half_width: float, view_tan: float = math.inf) -> float:
        """Take a frame's hazard points and camera pose; return the coordinate [m] (NaN: none).

        pose: the camera floor frame's pose in odometry at the capture (None: no odometry
        covers it: NaN, and the kept frame is dropped); forward, right [m]: the frame's hazard
        points in that floor frame; half_width [m]: the corridor's; view_tan: tan of the
        camera's horizontal half view (the moved points the camera cannot see do not count,
        as in the range). NaN also for the first
        frame of an odometry epoch (nothing to advance from).
        """
        if pose is None:
            self.reset()
            self.how = ''
            return math.nan
        forward, right = subsample(np.stack([np.asarray(forward, float),
                                             np.asarray(right, float)], axis=1),
                                   STILL_POINTS_MAX).T
        now = corridor_statistic(forward, right, half_width, view_tan)
        value = math.nan
        if self._pose is None or self._points is None or epoch != self._epoch:
            self.how = 'new epoch'          # no interval to advance over: no coordinate
        else:
            moved = corridor_statistic(*to_floor(pose, self._points), half_width, view_tan)
            if math.isfinite(self._statistic) and math.isfinite(moved):
                self.value += self._statistic - moved
                self.how = 'still world'
            else:
                self.value += travel_along(self._pose, pose)
                self.how = 'travel'
            value = self.value
        self._points = to_odom(pose, forward, right)
        self._statistic = now
        self._pose = pose
        self._epoch = epoch
        return value


__all__ = ['STILL_K', 'STILL_POINTS_MAX', 'StillWorldClosing', 'TravelAlongHeading',
           'corridor_statistic', 'subsample', 'to_floor', 'to_odom', 'travel_along']
