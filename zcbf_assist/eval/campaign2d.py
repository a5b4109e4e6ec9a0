# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D campaign (issue 14 item 5): random worlds, the scan assist beside its baselines.

Each case is a 2-D scenario in the schema of sim/scenarios2d.py, drawn from (seed, id) only:
one to three boxes, a door in a wall (35 %), a person walking across or toward the chair
(30 %), a drop-off (15 %), and a rider who drives and turns in two to four pieces over
DURATION_S. Every case runs in the three modes of sim/closed_loop_2d.py (scan, corridor,
zone-stop) on the same simulated camera, and is classified by classify_sound_2d from the
ground truth and the run's path. Cases run on dask.distributed as the 1-D campaign's do.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
import yaml

from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.eval.jobs import Journal, file_text, run_jobs
from zcbf_assist.output import write_json
from zcbf_assist.sim.camera import SimCameraParams
from zcbf_assist.sim.closed_loop_2d import MODES, STEP_S, Loop2DConfig, Scenario2D, run_2d
from zcbf_assist.sim.scenarios2d import parse_scenario_2d
from zcbf_assist.sim.world2d import nearest_hazard

#: Length of a case [s].
DURATION_S = 8.0
#: Camera rates drawn [Hz].
CAMERA_RATES_HZ = (15.0, 30.0)
#: How close the look-ahead point may start to a hazard: the margin plus this [m].
START_ROOM_M = 0.5
#: The classifier checks visibility wherever the true clearance is within the margin plus
#: this [m]: the look-ahead point's fastest speed (1.25 m/s ahead, 0.4 m/s sideways turning)
#: over a 15 Hz frame period and a step, rounded up.
NEAR_M = 0.25
#: A face crossing the sight line this near the point is the point's own face [m].
OCCLUSION_SLACK_M = 0.01
#: Cases per dask task.
BATCH_SIZE = 10
#: The worlds a campaign runs (--worlds): every case, those without a person (still) or those
#: with one walking (moving).
WORLDS = ('all', 'still', 'moving')
#: A 2-D lidar 0.2 m up at the front of the body, 270 deg (sim/sensors2d.py).
_LIDAR = {'name': 'lidar', 'type': 'scan', 'x': 0.5, 'z': 0.2, 'fov_deg': 270, 'rate_hz': 15,
          'bins': 541, 'noise': 0.01, 'latency': 0.02}
#: Eight ultrasonic cones (30 deg, 3 m) round the WHILL Model CR's outline, 0.3 m up.
_ULTRASONICS = [{'name': f'sonar{k}', 'type': 'range', 'x': x, 'y': y, 'z': 0.3,
                 'yaw_deg': yaw, 'fov_deg': 30, 'rate_hz': 15, 'range_max': 3.0,
                 'noise': 0.01, 'latency': 0.02}
                for k, (x, y, yaw) in enumerate((
                    (0.79, 0.0, 0), (0.79, 0.2, 30), (0.79, -0.2, -30), (0.3, 0.277, 90),
                    (0.3, -0.277, -90), (-0.19, 0.2, 150), (-0.19, -0.2, -150),
                    (-0.19, 0.0, 180)))]
#: A second D435i at the back of the body looking back (its own depth_node).
_REAR = {'name': 'rear_camera', 'type': 'depth_image', 'x': -0.2, 'yaw_deg': 180,
         'fov_deg': 87, 'rate_hz': 15, 'latency': 0.03}
#: The source sets a case is drawn with (issue 25): the front camera and what is added to it.
SOURCE_SETS: dict[str, list[dict[str, Any]]] = {
    'camera': [], 'camera+lidar': [_LIDAR], 'camera+ultrasonics': _ULTRASONICS,
    'camera+lidar+rear': [_LIDAR, _REAR]}


def _box(rng: np.random.Generator) -> dict[str, Any]:
    return {'centre': [round(float(rng.uniform(1.3, 5.0)), 3),
                       round(float(rng.uniform(-2.5, 2.5)), 3)],
            'length': round(float(rng.uniform(0.3, 1.2)), 3),
            'width': round(float(rng.uniform(0.3, 1.2)), 3),
            'yaw_deg': round(float(rng.uniform(-90.0, 90.0)), 1),
            'height': round(float(rng.choice([0.5, 0.8, 1.0, 1.8])), 2)}


