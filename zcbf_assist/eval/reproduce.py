# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Reruns of every computer simulation of chapters 3-4 with the dissertation's parameters.

Each ID simulates, checks the claim the dissertation makes of its figures against the simulated
trajectory, and writes ID.png (the figure group's panels) and ID.json (metrics and checks).
The dissertation states no horizons; the ones used are listed per ID (HORIZONS_S).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
import math
from pathlib import Path
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta, linear_class_k
from zcbf_assist.core.errors import UnknownNameError
from zcbf_assist.core.filters import input_constrained_filter, szcbf_filter_1d, tv_zcbf_filter
from zcbf_assist.core.observer import HighGainObserver, ObserverGains
from zcbf_assist.core.wheelchair import WheelchairAssist, WheelchairBarrier, percent_to_velocity
from zcbf_assist.eval import examples as ex
from zcbf_assist.eval.integrate import (
    Trajectory,
    adaptive,
    adaptive_converged,
    lie_converged,
    rk4,
)
from zcbf_assist.output import write_json

FloatArray = NDArray[np.float64]

#: Simulation horizons [s] (the dissertation gives none; chosen to show each figure's claim).
#: Largest |x(dt) - x(dt/2)| (fixed step) or |x(rtol 1e-6) - x(rtol 1e-8)| (adaptive BDF)
#: accepted as a converged trajectory, in state units (the states here are O(1) to O(10)).
#: The fixed-step cases converge slowly by nature: the Weierstrass g2 is only Hoelder
#: continuous (exponent log 2 / log 15 = 0.26) and Example 3.3 slides on its discontinuity.
CONVERGENCE_TOL = 5e-2
CONVERGED = f'converged: max |x_coarse - x_fine| < {CONVERGENCE_TOL:g}'
HORIZONS_S = {
    'ex3.3': 10.0, 'ex3.4': 10.0, 'sec3.4.3': 40.0, 'ex3.5': 10.0, 'sec3.5.3-input': 10.0,
    'sec3.5.3-eta': 10.0, 'sec3.5.3-boundary': 10.0, 'sec4.1.4': 20.0, 'sec4.3': 20.0,
}


@dataclass
class Result:
    """Simulated signals (name -> dict of arrays), metrics and the checks of the claims."""

    runs: dict[str, dict[str, FloatArray]]
    metrics: dict[str, Any]
    checks: dict[str, bool]
    elapsed_s: float = 0.0


@dataclass(frozen=True)
class Reproduction:
    """One reproduction ID: its figures, what it shows, and how to simulate and plot it."""

    id: str
    figures: str
    claim: str
    simulate: Callable[[], Result]
    plot: Callable[[Result, Path], None]
    panels: tuple[str, ...] = field(default_factory=tuple)


def _jump_at(u_of_x: Callable[[FloatArray], float], x: FloatArray, axis: int,
             level: float, delta: float = 1e-9) -> float:
    """Return |u(x with x[axis] = level + delta) - u(x with x[axis] = level - delta)|."""
    above = np.array(x, dtype=float)
    below = np.array(x, dtype=float)
    above[axis] = level + delta
    below[axis] = level - delta
    return abs(u_of_x(above) - u_of_x(below))


def _applied_input(traj: Trajectory, gain: FloatArray, u_h: FloatArray) -> FloatArray:
    """Return the u each implicit step applied: (x2[k+1] - x2[k]) / (dt g2[k]) - u_h[k].

    The linearly implicit integrator applies the controller at the end of its step; at the
    filter's high gain near L_g h = 0 the controller evaluated at a sample differs from what was
    applied by gain x (state error), so the figures show the applied input.
    """
    rate = np.diff(traj.x[:, 1]) / np.diff(traj.t)
    applied = rate / gain[:-1] - u_h[:-1]
    return np.append(applied, applied[-1])


def _crossings(signal: FloatArray) -> NDArray[np.int_]:
    """Return indices k where signal changes sign between k and k + 1."""
    s = np.sign(signal)
    return np.nonzero(s[:-1] * s[1:] < 0)[0]


# ---------------------------------------------------------------- Example 3.3 (Figs. 3.2-3.3)
EX33: dict[str, Any]
EX33 = {'K': 1e-3, 'gamma': 1.0, 'u_h': 3.0, 'x0': (-5.0, -2.0)}


def _ex33_control(x: FloatArray) -> float:
    h, grad = ex.ex33_barrier(x, EX33['K'])
    f = ex.ex33_drift(x, EX33['K'])
    return float(szcbf_filter_1d(h, grad @ f, grad[1], EX33['u_h'], EX33['gamma'],
                                 on_invalid='flag').u)


def simulate_ex33() -> Result:
    """Simulate Example 3.3: S-ZCBF controller (3.23), non-strict candidate (3.39)."""
    def rhs(_t: float, x: FloatArray) -> FloatArray:
        out: FloatArray = ex.ex33_drift(x, EX33['K']) + np.array(
            [0.0, _ex33_control(x) + EX33['u_h']])
        return out

    # The controller is discontinuous at x2 = 0 and the closed loop slides (chatters) on it,
    # so the convergence check is on the position x1; RK4 at 1e-3 s vs 5e-4 s.
    coarse = rk4(rhs, np.array(EX33['x0']), HORIZONS_S['ex3.3'], 1e-3)
    traj = rk4(rhs, np.array(EX33['x0']), HORIZONS_S['ex3.3'], 5e-4)
    conv = float(np.max(np.abs(coarse.x[:, 0] - traj.x[::2, 0])))
    u = np.array([_ex33_control(x) for x in traj.x])
    h = np.array([ex.ex33_barrier(x, EX33['K'])[0] for x in traj.x])
    cross = _crossings(traj.x[:, 1])
    jumps = [_jump_at(_ex33_control, traj.x[k], 1, 0.0) for k in cross]
    metrics: dict[str, Any]
    metrics = {'max_x1': float(traj.x[:, 0].max()), 'min_h': float(h.min()),
               'x2_zero_crossings_t': [float(traj.t[k]) for k in cross],
               'u_jump_at_x2_zero': float(max(jumps)) if jumps else 0.0,
               'integrator': 'RK4', 'dt_s': 5e-4, 'convergence_max_abs_dx1': conv}
    checks = {'x1 < 0 for all t': bool(traj.x[:, 0].max() < 0.0),
              'u jumps at x2 = 0 (> 0.01)': bool(metrics['u_jump_at_x2_zero'] > 0.01),
              CONVERGED: bool(conv < CONVERGENCE_TOL)}
    return Result({'S-ZCBF': {'t': traj.t, 'x1': traj.x[:, 0], 'x2': traj.x[:, 1], 'u': u,
                              'u_h': np.full_like(u, EX33['u_h']), 'h': h}}, metrics, checks)


# ---------------------------------------------------------------- Example 3.4 (Figs. 3.4-3.5)
EX34: dict[str, Any]
EX34 = {'K': 0.01, 'gamma': 1.0, 'u_h': 0.0, 'x0': -1.0}


def _ex34_control(x: float, barrier: Callable[[float], tuple[float, float]]) -> float:
    h, dh = barrier(x)
    return float(szcbf_filter_1d(h, dh * (-x * x), dh, EX34['u_h'], EX34['gamma'],
                                 on_invalid='flag').u)


def simulate_ex34() -> Result:
    """Simulate Example 3.4: ZCBF (3.42) escapes at t = 1; the S-ZCBF (3.43) does not."""
    runs: dict[str, dict[str, FloatArray]] = {}
    out: dict[str, float] = {}
    barriers = {'ZCBF h_a = -x (3.42)': ex.ex34_zcbf,
                'S-ZCBF (3.43)': lambda x: ex.ex34_szcbf(x, EX34['K'])}
    for name, barrier in barriers.items():
        def rhs(_t: float, x: FloatArray, barrier: Callable[[float], Any] = barrier) -> FloatArray:
            return np.array([-x[0] ** 2 + _ex34_control(x[0], barrier) + EX34['u_h']])

        traj = adaptive(rhs, np.array([EX34['x0']]), HORIZONS_S['ex3.4'], escape=1e8,
                        max_step=0.01)
        u = np.array([_ex34_control(x, barrier) for x in traj.x[:, 0]])
        runs[name] = {'t': traj.t, 'x': traj.x[:, 0], 'u': u}
        out[name] = traj.stopped_at if traj.stopped_at is not None else math.inf
    escape = out['ZCBF h_a = -x (3.42)']
    szcbf = runs['S-ZCBF (3.43)']
    metrics: dict[str, Any]
    metrics = {'zcbf_escape_time': float(escape), 'zcbf_escape_level': 1e8,
               'szcbf_max_abs_x': float(np.max(np.abs(szcbf['x']))),
               'szcbf_horizon_s': HORIZONS_S['ex3.4']}
    checks = {'ZCBF: x -> -inf before t = 1 (analytic 1/(t-1))': bool(escape <= 1.0),
              'S-ZCBF: exists and bounded over the horizon':
                  bool(math.isinf(out['S-ZCBF (3.43)']) and np.all(szcbf['x'] < 0.0))}
    return Result(runs, metrics, checks)


# ---------------------------------------------------------- Section 3.4.3 (Figs. 3.7-3.9)
SEC343: dict[str, Any]
SEC343 = {'L1': 1e-3, 'L2': 0.05, 'gamma': 0.3, 'a': 0.5, 'b': 15.0, 'terms': 101,
          'x0': (-5.0, -1.0), 'dt': 2e-3}


def _sec343_u_h(t: float) -> float:
    return 1.0 - 0.5 * math.cos(math.pi * t / 20.0)


def _sec343_control(x: FloatArray, t: float) -> float:
    h, grad = ex.reciprocal_barrier(x, SEC343['L1'], SEC343['L2'])
    g2 = ex.weierstrass_g2(x[0], t, SEC343['a'], SEC343['b'], SEC343['terms'])
    return float(szcbf_filter_1d(h, grad[0] * x[1], grad[1] * g2, _sec343_u_h(t),
                                 SEC343['gamma'], on_invalid='flag').u)


def simulate_sec343() -> Result:
    """Section 3.4.3: non-Lipschitz g2 (Weierstrass), S-ZCBF (3.52), continuous u at x2 = 0."""
    def rhs(t: float, x: FloatArray) -> FloatArray:
        g2 = ex.weierstrass_g2(x[0], t, SEC343['a'], SEC343['b'], SEC343['terms'])
        return np.array([x[1], g2 * (_sec343_control(x, t) + _sec343_u_h(t))])

    traj, conv = lie_converged(rhs, np.array(SEC343['x0']), HORIZONS_S['sec3.4.3'],
                               SEC343['dt'], stiff_index=1)
    t, x = traj.t, traj.x
    u_h = np.array([_sec343_u_h(tk) for tk in t])
    g2 = np.array([ex.weierstrass_g2(xk[0], tk) for tk, xk in zip(t, x)])
    u = _applied_input(traj, g2, u_h)
    h = np.array([ex.reciprocal_barrier(xk, SEC343['L1'], SEC343['L2'])[0] for xk in x])
    cross = _crossings(x[:, 1])
    jumps = [_jump_at(partial(_sec343_control, t=float(t[k])), x[k], 1, 0.0) for k in cross]
    metrics: dict[str, Any]
    metrics = {'max_x1': float(x[:, 0].max()), 'min_h': float(h.min()),
               'x2_zero_crossings_t': [float(t[k]) for k in cross],
               'u_jump_at_x2_zero': float(max(jumps)) if jumps else 0.0,
               'g2_min': float(g2.min()), 'g2_max': float(g2.max()),
               'integrator': 'linearly implicit Euler', 'dt_s': SEC343['dt'] / 2,
               'convergence_max_abs_dx': conv}
    checks = {'x in S (x1 < 0) for all t': bool(x[:, 0].max() < 0.0),
              'u continuous at x2 = 0 (jump < 1e-6)': bool(metrics['u_jump_at_x2_zero'] < 1e-6),
              'x2 crosses 0': bool(len(cross) > 0),
              CONVERGED: bool(conv < CONVERGENCE_TOL)}
    return Result({'S-ZCBF': {'t': t, 'x1': x[:, 0], 'x2': x[:, 1], 'u': u, 'u_h': u_h,
                              'g2': g2, 'h': h}}, metrics, checks)


# ----------------------------------------------------------- Example 3.5 (Figs. 3.10-3.11)
EX35: dict[str, Any]
EX35 = {'K': 1e-3, 'gamma1': 1.0, 'gamma2': 1.0, 'a': 10.0, 'x0': (-10.0, 10.0)}


def _uh_cos5(t: float) -> float:
    return 1.5 - 0.5 * math.cos(math.pi * t / 5.0)


def _ex35_control(x: FloatArray, t: float) -> float:
    h, grad = ex.proper_halfplane_barrier(x, EX35['K'])
    alpha = QuadraticClassK(EX35['gamma1'], EX35['gamma2'])
    return float(szcbf_filter_1d(h, grad[0] * x[1], grad[1], _uh_cos5(t), alpha,
                                 on_invalid='flag').u)


def simulate_ex35() -> Result:
    """Simulate Example 3.5: S-ZCBF (3.57) keeps x1 < 0 but ignores |u + u_h| <= a."""
    def rhs(t: float, x: FloatArray) -> FloatArray:
        return np.array([x[1], _ex35_control(x, t) + _uh_cos5(t)])

    traj, conv = adaptive_converged(rhs, np.array(EX35['x0']), HORIZONS_S['ex3.5'])
    u = np.array([_ex35_control(x, t) for t, x in zip(traj.t, traj.x)])
    u_h = np.array([_uh_cos5(t) for t in traj.t])
    total = u + u_h
    metrics: dict[str, Any]
    metrics = {'max_x1': float(traj.x[:, 0].max()),
               'max_abs_total_input': float(np.max(np.abs(total))), 'input_limit': EX35['a'],
               'integrator': 'BDF rtol 1e-8', 'convergence_max_abs_dx': conv}
    checks = {'x1 < 0 for all t': bool(traj.x[:, 0].max() < 0.0),
              '|u + u_h| <= a violated': bool(metrics['max_abs_total_input'] > EX35['a']),
              CONVERGED: bool(conv < CONVERGENCE_TOL)}
    return Result({'S-ZCBF (3.57)': {'t': traj.t, 'x1': traj.x[:, 0], 'x2': traj.x[:, 1],
                                     'u': u, 'u_h': u_h}}, metrics, checks)


# ------------------------------------------------- Section 3.5.3 (Figs. 3.14-3.21), (3.71)
def _viability_run(x0: tuple[float, float], k: float, eta1: float, eta2: float, a: float,
                   u_h: Callable[[float], float], t_end: float) -> dict[str, FloatArray]:
    alpha = QuadraticClassK(eta1, eta2)

    def control(x: FloatArray, t: float) -> float:
        h, grad = ex.viability_barrier(x, a, k)
        return float(input_constrained_filter(h, grad[0] * x[1], grad[1], u_h(t), alpha, a,
                                              on_invalid='flag').filter.u)

    def rhs(t: float, x: FloatArray) -> FloatArray:
        return np.array([x[1], control(x, t) + u_h(t)])

    traj, conv = adaptive_converged(rhs, np.array(x0), t_end, samples=20001)
    u = np.array([control(x, t) for t, x in zip(traj.t, traj.x)])
    uh = np.array([u_h(t) for t in traj.t])
    h = np.array([ex.viability_barrier(x, a, k)[0] for x in traj.x])
    return {'t': traj.t, 'x1': traj.x[:, 0], 'x2': traj.x[:, 1], 'u': u, 'u_h': uh, 'h': h,
            'convergence_max_abs_dx': np.array(conv)}


#: |u + u_h| <= a is checked as |u + u_h| <= a (1 + 1e-4): the integrator's first-order error.
LIMIT_TOL = 1.0 + 1e-4
SEC353: dict[str, Any]
SEC353 = {'a': 10.0, 'K': 1e-3, 'K_boundary': 1e-6, 'x0': (-10.0, 10.0)}


def simulate_sec353_input() -> Result:
    """Figs. 3.14-3.15: (3.71) with (3.81), (3.83), eta1 = eta2 = 1, time-varying u_h."""
    run = _viability_run(SEC353['x0'], SEC353['K'], 1.0, 1.0, SEC353['a'], _uh_cos5,
                         HORIZONS_S['sec3.5.3-input'])
    total = run['u'] + run['u_h']
    metrics: dict[str, Any]
    metrics = {'max_x1': float(run['x1'].max()),
               'max_abs_total_input': float(np.max(np.abs(total))), 'input_limit': SEC353['a'],
               'convergence_max_abs_dx': float(run['convergence_max_abs_dx'])}
    checks = {'x1 < 0 for all t': bool(run['x1'].max() < 0.0),
              '|u + u_h| <= a': bool(metrics['max_abs_total_input'] <= SEC353['a'] * LIMIT_TOL),
              CONVERGED: bool(metrics['convergence_max_abs_dx'] < CONVERGENCE_TOL)}
    return Result({'(3.71)': run}, metrics, checks)


def simulate_sec353_eta() -> Result:
    """Figs. 3.16-3.18: eta1 = 0.1, 10, 1000 with eta2 = 1 and u_h = 0."""
    runs = {f'eta1 = {eta1:g}': _viability_run(SEC353['x0'], SEC353['K'], eta1, 1.0,
                                               SEC353['a'], lambda _t: 0.0,
                                               HORIZONS_S['sec3.5.3-eta'])
            for eta1 in (0.1, 10.0, 1000.0)}
    slopes, onsets, peaks, x1max, rise = {}, {}, {}, {}, {}
    for name, run in runs.items():
        total = run['u'] + run['u_h']
        active = np.nonzero(np.abs(run['u']) > 1e-9)[0]
        onsets[name] = float(run['t'][active[0]]) if active.size else math.inf
        slopes[name] = float(np.max(np.abs(np.diff(total) / np.diff(run['t']))))
        magnitude = np.abs(run['u'])
        k_peak = int(np.argmax(magnitude))
        t10 = run['t'][np.nonzero(magnitude >= 0.1 * magnitude[k_peak])[0][0]]
        t90 = run['t'][np.nonzero(magnitude >= 0.9 * magnitude[k_peak])[0][0]]
        rise[name] = float(t90 - t10)
        peaks[name] = float(np.max(np.abs(total)))
        x1max[name] = float(run['x1'].max())
    names = list(runs)
    metrics: dict[str, Any]
    metrics = {'max_input_slope_per_s': slopes, 'input_rise_time_10_90_s': rise,
               'intervention_onset_s': onsets,
               'max_abs_total_input': peaks, 'max_x1': x1max, 'input_limit': SEC353['a'],
               'convergence_max_abs_dx': {k: float(v['convergence_max_abs_dx'])
                                          for k, v in runs.items()}}
    checks = {'x1 < 0 for every eta1': all(v < 0.0 for v in x1max.values()),
              '|u + u_h| <= a for every eta1':
                  all(v <= SEC353['a'] * LIMIT_TOL for v in peaks.values()),
              CONVERGED: all(v < CONVERGENCE_TOL
                             for v in metrics['convergence_max_abs_dx'].values()),
              'larger eta1 -> steeper input (shorter 10-90 % rise of |u|)':
                  bool(rise[names[0]] > rise[names[1]] > rise[names[2]])}
    return Result(runs, metrics, checks)


def simulate_sec353_boundary() -> Result:
    """Figs. 3.19-3.21: x1(0) = -9, -7, -5 (the kernel boundary) with x2(0) = 10, K = 1e-6."""
    runs = {f'x1(0) = {x1:g}': _viability_run((x1, 10.0), SEC353['K_boundary'], 1.0, 1.0,
                                              SEC353['a'], lambda _t: 0.0,
                                              HORIZONS_S['sec3.5.3-boundary'])
            for x1 in (-9.0, -7.0, -5.0)}
    max_x1 = {k: float(v['x1'].max()) for k, v in runs.items()}
    peaks = {k: float(np.max(np.abs(v['u'] + v['u_h']))) for k, v in runs.items()}
    onsets = {}
    for k, v in runs.items():
        active = np.nonzero(np.abs(v['u']) > 1e-9)[0]
        onsets[k] = float(v['t'][active[0]]) if active.size else math.inf
    metrics: dict[str, Any]
    metrics = {'max_x1': max_x1, 'max_abs_total_input': peaks, 'intervention_onset_s': onsets,
               'h0_boundary': float(runs['x1(0) = -5']['h'][0]), 'input_limit': SEC353['a'],
               'convergence_max_abs_dx': {k: float(v['convergence_max_abs_dx'])
                                          for k, v in runs.items()}}
    checks = {
        'x1(0) = -9, -7: x1 < 0': bool(max_x1['x1(0) = -9'] < 0 and max_x1['x1(0) = -7'] < 0),
        'x1(0) = -5 (on the kernel boundary): x reaches the boundary of S (max x1 > -1e-3)':
            bool(max_x1['x1(0) = -5'] > -1e-3),
        '|u + u_h| <= a in all three': all(p <= SEC353['a'] * LIMIT_TOL for p in peaks.values()),
        CONVERGED: all(v < CONVERGENCE_TOL for v in metrics['convergence_max_abs_dx'].values()),
        'closer start -> earlier intervention':
            bool(onsets['x1(0) = -5'] <= onsets['x1(0) = -7'] <= onsets['x1(0) = -9'])}
    return Result(runs, metrics, checks)


# ------------------------------------------------------------ Section 4.1.4 (Figs. 4.2-4.5)
SEC414: dict[str, Any]
SEC414 = {'L1': 1e-4, 'L2': 0.05, 'eta': 0.3, 'x0': (0.0, -3.0), 'xo0': 5.0, 'dt': 1e-3}


SEC414_ALPHA = linear_class_k(SEC414['eta'])


def _sec414_obstacle(t: float) -> tuple[float, float, float]:
    """Return x_o, dx_o/dt, d2x_o/dt2 with x_o(0) = 5, dx_o/dt(0) = 0, d2x_o/dt2 = -0.01 t."""
    return SEC414['xo0'] - 0.01 * t**3 / 6.0, -0.01 * t**2 / 2.0, -0.01 * t


def _sec414_control(x: FloatArray, t: float) -> float:
    x_o, v_o, a_o = _sec414_obstacle(t)
    h, grad, dh_dt = ex.tv_barrier(x, x_o, v_o, a_o, SEC414['L1'], SEC414['L2'])
    g2 = ex.weierstrass_g2(x[0], t)
    f1 = x[1] - 0.1 * t
    return float(tv_zcbf_filter(h, grad[0] * f1, grad[1] * g2, dh_dt, _sec343_u_h(t),
                                SEC414_ALPHA, on_invalid='flag').u)


def simulate_sec414() -> Result:
    """Section 4.1.4: Tv-ZCBF (4.34) with f1 = x2 - 0.1 t and a moving bound x_o(t)."""
    def rhs(t: float, x: FloatArray) -> FloatArray:
        g2 = ex.weierstrass_g2(x[0], t)
        return np.array([x[1] - 0.1 * t, g2 * (_sec414_control(x, t) + _sec343_u_h(t))])

    traj, conv = lie_converged(rhs, np.array(SEC414['x0']), HORIZONS_S['sec4.1.4'],
                               SEC414['dt'], stiff_index=1)
    t, x = traj.t, traj.x
    obstacle = np.array([_sec414_obstacle(tk) for tk in t])
    u_h = np.array([_sec343_u_h(tk) for tk in t])
    g2 = np.array([ex.weierstrass_g2(xk[0], tk) for tk, xk in zip(t, x)])
    u = _applied_input(traj, g2, u_h)
    rel = x[:, 1] - obstacle[:, 1]
    cross = _crossings(rel)
    jumps = []
    for k in cross:
        def u_rel(y: FloatArray, tk: float = float(t[k])) -> float:
            return _sec414_control(np.array([y[0], y[1] + _sec414_obstacle(tk)[1]]), tk)
        jumps.append(_jump_at(u_rel, np.array([x[k, 0], 0.0]), 1, 0.0))
    gap = obstacle[:, 0] - x[:, 0]
    metrics: dict[str, Any]
    metrics = {'min_gap_xo_minus_x1': float(gap.min()), 't_min_gap': float(t[np.argmin(gap)]),
               'x2_eq_xo_dot_crossings_t': [float(t[k]) for k in cross],
               'u_jump_at_x2_eq_xo_dot': float(max(jumps)) if jumps else 0.0,
               'integrator': 'linearly implicit Euler', 'dt_s': SEC414['dt'] / 2,
               'convergence_max_abs_dx': conv}
    checks = {'x1 < x_o(t) for all t': bool(gap.min() > 0.0),
              'u continuous at x2 = dx_o/dt (jump < 1e-6)':
                  bool(metrics['u_jump_at_x2_eq_xo_dot'] < 1e-6),
              'x2 crosses dx_o/dt': bool(len(cross) > 0),
              CONVERGED: bool(conv < CONVERGENCE_TOL)}
    return Result({'Tv-ZCBF (4.34)': {'t': t, 'x1': x[:, 0], 'x2': x[:, 1], 'u': u, 'u_h': u_h,
                                      'g2': g2, 'x_o': obstacle[:, 0],
                                      'xo_dot': obstacle[:, 1]}}, metrics, checks)


# ------------------------------------------------------------ Section 4.3 (Figs. 4.9-4.11)
SEC43: dict[str, Any]
SEC43 = {'x0': 0.0, 'u_h': 15.0, 'eta1': 0.5, 'eta2': 0.0, 'gamma': 1e-4, 'z0': (2.0, 0.0),
         'alpha1': 3.0, 'alpha2': 2.0, 'epsilon': 0.5, 'rate_hz': 90.0, 'oversample': 10}


def paper_obstacle(t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return the dissertation's x_o(t) [m] and dx_o/dt [m/s] of section 4.3."""
    t = np.asarray(t, dtype=float)
    phase = np.pi / 6.0 * (t - 3.0)
    x_o = np.where(t < 3.0, 2.0, 1.25 + 0.75 * np.cos(phase))
    v_o = np.where(t < 3.0, 0.0, -0.75 * np.pi / 6.0 * np.sin(phase))
    return x_o, v_o


def wheelchair_loop(assist: WheelchairAssist, duration: float, rate_hz: float,
                    u_h: float, oversample: int) -> dict[str, FloatArray]:
    """Simulate the sampled loop of section 4.3: plant (4.76), observer (4.69), (4.83).

    At each sample t_k = k/rate the camera measures r = x_o - x, the observer takes x_o = r + x
    held over the last interval, the controller computes u + u_h, held until t_{k+1}. The true
    clearance is also evaluated `oversample` times per sample period.
    """
    dt = 1.0 / rate_hz
    steps = int(round(duration * rate_hz))
    observer = HighGainObserver(ObserverGains(SEC43['alpha1'], SEC43['alpha2'],
                                              SEC43['epsilon']))
    observer.reset(*SEC43['z0'])
    t = np.arange(steps) * dt
    x_o_true, v_o_true = paper_obstacle(t.astype(np.float64))
    x = np.empty(steps)
    z = np.empty((steps, 2))
    out = {k: np.empty(steps) for k in ('u', 'total', 'h', 'I', 'J')}
    position = SEC43['x0']
    fine_t, fine_gap = [], []
    for k in range(steps):
        x[k] = position
        measured_range = float(x_o_true[k] - position)
        if k > 0:
            observer.update(measured_range + position, dt)
        z[k] = observer.state
        cmd = assist.evaluate(measured_range, observer.velocity, u_h)
        for name in ('u', 'total', 'h', 'I', 'J'):
            out[name][k] = float(getattr(cmd, name))
        tau = t[k] + np.arange(oversample) * dt / oversample
        xo_fine, _ = paper_obstacle(tau)
        fine_t.append(tau)
        fine_gap.append(xo_fine - (position + percent_to_velocity(out['total'][k]) * (tau - t[k])))
        position = position + float(percent_to_velocity(out['total'][k])) * dt
    return {'t': t, 'x': x, 'x_o': x_o_true, 'xo_dot': v_o_true, 'z1': z[:, 0], 'z2': z[:, 1],
            'u_h': np.full(steps, u_h), **out, 't_fine': np.concatenate(fine_t),
            'gap_fine': np.concatenate(fine_gap)}


def simulate_sec43() -> Result:
    """Section 4.3: WHILL model (4.76), ISCSf-ZCBF (4.83)-(4.85), observer (4.69) at 90 Hz."""
    alpha = QuadraticClassK(SEC43['eta1'], SEC43['eta2'])
    beta = ReciprocalBeta(SEC43['gamma'])
    runs = {}
    for name, barrier in (('p = 1 (eq. 4.80, dissertation)', WheelchairBarrier(simplified=True)),
                          ('exact (4.79), L = 0.01', WheelchairBarrier(curvature=0.01))):
        runs[name] = wheelchair_loop(WheelchairAssist(barrier, alpha, beta), HORIZONS_S['sec4.3'],
                                     SEC43['rate_hz'], SEC43['u_h'], SEC43['oversample'])
    paper = runs['p = 1 (eq. 4.80, dissertation)']
    margin = 0.3
    h_true = paper['gap_fine'] - margin
    k_min_u = int(np.argmin(paper['u']))
    k_min_h = int(np.argmin(h_true))
    exact = runs['exact (4.79), L = 0.01']
    metrics: dict[str, Any]
    metrics = {
        'min_h': float(h_true.min()), 't_min_h': float(paper['t_fine'][k_min_h]),
        'min_u': float(paper['u'][k_min_u]), 't_min_u': float(paper['t'][k_min_u]),
        'violations': int(np.count_nonzero(h_true <= 0.0)),
        'max_abs_total_input_pct': float(np.max(np.abs(paper['total']))),
        'max_velocity_estimation_error_mps': float(np.max(np.abs(paper['z2'] - paper['xo_dot']))),
        'samples': int(paper['t'].size), 'rate_hz': SEC43['rate_hz'],
        'exact_barrier': {
            'min_clearance_m': float(np.min(exact['gap_fine'] - margin)),
            'violations': int(np.count_nonzero(exact['gap_fine'] - margin <= 0.0)),
            'min_u': float(np.min(exact['u'])),
            'max_abs_total_input_pct': float(np.max(np.abs(exact['total'])))}}
    checks = {'x in S(x_o(t)) for all t (h > 0 on a 900 Hz grid)': metrics['violations'] == 0,
              'exact barrier also safe': metrics['exact_barrier']['violations'] == 0,
              '|u + u_h| <= 100 %': metrics['max_abs_total_input_pct'] <= 100.0,
              'the assist intervenes (min u < 0)': metrics['min_u'] < 0.0}
    return Result(runs, metrics, checks)


# ------------------------------------------------------------------------------ plotting
def _figure(rows: int, cols: int = 1, height: float = 2.6) -> tuple[Any, Any]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(rows, cols, figsize=(7.5 * cols, height * rows), squeeze=False)
    return fig, axes.ravel()


def _finish(fig: Any, path: Path, title: str) -> None:
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)


def _plot_state_input(result: Result, path: Path, title: str, *, limit: float | None = None,
                      g2: bool = False, bound: str | None = None) -> None:
    rows = 3 + int(g2)
    fig, ax = _figure(rows)
    i = 0
    if g2:
        for name, run in result.runs.items():
            ax[i].plot(run['t'], run['g2'], lw=0.6, label=name)
        ax[i].set_ylabel('g2(x, t) [-]')
        i += 1
    for name, run in result.runs.items():
        ax[i].plot(run['t'], run['x1'], label=f'x1, {name}')
        ax[i + 1].plot(run['t'], run['x2'], label=f'x2, {name}')
        ax[i + 2].plot(run['t'], run['u'], label=f'u, {name}')
        ax[i + 2].plot(run['t'], run['u'] + run['u_h'], '--', label=f'u + u_h, {name}')
        if bound == 'x_o' and 'x_o' in run:
            ax[i].plot(run['t'], run['x_o'], 'r-', label='x_o(t) (boundary of S(t))')
            ax[i + 1].plot(run['t'], run['xo_dot'], 'r:', label='dx_o/dt (L_g h = 0)')
    ax[i + 2].plot(run['t'], run['u_h'], 'k:', label='u_h')
    if bound != 'x_o':
        ax[i].axhline(0.0, color='r', lw=1.0, label='boundary of S (x1 = 0)')
        ax[i + 1].axhline(0.0, color='gray', lw=0.8, ls=':', label='x2 = 0 (L_g h = 0)')
    if limit is not None:
        for sign in (1, -1):
            ax[i + 2].axhline(sign * limit, color='r', lw=1.0, ls='--')
        ax[i + 2].text(0.0, limit, f' input limit +-{limit:g}', color='r', va='bottom')
    ax[i].set_ylabel('x1 [-]')
    ax[i + 1].set_ylabel('x2 [-]')
    ax[i + 2].set_ylabel('input [-]')
    ax[-1].set_xlabel('t [s]')
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc='best')
    _finish(fig, path, title)


