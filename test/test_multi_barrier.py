# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The two-input, several-barrier filter (issue 14 item 2) against (4.55) and OSQP."""

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.filters import min_norm_filter
from zcbf_assist.core.multi_barrier import multi_barrier_filter

pytestmark = pytest.mark.unit


def test_one_constraint_is_the_closed_form_of_4_55() -> None:
    # I = L_g h . (u_h + u) + rest >= J: u = -(I - J)/||L_g h||^2 L_g h when I < J
    rng = np.random.default_rng(0)
    for _ in range(200):
        lgh, u_h = rng.normal(size=2), rng.normal(size=2)
        rest, bound = rng.normal(), rng.normal()
        result = multi_barrier_filter(u_h, [lgh], [bound - rest])
        closed = min_norm_filter(lgh @ u_h + rest, bound, lgh)
        assert result.feasible
        np.testing.assert_allclose(result.correction, closed.u, atol=1e-12)
        assert result.intervening == bool(closed.intervening)


def test_two_constraints_meet_at_their_vertex() -> None:
    # v + omega >= 1 and v - omega >= 1 from u_h = 0: the nearest point is (1, 0); with a
    # turn-rate limit of 0.5 and v <= 0.8 nothing is feasible
    result = multi_barrier_filter([0.0, 0.0], [[1.0, 1.0], [1.0, -1.0]], [1.0, 1.0])
    np.testing.assert_allclose(result.total, [1.0, 0.0], atol=1e-12)
    assert result.feasible and sorted(result.active.tolist()) == [0, 1]
    tight = multi_barrier_filter([0.0, 0.0], [[1.0, 1.0], [1.0, -1.0]], [1.0, 1.0],
                                 lower=[-0.8, -0.5], upper=[0.8, 0.5])
    assert not tight.feasible
    assert np.all(tight.total <= [0.8, 0.5]) and np.all(tight.total >= [-0.8, -0.5])


def test_weights_trade_speed_against_turning() -> None:
    # one constraint v + omega >= 1: turning costs 4 times more than speed -> mostly speed
    result = multi_barrier_filter([0.0, 0.0], [[1.0, 1.0]], [1.0], weights=[1.0, 4.0])
    # minimise v^2 + 4 w^2 on v + w = 1: v = 0.8, w = 0.2
    np.testing.assert_allclose(result.total, [0.8, 0.2], atol=1e-12)


def test_the_limits_hold_and_an_unconstrained_command_passes() -> None:
    result = multi_barrier_filter([2.0, -3.0], [[1.0, 0.0]], [-5.0], lower=[-1.0, -1.0],
                                  upper=[1.0, 1.0])
    np.testing.assert_allclose(result.total, [1.0, -1.0])
    free = multi_barrier_filter([0.3, 0.1], [[1.0, 0.0]], [0.0])
    assert not free.intervening and np.array_equal(free.total, [0.3, 0.1])
    assert free.active.size == 0


@pytest.mark.parametrize('bad, key', [
    ({'weights': [1.0, 0.0]}, 'weights'),
    ({'lower': [1.0, 0.0], 'upper': [0.0, 1.0]}, 'lower'),
    ({'u_h': [np.nan, 0.0]}, 'u_h'),
    ({'a': [[1.0, np.nan]]}, 'a'),
    ({'a': [[np.inf, 0.0]]}, 'a'),
    ({'c': [np.inf]}, 'c'),
    ({'c': [0.0, 1.0]}, 'a'),
    ({'weights': [1.0]}, 'weights'),
])
def test_bad_arguments_are_named(bad, key) -> None:
    args = {'u_h': [0.0, 0.0], 'a': [[1.0, 0.0]], 'c': [0.0]}
    args.update(bad)
    with pytest.raises(ParameterError, match=key):
        multi_barrier_filter(args.pop('u_h'), args.pop('a'), args.pop('c'), **args)


def _osqp(u_h, a, c, weights, lower, upper):
    import osqp
    from scipy import sparse
    # minimise 1/2 t^T P t + q^T t with P = 2W, q = -2 W u_h; rows: a t >= c, lower <= t <= upper
    matrix = sparse.csc_matrix(np.vstack([a, np.eye(2)]))
    solver = osqp.OSQP()
    solver.setup(P=sparse.csc_matrix(np.diag(2.0 * np.asarray(weights))),
                 q=-2.0 * np.asarray(weights) * u_h, A=matrix,
                 l=np.concatenate([c, lower]), u=np.concatenate([np.full(len(c), np.inf), upper]),
                 eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True, verbose=False)
    out = solver.solve(raise_error=False)
    return out.x, out.info.status


