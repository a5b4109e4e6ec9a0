# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Integrators for the reproductions: adaptive (scipy, with events) and fixed-step RK4."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from zcbf_assist.core.errors import IntegrationError

FloatArray = NDArray[np.float64]
Rhs = Callable[[float, FloatArray], FloatArray]


@dataclass(frozen=True)
class Trajectory:
    """Sampled solution: t [s] of shape (N,), x of shape (N, n); stopped_at: event time or None."""

    t: FloatArray
    x: FloatArray
    stopped_at: float | None = None


def adaptive(rhs: Rhs, x0: FloatArray, t_end: float, *, samples: int = 4001,
             rtol: float = 1e-8, atol: float = 1e-10, max_step: float = 0.01,
             escape: float | None = None, method: str = 'BDF') -> Trajectory:
    """Integrate with scipy's solve_ivp; stop where max|x| reaches escape (finite escape time).

    BDF by default: near the safe-set boundary the closed loops here become stiff (the filter's
    gain grows as L_g h -> 0), where explicit methods take millions of steps.
    """
    events = None
    if escape is not None:
        def escaped(_t: float, x: FloatArray) -> float:
            return float(escape - np.max(np.abs(x)))
        escaped.terminal = True  # type: ignore[attr-defined]
        events = [escaped]
    solution = solve_ivp(rhs, (0.0, t_end), np.asarray(x0, float), method=method, rtol=rtol,
                         atol=atol, max_step=max_step, dense_output=True, events=events)
    if solution.status < 0:
        raise IntegrationError(f'integration failed: {solution.message}')
    stopped = None
    t_final = t_end
    if events is not None and solution.t_events[0].size:
        stopped = float(solution.t_events[0][0])
        t_final = stopped
    t = np.linspace(0.0, t_final, samples)
    return Trajectory(t=t, x=solution.sol(t).T, stopped_at=stopped)


def rk4(rhs: Rhs, x0: FloatArray, t_end: float, dt: float) -> Trajectory:
    """Integrate with classical fixed-step RK4 (for right-hand sides that are not Lipschitz)."""
    steps = int(round(t_end / dt))
    x = np.empty((steps + 1, len(x0)))
    x[0] = x0
    t = np.arange(steps + 1) * dt
    for k in range(steps):
        tk, xk = t[k], x[k]
        k1 = rhs(tk, xk)
        k2 = rhs(tk + 0.5 * dt, xk + 0.5 * dt * k1)
        k3 = rhs(tk + 0.5 * dt, xk + 0.5 * dt * k2)
        k4 = rhs(tk + dt, xk + dt * k3)
        x[k + 1] = xk + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return Trajectory(t=t.astype(np.float64), x=x)


def rk4_converged(rhs: Rhs, x0: FloatArray, t_end: float, dt: float) -> tuple[Trajectory, float]:
    """Run RK4 at dt and dt/2; return the dt/2 run and max |x_dt - x_dt/2| on the dt grid."""
    coarse = rk4(rhs, x0, t_end, dt)
    fine = rk4(rhs, x0, t_end, dt / 2.0)
    return fine, float(np.max(np.abs(coarse.x - fine.x[::2])))


def adaptive_converged(rhs: Rhs, x0: FloatArray, t_end: float,
                       **kwargs: float | str | None) -> tuple[Trajectory, float]:
    """Run adaptive() at rtol 1e-8 and at 1e-6; return the first and max |x difference|."""
    fine = adaptive(rhs, x0, t_end, **kwargs)  # type: ignore[arg-type]
    loose = dict(kwargs, rtol=1e-6, atol=1e-8)
    coarse = adaptive(rhs, x0, t_end, **loose)  # type: ignore[arg-type]
    n = min(len(fine.t), len(coarse.t))
    if fine.stopped_at is not None:
        return fine, math.nan
    return fine, float(np.max(np.abs(fine.x[:n] - coarse.x[:n])))


def linearly_implicit_euler(rhs: Rhs, x0: FloatArray, t_end: float, dt: float,
                            stiff_index: int) -> Trajectory:
    """Integrate with a Rosenbrock-Euler step implicit in one stiff coordinate.

    Near the safe-set boundary the filters' gain d u / d x grows like 1/|L_g h|, which makes the
    closed loop stiff in the input channel (x[stiff_index]). With c = d f / d x_s (by a forward
    difference), the step solves (I - dt c e_s^T) dx = dt f exactly (Sherman-Morrison):
    dx_s = dt f_s / (1 - dt c_s), dx = dt f + dt c dx_s. It is first-order accurate and stable
    for any dt on that mode; the other coordinates are explicit (the Weierstrass g2 has no
    derivative in x1, so no Jacobian in x1 is formed).
    """
    steps = int(round(t_end / dt))
    x = np.empty((steps + 1, len(x0)))
    x[0] = x0
    t = np.arange(steps + 1) * dt
    for k in range(steps):
        xk = x[k]
        f = rhs(t[k], xk)
        delta = 1e-7 * max(1.0, abs(xk[stiff_index]))
        shifted = xk.copy()
        shifted[stiff_index] += delta
        column = (rhs(t[k], shifted) - f) / delta
        denominator = 1.0 - dt * column[stiff_index]
        if denominator < 1e-3:  # the mode is not stiff-stable here: take the explicit step
            x[k + 1] = xk + dt * f
            continue
        stiff_step = dt * f[stiff_index] / denominator
        step = dt * f + dt * column * stiff_step
        step[stiff_index] = stiff_step
        x[k + 1] = xk + step
    return Trajectory(t=t.astype(np.float64), x=x)


def lie_converged(rhs: Rhs, x0: FloatArray, t_end: float, dt: float,
                  stiff_index: int) -> tuple[Trajectory, float]:
    """Run linearly_implicit_euler at dt and dt/2; return the dt/2 run and max |difference|."""
    coarse = linearly_implicit_euler(rhs, x0, t_end, dt, stiff_index)
    fine = linearly_implicit_euler(rhs, x0, t_end, dt / 2.0, stiff_index)
    return fine, float(np.max(np.abs(coarse.x - fine.x[::2])))
