# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Floor-plane calibration of the camera mounting from recorded depth (`zcbf-assist calibrate`).

Each frame's floor is fitted by RANSAC (core/floor.py fit_plane); the frames must agree (the
camera did not move), and the mounting is then fitted once more to the inliers of all frames.
The result is written as a depth_node params file (camera_height, camera_pitch, camera_roll).

The result does not depend on exact intrinsics in the way that matters: a wrong focal length
or principal point scales the point cloud, a plane stays a plane, and the depth node cuts its
corridor with the same intrinsics, so the floor still lies on the fitted plane for it (the
tests calibrate the shared D4xx data with fx from 360 to 410 px and the floor never reads as an
obstacle). The distances it reports scale with the error.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
import yaml

from zcbf_assist.bag.format import BagError
from zcbf_assist.bag.tools import load_camera_info
from zcbf_assist.core.depth import Intrinsics, decode_depth
from zcbf_assist.core.floor import (
    FloorFitError,
    Mounting,
    PlaneFit,
    fit_plane,
    mounting_difference,
    points_from_depth,
)
from zcbf_assist.interfaces import TOPICS

#: Inlier distance of the calibration fit [m].
INLIER_M = 0.02
#: A frame sees the floor when at least this fraction of its points (within MAX_DEPTH_M) fit.
MIN_INLIER_FRACTION = 0.3
#: Frames agree when each is within these of the median frame's mounting.
AGREE_TILT_RAD = math.radians(3.0)
AGREE_HEIGHT_M = 0.05
#: Points farther than this are not used [m] (stereo error grows with Z^2).
MAX_DEPTH_M = 4.0
#: Largest angle of the floor normal from a level camera's [rad]: a camera pitched or rolled
#: more than this is not a chair's forward camera (and a wall would fit instead).
MAX_TILT_FROM_LEVEL_RAD = math.radians(50.0)


class CalibrationError(BagError):
    """No mounting can be calibrated from the source; the message says why."""


@dataclass(frozen=True)
class Calibration:
    """The calibrated mounting, the pooled fit and each frame's fit."""

    mounting: Mounting
    fit: PlaneFit
    frames: list[PlaneFit]
    spread_tilt: float        # largest angle of a frame's floor from the median's [rad]
    spread_height: float      # largest height difference from the median [m]

    def params(self) -> dict[str, Any]:
        """Return the depth_node params file content (ROS 2 params-file format)."""
        m = self.mounting
        return {'depth_node': {'ros__parameters': {
            'camera_height': round(m.height, 4), 'camera_pitch': round(m.pitch, 5),
            'camera_roll': round(m.roll, 5)}}}

    def report(self) -> str:
        """Return the fit as text: per-frame figures, the spread and the result."""
        m, f = self.mounting, self.fit
        lines = [f'{len(self.frames)} frames used; per frame: inliers '
                 f'{min(x.inlier_fraction for x in self.frames):.0%}-'
                 f'{max(x.inlier_fraction for x in self.frames):.0%}, RMS residual '
                 f'{1000 * min(x.rms_residual for x in self.frames):.1f}-'
                 f'{1000 * max(x.rms_residual for x in self.frames):.1f} mm',
                 f'frames agree within {math.degrees(self.spread_tilt):.2f} deg and '
                 f'{1000 * self.spread_height:.1f} mm of the median frame',
                 f'pooled fit: {f.inliers} of {f.points} points inliers '
                 f'({f.inlier_fraction:.0%}), RMS residual {1000 * f.rms_residual:.1f} mm',
                 f'camera_height {m.height:.4f} m, camera_pitch {m.pitch:.5f} rad '
                 f'({math.degrees(m.pitch):.2f} deg), camera_roll {m.roll:.5f} rad '
                 f'({math.degrees(m.roll):.2f} deg)']
        return '\n'.join(lines)


def parse_intrinsics(text: str) -> tuple[float, float, float, float]:
    """Parse '--intrinsics fx,fy,cx,cy' [px]."""
    parts = text.split(',')
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise CalibrationError(f'--intrinsics: expected fx,fy,cx,cy numbers, got {text!r}') \
            from None
    if len(values) != 4 or not all(math.isfinite(v) for v in values) or \
            not (values[0] > 0 and values[1] > 0):
        raise CalibrationError(f'--intrinsics: expected fx,fy,cx,cy with fx, fy > 0, got '
                               f'{text!r}')
    return values[0], values[1], values[2], values[3]


