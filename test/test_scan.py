# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The hazard scan (issue 14 item 1): known geometry in simulation, the shared D4xx floor."""

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from zcbf_assist.cli import main
from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.core.floor import Mounting
from zcbf_assist.core.scan import HazardScanner
from zcbf_assist.eval.perception import floor_only, processor_for
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i, board_box

AIMS = Path(__file__).parent / 'data' / 'aims_slam_d4xx_floor'
AIMS_INTRINSICS = (383.0, 383.0, 320.0, 240.0)


def _camera(noise: bool = False) -> tuple[SimulatedD435i, DepthProcessor]:
    camera = SimulatedD435i(SimCameraParams(width=424, height=240, seed=1, noise=noise))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams())
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, 424, 240))
    return camera, processor


def _bearings(scan) -> np.ndarray:
    return scan.angle_min + scan.angle_increment * np.arange(scan.ranges.size)


def test_the_scan_spans_the_field_of_view_as_a_laserscan() -> None:
    camera, processor = _camera()
    scan = HazardScanner().scan(processor, RawDepth(camera.render_boxes([], 6.0), 0.001))
    fx = camera.params.intrinsics[0]
    half = math.atan2(424 / 2.0, fx)                     # the D435i's horizontal half FOV
    assert scan.angle_min == pytest.approx(-half, abs=0.03)
    assert scan.angle_max == pytest.approx(half, abs=0.03)
    assert scan.angle_min + scan.angle_increment * (scan.ranges.size - 1) == \
        pytest.approx(scan.angle_max)
    assert scan.ranges.size == DepthParams().scan_bins
    # the floor is clear out to max_range (the wall 6 m away is beyond it): +Inf everywhere
    assert np.all(scan.ranges == np.inf)


@pytest.mark.parametrize('forward, lateral', [(1.5, -0.6), (1.0, 0.45), (2.2, 0.0)])
def test_a_board_beside_the_path_is_read_at_its_bearing_and_distance(forward, lateral) -> None:
    # a 0.3 m wide board, lateral > 0 to the camera's right (Box), i.e. negative bearings
    camera, processor = _camera(noise=True)
    frame = camera.render_boxes([board_box(forward, 0.3, 1.0, lateral=lateral)], 6.0)
    scan = HazardScanner().scan(processor, RawDepth(frame, 0.001))
    bearing = _bearings(scan)
    edges = (math.atan2(-(lateral + 0.15), forward), math.atan2(-(lateral - 0.15), forward))
    within = (bearing > edges[0] + scan.angle_increment) & \
        (bearing < edges[1] - scan.angle_increment)
    assert within.any()
    expected = forward / np.cos(bearing[within])         # the face, along each bearing
    np.testing.assert_allclose(scan.ranges[within], expected, atol=0.05)
    away = (bearing < edges[0] - 2 * scan.angle_increment) | \
        (bearing > edges[1] + 2 * scan.angle_increment)
    assert np.all(scan.ranges[away] == np.inf)
    assert scan.solid_bins >= int(np.count_nonzero(within)) and scan.dropoff_bins == 0


def test_a_dropoff_ahead_is_read_at_the_edge_along_every_bearing() -> None:
    camera, processor = _camera()
    frame = camera.render_boxes([], 6.0, dropoff_forward=1.4, dropoff_depth=0.2)
    scan = HazardScanner().scan(processor, RawDepth(frame, 0.001))
    edge = 1.4 / np.cos(_bearings(scan))
    reach = edge <= DepthParams().dropoff_max_range
    assert reach.sum() > 20 and scan.dropoff_bins >= reach.sum() - 2
    # never farther than the edge, at most a grid row (0.1 m of floor here) nearer
    assert np.all(scan.ranges[reach] <= edge[reach] + 0.01)
    assert np.all(scan.ranges[reach] >= edge[reach] - 0.12)


def test_no_data_is_nan_and_a_float_image_or_missing_intrinsics_give_no_scan() -> None:
    camera, processor = _camera()
    dark = np.zeros((240, 424), dtype=np.uint16)
    assert np.all(np.isnan(HazardScanner().scan(processor, RawDepth(dark, 0.001)).ranges))
    assert HazardScanner().scan(processor, RawDepth(dark.astype(np.float32), 1.0)) is None
    assert HazardScanner().scan(DepthProcessor(), RawDepth(dark, 0.001)) is None


