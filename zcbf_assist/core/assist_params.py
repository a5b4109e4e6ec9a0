# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""assist_node's parameters (AssistParams), validated, and the filters built from them.

The corridor mode's ISCSf-ZCBF controller (4.83)-(4.85) and the scan mode's two-input filter
with its memory and tracker are built here (controller, two_input_assist, scan_assist), so
every user of the parameters gets the same filter.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
import functools
import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.floor import camera_ahead_spec
from zcbf_assist.core.footprint import FOOTPRINT_FORMAT, WHILL_FOOTPRINT, Footprint
from zcbf_assist.core.hazard_memory import HazardMemory
from zcbf_assist.core.parameters import nested, spec, validate
from zcbf_assist.core.scan_assist import ScanAssist
from zcbf_assist.core.sources import DEFAULT_SOURCE, SourceParams, default_source
from zcbf_assist.core.tracks import HazardTracker
from zcbf_assist.core.unicycle import WHILL_TURN_RATE_LIMIT, TwoInputAssist
from zcbf_assist.core.wheelchair import (
    WHILL_GAIN_MPS_PER_PCT,
    WheelchairAssist,
    WheelchairBarrier,
)

FloatArray = NDArray[np.float64]

#: Why the ISSf weights kappa of (4.75) are bounded below.
KAPPA_REASON = 'kappa -> 0 makes the ISSf margin |d|^2/(4 kappa) unbounded'
#: assist_node modes (AssistParams.mode).
ASSIST_MODES = ('corridor', 'scan')
#: What the scan mode does not do (logged when it is chosen; docs/TURNING.md).
SCAN_MODE_LIMIT = ('a moving hazard counts only after 1.25 s of tracking and without the '
                   "corridor mode's range bound (docs/BOUND.md): less to spare against an "
                   'obstacle walking up (docs/TURNING.md)')


@functools.lru_cache(maxsize=16)
def _parsed_footprint(text: str) -> Footprint:
    """Return Footprint.parse(text), parsed once per string (a footprint is read-only)."""
    return Footprint.parse(text)


#: Obstacle speed [m/s] from which the ISSf weight is estimate_error_weight (AssistParams):
#: paper-4.3's min clearance 0.4905 m at 0.05, 0.4898 m at 0.1 (docs/RESULTS.md, issue 13).
MOVING_OBSTACLE_SPEED = 0.05


#: Longest time between two commands, in timer periods (the watchdog steps once the last step
#: is half a period old): the hold the command limit plans with.
WATCHDOG_HOLD = 1.5


