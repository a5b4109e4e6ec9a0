# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Bench: the scan mode's step with a 30,000-point PointCloud2 and a 720-bin LaserScan (issue 25).

One run, two chairs, the same timeline: the front camera's hazard_scan (64 bins, 30 Hz) alone,
and with a 720-bin 2-D lidar and a 30,000-point rear depth cloud at 15 Hz each. assist_node's
one executor thread does, in each period of its rate, the sources' callbacks (reading the
PointCloud2's bytes with numpy, converting, AssistLogic.on_source) and its steps; the figure is
each period's work (p99) against the period, and the step alone.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.footprint import WHILL_FOOTPRINT
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.sources import SourceScan, cloud_xyz, laser_scan, point_cloud
from zcbf_assist.params import build

#: The cloud's size (a 200 x 150 depth image's points) and the lidar's bins.
CLOUD_POINTS = 30_000
LIDAR_BINS = 720
SOURCE_RATE_HZ = 15.0
CAMERA_RATE_HZ = 30.0


def _corridor_lidar() -> np.ndarray:
    """Return a 720-bin scan of a 2.4 m corridor with a wall 1.6 m ahead [m]."""
    bearings = -math.pi + 2.0 * math.pi / LIDAR_BINS * np.arange(LIDAR_BINS)
    with np.errstate(divide='ignore'):
        ahead = np.where(np.cos(bearings) > 1e-3, 1.6 / np.cos(bearings), np.inf)
        side = np.where(np.abs(np.sin(bearings)) > 1e-3, 1.2 / np.abs(np.sin(bearings)), np.inf)
    ranges: np.ndarray = np.minimum(ahead, side)
    return ranges


def _rear_cloud() -> tuple[bytes, list[str], list[int], list[int], int]:
    """Return a rear camera's 200 x 150 cloud of a wall 1.5 m behind and the floor, as bytes.

    The points are in the camera's optical frame (z ahead, x right, y down), x, y, z float32
    and a float32 rgb, point_step 16, as a RealSense driver publishes them.
    """
    u, v = np.meshgrid(np.linspace(-0.75, 0.75, 200), np.linspace(-0.5, 0.5, 150))
    depth = np.where(v > 0.25, 0.5 / np.maximum(v, 1e-3), 1.5)       # the floor below 0.5 m
    xyz = np.stack([u * depth, v * depth, depth, np.zeros_like(depth)], axis=-1)
    return xyz.astype('<f4').tobytes(), ['x', 'y', 'z', 'rgb'], [0, 4, 8, 12], [7] * 4, 16


def _logic(with_sources: bool) -> AssistLogic:
    values: dict[str, Any] = {'mode': 'scan', 'footprint': WHILL_FOOTPRINT}
    if with_sources:
        values.update({
            'observation_sources': ['camera', 'lidar', 'rear'],
            'camera.type': 'depth_image', 'camera.topic': 'zcbf/hazard_scan',
            'camera.x': 0.5,
            'camera.fov': 1.5, 'lidar.type': 'scan', 'lidar.x': 0.4, 'lidar.z': 0.2,
            'rear.type': 'pointcloud', 'rear.topic': 'rear/points', 'rear.x': -0.2,
            'rear.z': 0.5, 'rear.roll': -math.pi / 2, 'rear.yaw': math.pi / 2,
            'rear.fov': 1.6})
    return AssistLogic(build(AssistParams, values))


def bench_sources(seconds: float) -> dict[str, float]:
    """Return the per-period work p99 and the step p99 [ms], without and with the sources.

    The chair drives at 0.3 m/s along the corridor, turning a little, for `seconds` of
    simulated time at the assist's rate (100 Hz: a 10 ms period); each callback's time is
    measured as assist_node's thread would spend it.
    """
    lidar_ranges = _corridor_lidar()
    data, names, offsets, types, step = _rear_cloud()
    camera_bearings = np.linspace(-0.75, 0.75, 64)
    camera = SourceScan(camera_bearings, 1.6 / np.cos(camera_bearings), 0.28, 6.0, 1.1)
    out: dict[str, float] = {}
    for label, with_sources in (('camera_only', False), ('with_sources', True)):
        logic = _logic(with_sources)
        rate = logic.params.rate
        period = 1.0 / rate
        steps = int(round(seconds * rate))
        work = np.zeros(steps)
        step_times = np.zeros(steps)
        intake: list[float] = []
        next_camera = next_source = 0.0
        for k in range(steps):
            now = k * period
            pose = (0.3 * now, 0.0, 0.05 * math.sin(now))
            logic.on_pose(now, *pose, 0.3, 0.0)
            logic.on_joy(now, [0.1, 0.24], [])
            start = time.perf_counter()
            if now + 1e-9 >= next_camera:
                next_camera += 1.0 / CAMERA_RATE_HZ
                logic.on_source(now, 'camera', camera, 0.01)
            if with_sources and now + 1e-9 >= next_source:
                next_source += 1.0 / SOURCE_RATE_HZ
                began = time.perf_counter()
                lidar = logic.health.get('lidar').params
                logic.on_source(now, 'lidar', laser_scan(
                    lidar, -math.pi, 2.0 * math.pi / LIDAR_BINS, lidar_ranges, 0.05, 10.0),
                    0.01)
                rear = logic.health.get('rear').params
                logic.on_source(now, 'rear', point_cloud(rear, cloud_xyz(
                    names, offsets, types, step, CLOUD_POINTS, data)), 0.01)
                intake.append(time.perf_counter() - began)
            stepped = time.perf_counter()
            logic.step(now)
            done = time.perf_counter()
            step_times[k] = done - stepped
            work[k] = done - start
        out[f'sources_{label}_period_work_p99_ms'] = float(np.percentile(work, 99) * 1e3)
        out[f'sources_{label}_step_p99_ms'] = float(np.percentile(step_times, 99) * 1e3)
        out[f'sources_{label}_points'] = float(len(logic.scan.memory.points(pose)))
        if intake:
            out['sources_lidar_and_cloud_intake_p99_ms'] = float(np.percentile(intake, 99) * 1e3)
        out['sources_assist_period_ms'] = period * 1e3
    return out


__all__ = ['CLOUD_POINTS', 'LIDAR_BINS', 'bench_sources']
