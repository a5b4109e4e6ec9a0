# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Input floods are bounded (issue 24): scan bins, remembered points, tracks, joystick steps.

A 20k-bin LaserScan after one that left 11k points in memory stalled the scan mode for over
300 s (a points x bins matrix, and every cluster paired with every track in Python); each is
now bounded, and what the bound keeps is checked here against the unbounded answer.
"""

import math

import numpy as np
import pytest

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.hazard_memory import MAX_REMEMBERED_POINTS, HazardMemory, nearest_index
from zcbf_assist.core.logic import MAX_SCAN_BINS, AssistLogic, decimate_scan
from zcbf_assist.core.tracks import MAX_TRACKS, HazardTracker, nearest_of_clusters


def test_nearest_index_is_the_brute_force_nearest() -> None:
    rng = np.random.default_rng(4)
    values = rng.uniform(-3.0, 3.0, 500)           # any order
    queries = rng.uniform(-3.5, 3.5, 2000)
    brute = np.abs(queries[:, None] - values[None, :]).argmin(axis=1)
    assert np.array_equal(values[nearest_index(values, queries)], values[brute])


def test_a_decimated_scan_keeps_each_groups_nearest_hazard_at_its_bearing() -> None:
    bearings = np.linspace(-1.0, 1.0, 12)
    ranges = np.array([3.0, 2.0, np.inf, np.nan, np.inf, np.inf,
                       -np.inf, 1.0, 2.5, 1.5, np.nan, 0.9])
    near = np.array([0.5, 0.7, 0.6, 0.9, 0.4, 0.4, 0.3, 0.3, 0.8, 0.2, 0.2, 0.2])
    b, r, n = decimate_scan(bearings, ranges, near, 4)       # groups of 3
    assert r[0] == 2.0 and np.isnan(r[1]) and list(r[2:]) == [-np.inf, 0.9]   # NaN: no data
    assert list(b) == [bearings[1], bearings[3], bearings[6], bearings[11]]
    assert list(n) == [0.7, 0.9, 0.8, 0.2]                    # the largest near: clears less


def test_a_20k_bin_scan_is_taken_as_at_most_max_scan_bins_nearest_hazards() -> None:
    logic = AssistLogic(AssistParams(mode='scan'))
    logic.on_pose(0.0, 0.0, 0.0, 0.0)
    bearings = np.linspace(-math.pi, math.pi, 20_000, endpoint=False)
    ranges = np.full(20_000, 3.0)
    ranges[12_345] = 0.8                                      # one near post
    assert logic.on_scan(0.0, bearings, ranges, 0.2, 4.0, 0.5, 0.0, 0.0) == ''
    assert logic.scan_bins_decimated == 1
    fresh = logic.scan.memory.fresh
    assert len(fresh) <= MAX_SCAN_BINS
    camera = np.array([logic.params.camera_ahead, 0.0])
    distance = np.hypot(*((fresh - camera).T))
    assert distance.min() == pytest.approx(0.8)               # the post is kept, exactly


def test_the_memory_keeps_at_most_its_cap_the_nearest_first() -> None:
    memory = HazardMemory(keep_s=100.0)
    rng = np.random.default_rng(1)
    for k in range(6):                                        # 6 scans of new far places
        bearings = np.linspace(-0.7, 0.7, 1500)
        memory.add_scan(float(k), (10.0 * k, 0.0, math.pi * (k % 2)), bearings,
                        rng.uniform(1.0, 3.9, 1500), 0.2, 4.0)
    assert len(memory._points) == MAX_REMEMBERED_POINTS
    assert memory.dropped > 0
    camera = np.array([50.0, 0.0])
    kept = np.hypot(*((memory._points - camera).T))
    fresh = np.hypot(*((memory.fresh - camera).T))
    assert fresh.max() <= kept.max() + 1e-9                   # the newest scan is all kept


def test_the_tracker_pairs_only_the_nearest_clusters_with_a_bounded_cost() -> None:
    tracker = HazardTracker()
    angle = np.linspace(-math.pi, math.pi, 5000, endpoint=False)
    radius = np.where(np.arange(5000) % 2 == 0, 1.0, 3.5)    # 5000 one-point clusters
    points = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    for k in range(3):
        tracker.update(0.05 * k, points, (0.0, 0.0))
    # every new track comes from the MAX_TRACKS nearest clusters (1.0 m), none from 3.5 m
    assert 0 < len(tracker.tracks) <= 3 * MAX_TRACKS
    assert all(np.hypot(*track.state[:, 0]) == pytest.approx(1.0) for track in tracker.tracks)


def test_nearest_of_clusters_is_each_clusters_nearest_point() -> None:
    points = np.array([[1.0, 0.0], [1.0, 0.1], [0.9, 0.15],     # one cluster
                       [3.0, 2.0], [3.0, 2.1]])                 # another
    nearest = nearest_of_clusters(points, np.array([0.0, 0.0]))
    assert nearest.tolist() == [[0.9, 0.15], [3.0, 2.0]]


def test_a_joystick_flood_steps_at_most_every_joy_step_min_s_and_is_named() -> None:
    from zcbf_assist.core.logic import JOY_FLOOD_HZ, JOY_STEP_MIN_S

    logic = AssistLogic(AssistParams())
    steps, t = 0, 0.0
    for _ in range(5500):                                      # 5 kHz for 1.1 s
        logic.on_joy(t, [0.0, 0.4], [])
        if logic.joy_step_due(t):
            logic.step(t)
            steps += 1
        t += 0.0002
    logic.on_joy(t, [0.0, 0.4], [])
    assert steps <= 1.1 / JOY_STEP_MIN_S + 1
    assert logic.joy_rate.hz > JOY_FLOOD_HZ
    # a 50 Hz joystick steps on every message
    logic = AssistLogic(AssistParams())
    due = []
    for k in range(100):
        logic.on_joy(0.02 * k, [0.0, 0.4], [])
        due.append(logic.joy_step_due(0.02 * k))
        logic.step(0.02 * k)
    assert all(due) and logic.joy_rate.hz == pytest.approx(50.0, rel=0.05)
