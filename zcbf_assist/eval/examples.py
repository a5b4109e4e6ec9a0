# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The example systems and barriers of chapters 3-4, with their exact Lie derivatives.

Each barrier function returns (h, dh/dx) at a state; the Lie derivatives follow as
L_f h = dh/dx . f and L_g h = dh/dx . g. Units follow the dissertation (dimensionless examples).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def weierstrass_g2(x1: float, t: float, a: float = 0.5, b: float = 15.0,
                   terms: int = 101) -> float:
    """Return g2 = 3 + sum_{n=0}^{terms-1} a^n cos(b^n pi x1) + 0.5 sin t, eqs. (3.50), (4.33)."""
    n = np.arange(terms, dtype=float)
    return float(3.0 + np.sum(a**n * np.cos(b**n * np.pi * x1)) + 0.5 * np.sin(t))


def ex33_drift(x: FloatArray, k: float) -> FloatArray:
    """Return f(x) of eqs. (3.36)-(3.37): [(K x1^4 - x1)/(2 K x1^3 + 1) + x2, 0]."""
    x1, x2 = x
    return np.array([(k * x1**4 - x1) / (2.0 * k * x1**3 + 1.0) + x2, 0.0])


def ex33_barrier(x: FloatArray, k: float) -> tuple[float, FloatArray]:
    """Return h = x1/(K x1^3 + x1 x2^2 - 1) of eq. (3.39) (also 3.52 with L1 = K, L2 = 1)."""
    return reciprocal_barrier(x, k, 1.0)


def reciprocal_barrier(x: FloatArray, l1: float, l2: float) -> tuple[float, FloatArray]:
    """Return h = x1/(L1 x1^3 + L2 x1 x2^2 - 1) of eq. (3.52) and dh/dx (cf. eq. 3.53)."""
    x1, x2 = x
    denominator = l1 * x1**3 + l2 * x1 * x2**2 - 1.0
    h = x1 / denominator
    dh_dx1 = -(2.0 * l1 * x1**3 + 1.0) / denominator**2
    dh_dx2 = -2.0 * l2 * x1**2 * x2 / denominator**2
    return h, np.array([dh_dx1, dh_dx2])


def ex34_zcbf(x: float) -> tuple[float, float]:
    """Return the conventional ZCBF h_a = -x of eq. (3.42) and dh_a/dx."""
    return -x, -1.0


def ex34_szcbf(x: float, k: float) -> tuple[float, float]:
    """Return the S-ZCBF h = -x/(1 - K x^3) of eq. (3.43) and dh/dx = -(1 + 2Kx^3)/(1-Kx^3)^2."""
    denominator = 1.0 - k * x**3
    return -x / denominator, -(1.0 + 2.0 * k * x**3) / denominator**2


def proper_halfplane_barrier(x: FloatArray, k: float) -> tuple[float, FloatArray]:
    """Return h = -x1/(1 + K(x1^2 + x2^2)) of eq. (3.57) and dh/dx (cf. eq. 3.58)."""
    x1, x2 = x
    p_inv = 1.0 + k * (x1**2 + x2**2)
    h = -x1 / p_inv
    dh_dx1 = -(1.0 - k * (x1**2 - x2**2)) / p_inv**2
    dh_dx2 = 2.0 * k * x1 * x2 / p_inv**2
    return h, np.array([dh_dx1, dh_dx2])


def viability_barrier(x: FloatArray, a: float, k: float) -> tuple[float, FloatArray]:
    """Return the viability-kernel CBF of eq. (3.81) and dh/dx (eq. 3.82 for x2 >= 0).

    h = -(x1 + (x2^2 + |x2| x2)/(4a)) / (1 + K(x1^2 + x2^2)); a is the deceleration limit.
    """
    x1, x2 = x
    braking = (x2 * x2 + abs(x2) * x2) / (4.0 * a)
    braking_dx2 = (x2 + abs(x2)) / (2.0 * a)
    numerator = x1 + braking
    p_inv = 1.0 + k * (x1**2 + x2**2)
    h = -numerator / p_inv
    dh_dx1 = -(p_inv - numerator * 2.0 * k * x1) / p_inv**2
    dh_dx2 = -(braking_dx2 * p_inv - numerator * 2.0 * k * x2) / p_inv**2
    return h, np.array([dh_dx1, dh_dx2])


def tv_barrier(x: FloatArray, x_o: float, xo_dot: float, xo_ddot: float, l1: float,
               l2: float) -> tuple[float, FloatArray, float]:
    """Return the Tv-ZCBF of eq. (4.34), dh/dx and dh/dt (eq. 4.35).

    h = -(x1 - x_o)/(1 + L1 (x1 - x_o)^2 + L2 (x2 - dx_o/dt)^2). The second term of (4.35)'s
    dh/dt is printed with dx_o/dt; the chain rule gives d2x_o/dt2 (as used here).
    """
    e1 = x[0] - x_o
    e2 = x[1] - xo_dot
    p_inv = 1.0 + l1 * e1**2 + l2 * e2**2
    h = -e1 / p_inv
    dh_de1 = (l1 * e1**2 - l2 * e2**2 - 1.0) / p_inv**2
    dh_de2 = 2.0 * l2 * e1 * e2 / p_inv**2
    dh_dt = -dh_de1 * xo_dot - dh_de2 * xo_ddot
    return h, np.array([dh_de1, dh_de2]), dh_dt
