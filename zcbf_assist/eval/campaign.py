# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Randomized closed-loop campaign: N generated scenarios, classified, run offline, summarised.

Every case is a scenario mapping (the YAML format of config/scenarios/, with a params section)
drawn from numpy's generator seeded with (seed, case id), so one case can be regenerated alone.
Each case is classified *before* it runs, from the ground truth only (see `classify`):
feasible cases must end with 0 violations of the true barrier h > 0 (4.77); for infeasible
ones the loss of clearance is reported.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
import yaml

from zcbf_assist.core.logic import BOUND_MAX_AGE_S
from zcbf_assist.core.range_bound import ChairResponse, stop_need
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams
from zcbf_assist.eval.jobs import Journal, run_jobs
from zcbf_assist.output import write_json
from zcbf_assist.params import load_node_params
from zcbf_assist.sim import closed_loop
from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
from zcbf_assist.sim.graph import from_ns, to_ns
from zcbf_assist.sim.scenario import Scenario, load_scenario, parse_scenario

FloatArray = NDArray[np.float64]

#: Obstacle trajectory families and joystick profiles drawn by the generator.
OBSTACLES = ('still', 'sinusoid', 'ramp', 'stop-and-go', 'enter-range', 'appear',
             'second-approach')
JOYSTICKS = ('constant', 'full-forward', 'steps', 'reversals', 'noise')
CAMERA_RATES_HZ = (30.0, 60.0, 90.0)
#: What the obstacle trajectory is drawn as, with probabilities: the board, a person (legs
#: below a trunk) or a pole; 'dropoff' keeps the board and adds a kerb across the path.
SCENE_DRAWS = (('board', 0.55), ('person', 0.15), ('pole', 0.15), ('dropoff', 0.15))
#: Pole diameters [m]: at the campaign's 212x120 an object needs about 4 px (thin poles are
#: tested at 848x480 in test/test_perception.py).
POLE_DIAMETER_RANGE = (0.06, 0.12)
#: Drop-offs: edge distance [m] (at least 0.5 m beyond the obstacle's farthest position: things
#: stand on the floor before the edge) and depth [m].
DROPOFF_RANGE = (2.0, 6.0)
DROPOFF_DEPTH_RANGE = (0.1, 0.5)
#: Fraction of cases with a hand-mounting error, and its bounds (pitch, roll [deg], height
#: [m]); those cases fit the floor over their first second of frames (floor_fit: startup).
MOUNTING_ERROR_FRACTION = 0.5
MOUNTING_ERROR = (5.0, 3.0, 0.05)
#: Fraction of cases with an acceleration-limited, delayed chair (issue 13), and the ranges
#: drawn: the WHILL Model CR's speed profile allows 0.14-2.2 m/s^2 (ros_whill SpeedProfile
#: ranges; the slowest rate from forward to reverse counts), the delay is not specified.
LIMITED_CHAIR_FRACTION = 0.25
CHAIR_ACCELERATION_RANGE = (0.3, 1.5)
ACTUATION_DELAY_RANGE = (0.0, 0.15)
#: Issue 22's families, drawn for FAMILY_FRACTION of the cases from a stream of their own
#: (rng [seed, id, FAMILY_STREAM]), so every other case is the case of the earlier campaigns:
#: 'reading-error' (a depth-unit calibration error: the true depth x DEPTH_SCALE_RANGE),
#: 'dropout-burst' (BURSTS blackouts of BURST_LENGTH_S in which no frame is captured),
#: 'dark-dropoff' (a drop-off whose lower ground returns no depth: a dark stairwell, water)
#: and 'step' (a step up across the path, STEP_HEIGHT_RANGE high).
FAMILIES = ('reading-error', 'dropout-burst', 'dark-dropoff', 'step')
FAMILY_FRACTION = 0.4
FAMILY_STREAM = 22
DEPTH_SCALE_RANGE = (0.97, 1.05)
BURSTS = (1, 3)
BURST_LENGTH_S = (0.1, 1.5)
DARK_DROPOFF_DEPTH_RANGE = (0.3, 1.0)
#: Steps up [m]: a WHILL Model CR climbs 0.05 m (its spec), so lower is not a hazard.
STEP_HEIGHT_RANGE = (0.06, 0.2)
#: A command more than this below u_h [percentage points] is an intervention.
INTERVENTION_PCT = 2.0
#: Resolution of the campaign's simulated D435i (a quarter of 848x480 per axis, for speed).
CAMERA_SIZE = (212, 120)
DURATION_S = 10.0
#: Safety margin [m] drawn: from the D435i's ideal minimum depth 0.3 m (eq. 4.77; below the
#: depth node's min_range 0.28 m the obstacle cannot be measured) to 0.5 m.
MARGIN_RANGE = (0.3, 0.5)
#: Observer gains drawn (4.69): around the dissertation's tuning (eps 0.5 s, alpha 3, 2); the
#: velocity lag to an obstacle accelerating at a is eps alpha1/alpha2 a (0.75 s x a there).
EPSILON_RANGE = (0.25, 0.6)
ALPHA1_RANGE = (2.5, 4.0)
ALPHA2_RANGE = (1.5, 3.0)
#: Window [s] of the closing acceleration in the feasibility check.
ACCEL_WINDOW_S = 0.02
#: Grid [s] of the feasibility check.
CLASSIFY_DT = 1e-3


@dataclass(frozen=True)
class Classification:
    """Feasibility of a case, decided from the ground truth before the run."""

    feasible: bool
    reason: str
    max_closing_speed: float   # m/s, largest -dx_o/dt while the obstacle is in view
    reverse_speed: float       # m/s, input_limit / 80 (eq. 4.76)
    min_appearance_gap: float  # m, x_o - (farthest chair position) when the obstacle appears
    max_closing_acceleration: float = 0.0   # m/s^2, largest -d2x_o/dt2 while in view
    observer_lag: float = 0.0  # m/s, eps alpha1/alpha2 x that acceleration: (4.69)'s lag
    within_sensing: bool = False   # feasible, and closing speed + observer_lag <= reverse

    @property
    def sensing_margin(self) -> float:
        """Return reverse speed - (closing speed + observer lag) [m/s] (< 0: too fast to know)."""
        return self.reverse_speed - (max(self.max_closing_speed, 0.0) + self.observer_lag)


def _fmt(value: float) -> str:
    # 12 digits: the pieces of a move (t0 + ramp = the next kink) agree to ~1e-12 s
    return f'{value:.12g}'


def _farthest(joystick: list[dict[str, Any]]) -> Any:
    """Return x_max(t) [m]: the chair's position bound under the joystick alone (x0 = 0)."""
    signal = parse_scenario({'name': 'bound', 'duration': DURATION_S, 'joystick': joystick,
                             'obstacle': [{'from': 0.0, 'x': 'inf'}]}).joystick
    t = np.arange(0.0, DURATION_S + CLASSIFY_DT, CLASSIFY_DT)
    forward = np.maximum(signal(t), 0.0) * WHILL_GAIN_MPS_PER_PCT
    bound = np.concatenate([[0.0], np.cumsum(forward[:-1]) * CLASSIFY_DT])
    return lambda at: float(np.interp(at, t, bound))