def generate_case_2d(case_id: int, seed: int,
                     source_sets: tuple[str, ...] = tuple(SOURCE_SETS)) -> dict[str, Any]:
    """Return case case_id of the campaign of seed as a 2-D scenario mapping (YAML schema).

    The chair's sources are one of source_sets (SOURCE_SETS), drawn from a stream of its
    own: the world and the rider are the same whichever sets are drawn from, and with the
    camera alone the case is the one campaigns before issue 25 drew.
    """
    unknown = [name for name in source_sets if name not in SOURCE_SETS]
    if unknown or not source_sets:
        raise ParameterError('source_sets', f'must be among {", ".join(SOURCE_SETS)}, got '
                             f'{list(source_sets)!r}')
    chosen = source_sets[0] if len(source_sets) == 1 else \
        str(np.random.default_rng([seed, case_id, 3]).choice(list(source_sets)))
    rng = np.random.default_rng([seed, case_id, 2])
    world: dict[str, Any] = {'room': 6.0,
                             'boxes': [_box(rng) for _ in range(int(rng.integers(1, 4)))]}
    if rng.random() < 0.35:
        world['doors'] = [{'centre': [round(float(rng.uniform(1.8, 4.0)), 3),
                                      round(float(rng.uniform(-0.6, 0.6)), 3)],
                           'width': round(float(rng.uniform(0.8, 1.2)), 3),
                           'yaw_deg': round(float(rng.uniform(-30.0, 30.0)), 1),
                           'reach': 4.0}]
    if rng.random() < 0.30:
        speed = float(rng.uniform(0.2, 1.2))
        start = float(rng.uniform(0.0, 3.0))
        person: dict[str, Any]
        if rng.random() < 0.6:                           # across, from either side
            side = float(rng.choice([-1.0, 1.0]))
            person = {'start': [round(float(rng.uniform(1.8, 4.5)), 3), 2.5 * side],
                      'velocity': [0.0, round(-side * speed, 3)]}
        else:                                            # toward the chair
            person = {'start': [round(float(rng.uniform(3.5, 5.0)), 3),
                                round(float(rng.uniform(-0.8, 0.8)), 3)],
                      'velocity': [round(-speed, 3), 0.0]}
        person['from'] = round(start, 2)
        person['until'] = round(start + 5.0, 2)
        world['people'] = [person]
    if rng.random() < 0.15:                              # lower ground beyond a line ahead
        x = float(rng.uniform(2.0, 5.0))
        tilt = math.tan(math.radians(float(rng.uniform(-30.0, 30.0))))
        world['dropoffs'] = [{'from': [round(x + 3.0 * tilt, 3), 3.0],
                              'to': [round(x - 3.0 * tilt, 3), -3.0],
                              'depth': round(float(rng.uniform(0.1, 0.5)), 3)}]
    pieces = int(rng.integers(2, 5))
    starts = np.unique(np.round(rng.uniform(0.5, DURATION_S - 0.5, pieces - 1), 2))
    joystick = []
    for k, begin in enumerate([0.0, *starts.tolist()]):
        v = float(rng.choice([rng.uniform(0.2, 1.0), 1.25, 0.0], p=[0.8, 0.1, 0.1]))
        omega = float(rng.choice([0.0, rng.uniform(-0.6, 0.6)], p=[0.4, 0.6]))
        joystick.append({'from': round(begin, 2) if k else 0.0, 'v': f'{v:.3f}',
                         'omega': f'{omega:.3f}'})
    case: dict[str, Any] = {'name': f'campaign2d-{seed}-{case_id}',
                            'description': f'2-D campaign seed {seed} case {case_id}',
                            'duration': DURATION_S, 'joystick': joystick,
                            'camera': {'rate_hz': float(rng.choice(CAMERA_RATES_HZ))},
                            'world': world}
    if SOURCE_SETS[chosen]:
        case['description'] += f', sources {chosen}'
        case['sources'] = [dict(source) for source in SOURCE_SETS[chosen]]
    return case


