# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""2-D scenario files (config/scenarios2d/*.yaml) for sim/closed_loop_2d.py (issue 14).

Schema (every key checked; an error names the key and the problem):

    name: doorway
    description: one line
    duration: 12.0                      # s
    start: {x: 0.0, y: 0.0, theta_deg: 0.0}
    joystick:                           # the rider's (v [m/s], omega [rad/s]), piecewise in t
      - {from: 0.0, v: "0.6", omega: "0"}
    pass: {x: 3.6}                      # or {y: ...}: the look-ahead point's pass line [m]
    camera: {rate_hz: 30, enabled: true, dies_at: 4.0}   # enabled false: no front camera;
                                        # dies_at [s]: it publishes nothing from then on
    sources:                            # other observation sources (sim/sensors2d.py)
      - {name: lidar, type: scan, x: 0.4, y: 0.0, z: 0.2, yaw_deg: 0, fov_deg: 360,
         rate_hz: 15, bins: 360, noise: 0.01, latency: 0.0, dies_at: 6.0, range_max: 10,
         source_timeout: 0.2, min_height: 0.05, max_height: 2.0}
                                        # type scan (a 2-D lidar), range (an ultrasonic
                                        # cone) or depth_image (a second camera, e.g. rear)
    world:
      room: 6.0                         # a 4 m high room of half size 6 m around the origin
      walls: [{from: [x, y], to: [x, y], bottom: 0.0, top: 1.8}]
      doors: [{centre: [x, y], width: 0.9, yaw_deg: 20, reach: 3.0}]   # a wall with a door
      boxes: [{centre: [x, y], length: 1.0, width: 0.5, yaw_deg: 0, height: 0.8}]
      poles: [{centre: [x, y], radius: 0.05, height: 1.8}]           # round, POLE_SIDES faces
      tables: [{centre: [x, y], length: 1.2, width: 0.8, yaw_deg: 0, height: 0.72,
                top: 0.04, leg_radius: 0.0125}]           # the top's edges and 4 round legs
      people: [{start: [x, y], velocity: [vx, vy], from: 1.0, until: 6.0}]
      dropoffs: [{from: [x, y], to: [x, y], depth: 0.2, dark: false}]   # lower ground left
                                        # of from -> to; dark: it returns no depth

