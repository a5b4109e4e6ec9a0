# Issue 22, finding 2: a 0.5 m drop 3 m ahead whose lower level returns no depth (a dark
# stairwell, water), the rider full forward, the camera pitched 17 deg down. No depth beyond
# the edge is unknown, not clear: the chair stops before the end of the floor it saw.
name: dark-stairwell
description: full forward toward a dark 0.5 m drop 3 m ahead; the chair stops before the edge
duration: 10.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "inf"}
scene:
  - {kind: dropoff, x: "3.0", depth: 0.5, dark: true}
joystick:
  - {from: 0.0, u: "100"}
camera:
  rate_hz: 30
  width: 848
  height: 480
  noise: true
  seed: 22
  mounting: {height: 0.6, pitch_deg: 17}
expect: {safe: true, intervenes: true}
