# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""High-gain observer (4.69): exactness, agreement with the continuous solution, stability."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from zcbf_assist.core import HighGainObserver, ObserverGains, ParameterError
from zcbf_assist.core.observer import expm_2x2, observer_matrix


def _continuous(gains: ObserverGains, signal, z0, t_end: float, t_eval):
    """Solve eq. (4.69) in continuous time with a tight-tolerance adaptive solver."""
    a = gains.matrix
    b = np.array([gains.alpha1 / gains.epsilon, gains.alpha2 / gains.epsilon**2])
    sol = solve_ivp(lambda t, z: a @ z + b * signal(t), (0.0, t_end), z0, t_eval=t_eval,
                    rtol=1e-11, atol=1e-12, max_step=1e-3)
    return sol.y.T


@pytest.mark.parametrize('alpha1,alpha2,eps', [(3.0, 2.0, 0.5), (2.0, 1.0, 0.1),
                                               (1.0, 5.0, 0.3), (0.5, 0.1, 2.0)])
def test_closed_form_expm_matches_scipy(alpha1: float, alpha2: float, eps: float) -> None:
    """Real distinct, repeated and complex eigenvalues."""
    a = observer_matrix(alpha1, alpha2, eps)
    for dt in (0.0, 1e-4, 1.0 / 90.0, 0.1, 0.5, 3.0):
        np.testing.assert_allclose(expm_2x2(a, dt), expm(a * dt), rtol=1e-12, atol=1e-14)


def test_exact_for_a_measurement_held_between_samples() -> None:
    gains = ObserverGains(3.0, 2.0, 0.5)
    obs = HighGainObserver(gains)
    obs.reset(2.0, 0.0)
    rng = np.random.default_rng(0)
    held = rng.uniform(0.5, 3.0, 40)
    dts = rng.uniform(0.001, 0.3, 40)
    edges = np.concatenate([[0.0], np.cumsum(dts)])

    def signal(t: float) -> float:
        k = min(np.searchsorted(edges, t, side='right') - 1, len(held) - 1)
        return held[k]

    reference = _continuous(gains, signal, [2.0, 0.0], edges[-1], edges[1:])
    for k in range(40):
        obs.update(held[k], dts[k])
        np.testing.assert_allclose(obs.state, reference[k], atol=2e-6)


@pytest.mark.parametrize('signal,velocity', [
    (lambda t: 2.0 - 0.3 * t, lambda t: -0.3),
    (lambda t: 1.25 + 0.75 * np.cos(np.pi / 6 * t),
     lambda t: -0.75 * np.pi / 6 * np.sin(np.pi / 6 * t)),
])
def test_matches_continuous_solution_for_known_signals(signal, velocity) -> None:
    """At 90 Hz the sampled observer follows the continuous (4.69) to O(dt)."""
    gains = ObserverGains(3.0, 2.0, 0.5)
    dt = 1.0 / 90.0
    t = np.arange(1, 1800) * dt
    reference = _continuous(gains, signal, [signal(0.0), 0.0], t[-1], t)
    obs = HighGainObserver(gains)
    obs.reset(signal(0.0), 0.0)
    estimates = np.array([obs.update(signal(tk), dt) for tk in t])
    assert np.max(np.abs(estimates - reference)) < 0.02
    # and, after transients (tau = eps / 1 = 0.5 s), it estimates the velocity
    settled = t > 5.0
    lag_error = np.abs(estimates[settled, 1] - np.array([velocity(tk) for tk in t[settled]]))
    assert lag_error.max() < 0.15


def test_ramp_velocity_estimate_converges_exactly() -> None:
    """For x_o = v t the error dynamics have z2 = v as equilibrium."""
    obs = HighGainObserver(ObserverGains(3.0, 2.0, 0.5))
    obs.reset(0.0, 0.0)
    dt = 0.01
    for k in range(1, 3001):
        obs.update(-0.4 * k * dt, dt)
    assert obs.velocity == pytest.approx(-0.4, abs=1e-3)


@pytest.mark.parametrize('dt', [1e-3, 1.0 / 90.0, 0.05, 0.1, 0.25, 0.5])
def test_stable_for_every_sample_time_up_to_half_a_second(dt: float) -> None:
    for alpha1, alpha2, eps in [(3.0, 2.0, 0.5), (3.0, 2.0, 0.05), (0.2, 4.0, 0.1)]:
        gains = ObserverGains(alpha1, alpha2, eps)
        assert np.max(np.abs(np.linalg.eigvals(gains.transition(dt)))) < 1.0
        obs = HighGainObserver(gains)
        obs.reset(10.0, 5.0)
        for _ in range(int(60.0 / dt)):
            obs.update(1.0, dt)
        assert obs.position == pytest.approx(1.0, abs=1e-6)
        assert obs.velocity == pytest.approx(0.0, abs=1e-6)


def test_zero_dt_leaves_the_state_unchanged() -> None:
    obs = HighGainObserver()
    obs.reset(1.0, 0.2)
    np.testing.assert_allclose(obs.update(5.0, 0.0), [1.0, 0.2])


@pytest.mark.parametrize('kwargs,key', [
    ({'alpha1': 0.0}, 'alpha1'), ({'alpha1': -3.0}, 'alpha1'), ({'alpha2': 0.0}, 'alpha2'),
    ({'alpha2': float('inf')}, 'alpha2'), ({'epsilon': 0.0}, 'epsilon'),
    ({'epsilon': float('nan')}, 'epsilon'),
])
def test_gains_are_validated_with_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParameterError) as error:
        ObserverGains(**kwargs)
    assert error.value.name == key


def test_bad_updates_are_rejected_with_the_key() -> None:
    obs = HighGainObserver()
    with pytest.raises(ParameterError, match='dt'):
        obs.update(1.0, -0.1)
    with pytest.raises(ParameterError, match='measurement'):
        obs.update(float('nan'), 0.1)
    with pytest.raises(ParameterError):
        obs.reset(float('inf'))
