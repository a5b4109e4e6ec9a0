# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The scan mode's filter: the two-input assist on the remembered and tracked hazards.

ScanAssist takes hazard scans into its HazardMemory (core/hazard_memory.py) and tracker
(core/tracks.py) and filters the rider's (v, omega) with TwoInputAssist (core/unicycle.py) on
their points at their range lower bounds (docs/BOUND.md).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.hazard_memory import HazardMemory
from zcbf_assist.core.tracks import HazardTracker
from zcbf_assist.core.unicycle import TwoInputAssist, mounted_pose, to_chair_frame

#: The longest capture-to-capture interval taken for the scan rate [s] (ScanAssist.filter_shrink):
#: a longer one is a gap, not the rate.
MAX_SCAN_INTERVAL_S = 0.25
#: How many capture intervals the expected one is the longest of (a scan of every other frame
#: of a 30 Hz camera arrives 33 and 67 ms apart).
SCAN_INTERVALS_KEPT = 4


@dataclass(frozen=True)
class ScanCommand:
    """One scan-mode command: (v [m/s], omega [rad/s]) and how the filter got there.

    feasible False: no command met every hazard's condition within the limits, and the
    command is the fall-back (TwoInputAssist._least_violation: closes in on no hazard).
    hazards: points in the filter's reach (rows of the QP); inside: hazards inside the margin
    (each adds the retreat row).
    """

    v: float
    omega: float
    feasible: bool
    intervening: bool
    hazards: int
    inside: int
    min_h: float = math.inf    # smallest barrier value at the range lower bounds [m]
    moving: int = 0            # points of moving tracks among the hazards
    #: how far the look-ahead point may travel straight ahead before its margin disc meets a
    #: hazard, at the range lower bounds [m] (travel_to_margin; +Inf: nothing on the way)
    travel: float = math.inf
    #: a point inside the body itself is on the way ahead: no forward command (ScanMode.limit)
    blocked: bool = False


class ScanTiming:
    """One source's scan times: the newest capture and the expected interval between them."""

    def __init__(self) -> None:
        """Start with no scan."""
        self.scan_time = -math.inf              # the newest scan's capture [s]
        self._intervals: deque[float] = deque(maxlen=SCAN_INTERVALS_KEPT)
        self.first_age = math.nan               # the newest scan's age at its first command [s]

    def add(self, t: float) -> None:
        """Take a scan captured at t [s]."""
        interval = float(t) - self.scan_time
        # a gap (a dropped frame, a restart) is not the rate: the age itself then counts
        self._intervals.append(interval if 0.0 < interval <= MAX_SCAN_INTERVAL_S else 0.0)
        self.scan_time = float(t)
        self.first_age = math.nan

    @property
    def interval(self) -> float:
        """Return the longest of the SCAN_INTERVALS_KEPT newest capture intervals [s] (0: none)."""
        return max(self._intervals, default=0.0)

    def held_age(self, t: float) -> float:
        """Return max(age, expected) at t [s] (ScanAssist.held_shrink); +Inf before any scan.

        expected: the newest scan's age at its first command plus interval, the age it will
        have when the next scan is due.
        """
        age = t - self.scan_time
        if not math.isfinite(age):
            return math.inf
        age = max(age, 0.0)
        if math.isnan(self.first_age):
            self.first_age = age
        return max(age, self.first_age + self.interval)


