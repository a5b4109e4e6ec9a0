# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A 2-D world of vertical faces and drop-offs, its depth image and its true clearance.

Issue 14 item 4. The world frame: x, y on the floor (y left), theta counter-clockwise. Walls,
box sides and door frames are vertical faces (a floor segment and a height band); a person is
a small box that moves on a straight line; a drop-off is a line on the floor beyond which the
ground lies lower. The simulated D435i (sim/camera.py) looks along the chair's heading from
its mounting above the look-ahead point; each pixel's ray is intersected with every face
(its planar direction does not depend on the depth, so the hit is a 2-D line intersection,
then the height band is checked at that depth), with the floor and the lower ground beyond a
drop-off behind them; the camera's noise and holes are added as for the 1-D scenes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.sim.camera import SimulatedD435i

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Face:
    """A vertical face over the floor segment (x0, y0)-(x1, y1) [m], from bottom to top [m]."""

    x0: float
    y0: float
    x1: float
    y1: float
    bottom: float = 0.0
    top: float = 1.8


@dataclass(frozen=True)
class Mover:
    """A box (width x depth [m], height [m]) centred at p0 + velocity (t - t0), t0 <= t <= t1.

    Before t0 it stands at p0, after t1 where it got to.
    """

    x0: float
    y0: float
    vx: float = 0.0
    vy: float = 0.0
    t0: float = 0.0
    t1: float = math.inf
    width: float = 0.45
    depth: float = 0.3
    height: float = 1.7

    def centre(self, t: float) -> tuple[float, float]:
        """Return the centre [m] at time t [s]."""
        s = min(max(t, self.t0), self.t1) - self.t0
        return self.x0 + self.vx * s, self.y0 + self.vy * s

    def velocity(self, t: float) -> tuple[float, float]:
        """Return the velocity [m/s] at time t [s]."""
        moving = self.t0 <= t < self.t1
        return (self.vx, self.vy) if moving else (0.0, 0.0)

    def faces(self, t: float) -> list[Face]:
        """Return the four sides at time t (axis-aligned)."""
        cx, cy = self.centre(t)
        return box_faces(cx, cy, self.depth, self.width, 0.0, self.height)


@dataclass(frozen=True)
class Dropoff:
    """A drop-off: the floor ends on the line (x0, y0)-(x1, y1) [m].

    On the line's left side (seen from the first point towards the second) the ground lies
    `depth` [m] lower; `dark`: the lower ground returns no depth (a dark stairwell, water).
    """

    x0: float
    y0: float
    x1: float
    y1: float
    depth: float = 0.2
    dark: bool = False

    def beyond(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """Return where the floor points (x, y) lie on the lower side."""
        ex, ey = self.x1 - self.x0, self.y1 - self.y0
        return np.asarray(ex * (y - self.y0) - ey * (x - self.x0) > 0.0)


def box_faces(cx: float, cy: float, length: float, width: float, yaw: float = 0.0,
              height: float = 1.0) -> list[Face]:
    """Return the four sides of a box centred (cx, cy), length along yaw [rad], width across."""
    c, s = math.cos(yaw), math.sin(yaw)
    half = [(length / 2, width / 2), (-length / 2, width / 2), (-length / 2, -width / 2),
            (length / 2, -width / 2)]
    corners = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in half]
    return [Face(*corners[k], *corners[(k + 1) % 4], 0.0, height) for k in range(4)]


#: Sides of the polygon a round pole is drawn as: an octagon's faces are within 1 - cos(22.5
#: deg) = 7.6 % of the radius of the circle (0.9 mm for a 2.5 cm table leg).
POLE_SIDES = 8


def pole_faces(cx: float, cy: float, radius: float, height: float = 1.0,
               bottom: float = 0.0) -> list[Face]:
    """Return the faces of a round pole of radius [m] centred (cx, cy): POLE_SIDES of them.

    The polygon's corners lie on the circle, so every face is inside it by at most 7.6 % of
    the radius: the simulated camera and the body clearance see the pole a little thinner.
    """
    angles = [2.0 * math.pi * k / POLE_SIDES for k in range(POLE_SIDES)]
    corners = [(cx + radius * math.cos(a), cy + radius * math.sin(a)) for a in angles]
    return [Face(*corners[k], *corners[(k + 1) % POLE_SIDES], bottom, height)
            for k in range(POLE_SIDES)]


