# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The scan mode's memory of hazard points in the odometry frame (issue 14, issue 22).

HazardMemory keeps what the scans saw while they cannot see it any more (beside the chair,
below the view); view_cut says where a scan may hide more of a hazard (core/tracks.py).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.unicycle import to_chair_frame

FloatArray = NDArray[np.float64]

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
    """Hazard points in the odometry frame: each source's newest scan, and what it cannot see.

    A scan sees only the camera's field of view; a chair that turns or passes a door frame
    brings hazards beside it that it saw a moment ago, and a drop-off edge it rolls up to
    leaves the view from below (the floor is visible only beyond `near`, about 1.08 m for a
    level camera 0.6 m up). Points of earlier scans are kept while the newest scan cannot see
    them: for `keep_s` [s] outside its field of view or beyond its max_range, for
    `keep_near_s` [s] inside the field of view but nearer than its near limit (below the
    view: the edge the chair is rolling up to); where the scan does see, it is the truth (a
    hazard that moved away is gone). A bearing without data (NaN: a dark or covered part of
    the view, a lidar's lost return) sees nothing: its points are kept as out of view.
    Still hazards only: a moving one leaves a trail of old points behind it, hence the
    short keep_s. A point expires by time only once the camera has also moved
    KEEP_DISTANCE_M since it was seen (issue 22, finding 6): a chair that waits
    beside a post and then turns on the spot still knows the post (the floor and what stands
    on it do not move while the chair stands); and only once it lies beyond KEEP_RADIUS_M of
    the camera (the chair's reach in a turn on the spot): a still hazard beside the chair is
    kept until a scan sees through its place.

    Several observation sources (issue 25, core/sources.py): every point carries the source
    (an integer) that saw it, and a scan clears, expires and thins only its own source's
    points, by its own field of view, its own travel and its own 2 cm cells. A source does not
    clear another's: a 2-D lidar at 0.2 m sees through the place of a table top the camera
    saw, and a camera looking down sees through the height of a lidar's wall only where it
    sees the floor. Unknown is not clear, so what one source saw stays until that source sees
    through it (or the memory's time and reach rules expire it).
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
        self._fresh_by: dict[int, FloatArray] = {}
        self._points = np.zeros((0, 2))
        self._times = np.zeros(0)
        self._sources = np.zeros(0, dtype=np.int64)
        #: per source: its newest scan's capture [s], its sensor's path length [m] so far and
        #: its place at its newest scan
        self._newest: dict[int, float] = {}
        self._odometer: dict[int, float] = {}
        self._camera: dict[int, tuple[float, float]] = {}
        self._seen_at = np.zeros(0)     # the sensor's path length at each point's sighting [m]
        #: points of a bearing read as closer than range_min (-Inf): their source's next scan
        #: replaces them, they are not remembered (no place: something is that near now)
        self._close = np.zeros(0, dtype=bool)
        #: points left out by the MAX_REMEMBERED_POINTS cap so far
        self.dropped = 0

    def add_scan(self, t: float, camera: tuple[float, float, float], bearings: ArrayLike,
                 ranges: ArrayLike, range_min: float, range_max: float,
                 near: ArrayLike = 0.0, source: int = 0) -> None:
        """Take a scan [rad, m] taken at t [s] from the sensor pose (x, y, heading) [m, rad].

        -Inf (closer than range_min) is a hazard at range_min until the source's next scan
        tells its bearing (a NaN there keeps it): it has no place (under the minimum depth,
        or a drop-off nearer than the floor in view; kept as one that went below the view,
        such points made a trail inside the WHILL's outline, which ends 0.2925 m ahead of
        the camera, as the chair moved); +Inf and NaN add no point.
        A bearing with data (a range, +Inf) clears the source's points in it out to
        range_max; a NaN bearing (no data) clears nothing: its points stay as ones that left
        the view.
        near [m], per bearing or one for all: how near the scan sees the floor
        (HazardScanner.view_near); earlier points nearer than it are not cleared. source: the
        observation source that took it (only its own points are cleared).
        """
        x, y, heading = camera
        odometer = self._odometer.get(source, 0.0)
        last = self._camera.get(source)
        if last is not None:
            odometer += math.hypot(x - last[0], y - last[1])
        self._odometer[source] = odometer
        self._camera[source] = (x, y)
        angle = np.asarray(bearings, float)
        r = np.asarray(ranges, float)
        close = r == -np.inf
        r = np.where(close, range_min, r)
        seen = np.isfinite(r)
        fresh = np.column_stack([x + r[seen] * np.cos(heading + angle[seen]),
                                 y + r[seen] * np.sin(heading + angle[seen])])
        self._fresh_cut = view_cut(r)[seen]
        own = self._sources == source
        if np.any(own) and angle.size:
            rel = self._points - np.array([x, y])
            bearing = np.arctan2(rel[:, 1], rel[:, 0]) - heading
            bearing = (bearing + np.pi) % (2.0 * np.pi) - np.pi
            distance = np.hypot(rel[:, 0], rel[:, 1])
            limits = np.broadcast_to(np.asarray(near, float), angle.shape)
            nearest_bin = nearest_index(angle, bearing)
            in_view = (bearing >= angle.min()) & (bearing <= angle.max())
            below = in_view & (distance < limits[nearest_bin])
            # a bin without data (NaN) told nothing: its bearing is out of view (unknown is
            # not clear), so what the source saw there is kept as a point that left the view
            told = ~np.isnan(r)[nearest_bin]
            inside = in_view & told & ~below & (distance <= range_max)
            age = t - self._times
            unmoved = odometer - self._seen_at <= KEEP_DISTANCE_M
            within_reach = distance <= KEEP_RADIUS_M
            # a -Inf point goes once its bearing is told again (NaN: kept, unknown)
            told_again = in_view & told & self._close
            keep = ~own | (~inside & ~told_again & ((age <= self.keep_s) |
                                      (below & (age <= self.keep_near_s))
                                      | unmoved | within_reach))
            self._points, self._times = self._points[keep], self._times[keep]
            self._seen_at, self._sources = self._seen_at[keep], self._sources[keep]
            self._close = self._close[keep]
        self._fresh = fresh
        self._fresh_by[source] = fresh
        self._newest[source] = float(t)
        points = np.vstack([fresh, self._points])           # newest first
        times = np.concatenate([np.full(len(fresh), float(t)), self._times])
        seen_at = np.concatenate([np.full(len(fresh), odometer), self._seen_at])
        sources = np.concatenate([np.full(len(fresh), source, dtype=np.int64), self._sources])
        flagged = np.concatenate([close[seen], self._close])
        # one point per cell and source, the newest (a still wall seen in every frame stays
        # one row)
        cells = np.floor(points / self.cell).astype(np.int64)
        # one integer per cell, ordered as the (x, y) cells are (|cell| < 2^31)
        key = cells[:, 0] * (1 << 32) + (cells[:, 1] + (1 << 31))
        first = np.concatenate([np.flatnonzero(sources == s)[
            np.unique(key[sources == s], return_index=True)[1]] for s in np.unique(sources)]) \
            if sources.size else np.zeros(0, dtype=np.int64)
        first.sort()
        if len(first) > MAX_REMEMBERED_POINTS:
            # the cap on the step's cost: the points nearest the camera are kept (a hazard
            # farther away is seen again before the chair can reach it, or not at all)
            rel = points[first] - np.array([x, y])
            nearest = np.argsort(np.hypot(rel[:, 0], rel[:, 1]), kind='stable')
            self.dropped += len(first) - MAX_REMEMBERED_POINTS
            first = np.sort(first[nearest[:MAX_REMEMBERED_POINTS]])
        self._points, self._times = points[first], times[first]
        self._seen_at, self._sources = seen_at[first], sources[first]
        self._close = flagged[first]

    def move(self, rotation: FloatArray, offset: FloatArray) -> None:
        """Move every point [m] by p -> rotation p + offset: the odometry frame changed.

        An odometry jump (a reset, a localisation correction) moves the frame, not the chair:
        each remembered hazard keeps its place relative to the chair, and no sensor's path
        length counts the jump.
        """
        self._points = self._points @ rotation.T + offset
        self._fresh = self._fresh @ rotation.T + offset
        self._fresh_by = {s: p @ rotation.T + offset for s, p in self._fresh_by.items()}
        for source, place in self._camera.items():
            moved = rotation @ np.asarray(place, float) + offset
            self._camera[source] = (float(moved[0]), float(moved[1]))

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
    def sources(self) -> NDArray[np.int64]:
        """Return the source of each of points()."""
        return self._sources

    @property
    def in_view(self) -> NDArray[np.bool_]:
        """Return which of points() their source's newest scan saw (the others it cannot)."""
        if not self._newest:
            return np.zeros(len(self._times), dtype=bool)
        if len(self._newest) == 1:
            seen: NDArray[np.bool_] = self._times == next(iter(self._newest.values()))
            return seen
        ids = np.array(sorted(self._newest))
        newest = np.array([self._newest[int(s)] for s in ids])
        found: NDArray[np.bool_] = self._times == newest[np.searchsorted(ids, self._sources)]
        return found

    def newest_points(self, pose: tuple[float, float, float]) -> FloatArray:
        """Return every source's newest scan's points only [m], chair frame.

        What Nav2's collision monitor acts on: its sources' latest data, no memory.
        """
        if len(self._fresh_by) <= 1:
            return to_chair_frame(self._fresh, pose)
        return to_chair_frame(np.vstack(list(self._fresh_by.values())), pose)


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


__all__ = ['KEEP_DISTANCE_M', 'KEEP_RADIUS_M', 'MAX_REMEMBERED_POINTS', 'HazardMemory',
           'nearest_index', 'view_cut']
