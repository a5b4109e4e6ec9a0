# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Closed-form minimally invasive ZCBF safety filters of chapters 3 and 4.

Every filter here is the solution of the QP
    minimise ||u||^2  subject to  I + L_g h u >= J                       (eqs. 3.45, 4.30, 4.64)
which is (Lemma 3.2)
    u = -(I - J) / ||L_g h||^2 (L_g h)^T if I < J, u = 0 if I >= J  (3.23, 4.19, 4.55, 4.74)
The filters differ only in I and J. Arrays broadcast: scalars give one state, leading axes give a
batch; L_g h and u_h carry the input axis last (size m) in the multi-input functions.

Units: h in the barrier's unit [h]; L_f h, dh/dt, I, J in [h]/s; L_g h in [h]/(s * input unit);
u and u_h in the input unit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from zcbf_assist.core.class_k import QuadraticClassK, linear_class_k
from zcbf_assist.core.errors import InvalidBarrierError, ParameterError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
#: A result field: an array for a batch, a numpy scalar for one state.
Floats = NDArray[np.float64] | np.float64
Bools = NDArray[np.bool_] | np.bool_
ClassK = Callable[[ArrayLike], FloatArray]


@dataclass(frozen=True)
class FilterResult:
    """Result of a minimally invasive filter at one state or a batch of states.

    Attributes:
        u: correction added to u_h, shape (..., m) (or (...) for the single-input functions).
        I: the constraint value without correction, [h]/s.
        J: the bound I must reach, [h]/s.
        intervening: I < J, i.e. u != 0 is needed.
        valid: False where the candidate is not a barrier at that state (L_g h = 0 and I < J, or
            non-finite inputs); u is 0 there, never NaN.
    """

    u: Floats
    I: Floats  # noqa: E741 - the dissertation's name
    J: Floats
    intervening: Bools
    valid: Bools


def _as_class_k(alpha: ClassK | float) -> ClassK:
    """Accept a class-K callable or a positive number gamma meaning alpha(h) = gamma h."""
    if callable(alpha):
        return alpha
    return linear_class_k(float(alpha))


def _checked(on_invalid: str) -> str:
    """Validate the on_invalid policy."""
    if on_invalid not in ('raise', 'flag'):
        raise ParameterError('on_invalid', f"must be 'raise' or 'flag', got {on_invalid!r}")
    return on_invalid


def min_norm_filter(
    constraint_value: ArrayLike,
    bound: ArrayLike,
    lgh: ArrayLike,
    *,
    on_invalid: str = 'raise',
) -> FilterResult:
    """Return the minimum-norm u with I + L_g h u >= J (eqs. 3.23, 3.48); L_g h has last axis m.

    Args:
        constraint_value: I at each state, [h]/s.
        bound: J at each state, [h]/s.
        lgh: L_g h at each state, shape (..., m).
        on_invalid: 'raise' (InvalidBarrierError) or 'flag' (FilterResult.valid False, u = 0)
            where L_g h = 0 and I < J, or where an input is not finite.
    """
    _checked(on_invalid)
    lgh_arr = np.asarray(lgh, dtype=float)
    if lgh_arr.ndim == 0:
        raise ParameterError('lgh', 'multi-input L_g h needs a last axis of size m')
    i_arr, j_arr = np.broadcast_arrays(np.asarray(constraint_value, float),
                                       np.asarray(bound, float))
    shape = np.broadcast_shapes(i_arr.shape, lgh_arr.shape[:-1])
    i_arr = np.broadcast_to(i_arr, shape)
    j_arr = np.broadcast_to(j_arr, shape)
    lgh_arr = np.broadcast_to(lgh_arr, shape + lgh_arr.shape[-1:])
    norm_sq = np.einsum('...i,...i->...', lgh_arr, lgh_arr)
    finite = np.isfinite(i_arr) & np.isfinite(j_arr) & np.all(np.isfinite(lgh_arr), axis=-1)
    deficit = np.where(finite, j_arr - i_arr, 0.0)
    intervening = finite & (deficit > 0.0)
    valid = finite & ~(intervening & (norm_sq == 0.0))
    if on_invalid == 'raise' and not np.all(valid):
        count = int(np.size(valid) - np.count_nonzero(valid))
        raise InvalidBarrierError(
            f'{count} state(s) with L_g h = 0 and I < J, or non-finite I, J or L_g h: the '
            'candidate is not a barrier there (condition (A2), Remark 3.3)')
    active = intervening & valid
    scale = np.divide(deficit, norm_sq, out=np.zeros(shape), where=active)
    u = scale[..., None] * lgh_arr
    return FilterResult(u=u, I=np.array(i_arr), J=np.array(j_arr),
                        intervening=np.asarray(intervening), valid=np.asarray(valid))