def table_faces(cx: float, cy: float, length: float, width: float, yaw: float = 0.0,
                height: float = 0.72, top: float = 0.04, leg_radius: float = 0.0125
                ) -> list[Face]:
    """Return a table: its top's four edges (height - top to height [m]) and four round legs.

    The legs stand at the corners, inset by their radius; between them, below the top, the
    floor is open (a camera sees through under the table, a chair's body does not pass).
    """
    edges = [Face(f.x0, f.y0, f.x1, f.y1, height - top, height)
             for f in box_faces(cx, cy, length, width, yaw, height)]
    c, s = math.cos(yaw), math.sin(yaw)
    legs: list[Face] = []
    for u, v in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        du, dv = u * (length / 2 - leg_radius), v * (width / 2 - leg_radius)
        legs += pole_faces(cx + c * du - s * dv, cy + s * du + c * dv, leg_radius,
                           height - top)
    return edges + legs


@dataclass(frozen=True)
class World:
    """Faces, movers and drop-offs."""

    faces: tuple[Face, ...] = ()
    movers: tuple[Mover, ...] = ()
    dropoffs: tuple[Dropoff, ...] = ()

    def faces_at(self, t: float) -> list[Face]:
        """Return every face at time t [s]."""
        out = list(self.faces)
        for mover in self.movers:
            out += mover.faces(t)
        return out

    @cached_property
    def _still_segments(self) -> FloatArray:
        return _segments(list(self.faces))

    def segments_at(self, t: float) -> FloatArray:
        """Return faces_at(t) as rows (x0, y0, x1, y1, bottom, top) [m], in its order."""
        if not self.movers:
            return self._still_segments
        moving = [face for mover in self.movers for face in mover.faces(t)]
        return np.vstack([self._still_segments, _segments(moving)])


def _segments(faces: list[Face]) -> FloatArray:
    return np.array([[f.x0, f.y0, f.x1, f.y1, f.bottom, f.top] for f in faces],
                    dtype=float).reshape(-1, 6)


class WorldCamera:
    """The simulated D435i `offset` [m] ahead of the chair's axle, looking along its heading."""

    def __init__(self, camera: SimulatedD435i, offset: float) -> None:
        """Precompute each pixel's planar direction (forward, left) and length per metre."""
        self.camera = camera
        self.offset = float(offset)
        forward, right, drop = (np.asarray(a, float) for a in camera.rays)
        self._planar = np.hypot(forward, right)                  # planar metres per Z
        safe = np.where(self._planar > 0.0, self._planar, 1.0)
        self._dirs = np.stack([forward / safe, -right / safe], axis=-1)
        self._drop = drop
        # a level camera (pitch and roll 0): every pixel of a column has the same planar
        # direction, so a face is met per column and only the height check is per pixel
        self.level = bool(np.allclose(self._dirs, self._dirs[:1]) and
                          np.allclose(self._planar, self._planar[:1]))

    def _faces_by_column(self, segments: FloatArray, centre: tuple[float, float],
                         ux: FloatArray, uy: FloatArray, z: FloatArray) -> FloatArray:
        """Return z with each face's hits (the per-pixel loop's result for a level camera)."""
        planar = self._planar[0]
        drop = self._drop
        height = self.camera.params.camera_height
        for x0, y0, x1, y1, bottom, top in segments:
            ex, ey = x1 - x0, y1 - y0
            denom = ux * ey - uy * ex
            ax, ay = x0 - centre[0], y0 - centre[1]
            along = (ax * ey - ay * ex) / denom
            w = (ax * uy - ay * ux) / denom
            valid = (np.abs(denom) > 1e-12) & (along > 0.0) & (w >= 0.0) & (w <= 1.0)
            columns = np.flatnonzero(valid)
            if not columns.size:
                continue
            # only the columns the face spans (most faces span a few)
            hit_z = along[columns] / planar[columns]
            seen = height - hit_z * drop[:, columns]
            block = z[:, columns]
            hit = (seen >= bottom) & (seen <= top) & (hit_z < block)
            z[:, columns] = np.where(hit, hit_z, block)
        return z

    def true_depth(self, world: World, pose: tuple[float, float, float], t: float,
                   per_pixel: bool = False) -> NDArray[np.float32]:
        """Return the true depth Z [m] of every pixel (inf: nothing within reach).

        A level camera meets each face per column (the same result, about 3x faster);
        per_pixel forces the general per-pixel intersection.
        """
        p = self.camera.params
        x, y, theta = pose
        cx, cy = x + self.offset * math.cos(theta), y + self.offset * math.sin(theta)
        c, s = math.cos(theta), math.sin(theta)
        ux = c * self._dirs[..., 0] - s * self._dirs[..., 1]
        uy = s * self._dirs[..., 0] + c * self._dirs[..., 1]
        height = p.camera_height
        with np.errstate(divide='ignore', invalid='ignore'):
            z = np.where(self._drop > 0, height / self._drop, np.inf)
            for drop in world.dropoffs:
                reach = z * self._planar
                beyond = drop.beyond(cx + reach * ux, cy + reach * uy)
                lower = np.where((self._drop > 0) & (not drop.dark),
                                 (height + drop.depth) / self._drop, np.inf)
                z = np.where(beyond & (self._drop > 0), lower, z)
            if self.level and not per_pixel:
                return self._faces_by_column(world.segments_at(t), (cx, cy), ux[0], uy[0],
                                             z).astype(np.float32)
            for x0, y0, x1, y1, bottom, top in world.segments_at(t):
                ex, ey = x1 - x0, y1 - y0
                denom = ux * ey - uy * ex
                ax, ay = x0 - cx, y0 - cy
                along = (ax * ey - ay * ex) / denom             # planar distance on the ray
                w = (ax * uy - ay * ux) / denom                 # where on the segment
                hit_z = along / self._planar
                seen = height - hit_z * self._drop
                hit = (np.abs(denom) > 1e-12) & (along > 0.0) & (w >= 0.0) & (w <= 1.0) & \
                    (seen >= bottom) & (seen <= top) & (hit_z < z)
                z = np.where(hit, hit_z, z)
        return z.astype(np.float32)

    def render(self, world: World, pose: tuple[float, float, float], t: float
               ) -> NDArray[np.uint16]:
        """Return the D435i frame (16UC1 mm, noise and holes) of the world at pose, time t."""
        with np.errstate(invalid='ignore'):          # inf (no return) + noise: no data
            return self.camera.sense(self.true_depth(world, pose, t))


