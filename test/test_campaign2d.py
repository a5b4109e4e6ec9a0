# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D campaign: its cases, its sound classifier on analytic paths, and its runner."""

import math

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.eval import campaign2d
from zcbf_assist.sim.closed_loop_2d import STEP_S, Loop2DConfig, Scenario2D
from zcbf_assist.sim.scenarios2d import parse_scenario_2d
from zcbf_assist.sim.world2d import Face, Mover, World


def test_cases_are_valid_scenarios_drawn_from_seed_and_id_only() -> None:
    kinds = {'doors': 0, 'people': 0, 'dropoffs': 0}
    for case_id in range(60):
        case = campaign2d.generate_case_2d(case_id, 3)
        assert case == campaign2d.generate_case_2d(case_id, 3)
        scenario = parse_scenario_2d(case)                 # the documented schema
        assert scenario.duration == campaign2d.DURATION_S
        for kind in kinds:
            kinds[kind] += bool(case['world'].get(kind))
    assert campaign2d.generate_case_2d(0, 3) != campaign2d.generate_case_2d(0, 4)
    assert all(count > 0 for count in kinds.values()), kinds
    # the YAML of a case is the same scenario
    import yaml
    assert yaml.safe_load(campaign2d.case_yaml_2d(5, 3)) == campaign2d.generate_case_2d(5, 3)


def test_cases_draw_their_source_sets_over_the_same_world_and_rider() -> None:
    # issue 25: each case's sources are drawn from their own stream: the world and the
    # rider are those the camera-only campaign draws, and every set is drawn
    drawn = set()
    for case_id in range(40):
        case = campaign2d.generate_case_2d(case_id, 3)
        alone = campaign2d.generate_case_2d(case_id, 3, ('camera',))
        assert 'sources' not in alone
        assert (case['world'], case['joystick']) == (alone['world'], alone['joystick'])
        drawn.add(campaign2d.source_set_of(case))
        parse_scenario_2d(case)                            # sources in the schema
    assert drawn == set(campaign2d.SOURCE_SETS)
    with pytest.raises(ParameterError, match='source_sets'):
        campaign2d.generate_case_2d(0, 3, ('camera+radar',))


def test_the_report_gives_each_class_per_source_set() -> None:
    rows = [campaign2d.run_case_2d(k, 3, ('scan',)) for k in range(6)]
    result = campaign2d.report_2d(rows, 6, 3)
    ran = [r for r in rows if 'skipped' not in r]
    per_set = result['by_source_set']
    assert set(per_set) == {r['source_set'] for r in ran}
    assert sum(per_set[name][cls]['scan']['cases'] for name in per_set
               for cls in ('feasible', 'infeasible')) == len(ran)
    if len(per_set) > 1:
        assert 'sources' in campaign2d.table_2d(result)
    # still worlds (no person) and moving ones (case 0 of seed 3 has a person walking)
    assert rows[0]['world'] == 'moving' and {r['world'] for r in rows[1:]} == {'still'}
    worlds = result['by_world']
    assert worlds['moving']['all']['scan']['cases'] == sum(r['world'] == 'moving' for r in ran)
    assert worlds['still']['all']['scan']['cases'] == sum(r['world'] == 'still' for r in ran)
    assert 'moving all' in campaign2d.table_2d(result)


def test_a_campaign_of_the_moving_worlds_runs_only_the_cases_with_a_person() -> None:
    still = campaign2d.run_case_2d(1, 3, ('scan',), worlds='moving')
    assert still['skipped'] == 'a still world (--worlds moving)' and 'scan' not in still
    assert campaign2d.run_case_2d(1, 3, ('scan',), worlds='still')['world'] == 'still'
    result = campaign2d.report_2d([still], 1, 3)
    assert result['skipped_reasons'] == {'another world': 1} and result['ran'] == 0
    with pytest.raises(ParameterError, match='worlds'):
        campaign2d.run_case_2d(1, 3, ('scan',), worlds='people')


def _record(poses: list[tuple[float, float, float]]) -> dict[str, np.ndarray]:
    t = np.arange(len(poses)) * STEP_S
    x, y, theta = (np.array(a, float) for a in zip(*poses))
    return {'t': t, 'x': x, 'y': y, 'theta': theta}


def _scenario(world: World, duration: float) -> Scenario2D:
    return Scenario2D(name='t', world=world, duration=duration, joystick=lambda t: (0.0, 0.0))


