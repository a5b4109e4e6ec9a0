# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Real-world data in: a sequence of 16-bit depth PNGs (RealSense datasets) -> a rosbag2 bag."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from zcbf_assist.bag.format import BagError, BagWriter, camera_info, image


def load_camera_info(path: Path) -> dict[str, Any]:
    """Read a ROS camera calibration YAML (image_width, image_height, camera_matrix.data)."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise BagError(f'{path}: cannot read: {error}') from None
    if not isinstance(data, dict):
        raise BagError(f'{path}: expected a mapping')
    for key in ('image_width', 'image_height', 'camera_matrix'):
        if key not in data:
            raise BagError(f'{path}: {key}: missing')
    matrix = data['camera_matrix']
    values = matrix.get('data') if isinstance(matrix, dict) else None
    if not (isinstance(values, list) and len(values) == 9 and
            all(isinstance(v, (int, float)) for v in values)):
        raise BagError(f'{path}: camera_matrix.data: expected 9 numbers')
    width, height = data['image_width'], data['image_height']
    if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
        raise BagError(f'{path}: image_width/image_height: expected positive integers')
    return {'width': width, 'height': height, 'fx': float(values[0]), 'fy': float(values[4]),
            'cx': float(values[2]), 'cy': float(values[5])}


def from_png(folder: Path, rate_hz: float, out: Path, camera_info_file: Path | None = None,
             start_s: float = 0.0) -> dict[str, int]:
    """Pack folder/*.png (16-bit depth in mm, sorted by name) into a bag at rate_hz."""
    import cv2

    if not rate_hz > 0:
        raise BagError(f'--rate: must be > 0, got {rate_hz}')
    files = sorted(Path(folder).glob('*.png'))
    if not files:
        raise BagError(f'{folder}: no .png files')
    info = load_camera_info(camera_info_file) if camera_info_file else None
    with BagWriter(out) as writer:
        for k, path in enumerate(files):
            frame = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
            if frame is None:
                raise BagError(f'{path}: not a readable PNG')
            if frame.dtype != np.uint16 or frame.ndim != 2:
                raise BagError(f'{path}: expected a single-channel 16-bit depth PNG, got '
                               f'{frame.dtype} with shape {frame.shape}')
            if info and (frame.shape[1], frame.shape[0]) != (info['width'], info['height']):
                raise BagError(f'{path}: {frame.shape[1]}x{frame.shape[0]} does not match the '
                               f"camera_info {info['width']}x{info['height']}")
            t_ns = int(round((start_s + k / rate_hz) * 1e9))
            writer.write('depth', t_ns, image(t_ns, frame))
            if info:
                writer.write('camera_info', t_ns, camera_info(
                    t_ns, info['width'], info['height'], info['fx'], info['fy'], info['cx'],
                    info['cy']))
        return dict(writer.counts)


def recover(bag: Path, out: Path) -> dict[str, int]:
    """Copy what an unclosed bag holds (e.g. after kill -9) into a new, complete bag.

    A writer killed before close leaves an MCAP file without summary and footer and no
    metadata.yaml. Its records are read in file order up to the last complete one (a chunk is
    only read whole, so everything up to the last flushed chunk); the messages are rewritten
    with their topics, types and log times. Returns the message count per topic.

    Raises:
        BagError: bag holds no .mcap file, or not even the MCAP header is readable.
    """
    import struct

    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    import zstandard as zstd

    files = sorted(Path(bag).glob('*.mcap'))
    if not files:
        raise BagError(f'{bag}: no .mcap file to recover')
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    sensor_types = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CameraInfo')
    with BagWriter(out) as writer:
        for path in files:
            with open(path, 'rb') as stream:
                records = iter(StreamReader(stream, record_size_limit=1 << 31).records)
                while True:
                    # only reading may fail at a truncated tail: that ends the copy; an
                    # error of the writer (disk full, ...) is raised, never a "recovered" bag
                    try:
                        record = next(records)
                    except StopIteration:
                        break
                    except (McapError, EOFError, struct.error, ValueError, RuntimeError,
                            zstd.ZstdError) as error:      # lz4 raises RuntimeError
                        if not channels and not writer.counts:
                            detail = str(error) or type(error).__name__
                            raise BagError(f'{path}: not readable as MCAP ({detail}): cut '
                                           'before its first complete record, nothing to '
                                           'recover') from None
                        break
                    if isinstance(record, Schema):
                        schemas[record.id] = record.name
                    elif isinstance(record, Channel):
                        channels[record.id] = (record.topic, schemas.get(record.schema_id, ''))
                    elif isinstance(record, Message) and record.channel_id in channels:
                        topic, msgtype = channels[record.channel_id]
                        writer.write_raw(topic, msgtype, record.log_time, record.data,
                                         sensor_qos=msgtype in sensor_types)
        return dict(writer.counts)