def _png_frames(folder: Path) -> list[NDArray[np.float32]]:
    import cv2

    files = sorted(folder.glob('*.png'))
    if not files:
        raise CalibrationError(f'{folder}: no .png files')
    frames = []
    for path in files:
        frame = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if frame is None or frame.dtype != np.uint16 or frame.ndim != 2:
            raise CalibrationError(f'{path}: expected a single-channel 16-bit depth PNG (mm)')
        depth = frame.astype(np.float32) * np.float32(0.001)
        depth[(frame == 0) | (frame == 0xFFFF)] = np.nan
        frames.append(depth)
    return frames


def _bag_frames(bag: Path, topic: str | None) -> tuple[list[NDArray[np.float32]],
                                                          tuple[float, ...] | None]:
    from rosbags.highlevel import AnyReader

    frames: list[NDArray[np.float32]] = []
    infos: dict[str, tuple[int, int, tuple[float, ...]]] = {}
    try:
        with AnyReader([bag]) as reader:
            images = [c for c in reader.connections if c.msgtype == 'sensor_msgs/msg/Image']
            if topic is not None:
                images = [c for c in images if c.topic == topic]
            elif len(images) > 1:
                images = [c for c in images if c.topic == TOPICS['depth'].name] or images[:1]
            if not images:
                raise CalibrationError(f'{bag}: no depth image topic'
                                       + (f' {topic}' if topic else ''))
            info_connections = [c for c in reader.connections
                                if c.msgtype == 'sensor_msgs/msg/CameraInfo']
            size: tuple[int, int] | None = None
            for connection, _t, raw in reader.messages(connections=images + info_connections):
                msg: Any = reader.deserialize(raw, connection.msgtype)
                if connection.msgtype.endswith('CameraInfo'):
                    k = [float(v) for v in msg.k]
                    if connection.topic not in infos and k[0] > 0 and k[4] > 0:
                        infos[connection.topic] = (int(msg.width), int(msg.height),
                                                   (k[0], k[4], k[2], k[5]))
                    continue
                size = size or (int(msg.width), int(msg.height))
                frames.append(decode_depth(msg.encoding, int(msg.width), int(msg.height),
                                           int(msg.step), int(msg.is_bigendian),
                                           msg.data.tobytes()))
    except CalibrationError:
        raise
    except Exception as error:          # noqa: BLE001 - any reader error, named
        raise CalibrationError(f'{bag}: cannot read the bag: {error}') from None
    intrinsics = None
    if infos and size is not None:
        intrinsics = matching_camera_info(infos, images[0].topic, size)
    return frames, intrinsics


def matching_camera_info(infos: dict[str, tuple[int, int, tuple[float, ...]]],
                         image_topic: str, size: tuple[int, int]) -> tuple[float, ...]:
    """Return fx, fy, cx, cy [px] of the CameraInfo that belongs to the depth images.

    infos maps a topic to (width, height, intrinsics) of its first CameraInfo. The info beside
    the image topic (same namespace, `camera_info`) is taken, else the only one of the images'
    size; a size that differs from the images' is refused (a colour camera's info calibrates
    the depth camera to the wrong height), as is a choice between several.
    """
    width, height = size
    sibling = image_topic.rsplit('/', 1)[0] + '/camera_info'
    same_size = [t for t, (w, h, _k) in infos.items() if (w, h) == size]
    chosen = sibling if sibling in infos else (same_size[0] if len(same_size) == 1 else None)
    if chosen is None:
        listed = ', '.join(f'{t} {w}x{h}' for t, (w, h, _k) in infos.items())
        why = 'several of their size' if same_size else 'none of their size'
        raise CalibrationError(f'the depth images on {image_topic} are {width}x{height}, the '
                               f'recorded camera_info ({listed}) has {why}: give '
                               '--intrinsics fx,fy,cx,cy or --camera-info FILE')
    w, h, intrinsics = infos[chosen]
    if (w, h) != size:
        raise CalibrationError(f'{chosen} is {w}x{h}, the depth images on {image_topic} are '
                               f'{width}x{height}: not their camera_info')
    return intrinsics


def load_frames(source: Path, topic: str | None = None
                ) -> tuple[list[NDArray[np.float32]], tuple[float, ...] | None]:
    """Return the depth frames [m] of a bag or PNG folder, and any recorded fx, fy, cx, cy."""
    source = Path(source)
    if not source.is_dir():
        raise CalibrationError(f'{source}: not a folder (a rosbag2 bag or 16-bit depth PNGs)')
    if (source / 'metadata.yaml').is_file() or list(source.glob('*.mcap')):
        return _bag_frames(source, topic)
    return _png_frames(source), None


