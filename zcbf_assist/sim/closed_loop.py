# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The closed loop of a scenario, offline: the node logic driven in bag-time order, no DDS.

Events (camera frames at the scenario rate, joystick at 50 Hz, odometry and the assist timer at
their node rates) are processed in time order; each event calls the same core logic the live
node calls with the same message content. Deterministic for a given scenario and config.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field, replace
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.assist_command import AssistCommand
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import DepthParams, RangeReading
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.observer_logic import Estimate, ObserverParams
from zcbf_assist.core.recent import recent_max
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairBarrier
from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams
from zcbf_assist.output import write_json
from zcbf_assist.params import NODES, build, load_node_params
from zcbf_assist.sim.camera import (
    Box,
    SimCameraParams,
    SimulatedD435i,
    board_box,
    person_boxes,
    pole_box,
)
from zcbf_assist.sim.graph import GraphLogic, GraphOutputs, GraphRecorder, from_ns, to_ns
from zcbf_assist.sim.scenario import NODE_NAMES, Scenario, ScenarioError

FloatArray = NDArray[np.float64]
JOYSTICK_RATE_HZ = 50.0


@dataclass(frozen=True)
class LoopConfig:
    """Node parameters of one closed-loop run (defaults: config/*.yaml)."""

    depth: DepthParams
    observer: ObserverParams
    assist: AssistParams
    whill: WhillSimParams

    @classmethod
    def from_config(cls, scenario: Scenario | None = None) -> LoopConfig:
        """Load config/*.yaml; a scenario's params, observer.z0 and wheelchair.x0 apply on top.

        Raises:
            ScenarioError: a params override is invalid (the message names params.NODE.KEY).
        """
        loaded = {node: load_node_params(node) for node in NODE_NAMES}
        if scenario is not None:
            told = scenario.camera.configured_mounting or scenario.camera.mounting
            if told is not None:
                loaded['depth_node'] = replace(loaded['depth_node'], camera_height=told.height,
                                               camera_pitch=told.pitch, camera_roll=told.roll)
            for node, values in scenario.params.items():
                try:
                    loaded[node] = build(NODES[node], values, loaded[node])
                except ParameterError as error:
                    raise ScenarioError(f'params.{node}.{error.name}: {error.problem}') \
                        from None
            observer = loaded['observer_node']
            if scenario.observer_z0 is not None:
                observer = replace(observer, initial_state=scenario.observer_z0)
            loaded['observer_node'] = observer
            loaded['whill_sim_node'] = replace(loaded['whill_sim_node'], x0=scenario.x0)
        return cls(loaded['depth_node'], loaded['observer_node'], loaded['assist_node'],
                   loaded['whill_sim_node'])


def node_overrides(scenario: Scenario, node: str) -> dict[str, Any]:
    """Return the parameter overrides {ros_name: value} a scenario gives node (ros mode).

    The depth node is told camera.configured_mounting (else camera.mounting); the scenario's
    params (and a --params file merged into them) go on top, as in LoopConfig.from_config.
    """
    out: dict[str, Any] = {}
    told = scenario.camera.configured_mounting or scenario.camera.mounting
    if node == 'depth_node' and told is not None:
        out.update(camera_height=told.height, camera_pitch=told.pitch, camera_roll=told.roll)
    out.update(scenario.params.get(node, {}))
    return out


def camera_for(scenario: Scenario, depth: DepthParams | None = None) -> SimulatedD435i:
    """Return the simulated D435i of a scenario at its true mounting.

    camera.mounting, else the mounting of depth (default: config/depth.yaml's): what the node
    is told (LoopConfig.from_config) may differ, the scene is rendered as it really is.
    """
    spec = scenario.camera
    true = spec.mounting
    if true is None:
        default = (depth or load_node_params('depth_node')).mounting
        height, pitch, roll = default.height, default.pitch, default.roll
    else:
        height, pitch, roll = true.height, true.pitch, true.roll
    return SimulatedD435i(SimCameraParams(
        width=spec.width, height=spec.height, camera_height=height, camera_pitch=pitch,
        camera_roll=roll, noise=spec.noise, noise_scale=spec.noise_scale,
        depth_scale=spec.depth_scale, seed=spec.seed))


