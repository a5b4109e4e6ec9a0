# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Moving hazards in the scan mode: clusters, the observer (4.69) per track, and its use."""

import math

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.hazard_memory import HazardMemory, view_cut
from zcbf_assist.core.scan_assist import ScanAssist
from zcbf_assist.core.tracks import (
    TRACK_LOST_S,
    TRACK_MOVING_SPEED,
    TRACK_SETTLE_S,
    HazardTracker,
    clusters,
)
from zcbf_assist.core.unicycle import TwoInputAssist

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


def test_the_view_cuts_a_hazard_at_the_view_edges_at_unknown_bins_and_behind_nearer_ones(
        ) -> None:
    # bins: a face (2.0 m) from the view's edge up to a nearer post (1.0 m), unknown depth,
    # a face at 3.0 m, the floor seen clear, a face at 2.5 m and one behind it (4.0 m) up to
    # the other edge; a side is cut where more of the hazard may hide (the flags of the
    # clear bin are not read: it adds no point)
    ranges = np.array([2.0, 2.0, 1.0, np.nan, 3.0, np.inf, 2.5, 4.0])
    cut = view_cut(ranges)
    hazard = np.isfinite(ranges)
    assert cut[hazard, 0].tolist() == [True, False, False, True, False, True]
    assert cut[hazard, 1].tolist() == [False, True, True, False, False, True]
    assert view_cut(np.zeros(0)).shape == (0, 2)


def _wall_ranges(camera: tuple[float, float, float], bearings: np.ndarray,
                 wall_y: float) -> np.ndarray:
    """Ranges [m] from camera (x, y, heading) to the endless wall y = wall_y (inf: misses)."""
    x, y, heading = camera
    sine = np.sin(heading + bearings)
    with np.errstate(divide='ignore'):
        distance = (wall_y - y) / sine
    return np.where((sine > 1e-6) & (distance <= 6.0), distance, np.inf)


def test_a_still_wall_running_out_of_the_view_never_becomes_a_moving_track() -> None:
    # the chair turns on the spot at 0.4 rad/s toward a wall 1.2 m to its left that runs out
    # of the camera's view (87 deg): the wall's nearest visible point is the view's edge,
    # which slides toward the chair along the wall as it turns, 0.3 m/s at first. That point
    # is no measurement of the wall (it is cut by the view), so no moving track starts: a
    # moving track would make the filter back the chair off a still wall (corridor-turn
    # reversed 121 mm at 0.4 m/s once every frame of a 30 Hz camera was scanned)
    bearings = np.linspace(-0.76, 0.76, 64)
    assist = _scan_assist(tracked=True)
    tracker = assist.tracker
    assert tracker is not None
    seen_moving = []
    for k in range(int(2.0 * 30.0) + 1):
        t = k / 30.0
        pose = (0.0, 0.0, 0.4 * t)
        camera = (0.5 * math.cos(pose[2]), 0.5 * math.sin(pose[2]), pose[2])
        assist.add_scan(t, pose, bearings, _wall_ranges(camera, bearings, 1.2), 0.28, 6.0, 1.1)
        seen_moving.append(len(tracker.moving(t)[0]))
    assert max(seen_moving) == 0, seen_moving
    # the same wall moving toward the chair (its foot point in view) is still a moving track
    tracker.clear()
    for k in range(int(2.0 * 30.0) + 1):
        t = k / 30.0
        pose = (0.0, 0.0, math.pi / 2)
        ranges = _wall_ranges((0.0, 0.5, pose[2]), bearings, 3.5 - 0.5 * t)
        assist.add_scan(t, pose, bearings, ranges, 0.28, 6.0, 1.1)
    points, velocities = tracker.moving(2.0)
    assert len(points) == 1 and velocities[0][1] == pytest.approx(-0.5, abs=0.05)


def test_a_wall_beside_a_passing_sensor_is_not_a_moving_hazard() -> None:
    # issue 25: a 2-D lidar's 4 m wall stays in view while the sensor moves along it at
    # 0.4 m/s, 0.6 m from it: the wall's nearest point slides with the sensor. Its velocity
    # along the surface is not measured, so the still wall is no moving track; a wall that
    # comes closer (across its surface) still is one, with its approach
    wall_x = np.linspace(-2.0, 2.0, 201)
    tracker = HazardTracker()
    for k in range(int(3.0 * SCAN_HZ) + 1):
        t = k / SCAN_HZ
        wall = np.column_stack([wall_x, np.full(wall_x.size, 0.6)])
        tracker.update(t, wall, (-1.0 + 0.4 * t, 0.0))
    assert len(tracker.moving(3.0)[0]) == 0
    closing = HazardTracker()
    for k in range(int(3.0 * SCAN_HZ) + 1):
        t = k / SCAN_HZ
        wall = np.column_stack([wall_x, np.full(wall_x.size, 2.0 - 0.3 * t)])
        closing.update(t, wall, (-1.0 + 0.4 * t, 0.0))
    points, velocities = closing.moving(3.0)
    assert len(points) == 1 and velocities[0] == pytest.approx([0.0, -0.3], abs=0.03)
