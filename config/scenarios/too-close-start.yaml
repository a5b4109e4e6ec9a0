name: too-close-start
description: the chair starts 0.45 m from a still obstacle (inside the 0.3 m margin + braking)
duration: 6.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "0.45"}
joystick:
  - {from: 0.0, u: "30"}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, seed: 4}
expect: {safe: true, intervenes: true}
