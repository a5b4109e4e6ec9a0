# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The chair's footprint: a convex polygon in base_link and a hazard point's distance to it.

Issue 23 item 2. The scan mode's barrier of a hazard point q (chair frame: x ahead of the
drive axle, y left) is h(d(q)) with d the signed distance from q to the footprint F (positive
outside, the barrier (4.79) of the range d). Why a polygon's signed distance, not discs or a
capsule: for a convex F it is exact (no body point is left outside the protected set, and no
floor is given away as a disc cover's bulges or a capsule's rounded ends give it away: a
capsule of the 0.985 x 0.554 m outline is 0.14 m too long at each corner diagonal, so a 0.80
m door would be closed to it), and it is C^1 outside F, where the barrier lives (the
distance to a convex set is C^1 outside it), so the ISCSf rows (4.74)-(4.75) have one
well-defined gradient per point. Discs would need one row per disc and point.

The rows. In the chair frame a still world point moves at dq/dt = (-v + omega q_y,
-omega q_x) under the chair's (v, omega); with p the nearest footprint point and n = dd/dq
the outward unit normal (q = p + d n),

    dd/dt = -n_x v + (n_x p_y - n_y p_x) omega + n . qdot

(qdot the hazard's own velocity in the chair frame; n x (q - p) = 0 puts p for q in the
arm). A footprint shrunk to the look-ahead point P = (L, 0) gives -(n_x v + L n_y omega):
the point barrier of core/unicycle.py.

The default is the WHILL Model CR's outline: 0.985 m long and 0.554 m wide (WHILL Model CR
specifications: overall length 985 mm, width 554 mm), the drive axle (base_link) 0.3 m behind
the body's centre (WHILL's ros2_whill whill_description/urdf/whill_model_cr2.urdf:
base_floor, a 0.985 m long box, 0.3 m ahead of base_link). Nav2 declares a footprint as
the string "[[x, y], ...]" in the robot's base frame; FOOTPRINT_FORMAT reads it so.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import json
import math
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ParameterError

FloatArray = NDArray[np.float64]

#: WHILL Model CR: overall length and width [m] (module docstring).
WHILL_LENGTH_M = 0.985
WHILL_WIDTH_M = 0.554
#: The body's centre ahead of the drive axle (base_link) [m] (whill_model_cr2.urdf).
WHILL_CENTRE_AHEAD_M = 0.3
#: The outline as Nav2's footprint string (counter-clockwise from the front left corner).
WHILL_FOOTPRINT = json.dumps([
    [round(x, 4), round(y, 4)] for x, y in (
        (WHILL_CENTRE_AHEAD_M + WHILL_LENGTH_M / 2, WHILL_WIDTH_M / 2),
        (WHILL_CENTRE_AHEAD_M - WHILL_LENGTH_M / 2, WHILL_WIDTH_M / 2),
        (WHILL_CENTRE_AHEAD_M - WHILL_LENGTH_M / 2, -WHILL_WIDTH_M / 2),
        (WHILL_CENTRE_AHEAD_M + WHILL_LENGTH_M / 2, -WHILL_WIDTH_M / 2))])
#: How the footprint parameter is written.
FOOTPRINT_FORMAT = ('a convex polygon "[[x, y], [x, y], [x, y], ...]" in base_link [m] '
                    "(Nav2's footprint), at least 3 corners")
#: Newton iterations of Footprint.travel (monotone on the convex distance: module docstring).
TRAVEL_ITERATIONS = 40


@functools.cache
def _kernels() -> ModuleType:
    """Return core/footprint_kernels.py, imported (and so compiled) at the first distance."""
    from zcbf_assist.core import footprint_kernels
    return footprint_kernels


@dataclass(frozen=True)
class FootprintDistance:
    """Signed distances of hazard points to the footprint and what their rows need.

    Attributes (K points): distance (K,) [m], positive outside; normal (K, 2), the outward
    unit normal dd/dq; witness (K, 2) [m], the nearest footprint point; arm (K,) [m],
    n_x p_y - n_y p_x, the rate of d per rad/s of the chair's turn (module docstring).
    """

    distance: FloatArray
    normal: FloatArray
    witness: FloatArray
    arm: FloatArray


