# Issue 23 item 8: the chair drives along a wall 0.173 m beside its left side (0.45 m from
# the centre line), stops and turns left on the spot toward it. The body's front left corner
# (0.84 m from the drive axle) leads the look-ahead point (0.5 m ahead) by 19 deg: the point's
# margin disc reaches the wall at a 17.5 deg turn, the corner already at 0.05 m beyond the wall
# face. The wall was seen ahead while driving; at the turn it is beside the chair (memory).
name: turn-toward-wall-beside
description: drive along a wall 0.17 m beside the body, stop, turn toward it on the spot
duration: 6.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.5, omega: 0.0}
  - {from: 2.5, v: 0.0, omega: 0.5}
world:
  room: 6.0
  walls:
    - {from: [-3.0, 0.45], to: [5.5, 0.45]}
