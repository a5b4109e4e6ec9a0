# Issue 23 item 8: through a 0.9 m door in a wall 2 m ahead, the rider turns left hard as soon
# as the camera has passed the door frame. The look-ahead point is through; the body is still
# in the door, its rear right corner swinging toward the right jamb, which the camera saw on
# the way in and has behind it now (the memory only).
name: doorway-turn-after
description: 0.9 m door, turn left hard once the camera has passed the frame
duration: 8.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.5, omega: 0.0}
  - {from: 3.3, v: 0.25, omega: 0.8}
world:
  room: 6.0
  doors:
    - {centre: [2.0, 0.0], width: 0.9, yaw_deg: 0, reach: 3.0}
