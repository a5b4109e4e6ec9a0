# Issue 23 item 8: the 0.80 m door of door-080 in a wall 15 deg askew (0.77 m across the
# path: 0.110 m each side of the WHILL Model CR's 0.554 m); the rider drives straight at
# walking pace (0.8 m/s) through its centre. Passed when the camera is 1.2 m through.
name: door-080-askew
description: 0.80 m door at 15 deg, rider straight at 0.8 m/s
duration: 14.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.8, omega: 0.0}
pass: {x: 3.7}
world:
  room: 6.0
  doors:
    - {centre: [2.5, 0.0], width: 0.8, yaw_deg: 15, reach: 3.0}
