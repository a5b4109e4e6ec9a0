# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Closed-form filters against an independent QP solution, minimality and continuity."""

import numpy as np
import pytest
from scipy.optimize import minimize

from zcbf_assist.core import (
    InvalidBarrierError,
    ParameterError,
    QuadraticClassK,
    ReciprocalBeta,
    input_constrained_filter,
    iscsf_filter,
    iscsf_tv_filter,
    min_norm_filter,
    szcbf_filter,
    szcbf_filter_1d,
    tv_zcbf_filter,
)
from zcbf_assist.eval import examples as ex

RNG = np.random.default_rng(20261214)


def _qp(constraint_value: float, bound: float, lgh: np.ndarray) -> np.ndarray:
    """Solve min ||u||^2 s.t. I + L_g h u >= J with a generic NLP solver (SLSQP)."""
    solution = minimize(
        lambda u: float(u @ u), np.zeros_like(lgh), jac=lambda u: 2.0 * u, method='SLSQP',
        constraints=[{'type': 'ineq', 'fun': lambda u: constraint_value + lgh @ u - bound,
                      'jac': lambda u: lgh}],
        options={'ftol': 1e-14, 'maxiter': 500})
    # status 8: the line search cannot improve at machine precision, i.e. at the optimum
    assert solution.success or solution.status == 8, solution.message
    return solution.x


def _random_states(n: int, m: int):
    h = RNG.uniform(0.01, 3.0, n)
    lfh = RNG.normal(0.0, 1.0, n)
    lgh = RNG.normal(0.0, 1.0, (n, m))
    u_h = RNG.normal(0.0, 2.0, (n, m))
    dh = RNG.normal(0.0, 1.0, n)
    v = RNG.normal(0.0, 1.0, (n, m))
    return h, lfh, lgh, u_h, dh, v


ALPHA = QuadraticClassK(0.7, 0.3)
BETA = ReciprocalBeta(1e-2)


def _cases(m: int):
    """Return (name, result, I, J) for every filter on one random batch."""
    n = 1500
    h, lfh, lgh, u_h, dh, v = _random_states(n, m)
    dh_dxo = RNG.normal(0.0, 1.0, (n, 2))
    xo_dot = RNG.normal(0.0, 1.0, (n, 2))
    i_base = lfh + np.einsum('ij,ij->i', lgh, u_h)
    yield ('S-ZCBF (3.23)', szcbf_filter(h, lfh, lgh, u_h, ALPHA), i_base, -ALPHA(h), lgh)
    yield ('Tv-ZCBF (4.19)', tv_zcbf_filter(h, lfh, lgh, dh, u_h, ALPHA), i_base + dh,
           -ALPHA(h), lgh)
    yield ('ISCSf (4.55)', iscsf_filter(h, lfh, lgh, u_h, ALPHA, BETA), i_base,
           -ALPHA(h) + BETA(h) + 0.25 * np.sum(lgh**2, axis=1), lgh)
    yield ('ISCSf-Tv (4.74)', iscsf_tv_filter(h, lfh, lgh, dh_dxo, xo_dot, u_h, ALPHA, BETA),
           i_base + np.einsum('ij,ij->i', dh_dxo, xo_dot),
           -ALPHA(h) + BETA(h) + 0.25 * np.sum(dh_dxo**2, axis=1), lgh)