@pytest.fixture(scope='module')
def aims(tmp_path_factory) -> tuple[Mounting, list[np.ndarray]]:
    out = tmp_path_factory.mktemp('scan') / 'mounting.yaml'
    assert main(['calibrate', str(AIMS / 'depth'), '--intrinsics',
                 ','.join(f'{v:g}' for v in AIMS_INTRINSICS), '--out', str(out)]) == 0
    p = yaml.safe_load(out.read_text())['depth_node']['ros__parameters']
    frames = [cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
              for f in sorted((AIMS / 'depth').glob('*.png'))]
    return Mounting(p['camera_height'], p['camera_pitch'], p['camera_roll']), frames


def test_on_the_shared_d4xx_floor_the_floor_is_no_hazard(aims) -> None:
    # real stereo over a real floor, at the calibrated mounting: the floor alone never reads
    # as a hazard or a drop-off in any bearing, and the scan sees at least what the corridor
    # sees (its nearest object, within the corridor's half width of the forward axis)
    mounting, frames = aims
    compared = 0
    for raw in frames:
        processor = processor_for(mounting, AIMS_INTRINSICS, 640, 480)
        floor = HazardScanner().scan(processor, RawDepth(floor_only(raw, mounting,
                                                                    AIMS_INTRINSICS), 0.001))
        assert not np.any(np.isfinite(floor.ranges)), floor.ranges
        scan = HazardScanner().scan(processor, RawDepth(raw, 0.001))
        reading = processor.process_raw(RawDepth(raw, 0.001), 0.0)
        if math.isfinite(reading.value) and reading.kind == 'solid':
            reach = math.hypot(reading.value, processor.params.corridor_half_width)
            assert np.nanmin(scan.ranges) <= reach + 0.05, (reading, scan.ranges)
            compared += 1
    assert compared >= 20


def test_a_dropoff_at_the_near_edge_of_the_visible_floor_is_too_close() -> None:
    # a level camera 0.6 m high sees the floor from about 1.1 m on (212x120): a drop-off there
    # may be nearer than any pixel shows, so it reads -Inf as obstacle_range does
    camera = SimulatedD435i(SimCameraParams(width=212, height=120, seed=1, noise=False))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams())
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, 212, 120))
    raw = RawDepth(camera.render_boxes([], 8.0, dropoff_forward=1.1), 0.001)
    scan = HazardScanner().scan(processor, raw)
    central = np.abs(_bearings(scan)) < 0.6
    assert np.all(scan.ranges[central] == -np.inf)
    assert processor.process_raw(raw, 0.0).dropoff == -math.inf


def test_the_scan_is_rate_limited_by_the_frame_stamps() -> None:
    # 90 Hz frames, scan_rate 30 Hz (the default): every third frame; 0: none; a stamp that
    # goes back (a clock step) scans again at once
    camera, processor = _camera()
    assert processor.params.scan_rate == 30.0
    raw = RawDepth(camera.render_boxes([], 6.0), 0.001)
    scanner = HazardScanner()
    stamps = [k / 90.0 for k in range(90)]
    scanned = [t for t in stamps if scanner.scan(processor, raw, t) is not None]
    assert len(scanned) == 30 and scanned[1] - scanned[0] == pytest.approx(3 / 90.0)
    assert scanner.scan(processor, raw, 0.5) is not None
    off = DepthProcessor(DepthParams(scan_rate=0.0))
    off.set_intrinsics(processor.intrinsics)
    assert HazardScanner().scan(off, raw, 0.0) is None


