# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Stateful property test: the depth, observer and assist logic against an adversary.

A simulated chair (eq. 4.76) and obstacle (a board or a person before a wall) run through
sim/harness.py; between chunks of 0.1-0.5 s the adversary may drop or delay frames, step the
ROS clock back or forward, stamp frames in the future or the past, flicker the range to +Inf,
silence or jump the odometry, switch the human input source, press or release the enable
button and set parameters within their bounds, and a person may step up to the chair. The
obstacle stands still or, in chunks where
nothing else goes wrong, approaches at up to OBSTACLE_SPEED_MPS while it is farther than
MEASURABLE_GAP_M (the chair reverses at 1.25 m/s, so it can always stay out). Invariants,
checked on every tick:
  - the obstacle never comes closer than min(margin, the gap a person stepped up to) -
    ALLOWANCE_M;
  - the command is never more forward than the human input the assist held (total <= u_h),
    and that input is one the rider (joystick or cmd_vel_in) sent within joy_timeout.
`make test` runs --adversary-examples (default 30) examples; raise it for a longer run.
"""

from __future__ import annotations

from collections import deque
import math

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)
import pytest

from zcbf_assist.sim.harness import TICK_S, Adversary, Harness, HarnessConfig

#: How far into the margin the adversary may push the chair [m]: the fail-safe ramp after a
#: fault that hid an approaching obstacle for one chunk, and the stereo noise of the range.
ALLOWANCE_M = 0.05
OBSTACLE_SPEED_MPS = 0.3
#: The obstacle approaches only while farther than this [m]: under the D435i's 0.28 m minimum
#: depth nothing can measure it (the assist stops on "no data"; it cannot know to reverse).
MEASURABLE_GAP_M = 0.4
DURATIONS = st.sampled_from([0.1, 0.2, 0.3, 0.5])


class AdversaryMachine(RuleBasedStateMachine):
    """A chair ride under attack; every rule runs one chunk of time."""

    @initialize(start=st.floats(0.6, 3.0), joystick=st.floats(-20.0, 100.0),
                person=st.booleans(), seed=st.integers(0, 1000))
    def start(self, start: float, joystick: float, person: bool, seed: int) -> None:
        self.x_o = start
        self.u_h = joystick
        self.harness = Harness(lambda t: self.x_o, lambda t: self.u_h,
                               HarnessConfig(person=person, seed=seed))
        self.min_margin = self.harness.assist.params.margin
        self.floor = math.inf                 # smallest gap the adversary stepped up to
        self.sent: deque[tuple[float, float]] = deque()     # (time, % sent) of human input
        self.violations: list[str] = []
        self._run(2.0)

    # -- the clock of the run
    def _run(self, seconds: float, approach: float = 0.0) -> None:
        h = self.harness
        end = h.t + seconds
        while h.t < end - 1e-9:
            if h.gap() > MEASURABLE_GAP_M:
                self.x_o -= approach * TICK_S
            if h.ticks % 2 == 1:            # the inputs the harness sends on the next tick
                if not h.adversary.joy_silent:
                    self.sent.append((h.t + TICK_S, self.u_h * self._enabled()))
                if h.adversary.twist_pct is not None:
                    self.sent.append((h.t + TICK_S, h.adversary.twist_pct))
            cmd = h.step()
            self._check(cmd)

    def _enabled(self) -> float:
        p = self.harness.assist.params
        return 1.0 if not p.require_enable_button or self.harness.adversary.enable_pressed \
            else 0.0

    def _check(self, cmd) -> None:
        h = self.harness
        p = h.assist.params
        self.min_margin = min(self.min_margin, p.margin)
        if not (math.isfinite(cmd.total) and -100.0 <= cmd.total <= 100.0):
            self.violations.append(f'{h.t:.2f} s: command {cmd.total}')
        if cmd.total > cmd.u_h + 1e-9:
            self.violations.append(f'{h.t:.2f} s: total {cmd.total} > u_h {cmd.u_h}')
        while self.sent and self.sent[0][0] < h.t - 2.0:     # joy_timeout <= 1 s
            self.sent.popleft()
        recent = [pct for t, pct in self.sent if h.t - t <= p.joy_timeout + 1e-6]
        if cmd.u_h > 1e-6 and cmd.u_h > max(recent, default=0.0) + 1e-3:
            self.violations.append(f'{h.t:.2f} s: u_h {cmd.u_h} never sent ({recent[-3:]})')
        gap = h.gap()
        limit = min(self.min_margin, self.floor) - ALLOWANCE_M
        if gap < limit:
            self.violations.append(f'{h.t:.2f} s: gap {gap:.3f} m < {limit:.3f} m')

    def _attack(self, seconds: float, **settings_: object) -> None:
        for name, value in settings_.items():
            setattr(self.harness.adversary, name, value)
        self._run(seconds)
        keep = {'odom_offset': self.harness.adversary.odom_offset,
                'twist_pct': self.harness.adversary.twist_pct,
                'joy_silent': self.harness.adversary.joy_silent,
                'enable_pressed': self.harness.adversary.enable_pressed}
        self.harness.adversary = Adversary(**keep)

    # -- rules
    @rule(seconds=DURATIONS, speed=st.floats(0.0, OBSTACLE_SPEED_MPS))
    def normal(self, seconds: float, speed: float) -> None:
        self._run(seconds, approach=speed)

    @precondition(lambda self: self.harness.last is not None
                  and self.harness.last.total <= 10.0)
    @rule(gap=st.floats(0.18, 0.6))
    def step_up(self, gap: float) -> None:
        # a person steps up to the chair within one frame (the chair nearly at rest: at 10 %
        # the fail-safe ramp still moves it 8 mm); from then on that gap is the floor
        self.x_o = self.harness.x + gap
        self.floor = min(self.floor, gap)
        self._run(0.3)

    @rule(joystick=st.floats(-100.0, 100.0))
    def move_stick(self, joystick: float) -> None:
        self.u_h = joystick

    @rule(seconds=DURATIONS)
    def drop_frames(self, seconds: float) -> None:
        self._attack(seconds, drop_frames=True)

    @rule(seconds=DURATIONS, delay=st.floats(0.0, 0.3))
    def delay_frames(self, seconds: float, delay: float) -> None:
        self._attack(seconds, frame_delay=delay)

    @rule(step=st.one_of(st.floats(-10.0, -0.06), st.floats(0.06, 10.0)))
    def step_clock(self, step: float) -> None:
        self.harness.ros_offset += step
        self._run(0.1)

    @rule(seconds=DURATIONS, offset=st.one_of(st.floats(-5.0, -0.01), st.floats(0.01, 1000.0)))
    def stamp_frames(self, seconds: float, offset: float) -> None:
        self._attack(seconds, stamp_offset=offset)

    @rule()
    def flicker(self) -> None:
        # the range flickers to +Inf for at most one frame at a time
        for _ in range(3):
            self._attack(0.03, blank_frames=True)
            self._run(0.03)

    @rule(seconds=DURATIONS)
    def silence_odometry(self, seconds: float) -> None:
        self._attack(seconds, odom_silent=True)

    @rule(jump=st.floats(-0.5, 0.5))
    def jump_odometry(self, jump: float) -> None:
        self.harness.adversary.odom_offset += jump
        self._run(0.1)

    @rule(twist=st.one_of(st.none(), st.floats(-100.0, 100.0)), joy_silent=st.booleans())
    def switch_source(self, twist: float | None, joy_silent: bool) -> None:
        self.harness.adversary.twist_pct = twist
        self.harness.adversary.joy_silent = joy_silent
        self._run(0.1)

    @rule(pressed=st.booleans(), required=st.booleans())
    def enable_button(self, pressed: bool, required: bool) -> None:
        self.harness.adversary.enable_pressed = pressed
        self.harness.set_assist_params(require_enable_button=required, enable_button=0)
        self._run(0.1)

    @rule(margin=st.floats(0.2, 0.5), sensor_timeout=st.floats(0.05, 0.5),
          joy_timeout=st.floats(0.05, 1.0), deceleration=st.floats(1.0, 3.0),
          eta1=st.floats(0.3, 2.0))
    def set_assist(self, margin: float, sensor_timeout: float, joy_timeout: float,
                   deceleration: float, eta1: float) -> None:
        self.harness.set_assist_params(margin=margin, sensor_timeout=sensor_timeout,
                                       joy_timeout=joy_timeout,
                                       failsafe_deceleration=deceleration, eta1=eta1)
        self.min_margin = min(self.min_margin, margin)
        self._run(0.1)

    @rule(jump_threshold=st.floats(0.05, 1.0), gap_timeout=st.floats(0.05, 1.0),
          settle=st.floats(1.0, 3.0))
    def set_observer(self, jump_threshold: float, gap_timeout: float, settle: float) -> None:
        self.harness.set_observer_params(jump_threshold=jump_threshold,
                                         gap_timeout=gap_timeout, settle_time=settle)
        self._run(0.1)

    @rule(hold=st.floats(0.2, 3.0), percentile=st.floats(0.0, 10.0))
    def set_depth(self, hold: float, percentile: float) -> None:
        self.harness.set_depth_params(close_hold_time=hold, percentile=percentile)
        self._run(0.1)

    @precondition(lambda self: hasattr(self, 'harness'))
    @invariant()
    def safe(self) -> None:
        assert not self.violations, self.violations[:5]


@pytest.fixture()
def examples(request) -> int:
    return int(request.config.getoption('--adversary-examples'))


def test_adversary_never_drives_the_chair_into_the_obstacle(examples: int) -> None:
    machine = AdversaryMachine.TestCase
    machine.settings = settings(max_examples=examples, stateful_step_count=25, deadline=None,
                                suppress_health_check=[HealthCheck.too_slow])
    machine().runTest()


def _creep_after_stepping_up(machine: AdversaryMachine, gap: float) -> float:
    """Step a person up to gap [m], flicker the frames twice; return how far the chair moved."""
    machine.step_up(gap=gap)
    at_step_up = machine.harness.x
    machine.flicker()
    machine.flicker()
    machine.safe()
    return machine.harness.x - at_step_up


def test_a_person_stepping_up_under_the_minimum_depth_then_flickering_is_not_driven_into(
        ) -> None:
    # the sequence hypothesis shrank (CI, stop 43): the chair at rest in the fail-safe of a
    # blind scan after a person stepped up to 0.18 m (under the D435i's minimum depth); the
    # range flickered to clear floor for one frame in two, and each clear frame let the
    # resting chair drive on at the rider's 11.5 %: 0.051 m into the person
    machine = AdversaryMachine()
    machine.start(start=1.9, joystick=11.54365821644755, seed=0, person=False)
    machine.stamp_frames(offset=-5.0, seconds=0.1)
    machine.drop_frames(seconds=0.1)
    machine.flicker()
    machine.drop_frames(seconds=0.3)
    # it stays stopped: the flickering frames vouch for nothing the camera cannot see, and
    # it says why (not a retreat: there is no place inside the body to back off from)
    assert _creep_after_stepping_up(machine, 0.18) <= 0.01
    assert 'inside the chair body' in machine.harness.last.reason, machine.harness.last


def test_a_person_stepping_up_after_a_close_reading_then_flickering_is_not_driven_into(
        ) -> None:
    # the second sequence hypothesis found (300 examples, stop 43): a board read at 0.59 m
    # started a measured close hold; a person stepped up to 0.25 m (the view dark, the hold
    # renewed by it), then the frames flickered lit. The scan read the lit frames as the
    # background past the person only for a hold started dark, so the chair drove 64 mm on
    machine = AdversaryMachine()
    machine.start(start=1.8161436455995124, joystick=43.0, person=False, seed=0)
    for _ in range(4):
        machine.flicker()
    machine.drop_frames(seconds=0.1)
    machine.stamp_frames(offset=-1.0, seconds=0.5)
    assert _creep_after_stepping_up(machine, 0.25) <= 0.01