def _farthest_obstacle(obstacle: list[dict[str, Any]]) -> float:
    """Return the obstacle's farthest finite position [m] over the duration (0: never in view)."""
    signal = parse_scenario({'name': 'bound', 'duration': DURATION_S, 'obstacle': obstacle,
                             'joystick': [{'from': 0.0, 'u': '0'}]}).obstacle
    x = signal(np.arange(0.0, DURATION_S + CLASSIFY_DT, 10 * CLASSIFY_DT))
    finite = x[np.isfinite(x)]
    return float(np.max(finite)) if finite.size else 0.0


def _move(start: float, speed: float, accel: float, t0: float, duration: float) -> str:
    """Return x(t) [m]: from start toward the chair, speed [m/s] reached at accel [m/s^2].

    The velocity is a trapezoid: it ramps up at accel from t0, holds, and ramps down to 0 at
    t0 + duration (the integral of clip((t - t0)/Ta, 0, 1) - clip((t - t1)/Ta, 0, 1)).
    """
    ramp = max(speed / accel, 1e-3)
    t1 = t0 + max(duration - ramp, 0.0)

    def distance(at: float) -> str:
        return (f'(clip(t - {_fmt(at)}, 0, {_fmt(ramp)})**2/{_fmt(2 * ramp)} + '
                f'max(t - {_fmt(at + ramp)}, 0))')
    return f'{_fmt(start)} - {_fmt(speed)}*({distance(t0)} - {distance(t1)})'


def _obstacle(rng: np.random.Generator, kind: str, farthest: Any) -> list[dict[str, Any]]:
    """Return the obstacle pieces x_o(t) [m] of one family (farthest: the x_max(t) bound)."""
    speed = float(rng.uniform(0.05, 1.6))          # m/s, peak closing speed asked for
    accel = float(rng.uniform(0.3, 3.0))           # m/s^2, how fast it gets there
    t0 = float(rng.uniform(0.5, 4.0))
    if kind == 'still':
        return [{'from': 0.0, 'x': _fmt(rng.uniform(0.8, 3.0))}]
    if kind == 'sinusoid':
        period = float(rng.uniform(3.0, 16.0))
        amplitude = min(speed * period / (2 * math.pi), 1.2)
        centre = amplitude + float(rng.uniform(0.6, 1.8))
        return [{'from': 0.0, 'x': _fmt(centre + amplitude)},
                {'from': round(t0, 3), 'x': f'{_fmt(centre)} + {_fmt(amplitude)}*cos(2*pi/'
                                             f'{_fmt(period)}*(t - {round(t0, 3)}))'}]
    if kind == 'ramp':
        return [{'from': 0.0, 'x': _move(rng.uniform(1.5, 3.0), speed, accel, t0,
                                         rng.uniform(1.0, 6.0))}]
    if kind == 'stop-and-go':
        start = float(rng.uniform(2.0, 3.0))
        go1, pause, go2 = (float(v) for v in rng.uniform([0.8, 0.5, 0.8], [2.5, 2.5, 2.5]))
        first = _move(0.0, speed, accel, t0, go1)
        second = _move(0.0, speed, accel, t0 + go1 + pause, go2)
        return [{'from': 0.0, 'x': f'{_fmt(start)} + ({first}) + ({second})'}]
    if kind == 'enter-range':
        return [{'from': 0.0, 'x': _move(rng.uniform(3.5, 6.0), speed, accel, t0 * 0.5,
                                         rng.uniform(2.0, 8.0))}]
    if kind == 'appear':
        at = round(float(rng.uniform(1.0, 5.0)), 3)
        gap = farthest(at) + float(rng.uniform(0.5, 3.0))
        return [{'from': 0.0, 'x': 'inf'},
                {'from': at, 'x': _move(gap, speed, accel, at + rng.uniform(0.0, 1.5),
                                        rng.uniform(1.0, 3.0))}]
    # second-approach: approach, leave the view, come back
    leave = round(t0 + float(rng.uniform(1.5, 3.0)), 3)
    back = round(leave + float(rng.uniform(0.5, 2.0)), 3)
    again = farthest(back) + float(rng.uniform(0.5, 3.0))
    return [{'from': 0.0, 'x': _move(rng.uniform(2.0, 3.0), speed, accel, t0, leave - t0)},
            {'from': leave, 'x': 'inf'},
            {'from': back, 'x': _move(again, speed, accel, back + rng.uniform(0.0, 1.0),
                                      rng.uniform(1.0, 3.0))}]


def _joystick(rng: np.random.Generator, kind: str) -> list[dict[str, Any]]:
    """Return the joystick pieces u_h(t) [%] of one profile."""
    if kind == 'constant':
        return [{'from': 0.0, 'u': _fmt(rng.uniform(5.0, 70.0))}]
    if kind == 'full-forward':
        return [{'from': 0.0, 'u': '100'}]
    if kind == 'steps':
        # distinct after rounding: a piece's start must increase
        times = np.unique(np.round(rng.uniform(0.5, DURATION_S - 0.5, int(rng.integers(2, 6))),
                                   3))
        pieces = [{'from': 0.0, 'u': _fmt(rng.uniform(0.0, 100.0))}]
        pieces += [{'from': float(t), 'u': _fmt(rng.uniform(-30.0, 100.0))} for t in times]
        return pieces
    if kind == 'reversals':
        t1 = float(rng.uniform(2.0, 5.0))
        t2 = t1 + float(rng.uniform(0.5, 2.0))
        return [{'from': 0.0, 'u': _fmt(rng.uniform(20.0, 100.0))},
                {'from': round(t1, 3), 'u': _fmt(-rng.uniform(10.0, 60.0))},
                {'from': round(t2, 3), 'u': _fmt(rng.uniform(20.0, 100.0))}]
    mean = float(rng.uniform(10.0, 60.0))
    a1, a2 = (float(v) for v in rng.uniform(5.0, 25.0, 2))
    w1, w2 = (float(v) for v in rng.uniform(3.0, 40.0, 2))
    p1, p2 = (float(v) for v in rng.uniform(0.0, 2 * math.pi, 2))
    return [{'from': 0.0, 'u': f'clip({_fmt(mean)} + {_fmt(a1)}*sin({_fmt(w1)}*t + {_fmt(p1)})'
                               f' + {_fmt(a2)}*sin({_fmt(w2)}*t + {_fmt(p2)}), -100, 100)'}]


