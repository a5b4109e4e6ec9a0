# Issue 25: no camera, a 2-D lidar 0.2 m up at the front of the body (270 deg). The rider
# drives at 0.8 m/s toward a wall with a post on the way, then turns along the wall. Without
# the camera there is no seen-free floor (the rule is off, said once) and nothing above or
# below the lidar's plane is seen: a table top or a drop-off would not be (docs/LIMITS.md).
name: lidar-only
description: a 2-D lidar only (no camera) toward a post and a wall, then a turn along it
duration: 10.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.8, omega: 0.0}
  - {from: 6.0, v: 0.3, omega: 0.5}
camera: {enabled: false}
world:
  room: 6.0
  poles:
    - {centre: [2.2, 0.15], radius: 0.05, height: 1.0}
  walls:
    - {from: [4.5, -3.0], to: [4.5, 3.0]}
sources:
  - {name: lidar, type: scan, x: 0.5, z: 0.2, fov_deg: 270, rate_hz: 15, bins: 541,
     noise: 0.01, latency: 0.02}