def source_set_of(case: dict[str, Any]) -> str:
    """Return the name of a case's source set (SOURCE_SETS)."""
    names = [source['name'] for source in case.get('sources', [])]
    for name, sources in SOURCE_SETS.items():
        if names == [source['name'] for source in sources]:
            return name
    return 'other'



def start_is_clear(scenario: Scenario2D, config: Loop2DConfig) -> bool:
    """Return whether the look-ahead point starts beyond the margin plus START_ROOM_M."""
    x, y, theta = scenario.start
    eye = (x + config.lookahead * math.cos(theta), y + config.lookahead * math.sin(theta))
    distance, _ = nearest_hazard(scenario.world, eye, 0.0, _band(config.depth))
    return distance > scenario.margin + START_ROOM_M


def _band(depth: DepthParams) -> tuple[float, float]:
    return depth.corridor_min_height, depth.corridor_max_height


@dataclass(frozen=True)
class SoundClassification2D:
    """Feasibility of a case for the scan mode, from the ground truth and the run's path.

    Feasible when (1) no hazard moves (a walking person can close in faster than the chair
    reverses, and the per-track observer (4.69) needs time to settle: the moving cases are
    reported, not guaranteed), and (2) wherever the look-ahead point comes within margin +
    NEAR_M of the nearest true hazard point, that point was inside the camera's view
    (horizontal and vertical field of view, depth range, the face's height band or the
    visible floor for a drop-off edge) in an earlier frame: in a still world what was seen
    once is known, so forgetting it is the assist's failure (HazardMemory keeps points out of
    view for memory_s and below the view for memory_near_s, 10 s each), and no face crossed
    the sight line from the camera to it (in the floor plane: a face hidden behind a box, or
    a box's own far side, was never seen, whatever the field of view says).
    """

    feasible: bool
    reason: str
    unseen_steps: int


def _visible(camera: SimCameraParams, depth: DepthParams, pose: tuple[float, float, float],
             lookahead: float, point: tuple[float, float], low: float, high: float) -> bool:
    """Return whether the floor point (a face from low to high [m]) is in the camera's view."""
    x, y, theta = pose
    cx, cy = x + lookahead * math.cos(theta), y + lookahead * math.sin(theta)
    dx, dy = point[0] - cx, point[1] - cy
    forward = dx * math.cos(theta) + dy * math.sin(theta)
    left = -dx * math.sin(theta) + dy * math.cos(theta)
    if forward <= 0.0 or abs(math.atan2(left, forward)) > math.radians(camera.hfov_deg) / 2:
        return False
    if forward > depth.max_range:
        return False
    # vertical field of view at that depth, from the camera's height (pitch 0)
    half = forward * (camera.height / 2.0) / camera.intrinsics[1]
    return max(low, depth.corridor_min_height) <= camera.camera_height + half and \
        min(high, depth.corridor_max_height) >= camera.camera_height - half


def classify_sound_2d(scenario: Scenario2D, record: dict[str, Any], config: Loop2DConfig
                      ) -> SoundClassification2D:
    """Classify a scan-mode run (SoundClassification2D)."""
    if any(m.vx or m.vy for m in scenario.world.movers):
        return SoundClassification2D(
            False, 'a hazard moves (the sound class holds still worlds only)', 0)
    camera = SimCameraParams(width=config.width, height=config.height,
                             camera_height=config.depth.camera_height)
    depth = config.depth
    band = _band(depth)
    heights = {}
    for face in scenario.world.faces:
        heights[(face.x0, face.y0, face.x1, face.y1)] = (face.bottom, face.top)
    segments = scenario.world.segments_at(0.0)
    occluders = segments[(segments[:, 5] >= band[0]) & (segments[:, 4] <= band[1])]
    t, x, y, theta = (np.asarray(record[k]) for k in ('t', 'x', 'y', 'theta'))
    period = 1.0 / scenario.camera_rate_hz
    frame_steps = [k for k in range(len(t)) if k == 0 or
                   math.floor(t[k] / period + 1e-9) > math.floor(t[k - 1] / period + 1e-9)]
    frames = np.array(frame_steps)
    unseen, first = 0, math.nan
    for k in range(len(t)):
        eye = (x[k] + config.lookahead * math.cos(theta[k]),
               y[k] + config.lookahead * math.sin(theta[k]))
        distance, point = nearest_hazard(scenario.world, eye, float(t[k]), band)
        if distance - scenario.margin > NEAR_M or not math.isfinite(distance):
            continue
        low, high = _face_band(scenario, point, heights)
        recent = frames[frames <= k]
        if not any(_visible(camera, depth, (x[j], y[j], theta[j]), config.lookahead, point,
                            low, high) and
                   not _occluded(occluders, (x[j] + config.lookahead * math.cos(theta[j]),
                                             y[j] + config.lookahead * math.sin(theta[j])),
                                 point) for j in recent[::-1]):
            unseen += 1
            if math.isnan(first):
                first = float(t[k])
    if unseen:
        return SoundClassification2D(False, f'a hazard point within margin + {NEAR_M} m was '
                                     f'never in view before (first at {first:.2f} s)', unseen)
    return SoundClassification2D(True, 'still hazards, each in view before it mattered', 0)