Expressions (v, omega) are those of the 1-D scenarios (sim/expression.py) in t [s].
"""

from __future__ import annotations

from collections.abc import Callable
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
import yaml

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.sources import SourceParams
from zcbf_assist.interfaces import config_dir
from zcbf_assist.sim.closed_loop_2d import Scenario2D
from zcbf_assist.sim.expression import ExpressionError, compile_expression
from zcbf_assist.sim.scenario import ScenarioError, _mapping, _number
from zcbf_assist.sim.sensors2d import SIM_SOURCE_TYPES, SimSource
from zcbf_assist.sim.world2d import Dropoff, Face, Mover, World, box_faces, pole_faces, table_faces

#: Height of the room's walls [m]: the camera sees no sky (a D435i reads a ceiling, not 'no
#: return'), and the depth node's corridor has its min_points of support at 212x120.
ROOM_HEIGHT_M = 4.0

FloatArray = NDArray[np.float64]


def _point(value: Any, key: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError(f'{key}: must be [x, y] in m, got {value!r}')
    return _number(value[0], f'{key}[0]'), _number(value[1], f'{key}[1]')


def _items(value: Any, key: str) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise ScenarioError(f'{key}: must be a list, got {type(value).__name__}')
    return value


def room(half: float) -> tuple[Face, ...]:
    """Return the four walls of a square room of half size `half` [m] about the origin."""
    corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
    return tuple(Face(*corners[k], *corners[(k + 1) % 4], 0.0, ROOM_HEIGHT_M)
                 for k in range(4))


def _door(item: dict[str, Any], key: str) -> tuple[Face, Face]:
    cx, cy = _point(item.get('centre'), f'{key}.centre')
    width = _number(item.get('width'), f'{key}.width', low=0.1, high=5.0)
    yaw = math.radians(_number(item.get('yaw_deg', 0.0), f'{key}.yaw_deg', low=-89.0,
                               high=89.0))
    reach = _number(item.get('reach', 3.0), f'{key}.reach', low=width / 2.0, high=50.0)
    ux, uy = -math.sin(yaw), math.cos(yaw)          # along the wall
    half = width / 2.0
    return (Face(cx + half * ux, cy + half * uy, cx + reach * ux, cy + reach * uy),
            Face(cx - half * ux, cy - half * uy, cx - reach * ux, cy - reach * uy))


def parse_world(value: Any, key: str = 'world') -> World:
    """Return the World of a scenario's world section."""
    data = _mapping(value, key, {'room', 'walls', 'doors', 'boxes', 'poles', 'tables', 'people',
                                 'dropoffs'})
    faces: list[Face] = []
    if data.get('room') is not None:
        faces += room(_number(data['room'], f'{key}.room', low=1.0, high=100.0))
    for k, item in enumerate(_items(data.get('walls'), f'{key}.walls')):
        at = f'{key}.walls[{k}]'
        item = _mapping(item, at, {'from', 'to', 'bottom', 'top'})
        (x0, y0), (x1, y1) = _point(item.get('from'), f'{at}.from'), _point(item.get('to'),
                                                                           f'{at}.to')
        bottom = _number(item.get('bottom', 0.0), f'{at}.bottom', low=0.0, high=10.0)
        top = _number(item.get('top', 1.8), f'{at}.top', low=bottom, high=10.0)
        faces.append(Face(x0, y0, x1, y1, bottom, top))
    for k, item in enumerate(_items(data.get('doors'), f'{key}.doors')):
        at = f'{key}.doors[{k}]'
        faces += _door(_mapping(item, at, {'centre', 'width', 'yaw_deg', 'reach'}), at)
    for k, item in enumerate(_items(data.get('boxes'), f'{key}.boxes')):
        at = f'{key}.boxes[{k}]'
        item = _mapping(item, at, {'centre', 'length', 'width', 'yaw_deg', 'height'})
        cx, cy = _point(item.get('centre'), f'{at}.centre')
        faces += box_faces(cx, cy, _number(item.get('length'), f'{at}.length', low=0.01),
                           _number(item.get('width'), f'{at}.width', low=0.01),
                           math.radians(_number(item.get('yaw_deg', 0.0), f'{at}.yaw_deg')),
                           _number(item.get('height', 1.0), f'{at}.height', low=0.01))
    for k, item in enumerate(_items(data.get('poles'), f'{key}.poles')):
        at = f'{key}.poles[{k}]'
        item = _mapping(item, at, {'centre', 'radius', 'height'})
        cx, cy = _point(item.get('centre'), f'{at}.centre')
        faces += pole_faces(cx, cy, _number(item.get('radius'), f'{at}.radius', low=0.005,
                                            high=2.0),
                            _number(item.get('height', 1.8), f'{at}.height', low=0.01))
    for k, item in enumerate(_items(data.get('tables'), f'{key}.tables')):
        at = f'{key}.tables[{k}]'
        item = _mapping(item, at, {'centre', 'length', 'width', 'yaw_deg', 'height', 'top',
                                   'leg_radius'})
        cx, cy = _point(item.get('centre'), f'{at}.centre')
        length = _number(item.get('length'), f'{at}.length', low=0.1)
        width = _number(item.get('width'), f'{at}.width', low=0.1)
        height = _number(item.get('height', 0.72), f'{at}.height', low=0.1, high=3.0)
        leg = _number(item.get('leg_radius', 0.0125), f'{at}.leg_radius', low=0.005,
                      high=min(length, width) / 4.0)
        faces += table_faces(cx, cy, length, width,
                             math.radians(_number(item.get('yaw_deg', 0.0), f'{at}.yaw_deg')),
                             height, _number(item.get('top', 0.04), f'{at}.top', low=0.005,
                                             high=height), leg)
    movers = []
    for k, item in enumerate(_items(data.get('people'), f'{key}.people')):
        at = f'{key}.people[{k}]'
        item = _mapping(item, at, {'start', 'velocity', 'from', 'until'})
        x0, y0 = _point(item.get('start'), f'{at}.start')
        vx, vy = _point(item.get('velocity', [0.0, 0.0]), f'{at}.velocity')
        t0 = _number(item.get('from', 0.0), f'{at}.from', low=0.0)
        t1 = _number(item.get('until', 1e9), f'{at}.until', low=t0)
        movers.append(Mover(x0, y0, vx, vy, t0, t1))
    dropoffs = []
    for k, item in enumerate(_items(data.get('dropoffs'), f'{key}.dropoffs')):
        at = f'{key}.dropoffs[{k}]'
        item = _mapping(item, at, {'from', 'to', 'depth', 'dark'})
        (x0, y0), (x1, y1) = _point(item.get('from'), f'{at}.from'), _point(item.get('to'),
                                                                           f'{at}.to')
        if (x0, y0) == (x1, y1):
            raise ScenarioError(f'{at}: from and to must differ')
        dark = item.get('dark', False)
        if not isinstance(dark, bool):
            raise ScenarioError(f'{at}.dark: must be true or false, got {dark!r}')
        dropoffs.append(Dropoff(x0, y0, x1, y1, _number(item.get('depth', 0.2), f'{at}.depth',
                                                        low=0.03, high=5.0), dark))
    return World(tuple(faces), tuple(movers), tuple(dropoffs))


