# Issue 25: the rider reverses at 0.3 m/s toward a wall 1.5 m behind the body. The front
# camera never sees it: without a rear source the reverse passes unchecked (as before issue
# 25, README) and the body meets the wall; reverse-into-wall-rear-lidar and
# reverse-into-wall-rear-camera are the same run with a rear source.
name: reverse-into-wall-rear-camera
description: reverse at 0.3 m/s toward a wall 1.5 m behind, a depth camera looking back
duration: 8.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: -0.3, omega: 0.0}
world:
  room: 6.0
  walls:
    - {from: [-1.6925, -2.0], to: [-1.6925, 2.0]}
sources:
  # a second D435i at the back of the body looking back, with its own depth_node
  - {name: rear_camera, type: depth_image, x: -0.2, yaw_deg: 180, fov_deg: 87, rate_hz: 15,
     latency: 0.03}