def test_a_wall_ahead_driven_at_is_feasible() -> None:
    # the look-ahead point (0.5 m ahead of the axle) drives from x = 0.5 to 1.8 m at a wall at
    # x = 2.5: 0.7 m away at the end, within margin + NEAR_M, and in view all along
    wall = World(faces=(Face(2.5, -2.0, 2.5, 2.0, 0.0, 1.8),))
    poses = [(1.3 * k / 200, 0.0, 0.0) for k in range(201)]
    result = campaign2d.classify_sound_2d(_scenario(wall, 2.0), _record(poses), Loop2DConfig())
    assert result.feasible, result.reason


def test_turning_on_the_spot_into_a_box_never_seen_is_infeasible() -> None:
    # a box face right beside the chair (left, 0.8 m from the look-ahead point at the start); the
    # chair turns on the spot toward it at 0.8 rad/s: the nearest point is 60-90 deg off the
    # camera axis when it matters (theta > 0.52 rad), beyond the 87 deg field of view
    box = World(faces=(Face(0.0, 0.8, 1.0, 0.8, 0.0, 1.0),))
    poses = [(0.0, 0.0, 0.8 * k * STEP_S) for k in range(120)]
    result = campaign2d.classify_sound_2d(_scenario(box, 1.2), _record(poses), Loop2DConfig())
    assert not result.feasible and 'never in view' in result.reason
    assert result.unseen_steps > 0


def test_a_face_behind_another_is_hidden_from_the_camera() -> None:
    # a 0.6 m box face at x = 1.9 across the sight lines from the camera at the origin to a
    # wall at x = 2.5: the wall behind it is hidden, the box face itself and the wall beside
    # the box are not (heights are ignored: a low box hides a tall wall, the stricter way)
    faces = World(faces=(Face(2.5, -2.0, 2.5, 2.0, 0.0, 1.8),
                         Face(1.9, -0.3, 1.9, 0.3, 0.0, 0.5))).segments_at(0.0)
    assert campaign2d._occluded(faces, (0.0, 0.0), (2.5, 0.0))
    assert campaign2d._occluded(faces, (0.0, 0.0), (2.5, 0.3))
    assert not campaign2d._occluded(faces, (0.0, 0.0), (1.9, 0.1))
    assert not campaign2d._occluded(faces, (0.0, 0.0), (2.5, 1.0))
    assert not campaign2d._occluded(faces[:0], (0.0, 0.0), (2.5, 0.0))


def test_the_campaigns_one_violating_feasible_case_was_a_face_never_seen() -> None:
    # seed 0 case 5857 (n = 10,000): the scan mode came 0.015 m inside the margin beside a box
    # whose nearest face no scan point ever came within 5 cm of; the occlusion-aware
    # classifier takes it out of the feasible class (the per-hazard range bound, added
    # since, keeps this case out of the margin too, by 0.006 m)
    row = campaign2d.run_case_2d(5857, 0, ('scan',), source_sets=('camera',))
    assert not row['feasible'] and 'never in view' in row['reason'], row['reason']


def test_a_moving_hazard_is_outside_the_scan_modes_sound_class() -> None:
    person = World(movers=(Mover(3.0, -2.0, vy=0.5),))
    result = campaign2d.classify_sound_2d(_scenario(person, 1.0), _record([(0.0, 0.0, 0.0)]),
                                          Loop2DConfig())
    assert not result.feasible and 'moves' in result.reason


def test_a_drop_off_edge_is_seen_only_where_the_floor_is_visible() -> None:
    # level camera 0.6 m up, vertical fov 58 deg: the floor is seen from ~1.08 m on. An edge
    # 1.5 m ahead is seen; the chair rolls up to 0.4 m from it, where it is below the view:
    # it was in view from 1.5 m while farther than 1.08 m, an earlier frame: feasible
    from zcbf_assist.sim.world2d import Dropoff

    edge = World(dropoffs=(Dropoff(2.0, 3.0, 2.0, -3.0),))
    config = Loop2DConfig()
    camera = campaign2d.SimCameraParams(width=config.width, height=config.height)
    assert campaign2d._visible(camera, config.depth, (0.0, 0.0, 0.0), 0.5, (2.0, 0.0), 0.0,
                               0.0)                       # 1.5 m ahead of the camera
    assert not campaign2d._visible(camera, config.depth, (0.9, 0.0, 0.0), 0.5, (2.0, 0.0),
                                   0.0, 0.0)              # 0.6 m: below the view
    poses = [(1.1 * k / 100, 0.0, 0.0) for k in range(101)]
    assert campaign2d.classify_sound_2d(_scenario(edge, 1.0), _record(poses), config).feasible


