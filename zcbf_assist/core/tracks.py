# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Moving hazards of the hazard scan: clusters, tracks and the observer (4.69) per track.

Issue 14 item 2: "moving obstacles keep their velocity estimates per tracked sector or
cluster (the observer of (4.69) per track)". Each scan's hazard points (odometry frame, in
bearing order) are split into clusters where two neighbours lie more than CLUSTER_GAP_M apart.
A cluster's measurement is its point nearest to the camera: for a still wall or box face that
point slides along the face as the chair moves (perpendicular to the line from the camera,
so it never looks as if it closed in), while a wall, a person or a box that moves toward the
chair carries it along. A cluster is associated with the track whose predicted point is
nearest within TRACK_GATE_M (greedy, nearest pair first), else it starts a new track. Each
track runs the high-gain observer of eq. (4.69) on that point, one per coordinate (x, y in
the odometry frame, where the chair's own motion is already taken out by odometry), with the
dissertation's gains (alpha1 3, alpha2 2, eps 0.5 s: poles at -2 and -4 1/s). A track is
moving once it has been tracked TRACK_SETTLE_S (the observer's settling) and its estimated
speed is at least TRACK_MOVING_SPEED; its point, moved on by the estimate, then enters the
filter with that velocity (ScanAssist). A track not seen for TRACK_LOST_S is dropped.

What the tracker never does: remove a hazard point. The still memory (HazardMemory) keeps
every point as before; a moving track only adds a constraint (ScanAssist), and only its
approach counts, so a wrong estimate can only make the filter more cautious.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.observer import ObserverGains, observer_step

FloatArray = NDArray[np.float64]

#: Neighbouring scan points farther apart than this belong to different clusters [m].
CLUSTER_GAP_M = 0.2
#: A cluster is the same track if its nearest point is this near the predicted one [m]: a
#: person at 1.5 m/s moves 0.1 m per 15 Hz scan; the rest is the visible face changing.
TRACK_GATE_M = 0.35
#: A track counts as moving only after this long [s]: the observer's settling (observer_node's
#: settle_time; 3 time constants of its slower pole, 1/2 s). At 1.0 s the foot point of a wall
#: the chair turns along still carried the estimate's lag (corridor-turn: one full stop).
TRACK_SETTLE_S = 1.25
#: ... and from this estimated speed on [m/s] (below it the centroid's noise and the
#: changing visible face dominate).
TRACK_MOVING_SPEED = 0.2
#: A track not seen for this long is dropped [s].
TRACK_LOST_S = 0.5
#: The most clusters tracked per scan, the nearest to the camera (and so the most tracks:
#: new ones start only from these): the association is at most MAX_TRACKS^2 pairs.
MAX_TRACKS = 64
#: A cluster longer than this [m] (end to end) is a surface, not a person: its nearest point
#: slides along it as the sensor moves beside it, so its track's velocity along the surface
#: is not measured (the aperture problem) and is taken out (HazardTracker.moving). A person
#: is at most 0.6 m across.
TRACK_EXTENDED_M = 0.8
#: The points within this of the nearest one [m] give the surface's direction there.
TRACK_TANGENT_M = 0.15
#: The observer of (4.69) per track (the dissertation's gains, as observer_node's).
TRACK_GAINS = ObserverGains(3.0, 2.0, 0.5)


@dataclass
class Track:
    """One tracked cluster: observer state per coordinate and its newest points.

    Attributes:
        state: (2, 2) [[x, vx], [y, vy]] [m, m/s] of the cluster's point nearest to the
            camera, odometry frame, at time `seen`.
        born, seen: when it was first and last associated [s].
        along: the unit direction of the cluster's surface at that point, for a cluster
            longer than TRACK_EXTENDED_M (NaN: a compact one).
    """

    state: FloatArray
    born: float
    seen: float
    along: FloatArray = field(default_factory=lambda: np.full(2, np.nan))

    @property
    def velocity(self) -> FloatArray:
        """Return the estimated velocity (vx, vy) [m/s]."""
        out: FloatArray = self.state[:, 1].copy()
        return out

    def predicted(self, t: float) -> FloatArray:
        """Return the point [m] moved on by the estimate to t [s]."""
        out: FloatArray = self.state[:, 0] + self.state[:, 1] * (t - self.seen)
        return out


def clusters(points: ArrayLike, gap: float = CLUSTER_GAP_M) -> list[FloatArray]:
    """Split points (N, 2) [m] in scan (bearing) order where neighbours are > gap apart."""
    p = np.asarray(points, float).reshape(-1, 2)
    if not len(p):
        return []
    jumps = np.hypot(*(np.diff(p, axis=0).T)) > gap
    return np.split(p, np.flatnonzero(jumps) + 1)


def nearest_of_clusters(points: ArrayLike, camera: FloatArray,
                        gap: float = CLUSTER_GAP_M,
                        cut: ArrayLike | None = None) -> FloatArray:
    """Return each cluster's point nearest to camera (K, 2) [m] (cluster_measurements)."""
    return cluster_measurements(points, camera, gap, cut)[0]


def cluster_measurements(points: ArrayLike, camera: FloatArray,
                         gap: float = CLUSTER_GAP_M, cut: ArrayLike | None = None
                         ) -> tuple[FloatArray, FloatArray]:
    """Return each cluster's point nearest to camera (K, 2) [m] and its surface direction.

    Clusters in scan order. cut (N, 2) bool (HazardMemory.fresh_cut,
    core/hazard_memory.view_cut): per point whether the view may hide more of its hazard
    toward the lower / higher bearing. A cluster whose nearest point is its first point cut
    below or its last point cut above does not show its nearest point (a wall that runs out
    of the view, a box behind a post): that point slides along the face as the chair turns,
    which the observer reads as motion, so the cluster is left out (the memory keeps its
    points as still hazards). The direction (K, 2): _surface_along (NaN: compact).
    """
    p = np.asarray(points, float).reshape(-1, 2)
    if not len(p):
        return np.zeros((0, 2)), np.zeros((0, 2))
    label = np.concatenate([[0], np.cumsum(np.hypot(*(np.diff(p, axis=0).T)) > gap)])
    distance = np.hypot(*((p - camera).T))
    order = np.lexsort((distance, label))        # by cluster, nearest first
    first = np.searchsorted(label[order], np.arange(label[-1] + 1))
    nearest = order[first]
    starts = np.searchsorted(label, np.arange(label[-1] + 1))
    stops = np.append(starts[1:], len(p)) - 1
    if cut is not None:
        ends = np.asarray(cut, bool).reshape(-1, 2)
        hidden = ((nearest == starts) & ends[nearest, 0]) | \
            ((nearest == stops) & ends[nearest, 1])
        nearest, starts, stops = nearest[~hidden], starts[~hidden], stops[~hidden]
    out: FloatArray = p[nearest]
    # a cluster is a run of neighbours in scan order: its points are p[start:stop + 1]
    along = np.full((len(nearest), 2), np.nan)
    extended = np.flatnonzero(np.hypot(*((p[stops] - p[starts]).T)) > TRACK_EXTENDED_M)
    for k in extended:
        along[k] = _surface_along(p[starts[k]:stops[k] + 1], p[nearest[k]])
    return out, along


def _surface_along(cluster: FloatArray, point: FloatArray) -> FloatArray:
    """Return the unit direction of an extended cluster's surface at point (NaN: too few).

    The principal axis of its points within TRACK_TANGENT_M of point.
    """
    near = cluster[np.hypot(*((cluster - point).T)) <= TRACK_TANGENT_M]
    if len(near) < 2:
        return np.full(2, np.nan)
    _, _, axes = np.linalg.svd(near - near.mean(axis=0), full_matrices=False)
    along: FloatArray = axes[0]
    return along


@dataclass
class HazardTracker:
    """Tracks of the scan's small clusters, each with the observer (4.69) on its centroid."""

    tracks: list[Track] = field(default_factory=list)

    def move(self, rotation: FloatArray, offset: FloatArray) -> None:
        """Move every track by p -> rotation p + offset (its velocity turns with it).

        The odometry frame changed (HazardMemory.move); the tracks keep their place relative
        to the chair.
        """
        for track in self.tracks:
            track.state[:, 0] = rotation @ track.state[:, 0] + offset
            track.state[:, 1] = rotation @ track.state[:, 1]

    def update(self, t: float, points: ArrayLike, camera: tuple[float, float],
               cut: ArrayLike | None = None) -> None:
        """Take a scan's hazard points taken at t [s] from the camera at (x, y) [m].

        points: (N, 2) [m], odometry frame, in bearing order; cut: their view_cut flags
        (nearest_of_clusters: a cluster cut at its nearest point gives no measurement).
        """
        where = np.asarray(camera, float)
        measured, along = cluster_measurements(points, where, cut=cut)
        if len(measured) > MAX_TRACKS:
            # the nearest clusters first: the ones the chair can reach (issue 24: 20k
            # one-point clusters made the association 4e8 pairs)
            order = np.argsort(np.hypot(*((measured - where).T)), kind='stable')
            keep = np.sort(order[:MAX_TRACKS])
            measured, along = measured[keep], along[keep]
        pairs = self._pairs(t, measured)
        used_c: set[int] = set()
        used_t: set[int] = set()
        for distance, ci, ti in pairs:
            if distance > TRACK_GATE_M or ci in used_c or ti in used_t:
                continue
            track = self.tracks[ti]
            dt = max(t - track.seen, 0.0)
            track.state = observer_step(track.state, measured[ci], TRACK_GAINS.transition(dt))
            track.seen = t
            track.along = along[ci]
            used_c.add(ci)
            used_t.add(ti)
        for ci, point in enumerate(measured):
            if ci not in used_c:
                self.tracks.append(Track(np.column_stack([point, np.zeros(2)]), t, t,
                                         along[ci]))
        self.tracks = [track for track in self.tracks if t - track.seen <= TRACK_LOST_S]

    def _pairs(self, t: float, measured: FloatArray) -> list[tuple[float, int, int]]:
        """Return (distance, cluster, track) within TRACK_GATE_M, nearest first."""
        if not len(measured) or not self.tracks:
            return []
        predicted = np.array([track.predicted(t) for track in self.tracks])
        distance = np.hypot(measured[:, None, 0] - predicted[None, :, 0],
                            measured[:, None, 1] - predicted[None, :, 1])
        ci, ti = np.nonzero(distance <= TRACK_GATE_M)
        return sorted(zip(distance[ci, ti].tolist(), ci.tolist(), ti.tolist()))

    def moving(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Return the moving tracks' points moved on to t [s] and their velocities [m/s].

        Both (K, 2), odometry frame; a track is moving after TRACK_SETTLE_S with an estimated
        speed of TRACK_MOVING_SPEED or more. An extended cluster's (a surface's) velocity
        along its surface is taken out: its nearest point slides along it as the sensor
        moves (a 2-D lidar's wall in view while the chair turns beside it was a moving
        hazard, and the assist backed off from it), and only the motion across the surface
        is measured.
        """
        points, velocities = [], []
        for track in self.tracks:
            velocity = track.velocity
            if np.all(np.isfinite(track.along)):
                velocity = velocity - float(velocity @ track.along) * track.along
            if t - track.born >= TRACK_SETTLE_S and \
                    math.hypot(velocity[0], velocity[1]) >= TRACK_MOVING_SPEED:
                points.append(track.predicted(t))
                velocities.append(velocity)
        if not points:
            return np.zeros((0, 2)), np.zeros((0, 2))
        return np.array(points), np.array(velocities)

    def clear(self) -> None:
        """Forget every track."""
        self.tracks = []


__all__ = ['CLUSTER_GAP_M', 'HazardTracker', 'MAX_TRACKS', 'TRACK_GATE_M', 'TRACK_LOST_S',
           'TRACK_MOVING_SPEED', 'TRACK_SETTLE_S', 'Track', 'clusters', 'nearest_of_clusters']
