# Issue 14: a 0.9 m door in a wall 3 m ahead, the wall 20 deg askew; the rider drives straight.
# Schema: zcbf_assist/sim/scenarios2d.py. Run: zcbf-assist sim2d --scenario doorway
name: doorway
description: 0.9 m door at 20 deg, rider straight at 0.6 m/s
duration: 12.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.6, omega: 0.0}
pass: {x: 3.6}
world:
  room: 6.0
  doors:
    - {centre: [3.0, 0.0], width: 0.9, yaw_deg: 20, reach: 3.0}
