# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Depth images (D435i format) to the range of the nearest hazard ahead, REP 117 semantics.

Depth is the camera-frame Z [m] of each pixel. Encodings: 16UC1 / mono16 (unsigned mm,
0 = no data), 32FC1 (m, 0 or NaN = no data). The forward corridor is cut in the floor frame
(core/floor.py) from the pinhole intrinsics (fx, fy, cx, cy [px]) and the camera mounting:
height [m], pitch [rad, down positive] and roll [rad, right side down positive], as configured
or calibrated (`zcbf-assist calibrate`, floor_fit). Hazards: solid objects standing 0.05-1.6 m
above the floor in the corridor, and drop-offs (the floor ends). Distances are along the floor
in the chair's forward direction.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.close_hold import (
    HELD_POINTS_MAX,
    CloseHold,
    OdomHistory,
    camera_pose,
    to_odom,
)
from zcbf_assist.core.errors import ParameterError, ZcbfError
from zcbf_assist.core.floor import (
    FloorFitError,
    Mounting,
    camera_ahead_spec,
    fit_plane,
    mounting_difference,
    ray_factors,
)
from zcbf_assist.core.free_space import FREE_BIN_M
from zcbf_assist.core.own_motion import STILL_POINTS_MAX, StillWorldClosing, subsample
from zcbf_assist.core.parameters import spec, validate
from zcbf_assist.core.ray_bands import below_floor_mm, height_band, mm_interval, one_row_nearer

FloatArray = NDArray[np.float64]

#: encoding -> (little-endian dtype, bytes per pixel, metres per unit)
ENCODINGS: dict[str, tuple[np.dtype, int, float]] = {
    '16UC1': (np.dtype('<u2'), 2, 0.001), 'mono16': (np.dtype('<u2'), 2, 0.001),
    '32FC1': (np.dtype('<f4'), 4, 1.0)}


class DepthFormatError(ZcbfError, ValueError):
    """A depth image cannot be decoded; the message says which field is wrong."""


@dataclass(frozen=True)
class RawDepth:
    """A validated depth image before conversion: values in units of scale metres.

    values is a native-endian uint16 view of the message (16-bit encodings; 0 and 65535 are no
    data) or a float32 array in metres (32FC1).
    """

    values: NDArray[np.uint16] | NDArray[np.float32]
    scale: float

    @property
    def integer(self) -> bool:
        """Return True for the 16-bit encodings."""
        return self.values.dtype == np.uint16


def decode_depth_raw(encoding: str, width: int, height: int, step: int, is_bigendian: int,
                     data: bytes | bytearray | memoryview,
                     max_pixels: int | None = None) -> RawDepth:
    """Check every field of a depth image and return its values without copying (16-bit).

    A frame of more than max_pixels pixels is rejected before anything is converted.
    """
    if encoding not in ENCODINGS:
        raise DepthFormatError(f"encoding '{encoding}' is not supported (use "
                               f"{', '.join(ENCODINGS)})")
    dtype, size, scale = ENCODINGS[encoding]
    if width <= 0 or height <= 0:
        raise DepthFormatError(f'width x height must be positive, got {width} x {height}')
    if max_pixels is not None and width * height > max_pixels:
        raise DepthFormatError(f'frame {width} x {height} = {width * height} px exceeds '
                               f'max_pixels {max_pixels}')
    if step < width * size:
        raise DepthFormatError(f'step {step} < width * {size} = {width * size}')
    if len(data) < step * height:
        raise DepthFormatError(f'data has {len(data)} bytes, step * height = {step * height}')
    if is_bigendian:
        dtype = dtype.newbyteorder('>')
    buffer = np.frombuffer(data, dtype=np.uint8, count=step * height).reshape(height, step)
    raw = buffer[:, :width * size].view(dtype).reshape(height, width)
    if size == 2:
        if is_bigendian:
            raw = raw.astype(np.uint16)
        return RawDepth(raw, scale)
    depth = raw.astype(np.float32)
    depth[~(depth > 0.0)] = np.nan   # 0, negative and NaN: no data
    return RawDepth(depth, scale)


def decode_depth(encoding: str, width: int, height: int, step: int, is_bigendian: int,
                 data: bytes | bytearray | memoryview) -> NDArray[np.float32]:
    """Return depth [m] (H x W, float32, NaN = no data) after checking every field.

    In the 16-bit encodings 0 (the D435i's no-data value) and 65535 (the saturated value, 65.5 m,
    far beyond any stereo depth the camera reports) are both no data.
    """
    raw = decode_depth_raw(encoding, width, height, step, is_bigendian, data)
    if not raw.integer:
        return raw.values.astype(np.float32)
    depth = raw.values.astype(np.float32) * np.float32(raw.scale)
    depth[(raw.values == 0) | (raw.values == 0xFFFF)] = np.nan
    return depth


