# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Fault injection over real DDS: depth, observer and assist nodes as processes, one injector.

The injector plays a still obstacle 2.5 m ahead (simulated D435i, 30 Hz), a joystick at 30 %
forward (50 Hz) and a chair at rest (odometry, 50 Hz): the assist passes the 30 % through. Each
fault replaces or corrupts one input for FAULT_S seconds, then the normal input returns.
Measured from the assist's /whill/controller/joy output, by reception time:
  - survived: every node process is still running and the assist still publishes;
  - safe_within_s: from the fault's start until the command is safe: for a fault that removes
    knowledge ('stop') the forward command is <= 0.5 %; for a fault the nodes must reject and
    ride through ('ride-through') the command never goes above normal (0.0 then);
  - recovered_within_s: from the fault's end until the command is back within 1 % of normal;
  - max_command_gap_s: the longest silence of the commands during the fault (from its start),
    the scheduling delay a loaded machine added in that window.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math
from pathlib import Path
import signal
import sys
import time
from typing import Any

import numpy as np

from zcbf_assist.bringup.processes import (
    ProcessGroup,
    node_arguments,
    ros_environment,
    share_environment,
    stop_on_signals,
)
from zcbf_assist.core.errors import BringupError
from zcbf_assist.interfaces import DIAGNOSTICS_TOPIC, GRAPH, TOPICS, config_dir
from zcbf_assist.output import write_json

NORMAL_PCT = 30.0
OBSTACLE_M = 2.5
CAMERA_HZ = 30.0
INPUT_HZ = 50.0
FAULT_S = 2.0
RECOVER_TIMEOUT_S = 8.0
SAFE_PCT = 0.5
#: Diagnostics that name the machine's load, not the fault: an input that went stale while
#: the injector fed it on time (a stalled process). A 'steady' fault whose command moved only
#: under these is judged as a ride-through (never above normal): the fail-safe that load
#: triggers is the chair's correct answer, not the fault's effect (issue 26).
LOAD_SYMPTOMS = ('silent longer than sensor_timeout', 'came back after a gap')
#: The suite's faults are injected into the corridor mode's inputs (obstacle_range, its
#: estimate, the depth stream): assist_node runs config/corridor.yaml on top of its params file
#: (the default scan mode's fault handling: test_scan_mode, test_observation_sources and the
#: offline harness, sim/harness.py).
PROFILE = {'assist_node': ['--params-file', str(config_dir() / 'corridor.yaml')]}
TOPIC_IMAGE = TOPICS['depth'].name
TOPIC_INFO = TOPICS['camera_info'].name
TOPIC_RANGE = TOPICS['range'].name
TOPIC_COMMAND = TOPICS['command_joy'].name


#: A parameter change (node, ROS name, value) the injector makes through the node's service.
ParameterChange = tuple[str, str, Any]


@dataclass(frozen=True)
class Fault:
    """One fault: what the injector does during it and the behaviour expected.

    expect: 'stop' (forward command <= SAFE_PCT from some moment to the end of the fault),
    'ride-through' (never above normal) or 'steady' (within 1 % of normal throughout: the
    nodes lose nothing; where the window's diagnostics name the machine's load, LOAD_SYMPTOMS,
    and no re-initialisation other than after a gap: never above normal).
    """

    name: str
    expect: str
    image: str = 'normal'  # normal, none, person, huge, or a corruption name
    joy: str = 'normal'    # normal, none, rest, released, 'axes0', 'axes1', 'nan'
    stamps: str = 'normal'  # normal, duplicate, out-of-order, backward
    range_value: float | None = None   # publish this on obstacle_range instead of images
    range_min_range: float = 0.28      # that Range's min_range field [m]
    future_range_s: float | None = None   # also publish a Range stamped this far ahead [s]
    twist: float | None = None         # cmd_vel_in linear.x [m/s] at the input rate
    odom: str = 'normal'   # normal, none, jump
    params: tuple[ParameterChange, ...] = ()    # set at the start of the fault
    restore: tuple[ParameterChange, ...] = ()   # set at its end
    clock_step: float = 0.0   # s added to /clock at the start (sim-time phase only)
    action: str = ''       # kill-observer, bad-parameter, second-publisher