def render_scene(camera: SimulatedD435i, scenario: Scenario, t: float,
                 chair_x: float) -> NDArray[np.uint16]:
    """Return the depth frame [mm] of the scenario's scene at t [s], chair at chair_x [m]."""
    x_o = float(scenario.obstacle(t))
    if not scenario.scene:
        return camera.render(x_o - chair_x)
    p = camera.params
    boxes: list[Box] = [board_box(x_o - chair_x, p.obstacle_width, p.obstacle_height)]
    dropoff, depth, dark = math.inf, 0.2, False
    for item in scenario.scene:
        forward = float(item.x(t)) - chair_x
        s = item.sizes
        if item.kind == 'dropoff':
            if forward < dropoff:
                dropoff, depth, dark = forward, s['depth'], item.dark
        elif item.kind == 'step':
            # its face, and the raised ground beyond
            boxes.append(Box(forward, -10.0, 10.0, 0.0, s['height']))
            if forward < dropoff:
                dropoff, depth, dark = forward, -s['height'], False
        elif item.kind == 'pole':
            boxes.append(pole_box(forward, s['diameter'], s['lateral'], s['height']))
        elif item.kind == 'board':
            boxes.append(board_box(forward, s['width'], s['height'], s['lateral']))
        else:
            boxes += person_boxes(forward, s['leg_width'], s['leg_gap'], s['trunk_bottom'],
                                  s['trunk_top'], s['lateral'])
    return camera.render_boxes(boxes, None, dropoff, depth, dark)


def capture_frame(camera: SimulatedD435i, scenario: Scenario, t: float, chair_x: float,
                  dropout: np.random.Generator) -> NDArray[np.uint16] | None:
    """Return the frame [mm] the simulated camera delivers for a capture at t [s], or None.

    None: the frame is lost (camera.dropout, drawn from `dropout`, or inside a blackout); a
    frame inside a covered interval is all zero (no depth). The offline loop and the ROS-mode
    sim driver both capture through here.
    """
    if dropout.random() < scenario.camera.dropout or scenario.camera.blacked_out(t):
        return None
    frame = render_scene(camera, scenario, t, chair_x)
    if scenario.camera.covered_at(t):
        return np.zeros_like(frame)
    return frame


@dataclass
class Record:
    """Signals of one run (lists during the run, arrays after)."""

    data: dict[str, list[float]] = field(default_factory=dict)

    def add(self, **values: float) -> None:
        """Append one sample of each named signal."""
        for key, value in values.items():
            self.data.setdefault(key, []).append(float(value))

    def arrays(self) -> dict[str, FloatArray]:
        """Return the signals as arrays."""
        return {k: np.asarray(v, dtype=float) for k, v in self.data.items()}