def plot_ex34(result: Result, path: Path) -> None:
    """Figs. 3.4-3.5: state and input of both candidates."""
    fig, ax = _figure(2)
    for name, run in result.runs.items():
        ax[0].plot(run['t'], run['x'], label=name)
        ax[1].plot(run['t'], run['u'], label=name)
    ax[0].set_yscale('symlog')
    ax[0].axhline(0.0, color='r', label='boundary of S (x = 0)')
    ax[0].axvline(1.0, color='gray', ls=':', label='finite escape time T = 1 s')
    ax[0].set_ylabel('x [-] (symlog)')
    ax[1].set_ylabel('u [-]')
    ax[1].set_xlabel('t [s]')
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    _finish(fig, path, 'Example 3.4 (Figs. 3.4-3.5): ZCBF (3.42) escapes, S-ZCBF (3.43) does not')


def plot_sec43(result: Result, path: Path) -> None:
    """Figs. 4.9-4.11: position, velocity estimate, inputs."""
    fig, ax = _figure(3, height=2.8)
    paper = result.runs['p = 1 (eq. 4.80, dissertation)']
    for name, run in result.runs.items():
        ax[0].plot(run['t'], run['x'], label=f'wheelchair x, {name}')
    ax[0].plot(paper['t'], paper['x_o'], 'k', label='obstacle x_o(t)')
    ax[0].plot(paper['t'], paper['x_o'] - 0.3, 'r--', label='safe boundary x_o - 0.3')
    ax[0].set_ylabel('position [m]')
    ax[1].plot(paper['t'], paper['xo_dot'], 'k', label='true dx_o/dt')
    ax[1].plot(paper['t'], paper['z2'], label='estimate z2 (eq. 4.69, eps = 0.5)')
    ax[1].set_ylabel('velocity [m/s]')
    for name, run in result.runs.items():
        ax[2].plot(run['t'], run['u'], label=f'u, {name}')
        ax[2].plot(run['t'], run['total'], '--', label=f'u + u_h, {name}')
    ax[2].plot(paper['t'], paper['u_h'], 'k:', label='u_h')
    for sign in (1, -1):
        ax[2].axhline(sign * 100.0, color='r', ls='--', lw=1.0)
    ax[2].set_ylabel('input [%]')
    ax[2].set_xlabel('t [s]')
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    _finish(fig, path, 'Section 4.3 (Figs. 4.9-4.11): WHILL Model CR, ISCSf-ZCBF at 90 Hz')