def _family(rng: np.random.Generator, camera: dict[str, Any], scene: list[dict[str, Any]],
            obstacle: list[dict[str, Any]]) -> str:
    """Draw one of FAMILIES (or 'none') into camera and scene; return its name."""
    if rng.random() >= FAMILY_FRACTION:
        return 'none'
    family = FAMILIES[int(rng.integers(len(FAMILIES)))]
    if family == 'reading-error':
        camera['depth_scale'] = round(float(rng.uniform(*DEPTH_SCALE_RANGE)), 4)
    elif family == 'dropout-burst':
        bursts = []
        for _ in range(int(rng.integers(BURSTS[0], BURSTS[1] + 1))):
            start = round(float(rng.uniform(0.5, DURATION_S - 2.0)), 3)
            bursts.append([start, round(start + float(rng.uniform(*BURST_LENGTH_S)), 3)])
        camera['blackouts'] = sorted(bursts)
    else:
        # things stand on the floor: the edge lies beyond the obstacle's farthest position
        farthest = max([_farthest_obstacle(obstacle)] +
                       [_farthest_obstacle(i['x']) for i in scene if isinstance(i['x'], list)])
        edge = max(float(rng.uniform(*DROPOFF_RANGE)), farthest + 0.5)
        if family == 'dark-dropoff':
            scene.append({'kind': 'dropoff', 'x': _fmt(edge), 'dark': True,
                          'depth': round(float(rng.uniform(*DARK_DROPOFF_DEPTH_RANGE)), 3)})
        else:
            scene.append({'kind': 'step', 'x': _fmt(edge),
                          'height': round(float(rng.uniform(*STEP_HEIGHT_RANGE)), 3)})
    return family


def generate_case(case_id: int, seed: int) -> dict[str, Any]:
    """Return case case_id of the campaign seeded with seed, as a scenario mapping."""
    rng = np.random.default_rng([seed, case_id])
    obstacle_kind = OBSTACLES[int(rng.integers(len(OBSTACLES)))]
    joystick_kind = JOYSTICKS[int(rng.integers(len(JOYSTICKS)))]
    joystick = _joystick(rng, joystick_kind)
    epsilon = float(rng.uniform(*EPSILON_RANGE))
    params: dict[str, dict[str, Any]] = {
        'observer_node': {'epsilon': round(epsilon, 4),
                          'alpha1': round(rng.uniform(*ALPHA1_RANGE), 4),
                          'alpha2': round(rng.uniform(*ALPHA2_RANGE), 4),
                          'settle_time': round(3.0 * epsilon, 4)},
        'assist_node': {'eta1': round(rng.uniform(0.3, 2.0), 4),
                        'eta2': round(rng.uniform(0.0, 0.5), 4),
                        'gamma': float(f'{10 ** rng.uniform(-5.0, -2.0):.4g}'),
                        'curvature': round(rng.uniform(0.005, 0.05), 4),
                        'margin': round(rng.uniform(MARGIN_RANGE[0], MARGIN_RANGE[1]), 4),
                        'input_limit': round(rng.uniform(60.0, 100.0), 2)},
    }
    camera: dict[str, Any] = {'rate_hz': float(CAMERA_RATES_HZ[int(rng.integers(3))]),
              'width': CAMERA_SIZE[0], 'height': CAMERA_SIZE[1], 'noise': True,
              'noise_scale': round(rng.uniform(0.0, 3.0), 3),
              'dropout': round(rng.uniform(0.0, 0.3), 3),
              'latency': round(rng.uniform(0.0, 0.05), 4),
              'seed': int(rng.integers(0, 2**31))}
    obstacle = _obstacle(rng, obstacle_kind, _farthest(joystick))
    # issue 11's draws come last, so the draws above stay those of the earlier campaigns
    kinds = [kind for kind, _ in SCENE_DRAWS]
    scene_kind = kinds[int(rng.choice(len(kinds), p=[w for _, w in SCENE_DRAWS]))]
    scene: list[dict[str, Any]] = []
    if scene_kind in ('person', 'pole'):
        item: dict[str, Any] = {'kind': scene_kind, 'x': obstacle}
        if scene_kind == 'pole':
            item['diameter'] = round(rng.uniform(*POLE_DIAMETER_RANGE), 4)
        scene.append(item)
        obstacle = [{'from': 0.0, 'x': 'inf'}]
    elif scene_kind == 'dropoff':
        # things stand on the floor: the edge lies beyond the obstacle's farthest position
        edge = max(float(rng.uniform(*DROPOFF_RANGE)), _farthest_obstacle(obstacle) + 0.5)
        scene.append({'kind': 'dropoff', 'x': _fmt(edge),
                      'depth': round(rng.uniform(*DROPOFF_DEPTH_RANGE), 3)})
    mounting = 'exact'
    if rng.random() < MOUNTING_ERROR_FRACTION:
        nominal = load_node_params('depth_node').mounting
        pitch, roll, height = (float(v) for v in rng.uniform(-1.0, 1.0, 3) *
                               np.array(MOUNTING_ERROR))
        camera['mounting'] = {'height': round(nominal.height + height, 4),
                              'pitch': round(nominal.pitch + math.radians(pitch), 5),
                              'roll': round(nominal.roll + math.radians(roll), 5)}
        camera['configured_mounting'] = {'height': nominal.height, 'pitch': nominal.pitch,
                                         'roll': nominal.roll}
        params['depth_node'] = {'floor_fit': 'startup',
                                'floor_fit_frames': int(camera['rate_hz'])}
        mounting = 'error'
    # issue 13's draws: chairs with an acceleration limit and an actuation delay, the assist
    # told what they are (a class of their own in the report)
    chair = 'ideal'
    if rng.random() < LIMITED_CHAIR_FRACTION:
        accel = round(float(rng.uniform(*CHAIR_ACCELERATION_RANGE)), 3)
        delay = round(float(rng.uniform(*ACTUATION_DELAY_RANGE)), 3)
        params['whill_sim_node'] = {'acceleration_limit': accel, 'actuation_delay': delay}
        params['assist_node'].update(chair_acceleration_limit=accel, actuation_delay=delay)
        chair = 'limited'
    family = _family(np.random.default_rng([seed, case_id, FAMILY_STREAM]), camera, scene,
                     obstacle)
    case = {'name': f'campaign-{seed}-{case_id}',
            'description': f'campaign case {case_id} (seed {seed}): obstacle {obstacle_kind}, '
                           f'joystick {joystick_kind}, scene {scene_kind}, family {family}, '
                           f'chair {chair}, mounting {mounting}',
            'duration': DURATION_S, 'wheelchair': {'x0': 0.0},
            'obstacle': obstacle, 'joystick': joystick,
            'camera': camera, 'params': params}
    if scene:
        case['scene'] = scene
    return case