def calibrate_frames(frames: list[NDArray[np.float32]], fx: float, fy: float, cx: float,
                     cy: float, seed: int = 0) -> Calibration:
    """Fit the floor in every frame, check the frames agree, and fit all their inliers.

    Raises CalibrationError when a frame shows no floor (fewer than MIN_INLIER_FRACTION of its
    points on a plane within MAX_TILT_FROM_LEVEL_RAD of level) or the frames disagree by more
    than AGREE_TILT_RAD / AGREE_HEIGHT_M (the camera moved, or the dominant plane is not the
    floor in some of them).
    """
    if not frames:
        raise CalibrationError('no depth frames')
    Intrinsics(fx, fy, cx, cy, frames[0].shape[1], frames[0].shape[0])   # checks fx, fy
    level = Mounting(1.0, 0.0, 0.0)
    fits: list[PlaneFit] = []
    inliers: list[NDArray[np.float64]] = []
    rng = np.random.default_rng(seed)
    for k, depth in enumerate(frames):
        points = points_from_depth(depth, fx, fy, cx, cy, stride=4, max_depth=MAX_DEPTH_M)
        try:
            fit = fit_plane(points, INLIER_M, iterations=300, seed=seed + k, prior=level,
                            max_prior_angle=MAX_TILT_FROM_LEVEL_RAD)
        except FloorFitError as error:
            raise CalibrationError(f'frame {k}: no floor visible ({error})') from None
        if fit.inlier_fraction < MIN_INLIER_FRACTION:
            raise CalibrationError(f'frame {k}: no floor visible (the best plane holds '
                                   f'{fit.inlier_fraction:.0%} of the points, fewer than '
                                   f'{MIN_INLIER_FRACTION:.0%})')
        fits.append(fit)
        n, d = fit.mounting.up_normal(), fit.mounting.height
        on_plane = points[np.abs(points @ n + d) <= INLIER_M]
        if on_plane.shape[0] > 2000:
            on_plane = on_plane[rng.choice(on_plane.shape[0], 2000, replace=False)]
        inliers.append(on_plane)
    median = Mounting(float(np.median([f.mounting.height for f in fits])),
                      float(np.median([f.mounting.pitch for f in fits])),
                      float(np.median([f.mounting.roll for f in fits])))
    spreads = [mounting_difference(f.mounting, median) for f in fits]
    tilt = max(s[0] for s in spreads)
    height = max(s[1] for s in spreads)
    worst = int(np.argmax([max(s[0] / AGREE_TILT_RAD, s[1] / AGREE_HEIGHT_M) for s in spreads]))
    if tilt > AGREE_TILT_RAD or height > AGREE_HEIGHT_M:
        raise CalibrationError(
            f'the frames disagree: frame {worst} is {math.degrees(spreads[worst][0]):.1f} deg '
            f'and {1000 * spreads[worst][1]:.0f} mm from the median floor (at most '
            f'{math.degrees(AGREE_TILT_RAD):.0f} deg and {1000 * AGREE_HEIGHT_M:.0f} mm): the '
            'camera moved, or the floor is not the dominant plane in every frame')
    pooled = fit_plane(np.concatenate(inliers), INLIER_M, iterations=300, seed=seed,
                       prior=median, max_prior_angle=AGREE_TILT_RAD)
    return Calibration(pooled.mounting, pooled, fits, tilt, height)


def calibrate(source: Path, out: Path, intrinsics: str | None = None,
              camera_info_file: Path | None = None, topic: str | None = None) -> Calibration:
    """Calibrate the mounting from a bag or PNG folder and write the params file out."""
    frames, recorded = load_frames(source, topic)
    if intrinsics is not None:
        fx, fy, cx, cy = parse_intrinsics(intrinsics)
    elif camera_info_file is not None:
        info = load_camera_info(camera_info_file)
        fx, fy, cx, cy = info['fx'], info['fy'], info['cx'], info['cy']
    elif recorded is not None:
        fx, fy, cx, cy = recorded
    else:
        raise CalibrationError(f'{source}: no camera_info recorded: give --intrinsics '
                               'fx,fy,cx,cy or --camera-info FILE')
    result = calibrate_frames(frames, fx, fy, cx, cy)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    header = ('# zcbf-assist calibrate ' + str(source) + '\n# ' +
              result.report().replace('\n', '\n# ') + '\n')
    out.write_text(header + yaml.safe_dump(result.params(), sort_keys=False))
    return result
