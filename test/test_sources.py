# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Observation sources (issue 25): each message type as the memory's scan, against geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError, SourceFormatError
from zcbf_assist.core.sources import (
    POINTCLOUD_BIN_RAD,
    RANGE_CONE_BINS,
    SourceParams,
    cloud_xyz,
    laser_scan,
    point_cloud,
    range_cone,
    rotation,
)

pytestmark = pytest.mark.unit


def test_the_mounting_rotation_is_urdf_rpy() -> None:
    # yaw a quarter turn: the sensor's x is base_link's y; pitch down: its x points below
    assert rotation(0.0, 0.0, math.pi / 2) @ [1.0, 0.0, 0.0] == pytest.approx([0.0, 1.0, 0.0])
    down = rotation(0.0, 0.3, 0.0) @ [1.0, 0.0, 0.0]
    assert down == pytest.approx([math.cos(0.3), 0.0, -math.sin(0.3)])
    # a camera's optical frame (REP 103: z ahead, x right, y down): roll = yaw = -pi/2
    optical = rotation(-math.pi / 2, 0.0, -math.pi / 2)
    assert optical @ [0.0, 0.0, 1.0] == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    assert optical @ [1.0, 0.0, 0.0] == pytest.approx([0.0, -1.0, 0.0], abs=1e-12)
    assert optical @ [0.0, 1.0, 0.0] == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)
    r = rotation(0.2, -0.4, 1.1)
    assert r @ r.T == pytest.approx(np.eye(3)) and np.linalg.det(r) == pytest.approx(1.0)


def test_a_source_covers_its_field_of_view_about_its_yaw() -> None:
    rear = SourceParams(type='depth_image', yaw=math.pi, fov=1.5)
    assert rear.covers(math.pi) and rear.covers(-math.pi + 0.7) and not rear.covers(0.0)
    lidar = SourceParams()                                   # a full turn
    assert lidar.covers(0.0) and lidar.covers(math.pi)
    side = SourceParams(type='range', z=0.3, yaw=math.pi / 2, fov=0.5)
    assert side.covers(math.pi / 2 + 0.24) and not side.covers(math.pi / 2 + 0.26)


def test_bad_source_parameters_are_refused_naming_the_key() -> None:
    with pytest.raises(ParameterError, match='^z: a level scan'):
        SourceParams(type='scan', z=0.02)                    # its plane below the band
    with pytest.raises(ParameterError, match='^max_height'):
        SourceParams(min_height=1.0, max_height=0.5)
    with pytest.raises(ParameterError, match='^type'):
        SourceParams(type='sonar')
    with pytest.raises(ParameterError, match='^fov'):
        SourceParams(fov=7.0)


def test_a_level_laser_scan_keeps_its_bearings_and_discards_what_is_out_of_range() -> None:
    lidar = SourceParams(x=0.3, z=0.25)
    scan = laser_scan(lidar, -1.0, 0.5, [2.0, 0.0, math.inf, 50.0, -math.inf], 0.1, 20.0)
    assert scan.bearings == pytest.approx([-1.0, -0.5, 0.0, 0.5, 1.0])
    r = scan.ranges
    assert r[0] == 2.0 and math.isnan(r[1]) and r[2] == math.inf and math.isnan(r[3])
    assert r[4] == -math.inf and scan.range_min == 0.1 and scan.near == 0.1


def test_a_tilted_scanner_keeps_only_returns_in_the_height_band() -> None:
    # pitched 0.2 rad down at 0.4 m: the beam straight ahead meets the floor at 0.4 / sin 0.2 =
    # 2.01 m; a wall at 1.0 m along the beam is at 0.4 - sin(0.2) = 0.20 m height, in band,
    # and 1.0 cos 0.2 m ahead of the sensor in the base_link plane
    tilted = SourceParams(x=0.1, z=0.4, pitch=0.2, min_height=0.05)
    scan = laser_scan(tilted, 0.0, 0.1, [1.0, 2.01], 0.05, 10.0)
    assert scan.ranges[0] == pytest.approx(math.cos(0.2)) and scan.bearings[0] == 0.0
    assert math.isnan(scan.ranges[1])                        # the floor: not a hazard


def _cloud_bytes(points: np.ndarray, bigendian: bool = False) -> tuple[bytes, int]:
    # x, y, z float32, then 4 bytes of padding and an rgb float32: point_step 20
    order = '>' if bigendian else '<'
    dtype = np.dtype({'names': ['x', 'y', 'z', 'rgb'], 'formats': [order + 'f4'] * 4,
                      'offsets': [0, 4, 8, 16], 'itemsize': 20})
    data = np.zeros(len(points), dtype)
    data['x'], data['y'], data['z'] = points[:, 0], points[:, 1], points[:, 2]
    return data.tobytes(), 20


@pytest.mark.parametrize('bigendian', [False, True])
def test_a_point_cloud_is_read_by_its_fields(bigendian: bool) -> None:
    points = np.array([[1.0, 2.0, 3.0], [-0.5, 0.25, np.nan]])
    data, step = _cloud_bytes(points, bigendian)
    xyz = cloud_xyz(['x', 'y', 'z', 'rgb'], [0, 4, 8, 16], [7, 7, 7, 7], step, 2, data,
                    bigendian)
    assert np.array_equal(xyz, points, equal_nan=True)
    with pytest.raises(SourceFormatError, match='no z field'):
        cloud_xyz(['x', 'y'], [0, 4], [7, 7], step, 2, data)
    with pytest.raises(SourceFormatError, match='holds'):
        cloud_xyz(['x', 'y', 'z'], [0, 4, 8], [7, 7, 7], step, 3, data)
    with pytest.raises(SourceFormatError, match='does not fit'):
        cloud_xyz(['x', 'y', 'z'], [0, 4, 18], [7, 7, 7], step, 2, data)


