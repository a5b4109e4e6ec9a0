# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D world, its rendering and the 2-D loop in three modes (issue 14 items 3-5)."""

import math

import numpy as np
import pytest

from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.core.hazard_memory import HazardMemory
from zcbf_assist.core.scan import HazardScanner
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.closed_loop_2d import MODES, run_2d
from zcbf_assist.sim.scenario import ScenarioError
from zcbf_assist.sim.scenarios2d import load_scenario_2d, parse_scenario_2d, shipped_scenarios_2d
from zcbf_assist.sim.world2d import Dropoff, Face, Mover, World, WorldCamera, true_clearance

pytestmark = pytest.mark.slow


def _eye(width: int = 212, height: int = 120) -> tuple[WorldCamera, DepthProcessor]:
    camera = SimulatedD435i(SimCameraParams(width=width, height=height, seed=1, noise=False))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(DepthParams())
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, width, height))
    return WorldCamera(camera, 0.5), processor


@pytest.mark.parametrize('pose', [(0.0, 0.0, 0.0), (1.0, 0.3, 0.5), (0.5, -0.2, -0.4)])
def test_a_wall_is_rendered_and_scanned_where_it_is(pose) -> None:
    # the wall x = 3 across the world: each bearing reads the camera's distance to it along
    # that bearing, whatever the chair's pose
    eye, processor = _eye()
    world = World(faces=(Face(3.0, -6.0, 3.0, 6.0, 0.0, 4.0),))
    scan = HazardScanner().scan(processor, RawDepth(eye.render(world, pose, 0.0), 0.001))
    bearing = scan.angle_min + scan.angle_increment * np.arange(scan.ranges.size)
    camera_x = pose[0] + 0.5 * math.cos(pose[2])
    expected = (3.0 - camera_x) / np.cos(pose[2] + bearing)
    within = (expected > 0) & (expected < 2.9)
    assert within.sum() > 10
    np.testing.assert_allclose(scan.ranges[within], expected[within], atol=0.05)


def test_the_level_camera_meets_faces_per_column_as_the_per_pixel_intersection_does() -> None:
    from zcbf_assist.eval.campaign2d import generate_case_2d

    eye, _ = _eye()
    assert eye.level
    worlds = [parse_scenario_2d(generate_case_2d(case, 7)).world for case in range(5)]
    worlds.append(World(faces=worlds[0].faces, movers=(Mover(2.0, 1.5, vy=-0.8, t0=0.0),)))
    for world in worlds:
        for pose, t in (((0.0, 0.0, 0.0), 0.0), ((1.2, -0.4, 0.7), 2.5)):
            assert [tuple(row) for row in world.segments_at(t)] == [
                (f.x0, f.y0, f.x1, f.y1, f.bottom, f.top) for f in world.faces_at(t)]
            fast = eye.true_depth(world, pose, t)
            slow = eye.true_depth(world, pose, t, per_pixel=True)
            np.testing.assert_array_equal(fast, slow)
    pitched = SimulatedD435i(SimCameraParams(width=212, height=120, camera_pitch=0.2))
    assert not WorldCamera(pitched, 0.5).level       # a pitched camera: per pixel


def test_nearest_hazard_point_is_on_the_nearest_face_or_edge() -> None:
    from zcbf_assist.sim.world2d import nearest_hazard

    world = World(faces=(Face(2.0, -1.0, 2.0, 1.0),), dropoffs=(Dropoff(-1.0, -5.0, -1.0, 5.0),))
    distance, point = nearest_hazard(world, (1.5, 0.5), 0.0)
    assert distance == pytest.approx(0.5) and point == pytest.approx((2.0, 0.5))
    distance, point = nearest_hazard(world, (-0.5, 3.0), 0.0)     # the drop-off edge x = -1
    assert distance == pytest.approx(0.5) and point == pytest.approx((-1.0, 3.0))
    assert nearest_hazard(world, (-1.5, 0.0), 0.0) == (0.0, (-1.5, 0.0))   # beyond the edge
    assert nearest_hazard(World(), (0.0, 0.0), 0.0)[0] == math.inf


