# Issue 25: the rider reverses at 0.3 m/s toward a wall 1.5 m behind the body. The front
# camera never sees it: without a rear source the reverse passes unchecked (as before issue
# 25, README) and the body meets the wall; reverse-into-wall-rear-lidar and
# reverse-into-wall-rear-camera are the same run with a rear source.
name: reverse-into-wall-rear-lidar
description: reverse at 0.3 m/s toward a wall 1.5 m behind, a 2-D lidar looking back
duration: 8.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: -0.3, omega: 0.0}
world:
  room: 6.0
  walls:
    - {from: [-1.6925, -2.0], to: [-1.6925, 2.0]}
sources:
  # a 2-D lidar at the back of the body, 0.2 m up, its 180 deg looking back
  - {name: rear_lidar, type: scan, x: -0.2, z: 0.2, yaw_deg: 180, fov_deg: 180, rate_hz: 15,
     bins: 181, noise: 0.01, latency: 0.02}
