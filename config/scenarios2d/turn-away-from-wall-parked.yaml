# Issue 23 item 8: the chair drives along a wall 0.05 m beside its left side, stops and turns
# right on the spot. The look-ahead point swings away from the wall, the body's rear left
# corner toward it (a turn on the spot about the drive axle, 0.19 m ahead of the rear): a
# point barrier lets the corner into the wall, the footprint's stops the turn. The wall was
# seen ahead while driving; by the turn it is beside the chair, in the memory only.
name: turn-away-from-wall-parked
description: drive along a wall 0.05 m beside the body, stop, turn away on the spot
duration: 7.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.5, omega: 0.0}
  - {from: 3.0, v: 0.0, omega: -0.5}
world:
  room: 6.0
  walls:
    - {from: [-3.0, 0.327], to: [5.5, 0.327]}
