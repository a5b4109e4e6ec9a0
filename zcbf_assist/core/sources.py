# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Observation sources of the scan mode (issue 25): Nav2 collision monitor's shape.

A wheelchair stack has more than one forward depth camera: a 2-D lidar, a rear camera,
ultrasonic rangers round the base. As Nav2's collision monitor, assist_node takes a list of
source names (AssistParams.observation_sources), each described by SourceParams: its type,
topic, mounting, height band, source_timeout and whether it is enabled. The mounting is a
static pose of the sensor in base_link given as parameters (x, y, z [m], roll, pitch, yaw
[rad], REP 103: x ahead, y left, z up; R = Rz(yaw) Ry(pitch) Rx(roll) as URDF's rpy): tf2 is
not installable here, and a TF lookup can later fill the same SourceMounting.

Every message becomes a SourceScan: bearings [rad] about the sensor's heading (yaw) from its
place (x, y) in base_link and ranges [m] in the base_link plane, REP 117's values (+Inf: no
return, -Inf: closer than range_min, NaN: nothing told). HazardMemory takes it as it takes the
depth node's hazard_scan, so each source's points are remembered, cleared (by that source
only) and bounded the same way:

* depth_image: depth_node's hazard_scan (its near limits of the view in the intensities);
  depth_node has already applied the camera's height, pitch and height band;
* scan: a sensor_msgs/LaserScan; a tilted scanner's returns are placed in 3-D and kept only
  inside the height band;
* pointcloud: a sensor_msgs/PointCloud2's x, y, z (read with numpy from its fields) in the
  height band, binned by bearing (POINTCLOUD_BIN_RAD) to the nearest point of each bin;
* range: a sensor_msgs/Range (an ultrasonic cone): the whole cone at the reading's distance is
  a hazard (RANGE_CONE_BINS bearings across its field of view).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ParameterError, SourceFormatError
from zcbf_assist.core.parameters import spec, validate

FloatArray = NDArray[np.float64]

#: The types of observation source (SourceParams.type).
SOURCE_TYPES = ('depth_image', 'scan', 'pointcloud', 'range')
#: The name of the one source of a node without observation_sources: depth_node's hazard_scan,
#: the front camera at camera_ahead.
DEFAULT_SOURCE = 'camera'
#: depth_node's hazard_scan as assist_node subscribes it (interfaces.TOPICS' hazard_scan,
#: relative; test_sources.py checks they agree): the default source's topic.
DEPTH_NODE_SCAN_TOPIC = 'zcbf/hazard_scan'
#: The front camera's horizontal field of view [rad]: the D435i's depth FOV, 87 deg (Intel
#: RealSense D400 datasheet): the default source's coverage.
D435I_HORIZONTAL_FOV = math.radians(87.0)
#: The bearing bin of a point cloud [rad] (0.25 deg): 4.4 mm at 1 m, under the memory's 2 cm
#: cell to 4.6 m; a 360 deg cloud gives 1440 bins (under MAX_SCAN_BINS).
POINTCLOUD_BIN_RAD = math.radians(0.25)
#: The most points of one PointCloud2 taken [-]: a larger cloud is read at a stride (every
#: k-th point, k = ceil(count / this)). One cloud costs about 0.1 us per point here (2.8 ms
#: at 30,000, 9.3 ms at 100,000, 22 ms at a 640 x 480 camera's 307,200 read whole): more
#: would hold assist_node's one thread near or past its 10 ms period, and commands must stay
#: 15 ms apart (WATCHDOG_HOLD / rate). The node says so once per source: a voxel-filtered
#: cloud keeps thin obstacles a stride may step over.
MAX_CLOUD_POINTS = 60_000
#: Bearings across an ultrasonic cone (the whole cone at its reading is a hazard).
RANGE_CONE_BINS = 7
#: PointField datatypes numpy reads (sensor_msgs/PointField constants).
POINT_FIELD_TYPES = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}


def wrap(angle: ArrayLike) -> FloatArray:
    """Return angles [rad] wrapped to [-pi, pi)."""
    out: FloatArray = (np.asarray(angle, float) + math.pi) % (2.0 * math.pi) - math.pi
    return out


