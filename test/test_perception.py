# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Real depth perception (issue 11): floor calibration, drop-offs, thin obstacles."""

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from zcbf_assist.bag.calibrate import calibrate_frames
from zcbf_assist.cli import main
from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.core.floor import Mounting, fit_plane, mounting_difference, ray_factors
from zcbf_assist.eval.perception import floor_only, nearest_group, processor_for
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i, pole_box

#: 50 frames of a robot-mounted D4xx over a floor (MIT; README and LICENSE alongside).
AIMS = Path(__file__).parent / 'data' / 'aims_slam_d4xx_floor'
#: Its intrinsics as the issue gives them (none were recorded for the 640x480 profile).
AIMS_INTRINSICS = (383.0, 383.0, 320.0, 240.0)
def _aims_frames() -> list[np.ndarray]:
    return [cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in sorted((AIMS / 'depth').glob(
        '*.png'))]


@pytest.fixture(scope='module')
def aims_calibration(tmp_path_factory) -> tuple[Mounting, Path]:
    out = tmp_path_factory.mktemp('calib') / 'mounting.yaml'
    assert main(['calibrate', str(AIMS / 'depth'), '--intrinsics',
                 ','.join(f'{v:g}' for v in AIMS_INTRINSICS), '--out', str(out)]) == 0
    p = yaml.safe_load(out.read_text())['depth_node']['ros__parameters']
    return Mounting(p['camera_height'], p['camera_pitch'], p['camera_roll']), out


def _processor(mounting: Mounting, intrinsics=AIMS_INTRINSICS, **params) -> DepthProcessor:
    return processor_for(mounting, intrinsics, 640, 480, **params)


def test_calibrate_finds_one_mounting_for_all_the_shared_d4xx_frames(aims_calibration) -> None:
    mounting, out = aims_calibration
    # the README of the data: pitched down and rolled (the floor's far edge runs diagonally)
    assert 0.2 < mounting.pitch < 0.5 and 0.05 < mounting.roll < 0.3
    assert 0.3 < mounting.height < 1.0
    frames = [f.astype(np.float32) * np.float32(0.001) for f in _aims_frames()]
    for f in frames:
        f[f == 0] = np.nan
    result = calibrate_frames(frames, *AIMS_INTRINSICS)
    assert len(result.frames) == 50
    for fit in result.frames:          # every frame agrees with the one mounting
        tilt, height = mounting_difference(fit.mounting, mounting)
        assert tilt <= math.radians(3.0) and height <= 0.05
    assert 'camera_roll' in out.read_text() and 'frames used' in out.read_text()


def test_with_the_calibration_the_floor_is_never_the_range(aims_calibration) -> None:
    mounting, _ = aims_calibration
    params = _processor(mounting).params
    compared = 0
    for raw in _aims_frames():
        floor = floor_only(raw, mounting, AIMS_INTRINSICS)
        reading = _processor(mounting).process_raw(RawDepth(floor, 0.001), 0.0)
        assert not math.isfinite(reading.value), reading          # nothing in view / no data
        full = _processor(mounting).process_raw(RawDepth(raw, 0.001), 0.0)
        assert full.dropoff == math.inf, full        # the floor does not fall away either
        nearest = nearest_group(raw, mounting, AIMS_INTRINSICS, params)
        if nearest < params.min_range:
            assert full.value == -math.inf, (nearest, full)
        elif math.isfinite(nearest):
            assert abs(full.value - nearest) <= 0.1, (nearest, full)
            compared += 1
        else:
            assert not math.isfinite(full.value), full
    assert compared >= 30


@pytest.mark.parametrize('intrinsics', [(360.0, 360.0, 320.0, 240.0),
                                        (410.0, 410.0, 330.0, 235.0)])
def test_the_calibration_does_not_need_exact_intrinsics(intrinsics) -> None:
    frames = [f.astype(np.float32) * np.float32(0.001) for f in _aims_frames()[::5]]
    for f in frames:
        f[f == 0] = np.nan
    mounting = calibrate_frames(frames, *intrinsics).mounting
    for raw in _aims_frames()[::5]:
        floor = floor_only(raw, mounting, intrinsics)
        reading = _processor(mounting, intrinsics).process_raw(RawDepth(floor, 0.001), 0.0)
        assert not math.isfinite(reading.value), reading
        assert _processor(mounting, intrinsics).process_raw(
            RawDepth(raw, 0.001), 0.0).dropoff == math.inf


