# Issue 11: the camera really sits 5 cm higher, pitched 4 deg down and rolled 3 deg; the node
# is told the nominal mounting and fits the floor over the first second of frames.
name: mounting-error
description: paper-4.3 obstacle with a hand-mounted camera (pitch 4 deg, roll 3 deg, +5 cm), floor fitted in the first second
duration: 20.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "2.0"}
  - {from: 3.0, x: "1.25 + 0.75*cos(pi/6*(t-3))"}
joystick:
  - {from: 0.0, u: "15"}
observer: {z0: [2.0, 0.0]}
camera:
  rate_hz: 30
  width: 848
  height: 480
  noise: true
  seed: 12
  mounting: {height: 0.65, pitch_deg: 4, roll_deg: 3}
  configured_mounting: {height: 0.6, pitch: 0.0, roll: 0.0}
params:
  depth_node: {floor_fit: startup, floor_fit_frames: 30}
expect: {safe: true, intervenes: true}