def test_true_clearance_of_faces_movers_and_dropoffs() -> None:
    world = World(faces=(Face(2.0, -1.0, 2.0, 1.0),), movers=(Mover(0.0, 3.0, vy=-1.0, t0=1.0),),
                  dropoffs=(Dropoff(-1.0, -5.0, -1.0, 5.0),))
    assert true_clearance(world, (0.0, 0.0), 0.0) == pytest.approx(1.0)   # the drop-off line
    assert true_clearance(World(faces=world.faces), (0.0, 1.5), 0.0) == \
        pytest.approx(math.hypot(2.0, 0.5))                               # the face's end
    # the person's box (0.3 deep along x, 0.45 wide along y) walks at -1 m/s in y from t = 1
    assert true_clearance(World(movers=world.movers), (0.0, 0.0), 2.0) == pytest.approx(
        2.0 - 0.225)
    assert true_clearance(world, (-1.5, 0.0), 0.0) == 0.0                 # beyond the edge
    # a face above the hazard band (a table top at 1.8-2 m) is no hazard
    assert true_clearance(World(faces=(Face(1.0, -1.0, 1.0, 1.0, 1.8, 2.0),)), (0.0, 0.0),
                          0.0) == math.inf


def test_the_memory_keeps_a_hazard_the_camera_can_no_longer_see_below_its_view() -> None:
    # campaign2d seed 0 case 17: a drop-off edge seen 1.5 m ahead; the chair rolls up to 0.6 m
    # from it, where the floor lies below the camera's view (visible from 1.08 m): the scan
    # reads nothing there, which must not clear the edge (it did: the chair then drove off it)
    memory = HazardMemory(keep_s=2.0, keep_near_s=10.0)
    memory.add_scan(0.0, (0.0, 0.0, 0.0), [-0.1, 0.0, 0.1], [1.5, 1.5, 1.5], 0.28, 3.0,
                    near=1.08)
    wide = np.linspace(-0.7, 0.7, 15)  # the camera's field of view, in 15 bins
    for t in (2.0, 5.0, 9.5):        # standing there, longer than keep_s: still kept
        memory.add_scan(t, (0.9, 0.0, 0.0), wide, [np.inf] * 15, 0.28, 3.0, near=1.08)
        ahead = memory.points((0.9, 0.0, 0.0))
        assert ahead.shape == (3, 2) and np.all(np.abs(ahead[:, 0] - 0.6) < 0.01)
    # where the camera does see (beyond its near limit), a clear reading clears
    memory.add_scan(9.6, (-0.5, 0.0, 0.0), wide, [np.inf] * 15, 0.28, 3.0, near=1.08)
    assert memory.points((0.0, 0.0, 0.0)).shape == (0, 2)