def classify(scenario: Scenario, config: LoopConfig) -> Classification:
    """Decide from the ground truth whether keeping h > 0 is physically possible.

    The chair (eq. 4.76) reverses at most at v = input_limit/80 m/s and, as the assist never
    adds forward motion, is never ahead of x_max(t) = x0 + int max(u_h, 0)/80 dt. The case is
    feasible when (1) the obstacle never closes faster than v (jumps excluded) and (2) wherever
    the obstacle comes into view (at t = 0, or appearing from 'inf' or from a jump toward the
    chair) it is more than the margin ahead of x_max: then full reverse from that moment keeps
    x_o - x > margin. Otherwise it is infeasible.

    A feasible case is also 'within sensing' when the closing speed plus the observer's lag
    stays within v: the high-gain observer (4.69) trails a velocity that changes at a [m/s^2]
    by eps alpha1/alpha2 a (its steady error to a ramp), so the assist can know the closing
    speed in time. The guarantee of (4.74)-(4.75) needs the velocity; this subclass is where
    the estimate delivers it.
    """
    assist = config.assist
    reverse_speed = assist.input_limit * WHILL_GAIN_MPS_PER_PCT
    t = np.arange(0.0, scenario.duration + CLASSIFY_DT / 2, CLASSIFY_DT)
    x_o = scenario.nearest_hazard(t, config.depth.corridor_half_width)
    forward = np.maximum(scenario.joystick(t), 0.0) * WHILL_GAIN_MPS_PER_PCT
    x_max = scenario.x0 + np.concatenate([[0.0], np.cumsum(forward[:-1]) * CLASSIFY_DT])
    visible = np.isfinite(x_o)
    with np.errstate(invalid='ignore'):
        step = np.diff(x_o)
    continuous = visible[1:] & visible[:-1] & (np.abs(step) < 0.05)
    closing = np.where(continuous, -step / CLASSIFY_DT, -np.inf)
    max_closing = float(np.max(closing)) if closing.size else -math.inf
    appear = np.concatenate([[visible[0]], visible[1:] & ~continuous])
    gaps = (x_o - x_max)[appear]
    min_gap = float(np.min(gaps)) if gaps.size else math.inf
    # closing acceleration over ACCEL_WINDOW_S (a kink of the trajectory is a step in it)
    speed = np.where(continuous, closing, 0.0)
    lag_steps = max(int(round(ACCEL_WINDOW_S / CLASSIFY_DT)), 1)
    window = continuous[lag_steps:] & continuous[:-lag_steps]
    closing_accel = np.where(window, (speed[lag_steps:] - speed[:-lag_steps]) / ACCEL_WINDOW_S,
                             0.0)
    max_accel = float(max(np.max(closing_accel), 0.0)) if closing_accel.size else 0.0
    observer = config.observer
    lag = max_accel * observer.epsilon * observer.alpha1 / observer.alpha2
    figures = (max_closing, reverse_speed, min_gap, max_accel, lag)
    if max_closing > reverse_speed:
        reason = f'closes at {max_closing:.3f} m/s > reverse speed {reverse_speed:.3f} m/s'
        return Classification(False, reason, *figures)
    if min_gap <= assist.margin:
        reason = f'appears {min_gap:.3f} m ahead, within the margin {assist.margin:.3f} m'
        return Classification(False, reason, *figures)
    within = max(max_closing, 0.0) + lag <= reverse_speed
    return Classification(True, 'reverse at the input limit keeps the margin', *figures,
                          within_sensing=within)


@dataclass(frozen=True)
class SoundClassification:
    """Feasibility under sensing (issue 13 item 6), decided from the ground truth before the run.

    Feasible when (1) while the obstacle can be within sensor range of the chair it never
    closes faster than cbar (closing_speed_bound, at most the reverse limit: the chair can
    back off at cbar), and (2) at each appearance (in view at t = 0, from 'inf', a jump toward
    the chair, or entering the sensor's range) the gap to the farthest position the joystick
    alone can take the chair to stays beyond the margin, plus what the chair needs to stop
    and reach -cbar (actuation delay and acceleration limit), over the detection window: to
    the delivery of the first frame captured after the appearance that is not dropped (after
    the startup floor fit where there is one), plus one watchdog hold (1.5 / rate) without
    step_on_input. Everything the proof of docs/BOUND.md then assumes holds, except the
    reading errors (delta, the floor fit), which the run tests.
    """

    feasible: bool
    reason: str
    max_closing_speed: float      # m/s, largest -dx_o/dt while it can be in range
    closing_speed_bound: float    # m/s, cbar
    min_detection_gap: float      # m, worst gap - margin - stopping need over the windows
    detection_window_s: float     # s, longest window


def _camera_delivery(scenario: Scenario) -> tuple[FloatArray, FloatArray]:
    """Return (capture, delivery) times [s] of the frames run_offline delivers.

    Without the frames it drops (camera.dropout, drawn as run_offline draws them) and those
    captured in a blackout.
    """
    period = 1.0 / scenario.camera.rate_hz
    count = int(math.floor(scenario.duration / period)) + 1
    captures = np.array([from_ns(to_ns(k * period))
                         for k in range(count)])
    captures = captures[captures <= scenario.duration]
    rng = np.random.default_rng(scenario.camera.seed + 1)
    kept = np.array([rng.random() >= scenario.camera.dropout for _ in captures], dtype=bool)
    kept &= np.array([not scenario.camera.blacked_out(float(c)) for c in captures], dtype=bool)
    return captures[kept], captures[kept] + scenario.camera.latency


def chair_bound(scenario: Scenario, config: LoopConfig, t: FloatArray
                ) -> tuple[FloatArray, FloatArray]:
    """Return the chair's farthest position x_max(t) [m] and its speed there [m/s].

    The simulated chair (WhillSimLogic, with the run's acceleration and braking limits and
    actuation delay) driven by the rider's forward input max(u_h, 0) alone: the assist never
    adds forward motion, and the chair's response is monotone in its command, so no run gets
    farther, and the speed is the chair's real one (an acceleration-limited chair is slower than
    its joystick; issue 22, finding 9: sizing the stop from the joystick's speed classed 49 of
    73 within-assumption slow-chair cases infeasible).
    """
    whill = config.whill
    chair = WhillSimLogic(WhillSimParams(
        acceleration_limit=whill.acceleration_limit, braking_limit=whill.braking_limit,
        actuation_delay=whill.actuation_delay, x0=scenario.x0))
    u_h = np.maximum(scenario.joystick(t) * config.assist.scale_linear, 0.0)
    position, speed = np.empty(t.size), np.empty(t.size)
    last = float(t[0]) if t.size else 0.0
    for k, now in enumerate(t.tolist()):
        chair.step(now, now - last)
        last = now
        position[k], speed[k] = chair.position, chair.velocity
        chair.on_joy(now, [0.0, float(u_h[k]) / 100.0])
    return position, speed


