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
        inside_geometry: the inside hazards' (distance [m], normal, arm [m]) for the retreat
            rows: geometry(), with the look-ahead point's direction inside the body itself
            (_retreat_geometry).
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
    #: alpha of a point moving toward the chair (n . qdot < 0); None: alpha. Each condition
    #: may have its own class-K function: h_i >= 0 stays invariant under either (the
    #: larger bounds the decay), and the smaller makes the chair give way to an approach it
    #: cannot outrun sooner (AssistParams.approach_eta1)
    approach_alpha: QuadraticClassK | None = None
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
        return self._lookahead_geometry(points)

    def _lookahead_geometry(self, points: FloatArray
                            ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return |q - P| [m], its unit normal and the turn arm -lookahead n_y [m] (geometry)."""
        offset = points - np.array([self.lookahead, 0.0])
        distance = np.hypot(offset[:, 0], offset[:, 1])
        normal = np.divide(offset, distance[:, None], out=np.tile([1.0, 0.0], (len(offset), 1)),
                           where=distance[:, None] > 1e-9)
        return distance, normal, -self.lookahead * normal[:, 1]

    def _retreat_geometry(self, points: FloatArray, distance: FloatArray, normal: FloatArray,
                          arm: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return the retreat rows' (distance [m], normal, arm [m]) of hazards inside the margin.

        A point inside the body itself (the footprint's signed distance < 0) keeps its
        distance but takes the look-ahead point's direction, and its row asks only that the
        camera does not close in on it (filter). The nearest edge's normal is no direction to
        leave by from inside: the D435i's minimum depth (0.28 m) ends inside the WHILL's
        outline (its front 0.2925 m ahead of the camera), so what a scan reads as closer than
        range_min (-Inf: under the minimum depth, or a drop-off nearer than the floor in
        view) lies inside the body near its front, often nearer a side; the side's normal
        asked only for a turn, the two sides' retreats cancelled, and the chair drove on at
        the rider's speed (1-D campaign case 166). Nor is a retreat at eta1 (clearance - d)
        right: such a point is no measured place, and beside a visible drop-off 1 m to the
        left the chair reversed at 0.4 m/s for 12 s into the wall behind it.
        """
        if self.footprint is None or not np.any(distance < 0.0):
            return distance, normal, arm
        within = distance < 0.0
        normal, arm = normal.copy(), arm.copy()
        _, normal[within], arm[within] = self._lookahead_geometry(points[within])
        return distance, normal, arm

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
        closing = np.einsum('ij,ij->i', n, qdot[keep])
        moving = slope * closing
        kappa = self.error_weight if error_weights is None else \
            np.broadcast_to(np.asarray(error_weights, float), (len(q),))[keep]
        alpha = np.asarray(self.alpha(h), float)
        if self.approach_alpha is not None:
            alpha = np.where(closing < 0.0, np.asarray(self.approach_alpha(h), float), alpha)
        c = (-alpha + np.asarray(self.beta(h), float)
             + kappa * slope * slope - moving)
        return SectorConstraints(a=a, c=c, h=h, index=keep.astype(np.int64),
                                 inside=inside.astype(np.int64),
                                 min_h=float(np.min(h_all)) if h_all.size else math.inf,
                                 inside_geometry=self._retreat_geometry(
                                     q[inside], distance[inside], normal[inside], arm[inside]))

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
        # (inside the body itself a point asks for no retreat: _retreat_geometry)
        retreating = found.inside.size if self.footprint is None else \
            int(np.count_nonzero(found.inside_geometry[0] >= 0.0))
        own_reverse = not self.rest_at_still or bool(retreating) or (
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
            # dr/dt = n . qdot - n_x v + arm omega >= eta1 (margin - r_lb); inside the body
            # itself (_retreat_geometry) >= 0: no closing in, and no retreat of the filter's own
            a = np.vstack([a, np.column_stack([-n[:, 0], arm[ok]])])
            retreat = self.alpha.eta1 * (self.barrier.margin - (r[ok] - cut[ok]))
            if self.footprint is not None:
                retreat = np.where(r[ok] < 0.0, 0.0, retreat)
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


def mounted_pose(pose: tuple[float, float, float], mounting: tuple[float, float, float]
                 ) -> tuple[float, float, float]:
    """Return a sensor's place and heading (x, y [m], heading [rad]) in the odometry frame.

    pose: the chair's axle (x, y, heading); mounting: the sensor in base_link (x ahead, y
    left [m], yaw [rad]): the planar part of its static transform.
    """
    x, y, heading = pose
    mx, my, myaw = mounting
    c, s = math.cos(heading), math.sin(heading)
    return (x + c * mx - s * my, y + s * mx + c * my, heading + myaw)


def unicycle_step(pose: tuple[float, float, float], v: float, omega: float, dt: float
                  ) -> tuple[float, float, float]:
    """Return the pose (x, y, heading) [m, rad] after dt [s] at (v [m/s], omega [rad/s])."""
    x, y, theta = pose
    if abs(omega) < 1e-9:
        return x + v * dt * math.cos(theta), y + v * dt * math.sin(theta), theta
    new = theta + omega * dt
    return (x + v / omega * (math.sin(new) - math.sin(theta)),
            y - v / omega * (math.cos(new) - math.cos(theta)), new)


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



__all__ = ['FULL_SPEED_MPS', 'SectorConstraints', 'TwoInputAssist', 'WHILL_TURN_RATE_LIMIT',
           'YawQuaternion', 'heading_of', 'message_heading', 'mounted_pose', 'to_chair_frame',
           'travel_to_margin', 'unicycle_step', 'yaw_quaternion']
