# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""assist_node's logic (no rclpy): the inputs, the corridor and scan modes, every fail-safe.

Its parameters are core/assist_params.py, its output core/assist_command.py; the observer's
logic is core/observer_logic.py, the simulated WHILL's core/whill_sim.py.

The live nodes and the offline mode call exactly these classes; times are seconds (float),
`now` is the node's clock, `stamp` a message header stamp.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.assist_command import AssistCommand, Level
from zcbf_assist.core.assist_modes import MODE_CLASSES, AssistMode
from zcbf_assist.core.assist_params import (
    WATCHDOG_HOLD,
    AssistParams,
)
from zcbf_assist.core.clocks import CLOCK_SKEW_TOLERANCE_S
from zcbf_assist.core.close_hold import ODOM_JUMP_M, ODOM_JUMP_RAD, ODOM_MAX_GAP_S
from zcbf_assist.core.errors import UnknownNameError
from zcbf_assist.core.free_space import SeenFreeMemory
from zcbf_assist.core.hazard_memory import HazardMemory
from zcbf_assist.core.range_bound import ChairMotionBound, ChairResponse
from zcbf_assist.core.recent import MessageRate, RecentMax
from zcbf_assist.core.scan_assist import ScanCommand
from zcbf_assist.core.source_health import SourceHealth
from zcbf_assist.core.sources import SourceScan
from zcbf_assist.core.tracks import HazardTracker
from zcbf_assist.core.unicycle import unicycle_step
from zcbf_assist.core.wheelchair import (
    WHILL_GAIN_MPS_PER_PCT,
)

FloatArray = NDArray[np.float64]


#: The human input sources in priority order: the joystick drives whenever it is fresh (at
#: rest too, so the rider's stick can always stop the chair); cmd_vel_in only while the
#: joystick has been silent for joy_timeout.
INPUT_SOURCES = ('joy', 'cmd_vel_in')
#: How long the assist reports a clock jump after it happened [s].
CLOCK_JUMP_REPORT_S = 1.0
#: How long the assist reports an odometry jump after it happened [s].
ODOM_JUMP_REPORT_S = 1.0
#: No range delivered for this long [s]: the bound no longer drives the chair back (the
#: fail-safe stops it). Timed from the newest range's reception (its capture age is in r_lb).
BOUND_MAX_AGE_S = 1.0


@dataclass
class _Stamped:
    time: float = -math.inf
    value: float = math.nan


@dataclass
class _Human:
    time: float = -math.inf
    forward_pct: float = 0.0
    turn: float = 0.0


@dataclass
class _EstimateState:
    time: float = -math.inf
    velocity: float = math.nan
    converged: bool = False


#: The shortest spacing of joystick-driven steps [s] (200 Hz; a joystick is 50-100 Hz).
JOY_STEP_MIN_S = 0.005
#: A joystick faster than this [Hz] is a flood: the node says so once (WARN).
JOY_FLOOD_HZ = 1000.0


#: The most bins of a hazard scan the assist takes (issue 24: a 20k-bin scan stalled the scan
#: mode); a longer scan is reduced by decimate_scan. 2048 bins of a full turn are 3.1 mrad
#: apart: 12 mm at 4 m, under the memory's 2 cm cell, so the reduction moves no hazard out of
#: the cell it would have been remembered in beyond that.
MAX_SCAN_BINS = 2048


