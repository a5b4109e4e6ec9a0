# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The nearest hazard per bearing, as a LaserScan (issue 14 item 1).

The corridor range (core/depth.py) looks straight ahead; a turning chair needs the hazards
across the camera's whole field of view. Every grid pixel's ray is taken to the floor frame
(core/floor.py: forward, right, up, origin on the floor below the camera); its bearing in the
floor plane, atan2(left, forward), does not depend on the depth, so each pixel belongs to one
bearing bin for good. Per frame, per bin:

* a **solid hazard**: a point between corridor_min_height and corridor_max_height above the
  floor, within max_range, with support of its own (object_min_rows consecutive grid pixels in
  its column, object_min_columns adjacent columns: the rule of nearest_object), at its
  planar distance hypot(forward, right) from the frame origin;
* a **drop-off**: a pixel where the floor is expected (within dropoff_max_range) but the depth
  lies dropoff_threshold or more below it, across dropoff_min_columns adjacent columns, at the
  floor point of the grid row nearer to the chair (the floor ends no farther); at the near edge
  of the bin's visible floor, -Inf (nearer than can be seen, as obstacle_range);
* the nearer of the two; +Inf where the bin has valid depth and no hazard (the floor is clear
  out to max_range); NaN where the bin has no valid depth at all (REP 117 and the convention of
  depthimage_to_laserscan, which Nav2's consumers read).

The LaserScan's intensities (device-specific units, which Nav2's consumers do not read) carry
per bin the nearest floor in view [m]: nearer than that the camera sees no floor, so a hazard
remembered there (a drop-off edge the chair rolls up to) is below the view, not gone.

Angles follow sensor_msgs/LaserScan: counter-clockwise from forward, from angle_min to
angle_max in angle_increment steps; ranges are from the floor frame's origin below the camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.depth import (
    DROPOFF_NEAR_EDGE_M,
    DepthParams,
    DepthProcessor,
    Intrinsics,
    RawDepth,
)
from zcbf_assist.core.floor import Mounting, ray_factors
from zcbf_assist.core.ray_bands import below_floor_mm, height_band, mm_interval, one_row_nearer

FloatArray = NDArray[np.float64]

#: A frame is scanned from this fraction of the scan period before its due stamp on
#: (HazardScanner.scan): the stamps' jitter a camera at scan_rate may have without losing
#: frames, 8.3 ms at 30 Hz.
SCAN_RATE_SLACK = 0.25


@dataclass(frozen=True)
class HazardScan:
    """A hazard scan: LaserScan fields [rad, m] and how many bins each kind set."""

    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: NDArray[np.float32]
    solid_bins: int
    dropoff_bins: int
    #: per bin, the nearest floor in view [m] (inf: none): a hazard nearer is below the view
    #: (published as the LaserScan's intensities, read by the scan mode's memory)
    near: NDArray[np.float32] = field(default_factory=lambda: np.zeros(0, np.float32))
    #: bins read -Inf by the close hold: beyond the background_beyond of the frame's range
    held_bins: int = 0


def _sliding_max(values: NDArray[np.float32], width: int, axis: int) -> NDArray[np.float32]:
    """Return the max over `width` consecutive entries along axis (shorter by width - 1)."""
    n = values.shape[axis]
    if n < width:
        shape = list(values.shape)
        shape[axis] = 0
        return np.empty(shape, dtype=values.dtype)
    take = [slice(None)] * values.ndim
    take[axis] = slice(0, n - width + 1)
    out = values[tuple(take)].copy()
    for k in range(1, width):
        take[axis] = slice(k, n - width + 1 + k)
        np.maximum(out, values[tuple(take)], out=out)
    return out