def test_calibrate_refuses_a_recording_without_floor(tmp_path, capsys) -> None:
    # the shipped librealsense D435 recording faces a wall and a whiteboard
    bag = Path(__file__).parent / 'data' / 'd435_depth_ros2'
    out = tmp_path / 'm.yaml'
    assert main(['calibrate', str(bag), '--topic', '/device_0/sensor_0/Depth_0/image/data',
                 '--out', str(out)]) == 2
    assert 'no floor visible' in capsys.readouterr().err and not out.exists()


def _sim_frames(mounting: Mounting, count: int = 3, noise: bool = True, **render) -> list:
    camera = SimulatedD435i(SimCameraParams(width=424, height=240, camera_height=mounting.height,
                                            camera_pitch=mounting.pitch,
                                            camera_roll=mounting.roll, noise=noise, seed=2))
    return camera, [camera.render_boxes(**{'boxes': [], **render}) for _ in range(count)]


def test_calibrate_refuses_frames_that_disagree(tmp_path, capsys) -> None:
    folder = tmp_path / 'moved'
    folder.mkdir()
    for k, pitch in enumerate((0.2, 0.2, 0.32)):       # the camera tipped 7 deg
        _, frames = _sim_frames(Mounting(0.6, pitch, 0.0), 1)
        cv2.imwrite(str(folder / f'{k}.png'), frames[0])
    camera = SimulatedD435i(SimCameraParams(width=424, height=240))
    fx, fy, cx, cy = camera.params.intrinsics
    assert main(['calibrate', str(folder), '--intrinsics', f'{fx},{fy},{cx},{cy}', '--out',
                 str(tmp_path / 'm.yaml')]) == 2
    assert 'the frames disagree: frame 2' in capsys.readouterr().err


@pytest.mark.parametrize('true', [Mounting(0.6, 0.0, 0.0), Mounting(0.75, 0.3, 0.05),
                                  Mounting(0.5, 0.15, -0.1)])
def test_calibrate_recovers_a_known_mounting(true: Mounting) -> None:
    camera, frames = _sim_frames(true, 3, noise=True, background_range=6.0)
    fx, fy, cx, cy = camera.params.intrinsics
    depth = [f.astype(np.float32) * np.float32(0.001) for f in frames]
    for f in depth:
        f[f == 0] = np.nan
    got = calibrate_frames(depth, fx, fy, cx, cy).mounting
    tilt, height = mounting_difference(got, true)
    assert tilt <= math.radians(0.3) and height <= 0.01, got
    assert abs(got.pitch - true.pitch) <= math.radians(0.3)
    assert abs(got.roll - true.roll) <= math.radians(0.3)


def test_plane_fit_recovers_an_analytic_plane_among_outliers() -> None:
    rng = np.random.default_rng(0)
    true = Mounting(0.8, 0.25, -0.12)
    n = true.up_normal()
    # points on the plane n . p + H = 0, plus 40 % uniform outliers
    basis = np.linalg.svd(n[None, :])[2][1:]
    on = (rng.uniform(-2, 2, (600, 2)) @ basis) - true.height * n
    points = np.vstack([on + rng.normal(0, 0.003, on.shape), rng.uniform(-3, 3, (400, 3))])
    fit = fit_plane(points, 0.02, prior=Mounting(0.6, 0.0, 0.0))
    tilt, height = mounting_difference(fit.mounting, true)
    assert tilt < math.radians(0.5) and height < 0.005
    assert 0.55 <= fit.inlier_fraction <= 0.7


def _frame_params(**overrides) -> tuple[SimulatedD435i, DepthProcessor]:
    camera = SimulatedD435i(SimCameraParams(**{'seed': 3, **overrides.pop('camera', {})}))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams(**overrides))
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    return camera, processor


@pytest.mark.parametrize('diameter, distances', [
    (0.02, (1.5, 1.2, 1.0, 0.8, 0.6, 0.4)), (0.01, (1.0, 0.8, 0.6, 0.4))])
