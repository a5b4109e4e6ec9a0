# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The unicycle chair in a 2-D world, through the depth pipeline, in three assist modes.

Issue 14 items 3-4. Each camera frame (rate_hz) is rendered from the chair's pose
(sim/world2d.py), decoded by the depth node's DepthProcessor and HazardScanner exactly as
depth_node does, and the assist steps at 100 Hz on the newest frame:

* `scan`: every finite bearing of hazard_scan is a hazard point, fixed in the world and kept
  by HazardMemory while out of view (the chair's motion since the frame is known from
  odometry; moving hazards are not tracked yet), and TwoInputAssist (core/unicycle.py)
  filters (v, omega);
* `corridor`: the 1-D filter (4.83)-(4.85) on obstacle_range, predicted over its age by the
  chair's own travel, the turn passed through (today's assist_node);
* `zone-stop`: the rider's command stopped when hazard points of the newest scan enter a stop
  polygon and scaled when they enter a slowdown polygon, as Nav2's collision monitor does
  (its tutorial's polygons and ratio, below; its sources' latest data, no memory), for
  comparison.

The chair follows (v, omega) at once (eq. 4.76 and a turn rate); the true clearance is the
distance from the look-ahead point (the camera) to the nearest face or drop-off edge.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta
from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import MOVING_OBSTACLE_SPEED, WATCHDOG_HOLD, AssistParams
from zcbf_assist.core.scan import HazardScanner
from zcbf_assist.core.tracks import HazardTracker
from zcbf_assist.core.unicycle import HazardMemory, ScanAssist, TwoInputAssist, unicycle_step
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairAssist
from zcbf_assist.output import write_json
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.world2d import World, WorldCamera, true_clearance

FloatArray = NDArray[np.float64]

#: Assist modes of the 2-D loop.
MODES = ('scan', 'corridor', 'zone-stop')
#: Nav2 collision monitor's tutorial zones in the base frame [m] (docs.nav2.org, "Using
#: Collision Monitor"): stop within x in [0, 0.4], |y| <= 0.3; slow down to 30 % within
#: x in [0, 0.6], |y| <= 0.4 (ours: from the look-ahead point, where the camera is); both
#: trigger on 4 points or more (min_points).
ZONE_STOP = (0.0, 0.4, 0.3)
ZONE_SLOW = (0.0, 0.6, 0.4)
ZONE_SLOWDOWN_RATIO = 0.3
ZONE_MIN_POINTS = 4
#: Step of the assist and of the chair's integration [s].
STEP_S = 0.01
#: A command this far below the rider's, on either axis, is a change [m/s, rad/s]: 2 % of
#: full scale.
CHANGED_V = 0.02 * 1.25
CHANGED_OMEGA = 0.02 * 0.8


@dataclass(frozen=True)
class Scenario2D:
    """A 2-D scenario: world, start pose, the rider's (v, omega)(t), and the pass line.

    joystick(t) -> (v [m/s], omega [rad/s]); passed when the look-ahead point's x exceeds
    pass_x [m] or its y exceeds pass_y [m] (None: no such line).
    """

    name: str
    world: World
    duration: float
    joystick: Callable[[float], tuple[float, float]]
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pass_x: float | None = None
    pass_y: float | None = None
    margin: float = 0.3
    camera_rate_hz: float = 30.0
    description: str = ''


#: The shipped assist's parameters (the 2-D loop's defaults that the node has too).
_SHIPPED = AssistParams()


@dataclass(frozen=True)
class Loop2DConfig:
    """The chair, camera and assist of the 2-D loop (defaults: the shipped assist's)."""

    lookahead: float = _SHIPPED.camera_ahead          # m from the drive axle to the camera
    width: int = 212
    height: int = 120
    noise: bool = True
    seed: int = 0
    eta1: float = _SHIPPED.eta1
    gamma: float = _SHIPPED.gamma
    error_weight: float = _SHIPPED.docking_error_weight   # still hazards
    max_reverse: float = _SHIPPED.max_assist_reverse
    # the longest time a scan-mode command is held [s] (the node's, >= this loop's STEP_S):
    # the conditions relaxed toward the nearest point's (TwoInputAssist.held_conditions)
    command_hold: float = WATCHDOG_HOLD / _SHIPPED.rate
    memory_s: float = _SHIPPED.hazard_memory_time      # HazardMemory: hazards out of view
    memory_near_s: float = _SHIPPED.hazard_memory_time  # ... and below it (nearer than its floor)
    track: bool = True                # moving hazards tracked (core/tracks.py), as the node
    moving_error_weight: float = _SHIPPED.estimate_error_weight   # their kappa
    # the measurement-robust bound per hazard (ScanAssist; AssistParams with
    # robust_range_bound: range_error_bound, closing_speed_bound); 0 and 0: the design alone
    range_error_bound: float = _SHIPPED.range_error_bound
    closing_speed: float = _SHIPPED.closing_speed_bound
    depth: DepthParams = field(default_factory=DepthParams)
    # the depth step's close hold follows the chair's motion (odometry, core/close_hold.py)
    odometry_hold: bool = True


