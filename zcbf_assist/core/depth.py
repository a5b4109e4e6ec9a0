# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Depth images (D435i format) to the range of the obstacle ahead, with REP 117 semantics.

Depth is the camera-frame Z [m] of each pixel. Encodings: 16UC1 / mono16 (unsigned mm,
0 = no data), 32FC1 (m, 0 or NaN = no data). The forward corridor uses the pinhole intrinsics
(fx, fy, cx, cy [px]) and the camera mounting height [m] and pitch [rad, down positive].
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.errors import ParameterError, ZcbfError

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
                     data: bytes | bytearray | memoryview) -> RawDepth:
    """Check every field of a depth image and return its values without copying (16-bit)."""
    if encoding not in ENCODINGS:
        raise DepthFormatError(f"encoding '{encoding}' is not supported (use "
                               f"{', '.join(ENCODINGS)})")
    dtype, size, scale = ENCODINGS[encoding]
    if width <= 0 or height <= 0:
        raise DepthFormatError(f'width x height must be positive, got {width} x {height}')
    if step < width * size:
        raise DepthFormatError(f'step {step} < width * {size} = {width * size}')
    if len(data) < step * height:
        raise DepthFormatError(f'data has {len(data)} bytes, step * height = {step * height}')
    if is_bigendian:
        dtype = dtype.newbyteorder('>')
    buffer = np.frombuffer(data, dtype=np.uint8, count=step * height).reshape(height, step)
    raw = buffer[:, :width * size].view(dtype).reshape(height, width)  # type: ignore[call-overload]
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


@dataclass(frozen=True)
class DepthParams:
    """Parameters of the range extraction (names as the depth_node parameters)."""

    min_range: float = 0.28          # m, D435i minimum depth at full resolution
    max_range: float = 3.0           # m, D435i ideal range
    percentile: float = 5.0          # %, of the corridor's forward distances
    min_points: int = 50             # supporting pixels needed for a reading
    stride: int = 2                  # pixel subsampling (rows and columns)
    corridor_half_width: float = 0.40   # m, lateral
    corridor_min_height: float = 0.05   # m above the floor (excludes the floor)
    corridor_max_height: float = 1.60   # m above the floor
    camera_height: float = 0.60      # m above the floor
    camera_pitch: float = 0.0        # rad, down positive
    window_fraction: float = 0.4     # central window (width and height) without intrinsics
    close_hold_time: float = 1.0     # s a close reading explains a dark region
    close_threshold: float = 0.6     # m: a reading below this makes a dark region -Inf

    def __post_init__(self) -> None:
        """Validate: ranges ordered, fractions in (0, 1], counts >= 1."""
        checks = [
            ('min_range', self.min_range > 0), ('max_range', self.max_range > self.min_range),
            ('percentile', 0 <= self.percentile <= 100), ('min_points', self.min_points >= 1),
            ('stride', self.stride >= 1),
            ('corridor_half_width', self.corridor_half_width > 0),
            ('corridor_max_height', self.corridor_max_height > self.corridor_min_height),
            ('camera_height', self.camera_height >= 0),
            ('camera_pitch', abs(self.camera_pitch) < math.pi / 2),
            ('window_fraction', 0 < self.window_fraction <= 1),
            ('close_hold_time', self.close_hold_time >= 0),
            ('close_threshold', self.close_threshold >= self.min_range)]
        for name, ok in checks:
            value = getattr(self, name)
            if not ok or not math.isfinite(float(value)):
                raise ParameterError(name, f'invalid value {value!r}')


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
        if intrinsics is not None:
            a = ((cols - intrinsics.cx) / intrinsics.fx).astype(np.float32)
            b = ((rows - intrinsics.cy) / intrinsics.fy).astype(np.float32)
            p = params.camera_pitch
            self.lateral = np.abs(a)[None, :]
            self.forward = (math.cos(p) - b * math.sin(p))[:, None]
            self.drop = (b * math.cos(p) + math.sin(p))[:, None]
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
    """Stateful depth-to-range logic shared by depth_node and the offline mode."""

    def __init__(self, params: DepthParams | None = None) -> None:
        """Start with no intrinsics (central window) and no recent close reading."""
        self.params = params or DepthParams()
        self.intrinsics: Intrinsics | None = None
        self._geometry: CorridorGeometry | None = None
        self._last_close_time = -math.inf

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

    def process(self, depth: NDArray[np.float32], stamp: float) -> RangeReading:
        """Return the range of the obstacle ahead [m] in a decoded depth image at stamp [s]."""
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
        return self._reading(distances[np.isfinite(distances)], stamp)

    def process_raw(self, raw: RawDepth, stamp: float) -> RangeReading:
        """Return process() of a decoded image; 16-bit depth never becomes a float image."""
        if not raw.integer:
            return self.process(raw.values.astype(np.float32), stamp)
        values = raw.values
        geometry = self._geometry_for(values.shape[1], values.shape[0])
        if geometry.intrinsics is not None:
            # 16-bit depth is in mm (ENCODINGS), the unit of the precomputed bounds
            step = self.params.stride
            grid = values[::step, ::step]
            inside = (grid >= geometry.lo_mm) & (grid <= geometry.hi_mm)
            distances = grid[inside] * geometry.forward_per_mm[inside]
            return self._reading(distances, stamp)
        grid = values[np.ix_(geometry.rows, geometry.cols)]
        valid = grid[(grid != 0) & (grid != 0xFFFF)]
        return self._reading(valid.astype(np.float32) * np.float32(raw.scale), stamp)

    def _reading(self, distances: NDArray[np.float32], stamp: float) -> RangeReading:
        """Return the REP 117 reading of the corridor's forward distances [m]."""
        p = self.params
        support = int(distances.size)
        if support < p.min_points:
            if stamp - self._last_close_time <= p.close_hold_time:
                return RangeReading(-math.inf, support, 'region dark right after a close '
                                    'reading: closer than min_range')
            return RangeReading(math.nan, support, f'only {support} valid pixels '
                                f'(< min_points {p.min_points})')
        value = percentile_linear(distances, p.percentile)
        if value < p.close_threshold:
            self._last_close_time = stamp
        if value < p.min_range:
            return RangeReading(-math.inf, support, 'closer than min_range')
        if value > p.max_range:
            return RangeReading(math.inf, support, 'nothing within max_range')
        return RangeReading(value, support, 'ok')
