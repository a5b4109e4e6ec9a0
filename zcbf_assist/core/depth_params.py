# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The depth node's parameters and the intrinsics it reads depth with.

DepthParams holds the corridor, the floor and the drop-off search (core/depth.py uses them);
check_detectable refuses a set under which a hazard kind could never be seen.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.floor import (
    Mounting,
    camera_ahead_spec,
    ray_factors,
)
from zcbf_assist.core.parameters import spec, validate

FloatArray = NDArray[np.float64]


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