@dataclass(frozen=True)
class AssistParams:
    """assist_node parameters.

    The defaults are the footprint-aware scan mode (issue 23 item 6, docs/TURNING.md "The
    footprint as the default"): the WHILL Model CR's outline kept footprint_clearance from
    every hazard, eta1 2 /s, approach_eta1 1 /s, kappa 0.01, late_reading_allowance 0.1 s.
    config/corridor.yaml restores the corridor mode as it shipped before, and
    config/dissertation.yaml the dissertation's section 4.3 design.
    """

    eta1: float = spec(2.0, unit='1/s', low=1e-3, high=100.0,
                       description='alpha(h) = eta1 h + eta2 h|h|, eq. (4.85). With a '
                                   'footprint a speed-dependent margin: the chair closes in '
                                   'on a hazard at most at eta1 (d - clearance), so 2 /s '
                                   'passes a 0.80 m door at walking pace (0.5 /s, the '
                                   "dissertation's and config/corridor.yaml's, kept a door "
                                   'jamb 0.12 m beside the body under 0.1 m/s)')
    approach_eta1: float = spec(
        1.0, unit='1/s', low=0.0, high=100.0,
        description="scan mode: eta1 of the condition of a hazard point moving toward the "
                    "chair (a track's velocity into its barrier): alpha(h) = approach_eta1 h "
                    '+ eta2 h|h| for it (at most eta1: an eta1 set lower caps it), still '
                    'ones keep eta1; 0: eta1 for all. Lower than '
                    'eta1, the chair meets a hazard that comes at it earlier, as a chair that '
                    'reverses slower than a person walks must (the WHILL: at most 0.4 m/s '
                    'with 0.34 m/s^2; at 2 /s it drove on toward a person walking up until it '
                    'could not back away, docs/TURNING.md)')
    eta2: float = spec(0.0, unit='1/(m s)', low=0.0, high=100.0,
                       description='quadratic class-K gain, eq. (4.85)')
    gamma: float = spec(1e-4, unit='m^2/s', low=1e-9, high=10.0,
                        description='beta(h) = gamma/h, eqs. (4.81)-(4.82)')
    margin: float = spec(
        0.3, unit='m', low=0.2, high=5.0, description='safe set x + margin < x_o, eq. (4.77)',
        reason='closer than ~0.2 m the D435i (0.28 m minimum depth) no longer measures the '
               'obstacle and stopping errors eat the rest')
    curvature: float = spec(0.01, unit='1/m^2', low=1e-6, high=10.0,
                            description='L of the barrier (4.79)')
    simplified_barrier: bool = spec(False, description='use the p = 1 approximation (4.80) '
                                    'instead of (4.79)')
    input_limit: float = spec(100.0, unit='%', low=1.0, high=100.0,
                              description='|u + u_h| limit, eq. (4.76)')
    rate: float = spec(100.0, unit='Hz', low=10.0, high=1000.0,
                       description='timer / publish rate',
                       reason='below 10 Hz the command interval alone is 0.1 s of travel')
    thread_priority: int = spec(
        50, low=0, high=99,
        description="assist_node run as its own process (ros2 run): SCHED_FIFO priority of "
                    "its threads, DDS's included (0 = the normal scheduler); not permitted "
                    "(no CAP_SYS_NICE or rtprio limit): logged, normal scheduling (as "
                    "ros2_control's controller_manager thread_priority)",
        reason='SCHED_FIFO priorities are 1-99')
    joy_timeout: float = spec(
        0.5, unit='s', low=0.05, high=1.0,
        description='human input silent longer than this -> u_h = 0',
        reason='a disconnected joystick must not hold full speed (1.25 m/s) for more than '
               '1.25 m')
    sensor_timeout: float = spec(
        0.2, unit='s', low=0.05, high=0.5,
        description='range or estimate silent (since reception or capture) longer than this '
                    '-> fail-safe',
        reason='blind for 0.5 s at full speed is 0.63 m, more than the margin')
    failsafe_deceleration: float = spec(
        1.33, unit='m/s^2', low=1.0, high=10.0,
        description='fail-safe ramp of the forward command (WHILL speed profile)',
        reason='at 1 m/s^2 the chair stops from full speed within 1.25 s and 0.78 m')
    camera_min_depth: float = spec(
        0.28, unit='m', low=0.0, high=1.0,
        description='the bound behind -Inf: a range "closer than min_range" is taken at '
                    'min(Range.min_range, this) (D435i minimum depth)',
        reason='a Range message must not widen what -Inf allows')
    axis_linear: int = spec(1, low=0, high=64,
                            description='Joy axis of the forward command '
                                        '(u_h = 100 scale_linear axes[i] %)')
    scale_linear: float = spec(1.0, low=0.0, high=1.0,
                               description='scale of the forward command, every input source')
    axis_angular: int = spec(0, low=0, high=64, description='Joy axis of the turn command')
    scale_angular: float = spec(1.0, low=0.0, high=1.0,
                                description='scale of the turn command, every input source')
    enable_button: int = spec(-1, low=-1, high=64,
                              description='Joy button that enables motion '
                                          '(with require_enable_button)')
    require_enable_button: bool = spec(
        False, description='zero every human input unless enable_button is held on a fresh '
                           'Joy (cmd_vel_in cannot hold it: it never drives then)')
    base_frame: str = spec('base_link', description="frame of the WHILL Joy command's header "
                                                    'and of the assist markers (the chair)')
    output: str = spec('both', choices=('joy', 'twist', 'both'),
                       description='command outputs: joy (/whill/controller/joy), twist '
                                   '(cmd_vel) or both')
    estimate_error_weight: float = spec(
        0.25, low=0.01, high=1.0,
        description='kappa of kappa (dh/dx_o)^2 in J, the 1/4 of (4.75)/(4.85): robustness to '
                    'the velocity estimate error, for a moving obstacle',
        reason=KAPPA_REASON)
    docking_error_weight: float = spec(
        0.01, low=0.01, high=1.0,
        description='kappa for a still obstacle (|z2| -> 0; estimate_error_weight from |z2| >= '
                    'MOVING_OBSTACLE_SPEED on): the chair approaches to about h = '
                    'kappa/eta1 and rests; nearer, outside the margin, it rests where it is '
                    '(robust_range_bound only). 0.01 with eta1 2 /s: 0.005 m; 0.05 with 0.5 /s '
                    '(config/corridor.yaml) is 0.1 m, which would close a 0.9 m door to the '
                    '0.554 m wide body',
        reason=KAPPA_REASON)
    docking_still_time: float = spec(
        2.0, unit='s', low=0.0, high=10.0,
        description='kappa follows the largest |z2| of this window: an obstacle is docked at '
                    'once it has been still this long (0: the newest z2)')
    robust_range_bound: bool = spec(
        True, description='limit the command so the guaranteed range lower bound r_lb stays '
                          "above the margin (docs/BOUND.md); scan mode: every hazard point's "
                          "barrier at its range lowered by delta + cbar x the scan's age; "
                          'false: the dissertation design on the newest range')
    filter_on_lower_bound: bool = spec(
        False, description='robust_range_bound: evaluate the filter (4.83)-(4.85) at r_lb; '
                           'false: at the newest range predicted over its age, the bound '
                           'acting through the command limit only (docs/BOUND.md)')
    closing_speed_bound: float = spec(
        0.4, unit='m/s', low=0.0, high=1.25,
        description='cbar, the fastest an obstacle closes in on the chair (at most '
                    'max_assist_reverse; a faster one is infeasible)',
        reason='above the reverse limit no command keeps the margin (the bound is refused)')
    range_error_bound: float = spec(
        0.03, unit='m', low=0.0, high=0.5,
        description='delta, the most a range reads beyond the truth (docs/BOUND.md: 0.013 m '
                    'measured in the campaign)')
    actuation_delay: float = spec(
        0.02, unit='s', low=0.0, high=1.0,
        description='command -> chair response delay assumed by the bound (transport and '
                    'WHILL driver)')
    late_reading_allowance: float = spec(
        0.1, unit='s', low=0.0, high=1.0,
        description='the command limit drives forward only while the bound could age this '
                    'much longer with the chair at rest: a reading up to this late stops the '
                    'chair where it rests instead of backing it off (the bound itself is kept '
                    'either way). 0: none; the docking standoff kappa/eta1 (0.1 m in '
                    'config/corridor.yaml) is the room then. With a high eta1 and a small '
                    'kappa (the defaults) the limit brings the chair to rest, and without it '
                    'every late frame backed the chair off')
    chair_acceleration_limit: float = spec(
        0.0, unit='m/s^2', low=0.0, high=20.0,
        description='smallest acceleration the chair reaches toward a lower command '
                    '(into reverse; braking too unless chair_braking_limit) assumed by the '
                    'bound; 0 = at once (4.76)')
    chair_braking_limit: float = spec(
        0.0, unit='m/s^2', low=0.0, high=20.0,
        description='smallest deceleration of forward motion toward a lower command assumed '
                    'by the bound (a WHILL Model CR brakes at 1.25 m/s^2 but reverses at '
                    '0.34); 0 = chair_acceleration_limit')
    max_assist_reverse: float = spec(
        0.4, unit='m/s', low=0.05, high=1.25,
        description='the assist never drives the chair backwards faster than this (a rider '
                    'reversing with the joystick is not limited)')
    allow_assist_reverse: bool = spec(
        True, description='false: a stop-only assist (it never reverses the chair itself)')
    step_on_input: bool = spec(
        True, description='compute a command on every range and joystick message (the timer '
                          'at rate stays as a watchdog); false: timer only')
    mode: str = spec(
        'scan', choices=ASSIST_MODES,
        description='corridor: the 1-D filter (4.83)-(4.85) on obstacle_range, the turn passed '
                    'through (the dissertation design); scan: the two-input filter on '
                    'hazard_scan and odometry (v and turn filtered, still hazards remembered, '
                    'moving ones tracked with the observer (4.69) per track; docs/TURNING.md)')
    camera_ahead: float = camera_ahead_spec()
    turn_rate_full_scale: float = spec(
        WHILL_TURN_RATE_LIMIT, unit='rad/s', low=0.1, high=3.0,
        description='the turn rate of a full turn command (1.0, counter-clockwise positive; '
                    "WHILL speed profile): the scan mode's turn, and angular.z of cmd_vel_in "
                    'and the Twist output = turn x this (REP 103)')
    footprint: str = spec(
        WHILL_FOOTPRINT,
        description="scan mode: what the barrier keeps clear: 'point' (the look-ahead "
                             "point's margin disc, camera_ahead) or the chair's body as "
                             f"{FOOTPRINT_FORMAT}, each hazard point's barrier of its signed "
                             'distance to it (the WHILL Model CR: ' + WHILL_FOOTPRINT + ')')
    footprint_clearance: float = spec(
        0.05, unit='m', low=0.03, high=1.0,
        description='scan mode with a footprint polygon: the margin of (4.77) around the body '
                    '(the safe set: every hazard farther than this from the footprint)',
        reason='below the range error bound (0.03 m) the margin is inside what a range may '
               'misread')
    hazard_memory_time: float = spec(
        10.0, unit='s', low=1.0, high=60.0,
        description='scan mode: hazards out of the camera view (beside the chair, or below '
                    'the view) are kept this long',
        reason='a chair turning through a door must remember the frame it no longer sees')
    observation_sources: list[str] = spec(
        [], description="scan mode: the observation sources' names, as Nav2's collision "
                        "monitor's: each NAME's parameters are NAME.type, NAME.topic, its "
                        'mounting NAME.x ... NAME.yaw, NAME.min_height, NAME.max_height, '
                        'NAME.source_timeout, NAME.enabled, NAME.fov, NAME.max_range (read at '
                        "start-up); empty: depth_node's hazard_scan only (the front camera at "
                        'camera_ahead, timed out by sensor_timeout)')
    sources: tuple[tuple[str, SourceParams], ...] = nested(
        SourceParams, 'observation_sources',
        'the parameters of each observation source (core/sources.py)')

    def __post_init__(self) -> None:
        """Validate every field; ParameterError names it."""
        validate(self)
        self.body()
        listed = self.observation_sources
        for name in listed:
            if not (name.isidentifier() and name.isascii()):
                raise ParameterError('observation_sources', f'{name!r} is not a name (letters, '
                                     'digits and _, not starting with a digit)')
            if name in {f.name for f in fields(self)} or listed.count(name) > 1:
                raise ParameterError('observation_sources', f'{name!r} is listed twice or is '
                                     'a parameter of the node')
        for name, _ in self.sources:
            if name not in listed:
                raise ParameterError(f'{name}.type', 'parameters of a source not listed in '
                                     'observation_sources')
        reverse = self.reverse_limit_pct * WHILL_GAIN_MPS_PER_PCT
        if self.allow_assist_reverse and self.closing_speed_bound > reverse + 1e-12:
            limit = ('max_assist_reverse' if reverse >= self.max_assist_reverse else
                     f'input_limit {self.input_limit:g} % (eq. 4.76)')
            raise ParameterError('closing_speed_bound', f'must be <= the reverse limit '
                                 f'{reverse:g} m/s (min of max_assist_reverse '
                                 f'{self.max_assist_reverse:g} m/s and input_limit '
                                 f'{self.input_limit:g} %, here {limit}), got '
                                 f'{self.closing_speed_bound!r}: no command keeps the margin '
                                 'against an obstacle closing faster than the chair reverses; '
                                 'lower closing_speed_bound with the input limit')

    def error_weight(self, velocity: float) -> float:
        """Return kappa for an obstacle speed |z2| [m/s] (robust_range_bound).

        Linear from docking_error_weight at z2 = 0 to estimate_error_weight at |z2| >=
        MOVING_OBSTACLE_SPEED; without the bound, estimate_error_weight (eq. 4.85). The
        assist passes the largest |z2| of the last docking_still_time.
        """
        moving = self.estimate_error_weight
        if not self.robust_range_bound or not math.isfinite(velocity):
            return moving
        share = min(abs(velocity) / MOVING_OBSTACLE_SPEED, 1.0)
        return self.docking_error_weight + (moving - self.docking_error_weight) * share

    def error_weights(self, velocity: FloatArray) -> FloatArray:
        """Return error_weight for each velocity [m/s] of an array."""
        if not self.robust_range_bound:
            return np.full(np.shape(velocity), self.estimate_error_weight)
        share = np.minimum(np.abs(np.where(np.isfinite(velocity), velocity, 0.0))
                           / MOVING_OBSTACLE_SPEED, 1.0)
        out: FloatArray = self.docking_error_weight + (
            self.estimate_error_weight - self.docking_error_weight) * share
        return out

    @property
    def reverse_limit_pct(self) -> float:
        """Return how fast the assist may reverse the chair [%, >= 0] (eq. 4.76)."""
        if not self.allow_assist_reverse:
            return 0.0
        return min(self.max_assist_reverse / WHILL_GAIN_MPS_PER_PCT, self.input_limit)

    @property
    def closing_speed(self) -> float:
        """Return cbar [m/s] (closing_speed_bound)."""
        return self.closing_speed_bound

    @property
    def keep_out_ahead(self) -> float:
        """Return how far ahead of the camera, on the chair's axis, the assist keeps hazards [m].

        The point's margin (corridor mode, and the scan mode's point barrier); with a
        footprint in the scan mode, the body's front (body_front_ahead) plus
        footprint_clearance. The seen-free rule keeps this much short of unseen floor.
        """
        if self.mode != 'scan' or self.body() is None:
            return self.margin
        return self.body_front_ahead + self.footprint_clearance

    @property
    def body_front_ahead(self) -> float:
        """Return how far ahead of the camera the chair's body reaches on its axis [m].

        The footprint's front less camera_ahead; with footprint 'point' the WHILL Model CR's
        outline's (the chair the simulations model, whatever the assist protects): 0.2925 m
        with the camera 0.5 m ahead of the axle.
        """
        body = self.body() or _parsed_footprint(WHILL_FOOTPRINT)
        return body.front - self.camera_ahead

    def source_list(self) -> list[tuple[str, SourceParams]]:
        """Return the enabled observation sources (name, parameters) in their order.

        Without observation_sources: the front camera alone (core/sources.default_source).
        A listed source without parameters has SourceParams' defaults.
        """
        if not self.observation_sources:
            return [(DEFAULT_SOURCE, default_source(self.camera_ahead, self.sensor_timeout))]
        given = dict(self.sources)
        chosen = [(name, given.get(name, SourceParams())) for name in self.observation_sources]
        return [(name, source) for name, source in chosen if source.enabled]

    def body(self) -> Footprint | None:
        """Return the footprint polygon (None: 'point'); ParameterError names footprint."""
        return None if self.footprint == 'point' else _parsed_footprint(self.footprint)

    def two_input_assist(self) -> TwoInputAssist:
        """Return the scan mode's two-input filter (core/unicycle.py) with these parameters.

        The barrier, alpha and beta of (4.79)-(4.85) as the corridor mode's (with a footprint
        polygon the barrier's margin is footprint_clearance from the body); kappa the docking
        weight (the scan mode keeps still hazards only); speed within input_limit and the
        reverse limit, turn within turn_rate_full_scale.
        """
        body = self.body()
        margin = self.margin if body is None else self.footprint_clearance
        return TwoInputAssist(
            barrier=WheelchairBarrier(margin, self.curvature, self.simplified_barrier),
            alpha=QuadraticClassK(self.eta1, self.eta2), beta=ReciprocalBeta(self.gamma),
            approach_alpha=QuadraticClassK(min(self.approach_eta1, self.eta1), self.eta2)
            if self.approach_eta1 > 0.0 else None,
            error_weight=self.docking_error_weight, lookahead=self.camera_ahead,
            max_speed=self.input_limit * WHILL_GAIN_MPS_PER_PCT,
            max_reverse=max(self.reverse_limit_pct * WHILL_GAIN_MPS_PER_PCT, 1e-3),
            max_turn_rate=self.turn_rate_full_scale,
            command_hold=WATCHDOG_HOLD / self.rate, footprint=body,
            rest_at_still=self.robust_range_bound)

    def scan_assist(self) -> ScanAssist:
        """Return the scan mode's filter, memory and tracker (core/scan_assist.py), empty.

        Moving tracks' kappa is estimate_error_weight; with robust_range_bound every
        hazard's barrier is evaluated at its range lower bound (range_error_bound,
        closing_speed_bound: ScanAssist), without it at the newest points.
        """
        robust = self.robust_range_bound
        return ScanAssist(self.two_input_assist(),
                          HazardMemory(self.hazard_memory_time, self.hazard_memory_time),
                          HazardTracker(), self.estimate_error_weight, MOVING_OBSTACLE_SPEED,
                          self.range_error_bound if robust else 0.0,
                          self.closing_speed if robust else 0.0,
                          self.actuation_delay + WATCHDOG_HOLD / self.rate)

    def controller(self) -> WheelchairAssist:
        """Return the ISCSf-ZCBF controller (4.83)-(4.85) with these parameters."""
        return WheelchairAssist(
            WheelchairBarrier(self.margin, self.curvature, self.simplified_barrier),
            QuadraticClassK(self.eta1, self.eta2), ReciprocalBeta(self.gamma), self.input_limit,
            self.estimate_error_weight)


__all__ = ['ASSIST_MODES', 'AssistParams', 'KAPPA_REASON', 'MOVING_OBSTACLE_SPEED',
           'SCAN_MODE_LIMIT', 'WATCHDOG_HOLD']
