# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""WHILL Model CR model (eq. 4.76), its barrier (eq. 4.79) and the assist controller (4.83)-(4.85).

Units: positions and ranges in m, velocities in m/s, inputs in percent of full forward (%).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta
from zcbf_assist.core.errors import require_finite_nonnegative, require_finite_positive
from zcbf_assist.core.filters import iscsf_tv_filter

FloatArray = NDArray[np.float64]

#: Input gain g of eq. (4.76): 1/80 m/s per percent (10 % = 0.125 m/s), identified at 50 %.
WHILL_GAIN_MPS_PER_PCT = 1.0 / 80.0
#: Input limit |u + u_h| <= 100 % of eq. (4.76).
WHILL_INPUT_LIMIT_PCT = 100.0


def percent_to_velocity(total_pct: ArrayLike) -> FloatArray:
    """Return the wheelchair velocity dx/dt = (u + u_h)/80 [m/s] of eq. (4.76) for input [%]."""
    return np.asarray(total_pct, dtype=float) * WHILL_GAIN_MPS_PER_PCT


def velocity_to_percent(velocity: ArrayLike) -> FloatArray:
    """Return the input [%] that gives velocity [m/s] through eq. (4.76)."""
    return np.asarray(velocity, dtype=float) / WHILL_GAIN_MPS_PER_PCT


def whill_step(position: ArrayLike, total_pct: ArrayLike, dt: float) -> FloatArray:
    """Advance x [m] by dt [s] under eq. (4.76), the input [%] saturated to +-100 % and held."""
    total = np.clip(np.asarray(total_pct, dtype=float), -WHILL_INPUT_LIMIT_PCT,
                    WHILL_INPUT_LIMIT_PCT)
    return np.asarray(position, dtype=float) + percent_to_velocity(total) * dt


@dataclass(frozen=True)
class WheelchairBarrier:
    """ISCSf-ZCBF of eq. (4.79) in the range r = x_o - x [m].

    h = (r - margin) / (1 + L r^2),   dh/dr = (1 - L r^2 + 2 L margin r) / (1 + L r^2)^2,
    dh/dx = -dh/dr, dh/dx_o = dh/dr. With simplified=True, the dissertation's p = 1 design
    approximation (eq. 4.80) is used: h = r - margin, dh/dr = 1.

    Attributes:
        margin: the safe set is r > margin [m] (0.3 m, the D435i's ideal minimum, eq. 4.77).
        curvature: L [1/m^2] of eq. (4.79), > 0 (properness, condition (E1)).
        simplified: use the p = 1 approximation of eq. (4.80).
    """

    margin: float = 0.3
    curvature: float = 0.01
    simplified: bool = False

    def __post_init__(self) -> None:
        """Validate the parameters."""
        object.__setattr__(self, 'margin', require_finite_nonnegative('margin', self.margin))
        object.__setattr__(self, 'curvature',
                           require_finite_positive('curvature', self.curvature))

    @property
    def peak_range(self) -> float:
        """Return r where dh/dr = 0 [m]: margin + sqrt(margin^2 + 1/L); inf if simplified.

        Beyond it h decreases with r (properness), L_g h changes sign and the filter would push
        toward the obstacle, so ranges >= peak_range are treated as 'nothing in view'.
        """
        if self.simplified:
            return math.inf
        return self.margin + math.sqrt(self.margin**2 + 1.0 / self.curvature)

    def value(self, obstacle_range: ArrayLike) -> FloatArray:
        """Return h (eq. 4.79) [m] at range r [m]."""
        r = np.asarray(obstacle_range, dtype=float)
        if self.simplified:
            return r - self.margin
        value: FloatArray = (r - self.margin) / (1.0 + self.curvature * r * r)
        return value

    def range_gradient(self, obstacle_range: ArrayLike) -> FloatArray:
        """Return dh/dr [-] at range r [m] (= dh/dx_o = -dh/dx)."""
        r = np.asarray(obstacle_range, dtype=float)
        if self.simplified:
            return np.ones_like(r)
        denominator = 1.0 + self.curvature * r * r
        gradient: FloatArray = (1.0 - self.curvature * r * r + 2.0 * self.curvature * self.margin
                                * r) / (denominator * denominator)
        return gradient


class AssistStatus(IntEnum):
    """Why the assist produced its command (published with the internals)."""

    OK = 0
    NO_OBSTACLE = 1          # range is +inf or beyond the barrier's peak: no constraint
    OUTSIDE_SAFE_SET = 2     # h <= 0: full retreat, the continuous limit of (4.83) as h -> 0+
    INVALID_INPUT = 3        # a non-finite input: the caller must fail safe


