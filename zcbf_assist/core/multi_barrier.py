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

The method and the fall-back's (least_violation_filter) run compiled (core/qp_kernels.py,
numba: the scan mode's problems have one row per hazard point in reach, 250-1000 with the
footprint in the 2-D worlds); they are compiled at their first use (seconds the first
time, then cached beside the module: 0.1-0.6 s per process), which `compile_filter` does
ahead (assist_node in the scan mode, before its first command).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math
from types import ModuleType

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
        conflict: when infeasible, the rows of a subset (1-3) that no command meets: indices
            into a, or K + 0..3 for the limits (lower v, lower omega, upper v, upper omega);
            empty when feasible or when the method gave up (it never has in the tests).
        slack: the uniform relaxation s of least_violation_filter [its units]; 0 otherwise.
    """

    total: FloatArray
    correction: FloatArray
    feasible: bool
    active: IntArray
    intervening: bool
    conflict: IntArray = field(default_factory=lambda: NO_ROWS)
    slack: float = 0.0


#: No rows (read-only): the conflict of a feasible result.
NO_ROWS: IntArray = np.zeros(0, dtype=np.int64)
NO_ROWS.flags.writeable = False


def _rows_of(conflict: tuple[int, int, int]) -> IntArray:
    """Return the conflict's rows (the kernel pads with -1)."""
    if conflict[0] < 0:
        return NO_ROWS
    return np.array([i for i in conflict if i >= 0], dtype=np.int64)


def _pair(name: str, value: ArrayLike) -> tuple[float, float]:
    """Return value's two entries as floats; ParameterError naming it otherwise."""
    if isinstance(value, np.ndarray) and value.shape == (2,):
        first, second = value.tolist()
        return float(first), float(second)
    if isinstance(value, (list, tuple)) and len(value) == 2:
        try:
            return float(value[0]), float(value[1])
        except (TypeError, ValueError):
            pass                                  # nested or not numbers: the general path
    flat = np.asarray(value, float).reshape(-1)
    if flat.shape != (2,):
        raise ParameterError(name, 'u_h, weights, lower and upper must each have 2 entries')
    return float(flat[0]), float(flat[1])


def _validated(u_h: ArrayLike, a: ArrayLike, c: ArrayLike, weights: ArrayLike,
               lower: ArrayLike, upper: ArrayLike
               ) -> tuple[tuple[float, float], FloatArray, FloatArray, tuple[float, float],
                          tuple[float, float], tuple[float, float]]:
    """Return the arguments as floats and float64 arrays; ParameterError naming a bad one.

    The rows' finiteness is checked by the method itself (_active_set's status).
    """
    u = _pair('u_h', u_h)
    w, lo, hi = _pair('weights', weights), _pair('lower', lower), _pair('upper', upper)
    a_arr = np.ascontiguousarray(a, dtype=np.float64)
    if a_arr.ndim != 2 or a_arr.shape[1] != 2:
        a_arr = np.ascontiguousarray(a_arr.reshape(-1, 2)) if a_arr.size else np.zeros((0, 2))
    c_arr = np.ascontiguousarray(c, dtype=np.float64).reshape(-1)
    if a_arr.shape[0] != c_arr.shape[0]:
        raise ParameterError('a', f'{a_arr.shape[0]} constraint rows but {c_arr.shape[0]} '
                             'bounds c')
    if not (math.isfinite(w[0] + w[1]) and w[0] > 0.0 and w[1] > 0.0):
        raise ParameterError('weights', f'must be finite and > 0, got {list(w)}')
    if not (math.isfinite(lo[0] + lo[1] + hi[0] + hi[1]) and lo[0] <= hi[0]
            and lo[1] <= hi[1]):
        raise ParameterError('lower', f'limits must be finite with lower <= upper, got '
                             f'{list(lo)} and {list(hi)}')
    if not (math.isfinite(u[0]) and math.isfinite(u[1])):
        raise ParameterError('u_h', 'must be finite')
    return u, a_arr, c_arr, w, lo, hi


@functools.cache
def _kernels() -> ModuleType:
    """Return core/qp_kernels.py, imported (and so compiled) at the filter's first use."""
    from zcbf_assist.core import qp_kernels
    return qp_kernels


def compile_filter() -> None:
    """Compile the filter and its fall-back now (seconds the first time, then cached)."""
    multi_barrier_filter([0.0, 0.0], [[1.0, 0.0]], [0.0])
    least_violation_filter([0.0, 0.0], [[1.0, 0.0], [-1.0, 0.0]], [1.0, 1.0], [1.0, 1.0],
                           [0.0, 0.0])


def multi_barrier_filter(u_h: ArrayLike, a: ArrayLike, c: ArrayLike, *,
                         weights: ArrayLike = (1.0, 1.0), lower: ArrayLike = (-1e12, -1e12),
                         upper: ArrayLike = (1e12, 1e12)) -> MultiBarrierResult:
    """Return the exact solution of the module's QP for u_h (2,), a (K, 2), c (K,).

    lower/upper: finite limits of the total command t (the input limits of eq. 4.76 and the
    chair's turn-rate limit). Raises ParameterError naming the argument for bad shapes,
    non-finite values or non-positive weights. Infeasible: total is the last iterate within
    the limits, not a safe command (MultiBarrierResult.feasible).
    """
    (u0, u1), a_arr, c_arr, (w0, w1), (lo0, lo1), (hi0, hi1) = \
        _validated(u_h, a, c, weights, lower, upper)
    return _solved(u0, u1, a_arr, c_arr, w0, w1, lo0, lo1, hi0, hi1)


