name: joystick-reversing
description: the user drives toward a still obstacle, then reverses; the assist must let go
duration: 12.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "2.5"}
joystick:
  - {from: 0.0, u: "40"}
  - {from: 6.0, u: "-30"}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, seed: 5}
expect: {safe: true, intervenes: true}
