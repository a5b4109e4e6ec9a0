# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Seen-free floor: the chair drives only onto floor it has seen free (issue 22).

The depth node reports, per frame, the corridor floor it saw free: from the near edge of the
visible floor (free_near) to free [m from the chair front] (core/depth.py: seen_free). Below the
near edge the camera sees nothing (1.13 m for a level camera 0.6 m up, 0.60 m pitched 17 deg
down), so the floor the chair drives onto there was seen in earlier frames: SeenFreeMemory keeps
the far end of the floor seen free as a place along the chair's travel, in the coordinate X of
ChairMotionBound (core/range_bound.py: an upper bound on the distance driven). With X_c the
bound at a frame's capture, the free floor ends at X_c + free; the distance left at time t is
end - X(t), never more than the truth (X(t) - X(t_c) bounds the true travel from above,
docs/BOUND.md). The update per frame:

- start (or after a reset): end = X_c + free when the frame saw free floor (the floor between
  the chair and the near edge of the view is taken as seen: the rider placed the chair there),
  else X_c (nothing seen: the chair does not move forward);
- the frame saw free floor that joins the remembered floor (its near edge at most FREE_BIN_M
  beyond end): end = max(end, X_c + free);
- otherwise (free floor beyond a gap the chair cannot have seen, or none seen beyond the near
  edge: dark, a covered lens, a step, an object standing on it): end stays.

Floor once seen stays floor: an object that stood on it and left (it hid the floor, it did not
remove it) or a floor that went dark does not shorten the memory; objects, moving or not, are
the range's (and the range bound's) to keep the margin from. The memory never expires by
time: the floor does not move while the chair stands, and the camera's silence is the
fail-safe's.

It is one number along the chair's straight travel, as the corridor mode's range is, so it
holds only for the heading it was seen at. With the chair's heading at each frame's capture
(odometry), the end keeps the heading of the frame that set it, and a frame taken more than
SEEN_FREE_TURN_RAD away from it (the chair turned) is judged for its own heading:

- it saw free floor beyond the near edge of its view: end = X_c + free, what this heading's
  frame vouches, not the end of another heading (longer or shorter); the floor between the
  chair and that near edge is taken as free, as at the start (the camera cannot have seen it
  along this heading: a floor grid in the odometry frame would know whether it saw it along
  another);
- it saw none (dark, a wall nearer than the near edge, a covered lens): end = X_c, nothing is
  vouched ahead along this heading.

Before, a chair that drove along an open floor and turned on the spot toward a dark drop-off
beside its path kept the end seen along its old heading and drove over the edge, and a chair
that turned on the spot away from a wall kept the wall's end and could not drive off (issue
27; test_node_loop_2d.py). A turn while driving re-sets the end every frame that extends it,
so curves keep today's figures. Without odometry (heading NaN) the rule is as before: it does
not follow a turn.
"""

from __future__ import annotations

import math

#: Depth of the seen-free floor's bands [m] (forward, from the near edge of the visible floor):
#: the resolution of the free floor's end.
FREE_BIN_M = 0.1
#: A frame whose capture heading is this far from the heading the end was seen at is judged for
#: its own heading [rad]: 5 deg, where the corridor's side at the near edge of a level camera's
#: view (1.13 m ahead) moves by one band (1.13 m x sin 5 deg = 0.098 m ~ FREE_BIN_M).
SEEN_FREE_TURN_RAD = math.radians(5.0)


class SeenFreeMemory:
    """The far end of the floor seen free, in the chair travel bound's coordinate X [m]."""

    def __init__(self) -> None:
        """Start empty: nothing received (the rule is not in force until a reading arrives)."""
        self.end = math.nan
        #: the capture heading of the frame that set end [rad] (NaN: unknown)
        self.heading = math.nan
        self.received = False
        #: the newest frame saw no free floor beyond the near edge of its view
        self.blind = False

    def reset(self) -> None:
        """Forget the floor (a new time base of X): the next reading starts afresh."""
        self.end = math.nan
        self.heading = math.nan

    def add(self, x_capture: float, free: float, free_near: float,
            heading: float = math.nan) -> None:
        """Take one frame's seen-free floor [m from the chair front] captured at X = x_capture.

        heading: the chair's heading at the capture [rad, odometry frame] (NaN: unknown, the
        turn rule is off). free NaN: the frame tells nothing about the floor (no mounting yet
        during the startup floor fit, no camera_info, a camera that does not look at the
        floor): nothing changes, so once the rule is in force the chair can drive to the end
        of the floor seen before and no farther.
        """
        if math.isnan(free) or math.isnan(free_near):
            return
        self.received = True
        seen = free > free_near
        self.blind = not seen
        far, near = x_capture + free, x_capture + free_near
        joins = seen and near <= self.end + FREE_BIN_M
        turn = abs(math.remainder(heading - self.heading, math.tau))
        if math.isnan(self.end):
            self.end = far if seen else x_capture
            self.heading = heading
        elif turn > SEEN_FREE_TURN_RAD or (math.isnan(self.heading) and
                                           not math.isnan(heading)):
            # turned, or the first frame with a heading after frames without one (before the
            # first odometry): judged for its own heading. NaN now: the rule stays off
            self.end = far if seen else x_capture
            self.heading = heading
        elif joins and far > self.end:
            self.end = far
            self.heading = heading

    def distance(self, x_now: float) -> float:
        """Return how far the floor seen free reaches ahead of the chair front [m] (NaN: none)."""
        return self.end - x_now