def test_a_bearing_too_close_to_measure_is_a_hazard_until_the_next_scan_only() -> None:
    # -Inf (closer than range_min: under the minimum depth, or a drop-off nearer than the
    # floor in view) has no place: a hazard at range_min now. Kept as one below the view,
    # each frame's such point stayed as the chair moved: a trail inside the WHILL's outline
    # (its front 0.2925 m ahead of the camera), and beside a drop-off 1 m to the left the
    # chair reversed 4 m at 0.4 m/s while the rider pushed forward
    memory = HazardMemory(keep_s=2.0, keep_near_s=10.0)
    wide = np.linspace(-0.7, 0.7, 15)
    close = np.full(15, np.inf)
    close[-1] = -np.inf
    memory.add_scan(0.0, (0.0, 0.0, 0.0), wide, close, 0.28, 3.0, near=1.08)
    assert memory.points((0.0, 0.0, 0.0)).shape == (1, 2)
    # 0.1 m back, the same bearing still too close: one point, the new one, at range_min
    memory.add_scan(0.1, (-0.1, 0.0, 0.0), wide, close, 0.28, 3.0, near=1.08)
    now = memory.points((-0.1, 0.0, 0.0))
    assert now.shape == (1, 2)
    assert np.hypot(*now[0]) == pytest.approx(0.28)
    # a scan without data there (NaN) tells nothing: the point stays (unknown is not clear)
    blind = np.full(15, np.inf)
    blind[-1] = np.nan
    memory.add_scan(0.15, (-0.1, 0.0, 0.0), wide, blind, 0.28, 3.0, near=1.08)
    assert memory.points((-0.1, 0.0, 0.0)).shape == (1, 2)
    # the bearing measured again (nothing there): nothing is left of it
    memory.add_scan(0.2, (-0.2, 0.0, 0.0), wide, np.full(15, np.inf), 0.28, 3.0, near=1.08)
    assert memory.points((-0.2, 0.0, 0.0)).shape == (0, 2)


def test_the_memory_keeps_what_the_camera_no_longer_sees() -> None:
    memory = HazardMemory(keep_s=2.0)
    # a hazard 1 m ahead, then the chair turns 90 deg left: it is beside the chair, kept
    memory.add_scan(0.0, (0.0, 0.0, 0.0), [0.0], [1.0], 0.28, 3.0)
    memory.add_scan(0.5, (0.0, 0.0, math.pi / 2), [0.0], [np.inf], 0.28, 3.0)
    np.testing.assert_allclose(memory.points((0.0, 0.0, math.pi / 2)), [[0.0, -1.0]],
                               atol=1e-12)
    # back in view and clear: gone; out of view for longer than keep_s: gone
    memory.add_scan(1.0, (0.0, 0.0, 0.0), [-0.5, 0.0, 0.5], [np.inf] * 3, 0.28, 3.0)
    assert memory.points((0.0, 0.0, 0.0)).shape == (0, 2)
    memory.add_scan(1.0, (0.0, 0.0, 0.0), [0.0], [1.0], 0.28, 3.0)
    # out of view for longer than keep_s while the camera stood (turned on the spot): kept,
    # the post beside a waiting chair does not go away (issue 22, finding 6)
    memory.add_scan(3.5, (0.0, 0.0, math.pi), [0.0], [np.inf], 0.28, 3.0)
    assert memory.points((0.0, 0.0, 0.0)).shape == (1, 2)
    # ... and once the camera has also moved KEEP_DISTANCE_M: gone
    memory.add_scan(4.0, (-1.5, 0.0, math.pi), [0.0], [np.inf], 0.28, 3.0)
    assert memory.points((0.0, 0.0, 0.0)).shape == (0, 2)


def test_the_memory_keeps_a_still_hazard_within_reach_until_it_is_seen_through() -> None:
    # issue 22: a low box seen 1.2 m ahead, 0.8 m right; the camera drives 1.3 m on (more than
    # KEEP_DISTANCE_M) and the box is out of view beside it for longer than keep_s: within
    # KEEP_RADIUS_M (0.81 m from the camera) it is kept, not expired
    memory = HazardMemory(keep_s=2.0)
    memory.add_scan(0.0, (0.0, 0.0, 0.0), [math.atan2(-0.8, 1.2)], [math.hypot(1.2, 0.8)],
                    0.28, 3.0)
    box = memory.points((0.0, 0.0, 0.0))
    assert box.shape == (1, 2)
    memory.add_scan(5.0, (1.3, 0.0, 0.0), [0.0], [np.inf], 0.28, 3.0)
    memory.add_scan(12.0, (1.3, 0.0, math.pi / 2), [0.0], [np.inf], 0.28, 3.0)
    kept = memory.points((0.0, 0.0, 0.0))
    assert kept.shape == (1, 2) and np.allclose(kept[0], box[0])
    # turned to it and seen through (in view beyond the near limit, nothing there): gone
    memory.add_scan(12.5, (1.3, 0.0, -math.pi / 2), np.linspace(-0.7, 0.7, 15),
                    [np.inf] * 15, 0.28, 3.0)
    assert memory.points((0.0, 0.0, 0.0)).shape == (0, 2)


