# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Scenario files: YAML (safe loader) describing the obstacle, joystick and camera over time."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
import yaml

from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ZcbfError
from zcbf_assist.interfaces import config_dir
from zcbf_assist.sim.expression import ExpressionError, compile_expression

FloatArray = NDArray[np.float64]


#: Nodes whose parameters a scenario's params section may override.
NODE_NAMES = ('depth_node', 'observer_node', 'assist_node', 'whill_sim_node')


class ScenarioError(ZcbfError, ValueError):
    """A scenario file is invalid; the message names the key and the problem."""


@dataclass(frozen=True)
class Piecewise:
    """A function of t [s] given as pieces {from: t0, <key>: expression}, sorted by t0."""

    starts: tuple[float, ...]
    pieces: tuple[Callable[[ArrayLike], FloatArray], ...]
    sources: tuple[str, ...]

    def __call__(self, t: ArrayLike) -> FloatArray:
        """Evaluate at t (scalar or array); before the first piece, the first piece applies."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        index = np.clip(np.searchsorted(self.starts, times, side='right') - 1, 0, None)
        out = np.empty_like(times)
        for k, piece in enumerate(self.pieces):
            mask = index == k
            if mask.any():
                out[mask] = piece(times[mask])
        return out if np.ndim(t) else out[0]


@dataclass(frozen=True)
class MountingSpec:
    """A camera mounting in a scenario: height [m], pitch and roll [rad] (core/floor.py)."""

    height: float
    pitch: float = 0.0
    roll: float = 0.0


#: Kinds of scene items and their keys (besides kind and x) with defaults [m].
SCENE_KINDS: dict[str, dict[str, float]] = {
    'board': {'width': 1.0, 'height': 1.8, 'lateral': 0.0},
    'pole': {'diameter': 0.02, 'height': 2.0, 'lateral': 0.0},
    'person': {'lateral': 0.0, 'leg_width': 0.12, 'leg_gap': 0.15, 'trunk_bottom': 0.9,
               'trunk_top': 1.7},
    'dropoff': {'depth': 0.2},
    'step': {'height': 0.12},
}
#: Kinds whose floor ends at x (the ground beyond lies lower, or higher for a step up).
EDGE_KINDS = ('dropoff', 'step')
#: Flags (true or false) a kind may carry: a drop-off whose lower ground returns no depth (a
#: dark stairwell, water).
SCENE_FLAGS: dict[str, tuple[str, ...]] = {'dropoff': ('dark',)}


@dataclass(frozen=True)
class SceneItem:
    """One thing in the scene: kind (SCENE_KINDS), position x(t) [m] and sizes [m].

    x is the forward position in the world, as obstacle.x; for a drop-off, where the floor
    ends; for a step, its face (the ground beyond lies `height` higher). dark: a drop-off whose
    lower ground returns no depth.
    """

    kind: str
    x: Callable[[ArrayLike], FloatArray]
    sizes: dict[str, float]
    source: str = ''
    dark: bool = False

    def half_width(self) -> float:
        """Return the item's half extent across the corridor [m] (inf: a drop-off)."""
        s = self.sizes
        if self.kind in EDGE_KINDS:
            return math.inf
        if self.kind == 'board':
            return s['width'] / 2.0
        if self.kind == 'pole':
            return s['diameter'] / 2.0
        return s['leg_gap'] / 2.0 + s['leg_width']


@dataclass(frozen=True)
class CameraSpec:
    """Simulated D435i stream: rate [Hz], resolution [px], noise, dropout fraction, seed.

    mounting: the camera's true mounting (None: the configured one of config/depth.yaml);
    configured_mounting: what the depth node is told (None: the true mounting).
    """

    rate_hz: float = 90.0
    width: int = 848
    height: int = 480
    noise: bool = True
    dropout: float = 0.0
    seed: int = 0
    noise_scale: float = 1.0       # multiplies the D435i noise model
    latency: float = 0.0           # s from capture (the header stamp) to delivery
    #: [from, to) intervals [s] in which no frame is captured (a USB reset, a dropped stream)
    blackouts: tuple[tuple[float, float], ...] = ()
    #: multiplies the true depth before the noise: a depth-unit calibration error (the D4xx
    #: datasheet allows +-2 % at 2 m); above 1 the camera reads farther than the truth
    depth_scale: float = 1.0
    #: [from, to) intervals [s] in which every frame arrives all zero (no depth: a covered or
    #: fogged lens, the D4xx's invalid-depth value 0)
    covered: tuple[tuple[float, float], ...] = ()
    mounting: MountingSpec | None = None
    configured_mounting: MountingSpec | None = None

    def blacked_out(self, t: float) -> bool:
        """Return whether a frame captured at t [s] falls in a blackout (is never delivered)."""
        return _within(self.blackouts, t)

    def covered_at(self, t: float) -> bool:
        """Return whether a frame captured at t [s] falls in a covered interval (all zero)."""
        return _within(self.covered, t)


