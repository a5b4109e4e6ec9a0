name: noisy-depth
description: the paper-4.3 obstacle seen by a noisier depth camera (3x the D435i noise model)
duration: 12.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "2.0"}
  - {from: 3.0, x: "1.25 + 0.75*cos(pi/6*(t-3))"}
joystick:
  - {from: 0.0, u: "15"}
observer: {z0: [2.0, 0.0]}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, noise_scale: 3.0, seed: 7}
expect: {safe: true, intervenes: true}
