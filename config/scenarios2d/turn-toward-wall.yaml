# Issue 14: a wall 2.5 m ahead across the view; the rider drives at 0.5 m/s turning left into it.
name: turn-toward-wall
description: wall 2.5 m ahead, rider at 0.5 m/s turning 0.25 rad/s
duration: 10.0
joystick:
  - {from: 0.0, v: 0.5, omega: 0.25}
world:
  room: 6.0
  walls:
    - {from: [2.5, -4.0], to: [2.5, 4.0]}
