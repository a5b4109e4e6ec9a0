# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The footprint barrier (issue 23 item 2): distances against the rectangle's analytic ones."""

import math

import numpy as np
import pytest

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.footprint import WHILL_FOOTPRINT, Footprint
from zcbf_assist.core.unicycle import TwoInputAssist, unicycle_step

pytestmark = pytest.mark.unit

WHILL = Footprint.parse(WHILL_FOOTPRINT)
FRONT, REAR, HALF = 0.7925, -0.1925, 0.277


def _rectangle_distance(x: float, y: float) -> float:
    """Return the signed distance to the axis-aligned WHILL rectangle, case by case."""
    dx = max(REAR - x, 0.0, x - FRONT)
    dy = max(-HALF - y, 0.0, y - HALF)
    if dx > 0.0 or dy > 0.0:
        return math.hypot(dx, dy)
    return -min(FRONT - x, x - REAR, HALF - y, y + HALF)


def test_the_default_is_the_whill_model_cr_outline() -> None:
    # 0.985 m x 0.554 m, the drive axle 0.3 m behind the body's centre (module docstring)
    corners = WHILL.corners
    assert np.ptp(corners[:, 0]) == pytest.approx(0.985)
    assert np.ptp(corners[:, 1]) == pytest.approx(0.554)
    assert corners[:, 0].mean() == pytest.approx(0.3)
    assert WHILL.front == pytest.approx(FRONT)


def test_the_signed_distance_is_the_rectangles_everywhere() -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform([-1.5, -1.5], [2.0, 1.5], (2000, 2))
    found = WHILL.distance(points)
    expected = [_rectangle_distance(x, y) for x, y in points]
    np.testing.assert_allclose(found.distance, expected, atol=1e-12)
    # q = p + d n: the witness is on the boundary, the normal a unit vector
    np.testing.assert_allclose(points, found.witness + found.distance[:, None] * found.normal,
                               atol=1e-9)
    np.testing.assert_allclose(np.hypot(*found.normal.T), 1.0, atol=1e-12)


def test_the_rows_are_the_distances_rate_under_the_chairs_motion() -> None:
    # dd/dt = -n_x v + arm omega for a still world point, against a finite difference of the
    # distance after a short unicycle step (points outside the body)
    rng = np.random.default_rng(5)
    points = rng.uniform([-1.5, -1.5], [2.0, 1.5], (600, 2))
    points = points[WHILL.distance(points).distance > 0.02]
    found = WHILL.distance(points)
    dt = 1e-6
    for v, omega in ((0.8, 0.0), (0.0, 0.6), (-0.3, -0.5), (0.5, 0.4)):
        x, y, theta = unicycle_step((0.0, 0.0, 0.0), v, omega, dt)
        c, s = math.cos(theta), math.sin(theta)
        rel = points - [x, y]
        moved = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]])
        rate = (WHILL.distance(moved).distance - found.distance) / dt
        np.testing.assert_allclose(rate, -found.normal[:, 0] * v + found.arm * omega,
                                   atol=1e-4)


def test_the_straight_travel_is_where_the_inflated_body_first_meets_a_point() -> None:
    clearance = 0.1
    # dead ahead: the front edge; a point beside the body's lateral extent is never met
    assert WHILL.travel([[1.5, 0.1]], clearance) == pytest.approx(1.5 - FRONT - clearance)
    assert WHILL.travel([[1.5, HALF]], clearance) == pytest.approx(1.5 - FRONT - clearance)
    assert WHILL.travel([[1.5, HALF + 0.05]], clearance) == math.inf
    assert WHILL.travel([[-1.0, 0.0]], clearance) == math.inf            # behind
    # within the clearance ahead: how far inside (the command limit's retreat)
    assert WHILL.travel([[FRONT + 0.04, 0.0]], clearance) == pytest.approx(-0.06)
    assert WHILL.travel(np.zeros((0, 2)), clearance) == math.inf
    # a convex non-rectangle (a pointed front): the travel against a brute-force sweep
    nose = Footprint([[0.9, 0.0], [0.5, 0.3], [-0.2, 0.3], [-0.2, -0.3], [0.5, -0.3]])
    for q in ([1.6, 0.0], [1.4, 0.2], [1.2, -0.29]):
        s = np.linspace(0.0, 1.0, 100001)
        shifted = np.column_stack([q[0] - s, np.full_like(s, q[1])])
        first = s[np.argmax(nose.distance(shifted).distance <= clearance)]
        assert nose.travel([q], clearance) == pytest.approx(first, abs=2e-5)
        assert nose.travel([q], clearance) <= first + 1e-9           # never beyond it