def _dead_camera(t: FloatArray, x_o: FloatArray, in_range: NDArray[np.bool_],
                 deliveries: FloatArray) -> str:
    """Return why the dead-camera rule leaves the chair exposed ('' when it does not).

    With no delivery for BOUND_MAX_AGE_S the assist stops instead of backing off blind
    (docs/BOUND.md: the claim assumes deliveries at most 1 s apart); a hazard that closes in
    range within such a silence is outside the claim. Before the first delivery (the startup,
    the floor fit) the chair has not moved: the appearance's detection window covers it.
    """
    if not deliveries.size:
        return ''
    edges = np.concatenate([deliveries, [t[-1]]])
    for start, end in zip(edges[:-1], edges[1:]):
        if end - start <= BOUND_MAX_AGE_S:
            continue
        inside = (t >= start + BOUND_MAX_AGE_S) & (t <= end) & in_range
        window = x_o[inside]
        if window.size > 1 and np.any(np.diff(window) < -1e-9):
            return (f'no delivery for {end - start:.2f} s (> {BOUND_MAX_AGE_S:g} s, the '
                    'dead-camera rule stops the chair) while the hazard closes')
    return ''


def classify_sound(scenario: Scenario, config: LoopConfig) -> SoundClassification:
    """Decide feasibility under sensing (SoundClassification) from the ground truth."""
    assist, depth, chair = config.assist, config.depth, config.whill
    cbar = min(assist.closing_speed, assist.reverse_limit_pct * WHILL_GAIN_MPS_PER_PCT)
    t = np.arange(0.0, scenario.duration + CLASSIFY_DT / 2, CLASSIFY_DT)
    x_o = scenario.nearest_hazard(t, depth.corridor_half_width)
    x_max, forward = chair_bound(scenario, config, t)
    sensor_range = depth.max_range - depth.camera_to_front
    with np.errstate(invalid='ignore'):
        in_range = np.isfinite(x_o) & (x_o - x_max <= sensor_range)
        step = np.diff(x_o)
    continuous = in_range[1:] & in_range[:-1] & (np.abs(np.nan_to_num(step, nan=1.0)) < 0.05)
    closing = np.where(continuous, -np.where(continuous, step, 0.0) / CLASSIFY_DT, -np.inf)
    max_closing = float(np.max(closing)) if closing.size else -math.inf
    if max_closing > cbar + 1e-9:
        return SoundClassification(False, f'closes at {max_closing:.3f} m/s > cbar {cbar:.3f} '
                                   'm/s while in range', max_closing, cbar, math.nan, 0.0)
    captures, deliveries = _camera_delivery(scenario)
    if depth.floor_fit != 'off':
        skip = min(depth.floor_fit_frames, len(captures))
        captures, deliveries = captures[skip:], deliveries[skip:]
    silent = _dead_camera(t, x_o, in_range, deliveries)
    if silent:
        return SoundClassification(False, silent, max_closing, cbar, math.nan, 0.0)
    hold = 0.0 if assist.step_on_input else 1.5 / assist.rate
    delay = max(chair.actuation_delay, 0.0)
    response = ChairResponse(delay, chair.acceleration_limit, chair.braking_limit)
    appear = np.flatnonzero(np.concatenate([[in_range[0]], in_range[1:] & ~continuous]))
    worst, window_max = math.inf, 0.0
    for k in appear:
        t_a = t[k]
        later = np.flatnonzero(captures >= t_a - 1e-12)
        t_d = (deliveries[later[0]] if later.size else math.inf) + hold
        window_max = max(window_max, min(t_d, scenario.duration) - t_a)
        end = int(min(np.searchsorted(t, t_d), len(t) - 1))
        gap = x_o[k:end + 1] - x_max[k:end + 1]
        gap = np.where(np.isfinite(gap), gap, np.inf)
        # the fastest the chair can go until a command issued at t_d acts (its own pending
        # commands are the rider's, at most)
        acts = int(min(np.searchsorted(t, t_d + delay), len(t) - 1))
        speed = float(np.max(forward[end:acts + 1])) if end < len(forward) else 0.0
        need = (speed + cbar) * delay + stop_need(speed, cbar, response)
        # what the assist keeps hazards from: the margin, or the footprint's front and
        # clearance (AssistParams.keep_out_ahead)
        keep_out = assist.keep_out_ahead
        margin_left = float(np.min(gap[:-1], initial=np.inf)) - keep_out
        margin_left = min(margin_left, float(gap[-1]) - keep_out - need)
        worst = min(worst, margin_left)
    if worst <= 0.0:
        return SoundClassification(False, f'appears with {worst:.3f} m too little room for the '
                                   'detection window and the stop', max_closing, cbar, worst,
                                   window_max)
    return SoundClassification(True, 'within cbar and detected in time', max_closing, cbar,
                               worst, window_max)


def run_case(case: dict[str, Any]) -> dict[str, Any]:
    """Classify and run one case offline; return its result row."""
    scenario = parse_scenario(case)
    config = LoopConfig.from_config(scenario)
    old = classify(scenario, config)
    verdict = classify_sound(scenario, config)
    record = run_offline(scenario, config)
    summary = summarize(scenario, record, config.assist, 'offline')
    min_gap, contact_speed = contact_figures(record)
    error, age = _sensing_figures(scenario, record, config)
    overread = reading_overread(scenario, record, config)
    within_delta = overread <= config.assist.range_error_bound
    description = case['description']
    reason = verdict.reason if within_delta or not verdict.feasible else \
        f'reads up to {overread:.3f} m beyond the truth, more than delta ' \
        f'{config.assist.range_error_bound:.3f} m'
    return {'id': int(case['name'].rsplit('-', 1)[1]),
            'feasible': verdict.feasible and within_delta, 'reason': reason,
            'feasible_within_sensing': verdict.feasible,
            'reading_overread_m': overread, 'within_delta': within_delta,
            'family': description.split('family ')[1].split(',')[0],
            'input_limit_feasible': old.feasible,
            'input_limit_reason': old.reason,
            'chair': 'limited' if config.whill.acceleration_limit > 0 or
            config.whill.actuation_delay > 0 else 'ideal',
            'closing_speed_bound': verdict.closing_speed_bound,
            'detection_gap_m': verdict.min_detection_gap,
            'detection_window_s': verdict.detection_window_s,
            'first_intervention_s': summary['first_intervention_s'],
            'standoff_m': summary['standoff_m'], 'over_braking_s': summary['over_braking_s'],
            'attendant_lag_m': summary['attendant_lag_m'],
            'min_body_clearance_m': summary['min_body_clearance_m'],
            'max_reverse_mps': summary['max_reverse_mps'],
            'obstacle': description.split('obstacle ')[1],
            'scene': description.split('scene ')[1].split(',')[0],
            'mounting_error': description.endswith('mounting error'),
            'false_intervention_fraction': false_intervention_fraction(scenario, record,
                                                                       config),
            'max_closing_speed': old.max_closing_speed,
            'max_closing_acceleration': old.max_closing_acceleration,
            'observer_lag': old.observer_lag, 'within_sensing': old.within_sensing,
            'camera_rate_hz': scenario.camera.rate_hz, 'latency_s': scenario.camera.latency,
            'reverse_speed': config.assist.reverse_limit_pct * WHILL_GAIN_MPS_PER_PCT,
            'min_h': summary['min_h'], 'violations': summary['violations'],
            'min_gap_m': min_gap, 'contact_speed_mps': contact_speed,
            'margin': config.assist.keep_out_ahead,
            'clearance_loss_m': max(0.0, config.assist.keep_out_ahead - min_gap),
            'failsafe_fraction': summary['failsafe_fraction'],
            'estimate_error_max': error, 'range_age_max_s': age,
            'sensing_bound_m': error * age,
            'input_limit_violations': summary['input_limit_violations']}