def run_offline(scenario: Scenario, config: LoopConfig | None = None,
                recorder: GraphRecorder | None = None) -> dict[str, FloatArray]:
    """Simulate the scenario through the node logic; return the recorded signals.

    With a recorder, every input and output message is also written to its bag.
    """
    config = config or LoopConfig.from_config(scenario)
    camera = camera_for(scenario)
    width, height = scenario.camera.width, scenario.camera.height
    truth, sensing, commands = Record(), Record(), Record()
    last_range: list[float] = [math.nan]

    def on_range(stamp: float, reading: RangeReading) -> None:
        last_range[0] = reading.value
        if recorder:
            recorder.range(stamp, reading)

    def on_estimate(stamp: float, estimate: Estimate) -> None:
        sensing.add(t=stamp, range=last_range[0], z1=estimate.position, z2=estimate.velocity,
                    converged=estimate.converged)
        if recorder:
            recorder.estimate(stamp, estimate)

    chair = WhillSimLogic(config.whill)

    def on_command(now: float, cmd: AssistCommand) -> None:
        chair.on_joy(now, [cmd.turn, cmd.total / 100.0])
        commands.add(t=now, total=cmd.total, u_h=cmd.u_h, u=cmd.u, h=cmd.h,
                     intervening=cmd.intervening, failsafe=cmd.failsafe)
        if recorder:
            recorder.command(now, cmd)

    graph = GraphLogic(config.depth, config.observer, config.assist,
                       GraphOutputs(on_range=on_range, on_estimate=on_estimate,
                                    on_command=on_command,
                                    on_scan=recorder.scan if recorder else None))
    fx, fy, cx, cy = camera.params.intrinsics
    graph.camera_info([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], width, height)
    if recorder:
        recorder.camera_info(0.0, width, height, fx, fy, cx, cy)
    frames = Record()

    def deliver(stamp: float, frame: NDArray[np.uint16], now: float) -> None:
        reading = graph.depth_image(stamp, '16UC1', width, height, 2 * width, 0,
                                    frame.tobytes(), now=now)
        if reading is None:
            return
        # what the assist takes as clear ahead at the capture: the range, and the floor seen
        # free (SeenFreeMemory: its end less the travel bound at the capture)
        assist = graph.assist
        free = assist.free.distance(assist.motion.position(stamp)) if assist.free.received \
            else math.inf
        frames.add(t=stamp, range=reading.value, free=free)

    dropout = np.random.default_rng(scenario.camera.seed + 1)
    latency = scenario.camera.latency
    periods = {'camera': 1.0 / scenario.camera.rate_hz, 'joy': 1.0 / JOYSTICK_RATE_HZ,
               'odom': 1.0 / config.whill.rate, 'assist': 1.0 / config.assist.rate}
    order = {'camera': 0, 'deliver': 0, 'joy': 1, 'odom': 2, 'assist': 3}
    events: list[tuple[float, int, str]] = []
    for kind, period in periods.items():
        for k in range(int(math.floor(scenario.duration / period)) + 1):
            # times on the nanosecond grid, so that a recorded bag replays bit-identically
            events.append((from_ns(to_ns(k * period)), order[kind], kind))
    if latency > 0.0:
        events += [(from_ns(to_ns(t + latency)), order['deliver'], 'deliver')
                   for t, _, kind in list(events) if kind == 'camera']
    events = sorted(e for e in events if e[0] <= scenario.duration)
    # the scenario's signals on every event time, in one vectorised evaluation each
    times = np.array([e[0] for e in events])
    obstacle_at = dict(zip(times.tolist(), scenario.nearest_hazard(
        times, config.depth.corridor_half_width).tolist()))
    joy_times = times[[e[2] == 'joy' for e in events]]
    joystick_at = dict(zip(joy_times.tolist(), scenario.joystick(joy_times).tolist()))
    in_flight: deque[tuple[float, NDArray[np.uint16] | None]] = deque()
    last_time = 0.0
    for now, _, kind in events:
        x_o = obstacle_at[now]
        if now > last_time or not truth.data:
            chair.step(now, now - last_time)
            last_time = now
            truth.add(t=now, x=chair.position, x_o=x_o, v=chair.velocity)
        if kind == 'camera':
            if recorder:
                recorder.truth(now, x_o)
            frame = capture_frame(camera, scenario, now, chair.position, dropout)
            if frame is None:
                if latency > 0.0:
                    in_flight.append((now, None))
                continue
            if latency > 0.0:
                in_flight.append((now, frame))
                continue
            if recorder:
                recorder.image(now, frame)
            deliver(now, frame, now)
        elif kind == 'deliver':
            stamp, delayed = in_flight.popleft()
            if delayed is None:
                continue
            if recorder:
                recorder.image(stamp, delayed)
            deliver(stamp, delayed, now)
        elif kind == 'joy':
            # sensor_msgs/Joy axes are float32, as a live joystick delivers them
            axes = [0.0, float(np.float32(joystick_at[now] / 100.0))]
            if recorder:
                recorder.joy(now, axes)
            graph.joy(now, axes, [])
        elif kind == 'odom':
            if recorder:
                recorder.odom(now, chair.position, chair.velocity)
            graph.odom(now, chair.position, chair.velocity)
        else:
            graph.watchdog(now)
    result = {f'truth_{k}': v for k, v in truth.arrays().items()}
    result.update({f'sensing_{k}': v for k, v in sensing.arrays().items()})
    result.update({f'cmd_{k}': v for k, v in commands.arrays().items()})
    result.update({f'frame_{k}': v for k, v in frames.arrays().items()})
    return result


