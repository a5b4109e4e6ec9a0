# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""whill_sim_node's logic (no rclpy): a WHILL Model CR following its Joy or Twist command.

Eq. (4.76) with |input| <= 100 %, optional acceleration and braking limits and a delay.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

from zcbf_assist.core.parameters import spec, validate
from zcbf_assist.core.unicycle import WHILL_TURN_RATE_LIMIT
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT


@dataclass(frozen=True)
class WhillSimParams:
    """whill_sim_node parameters."""

    rate: float = spec(100.0, unit='Hz', low=1.0, high=1000.0, description='odometry rate')
    acceleration_limit: float = spec(0.0, unit='m/s^2', low=0.0, high=100.0,
                                     description='WHILL acceleration limit, 0 = none')
    braking_limit: float = spec(
        0.0, unit='m/s^2', low=0.0, high=100.0,
        description='deceleration of forward motion toward a lower command (0 = '
                    'acceleration_limit; the WHILL factory profile: 1.25)')
    command_timeout: float = spec(0.0, unit='s', low=0.0, high=100.0,
                                  description='stop after this silence, 0 = hold like the '
                                              'real driver')
    actuation_delay: float = spec(0.0, unit='s', low=0.0, high=1.0,
                                  description='a command acts this long after it arrives')
    x0: float = spec(0.0, unit='m', description='initial chair position')

    def __post_init__(self) -> None:
        """Validate."""
        validate(self)


class WhillSimLogic:
    """WHILL Model CR: eq. (4.76) with |input| <= 100 %, optional acceleration limits and delay.

    A command arriving at t acts from t + actuation_delay; the velocity then moves toward it at
    most at acceleration_limit (0: at once, as eq. 4.76), forward motion braked toward a lower
    command at braking_limit (0: acceleration_limit).
    """

    def __init__(self, params: WhillSimParams | None = None) -> None:
        """Start at rest at x0."""
        self.params = params or WhillSimParams()
        self.position = self.params.x0
        self.velocity = 0.0
        self.command_pct = 0.0
        self.turn = 0.0
        self._command_time = -math.inf
        self._pending: list[tuple[float, float, float]] = []   # acts at, %, turn

    def _take(self, now: float, pct: float, turn: float) -> None:
        if self.params.actuation_delay > 0.0:
            self._pending.append((now + self.params.actuation_delay, pct, turn))
        else:
            self.command_pct, self.turn = pct, turn
        self._command_time = now

    def command_age(self, now: float) -> float:
        """Return the time [s] since the last command taken (inf: none yet)."""
        return now - self._command_time

    def on_joy(self, now: float, axes: Sequence[float]) -> bool:
        """Take /whill/controller/joy: axes[1] * 100 % is front, axes[0] the turn."""
        if len(axes) < 2 or not all(math.isfinite(a) for a in axes[:2]):
            return False
        self._take(now, max(-100.0, min(100.0, 100.0 * float(axes[1]))), float(axes[0]))
        return True

    def on_cmd_vel(self, now: float, linear_x: float, angular_z: float) -> bool:
        """Take /whill/controller/cmd_vel: v [m/s] -> % through eq. (4.76), omega [rad/s].

        The turn is kept as the Joy's axis: omega / WHILL_TURN_RATE_LIMIT, clipped to 1.
        """
        if not (math.isfinite(linear_x) and math.isfinite(angular_z)):
            return False
        self._take(now, max(-100.0, min(100.0, linear_x / WHILL_GAIN_MPS_PER_PCT)),
                   max(-1.0, min(1.0, angular_z / WHILL_TURN_RATE_LIMIT)))
        return True

    def step(self, now: float, dt: float) -> None:
        """Advance the chair by dt [s] (to now), exactly, with the commands acting over it."""
        t = now - dt
        while self._pending and self._pending[0][0] < now:
            acts = max(self._pending[0][0], t)
            self._advance(acts, acts - t)
            t = acts
            _, self.command_pct, self.turn = self._pending.pop(0)
        self._advance(now, now - t)

    def _advance(self, now: float, dt: float) -> None:
        p = self.params
        if dt <= 0.0:
            return
        command = self.command_pct
        if p.command_timeout > 0 and now - self._command_time > p.command_timeout:
            command = 0.0
        target = command * WHILL_GAIN_MPS_PER_PCT
        if self.velocity > 0.0 and target < self.velocity and p.braking_limit > 0.0:
            # braking forward motion: at braking_limit down to max(target, 0), then on
            dt -= self._ramp(max(target, 0.0), dt, p.braking_limit)
        if dt > 0.0:
            dt -= self._ramp(target, dt, p.acceleration_limit)
        self.position += self.velocity * dt      # the rest of the step at the target

    def _ramp(self, target: float, dt: float, accel: float) -> float:
        """Move the velocity toward target at accel [m/s^2] (0: at once) for at most dt [s].

        Advances the position over the ramp; returns its duration [s] (dt if the target is
        not reached).
        """
        if accel <= 0.0:
            self.velocity = target
            return 0.0
        reach = abs(target - self.velocity) / accel
        if reach >= dt:
            new_velocity = self.velocity + math.copysign(accel * dt, target - self.velocity)
            self.position += 0.5 * (self.velocity + new_velocity) * dt
            self.velocity = new_velocity
            return dt
        self.position += 0.5 * (self.velocity + target) * reach
        self.velocity = target
        return reach


__all__ = ['WhillSimLogic', 'WhillSimParams']
