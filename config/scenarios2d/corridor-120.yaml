# Issue 23 item 8: a 1.2 m corridor (0.323 m each side of the WHILL Model CR's 0.554 m),
# 6 m long, the chair entering it on its axis; the rider asks for full speed (1.25 m/s).
# Passed when the camera leaves the corridor.
name: corridor-120
description: 1.2 m wide corridor, 6 m long, rider straight at full speed
duration: 8.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 1.25, omega: 0.0}
pass: {x: 7.0}
world:
  room: 9.0
  walls:
    - {from: [1.0, 0.6], to: [7.0, 0.6]}
    - {from: [1.0, -0.6], to: [7.0, -0.6]}
