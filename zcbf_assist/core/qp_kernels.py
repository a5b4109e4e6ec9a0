# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The two-input filter's exact methods, compiled: plain loops over float64 arrays.

core/multi_barrier.py validates the arguments and builds the results; these are its inner
loops, compiled by numba (core/compiled.py: at their first call, about 3 s the first time,
0.1-0.4 s from the cache after; multi_barrier imports this module at the filter's first
use). Each function is also correct as plain Python (`.py_func`), only slower: the test
suite checks that the compiled results are the Python ones.

Why compiled: the scan mode's problems have one row per hazard point in reach (250-1000 in
the 2-D worlds with the footprint) and each step of the method is a pass over every row;
numpy's per-call cost (about 1 us) made the array version 150-230 us per problem, the
compiled one takes 9-15 us (issue 23 item 7; `zcbf-assist bench`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from zcbf_assist.core.compiled import compiled

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


#: active_set's status: every constraint met; no command meets them all; a or c not finite.
SOLVED, INFEASIBLE, BAD_A, BAD_C = 0, 1, 2, 3


@compiled
def active_set(a: FloatArray, c: FloatArray, u0: float, u1: float, w0: float, w1: float,
                lo0: float, lo1: float, hi0: float, hi1: float, tolerance_factor: float
                ) -> tuple[float, float, int, BoolArray, tuple[int, int, int]]:
    """Return (t0, t1, status, active, conflict) of the module's QP: the dual active-set method.

    a (K, 2) and c (K,) float64; the limits are four more rows (t_k >= lo_k, -t_k >= -hi_k).
    In s = W^(1/2) (t - u_h) each row is row_s . s >= bound_s, met within its tolerance
    tolerance_factor (1 + |c| + |a| . |u_h|). From s = 0 with nothing held: add the row most
    violated (its miss over its norm); the new optimum is the projection of 0 on its line or
    its vertex with a held row, whichever meets the held rows and it and lies nearest 0; a
    held set of up to 2 rows. t is the clipped u_h + W^(-1/2) s (the last iterate when
    infeasible); active: the barrier rows held or met with equality; conflict: when
    infeasible, the rows no command meets together (the one added and the held ones; -1
    pads), all -1 after the step cap.
    """
    k = a.shape[0]
    n = k + 4
    r0 = np.empty(n)
    r1 = np.empty(n)
    bound = np.empty(n)
    tolerance = np.empty(n)
    inverse = np.zeros(n)
    scale0 = 1.0 / math.sqrt(w0)
    scale1 = 1.0 / math.sqrt(w1)
    au0 = abs(u0)
    au1 = abs(u1)
    status = SOLVED
    conflict = (-1, -1, -1)
    for i in range(n):
        if i < k:
            a0, a1, ci = a[i, 0], a[i, 1], c[i]
            if not (math.isfinite(a0) and math.isfinite(a1)):
                return u0, u1, BAD_A, np.zeros(k, dtype=np.bool_), (-1, -1, -1)
            if not math.isfinite(ci):
                return u0, u1, BAD_C, np.zeros(k, dtype=np.bool_), (-1, -1, -1)
        elif i == k:
            a0, a1, ci = 1.0, 0.0, lo0
        elif i == k + 1:
            a0, a1, ci = 0.0, 1.0, lo1
        elif i == k + 2:
            a0, a1, ci = -1.0, 0.0, -hi0
        else:
            a0, a1, ci = 0.0, -1.0, -hi1
        r0[i] = a0 * scale0
        r1[i] = a1 * scale1
        bound[i] = ci - a0 * u0 - a1 * u1
        tolerance[i] = tolerance_factor * (1.0 + abs(ci) + abs(a0) * au0 + abs(a1) * au1)
        norm = math.sqrt(r0[i] * r0[i] + r1[i] * r1[i])
        if norm > 0.0:
            inverse[i] = 1.0 / norm
        elif bound[i] > tolerance[i] and status == SOLVED:
            status = INFEASIBLE                   # 0 >= positive: never met
            conflict = (i, -1, -1)
    x0 = 0.0
    x1 = 0.0
    held0 = -1
    held1 = -1
    steps = 0
    while status == SOLVED:
        worst = 0.0
        j = -1
        for i in range(n):
            miss = (bound[i] - tolerance[i] - r0[i] * x0 - r1[i] * x1) * inverse[i]
            if miss > worst:
                worst = miss
                j = i
        if j < 0 or j == held0 or j == held1:     # all met (the held ones within rounding)
            break
        steps += 1
        if steps > 4 * n + 4:
            status = INFEASIBLE
            break
        best = -1.0
        best0 = best1 = 0.0
        new0 = new1 = -1
        for option in range(3):
            if option == 0:                       # the projection of 0 on j's line
                step = bound[j] * inverse[j] * inverse[j]
                p0, p1, first, second = r0[j] * step, r1[j] * step, j, -1
            else:                                 # j's vertex with a held row
                i = held0 if option == 1 else held1
                if i < 0:
                    continue
                det = r0[i] * r1[j] - r1[i] * r0[j]
                if abs(det) <= 1e-12 / (inverse[i] * inverse[j]):
                    continue                      # parallel
                p0 = (bound[i] * r1[j] - bound[j] * r1[i]) / det
                p1 = (r0[i] * bound[j] - r0[j] * bound[i]) / det
                first, second = i, j
            met = r0[j] * p0 + r1[j] * p1 - bound[j] >= -tolerance[j]
            for i in (held0, held1):
                if i >= 0 and r0[i] * p0 + r1[i] * p1 - bound[i] < -tolerance[i]:
                    met = False
            if met and (best < 0.0 or p0 * p0 + p1 * p1 < best):
                best = p0 * p0 + p1 * p1
                best0, best1, new0, new1 = p0, p1, first, second
        if best < 0.0:
            status = INFEASIBLE                   # these (at most 3) rows conflict
            conflict = (j, held0, held1)
            break
        x0, x1, held0, held1 = best0, best1, new0, new1
    t0 = min(max(u0 + x0 * scale0, lo0), hi0)
    t1 = min(max(u1 + x1 * scale1, lo1), hi1)
    active = np.zeros(k, dtype=np.bool_)
    for i in range(k):
        active[i] = i == held0 or i == held1 or \
            abs(r0[i] * x0 + r1[i] * x1 - bound[i]) <= tolerance[i]
    return t0, t1, status, active, conflict


#: least_violation's status beyond active_set's: the floors had a solution; not even they.
AT_FLOORS, STOPPED = 4, 5


@compiled
def _least_slack(lam0: float, lam1: float, lam2: float, c: FloatArray, relax: FloatArray,
                 floor: FloatArray, start: float) -> float:
    """Return the least s >= start with sum lam_i max(c_i - s relax_i, floor_i) <= 0 (3 rows).

    The sum is convex, piecewise linear and nonincreasing in s (relax_i >= 0, floor_i <=
    c_i): walked from start over its breaks (c_i - floor_i) / relax_i, the root interpolated
    on its linear piece; past the last break it is constant, so inf if still positive.
    """
    lam = (lam0, lam1, lam2)
    breaks = np.full(3, np.inf)
    for i in range(3):
        if lam[i] > 0.0 and relax[i] > 0.0 and (c[i] - floor[i]) / relax[i] > start:
            breaks[i] = (c[i] - floor[i]) / relax[i]
    breaks.sort()
    low = start
    low_value = 0.0
    for i in range(3):
        low_value += lam[i] * max(c[i] - start * relax[i], floor[i])
    if low_value <= 0.0:
        return start
    for m in range(3):
        high = float(breaks[m])
        if high == np.inf:
            break
        value = 0.0
        for i in range(3):
            value += lam[i] * max(c[i] - high * relax[i], floor[i])
        if value <= 0.0:
            return low + (high - low) * low_value / (low_value - value)
        low, low_value = high, value
    return np.inf


@compiled
def _group_slack(rows: FloatArray, c: FloatArray, relax: FloatArray, floor: FloatArray,
                 count: int, start: float) -> float:
    """Return the least s >= start at which 1-3 rows (count) can be met together.

    Rows i: rows[i] . t >= max(c_i - s relax_i, floor_i). Farkas: halfplanes have no common
    point iff some lam >= 0 with sum lam_i rows_i = 0 has sum lam_i b_i > 0; for at most 3
    rows the extreme lam are a zero row alone, an antiparallel pair (|other|, |own|) and, for
    3 rows spanning the plane, the minors (det(r2, r3), det(r3, r1), det(r1, r2)) when they
    share a sign. The least s meeting every one of them (_least_slack) is returned; inf
    where no s does (a conflict of floors or limits).
    """
    need = start
    norms = np.zeros(3)
    for i in range(count):
        norms[i] = math.hypot(rows[i, 0], rows[i, 1])
    for i in range(count):
        if norms[i] == 0.0:
            lam = np.zeros(3)
            lam[i] = 1.0
            need = max(need, _least_slack(lam[0], lam[1], lam[2], c, relax, floor, start))
    for i in range(count):
        for m in range(i + 1, count):
            cross = rows[i, 0] * rows[m, 1] - rows[i, 1] * rows[m, 0]
            dot = rows[i, 0] * rows[m, 0] + rows[i, 1] * rows[m, 1]
            if norms[i] > 0.0 and norms[m] > 0.0 and dot < 0.0 and \
                    abs(cross) <= 1e-12 * norms[i] * norms[m]:
                lam = np.zeros(3)
                lam[i] = norms[m]
                lam[m] = norms[i]
                need = max(need, _least_slack(lam[0], lam[1], lam[2], c, relax, floor,
                                              start))
    if count == 3:
        minor0 = rows[1, 0] * rows[2, 1] - rows[1, 1] * rows[2, 0]
        minor1 = rows[2, 0] * rows[0, 1] - rows[2, 1] * rows[0, 0]
        minor2 = rows[0, 0] * rows[1, 1] - rows[0, 1] * rows[1, 0]
        scale = 1e-12 * (norms[0] * norms[1] + norms[1] * norms[2] + norms[2] * norms[0])
        sign = 0.0
        if min(minor0, minor1, minor2) >= -scale and max(minor0, minor1, minor2) > scale:
            sign = 1.0
        elif max(minor0, minor1, minor2) <= scale and min(minor0, minor1, minor2) < -scale:
            sign = -1.0
        if sign != 0.0:
            need = max(need, _least_slack(max(sign * minor0, 0.0), max(sign * minor1, 0.0),
                                          max(sign * minor2, 0.0), c, relax, floor, start))
    return need


@compiled
def least_violation(a: FloatArray, c: FloatArray, relax: FloatArray, floor: FloatArray,
                    u0: float, u1: float, w0: float, w1: float, lo0: float, lo1: float,
                    hi0: float, hi1: float, tolerance_factor: float, max_relaxations: int
                    ) -> tuple[float, float, int, BoolArray, tuple[int, int, int], float]:
    """Return (t0, t1, status, active, conflict, slack) of the least uniform relaxation.

    Row i is relaxed to a_i . t >= max(c_i - s relax_i, floor_i) (relax_i = 0: at its floor
    for every s); the least s >= 0 with a solution (the LP min s over (t, s)) and the QP's
    solution there. From s = 0: solve the QP (active_set); where it has none, its conflict
    (1-3 rows no command meets together) gives through Farkas' multipliers the least s at
    which those rows can be met (_group_slack), a lower bound of the LP's optimum, and s
    moves there (at least by 1e-12 (1 + s): rounding). s only grows, each step past one more
    conflict, and stops at the first s with a solution: the optimum. Status SOLVED there;
    AT_FLOORS when no s helps or after max_relaxations steps (the QP at the floors, slack
    where every row reaches its floor); STOPPED when the floors have no solution either
    (t = (0, 0)).
    """
    k = a.shape[0]
    rows_c = np.empty(k)
    for i in range(k):
        rows_c[i] = c[i] if relax[i] > 0.0 else floor[i]
    bounds = rows_c.copy()
    group_rows = np.zeros((3, 2))
    group_c = np.zeros(3)
    group_relax = np.zeros(3)
    group_floor = np.zeros(3)
    slack = 0.0
    limit_row = ((1.0, 0.0, lo0), (0.0, 1.0, lo1), (-1.0, 0.0, -hi0), (0.0, -1.0, -hi1))
    for _ in range(max_relaxations):
        for i in range(k):
            bounds[i] = max(rows_c[i] - slack * relax[i], floor[i])
        t0, t1, status, active, conflict = active_set(a, bounds, u0, u1, w0, w1, lo0, lo1,
                                                      hi0, hi1, tolerance_factor)
        if status == SOLVED:
            return t0, t1, SOLVED, active, conflict, slack
        if status != INFEASIBLE or conflict[0] < 0:
            break
        count = 0
        group_c[:] = 0.0
        group_relax[:] = 0.0
        group_floor[:] = 0.0
        for i in conflict:
            if i < 0:
                continue
            if i < k:
                group_rows[count, 0] = a[i, 0]
                group_rows[count, 1] = a[i, 1]
                group_c[count] = rows_c[i]
                group_relax[count] = relax[i]
                group_floor[count] = floor[i]
            else:
                r0, r1, bound = limit_row[i - k]
                group_rows[count, 0] = r0
                group_rows[count, 1] = r1
                group_c[count] = bound
                group_floor[count] = bound
            count += 1
        need = _group_slack(group_rows, group_c, group_relax, group_floor, count, slack)
        if need == np.inf:
            break                                 # not even the floors meet these rows
        slack = max(need, slack + 1e-12 * (1.0 + slack))
    slack = 0.0
    for i in range(k):
        if relax[i] > 0.0:
            slack = max(slack, (rows_c[i] - floor[i]) / relax[i])
    t0, t1, status, active, conflict = active_set(a, floor, u0, u1, w0, w1, lo0, lo1, hi0,
                                                  hi1, tolerance_factor)
    if status == SOLVED:
        return t0, t1, AT_FLOORS, active, conflict, slack
    return 0.0, 0.0, STOPPED, np.zeros(k, dtype=np.bool_), conflict, slack


__all__ = ['AT_FLOORS', 'BAD_A', 'BAD_C', 'INFEASIBLE', 'SOLVED', 'STOPPED', 'active_set',
           'least_violation']
