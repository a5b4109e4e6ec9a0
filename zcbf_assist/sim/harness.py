# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A point-mass chair, an obstacle and the three nodes' logic, with the clocks a node has.

The harness of the safety-hardening tests and of `zcbf-assist faults --offline`: it calls the
core logic exactly as the nodes do (DepthProcessor, ObserverLogic, AssistLogic and the
ClockJumpDetector behind nodes.common.NodeClock), with message contents and both clocks:
monotonic (the assist's ages, wall-time mode) and ROS time (header stamps, the observer's
clock), so an adversary can step the ROS clock, stamp a frame in the future, delay or drop
frames, silence or jump the odometry, and switch the human input source.

Time runs in ticks of TICK_S; the camera at CAMERA_HZ, the joystick and odometry at 50 Hz and
the assist timer at 100 Hz. The chair follows eq. (4.76) instantly (v = total / 80 m/s). In
the scan mode (the default) the assist also takes depth_node's hazard_scan of each frame
(HazardScanner, as sim/graph.DepthStage) and the odometry pose, as assist_node does; the
corridor mode takes the range and the observer's estimate.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
import math

import numpy as np

from zcbf_assist.core.assist_command import AssistCommand
from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.clocks import ClockJumpDetector
from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, decode_depth_raw
from zcbf_assist.core.errors import UnknownNameError
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer_logic import ObserverLogic, ObserverParams
from zcbf_assist.core.scan import HazardScanner
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.graph import source_scan

TICK_S = 0.01
CAMERA_EVERY = 3          # 33.3 Hz
INPUT_EVERY = 2           # 50 Hz joystick and odometry


@dataclass
class Adversary:
    """What goes wrong, set between steps (all off by default)."""

    drop_frames: bool = False        # camera delivers nothing
    frame_delay: float = 0.0         # s from capture to delivery
    stamp_offset: float = 0.0        # s added to image stamps (future > 0, past < 0)
    blank_frames: bool = False       # frames show no obstacle (flicker to +Inf when toggled)
    odom_silent: bool = False
    odom_offset: float = 0.0         # m added to reported odometry (a jump when changed)
    joy_silent: bool = False
    twist_pct: float | None = None   # cmd_vel_in at this % (None: not published)
    enable_pressed: bool = True


@dataclass
class HarnessConfig:
    """Node parameters, camera and scene of one harness run."""

    depth: DepthParams = field(default_factory=DepthParams)
    observer: ObserverParams = field(default_factory=ObserverParams)
    assist: AssistParams = field(default_factory=AssistParams)
    width: int = 212
    height: int = 120
    noise: bool = True
    seed: int = 0
    person: bool = False             # obstacle drawn as a person (legs, trunk) before a wall