def _occluded(occluders: NDArray[np.float64], camera: tuple[float, float],
              point: tuple[float, float]) -> bool:
    """Return whether a face (rows x0, y0, x1, y1, ...) crosses the sight line to point.

    In the floor plane, whatever the faces' heights (a low box counts as hiding a taller face
    behind it: stricter, so the sound class stays sound); the face the point lies on (a
    crossing within OCCLUSION_SLACK_M of it) does not hide it.
    """
    if not len(occluders):
        return False
    cx, cy = camera
    dx, dy = point[0] - cx, point[1] - cy
    length = math.hypot(dx, dy)
    if length < 1e-9:
        return False
    ex = occluders[:, 2] - occluders[:, 0]
    ey = occluders[:, 3] - occluders[:, 1]
    ax, ay = occluders[:, 0] - cx, occluders[:, 1] - cy
    denom = dx * ey - dy * ex
    ok = np.abs(denom) > 1e-12
    safe = np.where(ok, denom, 1.0)
    along = (ax * ey - ay * ex) / safe                  # on the sight line, 0..1
    where = (ax * dy - ay * dx) / safe                  # on the face, 0..1
    return bool(np.any(ok & (along > 0.0) & (along < 1.0 - OCCLUSION_SLACK_M / length)
                       & (where >= 0.0) & (where <= 1.0)))


def _face_band(scenario: Scenario2D, point: tuple[float, float],
               heights: dict[tuple[float, float, float, float], tuple[float, float]]
               ) -> tuple[float, float]:
    """Return the height band [m] of the face through point; a drop-off edge: (0, 0)."""
    best, band = math.inf, (0.0, 0.0)
    for (x0, y0, x1, y1), (bottom, top) in heights.items():
        ex, ey = x1 - x0, y1 - y0
        length2 = ex * ex + ey * ey
        w = min(max(((point[0] - x0) * ex + (point[1] - y0) * ey) / length2, 0.0), 1.0) \
            if length2 > 0 else 0.0
        d = math.hypot(x0 + w * ex - point[0], y0 + w * ey - point[1])
        if d < best:
            best, band = d, (bottom, top)
    return band if best < 1e-6 else (0.0, 0.0)


def _checked(modes: tuple[str, ...], worlds: str) -> None:
    if 'scan' not in modes or not set(modes) <= set(MODES):
        raise ParameterError('modes', f'must be among {MODES} and include scan (the '
                             f'classifier reads its path), got {modes!r}')
    if worlds not in WORLDS:
        raise ParameterError('worlds', f'must be one of {", ".join(WORLDS)}, got {worlds!r}')


