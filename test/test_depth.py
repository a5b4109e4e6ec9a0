# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Depth decoding, the corridor range with REP 117 semantics, and the real D435 recording."""

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from zcbf_assist.core.depth import (
    DepthFormatError,
    DepthParams,
    DepthProcessor,
    Intrinsics,
    decode_depth,
    decode_depth_raw,
    percentile_linear,
)
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i

D435_BAG = Path(__file__).parent / 'data' / 'd435_depth_ros2'


def _frame(mm: np.ndarray) -> tuple:
    return ('16UC1', mm.shape[1], mm.shape[0], 2 * mm.shape[1], 0, mm.astype('<u2').tobytes())


def test_16uc1_and_mono16_decode_mm_with_zero_and_65535_as_no_data() -> None:
    mm = np.array([[0, 1000], [2500, 65535]], dtype=np.uint16)
    for encoding in ('16UC1', 'mono16'):
        depth = decode_depth(encoding, 2, 2, 4, 0, mm.tobytes())
        assert math.isnan(depth[0, 0])
        np.testing.assert_allclose(depth[0, 1:], [1.0])
        np.testing.assert_allclose(depth[1], [2.5, np.nan], rtol=1e-6)  # 65535: saturated


def test_big_endian_and_padded_rows() -> None:
    mm = np.array([[1234, 0, 0]], dtype='>u2')          # one padding pixel in the row
    depth = decode_depth('16UC1', 2, 1, 6, 1, mm.tobytes())
    assert depth[0, 0] == pytest.approx(1.234)


def test_32fc1_in_metres_nan_and_zero_are_no_data() -> None:
    data = np.array([[0.0, np.nan, 1.5, -1.0]], dtype='<f4').tobytes()
    depth = decode_depth('32FC1', 4, 1, 16, 0, data)
    assert np.isnan(depth[0, [0, 1, 3]]).all() and depth[0, 2] == pytest.approx(1.5)


@pytest.mark.parametrize('args,match', [
    (('rgb8', 2, 2, 6, 0, bytes(12)), 'encoding'),
    (('16UC1', 2, 2, 2, 0, bytes(8)), 'step'),
    (('16UC1', 2, 2, 4, 0, bytes(7)), 'data has 7 bytes'),
    (('16UC1', 0, 0, 0, 0, b''), 'width x height'),
    (('32FC1', 2, 2, 4, 0, bytes(16)), 'step'),
])
def test_bad_images_are_rejected_with_the_field(args: tuple, match: str) -> None:
    with pytest.raises(DepthFormatError, match=match):
        decode_depth(*args)


def _processor(camera: SimulatedD435i) -> DepthProcessor:
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams())
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, camera.params.width,
                                        camera.params.height))
    return processor


@pytest.mark.parametrize('distance', [0.4, 0.8, 1.5, 2.5])
def test_corridor_range_of_a_simulated_obstacle(distance: float) -> None:
    camera = SimulatedD435i(SimCameraParams(seed=3))
    processor = _processor(camera)
    reading = processor.process(decode_depth(*_frame(camera.render(distance))), 0.0)
    # a low percentile is conservative: within the D435i's noise below the truth
    assert distance - 0.03 - 0.01 * distance**2 <= reading.value <= distance + 0.005


def test_central_window_without_intrinsics() -> None:
    camera = SimulatedD435i(SimCameraParams(seed=4))
    reading = DepthProcessor().process(decode_depth(*_frame(camera.render(1.2))), 0.0)
    assert reading.value == pytest.approx(1.2, abs=0.05)


def test_floor_is_not_an_obstacle_and_far_is_plus_inf() -> None:
    camera = SimulatedD435i(SimCameraParams(seed=5))
    processor = _processor(camera)
    assert processor.process(decode_depth(*_frame(camera.render(math.inf))), 0.0).value == \
        math.inf
    assert processor.process(decode_depth(*_frame(camera.render(5.0))), 1.0).value == math.inf


def test_dark_region_after_a_close_reading_is_minus_inf_never_far() -> None:
    camera = SimulatedD435i(SimCameraParams(seed=6))
    processor = _processor(camera)
    assert processor.process(decode_depth(*_frame(camera.render(0.35))), 10.0).value < 0.4
    dark = np.zeros((480, 848), dtype=np.uint16)     # the D435i returns 0 below 0.28 m
    reading = processor.process(decode_depth(*_frame(dark)), 10.1)
    assert reading.value == -math.inf
    # long after the close reading, darkness tells nothing: NaN (fail-safe downstream)
    assert math.isnan(processor.process(decode_depth(*_frame(dark)), 20.0).value)