def decimate_scan(bearings: FloatArray, ranges: FloatArray, near: FloatArray, bins: int
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Reduce a scan to `bins` groups of consecutive bins: the nearest hazard of each.

    Each group keeps its nearest finite range at that range's own bearing (-Inf, closer than
    range_min, is the nearest of all), and the largest of its `near` limits (so no remembered
    point is cleared that a bin of the group would have kept). A group without a finite
    range keeps a NaN bin if it has one (no data is not clear), else +Inf. near may be one
    value.
    """
    count = ranges.size
    edges = np.linspace(0, count, bins + 1).astype(int)
    group = np.searchsorted(edges, np.arange(count), side='right') - 1
    key = np.where(np.isnan(ranges), np.finfo(float).max, ranges)   # NaN before +Inf
    order = np.lexsort((key, group))            # by group, then nearest first (stable)
    pick = order[np.searchsorted(group[order], np.arange(bins))]
    limits = near if near.size == 1 else np.maximum.reduceat(near, edges[:-1])
    return bearings[pick], ranges[pick], limits


@dataclass
class AssistLogic:
    """Timer-driven assist: joystick and sensors in, one command per step, always.

    `now` is the node's clock for ages: monotonic where the node runs on wall time (a step of
    the system clock then changes no age), ROS time under use_sim_time. `capture_age` of a
    range or estimate is the receiving node's ROS time minus the header stamp, checked against
    sensor_timeout and CLOCK_SKEW_TOLERANCE_S. A clock that goes back (on_clock_jump, or an
    input received 'in the future' of now) makes every input stale at once.
    """

    params: AssistParams = field(default_factory=AssistParams)

    def __post_init__(self) -> None:
        """Build the controller and empty input state."""
        self.controller = self.params.controller()
        self._joy = _Human()
        self._twist = _Human()
        self._range = _Stamped()
        self._estimate = _EstimateState()
        self._last_total = 0.0
        self._last_step = -math.inf
        self._min_range = self.params.camera_min_depth
        self._max_range = math.inf
        self._dockable = True
        self._recent_speed = RecentMax(self.params.docking_still_time)   # |z2| [m/s]
        self._range_capture = -math.inf
        self._range_stamp = math.nan
        self._bound_reading = (-math.inf, math.nan)     # capture time, newest non-NaN range
        self._bound_delivery = -math.inf                # its reception time
        self.motion = ChairMotionBound(self._response(self.params))
        self.range_lower_bound = math.nan
        self.command_limit_pct = math.inf
        self.free = SeenFreeMemory()
        #: how far the floor seen free reaches ahead of the chair front now [m] (NaN: none)
        self.free_distance = math.nan
        self._jump_time = -math.inf
        self._jump_note = ''
        self._odom_jump_time = -math.inf
        self._odom_jump_note = ''
        #: odometry jumps seen so far (_check_odometry_jump)
        self.odometry_jumps = 0
        self.clock_jumps = 0
        self.bypass_publishers = 0
        self.input_warning = ''
        self.sensor_warning = ''
        # scan mode: hazard points in the odometry frame, and the chair's pose
        self.scan = self.params.scan_assist()
        #: the scan mode's observation sources (core/source_health.py)
        self.health = SourceHealth(self.params.source_list())
        #: the mode's step and command limit (core/assist_modes.py)
        self.mode: AssistMode = MODE_CLASSES[self.params.mode](self)
        self._pose: tuple[float, float, float, float, float, float] | None = None
        self._pending_scan: tuple[Any, ...] | None = None
        self._scan_time = -math.inf
        self.scan_command: ScanCommand | None = None
        #: scans reduced to MAX_SCAN_BINS bins so far
        self.scan_bins_decimated = 0
        #: joystick messages per second (a flood is said once, by the node), and the time
        #: between the last two [s]
        self.joy_rate = MessageRate()
        self._joy_gap = math.inf

    def set_params(self, params: AssistParams) -> None:
        """Apply new (validated) parameters; inputs and the fail-safe ramp state are kept.

        A longer joy_timeout or sensor_timeout never revives an input that had already
        expired under the old one (it stays expired).
        """
        old, now = self.params, self._last_step
        if math.isfinite(now):
            if params.joy_timeout > old.joy_timeout:
                if now - self._joy.time > old.joy_timeout:
                    self._joy = _Human()
                if now - self._twist.time > old.joy_timeout:
                    self._twist = _Human()
            if params.sensor_timeout > old.sensor_timeout:
                if now - self._range.time > old.sensor_timeout:
                    self._range = _Stamped()
                if now - self._estimate.time > old.sensor_timeout:
                    self._estimate = _EstimateState()
        if params.mode != old.mode:
            self.mode = MODE_CLASSES[params.mode](self)
        if not self.health.update(params.source_list()):
            # other sources (names or order): their memory indices and timing start afresh
            self.health = SourceHealth(params.source_list())
            self.scan.reset(HazardMemory(params.hazard_memory_time, params.hazard_memory_time),
                            HazardTracker())
        self.params = params
        self.controller = params.controller()
        self.scan.assist = params.two_input_assist()
        self.scan.moving_error_weight = params.estimate_error_weight
        self.scan.memory.keep_s = self.scan.memory.keep_near_s = params.hazard_memory_time
        self._recent_speed.window = params.docking_still_time
        self._min_range = min(self._min_range, params.camera_min_depth)
        self.motion.set_response(self._response(params))

    @staticmethod
    def _response(params: AssistParams) -> ChairResponse:
        return ChairResponse(params.actuation_delay, params.chair_acceleration_limit,
                             params.chair_braking_limit)

    # -- inputs
    def on_joy(self, now: float, axes: Sequence[float], buttons: Sequence[int]) -> str:
        """Take a sensor_msgs/Joy; return '' or the reason it was rejected."""
        p = self.params
        if len(axes) <= p.axis_linear:
            return self._reject(f'Joy has {len(axes)} axes, axis_linear is {p.axis_linear}')
        linear = float(axes[p.axis_linear])
        turn = float(axes[p.axis_angular]) if len(axes) > p.axis_angular else 0.0
        if not (math.isfinite(linear) and math.isfinite(turn)):
            return self._reject('Joy axes not finite')
        if p.require_enable_button:
            pressed = 0 <= p.enable_button < len(buttons) and buttons[p.enable_button]
            if not pressed:
                linear, turn = 0.0, 0.0
        self._joy_gap = now - self._joy.time
        self._joy = _Human(now, 100.0 * p.scale_linear * max(-1.0, min(1.0, linear)),
                           p.scale_angular * max(-1.0, min(1.0, turn)))
        self.input_warning = ''
        self.joy_rate.add(now)
        return ''

    def joy_step_due(self, now: float) -> bool:
        """Return whether a joystick message at now should step (step_on_input).

        A joystick message that follows the previous one by JOY_STEP_MIN_S or more (a
        joystick's 50-100 Hz) always steps. Faster ones (a 5 kHz flood made the node
        CPU-bound) step only once the last step is JOY_STEP_MIN_S old; the rest are taken,
        newest first, by the next step (the watchdog's, half a period later at most, or a
        range's).
        """
        return self.params.step_on_input and (self._joy_gap >= JOY_STEP_MIN_S or
                                              now - self._last_step >= JOY_STEP_MIN_S)

    def on_twist(self, now: float, linear_x: float, angular_z: float) -> str:
        """Take a geometry_msgs/Twist human input (v [m/s] -> % through eq. 4.76).

        The scales apply as to the joystick: u_h = scale_linear v / 0.0125 %, turn =
        scale_angular angular_z / turn_rate_full_scale (angular_z in rad/s, REP 103; each
        clipped to full scale). It drives only while the
        joystick is silent (INPUT_SOURCES) and never with require_enable_button.
        """
        p = self.params
        if not (math.isfinite(linear_x) and math.isfinite(angular_z)):
            return self._reject('cmd_vel_in not finite')
        pct = max(-100.0, min(100.0, linear_x / WHILL_GAIN_MPS_PER_PCT))
        self._twist = _Human(now, p.scale_linear * pct,
                             p.scale_angular * max(-1.0, min(1.0, angular_z /
                                                         p.turn_rate_full_scale)))
        if p.require_enable_button:
            return self._reject('cmd_vel_in ignored: require_enable_button is set and only '
                                'the joystick can hold the enable button')
        self.input_warning = ''
        return ''

    def _reject(self, reason: str) -> str:
        self.input_warning = reason
        return reason

    def _age_problem(self, what: str, capture_age: float, timeout: float | None = None) -> str:
        if not math.isfinite(capture_age):
            return ''
        if capture_age < -CLOCK_SKEW_TOLERANCE_S:
            return f'{what} stamped {-capture_age:.3f} s in the future of the clock'
        if timeout is not None:
            if capture_age > timeout:
                return f'{what} captured {capture_age:.3f} s ago (> source_timeout {timeout:g} s)'
            return ''
        if capture_age > self.params.sensor_timeout:
            return f'{what} captured {capture_age:.3f} s ago (> sensor_timeout)'
        return ''

    def on_range(self, now: float, value: float, min_range: float = math.nan,
                 capture_age: float = math.nan, max_range: float = math.nan,
                 stamp: float = math.nan) -> None:
        """Take the depth node's range [m] (REP 117 values) received at now.

        min_range [m] is the Range message's field: with -Inf (obstacle too close to measure)
        the obstacle is at most min(min_range, camera_min_depth) away, and the guard of step()
        uses that bound. With +Inf nothing is nearer than max_range [m] (the bound's r_m then).
        capture_age [s] is the receiving clock minus header.stamp: the range lower bound ages
        from the capture (robust_range_bound), else step() predicts the range forward
        (CorridorMode.predicted_range). A range stamped in the future or older than
        sensor_timeout tells nothing now (taken as NaN). stamp [s] (header.stamp) is only
        passed on, as the commands' range_stamp.
        """
        value = float(value)
        self._range_stamp = float(stamp)
        self.sensor_warning = ''
        if math.isfinite(value) and value < 0.0:
            self.sensor_warning = (f'range {value!r} m is negative (REP 117: not a range): '
                                   'taken as NaN')
            value = math.nan
        problem = self._age_problem('range', capture_age)
        if problem:
            self.sensor_warning = problem + ': taken as NaN'
            value = math.nan
        age = min(max(capture_age, 0.0), self.params.sensor_timeout) \
            if math.isfinite(capture_age) else 0.0
        self._range = _Stamped(now, value)
        self._range_capture = now - age
        bound = self.params.camera_min_depth
        if math.isfinite(min_range) and min_range >= 0.0:
            bound = min(bound, float(min_range))
        self._min_range = bound
        if math.isfinite(max_range) and max_range > 0.0:
            self._max_range = float(max_range)
        # a hazard the depth node cannot follow down to the camera's minimum depth (a drop-off:
        # inside the near edge of the visible floor it reads -Inf) is not docked at
        self._dockable = not (math.isfinite(min_range) and
                              min_range > self.params.camera_min_depth + 1e-9)
        if not math.isnan(value):
            self._bound_reading = (now - age, value)
            self._bound_delivery = now

    def on_free(self, now: float, free: float, free_near: float,
                capture_age: float = math.nan) -> None:
        """Take the depth node's seen-free floor (obstacle_range/free) received at now.

        free_near, free [m from the chair front]: the corridor floor the frame saw free
        (core/depth.py: seen_free); captured capture_age [s] ago. A reading stamped in the
        future or older than sensor_timeout tells nothing and is dropped. Once one has
        arrived, the forward command is limited so the chair can stop, never reversing, the
        margin short of the end of the floor seen free (SeenFreeMemory, _free_limit).
        """
        if self._age_problem('seen-free floor', capture_age):
            return
        age = max(capture_age, 0.0) if math.isfinite(capture_age) else 0.0
        self.motion.advance(now)
        pose = self.pose_at(now - age) if self._pose is not None and \
            now - self._pose[0] <= self.params.sensor_timeout else None
        self.free.add(self.motion.position(now - age), float(free), float(free_near),
                      pose[2] if pose is not None else math.nan)

    def on_estimate(self, now: float, velocity: float, converged: bool,
                    capture_age: float = math.nan) -> None:
        """Take the observer's velocity estimate [m/s] received at now.

        capture_age as for on_range: the estimate's stamp is its range's.
        """
        problem = self._age_problem('estimate', capture_age)
        if problem:
            self.sensor_warning = problem + ': ignored'
            return
        self._estimate = _EstimateState(now, float(velocity), bool(converged))
        if math.isfinite(velocity):
            self._recent_speed.add(now, abs(float(velocity)))

    def on_pose(self, now: float, x: float, y: float, heading: float, v: float = 0.0,
                omega: float = 0.0) -> str:
        """Take the chair's odometry pose [m, rad] and twist [m/s, rad/s] received at now.

        The scan mode's pose: scans are placed in the odometry frame by it and commands are
        computed at it (pose_at). Both modes: the heading at each seen-free frame's capture
        (SeenFreeMemory: the floor seen along one heading is not vouched for along another).
        Returns '' or why it was ignored.
        """
        values = (x, y, heading, v, omega)
        if not all(math.isfinite(value) for value in values):
            self.sensor_warning = 'odometry pose or twist not finite: ignored'
            return self.sensor_warning
        first = self._pose is None
        if self._pose is not None and now - self._pose[0] <= ODOM_MAX_GAP_S:
            self._check_odometry_jump(now, (float(x), float(y), float(heading)))
        self._pose = (now, float(x), float(y), float(heading), float(v), float(omega))
        pending, self._pending_scan = self._pending_scan, None
        if first and pending is not None:          # the scan that came before any odometry
            self.on_scan(*pending)
        return ''

    def _check_odometry_jump(self, now: float, pose: tuple[float, float, float]) -> None:
        """Re-anchor the remembered hazards if odometry jumped (ODOM_JUMP_M, ODOM_JUMP_RAD).

        The last pose moved on by its twist predicts the new one; a chair cannot leave that
        prediction by 0.1 m or 0.1 rad within ODOM_MAX_GAP_S (5 m/s), so the frame moved: a
        reset or a localisation correction. The memory and the tracks move with it
        (ScanAssist.move_frame) and the commands say so for ODOM_JUMP_REPORT_S.
        """
        predicted = self.pose_at(now)
        assert predicted is not None
        moved = math.hypot(pose[0] - predicted[0], pose[1] - predicted[1])
        turned = (pose[2] - predicted[2] + math.pi) % (2.0 * math.pi) - math.pi
        if moved <= ODOM_JUMP_M and abs(turned) <= ODOM_JUMP_RAD:
            return
        self.scan.move_frame(predicted, pose)
        self.odometry_jumps += 1
        self._odom_jump_time = now
        self._odom_jump_note = (f'odometry jumped {moved:.2f} m / {math.degrees(turned):+.0f} '
                                'deg: the remembered hazards kept their place relative to '
                                'the chair')

    def pose_at(self, t: float) -> tuple[float, float, float] | None:
        """Return the chair's pose at t [s]: the last odometry moved on by its twist.

        The step is limited to sensor_timeout either way (older odometry is a fail-safe).
        None before the first odometry.
        """
        if self._pose is None:
            return None
        t0, x, y, heading, v, omega = self._pose
        limit = self.params.sensor_timeout
        return unicycle_step((x, y, heading), v, omega, min(max(t - t0, -limit), limit))

    def on_scan(self, now: float, bearings: ArrayLike, ranges: ArrayLike, range_min: float,
                range_max: float, near: ArrayLike = 0.0, capture_age: float = math.nan,
                stamp: float = math.nan, source: str = '') -> str:
        """Take a hazard_scan (LaserScan fields [rad, m]) received at now; '' or why not.

        near [m]: per bearing, the nearest floor the camera sees (the scan's intensities):
        hazards remembered nearer than it are below the view and kept. The scan is placed
        at the pose of its capture (now - capture_age); a scan stamped in the future or older
        than sensor_timeout, one without odometry, or with fields that do not fit is ignored
        (the scan then falls silent: fail-safe after sensor_timeout). Corridor mode: unused.
        source: the observation source's name ('': the first, the front camera without
        observation_sources), its bearings about its mounting's yaw from its place
        (core/sources.py), its age checked against its source_timeout.
        """
        if self.params.mode != 'scan':
            return ''
        try:
            state = self.health.get(source)
        except UnknownNameError as error:
            self.sensor_warning = f'{error.args[0]}: ignored'
            return self.sensor_warning
        implicit = self.health.implicit
        problem = self._age_problem('hazard scan' if implicit else state.name, capture_age,
                                    None if implicit else state.params.source_timeout)
        angles = np.asarray(bearings, float).reshape(-1)
        values = np.asarray(ranges, float).reshape(-1)
        limits = np.asarray(near, float).reshape(-1)
        if not problem and (angles.size != values.size or not np.all(np.isfinite(angles))):
            problem = (f'hazard scan has {values.size} ranges for {angles.size} bearings '
                       'or bearings not finite')
        if not problem and limits.size not in (1, values.size):
            problem = f'hazard scan has {limits.size} near limits for {values.size} ranges'
        if not problem and not (math.isfinite(range_max) and range_max > 0.0
                                and math.isfinite(range_min) and range_min >= 0.0):
            problem = f'hazard scan range_min {range_min!r} / range_max {range_max!r} m invalid'
        age = min(max(capture_age, 0.0), self.params.sensor_timeout if implicit
                  else state.params.source_timeout) if math.isfinite(capture_age) else 0.0
        pose = self.pose_at(now - age)
        if not problem and pose is None:
            # held for the first odometry (the chair stands still before it drives)
            self._pending_scan = (now, angles, values, range_min, range_max, limits,
                                  capture_age, stamp, source)
            problem = 'hazard scan before any odometry'
        if problem:
            self.sensor_warning = problem + ': ignored'
            return self.sensor_warning
        assert pose is not None
        limits = np.where(np.isnan(limits), 0.0, limits)
        if values.size > MAX_SCAN_BINS:
            angles, values, limits = decimate_scan(angles, values, limits, MAX_SCAN_BINS)
            self.scan_bins_decimated += 1
        self.scan.add_scan(now - age, pose, angles, values, range_min, range_max,
                           limits if limits.size > 1 else float(limits[0]), state.index,
                           state.params.mounting)
        state.take(now, bool(np.any(~np.isnan(values))))
        self._scan_time = now
        self._range_stamp = float(stamp)
        self.sensor_warning = ''
        return ''

    def on_source(self, now: float, name: str, scan: SourceScan, capture_age: float = math.nan,
                  stamp: float = math.nan) -> str:
        """Take an observation source's message as a SourceScan (core/sources.py); on_scan."""
        return self.on_scan(now, scan.bearings, scan.ranges, scan.range_min, scan.range_max,
                            scan.near, capture_age, stamp, name)

    def on_clock_jump(self, now: float, jump: float) -> None:
        """Take a clock jump of jump [s] (negative: back): every input is stale from now on."""
        self.clock_jumps += 1
        self._joy = _Human()
        self._twist = _Human()
        self._range = _Stamped()
        self._estimate = _EstimateState()
        self._range_capture = -math.inf
        self._bound_reading = (-math.inf, math.nan)
        self._bound_delivery = -math.inf
        self._recent_speed.clear()
        self._pose, self._scan_time = None, -math.inf
        for state in self.health.states:
            state.forget()
        self.scan.reset(HazardMemory(self.params.hazard_memory_time,
                                     self.params.hazard_memory_time), HazardTracker())
        self.motion = ChairMotionBound(self._response(self.params))
        self.motion.restart(now, max(self.motion.velocity,
                                     self._last_total * WHILL_GAIN_MPS_PER_PCT))
        self.free.reset()                     # its places were on the old time base
        self._last_step = now
        self._jump_time = now
        self._jump_note = f'clock jumped {jump:+.3f} s: every input taken as stale'

    def _check_clock(self, now: float) -> None:
        latest = max(self._joy.time, self._twist.time, self._range.time, self._estimate.time,
                     self._scan_time, self._pose[0] if self._pose else -math.inf,
                     self._last_step)
        if latest > now + CLOCK_SKEW_TOLERANCE_S:
            self.on_clock_jump(now, now - latest)
        if self._jump_time > now:
            self._jump_time = now

    def _human(self, now: float) -> tuple[float, float, str, str]:
        """Return (u_h %, turn, source, note) by INPUT_SOURCES priority."""
        p = self.params
        if now - self._joy.time <= p.joy_timeout:
            note = ('cmd_vel_in ignored: the joystick has priority'
                    if now - self._twist.time <= p.joy_timeout else '')
            return self._joy.forward_pct, self._joy.turn, 'joy', note
        if now - self._twist.time <= p.joy_timeout:
            if p.require_enable_button:
                return 0.0, 0.0, '', 'cmd_vel_in needs the enable button: u_h = 0'
            return self._twist.forward_pct, self._twist.turn, 'cmd_vel_in', ''
        return 0.0, 0.0, '', 'joystick silent: u_h = 0'

    # -- output
    def failsafe_ramp(self, u_h: float, dt: float) -> float:
        """Return the fail-safe command [%]: the last one ramped down to 0 over dt [s].

        At failsafe_deceleration, never forward of the rider's u_h [%], never reversing.
        """
        p = self.params
        ramp = max(self._last_total - p.failsafe_deceleration / WHILL_GAIN_MPS_PER_PCT * dt, 0.0)
        return min(u_h, ramp)

    def command_limit(self, now: float, total: float, available: float,
                      delivered: float) -> float:
        """Return total [%] limited so the fall-back needs at most available [m].

        available: the distance left to the margin (+Inf: the limit is off); delivered [s]:
        when the reading it comes from was received. A forward command needs available less
        cbar x late_reading_allowance; without that reserve the chair stops, and a reverse
        comes only where the fall-back needs more than available itself (docs/BOUND.md).
        """
        p = self.params
        if available == math.inf:
            self.command_limit_pct = math.inf
            return total
        reverse = p.reverse_limit_pct * WHILL_GAIN_MPS_PER_PCT
        closing = min(p.closing_speed, reverse)
        hold, high = WATCHDOG_HOLD / p.rate, total * WHILL_GAIN_MPS_PER_PCT
        # forward only with the reserve of late_reading_allowance of bound ageing (cbar x
        # it); short of it the chair stops, and backs off only where the bound itself needs
        # it: a chair the limit brought to rest did so on the knife-edge, and every late
        # frame backed it off in one step (sensor-dropout with the footprint: 37 commands to
        # -0.34 m/s at rest)
        reserve = closing * p.late_reading_allowance
        limit = self.motion.command_limit(now, available - reserve, hold, closing, -reverse,
                                          high)
        if limit < 0.0 and reserve > 0.0:
            limit = min(self.motion.command_limit(now, available, hold, closing, -reverse,
                                                  high), 0.0)
        limit /= WHILL_GAIN_MPS_PER_PCT
        if now - delivered > BOUND_MAX_AGE_S:
            # a dead camera (no reading delivered for BOUND_MAX_AGE_S) stops the chair, never
            # backs it; timed from the delivery, not the capture: a late reading is still a
            # bound (its age is in r_lb), and a 0.97 s silence with 60 ms of latency kept
            # reversing for 27 ms less than the fall-back needed (issue 22)
            limit = max(limit, 0.0)
        self.command_limit_pct = limit
        return min(total, limit)

    def _free_limit(self, now: float, total: float, notes: list[str]) -> float:
        """Return total [%] limited so the chair can stop its keep-out short of unseen floor.

        The end of the floor seen free is a still place: the fall-back is a stop (closing
        speed 0, never a retreat: unknown space does not come closer), planned as the range
        bound's (ChairMotionBound.command_limit) on the distance left, end - X(now) - delta
        - keep_out_ahead (the point's margin, or the footprint's front and clearance).
        A reverse command passes.
        """
        p = self.params
        if not p.robust_range_bound or not self.free.received:
            return total
        distance = self.free.distance(self.motion.position(now))
        self.free_distance = distance
        if not total > 0.0:
            return total
        available = distance - p.range_error_bound - p.keep_out_ahead
        limit = self.motion.command_limit(
            now, available, WATCHDOG_HOLD / p.rate, 0.0, 0.0,
            total * WHILL_GAIN_MPS_PER_PCT) / WHILL_GAIN_MPS_PER_PCT
        if limit < total - 0.5:
            why = (': no floor seen free beyond the near edge of the view (dark floor, covered '
                   'lens, a step or an object on it)') if self.free.blind else ''
            notes.append(f'seen-free floor ends {max(distance, 0.0):.2f} m ahead{why}: '
                         'slowing to stop before it')
        return min(total, limit)

    def due(self, now: float) -> bool:
        """Return whether the watchdog timer should step at now.

        Timer-only (step_on_input false): always. Otherwise when the last step is at least
        half a period old, so commands are never more than WATCHDOG_HOLD / rate apart.
        """
        p = self.params
        return not p.step_on_input or now - self._last_step >= 0.5 / p.rate - 1e-9

    def stop_sent(self, now: float) -> None:
        """Record a stop the node sent outside step() (leaving the active state) at now [s]."""
        self._last_total = 0.0
        self.motion.record(now, 0.0)

    def step(self, now: float) -> AssistCommand:
        """Return the command for time now [s].

        Called by the watchdog timer and, with step_on_input, on every range and joystick
        message.
        """
        p = self.params
        self._check_clock(now)
        self.motion.advance(now)
        dt = now - self._last_step if math.isfinite(self._last_step) else 1.0 / p.rate
        dt = min(max(dt, 0.0), 0.5)
        self._last_step = now
        notes = []
        u_h, turn, source, note = self._human(now)
        if note:
            notes.append(note)
        total, turn, h, i_val, j_val, intervening, failsafe = self.mode.step(now, dt, u_h, turn,
                                                                           notes)
        total = max(-p.input_limit, min(p.input_limit, total))
        limited = total
        if p.robust_range_bound:
            # the fall-back with the chair's response (docs/BOUND.md), each mode on its own
            # distance (the scan filter plans as if the chair followed its command at once)
            total = self.mode.limit(now, total)
        total = self._free_limit(now, total, notes)
        behind = self.mode.blind_behind(now) if total < 0.0 else ''
        if behind:
            # a rear source is silent: the reverse ramps down, as the forward command does
            # when nothing sees ahead (the rider's, the filter's and the limit's alike)
            total = max(total, min(self._last_total + p.failsafe_deceleration /
                                   WHILL_GAIN_MPS_PER_PCT * dt, 0.0))
            failsafe = failsafe or behind
        # the range bound and the seen-free rule change the rider's input too
        intervening = intervening or total < limited
        # the assist never reverses faster than its limit; the rider's own reverse stays
        # (unless a silent rear source ramps it down)
        if not behind:
            total = max(total, min(u_h, -p.reverse_limit_pct))
        self._last_total = total
        self.motion.record(now, total * WHILL_GAIN_MPS_PER_PCT)
        level = Level.OK
        if self.input_warning or self.sensor_warning or notes:
            level = Level.WARN
        if failsafe:
            level = Level.ERROR
            notes.insert(0, 'fail-safe: ' + failsafe)
        if 0.0 <= now - self._odom_jump_time <= ODOM_JUMP_REPORT_S:
            level = max(level, Level.WARN)
            notes.append(self._odom_jump_note)
        if now - self._jump_time <= CLOCK_JUMP_REPORT_S:
            level = Level.ERROR
            notes.insert(0, self._jump_note)
        if self.bypass_publishers:
            level = Level.ERROR
            notes.insert(0, f'{self.bypass_publishers} other publisher(s) on the command '
                         'topics bypass the safety filter')
        if self.sensor_warning:
            notes.append(self.sensor_warning)
        if self.input_warning:
            notes.append('input rejected: ' + self.input_warning)
        reason = '; '.join(notes) if notes else ('intervening' if intervening else 'ok')
        return AssistCommand(total=total, turn=turn, u_h=u_h, u=total - u_h, h=h, I=i_val,
                             J=j_val, intervening=intervening, failsafe=bool(failsafe),
                             level=level, reason=reason, source=source,
                             range_stamp=self._range_stamp)


__all__ = ['BOUND_MAX_AGE_S', 'CLOCK_JUMP_REPORT_S', 'INPUT_SOURCES', 'JOY_FLOOD_HZ',
           'JOY_STEP_MIN_S', 'MAX_SCAN_BINS', 'ODOM_JUMP_REPORT_S', 'AssistLogic',
           'decimate_scan']