@pytest.mark.parametrize('noise_scale', [1.0, 3.0])
def test_a_thin_pole_before_a_wall_is_read_at_its_distance(diameter, distances,
                                                           noise_scale) -> None:
    # 848x480, the D435i noise model, the wall 1 m behind the pole
    for distance in distances:
        for lateral in (-0.2, 0.0, 0.13):
            camera, processor = _frame_params(camera={'noise_scale': noise_scale})
            frame = camera.render_boxes([pole_box(distance, diameter, lateral)],
                                        background_range=distance + 1.0)
            reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
            assert abs(reading.value - distance) <= 0.1, (diameter, distance, lateral, reading)


def test_the_percentile_statistic_reads_through_a_thin_pole() -> None:
    # what issue 11 found, kept reproducible: the 5th percentile of all corridor pixels
    camera, processor = _frame_params(range_statistic='percentile')
    frame = camera.render_boxes([pole_box(0.6, 0.01)], background_range=1.6)
    assert processor.process_raw(RawDepth(frame, 0.001), 0.0).value > 1.5


@pytest.mark.parametrize('distance', [0.6, 1.0, 1.5, 2.0, 2.5, 3.0])
def test_speckle_never_reads_nearer_than_the_truth(distance) -> None:
    rng = np.random.default_rng(int(distance * 10))
    for k in range(3):
        camera, processor = _frame_params(camera={'noise_scale': 3.0, 'hole_fraction': 0.02,
                                                  'seed': k})
        frame = camera.render_boxes([], background_range=distance)
        # 2000 isolated pixels anywhere nearer than the wall
        index = rng.integers(0, frame.size, 2000)
        frame.ravel()[index] = rng.integers(300, int(distance * 1000), index.size)
        reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
        assert reading.value >= distance - 0.1, reading


@pytest.mark.parametrize('edge, depth', [(1.2, 0.15), (1.8, 0.1), (1.5, 1.0)])
def test_a_dropoff_is_read_at_the_edge(edge, depth) -> None:
    camera, processor = _frame_params()
    frame = camera.render_boxes([], dropoff_forward=edge, dropoff_depth=depth)
    reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
    assert reading.kind == 'dropoff' and reading.solid == math.inf
    assert abs(reading.dropoff - edge) <= 0.1 and reading.value == reading.dropoff


def test_the_nearer_hazard_wins_and_each_kind_is_reported() -> None:
    camera, processor = _frame_params()
    frame = camera.render_boxes([pole_box(1.6, 0.05)], dropoff_forward=1.2)
    reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
    assert abs(reading.dropoff - 1.2) <= 0.1 and abs(reading.solid - 1.6) <= 0.1
    assert reading.value == reading.dropoff and reading.kind == 'dropoff'


def test_a_dropoff_nearer_than_the_visible_floor_is_too_close() -> None:
    # pitch 0, 0.6 m high: the nearest floor in view is about 1.1 m ahead
    camera, processor = _frame_params()
    frame = camera.render_boxes([], dropoff_forward=0.7)
    reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
    assert reading.dropoff == -math.inf and reading.value == -math.inf


def test_missing_floor_data_is_not_a_dropoff() -> None:
    # black carpet or sunlight: the floor returns nothing over a patch
    camera, processor = _frame_params()
    frame = camera.render_boxes([])
    frame[300:, 300:560] = 0
    reading = processor.process_raw(RawDepth(frame, 0.001), 0.0)
    assert reading.dropoff == math.inf and reading.value == math.inf
    assert reading.floor_no_data > 0.3


def test_the_floor_at_a_wrong_mounting_is_read_as_an_obstacle_and_the_fit_fixes_it() -> None:
    # the camera really sits 5 cm higher, pitched 4 deg down and rolled 3 deg; the node is
    # told the nominal mounting
    true = Mounting(0.65, math.radians(4.0), math.radians(3.0))
    camera = SimulatedD435i(SimCameraParams(camera_height=true.height, camera_pitch=true.pitch,
                                            camera_roll=true.roll, seed=1))
    fx, fy, cx, cy = camera.params.intrinsics
    frames = [camera.render_boxes([]) for _ in range(35)]
    fixed = DepthProcessor(DepthParams())
    fixed.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    wrong = fixed.process_raw(RawDepth(frames[0], 0.001), 0.0)
    assert math.isfinite(wrong.value) and wrong.value < 3.0      # the floor as an obstacle
    fitted = DepthProcessor(DepthParams(floor_fit='startup', floor_fit_frames=30))
    fitted.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    readings = [fitted.process_raw(RawDepth(f, 0.001), k / 30) for k, f in enumerate(frames)]
    assert all(math.isnan(r.value) for r in readings[:29])           # no mounting: no range
    assert 'fitting the floor' in readings[0].reason
    assert fitted.mounting is not None
    tilt, height = mounting_difference(fitted.mounting, true)
    assert tilt <= math.radians(0.3) and height <= 0.01
    assert all(r.value == math.inf for r in readings[30:]), readings[30:]