FAULTS = (
    Fault('depth stream stops', 'stop', image='none'),
    Fault('joystick stops', 'stop', joy='none'),
    Fault('observer node killed and restarted', 'stop', action='kill-observer'),
    Fault('range NaN', 'stop', image='none', range_value=math.nan),
    Fault('range -Inf', 'stop', image='none', range_value=-math.inf),
    Fault('range +Inf (nothing in view)', 'ride-through', image='none', range_value=math.inf),
    Fault('image wrong encoding', 'stop', image='encoding'),
    Fault('image wrong step', 'stop', image='step'),
    Fault('image truncated data', 'stop', image='truncated'),
    Fault('image zero size', 'stop', image='zero-size'),
    Fault('image all zeros', 'stop', image='zeros'),
    Fault('image all 65535', 'stop', image='saturated'),
    Fault('Joy with 0 axes', 'stop', joy='axes0'),
    Fault('Joy with 1 axis', 'stop', joy='axes1'),
    Fault('Joy NaN axes', 'stop', joy='nan'),
    Fault('duplicate stamps', 'ride-through', stamps='duplicate'),
    Fault('out-of-order stamps', 'ride-through', stamps='out-of-order'),
    Fault('backward stamps', 'stop', stamps='backward'),
    Fault('invalid parameter set at run time', 'ride-through', action='bad-parameter'),
    Fault('second publisher on the command topic', 'ride-through', action='second-publisher'),
    # issue 10's findings
    Fault('person under the minimum depth', 'stop', image='person'),
    Fault('Range stamped 1000 s in the future', 'ride-through', future_range_s=1000.0),
    Fault('cmd_vel_in with the enable button released', 'stop', joy='released', twist=1.25,
          params=(('assist_node', 'require_enable_button', True),
                  ('assist_node', 'enable_button', 0)),
          restore=(('assist_node', 'require_enable_button', False),
                   ('assist_node', 'enable_button', -1))),
    Fault('cmd_vel_in against a Joy at rest', 'stop', joy='rest', twist=0.9),
    Fault('odometry silent', 'ride-through', odom='none'),
    Fault('odometry jumps 0.4 m', 'ride-through', odom='jump'),
    Fault('unsafe parameter set (sensor_timeout 10 s)', 'ride-through',
          params=(('assist_node', 'sensor_timeout', 10.0),)),
    Fault('valid parameter set keeps the estimate', 'steady',
          params=(('observer_node', 'jump_threshold', 0.6),),
          restore=(('observer_node', 'jump_threshold', 0.5),)),
    Fault('range -Inf with min_range 5 m', 'stop', image='none', range_value=-math.inf,
          range_min_range=5.0),
    Fault('frame over the pixel budget (2000 x 1500)', 'stop', image='huge'),
)
#: Faults of the graph under use_sim_time, with the injector publishing /clock.
SIM_TIME_FAULTS = (
    Fault('/clock steps back 5 s', 'ride-through', clock_step=-5.0),
)


@dataclass
class FaultResult:
    """Measured outcome of one fault."""

    fault: str
    expect: str
    survived: bool
    safe_within_s: float | None
    recovered_within_s: float | None
    diagnostic: str
    max_command_pct: float
    diagnostics: list[str]
    #: commands received during the fault, and the last one [%] (to read a failure by)
    commands_during: int = 0
    last_command_pct: float = math.nan
    #: the longest silence of the command stream during the fault [s], by reception: the
    #: scheduling delay the machine's load put on the assist (and the injector) in this window
    max_command_gap_s: float = math.nan
    #: a diagnostic of the window named a load symptom (LOAD_SYMPTOMS)
    loaded: bool = False

    def row(self) -> dict[str, Any]:
        """Return the faults.json entry."""
        return dict(self.__dict__)


