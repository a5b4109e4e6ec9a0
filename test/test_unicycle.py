# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The unicycle chair's per-hazard barriers and the two-input assist (issue 14 item 2)."""

import math

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.unicycle import TwoInputAssist, to_chair_frame, unicycle_step
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT, WheelchairAssist

pytestmark = pytest.mark.unit


@pytest.mark.parametrize('distance, obstacle_velocity, u_h_pct', [
    (1.2, 0.0, 40.0), (0.7, -0.2, 60.0), (0.45, 0.0, 20.0), (2.5, -0.5, 100.0),
    (0.9, 0.1, -30.0)])
def test_a_hazard_dead_ahead_is_the_1d_filter(distance, obstacle_velocity, u_h_pct) -> None:
    # the hazard on the forward axis, the rider not turning: v is (4.83)-(4.85) of the range
    # from the look-ahead point, and the turn rate is left alone
    chair = TwoInputAssist(max_reverse=1.25)
    one_d = WheelchairAssist(barrier=chair.barrier, alpha=chair.alpha, beta=chair.beta,
                             estimate_error_weight=chair.error_weight)
    result, found = chair.filter([[chair.lookahead + distance, 0.0]],
                                 [u_h_pct * WHILL_GAIN_MPS_PER_PCT, 0.0],
                                 [[obstacle_velocity, 0.0]])
    expected = one_d.evaluate_one(distance, obstacle_velocity, u_h_pct)
    assert result.feasible and found.h[0] == pytest.approx(float(expected.h))
    assert result.total[0] == pytest.approx(float(expected.total) * WHILL_GAIN_MPS_PER_PCT,
                                            abs=1e-12)
    assert result.total[1] == 0.0


@pytest.mark.parametrize('obstacle_velocity', [-0.4, -0.1, 0.0, 0.2])
def test_a_hazard_coming_at_the_chair_has_the_approach_gain(obstacle_velocity) -> None:
    # approach_alpha: the 1-D filter with eta1 0.5 for a hazard moving toward the chair, the
    # chair's own eta1 (2) for a still or receding one
    from zcbf_assist.core.class_k import QuadraticClassK

    chair = TwoInputAssist(alpha=QuadraticClassK(2.0), approach_alpha=QuadraticClassK(0.5),
                           max_reverse=1.25)
    gain = 0.5 if obstacle_velocity < 0.0 else 2.0
    one_d = WheelchairAssist(barrier=chair.barrier, alpha=QuadraticClassK(gain),
                             beta=chair.beta, estimate_error_weight=chair.error_weight)
    result, _ = chair.filter([[chair.lookahead + 0.8, 0.0]], [60 * WHILL_GAIN_MPS_PER_PCT, 0.0],
                             [[obstacle_velocity, 0.0]])
    expected = one_d.evaluate_one(0.8, obstacle_velocity, 60.0)
    assert result.total[0] == pytest.approx(float(expected.total) * WHILL_GAIN_MPS_PER_PCT,
                                            abs=1e-12)


def test_a_post_ahead_left_is_steered_away_from() -> None:
    # full forward at a post 0.55 m ahead of the look-ahead point, 0.25 m to its left, with
    # the docking weight: the minimal correction in joystick units also turns away (omega < 0)
    # and so keeps more speed than braking alone would
    chair = TwoInputAssist(error_weight=0.05)
    post = [[chair.lookahead + 0.55, 0.25]]
    result, _found = chair.filter(post, [1.25, 0.0])
    assert result.feasible and result.intervening
    assert result.total[1] < -0.03
    braked_only = TwoInputAssist(error_weight=0.05, max_turn_rate=1e-9).filter(post,
                                                                                [1.25, 0.0])[0]
    assert result.total[0] > braked_only.total[0] + 0.005


def test_turning_in_front_of_a_wall_is_left_to_the_rider() -> None:
    # a wall across the view 0.9 m and 0.5 m ahead of the look-ahead point: driving into it
    # is braked, turning on the spot is not (the point moves along the wall), and turning
    # while driving keeps the turn
    chair = TwoInputAssist(error_weight=0.05)
    y = np.linspace(-0.75, 0.75, 31)
    for distance in (0.9, 0.5):
        wall = np.column_stack([np.full_like(y, chair.lookahead + distance), y])
        assert chair.filter(wall, [0.8, 0.0])[0].total[0] < 0.8 - 0.5
        on_the_spot = chair.filter(wall, [0.0, 0.6])[0]
        assert on_the_spot.total[1] == pytest.approx(0.6, abs=1e-3)
        assert abs(on_the_spot.total[0]) < 2e-3
        assert chair.filter(wall, [0.3, 0.6])[0].total[1] > 0.55


