# Issue 11: a 2 cm pole (an IV pole, a cane) 2.5 m ahead, a wall 1 m behind it.
name: thin-pole
description: a 2 cm pole 2.5 m ahead with a wall behind it; the rider pushes 40 % forward
duration: 10.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "3.5"}       # the wall (the obstacle board) 1 m behind the pole
scene:
  - {kind: pole, x: "2.5", diameter: 0.02, lateral: 0.05}
joystick:
  - {from: 0.0, u: "40"}
observer: {z0: [2.5, 0.0]}
camera: {rate_hz: 30, width: 848, height: 480, noise: true, seed: 13}
expect: {safe: true, intervenes: true}