def test_random_problems_agree_with_osqp_to_1e_6() -> None:
    rng = np.random.default_rng(14)
    compared = infeasible = 0
    for trial in range(600):
        k = int(rng.integers(1, 33))
        a = rng.normal(size=(k, 2))
        # constraints about a point near the origin: in two of three problems the point meets
        # them all; in the third some pass beyond it, often leaving nothing feasible
        centre = rng.normal(scale=0.3, size=2)
        c = a @ centre - rng.uniform(0.0 if trial % 3 else -0.6, 1.0, size=k)
        u_h = rng.normal(scale=1.5, size=2)
        weights = rng.uniform(0.2, 5.0, size=2)
        lower, upper = np.array([-1.0, -1.5]), np.array([1.0, 1.5])
        ours = multi_barrier_filter(u_h, a, c, weights=weights, lower=lower, upper=upper)
        theirs, status = _osqp(u_h, a, c, weights, lower, upper)
        if status == 'primal infeasible':
            assert not ours.feasible
            assert np.all(ours.total >= lower) and np.all(ours.total <= upper)
            infeasible += 1
            continue
        assert status == 'solved' and ours.feasible
        np.testing.assert_allclose(ours.total, theirs, atol=1e-6)
        compared += 1
    assert compared > 400 and infeasible > 20


def _enumerated(u_h, a, c, weights, lower, upper):
    """Solve the QP by brute force: the best feasible of 0, every projection, every vertex."""
    rows = np.vstack([a, np.eye(2), -np.eye(2)])
    bounds = np.concatenate([c, lower, -np.asarray(upper)])
    scale = 1.0 / np.sqrt(weights)
    rows_s, bounds_s = rows * scale, bounds - rows @ u_h
    points = [np.zeros(2)]
    points += [r * b / (r @ r) for r, b in zip(rows_s, bounds_s)]
    for i in range(len(rows_s)):
        for j in range(i + 1, len(rows_s)):
            m = np.array([rows_s[i], rows_s[j]])
            if abs(np.linalg.det(m)) > 1e-12:
                points.append(np.linalg.solve(m, [bounds_s[i], bounds_s[j]]))
    feasible = [p for p in points if np.all(rows_s @ p - bounds_s >= -1e-9)]
    if not feasible:
        return None
    return u_h + min(feasible, key=lambda p: p @ p) * scale


def test_random_problems_agree_with_an_exhaustive_enumeration() -> None:
    rng = np.random.default_rng(15)
    infeasible = 0
    for trial in range(300):
        k = int(rng.integers(1, 12))
        a = rng.normal(size=(k, 2))
        c = a @ rng.normal(scale=0.3, size=2) - rng.uniform(-0.6 if trial % 2 else 0.0, 1.0,
                                                              size=k)
        u_h, weights = rng.normal(scale=1.5, size=2), rng.uniform(0.2, 5.0, size=2)
        lower, upper = np.array([-1.0, -1.5]), np.array([1.0, 1.5])
        ours = multi_barrier_filter(u_h, a, c, weights=weights, lower=lower, upper=upper)
        reference = _enumerated(u_h, a, c, weights, lower, upper)
        assert ours.feasible == (reference is not None)
        if reference is None:
            infeasible += 1
        else:
            np.testing.assert_allclose(ours.total, reference, atol=1e-9)
    assert infeasible > 20


def test_many_constraints_through_one_vertex() -> None:
    # ten sectors whose lines all pass through (1, 0), fanned out: the solution is the vertex
    angles = np.linspace(-1.2, 1.2, 10)
    a = np.column_stack([np.cos(angles), np.sin(angles)])
    c = a @ np.array([1.0, 0.0])
    result = multi_barrier_filter([0.0, 0.0], a, c, lower=[-2.0, -2.0], upper=[2.0, 2.0])
    assert result.feasible
    np.testing.assert_allclose(result.total, [1.0, 0.0], atol=1e-9)


