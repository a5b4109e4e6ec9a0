# Issue 27: the chair docked 0.45 m from a wall (the camera, its look-ahead point, 0.45 m from
# the face) turns away on the spot at 0.5 rad/s (29 deg/s) and drives off along it. The wall
# leaves the corridor as the chair turns and the range jumps to the room beyond; a close hold
# that assumes straight motion reads that jump as "too close" (-Inf) and backs the chair off.
name: turn-away-from-wall
description: docked 0.45 m from a wall, turn away on the spot, drive off
duration: 7.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.0, omega: 0.0}
  - {from: 1.0, v: 0.0, omega: 0.5}
  - {from: 4.0, v: 0.5, omega: 0.0}
world:
  room: 6.0
  walls:
    - {from: [0.95, -4.0], to: [0.95, 4.0]}
