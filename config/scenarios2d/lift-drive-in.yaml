# Issue 23 item 8: a lift cabin 1.1 m wide and 1.4 m deep (EN 81-70 type 2: 1.1 x 1.4 m, door
# 0.8 m) whose 0.80 m door is 2.0 m ahead; the rider drives in at 0.6 m/s, stops with the
# body inside and then asks for a turn on the spot (the WHILL's corners sweep a 1.68 m circle:
# no turn fits). The cabin's walls were in view on the way in; the assist must stop the turn
# before the body meets them.
name: lift-drive-in
description: drive into a 1.1 x 1.4 m lift through its 0.80 m door, then ask to turn on the spot
duration: 12.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.6, omega: 0.0}
  - {from: 6.0, v: 0.0, omega: 0.5}
world:
  room: 6.0
  doors:
    - {centre: [2.0, 0.0], width: 0.8, yaw_deg: 0, reach: 3.0}
  walls:
    - {from: [2.0, 0.55], to: [3.4, 0.55]}
    - {from: [2.0, -0.55], to: [3.4, -0.55]}
    - {from: [3.4, -0.55], to: [3.4, 0.55]}
