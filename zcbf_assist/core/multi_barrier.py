# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Minimally invasive filter with several barrier constraints and input limits, two inputs.

The dissertation's ISCSf-ZCBF controller (4.55), (4.74)-(4.75) keeps one barrier. With K
barriers h_i (one per hazard-scan sector, issue 14) and the input u in R^2 (forward speed v,
turn rate omega of a unicycle chair), each ISCSf condition

    I_i = L_f h_i + L_g h_i (u_h + u) + dh_i/dx_o xo_dot_hat_i >= J_i                  (4.74)

is affine in the total command t = u_h + u: a_i^T t >= c_i with a_i = (L_g h_i)^T and
c_i = J_i - L_f h_i - dh_i/dx_o xo_dot_hat_i. The filter is the QP

    minimise (t - u_h)^T W (t - u_h)  subject to  a_i^T t >= c_i,  lower <= t <= upper

(W diagonal, positive: how much a unit of each input counts). With one constraint, W = I and
no active limit its solution is (4.55) exactly: u = -(I - J)/||L_g h||^2 (L_g h)^T.

In two dimensions the QP is solved exactly by the dual active-set method of Goldfarb and
Idnani (Math. Programming 27, 1983), in s = W^(1/2) (t - u_h): start at s = 0 with no active
constraint; add the most violated constraint j; the new optimum over the constraints held plus
j has j active, so it is the projection of 0 on j's line or a vertex of j's line with one held
constraint, whichever is feasible for them and nearest 0. ||s|| grows strictly at each step,
so it ends, after as many steps as constraints become active (1-3 here), with every constraint
met or with a subset that no command meets (infeasible). Checked against an exhaustive
enumeration and OSQP to 1e-6 (test/test_multi_barrier.py); speed: `zcbf-assist bench`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.errors import ParameterError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Relative tolerance of a constraint counted as met or active.
FEASIBILITY_TOLERANCE = 1e-9


@dataclass(frozen=True)
class MultiBarrierResult:
    """The filtered command of one QP.

    Attributes:
        total: t = u_h + u, shape (2,), in the inputs' units.
        correction: u = t - u_h, shape (2,).
        feasible: False when no command meets every constraint within the limits; total is
            then the last iterate within the limits, not a safe command, and the caller must
            fall back (TwoInputAssist: the least miss that closes in on no hazard).
        active: indices of the barrier constraints met with equality at the solution (the
            limits not counted).
        intervening: u != 0.
    """

    total: FloatArray
    correction: FloatArray
    feasible: bool
    active: IntArray
    intervening: bool


