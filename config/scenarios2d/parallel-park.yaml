# Issue 23 item 8: a bench (1.5 x 0.45 m, 0.45 m high) beside the path, its edge 0.25 m from
# the chair's side; the rider drives past it, stops, and reverses with the rear swinging
# toward it to park alongside (reverse and turn at once), then backs straight. The bench left
# the view as the chair passed: only the memory knows it when the rear corner comes near.
name: parallel-park
description: drive past a bench, then reverse and turn to park alongside it
duration: 13.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.5, omega: 0.0}
  - {from: 6.0, v: 0.0, omega: 0.0}
  - {from: 7.0, v: -0.3, omega: -0.4}
  - {from: 10.0, v: -0.3, omega: 0.0}
world:
  room: 6.0
  boxes:
    - {centre: [1.8, 0.75], length: 1.5, width: 0.45, yaw_deg: 0, height: 0.45}
