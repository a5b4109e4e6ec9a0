# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Perception measured (`zcbf-assist perception`): real floor data, poles, speckle, drop-offs.

The tables of docs/RESULTS.md come from here; test/test_perception.py asserts the same
behaviour case by case.

The reference for a real frame (nearest_group) is independent of the depth node's rule: the
8-connected groups of full-resolution pixels standing 0.05-1.6 m above the calibrated floor
inside the corridor, at least GROUP_PX pixels each; a group's distance is the 5th percentile of
its forward distances.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.core.floor import Mounting, mounting_difference, ray_factors
from zcbf_assist.output import write_json

#: Smallest group of pixels the reference counts as an object [px at full resolution]: the
#: node's own support, 4 grid rows of 3 px x 2 grid columns of 2 px.
GROUP_PX = 48
#: Pixels within this of the floor plane are floor [m] (the issue's "floor only" frames).
FLOOR_BAND_M = 0.03


def floor_coordinates(raw: NDArray[np.uint16], mounting: Mounting,
                      intrinsics: tuple[float, float, float, float]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return height above the floor, forward and lateral [m] of every pixel (NaN: no data)."""
    fx, fy, cx, cy = intrinsics
    a = (np.arange(raw.shape[1]) - cx) / fx
    b = (np.arange(raw.shape[0]) - cy) / fy
    f = ray_factors(a[None, :], b[:, None], mounting)
    z = np.where((raw > 0) & (raw < 0xFFFF), raw * 0.001, np.nan).astype(np.float64)
    height: NDArray[np.float64] = mounting.height - z * f.drop_per_z
    return height, z * f.forward_per_z, z * f.right_per_z


def floor_only(raw: NDArray[np.uint16], mounting: Mounting,
               intrinsics: tuple[float, float, float, float]) -> NDArray[np.uint16]:
    """Return raw with every pixel more than FLOOR_BAND_M off the floor plane set to 0."""
    height, _, _ = floor_coordinates(raw, mounting, intrinsics)
    with np.errstate(invalid='ignore'):
        return np.where(np.abs(height) <= FLOOR_BAND_M, raw, 0).astype(np.uint16)


def nearest_group(raw: NDArray[np.uint16], mounting: Mounting,
                  intrinsics: tuple[float, float, float, float], params: DepthParams) -> float:
    """Return the reference distance [m] of the nearest group standing in the corridor."""
    from scipy import ndimage

    height, forward, lateral = floor_coordinates(raw, mounting, intrinsics)
    with np.errstate(invalid='ignore'):
        inside = ((np.abs(lateral) <= params.corridor_half_width)
                  & (height >= params.corridor_min_height)
                  & (height <= params.corridor_max_height) & (forward <= params.max_range))
    labels, count = ndimage.label(inside, structure=np.ones((3, 3)))
    if not count:
        return math.inf
    sizes = ndimage.sum(inside, labels, range(1, count + 1))
    return min((float(np.percentile(forward[labels == k + 1], 5))
                for k in np.nonzero(sizes >= GROUP_PX)[0]), default=math.inf)


def processor_for(mounting: Mounting, intrinsics: tuple[float, float, float, float],
                  width: int, height: int, **params: Any) -> DepthProcessor:
    """Return a fresh depth processor at the mounting with the intrinsics."""
    processor = DepthProcessor(DepthParams(camera_height=mounting.height,
                                           camera_pitch=mounting.pitch,
                                           camera_roll=mounting.roll, **params))
    processor.set_intrinsics(Intrinsics(*intrinsics, width, height))
    return processor


def real_floor(frames: list[NDArray[np.uint16]], mounting: Mounting,
               intrinsics: tuple[float, float, float, float]) -> dict[str, Any]:
    """Return, over real frames at a calibrated mounting, how the floor and objects read."""
    h, w = frames[0].shape
    params = processor_for(mounting, intrinsics, w, h).params
    errors, too_close, floor_finite, dropoffs, clear = [], 0, 0, 0, 0
    for raw in frames:
        floor = processor_for(mounting, intrinsics, w, h).process_raw(
            RawDepth(floor_only(raw, mounting, intrinsics), 0.001), 0.0)
        floor_finite += int(math.isfinite(floor.value))
        full = processor_for(mounting, intrinsics, w, h).process_raw(RawDepth(raw, 0.001), 0.0)
        dropoffs += int(full.dropoff != math.inf)
        reference = nearest_group(raw, mounting, intrinsics, params)
        if reference < params.min_range:
            too_close += int(full.value == -math.inf)
        elif math.isfinite(reference):
            errors.append(abs(full.value - reference))
        else:
            clear += int(not math.isfinite(full.value))
    return {'frames': len(frames), 'floor_only_finite': floor_finite,
            'full_compared': len(errors), 'full_max_error_m': max(errors, default=0.0),
            'full_median_error_m': float(np.median(errors)) if errors else 0.0,
            'full_within_0_1_m': sum(1 for e in errors if e <= 0.1),
            'reference_under_min_range': too_close, 'no_group_and_not_finite': clear,
            'false_dropoffs': dropoffs}


def thin_poles(noise_scales: tuple[float, ...] = (1.0, 3.0)) -> list[dict[str, Any]]:
    """Return the worst |range - distance| [m] of 2 and 1 cm poles, wall 1 m behind, 848x480."""
    from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i, pole_box

    rows = []
    for scale in noise_scales:
        camera = SimulatedD435i(SimCameraParams(seed=3, noise_scale=scale))
        fx, fy, cx, cy = camera.params.intrinsics
        for diameter in (0.02, 0.01):
            for statistic in ('objects', 'percentile'):
                worst = {}
                for distance in (2.0, 1.5, 1.2, 1.0, 0.8, 0.6, 0.4):
                    error = 0.0
                    for lateral in (-0.2, 0.0, 0.13):
                        processor = processor_for(Mounting(0.6, 0.0, 0.0), (fx, fy, cx, cy),
                                                  848, 480, range_statistic=statistic)
                        frame = camera.render_boxes([pole_box(distance, diameter, lateral)],
                                                    background_range=distance + 1.0)
                        value = processor.process_raw(RawDepth(frame, 0.001), 0.0).value
                        error = max(error, abs(value - distance) if math.isfinite(value)
                                    else math.inf)
                    worst[distance] = error
                rows.append({'noise_scale': scale, 'diameter_m': diameter,
                             'statistic': statistic, 'worst_error_m': worst})
    return rows


def speckle(noise_scale: float = 3.0) -> dict[float, float]:
    """Return, per wall distance [m], how much nearer than the wall the range read at worst.

    The D435i noise model at noise_scale, 2 % holes and 2000 isolated pixels at random depths
    nearer than the wall, three frames each.
    """
    from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i

    out = {}
    for distance in (0.6, 1.0, 1.5, 2.0, 2.5, 3.0):
        rng = np.random.default_rng(int(distance * 10))
        worst = 0.0
        for k in range(3):
            camera = SimulatedD435i(SimCameraParams(seed=k, noise_scale=noise_scale,
                                                    hole_fraction=0.02))
            processor = processor_for(Mounting(0.6, 0.0, 0.0), camera.params.intrinsics, 848,
                                      480)
            frame = camera.render_boxes([], background_range=distance)
            index = rng.integers(0, frame.size, 2000)
            frame.ravel()[index] = rng.integers(300, int(distance * 1000), index.size)
            value = processor.process_raw(RawDepth(frame, 0.001), 0.0).value
            worst = max(worst, distance - value)
        out[distance] = worst
    return out


def dropoffs() -> list[dict[str, Any]]:
    """Return the drop-off readings for edges 1.2-2.0 m ahead.

    0.1-1 m deep at 848x480, and 0.15 m deep at the D435i's 424x240 and the campaign's 212x120.
    """
    from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i

    rows = []
    for width, height, depths in ((848, 480, (0.1, 0.15, 0.3, 1.0)), (424, 240, (0.15,)),
                                  (212, 120, (0.15,))):
        camera = SimulatedD435i(SimCameraParams(width=width, height=height, seed=3))
        for edge in (1.2, 1.5, 1.8, 2.0):
            for depth in depths:
                processor = processor_for(Mounting(0.6, 0.0, 0.0), camera.params.intrinsics,
                                          width, height)
                frame = camera.render_boxes([], dropoff_forward=edge, dropoff_depth=depth)
                reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
                rows.append({'size': f'{width}x{height}', 'edge_m': edge, 'depth_m': depth,
                             'dropoff_m': reading.dropoff, 'kind': reading.kind})
    return rows


def run(data: Path, intrinsics: tuple[float, float, float, float], out: Path
        ) -> dict[str, Any]:
    """Calibrate on data (16-bit PNGs), measure everything above, write out/perception.json."""
    import cv2

    from zcbf_assist.bag.calibrate import CalibrationError, calibrate_frames

    raws: list[NDArray[np.uint16]] = []
    for path in sorted(Path(data).glob('*.png')):
        raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if raw is None or raw.dtype != np.uint16 or raw.ndim != 2:
            raise CalibrationError(f'{path}: expected a single-channel 16-bit depth PNG (mm)')
        raws.append(np.asarray(raw, dtype=np.uint16))
    if not raws:
        raise CalibrationError(f'{data}: no .png files')
    depth = []
    for raw in raws:
        d = raw.astype(np.float32) * np.float32(0.001)
        d[(raw == 0) | (raw == 0xFFFF)] = np.nan
        depth.append(d)
    calibration = calibrate_frames(depth, *intrinsics)
    result: dict[str, Any] = {'calibration': calibration.report(),
                              'real_floor': real_floor(raws, calibration.mounting, intrinsics)}
    for name, (fx, cx, cy) in (('fx_360', (360.0, 320.0, 240.0)),
                               ('fx_410_shifted', (410.0, 330.0, 235.0))):
        other = (fx, fx, cx, cy)
        mounting = calibrate_frames(depth, *other).mounting
        tilt, height = mounting_difference(mounting, calibration.mounting)
        result[f'real_floor_{name}'] = {**real_floor(raws, mounting, other),
                                        'mounting_tilt_deg': math.degrees(tilt),
                                        'mounting_height_m': height}
    result['thin_poles'] = thin_poles()
    result['speckle_3x'] = speckle()
    result['dropoffs'] = dropoffs()
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / 'perception.json', result)
    return result