def _plot(title: str, **kwargs: Any) -> Callable[[Result, Path], None]:
    def plot(result: Result, path: Path) -> None:
        _plot_state_input(result, path, title, **kwargs)
    return plot


REPRODUCTIONS: dict[str, Reproduction] = {r.id: r for r in (
    Reproduction('ex3.3', 'Figs. 3.2-3.3', 'x1 < 0; u jumps at x2 = 0 (non-strict candidate)',
                 simulate_ex33, _plot('Example 3.3 (Figs. 3.2-3.3)')),
    Reproduction('ex3.4', 'Figs. 3.4-3.5', 'ZCBF escapes before t = 1; S-ZCBF bounded',
                 simulate_ex34, plot_ex34),
    Reproduction('sec3.4.3', 'Figs. 3.7-3.9', 'x in S; u continuous at x2 = 0', simulate_sec343,
                 _plot('Section 3.4.3 (Figs. 3.7-3.9): Weierstrass g2', g2=True)),
    Reproduction('ex3.5', 'Figs. 3.10-3.11', 'x1 < 0 but |u + u_h| <= 10 violated',
                 simulate_ex35, _plot('Example 3.5 (Figs. 3.10-3.11)', limit=10.0)),
    Reproduction('sec3.5.3-input', 'Figs. 3.14-3.15', 'state and input constraints hold',
                 simulate_sec353_input,
                 _plot('Section 3.5.3 (Figs. 3.14-3.15): time-varying u_h', limit=10.0)),
    Reproduction('sec3.5.3-eta', 'Figs. 3.16-3.18', 'larger eta1 gives a steeper input',
                 simulate_sec353_eta,
                 _plot('Section 3.5.3 (Figs. 3.16-3.18): eta1 = 0.1, 10, 1000', limit=10.0)),
    Reproduction('sec3.5.3-boundary', 'Figs. 3.19-3.21',
                 'from -9, -7 safe; from -5 reaches the boundary of S, input limit holds',
                 simulate_sec353_boundary,
                 _plot('Section 3.5.3 (Figs. 3.19-3.21): kernel boundary', limit=10.0)),
    Reproduction('sec4.1.4', 'Figs. 4.2-4.5', 'x1 < x_o(t); u continuous at x2 = dx_o/dt',
                 simulate_sec414,
                 _plot('Section 4.1.4 (Figs. 4.2-4.5): Tv-ZCBF', g2=True, bound='x_o')),
    Reproduction('sec4.3', 'Figs. 4.9-4.11', 'wheelchair stays in S(x_o(t)) with the observer',
                 simulate_sec43, plot_sec43),
)}