@pytest.mark.parametrize('m', [1, 2, 3])
def test_every_filter_matches_an_independent_qp_solution(m: int) -> None:
    for name, result, i_val, j_val, lgh in _cases(m):
        np.testing.assert_allclose(result.I, i_val, rtol=1e-12, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(result.J, j_val, rtol=1e-12, atol=1e-12, err_msg=name)
        assert np.all(np.isfinite(result.u))
        # the barrier inequality holds with the correction
        slack = result.I + np.einsum('ij,ij->i', lgh, result.u) - result.J
        assert slack.min() >= -1e-9 * (1 + np.abs(result.J).max()), name
        # minimum norm: against SLSQP on a subset (SLSQP is slow), to 1e-8
        for k in range(0, len(i_val), 5):
            u_qp = _qp(float(i_val[k]), float(j_val[k]), lgh[k])
            scale = 1.0 + np.linalg.norm(result.u[k])
            assert np.max(np.abs(result.u[k] - u_qp)) <= 1e-8 * scale, (name, k)


def test_qp_solution_is_minimal_among_feasible_corrections() -> None:
    """Lemma 3.2: no feasible correction has a smaller norm than the closed form."""
    h, lfh, lgh, u_h, _dh, _v = _random_states(400, 2)
    result = szcbf_filter(h, lfh, lgh, u_h, ALPHA)
    for k in range(400):
        candidates = result.u[k] + RNG.normal(0.0, 0.5, (200, 2))
        feasible = result.I[k] + candidates @ lgh[k] >= result.J[k]
        norms = np.linalg.norm(candidates[feasible], axis=1)
        assert np.all(norms >= np.linalg.norm(result.u[k]) - 1e-12)


def test_no_intervention_when_constraint_already_holds() -> None:
    result = szcbf_filter_1d(1.0, 5.0, 0.3, 1.0, 1.0)
    assert result.u == 0.0 and not result.intervening


def test_lgh_zero_with_i_at_least_j_gives_zero() -> None:
    result = min_norm_filter([0.0, 1.0], [-1.0, 1.0], [[0.0], [0.0]])
    np.testing.assert_array_equal(result.u, 0.0)
    assert np.all(result.valid)


def test_lgh_zero_with_i_below_j_raises_or_flags_never_nan() -> None:
    with pytest.raises(InvalidBarrierError):
        min_norm_filter(-1.0, 0.0, [0.0, 0.0])
    with pytest.raises(InvalidBarrierError):
        szcbf_filter_1d(0.5, -1.0, 0.0, 1.0, 1.0)
    flagged = min_norm_filter([-1.0, -1.0], [0.0, 0.0], [[0.0], [2.0]], on_invalid='flag')
    assert list(flagged.valid) == [False, True]
    assert np.all(np.isfinite(flagged.u)) and flagged.u[0, 0] == 0.0
    assert flagged.u[1, 0] == pytest.approx(0.5)


def test_non_finite_inputs_are_flagged_not_propagated() -> None:
    flagged = min_norm_filter([np.nan, 0.0], [0.0, np.inf], [[1.0], [1.0]], on_invalid='flag')
    assert not flagged.valid.any()
    assert np.all(np.isfinite(flagged.u))


def test_scalar_path_equals_batch_path() -> None:
    h, lfh, lgh, u_h, dh, _v = _random_states(300, 1)
    batch = szcbf_filter(h, lfh, lgh, u_h, ALPHA)
    tv_batch = tv_zcbf_filter(h, lfh, lgh, dh, u_h, ALPHA)
    for k in range(300):
        scalar = szcbf_filter_1d(float(h[k]), float(lfh[k]), float(lgh[k, 0]),
                                 float(u_h[k, 0]), ALPHA)
        assert scalar.u == pytest.approx(batch.u[k, 0], rel=1e-13, abs=1e-13)
        tv_scalar = tv_zcbf_filter(float(h[k]), float(lfh[k]), float(lgh[k, 0]),
                                   float(dh[k]), float(u_h[k, 0]), ALPHA)
        assert tv_scalar.u == pytest.approx(tv_batch.u[k, 0], rel=1e-13, abs=1e-13)


def test_input_constrained_controller_keeps_limit_inside_kernel() -> None:
    """Lemma 3.3 on the double integrator with the CBF (3.81): |u + u_h| <= a in V_S."""
    a, k = 10.0, 1e-3
    alpha = QuadraticClassK(1.0, 1.0)
    checked = 0
    for _ in range(3000):
        x = np.array([RNG.uniform(-30.0, 0.0), RNG.uniform(-15.0, 15.0)])
        h, grad = ex.viability_barrier(x, a, k)
        if h <= 0.0:
            continue
        u_h = RNG.uniform(-0.99 * a, 0.99 * a)
        result = input_constrained_filter(h, grad[0] * x[1], grad[1], u_h, alpha, a)
        assert not result.limit_violated, (x, u_h, result.total)
        checked += 1
    assert checked > 1000


def test_continuity_across_lgh_zero_for_a_strict_candidate() -> None:
    """Remark 3.3: with (3.52) (strict), u -> 0 around x2 = 0 where L_g h = 0."""
    def u_at(x2: float) -> float:
        x = np.array([-0.5, x2])
        h, grad = ex.reciprocal_barrier(x, 1e-3, 0.05)
        return float(szcbf_filter_1d(h, grad[0] * x2, grad[1] * 3.0, 1.5, 0.3).u)

    for spacing in (1e-3, 1e-5, 1e-7):
        path = np.linspace(-spacing, spacing, 11)
        values = np.array([u_at(x2) for x2 in path])
        assert np.max(np.abs(np.diff(values))) <= 10.0 * spacing + 1e-12


def test_non_strict_candidate_jumps_at_lgh_zero() -> None:
    """Example 3.3: (3.39) with gamma = 1 is not strict; the jump does not shrink."""
    def u_at(x2: float) -> float:
        x = np.array([-0.5, x2])
        h, grad = ex.ex33_barrier(x, 1e-3)
        f = ex.ex33_drift(x, 1e-3)
        return float(szcbf_filter_1d(h, grad @ f, grad[1], 3.0, 1.0, on_invalid='flag').u)

    jumps = [abs(u_at(d) - u_at(-d)) for d in (1e-4, 1e-6, 1e-8)]
    assert min(jumps) > 0.1


@pytest.mark.parametrize('kwargs,key', [
    ({'eta1': 0.0}, 'eta1'), ({'eta1': -1.0}, 'eta1'), ({'eta1': float('nan')}, 'eta1'),
    ({'eta1': 1.0, 'eta2': -0.1}, 'eta2'), ({'eta1': 'x'}, 'eta1'),
])
def test_class_k_parameters_are_validated_with_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParameterError) as error:
        QuadraticClassK(**kwargs)
    assert error.value.name == key


def test_beta_is_reciprocal_and_infinite_outside_the_safe_set() -> None:
    beta = ReciprocalBeta(1e-4)
    np.testing.assert_allclose(beta([0.5, 2.0]), [2e-4, 5e-5])
    assert np.isinf(beta(0.0)) and np.isinf(beta(-1.0))
    assert beta.rho(np.sqrt(1e-4 / 0.5)) == pytest.approx(0.5)
    with pytest.raises(ParameterError):
        ReciprocalBeta(0.0)


def test_quadratic_class_k_is_increasing_for_negative_h() -> None:
    alpha = QuadraticClassK(0.5, 2.0)
    h = np.linspace(-5.0, 5.0, 1001)
    assert np.all(np.diff(alpha(h)) > 0.0)
    np.testing.assert_allclose(alpha(h[h > 0]), 0.5 * h[h > 0] + 2.0 * h[h > 0] ** 2)