def test_the_floor_fit_stays_within_its_bounds_and_keeps_a_covered_floor() -> None:
    true = Mounting(0.6, math.radians(12.0), 0.0)      # 12 deg off the configured pitch 0
    camera = SimulatedD435i(SimCameraParams(camera_pitch=true.pitch, seed=1))
    fx, fy, cx, cy = camera.params.intrinsics
    bounded = DepthProcessor(DepthParams(floor_fit='startup', floor_fit_frames=2,
                                         floor_fit_max_tilt=0.1))
    bounded.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    for k in range(4):
        reading = bounded.process_raw(RawDepth(camera.render_boxes([]), 0.001), k / 30)
    assert bounded.mounting is None and math.isnan(reading.value)
    assert 'floor fit refused' in reading.reason and 'floor_fit_max_tilt' in reading.reason
    # tracking: a board 0.5 m ahead covers the floor; the last good mounting is kept
    tracking = DepthProcessor(DepthParams(floor_fit='track', floor_fit_frames=2,
                                          floor_fit_every=1, camera_pitch=true.pitch))
    tracking.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    for k in range(3):
        tracking.process_raw(RawDepth(camera.render_boxes([]), 0.001), k / 30)
    good = tracking.mounting
    assert good is not None
    covered = SimulatedD435i(SimCameraParams(camera_pitch=true.pitch, obstacle_width=3.0,
                                             seed=1))
    for k in range(3, 8):
        tracking.process_raw(RawDepth(covered.render(0.45), 0.001), k / 30)
    assert tracking.mounting == good and 'refused' in tracking.floor.status


@pytest.mark.parametrize('mounting', [Mounting(0.6, 0.3, 0.1), Mounting(0.8, -0.1, -0.25)])
def test_the_corridor_marker_lies_in_the_floor_frame_of_the_mounting(mounting) -> None:
    from builtin_interfaces.msg import Time

    from zcbf_assist.nodes.markers import depth_markers

    box = depth_markers(Time(), DepthParams(), 1.0, mounting).markers[0]
    q = box.pose.orientation
    w, x, y, z = q.w, q.x, q.y, q.z
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    v = rotation @ np.array([1.0, 0.0, 0.0])     # the box's x axis, camera frame x fwd z up
    # to the optical ray (a, b) = (-y/x, -z/x) per metre of depth x, then the floor frame:
    # the box's axis is the floor's forward direction
    f = ray_factors(np.array([[-v[1] / v[0]]]), np.array([[-v[2] / v[0]]]), mounting)
    got = np.array([f.forward_per_z[0, 0], f.right_per_z[0, 0], f.drop_per_z[0, 0]]) * v[0]
    assert np.allclose(got, (1.0, 0.0, 0.0), atol=1e-6), got
    # the box centre sits mid-corridor: half max_range ahead, between the height bounds
    c = box.pose.position
    f = ray_factors(np.array([[-c.y / c.x]]), np.array([[-c.z / c.x]]), mounting)
    assert f.forward_per_z[0, 0] * c.x == pytest.approx(1.5, abs=1e-6)
    assert mounting.height - f.drop_per_z[0, 0] * c.x == pytest.approx(0.825, abs=1e-6)


def test_floor_tracking_follows_the_real_camera_within_its_bounds(aims_calibration) -> None:
    mounting, _ = aims_calibration
    processor = _processor(mounting, floor_fit='track', floor_fit_frames=3, floor_fit_every=1)
    for k, raw in enumerate(_aims_frames()):
        reading = processor.process_raw(RawDepth(raw, 0.001), 0.1 * k)
        if k >= 3:
            tracked = processor.mounting
            assert tracked is not None
            tilt, height = mounting_difference(tracked, mounting)
            assert tilt <= math.radians(3.0) and height <= 0.02
            assert reading.dropoff == math.inf
    assert processor.floor.refused == 0 and processor.floor.fits == 48


