# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D world's other sensors (issue 25 item 4): 2-D lidars, ultrasonic cones, rear cameras.

Each simulated source (SimSource) is an observation source of assist_node (core/sources.py)
with its rendering: a 2-D lidar casts its beams in its plane (z) and sees the faces whose
height band holds z (it misses a table top above it and every drop-off); an ultrasonic ranger
casts ULTRASONIC_RAYS rays across its cone and reads the nearest (it sees a thin pole as well
as a wall here: a real one may miss it, docs/LIMITS.md); a depth_image source is a second
simulated D435i with its own depth_node (a rear camera). Each has its rate, range noise,
latency (capture to delivery) and a time from which it is dead (it publishes nothing more).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.sources import SourceParams, SourceScan, laser_scan, range_cone
from zcbf_assist.core.unicycle import mounted_pose
from zcbf_assist.sim.world2d import World

FloatArray = NDArray[np.float64]

#: Rays an ultrasonic cone is cast with (the nearest is its reading).
ULTRASONIC_RAYS = 9
#: The simulated sensors' types (a point cloud is not rendered here).
SIM_SOURCE_TYPES = ('scan', 'range', 'depth_image')


@dataclass(frozen=True)
class SimSource:
    """One simulated observation source: its parameters and how the simulation renders it.

    rate_hz [Hz]; bins: a lidar's beams over its fov; noise [m]: the range's standard
    deviation; latency [s]: capture to delivery; dies_at [s]: nothing is published from then
    on; range_max [m]: a lidar's or ranger's reach.
    """

    name: str
    params: SourceParams
    rate_hz: float = 15.0
    bins: int = 360
    noise: float = 0.01
    latency: float = 0.0
    dies_at: float = math.inf
    range_max: float = 10.0


def cast(world: World, t: float, origin: tuple[float, float], angles: FloatArray, z: float,
         range_max: float) -> FloatArray:
    """Return the distance [m] along each ray (world angles [rad]) to the nearest face at z.

    A face is hit where its height band holds z; +Inf where nothing is within range_max.
    """
    segments = world.segments_at(t)
    at = segments[(segments[:, 4] <= z) & (segments[:, 5] >= z)]
    d = np.column_stack([np.cos(angles), np.sin(angles)])              # (R, 2)
    if not at.size:
        return np.full(len(angles), math.inf)
    a, e = at[:, 0:2], at[:, 2:4] - at[:, 0:2]                         # (S, 2)
    rel = a - np.asarray(origin, float)                                 # (S, 2)
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]   # (R, S)
    with np.errstate(divide='ignore', invalid='ignore'):
        along = (rel[None, :, 0] * e[None, :, 1] - rel[None, :, 1] * e[None, :, 0]) / denom
        across = (rel[None, :, 0] * d[:, None, 1] - rel[None, :, 1] * d[:, None, 0]) / denom
    hit = (np.abs(denom) > 1e-12) & (along > 1e-9) & (across >= 0.0) & (across <= 1.0)
    distance = np.where(hit, along, np.inf).min(axis=1)
    return np.where(distance <= range_max, distance, np.inf)


def render(sim: SimSource, world: World, pose: tuple[float, float, float], t: float,
           rng: np.random.Generator) -> SourceScan:
    """Return what a lidar or ultrasonic source sees at t [s] with the chair at pose."""
    source = sim.params
    x, y, heading = mounted_pose(pose, source.mounting)
    half = 0.5 * source.fov
    if source.type == 'scan':
        full = source.fov >= 2.0 * math.pi - 1e-9
        step = source.fov / (sim.bins if full else sim.bins - 1)
        bearings: FloatArray = -half + step * np.arange(sim.bins, dtype=float)
        ranges = cast(world, t, (x, y), heading + bearings, source.z, sim.range_max)
        noisy = ranges + rng.normal(0.0, sim.noise, ranges.size) if sim.noise > 0.0 else ranges
        noisy = np.where(np.isfinite(ranges), np.maximum(noisy, 0.05), ranges)
        return laser_scan(source, -half, step, noisy, 0.05, sim.range_max)
    if source.type == 'range':
        rays = heading + np.linspace(-half, half, ULTRASONIC_RAYS)
        nearest = float(np.min(cast(world, t, (x, y), rays, source.z, sim.range_max)))
        if math.isfinite(nearest) and sim.noise > 0.0:
            nearest = max(nearest + float(rng.normal(0.0, sim.noise)), 0.02)
        return range_cone(source, source.fov, 0.02, sim.range_max, nearest)
    raise ParameterError(f'{sim.name}.type', f'a {source.type} source is rendered as a depth '
                         'camera (its own depth_node), not here')


__all__ = ['SIM_SOURCE_TYPES', 'SimSource', 'ULTRASONIC_RAYS', 'cast', 'render']