def test_a_point_cloud_becomes_the_nearest_point_per_bearing_in_the_band() -> None:
    # a rear camera 0.45 m behind the axle looking back; a wall 1.2 m behind it from 0 to
    # 1 m high, the floor, and a far wall beyond max_range
    rear = SourceParams(type='pointcloud', x=-0.45, z=0.5, yaw=math.pi, fov=1.2,
                        max_range=3.0)
    ys = np.linspace(-0.5, 0.5, 41)
    wall = np.array([[1.2, y, z - 0.5] for y in ys for z in np.linspace(0.0, 1.0, 11)])
    floor = np.array([[d, 0.0, -0.5] for d in np.linspace(0.5, 2.0, 16)])
    far = np.array([[4.0, 0.0, 0.0]])
    scan = point_cloud(rear, np.vstack([wall, floor, far]))       # sensor frame: x behind
    assert len(scan.bearings) == math.ceil(1.2 / POINTCLOUD_BIN_RAD)
    hit = np.isfinite(scan.ranges)
    # each bin's nearest wall point: the wall 1.2 m away along the sensor's axis
    assert np.allclose(scan.ranges[hit] * np.cos(scan.bearings[hit]), 1.2, atol=1e-9)
    assert np.max(np.abs(scan.bearings[hit])) == pytest.approx(math.atan2(0.5, 1.2), abs=1e-6)
    assert not np.any(scan.ranges[hit] > 3.0)                # nothing beyond max_range
    assert np.all(np.isnan(scan.ranges[~hit]))               # no return is not clear


def test_a_point_cloud_bin_it_saw_through_is_clear_one_without_points_unknown() -> None:
    # a rear camera over open floor: a bin whose view reaches max_range without a hazard (a
    # wall beyond it, the floor that far) is clear (+Inf); one whose view ends nearer (floor
    # seen to 2 m only) or without any finite point is NaN, and a cloud without one is
    # blind. Every bin was NaN before, so a rear cloud over open space made the source blind
    # and no reverse passed (test_nodes)
    rear = SourceParams(type='pointcloud', x=-0.45, z=0.5, yaw=math.pi, fov=1.2,
                        max_range=3.0)
    def ray(bearing: float, distances: np.ndarray, z: float) -> np.ndarray:
        # sensor frame (x along its axis, y left), points along one bearing
        return np.array([[d * math.cos(bearing), d * math.sin(bearing), z] for d in distances])

    near_floor = ray(-0.31, np.linspace(0.5, 2.0, 16), -0.5)
    far_floor = ray(0.11, np.linspace(0.5, 3.5, 16), -0.5)
    far_wall = np.vstack([ray(0.41, np.array([4.0]), 0.0), [[np.nan, np.nan, np.nan]]])
    scan = point_cloud(rear, np.vstack([near_floor, far_floor, far_wall]))

    def at(bearing: float) -> float:
        return float(scan.ranges[int(np.argmin(np.abs(scan.bearings - bearing)))])

    assert at(0.11) == np.inf and at(0.41) == np.inf             # seen out to max_range
    assert math.isnan(at(-0.31))                                # the view ends at 2 m
    assert np.count_nonzero(scan.ranges == np.inf) == 2
    assert np.all(np.isnan(point_cloud(rear, np.zeros((0, 3))).ranges))
    assert np.all(np.isnan(point_cloud(rear, np.full((5, 3), np.nan)).ranges))


def test_an_ultrasonic_cone_is_a_hazard_across_its_width() -> None:
    sonar = SourceParams(type='range', x=-0.4, y=0.2, z=0.3, yaw=math.pi / 2, fov=0.3)
    scan = range_cone(sonar, 0.5, 0.02, 4.0, 0.8)
    assert len(scan.bearings) == RANGE_CONE_BINS
    assert scan.bearings[[0, -1]] == pytest.approx([-0.25, 0.25])
    assert np.all(scan.ranges == 0.8)
    assert np.all(range_cone(sonar, 0.5, 0.02, 4.0, 5.0).ranges == math.inf)
    assert np.all(range_cone(sonar, 0.5, 0.02, 4.0, 0.01).ranges == -math.inf)
    assert range_cone(sonar, 0.0, 0.02, 4.0, 1.0).bearings[-1] == pytest.approx(0.15)
    with pytest.raises(SourceFormatError):
        range_cone(sonar, 0.5, 4.0, 0.02, 1.0)


def test_the_default_source_is_depth_nodes_hazard_scan() -> None:
    from zcbf_assist.core.sources import DEPTH_NODE_SCAN_TOPIC, default_source
    from zcbf_assist.interfaces import node_topic

    assert DEPTH_NODE_SCAN_TOPIC == node_topic('assist_node', 'hazard_scan')
    camera = default_source(0.5, 0.2)
    assert (camera.type, camera.x, camera.source_timeout) == ('depth_image', 0.5, 0.2)
    assert camera.covers(0.0) and not camera.covers(math.pi)


def test_a_cloud_larger_than_the_cap_is_read_at_a_stride() -> None:
    from zcbf_assist.core.sources import MAX_CLOUD_POINTS, cloud_stride

    count = 3 * MAX_CLOUD_POINTS + 1
    points = np.column_stack([np.arange(count, dtype=float), np.zeros(count), np.ones(count)])
    data, step = _cloud_bytes(points)
    xyz = cloud_xyz(['x', 'y', 'z', 'rgb'], [0, 4, 8, 16], [7, 7, 7, 7], step, count, data)
    assert cloud_stride(count) == 4 and len(xyz) <= MAX_CLOUD_POINTS
    assert np.array_equal(xyz[:, 0], points[::4, 0])
    assert cloud_stride(MAX_CLOUD_POINTS) == 1