def test_doorway_in_every_mode() -> None:
    """The 0.9 m door at 20 deg: no mode enters the margin; the scan assist never stops."""
    summaries = {mode: run_2d(load_scenario_2d('doorway'), mode)['summary'] for mode in MODES}
    for mode, summary in summaries.items():
        assert summary['violations'] == 0, (mode, summary)
    scan = summaries['scan']
    assert scan['pass_time_s'] is not None and scan['stops_before_pass'] == 0
    assert scan['infeasible_steps'] == 0


def test_sim2d_command_writes_its_summary_and_figure(tmp_path, capsys) -> None:
    import json

    from zcbf_assist.cli import main
    assert main(['sim2d', '--scenario', 'turn-toward-wall', '--mode', 'scan', '--out',
                 str(tmp_path)]) == 0
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['scan']['violations'] == 0
    assert (tmp_path / 'world.png').stat().st_size > 10_000
    assert 'scan' in capsys.readouterr().out
    assert main(['sim2d', '--scenario', 'nowhere', '--out', str(tmp_path)]) == 2


def test_the_shipped_2d_scenarios_and_bad_files_are_named() -> None:
    assert shipped_scenarios_2d() == ['camera-dies-lidar-lives', 'corridor-120',
                                      'corridor-turn', 'door-080',
                                      'door-080-askew', 'doorway',
                                      'doorway-turn-after', 'lidar-only', 'lift-drive-in',
                                      'lift-turn-on-spot', 'long-wait-beside-post',
                                      'parallel-park', 'person-crossing', 'post-behind-at-start',
                                      'reverse-into-wall', 'reverse-into-wall-rear-camera',
                                      'reverse-into-wall-rear-lidar', 'reverse-out-of-lift',
                                      'table-legs', 'turn-away-from-wall',
                                      'turn-away-from-wall-parked', 'turn-toward-low-box',
                                      'turn-toward-wall', 'turn-toward-wall-beside']
    # a table: the top's 4 edges at 0.68-0.72 m, and 4 round legs of POLE_SIDES faces whose
    # corners lie on the 2.5 cm circle at the table's corners, inset by the radius
    from zcbf_assist.sim.world2d import POLE_SIDES
    tables = load_scenario_2d('table-legs').world.faces[4:]
    assert len(tables) == 2 * (4 + 4 * POLE_SIDES)
    assert all((f.bottom, f.top) == (pytest.approx(0.68), 0.72) for f in tables[:4])
    leg = tables[4:4 + POLE_SIDES]
    corners = np.array([[f.x0, f.y0] for f in leg])
    centre = corners.mean(axis=0)
    assert centre == pytest.approx([2.5 + 0.6 - 0.0125, 0.85 + 0.4 - 0.0125])
    assert np.hypot(*(corners - centre).T) == pytest.approx(np.full(POLE_SIDES, 0.0125))
    assert all(f.top == pytest.approx(0.68) for f in leg)
    turn = load_scenario_2d('corridor-turn')
    assert turn.joystick(6.0) == (0.5, 0.45) and turn.joystick(10.0) == (0.5, 0.0)
    assert turn.pass_y == 2.5 and len(turn.world.faces) == 4 + 4
    base = {'name': 'x', 'duration': 5.0, 'joystick': [{'from': 0.0, 'v': 0.5}]}
    for bad, key in [({'world': {'walls': [{'from': [0, 0]}]}}, 'world.walls[0].to'),
                     ({'world': {'doors': [{'centre': [3, 0], 'width': 0.05}]}},
                      'world.doors[0].width'),
                     ({'world': {'chairs': []}}, 'world: unknown key'),
                     ({'world': {'poles': [{'centre': [1, 0], 'radius': 0.001}]}},
                      'world.poles[0].radius'),
                     ({'world': {'tables': [{'centre': [1, 0], 'length': 1.0, 'width': 0.6,
                                             'leg_radius': 0.2}]}},
                      'world.tables[0].leg_radius'),
                     ({'joystick': [{'from': 0.0, 'v': 'sin('}]}, 'joystick[0].v'),
                     ({'pass': {'z': 1.0}}, 'pass: unknown key')]:
        with pytest.raises(ScenarioError, match=key.replace('[', r'\[').replace(']', r'\]')):
            parse_scenario_2d({**base, **bad})


