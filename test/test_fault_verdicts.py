# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""How `zcbf-assist faults` judges a window (eval/faults.py judge), issue 26."""

from zcbf_assist.eval.faults import NORMAL_PCT, SAFE_PCT, judge

STEADY = [(0.1 * k, NORMAL_PCT) for k in range(20)]
#: the fail-safe ramp a stalled assist goes through (down from normal, never above it)
RAMPED = [(0.1 * k, max(NORMAL_PCT - 5.0 * k, 0.0)) for k in range(20)]


def test_a_steady_window_is_steady() -> None:
    assert judge('steady', STEADY, [], 0.0) == (0.0, False)


def test_a_command_that_moved_without_a_load_symptom_is_not_steady() -> None:
    # stress run 2 of 10 (a machine loaded beyond its two busy processes) failed here; the
    # verdict must still fail when nothing but the fault explains the change
    assert judge('steady', RAMPED, [], 0.0)[0] is None
    reset = ['zcbf_assist: observer_node: obstacle appeared: re-initialised',
             'zcbf_assist: assist_node: fail-safe: range silent longer than sensor_timeout']
    assert judge('steady', RAMPED, reset, 0.0)[0] is None       # the parameter set's doing


def test_a_fail_safe_the_load_triggered_is_the_chairs_answer_not_the_faults() -> None:
    stalled = ['zcbf_assist: assist_node: fail-safe: range silent longer than sensor_timeout',
               'zcbf_assist: observer_node: range came back after a gap: re-initialised']
    assert judge('steady', RAMPED, stalled, 0.0) == (0.0, True)
    above = [*RAMPED, (2.0, NORMAL_PCT + 5.0)]
    assert judge('steady', above, stalled, 0.0)[0] is None      # never more forward


def test_stop_is_timed_from_the_fault_to_the_last_unsafe_command() -> None:
    window = [(1.0, NORMAL_PCT), (1.2, 10.0), (1.4, SAFE_PCT), (1.6, 0.0)]
    safe, _ = judge('stop', window, [], 1.0)
    assert abs(safe - 0.4) < 1e-9
    assert judge('stop', [(1.0, NORMAL_PCT)], [], 1.0)[0] is None