def test_speckle_does_not_make_a_false_obstacle() -> None:
    camera = SimulatedD435i(SimCameraParams(seed=7, noise=False))
    mm = camera.render(2.0)
    rng = np.random.default_rng(0)
    speckle = rng.random(mm.shape) < 0.002            # 0.2 % of pixels read 0.3 m
    mm[speckle] = 300
    reading = _processor(camera).process(decode_depth(*_frame(mm)), 0.0)
    assert reading.value == pytest.approx(2.0, abs=0.02)


def _d435_frames():
    store = get_typestore(Stores.ROS2_JAZZY)
    images, info = [], None
    with AnyReader([D435_BAG], default_typestore=store) as reader:
        for connection, _t, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.msgtype.endswith('CameraInfo'):
                info = msg
            else:
                images.append(msg)
    return images, info


def test_real_d435_recording_reads_the_wall_distance() -> None:
    """The shared recording: a wall and whiteboard at about 1.6 m in the image centre."""
    images, info = _d435_frames()
    assert len(images) == 2 and images[0].encoding == 'mono16'
    centre = DepthProcessor(DepthParams(window_fraction=0.1))
    for image in images:
        depth = decode_depth(image.encoding, image.width, image.height, image.step,
                             image.is_bigendian, image.data.tobytes())
        reading = centre.process(depth, 0.0)
        assert 1.3 <= reading.value <= 1.8, reading
    # with the intrinsics, the corridor also sees the nearer object on the right (0.4-0.8 m);
    # the hand-held camera's mounting is unknown, so only the solid kind is asserted (with the
    # default mounting its lower rows, farther than a floor 0.6 m below, read as a drop-off)
    corridor = DepthProcessor(DepthParams())
    corridor.set_intrinsics(Intrinsics(info.k[0], info.k[4], info.k[2], info.k[5], info.width,
                                       info.height))
    reading = corridor.process(depth, 0.0)
    assert 0.3 <= reading.solid <= 0.8 and reading.support > 1000


@pytest.mark.parametrize('pitch', [0.0, 0.2, -0.1])
@pytest.mark.parametrize('size', [(848, 480), (424, 240), (1280, 720)])
def test_integer_fast_path_equals_the_float_path(size, pitch) -> None:
    # process_raw compares 16-bit depth with per-pixel bounds in mm; process computes the
    # corridor test in float: the same range and support, to rounding
    width, height = size
    camera = SimulatedD435i(SimCameraParams(width=width, height=height, camera_pitch=pitch,
                                            seed=4))
    params = DepthParams(camera_pitch=pitch)
    fx, fy, cx, cy = camera.params.intrinsics
    fast, slow = DepthProcessor(params), DepthProcessor(params)
    for processor in (fast, slow):
        processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, width, height))
    for k, distance in enumerate([0.25, 0.32, 0.6, 1.0, 1.7, 2.9, 3.5, math.inf]):
        frame = camera.render(distance)
        frame[::7, ::5] = 0xFFFF
        args = ('16UC1', width, height, 2 * width, 0, frame.tobytes())
        a = slow.process(decode_depth(*args), float(k))
        b = fast.process_raw(decode_depth_raw(*args), float(k))
        # float32 rounding of raw * (0.001 forward) against (raw 0.001) * forward: 1e-7
        assert b.value == pytest.approx(a.value, rel=1e-6, nan_ok=True)
        assert abs(a.support - b.support) <= max(3, a.support // 1000)


@pytest.mark.parametrize('n', [1, 2, 3, 50, 1001, 48_000])
@pytest.mark.parametrize('percent', [0.0, 5.0, 37.5, 50.0, 99.0, 100.0])
def test_partition_percentile_equals_numpy(n, percent) -> None:
    values = np.random.default_rng(n).uniform(0.3, 6.0, n).astype(np.float32)
    expected = float(np.percentile(values.astype(np.float64), percent))
    assert percentile_linear(values, percent) == pytest.approx(expected, rel=1e-12, abs=1e-12)