def _joystick(value: Any, key: str = 'joystick') -> Any:
    if not isinstance(value, list) or not value:
        raise ScenarioError(f'{key}: must be a non-empty list of {{from, v, omega}}')
    starts: list[float] = []
    pieces: list[list[Callable[[ArrayLike], FloatArray]]] = []
    for k, item in enumerate(value):
        at = f'{key}[{k}]'
        item = _mapping(item, at, {'from', 'v', 'omega'})
        start = _number(item.get('from', 0.0), f'{at}.from', low=0.0)
        if starts and start <= starts[-1]:
            raise ScenarioError(f'{at}.from: must increase, got {start:g} after {starts[-1]:g}')
        compiled = []
        for name in ('v', 'omega'):
            try:
                compiled.append(compile_expression(item.get(name, 0.0)))
            except ExpressionError as error:
                raise ScenarioError(f'{at}.{name}: {error}') from None
        starts.append(start)
        pieces.append(compiled)

    def joystick(t: float) -> tuple[float, float]:
        index = max(int(np.searchsorted(starts, t, side='right')) - 1, 0)
        v, omega = pieces[index]
        return float(np.clip(v(t), -1.25, 1.25)), float(np.clip(omega(t), -0.8, 0.8))
    return joystick


SOURCE_KEYS = {'name', 'type', 'x', 'y', 'z', 'yaw_deg', 'pitch_deg', 'fov_deg', 'rate_hz',
               'bins', 'noise', 'latency', 'dies_at', 'range_max', 'source_timeout',
               'min_height', 'max_height'}


def _sources(value: Any, key: str = 'sources') -> tuple[SimSource, ...]:
    out: list[SimSource] = []
    for k, item in enumerate(_items(value, key)):
        at = f'{key}[{k}]'
        item = _mapping(item, at, SOURCE_KEYS)
        name = item.get('name')
        if not (isinstance(name, str) and name.isidentifier()) or name == 'camera' or \
                name in {s.name for s in out}:
            raise ScenarioError(f'{at}.name: must be a new name (not camera), got {name!r}')
        kind = item.get('type', 'scan')
        if kind not in SIM_SOURCE_TYPES:
            raise ScenarioError(f'{at}.type: must be one of {", ".join(SIM_SOURCE_TYPES)}, '
                                f'got {kind!r}')
        fields: dict[str, Any] = {axis: _number(item[axis], f'{at}.{axis}') for axis in
                  ('x', 'y', 'z', 'source_timeout', 'min_height', 'max_height') if axis in item}
        for angle in ('yaw', 'pitch'):
            if f'{angle}_deg' in item:
                fields[angle] = math.radians(_number(item[f'{angle}_deg'], f'{at}.{angle}_deg'))
        if 'fov_deg' in item:
            fields['fov'] = math.radians(_number(item['fov_deg'], f'{at}.fov_deg'))
        try:
            params = SourceParams(type=kind, topic=name, **fields)
        except ParameterError as error:
            raise ScenarioError(f'{at}.{error.name}: {error.problem}') from None
        bins = item.get('bins', 360)
        if isinstance(bins, bool) or not isinstance(bins, int) or not 2 <= bins <= 4096:
            raise ScenarioError(f'{at}.bins: must be an integer in [2, 4096], got {bins!r}')
        out.append(SimSource(
            name, params, _number(item.get('rate_hz', 15.0), f'{at}.rate_hz', low=1.0,
                                  high=100.0), bins,
            _number(item.get('noise', 0.01), f'{at}.noise', low=0.0, high=0.5),
            _number(item.get('latency', 0.0), f'{at}.latency', low=0.0, high=1.0),
            _number(item['dies_at'], f'{at}.dies_at', low=0.0) if 'dies_at' in item
            else math.inf,
            _number(item.get('range_max', 10.0), f'{at}.range_max', low=0.5, high=100.0)))
    return tuple(out)