class ScanGeometry:
    """Per grid pixel: bin, planar distance per mm, obstacle and floor depth bounds."""

    def __init__(self, intrinsics: Intrinsics, params: DepthParams, mounting: Mounting,
                 bins: int) -> None:
        """Precompute the pixel factors of this image size, mounting and bin count."""
        self.width, self.height = intrinsics.width, intrinsics.height
        self.intrinsics = intrinsics
        self.mounting = mounting
        self.params = params
        rows = np.arange(0, intrinsics.height, params.row_stride)
        cols = np.arange(0, intrinsics.width, params.stride)
        a = (cols - intrinsics.cx) / intrinsics.fx
        b = (rows - intrinsics.cy) / intrinsics.fy
        factors = ray_factors(a[None, :], b[:, None], mounting)
        forward = factors.forward_per_z.astype(np.float64)
        right = factors.right_per_z.astype(np.float64)
        drop = factors.drop_per_z.astype(np.float64)
        ahead = forward > 1e-6
        bearing = np.where(ahead, np.arctan2(-right, np.where(ahead, forward, 1.0)), np.nan)
        self.angle_min = float(np.nanmin(bearing))
        self.angle_max = float(np.nanmax(bearing))
        self.bins = int(bins)
        self.increment = (self.angle_max - self.angle_min) / max(self.bins - 1, 1)
        index = np.rint((bearing - self.angle_min) / self.increment) if self.increment > 0 \
            else np.zeros_like(bearing)
        self.bin = np.where(ahead, np.clip(index, 0, self.bins - 1), -1).astype(np.int64)
        planar = np.hypot(forward, right)                     # per metre of depth
        self.planar_per_mm = (planar * 0.001).astype(np.float32)
        height = mounting.height
        with np.errstate(divide='ignore', invalid='ignore'):
            reach = np.where(ahead, params.max_range / planar, 0.0)
        self.lo_mm, self.hi_mm = mm_interval(*height_band(
            drop, height, params.corridor_min_height, params.corridor_max_height, reach))
        down = drop > 0
        with np.errstate(divide='ignore', invalid='ignore'):
            z_floor = np.where(down, height / drop, np.inf)
            floor_planar = planar * z_floor
            expected = down & ahead & (floor_planar <= min(params.max_range,
                                                           params.dropoff_max_range))
        self.floor_expected = expected
        self.below_mm = below_floor_mm(expected, drop, height, params.dropoff_threshold)
        floor_at = np.where(expected, floor_planar, np.inf).astype(np.float32)
        self.floor_near = one_row_nearer(floor_at)
        # pixels by bin, for one reduceat per frame
        flat_bin = self.bin.ravel()
        order = np.argsort(flat_bin, kind='stable')
        order = order[flat_bin[order] >= 0]
        self.order = order
        sorted_bins = flat_bin[order]
        self.present = np.unique(sorted_bins)
        self.starts = np.searchsorted(sorted_bins, self.present)
        #: per bin, the nearest floor in view [m]: a drop-off there may be nearer still
        self.view_near = self._per_bin(floor_at)

    def grid(self, values: NDArray[np.uint16]) -> NDArray[np.uint16]:
        """Return the grid pixels of a 16-bit image [mm], contiguous."""
        p = self.params
        return np.ascontiguousarray(values[::p.row_stride, ::p.stride])

    def _per_bin(self, values: NDArray[np.float32]) -> NDArray[np.float32]:
        out = np.full(self.bins, np.inf, dtype=np.float32)
        if self.order.size:
            out[self.present] = np.minimum.reduceat(values.ravel()[self.order], self.starts)
        return out

    def scan(self, values: NDArray[np.uint16]) -> HazardScan:
        """Return the hazard scan of a 16-bit depth image [mm] of this geometry's size."""
        p = self.params
        grid = self.grid(values)
        inside = (grid >= self.lo_mm) & (grid <= self.hi_mm)
        distance = np.full(grid.shape, np.inf, dtype=np.float32)
        np.multiply(grid, self.planar_per_mm, out=distance, where=inside)
        # support: min_rows consecutive rows (each pixel stands for the run it starts), then
        # min_columns adjacent columns; the supported value sits at the run's first pixel
        supported = np.full(grid.shape, np.inf, dtype=np.float32)
        runs = _sliding_max(distance, p.object_min_rows, axis=0)
        wide = _sliding_max(runs, p.object_min_columns, axis=1)
        supported[:wide.shape[0], :wide.shape[1]] = wide
        solid = self._per_bin(supported)
        below = self.floor_expected & (grid > self.below_mm) & (grid != 0xFFFF)
        edge = np.where(below, self.floor_near, np.float32(np.inf))
        edge_columns = _sliding_max(edge.min(axis=0, keepdims=True),
                                    p.dropoff_min_columns, axis=1)[0]
        # a column's nearest edge, required across dropoff_min_columns adjacent columns, at
        # that column's nearest edge pixel: its bin's drop-off is the least of them
        columns = np.arange(edge_columns.size)
        at_bin = self.bin[np.argmin(edge, axis=0)[:edge_columns.size], columns]
        dropoff = np.full(self.bins, np.inf, dtype=np.float32)
        ahead = at_bin >= 0
        np.minimum.at(dropoff, at_bin[ahead], edge_columns[ahead])
        # at the near edge of the visible floor the drop-off may be nearer than can be seen
        dropoff = np.where(dropoff <= self.view_near + DROPOFF_NEAR_EDGE_M,
                           np.float32(-np.inf), dropoff)
        # a bin with any valid pixel (1..65534: grid - 1 wraps 0 round to 65535)
        valid = ((grid - np.uint16(1)) < np.uint16(0xFFFE)).view(np.uint8)
        seen = np.zeros(self.bins, dtype=bool)
        if self.order.size:
            seen[self.present] = np.maximum.reduceat(valid.ravel()[self.order],
                                                     self.starts) > 0
        ranges = np.minimum(solid, dropoff)
        ranges = np.where(ranges <= p.max_range, ranges, np.float32(np.inf))
        ranges = np.where(seen | np.isfinite(ranges), ranges, np.float32(np.nan))
        ranges = np.where(np.isfinite(ranges) & (ranges < p.min_range), np.float32(-np.inf),
                          ranges).astype(np.float32)
        return HazardScan(self.angle_min, self.angle_max, self.increment, p.min_range,
                          p.max_range, ranges,
                          solid_bins=int(np.count_nonzero(np.isfinite(solid)
                                                          & (solid <= dropoff))),
                          dropoff_bins=int(np.count_nonzero(dropoff < solid)),
                          near=self.view_near)


