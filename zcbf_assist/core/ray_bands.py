# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Per-ray depth intervals of the hazard height band and the floor, written once.

The corridor range (core/depth.py, CorridorGeometry) and the hazard scan (core/scan.py,
ScanGeometry) both ask, for every grid pixel's ray, for which depths Z its point lies in the
height band [corridor_min_height, corridor_max_height] above the floor, and from which depth
the ray has passed below the floor. A ray of drop factor `drop` (per metre of depth; frames in
core/floor.py) from a camera H above the floor meets the height H - Z drop, linear in Z, so
each answer is an interval of Z; on 16-bit depth in mm it becomes two integer comparisons.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def height_band(drop: FloatArray, height: float, min_height: float, max_height: float,
                high: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Return per ray the depths [low, high] [m] where its point is in the height band.

    high: each ray's depth limit before the band is applied [m] (the corridor's half width,
    max_range; 0 for a ray not ahead). never: level rays (drop 0) when the camera itself is
    outside the band (inside it, a level ray is in the band at every depth).
    """
    rise_low = height - max_height          # Z drop >= rise_low
    rise_high = height - min_height         # Z drop <= rise_high
    with np.errstate(divide='ignore', invalid='ignore'):
        low = np.zeros_like(high)
        down, up = drop > 0, drop < 0
        high = np.where(down, np.minimum(high, rise_high / drop), high)
        low = np.where(down, np.maximum(low, rise_low / drop), low)
        high = np.where(up, np.minimum(high, rise_low / drop), high)
        low = np.where(up, np.maximum(low, rise_high / drop), low)
    never = (drop == 0) if not rise_low <= 0.0 <= rise_high else np.zeros(drop.shape, bool)
    return low, high, never


def mm_interval(low: FloatArray, high: FloatArray, never: NDArray[np.bool_]
                ) -> tuple[NDArray[np.uint16], NDArray[np.uint16]]:
    """Return per-pixel depth bounds [mm] of the metre interval [low, high] (never: empty).

    lo = ceil(1000 low) >= 1 and hi = floor(1000 high) <= 65534: 0 and 65535 are no data.
    """
    lo_mm = np.clip(np.ceil(low * 1000.0), 1, 65535)
    hi_mm = np.clip(np.floor(np.where(np.isfinite(high), high * 1000.0, 65534.0)), 0, 65534)
    lo_mm[never] = 65535
    hi_mm[never] = 0
    return lo_mm.astype(np.uint16), hi_mm.astype(np.uint16)


def below_floor_mm(expected: NDArray[np.bool_], drop: FloatArray, height: float,
                   threshold: float) -> NDArray[np.uint16]:
    """Return per ray the depth [mm] beyond which it has passed threshold [m] below the floor.

    Only where the floor is expected (else 65535: never below).
    """
    with np.errstate(divide='ignore', invalid='ignore'):
        below = np.where(expected, np.ceil((height + threshold) / drop * 1000.0), 65535.0)
    return np.clip(below, 1, 65535).astype(np.uint16)


def one_row_nearer(floor_at: NDArray[np.float32]) -> NDArray[np.float32]:
    """Return per pixel the nearer of its floor point and that of the grid row below it [m].

    The floor ends between the next nearer row's floor point and the first pixel below the
    floor, so a drop-off edge is read no farther than this.
    """
    nearer = np.full_like(floor_at, np.inf)
    nearer[:-1] = floor_at[1:]                            # one grid row down the image
    out: NDArray[np.float32] = np.minimum(floor_at, nearer)
    return out


__all__ = ['below_floor_mm', 'height_band', 'mm_interval', 'one_row_nearer']