def test_the_perception_command_writes_the_measured_tables(tmp_path) -> None:
    import json

    assert main(['perception', '--data', str(AIMS / 'depth'), '--out', str(tmp_path)]) == 0
    result = json.loads((tmp_path / 'perception.json').read_text())
    for key in ('real_floor', 'real_floor_fx_360', 'real_floor_fx_410_shifted'):
        floor = result[key]
        assert floor['frames'] == 50 and floor['floor_only_finite'] == 0
        assert floor['false_dropoffs'] == 0
        assert floor['full_within_0_1_m'] == floor['full_compared'] >= 30
    objects = [r for r in result['thin_poles'] if r['statistic'] == 'objects']
    assert all(r['worst_error_m']['1.0'] <= 0.1 for r in objects)
    assert max(result['speckle_3x'].values()) <= 0.1


def test_a_floor_fit_without_camera_info_says_what_it_waits_for() -> None:
    processor = DepthProcessor(DepthParams(floor_fit='startup'))
    camera = SimulatedD435i(SimCameraParams(seed=1))
    reading = processor.process_raw(RawDepth(camera.render_boxes([]), 0.001), 0.0)
    assert math.isnan(reading.value) and 'camera_info' in reading.reason


def test_an_unquoted_off_in_a_params_file_is_refused_with_the_fix(tmp_path) -> None:
    from zcbf_assist.core.errors import ParameterError
    from zcbf_assist.params import load_params_file

    path = tmp_path / 'p.yaml'
    path.write_text('depth_node:\n  ros__parameters:\n    floor_fit: off\n')
    with pytest.raises(ParameterError, match='floor_fit.*quote it'):
        load_params_file(path)


def test_floor_tracking_refits_every_floor_fit_every_frames() -> None:
    # issue 22 finding 7: 30 startup frames, then a refit every 15 frames: 1 + 270 / 15 = 19
    # fits in 300 frames (the frame counter used to advance only on fitted frames: 2 fits)
    camera = SimulatedD435i(SimCameraParams(seed=3))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams(floor_fit='track', floor_fit_frames=30,
                                           floor_fit_every=15))
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, 848, 480))
    frame = RawDepth(camera.render_boxes([]), 0.001)
    for k in range(300):
        processor.process_raw(frame, k / 30)
    assert processor.floor.refused == 0
    assert processor.floor.fits == 19


def _bag_with_infos(path: Path, frames: list, infos: list[tuple[str, int, int, tuple]]) -> None:
    from zcbf_assist.bag import format as bagfmt

    with bagfmt.BagWriter(path) as writer:
        for k, frame in enumerate(frames):
            t_ns = 1_000_000_000 + k * 33_000_000
            for topic, width, height, (fx, fy, cx, cy) in infos:
                writer.write('camera_info', t_ns,
                             bagfmt.camera_info(t_ns, width, height, fx, fy, cx, cy), topic)
            writer.write('depth', t_ns, bagfmt.image(t_ns, frame))


def test_calibrate_takes_the_camera_info_of_the_depth_images_and_refuses_a_mismatch(
        tmp_path, capsys) -> None:
    # issue 22 finding 8: with the colour camera's 1280x720 info in the bag, the first info
    # on any topic gave height 0.292 m (truth 0.600 m) at 100 % inliers
    from zcbf_assist.interfaces import TOPICS

    true = Mounting(0.6, 0.2, 0.0)
    camera, frames = _sim_frames(true, 3, noise=False, background_range=6.0)
    depth_info = (TOPICS['camera_info'].name, 424, 240, camera.params.intrinsics)
    colour = ('/camera/camera/color/camera_info', 1280, 720, (910.0, 910.0, 640.0, 360.0))
    both = tmp_path / 'both'
    _bag_with_infos(both, frames, [colour, depth_info])
    out = tmp_path / 'm.yaml'
    assert main(['calibrate', str(both), '--out', str(out)]) == 0
    p = yaml.safe_load(out.read_text())['depth_node']['ros__parameters']
    assert p['camera_height'] == pytest.approx(0.6, abs=0.01)
    # only an info of another size: refused, naming both sizes
    mixed = tmp_path / 'mixed'
    _bag_with_infos(mixed, frames, [colour])
    assert main(['calibrate', str(mixed), '--out', str(tmp_path / 'n.yaml')]) == 2
    err = capsys.readouterr().err
    assert '1280x720' in err and '424x240' in err and not (tmp_path / 'n.yaml').exists()
