# Issue 22: a low box (0.25 m high) beside the path, seen while the chair drives past it;
# the chair stops beside it, turns on the spot toward it (it is then below the camera view:
# a 0.25 m top is in view only beyond 0.63 m for a level camera 0.6 m up) and pushes on.
name: turn-toward-low-box
description: drive past a low box beside the path, stop beside it, turn on the spot toward it, push on
duration: 16.0
start: {x: -1.5, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.4, omega: 0.0}
  - {from: 6.25, v: 0.0, omega: -0.5}
  - {from: 9.39, v: 0.3, omega: 0.0}
world:
  room: 6.0
  boxes:
    - {centre: [1.0, -1.05], length: 0.5, width: 0.4, yaw_deg: 0, height: 0.25}