@pytest.mark.parametrize(('camera_hz', 'jitter_s', 'expected'), [
    (30.0, 0.0, 90),          # the camera at the scan rate: every frame
    (30.0, 0.006, 90),        # ... also with its stamps jittered by 6 ms
    (90.0, 0.003, 90),        # a 90 Hz camera: every third frame
    (40.0, 0.0, 90),          # a 40 Hz camera: never faster than the scan rate
])
def test_the_scan_rate_gate_keeps_the_rate_and_tolerates_jittered_stamps(
        camera_hz: float, jitter_s: float, expected: int) -> None:
    # 3 s of frames at scan_rate 30 Hz; the stamps of a 30 Hz camera taken on a 10 ms grid
    # (the 2-D loop's: 30 and 40 ms apart) are the quantised case of the jitter
    camera, processor = _camera()
    raw = RawDepth(camera.render_boxes([], 6.0), 0.001)
    scanner = HazardScanner()
    rng = np.random.default_rng(3)
    count = int(round(3.0 * camera_hz))
    stamps = np.arange(count) / camera_hz + rng.uniform(-jitter_s, jitter_s, count)
    scanned = [t for t in stamps if scanner.scan(processor, raw, float(t)) is not None]
    assert abs(len(scanned) - expected) <= 1, len(scanned)
    # at most one scan more than the rate in any second
    for start in np.arange(0.0, 2.0, 0.1):
        inside = [t for t in scanned if start <= t < start + 1.0]
        assert len(inside) <= 31, (start, len(inside))
    grid = np.floor(np.arange(90) / 30.0 * 100.0 + 1e-6) / 100.0
    scanner = HazardScanner()
    assert sum(scanner.scan(processor, raw, float(t)) is not None for t in grid) == 90


def test_right_after_a_dark_near_corridor_the_clear_floor_is_read_too_close() -> None:
    # a person under the minimum depth fills the view (no data), then one frame shows the
    # floor clear (the person flickers out of it, or is seen between the legs): within
    # close_hold_time the clear bins are the background past the person, -Inf as the
    # corridor's reading is; after it the floor is clear again
    camera, processor = _camera()
    p = processor.params
    scanner = HazardScanner()
    dark = np.zeros((240, 424), dtype=np.uint16)
    clear = camera.render_boxes([], 6.0)
    first = processor.process_raw(RawDepth(dark, 0.001), 0.0)
    assert math.isnan(first.value) and first.background_beyond == 0.0
    blind = scanner.scan(processor, RawDepth(dark, 0.001), 0.0, first.background_beyond)
    assert np.all(np.isnan(blind.ranges)) and blind.held_bins == 0   # no data stays NaN
    reading = processor.process_raw(RawDepth(clear, 0.001), 0.1)
    assert reading.background_beyond == pytest.approx(p.max_range_rate * 0.1)
    scan = scanner.scan(processor, RawDepth(clear, 0.001), 0.1, reading.background_beyond)
    assert np.all(scan.ranges == -np.inf) and scan.held_bins == scan.ranges.size
    late = p.close_hold_time + 0.2
    after = processor.process_raw(RawDepth(clear, 0.001), late)
    assert math.isnan(after.background_beyond) and after.value == np.inf
    assert np.all(scanner.scan(processor, RawDepth(clear, 0.001), late,
                               after.background_beyond).ranges == np.inf)


def test_during_a_close_hold_a_hazard_nearer_than_its_bound_keeps_its_range() -> None:
    # a board 1.0 m ahead on the right stays a hazard at its range; the clear bins past a
    # close reading read -Inf
    camera, processor = _camera()
    frame = camera.render_boxes([board_box(1.0, 0.3, 1.0, lateral=0.45)], 6.0)
    scan = HazardScanner().scan(processor, RawDepth(frame, 0.001), None, 1.5)
    finite = np.isfinite(scan.ranges)
    assert finite.any() and np.all(scan.ranges[finite] < 1.5)
    assert np.all(scan.ranges[~finite] == -np.inf)
    assert scan.held_bins == int(np.count_nonzero(~finite))


def test_a_close_reading_that_jumps_with_the_near_corridor_lit_is_the_scans_own() -> None:
    # a board 0.5 m ahead (close), then the corridor's reading jumps with the floor near the
    # camera in view (a door jamb at the corridor's edge, out of its support): the corridor
    # holds it (-Inf), but nothing can be under the minimum depth unseen, so every scan bin
    # stays its own reading (the askew 0.80 m door passed again: test_node_loop_2d.py)
    camera, processor = _camera()
    near = processor.process_raw(RawDepth(camera.render_boxes([board_box(0.5, 0.3, 1.0)],
                                                              6.0), 0.001), 0.0)
    assert 0.0 < near.value < processor.params.close_threshold
    assert math.isnan(near.background_beyond)
    jumped = processor.process_raw(RawDepth(camera.render_boxes([], 6.0), 0.001), 0.05)
    assert jumped.value == -np.inf and math.isnan(jumped.background_beyond)