#: A command this many percentage points below a reference is below it (interventions,
#: over-braking).
BELOW_PCT = 2.0
#: The chair rests below this speed [m/s]; an obstacle is still below it.
REST_SPEED = 0.01
#: How long the chair must rest to count as resting [s].
REST_TIME_S = 1.0
#: A command reverses sign when it goes from more than this forward to more than this
#: backward or back [%] (1 % = 12.5 mm/s): the docking equilibrium's jitter around 0 is not.
FLIP_BAND_PCT = 1.0


#: The careful attendant's clearance [m]: the reference of attendant_lag_m keeps the body's
#: front this far from a hazard (the default footprint_clearance), in every mode.
ATTENDANT_CLEARANCE_M = 0.05


def attendant_path(scenario: Scenario, record: dict[str, FloatArray],
                   body_front_ahead: float) -> FloatArray:
    """Return a careful attendant's chair position [m] at the truth times (issue 23 item 6).

    The one reference every mode is measured against: the rider's u_h followed at once
    (eq. 4.76: WHILL_GAIN_MPS_PER_PCT), except that the body's front (body_front_ahead [m]
    ahead of the camera) never comes nearer than ATTENDANT_CLEARANCE_M to the nearest hazard
    in the path (Scenario.nearest_hazard: obstacles, scene items, drop-off edges): the
    attendant stops dead at that line, and steps back as fast as an approaching obstacle
    moves it. A chair that starts nearer stays put until the rider reverses. Perfect
    sensing and unlimited braking: what no assist can beat, the same for every mode.
    """
    tt, x_true = record['truth_t'], record['truth_x']
    cmd_t, u_h = record['cmd_t'], record['cmd_u_h']
    held = np.searchsorted(cmd_t, tt, side='right') - 1
    v = np.where(held >= 0, u_h[np.maximum(held, 0)], 0.0) * WHILL_GAIN_MPS_PER_PCT
    with np.errstate(invalid='ignore'):
        hazard = np.asarray(scenario.nearest_hazard(tt), float)
    stop = np.where(np.isfinite(hazard), hazard - body_front_ahead - ATTENDANT_CLEARANCE_M,
                    np.inf)
    x = np.empty_like(tt)
    if not tt.size:
        return x
    x[0] = x_true[0]
    for k in range(1, tt.size):
        moved = x[k - 1] + v[k - 1] * (tt[k] - tt[k - 1])
        if stop[k] >= x[k - 1]:
            limit = stop[k]
        else:                     # inside the line: back only as far as the line came back
            came = stop[k - 1] - stop[k] if np.isfinite(stop[k - 1]) else 0.0
            limit = x[k - 1] - max(came, 0.0)
        x[k] = min(moved, limit)
    return x


def command_sign_flips(total: FloatArray, band: float = FLIP_BAND_PCT) -> int:
    """Return how often the command [%] reverses between +band and -band (issue 22)."""
    signs = np.where(total > band, 1, np.where(total < -band, -1, 0))
    signs = signs[signs != 0]
    return int(np.count_nonzero(np.diff(signs) != 0))