def run_case_2d(case_id: int, seed: int, modes: tuple[str, ...] = MODES,
                params: str | None = None,
                source_sets: tuple[str, ...] = tuple(SOURCE_SETS),
                worlds: str = 'all') -> dict[str, Any]:
    """Run one case in modes (scan among them); return its row (per mode: its figures).

    params: a ROS 2 params file whose depth_node and assist_node sections every case runs
    with (Loop2DConfig.from_params_file; e.g. config/point.yaml); source_sets: what the
    chair's sources are drawn from (generate_case_2d). The sound class is judged on the front
    camera's view alone: a case feasible for it is feasible with more sources. worlds
    (WORLDS): a case of the other kind of world is not run (its row says skipped). The row's
    world is 'moving' where a person walks, else 'still'.
    """
    _checked(modes, worlds)
    case = generate_case_2d(case_id, seed, source_sets)
    scenario = parse_scenario_2d(case)
    config = Loop2DConfig.from_params_file(params, seed=case_id)
    world = 'moving' if scenario.world.movers else 'still'
    row: dict[str, Any] = {'id': case_id, 'source_set': source_set_of(case),
                           'camera_rate_hz': scenario.camera_rate_hz,
                           'people': len(scenario.world.movers), 'world': world,
                           'dropoffs': len(scenario.world.dropoffs),
                           'doors': len(case['world'].get('doors', []))}
    if worlds not in ('all', world):
        row.update({'skipped': f'a {world} world (--worlds {worlds})'})
        return row
    if not start_is_clear(scenario, config):
        row.update({'skipped': 'starts within the margin + 0.5 m'})
        return row
    asked = sum(abs(float(scenario.joystick(k * STEP_S)[0])) * STEP_S
                for k in range(int(round(scenario.duration / STEP_S))))
    for mode in modes:
        run = run_2d(scenario, mode, config)
        summary, record = run['summary'], run['record']
        travelled = float(np.sum(np.abs(record['v'][:-1])) * STEP_S)
        row[mode] = {'min_clearance_m': round(summary['min_clearance_m'], 5),
                     'violation': summary['violations'] > 0,
                     'min_body_clearance_m': round(summary['min_body_clearance_m'], 5),
                     'body_contact': summary['body_contact_steps'] > 0,
                     'full_stops': summary['full_stops'],
                     'changed_fraction': round(summary['changed_fraction'], 4),
                     'progress': round(travelled / asked, 4) if asked > 0 else None}
        if mode == 'scan':
            sound = classify_sound_2d(scenario, record, config)
            row.update({'feasible': sound.feasible, 'reason': sound.reason})
    return row


def _run_batch(jobs: list[tuple[int, int, tuple[str, ...], str | None, tuple[str, ...], str]]
               ) -> list[dict[str, Any]]:
    rows = []
    for case_id, seed, modes, params, source_sets, worlds in jobs:
        try:
            rows.append(run_case_2d(case_id, seed, modes, params, source_sets, worlds))
        except Exception as error:  # noqa: BLE001 - one broken case must not end the campaign
            rows.append({'id': case_id, 'error': f'{type(error).__name__}: {error}'})
    return rows


def run_campaign_2d(n: int, seed: int, workers: int | None = None,
                    scheduler: str | None = None, modes: tuple[str, ...] = MODES,
                    params: str | None = None,
                    source_sets: tuple[str, ...] = tuple(SOURCE_SETS), worlds: str = 'all',
                    journal: Journal | None = None) -> list[dict[str, Any]]:
    """Run cases 0..n-1 (in process, on a LocalCluster or at scheduler); return rows by id.

    params, source_sets, worlds: as run_case_2d. journal: the finished batches, kept and
    skipped (eval/jobs.py; its key must be campaign_key_2d's for these arguments).
    """
    _checked(modes, worlds)
    generate_case_2d(0, seed, source_sets)               # the sets' names, checked once
    return run_jobs(_run_batch, [(k, seed, tuple(modes), params, tuple(source_sets), worlds)
                                 for k in range(n)], BATCH_SIZE, workers, scheduler, journal)


def campaign_key_2d(seed: int, modes: tuple[str, ...], params: str | None,
                    source_sets: tuple[str, ...], worlds: str) -> dict[str, Any]:
    """Return what a 2-D campaign's rows depend on besides the case id (a Journal's key)."""
    return {'campaign': '2d', 'seed': seed, 'modes': list(modes),
            'params_text': file_text(params), 'source_sets': list(source_sets),
            'worlds': worlds}