def percentile_linear(values: NDArray[np.float32], percent: float) -> float:
    """Return numpy's 'linear' percentile [same unit] from two order statistics (partition).

    np.percentile sorts more than it needs to; np.partition on the two neighbouring ranks
    gives the same interpolation, in float64, at about half the cost on 10^4-10^5 values.
    """
    n = values.size
    position = percent / 100.0 * (n - 1)
    low = int(math.floor(position))
    high = min(low + 1, n - 1)
    part = np.partition(values, (low, high) if high != low else low)
    a, b = float(part[low]), float(part[high])
    fraction = position - low
    # numpy's lerp: the form that is exact at the nearer end
    return b - (b - a) * (1.0 - fraction) if fraction >= 0.5 else a + (b - a) * fraction


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics from sensor_msgs/CameraInfo K: fx, fy, cx, cy [px]."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        """Reject a zero or non-finite focal length (an uncalibrated CameraInfo)."""
        if not (self.fx > 0 and self.fy > 0 and math.isfinite(self.fx)
                and math.isfinite(self.fy)):
            raise ParameterError('camera_info.k', f'fx, fy must be > 0, got {self.fx}, '
                                 f'{self.fy}')


#: The largest D435i depth stream, 1280 x 720 [px]: the default pixel budget of a frame.
D435I_MAX_PIXELS = 1280 * 720


@dataclass(frozen=True)
class DepthParams:
    """Parameters of the range extraction (names as the depth_node parameters)."""

    min_range: float = spec(0.28, unit='m', low=0.1, high=1.0,
                            description='REP 117 min_range (D435i minimum depth at full '
                                        'resolution)')
    max_range: float = spec(3.0, unit='m', low=0.5, high=20.0,
                            description='REP 117 max_range (D435i ideal range)')
    range_statistic: str = spec(
        'objects', choices=('objects', 'percentile'),
        description='objects: the nearest object with support of its own (object_min_rows '
                    'consecutive grid pixels in each of object_min_columns adjacent columns); '
                    'percentile: the percentile of all corridor pixels (before issue 11)')
    object_min_rows: int = spec(
        4, low=2, high=40,
        description='vertically consecutive grid pixels an object needs in a column',
        reason='fewer lets stereo speckle read as an obstacle')
    object_min_columns: int = spec(
        2, low=1, high=20, description='adjacent grid columns an object needs',
        reason='more misses a 1 cm pole (4 px at 1 m, 848x480)')
    percentile: float = spec(
        5.0, unit='%', low=0.0, high=25.0,
        description='range_statistic percentile: percentile of the corridor forward distances',
        reason='a high percentile reads through a near obstacle to what is behind it')
    min_points: int = spec(50, low=1, high=100_000,
                           description='supporting pixels needed for a reading')
    stride: int = spec(2, low=1, high=8, description='pixel subsampling (columns)',
                       reason='a coarser grid steps over thin obstacles')
    row_stride: int = spec(3, low=1, high=8, description='pixel subsampling (rows)',
                           reason='a coarser grid misses low kerbs at the far end')
    corridor_half_width: float = spec(
        0.40, unit='m', low=0.25, high=2.0, description='corridor lateral half width',
        reason='narrower than half a WHILL Model CR (0.554 m wide) leaves its sides unseen')
    corridor_min_height: float = spec(
        0.05, unit='m', low=0.0, high=0.2, description='corridor lower bound above the floor',
        reason='higher misses kerbs, feet and low boxes')
    corridor_max_height: float = spec(
        1.60, unit='m', low=0.9, high=3.0, description='corridor upper bound above the floor',
        reason="lower misses table tops at the rider's chest height")
    camera_height: float = spec(0.60, unit='m', low=0.0, high=3.0,
                                description='camera height above the floor')
    camera_pitch: float = spec(0.0, unit='rad', low=-1.5, high=1.5,
                               description='camera pitch, down positive')
    camera_roll: float = spec(0.0, unit='rad', low=-0.8, high=0.8,
                              description='camera roll about its optical axis, right side '
                                          'down positive (zcbf-assist calibrate)')
    dropoff_threshold: float = spec(
        0.08, unit='m', low=0.03, high=1.0,
        description='depth this far below the floor plane where the floor is expected is a '
                    'drop-off (the floor ends)',
        reason='lower reads floor noise as a drop-off; higher misses kerbs')
    dropoff_min_points: int = spec(30, low=1, high=100_000,
                                   description='below-floor grid pixels a drop-off needs')
    dropoff_min_columns: int = spec(
        3, low=1, high=100,
        description='grid columns a drop-off needs; it is read at the k-th nearest column',
        reason='fewer lets a reflection in a few columns read as a drop-off')
    dropoff_max_range: float = spec(
        2.0, unit='m', low=0.5, high=5.0,
        description='drop-offs are looked for up to this forward distance',
        reason='farther, a 1 deg error of the pitch (3.5 cm at 2 m) and the stereo noise '
               'approach dropoff_threshold: the floor reads as falling away (measured on the '
               'shared D4xx data)')
    free_min_fraction: float = spec(
        0.5, low=0.2, high=1.0,
        description='seen-free floor: a FREE_BIN_M band of the corridor floor counts as seen '
                    'free when this share of its pixels shows the floor (not dark, not below '
                    'it, nothing standing on it); obstacle_range/free ends at the first band '
                    'that does not',
        reason='lower lets a dark stairwell with a few speckles read as floor')
    floor_fit: str = spec(
        'off', choices=('off', 'startup', 'track'),
        description='off: the configured mounting; startup: fit the floor over the first '
                    'floor_fit_frames frames (NaN until then); track: startup, then refit '
                    'every floor_fit_every frames; fits are bounded by floor_fit_max_tilt and '
                    'floor_fit_max_height around the configured mounting')
    floor_fit_frames: int = spec(30, low=1, high=3000,
                                 description='frames of the startup floor fit')
    floor_fit_every: int = spec(15, low=1, high=3000,
                                description='frames between two tracking fits')
    floor_fit_max_tilt: float = spec(
        0.15, unit='rad', low=0.0, high=0.5,
        description='largest angle between a fitted and the configured floor normal',
        reason='larger lets a ramp or a large obstacle be taken for the floor')
    floor_fit_max_height: float = spec(
        0.10, unit='m', low=0.0, high=0.5,
        description='largest difference of a fitted from the configured camera height')
    window_fraction: float = spec(0.4, low=0.05, high=1.0,
                                  description='central window size without camera_info')
    close_hold_time: float = spec(
        1.0, unit='s', low=0.2, high=10.0,
        description='after a reading under close_threshold, a range that grows faster than '
                    'max_range_rate (or a dark corridor) is -Inf for this long',
        reason='shorter lets an obstacle that went under the minimum depth read as clear')
    close_threshold: float = spec(0.6, unit='m', low=0.1, high=3.0,
                                  description='readings below this start the close hold; '
                                              '>= min_range')
    max_range_rate: float = spec(
        3.0, unit='m/s', low=0.5, high=10.0,
        description='fastest a range can grow: chair reversing (1.25 m/s) plus an obstacle '
                    'walking away',
        reason='a larger value lets a jump to the background behind a close obstacle read '
               'as clear')
    dark_hold_fraction: float = spec(
        0.2, low=0.01, high=0.9,
        description='no-data fraction of the near corridor (its pixels at min_range at or '
                    'above the horizon) that keeps the close hold going, and turns +Inf into '
                    'NaN: an obstacle under the minimum depth')
    camera_ahead: float = camera_ahead_spec()
    camera_to_front: float = spec(
        0.0, unit='m', low=-0.5, high=1.5,
        description="forward distance from the camera to the chair's front (positive: the "
                    'camera sits behind it); obstacle_range is measured from the front')
    scan_bins: int = spec(
        64, low=8, high=1024,
        description='bearings of hazard_scan across the field of view (sensor_msgs/LaserScan)')
    scan_rate: float = spec(
        30.0, unit='Hz', low=0.0, high=1000.0,
        description='hazard_scan at most this often, by frame stamps (0: no scan); the scan '
                    'costs about 0.8 ms per 848x480 frame, the range 0.3 ms; the scan mode '
                    "lowers each hazard's range by closing_speed_bound x the scan's age, so "
                    'a slower scan makes it more cautious (15 Hz: it crawled through the 2-D '
                    'doorway)')
    scan_frame_id: str = spec(
        'camera_floor_frame',
        description='frame of hazard_scan: on the floor below the camera, x forward, y left')
    frame_id: str = spec('camera_depth_frame',
                         description='frame of obstacle_range and the corridor markers '
                                     '(x forward, z up, at the camera)')
    max_pixels: int = spec(
        D435I_MAX_PIXELS, unit='px', low=1_000, high=16_777_216,
        description='larger frames are rejected with an ERROR diagnostic (no range)',
        reason='the depth step must stay well inside sensor_timeout')

    def __post_init__(self) -> None:
        """Validate: bounds from the specs, then the ranges ordered."""
        validate(self)
        if not self.max_range > self.min_range:
            raise ParameterError('max_range', f'must be > min_range {self.min_range}, got '
                                 f'{self.max_range!r}')
        if not self.corridor_max_height > self.corridor_min_height:
            raise ParameterError('corridor_max_height', 'must be > corridor_min_height '
                                 f'{self.corridor_min_height}, got {self.corridor_max_height!r}')
        if self.close_threshold < self.min_range:
            raise ParameterError('close_threshold', f'must be >= min_range {self.min_range}, '
                                 f'got {self.close_threshold!r}')
        check_detectable(self)


    @property
    def clear_range(self) -> float:
        """Return how far ahead of the chair front a frame can vouch the floor is there [m].

        min(max_range, dropoff_max_range) - camera_to_front: drop-offs are searched that far
        (issue 22, finding 4), the far end of obstacle_range/free at most. Solid objects are
        searched to max_range: obstacle_range's max_range, the range bound's +Inf; the floor
        beyond the free end is the seen-free rule's (a still place, no closing speed).
        """
        return min(self.max_range, self.dropoff_max_range) - self.camera_to_front

    @property
    def mounting(self) -> Mounting:
        """Return the configured camera mounting."""
        return Mounting(self.camera_height, self.camera_pitch, self.camera_roll)


#: The depth profile a parameter set must see with (the smallest of the package's recordings,
#: bags/): width, height [px] and horizontal field of view [deg] of the D435i depth camera.
REFERENCE_PROFILE = (424, 240, 87.0)
#: The smallest object every parameter set must detect: a box this tall and wide [m] ...
REFERENCE_OBJECT_SIZE_M = 0.3
#: ... this far ahead [m] (or at max_range when nearer).
REFERENCE_OBJECT_RANGE_M = 2.0


def _grid_rays(stride: int, row_stride: int) -> tuple[FloatArray, FloatArray, float]:
    """Return the reference profile's grid ray slopes a (columns), b (rows) and f [px]."""
    width, height, hfov = REFERENCE_PROFILE
    f = (width / 2.0) / math.tan(math.radians(hfov) / 2.0)
    a = ((np.arange(0, width, stride) - (width - 1) / 2.0) / f).astype(np.float64)
    b = ((np.arange(0, height, row_stride) - (height - 1) / 2.0) / f).astype(np.float64)
    return a, b, f