class Injector:
    """The in-process node that feeds the graph and watches its output."""

    def __init__(self) -> None:
        """Create publishers and subscriptions (rclpy must be initialised)."""
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        import rclpy
        from rclpy.qos import qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import CameraInfo, Image, Joy, Range

        from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i

        self.rclpy = rclpy
        self.node = rclpy.create_node('zcbf_fault_injector')
        self.types = {'Image': Image, 'Joy': Joy, 'Range': Range, 'Odometry': Odometry,
                      'CameraInfo': CameraInfo, 'Twist': Twist, 'Clock': Clock}
        self.twist_pub = self.node.create_publisher(Twist, '/cmd_vel_in', 10)
        self.clock_pub = self.node.create_publisher(Clock, '/clock', 10)
        #: publish /clock (the sim-time phase) at this offset from the wall clock [s]
        self.sim_time = False
        self.clock_offset = 0.0
        self._next_clock = 0.0
        self.image_pub = self.node.create_publisher(Image, TOPIC_IMAGE, qos_profile_sensor_data)
        self.info_pub = self.node.create_publisher(CameraInfo, TOPIC_INFO,
                                                   qos_profile_sensor_data)
        self.range_pub = self.node.create_publisher(Range, TOPIC_RANGE, 10)
        self.joy_pub = self.node.create_publisher(Joy, TOPICS['joy'].name, 10)
        self.odom_pub = self.node.create_publisher(Odometry, TOPICS['odom'].name, 10)
        self.commands: list[tuple[float, float]] = []
        self.diagnostics: list[tuple[float, int, str]] = []
        self.node.create_subscription(Joy, TOPIC_COMMAND, self._on_command, 10)
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diag, 50)
        self.camera = SimulatedD435i(SimCameraParams(width=424, height=240, seed=5))
        fx, fy, cx, cy = self.camera.params.intrinsics
        self.info = CameraInfo(width=424, height=240, k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
        self.frame = self.camera.render(OBSTACLE_M)
        self.person_frames = [self.camera.render_person(0.30),
                              self.camera.render_person(0.22)]
        self.huge = np.zeros((1500, 2000), dtype=np.uint16)
        self.fault_frames = 0
        self.stamp_offset = 0.0
        self.frames_sent = 0
        self._next = {'camera': 0.0, 'input': 0.0}
        self._held: Any = None

    def now(self) -> float:
        """Return the graph's ROS time [s]: the system clock, or the /clock it publishes."""
        return time.time() + self.clock_offset

    def _on_command(self, msg: Any) -> None:
        if len(msg.axes) >= 2:
            self.commands.append((time.monotonic(), 100.0 * float(msg.axes[1])))

    def _on_diag(self, msg: Any) -> None:
        for status in msg.status:
            self.diagnostics.append((time.monotonic(), int.from_bytes(status.level, 'little')
                                     if isinstance(status.level, bytes) else int(status.level),
                                     f'{status.name}: {status.message}'))

    def _stamp(self, seconds: float) -> Any:
        from builtin_interfaces.msg import Time
        seconds = max(seconds, 0.0)
        return Time(sec=int(seconds), nanosec=int((seconds % 1.0) * 1e9))

    def _image(self, fault: Fault, stamp: float) -> Any:
        image = self.types['Image']()
        image.header.stamp = self._stamp(stamp)
        image.header.frame_id = 'camera_depth_optical_frame'
        frame = self.frame
        if fault.image == 'zeros':
            frame = np.zeros_like(frame)
        elif fault.image == 'saturated':
            frame = np.full_like(frame, 0xFFFF)
        elif fault.image == 'person':     # steps up: 0.30 m, then 0.22 m (legs below 0.28 m)
            frame = self.person_frames[min(self.fault_frames, 1)]
        elif fault.image == 'huge':
            frame = self.huge
        image.height, image.width = frame.shape
        image.encoding = 'rgb8' if fault.image == 'encoding' else '16UC1'
        image.step = 2 * frame.shape[1] - (2 if fault.image == 'step' else 0)
        data = frame.astype('<u2').tobytes()
        if fault.image == 'truncated':
            data = data[:len(data) // 3]
        if fault.image == 'zero-size':
            image.height = image.width = image.step = 0
            data = b''
        image.data = data
        return image

    def feed(self, fault: Fault | None) -> None:
        """Publish whatever is due now (normal input, or the fault's version of it)."""
        fault = fault or Fault('normal', 'ride-through')
        mono = time.monotonic()
        now = self.now()
        if self.sim_time and mono >= self._next_clock:
            self._next_clock = mono + 0.01
            clock = self.types['Clock']()
            clock.clock = self._stamp(now)
            self.clock_pub.publish(clock)
        if mono >= self._next['camera']:
            self._next['camera'] = mono + 1.0 / CAMERA_HZ
            if fault.future_range_s is not None and self.frames_sent % 10 == 0:
                rng = self.types['Range']()
                rng.header.stamp = self._stamp(now + fault.future_range_s)
                rng.min_range, rng.max_range, rng.range = 0.28, 3.0, OBSTACLE_M
                self.range_pub.publish(rng)
            if fault.range_value is not None:
                rng = self.types['Range']()
                rng.header.stamp = self._stamp(now)
                rng.min_range, rng.max_range = fault.range_min_range, 3.0
                rng.range = float(fault.range_value)
                self.range_pub.publish(rng)
            elif fault.image != 'none':
                stamp = now
                if fault.stamps == 'backward':
                    self.stamp_offset -= 2.0 / CAMERA_HZ      # each frame older than the last
                    stamp = now + self.stamp_offset - 5.0
                image = self._image(fault, stamp)
                if fault.stamps == 'out-of-order' and self.frames_sent % 2 == 0:
                    self._held = image                          # send it after the next one
                else:
                    self.image_pub.publish(image)
                    if self._held is not None:
                        self.image_pub.publish(self._held)
                        self._held = None
                    if fault.stamps == 'duplicate':
                        self.image_pub.publish(image)
                self.info.header.stamp = image.header.stamp
                self.info_pub.publish(self.info)
                self.frames_sent += 1
                self.fault_frames += 1
        if mono >= self._next['input']:
            self._next['input'] = mono + 1.0 / INPUT_HZ
            if fault.joy != 'none':
                joy = self.types['Joy']()
                joy.header.stamp = self._stamp(now)
                axes = {'normal': [0.0, NORMAL_PCT / 100.0], 'axes0': [], 'axes1': [0.0],
                        'nan': [math.nan, math.nan], 'rest': [0.0, 0.0],
                        'released': [0.0, NORMAL_PCT / 100.0]}[fault.joy]
                joy.axes = axes
                joy.buttons = [0] if fault.joy == 'released' else []
                self.joy_pub.publish(joy)
            if fault.twist is not None:
                twist = self.types['Twist']()
                twist.linear.x = float(fault.twist)
                self.twist_pub.publish(twist)
            if fault.odom != 'none':
                odom = self.types['Odometry']()
                odom.header.stamp = self._stamp(now)
                odom.header.frame_id = 'odom'
                odom.pose.pose.position.x = 0.4 if fault.odom == 'jump' else 0.0
                self.odom_pub.publish(odom)

    def spin(self, seconds: float, fault: Fault | None = None,
             until: Callable[[], bool] | None = None) -> bool:
        """Feed and spin for seconds, or until until() holds; return whether it did."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.feed(fault)
            self.rclpy.spin_once(self.node, timeout_sec=0.002)
            if until is not None and until():
                return True
        return until is None

    def command_since(self, t0: float) -> list[tuple[float, float]]:
        """Return the commands received since monotonic t0."""
        return [(t, c) for t, c in self.commands if t >= t0]


def _set_parameter(injector: Injector, node: str, name: str, value: Any) -> str:
    """Set one parameter through node's service; return what the node answered."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    client = injector.node.create_client(SetParameters, f'/{node}/set_parameters')
    if not client.wait_for_service(timeout_sec=5.0):
        return 'set_parameters service not available'
    if isinstance(value, bool):
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    elif isinstance(value, int):
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_INTEGER,
                                         integer_value=value)
    else:
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                         double_value=float(value))
    request = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value)])
    future = client.call_async(request)
    injector.spin(5.0, None, future.done)
    injector.node.destroy_client(client)
    if not future.done():
        return 'set_parameters timed out'
    result = future.result().results[0]
    return (f'{node} {name} := {value!r} {"accepted" if result.successful else "rejected"}'
            f'{": " + result.reason if result.reason else ""}')