def parse_scenario_2d(data: Any) -> Scenario2D:
    """Return the Scenario2D of a parsed YAML mapping."""
    data = _mapping(data, 'scenario', {'name', 'description', 'duration', 'start', 'joystick',
                                       'pass', 'camera', 'world', 'margin', 'sources'})
    name = data.get('name')
    if not isinstance(name, str) or not name:
        raise ScenarioError('name: must be a non-empty string')
    start = _mapping(data.get('start', {}), 'start', {'x', 'y', 'theta_deg'})
    crossing = _mapping(data.get('pass', {}), 'pass', {'x', 'y'})
    camera = _mapping(data.get('camera', {}), 'camera', {'rate_hz', 'enabled', 'dies_at'})
    enabled = camera.get('enabled', True)
    if not isinstance(enabled, bool):
        raise ScenarioError(f'camera.enabled: must be true or false, got {enabled!r}')
    return Scenario2D(
        name=name, world=parse_world(data.get('world')),
        duration=_number(data.get('duration'), 'duration', low=0.1, high=600.0),
        joystick=_joystick(data.get('joystick')),
        start=(_number(start.get('x', 0.0), 'start.x'), _number(start.get('y', 0.0), 'start.y'),
               math.radians(_number(start.get('theta_deg', 0.0), 'start.theta_deg'))),
        pass_x=_number(crossing['x'], 'pass.x') if 'x' in crossing else None,
        pass_y=_number(crossing['y'], 'pass.y') if 'y' in crossing else None,
        margin=_number(data.get('margin', 0.3), 'margin', low=0.2, high=5.0),
        camera_rate_hz=_number(camera.get('rate_hz', 30.0), 'camera.rate_hz', low=1.0,
                               high=300.0),
        description=str(data.get('description', '')),
        sources=_sources(data.get('sources', [])), camera_enabled=enabled,
        camera_dies_at=_number(camera['dies_at'], 'camera.dies_at', low=0.0)
        if 'dies_at' in camera else math.inf)


def scenario_dir_2d() -> Path:
    """Return the folder of the shipped 2-D scenarios."""
    return config_dir() / 'scenarios2d'


def shipped_scenarios_2d() -> list[str]:
    """Return the names of the shipped 2-D scenarios."""
    return sorted(p.stem for p in scenario_dir_2d().glob('*.yaml'))


def load_scenario_2d(name_or_path: str | Path) -> Scenario2D:
    """Return a shipped 2-D scenario by name, or one from a YAML file."""
    path = Path(name_or_path)
    if not path.suffix:
        path = scenario_dir_2d() / f'{name_or_path}.yaml'
    if not path.is_file():
        raise ScenarioError(f'{name_or_path}: no such 2-D scenario (shipped: '
                            f'{", ".join(shipped_scenarios_2d())})')
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ScenarioError(f'{path}: not YAML: {error}') from None
    return parse_scenario_2d(data)


__all__ = ['ROOM_HEIGHT_M', 'load_scenario_2d', 'parse_scenario_2d', 'parse_world', 'room',
           'scenario_dir_2d', 'shipped_scenarios_2d']