def check_detectable(params: DepthParams) -> None:
    """Refuse a parameter set under which a hazard kind cannot be detected.

    Each bound is within its own range, but together they can switch a kind off (issue 22,
    finding 5). At the reference profile (REFERENCE_PROFILE: 424 x 240 px, 87 deg) and the
    configured mounting:
    - objects: object_min_rows consecutive grid rows span (object_min_rows - 1) x row_stride
      + 1 px, which must fit in a REFERENCE_OBJECT_SIZE_M box at REFERENCE_OBJECT_RANGE_M
      (likewise object_min_columns x stride);
    - drop-offs: a corridor-wide drop-off whose edge lies halfway between the near edge of the
      visible floor and min(max_range, dropoff_max_range) must show dropoff_min_points grid
      pixels below the floor in dropoff_min_columns grid columns (the floor expected beyond
      the edge, by the geometry of CorridorGeometry._floor_bounds). A mounting that sees no
      floor (a drop-off can never be seen) is the floor fit's and the calibration's concern.
    Raises ParameterError naming the parameter that cannot be met.
    """
    width, height, hfov = REFERENCE_PROFILE
    profile = f'{width}x{height} px, {hfov:g} deg'
    a, b, f = _grid_rays(params.stride, params.row_stride)
    distance = min(REFERENCE_OBJECT_RANGE_M, params.max_range)
    object_px = f * REFERENCE_OBJECT_SIZE_M / distance
    size = f'a {REFERENCE_OBJECT_SIZE_M:g} m box at {distance:g} m ({object_px:.0f} px at ' \
           f'{profile})'
    for name, count, step, stride_name in (
            ('object_min_rows', params.object_min_rows, params.row_stride, 'row_stride'),
            ('object_min_columns', params.object_min_columns, params.stride, 'stride')):
        span = (count - 1) * step + 1
        if span > object_px:
            raise ParameterError(name, f'{count} grid pixels at {stride_name} {step} span '
                                 f'{span} px, more than {size}: objects would not be seen')
    factors = ray_factors(a[None, :], b[:, None], params.mounting)
    with np.errstate(divide='ignore', invalid='ignore'):
        z_floor = np.where(factors.drop_per_z > 0, params.camera_height / factors.drop_per_z,
                           np.inf)
        forward = factors.forward_per_z * z_floor
        lateral = np.abs(factors.right_per_z) * z_floor
    search = min(params.max_range, params.dropoff_max_range)
    expected = np.isfinite(z_floor) & (lateral <= params.corridor_half_width) & \
        (forward >= 0.0) & (forward <= search)
    if not expected.any():
        return
    edge = (float(np.min(forward[expected])) + search) / 2.0
    beyond = expected & (forward >= edge)
    points = int(np.count_nonzero(beyond))
    columns = int(np.count_nonzero(beyond.any(axis=0)))
    where = f'a corridor-wide drop-off {edge:.2f} m ahead shows {{}} at {profile} (stride ' \
            f'{params.stride}, row_stride {params.row_stride})'
    if params.dropoff_min_points > points:
        raise ParameterError('dropoff_min_points', f'{params.dropoff_min_points} is more '
                             'than ' + where.format(f'{points} grid pixels') +
                             ': drop-offs would not be seen')
    if params.dropoff_min_columns > columns:
        raise ParameterError('dropoff_min_columns', f'{params.dropoff_min_columns} is more '
                             'than ' + where.format(f'{columns} grid columns') +
                             ': drop-offs would not be seen')


#: A drop-off edge within this of the near edge of the visible floor [m] is taken as at it
#: (or nearer): -Inf.
DROPOFF_NEAR_EDGE_M = 0.05


#: A floor pixel is seen free when its ray meets nothing higher than this above the floor [m]
#: before the floor (the floor's stereo noise at 2 m is about 0.012 m in height).
FREE_FLOOR_TOLERANCE_M = 0.03


def seen_free(geometry: CorridorGeometry, floor: NDArray[np.uint16], params: DepthParams
              ) -> tuple[float, float]:
    """Return (free, free_near) [m from the chair front]: the corridor floor seen free.

    floor: the grid rows geometry.floor_rows of a frame [mm]. A pixel where the floor is
    expected sees it free when its depth lies between above_mm (its ray meets something
    FREE_FLOOR_TOLERANCE_M above the floor first) and below_mm (dropoff_threshold below it):
    not dark, not a drop, nothing on it. Walking out from the near edge of the visible floor in
    bands of FREE_BIN_M, a band passes with free_min_fraction of its pixels seen free (bands
    the grid holds no pixel of pass); the free floor ends at the start of the last band that
    passed before the first that did not, or of the last band (a hazard may lie in a band
    that passed), at min(max_range, dropoff_max_range) at most: how far the drop-off search
    vouches; shortened by the floor a low face hides (FREE_FLOOR_TOLERANCE_M, camera height
    H). Free-space (seen-free) navigation: the chair moves only through space observed free
    (Tordesillas et al., FASTER, IROS 2019; Bajcsy et al., CDC 2019: unknown space is treated
    as occupied).
    """
    if not geometry.floor_expected_count:
        return math.nan, math.nan
    free_px = (floor > geometry.above_mm[geometry.floor_rows]) & \
        (floor <= geometry.below_mm[geometry.floor_rows]) & (geometry.free_band >= 0)
    seen = np.bincount(geometry.free_band[free_px], minlength=geometry.free_bands)
    short = np.flatnonzero(seen < params.free_min_fraction * geometry.free_band_pixels)
    near = geometry.floor_view_near
    passed = int(short[0]) if short.size else geometry.free_bands
    far = min(near + FREE_BIN_M * (passed - 1), geometry.free_search)
    # a face standing FREE_FLOOR_TOLERANCE_M or more at d hides the floor behind it up to
    # d / (1 - tolerance / H) from the camera as 'floor seen free': the hazard is no farther
    # than far (1 - tolerance / H)
    far *= max(1.0 - FREE_FLOOR_TOLERANCE_M / geometry.mounting.height, 0.0)
    front = params.camera_to_front
    return max(far - front, 0.0), max(near - front, 0.0)