def test_an_unknown_mode_is_refused_by_name() -> None:
    from zcbf_assist.core.errors import ParameterError
    with pytest.raises(ParameterError, match='mode'):
        run_2d(load_scenario_2d('doorway'), 'bumper')


def test_the_zone_stop_baseline_stops_slows_and_passes_by_its_polygons() -> None:
    from zcbf_assist.core.zone_stop import ZONE_MIN_POINTS, zone_stop_command
    few = [[0.2, 0.0]] * (ZONE_MIN_POINTS - 1)
    assert zone_stop_command(few, 1.0, 0.5) == (1.0, 0.5)          # under min_points
    assert zone_stop_command([[0.3, 0.25]] * ZONE_MIN_POINTS, 1.0, 0.5) == (0.0, 0.0)
    # in the slowdown polygon only (beyond 0.4 m ahead, or beside the stop one)
    assert zone_stop_command([[0.5, 0.0], [0.55, 0.1], [0.2, 0.35], [0.1, -0.38]],
                             1.0, 0.5) == pytest.approx((0.3, 0.15))
    assert zone_stop_command([[0.7, 0.0]] * 10 + [[-0.1, 0.0]] * 10, 1.0, 0.5) == (1.0, 0.5)


def test_the_body_clearance_is_the_outlines_distance_to_the_nearest_hazard() -> None:
    # issue 23 item 2: the chair's whole outline, not one point, against faces and drop-offs
    from zcbf_assist.core.footprint import WHILL_FOOTPRINT, Footprint
    from zcbf_assist.sim.world2d import Dropoff, Face, World, body_clearance

    body = Footprint.parse(WHILL_FOOTPRINT)
    wall = World(faces=(Face(2.0, -1.0, 2.0, 1.0),))
    assert body_clearance(wall, body.placed((0.0, 0.0, 0.0)), 0.0) == pytest.approx(1.2075)
    # turned a quarter to the left, its right side (0.277 m) faces the wall
    assert body_clearance(wall, body.placed((1.5, 0.0, math.pi / 2)), 0.0) == \
        pytest.approx(0.5 - 0.277)
    assert body_clearance(wall, body.placed((1.5, 0.0, 0.0)), 0.0) == 0.0       # through it
    inside = World(faces=(Face(0.1, 0.0, 0.2, 0.0),))                           # under it
    assert body_clearance(inside, body.placed((0.0, 0.0, 0.0)), 0.0) == 0.0
    above = World(faces=(Face(0.5, -0.1, 0.5, 0.1, bottom=1.7, top=2.0),))      # over it
    assert body_clearance(above, body.placed((0.0, 0.0, 0.0)), 0.0) == math.inf
    edge = World(dropoffs=(Dropoff(1.0, 1.0, 1.0, -1.0),))                      # x > 1 lower
    assert body_clearance(edge, body.placed((0.0, 0.0, 0.0)), 0.0) == \
        pytest.approx(1.0 - 0.7925)
    assert body_clearance(edge, body.placed((0.3, 0.0, 0.0)), 0.0) == 0.0
