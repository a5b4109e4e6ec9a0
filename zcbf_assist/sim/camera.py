# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A simulated D435i: 16UC1 depth frames [mm] of a wall-like obstacle ahead of the chair.

Scene in the camera frame (mounting height H, pitch p): the floor plane, a far wall at
`background_range` and the obstacle, a vertical board `obstacle_width` wide and
`obstacle_height` tall at forward distance r. Noise: sigma(Z) = 1 mm + 2 mm * Z^2 [m]
(stereo error grows with Z^2), random holes, and 0 (no data) below the 0.28 m minimum depth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

D435I_MIN_DEPTH_M = 0.28


@dataclass(frozen=True)
class Box:
    """An upright box face in front of the camera.

    forward distance [m], lateral [left, right] [m] (positive to the camera's right) and height
    [bottom, top] [m] above the floor.
    """

    forward: float
    left: float
    right: float
    bottom: float
    top: float


def person_boxes(forward: float, leg_width: float = 0.12, leg_gap: float = 0.15,
                 trunk_bottom: float = 0.9, trunk_top: float = 1.7) -> list[Box]:
    """Return a standing person forward [m] ahead: two legs below a trunk (issue 10's case)."""
    half = leg_gap / 2.0
    return [Box(forward, -half - leg_width, -half, 0.0, trunk_bottom),
            Box(forward, half, half + leg_width, 0.0, trunk_bottom),
            Box(forward, -half - leg_width, half + leg_width, trunk_bottom, trunk_top)]


@dataclass(frozen=True)
class SimCameraParams:
    """Geometry and noise of the simulated camera."""

    width: int = 848
    height: int = 480
    hfov_deg: float = 87.0
    camera_height: float = 0.60
    camera_pitch: float = 0.0
    obstacle_width: float = 1.0
    obstacle_height: float = 1.8
    background_range: float = 8.0
    noise: bool = True
    noise_scale: float = 1.0
    hole_fraction: float = 0.005
    seed: int = 0

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """Return (fx, fy, cx, cy) [px] of square pixels with the given horizontal FOV."""
        fx = (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)
        return fx, fx, (self.width - 1) / 2.0, (self.height - 1) / 2.0


class SimulatedD435i:
    """Render depth frames; the per-pixel geometry is computed once."""

    def __init__(self, params: SimCameraParams | None = None) -> None:
        """Precompute the rays and a bank of noise."""
        self.params = p = params or SimCameraParams()
        fx, fy, cx, cy = p.intrinsics
        a = ((np.arange(p.width) - cx) / fx).astype(np.float32)[None, :]
        b = ((np.arange(p.height) - cy) / fy).astype(np.float32)[:, None]
        cos_p, sin_p = math.cos(p.camera_pitch), math.sin(p.camera_pitch)
        forward = np.broadcast_to(cos_p - b * sin_p, (p.height, p.width))
        drop = np.broadcast_to(b * cos_p + sin_p, (p.height, p.width))
        self._z_per_range = (1.0 / forward).astype(np.float32)       # Z of a plane at r = 1
        with np.errstate(divide='ignore'):
            floor = np.where(drop > 0, p.camera_height / drop, np.inf).astype(np.float32)
            # the obstacle covers a pixel for r <= lateral_limit and rise_low <= r <= rise_high
            self._lateral_limit = np.where(np.abs(a) > 0, 0.5 * p.obstacle_width * forward /
                                           np.abs(a), np.inf).astype(np.float32)
            slope = drop / forward
            self._slope = slope.astype(np.float32)
        background = p.background_range * self._z_per_range
        self._background = np.minimum(background, floor).astype(np.float32)
        self._floor = floor
        rng = np.random.default_rng(p.seed)
        self._rng = rng
        self._noise_bank = rng.standard_normal(p.width * p.height * 2).astype(np.float32)
        self._holes_bank = rng.random(p.width * p.height * 2) < p.hole_fraction

    def render(self, obstacle_range: float) -> NDArray[np.uint16]:
        """Return a 16UC1 depth frame [mm] with the obstacle at forward range [m] (inf: none)."""
        p = self.params
        depth = self._background
        if math.isfinite(obstacle_range):
            r = np.float32(max(obstacle_range, 1e-3))
            rise = r * self._slope
            covered = ((r <= self._lateral_limit) & (rise <= p.camera_height)
                       & (rise >= p.camera_height - p.obstacle_height))
            z_obstacle = r * self._z_per_range
            depth = np.where(covered & (z_obstacle < depth), z_obstacle, depth)
        return self._sense(depth)

    def render_boxes(self, boxes: Sequence[Box], background_range: float | None = None
                     ) -> NDArray[np.uint16]:
        """Return a 16UC1 frame [mm] of upright boxes (front faces) over the floor.

        background_range [m] replaces the far wall's distance (None: params.background_range).
        """
        p = self.params
        depth = self._background
        if background_range is not None:
            depth = np.minimum(np.float32(background_range) * self._z_per_range,
                               self._floor).astype(np.float32)
        fx, _, cx, _ = p.intrinsics
        a = ((np.arange(p.width) - cx) / fx).astype(np.float32)[None, :]
        forward = 1.0 / self._z_per_range
        for box in boxes:
            if not math.isfinite(box.forward) or box.forward <= 0.0:
                continue
            r = np.float32(box.forward)
            lateral = a * r / forward
            height = p.camera_height - r * self._slope
            covered = ((lateral >= box.left) & (lateral <= box.right)
                       & (height >= box.bottom) & (height <= box.top))
            z_box = r * self._z_per_range
            depth = np.where(covered & (z_box < depth), z_box, depth)
        return self._sense(depth)

    def render_person(self, forward: float, background_range: float = 4.0) -> NDArray[np.uint16]:
        """Return a frame of a person standing forward [m] ahead (person_boxes)."""
        return self.render_boxes(person_boxes(forward), background_range)

    def _sense(self, depth: NDArray[np.float32]) -> NDArray[np.uint16]:
        """Add the D435i's noise and holes to a true depth image [m]; return 16UC1 [mm]."""
        p = self.params
        n = p.width * p.height
        if p.noise:
            offset = int(self._rng.integers(0, n))
            noise = self._noise_bank[offset:offset + n].reshape(p.height, p.width)
            depth = depth + p.noise_scale * (0.001 + 0.002 * depth * depth) * noise
            holes = self._holes_bank[offset:offset + n].reshape(p.height, p.width)
        else:
            holes = None
        mm = np.clip(depth * 1000.0, 0.0, 65535.0)
        mm = np.where(np.isfinite(mm), mm, 0.0)
        frame = mm.astype(np.uint16)
        frame[depth < D435I_MIN_DEPTH_M] = 0
        if holes is not None:
            frame[holes] = 0
        return frame
