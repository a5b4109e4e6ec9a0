# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""assist_node's two modes behind one interface: each one's step and its command limit.

AssistLogic (core/logic.py) holds the inputs, the fail-safes shared by both modes and the
output; an AssistMode turns the rider's (u_h [%], turn [-1, 1]) into a ModeStep from them:

* CorridorMode: the dissertation's ISCSf-ZCBF filter (4.83)-(4.85) on obstacle_range, with
  its fail-safes, the turn passed through; the command limit on the range lower bound r_lb
  (docs/BOUND.md);
* ScanMode: the two-input filter on every remembered and tracked hazard of hazard_scan
  (ScanAssist, core/scan_assist.py); the command limit on the straight travel ahead to the first
  of them (travel_to_margin).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple, Protocol

from zcbf_assist.core.assist_params import MOVING_OBSTACLE_SPEED
from zcbf_assist.core.multi_barrier import compile_filter
from zcbf_assist.core.range_bound import range_lower_bound
from zcbf_assist.core.source_health import AHEAD, BEHIND
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, AssistOutput, AssistStatus

if TYPE_CHECKING:
    from zcbf_assist.core.logic import AssistLogic


class ModeStep(NamedTuple):
    """One mode's answer before the shared limits: units %, -, m, m/s, m/s."""

    total: float                #: forward command [%] (eq. 4.76)
    turn: float                 #: turn command [-1, 1]
    h: float                    #: barrier value (the scan mode: the smallest) [m]
    I: float  # noqa: E741      #: L_f h + L_g h u_h of (4.83), corridor mode [m/s]
    J: float                    #: -alpha(h) + ... of (4.84), corridor mode [m/s]
    intervening: bool
    failsafe: str               #: why a fail-safe acts ('' none)


class AssistMode(Protocol):
    """What AssistLogic asks of a mode."""

    def step(self, now: float, dt: float, u_h: float, turn: float, notes: list[str]
             ) -> ModeStep:
        """Return the mode's command for the rider's u_h [%] and turn [-1, 1] at now [s]."""

    def limit(self, now: float, total: float) -> float:
        """Return total [%] limited so the fall-back with the chair's response keeps h >= 0."""

    def blind_behind(self, now: float) -> str:
        """Return why the chair may not reverse now ('' when it may)."""


