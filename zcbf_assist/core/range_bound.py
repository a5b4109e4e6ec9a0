# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A guaranteed lower bound on the range and the command limit that keeps it above the margin.

The dissertation's guarantee (Corollary 4.2) needs the obstacle position now; a camera delivers
a range captured some time ago, with an error. Following the dissertation's own suggestion
(sec. 5.2.1) and the measurement-robust CBFs of Dean et al. (2020) and Cosner et al. (2021),
with the delay compensation of Molnar et al. (2022), the assist works on

    r_lb(t) = r_m - delta - [x(t) - x(t_c)] - cbar a                           (docs/BOUND.md)

with r_m the newest range captured at t_c, a = t - t_c its age, delta the bound on
over-reading, x the chair position (bounded above from the commands issued, through the chair
response below) and cbar the bound on the obstacle's closing speed.

The command is then limited so that the fall-back "reverse at cbar from the next tick on"
keeps r_lb above the margin; that makes r > margin an invariant (docs/BOUND.md, with the
assumptions named). Units: m, s, m/s, m/s^2.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math

from zcbf_assist.core.errors import ParameterError

#: History of the chair-velocity bound kept for ranges captured in the past [s] (more than
#: any sensor_timeout allows).
HISTORY_S = 2.0
#: Pending commands (issued, not yet acting) kept apart; more are merged (record).
MAX_PENDING = 64
#: Resolution of the command-limit search [m/s] (the result is on the safe side of it).
LIMIT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class ChairResponse:
    """How the chair follows a velocity command: delay [s], then its slowest decelerations.

    The bound assumes the chair's velocity never exceeds W(t), the response of the command
    delayed by `delay` that rises at once and falls toward a lower command at `braking` while
    W > 0 (forward motion braked) and at `acceleration` below 0 (into reverse); 0: at once
    (eq. 4.76). braking 0 takes `acceleration` (one rate both ways). A WHILL Model CR's
    factory profile brakes forward motion at 1.25 m/s^2 but accelerates backward at 0.34
    (config/whill_model_cr.yaml).
    """

    delay: float = 0.0
    acceleration: float = 0.0
    braking: float = 0.0

    def __post_init__(self) -> None:
        """Validate."""
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ParameterError('actuation_delay', f'must be >= 0 s, got {self.delay!r}')
        if not (math.isfinite(self.acceleration) and self.acceleration >= 0.0):
            raise ParameterError('chair_acceleration_limit',
                                 f'must be >= 0 m/s^2, got {self.acceleration!r}')
        if not (math.isfinite(self.braking) and self.braking >= 0.0):
            raise ParameterError('chair_braking_limit',
                                 f'must be >= 0 m/s^2, got {self.braking!r}')

    @property
    def forward_braking(self) -> float:
        """Return the deceleration of forward motion [m/s^2] (0: at once)."""
        return self.braking if self.braking > 0.0 else self.acceleration


Piece = tuple[float, float, float]


def _ramp(w0: float, target: float, dt: float, rate: float) -> tuple[float, float, list[Piece]]:
    """Return (W, time used, pieces) of W falling from w0 toward target at rate for dt."""
    if dt <= 0.0 or w0 <= target:
        return w0, 0.0, []
    if rate <= 0.0:
        return target, 0.0, []
    reach = (w0 - target) / rate
    if dt <= reach:
        w1 = w0 - rate * dt
        return w1, dt, [(w0, w1, dt)]
    return target, reach, [(w0, target, reach)]


def _pieces(w0: float, command: float, dt: float, response: ChairResponse
            ) -> tuple[float, list[Piece]]:
    """Return W after dt and its linear pieces (w_start, w_end, duration) toward command.

    W rises to a higher command at once; toward a lower one it falls at the forward braking
    rate down to 0 (while forward) and at the acceleration rate below it (ChairResponse).
    """
    if dt <= 0.0:
        return w0, []
    if w0 <= command:
        return command, [(command, command, dt)]
    pieces: list[Piece] = []
    w, left = w0, dt
    if w > 0.0:
        w, used, part = _ramp(w, max(command, 0.0), left, response.forward_braking)
        pieces += part
        left -= used
    if left > 0.0 and w > command:
        w, used, part = _ramp(w, command, left, response.acceleration)
        pieces += part
        left -= used
    if left > 0.0:
        pieces.append((w, w, left))
    return w, pieces


