name: sensor-dropout
description: a still obstacle 2.5 m ahead, joystick 40 %, 30 % of the depth frames lost
duration: 12.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "2.5"}
joystick:
  - {from: 0.0, u: "40"}
observer: {z0: [2.5, 0.0]}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, dropout: 0.3, seed: 6}
expect: {safe: true, intervenes: true}
