# Issue 22, finding 3: a wall 2.5 m ahead, the rider full forward; from 1 s on the lens is
# covered (every frame all zero: no depth). Frames still arrive, so no stale-data rule fires:
# a frame without depth is unknown, and the chair stops before the floor it last saw free ends.
name: covered-lens
description: full forward, wall 2.5 m ahead, lens covered from 1 s; the chair stops
duration: 8.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "2.5"}
joystick:
  - {from: 0.0, u: "100"}
camera:
  rate_hz: 30
  width: 848
  height: 480
  noise: true
  seed: 22
  covered: [[1.0, 8.0]]
expect: {safe: true, intervenes: true}
