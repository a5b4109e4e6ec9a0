# Issue 23 item 2's stated limit, what the camera never saw: the chair is switched on with a
# post (6 cm round) 0.11 m behind its rear edge, and the rider turns on the spot. The rear
# corners sweep a 0.338 m circle about the axle, through the post. It was never in view (the
# camera looks ahead), so nothing keeps the body off it. A shipped figure of the limit
# (README, docs/TURNING.md), not a world the assist keeps clear.
name: post-behind-at-start
description: a post never seen behind the chair, then a turn on the spot
duration: 3.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.0, omega: 0.5}
world:
  room: 6.0
  poles:
    - {centre: [-0.33, 0.1], radius: 0.03, height: 1.0}