def _mode_figures(rows: list[dict[str, Any]], mode: str) -> dict[str, Any]:
    runs = [r[mode] for r in rows if mode in r]
    if not runs:
        return {'cases': 0}
    clearance = [r['min_clearance_m'] for r in runs]
    body = [r['min_body_clearance_m'] for r in runs if 'min_body_clearance_m' in r]
    progress = [r['progress'] for r in runs if r['progress'] is not None]
    return {'cases': len(runs), 'violating': sum(r['violation'] for r in runs),
            'min_clearance_m': float(min(clearance)),
            'body_contact_cases': sum(bool(r.get('body_contact')) for r in runs),
            'min_body_clearance_m': float(min(body)) if body else None,
            'median_min_clearance_m': float(np.median(clearance)),
            'cases_with_a_full_stop': sum(r['full_stops'] > 0 for r in runs),
            'full_stops': sum(r['full_stops'] for r in runs),
            'median_changed_fraction': float(np.median([r['changed_fraction'] for r in runs])),
            'median_progress': float(np.median(progress)) if progress else None}


def _world(row: dict[str, Any]) -> str:
    """Return a row's world (rows written before it was kept: from its people)."""
    return str(row.get('world') or ('moving' if row['people'] else 'still'))


def report_2d(rows: list[dict[str, Any]], n: int, seed: int) -> dict[str, Any]:
    """Return the campaign's figures: per class (sound feasible / infeasible), per mode."""
    ran = [r for r in rows if 'error' not in r and 'skipped' not in r]
    skipped: dict[str, int] = {}
    for r in rows:
        if 'skipped' in r:
            why = 'another world' if r['skipped'].startswith('a ') else r['skipped']
            skipped[why] = skipped.get(why, 0) + 1
    out: dict[str, Any] = {'n': n, 'seed': seed, 'ran': len(ran),
                           'skipped': sum('skipped' in r for r in rows),
                           'skipped_reasons': skipped,
                           'failed': [r['id'] for r in rows if 'error' in r]}
    for name, group in (('feasible', [r for r in ran if r['feasible']]),
                        ('infeasible', [r for r in ran if not r['feasible']]),
                        ('all', ran)):
        out[name] = {mode: _mode_figures(group, mode) for mode in MODES}
    reasons: dict[str, int] = {}
    for r in ran:
        if not r['feasible']:
            key = r['reason'].split(' (first')[0]
            reasons[key] = reasons.get(key, 0) + 1
    out['infeasible_reasons'] = reasons
    # issue 25: each class per source set (the scan mode's figures, and the others')
    out['by_source_set'] = {
        name: {cls: {mode: _mode_figures(group, mode) for mode in MODES}
               for cls, group in (('feasible', [r for r in members if r['feasible']]),
                                  ('infeasible', [r for r in members if not r['feasible']]))}
        for name in sorted({r.get('source_set', 'camera') for r in ran})
        for members in [[r for r in ran if r.get('source_set', 'camera') == name]]}
    # still worlds (no person) against those where a person walks: each class per mode
    out['by_world'] = {
        world: {cls: {mode: _mode_figures(group, mode) for mode in MODES}
                for cls, group in (('feasible', [r for r in members if r['feasible']]),
                                   ('infeasible', [r for r in members if not r['feasible']]),
                                   ('all', members))}
        for world in ('still', 'moving')
        for members in [[r for r in ran if _world(r) == world]]}
    out['feasible_violating_ids'] = [r['id'] for r in ran if r['feasible'] and
                                     r['scan']['violation']][:20]
    return out


