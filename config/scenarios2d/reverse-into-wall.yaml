# Issue 25: the rider reverses at 0.3 m/s toward a wall 1.5 m behind the body. The front
# camera never sees it: without a rear source the reverse passes unchecked (as before issue
# 25, README) and the body meets the wall; reverse-into-wall-rear-lidar and
# reverse-into-wall-rear-camera are the same run with a rear source.
name: reverse-into-wall
description: reverse at 0.3 m/s toward a wall 1.5 m behind, front camera only
duration: 8.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: -0.3, omega: 0.0}
world:
  room: 6.0
  walls:
    - {from: [-1.6925, -2.0], to: [-1.6925, 2.0]}