def stop_need(speed: float, closing: float, response: ChairResponse) -> float:
    """Return the integral of max(W + closing, 0) [m] while W falls from speed to -closing.

    The gap a chair at speed [m/s] loses to a hazard closing at `closing` [m/s] until it
    backs off as fast as the hazard closes, braking and reversing as ChairResponse says (the
    delay not included).
    """
    need = 0.0
    w = speed
    brake, accel = response.forward_braking, response.acceleration
    if w > 0.0:
        if brake > 0.0:
            need += (max(w + closing, 0.0) ** 2 - max(closing, 0.0) ** 2) / (2.0 * brake)
        w = 0.0
    if accel > 0.0 and w + closing > 0.0:
        need += 0.5 * (w + closing) ** 2 / accel
    return need


def _integral(pieces: list[tuple[float, float, float]]) -> float:
    return sum(0.5 * (a + b) * d for a, b, d in pieces)


def _positive_integral(pieces: list[tuple[float, float, float]], offset: float) -> float:
    """Return the integral of max(W + offset, 0) over the pieces."""
    total = 0.0
    for a, b, d in pieces:
        w0, w1 = a + offset, b + offset
        if w0 >= 0.0 and w1 >= 0.0:
            total += 0.5 * (w0 + w1) * d
        elif w0 > 0.0 > w1:
            total += 0.5 * w0 * w0 / (w0 - w1) * d
        elif w1 > 0.0 > w0:
            total += 0.5 * w1 * w1 / (w1 - w0) * d
    return total


