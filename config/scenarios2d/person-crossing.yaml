# Issue 14: a person crosses 2.5 m ahead, right to left at 1 m/s from t = 1 s; rider 0.5 m/s.
# The scan mode does not track moving hazards yet (docs/TURNING.md).
name: person-crossing
description: person crossing 2.5 m ahead at 1 m/s
duration: 10.0
joystick:
  - {from: 0.0, v: 0.5, omega: 0.0}
world:
  room: 6.0
  people:
    - {start: [2.5, -2.5], velocity: [0.0, 1.0], from: 1.0, until: 6.0}
