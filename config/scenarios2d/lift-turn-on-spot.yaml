# Issue 23 item 8: the chair switched on inside a 1.1 x 1.4 m lift (EN 81-70 type 2; its
# 0.80 m door at x = 2.0, behind the chair), facing the back wall 0.31 m ahead of its front,
# and the rider asks at once for a turn on the spot (the WHILL's corners sweep a 1.68 m
# circle: no turn fits). Nothing is remembered at start: the front camera sees the back wall,
# and the side wall that the front corner turns toward comes into its view as it turns; the
# rear corners' 0.337 m circle stays clear of the walls 0.55 m aside. The assist must stop
# the turn before the front corner meets the side wall (lift-drive-in: the same cabin, driven
# into first).
name: lift-turn-on-spot
description: switched on inside a 1.1 x 1.4 m lift, the rider asks at once to turn on the spot
duration: 8.0
start: {x: 2.3, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.0, omega: 0.5}
world:
  room: 6.0
  doors:
    - {centre: [2.0, 0.0], width: 0.8, yaw_deg: 0, reach: 3.0}
  walls:
    - {from: [2.0, 0.55], to: [3.4, 0.55]}
    - {from: [2.0, -0.55], to: [3.4, -0.55]}
    - {from: [3.4, -0.55], to: [3.4, 0.55]}