def ideal_command(scenario: Scenario, record: dict[str, FloatArray], assist: AssistParams,
                  half_width: float | None = None) -> tuple[FloatArray, FloatArray]:
    """Return (true velocity dx_o/dt [m/s], the filter's total [%]) at the command times.

    The filter (4.83)-(4.85) with the run's parameters, given the true range and the true
    obstacle velocity: what the assist would command with perfect sensing. Its margin is
    AssistParams.keep_out_ahead (with a footprint in the scan mode: the body's front and
    clearance ahead of the camera).
    """
    t = record['cmd_t']
    x = np.interp(t, record['truth_t'], record['truth_x'])
    with np.errstate(invalid='ignore'):
        x_o = scenario.nearest_hazard(t, half_width)
        velocity = (scenario.nearest_hazard(t + 1e-4, half_width) -
                    scenario.nearest_hazard(t - 1e-4, half_width)) / 2e-4
    velocity = np.where(np.isfinite(velocity), velocity, 0.0)
    weights = assist.error_weights(recent_max(t, np.abs(velocity), assist.docking_still_time))
    # a drop-off is not docked at (AssistLogic: it cannot be followed to the camera's minimum)
    edges = [item.x(t) for item in scenario.scene if item.kind == 'dropoff']
    if edges:
        with np.errstate(invalid='ignore'):
            at_edge = np.min(np.asarray(edges, float), axis=0) <= x_o
        weights = np.where(at_edge, assist.estimate_error_weight, weights)
    # the same filter on what the assist keeps hazards from: the camera's margin, or the
    # footprint's front and clearance (keep_out_ahead), so the footprint is not judged
    # against a point that stops 0.04 m short of it
    controller = replace(assist, margin=assist.keep_out_ahead).controller()
    ideal = controller.evaluate(x_o - x, velocity, record['cmd_u_h'], weights)
    return velocity, np.maximum(np.asarray(ideal.total, float),
                                np.minimum(record['cmd_u_h'], -assist.reverse_limit_pct))


def comfort_figures(scenario: Scenario, record: dict[str, FloatArray],
                    assist: AssistParams) -> dict[str, float | None]:
    """Return first_intervention_s, standoff_m and over_braking_s of a run.

    first_intervention_s: first command the filter (not a fail-safe) takes more than BELOW_PCT
    below u_h (null: never).
    standoff_m: gap - margin at the end of the last rest in front of an obstacle (chair and
    obstacle slower than REST_SPEED for REST_TIME_S, u_h > 0, the obstacle within the depth
    range, no fail-safe); null if the chair never rests so.
    over_braking_s: time the command is more than BELOW_PCT below ideal_command (the mode's
    own filter on the true range: it measures the sensing's cost, not the mode's design).
    attendant_lag_m: the mean distance [m] between the chair and attendant_path, the one
    reference of every mode (how far from where a careful attendant would have it), and
    attendant_final_m: the attendant's last position [m].
    """
    t, u_h, total = record['cmd_t'], record['cmd_u_h'], record['cmd_total']
    if not t.size:
        return {'first_intervention_s': None, 'standoff_m': None, 'over_braking_s': 0.0,
                'attendant_lag_m': None, 'attendant_final_m': None}
    failsafe = record['cmd_failsafe'] > 0.5
    below = np.flatnonzero((total < u_h - BELOW_PCT) & ~failsafe)
    velocity, ideal = ideal_command(scenario, record, assist)
    hold = np.diff(np.append(t, t[-1]))
    over = float(np.sum(hold[total < ideal - BELOW_PCT]))
    tt = record['truth_t']
    gap = record['truth_x_o'] - record['truth_x']
    with np.errstate(invalid='ignore'):
        still = (np.abs(np.interp(tt, t, velocity)) < REST_SPEED) & np.isfinite(gap)
    in_range = gap <= DepthParams().max_range
    resting = (np.abs(record['truth_v']) < REST_SPEED) & still & in_range & \
        (np.interp(tt, t, u_h) > 0.0) & (np.interp(tt, t, failsafe.astype(float)) == 0.0)
    standoff = None
    end = len(tt)
    while end > 0:
        idx = np.flatnonzero(resting[:end])
        if not idx.size:
            break
        last = int(idx[-1])
        first = last
        while first > 0 and resting[first - 1]:
            first -= 1
        if tt[last] - tt[first] >= REST_TIME_S:
            standoff = float(gap[last] - assist.keep_out_ahead)
            break
        end = first
    attendant = attendant_path(scenario, record, assist.body_front_ahead)
    return {'first_intervention_s': float(t[below[0]]) if below.size else None,
            'standoff_m': standoff, 'over_braking_s': over,
            'attendant_lag_m': float(np.mean(np.abs(attendant - record['truth_x']))),
            'attendant_final_m': float(attendant[-1])}


