# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Depth images (D435i format) to the range of the obstacle ahead, with REP 117 semantics.

Depth is the camera-frame Z [m] of each pixel. Encodings: 16UC1 / mono16 (unsigned mm,
0 = no data), 32FC1 (m, 0 or NaN = no data). The forward corridor uses the pinhole intrinsics
(fx, fy, cx, cy [px]) and the camera mounting height [m] and pitch [rad, down positive].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.errors import ParameterError, ZcbfError
from zcbf_assist.core.logic import CLOCK_SKEW_TOLERANCE_S
from zcbf_assist.core.parameters import spec, validate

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
    percentile: float = spec(
        5.0, unit='%', low=0.0, high=25.0,
        description='percentile of the corridor forward distances',
        reason='a high percentile reads through a near obstacle to what is behind it')
    min_points: int = spec(50, low=1, high=100_000,
                           description='supporting pixels needed for a reading')
    stride: int = spec(2, low=1, high=8, description='pixel subsampling',
                       reason='a coarser grid steps over thin obstacles')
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
    camera_to_front: float = spec(
        0.0, unit='m', low=-0.5, high=1.5,
        description="forward distance from the camera to the chair's front (positive: the "
                    'camera sits behind it); obstacle_range is measured from the front')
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


@dataclass(frozen=True)
class RangeReading:
    """A REP 117 range [m] with its supporting pixel count and a reason.

    value: finite, +inf (nothing within max_range), -inf (closer than min_range) or NaN (this
    frame tells nothing).
    """

    value: float
    support: int
    reason: str


