# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D worlds through the nodes' own logic: GraphLogic, as assist_node runs it.

sim/closed_loop_2d.py drives the filters alone (DepthProcessor, HazardScanner, ScanAssist or
the 1-D filter (4.83)-(4.85) on the corridor range, with the obstacle taken as still). This
module drives the whole graph as the live nodes run it (sim/graph.py: depth_node's
DepthProcessor and HazardScanner with odometry, the observer (4.69), AssistLogic with every
fail-safe, the range bound and the seen-free rule) in the same worlds, so a 2-D figure of
these modes is what assist_node commands:

* camera frames at the scenario's rate, rendered from the chair's pose, delivered as
  16UC1 images (sensor_msgs/Image content) at their capture time;
* /whill/odom every step (100 Hz: pose and twist), the rider's Joy at JOYSTICK_RATE_HZ
  (axes[axis_linear] = v_h / 1.25 m/s, axes[axis_angular] = omega_h / turn_rate_full_scale),
  the assist's watchdog every step;
* the chair follows the newest command at once (eq. 4.76 and turn x turn_rate_full_scale),
  as the 2-D loop's chair does.

Modes: `node-corridor` (assist_node's default) and `node-scan` (mode: scan).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistCommand, AssistParams
from zcbf_assist.core.observer_logic import ObserverParams
from zcbf_assist.core.unicycle import FULL_SPEED_MPS, unicycle_step
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.closed_loop import JOYSTICK_RATE_HZ
from zcbf_assist.sim.closed_loop_2d import STEP_S, Loop2DConfig, Scenario2D, summarize_2d
from zcbf_assist.sim.graph import GraphLogic, GraphOutputs
from zcbf_assist.sim.world2d import WorldCamera, true_clearance

#: The node-logic modes and the assist_node mode each runs.
NODE_MODES = {'node-corridor': 'corridor', 'node-scan': 'scan'}
#: What a command's reason starts with when the seen-free rule limits it (AssistLogic).
SEEN_FREE_NOTE = 'seen-free floor ends'


def run_2d_node(scenario: Scenario2D, mode: str, config: Loop2DConfig | None = None,
                assist: AssistParams | None = None) -> dict[str, Any]:
    """Run the scenario through GraphLogic in a node mode; return the record and summary.

    config: the camera (width, height, noise, seed) and the depth parameters; the assist's
    parameters are assist (default: the shipped ones) with mode set by `mode`. The summary
    is summarize_2d's plus failsafe_s (time with a fail-safe command) and seen_free_s (time
    the seen-free rule limited the command) [s].
    """
    if mode not in NODE_MODES:
        raise ParameterError('mode', f'must be one of {tuple(NODE_MODES)}, got {mode!r}')
    cfg = config or Loop2DConfig()
    params = dataclasses.replace(assist or AssistParams(), mode=NODE_MODES[mode])
    camera = SimulatedD435i(SimCameraParams(width=cfg.width, height=cfg.height,
                                            noise=cfg.noise, seed=cfg.seed,
                                            camera_height=cfg.depth.camera_height))
    commands: list[AssistCommand] = []     # every command the assist publishes, in order
    graph = GraphLogic(cfg.depth, ObserverParams(), params,
                       GraphOutputs(on_command=lambda _now, cmd: commands.append(cmd)))
    fx, fy, cx, cy = camera.params.intrinsics
    graph.camera_info([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], cfg.width, cfg.height)
    eye = WorldCamera(camera, params.camera_ahead)
    frame_period, joy_period = 1.0 / scenario.camera_rate_hz, 1.0 / JOYSTICK_RATE_HZ
    next_frame = next_joy = 0.0
    pose, v, omega = scenario.start, 0.0, 0.0
    command: AssistCommand | None = None
    failsafe_steps = seen_free_steps = 0
    rows: dict[str, list[float]] = {k: [] for k in (
        't', 'x', 'y', 'theta', 'v', 'omega', 'v_h', 'omega_h', 'clearance', 'feasible')}
    heights = (cfg.depth.corridor_min_height, cfg.depth.corridor_max_height)
    for k in range(int(round(scenario.duration / STEP_S)) + 1):
        t = k * STEP_S
        graph.odom(t, pose[0], v, pose[1], pose[2], omega)
        if t + 1e-9 >= next_frame:
            next_frame += frame_period
            frame = eye.render(scenario.world, pose, t)
            graph.depth_image(t, '16UC1', cfg.width, cfg.height, 2 * cfg.width, 0,
                              frame.astype('<u2').tobytes())
        v_h, omega_h = scenario.joystick(t)
        if t + 1e-9 >= next_joy:
            next_joy += joy_period
            axes = [0.0, 0.0]
            axes[params.axis_angular] = float(np.float32(omega_h / params.turn_rate_full_scale))
            axes[params.axis_linear] = float(np.float32(v_h / FULL_SPEED_MPS))
            graph.joy(t, axes, [])
        graph.watchdog(t)
        # the newest command of this step (a range, a Joy or the watchdog stepped the assist)
        if commands:
            command = commands[-1]
            commands.clear()
        if command is not None:
            v = command.total * WHILL_GAIN_MPS_PER_PCT
            omega = command.turn * params.turn_rate_full_scale
            failsafe_steps += int(command.failsafe)
            seen_free_steps += int(SEEN_FREE_NOTE in command.reason)
        eye_x = pose[0] + params.camera_ahead * math.cos(pose[2])
        eye_y = pose[1] + params.camera_ahead * math.sin(pose[2])
        for key, value in (('t', t), ('x', pose[0]), ('y', pose[1]), ('theta', pose[2]),
                           ('v', v), ('omega', omega), ('v_h', v_h), ('omega_h', omega_h),
                           ('clearance', true_clearance(scenario.world, (eye_x, eye_y), t,
                                                        heights)),
                           ('feasible', 1.0)):
            rows[key].append(value)
        pose = unicycle_step(pose, v, omega, STEP_S)
    record = {key: np.asarray(values, float) for key, values in rows.items()}
    summary = summarize_2d(scenario, mode, record, cfg)
    summary['failsafe_s'] = failsafe_steps * STEP_S
    summary['seen_free_s'] = seen_free_steps * STEP_S
    return {'record': record, 'summary': summary}


__all__ = ['NODE_MODES', 'run_2d_node']