def _validated(u_h: ArrayLike, a: ArrayLike, c: ArrayLike, weights: ArrayLike,
               lower: ArrayLike, upper: ArrayLike
               ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    u_h_arr = np.asarray(u_h, float).reshape(-1)
    a_arr = np.asarray(a, float).reshape(-1, 2) if np.size(a) else np.zeros((0, 2))
    c_arr = np.asarray(c, float).reshape(-1)
    w_arr = np.asarray(weights, float).reshape(-1)
    lo, hi = np.asarray(lower, float).reshape(-1), np.asarray(upper, float).reshape(-1)
    if u_h_arr.shape != (2,) or w_arr.shape != (2,) or lo.shape != (2,) or hi.shape != (2,):
        raise ParameterError('u_h', 'u_h, weights, lower and upper must each have 2 entries')
    if a_arr.shape[0] != c_arr.shape[0]:
        raise ParameterError('a', f'{a_arr.shape[0]} constraint rows but {c_arr.shape[0]} '
                             'bounds c')
    if not (np.all(np.isfinite(w_arr)) and np.all(w_arr > 0.0)):
        raise ParameterError('weights', f'must be finite and > 0, got {w_arr.tolist()}')
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise ParameterError('lower', f'limits must be finite with lower <= upper, got '
                             f'{lo.tolist()} and {hi.tolist()}')
    for name, value in (('u_h', u_h_arr), ('a', a_arr), ('c', c_arr)):
        if not np.all(np.isfinite(value)):
            raise ParameterError(name, 'must be finite')
    return u_h_arr, a_arr, c_arr, w_arr, lo, hi


def _projection(row: FloatArray, bound: float) -> FloatArray:
    """Return the point of row . s = bound nearest 0."""
    return row * (bound / float(row @ row))


def _vertex(first: FloatArray, second: FloatArray, b1: float, b2: float) -> FloatArray | None:
    """Return where first . s = b1 and second . s = b2 cross (None: parallel)."""
    det = float(first[0] * second[1] - first[1] * second[0])
    if abs(det) <= 1e-12 * math.sqrt(float(first @ first) * float(second @ second)):
        return None
    return np.array([(b1 * second[1] - b2 * first[1]) / det,
                     (first[0] * b2 - second[0] * b1) / det])


def multi_barrier_filter(u_h: ArrayLike, a: ArrayLike, c: ArrayLike, *,
                         weights: ArrayLike = (1.0, 1.0), lower: ArrayLike = (-1e12, -1e12),
                         upper: ArrayLike = (1e12, 1e12)) -> MultiBarrierResult:
    """Return the exact solution of the module's QP for u_h (2,), a (K, 2), c (K,).

    lower/upper: finite limits of the total command t (the input limits of eq. 4.76 and the
    chair's turn-rate limit). Raises ParameterError naming the argument for bad shapes,
    non-finite values or non-positive weights. Infeasible: total is the last iterate within
    the limits, not a safe command (MultiBarrierResult.feasible).
    """
    u_h_arr, a_arr, c_arr, w_arr, lo, hi = _validated(u_h, a, c, weights, lower, upper)
    barriers = a_arr.shape[0]
    # the limits as four more rows: t_k >= lo_k, -t_k >= -hi_k
    rows = np.vstack([a_arr, np.eye(2), -np.eye(2)])
    bounds = np.concatenate([c_arr, lo, -hi])
    scale = 1.0 / np.sqrt(w_arr)
    rows_s = rows * scale                         # s = W^(1/2) (t - u_h)
    bounds_s = bounds - rows @ u_h_arr
    tolerance = FEASIBILITY_TOLERANCE * (1.0 + np.abs(bounds) + np.abs(rows) @ np.abs(u_h_arr))
    norms = np.sqrt(np.einsum('ij,ij->i', rows_s, rows_s))
    degenerate = norms == 0.0
    feasible = not np.any(degenerate & (bounds_s > tolerance))   # 0 >= positive: never met
    safe_norms = np.where(degenerate, 1.0, norms)
    s = np.zeros(2)
    held: list[int] = []
    for _ in range(4 * len(bounds) + 4):
        if not feasible:
            break
        violation = np.where(degenerate, -np.inf,
                             (bounds_s - rows_s @ s - tolerance) / safe_norms)
        j = int(np.argmax(violation))
        if violation[j] <= 0.0:
            break
        if j in held:                             # met within rounding: nothing to add
            break
        group = held + [j]
        best: tuple[float, FloatArray, list[int]] | None = None
        options: list[tuple[FloatArray | None, list[int]]] = [
            (_projection(rows_s[j], float(bounds_s[j])), [j])]
        options += [(_vertex(rows_s[i], rows_s[j], float(bounds_s[i]), float(bounds_s[j])),
                     [i, j]) for i in held]
        for point, active_set in options:
            if point is None:
                continue
            if np.all(rows_s[group] @ point - bounds_s[group] >= -tolerance[group]):
                norm = float(point @ point)
                if best is None or norm < best[0]:
                    best = (norm, point, active_set)
        if best is None:
            feasible = False                      # these (at most 3) constraints conflict
            break
        _, s, held = best
    else:
        feasible = False
    correction = s * scale
    total = np.clip(u_h_arr + correction, lo, hi)
    correction = total - u_h_arr
    slack = rows_s[:barriers] @ s - bounds_s[:barriers]
    active = sorted(set(i for i in held if i < barriers) |
                    set(np.flatnonzero(np.abs(slack) <= tolerance[:barriers]).tolist()))
    return MultiBarrierResult(total=total, correction=correction, feasible=feasible,
                              active=np.asarray(active, dtype=np.int64),
                              intervening=bool(np.any(correction != 0.0)))


__all__ = ['FEASIBILITY_TOLERANCE', 'MultiBarrierResult', 'multi_barrier_filter']