def _in_box(points: FloatArray, box: tuple[float, float, float]) -> int:
    near, far, half = box
    return int(np.count_nonzero((points[:, 0] >= near) & (points[:, 0] <= far)
                                & (np.abs(points[:, 1]) <= half)))


def run_2d(scenario: Scenario2D, mode: str, config: Loop2DConfig | None = None
           ) -> dict[str, Any]:
    """Run the scenario in a mode; return the record (arrays) and its summary."""
    if mode not in MODES:
        raise ParameterError('mode', f'must be one of {MODES}, got {mode!r}')
    cfg = config or Loop2DConfig()
    camera = SimulatedD435i(SimCameraParams(width=cfg.width, height=cfg.height,
                                            noise=cfg.noise, seed=cfg.seed,
                                            camera_height=cfg.depth.camera_height))
    fx, fy, cx, cy = camera.params.intrinsics
    processor = DepthProcessor(cfg.depth)
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, cfg.width, cfg.height))
    scanner = HazardScanner()
    eye = WorldCamera(camera, cfg.lookahead)
    alpha, beta = QuadraticClassK(cfg.eta1, 0.0), ReciprocalBeta(cfg.gamma)
    two = TwoInputAssist(alpha=alpha, beta=beta, error_weight=cfg.error_weight,
                         lookahead=cfg.lookahead, max_reverse=cfg.max_reverse,
                         command_hold=cfg.command_hold)
    one = WheelchairAssist(barrier=two.barrier, alpha=alpha, beta=beta,
                           estimate_error_weight=cfg.error_weight)
    pose = scenario.start
    memory = HazardMemory(cfg.memory_s, cfg.memory_near_s)
    scan_assist = ScanAssist(two, memory, HazardTracker() if cfg.track else None,
                             cfg.moving_error_weight, MOVING_OBSTACLE_SPEED,
                             cfg.range_error_bound, cfg.closing_speed)
    corridor_range, corridor_pose = math.inf, pose
    frame_period = 1.0 / scenario.camera_rate_hz
    next_frame = 0.0
    steps = int(round(scenario.duration / STEP_S))
    v = omega = 0.0
    rows: dict[str, list[float]] = {k: [] for k in (
        't', 'x', 'y', 'theta', 'v', 'omega', 'v_h', 'omega_h', 'clearance', 'feasible')}
    for k in range(steps + 1):
        t = k * STEP_S
        if t + 1e-9 >= next_frame:
            next_frame += frame_period
            raw = RawDepth(eye.render(scenario.world, pose, t), 0.001)
            if cfg.odometry_hold:            # depth_node's odometry: the chair's own pose
                processor.on_odom(t, pose[0], pose[1], pose[2], v, omega)
            reading = processor.process_raw(raw, t)
            corridor_range, corridor_pose = reading.value, pose
            scan = scanner.scan(processor, raw)
            if scan is not None:
                bearing = scan.angle_min + scan.angle_increment * np.arange(scan.ranges.size)
                scan_assist.add_scan(t, pose, bearing, scan.ranges, scan.range_min,
                                     scan.range_max, scanner.view_near)
        v_h, omega_h = scenario.joystick(t)
        feasible = 1.0
        if mode == 'scan':
            command = scan_assist.command(pose, v_h, omega_h, t)
            v, omega, feasible = command.v, command.omega, float(command.feasible)
        elif mode == 'corridor':
            travelled = (pose[0] - corridor_pose[0]) * math.cos(corridor_pose[2]) + \
                (pose[1] - corridor_pose[1]) * math.sin(corridor_pose[2])
            if math.isnan(corridor_range):
                v = 0.0
            else:
                r = max(corridor_range - travelled, 0.0) if math.isfinite(corridor_range) \
                    else corridor_range
                if r == -math.inf:
                    r = 0.0
                out = one.evaluate_one(r, 0.0, v_h / WHILL_GAIN_MPS_PER_PCT)
                v = max(float(out.total) * WHILL_GAIN_MPS_PER_PCT, min(v_h, -cfg.max_reverse))
            omega = omega_h
        else:
            ahead = memory.newest_points(pose) - np.array([cfg.lookahead, 0.0])
            if _in_box(ahead, ZONE_STOP) >= ZONE_MIN_POINTS:
                v, omega = 0.0, 0.0
            elif _in_box(ahead, ZONE_SLOW) >= ZONE_MIN_POINTS:
                v, omega = ZONE_SLOWDOWN_RATIO * v_h, ZONE_SLOWDOWN_RATIO * omega_h
            else:
                v, omega = v_h, omega_h
        eye_x = pose[0] + cfg.lookahead * math.cos(pose[2])
        eye_y = pose[1] + cfg.lookahead * math.sin(pose[2])
        for key, value in (('t', t), ('x', pose[0]), ('y', pose[1]), ('theta', pose[2]),
                           ('v', v), ('omega', omega), ('v_h', v_h), ('omega_h', omega_h),
                           ('clearance', true_clearance(scenario.world, (eye_x, eye_y), t,
                                                        (cfg.depth.corridor_min_height,
                                                         cfg.depth.corridor_max_height))),
                           ('feasible', feasible)):
            rows[key].append(value)
        pose = unicycle_step(pose, v, omega, STEP_S)
    record = {k: np.asarray(v, float) for k, v in rows.items()}
    return {'record': record, 'summary': summarize_2d(scenario, mode, record, cfg)}


