# Issue 11: a person walks up to the chair and stands close; at close range the legs fall
# under the D435i's minimum depth.
name: person-approach
description: a person walks toward the chair at 0.6 m/s and stops 0.9 m from where the chair started; the rider pushes 30 % forward
duration: 10.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "inf"}
scene:
  - {kind: person, x: "max(4.0 - 0.6*t, 0.9)"}
joystick:
  - {from: 0.0, u: "30"}
observer: {z0: [4.0, 0.0]}
camera: {rate_hz: 30, width: 848, height: 480, noise: true, seed: 14}
expect: {safe: true, intervenes: true}