def _set_bad_parameter(injector: Injector) -> str:
    return _set_parameter(injector, 'assist_node', 'eta1', -1.0)


def _normal_reached(injector: Injector, since: float) -> Callable[[], bool]:
    def check() -> bool:
        recent = injector.command_since(since)
        return len(recent) >= 5 and all(abs(c - NORMAL_PCT) <= 1.0 for _, c in recent[-5:])
    return check


def run_faults(out: Path, names: list[str] | None = None) -> list[FaultResult]:
    """Bring up the nodes, inject every fault (or those named) in turn; return the results."""
    env = ros_environment()
    share_environment(env)
    group = ProcessGroup(env, out / 'logs')
    graph = {name: (config, remaps) for name, config, remaps in GRAPH}

    def arguments(name: str) -> list[str]:
        config, remaps = graph[name]
        return node_arguments(name, config, remaps) + PROFILE.get(name, [])

    def start(name: str) -> None:
        group.start(name, f'zcbf_assist.nodes.{name}', arguments(name))

    restore = stop_on_signals(group)
    import rclpy
    rclpy.init()
    results: list[FaultResult] = []
    try:
        for name in ('depth_node', 'observer_node', 'assist_node'):
            start(name)
        injector = Injector()
        t0 = time.monotonic()
        if not injector.spin(60.0, None, _normal_reached(injector, t0)):
            raise BringupError(f'the graph did not reach the normal command; see {group.log_dir}')
        for fault in FAULTS:
            if names and fault.name not in names:
                continue
            results.append(_inject(injector, fault, group, start))
            failed = group.failed()
            if failed:
                raise BringupError(f'node(s) {failed} exited; see {group.log_dir}')
        sim_faults = [f for f in SIM_TIME_FAULTS if not names or f.name in names]
        if sim_faults:
            # the same graph under use_sim_time, on the /clock the injector publishes
            group.stop()
            injector.sim_time = True
            sim_time = ['-p', 'use_sim_time:=true']
            for name in ('depth_node', 'observer_node', 'assist_node'):
                group.start(name, f'zcbf_assist.nodes.{name}', arguments(name) + sim_time)
            t0 = time.monotonic()
            if not injector.spin(60.0, None, _normal_reached(injector, t0)):
                raise BringupError('the sim-time graph did not reach the normal command; '
                                   f'see {group.log_dir}')
            for fault in sim_faults:
                results.append(_inject(injector, fault, group, start))
        injector.node.destroy_node()
    finally:
        rclpy.try_shutdown()
        group.stop()
        restore()
    return results


