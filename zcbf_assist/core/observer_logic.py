# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""observer_node's logic (no rclpy): the high-gain observer (4.69) on x_o = range + x.

Parameters, the estimate and the re-initialisation rules; the live node and the offline mode
call exactly these classes. Times are seconds (float), `now` the node's clock, `stamp` a
message header stamp.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math

from zcbf_assist.core.clocks import CLOCK_SKEW_TOLERANCE_S
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.observer import HighGainObserver, ObserverGains
from zcbf_assist.core.own_motion import TravelAlongHeading
from zcbf_assist.core.parameters import spec, validate


@dataclass(frozen=True)
class ObserverParams:
    """observer_node parameters (eq. 4.69 gains and the re-initialisation rules)."""

    alpha1: float = spec(3.0, low=1e-3, high=1e3,
                         description='observer gain, s^2 + alpha1 s + alpha2 Hurwitz, eq. (4.69)')
    alpha2: float = spec(2.0, low=1e-3, high=1e3, description='observer gain, eq. (4.69)')
    epsilon: float = spec(0.5, unit='s', low=1e-3, high=5.0,
                          description='observer high-gain parameter, eq. (4.69)')
    jump_threshold: float = spec(
        0.5, unit='m', low=0.05, high=1.0,
        description='range jump that re-initialises the observer',
        reason='a larger step passed through (4.69) gives a velocity transient of order '
               'jump/epsilon that can read as a receding obstacle')
    gap_timeout: float = spec(
        0.5, unit='s', low=0.05, high=1.0,
        description='range gap that re-initialises the observer',
        reason='after a longer gap the old estimate says nothing about the obstacle now')
    settle_time: float = spec(
        1.5, unit='s', low=0.1, high=100.0,
        description='time after re-initialisation before the estimate is converged; '
                    'at least 2 epsilon',
        reason='the error of (4.69) decays on the time scale epsilon: a shorter settle time '
               'marks a transient estimate converged')
    odom_timeout: float = spec(
        0.2, unit='s', low=0.01, high=0.5,
        description='odometry older than this is not used (then the commanded velocity)',
        reason='extrapolating odometry further hides a stopped or stalled chair')
    odom_jump_threshold: float = spec(
        0.1, unit='m', low=0.01, high=0.5,
        description='odometry this far from its own prediction is a jump: the chair frame is '
                    're-anchored, with a WARN',
        reason='a jump taken as chair motion shifts x_o = range + x and the velocity estimate')
    odom_frame: str = spec('odom', description='frame of obstacle_estimate (as the odometry)')
    obstacle_frame: str = spec('obstacle', description='child frame of obstacle_estimate')
    initial_state: tuple[float, float] | None = spec(
        None, unit='m, m/s',
        description='initial observer state [z1, z2]; empty = from the first range')

    def __post_init__(self) -> None:
        """Validate (the gains through ObserverGains, the bounds through their specs)."""
        validate(self)
        ObserverGains(self.alpha1, self.alpha2, self.epsilon)
        if self.settle_time < 2.0 * self.epsilon:
            raise ParameterError('settle_time', f'must be >= 2 epsilon = '
                                 f'{2.0 * self.epsilon:g} s, got {self.settle_time!r} (the '
                                 'estimate of (4.69) is still a transient before that)')


@dataclass(frozen=True)
class Estimate:
    """Observer output: obstacle position z1 [m], velocity z2 [m/s] at stamp [s]."""

    stamp: float
    position: float
    velocity: float
    converged: bool
    reason: str


#: depth_node coordinates kept by the observer (a second of frames at 30 Hz).
OWN_HISTORY = 32