class ScanAssist:
    """The scan mode's filter: HazardMemory of the hazard scans, TwoInputAssist on its points.

    The one implementation of the scan mode: the assist node (core/logic.py, mode 'scan') and
    the 2-D simulation (sim/closed_loop_2d.py) both take scans and ask for commands here.
    Poses are the chair's axle (x, y, heading) [m, rad] in the odometry frame; the camera is
    the look-ahead point, `assist.lookahead` ahead of it. Several observation sources (issue
    25, core/sources.py) each add scans from their own mounting: each has its own timing
    (ScanTiming: the age its points' bound is held at) and tracker, and a silent one's points
    count as remembered (command(stale=...)).

    The measurement-robust bound of the corridor mode (docs/BOUND.md) per constraint: each
    hazard's barrier is evaluated at the lower bound of its range

        r_lb,i = |q_i - P(t)| - delta - cbar (a_i + H)

    with delta = range_error_bound (a range reads at most this beyond the truth, so the true
    point is within delta of q_i toward the camera), cbar = closing_speed and H =
    bound_horizon (actuation delay + the longest hold of a command: the command acts that
    long). a_i is how long the point may have been closing in unseen: for a point of the
    newest scan its age, held at the age it will have when the next scan is due
    (filter_shrink: a bound steady between scans); for a remembered point, one the newest
    scan cannot see (beside or below the view), 0: the memory keeps still hazards (a moving
    one is a track, in view), and the age of the newest scan says nothing of a point out of
    it. The chair's own motion since the capture is in P(t): the points are kept in the
    odometry frame and the filter runs at the pose now. Keeping h(r_lb,i) >= 0 with the ISCSf
    condition keeps the true range beyond the margin (Dean et al. 2020, Cosner et al. 2021:
    the constraint tightened by the measurement error bound). delta = cbar = 0: the
    dissertation's design on the newest points.
    """

    def __init__(self, assist: TwoInputAssist, memory: HazardMemory,
                 tracker: HazardTracker | None = None,
                 moving_error_weight: float = 0.25, moving_speed: float = 0.05,
                 range_error_bound: float = 0.0, closing_speed: float = 0.0,
                 bound_horizon: float = 0.0) -> None:
        """Filter with `assist` on the points `memory` keeps and the moving ones `tracker` has.

        moving_error_weight: kappa of (4.85) for a track closing in at moving_speed [m/s] or
        faster (its velocity is an estimate: the dissertation's 1/4); still points keep
        assist.error_weight, and a track's kappa goes from it to moving_error_weight as its
        closing speed goes from 0 to moving_speed. range_error_bound delta [m] and
        closing_speed cbar [m/s]: the range lower bound above.
        """
        for name, value in (('moving_error_weight', moving_error_weight),
                            ('moving_speed', moving_speed)):
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f'must be finite and > 0, got {value!r}')
        for name, value in (('range_error_bound', range_error_bound),
                            ('closing_speed', closing_speed), ('bound_horizon', bound_horizon)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, f'must be finite and >= 0, got {value!r}')
        self.moving_speed = float(moving_speed)
        self.assist = assist
        self.memory = memory
        self.tracker = tracker
        self.moving_error_weight = float(moving_error_weight)
        self.range_error_bound = float(range_error_bound)
        self.closing_speed = float(closing_speed)
        self.bound_horizon = float(bound_horizon)
        #: per observation source (0: the front camera): its scans' timing, and its tracker
        #: (the others' made like `tracker`, none without one)
        self.timing: dict[int, ScanTiming] = {0: ScanTiming()}
        self.trackers: dict[int, HazardTracker] = {} if tracker is None else {0: tracker}

    def add_scan(self, t: float, pose: tuple[float, float, float], bearings: ArrayLike,
                 ranges: ArrayLike, range_min: float, range_max: float,
                 near: ArrayLike = 0.0, source: int = 0,
                 mounting: tuple[float, float, float] | None = None) -> None:
        """Take a scan taken at t [s] with the chair at pose (HazardMemory.add_scan).

        source: the observation source that took it (0: the front camera), mounted at
        mounting (x, y [m], yaw [rad] in base_link; None: the camera, assist.lookahead ahead
        of the axle on its axis). The source's tracker (if any) takes the scan's points too.
        """
        sensor = mounted_pose(pose, (self.assist.lookahead, 0.0, 0.0) if mounting is None
                              else mounting)
        self.memory.add_scan(t, sensor, bearings, ranges, range_min, range_max, near, source)
        self.timing.setdefault(source, ScanTiming()).add(t)
        tracker = self.trackers.get(source)
        if tracker is None and self.tracker is not None:
            tracker = self.trackers[source] = HazardTracker()
        if tracker is not None:
            tracker.update(t, self.memory.fresh, sensor[:2], self.memory.fresh_cut)

    def move_frame(self, old: tuple[float, float, float], new: tuple[float, float, float]
                   ) -> None:
        """Re-anchor the memory and the tracks after an odometry jump.

        The chair at old (x, y, heading) [m, rad] in the odometry frame is at new after the
        jump; what it remembers stays put relative to it.
        """
        turn = new[2] - old[2]
        rotation = np.array([[math.cos(turn), -math.sin(turn)],
                             [math.sin(turn), math.cos(turn)]])
        offset = np.array(new[:2]) - rotation @ np.array(old[:2])
        self.memory.move(rotation, offset)
        for tracker in self.trackers.values():
            tracker.move(rotation, offset)

    def reset(self, memory: HazardMemory, tracker: HazardTracker | None) -> None:
        """Start afresh with an empty memory and tracker (a new time base)."""
        self.memory, self.tracker = memory, tracker
        self.timing = {0: ScanTiming()}
        self.trackers = {} if tracker is None else {0: tracker}

    @property
    def scan_time(self) -> float:
        """Return the front camera's (source 0's) newest scan's capture [s] (-Inf: none)."""
        return self.timing[0].scan_time

    @property
    def first_age(self) -> float:
        """Return the front camera's newest scan's age at its first command [s] (NaN: none)."""
        return self.timing[0].first_age

    @property
    def scan_interval(self) -> float:
        """Return the front camera's expected capture interval [s] (ScanTiming.interval)."""
        return self.timing[0].interval

    @property
    def remembered_shrink(self) -> float:
        """Return delta + cbar bound_horizon [m]: a remembered point's lowering (class doc)."""
        return self.range_error_bound + self.closing_speed * self.bound_horizon

    def filter_shrink(self, t: float, source: int = 0) -> float:
        """Return the lowering of every range the filter uses at t [s] (class docstring) [m].

        delta + cbar (max(age, expected) + bound_horizon), for the points the source's newest
        scan saw: the age is held at the one the newest scan will have when the next is due
        (expected = its age at its first command + the longest of the SCAN_INTERVALS_KEPT
        newest capture intervals), and the command acts for bound_horizon after it
        (actuation delay and hold). A steady lowering between scans: one that grew with the
        age made the barrier a saw-tooth of cbar x the scan period, which a chair resting at
        a wall followed back and forth (201 mm of reverse at door-080's far wall with eta1
        2 /s); and the filter rests where the command limit (ScanMode.limit, planned over the
        same horizon) keeps the chair still.
        """
        return self.held_shrink(t, source) + self.closing_speed * self.bound_horizon

    def held_shrink(self, t: float, source: int = 0) -> float:
        """Return delta + cbar max(age, expected) [m]: filter_shrink without the horizon.

        The command limit's lowering of what the source's newest scan saw (it plans the
        horizon itself): steady between scans as the filter's, so the limit does not follow
        the age's saw-tooth (a chair stopping at a wall went 0.08 m/s -> 0 -> 0.07 m/s at the
        camera's rate); it is the true bound delta + cbar age lowered further while the scan
        is not late, so the limit stays as safe.
        """
        timing = self.timing.get(source)
        age = timing.held_age(t) if timing is not None else math.inf
        if not math.isfinite(age):
            return self.range_error_bound
        return self.range_error_bound + self.closing_speed * age

    def command(self, pose: tuple[float, float, float], v_h: float, omega_h: float,
                t: float = math.nan, stale: frozenset[int] = frozenset()) -> ScanCommand:
        """Return the filtered command for the rider's (v_h [m/s], omega_h [rad/s]) at pose.

        Every point of the memory is a still hazard. The newest points of each moving track
        (HazardTracker, at time t [s]) are hazards too, with the track's estimated velocity
        in (4.74), counted only as far as they approach the look-ahead point (n . qdot <= 0):
        a hazard is never credited for moving away, so a wrong estimate can only make the
        filter more cautious. Every barrier is evaluated at its range lower bound (class
        docstring). Where no command meets every condition (TwoInputAssist.filter
        infeasible, feasible False) the command is its fall-back: the least miss that closes
        in on no hazard (a stop, or a retreat from a hazard closing in).
        """
        points = self.memory.points(pose)
        sources = self.memory.sources
        in_view = self.memory.in_view
        if stale:
            # a silent source's newest points are remembered ones: its view vouches for
            # nothing now (the directions only it covers are unknown)
            in_view = in_view & ~np.isin(sources, list(stale))
        seen = {source: self.filter_shrink(t, source) for source in self.timing}
        seen_shrink = seen[0]
        if len(seen) == 1:
            shrink = np.where(in_view, seen_shrink, self.remembered_shrink)
        else:
            ids = np.array(sorted(seen))
            by_source = np.array([seen[int(s)] for s in ids])[
                np.searchsorted(ids, sources)] if sources.size else np.zeros(0)
            shrink = np.where(in_view, by_source, self.remembered_shrink)
        tracks = [(source, *tracker.moving(t)) for source, tracker in self.trackers.items()
                  if source not in stale and math.isfinite(t)]
        moving = np.vstack([m for _, m, _ in tracks] + [np.zeros((0, 2))])
        velocities = np.vstack([q for _, _, q in tracks] + [np.zeros((0, 2))])
        track_sources = np.concatenate([np.full(len(m), source, dtype=np.int64)
                                        for source, m, _ in tracks] + [np.zeros(0, np.int64)])
        track_shrink = np.array([seen[int(source)] for source in track_sources])
        if len(moving):
            near = to_chair_frame(moving, pose)
            qdot = to_chair_frame(velocities, pose, vectors=True)
            n = self.assist.geometry(near)[1]
            closing = np.minimum(np.einsum('ij,ij->i', n, qdot), 0.0)
            # kappa of (4.85) from the still hazards' to the moving ones' as the closing speed
            # grows to moving_speed (the 1-D assist's docking rule on |z2|)
            share = np.minimum(-closing / self.moving_speed, 1.0)
            kappa = self.assist.error_weight + \
                (self.moving_error_weight - self.assist.error_weight) * share
            points = np.vstack([points, near])
            in_view = np.concatenate([in_view, np.ones(len(near), bool)])   # tracks: in view
            shrink = np.concatenate([shrink, track_shrink])
            result, found = self.assist.filter(
                points, [v_h, omega_h],
                np.vstack([np.zeros((len(points) - len(near), 2)), closing[:, None] * n]),
                np.concatenate([np.full(len(points) - len(near), self.assist.error_weight),
                                kappa]), shrink)
        else:
            result, found = self.assist.filter(points, [v_h, omega_h], shrink=shrink)
        v, omega = float(result.total[0]), float(result.total[1])
        # the command limit plans cbar over its own horizon: the held age of what each source
        # has in view, nothing for what no scan can see (as the filter's bound above)
        everywhere = np.concatenate([sources, track_sources])
        # a point inside the body itself has no place to plan a retreat from: it is no
        # travel of the command limit (planned with cbar, travel 0 backed the chair off at
        # the reverse limit) but blocks the forward command (ScanMode.limit;
        # TwoInputAssist._retreat_geometry)
        body = self.assist.footprint
        held = body.distance(points).distance < 0.0 if body is not None and len(points) \
            else np.zeros(len(points), bool)
        travel = self.assist.travel(points[~in_view & ~held]) - self.range_error_bound
        for source in self.timing:
            mine = in_view & (everywhere == source) & ~held
            if np.any(mine):
                travel = min(travel, self.assist.travel(points[mine]) -
                             self.held_shrink(t, source))
        blocked = bool(np.any(held)) and self.assist.travel(points[held]) <= 0.0
        return ScanCommand(v, omega, bool(result.feasible), bool(result.intervening),
                           int(found.index.size), int(found.inside.size), found.min_h,
                           len(moving), travel, blocked)


__all__ = ['MAX_SCAN_INTERVAL_S', 'SCAN_INTERVALS_KEPT', 'ScanAssist', 'ScanCommand',
           'ScanTiming']