def _refuse_bad_rows(status: int, kernels: ModuleType) -> None:
    """Raise ParameterError naming a or c where the kernel found a NaN or an Inf in it."""
    if status == kernels.BAD_A:
        raise ParameterError('a', 'must be finite')
    if status == kernels.BAD_C:
        raise ParameterError('c', 'must be finite')


def _solved(u0: float, u1: float, a: FloatArray, c: FloatArray, w0: float, w1: float,
            lo0: float, lo1: float, hi0: float, hi1: float) -> MultiBarrierResult:
    """Return the QP's result for validated arguments (_active_set compiled)."""
    kernels = _kernels()
    t0, t1, status, active, conflict = kernels.active_set(a, c, u0, u1, w0, w1, lo0, lo1,
                                                          hi0, hi1, FEASIBILITY_TOLERANCE)
    _refuse_bad_rows(status, kernels)
    correction = (t0 - u0, t1 - u1)
    return MultiBarrierResult(total=np.array([t0, t1]), correction=np.array(correction),
                              feasible=status == kernels.SOLVED,
                              active=np.flatnonzero(active).astype(np.int64, copy=False),
                              intervening=correction != (0.0, 0.0),
                              conflict=_rows_of(conflict))


#: The most relaxations least_violation_filter tries before it takes the floors [count].
MAX_RELAXATIONS = 64


def least_violation_filter(u_h: ArrayLike, a: ArrayLike, c: ArrayLike, relax: ArrayLike,
                           floor: ArrayLike, *, weights: ArrayLike = (1.0, 1.0),
                           lower: ArrayLike = (-1e12, -1e12),
                           upper: ArrayLike = (1e12, 1e12)) -> MultiBarrierResult:
    """Return the least uniform relaxation of the QP that has a solution, and that solution.

    Each row a_i . t >= c_i is relaxed to a_i . t >= max(c_i - s relax_i, floor_i)
    (relax_i >= 0; floor_i <= c_i; relax_i = 0: the row at its floor for every s). The
    result is the QP's solution (minimal in the rider's input) at the least s >= 0 for
    which one exists: the 3-variable LP "min s over (t, s)" solved exactly, then its QP.
    Method (qp_kernels.least_violation): from s = 0, solve the QP; where it has no solution,
    the active-set method names 1-3 rows no command meets together (conflict); Farkas'
    multipliers of those rows give the least s at which they can be met, a lower bound of
    the LP's optimum, and s moves there. s only grows, each step past one more conflict,
    and it stops at the first s with a solution: the optimum. 2 QPs median, at most 5 on
    300 random problems (bench.fallback_problems); checked against HiGHS to 1e-9.

    feasible is False (the rows as given have no solution) and total the solution at that s;
    slack is s. Where even every floor has no solution, or after MAX_RELAXATIONS steps (not
    reached in the tests), the solution at the floors (slack: where every row reaches its
    floor), and where that has none either, the stop: total (0, 0).
    """
    (u0, u1), a_arr, c_arr, (w0, w1), (lo0, lo1), (hi0, hi1) = \
        _validated(u_h, a, c, weights, lower, upper)
    relax_arr = np.ascontiguousarray(relax, dtype=np.float64).reshape(-1)
    floor_arr = np.ascontiguousarray(floor, dtype=np.float64).reshape(-1)
    count = len(c_arr)
    if relax_arr.shape != (count,) or not (np.all(np.isfinite(relax_arr))
                                          and np.all(relax_arr >= 0.0)):
        raise ParameterError('relax', f'must be {count} finite values >= 0')
    if floor_arr.shape != (count,) or not (np.all(np.isfinite(floor_arr))
                                          and np.all(floor_arr <= c_arr)):
        raise ParameterError('floor', f'must be {count} finite values <= c')
    kernels = _kernels()
    t0, t1, status, active, conflict, slack = kernels.least_violation(
        a_arr, c_arr, relax_arr, floor_arr, u0, u1, w0, w1, lo0, lo1, hi0, hi1,
        FEASIBILITY_TOLERANCE, MAX_RELAXATIONS)
    _refuse_bad_rows(status, kernels)
    return MultiBarrierResult(total=np.array([t0, t1]), correction=np.array([t0 - u0, t1 - u1]),
                              feasible=False,
                              active=np.flatnonzero(active).astype(np.int64, copy=False),
                              intervening=True, conflict=_rows_of(conflict), slack=slack)


__all__ = ['FEASIBILITY_TOLERANCE', 'MAX_RELAXATIONS', 'MultiBarrierResult', 'compile_filter',
           'least_violation_filter', 'multi_barrier_filter']