def summarize(scenario: Scenario, record: dict[str, FloatArray], assist: AssistParams,
              mode: str) -> dict[str, Any]:
    """Return the run's summary: safety, input limits, intervention and fail-safe figures.

    min_h, violations and min_clearance_m are of what the assist keeps hazards from
    (AssistParams.keep_out_ahead: the margin, or with a footprint in the scan mode the
    body's front and footprint_clearance), so a footprint run is judged on its own safe set,
    not on a camera margin it does not use (keep_out_m).
    """
    keep_out = assist.keep_out_ahead
    barrier = WheelchairBarrier(keep_out, assist.curvature, assist.simplified_barrier)
    t = record['truth_t']
    gap = record['truth_x_o'] - record['truth_x']
    visible = np.isfinite(gap)
    h_true = np.where(visible, barrier.value(np.where(visible, gap, 1.0)), np.inf)
    k_min = int(np.argmin(h_true)) if visible.any() else 0
    total = record['cmd_total']
    failsafe = record['cmd_failsafe'] > 0.5
    # the filter's own interventions: fail-safe ramps and input saturation are not the filter
    intervening = (record['cmd_intervening'] > 0.5) & ~failsafe
    cmd_t = record['cmd_t']
    events = int(np.count_nonzero(np.diff(failsafe.astype(int)) == 1) + int(failsafe[0]))
    return {
        'scenario': scenario.name, 'mode': mode, 'duration_s': scenario.duration,
        'margin_m': assist.margin, 'keep_out_m': keep_out,
        'input_limit_pct': assist.input_limit,
        'samples': int(total.size),
        # what the chair needs of the command stream: no long silence (the WHILL driver holds
        # the last command), from the first command on
        'max_command_gap_s': float(np.max(np.diff(cmd_t))) if cmd_t.size > 1 else math.inf,
        'command_gap_p99_s': float(np.percentile(np.diff(cmd_t), 99)) if cmd_t.size > 1
        else math.inf,
        'first_command_s': float(cmd_t[0]) if cmd_t.size else math.inf,
        'min_h': float(h_true[k_min]) if visible.any() else math.inf,
        't_min_h': float(t[k_min]) if visible.any() else math.nan,
        # the body's front to the hazard (the footprint's, else the WHILL Model CR's, with the
        # camera camera_ahead ahead of the axle): the same chair in every mode [m]
        'min_body_clearance_m': float(np.min(gap[visible]) - assist.body_front_ahead)
        if visible.any() else math.inf,
        'body_contact_samples': int(np.count_nonzero(
            gap[visible] - assist.body_front_ahead <= 0.0)),
        'min_clearance_m': float(np.min(gap[visible]) - keep_out) if visible.any()
        else math.inf,
        'violations': int(np.count_nonzero(h_true <= 0.0)),
        'max_abs_total_input_pct': float(np.max(np.abs(total))),
        'input_limit_violations': int(np.count_nonzero(np.abs(total) > assist.input_limit)),
        'intervention_fraction': float(np.mean(intervening)),
        'failsafe_events': events,
        'failsafe_fraction': float(np.mean(failsafe)),
        'final_position_m': float(record['truth_x'][-1]),
        # how fast the assist itself backed the chair off (the rider's own reverse excluded)
        'max_reverse_mps': float(max(-np.min(total, where=total < np.minimum(
            record['cmd_u_h'], 0.0) - 1e-9, initial=0.0), 0.0)) * WHILL_GAIN_MPS_PER_PCT,
        # forward-backward reversals of the command beyond FLIP_BAND_PCT (chatter)
        'command_sign_flips': command_sign_flips(total),
        **comfort_figures(scenario, record, assist),
    }


