# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The close hold of the depth step, and the place it holds in the odometry frame (issue 27).

An obstacle nearer than the D435i's minimum depth gives no data, and what stays valid around
it is the background: so after a close reading r_c (under close_threshold) at t_c, a range
that grows faster than r_c + max_range_rate (t - t_c) within close_hold_time is "too close
to measure" (-Inf), and a dark near corridor renews the hold (DepthProcessor, issue 10).

That rule assumes the chair moves straight. When the rider turns away from a near object it
leaves the corridor at once and the range legitimately jumps to what lies beyond; the hold
then read -Inf, and -Inf makes the assist back off at its reverse limit. With odometry the
held reading is a place: the corridor points nearer than close_threshold at the capture of
the close reading, fixed in the odometry frame (as the scan mode's remembered hazards are,
core/unicycle.py). At a later frame each held point, moved into the camera's floor frame by
the chair's own motion since, is

* out of the corridor (behind the camera, or beside it by more than corridor_half_width):
  the turn or the travel explains the jump; it holds nothing;
* in the corridor and in the camera's horizontal view: the camera should measure it and does
  not, so the object came nearer than the minimum depth (a person walking up) or left: -Inf,
  as without odometry;
* in the corridor but out of the view (beside the camera's cone, near the chair): it is
  remembered at its forward distance, a finite range; not a retreat.

The hold answers the least of these; when no held point is left in the corridor the hold ends
and the frame's own reading stands. This is visibility reasoning on a static world, as in
free-space / occlusion-aware planning (e.g. Orzechowski et al., "Tackling occlusions and
limited sensor range with set-based safety verification", IEEE ITSC 2018): what is out of
view stays where it was last seen. Without odometry (or with it stale: ODOM_MAX_GAP_S) the
hold is the time rule alone, as before. The vertical view is not modelled: a held point that
left through the bottom of the image counts as in view (-Inf, the rule without odometry).
"""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.clocks import CLOCK_SKEW_TOLERANCE_S
from zcbf_assist.core.own_motion import to_floor, to_odom

FloatArray = NDArray[np.float64]

#: An odometry pose is used for a capture stamp up to this far from it (interpolated between
#: two poses no farther apart, or moved on by the newest pose's twist) [s]. Beyond, the hold
#: falls back to the time rule.
ODOM_MAX_GAP_S = 0.25
#: Odometry poses kept (about 1.3 s at the WHILL's 50 Hz).
ODOM_HISTORY = 64
#: A pose this far from the previous one moved on by its twist [m, rad] is a jump (a reset
#: or a glitch: 0.1 m in a 20 ms odometry period is 5 m/s, four times the WHILL's top speed).
#: Places held in the odometry frame before it are not moved across it.
ODOM_JUMP_M = 0.1
ODOM_JUMP_RAD = 0.1
#: Held points kept per close reading (evenly subsampled): plenty to outline an object.
HELD_POINTS_MAX = 256

Pose = tuple[float, float, float]


class OdomHistory:
    """The chair's recent odometry poses (x, y [m], heading [rad]) by stamp [s]."""

    def __init__(self) -> None:
        """Start empty."""
        self._poses: deque[tuple[float, float, float, float, float, float]] = deque(
            maxlen=ODOM_HISTORY)
        #: counts the breaks of the odometry frame (a jump, a gap over ODOM_MAX_GAP_S, the
        #: clock going back): a place kept in another epoch's frame cannot be moved into this
        self.epoch = 0

    def clear(self) -> None:
        """Forget every pose (a clock jump): a new epoch."""
        self._poses.clear()
        self.epoch += 1

    def add(self, stamp: float, x: float, y: float, heading: float, v: float = 0.0,
            omega: float = 0.0) -> str:
        """Take a pose [m, rad] and twist [m/s, rad/s] stamped at stamp [s].

        Returns '' or why it was ignored (not finite). A stamp before the newest one (a clock
        step back, a replay restarted) starts the history again.
        """
        values = (stamp, x, y, heading, v, omega)
        if not all(math.isfinite(float(value)) for value in values):
            return 'odometry pose, twist or stamp not finite: ignored'
        why = ''
        if self._poses and stamp < self._poses[-1][0] - CLOCK_SKEW_TOLERANCE_S:
            self.clear()
            why = 'odometry stamps went back: the close hold forgets the places it held'
        elif self._poses and stamp <= self._poses[-1][0]:
            self._poses.pop()                     # a repeated stamp: the newer pose wins
        elif self._poses:
            expected = self.pose_at(stamp)
            if expected is None:
                self.clear()                      # silent over ODOM_MAX_GAP_S
            else:
                moved = math.hypot(x - expected[0], y - expected[1])
                turned = abs(math.remainder(heading - expected[2], math.tau))
                if moved > ODOM_JUMP_M or turned > ODOM_JUMP_RAD:
                    self.clear()
                    why = (f'odometry jumped {moved:.2f} m, {turned:.2f} rad: the close hold '
                           'forgets the places it held')
        self._poses.append(tuple(float(value) for value in values))  # type: ignore[arg-type]
        return why

    def pose_at(self, t: float) -> Pose | None:
        """Return the pose at stamp t [s], or None when odometry does not cover t.

        Between two poses at most ODOM_MAX_GAP_S apart: interpolated (heading along the
        shorter way); after the newest by at most ODOM_MAX_GAP_S: moved on by its twist (a
        unicycle arc).
        """
        poses = self._poses
        if not poses or t < poses[0][0]:
            return None
        newest = poses[-1]
        if t >= newest[0]:
            dt = t - newest[0]
            if dt > ODOM_MAX_GAP_S:
                return None
            _, x, y, heading, v, omega = newest
            mid = heading + 0.5 * omega * dt
            return (x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), heading + omega * dt)
        index = bisect.bisect_right([pose[0] for pose in poses], t)
        older, newer = poses[index - 1], poses[index]
        gap = newer[0] - older[0]
        if gap > ODOM_MAX_GAP_S:
            return None
        w = (t - older[0]) / gap if gap > 0 else 0.0
        turn = math.remainder(newer[3] - older[3], math.tau)
        return (older[1] + w * (newer[1] - older[1]), older[2] + w * (newer[2] - older[2]),
                older[3] + w * turn)


def camera_pose(base: Pose, camera_ahead: float) -> Pose:
    """Return the camera floor frame's pose in odometry from the chair's (axle) pose.

    The camera sits camera_ahead [m] ahead of the drive axle on the chair's axis, looking
    along the heading (core/floor.py: yaw is zero).
    """
    x, y, heading = base
    return (x + camera_ahead * math.cos(heading), y + camera_ahead * math.sin(heading), heading)


@dataclass(frozen=True)
class HoldVerdict:
    """Where the held points are now: in view (-Inf), beside it (forward [m]) or gone."""

    in_view: bool
    beside: float          # least forward distance from the camera of a point beside the view
    gone: bool


class CloseHold:
    """The close hold's state: its anchor (stamp, clock), value, and the place it holds.

    Timing (age): by the stamps, unless they disagree with the node's reception clock by more
    than CLOCK_SKEW_TOLERANCE_S (a stamp glitch), then by the clock; when both went back (a
    clock step) the hold runs from now.
    """

    def __init__(self) -> None:
        """Start with no hold."""
        self.time = -math.inf            # stamp of the anchor [s]
        self.now = -math.inf             # reception time of the anchor [s]
        self.value = math.inf            # the close reading [m from the camera]
        self.measured = False            # started by a measured close reading (not dark)
        #: started or renewed by a dark near corridor since its close reading: something
        #: may be under the minimum depth (the hazard scan's hold, core/scan.py)
        self.darkened = False
        self.points: FloatArray | None = None   # held place in odometry (N x 2) [m]
        self.epoch = -1                          # OdomHistory.epoch of the points' frame

    def age(self, stamp: float, now: float) -> float:
        """Return the time since the anchor [s] (see the class)."""
        age_stamp = stamp - self.time
        age_now = now - self.now
        age = age_now if abs(age_stamp - age_now) > CLOCK_SKEW_TOLERANCE_S else age_stamp
        if age < 0.0:
            self.anchor(stamp, now)
            age = 0.0
        return age

    def anchor(self, stamp: float, now: float) -> None:
        """Renew the hold at this frame."""
        self.time, self.now = stamp, now

    def renew_dark(self, stamp: float, now: float) -> None:
        """Renew the hold at this frame because the near corridor is dark."""
        self.anchor(stamp, now)
        self.darkened = True

    def close(self, stamp: float, now: float, value: float, points: FloatArray | None,
              epoch: int = 0) -> None:
        """Start (or renew) the hold on a measured close reading value [m] and its place.

        points: in the odometry frame of epoch (OdomHistory.epoch).
        """
        self.anchor(stamp, now)
        self.value = max(value, 0.0)
        self.measured = True
        self.darkened = False
        self.points = points
        self.epoch = epoch

    def dark(self, stamp: float, now: float) -> None:
        """Start a hold on a dark near corridor alone (no place, not measured)."""
        self.anchor(stamp, now)
        self.value = 0.0
        self.measured = False
        self.darkened = True
        self.points = None

    def end(self) -> None:
        """End the hold: the chair's own motion took the held place out of the corridor."""
        self.time = self.now = -math.inf
        self.darkened = False
        self.points = None

    def verdict(self, pose: Pose | None, half_width: float, view_tan: float,
                epoch: int = 0) -> HoldVerdict | None:
        """Return where the held points are for a camera at pose (None: no place or pose).

        half_width [m]: the corridor's; view_tan: tan of the camera's horizontal half view
        (right / forward at the image's edge); epoch: the pose's odometry epoch (a place
        kept in another is not moved: None).
        """
        if pose is None or self.points is None or not self.points.size or \
                epoch != self.epoch:
            return None
        forward, right = to_floor(pose, self.points)
        corridor = (forward > 0.0) & (np.abs(right) <= half_width)
        in_view = corridor & (np.abs(right) <= forward * view_tan)
        beside = corridor & ~in_view
        return HoldVerdict(bool(np.any(in_view)),
                           float(np.min(forward[beside])) if np.any(beside) else math.inf,
                           not bool(np.any(corridor)))


__all__ = ['HELD_POINTS_MAX', 'CloseHold', 'HoldVerdict', 'ODOM_JUMP_M', 'ODOM_JUMP_RAD',
           'ODOM_MAX_GAP_S', 'OdomHistory', 'camera_pose', 'to_floor', 'to_odom']