class CorridorMode:
    """The corridor mode (assist_node's default): the dissertation's 1-D assist."""

    def __init__(self, logic: AssistLogic) -> None:
        """Serve logic (its inputs and parameters)."""
        self.logic = logic

    def step(self, now: float, dt: float, u_h: float, turn: float, notes: list[str]
             ) -> ModeStep:
        """Return the corridor mode's step, (4.83)-(4.85): the turn passes through.

        The dissertation's filter on obstacle_range with the fail-safes around it.
        """
        lg = self.logic
        p = lg.params
        failsafe = ''
        value = lg._range.value
        if now - lg._range.time > p.sensor_timeout:
            failsafe = 'range silent longer than sensor_timeout'
        elif math.isnan(value):
            failsafe = 'range NaN (the frame told nothing)'
        elif value == -math.inf:
            failsafe = 'obstacle closer than min_range'
        elif value != math.inf:
            if now - lg._estimate.time > p.sensor_timeout:
                failsafe = 'obstacle estimate silent longer than sensor_timeout'
            elif not math.isfinite(lg._estimate.velocity):
                failsafe = 'obstacle estimate not finite'
            elif not lg._estimate.converged and not p.robust_range_bound:
                failsafe = 'observer not yet converged'
        h = i_val = j_val = math.nan
        intervening = False
        if failsafe:
            total = lg.failsafe_ramp(u_h, dt)
            guard = self.guard(now, value, total)
            if guard is not None and guard.total < total:
                # the filter on the best bound still known asks for more: back off
                total = float(guard.total)
                h, i_val, j_val = float(guard.h), float(guard.I), float(guard.J)
                intervening = True
        elif value == math.inf:
            total = max(-p.input_limit, min(p.input_limit, u_h))
            h = math.inf
        else:
            distance = self.lower_bound(now) if p.robust_range_bound and \
                p.filter_on_lower_bound else self.predicted_range(now, value)
            velocity = lg._estimate.velocity
            # still = slower than MOVING_OBSTACLE_SPEED over the whole docking_still_time
            speed = lg._recent_speed.value(now)
            weight = p.error_weight(abs(velocity) if math.isnan(speed) else speed) \
                if lg._dockable else p.estimate_error_weight
            out = lg.controller.evaluate_one(distance, velocity, u_h, weight)
            total = float(out.total)
            h, i_val, j_val = float(out.h), float(out.I), float(out.J)
            intervening = bool(out.intervening)
            if p.robust_range_bound and lg._dockable and speed < MOVING_OBSTACLE_SPEED and \
                    h > 0.0 and total < min(u_h, 0.0):
                # docked at a still hazard outside the margin (h > 0): rest. Inside the
                # standoff kappa/eta1 the ISCSf condition (4.84)-(4.85) asks for a reverse
                # that restores h; at rest dh/dt = 0 >= -alpha(h) already holds for a still
                # hazard, and one wrongly called still is the range bound's (limit())
                total = min(u_h, 0.0)
                intervening = total < u_h
            if int(out.status) == int(AssistStatus.OUTSIDE_SAFE_SET):
                notes.append('inside the safety margin: full retreat')
            elif int(out.status) == int(AssistStatus.INVALID_INPUT):
                failsafe = 'filter input invalid'
        return ModeStep(total, turn, h, i_val, j_val, intervening, failsafe)

    def limit(self, now: float, total: float) -> float:
        """Return total [%] limited so the fall-back keeps r_lb above the margin.

        The fall-back: hold the command until the next step (at most 1/rate), then go back at
        cbar (ChairMotionBound.fallback_need). Where nothing was read yet the limit is off.
        """
        lg = self.logic
        bound = self.lower_bound(now)
        lg.range_lower_bound = bound
        return lg.command_limit(now, total, bound - lg.params.margin, lg._bound_delivery)

    def blind_behind(self, now: float) -> str:
        """Return '': the corridor mode has no rear source (the rider's reverse passes)."""
        return ''

    def guard(self, now: float, value: float, command: float) -> AssistOutput | None:
        """Return the filter of the fail-safe command [%] on what is still known, or None.

        Two fail-safes keep a usable bound on the obstacle: an observer that is settling after
        a re-initialisation (range and a rough velocity estimate, eq. 4.69, still fresh) and
        an obstacle closer than min_range (-Inf: the range is at most min(Range.min_range,
        camera_min_depth); the held estimate, or 0 m/s when stale). The fail-safe ramp stays an
        upper bound: the guard can only take the command further back, never forward.
        """
        lg = self.logic
        p = lg.params
        fresh = (now - lg._estimate.time <= p.sensor_timeout
                 and math.isfinite(lg._estimate.velocity))
        if value == -math.inf:
            velocity = lg._estimate.velocity if fresh else 0.0
            return lg.controller.evaluate_one(lg._min_range, velocity, command)
        if (math.isfinite(value) and fresh and not lg._estimate.converged
                and now - lg._range.time <= p.sensor_timeout):
            return lg.controller.evaluate_one(self.predicted_range(now, value),
                                              lg._estimate.velocity, command)
        return None

    def predicted_range(self, now: float, value: float) -> float:
        """Return the range [m] predicted from its capture time to now, never larger.

        Between frames (and over the camera-to-node latency) the range shrinks by
        (chair velocity - obstacle velocity) * age; the chair velocity is the last command
        through eq. (4.76), the obstacle's the observer estimate (4.69). Only a shrinking range
        is applied, so the prediction can only make the filter more careful.
        """
        lg = self.logic
        age = min(max(now - lg._range_capture, 0.0), lg.params.sensor_timeout)
        closing = lg._last_total * WHILL_GAIN_MPS_PER_PCT - lg._estimate.velocity
        if not (math.isfinite(closing) and closing > 0.0):
            return value
        return max(value - closing * age, 0.0)

    def lower_bound(self, now: float) -> float:
        """Return r_lb [m] from the newest non-NaN range (-inf: none, or -Inf read).

        r_lb = r_m - delta - [x(now) - x(t_c)] - cbar (now - t_c) (docs/BOUND.md); +Inf
        stands for max_range (nothing nearer), -Inf for 'anywhere closer than min_range'.
        """
        lg = self.logic
        p = lg.params
        capture, value = lg._bound_reading
        if value == math.inf:
            value = lg._max_range
        if value == -math.inf:
            return -math.inf
        if not (math.isfinite(value) and math.isfinite(capture)):
            return math.inf                   # nothing read yet: the silence fail-safe acts
        return range_lower_bound(value, p.range_error_bound,
                                 lg.motion.displacement(capture, now), now - capture,
                                 p.closing_speed)