_OK, _NO_OBSTACLE, _OUTSIDE_SAFE_SET, _INVALID_INPUT = (int(s) for s in AssistStatus)


class AssistOutput(NamedTuple):
    """Assist command and internals at one state or a batch (arrays broadcast).

    A NamedTuple: built once per assist step, it must be cheap (a frozen dataclass of ten
    fields costs about 3.5 us to construct in CPython, more than the filter itself).

    Attributes:
        u: correction after saturation [%]; total = u_h + u.
        u_filter: correction of eq. (4.83) before saturation [%].
        u_h: human input [%].
        total: u + u_h, saturated to +-limit [%].
        h: barrier value [m].
        I, J: eqs. (4.84)-(4.85) generalised to the exact barrier [m/s].
        intervening: I < J.
        saturated: the filtered total exceeded the input limit and was clipped.
        status: AssistStatus codes.
    """

    u: FloatArray | float
    u_filter: FloatArray | float
    u_h: FloatArray | float
    total: FloatArray | float
    h: FloatArray | float
    I: FloatArray | float  # noqa: E741 - the dissertation's name
    J: FloatArray | float
    intervening: NDArray[np.bool_] | bool
    saturated: NDArray[np.bool_] | bool
    status: NDArray[np.int_] | int


@dataclass(frozen=True)
class WheelchairAssist:
    """ISCSf-ZCBF assist controller of eqs. (4.83)-(4.85) built on iscsf_tv_filter (4.74)-(4.75).

    With the barrier (4.79): L_f h = 0, L_g h = -(dh/dr)/80, dh/dx_o = dh/dr, so
    I = -(dh/dr) u_h/80 + (dh/dr) xo_dot_hat, J = -alpha(h) + gamma/h + kappa (dh/dr)^2,
    u = 80 (I - J)/(dh/dr) when I < J; with p = 1 and kappa = 1/4 (estimate_error_weight) this
    is exactly (4.83)-(4.85).
    The total u + u_h is then saturated to +-input_limit (eq. 4.76) and the clip reported.
    """

    barrier: WheelchairBarrier = field(default_factory=WheelchairBarrier)
    alpha: QuadraticClassK = field(default_factory=lambda: QuadraticClassK(0.5, 0.0))
    beta: ReciprocalBeta = field(default_factory=lambda: ReciprocalBeta(1e-4))
    input_limit: float = WHILL_INPUT_LIMIT_PCT
    estimate_error_weight: float = 0.25
    _scalars: tuple[float, float, bool, float, float, float, float, float, float] = field(
        init=False, repr=False, compare=False,
        default=(0.0, 0.0, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25))

    def __post_init__(self) -> None:
        """Validate the input limit; keep the scalars of the hot path in one tuple."""
        object.__setattr__(self, 'input_limit',
                           require_finite_positive('input_limit', self.input_limit))
        object.__setattr__(self, 'estimate_error_weight', require_finite_positive(
            'estimate_error_weight', self.estimate_error_weight))
        b = self.barrier
        object.__setattr__(self, '_scalars', (
            b.margin, b.curvature, b.simplified, b.peak_range, self.alpha.eta1,
            self.alpha.eta2, self.beta.gamma, self.input_limit, self.estimate_error_weight))

    def evaluate(self, obstacle_range: ArrayLike, obstacle_velocity: ArrayLike,
                 u_h: ArrayLike, error_weight: ArrayLike | None = None) -> AssistOutput:
        """Return the command for range r = x_o - x [m], estimate dx_o/dt [m/s] and u_h [%].

        error_weight: kappa for this call (default estimate_error_weight). r = +inf means
        nothing in view. Non-finite velocity or u_h, or NaN range, give status
        INVALID_INPUT with total = min(u_h, 0) clipped: never forward on bad data.
        """
        r_in, v_in, uh_in = np.broadcast_arrays(np.asarray(obstacle_range, float),
                                                np.asarray(obstacle_velocity, float),
                                                np.asarray(u_h, float))
        invalid = np.isnan(r_in) | ~np.isfinite(v_in) | ~np.isfinite(uh_in)
        no_obstacle = ~invalid & (r_in >= self.barrier.peak_range)
        r = np.where(invalid | no_obstacle, self.barrier.margin + 1.0, r_in)
        v = np.where(invalid, 0.0, v_in)
        uh = np.where(np.isfinite(uh_in), uh_in, 0.0)
        h = self.barrier.value(r)
        outside = ~invalid & ~no_obstacle & ~(h > 0.0)
        h_safe = np.where(outside, 1.0, h)
        slope = self.barrier.range_gradient(r)
        lgh = -slope * WHILL_GAIN_MPS_PER_PCT
        result = iscsf_tv_filter(h_safe, 0.0, lgh[..., None], slope[..., None], v[..., None],
                                 uh[..., None], self.alpha, self.beta, on_invalid='flag',
                                 error_weight=self.estimate_error_weight if error_weight is None
                                 else np.broadcast_to(np.asarray(error_weight, float),
                                                      r.shape))
        computed = ~invalid & ~no_obstacle & ~outside & result.valid
        u_filter = np.where(computed, np.asarray(result.u)[..., 0], 0.0)
        desired = uh + u_filter
        # h <= 0: the limit of (4.83) as h -> 0+ is J -> +inf, i.e. full retreat.
        desired = np.where(outside, -np.inf, desired)
        # Bad data: never forward; moving away from the obstacle stays allowed.
        fail_safe = invalid | (~outside & ~no_obstacle & ~result.valid)
        desired = np.where(fail_safe, np.minimum(uh, 0.0), desired)
        total = np.clip(desired, -self.input_limit, self.input_limit)
        saturated = ~fail_safe & (np.abs(desired) > self.input_limit)
        status = np.full(r.shape, int(AssistStatus.OK), dtype=int)
        status = np.where(no_obstacle, int(AssistStatus.NO_OBSTACLE), status)
        status = np.where(outside, int(AssistStatus.OUTSIDE_SAFE_SET), status)
        status = np.where(fail_safe, int(AssistStatus.INVALID_INPUT), status)
        return AssistOutput(
            u=total - uh, u_filter=u_filter, u_h=uh, total=total,
            h=np.where(no_obstacle, np.inf, np.where(invalid, np.nan, h)),
            I=np.where(computed, result.I, np.nan), J=np.where(computed, result.J, np.nan),
            intervening=computed & result.intervening, saturated=saturated, status=status)

    def evaluate_one(self, obstacle_range: float, obstacle_velocity: float,
                     u_h: float, error_weight: float | None = None) -> AssistOutput:
        """Return evaluate() for one state with plain float arithmetic (the node's hot path).

        Same equations (4.79), (4.83)-(4.85) and the same special cases as evaluate(); a test
        checks both agree on random and hostile states.
        """
        r_in, v_in, uh_in = float(obstacle_range), float(obstacle_velocity), float(u_h)
        margin, curvature, simplified, peak, eta1, eta2, gamma, limit, kappa = self._scalars
        if error_weight is not None:
            kappa = error_weight
        uh = uh_in if math.isfinite(uh_in) else 0.0
        nan = math.nan
        if math.isnan(r_in) or not math.isfinite(v_in) or not math.isfinite(uh_in):
            return self._fail_safe(uh)
        if r_in >= peak:
            total = min(max(uh, -limit), limit)
            return AssistOutput(total - uh, 0.0, uh, total, math.inf, nan, nan, False,
                                abs(uh) > limit, _NO_OBSTACLE)
        if simplified:
            h, slope = r_in - margin, 1.0
        else:
            lr2 = curvature * r_in * r_in
            denominator = 1.0 + lr2
            h = (r_in - margin) / denominator
            slope = (1.0 - lr2 + 2.0 * curvature * margin * r_in) / (denominator * denominator)
        if not h > 0.0:
            return AssistOutput(-limit - uh, 0.0, uh, -limit, h, nan, nan, False, True,
                                _OUTSIDE_SAFE_SET)
        lgh = -slope * WHILL_GAIN_MPS_PER_PCT
        i_val = lgh * uh + slope * v_in                                       # (4.84)
        alpha = eta1 * h + eta2 * h * abs(h)
        j_val = -alpha + gamma / h + kappa * slope * slope                    # (4.85)
        deficit = j_val - i_val
        u_filter = 0.0
        if deficit > 0.0:
            if lgh == 0.0:
                return self._fail_safe(uh)
            u_filter = deficit / lgh                                          # (4.83)
        desired = uh + u_filter
        total = min(max(desired, -limit), limit)
        return AssistOutput(total - uh, u_filter, uh, total, h, i_val, j_val, deficit > 0.0,
                            abs(desired) > limit, _OK)

    def _fail_safe(self, uh: float) -> AssistOutput:
        total = min(max(min(uh, 0.0), -self.input_limit), self.input_limit)
        return AssistOutput(total - uh, 0.0, uh, total, math.nan, math.nan, math.nan, False,
                            False, _INVALID_INPUT)