class ObserverLogic:
    """High-gain observer (4.69) on x_o = range + x_chair with re-initialisation.

    Times: `stamp` is a header stamp (capture time), `now` the node's clock at reception. A
    stamp ahead of now (beyond CLOCK_SKEW_TOLERANCE_S) is rejected without being remembered, so
    one bad stamp cannot block the correct ones after it; when the newest accepted stamp is
    ahead of now the clock (or the stamps) went back: the observer re-synchronises on the next
    range and re-initialises, converged again after settle_time.

    The chair position x is odometry extrapolated to the stamp; when odometry is silent (older
    than odom_timeout), x is dead-reckoned from the last odometry with the commanded velocity
    (on_command); an odometry jump larger than odom_jump_threshold re-anchors the chair frame
    (the obstacle did not move).
    """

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
        self._odom: tuple[float, float, float] | None = None   # stamp, x (re-anchored), v
        self._odom_offset = 0.0
        self.travel = TravelAlongHeading()
        #: depth_node's chair coordinates by capture stamp (obstacle_range/own_closing)
        self._own: deque[tuple[float, float]] = deque(maxlen=OWN_HISTORY)
        #: the last range's (stamp, depth_node coordinate, odometry coordinate)
        self._own_last: tuple[float, float, float] | None = None
        #: what depth_node's still-world coordinate added beyond odometry's travel [m]
        self.own_offset = 0.0
        self._model: tuple[float, float, float] = (-math.inf, 0.0, 0.0)  # stamp, x, v
        self.rejected_stamps = 0
        self.future_stamps = 0
        self.reinitialisations = 0
        self.clock_jumps = 0
        self.odom_jumps = 0
        self.odom_rejected = 0
        self.odom_note = ''
        self.rejection = ''
        self._rebase = False
        self._rebase_converged = False

    def set_params(self, params: ObserverParams) -> None:
        """Apply new (validated) parameters and keep the state.

        The estimate, its convergence and the odometry are still true; new gains act from the
        next range on, and a new initial_state is for a start, not for a running chair.
        """
        old, self.params = self.params, params
        if (old.alpha1, old.alpha2, old.epsilon) != (params.alpha1, params.alpha2,
                                                     params.epsilon):
            state = self.observer.state.copy()
            self.observer = HighGainObserver(ObserverGains(params.alpha1, params.alpha2,
                                                           params.epsilon))
            self.observer.state = state
        if params.initial_state != old.initial_state:
            self._used_initial = True     # a start value is for the start, not for a running chair

    def on_clock_jump(self) -> None:
        """Take a jump of the node's clock: re-base time on the next range, keep the estimate.

        A jump relabels time; the obstacle and the estimate of it did not change. The next
        range starts the new time base without an update; if it agrees with z1 (within
        jump_threshold) the estimate and its convergence are kept, else it re-initialises.
        """
        self.clock_jumps += 1
        self._own.clear()                 # its stamps are on the clock that jumped
        self._own_last = None
        if not self._rebase:
            self._rebase_converged = self._initialised and self._last_stamp >= self._converged_at
        self._rebase = True
        self._last_stamp = -math.inf
        self._odom = None
        t0, x0, v0 = self._model
        self._model = (-math.inf, x0, v0)

    def on_odom(self, stamp: float, position: float, velocity: float, y: float = 0.0,
                heading: float = 0.0, omega: float = 0.0) -> str:
        """Take the chair's odometry pose and twist; return '' or what was wrong with it.

        position = x, y [m] and heading [rad] in the odometry frame, velocity [m/s] and omega
        [rad/s] (omega is checked only: the turn's effect on the range is depth_node's
        still-world coordinate, on_own). The chair coordinate is the travel along the heading
        (core/own_motion.py), not the pose's x.
        """
        values = (position, velocity, y, heading, omega, stamp)
        if not all(math.isfinite(value) for value in values):
            self.odom_rejected += 1
            self.odom_note = 'odometry not finite: ignored'
            return self.odom_note
        if self._odom is not None and stamp <= self._odom[0]:
            return ''                                   # duplicate or out of order
        corrected = self.travel.add(position, y, heading) - self._odom_offset
        note = ''
        if self._odom is not None:
            jump = corrected - self.chair_position(stamp)
            if abs(jump) > self.params.odom_jump_threshold:
                self._odom_offset += jump
                corrected -= jump
                self.odom_jumps += 1
                note = f'odometry jumped {jump:+.3f} m: chair frame re-anchored'
        self._odom = (stamp, corrected, velocity)
        self._model = (stamp, corrected, self._model[2])
        self.odom_note = note
        return note

    def on_own(self, stamp: float, coordinate: float) -> None:
        """Take depth_node's still-world chair coordinate [m] of the frame captured at stamp.

        NaN: none for that frame (no odometry, a new odometry epoch). Between two ranges whose
        frames both carry one, with none missing between, the chair coordinate advances by
        its change instead of odometry's travel (core/own_motion.py: the turn's effect on a
        still world's range included).
        """
        if math.isfinite(stamp):
            self._own.append((float(stamp), float(coordinate)))

    def _own_change(self, stamp: float) -> float:
        """Return depth_node's coordinate change since the last range's frame (NaN: unknown)."""
        last = self._own_last
        if last is None or not math.isfinite(last[1]):
            return math.nan
        chain = [c for t, c in self._own if last[0] <= t <= stamp]
        ends = [c for t, c in self._own if t == stamp]
        if not ends or not all(math.isfinite(c) for c in chain):
            return math.nan
        return ends[-1] - last[1]

    def _remember_own(self, stamp: float, odometry: float) -> None:
        coordinate = next((c for t, c in reversed(self._own) if t == stamp), math.nan)
        self._own_last = (stamp, coordinate, odometry)

    def on_command(self, stamp: float, velocity: float) -> None:
        """Take the commanded chair velocity [m/s] (dead reckoning while odometry is silent)."""
        if not (math.isfinite(velocity) and math.isfinite(stamp)):
            return
        t0, x0, v0 = self._model
        x = x0 + v0 * (stamp - t0) if math.isfinite(t0) and stamp >= t0 else x0
        self._model = (stamp, x, velocity)

    def odometry_fresh(self, stamp: float) -> bool:
        """Return whether odometry within odom_timeout of stamp is known."""
        return self._odom is not None and abs(stamp - self._odom[0]) <= self.params.odom_timeout

    def chair_position(self, stamp: float) -> float:
        """Return the chair position [m] at stamp: odometry extrapolated, else dead reckoning."""
        if self.odometry_fresh(stamp):
            t0, x0, v0 = self._odom  # type: ignore[misc]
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

    def _health(self, stamp: float, reason: str) -> str:
        if self.odometry_fresh(stamp):
            note = self.odom_note
        elif self._odom is None:
            note = 'no odometry: chair position dead-reckoned from the commanded velocity'
        else:
            note = (f'odometry silent {stamp - self._odom[0]:.2f} s: chair position '
                    'dead-reckoned from the commanded velocity')
        return f'{reason}; {note}' if note else reason

    def on_range(self, stamp: float, value: float, now: float | None = None) -> Estimate | None:
        """Process a range [m] stamped at capture time, received at now [s] (default: stamp).

        Returns the estimate, or None when the range is rejected (self.rejection says why).
        Without now, stamps are only checked for order (no clock to compare them with).
        """
        reason = 'ok'
        if now is None:
            now = math.inf
        if stamp > now + CLOCK_SKEW_TOLERANCE_S:
            self.future_stamps += 1
            self.rejection = f'range stamped {stamp - now:.3f} s in the future of the clock'
            return None
        if not stamp > self._last_stamp:
            if self._last_stamp > now + CLOCK_SKEW_TOLERANCE_S:
                self.on_clock_jump()      # the clock went back under the last stamp
            else:
                self.rejected_stamps += 1
                self.rejection = 'range stamp not newer than the last'
                return None
        rebase = self._rebase
        if rebase:
            self._rebase = False
            if self._initialised:
                self._last_finite = stamp
            if self._rebase_converged:
                self._converged_at = stamp
            else:
                self._converged_at = stamp + self.params.settle_time
        dt = stamp - self._last_stamp
        self._last_stamp = stamp
        self.rejection = ''
        if not math.isfinite(value):
            if value == math.inf:
                self._initialised = False      # nothing in view: re-initialise on appearance
                return Estimate(stamp, math.inf, 0.0, False, 'nothing in view')
            return Estimate(stamp, self.observer.position, self.observer.velocity, False,
                            self._health(stamp, 'range NaN or -inf: estimate held, not '
                                         'converged'))
        odometry = self.chair_position(stamp)
        change = self._own_change(stamp)
        if math.isfinite(change) and self._own_last is not None:
            self.own_offset += change - (odometry - self._own_last[2])
        self._remember_own(stamp, odometry)
        measured = value + odometry + self.own_offset
        if rebase and self._initialised and \
                abs(measured - self.observer.position) <= self.params.jump_threshold:
            self._last_finite = stamp
            return Estimate(stamp, self.observer.position, self.observer.velocity,
                            stamp >= self._converged_at,
                            self._health(stamp, 'clock or stamps jumped: time re-based on '
                                         'this range, estimate kept'))
        if rebase and reason == 'ok':
            reason = 'clock or stamps jumped: re-initialised'
        if not self._initialised:
            if reason == 'ok':
                reason = 'obstacle appeared: re-initialised'
            reason = self._reset(stamp, measured, reason)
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
        return Estimate(stamp, self.observer.position, self.observer.velocity, converged,
                        self._health(stamp, reason))


__all__ = ['OWN_HISTORY', 'Estimate', 'ObserverLogic', 'ObserverParams']