class ScanMode:
    """The scan mode: speed and turn filtered together over the hazard scan (issue 14)."""

    def __init__(self, logic: AssistLogic) -> None:
        """Serve logic (its inputs, pose and ScanAssist); compile the filter now.

        The two-input filter's method is compiled on its first use (core/multi_barrier.py:
        about 2 s the first time, 0.1-0.4 s from its cache), so here, before any command.
        """
        self.logic = logic
        compile_filter()

    def step(self, now: float, dt: float, u_h: float, turn: float, notes: list[str]
             ) -> ModeStep:
        """Return the scan mode's step: (total [%], turn [-1, 1]) filtered together, h min [m].

        The rider's (u_h, turn) as (v, omega) through eq. (4.76) and turn_rate_full_scale,
        filtered by ScanAssist at the chair's pose now (odometry, extrapolated). Without a
        fresh scan or pose (a source silent, or blind: every bearing without data, for longer
        than its source_timeout) the forward command ramps down as in the corridor mode and
        the turn stops (blind, a turn may sweep the chair into what it cannot see).
        """
        lg = self.logic
        p = lg.params
        health = lg.health
        failsafe = ''
        if not health.sees(now, AHEAD):
            camera = health.states[0]
            if not health.implicit:
                failsafe = f'no fresh observation source sees ahead ({health.blind(now, AHEAD)})'
            elif now - camera.delivered > camera.params.source_timeout:
                failsafe = 'hazard scan silent longer than sensor_timeout'
            else:
                failsafe = ('hazard scan blind longer than sensor_timeout: no bearing with data '
                            '(a covered lens, darkness, nothing in range)')
        elif lg._pose is None or now - lg._pose[0] > p.sensor_timeout:
            failsafe = 'odometry silent longer than sensor_timeout (the scan mode needs the pose)'
        if failsafe:
            ramp = lg.failsafe_ramp(u_h, dt)
            lg.scan_command = None
            if lg._pose is not None and now - lg._pose[0] <= p.sensor_timeout:
                # blind ahead with the pose known: the hazards still known, each source's
                # newest points with their bounds ageing (delta + cbar x age, not held as
                # remembered), so the command limit (limit) backs the chair off one that may
                # be closing in unseen, as the corridor mode's r_lb does, until
                # BOUND_MAX_AGE_S after the newest scan (AssistLogic.command_limit); the ramp
                # stays the upper bound. Before, the chair stood while a board came at it
                # through a 0.9 s blackout (1-D campaign case 139, footprint: -0.185 m)
                pose = lg.pose_at(now)
                assert pose is not None
                lg.scan_command = lg.scan.command(pose, ramp * WHILL_GAIN_MPS_PER_PCT, 0.0,
                                                  now)
            return ModeStep(ramp, 0.0, math.nan, math.nan, math.nan, False, failsafe)
        pose = lg.pose_at(now)
        assert pose is not None
        stale = health.stale(now)
        for state in health.states:
            if state.index in stale:
                notes.append(f'{state.silence(now)}: what only it covers is unknown')
        command = lg.scan.command(pose, u_h * WHILL_GAIN_MPS_PER_PCT,
                                  turn * p.turn_rate_full_scale, now, stale)
        lg.scan_command = command
        if not command.feasible:
            notes.append('no command keeps every hazard of the scan: closing in on none')
        elif command.blocked:
            # a -Inf bin (closer than the camera can measure, or held so by the close hold)
            # puts a hazard inside the body itself: no retreat is planned from it
            notes.append('a hazard inside the chair body (closer than the camera can '
                         'measure): no forward command')
        elif command.inside:
            notes.append(f'{command.inside} hazard point(s) inside the safety margin: retreat')
        return ModeStep(command.v / WHILL_GAIN_MPS_PER_PCT,
                        command.omega / p.turn_rate_full_scale, command.min_h, math.nan,
                        math.nan, command.intervening or not command.feasible, '')

    def blind_behind(self, now: float) -> str:
        """Return why the chair may not reverse now ('' when it may; AssistLogic.step).

        A chair with a rear source reverses only while a fresh source sees behind: neither
        the rider's reverse, the filter's retreat nor the command limit's backing off goes
        into what has become unknown. Without a rear source: '' (the rider's reverse passes,
        as before issue 25; README).
        """
        health = self.logic.health
        if health.configured_for(BEHIND) and not health.sees(now, BEHIND):
            return f'no fresh observation source sees behind ({health.blind(now, BEHIND)})'
        return ''

    def limit(self, now: float, total: float) -> float:
        """Return total [%] limited so the fall-back keeps the scan's hazards beyond the margin.

        The corridor mode's command limit (CorridorMode.limit) on the distance the look-ahead
        point (or the footprint) can travel straight ahead before its margin meets the nearest
        remembered or tracked hazard, lowered by delta + cbar x the scan's held age
        (ScanAssist.held_shrink, ScanCommand.travel). The turn is the filter's; this bounds
        only how fast the chair may close in on what lies ahead, given how slowly it follows
        a command (actuation_delay, the acceleration limits).
        """
        lg = self.logic
        command = lg.scan_command
        travel = command.travel if command is not None else math.inf
        limited = lg.command_limit(now, total, travel, lg._scan_time)
        if command is not None and command.blocked:
            # inside the body itself: no place to back off from, no closing in (a stop)
            limited = min(limited, 0.0)
        return limited


#: The mode classes by AssistParams.mode.
MODE_CLASSES: dict[str, type[CorridorMode] | type[ScanMode]] = {'corridor': CorridorMode,
                                                               'scan': ScanMode}


__all__ = ['AssistMode', 'CorridorMode', 'MODE_CLASSES', 'ModeStep', 'ScanMode']
