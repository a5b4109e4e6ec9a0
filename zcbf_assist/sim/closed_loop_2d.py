# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The unicycle chair in a 2-D world, through the nodes' own logic, in three modes.

Issue 14 items 3-4, issue 23 item 1 (one assist, driven everywhere). The loop is a plant,
simulated sensors and message-level inputs around GraphLogic (sim/graph.py), which runs
depth_node's DepthProcessor and HazardScanner, the observer (4.69) and AssistLogic with every
fail-safe, the range bound and the seen-free rule, as the live nodes do:

* camera frames at the scenario's rate, rendered from the chair's pose (sim/world2d.py) and
  delivered as 16UC1 images (sensor_msgs/Image content) at their capture time;
* /whill/odom every step (100 Hz: pose and twist), the rider's Joy at JOYSTICK_RATE_HZ
  (axes[axis_linear] = v_h / 1.25 m/s, axes[axis_angular] = omega_h / turn_rate_full_scale),
  the assist's watchdog every step;
* the chair follows the newest command at once (eq. 4.76 and turn x turn_rate_full_scale);
* each step delivers, as a replay of its bag does: the frame, the Joy, the odometry, the
  watchdog; odometry starts one step before the camera and the joystick.

Modes: `scan` and `corridor` are assist_node's modes (AssistParams.mode); `zone-stop` is the
Nav2-style baseline (core/zone_stop.py) on the newest scan the scan-mode node holds, for
comparison. The true clearance is the distance from the look-ahead point (the camera) to the
nearest face or drop-off edge; the body clearance the distance from the chair's outline
(Loop2DConfig.chair_outline, the WHILL Model CR's by default) to it, whatever the assist
protects (AssistParams.footprint).
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.assist_command import AssistCommand
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.footprint import WHILL_FOOTPRINT, Footprint
from zcbf_assist.core.observer_logic import ObserverParams
from zcbf_assist.core.sources import DEFAULT_SOURCE, SourceScan, default_source
from zcbf_assist.core.unicycle import (
    FULL_SPEED_MPS,
    message_heading,
    mounted_pose,
    unicycle_step,
)
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.core.zone_stop import zone_stop_command
from zcbf_assist.output import write_json
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.closed_loop import JOYSTICK_RATE_HZ
from zcbf_assist.sim.graph import (
    DepthStage,
    GraphLogic,
    GraphOutputs,
    GraphRecorder,
    from_ns,
    source_scan,
    to_ns,
)
from zcbf_assist.sim.sensors2d import SimSource, render
from zcbf_assist.sim.world2d import World, WorldCamera, body_clearance, true_clearance

FloatArray = NDArray[np.float64]

#: Modes of the 2-D loop: assist_node's two and the zone-stop baseline.
MODES = ('scan', 'corridor', 'zone-stop')
#: Step of the loop (odometry, watchdog) and of the chair's integration [s].
STEP_S = 0.01
#: A command this far below the rider's, on either axis, is a change [m/s, rad/s]: 2 % of
#: full scale.
CHANGED_V = 0.02 * 1.25
CHANGED_OMEGA = 0.02 * 0.8
#: What a command's reason starts with when the seen-free rule limits it (AssistLogic).
SEEN_FREE_NOTE = 'seen-free floor ends'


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
    #: the chair's other observation sources (issue 25), and whether its front camera is
    #: there and until when it lives [s]
    sources: tuple[SimSource, ...] = ()
    camera_enabled: bool = True
    camera_dies_at: float = math.inf


@dataclass(frozen=True)
class Loop2DConfig:
    """The simulated camera, the nodes' parameters and the message-level inputs of a run.

    width, height [px], noise, seed: the simulated D435i; depth: depth_node's parameters;
    assist: assist_node's (its mode is set by the run's mode); depth_odometry: depth_node
    receives /whill/odom (False: started without it, its close hold as without odometry);
    chair_outline: the plant's body (Nav2's footprint string, core/footprint.py) whose
    clearance the record holds.
    """

    width: int = 212
    height: int = 120
    noise: bool = True
    seed: int = 0
    depth: DepthParams = field(default_factory=DepthParams)
    assist: AssistParams = field(default_factory=AssistParams)
    depth_odometry: bool = True
    chair_outline: str = WHILL_FOOTPRINT

    @property
    def lookahead(self) -> float:
        """Return the look-ahead point's distance ahead of the drive axle [m] (the camera)."""
        return self.assist.camera_ahead

    @classmethod
    def from_params_file(cls, path: str | Path | None, **fields: Any) -> Loop2DConfig:
        """Return the config with a ROS 2 params file's depth_node and assist_node sections.

        fields: other Loop2DConfig fields (seed, ...). None: the parameters' defaults.
        Raises ParameterError naming the file, node and key (params.load_params_file).
        """
        from zcbf_assist.core.depth import DepthParams
        from zcbf_assist.params import build, load_params_file

        config = cls(**fields)
        if path is None:
            return config
        loaded = load_params_file(Path(path))
        return dataclasses.replace(
            config, depth=build(DepthParams, loaded.get('depth_node', {}), config.depth),
            assist=build(AssistParams, loaded.get('assist_node', {}), config.assist))


def node_params_2d(config: Loop2DConfig, mode: str) -> AssistParams:
    """Return the assist_node parameters a run in mode uses (zone-stop: the scan mode's).

    Raises:
        ParameterError: mode is not one of MODES.
    """
    if mode not in MODES:
        raise ParameterError('mode', f'must be one of {MODES}, got {mode!r}')
    return dataclasses.replace(config.assist, mode='corridor' if mode == 'corridor' else 'scan')


def with_sources(params: AssistParams, scenario: Scenario2D) -> AssistParams:
    """Return params with the scenario's observation sources (issue 25), if it has any.

    The front camera (unless the scenario has none) is the source 'camera', depth_node's
    hazard_scan at camera_ahead timed out by sensor_timeout, as a node without
    observation_sources has it; the scenario's sources follow it.
    """
    if not scenario.sources and scenario.camera_enabled:
        return params
    listed = [(s.name, s.params) for s in scenario.sources]
    if scenario.camera_enabled:
        listed.insert(0, (DEFAULT_SOURCE, default_source(params.camera_ahead,
                                                         params.sensor_timeout)))
    return dataclasses.replace(params, observation_sources=[name for name, _ in listed],
                               sources=tuple(listed))


class _SourceRig:
    """The scenario's other sources: each one's renderer, rate, latency and death."""

    def __init__(self, scenario: Scenario2D, cfg: Loop2DConfig) -> None:
        self.scenario = scenario
        self.rng = np.random.default_rng(cfg.seed + 1)
        self.due = {s.name: STEP_S for s in scenario.sources}
        self.queue: list[tuple[float, float, str, SourceScan]] = []   # (deliver, stamp, ...)
        # a second depth camera (a rear one) has its own depth_node: its base frame faces
        # where the camera looks, the camera `x` ahead of the axle along it
        self.cameras: dict[str, tuple[DepthStage, WorldCamera]] = {}
        for sim in scenario.sources:
            if sim.params.type == 'depth_image':
                ahead = math.hypot(sim.params.x, sim.params.y)
                depth = dataclasses.replace(cfg.depth, camera_ahead=ahead)
                camera = SimulatedD435i(SimCameraParams(
                    width=cfg.width, height=cfg.height, noise=cfg.noise, seed=cfg.seed + 2,
                    camera_height=depth.camera_height))
                stage = DepthStage(depth, odometry=False)
                fx, fy, cx, cy = camera.params.intrinsics
                stage.camera_info([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], cfg.width,
                                  cfg.height)
                self.cameras[sim.name] = (stage, WorldCamera(camera, ahead))

    def step(self, t: float, pose: tuple[float, float, float], graph: GraphLogic) -> None:
        """Render what is due at t, deliver what has arrived by t."""
        for sim in self.scenario.sources:
            if t + 1e-9 < self.due[sim.name]:
                continue
            self.due[sim.name] += 1.0 / sim.rate_hz
            if t >= sim.dies_at:
                continue
            if sim.name in self.cameras:
                stage, eye = self.cameras[sim.name]
                # a chair facing where the camera looks, the camera `offset` ahead of it
                sx, sy, looking = mounted_pose(pose, sim.params.mounting)
                facing = (sx - eye.offset * math.cos(looking),
                          sy - eye.offset * math.sin(looking), looking)
                frame = eye.render(self.scenario.world, facing, t).astype('<u2')
                out = stage.image(t, '16UC1', frame.shape[1], frame.shape[0],
                                  2 * frame.shape[1], 0, frame.tobytes())
                if out.scan is None:
                    continue
                scan = source_scan(out.scan)
            else:
                scan = render(sim, self.scenario.world, pose, t, self.rng)
            self.queue.append((t + sim.latency, t, sim.name, scan))
        arrived = [item for item in self.queue if item[0] <= t + 1e-9]
        self.queue = [item for item in self.queue if item[0] > t + 1e-9]
        for _, stamp, name, scan in arrived:
            graph.source(t, stamp, name, scan)


def run_2d(scenario: Scenario2D, mode: str, config: Loop2DConfig | None = None,
           recorder: GraphRecorder | None = None) -> dict[str, Any]:
    """Run the scenario in a mode through GraphLogic; return the record and its summary.

    With a recorder (bag.format.BagRecorder) every input and output message is written as
    the live topics carry them, in the order a replay delivers them (depth, Joy, odometry,
    the watchdog), so `zcbf-assist replay` reproduces the run.

    The record holds per step t, the pose (x, y, theta), the chair's (v, omega), the rider's
    (v_h, omega_h), the true clearance and whether the scan filter found a feasible command.
    The summary is summarize_2d's plus failsafe_s (time with a fail-safe command) and
    seen_free_s (time the seen-free rule limited the command) [s].
    """
    cfg = config or Loop2DConfig()
    if recorder is not None and (scenario.sources or not scenario.camera_enabled):
        raise ParameterError('record', f'{scenario.name} has observation sources other than '
                             'the front camera: their messages are not bag topics yet, so its '
                             'bag would not replay what ran (docs/SOURCES.md)')
    params = with_sources(node_params_2d(cfg, mode), scenario)
    rig = _SourceRig(scenario, cfg)
    body = Footprint.parse(cfg.chair_outline, 'chair_outline')
    camera = SimulatedD435i(SimCameraParams(width=cfg.width, height=cfg.height,
                                            noise=cfg.noise, seed=cfg.seed,
                                            camera_height=cfg.depth.camera_height))
    commands: list[AssistCommand] = []     # every command the assist publishes, in order

    def on_command(now: float, cmd: AssistCommand) -> None:
        commands.append(cmd)
        if recorder:
            recorder.command(now, cmd)

    graph = GraphLogic(cfg.depth, ObserverParams(), params, GraphOutputs(
        on_command=on_command, on_range=recorder.range if recorder else None,
        on_scan=recorder.scan if recorder else None,
        on_estimate=recorder.estimate if recorder else None), depth_odometry=cfg.depth_odometry)
    fx, fy, cx, cy = camera.params.intrinsics
    graph.camera_info([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], cfg.width, cfg.height)
    if recorder:
        recorder.camera_info(0.0, cfg.width, cfg.height, fx, fy, cx, cy)
    eye = WorldCamera(camera, params.camera_ahead)
    frame_period, joy_period = 1.0 / scenario.camera_rate_hz, 1.0 / JOYSTICK_RATE_HZ
    # the chair's odometry runs before the camera and the joystick start (one step, 10 ms):
    # a frame or a Joy before any odometry would get the scan mode's and the corridor mode's
    # start-up fail-safe, which a chair switched on before the ride never shows
    next_frame = next_joy = STEP_S
    pose, v, omega = scenario.start, 0.0, 0.0
    v_h = omega_h = 0.0
    command: AssistCommand | None = None
    failsafe_steps = seen_free_steps = 0
    rows: dict[str, list[float]] = {k: [] for k in (
        't', 'x', 'y', 'theta', 'v', 'omega', 'v_h', 'omega_h', 'clearance', 'body_clearance',
        'feasible')}
    heights = (cfg.depth.corridor_min_height, cfg.depth.corridor_max_height)
    for k in range(int(round(scenario.duration / STEP_S)) + 1):
        t = from_ns(to_ns(k * STEP_S))       # the times a bag holds (int ns), as the replay
        if t + 1e-9 >= next_frame and scenario.camera_enabled and t < scenario.camera_dies_at:
            next_frame += frame_period
            frame = eye.render(scenario.world, pose, t)
            graph.depth_image(t, '16UC1', cfg.width, cfg.height, 2 * cfg.width, 0,
                              frame.astype('<u2').tobytes())
            if recorder:
                recorder.image(t, frame.astype('<u2'))
        if t + 1e-9 >= next_joy:
            next_joy += joy_period
            # the rider's command as the node gets it: held between Joy messages, none before
            # the first one (the record's v_h, omega_h)
            v_h, omega_h = scenario.joystick(t)
            axes = [0.0, 0.0]
            axes[params.axis_angular] = float(np.float32(omega_h / params.turn_rate_full_scale))
            axes[params.axis_linear] = float(np.float32(v_h / FULL_SPEED_MPS))
            graph.joy(t, axes, [])
            if recorder:
                recorder.joy(t, axes)
        # /whill/odom: the heading as its quaternion carries it (the replay reads that)
        graph.odom(t, pose[0], v, pose[1], message_heading(pose[2]), omega)
        if recorder:
            recorder.odom(t, pose[0], v, pose[1], pose[2], omega)
        rig.step(t, pose, graph)
        graph.watchdog(t)
        # the newest command of this step (a range, a Joy or the watchdog stepped the assist)
        if commands:
            command = commands[-1]
            commands.clear()
        feasible = 1.0
        if mode == 'zone-stop':
            ahead = graph.assist.scan.memory.newest_points(pose) - \
                np.array([params.camera_ahead, 0.0])
            v, omega = zone_stop_command(ahead, v_h, omega_h)
        elif command is not None:
            v = command.total * WHILL_GAIN_MPS_PER_PCT
            omega = command.turn * params.turn_rate_full_scale
            failsafe_steps += int(command.failsafe)
            seen_free_steps += int(SEEN_FREE_NOTE in command.reason)
            scan_command = graph.assist.scan_command
            feasible = float(scan_command is None or scan_command.feasible)
        eye_x = pose[0] + params.camera_ahead * math.cos(pose[2])
        eye_y = pose[1] + params.camera_ahead * math.sin(pose[2])
        for key, value in (('t', t), ('x', pose[0]), ('y', pose[1]), ('theta', pose[2]),
                           ('v', v), ('omega', omega), ('v_h', v_h), ('omega_h', omega_h),
                           ('clearance', true_clearance(scenario.world, (eye_x, eye_y), t,
                                                        heights)),
                           ('body_clearance', body_clearance(scenario.world, body.placed(pose),
                                                             t, heights)),
                           ('feasible', feasible)):
            rows[key].append(value)
        pose = unicycle_step(pose, v, omega, STEP_S)
    record = {key: np.asarray(values, float) for key, values in rows.items()}
    summary = summarize_2d(scenario, mode, record, cfg)
    summary['failsafe_s'] = failsafe_steps * STEP_S
    summary['seen_free_s'] = seen_free_steps * STEP_S
    return {'record': record, 'summary': summary}


def summarize_2d(scenario: Scenario2D, mode: str, record: dict[str, FloatArray],
                 config: Loop2DConfig) -> dict[str, Any]:
    """Return min clearance beyond the margin, violations, full stops, changes and passing.

    min_body_clearance_m: the body's least distance to a hazard [m]; body_contact_steps:
    steps with the body touching one (body clearance 0). full_stops: how often the chair came
    to rest (|v| < 0.01 m/s, |omega| < 0.01 rad/s) while the rider asked to move;
    stops_before_pass: those until the pass line was crossed.
    """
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
    # the full stops on the way to the pass line (all of them without one, or never passed):
    # resting at what lies beyond it is no stop in the passage
    ahead = stopped if passed is None else stopped[record['t'] <= passed]
    stops_before = int(np.count_nonzero(np.diff(ahead.astype(int)) == 1) + int(ahead[:1].any()))
    # backwards the rider did not ask for [m]: the assist's own retreats
    unasked = (record['v'] < 0.0) & (record['v_h'] >= 0.0)
    reverse = float(np.sum(-record['v'][unasked]) * STEP_S)
    return {'scenario': scenario.name, 'mode': mode, 'margin_m': scenario.margin,
            'reverse_m': reverse, 'min_v_m_s': float(np.min(record['v'])),
            'min_clearance_m': float(np.min(clearance)),
            'min_body_clearance_m': float(np.min(record['body_clearance'])),
            'body_contact_steps': int(np.count_nonzero(record['body_clearance'] <= 0.0)),
            'violations': int(np.count_nonzero(clearance <= 0.0)),
            'full_stops': stops, 'changed_fraction': float(np.mean(changed)),
            'pass_time_s': passed, 'stops_before_pass': stops_before,
            'infeasible_steps': int(np.count_nonzero(record['feasible'] < 0.5))}


def write_2d(out_dir: Path, scenario: Scenario2D, runs: dict[str, dict[str, Any]],
             config: Loop2DConfig | None = None) -> None:
    """Write out_dir/summary.json ({mode: summary}) and world.png.

    world.png: the world, the look-ahead point's path, the chair's outline every second
    (bold: where it came nearest to a hazard) and the speeds.
    """
    lookahead = (config or Loop2DConfig()).lookahead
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
    body = Footprint.parse((config or Loop2DConfig()).chair_outline, 'chair_outline')
    for mode, run in runs.items():
        rec = run['record']
        eye_x = rec['x'] + lookahead * np.cos(rec['theta'])
        eye_y = rec['y'] + lookahead * np.sin(rec['theta'])
        line, = ax.plot(eye_x, eye_y, label=f'{mode}: look-ahead point')
        # the body every second, and where it came nearest to a hazard
        shown = list(range(0, len(rec['t']), int(round(1.0 / STEP_S))))
        shown.append(int(np.argmin(rec['body_clearance'])))
        for k in shown:
            outline = body.placed((rec['x'][k], rec['y'][k], rec['theta'][k]))
            closed = np.vstack([outline, outline[:1]])
            ax.plot(closed[:, 0], closed[:, 1], color=line.get_color(),
                    lw=1.2 if k == shown[-1] else 0.4, alpha=0.9 if k == shown[-1] else 0.5)
        speed.plot(rec['t'], rec['v'], label=f'{mode}: v')
    speed.plot(runs[next(iter(runs))]['record']['t'],
               runs[next(iter(runs))]['record']['v_h'], 'k--', label="rider's v")
    # the chair's surroundings, not the whole room
    xs = np.concatenate([run['record']['x'] for run in runs.values()])
    ys = np.concatenate([run['record']['y'] for run in runs.values()])
    ax.set_xlim(float(np.min(xs)) - 1.0, float(np.max(xs)) + 1.5)
    ax.set_ylim(float(np.min(ys)) - 1.2, float(np.max(ys)) + 1.2)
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


__all__ = ['Loop2DConfig', 'MODES', 'Scenario2D', 'node_params_2d', 'run_2d', 'summarize_2d',
           'write_2d']