def _is_scalar(*values: object) -> bool:
    """Return True if every value is a plain real number (the fast single-state path)."""
    return all(isinstance(v, (float, int, np.floating, np.integer)) for v in values)


def _f(value: object) -> float:
    """Return a plain float of a value _is_scalar accepted."""
    return float(value)  # type: ignore[arg-type]


def _min_norm_scalar(constraint_value: float, bound: float, lgh: float,
                     on_invalid: str) -> FilterResult:
    """Single-state, single-input form of min_norm_filter with plain float arithmetic."""
    i_val, j_val, g_val = float(constraint_value), float(bound), float(lgh)
    finite = math.isfinite(i_val) and math.isfinite(j_val) and math.isfinite(g_val)
    deficit = j_val - i_val if finite else 0.0
    intervening = finite and deficit > 0.0
    valid = finite and not (intervening and g_val == 0.0)
    if not valid and on_invalid == 'raise':
        raise InvalidBarrierError(
            'L_g h = 0 and I < J, or non-finite I, J or L_g h: the candidate is not a barrier '
            'at this state (condition (A2), Remark 3.3)')
    u = deficit / g_val if (intervening and valid) else 0.0
    return FilterResult(u=np.float64(u), I=np.float64(i_val), J=np.float64(j_val),
                        intervening=np.bool_(intervening), valid=np.bool_(valid))


def _single(result: FilterResult) -> FilterResult:
    """Drop the input axis of a single-input result."""
    return FilterResult(u=np.asarray(result.u)[..., 0], I=result.I, J=result.J,
                        intervening=result.intervening, valid=result.valid)


