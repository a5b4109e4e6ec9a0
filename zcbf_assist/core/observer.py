# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""High-gain-observer differentiator of eq. (4.69), discretised exactly.

Continuous form (eq. 4.69), with the measured obstacle position x_o [m]:
    dz1/dt = z2 + (alpha1 / eps) (x_o - z1)
    dz2/dt = (alpha2 / eps^2) (x_o - z1)
    y = z2 = estimate of dx_o/dt [m/s]
i.e. dz/dt = A z + B x_o with A = [[-alpha1/eps, 1], [-alpha2/eps^2, 0]], B = [alpha1/eps,
alpha2/eps^2]. For x_o held constant over a step of length dt the solution is exact:
    z(t + dt) = [x_o, 0] + expm(A dt) (z(t) - [x_o, 0])
since [x_o, 0] is the equilibrium. A is Hurwitz (alpha1, alpha2 > 0), so |expm(A dt)| decays for
every dt > 0: the discrete observer is stable for any sample time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ParameterError, require_finite_positive

FloatArray = NDArray[np.float64]


def observer_matrix(alpha1: float, alpha2: float, epsilon: float) -> FloatArray:
    """Return A of eq. (4.69) [1/s]; gains K_o = [alpha1/eps, alpha2/eps^2] (eq. 4.70)."""
    return np.array([[-alpha1 / epsilon, 1.0], [-alpha2 / epsilon**2, 0.0]])


def expm_2x2(matrix: FloatArray, dt: float) -> FloatArray:
    """Return expm(matrix * dt) of a real 2x2 matrix in closed form (Cayley-Hamilton).

    expm(A t) = e^{s t} (c(t) I + g(t) (A - s I)), s = tr(A)/2, q^2 = s^2 - det(A), with
    c = cosh(q t), g = sinh(q t)/q (q^2 > 0), cos/sin for q^2 < 0, and c = 1, g = t for q = 0.
    """
    a = np.asarray(matrix, dtype=float)
    s = 0.5 * (a[0, 0] + a[1, 1])
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    q_sq = s * s - det
    t = float(dt)
    shifted = a - s * np.eye(2)
    if q_sq > 0.0:
        q = math.sqrt(q_sq)
        if q * t < 1e-6:
            c_exp = math.exp(s * t)
            c_part, g_part = c_exp, c_exp * t
        else:
            e_plus = math.exp((s + q) * t)
            e_minus = math.exp((s - q) * t)
            c_part = 0.5 * (e_plus + e_minus)
            g_part = 0.5 * (e_plus - e_minus) / q
    elif q_sq < 0.0:
        w = math.sqrt(-q_sq)
        c_exp = math.exp(s * t)
        c_part = c_exp * math.cos(w * t)
        g_part = c_exp * (math.sin(w * t) / w if w * t > 1e-12 else t)
    else:
        c_exp = math.exp(s * t)
        c_part, g_part = c_exp, c_exp * t
    out: FloatArray = c_part * np.eye(2) + g_part * shifted
    return out


@dataclass(frozen=True)
class ObserverGains:
    """Gains of eq. (4.69): alpha1, alpha2 > 0 (s^2 + alpha1 s + alpha2 Hurwitz), eps > 0 [s]."""

    alpha1: float = 3.0
    alpha2: float = 2.0
    epsilon: float = 0.5

    def __post_init__(self) -> None:
        """Validate: a monic second-order polynomial is Hurwitz iff both coefficients are > 0."""
        for name in ('alpha1', 'alpha2'):
            value = getattr(self, name)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ParameterError(name, f'must be a number, got {value!r}') from None
            if not (math.isfinite(number) and number > 0.0):
                raise ParameterError(
                    name, f'must be finite and > 0 so that s^2 + alpha1 s + alpha2 is Hurwitz, '
                    f'got {value!r}')
            object.__setattr__(self, name, number)
        object.__setattr__(self, 'epsilon', require_finite_positive('epsilon', self.epsilon))

    @property
    def matrix(self) -> FloatArray:
        """Return the observer matrix A [1/s]."""
        return observer_matrix(self.alpha1, self.alpha2, self.epsilon)

    def transition(self, dt: float) -> FloatArray:
        """Return expm(A dt) for a step of dt >= 0 seconds."""
        return expm_2x2(self.matrix, dt)


def observer_step(state: ArrayLike, measurement: ArrayLike, transition: FloatArray) -> FloatArray:
    """Advance z (shape (..., 2)) one step with x_o held at measurement [m] (exact ZOH of 4.69)."""
    z = np.asarray(state, dtype=float)
    x_o = np.asarray(measurement, dtype=float)
    offset = z.copy()
    offset[..., 0] -= x_o
    advanced = offset @ transition.T
    advanced[..., 0] += x_o
    return advanced


@dataclass
class HighGainObserver:
    """Stateful high-gain observer of eq. (4.69) for one obstacle coordinate.

    z1 estimates x_o [m], z2 estimates dx_o/dt [m/s]. update() takes the newest measurement and the
    time since the previous one; the measurement is held over that interval.
    """

    gains: ObserverGains = field(default_factory=ObserverGains)
    state: FloatArray = field(default_factory=lambda: np.zeros(2))
    _cache_dt: float = field(default=-1.0, repr=False)
    _cache_phi: FloatArray = field(default_factory=lambda: np.eye(2), repr=False)

    def reset(self, position: float, velocity: float = 0.0) -> None:
        """Set z = (position [m], velocity [m/s])."""
        if not (math.isfinite(position) and math.isfinite(velocity)):
            raise ParameterError('observer state', f'must be finite, got {(position, velocity)}')
        self.state = np.array([float(position), float(velocity)])

    def update(self, measurement: float, dt: float) -> FloatArray:
        """Advance by dt >= 0 s with x_o = measurement [m] held; return z (a copy)."""
        if not math.isfinite(measurement):
            raise ParameterError('measurement', f'must be finite, got {measurement!r}')
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ParameterError('dt', f'must be finite and >= 0, got {dt!r}')
        if dt != self._cache_dt:
            self._cache_phi = self.gains.transition(dt)
            self._cache_dt = dt
        self.state = observer_step(self.state, measurement, self._cache_phi)
        return self.state.copy()

    @property
    def position(self) -> float:
        """Return z1, the filtered obstacle position [m]."""
        return float(self.state[0])

    @property
    def velocity(self) -> float:
        """Return z2, the estimated obstacle velocity [m/s] (eq. 4.69 output y)."""
        return float(self.state[1])