class CorridorGeometry:
    """Per-pixel factors of the forward corridor for one image size and intrinsics.

    For a pixel ray (a, b) = ((u - cx)/fx, (v - cy)/fy) and depth Z, the point is
    lateral = a Z, forward = Z (cos p - b sin p), height = H - Z (b cos p + sin p).
    """

    def __init__(self, intrinsics: Intrinsics | None, width: int, height: int,
                 params: DepthParams) -> None:
        """Precompute the subsampled pixel factors."""
        self.width, self.height = width, height
        s = params.stride
        rows = np.arange(0, height, s)
        cols = np.arange(0, width, s)
        self.intrinsics = intrinsics
        if intrinsics is None:
            half_w = int(width * params.window_fraction / 2)
            half_h = int(height * params.window_fraction / 2)
            rows = rows[(rows >= height // 2 - half_h) & (rows < height // 2 + half_h)]
            cols = cols[(cols >= width // 2 - half_w) & (cols < width // 2 + half_w)]
        self.rows, self.cols = rows, cols
        #: grid pixels that see the corridor at min_range and never the floor (at or above
        #: the horizon): where an obstacle under the minimum depth is dark, a dark floor never
        self.near: NDArray[np.bool_] = np.ones((rows.size, cols.size), dtype=bool)
        if intrinsics is not None:
            a = ((cols - intrinsics.cx) / intrinsics.fx).astype(np.float32)
            b = ((rows - intrinsics.cy) / intrinsics.fy).astype(np.float32)
            p = params.camera_pitch
            self.lateral = np.abs(a)[None, :]
            self.forward = (math.cos(p) - b * math.sin(p))[:, None]
            self.drop = (b * math.cos(p) + math.sin(p))[:, None]
            z = params.min_range
            height_at = params.camera_height - z * self.drop
            self.near = ((z * self.lateral <= params.corridor_half_width)
                         & (height_at >= params.corridor_min_height)
                         & (height_at <= params.corridor_max_height) & (self.drop <= 0.0))
            self._integer_bounds(params)

    def _integer_bounds(self, params: DepthParams) -> None:
        """Precompute, per pixel, the depths [mm] for which it lies inside the corridor.

        lateral |a| Z <= half width and min height <= H - Z drop <= max height are linear in Z,
        so each pixel is inside for Z in [lo, hi]; on 16-bit depth in mm the test is two
        integer comparisons, lo = ceil(1000 Z_lo) >= 1 and hi = floor(1000 Z_hi) <= 65534
        (0 and 65535 are no data).
        """
        lateral = np.broadcast_to(self.lateral, (self.rows.size, self.cols.size)).astype(float)
        drop = np.broadcast_to(self.drop, lateral.shape).astype(float)
        forward = np.broadcast_to(self.forward, lateral.shape).astype(float)
        rise_low = params.camera_height - params.corridor_max_height    # Z drop >= rise_low
        rise_high = params.camera_height - params.corridor_min_height   # Z drop <= rise_high
        with np.errstate(divide='ignore', invalid='ignore'):
            high = np.where(lateral > 0, params.corridor_half_width / lateral, np.inf)
            low = np.zeros_like(high)
            down, up = drop > 0, drop < 0
            high = np.where(down, np.minimum(high, rise_high / drop), high)
            low = np.where(down, np.maximum(low, rise_low / drop), low)
            high = np.where(up, np.minimum(high, rise_low / drop), high)
            low = np.where(up, np.maximum(low, rise_high / drop), low)
            # a level ray stays at the camera height: inside for all Z or for none
            camera_in_band = rise_low <= 0.0 <= rise_high
            never = (drop == 0) if not camera_in_band else np.zeros(drop.shape, dtype=bool)
        lo_mm = np.clip(np.ceil(low * 1000.0), 1, 65535)
        hi_mm = np.clip(np.floor(np.where(np.isfinite(high), high * 1000.0, 65534.0)), 0, 65534)
        lo_mm[never] = 65535
        hi_mm[never] = 0
        self.lo_mm = lo_mm.astype(np.uint16)
        self.hi_mm = hi_mm.astype(np.uint16)
        self.forward_per_mm = (forward * 0.001).astype(np.float32)


class DepthProcessor:
    """Stateful depth-to-range logic shared by depth_node and the offline mode.

    The close hold (a range can only grow as fast as physics allows): after a reading r_c
    under close_threshold at stamp t_c, a reading larger than r_c + max_range_rate (t - t_c)
    within close_hold_time, +Inf included, is -Inf ("too close to measure"), whatever its
    support: an obstacle under the D435i's minimum depth is no data, and what stays valid
    around it is the background. While the near corridor (its pixels at min_range) stays dark
    (no-data fraction >= dark_hold_fraction) the hold is renewed: the obstacle is still there.
    Without a hold, a dark near corridor with nothing valid in range is NaN (tells nothing; the
    assist stops), never +Inf: a start next to an obstacle under the minimum depth.
    """

    def __init__(self, params: DepthParams | None = None) -> None:
        """Start with no intrinsics (central window) and no recent close reading."""
        self.params = params or DepthParams()
        self.intrinsics: Intrinsics | None = None
        self._geometry: CorridorGeometry | None = None
        self._close_time = -math.inf        # stamp of the hold's anchor [s]
        self._close_now = -math.inf         # reception time of the hold's anchor [s]
        self._close_value = math.inf
        self._close_measured = False

    def set_params(self, params: DepthParams) -> None:
        """Apply new (validated) parameters; intrinsics and the close hold are kept."""
        self.params = params
        self._geometry = None

    def set_intrinsics(self, intrinsics: Intrinsics | None) -> None:
        """Use the forward corridor from these intrinsics (None: central window)."""
        if intrinsics != self.intrinsics:
            self.intrinsics = intrinsics
            self._geometry = None

    def _geometry_for(self, width: int, height: int) -> CorridorGeometry:
        intr = self.intrinsics
        if intr is not None and (intr.width, intr.height) != (width, height):
            intr = None   # camera_info of another stream: fall back to the window
        geometry = self._geometry
        if geometry is None or (geometry.width, geometry.height) != (width, height) or \
                geometry.intrinsics is not intr:
            geometry = CorridorGeometry(intr, width, height, self.params)
            self._geometry = geometry
        return geometry

    def process(self, depth: NDArray[np.float32], stamp: float,
                now: float | None = None) -> RangeReading:
        """Return the range of the obstacle ahead [m] in a decoded depth image.

        stamp [s] is the capture stamp; now [s] the node's clock at reception (default: the
        stamp), on which the close hold is timed: a glitch of the stamps cannot end it early.
        """
        p = self.params
        geometry = self._geometry_for(depth.shape[1], depth.shape[0])
        z = depth[np.ix_(geometry.rows, geometry.cols)]
        if geometry.intrinsics is not None:
            with np.errstate(invalid='ignore'):
                height = p.camera_height - z * geometry.drop
                inside = ((z * geometry.lateral <= p.corridor_half_width)
                          & (height >= p.corridor_min_height)
                          & (height <= p.corridor_max_height))
            distances = (z * geometry.forward)[inside]
        else:
            distances = z.ravel()

        def dark() -> float:
            near = z[geometry.near]
            return float(np.count_nonzero(~np.isfinite(near))) / near.size if near.size else 0.0
        return self._reading(distances[np.isfinite(distances)], stamp,
                             stamp if now is None else now, dark)

    def process_raw(self, raw: RawDepth, stamp: float, now: float | None = None) -> RangeReading:
        """Return process() of a decoded image; 16-bit depth never becomes a float image."""
        if not raw.integer:
            return self.process(raw.values.astype(np.float32), stamp, now)
        values = raw.values
        geometry = self._geometry_for(values.shape[1], values.shape[0])
        if geometry.intrinsics is not None:
            # 16-bit depth is in mm (ENCODINGS), the unit of the precomputed bounds
            step = self.params.stride
            grid = values[::step, ::step]
            inside = (grid >= geometry.lo_mm) & (grid <= geometry.hi_mm)
            distances = grid[inside] * geometry.forward_per_mm[inside]
        else:
            grid = values[np.ix_(geometry.rows, geometry.cols)]
            valid = grid[(grid != 0) & (grid != 0xFFFF)]
            distances = valid.astype(np.float32) * np.float32(raw.scale)

        def dark() -> float:
            near = grid[geometry.near]
            if not near.size:
                return 0.0
            return float(np.count_nonzero((near == 0) | (near == 0xFFFF))) / near.size
        return self._reading(distances, stamp, stamp if now is None else now, dark)

    def _hold_age(self, stamp: float, now: float) -> float:
        """Return the time since the hold's anchor [s]: by the stamps, unless they disagree.

        The stamps time the hold (so a replay over DDS decides exactly as the recording did);
        when they disagree with the node's reception clock by more than
        CLOCK_SKEW_TOLERANCE_S (a stamp glitch), the reception clock times it. When both went
        back (a clock step), the hold runs from now.
        """
        age_stamp = stamp - self._close_time
        age_now = now - self._close_now
        age = age_now if abs(age_stamp - age_now) > CLOCK_SKEW_TOLERANCE_S else age_stamp
        if age < 0.0:
            self._anchor(stamp, now)
            age = 0.0
        return age

    def _anchor(self, stamp: float, now: float) -> None:
        self._close_time, self._close_now = stamp, now

    def _reading(self, distances: NDArray[np.float32], stamp: float, now: float,
                 dark: Callable[[], float]) -> RangeReading:
        """Return the REP 117 reading of the corridor's forward distances [m].

        stamp [s] is the capture stamp, now [s] the node's clock at reception (_hold_age).
        dark() is the no-data fraction of the near corridor, computed only when it matters.
        A hold started by a measured close reading gives -Inf (closer than min_range); one
        started by a dark near corridor alone gives NaN (too close, or no return: unknown).
        """
        p = self.params
        support = int(distances.size)
        age = self._hold_age(stamp, now)
        holding = age <= p.close_hold_time
        if support < p.min_points:
            is_dark = dark() >= p.dark_hold_fraction
            if holding:
                if is_dark:
                    self._anchor(stamp, now)
                if self._close_measured:
                    return RangeReading(-math.inf, support, 'region dark right after a close '
                                        'reading: closer than min_range')
                return RangeReading(math.nan, support, 'near corridor still dark: too close '
                                    'or no return')
            if is_dark:
                self._start_dark_hold(stamp, now)
            return RangeReading(math.nan, support, f'only {support} valid pixels '
                                f'(< min_points {p.min_points})')
        value = percentile_linear(distances, p.percentile)
        if holding and value > self._close_value + p.max_range_rate * age:
            if dark() >= p.dark_hold_fraction:
                self._anchor(stamp, now)
            if not self._close_measured:
                return RangeReading(math.nan, support, 'near corridor was dark: too close or '
                                    'no return, the range behind it tells nothing')
            return RangeReading(-math.inf, support, f'range {value:.2f} m grew faster than '
                                'max_range_rate since a close reading of '
                                f'{self._close_value:.2f} m: too close to measure')
        if value < p.close_threshold:
            self._anchor(stamp, now)
            self._close_value = max(value, 0.0)
            self._close_measured = True
        if value < p.min_range:
            return RangeReading(-math.inf, support, 'closer than min_range')
        if value <= p.max_range:
            # from the chair's front; an obstacle between the camera and the front is at 0
            return RangeReading(max(value - p.camera_to_front, 0.0), support, 'ok')
        if dark() >= p.dark_hold_fraction:
            self._start_dark_hold(stamp, now)
            return RangeReading(math.nan, support, 'near corridor dark with nothing in range: '
                                'an obstacle under the minimum depth, or no return')
        return RangeReading(math.inf, support, 'nothing within max_range')

    def _start_dark_hold(self, stamp: float, now: float) -> None:
        self._anchor(stamp, now)
        self._close_value = 0.0
        self._close_measured = False
