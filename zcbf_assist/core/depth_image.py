# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Depth images (sensor_msgs/Image of a D435i) validated and decoded.

Depth is the camera-frame Z [m] of each pixel. Encodings: 16UC1 / mono16 (unsigned mm,
0 = no data), 32FC1 (m, 0 or NaN = no data).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.errors import ZcbfError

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