def contact_figures(record: dict[str, FloatArray]) -> tuple[float, float | None]:
    """Return (the smallest gap [m], the closing speed at contact [m/s] or None).

    The gap is taken up to the first contact and not below 0: the 1-D simulation lets a
    hazard pass through the chair, and the first sample after the contact lies up to one
    sample interval (<= 11 ms) times the closing speed beyond it (0-10 mm in the campaign),
    a figure of the sampling, not of the run. The closing speed at that sample (chair
    velocity minus obstacle velocity) tells how hard the contact was.
    """
    t, gap = record['truth_t'], record['truth_x_o'] - record['truth_x']
    finite = np.isfinite(gap)
    contact = np.flatnonzero(finite & (gap <= 0.0))
    if not contact.size:
        return (float(np.min(gap[finite])) if finite.any() else math.inf), None
    k = int(contact[0])
    before = max(k - 1, 0)
    obstacle_speed = (record['truth_x_o'][k] - record['truth_x_o'][before]) / \
        max(t[k] - t[before], 1e-9)
    closing = float(record['truth_v'][k] - obstacle_speed) if np.isfinite(obstacle_speed) \
        else float(record['truth_v'][k])
    return 0.0, closing


def false_intervention_fraction(scenario: Scenario, record: dict[str, Any],
                                config: LoopConfig) -> float:
    """Return the fraction of command samples that are false interventions.

    A sample is a false intervention when the command is more than INTERVENTION_PCT below u_h
    while the same ISCSf filter (4.83)-(4.85), given the true range and closing velocity, would
    not take it that far down: no hazard is within the distance the filter needs. Fail-safe
    stops (stale or missing sensing, the startup floor fit) count: the rider feels them alike.
    """
    t = record['cmd_t']
    if not t.size:
        return 0.0
    u_h, total = record['cmd_u_h'], record['cmd_total']
    _velocity, ideal = closed_loop.ideal_command(scenario, record, config.assist,
                                                 config.depth.corridor_half_width)
    intervened = total < u_h - INTERVENTION_PCT
    needed = ideal < u_h - INTERVENTION_PCT
    return float(np.mean(intervened & ~needed))


def reading_overread(scenario: Scenario, record: dict[str, Any], config: LoopConfig) -> float:
    """Return the most the assist's view read beyond the truth over the run [m] (A2).

    Per delivered frame, what the assist takes as clear ahead at the capture t_c: the nearer of
    the range and the floor seen free (SeenFreeMemory's end less the travel bound; docs/BOUND.md:
    the claim holds for a hazard the range reads within delta or that lies beyond the floor
    seen free), against the true gap x_o(t_c) - x(t_c). -Inf (too close) reads nothing beyond;
    NaN tells nothing (the fail-safe's); +Inf with a hazard within the sensor's range is a miss
    (inf). Up to the first contact (the 1-D hazard then passes through the chair). The proof's
    assumption (A2) is this <= delta (range_error_bound); the campaign checks it per case
    rather than assuming it (issue 22, finding 9).
    """
    stamps = record.get('frame_t', np.zeros(0))
    gap = record['truth_x_o'] - record['truth_x']
    contact = np.flatnonzero(np.isfinite(gap) & (gap <= 0.0))
    if contact.size:                   # the 1-D hazard passes through the chair after it
        stamps = stamps[stamps < record['truth_t'][contact[0]]]
    if not stamps.size:
        return 0.0
    depth = config.depth
    truth = scenario.nearest_hazard(stamps, depth.corridor_half_width) - \
        np.interp(stamps, record['truth_t'], record['truth_x'])
    seen = np.minimum(record['frame_range'], record['frame_free'])[:stamps.size]
    sensor_range = depth.max_range - depth.camera_to_front
    with np.errstate(invalid='ignore'):
        over = np.where(np.isposinf(seen), np.where(truth < sensor_range, np.inf, -np.inf),
                        seen - truth)
    over = over[~np.isnan(over) & np.isfinite(truth)]
    return float(np.max(over)) if over.size else 0.0


def _sensing_figures(scenario: Scenario, record: dict[str, Any],
                     config: LoopConfig) -> tuple[float, float]:
    """Return the run's largest velocity-estimate error [m/s] and range age [s].

    The error is |z2 - dx_o/dt| over the converged estimates (eq. 4.69 against the truth); the
    age is the longest time the assist held one range: the largest gap between frames (rate,
    dropout) plus the camera latency and one assist period. Their product bounds how far the
    chair can enter the margin on a stale range taken with a wrong closing speed.
    """
    stamps = record['sensing_t']
    if stamps.size < 2:
        return 0.0, 0.0
    with np.errstate(invalid='ignore'):
        truth = (scenario.nearest_hazard(stamps + 1e-4) -
                 scenario.nearest_hazard(stamps - 1e-4)) / 2e-4
    usable = ((record['sensing_converged'] > 0.5) & np.isfinite(truth)
              & np.isfinite(record['sensing_z2']))
    error = float(np.max(np.abs(record['sensing_z2'][usable] - truth[usable]))) \
        if usable.any() else 0.0
    age = float(np.max(np.diff(stamps))) + scenario.camera.latency + 1.0 / config.assist.rate
    return error, age


def _run_indexed(args: tuple[int, int] | tuple[int, int, dict[str, dict[str, Any]]]
                 ) -> dict[str, Any]:
    case_id, seed = args[0], args[1]
    overrides = args[2] if len(args) > 2 else {}
    try:
        return run_case(case_with(case_id, seed, overrides))
    except Exception as error:  # noqa: BLE001 - one broken case must not end the campaign
        return {'id': case_id, 'error': f'{type(error).__name__}: {error}'}


def _run_batch(jobs: list[tuple[int, int, dict[str, dict[str, Any]]]]) -> list[dict[str, Any]]:
    """Run a batch of cases (one dask task: fewer, larger tasks keep the scheduler cheap)."""
    return [_run_indexed(job) for job in jobs]


#: Cases per dask task.
BATCH_SIZE = 20


