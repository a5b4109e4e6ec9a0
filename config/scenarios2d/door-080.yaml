# Issue 23 item 8: a 0.80 m door (a common accessible clear width; the WHILL Model CR is 0.554
# m wide: 0.123 m each side), square to the path, 2.5 m ahead; the rider drives straight at
# walking pace (0.8 m/s). Passed when the camera is 1.2 m through (the body's rear through).
name: door-080
description: 0.80 m door, square, rider straight at 0.8 m/s
duration: 14.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.8, omega: 0.0}
pass: {x: 3.7}
world:
  room: 6.0
  doors:
    - {centre: [2.5, 0.0], width: 0.8, yaw_deg: 0, reach: 3.0}
