# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The chair as a unicycle, one barrier per hazard point, two inputs (issue 14 item 2).

State (x, y, theta), inputs t = (v [m/s], omega [rad/s]); v = (u + u_h)/80 of eq. (4.76) on the
forward axis, omega from the turn axis. A look-ahead point P, `lookahead` [m] ahead of the axle
on the forward axis, moves at (v, lookahead omega) in the chair frame, so both inputs reach a
barrier on P with relative degree one. For a hazard point q_i (chair frame, from the hazard
scan) with estimated velocity qdot_i, r_i = |q_i - P|, n_i = (q_i - P)/r_i and the range
barrier of eq. (4.79), h_i = h(r_i):

    dh_i/dt = h'(r_i) [n_i . qdot_i - n_i . (v, lookahead omega)]

so the ISCSf condition (4.74)-(4.75) of each hazard is a_i . t >= c_i with

    a_i = -h'(r_i) (n_ix, lookahead n_iy),
    c_i = -alpha(h_i) + beta(h_i) + kappa h'(r_i)^2 - h'(r_i) n_i . qdot_i,

kappa the weight of (4.85) (||dh_i/dq_i|| = h'(r_i)). With a footprint (core/footprint.py,
AssistParams.footprint) r_i is the point's signed distance to the chair's body instead and
(lookahead n_iy) becomes -(n_ix p_iy - n_iy p_ix) at the body's nearest point p_i: the body,
not one point, is kept beyond the margin (issue 23 item 2). A hazard dead ahead of P gives
a_i = (-h', 0): the 1-D condition (4.83)-(4.85) with r the range from P. The filter is
multi_barrier_filter over every hazard, minimal in the rider's joystick (the two axes in
fractions of full scale: weights 1/v_max^2 and 1/omega_max^2) within the speed and turn-rate
limits.

The hazard points sample surfaces, and the safe set is the nearest one's: h_min = min_i h_i
>= 0. Each point's own condition is sufficient but, inside the ISCSf standoff (where
-alpha(h) + beta(h) + kappa h'^2 > 0, (4.85)), it asks every point beside the nearest not to
come closer, and a turn on the spot toward a wall's side brings those closer while it takes
the nearest one away: the chair docked at a wall cannot turn away without backing off (issue
27). With command_hold tau > 0 (the longest time a command is held, WATCHDOG_HOLD / rate on
the node) each point's condition is relaxed to the looser of its own and

    a_i . t >= c_min - (h_i - h_min) / tau

(c_min the nearest point's condition): held for dt <= tau, the point ends no nearer than
h_min + dt c_min, the nearest point's own guarantee, so min_i h_i obeys the discrete-time
barrier condition h_min(t + dt) >= h_min(t) + dt c_min (Agrawal and Sreenath 2017, discrete
CBFs; the min of barriers as one nonsmooth barrier: Glotfelter, Cortes and Egerstedt 2017).
The first-order prediction is a lower bound: the distance to a point is convex in P. With a
hazard inside the margin (h <= 0) no condition is relaxed, nor is a moving hazard's (a track
closing in): its condition carries the estimate's robustness (kappa, the closing velocity)
that the nearest still point's does not.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.footprint import Footprint
from zcbf_assist.core.multi_barrier import (
    MultiBarrierResult,
    least_violation_filter,
    multi_barrier_filter,
)
from zcbf_assist.core.tracks import HazardTracker
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairBarrier

FloatArray = NDArray[np.float64]

#: Full forward speed [m/s]: 100 % through eq. (4.76).
FULL_SPEED_MPS = 100.0 * WHILL_GAIN_MPS_PER_PCT
#: The WHILL Model CR's factory turn speed [rad/s] (WHILL's ros_whill driver,
#: params/initial_speedprofile.yaml: turn speed 0.8 rad/s, acceleration 0.79 rad/s^2).
WHILL_TURN_RATE_LIMIT = 0.8


@dataclass(frozen=True)
class SectorConstraints:
    """The affine ISCSf conditions a . t >= c of the hazards in reach, and their barriers.

    Attributes:
        a: (K, 2) rows [h/s per (m/s, rad/s)]; c: (K,) [h/s]; h: (K,) barrier values [m];
        index: which input hazard each row is; inside: indices of hazards with h <= 0.
        inside_geometry: geometry() of the inside hazards (distance [m], normal, arm [m]),
            for the retreat rows.
    """

    a: FloatArray
    c: FloatArray
    h: FloatArray
    index: NDArray[np.int64]
    inside: NDArray[np.int64]
    inside_geometry: tuple[FloatArray, FloatArray, FloatArray]
    min_h: float = math.inf    # smallest barrier value over every input hazard [m]