class ChairMotionBound:
    """An upper bound W(t) [m/s] on the chair's velocity and X(t) = integral of W [m].

    Built from the commands the assist issued (record) and the ChairResponse; X(t) - X(t_c)
    bounds the distance the chair went forward since a range was captured. The chair is taken
    at rest when the assist starts (the WHILL driver holds the last command: start the assist
    before driving).
    """

    def __init__(self, response: ChairResponse) -> None:
        """Start at rest at t = -inf."""
        self.response = response
        self._commands: deque[tuple[float, float]] = deque()   # (issue time, velocity)
        self._applied = 0.0            # command acting at the frontier
        self._frontier = -math.inf
        self._w = 0.0
        self._x = 0.0
        self._samples: deque[tuple[float, float, float, float]] = deque()  # s, W, X, command
        self._cached = (math.nan, 0.0)         # (time, X(time)) of the last capture asked for

    def set_response(self, response: ChairResponse) -> None:
        """Change the response; the history stays (it only makes later bounds different)."""
        self.response = response

    def restart(self, now: float, velocity: float) -> None:
        """Start afresh at now with the chair at most at velocity [m/s] (a new time base)."""
        self._commands.clear()
        self._samples.clear()
        self._frontier = now
        self._w = self._applied = velocity
        self._x = 0.0
        self._cached = (math.nan, 0.0)
        self._samples.append((now, velocity, 0.0, velocity))

    @property
    def velocity(self) -> float:
        """Return W at the frontier [m/s]."""
        return self._w

    def record(self, now: float, velocity: float) -> None:
        """Take the velocity command [m/s] issued at now (held until the next).

        Once MAX_PENDING commands wait for their delay (a burst of messages after a stall),
        a new one is merged into the last at the larger velocity (an upper bound still), so the
        list the fall-back walks stays short.
        """
        if self._commands and self._commands[-1][0] >= now:
            self._commands.pop()
        if len(self._commands) >= MAX_PENDING:
            issued, previous = self._commands.pop()
            self._commands.append((issued, max(previous, velocity)))
            return
        self._commands.append((now, velocity))

    def advance(self, now: float) -> None:
        """Move the frontier to now with the delayed commands."""
        if not math.isfinite(self._frontier):
            self._frontier = now
            self._samples.append((now, self._w, self._x, self._applied))
            return
        if now <= self._frontier:
            return
        while True:
            start = self._next_change()
            end = min(now, start) if start is not None else now
            if end > self._frontier:
                w1, pieces = _pieces(self._w, self._applied, end - self._frontier,
                                     self.response)
                self._x += _integral(pieces)
                self._w = w1
                self._frontier = end
            if start is None or start > now:
                break
            _, self._applied = self._commands.popleft()
            self._samples.append((self._frontier, self._w, self._x, self._applied))
        self._samples.append((self._frontier, self._w, self._x, self._applied))
        while len(self._samples) > 2 and self._samples[1][0] < now - HISTORY_S:
            self._samples.popleft()

    def _next_change(self) -> float | None:
        """Return when the oldest pending command starts acting (issue time + delay)."""
        if not self._commands:
            return None
        return self._commands[0][0] + self.response.delay

    def position(self, at: float) -> float:
        """Return X(at) [m] for at between the oldest kept sample and the frontier.

        X before the frontier never changes: the last capture time asked for is remembered, so
        a range held over many steps costs one search.
        """
        if at == self._cached[0] and at <= self._frontier:
            return self._cached[1]
        x = self._position(at)
        if at <= self._frontier:
            self._cached = (at, x)
        return x

    def _position(self, at: float) -> float:
        k = len(self._samples) - 1            # ranges are recent: search from the newest
        while k >= 0 and self._samples[k][0] > at:
            k -= 1
        if k < 0:
            s0, _, x0, _ = self._samples[0]
            return x0 - self._max_speed() * (s0 - at)
        s, w, x, command = self._samples[k]
        _, pieces = _pieces(w, command, min(at, self._frontier) - s, self.response)
        return x + _integral(pieces)

    def _max_speed(self) -> float:
        """Return the largest velocity the kept history knows of [m/s] (for times before it)."""
        return max([abs(s[1]) for s in self._samples] + [abs(c) for _, c in self._commands])

    def displacement(self, since: float, now: float) -> float:
        """Return the bound on x(now) - x(since) [m] (advance(now) first)."""
        since = min(since, now)
        here = self._x if now >= self._frontier else self._position(now)
        return here - self.position(since)

    def fallback_need(self, now: float, command: float, hold: float, closing: float) -> float:
        """Return how far the gap can shrink [m] if command is held for hold, then -closing.

        The worst case: the obstacle closes at `closing` [m/s] all the while, the commands
        already issued act until their delay has passed, the candidate acts from now + delay
        for hold, and from then on the chair goes back at `closing` (reached at the
        acceleration limit): the integral of max(W + closing, 0).
        """
        response = self.response
        w, applied, t = self._w, self._applied, self._frontier
        need = 0.0
        for issued, velocity in self._commands:
            if issued >= now:
                break                          # superseded by the candidate
            start = issued + response.delay
            w, pieces = _pieces(w, applied, max(start - t, 0.0), response)
            need += _positive_integral(pieces, closing)
            t, applied = max(start, t), velocity
        start = now + response.delay
        w, pieces = _pieces(w, applied, max(start - t, 0.0), response)
        need += _positive_integral(pieces, closing)
        w, pieces = _pieces(w, command, hold, response)
        need += _positive_integral(pieces, closing)
        return need + stop_need(w, closing, response)

    def command_limit(self, now: float, available: float, hold: float, closing: float,
                      low: float, high: float) -> float:
        """Return the largest command in [low, high] [m/s] whose fall-back need <= available.

        low is returned when even it needs more (the fall-back of an earlier, valid bound is
        then under way: go back as fast as allowed).
        """
        if self.fallback_need(now, high, hold, closing) <= available:
            return high
        if self.fallback_need(now, low, hold, closing) > available:
            return low
        lo, hi = low, high
        while hi - lo > LIMIT_TOLERANCE:
            mid = 0.5 * (lo + hi)
            if self.fallback_need(now, mid, hold, closing) <= available:
                lo = mid
            else:
                hi = mid
        return lo


def range_lower_bound(measured: float, error_bound: float, displacement: float, age: float,
                      closing_speed: float) -> float:
    """Return r_lb = r_m - delta - [x(t) - x(t_c)] - cbar a [m] (docs/BOUND.md).

    measured: r_m [m] captured age [s] ago; displacement: the bound on the chair's forward
    travel since [m]; closing_speed: cbar [m/s].
    """
    return measured - error_bound - displacement - closing_speed * max(age, 0.0)