@pytest.mark.parametrize('text, problem', [
    ('[[0, 0], [1, 0]]', 'at least 3 corners'),
    ('wide', 'Expecting value'),
    ('[[1, 1], [2, 1], [2, 2], [1, 2]]', 'must contain base_link'),
    ('[[0.5, 0.5], [-0.5, 0.5], [0, 0.1], [-0.5, -0.5], [0.5, -0.5]]', 'must be convex'),
    ('[[0.5, 0.5], [0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]]', 'repeated corners'),
    ('[[0, 0], [1, 0], [2, 0]]', 'not a body'),
    ('[[0.5, "x"], [-0.5, 0.5], [-0.5, -0.5]]', 'must be a convex polygon'),
])
def test_a_bad_footprint_is_refused_naming_the_parameter(text, problem) -> None:
    with pytest.raises(ParameterError, match=problem) as refused:
        AssistParams(mode='scan', footprint=text)
    assert refused.value.name == 'footprint'


def test_either_winding_is_the_same_body() -> None:
    clockwise = Footprint(WHILL.corners[::-1])
    points = np.array([[1.2, 0.4], [0.0, 0.1], [-0.5, -0.6]])
    np.testing.assert_allclose(clockwise.distance(points).distance,
                               WHILL.distance(points).distance)


def _memory_turn(assist: TwoInputAssist, post: tuple[float, float], omega: float,
                 seconds: float) -> float:
    """Turn on the spot beside a remembered post; return the body's least distance to it."""
    pose, least = (0.0, 0.0, 0.0), math.inf
    for _ in range(int(seconds / 0.01)):
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rel = np.array(post) - pose[:2]
        q = [[c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]]]
        least = min(least, float(WHILL.distance(q).distance[0]))
        result, _ = assist.filter(q, [0.0, omega])
        pose = unicycle_step(pose, float(result.total[0]), float(result.total[1]), 0.01)
    return least


def test_a_turn_on_the_spot_keeps_the_body_off_a_post_beside_its_rear() -> None:
    # a post 0.041 m beside the body's left side, near the axle: turning right on the spot
    # swings the rear left corner (0.337 m from the axle) through it. The look-ahead point's
    # barrier lets the corner through the post (the turn moves the camera away from it); the
    # footprint's keeps the body beyond its margin
    params = AssistParams(mode='scan', footprint=WHILL_FOOTPRINT, footprint_clearance=0.03)
    post = (-0.05, HALF + 0.041)
    point = _memory_turn(AssistParams(mode='scan', footprint='point').two_input_assist(), post,
                         -0.6, 4.0)
    body = _memory_turn(params.two_input_assist(), post, -0.6, 4.0)
    assert point <= 0.0                                     # the corner went into the post
    assert body > 0.03 - 1e-3                               # the body kept its clearance