def run(ids: list[str], out_dir: Path) -> dict[str, Result]:
    """Simulate, check, plot and write ID.png and ID.json for each ID; return the results."""
    unknown = [i for i in ids if i not in REPRODUCTIONS]
    if unknown:
        raise UnknownNameError(f'unknown reproduction ID(s) {unknown}; known: '
                               f'{list(REPRODUCTIONS)}')
    out_dir.mkdir(parents=True, exist_ok=True)
    results = {}
    for rid in ids:
        repro = REPRODUCTIONS[rid]
        start = time.perf_counter()
        result = repro.simulate()
        result.elapsed_s = time.perf_counter() - start
        repro.plot(result, out_dir / f'{rid}.png')
        payload = {'id': rid, 'figures': repro.figures, 'claim': repro.claim,
                   'horizon_s': HORIZONS_S[rid], 'metrics': result.metrics,
                   'checks': result.checks, 'ok': all(result.checks.values()),
                   'elapsed_s': result.elapsed_s}
        write_json(out_dir / f'{rid}.json', payload)
        results[rid] = result
    return results


def _headline(rid: str, metrics: dict[str, Any]) -> str:
    keys = {'ex3.3': ['u_jump_at_x2_zero', 'max_x1'], 'ex3.4': ['zcbf_escape_time',
                                                                'szcbf_max_abs_x'],
            'sec3.4.3': ['max_x1', 'u_jump_at_x2_zero'], 'ex3.5': ['max_abs_total_input',
                                                                   'max_x1'],
            'sec3.5.3-input': ['max_abs_total_input', 'max_x1'],
            'sec3.5.3-eta': ['input_rise_time_10_90_s'], 'sec3.5.3-boundary': ['max_x1'],
            'sec4.1.4': ['min_gap_xo_minus_x1', 'u_jump_at_x2_eq_xo_dot'],
            'sec4.3': ['min_h', 't_min_h', 'min_u', 't_min_u', 'violations',
                       'max_abs_total_input_pct']}[rid]
    parts = []
    for key in keys:
        value = metrics[key]
        if isinstance(value, dict):
            value = ', '.join(f'{v:.4g}' for v in value.values())
        elif isinstance(value, float):
            value = f'{value:.4g}'
        parts.append(f'{key}={value}')
    return '; '.join(parts)


def table(results: dict[str, Result]) -> str:
    """Return the summary table printed by `zcbf-assist reproduce`."""
    lines = [f'{"ID":<18} {"figures":<16} {"ok":<4} {"time[s]":>7}  metrics',
             '-' * 100]
    for rid, result in results.items():
        ok = 'yes' if all(result.checks.values()) else 'NO'
        lines.append(f'{rid:<18} {REPRODUCTIONS[rid].figures:<16} {ok:<4} '
                     f'{result.elapsed_s:7.2f}  {_headline(rid, result.metrics)}')
        for claim, passed in result.checks.items():
            if not passed:
                lines.append(f'{"":<40}FAILED: {claim}')
    return '\n'.join(lines)
