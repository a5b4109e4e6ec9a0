# Issue 14: a 1.6 m corridor turning left at x = 3.2-4.8 m; the rider turns a quarter turn at
# 0.45 rad/s (radius 1.1 m) once the look-ahead point is in the opening.
name: corridor-turn
description: 1.6 m corridor with a left turn, rider turning at 0.45 rad/s
duration: 14.0
joystick:
  - {from: 0.0, v: 0.5, omega: 0.0}
  - {from: 5.6, v: 0.5, omega: 0.45}
  - {from: 9.0907, v: 0.5, omega: 0.0}     # 5.6 + (pi/2)/0.45
pass: {y: 2.5}
world:
  room: 6.0
  walls:
    - {from: [-1.0, -0.8], to: [4.8, -0.8]}     # right side
    - {from: [4.8, -0.8], to: [4.8, 5.0]}       # the far wall, then the corridor's right
    - {from: [-1.0, 0.8], to: [3.2, 0.8]}       # left side
    - {from: [3.2, 0.8], to: [3.2, 5.0]}        # the inner corner, then the corridor's left
