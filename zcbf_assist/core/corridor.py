# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The forward corridor on the stride grid: its pixel bounds, nearest object and free floor.

The corridor is cut in the floor frame (core/floor.py) from the pinhole intrinsics and the
camera mounting; core/ray_bands.py gives the per-ray depth intervals it shares with the hazard
scan. DepthProcessor (core/depth.py) reads the range from it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.depth_params import DepthParams, Intrinsics
from zcbf_assist.core.floor import (
    Mounting,
    ray_factors,
)
from zcbf_assist.core.free_space import FREE_BIN_M
from zcbf_assist.core.own_motion import STILL_POINTS_MAX, subsample
from zcbf_assist.core.ray_bands import below_floor_mm, height_band, mm_interval, one_row_nearer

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


