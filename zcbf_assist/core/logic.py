# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Message-level logic of the observer, assist and WHILL-simulator nodes (no rclpy).

The live nodes and the offline mode call exactly these classes; times are seconds (float),
`now` is the node's clock, `stamp` a message header stamp.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
import math
from typing import Sequence

from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.observer import HighGainObserver, ObserverGains
from zcbf_assist.core.wheelchair import (
    WHILL_GAIN_MPS_PER_PCT,
    AssistOutput,
    AssistStatus,
    WheelchairAssist,
    WheelchairBarrier,
)


class Level(IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ParameterError(name, f'must be finite and > 0, got {value!r}')


# ---------------------------------------------------------------------------- observer
@dataclass(frozen=True)
class ObserverParams:
    """observer_node parameters (eq. 4.69 gains and the re-initialisation rules)."""

    alpha1: float = 3.0
    alpha2: float = 2.0
    epsilon: float = 0.5          # s
    jump_threshold: float = 0.5   # m: a measurement this far from z1 re-initialises
    gap_timeout: float = 0.5      # s without a finite range re-initialises
    settle_time: float = 1.5      # s after a re-initialisation before 'converged' (3 eps)
    odom_timeout: float = 0.2     # s: older odometry is not used
    initial_state: tuple[float, float] | None = None   # z0: first measurement uses it, converged

    def __post_init__(self) -> None:
        """Validate (the gains through ObserverGains)."""
        ObserverGains(self.alpha1, self.alpha2, self.epsilon)
        for name in ('jump_threshold', 'gap_timeout', 'odom_timeout'):
            _positive(name, getattr(self, name))
        if not (math.isfinite(self.settle_time) and self.settle_time >= 0):
            raise ParameterError('settle_time', f'must be >= 0, got {self.settle_time!r}')


@dataclass(frozen=True)
class Estimate:
    """Observer output: obstacle position z1 [m], velocity z2 [m/s] at stamp [s]."""

    stamp: float
    position: float
    velocity: float
    converged: bool
    reason: str


class ObserverLogic:
    """High-gain observer (4.69) on x_o = range + x_chair with re-initialisation."""

    def __init__(self, params: ObserverParams | None = None) -> None:
        """Start uninitialised."""
        self.params = params or ObserverParams()
        p = self.params
        self.observer = HighGainObserver(ObserverGains(p.alpha1, p.alpha2, p.epsilon))
        self._initialised = False
        self._used_initial = False
        self._last_stamp = -math.inf
        self._last_finite = -math.inf
        self._converged_at = math.inf
        self._odom: tuple[float, float, float] | None = None   # stamp, x, v
        self._model: tuple[float, float, float] = (-math.inf, 0.0, 0.0)  # stamp, x, v
        self.rejected_stamps = 0
        self.reinitialisations = 0

    def on_odom(self, stamp: float, position: float, velocity: float) -> None:
        """Take the chair's odometry x [m], v [m/s]."""
        if math.isfinite(position) and math.isfinite(velocity):
            self._odom = (stamp, position, velocity)

    def on_command(self, stamp: float, velocity: float) -> None:
        """Take the commanded chair velocity [m/s] (used when odometry is absent)."""
        if not math.isfinite(velocity):
            return
        t0, x0, v0 = self._model
        x = x0 + v0 * (stamp - t0) if math.isfinite(t0) else x0
        self._model = (stamp, x, velocity)

    def chair_position(self, stamp: float) -> float:
        """Return the chair position [m] at stamp: odometry extrapolated, else the model."""
        if self._odom is not None and abs(stamp - self._odom[0]) <= self.params.odom_timeout:
            t0, x0, v0 = self._odom
            return x0 + v0 * (stamp - t0)
        t0, x0, v0 = self._model
        return x0 + v0 * (stamp - t0) if math.isfinite(t0) else x0

    def _reset(self, stamp: float, position: float, reason: str) -> str:
        p = self.params
        if p.initial_state is not None and not self._used_initial:
            self.observer.reset(*p.initial_state)
            self._converged_at = stamp
            self._used_initial = True
            reason = 'initialised from initial_state'
        else:
            self.observer.reset(position, 0.0)
            self._converged_at = stamp + p.settle_time
            self.reinitialisations += 1
        self._initialised = True
        return reason

    def on_range(self, stamp: float, value: float) -> Estimate | None:
        """Process a range [m] stamped at capture time; return the estimate (None: rejected)."""
        if not stamp > self._last_stamp:
            self.rejected_stamps += 1
            return None
        dt = stamp - self._last_stamp
        self._last_stamp = stamp
        if not math.isfinite(value):
            if value == math.inf:
                self._initialised = False      # nothing in view: re-initialise on appearance
                return Estimate(stamp, math.inf, 0.0, False, 'nothing in view')
            return Estimate(stamp, self.observer.position, self.observer.velocity, False,
                            'range NaN or -inf: estimate held, not converged')
        measured = value + self.chair_position(stamp)
        reason = 'ok'
        if not self._initialised:
            reason = self._reset(stamp, measured, 'obstacle appeared: re-initialised')
        elif stamp - self._last_finite > self.params.gap_timeout:
            reason = self._reset(stamp, measured, 'range came back after a gap: re-initialised')
        elif abs(measured - self.observer.position) > self.params.jump_threshold:
            reason = self._reset(stamp, measured, 'range jumped: re-initialised')
        else:
            self.observer.update(measured, dt)
        self._last_finite = stamp
        converged = stamp >= self._converged_at
        if reason == 'ok' and not converged:
            reason = 'settling after re-initialisation'
        return Estimate(stamp, self.observer.position, self.observer.velocity, converged, reason)


# ------------------------------------------------------------------------------- assist
@dataclass(frozen=True)
class AssistParams:
    """assist_node parameters (dissertation section 4.3 values as defaults)."""

    eta1: float = 0.5
    eta2: float = 0.0
    gamma: float = 1e-4
    margin: float = 0.3
    curvature: float = 0.01
    simplified_barrier: bool = False
    input_limit: float = 100.0        # %
    rate: float = 100.0               # Hz
    joy_timeout: float = 0.5          # s
    sensor_timeout: float = 0.2       # s
    failsafe_deceleration: float = 1.33   # m/s^2 (WHILL speed profile)
    axis_linear: int = 1
    scale_linear: float = 1.0
    axis_angular: int = 0
    scale_angular: float = 1.0
    enable_button: int = -1
    require_enable_button: bool = False
    output: str = 'both'              # joy, twist or both

    def __post_init__(self) -> None:
        """Validate every field; ParameterError names it."""
        if self.output not in ('joy', 'twist', 'both'):
            raise ParameterError('output', f"must be 'joy', 'twist' or 'both', got "
                                 f'{self.output!r}')
        for name in ('eta1', 'gamma', 'curvature', 'input_limit', 'rate', 'joy_timeout',
                     'sensor_timeout', 'failsafe_deceleration'):
            _positive(name, getattr(self, name))
        if not (math.isfinite(self.eta2) and self.eta2 >= 0):
            raise ParameterError('eta2', f'must be >= 0, got {self.eta2!r}')
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise ParameterError('margin', f'must be >= 0, got {self.margin!r}')
        if self.input_limit > 100.0:
            raise ParameterError('input_limit', f'must be <= 100 %, got {self.input_limit!r}')
        for name in ('axis_linear', 'axis_angular'):
            if getattr(self, name) < 0:
                raise ParameterError(name, f'must be >= 0, got {getattr(self, name)!r}')
        for name in ('scale_linear', 'scale_angular'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ParameterError(name, f'must be in [0, 1], got {value!r}')

    def controller(self) -> WheelchairAssist:
        """Return the ISCSf-ZCBF controller (4.83)-(4.85) with these parameters."""
        return WheelchairAssist(
            WheelchairBarrier(self.margin, self.curvature, self.simplified_barrier),
            QuadraticClassK(self.eta1, self.eta2), ReciprocalBeta(self.gamma), self.input_limit)


#: Labels of the assist/state vector (std_msgs/Float64MultiArray), see AssistCommand.vector().
STATE_LABELS = ('total_pct', 'u_h_pct', 'u_pct', 'h', 'I', 'J', 'intervening', 'failsafe',
                'level')


@dataclass(frozen=True)
class AssistCommand:
    """One assist output: the total input [%], turn command [-1, 1] and the internals."""

    total: float
    turn: float
    u_h: float
    u: float
    h: float
    I: float  # noqa: E741
    J: float
    intervening: bool
    failsafe: bool
    level: Level
    reason: str

    def vector(self) -> list[float]:
        """Return the internals in STATE_LABELS order (units: %, %, %, m, m/s, m/s, -)."""
        return [float(self.total), float(self.u_h), float(self.u), float(self.h),
                float(self.I), float(self.J), float(self.intervening), float(self.failsafe),
                float(int(self.level))]


@dataclass
class _Stamped:
    time: float = -math.inf
    value: float = math.nan


@dataclass
class _EstimateState:
    time: float = -math.inf
    velocity: float = math.nan
    converged: bool = False


@dataclass
class AssistLogic:
    """Timer-driven assist: joystick and sensors in, one command per step, always."""

    params: AssistParams = field(default_factory=AssistParams)

    def __post_init__(self) -> None:
        """Build the controller and empty input state."""
        self.controller = self.params.controller()
        self._joy = _Stamped()
        self._turn = 0.0
        self._range = _Stamped()
        self._estimate = _EstimateState()
        self._last_total = 0.0
        self._last_step = -math.inf
        self._min_range = 0.0
        self._range_stamp = -math.inf
        self.bypass_publishers = 0
        self.input_warning = ''

    def set_params(self, params: AssistParams) -> None:
        """Apply new (validated) parameters."""
        self.params = params
        self.controller = params.controller()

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
        linear = max(-1.0, min(1.0, linear))
        turn = max(-1.0, min(1.0, turn))
        self._joy = _Stamped(now, 100.0 * p.scale_linear * linear)
        self._turn = p.scale_angular * turn
        self.input_warning = ''
        return ''

    def on_twist(self, now: float, linear_x: float, angular_z: float) -> str:
        """Take a geometry_msgs/Twist human input (v [m/s] -> % through eq. 4.76)."""
        if not (math.isfinite(linear_x) and math.isfinite(angular_z)):
            return self._reject('cmd_vel_in not finite')
        pct = max(-100.0, min(100.0, linear_x / WHILL_GAIN_MPS_PER_PCT))
        self._joy = _Stamped(now, pct)
        self._turn = max(-1.0, min(1.0, angular_z))
        self.input_warning = ''
        return ''

    def _reject(self, reason: str) -> str:
        self.input_warning = reason
        return reason

    def on_range(self, now: float, value: float, min_range: float = math.nan,
                 stamp: float = math.nan) -> None:
        """Take the depth node's range [m] (REP 117 values) received at now.

        min_range [m] is the Range message's field: with -Inf (obstacle too close to measure)
        the obstacle is at most min_range away, and the guard of step() uses that bound.
        stamp [s] is the capture time (header.stamp); step() predicts the range forward from
        it (see _predicted_range). Without it, the reception time is used.
        """
        value = float(value)
        if math.isfinite(value) and value < 0.0:
            self._reject(f'range {value!r} m is negative (REP 117: not a range): taken as NaN')
            value = math.nan
        self._range = _Stamped(now, value)
        self._range_stamp = float(stamp) if math.isfinite(stamp) and stamp <= now else now
        if math.isfinite(min_range) and min_range >= 0.0:
            self._min_range = float(min_range)

    def on_estimate(self, now: float, velocity: float, converged: bool) -> None:
        """Take the observer's velocity estimate [m/s] received at now."""
        self._estimate = _EstimateState(now, float(velocity), bool(converged))

    # -- output
    def _guard(self, now: float, value: float, command: float) -> AssistOutput | None:
        """Return the filter of the fail-safe command [%] on what is still known, or None.

        Two fail-safes keep a usable bound on the obstacle: an observer that is settling after
        a re-initialisation (range and a rough velocity estimate, eq. 4.69, still fresh) and
        an obstacle closer than min_range (-Inf: the range is at most min_range; the held
        estimate, or 0 m/s when stale). The fail-safe ramp stays an upper bound: the guard can
        only take the command further back, never forward.
        """
        p = self.params
        fresh = (now - self._estimate.time <= p.sensor_timeout
                 and math.isfinite(self._estimate.velocity))
        if value == -math.inf:
            velocity = self._estimate.velocity if fresh else 0.0
            return self.controller.evaluate_one(self._min_range, velocity, command)
        if (math.isfinite(value) and fresh and not self._estimate.converged
                and now - self._range.time <= p.sensor_timeout):
            return self.controller.evaluate_one(self._predicted_range(now, value),
                                                self._estimate.velocity, command)
        return None

    def _predicted_range(self, now: float, value: float) -> float:
        """Return the range [m] predicted from its capture time to now, never larger.

        Between frames (and over the camera-to-node latency) the range shrinks by
        (chair velocity - obstacle velocity) * age; the chair velocity is the last command
        through eq. (4.76), the obstacle's the observer estimate (4.69). Only a shrinking range
        is applied, so the prediction can only make the filter more careful.
        """
        age = min(max(now - self._range_stamp, 0.0), self.params.sensor_timeout)
        closing = self._last_total * WHILL_GAIN_MPS_PER_PCT - self._estimate.velocity
        if not (math.isfinite(closing) and closing > 0.0):
            return value
        return max(value - closing * age, 0.0)

    def step(self, now: float) -> AssistCommand:
        """Return the command for time now [s] (called at params.rate)."""
        p = self.params
        dt = now - self._last_step if math.isfinite(self._last_step) else 1.0 / p.rate
        dt = min(max(dt, 0.0), 0.5)
        self._last_step = now
        notes = []
        if now - self._joy.time <= p.joy_timeout:
            u_h, turn = self._joy.value, self._turn
        else:
            u_h, turn = 0.0, 0.0
            notes.append('joystick silent: u_h = 0')
        failsafe = ''
        value = self._range.value
        if now - self._range.time > p.sensor_timeout:
            failsafe = 'range silent longer than sensor_timeout'
        elif math.isnan(value):
            failsafe = 'range NaN (the frame told nothing)'
        elif value == -math.inf:
            failsafe = 'obstacle closer than min_range'
        elif value != math.inf:
            if now - self._estimate.time > p.sensor_timeout:
                failsafe = 'obstacle estimate silent longer than sensor_timeout'
            elif not math.isfinite(self._estimate.velocity):
                failsafe = 'obstacle estimate not finite'
            elif not self._estimate.converged:
                failsafe = 'observer not yet converged'
        h = i_val = j_val = math.nan
        intervening = False
        if failsafe:
            ramp = max(self._last_total - p.failsafe_deceleration / WHILL_GAIN_MPS_PER_PCT * dt,
                       0.0)
            total = min(u_h, ramp)
            guard = self._guard(now, value, total)
            if guard is not None and guard.total < total:
                # the filter on the best bound still known asks for more: back off
                total = float(guard.total)
                h, i_val, j_val = float(guard.h), float(guard.I), float(guard.J)
                intervening = True
        elif value == math.inf:
            total = max(-p.input_limit, min(p.input_limit, u_h))
            h = math.inf
        else:
            out = self.controller.evaluate_one(self._predicted_range(now, value),
                                               self._estimate.velocity, u_h)
            total = float(out.total)
            h, i_val, j_val = float(out.h), float(out.I), float(out.J)
            intervening = bool(out.intervening)
            if int(out.status) == int(AssistStatus.OUTSIDE_SAFE_SET):
                notes.append('inside the safety margin: full retreat')
            elif int(out.status) == int(AssistStatus.INVALID_INPUT):
                failsafe = 'filter input invalid'
        total = max(-p.input_limit, min(p.input_limit, total))
        self._last_total = total
        level = Level.OK
        if self.input_warning or notes:
            level = Level.WARN
        if failsafe:
            level = Level.ERROR
            notes.insert(0, 'fail-safe: ' + failsafe)
        if self.bypass_publishers:
            level = Level.ERROR
            notes.insert(0, f'{self.bypass_publishers} other publisher(s) on the command '
                         'topics bypass the safety filter')
        if self.input_warning:
            notes.append('input rejected: ' + self.input_warning)
        reason = '; '.join(notes) if notes else ('intervening' if intervening else 'ok')
        return AssistCommand(total=total, turn=turn, u_h=u_h, u=total - u_h, h=h, I=i_val,
                             J=j_val, intervening=intervening, failsafe=bool(failsafe),
                             level=level, reason=reason)


# ---------------------------------------------------------------------------- WHILL sim
@dataclass(frozen=True)
class WhillSimParams:
    """whill_sim_node parameters."""

    rate: float = 100.0            # Hz of odometry
    acceleration_limit: float = 0.0   # m/s^2, 0 = none (eq. 4.76 exactly)
    command_timeout: float = 0.0   # s, 0 = hold the last command as the real driver does
    x0: float = 0.0

    def __post_init__(self) -> None:
        """Validate."""
        _positive('rate', self.rate)
        for name in ('acceleration_limit', 'command_timeout'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(name, f'must be >= 0, got {value!r}')


class WhillSimLogic:
    """WHILL Model CR: eq. (4.76) with |input| <= 100 %, optional acceleration limit."""

    def __init__(self, params: WhillSimParams | None = None) -> None:
        """Start at rest at x0."""
        self.params = params or WhillSimParams()
        self.position = self.params.x0
        self.velocity = 0.0
        self.command_pct = 0.0
        self.turn = 0.0
        self._command_time = -math.inf

    def on_joy(self, now: float, axes: Sequence[float]) -> bool:
        """Take /whill/controller/joy: axes[1] * 100 % is front, axes[0] the turn."""
        if len(axes) < 2 or not all(math.isfinite(a) for a in axes[:2]):
            return False
        self.command_pct = max(-100.0, min(100.0, 100.0 * float(axes[1])))
        self.turn = float(axes[0])
        self._command_time = now
        return True

    def on_cmd_vel(self, now: float, linear_x: float, angular_z: float) -> bool:
        """Take /whill/controller/cmd_vel: v [m/s] -> % through eq. (4.76)."""
        if not (math.isfinite(linear_x) and math.isfinite(angular_z)):
            return False
        self.command_pct = max(-100.0, min(100.0, linear_x / WHILL_GAIN_MPS_PER_PCT))
        self.turn = angular_z
        self._command_time = now
        return True

    def step(self, now: float, dt: float) -> None:
        """Advance the chair by dt [s] with the held command."""
        p = self.params
        command = self.command_pct
        if p.command_timeout > 0 and now - self._command_time > p.command_timeout:
            command = 0.0
        target = command * WHILL_GAIN_MPS_PER_PCT
        if p.acceleration_limit > 0:
            change = p.acceleration_limit * dt
            new_velocity = min(max(target, self.velocity - change), self.velocity + change)
        else:
            new_velocity = target
        self.position += 0.5 * (self.velocity + new_velocity) * dt if p.acceleration_limit \
            > 0 else new_velocity * dt
        self.velocity = new_velocity