class Harness:
    """Chair, obstacle and the node logic; step() advances one TICK_S."""

    def __init__(self, obstacle: Callable[[float], float], joystick: Callable[[float], float],
                 config: HarnessConfig | None = None, x0: float = 0.0) -> None:
        """obstacle(t) -> x_o [m] (inf: none), joystick(t) -> u_h [%] at true time t [s]."""
        self.config = config = config or HarnessConfig()
        self.obstacle, self.joystick = obstacle, joystick
        self.camera = SimulatedD435i(SimCameraParams(
            width=config.width, height=config.height, camera_height=config.depth.camera_height,
            camera_pitch=config.depth.camera_pitch, noise=config.noise, seed=config.seed))
        fx, fy, cx, cy = self.camera.params.intrinsics
        self.depth = DepthProcessor(config.depth)
        self.depth.set_intrinsics(Intrinsics(fx, fy, cx, cy, config.width, config.height))
        self.scanner = HazardScanner()
        self.observer = ObserverLogic(config.observer)
        self.assist = AssistLogic(config.assist)
        self.assist_clock = ClockJumpDetector()
        self.observer_clock = ClockJumpDetector()
        self.adversary = Adversary()
        self.t = 0.0                 # true time = the monotonic clock [s]
        self.ros_offset = 0.0        # ROS time - monotonic [s]: step it to step the clock
        self.x = x0
        self.ticks = 0
        self.last: AssistCommand | None = None
        self.in_flight: deque[tuple[float, float, np.ndarray]] = deque()
        self.min_gap = math.inf
        self.log: list[tuple[float, float, float, float]] = []   # t, gap, u_h, total

    # -- clocks
    def ros_now(self) -> float:
        """Return the nodes' ROS time [s]."""
        return self.t + self.ros_offset

    def _assist_now(self) -> float:
        step = self.assist_clock.update(self.ros_now(), self.t)
        if step:
            self.assist.on_clock_jump(self.t, step)
        return self.t

    def _observer_now(self) -> float:
        if self.observer_clock.update(self.ros_now(), self.t):
            self.observer.on_clock_jump()
        return self.ros_now()

    def gap(self) -> float:
        """Return the true gap x_o - x [m]."""
        return self.obstacle(self.t) - self.x

    # -- one tick
    def step(self) -> AssistCommand:
        """Advance TICK_S: move the chair, deliver what is due, run the assist timer."""
        adv = self.adversary
        self.ticks += 1
        total = self.last.total if self.last is not None else 0.0
        self.x += total * WHILL_GAIN_MPS_PER_PCT * TICK_S
        self.t = self.ticks * TICK_S
        gap = self.gap()
        if math.isfinite(gap):
            self.min_gap = min(self.min_gap, gap)
        if self.ticks % CAMERA_EVERY == 0 and not adv.drop_frames:
            forward = math.inf if adv.blank_frames else gap
            if self.config.person:
                frame = self.camera.render_person(forward)
            else:
                frame = self.camera.render(forward)
            self.in_flight.append((self.t + adv.frame_delay, self.ros_now() + adv.stamp_offset,
                                   frame))
        while self.in_flight and self.in_flight[0][0] <= self.t + 1e-9:
            _, stamp, frame = self.in_flight.popleft()
            self._deliver_frame(stamp, frame)
        if self.ticks % INPUT_EVERY == 0:
            self._inputs()
        u_h = self.joystick(self.t)
        cmd = self.assist.step(self._assist_now())
        self.last = cmd
        # the observer listens to the WHILL command (command_joy) for dead reckoning
        self.observer.on_command(self._observer_now(), cmd.total * WHILL_GAIN_MPS_PER_PCT)
        self.log.append((self.t, gap, u_h, cmd.total))
        return cmd

    def _deliver_frame(self, stamp: float, frame: np.ndarray) -> None:
        height, width = frame.shape
        raw = decode_depth_raw('16UC1', width, height, 2 * width, 0, frame.tobytes(),
                               self.depth.params.max_pixels)
        reading = self.depth.process_raw(raw, stamp, self.t)     # depth_node: monotonic
        # the Range keeps the image stamp; the assist and observer receive it now
        capture_age = self.ros_now() - stamp
        self.assist.on_free(self._assist_now(), reading.free, reading.free_near, capture_age)
        self.assist.on_range(self._assist_now(), reading.value, self.depth.params.min_range,
                             capture_age, stamp=stamp)
        front = self.assist.health.front_camera()
        if self.assist.params.mode == 'scan' and front is not None:
            # assist_node's hazard_scan callback (depth_node scans every frame)
            scan = self.scanner.scan(self.depth, raw, stamp, reading.background_beyond)
            if scan is not None:
                self.assist.on_source(self._assist_now(), front, source_scan(scan), capture_age,
                                      stamp)
        estimate = self.observer.on_range(stamp, reading.value, self._observer_now())
        if estimate is not None:
            self.assist.on_estimate(self._assist_now(), estimate.velocity, estimate.converged,
                                    self.ros_now() - estimate.stamp)

    def _inputs(self) -> None:
        adv = self.adversary
        now = self._assist_now()
        if not adv.joy_silent:
            self.assist.on_joy(now, [0.0, float(np.float32(self.joystick(self.t) / 100.0))],
                               [1 if adv.enable_pressed else 0])
        if adv.twist_pct is not None:
            self.assist.on_twist(now, adv.twist_pct * WHILL_GAIN_MPS_PER_PCT, 0.0)
        if not adv.odom_silent:
            velocity = (self.last.total if self.last is not None else 0.0) \
                * WHILL_GAIN_MPS_PER_PCT
            self.observer.on_odom(self.ros_now(), self.x + adv.odom_offset, velocity)
            # assist_node's odometry callback: the scan mode's pose (both modes: the heading
            # of the floor seen free)
            self.assist.on_pose(now, self.x + adv.odom_offset, 0.0, 0.0, velocity)

    def run(self, until: float, each: Callable[[Harness], None] | None = None) -> None:
        """Step until true time until [s], calling each(self) before every tick."""
        while self.t < until - 1e-9:
            if each is not None:
                each(self)
            self.step()

    def set_assist_params(self, **changes: object) -> None:
        """Set assist parameters at run time, as a parameter service call does."""
        self.assist.set_params(replace(self.assist.params, **changes))  # type: ignore[arg-type]

    def set_observer_params(self, **changes: object) -> None:
        """Set observer parameters at run time."""
        self.observer.set_params(replace(self.observer.params, **changes))  # type: ignore

    def set_depth_params(self, **changes: object) -> None:
        """Set depth parameters at run time."""
        self.depth.set_params(replace(self.depth.params, **changes))  # type: ignore[arg-type]


