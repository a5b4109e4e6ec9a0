# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A simulated D435i: 16UC1 depth frames [mm] of the scene ahead of the chair.

The camera is mounted camera_height H above the floor with pitch p and roll rho (core/floor.py
frames): its true mounting, which may differ from the one the depth node is configured with.
Scene, in the floor frame: the floor plane, which may end at a drop-off (the ground falls by
dropoff_depth beyond forward distance dropoff_forward), a far wall at background_range and
upright boxes (the obstacle board, thin poles, a person's legs and trunk). Noise:
sigma(Z) = 1 mm + 2 mm * Z^2 [m] (stereo error grows with Z^2), random holes, and 0 (no data)
below the 0.28 m minimum depth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.floor import Mounting, ray_factors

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


def pole_box(forward: float, diameter: float = 0.02, lateral: float = 0.0,
             height: float = 2.0) -> Box:
    """Return a thin upright pole (its front face) forward [m] ahead, lateral [m] right."""
    return Box(forward, lateral - diameter / 2.0, lateral + diameter / 2.0, 0.0, height)


def board_box(forward: float, width: float = 1.0, height: float = 1.8,
              lateral: float = 0.0) -> Box:
    """Return the obstacle board: width [m] wide, height [m] tall, centred lateral [m] right."""
    return Box(forward, lateral - width / 2.0, lateral + width / 2.0, 0.0, height)


def person_boxes(forward: float, leg_width: float = 0.12, leg_gap: float = 0.15,
                 trunk_bottom: float = 0.9, trunk_top: float = 1.7,
                 lateral: float = 0.0) -> list[Box]:
    """Return a standing person forward [m] ahead: two legs below a trunk (issue 10's case)."""
    half = leg_gap / 2.0
    c = lateral
    return [Box(forward, c - half - leg_width, c - half, 0.0, trunk_bottom),
            Box(forward, c + half, c + half + leg_width, 0.0, trunk_bottom),
            Box(forward, c - half - leg_width, c + half + leg_width, trunk_bottom, trunk_top)]


@dataclass(frozen=True)
class SimCameraParams:
    """Geometry (true mounting) and noise of the simulated camera."""

    width: int = 848
    height: int = 480
    hfov_deg: float = 87.0
    camera_height: float = 0.60
    camera_pitch: float = 0.0
    camera_roll: float = 0.0
    obstacle_width: float = 1.0
    obstacle_height: float = 1.8
    background_range: float = 8.0
    noise: bool = True
    noise_scale: float = 1.0
    #: multiplies the true depth before the noise (a depth-unit calibration error)
    depth_scale: float = 1.0
    hole_fraction: float = 0.005
    seed: int = 0

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """Return (fx, fy, cx, cy) [px] of square pixels with the given horizontal FOV."""
        fx = (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)
        return fx, fx, (self.width - 1) / 2.0, (self.height - 1) / 2.0

    @property
    def mounting(self) -> Mounting:
        """Return the true mounting."""
        return Mounting(self.camera_height, self.camera_pitch, self.camera_roll)


class SimulatedD435i:
    """Render depth frames; the per-pixel geometry is computed once."""

    def __init__(self, params: SimCameraParams | None = None) -> None:
        """Precompute the rays and a bank of noise."""
        self.params = p = params or SimCameraParams()
        fx, fy, cx, cy = p.intrinsics
        a = ((np.arange(p.width) - cx) / fx).astype(np.float64)
        b = ((np.arange(p.height) - cy) / fy).astype(np.float64)
        factors = ray_factors(a[None, :], b[:, None], p.mounting)
        self._forward = factors.forward_per_z            # forward per metre of depth
        self._right = factors.right_per_z
        self._drop = factors.drop_per_z
        with np.errstate(divide='ignore', invalid='ignore'):
            self._z_floor = np.where(self._drop > 0, p.camera_height / self._drop,
                                     np.inf).astype(np.float32)
            self._z_per_forward = np.where(self._forward > 0, 1.0 / self._forward,
                                           np.inf).astype(np.float32)
        self._floor_forward = (self._z_floor * self._forward).astype(np.float32)
        self._background = self.background(p.background_range)
        rng = np.random.default_rng(p.seed)
        self._rng = rng
        self._noise_bank = rng.standard_normal(p.width * p.height * 2).astype(np.float32)
        self._holes_bank = rng.random(p.width * p.height * 2) < p.hole_fraction

    def background(self, background_range: float, dropoff_forward: float = math.inf,
                   dropoff_depth: float = 0.2, dropoff_dark: bool = False
                   ) -> NDArray[np.float32]:
        """Return the true depth [m] of the floor (ending at dropoff_forward) and far wall.

        dropoff_depth < 0 raises the ground beyond (a step up); dropoff_dark: the rays that
        pass the edge return nothing (a dark stairwell, water; no depth).
        """
        p = self.params
        floor = self._z_floor
        beyond = (self._drop > 0) & (self._floor_forward > dropoff_forward)
        if math.isfinite(dropoff_forward):
            with np.errstate(divide='ignore', invalid='ignore'):
                lower = np.where(self._drop > 0, (p.camera_height + dropoff_depth) / self._drop,
                                 np.inf).astype(np.float32)
            floor = np.where(beyond, lower, floor)
        wall = np.float32(background_range) * self._z_per_forward
        out: NDArray[np.float32] = np.minimum(wall, floor).astype(np.float32)
        if dropoff_dark and math.isfinite(dropoff_forward):
            out = np.where(beyond, np.float32(np.inf), out).astype(np.float32)
        return out

    def render(self, obstacle_range: float) -> NDArray[np.uint16]:
        """Return a 16UC1 depth frame [mm] with the obstacle at forward range [m] (inf: none)."""
        p = self.params
        boxes = [board_box(obstacle_range, p.obstacle_width, p.obstacle_height)]
        return self._sense(self._with_boxes(self._background, boxes))

    def render_boxes(self, boxes: Sequence[Box], background_range: float | None = None,
                     dropoff_forward: float = math.inf, dropoff_depth: float = 0.2,
                     dropoff_dark: bool = False) -> NDArray[np.uint16]:
        """Return a 16UC1 frame [mm] of upright boxes (front faces) over the floor.

        background_range [m] replaces the far wall's distance (None: params.background_range);
        the floor ends dropoff_forward [m] ahead, the ground beyond lies dropoff_depth [m] lower
        (or returns no depth: dropoff_dark).
        """
        if background_range is None and not math.isfinite(dropoff_forward):
            depth = self._background
        else:
            depth = self.background(self.params.background_range if background_range is None
                                    else background_range, dropoff_forward, dropoff_depth,
                                    dropoff_dark)
        return self._sense(self._with_boxes(depth, boxes))

    def render_person(self, forward: float, background_range: float = 4.0) -> NDArray[np.uint16]:
        """Return a frame of a person standing forward [m] ahead (person_boxes)."""
        return self.render_boxes(person_boxes(forward), background_range)

    def _with_boxes(self, depth: NDArray[np.float32], boxes: Sequence[Box]
                    ) -> NDArray[np.float32]:
        """Return depth [m] with the boxes' front faces where they are nearer."""
        p = self.params
        for box in boxes:
            if not math.isfinite(box.forward) or box.forward <= 0.0:
                continue
            z_box = np.float32(box.forward) * self._z_per_forward
            lateral = z_box * self._right
            height = p.camera_height - z_box * self._drop
            covered = ((lateral >= box.left) & (lateral <= box.right)
                       & (height >= box.bottom) & (height <= box.top) & (z_box < depth))
            depth = np.where(covered, z_box, depth)
        return depth

    @property
    def rays(self) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
        """Return per pixel (forward, right, drop) per metre of depth in the floor frame."""
        return self._forward, self._right, self._drop

    def sense(self, depth: NDArray[np.float32]) -> NDArray[np.uint16]:
        """Return a true depth image [m] as the D435i reports it (noise, holes; 16UC1 mm)."""
        return self._sense(depth)

    def _sense(self, depth: NDArray[np.float32]) -> NDArray[np.uint16]:
        """Add the D435i's noise and holes to a true depth image [m]; return 16UC1 [mm]."""
        p = self.params
        n = p.width * p.height
        if p.depth_scale != 1.0:
            depth = depth * np.float32(p.depth_scale)
        if p.noise:
            offset = int(self._rng.integers(0, n))
            noise = self._noise_bank[offset:offset + n].reshape(p.height, p.width)
            with np.errstate(invalid='ignore'):      # no return (inf) stays no data
                depth = depth + p.noise_scale * (0.001 + 0.002 * depth * depth) * noise
            holes = self._holes_bank[offset:offset + n].reshape(p.height, p.width)
        else:
            holes = None
        with np.errstate(invalid='ignore'):
            mm = np.clip(depth * 1000.0, 0.0, 65535.0)
        mm = np.where(np.isfinite(mm), mm, 0.0)
        frame = mm.astype(np.uint16)
        frame[depth < D435I_MIN_DEPTH_M] = 0
        if holes is not None:
            frame[holes] = 0
        return frame