def _within(intervals: tuple[tuple[float, float], ...], t: float) -> bool:
    """Return whether t [s] lies in one of the [from, to) intervals."""
    return any(start <= t < end for start, end in intervals)


@dataclass(frozen=True)
class Expectation:
    """Expected outcome of a scenario (asserted by the tests)."""

    safe: bool = True                    # 0 violations of the true h <= 0
    intervenes: bool | None = None       # the assist corrects u_h at some point
    failsafe: bool | None = None         # at least one fail-safe event
    min_clearance_m_at_least: float | None = None


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario (see config/scenarios/*.yaml and the README)."""

    name: str
    duration: float
    x0: float
    obstacle: Piecewise
    joystick: Piecewise
    camera: CameraSpec
    observer_z0: tuple[float, float] | None
    expect: Expectation
    source: dict[str, Any] = field(repr=False, default_factory=dict)
    #: node parameter overrides {node: {ros_name: value}} over config/*.yaml
    params: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: more things in view besides the obstacle board (poles, people, drop-offs)
    scene: tuple[SceneItem, ...] = ()

    def nearest_hazard(self, t: ArrayLike, half_width: float | None = None) -> FloatArray:
        """Return the world position [m] of the nearest hazard in the chair's path at t [s].

        The obstacle board and every scene item whose lateral extent overlaps the corridor
        |y| <= half_width (default: depth_node's corridor_half_width; a drop-off spans it all):
        the ground truth of the clearance.
        """
        if half_width is None:
            half_width = DepthParams().corridor_half_width
        nearest = np.asarray(self.obstacle(t), dtype=float)
        for item in self.scene:
            lateral = abs(item.sizes.get('lateral', 0.0))
            if lateral - item.half_width() <= half_width:
                nearest = np.minimum(nearest, item.x(t))
        return nearest

    def with_params(self, overrides: dict[str, dict[str, Any]]) -> Scenario:
        """Return the scenario with node parameter overrides (a --params file) on top."""
        merged = {node: dict(values) for node, values in self.params.items()}
        for node, values in overrides.items():
            merged.setdefault(node, {}).update(values)
        return replace(self, params=merged)


def _number(value: Any, key: str, *, low: float | None = None, high: float | None = None,
            integer: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f'{key}: must be a number, got {value!r}')
    number = float(value)
    if not math.isfinite(number):
        raise ScenarioError(f'{key}: must be finite, got {value!r}')
    if low is not None and number < low:
        raise ScenarioError(f'{key}: must be >= {low:g}, got {value!r}')
    if high is not None and number > high:
        raise ScenarioError(f'{key}: must be <= {high:g}, got {value!r}')
    if integer and number != int(number):
        raise ScenarioError(f'{key}: must be an integer, got {value!r}')
    return number


def _mapping(value: Any, key: str, allowed: set[str]) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f'{key}: must be a mapping, got {type(value).__name__}')
    unknown = set(value) - allowed
    if unknown:
        raise ScenarioError(f'{key}: unknown key(s) {sorted(unknown)} '
                            f'(allowed: {sorted(allowed)})')
    return value


def _piecewise(value: Any, key: str, field_name: str) -> Piecewise:
    if not isinstance(value, list) or not value:
        raise ScenarioError(f'{key}: must be a non-empty list of {{from, {field_name}}}')
    starts: list[float] = []
    pieces: list[Callable[[ArrayLike], FloatArray]] = []
    sources: list[str] = []
    for k, item in enumerate(value):
        item_key = f'{key}[{k}]'
        item = _mapping(item, item_key, {'from', field_name})
        if 'from' not in item or field_name not in item:
            raise ScenarioError(f'{item_key}: needs both "from" and "{field_name}"')
        start = _number(item['from'], f'{item_key}.from', low=0.0)
        if starts and start <= starts[-1]:
            raise ScenarioError(f'{item_key}.from: must increase, got {start:g} after '
                                f'{starts[-1]:g}')
        try:
            pieces.append(compile_expression(item[field_name]))
        except ExpressionError as error:
            raise ScenarioError(f'{item_key}.{field_name}: {error}') from None
        starts.append(start)
        sources.append(str(item[field_name]))
    return Piecewise(tuple(starts), tuple(pieces), tuple(sources))


def _mounting(value: Any, key: str) -> MountingSpec | None:
    """Parse {height [m], pitch | pitch_deg, roll | roll_deg}; None when absent."""
    if value is None:
        return None
    m = _mapping(value, key, {'height', 'pitch', 'pitch_deg', 'roll', 'roll_deg'})
    if 'height' not in m:
        raise ScenarioError(f'{key}.height: missing')
    angles = {}
    for name, limit in (('pitch', 1.5), ('roll', 0.8)):
        if name in m and f'{name}_deg' in m:
            raise ScenarioError(f'{key}: give {name} [rad] or {name}_deg, not both')
        if f'{name}_deg' in m:
            angles[name] = math.radians(_number(m[f'{name}_deg'], f'{key}.{name}_deg',
                                                low=-math.degrees(limit),
                                                high=math.degrees(limit)))
        else:
            angles[name] = _number(m.get(name, 0.0), f'{key}.{name}', low=-limit, high=limit)
    return MountingSpec(_number(m['height'], f'{key}.height', low=0.05, high=3.0),
                        angles['pitch'], angles['roll'])


def _intervals(value: Any, name: str) -> tuple[tuple[float, float], ...]:
    """Parse a list of [from, to) intervals [s] (camera.blackouts, camera.covered)."""
    if not isinstance(value, list):
        raise ScenarioError(f'{name}: must be a list of [from, to] [s]')
    out = []
    for k, pair in enumerate(value):
        key = f'{name}[{k}]'
        if not (isinstance(pair, list) and len(pair) == 2):
            raise ScenarioError(f'{key}: must be [from, to] [s], got {pair!r}')
        start = _number(pair[0], f'{key}[0]', low=0.0)
        end = _number(pair[1], f'{key}[1]', low=0.0)
        if not end > start:
            raise ScenarioError(f'{key}: to must be > from, got {pair!r}')
        out.append((start, end))
    return tuple(out)


def _scene(value: Any, probe: FloatArray) -> tuple[SceneItem, ...]:
    """Parse scene: [{kind, x: EXPR, sizes...}]."""
    if value is None:
        return ()
    if not isinstance(value, list):
        raise ScenarioError('scene: must be a list of {kind, x, ...}')
    items = []
    for k, raw in enumerate(value):
        key = f'scene[{k}]'
        if not isinstance(raw, dict) or 'kind' not in raw:
            raise ScenarioError(f'{key}: must be a mapping with kind (one of '
                                f'{sorted(SCENE_KINDS)})')
        kind = raw['kind']
        if kind not in SCENE_KINDS:
            raise ScenarioError(f'{key}.kind: {kind!r} is not one of {sorted(SCENE_KINDS)}')
        flags = SCENE_FLAGS.get(kind, ())
        item = _mapping(raw, key, {'kind', 'x', *SCENE_KINDS[kind], *flags})
        for flag in flags:
            if not isinstance(item.get(flag, False), bool):
                raise ScenarioError(f'{key}.{flag}: must be true or false, got '
                                    f'{item[flag]!r}')
        if 'x' not in item:
            raise ScenarioError(f'{key}.x: missing (forward position [m], an expression of t '
                                'or pieces [{from, x}] as obstacle)')
        x: Callable[[ArrayLike], FloatArray]
        if isinstance(item['x'], list):
            x = _piecewise(item['x'], f'{key}.x', 'x')
        else:
            try:
                x = compile_expression(item['x'])
            except ExpressionError as error:
                raise ScenarioError(f'{key}.x: {error}') from None
        if np.any(np.isnan(x(probe))):
            raise ScenarioError(f'{key}.x: NaN somewhere in the duration')
        sizes = {}
        for name, default in SCENE_KINDS[kind].items():
            low = -3.0 if name == 'lateral' else 0.005
            sizes[name] = _number(item.get(name, default), f'{key}.{name}', low=low, high=10.0)
        if kind == 'person' and not sizes['trunk_top'] > sizes['trunk_bottom']:
            raise ScenarioError(f'{key}.trunk_top: must be > trunk_bottom')
        items.append(SceneItem(kind, x, sizes, str(item['x']), bool(item.get('dark', False))))
    return tuple(items)


def parse_scenario(data: Any) -> Scenario:
    """Validate a scenario mapping (as loaded from YAML) and return it parsed."""
    top = _mapping(data, 'scenario', {'name', 'description', 'duration', 'wheelchair',
                                      'obstacle', 'joystick', 'observer', 'camera', 'expect',
                                      'params', 'scene'})
    for required in ('name', 'duration', 'obstacle', 'joystick'):
        if required not in top:
            raise ScenarioError(f'{required}: missing')
    if not isinstance(top['name'], str) or not top['name']:
        raise ScenarioError(f'name: must be a non-empty string, got {top["name"]!r}')
    duration = _number(top['duration'], 'duration', low=0.1, high=3600.0)
    chair = _mapping(top.get('wheelchair'), 'wheelchair', {'x0'})
    x0 = _number(chair.get('x0', 0.0), 'wheelchair.x0')
    obstacle = _piecewise(top['obstacle'], 'obstacle', 'x')
    joystick = _piecewise(top['joystick'], 'joystick', 'u')
    probe = np.linspace(0.0, duration, 2001)
    joystick_values = joystick(probe)
    if np.any(~np.isfinite(joystick_values)) or np.any(np.abs(joystick_values) > 100.0):
        raise ScenarioError('joystick: u(t) must stay finite and within +-100 % over the '
                            'duration')
    if np.any(np.isnan(obstacle(probe))):
        raise ScenarioError('obstacle: x(t) is NaN somewhere in the duration ("inf" means '
                            'nothing in view)')
    observer = _mapping(top.get('observer'), 'observer', {'z0'})
    z0 = None
    if 'z0' in observer:
        raw = observer['z0']
        if not (isinstance(raw, list) and len(raw) == 2):
            raise ScenarioError(f'observer.z0: must be [position, velocity], got {raw!r}')
        z0 = (_number(raw[0], 'observer.z0[0]'), _number(raw[1], 'observer.z0[1]'))
    cam = _mapping(top.get('camera'), 'camera',
                   {'rate_hz', 'width', 'height', 'noise', 'dropout', 'seed', 'noise_scale',
                    'latency', 'mounting', 'configured_mounting', 'blackouts', 'depth_scale',
                    'covered'})
    noise = cam.get('noise', True)
    if not isinstance(noise, bool):
        raise ScenarioError(f'camera.noise: must be true or false, got {noise!r}')
    camera = CameraSpec(
        rate_hz=_number(cam.get('rate_hz', 90.0), 'camera.rate_hz', low=1.0, high=300.0),
        width=int(_number(cam.get('width', 848), 'camera.width', low=16, high=1920,
                          integer=True)),
        height=int(_number(cam.get('height', 480), 'camera.height', low=16, high=1080,
                           integer=True)),
        noise=noise, dropout=_number(cam.get('dropout', 0.0), 'camera.dropout', low=0.0,
                                     high=0.9),
        latency=_number(cam.get('latency', 0.0), 'camera.latency', low=0.0, high=0.5),
        seed=int(_number(cam.get('seed', 0), 'camera.seed', low=0, integer=True)),
        noise_scale=_number(cam.get('noise_scale', 1.0), 'camera.noise_scale', low=0.0,
                            high=20.0),
        blackouts=_intervals(cam.get('blackouts', []), 'camera.blackouts'),
        covered=_intervals(cam.get('covered', []), 'camera.covered'),
        depth_scale=_number(cam.get('depth_scale', 1.0), 'camera.depth_scale', low=0.8,
                            high=1.2),
        mounting=_mounting(cam.get('mounting'), 'camera.mounting'),
        configured_mounting=_mounting(cam.get('configured_mounting'),
                                      'camera.configured_mounting'))
    scene = _scene(top.get('scene'), probe)
    exp = _mapping(top.get('expect'), 'expect',
                   {'safe', 'intervenes', 'failsafe', 'min_clearance_m_at_least'})
    for key in ('safe', 'intervenes', 'failsafe'):
        if key in exp and not isinstance(exp[key], bool):
            raise ScenarioError(f'expect.{key}: must be true or false, got {exp[key]!r}')
    clearance = exp.get('min_clearance_m_at_least')
    expect = Expectation(
        safe=exp.get('safe', True), intervenes=exp.get('intervenes'),
        failsafe=exp.get('failsafe'),
        min_clearance_m_at_least=None if clearance is None else _number(
            clearance, 'expect.min_clearance_m_at_least'))
    params = _mapping(top.get('params'), 'params', set(NODE_NAMES))
    overrides: dict[str, dict[str, Any]] = {}
    for node, values in params.items():
        if not isinstance(values, dict):
            raise ScenarioError(f'params.{node}: must be a mapping of parameter: value, got '
                                f'{type(values).__name__}')
        for key, value in values.items():
            if not isinstance(value, (bool, int, float, str, list)):
                raise ScenarioError(f'params.{node}.{key}: must be a scalar or a list, got '
                                    f'{type(value).__name__}')
        overrides[node] = dict(values)
    return Scenario(name=top['name'], duration=duration, x0=x0, obstacle=obstacle,
                    joystick=joystick, camera=camera, observer_z0=z0, expect=expect,
                    source=dict(top), params=overrides, scene=scene)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name (config/scenarios/NAME.yaml) or a YAML file by path."""
    path = Path(name_or_path)
    if path.suffix not in ('.yaml', '.yml') and '/' not in str(name_or_path):
        path = config_dir() / 'scenarios' / f'{name_or_path}.yaml'
    if not path.is_file():
        known = shipped_scenarios()
        raise ScenarioError(f'scenario: no file {path} (shipped: {known})')
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ScenarioError(f'{path}: not valid YAML: {error}') from None
    return parse_scenario(data)


def shipped_scenarios() -> list[str]:
    """Return the names of the shipped scenarios."""
    return sorted(p.stem for p in (config_dir() / 'scenarios').glob('*.yaml'))
