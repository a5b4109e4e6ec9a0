# Issue 22, finding 6: the chair drives past a post, waits 12 s (longer than
# hazard_memory_time), then turns on the spot toward it: the post is beside the chair, out of
# the camera's view; a memory that expires by time alone has forgotten it.
name: long-wait-beside-post
description: drive past a post, wait 12 s, turn on the spot toward it
duration: 18.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.4, omega: 0.0}
  - {from: 1.5, v: 0.0, omega: 0.0}
  - {from: 13.5, v: 0.0, omega: 0.5}
world:
  room: 6.0
  boxes:
    - {centre: [1.0, 0.45], length: 0.1, width: 0.1, yaw_deg: 0, height: 1.0}
