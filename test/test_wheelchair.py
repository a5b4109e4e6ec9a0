# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""WHILL model (4.76), barrier (4.79) and the assist controller (4.83)-(4.85)."""

import numpy as np
import pytest

from zcbf_assist.core import (
    AssistStatus,
    ParameterError,
    QuadraticClassK,
    ReciprocalBeta,
    WheelchairAssist,
    WheelchairBarrier,
    percent_to_velocity,
    velocity_to_percent,
    whill_step,
)

RNG = np.random.default_rng(7)


def test_model_gain_is_one_eightieth_and_saturates_at_100_percent() -> None:
    assert percent_to_velocity(10.0) == pytest.approx(0.125)
    assert velocity_to_percent(0.125) == pytest.approx(10.0)
    assert whill_step(0.0, 250.0, 1.0) == pytest.approx(1.25)
    assert whill_step(1.0, -250.0, 0.5) == pytest.approx(1.0 - 0.625)


def test_simplified_assist_is_literally_eqs_4_83_to_4_85() -> None:
    eta1, eta2, gamma = 0.5, 0.2, 1e-4
    assist = WheelchairAssist(WheelchairBarrier(simplified=True), QuadraticClassK(eta1, eta2),
                              ReciprocalBeta(gamma), input_limit=1e9)
    r = RNG.uniform(0.31, 4.0, 5000)
    v = RNG.normal(0.0, 0.5, 5000)
    u_h = RNG.uniform(-100.0, 100.0, 5000)
    out = assist.evaluate(r, v, u_h)
    h = r - 0.3
    i_val = -u_h / 80.0 + v                                        # (4.84)
    j_val = -eta1 * h - eta2 * h**2 + gamma / h + 0.25              # (4.85)
    u = np.where(i_val < j_val, 80.0 * (i_val - j_val), 0.0)       # (4.83)
    np.testing.assert_allclose(out.u_filter, u, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out.I, i_val, rtol=1e-12)
    np.testing.assert_allclose(out.J, j_val, rtol=1e-12)


def test_exact_barrier_derivative_matches_finite_differences() -> None:
    barrier = WheelchairBarrier(curvature=0.05)
    r = np.linspace(0.0, 9.0, 400)
    step = 1e-6
    numeric = (barrier.value(r + step) - barrier.value(r - step)) / (2 * step)
    np.testing.assert_allclose(barrier.range_gradient(r), numeric, rtol=1e-7, atol=1e-9)
    assert barrier.range_gradient(barrier.peak_range) == pytest.approx(0.0, abs=1e-12)


def test_exact_barrier_is_4_79() -> None:
    barrier = WheelchairBarrier(margin=0.3, curvature=0.01)
    x, x_o = 0.4, 2.1
    assert barrier.value(x_o - x) == pytest.approx((x_o - x - 0.3) / (1 + 0.01 * (x - x_o)**2))


def test_total_input_saturated_and_reported() -> None:
    assist = WheelchairAssist()
    out = assist.evaluate(0.31, -1.5, 100.0)
    assert out.total == -100.0 and bool(out.saturated)
    assert out.status == AssistStatus.OK


def test_outside_safe_set_commands_full_retreat() -> None:
    out = WheelchairAssist().evaluate([0.3, 0.1, -0.2], 0.0, 50.0)
    np.testing.assert_array_equal(out.total, -100.0)
    np.testing.assert_array_equal(out.status, AssistStatus.OUTSIDE_SAFE_SET)


def test_nothing_in_view_passes_the_joystick_through() -> None:
    out = WheelchairAssist().evaluate([np.inf, 50.0], 0.0, 40.0)
    np.testing.assert_array_equal(out.total, 40.0)
    np.testing.assert_array_equal(out.status, AssistStatus.NO_OBSTACLE)


@pytest.mark.parametrize('r,v,u_h', [(np.nan, 0.0, 50.0), (1.0, np.nan, 50.0),
                                     (1.0, np.inf, 50.0), (1.0, 0.0, np.nan),
                                     (1.0, 0.0, -np.inf)])
def test_bad_inputs_never_command_forward(r: float, v: float, u_h: float) -> None:
    out = WheelchairAssist().evaluate(r, v, u_h)
    assert out.status == AssistStatus.INVALID_INPUT
    assert float(out.total) <= 0.0 and np.isfinite(out.total)


def test_reversing_is_allowed_on_bad_data() -> None:
    out = WheelchairAssist().evaluate(np.nan, 0.0, -30.0)
    assert float(out.total) == -30.0


def test_assist_only_brakes_inside_the_barrier_peak() -> None:
    """U <= 0 wherever dh/dr > 0: the assist never pushes the chair toward the obstacle."""
    assist = WheelchairAssist()
    r = RNG.uniform(0.31, assist.barrier.peak_range - 1e-6, 20000)
    out = assist.evaluate(r, RNG.normal(0, 1, r.size), RNG.uniform(-100, 100, r.size))
    assert np.all(out.u_filter <= 0.0)


def test_barrier_parameters_validated() -> None:
    with pytest.raises(ParameterError, match='curvature'):
        WheelchairBarrier(curvature=0.0)
    with pytest.raises(ParameterError, match='margin'):
        WheelchairBarrier(margin=-0.1)
    with pytest.raises(ParameterError, match='input_limit'):
        WheelchairAssist(input_limit=0.0)


@pytest.mark.parametrize('simplified', [False, True])
def test_one_state_path_equals_the_batch_path(simplified: bool) -> None:
    assist = WheelchairAssist(WheelchairBarrier(simplified=simplified),
                              QuadraticClassK(0.5, 0.3), ReciprocalBeta(1e-4))
    r = np.concatenate([RNG.uniform(-0.5, 12.0, 3000),
                        [np.inf, -np.inf, np.nan, 0.3, 0.30001, assist.barrier.peak_range]])
    v = np.concatenate([RNG.normal(0, 1, 3000), [0.0, 0.0, 0.0, np.nan, np.inf, 0.0]])
    u_h = np.concatenate([RNG.uniform(-120, 120, 3000), [50.0, 50.0, -20.0, 10.0, 10.0, 150.0]])
    batch = assist.evaluate(r, v, u_h)
    for k in range(r.size):
        one = assist.evaluate_one(r[k], v[k], u_h[k])
        assert one.status == batch.status[k], k
        for name in ('u', 'u_filter', 'u_h', 'total', 'I', 'J'):
            np.testing.assert_allclose(getattr(one, name), getattr(batch, name)[k], rtol=1e-12,
                                       atol=1e-12, equal_nan=True, err_msg=f'{name} at {k}')
        if one.status != AssistStatus.INVALID_INPUT:
            np.testing.assert_allclose(one.h, batch.h[k], rtol=1e-12, equal_nan=True)
        assert bool(one.intervening) == bool(batch.intervening[k])
        assert bool(one.saturated) == bool(batch.saturated[k])