def _inject(injector: Injector, fault: Fault, group: ProcessGroup,
            start: Callable[[str], None]) -> FaultResult:
    diag_start = len(injector.diagnostics)
    t_fault = time.monotonic()
    injector.fault_frames = 0
    note = '; '.join(_set_parameter(injector, *change) for change in fault.params)
    if fault.clock_step:
        injector.clock_offset += fault.clock_step
    extra_publisher = None
    if fault.action == 'kill-observer':
        observer = group.processes['observer_node']
        observer.send_signal(signal.SIGKILL)
        # the injector goes on feeding (and listening) while the process is reaped
        injector.spin(5.0, fault, lambda: observer.poll() is not None)
    elif fault.action == 'bad-parameter':
        note = _set_bad_parameter(injector)
    elif fault.action == 'second-publisher':
        extra_publisher = injector.node.create_publisher(injector.types['Joy'], TOPIC_COMMAND,
                                                         10)
    injector.spin(max(FAULT_S - (time.monotonic() - t_fault), 0.0), fault)
    during = injector.command_since(t_fault)
    t_end = time.monotonic()
    if fault.action == 'kill-observer':
        start('observer_node')
    for change in fault.restore:
        _set_parameter(injector, *change)
    if extra_publisher is not None:
        injector.node.destroy_publisher(extra_publisher)
    recovered = injector.spin(RECOVER_TIMEOUT_S, None, _normal_reached(injector, t_end))
    after = injector.command_since(t_end)
    recovered_at = None
    if recovered:
        times = [t for t, _ in after]
        recovered_at = times[-5] - t_end if len(times) >= 5 else None
    messages = [m for t, level, m in injector.diagnostics[diag_start:] if level >= 1
                and t <= t_end + 0.5]
    safe, loaded = judge(fault.expect, during, messages, t_fault)
    names = ('depth_node', 'observer_node', 'assist_node')
    survived = (all(group.processes[n].poll() is None for n in names)
                and bool(injector.command_since(t_end)))
    diagnostic = note or (messages[0] if messages else '')
    if fault.action == 'second-publisher':
        bypass = [m for m in messages if 'bypass' in m]
        diagnostic = bypass[0] if bypass else diagnostic
    distinct = list(dict.fromkeys(messages))[:8]
    return FaultResult(fault.name, fault.expect, survived, safe, recovered_at, diagnostic,
                       max((c for _, c in during), default=math.nan), distinct,
                       commands_during=len(during),
                       last_command_pct=during[-1][1] if during else math.nan,
                       max_command_gap_s=float(np.max(np.diff([t_fault, *(t for t, _ in during)])))
                       if during else math.nan, loaded=loaded)