# ------------------------------------------------------------ issue 10's closed-loop cases
#: How fast the obstacle of the cases approaches [m/s] (within the assist's reverse limit).
APPROACH_SPEED = 0.35


def _approach(t: float) -> float:
    """Still obstacle 3 m ahead of the start, approaching at 0.35 m/s from 4 s [m].

    (0.8 m/s before issue 13: the assist reverses at most at max_assist_reverse, 0.4 m/s, now.)
    """
    return 3.0 if t < 4.0 else 3.0 - APPROACH_SPEED * (t - 4.0)


def _full_forward(_t: float) -> float:
    return 100.0


def run_finding_case(name: str, assist: AssistParams | None = None) -> Harness:
    """Run one of FINDING_CASES (assist: other parameters) and return its harness."""
    if name == 'reference (no fault)':
        harness = Harness(_approach, _full_forward)
        harness.run(7.0)
    elif name == 'person steps up to 0.25 m at 6 s':
        stepped: list[float] = []
        harness = Harness(lambda t: stepped[0] if stepped else 1.6, _full_forward,
                          HarnessConfig(person=True, assist=assist or AssistParams()))

        def step_up(h: Harness) -> None:
            if h.t >= 6.0 - 1e-9 and not stepped:
                stepped.append(h.x + 0.25)
        harness.run(9.0, step_up)
    elif name == 'clock steps back 5 s at 5 s':
        harness = Harness(_approach, _full_forward)

        def step_back(h: Harness) -> None:
            if abs(h.t - 5.0) < 1e-6:
                h.ros_offset -= 5.0
        harness.run(7.0, step_back)
    elif name == 'clock steps back 5 s, camera dies on +Inf, obstacle appears 1.5 m ahead':
        appeared: list[float] = []
        harness = Harness(lambda t: appeared[0] if appeared else math.inf, _full_forward)

        def die(h: Harness) -> None:
            if abs(h.t - 5.0) < 1e-6:
                h.ros_offset -= 5.0
                h.adversary.drop_frames = True
                appeared.append(h.x + 1.5)
        harness.run(7.0, die)
    elif name == 'odometry silent throughout':
        harness = Harness(_approach, _full_forward)
        harness.adversary.odom_silent = True
        harness.run(7.0)
    elif name == 'odometry jumps 0.4 m at 4.5 s':
        harness = Harness(_approach, _full_forward)

        def jump(h: Harness) -> None:
            if abs(h.t - 4.5) < 1e-6:
                h.adversary.odom_offset = 0.4
        harness.run(7.0, jump)
    else:
        raise UnknownNameError(f'{name!r}: not one of FINDING_CASES')
    return harness


#: The closed-loop cases of issue 10's findings 1, 2 and 5 (joystick at +100 % throughout).
FINDING_CASES = ('reference (no fault)', 'person steps up to 0.25 m at 6 s',
                 'clock steps back 5 s at 5 s',
                 'clock steps back 5 s, camera dies on +Inf, obstacle appears 1.5 m ahead',
                 'odometry silent throughout', 'odometry jumps 0.4 m at 4.5 s')


def finding_cases() -> list[tuple[str, float]]:
    """Run FINDING_CASES; return (name, min true gap [m]) of each."""
    return [(name, run_finding_case(name).min_gap) for name in FINDING_CASES]
