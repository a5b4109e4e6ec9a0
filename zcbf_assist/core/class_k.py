# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Extended class-K functions alpha(h) and the ISCSf margin beta(h).

Barrier values h are in the barrier's own unit; alpha(h) and beta(h) are in that unit per second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import require_finite_nonnegative, require_finite_positive

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class QuadraticClassK:
    """Extended class-K function alpha(h) = eta1 h + eta2 h |h|, eqs. (3.59), (3.83), (4.85).

    For h >= 0 this is the dissertation's eta1 h + eta2 h^2; the odd extension h |h| keeps alpha
    strictly increasing (extended class K) for h < 0 too. eta1 > 0 [1/s], eta2 >= 0 [1/(unit s)].
    """

    eta1: float
    eta2: float = 0.0

    def __post_init__(self) -> None:
        """Validate the gains."""
        object.__setattr__(self, 'eta1', require_finite_positive('eta1', self.eta1))
        object.__setattr__(self, 'eta2', require_finite_nonnegative('eta2', self.eta2))

    def __call__(self, h: ArrayLike) -> FloatArray:
        """Return alpha(h)."""
        if isinstance(h, float):
            return self.eta1 * h + self.eta2 * h * abs(h)
        value = np.asarray(h, dtype=float)
        out: FloatArray = self.eta1 * value + self.eta2 * value * np.abs(value)
        return out

    def slope_bound(self, h_max: float) -> float:
        """Return gamma with alpha(h) <= gamma h on 0 < h <= h_max (Lemma 3.1, eq. 3.15)."""
        return self.eta1 + self.eta2 * max(float(h_max), 0.0)


def linear_class_k(gamma: float) -> QuadraticClassK:
    """Return alpha(h) = gamma h, the linear class-K function of eq. (3.24), gamma > 0 [1/s]."""
    return QuadraticClassK(eta1=gamma, eta2=0.0)


@dataclass(frozen=True)
class ReciprocalBeta:
    """beta(h) = gamma / h with rho(h) = gamma / h^2, eqs. (4.81)-(4.82); gamma > 0.

    beta is defined on the safe set h > 0; at h <= 0 it returns +inf (no finite margin exists).
    """

    gamma: float

    def __post_init__(self) -> None:
        """Validate gamma."""
        object.__setattr__(self, 'gamma', require_finite_positive('gamma', self.gamma))

    def __call__(self, h: ArrayLike) -> FloatArray:
        """Return beta(h) = gamma / h for h > 0 and +inf elsewhere (eq. 4.82)."""
        value = np.asarray(h, dtype=float)
        with np.errstate(divide='ignore', invalid='ignore'):
            return np.where(value > 0.0, self.gamma / np.where(value > 0.0, value, 1.0), np.inf)

    def rho(self, disturbance_norm: ArrayLike) -> FloatArray:
        """Return the class-L function gamma / |d|^2 of eq. (4.81) at |d| = disturbance_norm."""
        value = np.asarray(disturbance_norm, dtype=float)
        with np.errstate(divide='ignore'):
            out: FloatArray = self.gamma / (value * value)
            return out

    def tolerated_disturbance(self, h: ArrayLike) -> FloatArray:
        """Return the disturbance bound rho^-1(h) = sqrt(gamma / h) tolerated at h (Thm. 4.3)."""
        return np.sqrt(self(h))