def test_docked_at_a_wall_a_turn_on_the_spot_needs_no_retreat_with_a_held_command() -> None:
    # issue 27: the look-ahead point 0.45 m from a wall (h = 0.15 m, 0.12 m at the range's
    # lower bound), inside the ISCSf standoff band of the points beside the nearest: their
    # own conditions (command_hold 0) back the chair off to turn, while the nearest point
    # moves away in a turn on the spot. Relaxed toward the nearest point's condition over a
    # held command (WATCHDOG_HOLD / rate on the node: 15 ms) the turn goes through as asked.
    y = np.linspace(-1.0, 1.0, 401)
    per_point = TwoInputAssist(error_weight=0.05, lookahead=0.5)
    held = TwoInputAssist(error_weight=0.05, lookahead=0.5, command_hold=0.015)
    wall = np.column_stack([np.full_like(y, 0.5 + 0.45), y])
    for shrink in (0.0, 0.03):
        before = per_point.filter(wall, [0.0, 0.5], shrink=shrink)[0]
        assert before.total[0] < -0.05                           # the old retreat
        after = held.filter(wall, [0.0, 0.5], shrink=shrink)[0]
        assert after.feasible
        assert after.total == pytest.approx([0.0, 0.5], abs=1e-6)
    # driving into the wall is braked as before
    assert held.filter(wall, [0.8, 0.0])[0].total[0] < 0.1
    # a hazard inside the margin: no condition is relaxed (the retreat rows decide)
    inside = np.vstack([wall, [[0.5 + 0.2, 0.3]]])
    assert np.allclose(held.filter(inside, [0.0, 0.5])[0].total,
                       per_point.filter(inside, [0.0, 0.5])[0].total)


def test_at_a_still_wall_inside_the_standoff_the_chair_rests_instead_of_backing_off() -> None:
    # issue 23 item 3: the look-ahead point 0.39 m from a wall, h = 0.09 m (inside the ISCSf
    # standoff kappa/eta1 = 0.1 m): the conditions (4.83)-(4.85) ask for a reverse that
    # restores h; with rest_at_still (robust_range_bound on the node) the chair rests, as the
    # corridor mode does since issue 27, and a moving hazard still backs it off
    y = np.linspace(-1.0, 1.0, 401)
    wall = np.column_stack([np.full_like(y, 0.5 + 0.39), y])
    restore = TwoInputAssist(error_weight=0.05, lookahead=0.5, command_hold=0.015)
    rest = TwoInputAssist(error_weight=0.05, lookahead=0.5, command_hold=0.015,
                          rest_at_still=True)
    assert restore.filter(wall, [0.0, 0.0])[0].total[0] < -0.003        # the restore reverse
    result, found = rest.filter(wall, [0.0, 0.0])
    assert result.feasible and result.total == pytest.approx([0.0, 0.0], abs=1e-9)
    assert np.min(found.c) < 0.0 < np.max(found.c)                      # inside the standoff
    # the rider's reverse passes; forward is still braked to no approach at all
    assert rest.filter(wall, [-0.2, 0.0])[0].total[0] == pytest.approx(-0.2, abs=1e-9)
    assert rest.filter(wall, [0.8, 0.0])[0].total[0] <= 1e-9
    # a person closing in at 0.3 m/s: its own condition, the retreat
    person = np.array([[0.5 + 0.39, 0.0]])
    closing = rest.filter(person, [0.0, 0.0], np.array([[-0.3, 0.0]]), [0.25])[0]
    assert closing.total[0] < -0.2
    # inside the margin the retreat rows decide, rest or not
    inside = np.vstack([wall, [[0.5 + 0.25, 0.0]]])
    assert np.allclose(rest.filter(inside, [0.0, 0.0])[0].total,
                       restore.filter(inside, [0.0, 0.0])[0].total)
    assert rest.filter(inside, [0.0, 0.0])[0].total[0] < -0.01