def test_a_case_runs_every_mode_and_the_runner_gives_the_same_rows_on_a_cluster() -> None:
    rows = campaign2d.run_campaign_2d(3, 11, workers=1)
    ran = [r for r in rows if 'skipped' not in r]
    assert ran and all('error' not in r for r in rows)
    for row in ran:
        assert {'scan', 'corridor', 'zone-stop', 'feasible', 'reason'} <= set(row)
        assert math.isfinite(row['scan']['min_clearance_m'])
    assert campaign2d.run_campaign_2d(3, 11, workers=2) == rows
    result = campaign2d.report_2d(rows, 3, 11)
    assert result['ran'] == len(ran)
    assert sum(result[c]['scan']['cases'] for c in ('feasible', 'infeasible')) == len(ran)
    assert 'scan' in campaign2d.table_2d(result)


def test_the_campaign_command_writes_its_figures_and_rows(tmp_path, capsys, monkeypatch) -> None:
    import json

    from zcbf_assist.cli import main

    assert main(['campaign2d', '--n', '2', '--seed', '11', '--workers', '1',
                 '--out', str(tmp_path)]) == 0
    result = json.loads((tmp_path / 'campaign2d.json').read_text())
    assert result['n'] == 2 and result['failed'] == []
    assert len(json.loads((tmp_path / 'cases2d.json').read_text())['cases']) == 2
    assert (tmp_path / 'campaign2d.png').stat().st_size > 10_000
    assert 'feasible' in capsys.readouterr().out
    # its journal holds both cases: resumed, nothing is run again and the rows are the same
    rows = json.loads((tmp_path / 'cases2d.json').read_text())
    journal = (tmp_path / 'journal.jsonl').read_text()
    from zcbf_assist.eval import campaign2d as module
    ran = []
    original = module.run_case_2d
    monkeypatch.setattr(module, 'run_case_2d',
                        lambda *args, **kw: ran.append(args) or original(*args, **kw))
    assert main(['campaign2d', '--n', '2', '--seed', '11', '--workers', '1', '--resume',
                 '--out', str(tmp_path)]) == 0
    assert ran == [] and json.loads((tmp_path / 'cases2d.json').read_text()) == rows
    assert (tmp_path / 'journal.jsonl').read_text() == journal
    # another world selection is another campaign: refused on the same journal
    assert main(['campaign2d', '--n', '2', '--seed', '11', '--workers', '1', '--resume',
                 '--worlds', 'still', '--out', str(tmp_path)]) == 2
    assert 'worlds' in capsys.readouterr().err
    assert main(['campaign2d', '--replay-case', '1', '--seed', '11', '--out',
                 str(tmp_path)]) == 0
    scenario = parse_scenario_2d(__import__('yaml').safe_load(
        (tmp_path / 'case2d-11-1.yaml').read_text()))
    assert scenario.name == 'campaign2d-11-1'


def test_the_campaign_runs_every_case_with_a_params_file_and_reports_the_body(tmp_path,
                                                                          capsys) -> None:
    # issue 23 item 2: `campaign2d --params FILE` runs each case with FILE (config/point.yaml:
    # the point barrier, not the defaults' footprint); every mode's row has the body's least
    # clearance and its contact
    from pathlib import Path

    from zcbf_assist.cli import main

    point = Path(__file__).resolve().parents[1] / 'config' / 'point.yaml'
    row = campaign2d.run_case_2d(1, 11, ('scan',), str(point))
    plain = campaign2d.run_case_2d(1, 11, ('scan',))
    assert {'min_body_clearance_m', 'body_contact'} <= set(row['scan'])
    assert row['scan'] != plain['scan']                  # the point ran, not the footprint
    assert main(['campaign2d', '--n', '1', '--seed', '11', '--workers', '1', '--modes',
                 'scan', '--params', str(point), '--out', str(tmp_path)]) == 0
    assert 'contact' in capsys.readouterr().out
    bad = tmp_path / 'bad.yaml'
    bad.write_text('assist_node:\n  ros__parameters:\n    footprint_clearance: 0.001\n')
    assert main(['campaign2d', '--n', '1', '--params', str(bad), '--out',
                 str(tmp_path / 'x')]) == 2
    assert 'footprint_clearance' in capsys.readouterr().err


@pytest.mark.parametrize('name', ['doorway', 'corridor-turn', 'turn-toward-wall',
                                  'person-crossing'])
def test_sim_runs_a_2d_scenario_in_the_three_modes(name, tmp_path, capsys) -> None:
    from zcbf_assist.cli import main

    assert main(['sim', '--scenario', name, '--out', str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert 'ok: no violation' in out
    assert (tmp_path / 'summary.json').is_file() and (tmp_path / 'world.png').is_file()