def run_campaign(n: int, seed: int, workers: int | None = None,
                 scheduler: str | None = None,
                 overrides: dict[str, dict[str, Any]] | None = None,
                 journal: Journal | None = None) -> list[dict[str, Any]]:
    """Run cases 0..n-1 of the campaign; return the rows by id.

    On dask.distributed: the cluster at scheduler (an address, e.g. tcp://host:8786), else a
    LocalCluster of `workers` single-threaded processes (default: one per core); workers=1
    without a scheduler runs in this process. overrides ({node: {param: value}}, a --params
    file) go on top of every case's own parameters. A case depends only on (seed, id), so the
    rows are the same however the cases are spread. journal: the finished batches, kept and
    skipped (eval/jobs.py; campaign_key names what it must have been written with).
    """
    jobs = [(k, seed, overrides or {}) for k in range(n)]
    return run_jobs(_run_batch, jobs, BATCH_SIZE, workers, scheduler, journal)


def campaign_key(seed: int, overrides: dict[str, dict[str, Any]] | None) -> dict[str, Any]:
    """Return what a 1-D campaign's rows depend on besides the case id (a Journal's key)."""
    return {'campaign': '1d', 'seed': seed, 'overrides': overrides or {}}


def _median(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(known)) if known else None


def _group(rows: list[dict[str, Any]], feasible_key: str = 'feasible') -> dict[str, Any]:
    """Return the safety and comfort figures of a group of rows, split by feasible_key."""
    ok = [r for r in rows if r[feasible_key]]
    bad = [r for r in rows if not r[feasible_key]]
    return {
        'cases': len(rows), 'feasible': len(ok),
        'violations': sum(1 for r in ok if r['violations'] > 0),
        'violation_samples': sum(r['violations'] for r in ok),
        'min_h': min((r['min_h'] for r in ok), default=math.inf),
        'min_gap_m': min((r['min_gap_m'] for r in ok), default=math.inf),
        'min_gap_minus_margin_m': min((r['min_gap_m'] - r['margin'] for r in ok),
                                      default=math.inf),
        # the WHILL Model CR's front to the hazard (the same body in every mode)
        'min_body_clearance_m': min((r['min_body_clearance_m'] for r in ok),
                                    default=math.inf),
        'body_contact': sum(1 for r in ok if r['min_body_clearance_m'] <= 0.0),
        'worst_clearance_loss_m': max((r['clearance_loss_m'] for r in ok), default=0.0),
        'infeasible': len(bad),
        'infeasible_violations': sum(1 for r in bad if r['violations'] > 0),
        'infeasible_worst_clearance_loss_m': max((r['clearance_loss_m'] for r in bad),
                                                 default=0.0),
        'infeasible_contact': sum(1 for r in bad if r['min_gap_m'] <= 0.0),
        'median_over_braking_s': _median([r.get('over_braking_s') for r in rows]),
        'median_first_intervention_s': _median([r.get('first_intervention_s') for r in rows]),
        'median_standoff_m': _median([r.get('standoff_m') for r in rows]),
        'false_interventions': float(np.mean([r['false_intervention_fraction'] for r in rows]))
        if rows else 0.0,
    }


def report(rows: list[dict[str, Any]], n: int, seed: int, worst: int = 10) -> dict[str, Any]:
    """Return campaign.json's content from the rows.

    The classes are those of the sound classifier (classify_sound); the input-limit classes
    of the earlier campaigns (classify) are kept as a column for comparison.
    """
    errors = [r for r in rows if 'error' in r]
    rows = [r for r in rows if 'error' not in r]
    feasible = [r for r in rows if r['feasible']]
    infeasible = [r for r in rows if not r['feasible']]
    ordered = sorted(feasible, key=lambda r: r['min_h'])[:worst]
    comfort = {'median_over_braking_s': _median([r['over_braking_s'] for r in rows]),
               'median_first_intervention_s': _median([r['first_intervention_s']
                                                       for r in rows]),
               'median_standoff_m': _median([r['standoff_m'] for r in rows]),
               'median_attendant_lag_m': _median([r['attendant_lag_m'] for r in rows])}
    for name, group in (('feasible', feasible), ('infeasible', infeasible)):
        for key in ('over_braking_s', 'first_intervention_s', 'standoff_m', 'attendant_lag_m'):
            comfort[f'{name}_median_{key}'] = _median([r[key] for r in group])
    return {
        'n': n, 'seed': seed, 'classifier': 'sound (issue 13)',
        'feasible': _group(feasible) | {'cases': len(feasible)},
        'infeasible': {'cases': len(infeasible),
                       'violations': sum(1 for r in infeasible if r['violations'] > 0),
                       'worst_clearance_loss_m': max((r['clearance_loss_m'] for r in infeasible),
                                                     default=0.0),
                       'contact': sum(1 for r in infeasible if r['min_gap_m'] <= 0.0),
                       'max_contact_speed_mps': max(
                           (r['contact_speed_mps'] for r in infeasible
                            if r.get('contact_speed_mps') is not None), default=None),
                       'median_contact_speed_mps': _median(
                           [r.get('contact_speed_mps') for r in infeasible])},
        'input_limit_classes': _group(rows, 'input_limit_feasible'),
        'chairs': {kind: _group([r for r in rows if r['chair'] == kind])
                   for kind in ('ideal', 'limited')},
        'mounting_error': _group([r for r in rows if r.get('mounting_error')]),
        'scenes': {kind: _group([r for r in rows if r.get('scene') == kind])
                   for kind, _ in SCENE_DRAWS},
        'families': {kind: _group([r for r in rows if r.get('family') == kind])
                     for kind in ('none', *FAMILIES)},
        'beyond_delta': {
            'cases': sum(1 for r in rows if not r['within_delta']),
            'feasible_within_sensing': sum(1 for r in rows if not r['within_delta']
                                           and r['feasible_within_sensing']),
            'violating': sum(1 for r in rows if not r['within_delta'] and r['violations'] > 0),
            'max_overread_m': max((r['reading_overread_m'] for r in rows), default=0.0),
            'max_overread_within_delta_m': max((r['reading_overread_m'] for r in rows
                                                if r['within_delta']), default=0.0)},
        'comfort': comfort,
        'false_interventions': {
            'feasible': _group(feasible)['false_interventions'],
            'infeasible': _group(infeasible)['false_interventions'],
            'all': _group(rows)['false_interventions']},
        'input_limit_violations': sum(r['input_limit_violations'] for r in rows),
        'max_assist_reverse_mps': max((r['max_reverse_mps'] for r in rows), default=0.0),
        'errors': [{'id': r['id'], 'error': r['error']} for r in errors],
        'worst': [{'id': r['id'], 'seed': seed, 'min_h': r['min_h'], 'obstacle': r['obstacle']}
                  for r in ordered],
    }