def _dot(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Return the inner product over the last axis."""
    out: FloatArray = np.einsum('...i,...i->...', np.asarray(a, float), np.asarray(b, float))
    return out


def szcbf_filter(h: ArrayLike, lfh: ArrayLike, lgh: ArrayLike, u_h: ArrayLike,
                 alpha: ClassK | float, *, on_invalid: str = 'raise') -> FilterResult:
    """S-ZCBF human assist controller, eqs. (3.23)-(3.24): I = L_f h + L_g h u_h, J = -alpha(h).

    The dissertation's J = -gamma h is alpha = gamma (a number); any locally Lipschitz extended
    class-K alpha gives the same guarantee (Theorem 3.2). lgh and u_h have last axis m.
    """
    alpha_fn = _as_class_k(alpha)
    constraint_value = np.asarray(lfh, float) + _dot(lgh, u_h)
    return min_norm_filter(constraint_value, -alpha_fn(h), lgh, on_invalid=on_invalid)


def szcbf_filter_1d(h: ArrayLike, lfh: ArrayLike, lgh: ArrayLike, u_h: ArrayLike,
                    alpha: ClassK | float, *, on_invalid: str = 'raise') -> FilterResult:
    """Single-input (m = 1) form of szcbf_filter, eqs. (3.23)-(3.24); arrays without input axis."""
    if _is_scalar(h, lfh, lgh, u_h):
        alpha_fn = _as_class_k(alpha)
        return _min_norm_scalar(_f(lfh) + _f(lgh) * _f(u_h), -_f(alpha_fn(h)), _f(lgh),
                                _checked(on_invalid))
    lgh_arr = np.asarray(lgh, float)[..., None]
    u_h_arr = np.asarray(u_h, float)[..., None]
    return _single(szcbf_filter(h, lfh, lgh_arr, u_h_arr, alpha, on_invalid=on_invalid))


@dataclass(frozen=True)
class ConstrainedResult:
    """Result of the input-constrained controller (3.71).

    Attributes:
        filter: the unconstrained-form result (u, I, J, flags).
        total: u + u_h.
        limit_violated: |u + u_h| > a; Lemma 3.3 rules this out inside the viability kernel, so
            True means the state is outside it or h is not a viability-kernel CBF there.
    """

    filter: FilterResult
    total: FloatArray
    limit_violated: BoolArray


def input_constrained_filter(h: ArrayLike, lfh: ArrayLike, lgh: ArrayLike, u_h: ArrayLike,
                             alpha: ClassK | float, limit: float, *,
                             on_invalid: str = 'raise') -> ConstrainedResult:
    """Single-input controller for a viability-kernel CBF, eqs. (3.71)-(3.72), |u + u_h| <= a.

    u = -(I + alpha(h)) / L_g h if I < -alpha(h), else 0, with I = L_f h + L_g h u_h. Lemma 3.3:
    for |u_h| < a and x in the viability kernel the limit holds without clipping; a violation is
    reported, not hidden.
    """
    if not float(limit) > 0.0:
        raise ParameterError('limit', f'input limit a must be > 0, got {limit!r}')
    result = szcbf_filter_1d(h, lfh, lgh, u_h, alpha, on_invalid=on_invalid)
    total = result.u + np.asarray(u_h, float)
    violated = np.abs(total) > float(limit) * (1.0 + 1e-9)
    return ConstrainedResult(filter=result, total=total, limit_violated=violated)


def tv_zcbf_filter(h: ArrayLike, lfh: ArrayLike, lgh: ArrayLike, dh_dt: ArrayLike,
                   u_h: ArrayLike, alpha: ClassK | float, *,
                   on_invalid: str = 'raise') -> FilterResult:
    """Tv-ZCBF human assist controller, eqs. (4.19)-(4.20).

    I = L_f h + L_g h u_h + dh/dt, J = -alpha(h); lgh and u_h have last axis m, or are both
    plain numbers for one state of a single-input system (then u is a number).
    """
    alpha_fn = _as_class_k(alpha)
    if _is_scalar(h, lfh, lgh, dh_dt, u_h):
        return _min_norm_scalar(_f(lfh) + _f(lgh) * _f(u_h) + _f(dh_dt),
                                -_f(alpha_fn(h)), _f(lgh), _checked(on_invalid))
    constraint_value = np.asarray(lfh, float) + _dot(lgh, u_h) + np.asarray(dh_dt, float)
    return min_norm_filter(constraint_value, -alpha_fn(h), lgh, on_invalid=on_invalid)


def iscsf_filter(h: ArrayLike, lfh: ArrayLike, lgh: ArrayLike, u_h: ArrayLike,
                 alpha: ClassK | float, beta: ClassK, *,
                 on_invalid: str = 'raise') -> FilterResult:
    """ISCSf-ZCBF controller for input disturbances, eqs. (4.55)-(4.56).

    I = L_f h + L_g h u_h, J = -alpha(h) + beta(h) + ||L_g h||^2 / 4; lgh, u_h last axis m.
    """
    alpha_fn = _as_class_k(alpha)
    lgh_arr = np.asarray(lgh, float)
    constraint_value = np.asarray(lfh, float) + _dot(lgh_arr, u_h)
    bound = -alpha_fn(h) + beta(h) + 0.25 * _dot(lgh_arr, lgh_arr)
    return min_norm_filter(constraint_value, bound, lgh_arr, on_invalid=on_invalid)


def iscsf_tv_filter(h: ArrayLike, lfh: ArrayLike, lgh: ArrayLike, dh_dxo: ArrayLike,
                    xo_dot_hat: ArrayLike, u_h: ArrayLike, alpha: ClassK | float,
                    beta: ClassK, *, on_invalid: str = 'raise',
                    error_weight: ArrayLike = 0.25) -> FilterResult:
    """ISCSf-ZCBF controller for a moving obstacle with estimated velocity, eqs. (4.74)-(4.75).

    I = L_f h + L_g h u_h + dh/dx_o xo_dot_hat,
    J = -alpha(h) + beta(h) + kappa ||dh/dx_o||^2, kappa = error_weight (1/4 in (4.75)).
    The estimation error d = xo_dot_hat - xo_dot enters through dh/dx_o (Definition 4.5), so the
    margin term uses ||dh/dx_o||^2; with kappa > 0, dh/dt >= -alpha(h) + beta(h) - |d|^2/(4 kappa)
    (completing the square as in the proof of Theorem 4.4). lgh, u_h: last axis m; dh_dxo,
    xo_dot_hat: last axis l.
    """
    if not np.all(np.asarray(error_weight) > 0.0):
        raise ParameterError('error_weight', f'must be > 0, got {error_weight!r}')
    alpha_fn = _as_class_k(alpha)
    dh_dxo_arr = np.asarray(dh_dxo, float)
    constraint_value = (np.asarray(lfh, float) + _dot(lgh, u_h)
                        + _dot(dh_dxo_arr, xo_dot_hat))
    bound = -alpha_fn(h) + beta(h) + np.asarray(error_weight, float) * _dot(dh_dxo_arr,
                                                                             dh_dxo_arr)
    return min_norm_filter(constraint_value, bound, lgh, on_invalid=on_invalid)


__all__ = [
    'ConstrainedResult', 'FilterResult', 'QuadraticClassK', 'input_constrained_filter',
    'iscsf_filter', 'iscsf_tv_filter', 'min_norm_filter', 'szcbf_filter', 'szcbf_filter_1d',
    'tv_zcbf_filter',
]