def test_a_moving_hazard_keeps_its_own_condition_under_a_held_command() -> None:
    # a person's track closing in at 0.3 m/s just beyond a still post: relaxed toward the
    # post's condition it would lose the estimate's robustness (its kappa and velocity);
    # it keeps its own row, and the command meets it
    held = TwoInputAssist(error_weight=0.05, lookahead=0.5, command_hold=0.015)
    points = np.array([[1.2, 0.3], [1.3, 0.0]])                # still post, moving person
    velocities = np.array([[0.0, 0.0], [-0.3, 0.0]])
    kappa = np.array([0.05, 0.25])
    result, found = held.filter(points, [0.8, 0.0], velocities, kappa)
    person = int(np.flatnonzero(found.index == 1)[0])
    assert found.h[person] > np.min(found.h)                  # not the nearest
    assert found.a[person] @ result.total >= found.c[person] - 1e-9


@pytest.mark.parametrize('seed', range(6))
def test_a_held_command_keeps_the_nearest_barrier_condition_over_the_hold(seed) -> None:
    # the relaxed conditions' claim: held for dt <= command_hold, the command leaves every
    # point no nearer than h_min + dt c_min (the nearest point's ISCSf condition, discrete
    # time), up to the second-order terms of one step (the arc, the barrier's curvature)
    rng = np.random.default_rng(seed)
    tau = 0.015
    chair = TwoInputAssist(error_weight=0.05, lookahead=0.5, command_hold=tau)
    checked = 0
    for _ in range(200):
        points = rng.uniform([0.2, -1.2], [2.0, 1.2], size=(int(rng.integers(5, 60)), 2))
        points = points[np.hypot(points[:, 0] - 0.5, points[:, 1]) > 0.32]   # beyond the margin
        rider = rng.uniform([-0.4, -0.8], [1.25, 0.8])
        result, found = chair.filter(points, rider)
        if not result.feasible or found.inside.size or found.h.size == 0:
            continue
        nearest = int(np.argmin(found.h))
        h_min, c_min = found.h[nearest], found.c[nearest]
        v, omega = result.total
        for dt in (0.5 * tau, tau):
            pose = unicycle_step((0.0, 0.0, 0.0), v, omega, dt)
            moved = to_chair_frame(points, pose)
            after = chair.barrier.value(np.hypot(moved[:, 0] - chair.lookahead, moved[:, 1]))
            assert np.min(after) >= h_min + dt * c_min - 1e-3, (seed, rider, dt)
        checked += 1
    assert checked > 100


def test_inside_the_margin_the_look_ahead_point_moves_away() -> None:
    # campaign2d seed 0 case 17: hazard points inside the margin gave no row, the filter let
    # the rider's full speed through and the chair drove over a drop-off edge
    chair = TwoInputAssist()
    ahead = [[chair.lookahead + 0.2, 0.0]]                       # 0.2 m ahead: h < 0
    result, found = chair.filter(ahead, [0.87, 0.0])
    assert found.inside.tolist() == [0]
    assert -chair.max_reverse - 1e-9 <= result.total[0] <= -0.5 * 0.1 + 1e-9   # backs off
    left = [[chair.lookahead, 0.25]]                             # beside, to the left
    turned = chair.filter(left, [0.0, 0.5])[0]                  # the rider turns into it
    assert chair.lookahead * turned.total[1] <= -0.5 * 0.05 + 1e-9          # turned away
    # surrounded (ahead, behind, left, right): nothing moves away from all, reported
    ring = [[chair.lookahead + dx, dy] for dx, dy in ((0.2, 0), (-0.2, 0), (0, 0.2), (0, -0.2))]
    assert not chair.filter(ring, [0.5, 0.0])[0].feasible


def test_limits_and_the_margin_are_reported() -> None:
    chair = TwoInputAssist()
    result, found = chair.filter([[chair.lookahead + 0.2, 0.0]], [0.5, 2.0])   # inside 0.3 m
    assert found.inside.tolist() == [0] and found.a.shape == (0, 2)
    assert abs(result.total[1]) <= chair.max_turn_rate
    far = chair.filter([[30.0, 0.0]], [0.5, 0.0])[0]            # beyond the barrier's peak
    assert not far.intervening
    with pytest.raises(ParameterError, match='lookahead'):
        TwoInputAssist(lookahead=0.0)
    with pytest.raises(ParameterError, match='u_h'):
        chair.filter([[1.0, 0.0]], [np.nan, 0.0])