def table_2d(result: dict[str, Any]) -> str:
    """Return the printed table: each class and mode side by side."""
    skipped = ', '.join(f'{count} {why}' for why, count in
                        result.get('skipped_reasons', {}).items()) or 'none'
    lines = [f'2-D campaign n={result["n"]} seed={result["seed"]}: {result["ran"]} ran, '
             f'{result["skipped"]} skipped ({skipped}), {len(result["failed"])} failed',
             f'{"class":<18}{"mode":<11}{"cases":>7}{"violating":>10}{"min gap m":>10}'
             f'{"contact":>8}{"body m":>8}{"stops":>7}{"changed":>9}{"progress":>9}']
    groups = [(name, result[name]) for name in ('feasible', 'infeasible', 'all')]
    groups += [(f'{world} {name}', classes[name])
               for world, classes in result.get('by_world', {}).items()
               for name in ('feasible', 'infeasible', 'all')]
    for name, figures in groups:
        for mode in MODES:
            f = figures[mode]
            if not f.get('cases'):
                continue
            progress = f['median_progress']
            body = f['min_body_clearance_m']
            lines.append(f'{name:<18}{mode:<11}{f["cases"]:>7}{f["violating"]:>10}'
                         f'{f["min_clearance_m"]:>10.3f}{f["body_contact_cases"]:>8}'
                         f'{body if body is not None else float("nan"):>8.3f}'
                         f'{f["cases_with_a_full_stop"]:>7}'
                         f'{f["median_changed_fraction"]:>9.3f}'
                         f'{progress if progress is not None else float("nan"):>9.3f}')
    sets = result.get('by_source_set', {})
    if len(sets) > 1:
        lines.append(f'{"sources":<20}{"class":<11}{"cases":>7}{"violating":>10}'
                     f'{"contact":>8}{"body m":>8}{"stops":>7}{"progress":>9}  (scan mode)')
        for name, classes in sets.items():
            for cls, figures in classes.items():
                f = figures['scan']
                if not f.get('cases'):
                    continue
                body, progress = f['min_body_clearance_m'], f['median_progress']
                lines.append(f'{name:<20}{cls:<11}{f["cases"]:>7}{f["violating"]:>10}'
                             f'{f["body_contact_cases"]:>8}'
                             f'{body if body is not None else float("nan"):>8.3f}'
                             f'{f["cases_with_a_full_stop"]:>7}'
                             f'{progress if progress is not None else float("nan"):>9.3f}')
    for reason, count in result['infeasible_reasons'].items():
        lines.append(f'infeasible: {count} {reason}')
    return '\n'.join(lines)


def write_campaign_2d(out: Path, rows: list[dict[str, Any]], result: dict[str, Any]) -> None:
    """Write out/campaign2d.json (figures), out/cases2d.json (rows), out/campaign2d.png.

    The figure: per class and mode, each case's min clearance beyond the margin against its
    progress (path driven over the rider's path, |v| integrated: the assist's backing off
    adds path, so it can exceed 1).
    """
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / 'campaign2d.json', result)
    write_json(out / 'cases2d.json', {'cases': rows})
    ran = [r for r in rows if 'error' not in r and 'skipped' not in r]
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    colours = {'scan': 'tab:blue', 'corridor': 'tab:orange', 'zone-stop': 'tab:green'}
    for ax, name, member in ((axes[0], 'feasible', True), (axes[1], 'infeasible', False)):
        group = [r for r in ran if r['feasible'] is member]
        for mode in MODES:
            runs = [r[mode] for r in group if mode in r]
            if not runs:
                continue
            gaps = [run['min_clearance_m'] for run in runs]
            progress = [run['progress'] if run['progress'] is not None else math.nan
                        for run in runs]
            ax.scatter(progress, gaps, s=5, alpha=0.5, c=colours[mode],
                       label=f'{mode}: {sum(g <= 0.0 for g in gaps)} of {len(gaps)} violating')
        ax.axhline(0.0, color='k', lw=1)
        ax.set_xlabel("progress: path driven / the rider's path [-]")
        ax.set_title(f'{name} ({len(group)} cases)', fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel('min clearance - margin [m] (look-ahead point, true geometry)')
    fig.suptitle(f'2-D campaign n={result["n"]} seed={result["seed"]}', fontsize=10)
    fig.tight_layout()
    fig.savefig(out / 'campaign2d.png', dpi=110)
    plt.close(fig)


def case_yaml_2d(case_id: int, seed: int,
                 source_sets: tuple[str, ...] = tuple(SOURCE_SETS)) -> str:
    """Return case case_id as a scenario file for `zcbf-assist sim2d --scenario FILE`."""
    return str(yaml.safe_dump(generate_case_2d(case_id, seed, source_sets), sort_keys=False))


__all__ = ['MODES', 'NEAR_M', 'SOURCE_SETS', 'SoundClassification2D', 'WORLDS',
           'campaign_key_2d', 'case_yaml_2d',
           'classify_sound_2d', 'generate_case_2d', 'report_2d', 'run_campaign_2d',
           'run_case_2d', 'source_set_of', 'table_2d', 'write_campaign_2d']