@dataclass(frozen=True)
class RangeReading:
    """A REP 117 range [m] with its supporting pixel count and a reason.

    value: finite, +inf (nothing within max_range), -inf (closer than min_range) or NaN (this
    frame tells nothing); the nearer of the two kinds of hazard:
    solid (an object standing in the corridor) and dropoff (where the floor ends; +inf: the
    floor goes on, NaN: no floor seen). kind names the nearer; floor_no_data is the no-data
    fraction where the floor is expected (black carpet, sunlight: not a drop-off).
    dropoff_near: the nearest drop-off range that can be seen [m from the chair front] (the
    near edge of the visible floor); a drop-off inside it reads -Inf.
    free, free_near: the corridor floor this frame saw free, from free_near (the near edge of
    the visible floor) to free [m from the chair front] (free <= free_near: none seen beyond
    the near edge: dark, covered, a step or an object on it); NaN: no floor is expected in
    the corridor (no camera_info, or a camera that does not look at the floor).
    """

    value: float
    support: int
    reason: str
    solid: float = math.nan
    dropoff: float = math.inf
    kind: str = 'solid'
    floor_no_data: float = 0.0
    dropoff_near: float = 0.0
    free: float = math.nan
    free_near: float = math.nan
    #: the chair's still-world coordinate at this frame [m] (core/own_motion.py: what its
    #: own motion took off a still world's range, summed frame to frame; NaN: none)
    own: float = math.nan

    def min_range(self, params: DepthParams) -> float:
        """Return the REP 117 min_range of this reading [m from the chair front].

        The camera's (min_range - camera_to_front), or for a drop-off the near edge of the
        visible floor: closer than that a drop-off cannot be followed (it reads -Inf).
        """
        camera = max(params.min_range - params.camera_to_front, 0.0)
        return max(camera, self.dropoff_near) if self.kind == 'dropoff' else camera


def _kth_smallest(values: NDArray[np.float32], k: int) -> float:
    """Return the k-th smallest value (1-based) of a non-empty array."""
    k = min(k, values.size)
    return float(np.partition(values, k - 1)[k - 1])