def _point_to_segments(p: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
    """Return the distance [m] from points p (..., 2) to segments s0-s1 (..., 2), broadcast."""
    e = s1 - s0
    length2 = np.sum(e * e, axis=-1)
    w = np.clip(np.sum((p - s0) * e, axis=-1) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    gap = p - (s0 + w[..., None] * e)
    return np.asarray(np.hypot(gap[..., 0], gap[..., 1]))


def point_segment_distance(px: float, py: float, segments: FloatArray) -> FloatArray:
    """Return the distance [m] from (px, py) to each floor segment (rows x0, y0, x1, y1, ...)."""
    return _point_to_segments(np.array([px, py]), segments[:, 0:2], segments[:, 2:4])


def nearest_hazard(world: World, point: tuple[float, float], t: float,
                   band: tuple[float, float] = (0.05, 1.6)
                   ) -> tuple[float, tuple[float, float]]:
    """Return the distance [m] to the nearest hazard at time t and its nearest point [m].

    As true_clearance; beyond a drop-off's edge the distance is 0 and the point the point
    itself; nothing at all: (inf, (nan, nan)).
    """
    px, py = point
    best, where = math.inf, (math.nan, math.nan)
    segments = world.segments_at(t)
    if segments.size:
        meets = (segments[:, 5] >= band[0]) & (segments[:, 4] <= band[1])
        if meets.any():
            rows = segments[meets]
            distances = point_segment_distance(px, py, rows)
            k = int(np.argmin(distances))
            x0, y0, x1, y1 = rows[k, :4]
            ex, ey = x1 - x0, y1 - y0
            length2 = ex * ex + ey * ey
            w = min(max(((px - x0) * ex + (py - y0) * ey) / length2, 0.0), 1.0) \
                if length2 > 0 else 0.0
            best, where = float(distances[k]), (float(x0 + w * ex), float(y0 + w * ey))
    for drop in world.dropoffs:
        if bool(drop.beyond(np.array(px), np.array(py))):
            return 0.0, (px, py)
        ex, ey = drop.x1 - drop.x0, drop.y1 - drop.y0      # the edge as a line
        length = math.hypot(ex, ey)
        distance = abs(ex * (py - drop.y0) - ey * (px - drop.x0)) / length
        if distance < best:
            w = ((px - drop.x0) * ex + (py - drop.y0) * ey) / (length * length)
            best, where = distance, (drop.x0 + w * ex, drop.y0 + w * ey)
    return best, where


def true_clearance(world: World, point: tuple[float, float], t: float,
                   band: tuple[float, float] = (0.05, 1.6)) -> float:
    """Return the distance [m] from a floor point to the nearest hazard at time t.

    Hazards: faces whose height band meets `band` (the depth node's corridor_min/max_height)
    and drop-off edges (0 beyond the edge).
    """
    px, py = point
    best = math.inf
    segments = world.segments_at(t)
    if segments.size:
        meets = (segments[:, 5] >= band[0]) & (segments[:, 4] <= band[1])
        if meets.any():
            best = float(np.min(point_segment_distance(px, py, segments[meets])))
    for drop in world.dropoffs:
        if bool(drop.beyond(np.array(px), np.array(py))):
            return 0.0
        # the edge as a line, not only its drawn segment
        ex, ey = drop.x1 - drop.x0, drop.y1 - drop.y0
        distance = abs(ex * (py - drop.y0) - ey * (px - drop.x0)) / math.hypot(ex, ey)
        best = min(best, distance)
    return best


def _segment_distances(a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray
                       ) -> FloatArray:
    """Return the distances [m] between segments a (E, 2)-(E, 2) and b (S, 2)-(S, 2): (E, S)."""
    point_to = _point_to_segments
    A0, A1 = a0[:, None, :], a1[:, None, :]
    B0, B1 = b0[None, :, :], b1[None, :, :]
    ends = np.minimum(np.minimum(point_to(A0, B0, B1), point_to(A1, B0, B1)),
                      np.minimum(point_to(B0, A0, A1), point_to(B1, A0, A1)))

    def side(p: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
        e, r = s1 - s0, p - s0
        return np.asarray(e[..., 0] * r[..., 1] - e[..., 1] * r[..., 0])

    crossing = (side(B0, A0, A1) * side(B1, A0, A1) < 0.0) & \
        (side(A0, B0, B1) * side(A1, B0, B1) < 0.0)
    return np.asarray(np.where(crossing, 0.0, ends))


def body_clearance(world: World, corners: FloatArray, t: float,
                   band: tuple[float, float] = (0.05, 1.6)) -> float:
    """Return the distance [m] from the chair's body to the nearest hazard at time t.

    corners (N, 2) [m]: the footprint polygon placed in the world (Footprint.placed). Hazards
    as true_clearance's: the faces whose height band meets `band` and the drop-off edges.
    0 when a face crosses or lies inside the body or a corner is beyond a drop-off's edge.
    """
    pts = np.asarray(corners, float)
    best = math.inf
    segments = world.segments_at(t)
    if segments.size:
        rows = segments[(segments[:, 5] >= band[0]) & (segments[:, 4] <= band[1])]
        if len(rows):
            nxt = np.roll(pts, -1, axis=0)
            best = float(np.min(_segment_distances(pts, nxt, rows[:, 0:2], rows[:, 2:4])))
            # a face wholly inside the (convex) body crosses none of its edges
            edges = nxt - pts
            winding = np.sign(np.sum(pts[:, 0] * nxt[:, 1] - nxt[:, 0] * pts[:, 1]))
            for end in (rows[:, 0:2], rows[:, 2:4]):
                rel = end[:, None, :] - pts[None, :, :]
                cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]
                if np.any(np.all(cross * winding >= 0.0, axis=1)):
                    return 0.0
    for drop in world.dropoffs:
        if np.any(drop.beyond(pts[:, 0], pts[:, 1])):
            return 0.0
        ex, ey = drop.x1 - drop.x0, drop.y1 - drop.y0          # the edge as a line
        distance = np.abs(ex * (pts[:, 1] - drop.y0) - ey * (pts[:, 0] - drop.x0)) / \
            math.hypot(ex, ey)
        best = min(best, float(np.min(distance)))
    return best


__all__ = ['Dropoff', 'Face', 'Mover', 'World', 'WorldCamera', 'body_clearance', 'box_faces',
           'nearest_hazard', 'point_segment_distance', 'true_clearance']