@dataclass(frozen=True)
class TwoInputAssist:
    """The ISCSf-ZCBF assist (4.74)-(4.75) on a unicycle chair with one barrier per hazard."""

    barrier: WheelchairBarrier = WheelchairBarrier()
    alpha: QuadraticClassK = QuadraticClassK(0.5, 0.0)
    beta: ReciprocalBeta = ReciprocalBeta(1e-4)
    error_weight: float = 0.25
    lookahead: float = 0.3
    max_speed: float = FULL_SPEED_MPS
    max_reverse: float = 0.4
    max_turn_rate: float = WHILL_TURN_RATE_LIMIT
    #: the longest time one command is held [s]; 0: every point's own condition (module doc)
    command_hold: float = 0.0
    #: the chair's body (core/footprint.py): each barrier is of the point's distance to it;
    #: None: of its distance to the look-ahead point
    footprint: Footprint | None = None
    #: at still hazards all outside the margin (h > 0): rest, never a reverse of the filter's
    #: own (filter())
    rest_at_still: bool = False

    def __post_init__(self) -> None:
        """Validate the geometry and the limits; ParameterError names the field."""
        for name in ('error_weight', 'lookahead', 'max_speed', 'max_reverse', 'max_turn_rate'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ParameterError(name, f'must be finite and > 0, got {value!r}')
        if not (np.isfinite(self.command_hold) and self.command_hold >= 0.0):
            raise ParameterError('command_hold',
                                 f'must be finite and >= 0, got {self.command_hold!r}')

    def held_conditions(self, found: SectorConstraints,
                        moving: NDArray[np.bool_] | None = None, rest: bool = False
                        ) -> FloatArray:
        """Return the right-hand sides c_i the QP uses [h/s]: relaxed toward the nearest.

        Each still row gets min(c_i, c_min - (h_i - h_min) / tau), the looser of its own ISCSf
        condition and the nearest point's over one held command (module docstring); moving
        (K,) marks the rows of moving hazards, which keep their own. command_hold 0, no row,
        or a hazard inside the margin: c as is. rest: each still row's c_i is first
        min(c_i, 0) (rest_at_still, filter()), the nearest point's too.
        """
        c = found.c
        if rest:
            still_c = np.minimum(c, 0.0)
            c = still_c if moving is None else np.where(moving, c, still_c)
        if self.command_hold <= 0.0 or c.size == 0 or found.inside.size:
            return c
        nearest = int(np.argmin(found.h))
        relaxed: FloatArray = np.minimum(
            c, c[nearest] - (found.h - found.h[nearest]) / self.command_hold)
        if moving is not None:
            relaxed = np.where(moving, c, relaxed)
        return relaxed

    def geometry(self, points: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return each point's distance d [m], unit normal n = dd/dq and turn arm [m].

        points (K, 2) [m, chair frame]. Under the chair's (v, omega) a still point's distance
        changes at dd/dt = -n_x v + arm omega. With a footprint d is the signed distance to
        it and arm = n_x p_y - n_y p_x at the nearest footprint point p (core/footprint.py);
        without one d = |q - P| from the look-ahead point P = (lookahead, 0) and arm =
        -lookahead n_y (a point at P: n = (1, 0)).
        """
        if self.footprint is not None:
            found = self.footprint.distance(points)
            return found.distance, found.normal, found.arm
        offset = points - np.array([self.lookahead, 0.0])
        distance = np.hypot(offset[:, 0], offset[:, 1])
        normal = np.divide(offset, distance[:, None], out=np.tile([1.0, 0.0], (len(offset), 1)),
                           where=distance[:, None] > 1e-9)
        return distance, normal, -self.lookahead * normal[:, 1]

    def travel(self, points: ArrayLike) -> float:
        """Return the straight travel [m] until the margin meets the first point.

        With a footprint: Footprint.travel at the barrier's margin; without: the look-ahead
        point's margin disc (travel_to_margin).
        """
        if self.footprint is not None:
            return self.footprint.travel(points, self.barrier.margin)
        return travel_to_margin(points, self.lookahead, self.barrier.margin)

    def outline(self, corners: int = 16) -> FloatArray:
        """Return the polygon (N, 2) [m, chair frame] the filter keeps hazards out of.

        With a footprint: the body grown by the barrier's margin (Footprint.inflated);
        without: the look-ahead point's margin disc as a polygon of `corners` corners.
        """
        if self.footprint is not None:
            return self.footprint.inflated(self.barrier.margin)
        angle = np.linspace(0.0, 2.0 * math.pi, corners, endpoint=False)
        return np.column_stack([self.lookahead + self.barrier.margin * np.cos(angle),
                                self.barrier.margin * np.sin(angle)])

    def constraints(self, points: ArrayLike, velocities: ArrayLike | None = None,
                    error_weights: ArrayLike | None = None, shrink: ArrayLike = 0.0
                    ) -> SectorConstraints:
        """Return the conditions of hazard points (K, 2) [m, chair frame: x ahead, y left].

        velocities: (K, 2) [m/s] estimated hazard velocities in the chair frame (None: still).
        error_weights: (K,) kappa per point (None: error_weight for all).
        shrink: (K,) or one value [m] >= 0: each barrier is evaluated at the lower bound
        r_i - shrink_i of its range (the measurement-robust bound, ScanAssist), its direction
        n_i unchanged.
        Hazards at or beyond the barrier's peak range give no row (as the 1-D filter's 'no
        obstacle'); hazards with h <= 0 are listed in `inside` and give no row either.
        """
        q = np.asarray(points, float).reshape(-1, 2)
        qdot = np.zeros_like(q) if velocities is None else \
            np.asarray(velocities, float).reshape(-1, 2)
        if qdot.shape != q.shape:
            raise ParameterError('velocities', f'shape {qdot.shape} differs from the points '
                                 f'{q.shape}')
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))):
            raise ParameterError('points', 'hazard points and velocities must be finite')
        distance, normal, arm = self.geometry(q)
        cut = np.broadcast_to(np.asarray(shrink, float), distance.shape)
        if not (np.all(np.isfinite(cut)) and np.all(cut >= 0.0)):
            raise ParameterError('shrink', 'range lower-bound margins must be finite and >= 0')
        r = distance - cut
        h_all = self.barrier.value(r)
        inside = np.flatnonzero(h_all <= 0.0)
        keep = np.flatnonzero((h_all > 0.0) & (r < self.barrier.peak_range))
        r, h = r[keep], h_all[keep]
        n = normal[keep]
        slope = self.barrier.range_gradient(r)
        # dh/dt = h'(r) (-n_x v + arm omega + n . qdot)
        a = slope[:, None] * np.column_stack([-n[:, 0], arm[keep]])
        moving = slope * np.einsum('ij,ij->i', n, qdot[keep])
        kappa = self.error_weight if error_weights is None else \
            np.broadcast_to(np.asarray(error_weights, float), (len(q),))[keep]
        c = (-np.asarray(self.alpha(h), float) + np.asarray(self.beta(h), float)
             + kappa * slope * slope - moving)
        return SectorConstraints(a=a, c=c, h=h, index=keep.astype(np.int64),
                                 inside=inside.astype(np.int64),
                                 min_h=float(np.min(h_all)) if h_all.size else math.inf,
                                 inside_geometry=(distance[inside], normal[inside],
                                                  arm[inside]))

    def filter(self, points: ArrayLike, u_h: ArrayLike, velocities: ArrayLike | None = None,
               error_weights: ArrayLike | None = None, shrink: ArrayLike = 0.0
               ) -> tuple[MultiBarrierResult, SectorConstraints]:
        """Return the filtered (v [m/s], omega [rad/s]) for the rider's u_h and the hazards.

        Limits: -max(max_reverse, the rider's own reverse) <= v <= max_speed, |omega| <=
        max_turn_rate. A hazard inside the margin (h <= 0, where (4.74) has no beta) adds the
        retreat row dr/dt >= eta1 (margin - r): the look-ahead point moves away from it, the
        2-D form of the 1-D assist's back-off at h <= 0 (the hazards stay in `inside`).
        Where nothing is feasible the result says so (feasible False) and its total is the
        fall-back of _least_violation: the least uniform miss of the conditions that closes in
        on no hazard (a stop at worst). shrink: as in constraints (the retreat row too acts on
        the lower bound). The QP's conditions are held_conditions (command_hold).

        rest_at_still: where every hazard is still and outside the margin, each condition is
        a_i . t >= min(c_i, 0) and the speed's lower limit is min(v_h, 0). Inside the ISCSf
        standoff (4.85) c_i > 0 asks for a reverse that restores h; at rest dh_i/dt = 0 >=
        -alpha(h_i) already holds for a still hazard (the corridor mode's rest of issue 27),
        and min(c_i, 0) >= -alpha(h_i) keeps the ZCBF condition, so h_i >= 0 stays
        invariant. Nor does the filter back the chair off to make room for the rider's turn
        (a turn toward a box beside the chair was let through with a reverse of up to
        0.35 m/s): behind the chair is floor the camera has not seen, so the turn is slowed
        instead, and the rider's own reverse passes. A hazard closing in unseen is the
        command limit's (the range bound, ScanMode.limit); inside the margin the retreat
        rows act as without rest_at_still.
        """
        rider = np.asarray(u_h, float).reshape(-1)
        if rider.shape != (2,) or not np.all(np.isfinite(rider)):
            raise ParameterError('u_h', f'must be 2 finite values (v, omega), got {u_h!r}')
        rider = np.clip(rider, [-self.max_speed, -self.max_turn_rate],
                        [self.max_speed, self.max_turn_rate])
        found = self.constraints(points, velocities, error_weights, shrink)
        moving = None if velocities is None else np.any(
            np.asarray(velocities, float).reshape(-1, 2)[found.index] != 0.0, axis=1)
        # rest_at_still: every still row asks for no more than rest; and with nothing
        # inside the margin and nothing moving, no reverse of the filter's own
        own_reverse = not self.rest_at_still or bool(found.inside.size) or (
            moving is not None and bool(np.any(moving)))
        lower = [min(-self.max_reverse if own_reverse else 0.0, float(rider[0])),
                 -self.max_turn_rate]
        upper = [self.max_speed, self.max_turn_rate]
        weights = [1.0 / self.max_speed**2, 1.0 / self.max_turn_rate**2]
        a, c = found.a, self.held_conditions(found, moving, self.rest_at_still)
        if found.inside.size:
            everywhere = np.asarray(points, float).reshape(-1, 2)
            r, normal, arm = found.inside_geometry
            # a point at the look-ahead point has no side (the footprint's always has one)
            ok = (r > 1e-6) | (self.footprint is not None)
            n = normal[ok]
            cut = np.broadcast_to(np.asarray(shrink, float), (len(everywhere),))[found.inside]
            # dr/dt = n . qdot - n_x v + arm omega >= eta1 (margin - r_lb)
            a = np.vstack([a, np.column_stack([-n[:, 0], arm[ok]])])
            retreat = self.alpha.eta1 * (self.barrier.margin - (r[ok] - cut[ok]))
            if velocities is not None:
                qdot = np.asarray(velocities, float).reshape(-1, 2)[found.inside][ok]
                retreat = retreat - np.einsum('ij,ij->i', n, qdot)
            c = np.concatenate([c, retreat])
        result = multi_barrier_filter(rider, a, c, weights=weights, lower=lower, upper=upper)
        if not result.feasible:
            result = self._least_violation(rider, a, c, weights, lower, upper)
        return result, found

    def _least_violation(self, rider: FloatArray, a: FloatArray, c: FloatArray,
                         weights: list[float], lower: list[float], upper: list[float]
                         ) -> MultiBarrierResult:
        """Return the fall-back when no command meets every condition (feasible False).

        Each condition a_j . t >= c_j is relaxed by the same slack s in the joystick's
        fractions of full scale, c_j - s ||a_j||_W, but never below min(c_j, 0): the chair
        never closes in on a hazard whose condition it misses (a_j . t >= 0 is dh_j/dt >= 0
        for a still hazard, the same rate as standing still for a moving one). Standing
        still meets every floor, so a slack exists; the least one is found exactly (the LP
        min s over (t, s), least_violation_filter: usually 1-3 QPs; a bisection of about 20
        QPs to a slack of 1e-6 before issue 23 item 7) and its QP solved, minimal
        in the rider's input. Surrounded by still hazards this is the stop; a hazard closing
        in from ahead makes it a retreat, where a stop would wait for it.
        """
        norm = np.hypot(a[:, 0] * self.max_speed, a[:, 1] * self.max_turn_rate)
        return least_violation_filter(rider, a, c, norm, np.minimum(c, 0.0), weights=weights,
                                      lower=lower, upper=upper)


#: The longest capture-to-capture interval taken for the scan rate [s] (ScanAssist.filter_shrink):
#: a longer one is a gap, not the rate.
MAX_SCAN_INTERVAL_S = 0.25
#: How many capture intervals the expected one is the longest of (a scan of every other frame
#: of a 30 Hz camera arrives 33 and 67 ms apart).
SCAN_INTERVALS_KEPT = 4
#: A remembered hazard point expires by time only after the camera moved this far [m] since
#: it was seen: about the chair's length, so a turn on the spot (the camera 0.5 m ahead of the
#: axle sweeps 0.8 m in a quarter turn) keeps what it saw beside it.
KEEP_DISTANCE_M = 1.0
#: ... and only while it is farther than this from the camera [m]: the chair's reach. A turn on
#: the spot sweeps the look-ahead point (0.5 m ahead of the axle) round a circle; a hazard
#: within the margin (at most 0.5 m) of that circle is at most 2 x 0.5 + 0.5 m from the camera.
#: Out of view within reach, a still hazard has nothing to expire for: it is forgotten only
#: when the scan sees through its place (issue 22: a low box the chair drove 1.5 m past, out of
#: view beside it for the 10 s of hazard_memory_time, was forgotten as the chair turned to it).
KEEP_RADIUS_M = 1.5
#: The most points the memory keeps (issue 24: a 20k-bin scan left 11k points and stalled
#: the scan mode): 2 cm cells of 160 m of wall; beyond it the nearest to the camera are kept.
MAX_REMEMBERED_POINTS = 4096


class HazardMemory:
    """Hazard points in the odometry frame: the newest scan, and what it cannot see.

    A scan sees only the camera's field of view; a chair that turns or passes a door frame
    brings hazards beside it that it saw a moment ago, and a drop-off edge it rolls up to
    leaves the view from below (the floor is visible only beyond `near`, about 1.08 m for a
    level camera 0.6 m up). Points of earlier scans are kept while the newest scan cannot see
    them: for `keep_s` [s] outside its field of view or beyond its max_range, for
    `keep_near_s` [s] inside the field of view but nearer than its near limit (below the
    view: the edge the chair is rolling up to); where the scan does see, it is the truth (a
    hazard that moved away is gone). Still hazards only: a moving one leaves a trail of old
    points behind it, hence the short keep_s. A point expires by time only once the camera has
    also moved KEEP_DISTANCE_M since it was seen (issue 22, finding 6): a chair that waits
    beside a post and then turns on the spot still knows the post (the floor and what stands
    on it do not move while the chair stands); and only once it lies beyond KEEP_RADIUS_M of
    the camera (the chair's reach in a turn on the spot): a still hazard beside the chair is
    kept until a scan sees through its place.
    """

    def __init__(self, keep_s: float = 2.0, keep_near_s: float = 10.0,
                 cell: float = 0.02) -> None:
        """Start empty; one point (the newest) is kept per `cell` x `cell` [m] square."""
        for name, value in (('keep_s', keep_s), ('keep_near_s', keep_near_s)):
            if not (np.isfinite(value) and value >= 0.0):
                raise ParameterError(name, f'must be finite and >= 0, got {value!r}')
        if not (np.isfinite(cell) and cell > 0.0):
            raise ParameterError('cell', f'must be finite and > 0, got {cell!r}')
        self.cell = float(cell)
        self.keep_s = float(keep_s)
        self.keep_near_s = float(keep_near_s)
        self._fresh = np.zeros((0, 2))
        self._fresh_cut = np.zeros((0, 2), dtype=bool)
        self._points = np.zeros((0, 2))
        self._times = np.zeros(0)
        self._newest = -math.inf            # the newest scan's capture [s]
        #: the camera's path length [m] so far, and at each point's sighting
        self._odometer = 0.0
        self._camera: tuple[float, float] | None = None
        self._seen_at = np.zeros(0)
        #: points left out by the MAX_REMEMBERED_POINTS cap so far
        self.dropped = 0

    def add_scan(self, t: float, camera: tuple[float, float, float], bearings: ArrayLike,
                 ranges: ArrayLike, range_min: float, range_max: float,
                 near: ArrayLike = 0.0) -> None:
        """Take a scan [rad, m] taken at t [s] from the camera pose (x, y, heading) [m, rad].

        -Inf (closer than range_min) is a hazard at range_min; +Inf and NaN add no point.
        near [m], per bearing or one for all: how near the scan sees the floor
        (HazardScanner.view_near); earlier points nearer than it are not cleared.
        """
        x, y, heading = camera
        if self._camera is not None:
            self._odometer += math.hypot(x - self._camera[0], y - self._camera[1])
        self._camera = (x, y)
        angle = np.asarray(bearings, float)
        r = np.asarray(ranges, float)
        r = np.where(r == -np.inf, range_min, r)
        seen = np.isfinite(r)
        fresh = np.column_stack([x + r[seen] * np.cos(heading + angle[seen]),
                                 y + r[seen] * np.sin(heading + angle[seen])])
        self._fresh_cut = view_cut(r)[seen]
        if self._points.size and angle.size:
            rel = self._points - np.array([x, y])
            bearing = np.arctan2(rel[:, 1], rel[:, 0]) - heading
            bearing = (bearing + np.pi) % (2.0 * np.pi) - np.pi
            distance = np.hypot(rel[:, 0], rel[:, 1])
            limits = np.broadcast_to(np.asarray(near, float), angle.shape)
            nearest_bin = nearest_index(angle, bearing)
            in_view = (bearing >= angle.min()) & (bearing <= angle.max())
            below = in_view & (distance < limits[nearest_bin])
            inside = in_view & ~below & (distance <= range_max)
            age = t - self._times
            unmoved = self._odometer - self._seen_at <= KEEP_DISTANCE_M
            within_reach = distance <= KEEP_RADIUS_M
            keep = ~inside & ((age <= self.keep_s) | (below & (age <= self.keep_near_s))
                              | unmoved | within_reach)
            self._points, self._times = self._points[keep], self._times[keep]
            self._seen_at = self._seen_at[keep]
        self._fresh = fresh
        self._newest = float(t)
        points = np.vstack([fresh, self._points])           # newest first
        times = np.concatenate([np.full(len(fresh), float(t)), self._times])
        seen_at = np.concatenate([np.full(len(fresh), self._odometer), self._seen_at])
        # one point per cell, the newest (a still wall seen in every frame stays one row)
        cells = np.floor(points / self.cell).astype(np.int64)
        # one integer per cell, ordered as the (x, y) cells are (|cell| < 2^31)
        key = cells[:, 0] * (1 << 32) + (cells[:, 1] + (1 << 31))
        _, first = np.unique(key, return_index=True)
        first.sort()
        if len(first) > MAX_REMEMBERED_POINTS:
            # the cap on the step's cost: the points nearest the camera are kept (a hazard
            # farther away is seen again before the chair can reach it, or not at all)
            rel = points[first] - np.array([x, y])
            nearest = np.argsort(np.hypot(rel[:, 0], rel[:, 1]), kind='stable')
            self.dropped += len(first) - MAX_REMEMBERED_POINTS
            first = np.sort(first[nearest[:MAX_REMEMBERED_POINTS]])
        self._points, self._times = points[first], times[first]
        self._seen_at = seen_at[first]

    def move(self, rotation: FloatArray, offset: FloatArray) -> None:
        """Move every point [m] by p -> rotation p + offset: the odometry frame changed.

        An odometry jump (a reset, a localisation correction) moves the frame, not the chair:
        each remembered hazard keeps its place relative to the chair, and the camera's path
        length does not count the jump.
        """
        self._points = self._points @ rotation.T + offset
        self._fresh = self._fresh @ rotation.T + offset
        if self._camera is not None:
            moved = rotation @ np.asarray(self._camera, float) + offset
            self._camera = (float(moved[0]), float(moved[1]))

    @property
    def fresh(self) -> FloatArray:
        """Return the newest scan's points [m], odometry frame, in bearing order."""
        return self._fresh

    @property
    def fresh_cut(self) -> NDArray[np.bool_]:
        """Return per fresh point (N, 2) whether the view may hide more of its hazard.

        Column 0 toward the lower bearing, 1 toward the higher (view_cut).
        """
        return self._fresh_cut

    def points(self, pose: tuple[float, float, float]) -> FloatArray:
        """Return the points [m] in the chair frame of pose (x, y, heading)."""
        return to_chair_frame(self._points, pose)

    @property
    def in_view(self) -> NDArray[np.bool_]:
        """Return which of points() the newest scan saw (the others it cannot see)."""
        seen: NDArray[np.bool_] = self._times == self._newest
        return seen

    def newest_points(self, pose: tuple[float, float, float]) -> FloatArray:
        """Return the newest scan's points only [m], chair frame.

        What Nav2's collision monitor acts on: its sources' latest data, no memory.
        """
        return to_chair_frame(self._fresh, pose)


def view_cut(ranges: ArrayLike) -> NDArray[np.bool_]:
    """Return per bin (N, 2) whether the scan may hide what lies beyond it, each side [m].

    Column 0 toward the lower bearing, column 1 toward the higher. A side is cut where the
    neighbouring bin is outside the field of view (the first and the last bin), has no valid
    depth (NaN: anything may stand there) or is nearer (-Inf or a smaller range: a nearer
    hazard occludes). +Inf (the floor seen clear) and a farther range do not cut: the hazard
    ends there. The tracker (core/tracks.py) takes no measurement from a cluster whose
    nearest point lies at a cut end.
    """
    r = np.asarray(ranges, float)
    if not r.size:
        return np.zeros((0, 2), dtype=bool)
    with np.errstate(invalid='ignore'):
        lower = np.concatenate([[True], np.isnan(r[:-1]) | (r[:-1] < r[1:])])
        higher = np.concatenate([np.isnan(r[1:]) | (r[1:] < r[:-1]), [True]])
    cut: NDArray[np.bool_] = np.column_stack([lower, higher])
    return cut


def nearest_index(values: ArrayLike, queries: ArrayLike) -> NDArray[np.intp]:
    """Return, per query, the index of the nearest of values (any order): O((N + M) log N)."""
    v = np.asarray(values, float)
    q = np.asarray(queries, float)
    order = np.argsort(v, kind='stable')
    ordered = v[order]
    right = np.clip(np.searchsorted(ordered, q), 0, len(v) - 1)
    left = np.clip(right - 1, 0, len(v) - 1)
    nearer_left = np.abs(q - ordered[left]) <= np.abs(ordered[right] - q)
    out: NDArray[np.intp] = order[np.where(nearer_left, left, right)]
    return out


class YawQuaternion(NamedTuple):
    """A rotation about z as a geometry_msgs/Quaternion holds it (REP 103)."""

    x: float
    y: float
    z: float
    w: float


def yaw_quaternion(heading: float) -> YawQuaternion:
    """Return the quaternion of a yaw heading [rad] (CCW about z)."""
    return YawQuaternion(0.0, 0.0, math.sin(heading / 2.0), math.cos(heading / 2.0))


def message_heading(heading: float) -> float:
    """Return the heading [rad] a node reads from an Odometry message carrying heading.

    heading_of(yaw_quaternion(heading)): equal to heading within float rounding; a
    simulation hands the node this value so that a replay of its bag, which reads the
    quaternion, computes exactly what the live run computed.
    """
    return heading_of(yaw_quaternion(heading))


def heading_of(orientation: Any) -> float:
    """Return the yaw [rad] of a quaternion (x, y, z, w attributes; REP 103: CCW about z)."""
    q = orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def to_chair_frame(points: ArrayLike, pose: tuple[float, float, float],
                   vectors: bool = False) -> FloatArray:
    """Return odometry-frame points (K, 2) [m] in the chair frame of pose (x, y, heading).

    vectors: rotate only (velocities [m/s], no translation).
    """
    x, y, heading = pose
    c, s = math.cos(heading), math.sin(heading)
    rel = np.asarray(points, float).reshape(-1, 2)
    if not vectors:
        rel = rel - np.array([x, y])
    out: FloatArray = np.column_stack([c * rel[:, 0] + s * rel[:, 1],
                                       -s * rel[:, 0] + c * rel[:, 1]])
    return out


def unicycle_step(pose: tuple[float, float, float], v: float, omega: float, dt: float
                  ) -> tuple[float, float, float]:
    """Return the pose (x, y, heading) [m, rad] after dt [s] at (v [m/s], omega [rad/s])."""
    x, y, theta = pose
    if abs(omega) < 1e-9:
        return x + v * dt * math.cos(theta), y + v * dt * math.sin(theta), theta
    new = theta + omega * dt
    return (x + v / omega * (math.sin(new) - math.sin(theta)),
            y - v / omega * (math.cos(new) - math.cos(theta)), new)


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


def travel_to_margin(points: ArrayLike, lookahead: float, margin: float) -> float:
    """Return the straight travel [m] of the look-ahead point until its margin disc meets one.

    The disc has radius margin [m]; points: hazards in the chair frame [m] (x ahead of the
    axle, y left); the look-ahead point is (lookahead, 0). A point q = p - (lookahead, 0)
    ahead of it (q_x > 0) within the margin of the travel line (|q_y| <= margin) is met
    after q_x - sqrt(margin^2 - q_y^2): negative when it is already inside the disc. +Inf
    when no point lies on the way.
    """
    pts = np.asarray(points, float).reshape(-1, 2)
    qx, qy = pts[:, 0] - lookahead, pts[:, 1]
    ahead = (qx > 0.0) & (np.abs(qy) <= margin)
    if not np.any(ahead):
        return math.inf
    return float(np.min(qx[ahead] - np.sqrt(margin * margin - qy[ahead] ** 2)))


class ScanAssist:
    """The scan mode's filter: HazardMemory of the hazard scans, TwoInputAssist on its points.

    The one implementation of the scan mode: the assist node (core/logic.py, mode 'scan') and
    the 2-D simulation (sim/closed_loop_2d.py) both take scans and ask for commands here.
    Poses are the chair's axle (x, y, heading) [m, rad] in the odometry frame; the camera is
    the look-ahead point, `assist.lookahead` ahead of it.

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
        self.scan_time = -math.inf              # the newest scan's capture [s]
        self._intervals: deque[float] = deque(maxlen=SCAN_INTERVALS_KEPT)
        self.first_age = math.nan               # the newest scan's age at its first command [s]

    def add_scan(self, t: float, pose: tuple[float, float, float], bearings: ArrayLike,
                 ranges: ArrayLike, range_min: float, range_max: float,
                 near: ArrayLike = 0.0) -> None:
        """Take a scan taken at t [s] with the chair at pose (HazardMemory.add_scan).

        The tracker (if any) takes the scan's points too.
        """
        x, y, heading = pose
        lookahead = self.assist.lookahead
        camera = (x + lookahead * math.cos(heading), y + lookahead * math.sin(heading))
        self.memory.add_scan(t, (camera[0], camera[1], heading), bearings, ranges, range_min,
                             range_max, near)
        interval = float(t) - self.scan_time
        # a gap (a dropped frame, a restart) is not the rate: the age itself then counts
        self._intervals.append(interval if 0.0 < interval <= MAX_SCAN_INTERVAL_S else 0.0)
        self.scan_time = float(t)
        self.first_age = math.nan
        if self.tracker is not None:
            self.tracker.update(t, self.memory.fresh, camera, self.memory.fresh_cut)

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
        if self.tracker is not None:
            self.tracker.move(rotation, offset)

    def reset(self, memory: HazardMemory, tracker: HazardTracker | None) -> None:
        """Start afresh with an empty memory and tracker (a new time base)."""
        self.memory, self.tracker, self.scan_time = memory, tracker, -math.inf
        self.first_age = math.nan
        self._intervals.clear()

    @property
    def scan_interval(self) -> float:
        """Return the longest of the SCAN_INTERVALS_KEPT newest capture intervals [s] (0: none)."""
        return max(self._intervals, default=0.0)

    @property
    def remembered_shrink(self) -> float:
        """Return delta + cbar bound_horizon [m]: a remembered point's lowering (class doc)."""
        return self.range_error_bound + self.closing_speed * self.bound_horizon

    def filter_shrink(self, t: float) -> float:
        """Return the lowering of every range the filter uses at t [s] (class docstring) [m].

        delta + cbar (max(age, expected) + bound_horizon), for the points the newest scan
        saw: the age is held at the one the newest scan will have when the next is due
        (expected = its age at its first command + the longest of the SCAN_INTERVALS_KEPT
        newest capture intervals), and the command acts for bound_horizon after it
        (actuation delay and hold). A steady lowering between scans: one that grew with the
        age made the barrier a saw-tooth of cbar x the scan period, which a chair resting at
        a wall followed back and forth (201 mm of reverse at door-080's far wall with eta1
        2 /s); and the filter rests where the command limit (ScanMode.limit, planned over the
        same horizon) keeps the chair still.
        """
        return self.held_shrink(t) + self.closing_speed * self.bound_horizon

    def held_shrink(self, t: float) -> float:
        """Return delta + cbar max(age, expected) [m]: filter_shrink without the horizon.

        The command limit's lowering of what the newest scan saw (it plans the horizon
        itself): steady between scans as the filter's, so the limit does not follow the
        age's saw-tooth (a chair stopping at a wall went 0.08 m/s -> 0 -> 0.07 m/s at the
        camera's rate); it is the true bound delta + cbar age lowered further while the scan
        is not late, so the limit stays as safe.
        """
        age = t - self.scan_time
        if not math.isfinite(age):
            return self.range_error_bound
        age = max(age, 0.0)
        if math.isnan(self.first_age):
            self.first_age = age
        expected = self.first_age + self.scan_interval
        return self.range_error_bound + self.closing_speed * max(age, expected)

    def command(self, pose: tuple[float, float, float], v_h: float, omega_h: float,
                t: float = math.nan) -> ScanCommand:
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
        in_view = self.memory.in_view
        seen_shrink = self.filter_shrink(t)
        shrink = np.where(in_view, seen_shrink, self.remembered_shrink)
        moving, velocities = (self.tracker.moving(t) if self.tracker is not None
                              and math.isfinite(t) else (np.zeros((0, 2)), np.zeros((0, 2))))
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
            shrink = np.concatenate([shrink, np.full(len(near), seen_shrink)])
            result, found = self.assist.filter(
                points, [v_h, omega_h],
                np.vstack([np.zeros((len(points) - len(near), 2)), closing[:, None] * n]),
                np.concatenate([np.full(len(points) - len(near), self.assist.error_weight),
                                kappa]), shrink)
        else:
            result, found = self.assist.filter(points, [v_h, omega_h], shrink=shrink)
        v, omega = float(result.total[0]), float(result.total[1])
        # the command limit plans cbar over its own horizon: the held age of what is in view,
        # nothing for what the scan cannot see (as the filter's bound above)
        travel = min(self.assist.travel(points[in_view]) - self.held_shrink(t),
                     self.assist.travel(points[~in_view]) - self.range_error_bound)
        return ScanCommand(v, omega, bool(result.feasible), bool(result.intervening),
                           int(found.index.size), int(found.inside.size), found.min_h,
                           len(moving), travel)


__all__ = ['FULL_SPEED_MPS', 'HazardMemory', 'ScanAssist',
           'ScanCommand', 'SectorConstraints', 'TwoInputAssist', 'WHILL_TURN_RATE_LIMIT',
           'YawQuaternion', 'heading_of', 'message_heading', 'to_chair_frame',
           'travel_to_margin', 'unicycle_step', 'yaw_quaternion']