def test_the_compiled_methods_are_the_python_ones() -> None:
    # the filter and its fall-back run compiled by numba (core/qp_kernels.py); the same
    # functions as Python give the same commands, statuses, active sets, conflicts and
    # slacks (the compiler changes the speed, not the result)
    from zcbf_assist.core.multi_barrier import FEASIBILITY_TOLERANCE
    from zcbf_assist.core.qp_kernels import active_set, least_violation
    rng = np.random.default_rng(11)
    for _ in range(200):
        k = int(rng.integers(0, 40))
        a, c = rng.normal(size=(k, 2)), rng.normal(size=k)
        args = (a, c, *rng.normal(size=2), 1.0, 0.25, -1.25, -1.0, 1.25, 1.0,
                FEASIBILITY_TOLERANCE)
        t0, t1, status, active, conflict = active_set.py_func(*args)
        c0, c1, c_status, c_active, c_conflict = active_set(*args)
        assert (c_status, c_active.tolist(), c_conflict) == (status, active.tolist(), conflict)
        assert abs(c0 - t0) <= 1e-12 and abs(c1 - t1) <= 1e-12
        relax, floor = np.abs(rng.normal(size=k)), np.minimum(c, 0.0)
        fall_back = (a, c, relax, floor, *args[2:], 64)
        python = least_violation.py_func(*fall_back)
        compiled = least_violation(*fall_back)
        assert (compiled[2], compiled[3].tolist(), compiled[4]) == \
            (python[2], python[3].tolist(), python[4])
        assert max(abs(compiled[m] - python[m]) for m in (0, 1, 5)) <= 1e-12


def _infeasible_problems(count: int, seed: int):
    """Yield (u_h, a, c, relax, floor, weights, lower, upper) with no command meeting a, c."""
    from zcbf_assist.core.multi_barrier import multi_barrier_filter
    rng = np.random.default_rng(seed)
    speed, turn = 1.25, 0.8
    weights = [1.0 / speed**2, 1.0 / turn**2]
    made = 0
    while made < count:
        k = int(rng.integers(1, 60))
        bearing = rng.uniform(-np.pi, np.pi, k)
        a = np.column_stack([-np.cos(bearing), rng.uniform(-0.6, 0.6, k)]) * \
            rng.uniform(0.2, 3.0, (k, 1))
        c = rng.normal(0.2, 0.5, k)
        if made % 7 == 0:
            a[0] = 0.0                           # a row nothing changes
        u_h = np.array([rng.uniform(-0.3, 1.25), rng.uniform(-0.8, 0.8)])
        lower, upper = [min(-0.4 if made % 2 else 0.0, u_h[0]), -turn], [speed, turn]
        if multi_barrier_filter(u_h, a, c, weights=weights, lower=lower, upper=upper).feasible:
            continue
        made += 1
        yield (u_h, a, c, np.hypot(a[:, 0] * speed, a[:, 1] * turn), np.minimum(c, 0.0),
               weights, lower, upper)


def test_the_fall_back_slack_is_the_optimum_of_its_linear_program() -> None:
    # issue 23 item 7: the least uniform relaxation is one exact problem, the LP
    # min s over (t, s): a_i t + s relax_i >= c_i, a_i t >= floor_i, the limits, s >= 0,
    # checked against HiGHS (scipy); the command is the QP's at that slack: it meets the
    # relaxed rows and every floor (the chair closes in on no hazard it cannot avoid)
    from scipy.optimize import linprog

    from zcbf_assist.core.multi_barrier import least_violation_filter
    for u_h, a, c, relax, floor, weights, lower, upper in _infeasible_problems(300, 2):
        result = least_violation_filter(u_h, a, c, relax, floor, weights=weights,
                                        lower=lower, upper=upper)
        k, can = len(c), relax > 0.0
        rows = np.vstack([-np.column_stack([a[can], relax[can]]),
                          -np.column_stack([a, np.zeros(k)])])
        lp = linprog([0.0, 0.0, 1.0], A_ub=rows, b_ub=np.concatenate([-c[can], -floor]),
                     bounds=[(lower[0], upper[0]), (lower[1], upper[1]), (0.0, None)],
                     method='highs')
        assert lp.status == 0
        assert not result.feasible
        assert result.slack == pytest.approx(lp.x[2], rel=1e-9, abs=1e-9)
        relaxed = np.where(can, np.maximum(c - result.slack * relax, floor), floor)
        assert np.all(a @ result.total >= relaxed - 1e-7)
        assert np.all(result.total >= np.array(lower) - 1e-9)
        assert np.all(result.total <= np.array(upper) + 1e-9)


def test_the_fall_back_refuses_bad_relaxations_by_name() -> None:
    from zcbf_assist.core.multi_barrier import least_violation_filter
    with pytest.raises(ParameterError, match='relax'):
        least_violation_filter([0.0, 0.0], [[1.0, 0.0]], [1.0], [-1.0], [0.0])
    with pytest.raises(ParameterError, match='floor'):
        least_violation_filter([0.0, 0.0], [[1.0, 0.0]], [1.0], [1.0], [2.0])