class CorridorGeometry:
    """Per-pixel corridor and floor bounds on the stride grid.

    One image size, intrinsics and mounting (see core/floor.py for the frames).

    For a pixel of factors (forward, right, drop) per metre of depth Z, the point is
    forward = Z forward, lateral = Z |right|, height = H - Z drop above the floor; all linear in
    Z, so the corridor is an interval of Z per pixel (_integer_bounds). Where the pixel's ray
    meets the floor inside the corridor (drop > 0), the floor is expected at Z_f = H / drop;
    a depth beyond (H + dropoff_threshold) / drop lies below the floor: the floor ended
    before forward_f = Z_f forward, and after the floor point of the grid row nearer to the
    chair, the distance the drop-off is reported at (no farther than the edge).
    """

    def __init__(self, intrinsics: Intrinsics | None, width: int, height: int,
                 params: DepthParams, mounting: Mounting) -> None:
        """Precompute the subsampled pixel factors."""
        self.width, self.height = width, height
        self.mounting = mounting
        rows = np.arange(0, height, params.row_stride)
        cols = np.arange(0, width, params.stride)
        self.intrinsics = intrinsics
        self.window = intrinsics is None
        if intrinsics is None:
            half_w = int(width * params.window_fraction / 2)
            half_h = int(height * params.window_fraction / 2)
            rows = rows[(rows >= height // 2 - half_h) & (rows < height // 2 + half_h)]
            cols = cols[(cols >= width // 2 - half_w) & (cols < width // 2 + half_w)]
        self.rows, self.cols = rows, cols
        self.row_step, self.col_step = params.row_stride, params.stride
        shape = (rows.size, cols.size)
        #: grid pixels that see the corridor at min_range and never the floor (at or above
        #: the horizon): where an obstacle under the minimum depth is dark, a dark floor never
        self.near: NDArray[np.bool_] = np.ones(shape, dtype=bool)
        self.near_index: NDArray[np.intp] = np.flatnonzero(self.near)
        # window: every valid pixel counts, at its depth; no floor is known
        self.lo_mm = np.ones(shape, dtype=np.uint16)
        self.hi_mm = np.full(shape, 65534, dtype=np.uint16)
        #: the still-world points' grid pixels (flat indices) and their factors
        self.band_index: NDArray[np.intp] = np.zeros(0, dtype=np.intp)
        self.band_lo_mm = self.band_hi_mm = np.zeros(0, dtype=np.uint16)
        self.band_forward_per_mm = self.band_right_per_mm = np.zeros(0, dtype=np.float32)
        self.forward_per_mm = np.full(shape, 0.001, dtype=np.float32)
        self.right_per_mm = np.zeros(shape, dtype=np.float32)
        self.view_tan = math.inf
        self.below_mm = np.full(shape, 0xFFFF, dtype=np.uint16)
        self.floor_expected = np.zeros(shape, dtype=bool)
        self.floor_forward = np.full(shape, np.inf, dtype=np.float32)
        self.floor_near_forward = self.floor_forward
        self.floor_view_near = math.inf
        self.floor_expected_count = 0
        self.above_mm = np.zeros(shape, dtype=np.uint16)
        self.free_search = math.nan
        self.free_band: NDArray[np.intp] = np.zeros((0, cols.size), dtype=np.intp)
        self.free_bands = 0
        self.free_band_pixels: NDArray[np.intp] = np.zeros(0, dtype=np.intp)
        #: the grid rows where the floor is expected somewhere (the drop-off test runs there)
        self.floor_rows = slice(0, 0)
        self.a: NDArray[np.float64] = np.zeros(cols.size)
        self.b: NDArray[np.float64] = np.zeros(rows.size)
        if intrinsics is None:
            return
        self.a = ((cols - intrinsics.cx) / intrinsics.fx).astype(np.float64)
        self.b = ((rows - intrinsics.cy) / intrinsics.fy).astype(np.float64)
        factors = ray_factors(self.a[None, :], self.b[:, None], mounting)
        self.forward = factors.forward_per_z
        self.lateral = np.abs(factors.right_per_z)
        self.right_per_mm = (factors.right_per_z.astype(float) * 0.001).astype(np.float32)
        with np.errstate(divide='ignore', invalid='ignore'):
            ahead = self.forward > 0
            #: tan of the horizontal half view (right / forward at the image's widest)
            self.view_tan = float(np.max(self.lateral[ahead] / self.forward[ahead])) \
                if np.any(ahead) else 0.0
        self.drop = factors.drop_per_z
        z = params.min_range
        height_at = mounting.height - z * self.drop
        self.near = ((z * self.lateral <= params.corridor_half_width)
                     & (height_at >= params.corridor_min_height)
                     & (height_at <= params.corridor_max_height) & (self.drop <= 0.0))
        # flat indices: taking them is faster than a boolean mask over the whole grid
        self.near_index = np.flatnonzero(self.near)
        self._integer_bounds(params)
        self._floor_bounds(params)

    def grid(self, values: NDArray[np.uint16]) -> NDArray[np.uint16]:
        """Return the grid pixels of a 16-bit image, contiguous.

        Every later pass is faster on a contiguous array than on a strided view by more than
        the copy costs.
        """
        if self.window:
            return values[np.ix_(self.rows, self.cols)]
        return np.ascontiguousarray(values[::self.row_step, ::self.col_step])

    def _integer_bounds(self, params: DepthParams) -> None:
        """Precompute, per pixel, the depths [mm] for which it lies inside the corridor.

        lateral |right| Z <= half width and min height <= H - Z drop <= max height are linear in
        Z, so each pixel is inside for Z in [lo, hi]; on 16-bit depth in mm the test is two
        integer comparisons, lo = ceil(1000 Z_lo) >= 1 and hi = floor(1000 Z_hi) <= 65534
        (0 and 65535 are no data).
        """
        lateral = self.lateral.astype(float)
        drop = self.drop.astype(float)
        band = (drop, self.mounting.height, params.corridor_min_height,
                params.corridor_max_height)
        with np.errstate(divide='ignore', invalid='ignore'):
            wide = np.where(lateral > 0, params.corridor_half_width / lateral, np.inf)
            # the height band across the whole view to max_range (no lateral limit): the
            # points a turn can bring into the corridor (core/own_motion.py)
            far = np.where(self.forward > 0, params.max_range / self.forward, 0.0)
        # behind the camera (forward <= 0) is never ahead
        low, high, never = height_band(*band, np.where(self.forward > 0, wide, 0.0))
        self.lo_mm, self.hi_mm = mm_interval(low, high, never)
        _low, band_high, _never = height_band(*band, far)
        band_lo, band_hi = mm_interval(low, band_high, never)
        self.forward_per_mm = (self.forward.astype(float) * 0.001).astype(np.float32)
        # at most STILL_POINTS_MAX grid pixels that can be in the band, evenly spread
        can = subsample(np.flatnonzero(band_lo <= band_hi), STILL_POINTS_MAX)
        self.band_index = can
        self.band_lo_mm, self.band_hi_mm = band_lo.ravel()[can], band_hi.ravel()[can]
        self.band_forward_per_mm = self.forward_per_mm.ravel()[can]
        self.band_right_per_mm = self.right_per_mm.ravel()[can]

    def _floor_bounds(self, params: DepthParams) -> None:
        """Precompute where the floor is expected and the depth [mm] below which it is not."""
        height = self.mounting.height
        drop = self.drop.astype(float)
        with np.errstate(divide='ignore', invalid='ignore'):
            z_floor = np.where(drop > 0, height / drop, np.inf)
            forward = self.forward * z_floor
            expected = ((drop > 0) & (self.lateral * z_floor <= params.corridor_half_width)
                        & (forward >= 0.0)
                        & (forward <= min(params.max_range, params.dropoff_max_range)))
        self.floor_expected = expected
        self.floor_expected_count = int(np.count_nonzero(expected))
        rows = np.flatnonzero(expected.any(axis=1))
        self.floor_rows = slice(int(rows[0]), int(rows[-1]) + 1) if rows.size else slice(0, 0)
        self.below_mm = below_floor_mm(expected, drop, height, params.dropoff_threshold)
        # a depth at or under this [mm] meets something standing FREE_FLOOR_TOLERANCE_M or
        # more above the floor before the floor: the floor there is not seen free
        above = np.where(expected, np.floor((height - FREE_FLOOR_TOLERANCE_M) / drop
                                            * 1000.0), 65535.0)
        self.above_mm = np.clip(above, 0, 65535).astype(np.uint16)
        self.free_search = min(params.max_range, params.dropoff_max_range)
        self.floor_forward = np.where(expected, forward, np.inf).astype(np.float32)
        self.floor_near_forward = one_row_nearer(self.floor_forward)
        if self.floor_expected_count:
            self.floor_view_near = float(np.min(self.floor_forward[expected]))
            # seen-free bands of FREE_BIN_M from the near edge of the visible floor
            band = np.floor((forward - self.floor_view_near) / FREE_BIN_M)
            self.free_band = np.where(expected, band, -1).astype(np.intp)[self.floor_rows]
            self.free_bands = int(np.max(self.free_band)) + 1
            self.free_band_pixels = np.bincount(self.free_band[self.free_band >= 0],
                                                minlength=self.free_bands)

    def optical_points(self, grid: NDArray[np.uint16], mask: NDArray[np.bool_]
                       ) -> NDArray[np.float64]:
        """Return the masked grid pixels as optical-frame points (N x 3) [m]."""
        rows, cols = np.nonzero(mask)
        z = grid[rows, cols].astype(np.float64) * 0.001
        return np.stack([self.a[cols] * z, self.b[rows] * z, z], axis=1)


def nearest_object(forward: NDArray[np.float32], min_rows: int, min_columns: int) -> float:
    """Return the nearest forward distance [m] held by an object with support of its own.

    forward: grid of corridor forward distances (inf outside the corridor or no data). A
    column holds an object at d when min_rows vertically consecutive pixels are all within d
    (the smallest sliding maximum); the object needs min_columns adjacent columns (the
    smallest sliding maximum across columns). Isolated speckle, shorter than min_rows or
    narrower than min_columns, never sets the range; a thin pole several pixels wide does.
    """
    rows, cols = forward.shape
    if rows < min_rows or cols < min_columns:
        return math.inf
    run = forward[:rows - min_rows + 1].copy()
    for i in range(1, min_rows):
        np.maximum(run, forward[i:rows - min_rows + 1 + i], out=run)
    column = run.min(axis=0)
    wide = column[:cols - min_columns + 1]
    for j in range(1, min_columns):
        wide = np.maximum(wide, column[j:cols - min_columns + 1 + j])
    return float(wide.min())


#: Points a floor fit draws per frame, and the most it keeps in all.
FLOOR_FIT_POINTS_PER_FRAME = 1500
FLOOR_FIT_MAX_POINTS = 20_000
#: Inlier distance of the online floor fit [m], and the inlier fraction it must reach.
FLOOR_FIT_INLIER_M = 0.02
FLOOR_FIT_MIN_INLIERS = 0.5
#: Fewest floor points a fit is made from.
FLOOR_FIT_MIN_POINTS = 300


class FloorTracker:
    """The floor fit of depth_node (floor_fit = startup | track).

    Bounded around the configured mounting.

    startup: the first floor_fit_frames frames are fitted together (RANSAC, core/floor.py);
    until a fit within floor_fit_max_tilt / floor_fit_max_height of the configured mounting is
    found, there is no mounting and no range (NaN: the assist stops). track: after that, every
    floor_fit_every frames the pixels within 0.1 m of the current floor are refitted; a fit
    with fewer than FLOOR_FIT_MIN_POINTS points or FLOOR_FIT_MIN_INLIERS inliers (an obstacle
    covers the floor), or outside the bounds, is refused and the current mounting kept.
    """

    def __init__(self, params: DepthParams) -> None:
        """Start with no fit (off: the configured mounting)."""
        self.params = params
        self.configured = params.mounting
        self.mounting: Mounting | None = self.configured if params.floor_fit == 'off' else None
        self.status = 'configured mounting' if params.floor_fit == 'off' else 'fitting'
        self._points: list[FloatArray] = []
        self._since_fit = 0
        self._rng = np.random.default_rng(0)
        self.fits = 0
        self.refused = 0

    def wants(self) -> bool:
        """Count one frame; return True when it is used for a fit.

        Called once for every frame (fitted or not): track refits every floor_fit_every frames
        after the startup fit.
        """
        p = self.params
        if p.floor_fit == 'off':
            return False
        if self.mounting is None:
            return True
        self._since_fit += 1
        if p.floor_fit != 'track' or self._since_fit < p.floor_fit_every:
            return False
        self._since_fit = 0
        return True

    def add(self, geometry: CorridorGeometry, grid: NDArray[np.uint16]) -> bool:
        """Use one frame's grid for the fit; return True when the mounting changed.

        geometry is that of the current (or the configured) mounting.
        """
        if self.mounting is None:
            # below the horizon, within 4 m: the floor and what stands on it
            mask = (grid > 0) & (grid < 4000) & (geometry.drop > 0.0)
        else:
            depth = grid.astype(np.float32) * 0.001
            height = self.mounting.height - depth * geometry.drop
            mask = (grid > 0) & (grid != 0xFFFF) & (np.abs(height) <= 0.1)
        points = geometry.optical_points(grid, mask)
        if points.shape[0] > FLOOR_FIT_POINTS_PER_FRAME:
            points = points[self._rng.choice(points.shape[0], FLOOR_FIT_POINTS_PER_FRAME,
                                              replace=False)]
        if self.mounting is None:
            self._points.append(points)
            if len(self._points) < self.params.floor_fit_frames:
                self.status = f'fitting the floor: {len(self._points)} of ' \
                              f'{self.params.floor_fit_frames} frames'
                return False
            points = np.concatenate(self._points)
            self._points = []
        return self._fit(points)

    def _fit(self, points: FloatArray) -> bool:
        p = self.params
        if points.shape[0] < FLOOR_FIT_MIN_POINTS:
            return self._refuse(f'{points.shape[0]} floor points (< {FLOOR_FIT_MIN_POINTS}): '
                                'the floor is covered or out of view')
        try:
            fit = fit_plane(points, FLOOR_FIT_INLIER_M, prior=self.configured,
                            max_prior_angle=p.floor_fit_max_tilt + 0.05, seed=self.fits)
        except FloorFitError as error:
            return self._refuse(str(error))
        tilt, height = mounting_difference(fit.mounting, self.configured)
        if fit.inlier_fraction < FLOOR_FIT_MIN_INLIERS:
            return self._refuse(f'floor fit inliers {fit.inlier_fraction:.0%} '
                                f'(< {FLOOR_FIT_MIN_INLIERS:.0%}): the floor is covered')
        if tilt > p.floor_fit_max_tilt or height > p.floor_fit_max_height:
            return self._refuse(f'floor fit {math.degrees(tilt):.1f} deg / {height:.3f} m from '
                                'the configured mounting (bounds floor_fit_max_tilt '
                                f'{math.degrees(p.floor_fit_max_tilt):.1f} deg, '
                                f'floor_fit_max_height {p.floor_fit_max_height:.3f} m)')
        self.fits += 1
        self.mounting = fit.mounting
        m = fit.mounting
        self.status = (f'floor fit: height {m.height:.3f} m, pitch {math.degrees(m.pitch):.2f} '
                       f'deg, roll {math.degrees(m.roll):.2f} deg, inliers '
                       f'{fit.inlier_fraction:.0%}, RMS {1000 * fit.rms_residual:.1f} mm')
        return True

    def _refuse(self, why: str) -> bool:
        self.refused += 1
        self.status = f'floor fit refused: {why}' + (
            '' if self.mounting is not None else ' (no mounting yet: no range)')
        return False


class DepthProcessor:
    """Stateful depth-to-range logic shared by depth_node and the offline mode.

    The range is the nearer hazard of two kinds in the floor-frame corridor (CorridorGeometry):
    a solid object (range_statistic) or a drop-off (the floor ends). The close hold (a range
    can only grow as fast as physics allows) applies to solid objects: after a reading r_c
    under close_threshold at stamp t_c, a reading larger than r_c + max_range_rate (t - t_c)
    within close_hold_time, +Inf included, is -Inf ("too close to measure"), whatever its
    support: an obstacle under the D435i's minimum depth is no data, and what stays valid
    around it is the background. While the near corridor (its pixels at min_range) stays dark
    (no-data fraction >= dark_hold_fraction) the hold is renewed: the obstacle is still there.
    With odometry (on_odom) the held reading is a place that follows the chair's own motion:
    the hold ends when a turn or the travel took it out of the corridor, and reads its
    forward distance while it is beside the view (core/close_hold.py, issue 27).
    Without a hold, a dark near corridor with nothing valid in range is NaN (tells nothing; the
    assist stops), never +Inf: a start next to an obstacle under the minimum depth.
    """

    def __init__(self, params: DepthParams | None = None) -> None:
        """Start with no intrinsics (central window) and no recent close reading."""
        self.params = params or DepthParams()
        self.intrinsics: Intrinsics | None = None
        self._geometry: CorridorGeometry | None = None
        self.floor = FloorTracker(self.params)
        self.hold = CloseHold()
        self.odometry = OdomHistory()
        #: the chair's still-world coordinate (core/own_motion.py), with the odometry
        self.still = StillWorldClosing()

    @property
    def mounting(self) -> Mounting | None:
        """Return the mounting in use (None while the startup floor fit runs)."""
        return self.floor.mounting

    def set_params(self, params: DepthParams) -> None:
        """Apply new (validated) parameters.

        Intrinsics and the close hold are kept; the floor fit restarts when the mounting or
        the fit settings changed.
        """
        old = self.params
        self.params = params
        self._geometry = None
        keys = ('camera_height', 'camera_pitch', 'camera_roll', 'floor_fit', 'floor_fit_frames',
                'floor_fit_max_tilt', 'floor_fit_max_height')
        if any(getattr(old, k) != getattr(params, k) for k in keys):
            self.floor = FloorTracker(params)
        else:
            self.floor.params = params

    def set_intrinsics(self, intrinsics: Intrinsics | None) -> None:
        """Use the forward corridor from these intrinsics (None: central window)."""
        if intrinsics != self.intrinsics:
            self.intrinsics = intrinsics
            self._geometry = None

    def set_camera_info(self, k: Sequence[float], width: int, height: int) -> str:
        """Take a sensor_msgs/CameraInfo K (row-major 3x3) [px]; '' or why it is unusable.

        fx = K[0], fy = K[4], cx = K[2], cy = K[5]; an unusable one leaves the central window.
        """
        try:
            self.set_intrinsics(Intrinsics(float(k[0]), float(k[4]), float(k[2]),
                                           float(k[5]), int(width), int(height)))
        except (ParameterError, IndexError) as error:
            self.set_intrinsics(None)
            return str(error) or type(error).__name__
        return ''

    def _geometry_for(self, width: int, height: int,
                      mounting: Mounting | None = None) -> CorridorGeometry:
        intr = self.intrinsics
        if intr is not None and (intr.width, intr.height) != (width, height):
            intr = None   # camera_info of another stream: fall back to the window
        mounting = mounting or self.floor.mounting or self.params.mounting
        geometry = self._geometry
        if geometry is None or (geometry.width, geometry.height) != (width, height) or \
                geometry.intrinsics is not intr or geometry.mounting != mounting:
            geometry = CorridorGeometry(intr, width, height, self.params, mounting)
            self._geometry = geometry
        return geometry

    def process(self, depth: NDArray[np.float32], stamp: float,
                now: float | None = None) -> RangeReading:
        """Return the range of the nearest hazard ahead [m] in a depth image [m] (NaN = none).

        The image is taken to the 16-bit millimetre grid of the D435i (process_raw).
        """
        with np.errstate(invalid='ignore'):
            valid = np.isfinite(depth) & (depth > 0.0)
            mm = np.where(valid, np.minimum(np.rint(depth * 1000.0), 65535.0), 0.0)
        return self.process_raw(RawDepth(mm.astype(np.uint16), 0.001), stamp, now)

    def process_raw(self, raw: RawDepth, stamp: float, now: float | None = None) -> RangeReading:
        """Return the range of the nearest hazard ahead [m] in a decoded image.

        stamp [s] is the capture stamp; now [s] the node's clock at reception (default: the
        stamp), on which the close hold is timed: a glitch of the stamps cannot end it early.
        16-bit depth never becomes a float image.
        """
        if not raw.integer:
            return self.process(raw.values.astype(np.float32), stamp, now)
        values: NDArray[np.uint16] = raw.values      # type: ignore[assignment]
        now = stamp if now is None else now
        p = self.params
        if self.intrinsics is not None and self.floor.wants():
            geometry = self._geometry_for(values.shape[1], values.shape[0])
            if not geometry.window:
                self.floor.add(geometry, geometry.grid(values))
        if self.floor.mounting is None:
            why = self.floor.status if self.intrinsics is not None else \
                'the floor fit waits for camera_info (it needs the intrinsics)'
            return RangeReading(math.nan, 0, why, kind='none')
        geometry = self._geometry_for(values.shape[1], values.shape[0])
        grid = geometry.grid(values)
        inside = (grid >= geometry.lo_mm) & (grid <= geometry.hi_mm)
        support = int(np.count_nonzero(inside))
        if p.range_statistic == 'percentile':
            value = (percentile_linear(grid[inside] * geometry.forward_per_mm[inside],
                                       p.percentile) if support >= p.min_points else math.nan)
        else:
            forward = np.full(grid.shape, np.inf, dtype=np.float32)
            np.multiply(grid, geometry.forward_per_mm, out=forward, where=inside)
            value = nearest_object(forward, p.object_min_rows, p.object_min_columns)

        def dark() -> float:
            near = np.take(grid, geometry.near_index)
            if not near.size:
                return 0.0
            return float(np.count_nonzero((near == 0) | (near == 0xFFFF))) / near.size
        solid = self._reading(value, support, stamp, now, dark,
                              lambda: self._close_points(geometry, grid, inside, stamp),
                              geometry.view_tan)
        reading, edge_forward, edge_right = self._with_dropoff(solid, geometry, grid)
        return replace(reading, own=self._own(geometry, grid, stamp, edge_forward, edge_right))

    def _own(self, geometry: CorridorGeometry, grid: NDArray[np.uint16], stamp: float,
             edge_forward: FloatArray, edge_right: FloatArray) -> float:
        """Return the still-world chair coordinate of this frame [m] (core/own_motion.py).

        The hazard points: the grid pixels in the corridor's height band across the view (to
        max_range; at most STILL_POINTS_MAX of the grid, evenly spread) and the drop-off
        edge's floor points, in the camera floor frame.
        """
        pose = None if geometry.window else self._camera_pose(stamp)
        if pose is None:
            return self.still.update(None, self.odometry.epoch, edge_forward, edge_right, 0.0)
        depth = grid.ravel()[geometry.band_index]
        band = (depth >= geometry.band_lo_mm) & (depth <= geometry.band_hi_mm)
        depth = depth[band].astype(np.float64)
        forward = np.concatenate([depth * geometry.band_forward_per_mm[band], edge_forward])
        right = np.concatenate([depth * geometry.band_right_per_mm[band], edge_right])
        return self.still.update(pose, self.odometry.epoch, forward, right,
                                 self.params.corridor_half_width, geometry.view_tan)

    def _with_dropoff(self, solid: RangeReading, geometry: CorridorGeometry,
                      grid: NDArray[np.uint16]) -> tuple[RangeReading, FloatArray, FloatArray]:
        """Return the nearer of the solid reading and the drop-off seen in grid.

        A drop-off at the near edge of the visible floor (floor_view_near) may be nearer still:
        it is -Inf. The solid reading's -Inf and NaN stand (too close / tells nothing). Also
        returned: the floor points (forward, right [m], camera floor frame) where each grid
        column's floor ends (none without a drop-off).
        """
        p = self.params
        n_expected = geometry.floor_expected_count
        no_edge = np.zeros(0)
        if not n_expected:
            return (replace(solid, solid=solid.value, dropoff=math.nan, kind='solid'),
                    no_edge, no_edge)
        rows = geometry.floor_rows
        floor = grid[rows]
        floor_no_data = float(np.count_nonzero(
            (floor == 0) & geometry.floor_expected[rows])) / n_expected
        below = (floor > geometry.below_mm[rows]) & (floor != 0xFFFF)
        count = int(np.count_nonzero(below))
        dropoff, why = math.inf, ''
        edge_forward = edge_right = no_edge
        if count >= p.dropoff_min_points:
            # each column's nearest below-floor pixel, at the floor point of the row before it
            edges = np.where(below, geometry.floor_near_forward[rows], np.float32(np.inf))
            row = edges.argmin(axis=0)
            columns = np.arange(edges.shape[1])
            column = edges[row, columns]
            edge = _kth_smallest(column, p.dropoff_min_columns)
            seen = np.isfinite(column)
            # the floor point's right offset: forward x (right per forward) of its pixel
            per = geometry.right_per_mm[rows][row, columns] / \
                geometry.forward_per_mm[rows][row, columns]
            edge_forward = column[seen].astype(np.float64)
            edge_right = (edge_forward * per[seen]).astype(np.float64)
        near_edge = geometry.floor_view_near + DROPOFF_NEAR_EDGE_M
        if count >= p.dropoff_min_points and math.isfinite(edge):
            if edge <= near_edge:
                dropoff, why = -math.inf, 'drop-off at the near edge of the visible floor: ' \
                                          'closer than can be seen'
            else:
                dropoff = max(edge - p.camera_to_front, 0.0)
                why = f'drop-off {dropoff:.2f} m ahead ({count} px below the floor)'
        free, free_near = seen_free(geometry, floor, p)
        out = replace(solid, solid=solid.value, dropoff=dropoff, kind='solid',
                      floor_no_data=floor_no_data, free=free, free_near=free_near,
                      dropoff_near=max(near_edge - p.camera_to_front, 0.0)
                      if math.isfinite(near_edge) else 0.0)
        if math.isnan(solid.value) or solid.value == -math.inf or not dropoff < solid.value:
            return out, edge_forward, edge_right
        return replace(out, value=dropoff, reason=why, kind='dropoff'), edge_forward, edge_right

    def on_odom(self, stamp: float, x: float, y: float, heading: float, v: float = 0.0,
                omega: float = 0.0) -> str:
        """Take the chair's odometry pose [m, rad] and twist [m/s, rad/s] stamped at stamp [s].

        The close hold follows the chair's motion with it (core/close_hold.py). Returns '' or
        why the pose was ignored.
        """
        return self.odometry.add(stamp, x, y, heading, v, omega)

    def on_clock_jump(self) -> None:
        """Forget the odometry (its stamps and the images' are on the clock that jumped)."""
        self.odometry.clear()

    def _camera_pose(self, stamp: float) -> tuple[float, float, float] | None:
        base = self.odometry.pose_at(stamp)
        return None if base is None else camera_pose(base, self.params.camera_ahead)

    def _close_points(self, geometry: CorridorGeometry, grid: NDArray[np.uint16],
                      inside: NDArray[np.bool_], stamp: float) -> FloatArray | None:
        """Return the corridor points under close_threshold in odometry (N x 2) [m].

        None without intrinsics or without odometry at the capture stamp.
        """
        pose = None if geometry.window else self._camera_pose(stamp)
        if pose is None:
            return None
        depth = grid[inside].astype(np.float64)
        forward = depth * geometry.forward_per_mm[inside]
        close = forward <= self.params.close_threshold
        right = depth[close] * geometry.right_per_mm[inside][close]
        return subsample(to_odom(pose, forward[close], right), HELD_POINTS_MAX)

    def _reading(self, value: float, support: int, stamp: float, now: float,
                 dark: Callable[[], float],
                 close_points: Callable[[], FloatArray | None] = lambda: None,
                 view_tan: float = math.inf) -> RangeReading:
        """Return the REP 117 reading of a solid object at forward distance value [m].

        support is the number of corridor pixels; stamp [s] the capture stamp, now [s] the
        node's clock at reception (CloseHold.age). dark() is the no-data fraction of the near
        corridor, computed only when it matters; close_points() the corridor points of a close
        reading in odometry (None: no place), view_tan the camera's horizontal half view. A
        hold started by a measured close reading gives -Inf (closer than min_range) while its
        place is in the corridor and in view, the place's forward distance while it is in the
        corridor beside the view, and ends once the chair's own motion took it out of the
        corridor (core/close_hold.py); one started by a dark near corridor alone gives NaN
        (too close, or no return: unknown).
        """
        p = self.params
        hold = self.hold
        age = hold.age(stamp, now)
        holding = age <= p.close_hold_time
        jumped = support < p.min_points or value > hold.value + p.max_range_rate * age
        beside = math.inf
        if holding and jumped and hold.measured:
            verdict = hold.verdict(self._camera_pose(stamp), p.corridor_half_width, view_tan,
                                   self.odometry.epoch)
            if verdict is not None and verdict.gone:
                hold.end()                  # the turn or the travel explains the jump
                holding = False
            elif verdict is not None and not verdict.in_view:
                beside = max(verdict.beside - p.camera_to_front, 0.0)
        if holding and jumped and not math.isfinite(beside):
            if dark() >= p.dark_hold_fraction:
                hold.anchor(stamp, now)
            if support < p.min_points:
                if hold.measured:
                    return RangeReading(-math.inf, support, 'region dark right after a close '
                                        'reading: closer than min_range')
                return RangeReading(math.nan, support, 'near corridor still dark: too close '
                                    'or no return')
            if not hold.measured:
                return RangeReading(math.nan, support, 'near corridor was dark: too close or '
                                    'no return, the range behind it tells nothing')
            return RangeReading(-math.inf, support, f'range {value:.2f} m grew faster than '
                                'max_range_rate since a close reading of '
                                f'{hold.value:.2f} m: too close to measure')
        if math.isfinite(beside):
            if dark() >= p.dark_hold_fraction:
                hold.anchor(stamp, now)
            own = self._own_reading(value, support, stamp, now, dark, close_points,
                                    start_holds=False)
            if own.value <= beside:
                return own
            return RangeReading(beside, support, f'held {beside:.2f} m ahead beside the view '
                                '(the chair turned from a close reading; odometry)')
        return self._own_reading(value, support, stamp, now, dark, close_points)

    def _own_reading(self, value: float, support: int, stamp: float, now: float,
                     dark: Callable[[], float], close_points: Callable[[], FloatArray | None],
                     start_holds: bool = True) -> RangeReading:
        """Return the frame's own reading, and start a hold on a close or dark one."""
        p = self.params
        if support < p.min_points:
            if start_holds and dark() >= p.dark_hold_fraction:
                self.hold.dark(stamp, now)
            return RangeReading(math.nan, support, f'only {support} valid pixels '
                                f'(< min_points {p.min_points})')
        if value < p.close_threshold:
            self.hold.close(stamp, now, value, close_points(), self.odometry.epoch)
        if value < p.min_range:
            return RangeReading(-math.inf, support, 'closer than min_range')
        if value <= p.max_range:
            # from the chair's front; an obstacle between the camera and the front is at 0
            return RangeReading(max(value - p.camera_to_front, 0.0), support, 'ok')
        if dark() >= p.dark_hold_fraction:
            if start_holds:
                self.hold.dark(stamp, now)
            return RangeReading(math.nan, support, 'near corridor dark with nothing in range: '
                                'an obstacle under the minimum depth, or no return')
        return RangeReading(math.inf, support, 'nothing within max_range')