class Footprint:
    """A convex polygon in base_link [m]; distances of chair-frame points to it."""

    def __init__(self, corners: ArrayLike, key: str = 'footprint') -> None:
        """Take the corners (N >= 3, either winding); ParameterError names `key`.

        Refused: fewer than 3 corners, a non-finite coordinate, repeated corners, an area
        under 1 cm^2, a polygon that is not convex (its convex hull is what the barrier
        needs: give it) or does not contain the drive axle's centre (0, 0).
        """
        try:
            pts = np.asarray(corners, float)
        except (TypeError, ValueError) as error:
            raise ParameterError(key, f'must be {FOOTPRINT_FORMAT}: {error}') from None
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise ParameterError(key, f'must be {FOOTPRINT_FORMAT}, got shape {pts.shape}')
        if not np.all(np.isfinite(pts)):
            raise ParameterError(key, 'corners must be finite')
        edges = np.roll(pts, -1, axis=0) - pts
        if np.any(np.hypot(edges[:, 0], edges[:, 1]) < 1e-6):
            raise ParameterError(key, 'has repeated corners')
        area = 0.5 * float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1)
                                  - np.roll(pts[:, 0], -1) * pts[:, 1]))
        if abs(area) < 1e-4:
            raise ParameterError(key, f'encloses {abs(area):.2g} m^2: not a body')
        if area < 0.0:                          # clockwise: make it counter-clockwise
            pts = pts[::-1].copy()
            edges = np.roll(pts, -1, axis=0) - pts
        turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
        if np.any(turns < -1e-12):
            raise ParameterError(key, 'must be convex (the signed distance the barrier uses '
                                      'is C^1 outside a convex body only): give its convex '
                                      'hull')
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        self.corners: FloatArray = pts
        self._edges: FloatArray = edges
        self._length2: FloatArray = lengths * lengths
        #: outward unit normals of the edges (counter-clockwise: the edge turned right)
        self.normals: FloatArray = np.column_stack([edges[:, 1], -edges[:, 0]]) / lengths[:, None]
        # (0, 0) past an edge's line: outside (the distance's own test, without compiling it)
        if np.any(np.einsum('ij,ij->i', -pts, self.normals) > 0.0):
            raise ParameterError(key, 'must contain base_link (0, 0), the drive axle')

    @classmethod
    def parse(cls, text: str, key: str = 'footprint') -> Footprint:
        """Return the footprint of Nav2's string form (FOOTPRINT_FORMAT)."""
        try:
            corners = json.loads(text)
        except json.JSONDecodeError as error:
            raise ParameterError(key, f'must be {FOOTPRINT_FORMAT}: {error.msg} at character '
                                      f'{error.pos} of {text!r}') from None
        return cls(corners, key)

    @property
    def front(self) -> float:
        """Return the footprint's front, its largest x [m]."""
        return float(np.max(self.corners[:, 0]))

    def distance(self, points: ArrayLike) -> FootprintDistance:
        """Return the signed distance of points (K, 2) [m, chair frame] and their normals.

        Outside: d = |q - p| with p the nearest boundary point and n = (q - p)/d. Inside (d
        <= 0): -(distance to the boundary), n the outward normal of the nearest edge. On the
        boundary the edge's normal.
        """
        q = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        kernel = _kernels().polygon_distance
        d, normal, witness, arm = kernel(q, self.corners, self._edges, self._length2,
                                         self.normals)
        return FootprintDistance(d, normal, witness, arm)

    def travel(self, points: ArrayLike, clearance: float) -> float:
        """Return how far [m] the chair may drive straight ahead before a point is at clearance.

        The footprint translated by s along x is at distance f(s) = d(q - (s, 0)) from q:
        convex in s (the distance to a translated convex body), so Newton's steps on
        f(s) = clearance from s = 0 stay short of the first root and converge to it. Only
        points within the body's lateral extent count: driving straight on meets them (the
        look-ahead point's margin disc sweeps about the same strip: travel_to_margin); one
        already within clearance counts f(0) - clearance (<= 0, the command limit's
        retreat), one inside the body itself 0 (no place to retreat from: ScanAssist stops
        the chair for it). A point beside that extent is passed at its lateral gap and never
        met: the filter's rows slow the chair for it, the limit does not back the chair away
        from a wall it drives along. +Inf when no point is on the way.
        """
        q = np.asarray(points, float).reshape(-1, 2)
        q = q[(q[:, 1] >= self.corners[:, 1].min()) & (q[:, 1] <= self.corners[:, 1].max())]
        if not len(q):
            return math.inf
        found = self.distance(q)
        f, nx = found.distance - clearance, found.normal[:, 0]
        inside = (f <= 0.0) & (nx > 0.0)
        # inside the body itself: 0, no closing in and no retreat (TwoInputAssist's rows)
        held = np.where(found.distance < 0.0, 0.0, f)
        best = float(np.min(held[inside])) if np.any(inside) else math.inf
        live = (f > 0.0) & (nx > 1e-9)
        s = np.zeros(int(np.count_nonzero(live)))
        q = q[live]
        f, nx = f[live], nx[live]
        for _ in range(TRAVEL_ITERATIONS):
            if not len(s):
                break
            s = s + f / nx
            step = self.distance(q - np.column_stack([s, np.zeros_like(s)]))
            f, nx = step.distance - clearance, step.normal[:, 0]
            done = f < 1e-9
            if np.any(done):
                best = min(best, float(np.min(s[done])))
            keep = ~done & (nx > 1e-9)
            s, q, f, nx = s[keep], q[keep], f[keep], nx[keep]
        if len(s):                     # not converged: Newton's iterate is short of the root
            best = min(best, float(np.min(s)))
        return best

    def inflated(self, clearance: float, arc_points: int = 4) -> FloatArray:
        """Return the outline (M, 2) [m] of the body grown by clearance, counter-clockwise.

        Every edge moved out by clearance along its normal, each corner rounded by an arc of
        arc_points + 1 points: the boundary of the set the barrier keeps hazards out of.
        """
        out = []
        normals = self.normals
        for k, corner in enumerate(self.corners):
            before, after = normals[k - 1], normals[k]
            start = math.atan2(before[1], before[0])
            sweep = (math.atan2(after[1], after[0]) - start) % (2.0 * math.pi)
            for angle in start + sweep * np.linspace(0.0, 1.0, arc_points + 1):
                out.append(corner + clearance * np.array([math.cos(angle), math.sin(angle)]))
        return np.array(out)

    def placed(self, pose: tuple[float, float, float]) -> FloatArray:
        """Return the corners (N, 2) [m] in the odometry frame with the axle at pose."""
        x, y, heading = pose
        c, s = math.cos(heading), math.sin(heading)
        return np.column_stack([x + c * self.corners[:, 0] - s * self.corners[:, 1],
                                y + s * self.corners[:, 0] + c * self.corners[:, 1]])


__all__ = ['FOOTPRINT_FORMAT', 'Footprint', 'FootprintDistance', 'WHILL_CENTRE_AHEAD_M',
           'WHILL_FOOTPRINT', 'WHILL_LENGTH_M', 'WHILL_WIDTH_M']
