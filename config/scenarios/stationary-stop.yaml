name: stationary-stop
description: a still obstacle 3 m ahead, joystick full forward; the assist stops the chair
duration: 12.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "3.0"}
joystick:
  - {from: 0.0, u: "60"}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, seed: 1}
expect: {safe: true, intervenes: true, min_clearance_m_at_least: 0.05}