def rotation(roll: float, pitch: float, yaw: float) -> FloatArray:
    """Return R = Rz(yaw) Ry(pitch) Rx(roll) (3, 3): sensor axes in base_link (URDF rpy)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


@dataclass(frozen=True)
class SourceParams:
    """One observation source (Nav2 collision monitor's source parameters, issue 25)."""

    type: str = spec(
        'scan', choices=SOURCE_TYPES,
        description="depth_image: a depth_node's hazard_scan; scan: sensor_msgs/LaserScan; "
                    'pointcloud: sensor_msgs/PointCloud2 (x, y, z fields); range: '
                    'sensor_msgs/Range (an ultrasonic cone: the whole cone at the reading is '
                    'a hazard)')
    topic: str = spec('scan', description='the topic the source publishes on')
    x: float = spec(0.0, unit='m', low=-5.0, high=5.0,
                    description='mounting in base_link (a static pose: tf2 is not installed '
                                'here): x ahead of the drive axle')
    y: float = spec(0.0, unit='m', low=-5.0, high=5.0, description='mounting: y to the left')
    z: float = spec(0.2, unit='m', low=-1.0, high=3.0,
                    description='mounting: z up (a base lidar about 0.2 m above the floor)')
    roll: float = spec(0.0, unit='rad', low=-math.pi, high=math.pi,
                       description='mounting: roll about x (R = Rz(yaw) Ry(pitch) Rx(roll))')
    pitch: float = spec(0.0, unit='rad', low=-math.pi / 2, high=math.pi / 2,
                        description='mounting: pitch about y (positive: looking down)')
    yaw: float = spec(0.0, unit='rad', low=-math.pi, high=math.pi,
                      description='mounting: yaw about z (pi: looking backwards)')
    min_height: float = spec(
        0.05, unit='m', low=-1.0, high=3.0,
        description='scan, pointcloud, range: returns below this height in base_link are not '
                    'hazards (the floor)')
    max_height: float = spec(
        2.0, unit='m', low=-1.0, high=3.0,
        description='scan, pointcloud, range: returns above this height are not hazards (the '
                    "chair passes under; a depth_image source's band is depth_node's)")
    source_timeout: float = spec(
        0.2, unit='s', low=0.05, high=0.5,
        description='silent (or stamped in the future or older), or blind (every bearing '
                    'without data), longer than this: what only this source covers is '
                    'unknown, and with no fresh source covering the direction of motion the '
                    'fail-safe stops it',
        reason='blind for 0.5 s at full speed is 0.63 m, more than the margin')
    enabled: bool = spec(True, description='false: the source is not subscribed to')
    fov: float = spec(
        2.0 * math.pi, unit='rad', low=0.01, high=2.0 * math.pi,
        description='the horizontal field of view about yaw the source covers: which '
                    'directions are unknown while it is silent, whether it sees ahead (0) or '
                    'behind (pi); a pointcloud is binned over it',
        reason='a field of view, at most a full turn')
    max_range: float = spec(
        5.0, unit='m', low=0.1, high=100.0,
        description='pointcloud: points farther than this from the sensor are not taken, and '
                    'its view clears remembered points to this range')

    def __post_init__(self) -> None:
        """Validate every field; ParameterError names it."""
        validate(self)
        if not self.min_height < self.max_height:
            raise ParameterError('max_height', f'must be > min_height {self.min_height:g} m, '
                                 f'got {self.max_height!r}')
        level = abs(self.roll) < 1e-9 and abs(self.pitch) < 1e-9
        if self.type in ('scan', 'range') and level and \
                not self.min_height <= self.z <= self.max_height:
            raise ParameterError('z', f'a level {self.type} at {self.z:g} m sees only its own '
                                 f'height, outside [min_height, max_height] = '
                                 f'[{self.min_height:g}, {self.max_height:g}] m: it would see '
                                 'no hazard')

    @property
    def mounting(self) -> tuple[float, float, float]:
        """Return the sensor's place and heading in the base_link plane (x, y [m], yaw [rad])."""
        return (self.x, self.y, self.yaw)

    def covers(self, direction: float) -> bool:
        """Return whether the source's field of view holds a base_link direction [rad].

        The field of view is fov about the mounting's yaw (0: ahead, pi: behind). A bearing
        from the sensor, not from the chair's centre: what it says of a direction is what the
        sensor's mounting makes of it.
        """
        return bool(abs(float(wrap(direction - self.yaw))) <= 0.5 * self.fov + 1e-9)


def default_source(camera_ahead: float, sensor_timeout: float) -> SourceParams:
    """Return the source of a node without observation_sources: depth_node's hazard_scan.

    The front camera at camera_ahead [m] on the chair's axis, looking ahead, its coverage the
    D435i's field of view, its timeout sensor_timeout [s] (the scan mode's before issue 25).
    """
    return SourceParams(type='depth_image', topic=DEPTH_NODE_SCAN_TOPIC, x=camera_ahead,
                        fov=D435I_HORIZONTAL_FOV, source_timeout=sensor_timeout)


class SourceScan(NamedTuple):
    """A source's message as a scan in the base_link plane (module docstring).

    bearings [rad] about the sensor's yaw, ranges [m] (REP 117 values), range_min and
    range_max [m], near [m] (per bin or one: how near the source sees the floor; hazards
    remembered nearer than it are below its view and kept).
    """

    bearings: NDArray[np.floating[Any]]
    ranges: NDArray[np.floating[Any]]
    range_min: float
    range_max: float
    near: NDArray[np.floating[Any]] | float = 0.0


def _level(source: SourceParams) -> bool:
    return abs(source.roll) < 1e-9 and abs(source.pitch) < 1e-9


def _from_base(source: SourceParams, points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return (bearings [rad] about the sensor's yaw, ranges [m]) of base_link points (N, 3)."""
    rel = points[:, :2] - np.array([source.x, source.y])
    return wrap(np.arctan2(rel[:, 1], rel[:, 0]) - source.yaw), np.hypot(rel[:, 0], rel[:, 1])


def _to_base(source: SourceParams, points: FloatArray) -> FloatArray:
    """Return sensor-frame points (N, 3) [m] in base_link."""
    moved: FloatArray = points @ rotation(source.roll, source.pitch, source.yaw).T + \
        np.array([source.x, source.y, source.z])
    return moved


def laser_scan(source: SourceParams, angle_min: float, angle_increment: float,
               ranges: ArrayLike, range_min: float, range_max: float) -> SourceScan:
    """Return a sensor_msgs/LaserScan (fields [rad, m]) as a SourceScan.

    A finite range outside [range_min, range_max] is discarded (NaN: the LaserScan
    definition). A level scanner (roll = pitch = 0: its plane at z, inside the height band by
    SourceParams) keeps its bearings; a tilted one has each return placed in 3-D, dropped
    (NaN) outside the height band, and its bearing and range taken in the base_link plane
    from the sensor's place.
    """
    r = np.asarray(ranges, float).reshape(-1)
    angles: FloatArray = float(angle_min) + float(angle_increment) * np.arange(r.size,
                                                                              dtype=float)
    if not (math.isfinite(range_min) and math.isfinite(range_max) and
            0.0 <= range_min < range_max):
        raise SourceFormatError(f'range_min {range_min!r} / range_max {range_max!r} m invalid')
    with np.errstate(invalid='ignore'):
        r = np.where(np.isfinite(r) & ((r < range_min) | (r > range_max)), np.nan, r)
    if _level(source):
        return SourceScan(angles, r, float(range_min), float(range_max), float(range_min))
    hit = np.isfinite(r)
    points = _to_base(source, np.column_stack([r[hit] * np.cos(angles[hit]),
                                               r[hit] * np.sin(angles[hit]),
                                               np.zeros(int(np.count_nonzero(hit)))]))
    bearing, distance = _from_base(source, points)
    band = (points[:, 2] >= source.min_height) & (points[:, 2] <= source.max_height)
    out = r.copy()
    out[np.flatnonzero(hit)] = np.where(band, distance, np.nan)
    angles = angles.copy()
    angles[np.flatnonzero(hit)] = bearing
    return SourceScan(angles, out, float(range_min), float(range_max), float(range_min))


def cloud_stride(count: int) -> int:
    """Return the stride a cloud of count points is read at (MAX_CLOUD_POINTS)."""
    return max(1, -(-int(count) // MAX_CLOUD_POINTS))


def cloud_xyz(field_names: list[str], offsets: list[int], datatypes: list[int],
              point_step: int, count: int, data: bytes, bigendian: bool = False) -> FloatArray:
    """Return the x, y, z (K, 3) [m] of a sensor_msgs/PointCloud2's data, read with numpy.

    field_names, offsets, datatypes: its PointField list (count 1 each); point_step [bytes];
    count: width x height. The three fields are read in place through one structured dtype
    (no per-point copy), every cloud_stride(count)-th point (all of them up to
    MAX_CLOUD_POINTS). Raises SourceFormatError naming what does not fit.
    """
    order = '>' if bigendian else '<'
    if point_step <= 0 or len(data) < point_step * count:
        raise SourceFormatError(f'point cloud of {count} points x {point_step} bytes holds '
                                f'{len(data)} bytes')
    formats, places = [], []
    for axis in ('x', 'y', 'z'):
        if axis not in field_names:
            raise SourceFormatError(f'point cloud has no {axis} field (fields: {field_names})')
        k = field_names.index(axis)
        kind = POINT_FIELD_TYPES.get(int(datatypes[k]))
        if kind is None:
            raise SourceFormatError(f'point cloud field {axis} has datatype {datatypes[k]}')
        offset = int(offsets[k])
        if offset < 0 or offset + int(kind[1]) > point_step:
            raise SourceFormatError(f'point cloud field {axis} at offset {offset} does not fit '
                                    f'a point of {point_step} bytes')
        formats.append(order + kind)
        places.append(offset)
    if len(set(places)) < 3:
        raise SourceFormatError(f'point cloud fields x, y, z share an offset ({places})')
    layout = np.dtype({'names': ['x', 'y', 'z'], 'formats': formats, 'offsets': places,
                       'itemsize': int(point_step)})
    points = np.frombuffer(data, layout, count=count)[::cloud_stride(count)]
    out = np.empty((len(points), 3))
    for column, axis in enumerate(('x', 'y', 'z')):
        out[:, column] = points[axis]
    return out


def point_cloud(source: SourceParams, points: ArrayLike) -> SourceScan:
    """Return sensor-frame points (N, 3) [m] as a SourceScan: the nearest per bearing bin.

    The points are placed in base_link by the mounting and binned by bearing over the fov
    about the sensor's yaw in POINTCLOUD_BIN_RAD bins. Those outside the height band or
    beyond max_range of the sensor are no hazards; each bin keeps its nearest hazard point
    at its own bearing. A bin without a hazard is +Inf (nothing in the band within
    max_range) only where the sensor saw out to max_range in it (a point, at any height, at
    max_range or beyond: a far wall, the floor that far); otherwise NaN: a bin whose view
    ends nearer (the floor seen to 2 m, then dark) or without a finite point tells nothing
    beyond, and a cloud without one (a covered lens) is blind. O(N): a 307,200-point cloud
    (a 640 x 480 camera) is one pass.
    """
    xyz = np.asarray(points, float).reshape(-1, 3)
    base = _to_base(source, xyz)
    base = base[np.all(np.isfinite(base), axis=1)]
    bearing, distance = _from_base(source, base)
    half = 0.5 * source.fov
    bins = max(1, int(math.ceil(source.fov / POINTCLOUD_BIN_RAD)))
    width = source.fov / bins
    bearings: FloatArray = -half + width * (np.arange(bins, dtype=float) + 0.5)
    in_fov = np.abs(bearing) <= half
    index = np.clip(((bearing + half) / width).astype(np.int64), 0, bins - 1)
    farthest = np.full(bins, -np.inf)
    np.maximum.at(farthest, index[in_fov], distance[in_fov])
    seen = farthest >= source.max_range
    hazard = in_fov & (base[:, 2] >= source.min_height) & (base[:, 2] <= source.max_height) & \
        (distance <= source.max_range)
    bearing, distance, index = bearing[hazard], distance[hazard], index[hazard]
    nearest = np.full(bins, np.inf)
    np.minimum.at(nearest, index, distance)
    # each bin's nearest point's own bearing (of equally near ones, any)
    at = distance == nearest[index]
    bearings[index[at]] = bearing[at]
    ranges = np.where(np.isfinite(nearest) | seen, nearest, np.nan)
    return SourceScan(bearings, ranges, 0.0, float(source.max_range), 0.0)


def range_cone(source: SourceParams, field_of_view: float, min_range: float,
               max_range: float, value: float) -> SourceScan:
    """Return a sensor_msgs/Range (an ultrasonic cone) as a SourceScan.

    The whole cone at the reading is a hazard: RANGE_CONE_BINS bearings across
    field_of_view [rad] (the message's; the source's fov where it is not positive), all at
    value [m]. REP 117: +Inf or above max_range nothing within range, -Inf or below min_range
    closer than min_range (a hazard there), NaN nothing told.
    """
    if not (math.isfinite(min_range) and math.isfinite(max_range) and
            0.0 <= min_range < max_range):
        raise SourceFormatError(f'min_range {min_range!r} / max_range {max_range!r} m invalid')
    cone = float(field_of_view) if math.isfinite(field_of_view) and field_of_view > 0.0 \
        else source.fov
    reading = float(value)
    if math.isfinite(reading):
        reading = -math.inf if reading < min_range else math.inf if reading > max_range \
            else reading
    bearings = np.linspace(-0.5 * cone, 0.5 * cone, RANGE_CONE_BINS)
    return SourceScan(bearings, np.full(RANGE_CONE_BINS, reading), float(min_range),
                      float(max_range), float(min_range))


__all__ = ['D435I_HORIZONTAL_FOV', 'DEFAULT_SOURCE', 'DEPTH_NODE_SCAN_TOPIC', 'MAX_CLOUD_POINTS',
           'POINTCLOUD_BIN_RAD', 'POINT_FIELD_TYPES', 'RANGE_CONE_BINS', 'SOURCE_TYPES',
           'SourceParams', 'SourceScan', 'cloud_stride', 'cloud_xyz', 'default_source',
           'laser_scan', 'point_cloud', 'range_cone', 'rotation', 'wrap']
