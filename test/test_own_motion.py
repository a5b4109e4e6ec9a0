# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The observer's chair coordinate is what the chair's own motion closed on the hazard.

A still hazard must read still (z2 -> 0) whatever way the chair drives or turns: along any
heading of the odometry frame, and when a turn on the spot swings the hazard's nearest points
toward the chair or slides them out of the corridor (core/own_motion.py, issue 27).
"""

import math

import numpy as np
import pytest

from zcbf_assist.core.observer_logic import ObserverLogic
from zcbf_assist.core.own_motion import (
    StillWorldClosing,
    TravelAlongHeading,
    corridor_statistic,
    to_floor,
)

RATE_HZ = 50.0


def _drive(heading: float, speed: float, wall: float, seconds: float,
           omega: float = 0.0, lateral: float = 0.0) -> list[float]:
    """Return z2 [m/s] of ObserverLogic for a chair before a still hazard.

    The chair starts at (3, -2) heading `heading`, drives at `speed` and turns at `omega`;
    the range is the still point's forward distance: wall - travel for a hazard straight
    ahead, or the still point at lateral offset `lateral` [m, left] swung by the turn.
    """
    logic = ObserverLogic()
    estimates = []
    x0, y0 = 3.0, -2.0
    for k in range(int(seconds * RATE_HZ)):
        t = k / RATE_HZ
        theta = heading + omega * t
        travel = speed * t
        x = x0 + travel * math.cos(heading)
        y = y0 + travel * math.sin(heading)
        assert logic.on_odom(t, x, speed, y, theta, omega) == ''
        # the still point in the chair's frame: forward = (wall - travel) cos(turn) + lateral
        # sin(turn) about the axle (the turn is omega t from the start)
        turn = omega * t
        forward = (wall - travel) * math.cos(turn) + lateral * math.sin(turn)
        estimate = logic.on_range(t, forward, t)
        assert estimate is not None
        estimates.append(estimate.velocity)
    return estimates


@pytest.mark.parametrize('heading_deg', [0.0, 90.0, -135.0, 180.0])
def test_a_still_wall_reads_still_along_any_heading_of_the_odometry_frame(heading_deg) -> None:
    # before: the observer took the odometry pose's x as the chair's travel; heading 90 deg it
    # read the wall closing at the chair's 0.5 m/s (z2 -> -0.5)
    z2 = _drive(math.radians(heading_deg), 0.5, 4.0, 3.0)
    assert max(abs(v) for v in z2[-50:]) < 1e-6


def test_a_wall_the_chair_reverses_from_reads_still() -> None:
    z2 = _drive(math.radians(60.0), -0.3, 1.0, 2.0)
    assert max(abs(v) for v in z2[-50:]) < 1e-6


HALF_WIDTH = 0.40                  # DepthParams().corridor_half_width
VIEW_TAN = math.tan(math.radians(43.5))


def _wall_frames(turn_rate: float, seconds: float, reverse: float = 0.0):
    """Yield (pose, forward, right, range) of a camera turning on the spot before a wall.

    The wall x = 1.0 m (odometry), the camera at the origin turning at turn_rate [rad/s] and
    backing off at reverse [m/s]; the points are the wall's in view (every 5 mm), the range
    the corridor statistic of what the camera sees (as depth_node's range of the frame).
    """
    wall = np.stack([np.full(1201, 1.0), np.linspace(-3.0, 3.0, 1201)], axis=1)
    for k in range(int(seconds * 30.0)):
        t = k / 30.0
        heading = turn_rate * t
        pose = (-reverse * t * math.cos(heading), -reverse * t * math.sin(heading), heading)
        forward, right = to_floor(pose, wall)
        seen = (forward > 0.0) & (np.abs(right) <= forward * VIEW_TAN)
        yield pose, forward[seen], right[seen], corridor_statistic(
            forward[seen], right[seen], HALF_WIDTH, VIEW_TAN)


@pytest.mark.parametrize('reverse', [0.0, 0.1])
def test_a_turn_before_a_still_wall_reads_still_in_the_still_world_coordinate(reverse) -> None:
    # turning left at 0.5 rad/s: the corridor's right edge meets the wall nearer first, then
    # the wall slides out of the view's corner: the range dips and grows again; range +
    # coordinate (the observer's x_o) stays within 1 cm where odometry's travel alone does
    # not (it reads the dip as an obstacle walking up and the growth as one leaving)
    still = StillWorldClosing()
    travel = TravelAlongHeading()
    ranges, x_o, x_o_travel = [], [], []
    for pose, forward, right, value in _wall_frames(0.5, 1.2, reverse):
        coordinate = still.update(pose, 0, forward, right, HALF_WIDTH, VIEW_TAN)
        along = travel.add(*pose)
        if math.isfinite(coordinate) and math.isfinite(value):
            ranges.append(value)
            x_o.append(value + coordinate)
            x_o_travel.append(value + along)
    assert len(ranges) > 30
    assert max(ranges) - min(ranges) > 0.03                 # the range does change
    assert max(x_o) - min(x_o) < 0.01
    assert max(x_o_travel) - min(x_o_travel) > 0.03


def test_the_still_world_coordinate_of_a_chair_at_rest_does_not_move() -> None:
    still = StillWorldClosing()
    rng = np.random.default_rng(3)
    forward, right = rng.uniform(0.3, 3.0, 500), rng.uniform(-1.0, 1.0, 500)
    values = [still.update((2.0, 1.0, 0.7), 0, forward, right, HALF_WIDTH) for _ in range(5)]
    assert math.isnan(values[0]) and max(abs(v) for v in values[1:]) < 1e-12


def test_without_odometry_or_across_an_epoch_there_is_no_coordinate() -> None:
    still = StillWorldClosing()
    forward, right = np.linspace(0.5, 2.0, 50), np.zeros(50)
    assert math.isnan(still.update((0.0, 0.0, 0.0), 0, forward, right, HALF_WIDTH))
    assert still.update((0.1, 0.0, 0.0), 0, forward, right, HALF_WIDTH) == pytest.approx(0.1)
    assert math.isnan(still.update(None, 0, forward, right, HALF_WIDTH))
    assert math.isnan(still.update((0.2, 0.0, 0.0), 0, forward, right, HALF_WIDTH))
    assert math.isnan(still.update((0.3, 0.0, 0.0), 1, forward, right, HALF_WIDTH))
    assert still.update((0.4, 0.0, 0.0), 1, forward, right, HALF_WIDTH) == pytest.approx(0.2)


def test_with_no_hazard_in_the_corridor_the_coordinate_is_the_travel() -> None:
    still = StillWorldClosing()
    far_side = (np.array([1.0, 1.2]), np.array([2.0, 2.0]))          # beside the corridor
    still.update((0.0, 0.0, 0.5), 0, *far_side, HALF_WIDTH)
    moved = (0.3 * math.cos(0.5), 0.3 * math.sin(0.5), 0.5)
    assert still.update(moved, 0, *far_side, HALF_WIDTH) == pytest.approx(0.3)


def test_the_observer_takes_depth_nodes_coordinate_between_two_frames_that_carry_it() -> None:
    # a turn on the spot before the wall: odometry alone reads the dip as an approach
    results = {}
    for use_depth in (False, True):
        logic, still = ObserverLogic(), StillWorldClosing()
        estimates = []
        for pose, forward, right, value in _wall_frames(0.5, 1.2):
            t = len(estimates) / 30.0
            logic.on_odom(t, pose[0], 0.0, pose[1], pose[2], 0.5)
            coordinate = still.update(pose, 0, forward, right, HALF_WIDTH, VIEW_TAN)
            if use_depth:
                logic.on_own(t, coordinate)
            estimate = logic.on_range(t, value, t)
            estimates.append(estimate.velocity if estimate is not None else math.nan)
        results[use_depth] = estimates
    assert min(results[False]) < -0.03 or max(results[False]) > 0.03
    assert max(abs(v) for v in results[True]) < 0.01
    # a frame without a coordinate (NaN) breaks the chain: odometry's travel for it
    logic = ObserverLogic()
    logic.on_odom(0.0, 0.0, 0.0)
    logic.on_own(0.0, 5.0)
    logic.on_range(0.0, 1.0, 0.0)
    logic.on_own(1 / 30, math.nan)
    logic.on_own(2 / 30, 9.0)
    logic.on_odom(2 / 30, 0.0, 0.0)
    logic.on_range(2 / 30, 1.0, 2 / 30)
    assert logic.own_offset == 0.0