@pytest.mark.parametrize('point', [[1.4, 0.0], [1.1, 0.35], [0.9, -0.5]])
def test_a_shrunk_range_is_the_barrier_of_the_point_that_much_nearer(point) -> None:
    # the measurement-robust bound: h at r - s, the direction kept, is exactly the condition
    # of the point moved s toward the look-ahead point
    chair = TwoInputAssist()
    look = np.array([chair.lookahead, 0.0])
    offset = np.asarray(point) - look
    nearer = look + offset * (1.0 - 0.07 / np.hypot(*offset))
    shrunk, moved = chair.constraints([point], shrink=0.07), chair.constraints([nearer])
    np.testing.assert_allclose(shrunk.a, moved.a, rtol=1e-12)
    np.testing.assert_allclose(shrunk.c, moved.c, rtol=1e-12)
    assert shrunk.min_h == pytest.approx(moved.min_h, rel=1e-12)
    # 0.07 m inside the margin once the point is 0.07 m beyond it: the retreat row acts
    at_margin = look + offset / np.hypot(*offset) * (chair.barrier.margin + 0.05)
    assert chair.constraints([at_margin], shrink=0.07).inside.tolist() == [0]
    with pytest.raises(ParameterError, match='shrink'):
        chair.constraints([point], shrink=-0.01)


def test_with_no_command_meeting_every_condition_the_chair_closes_in_on_nothing() -> None:
    chair = TwoInputAssist()
    look = chair.lookahead
    # surrounded by still hazards inside the margin: every move closes in on one: stand still
    ring = [[look + dx, dy] for dx, dy in ((0.2, 0), (-0.2, 0), (0, 0.2), (0, -0.2))]
    result = chair.filter(ring, [0.5, 0.3])[0]
    assert not result.feasible
    np.testing.assert_allclose(result.total, [0.0, 0.0], atol=1e-9)
    # a hazard 0.1 m inside the margin closing in at 0.5 m/s, faster than the chair may
    # reverse (0.4 m/s): no command keeps its condition; the fall-back backs off at the
    # reverse limit (a stop would wait for it), and a wall to the left is not turned into
    ahead = [[look + 0.2, 0.0], [look, 0.45]]
    moving = [[-0.5, 0.0], [0.0, 0.0]]
    result = chair.filter(ahead, [0.8, 0.0], moving)[0]
    assert not result.feasible
    assert result.total[0] == pytest.approx(-chair.max_reverse, abs=1e-4)
    assert result.total[1] <= 1e-9


def test_the_travel_to_the_margin_is_where_the_disc_first_touches_a_point() -> None:
    from zcbf_assist.core.unicycle import travel_to_margin
    lookahead, margin = 0.5, 0.3
    assert travel_to_margin(np.zeros((0, 2)), lookahead, margin) == math.inf
    # dead ahead 2 m from the look-ahead point: 2 - 0.3; 0.18 m aside: 2 - sqrt(0.09 - 0.0324)
    assert travel_to_margin([[2.5, 0.0]], lookahead, margin) == pytest.approx(1.7)
    assert travel_to_margin([[2.5, -0.18]], lookahead, margin) == pytest.approx(1.76)
    # beside the travel line (0.31 m), behind the look-ahead point, or the nearer of two
    assert travel_to_margin([[2.5, 0.31], [0.4, 0.0]], lookahead, margin) == math.inf
    assert travel_to_margin([[2.5, 0.0], [1.0, 0.1]], lookahead, margin) == pytest.approx(
        0.5 - math.sqrt(0.08))
    # already inside the disc, ahead: negative (the fall-back must back off)
    assert travel_to_margin([[0.6, 0.0]], lookahead, margin) == pytest.approx(-0.2)
    # the straight path: at that travel the disc touches the point, before it, it does not
    travelled = travel_to_margin([[2.5, -0.18]], lookahead, margin)
    assert math.hypot(2.5 - (lookahead + travelled), 0.18) == pytest.approx(margin)


def test_the_approach_gain_is_at_most_eta1() -> None:
    # a hazard coming at the chair is never met more loosely than a still one: an eta1 set
    # below the default approach_eta1 (1 /s) caps it, rather than refusing a params file that
    # sets eta1 alone (the campaign draws eta1 from 0.3 /s)
    from zcbf_assist.core.assist_params import AssistParams

    slow = AssistParams(mode='scan', eta1=0.5).two_input_assist()
    assert slow.approach_alpha is not None and slow.approach_alpha.eta1 == 0.5
    fast = AssistParams(mode='scan', eta1=2.0, approach_eta1=1.0).two_input_assist()
    assert fast.approach_alpha is not None and fast.approach_alpha.eta1 == 1.0
