name: appear-from-out-of-range
description: nothing in view, then an obstacle appears 1.5 m ahead of the chair's path
duration: 10.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "inf"}
  - {from: 2.0, x: "2.2"}
joystick:
  - {from: 0.0, u: "25"}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, seed: 3}
# failsafe not judged: the scan mode (the default) fails safe for its first command at t = 0,
# the rider's Joy arriving before the first odometry it needs (the corridor mode: never)
expect: {safe: true, intervenes: true}