def table(result: dict[str, Any]) -> str:
    """Return the campaign's summary table (text)."""
    feasible, infeasible = result['feasible'], result['infeasible']
    old = result['input_limit_classes']
    comfort = result['comfort']

    def fmt(value: float | None, unit: str) -> str:
        return 'n/a' if value is None else f'{value:.3f} {unit}'
    lines = [
        f'campaign n={result["n"]} seed={result["seed"]} (classes: {result["classifier"]})',
        f'{"class":<22} {"cases":>6} {"violating":>9}  figure',
        f'{"feasible":<22} {feasible["cases"]:>6} {feasible["violations"]:>9}  '
        f'min_h = {feasible["min_h"]:.4f} m, worst clearance loss = '
        f'{feasible["worst_clearance_loss_m"]:.4f} m, min gap = {feasible["min_gap_m"]:.3f} m, '
        f'body {feasible["min_body_clearance_m"]:.3f} m ({feasible["body_contact"]} in contact)',
        f'{"infeasible":<22} {infeasible["cases"]:>6} {infeasible["violations"]:>9}  '
        f'worst clearance loss = {infeasible["worst_clearance_loss_m"]:.3f} m, contact in '
        f'{infeasible["contact"]} (closing speed at contact: median '
        f'{fmt(infeasible["median_contact_speed_mps"], "m/s")}, max '
        f'{fmt(infeasible["max_contact_speed_mps"], "m/s")})',
    ]
    for kind, group in result['chairs'].items():
        lines.append(f'{"  chair " + kind:<22} {group["cases"]:>6} {group["violations"]:>9}  '
                     f'feasible {group["feasible"]}, min_h = {group["min_h"]:.4f} m')
    lines += [
        f'{"input-limit classes":<22} {old["cases"]:>6} {old["violations"]:>9}  '
        f'(earlier classifier: feasible {old["feasible"]}, min_h = {old["min_h"]:.4f} m)',
        f'mounting error: {result["mounting_error"]["cases"]} cases, feasible '
        f'{result["mounting_error"]["feasible"]}, violating '
        f'{result["mounting_error"]["violations"]}, min_h = '
        f'{result["mounting_error"]["min_h"]:.4f} m',
        'comfort (medians over all cases): over-braking '
        f'{fmt(comfort["median_over_braking_s"], "s")}, first intervention '
        f'{fmt(comfort["median_first_intervention_s"], "s")}, standoff '
        f'{fmt(comfort["median_standoff_m"], "m")}, attendant lag '
        f'{fmt(comfort["median_attendant_lag_m"], "m")} (feasible '
        f'{fmt(comfort["feasible_median_attendant_lag_m"], "m")})',
        'false interventions (fraction of time): ' + ', '.join(
            f'{k} {100 * v:.2f} %' for k, v in result['false_interventions'].items()),
        'by family: ' + ', '.join(
            f'{k} {v["cases"]} cases / feasible {v["feasible"]} / {v["violations"]} violating '
            f'feasible / min_h {v["min_h"]:.4f} m / false {100 * v["false_interventions"]:.2f} %'
            for k, v in result['families'].items()),
        f'reading beyond delta (A2 fails): {result["beyond_delta"]["cases"]} cases, '
        f'{result["beyond_delta"]["feasible_within_sensing"]} of them otherwise feasible, '
        f'{result["beyond_delta"]["violating"]} violating; largest over-read '
        f'{result["beyond_delta"]["max_overread_m"]:.3f} m (within delta: '
        f'{result["beyond_delta"]["max_overread_within_delta_m"]:.4f} m)',
        'by scene: ' + ', '.join(
            f'{k} {v["cases"]} cases / {v["violations"]} violating feasible / false '
            f'{100 * v["false_interventions"]:.2f} %' for k, v in result['scenes'].items()),
        f'input limit violations (samples): {result["input_limit_violations"]}; fastest '
        f'reverse of the assist {result["max_assist_reverse_mps"]:.3f} m/s',
        f'cases that failed to run: {len(result["errors"])}',
    ]
    return '\n'.join(lines)


def write_campaign(out: Path, rows: list[dict[str, Any]], result: dict[str, Any]) -> None:
    """Write DIR/campaign.json, DIR/cases.json (one row a case) and DIR/campaign.png."""
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / 'campaign.json', result)
    write_json(out / 'cases.json', {'cases': rows})
    rows = [r for r in rows if 'error' not in r]
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    classes = (('feasible', 'tab:blue', lambda r: r['feasible']),
               ('infeasible', 'tab:red', lambda r: not r['feasible']))
    for label, colour, member in classes:
        sel = [r for r in rows if member(r) and math.isfinite(r['min_h'])]
        ratio = [max(r['max_closing_speed'], 0.0) / max(r['closing_speed_bound'], 1e-6)
                 for r in sel]
        ax.scatter(ratio, [r['min_gap_m'] - r['margin'] for r in sel], s=6, c=colour,
                   alpha=0.6, label=f'{label} ({len(sel)})')
    ax.axhline(0.0, color='k', lw=1)
    ax.axvline(1.0, color='k', lw=1, ls='--')
    ax.set_yscale('symlog', linthresh=0.05)          # centimetres near 0, metres beyond
    ax.set_xlabel('peak closing speed / closing_speed_bound [-]')
    ax.set_ylabel('min (x_o - x) - margin [m]')
    ax.set_title(f'campaign n={result["n"]} seed={result["seed"]}: feasible cases with a '
                 f'violation: {result["feasible"]["violations"]}', fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'campaign.png', dpi=110)
    plt.close(fig)


def case_with(case_id: int, seed: int,
              overrides: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """Return case case_id of seed with a --params file's {node: {param: value}} on top."""
    case = generate_case(case_id, seed)
    if overrides:
        params = case.setdefault('params', {})
        for node, values in overrides.items():
            params.setdefault(node, {}).update(values)
    return case


def case_yaml(case_id: int, seed: int,
              overrides: dict[str, dict[str, Any]] | None = None) -> str:
    """Return case case_id of seed as scenario YAML (runnable with `zcbf-assist sim`).

    overrides: the campaign's --params, written into the case's params so the file runs
    what the campaign ran.
    """
    text: str = yaml.safe_dump(case_with(case_id, seed, overrides), sort_keys=False, width=99)
    return text


def replay_case(case_id: int, seed: int, out: Path,
                overrides: dict[str, dict[str, Any]] | None = None
                ) -> tuple[Path, dict[str, Any]]:
    """Write a campaign case as scenario YAML into out and rerun it offline, with plots.

    overrides: the campaign's --params (without them a footprint campaign's case was
    replayed in the corridor mode). Returns the YAML's path and the run's summary (with
    its feasibility class).
    """
    out.mkdir(parents=True, exist_ok=True)
    path = out / f'case-{seed}-{case_id}.yaml'
    path.write_text(case_yaml(case_id, seed, overrides))
    scenario = load_scenario(path)
    config = closed_loop.LoopConfig.from_config(scenario)
    verdict = classify_sound(scenario, config)
    record = closed_loop.run_offline(scenario, config)
    summary = closed_loop.summarize(scenario, record, config.assist, 'offline')
    summary['feasible'] = verdict.feasible
    summary['classification'] = verdict.reason
    closed_loop.write_outputs(out, scenario, record, summary)
    return path, summary