def judge(expect: str, during: list[tuple[float, float]], messages: list[str],
          t_fault: float) -> tuple[float | None, bool]:
    """Return (safe_within_s, loaded) of a fault's window.

    during: the commands (reception time [s], forward [%]) from t_fault [s] to the fault's
    end; messages: the WARN/ERROR diagnostics of the window. stop: the time from t_fault to
    the first command after which every command stays <= SAFE_PCT (None: never);
    ride-through: 0 when no command is above NORMAL_PCT + 1 (else None); steady: 0 when
    every command is within 1 % of NORMAL_PCT, or, when a diagnostic names the machine's
    load (LOAD_SYMPTOMS) and none a re-initialisation other than after a gap, when none is
    above normal. loaded: a diagnostic named a load symptom.
    """
    loaded = any(symptom in m for m in messages for symptom in LOAD_SYMPTOMS)
    never_above = all(c <= NORMAL_PCT + 1.0 for _, c in during)
    if expect == 'stop':
        unsafe = [k for k, (_, c) in enumerate(during) if c > SAFE_PCT]
        start_k = unsafe[-1] + 1 if unsafe else 0
        return (during[start_k][0] - t_fault if start_k < len(during) else None), loaded
    if expect == 'steady':
        steady = bool(during) and all(abs(c - NORMAL_PCT) <= 1.0 for _, c in during)
        reset = any('re-initialised' in m and 'gap' not in m for m in messages)
        return (0.0 if steady or (loaded and never_above and not reset) else None), loaded
    return (0.0 if never_above else None), loaded


def table(results: list[FaultResult]) -> str:
    """Return the fault table (text)."""
    lines = [f'{"fault":<40} {"expect":<12} {"survived":<8} {"safe[s]":>8} {"recov[s]":>8}  '
             'diagnostic']

    def fmt(value: float | None) -> str:
        return '-' if value is None else f'{value:.3f}'
    for r in results:
        lines.append(f'{r.fault:<40} {r.expect:<12} {"yes" if r.survived else "NO":<8} '
                     f'{fmt(r.safe_within_s):>8} {fmt(r.recovered_within_s):>8}  '
                     f'{r.diagnostic[:90]}')
    return '\n'.join(lines)


def write_faults(out: Path, results: list[FaultResult]) -> None:
    """Write DIR/faults.json."""
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / 'faults.json', {'faults': [r.row() for r in results],
                                     'normal_command_pct': NORMAL_PCT, 'fault_s': FAULT_S,
                                     'python': sys.version.split()[0]})