def summarize_2d(scenario: Scenario2D, mode: str, record: dict[str, FloatArray],
                 config: Loop2DConfig) -> dict[str, Any]:
    """Return min clearance beyond the margin, violations, full stops, changes and passing."""
    clearance = record['clearance'] - scenario.margin
    asks = (np.abs(record['v_h']) > 0.05) | (np.abs(record['omega_h']) > 0.05)
    still = (np.abs(record['v']) < 0.01) & (np.abs(record['omega']) < 0.01)
    stopped = asks & still
    stops = int(np.count_nonzero(np.diff(stopped.astype(int)) == 1) + int(stopped[0]))
    changed = (np.abs(record['v'] - record['v_h']) > CHANGED_V) | \
        (np.abs(record['omega'] - record['omega_h']) > CHANGED_OMEGA)
    passed = None
    eye_x = record['x'] + config.lookahead * np.cos(record['theta'])
    eye_y = record['y'] + config.lookahead * np.sin(record['theta'])
    for line, coordinate in ((scenario.pass_x, eye_x), (scenario.pass_y, eye_y)):
        if line is not None:
            beyond = np.flatnonzero(coordinate >= line)
            passed = float(record['t'][beyond[0]]) if beyond.size else None
    # backwards the rider did not ask for [m]: the assist's own retreats
    unasked = (record['v'] < 0.0) & (record['v_h'] >= 0.0)
    reverse = float(np.sum(-record['v'][unasked]) * STEP_S)
    return {'scenario': scenario.name, 'mode': mode, 'margin_m': scenario.margin,
            'reverse_m': reverse, 'min_v_m_s': float(np.min(record['v'])),
            'min_clearance_m': float(np.min(clearance)),
            'violations': int(np.count_nonzero(clearance <= 0.0)),
            'full_stops': stops, 'changed_fraction': float(np.mean(changed)),
            'pass_time_s': passed, 'infeasible_steps': int(np.count_nonzero(
                record['feasible'] < 0.5))}


def write_2d(out_dir: Path, scenario: Scenario2D, runs: dict[str, dict[str, Any]]) -> None:
    """Write out_dir/summary.json ({mode: summary}) and world.png (the paths and the world)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / 'summary.json', {mode: run['summary'] for mode, run in runs.items()})
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, (ax, speed) = plt.subplots(1, 2, figsize=(11, 4.5))
    for face in scenario.world.faces_at(0.0):
        if abs(face.x0) < 5.9 or abs(face.x1) < 5.9:          # the room's walls left out
            ax.plot([face.x0, face.x1], [face.y0, face.y1], 'k', lw=2)
    for mover in scenario.world.movers:
        path = np.array([mover.centre(t) for t in np.linspace(0, scenario.duration, 50)])
        ax.plot(path[:, 0], path[:, 1], 'm:', label='person (centre)')
    for mode, run in runs.items():
        rec = run['record']
        eye_x = rec['x'] + 0.5 * np.cos(rec['theta'])
        eye_y = rec['y'] + 0.5 * np.sin(rec['theta'])
        ax.plot(eye_x, eye_y, label=f'{mode}: look-ahead point')
        speed.plot(rec['t'], rec['v'], label=f'{mode}: v')
    speed.plot(runs[next(iter(runs))]['record']['t'],
               runs[next(iter(runs))]['record']['v_h'], 'k--', label="rider's v")
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.legend(fontsize=7)
    ax.set_title(f'{scenario.name}: {scenario.description}', fontsize=9)
    speed.set_xlabel('t [s]')
    speed.set_ylabel('v [m/s]')
    speed.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / 'world.png', dpi=110)
    plt.close(fig)


__all__ = ['Loop2DConfig', 'MODES', 'Scenario2D', 'run_2d', 'summarize_2d', 'write_2d']