class HazardScanner:
    """The hazard scan of a depth processor's frames (depth_node and the offline mode)."""

    def __init__(self) -> None:
        """Start without a geometry (built for the first frame)."""
        self._geometry: ScanGeometry | None = None
        self._last_stamp = -math.inf
        self._due = -math.inf                    # the next scan's nominal stamp [s]

    def scan(self, processor: DepthProcessor, raw: RawDepth, stamp: float | None = None,
             background_beyond: float = math.nan) -> HazardScan | None:
        """Return the scan of a decoded frame with the processor's intrinsics and mounting.

        None for a float image, without intrinsics of this image size, while the startup
        floor fit runs (the scan needs the floor frame), and, given the frame's stamp [s],
        before the next scan is due (scan_rate 0: always None). The scans are due on a grid
        of period P = 1/scan_rate: a frame is scanned from SCAN_RATE_SLACK x P before its due
        stamp on, and the next is due P after this one's due stamp (P - slack after the
        frame's own stamp, after a gap; P after the first). So the long-run rate is at most
        scan_rate, and a camera at scan_rate whose stamps jitter by up to the slack (a 30 Hz
        camera stamped on a 10 ms grid: 30 and 40 ms apart) has every frame scanned; a plain
        "P since the last scan" gate dropped every frame that came early (58 of 90). A stamp
        that goes back (a clock step) is scanned at once. The mounting is the range's own
        (configured or fitted), so both read the same floor.

        background_beyond [m from the camera]: the frame's range reading's
        (RangeReading.background_beyond): while the depth step's close hold says something is
        nearer than the camera can measure, every bin with data beyond it (+Inf included) is
        -Inf, as the corridor's reading is: its clear floor or far wall is the background
        seen past that something (a person stepped up to the chair, seen between the legs or
        flickering out of the frame), and -Inf is a hazard under the minimum depth, which the
        scan mode does not drive into (core/hazard_memory.py). Bins without data stay NaN.
        """
        values = raw.values
        intrinsics, mounting, params = processor.intrinsics, processor.mounting, \
            processor.params
        if stamp is not None and not self._due_at(stamp, params.scan_rate):
            return None
        if not raw.integer or intrinsics is None or mounting is None or \
                (intrinsics.width, intrinsics.height) != (values.shape[1], values.shape[0]):
            return None
        geometry = self._geometry
        if geometry is None or geometry.mounting != mounting or geometry.params != params or \
                geometry.intrinsics != intrinsics:
            geometry = ScanGeometry(intrinsics, params, mounting, params.scan_bins)
            self._geometry = geometry
        if stamp is not None:
            self._scanned_at(stamp, params.scan_rate)
        scan = geometry.scan(values)          # type: ignore[arg-type]
        if not math.isfinite(background_beyond):
            return scan
        ranges = scan.ranges
        held = ~np.isnan(ranges) & (ranges > background_beyond)
        return replace(scan, ranges=np.where(held, np.float32(-np.inf), ranges),
                       held_bins=int(np.count_nonzero(held)))

    def _due_at(self, stamp: float, scan_rate: float) -> bool:
        """Return whether a frame stamped `stamp` [s] is due for a scan (scan's docstring)."""
        if scan_rate <= 0.0:
            return False
        slack = SCAN_RATE_SLACK * (1.0 / scan_rate)
        return not self._last_stamp <= stamp < self._due - slack - 1e-6

    def _scanned_at(self, stamp: float, scan_rate: float) -> None:
        """Schedule the next scan after one of the frame stamped `stamp` [s]."""
        period = 1.0 / scan_rate
        if math.isfinite(self._due) and stamp >= self._last_stamp:
            self._due = max(self._due + period, stamp + period - SCAN_RATE_SLACK * period)
        else:                                  # the first scan, or after a clock step
            self._due = stamp + period
        self._last_stamp = stamp

    @property
    def view_near(self) -> NDArray[np.float32]:
        """Return per bin the nearest floor in view [m] of the last geometry (inf: none)."""
        if self._geometry is None:
            return np.full(0, np.inf, dtype=np.float32)
        near: NDArray[np.float32] = self._geometry.view_near
        return near


__all__ = ['HazardScan', 'HazardScanner', 'SCAN_RATE_SLACK', 'ScanGeometry']