def verdict(scenario: Scenario, summary: dict[str, Any]) -> tuple[bool, str]:
    """Return whether the run met the scenario's expect section, and one line that says so."""
    expect = scenario.expect
    problems = []
    if expect.safe and summary['violations']:
        problems.append(f'{summary["violations"]} samples inside the margin (expected safe)')
    if expect.safe is False and not summary['violations']:
        problems.append('no violation although the scenario is infeasible')
    if expect.intervenes is not None and (summary['intervention_fraction'] > 0) != \
            expect.intervenes:
        problems.append(f'intervened: {summary["intervention_fraction"] > 0}, expected '
                        f'{expect.intervenes}')
    if expect.failsafe is not None and (summary['failsafe_events'] > 0) != expect.failsafe:
        problems.append(f'fail-safe: {summary["failsafe_events"] > 0}, expected '
                        f'{expect.failsafe}')
    if expect.min_clearance_m_at_least is not None and \
            summary['min_clearance_m'] < expect.min_clearance_m_at_least:
        problems.append(f'min clearance {summary["min_clearance_m"]:.3f} m < '
                        f'{expect.min_clearance_m_at_least} m')
    if summary['input_limit_violations']:
        problems.append(f'{summary["input_limit_violations"]} commands beyond the input limit')
    head = f'{scenario.name} ({summary["mode"]})'
    if problems:
        return False, f'FAIL {head}: ' + '; '.join(problems)
    return True, (f'PASS {head}: {summary["violations"]} violations, min clearance '
                  f'{summary["min_clearance_m"]:.3f} m beyond the {summary["keep_out_m"]:g} m '
                  'margin, as the scenario expects')


def write_outputs(out_dir: Path, scenario: Scenario, record: dict[str, FloatArray],
                  summary: dict[str, Any]) -> None:
    """Write summary.json and the Figs. 4.9-4.11 panels of the run (closed_loop.png)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / 'summary.json', summary)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(8, 8.4), sharex=True)
    t = record['truth_t']
    ax[0].plot(t, record['truth_x'], label='wheelchair x')
    ax[0].plot(t, record['truth_x_o'], 'k', label='obstacle x_o (truth)')
    margin, limit = summary['keep_out_m'], summary['input_limit_pct']
    ax[0].plot(t, record['truth_x_o'] - margin, 'r--',
               label=f'safe boundary x_o - keep-out ({margin:g} m)')
    ax[0].set_ylabel('position [m]')
    ts = record['sensing_t']
    with np.errstate(invalid='ignore'):
        xo_dot = (scenario.nearest_hazard(t + 1e-4) - scenario.nearest_hazard(t - 1e-4)) / 2e-4
    ax[1].plot(t, np.where(np.isfinite(xo_dot), xo_dot, np.nan), 'k', label='true dx_o/dt')
    ax[1].plot(ts, record['sensing_z2'], label='observer estimate z2 (4.69)')
    ax[1].set_ylabel('velocity [m/s]')
    ax[1].set_ylim(-2.0, 2.0)
    tc = record['cmd_t']
    ax[2].plot(tc, record['cmd_u'], label='u (assist)')
    ax[2].plot(tc, record['cmd_u_h'], 'k:', label='u_h (joystick)')
    ax[2].plot(tc, record['cmd_total'], '--', label='u + u_h (to WHILL)')
    fs = record['cmd_failsafe'] > 0.5
    if fs.any():
        ax[2].fill_between(tc, -limit, limit, where=fs, color='orange', alpha=0.2,
                           label='fail-safe')
    for sign in (1, -1):
        ax[2].axhline(sign * limit, color='r', lw=1.0, ls='--',
                      label=f'input limit +-{limit:g} %' if sign > 0 else None)
    ax[2].set_ylabel('input [%]')
    ax[2].set_xlabel('t [s]')
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc='best')
    fig.suptitle(f'{scenario.name} ({summary["mode"]}): min clearance (x_o - x) - margin = '
                 f'{summary["min_clearance_m"]:.3f} m, violations {summary["violations"]}',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out_dir / 'closed_loop.png', dpi=110)
    plt.close(fig)
