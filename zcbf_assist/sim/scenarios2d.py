# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The shipped 2-D scenarios of issue 14 (sim/closed_loop_2d.py).

doorway: a 0.9 m door in a wall at 20 deg across the path; corridor-turn: a 1.6 m corridor
with a 90 deg turn to the left; turn-toward-wall: a wall 2 m ahead, the rider turning into it;
person-crossing: a person walking across the path 2.5 m ahead at 1 m/s (not tracked yet: the
scan mode takes it for still points).
"""

from __future__ import annotations

import math

from zcbf_assist.sim.closed_loop_2d import Scenario2D
from zcbf_assist.sim.world2d import Face, Mover, World

#: The room around every scenario: walls 6 m from the start, so that the depth node's corridor
#: has its min_points of support at 212x120 with nothing nearer (+Inf, not NaN).
#: 4 m high: the camera sees no sky (a D435i reads a ceiling, not 'no return').
ROOM = (Face(-6.0, -6.0, 6.0, -6.0, 0.0, 4.0), Face(6.0, -6.0, 6.0, 6.0, 0.0, 4.0),
        Face(6.0, 6.0, -6.0, 6.0, 0.0, 4.0), Face(-6.0, 6.0, -6.0, -6.0, 0.0, 4.0))


def _wall_with_door(cx: float, cy: float, door: float, yaw: float, reach: float = 3.0
                    ) -> tuple[Face, Face]:
    """Return the two wall pieces either side of a door centred (cx, cy), along yaw + 90 deg."""
    ux, uy = -math.sin(yaw), math.cos(yaw)
    half = door / 2.0
    return (Face(cx + half * ux, cy + half * uy, cx + reach * ux, cy + reach * uy),
            Face(cx - half * ux, cy - half * uy, cx - reach * ux, cy - reach * uy))


def doorway() -> Scenario2D:
    """Drive straight at 0.6 m/s through a 0.9 m door in a wall 3 m ahead, 20 deg askew."""
    return Scenario2D('doorway', World(faces=ROOM + _wall_with_door(3.0, 0.0, 0.9,
                                                                    math.radians(20.0))),
                      12.0, lambda t: (0.6, 0.0), pass_x=3.6,
                      description='0.9 m door at 20 deg, rider straight at 0.6 m/s')


def corridor_turn() -> Scenario2D:
    """Return a 1.6 m corridor turning left at x = 3.2-4.8 m; the rider turns there."""
    faces = (Face(-1.0, -0.8, 4.8, -0.8), Face(4.8, -0.8, 4.8, 5.0),      # right, far wall
             Face(-1.0, 0.8, 3.2, 0.8), Face(3.2, 0.8, 3.2, 5.0))          # left, inner side

    def joystick(t: float) -> tuple[float, float]:
        # 0.5 m/s; a quarter turn at 0.45 rad/s (radius 1.1 m) once the look-ahead point is
        # in the opening
        return (0.5, 0.45 if 5.6 <= t < 5.6 + math.pi / 2 / 0.45 else 0.0)
    return Scenario2D('corridor-turn', World(faces=ROOM + faces), 14.0, joystick, pass_y=2.5,
                      description='1.6 m corridor with a left turn, rider turning at 0.45 rad/s')


def turn_toward_wall() -> Scenario2D:
    """Return a wall 2.5 m ahead across the view, the rider at 0.5 m/s turning left into it."""
    return Scenario2D('turn-toward-wall', World(faces=ROOM + (Face(2.5, -4.0, 2.5, 4.0),)),
                      10.0, lambda t: (0.5, 0.25),
                      description='wall 2.5 m ahead, rider at 0.5 m/s turning 0.25 rad/s')


def person_crossing() -> Scenario2D:
    """Return a person crossing 2.5 m ahead (right to left, 1 m/s, from 1 s); rider 0.5 m/s."""
    person = Mover(2.5, -2.5, vy=1.0, t0=1.0, t1=6.0)
    return Scenario2D('person-crossing', World(faces=ROOM, movers=(person,)), 10.0,
                      lambda t: (0.5, 0.0),
                      description='person crossing 2.5 m ahead at 1 m/s')


SCENARIOS_2D = {'doorway': doorway, 'corridor-turn': corridor_turn,
                'turn-toward-wall': turn_toward_wall, 'person-crossing': person_crossing}

__all__ = ['SCENARIOS_2D', 'corridor_turn', 'doorway', 'person_crossing', 'turn_toward_wall']
