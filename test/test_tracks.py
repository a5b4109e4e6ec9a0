# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Moving hazards in the scan mode: clusters, the observer (4.69) per track, and its use."""

import math

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.tracks import (
    TRACK_LOST_S,
    TRACK_MOVING_SPEED,
    TRACK_SETTLE_S,
    HazardTracker,
    clusters,
)
from zcbf_assist.core.unicycle import HazardMemory, ScanAssist, TwoInputAssist

SCAN_HZ = 15.0


def _face(centre: tuple[float, float], half: float = 0.2, count: int = 9) -> np.ndarray:
    """Points of a face across the view (constant x), bearing order (y from left to right)."""
    y = np.linspace(centre[1] + half, centre[1] - half, count)
    return np.column_stack([np.full(count, centre[0]), y])


def test_scan_points_split_into_clusters_at_gaps() -> None:
    points = np.vstack([_face((2.0, 1.0)), _face((2.0, -1.0))])
    parts = clusters(points)
    assert [len(part) for part in parts] == [9, 9]
    assert clusters(np.zeros((0, 2))) == []


def test_a_face_moving_at_constant_velocity_is_estimated_by_its_observer() -> None:
    # the observer (4.69) follows a ramp without a steady-state error: after settling, the
    # track's closing velocity is the face's, and its point the face's nearest to the camera
    # (a face sliding sideways moves its nearest point less: what counts is the approach)
    tracker = HazardTracker()
    velocity = np.array([-0.6, 0.2])
    for k in range(int(3.0 * SCAN_HZ) + 1):
        t = k / SCAN_HZ
        tracker.update(t, _face(tuple(np.array([4.0, -0.8]) + velocity * t)), (0.0, 0.0))
    points, velocities = tracker.moving(3.0)
    assert len(points) == 1
    assert velocities[0][0] == pytest.approx(-0.6, abs=0.02)
    face = _face(tuple(np.array([4.0, -0.8]) + velocity * 3.0))
    nearest = face[np.argmin(np.hypot(face[:, 0], face[:, 1]))]
    assert np.hypot(*(points[0] - nearest)) < 0.06


def test_a_track_is_moving_only_after_settling_and_is_dropped_when_lost() -> None:
    tracker = HazardTracker()
    for k in range(int(TRACK_SETTLE_S * SCAN_HZ)):
        t = k / SCAN_HZ
        tracker.update(t, _face((3.0 - 0.8 * t, 0.0)), (0.0, 0.0))
    assert len(tracker.moving(TRACK_SETTLE_S - 0.1)[0]) == 0         # not settled yet
    t = TRACK_SETTLE_S + 0.1
    tracker.update(t, _face((3.0 - 0.8 * t, 0.0)), (0.0, 0.0))
    assert len(tracker.moving(t)[0]) == 1
    tracker.update(t + TRACK_LOST_S + 0.01, np.zeros((0, 2)), (0.0, 0.0))
    assert tracker.tracks == []


def test_a_still_face_is_not_moving() -> None:
    tracker = HazardTracker()
    rng = np.random.default_rng(3)
    for k in range(60):
        noisy = _face((2.5, 0.3)) + rng.normal(0.0, 0.01, (9, 2))        # 1 cm depth noise
        tracker.update(k / SCAN_HZ, noisy, (0.0, 0.0))
    assert len(tracker.moving(60 / SCAN_HZ)[0]) == 0
    assert all(math.hypot(*track.velocity) < TRACK_MOVING_SPEED for track in tracker.tracks)


def _scan_assist(tracked: bool) -> ScanAssist:
    return ScanAssist(TwoInputAssist(error_weight=0.05, lookahead=0.5),
                      HazardMemory(10.0, 10.0), HazardTracker() if tracked else None)


def _feed(assist: ScanAssist, face_x, seconds: float, pose=(0.0, 0.0, 0.0)) -> None:
    """Feed scans of a 1 m wide face at x = face_x(t) [m, odometry], camera 0.5 m ahead."""
    bearings = np.linspace(-0.75, 0.75, 64)
    for k in range(int(seconds * SCAN_HZ) + 1):
        t = k / SCAN_HZ
        camera_x = pose[0] + 0.5
        distance = face_x(t) - camera_x
        ranges = np.where(np.abs(distance * np.tan(bearings)) <= 0.5,
                          distance / np.cos(bearings), np.inf)
        assist.add_scan(t, pose, bearings, ranges, 0.28, 6.0, 1.1)


def test_a_hazard_walking_up_makes_the_filter_brake_harder_than_a_still_one() -> None:
    # the 1-D case of the dissertation, in the scan: a person 1.5 m ahead of the camera
    # walking up at 0.5 m/s; (4.74) with its estimated approach asks for more braking (or
    # backing off) than the same hazard taken as still
    walking, still = _scan_assist(True), _scan_assist(False)
    _feed(walking, lambda t: 3.5 - 0.5 * t, 3.0)
    _feed(still, lambda t: 3.5 - 0.5 * t, 3.0)
    moving = walking.command((0.0, 0.0, 0.0), 0.8, 0.0, 3.0)
    assumed_still = still.command((0.0, 0.0, 0.0), 0.8, 0.0, 3.0)
    assert moving.moving >= 1 and assumed_still.moving == 0
    assert moving.v < assumed_still.v - 0.1


def test_a_hazard_walking_away_is_never_credited_for_it() -> None:
    # receding at 0.5 m/s: the filter takes it as still (the approach-only rule), so the
    # command is exactly the still one's
    walking, still = _scan_assist(True), _scan_assist(False)
    _feed(walking, lambda t: 1.8 + 0.5 * t, 3.0)
    _feed(still, lambda t: 1.8 + 0.5 * t, 3.0)
    moving = walking.command((0.0, 0.0, 0.0), 0.8, 0.0, 3.0)
    assumed_still = still.command((0.0, 0.0, 0.0), 0.8, 0.0, 3.0)
    assert moving.moving >= 1
    assert moving.v <= assumed_still.v + 1e-9 and moving.v == pytest.approx(assumed_still.v,
                                                                              abs=1e-6)


def test_the_scan_assist_refuses_a_bad_moving_weight_by_name() -> None:
    with pytest.raises(ParameterError, match='moving_error_weight'):
        ScanAssist(TwoInputAssist(), HazardMemory(), HazardTracker(), moving_error_weight=0.0)
    with pytest.raises(ParameterError, match='moving_speed'):
        ScanAssist(TwoInputAssist(), HazardMemory(), HazardTracker(), moving_speed=math.nan)