def test_the_assists_own_retreat_stops_short_of_a_remembered_post_behind() -> None:
    # issue 23 item 2: "the assist never adds a reverse that sweeps the footprint into a
    # remembered hazard". A hazard inside the margin ahead makes both barriers back off (the
    # retreat row); a post the chair passed, 0.06 m behind its rear, is 0.75 m from the
    # look-ahead point: the point's retreat backs the rear into it, the footprint's stops the
    # body at its clearance
    def retreat(assist: TwoInputAssist, ahead: float) -> float:
        pose, least = (0.0, 0.0, 0.0), math.inf
        world = np.array([[ahead, 0.0], [REAR - 0.06, 0.0]])
        for _ in range(300):                                   # 3 s, the rider asks nothing
            c, s = math.cos(pose[2]), math.sin(pose[2])
            rel = world - pose[:2]
            q = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]])
            least = min(least, float(WHILL.distance(q[1:]).distance[0]))
            result, _ = assist.filter(q, [0.0, 0.0])
            pose = unicycle_step(pose, float(result.total[0]), float(result.total[1]), 0.01)
        return least

    point = AssistParams(mode='scan', footprint='point').two_input_assist()
    body = AssistParams(mode='scan', footprint=WHILL_FOOTPRINT,
                        footprint_clearance=0.05).two_input_assist()
    assert retreat(point, point.lookahead + 0.2) <= 0.0       # backed into the post
    assert retreat(body, FRONT + 0.02) > 0.05 - 1e-3          # held at the clearance


def test_the_compiled_distance_is_the_python_one() -> None:
    # core/footprint_kernels.py runs compiled; its Python original gives the same arrays
    # bit for bit, on points outside, inside, on the edges and at the corners (the values
    # themselves: test_the_signed_distance_is_the_rectangles_everywhere)
    from zcbf_assist.core.footprint_kernels import polygon_distance
    body = Footprint([[1.0, 0.5], [-0.5, 0.5], [-0.5, -0.5], [1.0, -0.5]])
    rng = np.random.default_rng(8)
    q = np.vstack([rng.uniform(-2.0, 2.0, (400, 2)), body.corners,
                   [[0.25, 0.5], [1.0, 0.0], [0.0, 0.0]]])
    args = (q, body.corners, body._edges, body._length2, body.normals)
    for compiled, python in zip(polygon_distance(*args), polygon_distance.py_func(*args)):
        np.testing.assert_array_equal(compiled, python)


def test_a_hazard_inside_the_body_is_not_closed_in_on_nor_retreated_from() -> None:
    # the D435i's minimum depth (0.28 m) ends inside the body (its front is 0.2925 m ahead
    # of the camera), so what the depth node holds under that depth (the close hold), or a
    # mis-mounted camera's floor at the view's lower corners, lies inside the outline. Its
    # nearest edge is a side (0.086 m against the front's 0.0875 m): the side's normal asked
    # only for a turn, the two sides' retreats cancelled, and the chair drove on at the
    # rider's 1 m/s (1-D campaign case 166: the body then met a board it could have backed
    # away from). Inside the body the look-ahead point's direction holds: no closing in on
    # it, and no retreat of the filter's own (such a point is no measured place: beside a
    # drop-off 1 m to the left a retreat at eta1 (clearance - d) reversed the chair 4 m)
    body = AssistParams(mode='scan', footprint=WHILL_FOOTPRINT,
                        footprint_clearance=0.05).two_input_assist()
    phantoms = [[0.705, 0.19], [0.705, -0.19]]
    assert np.all(WHILL.distance(phantoms).distance < 0.0)
    forward, found = body.filter(phantoms, [1.0, 0.0])
    assert found.inside.size == 2
    assert abs(forward.total[0]) <= 1e-6                       # not on
    # the rider's reverse passes as asked
    reverse, _ = body.filter(phantoms, [-0.3, 0.0])
    assert reverse.total[0] == pytest.approx(-0.3, abs=1e-6)
    # one in the body's front left: a turn right, away from it, passes; a turn left not
    side, _ = body.filter(phantoms[:1], [0.0, -0.5])
    assert side.total[1] == pytest.approx(-0.5, abs=1e-6)
    into, _ = body.filter(phantoms[:1], [0.0, 0.5])
    assert into.total[1] <= 1e-6
    # behind the camera (a point the body passed over) the rider's reverse does not close
    # the camera in on it: d|q - P|/dt = -n_x v - lookahead n_y omega >= 0
    q = np.array([0.2, 0.1])
    behind, _ = body.filter([q], [-0.3, 0.0])
    n = (q - [body.lookahead, 0.0]) / np.hypot(*(q - [body.lookahead, 0.0]))
    v, omega = behind.total
    assert v > -0.3 + 0.1
    assert -n[0] * v - body.lookahead * n[1] * omega >= -1e-9
