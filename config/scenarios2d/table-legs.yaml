# Issue 23 item 8: two tables (1.2 x 0.8 m, 0.72 m high, 2.5 cm round legs) side by side with
# a 0.9 m gap between them (0.173 m each side of the WHILL Model CR's 0.554 m), 1.9 m ahead;
# the rider drives straight through the gap at walking pace (0.8 m/s). Below the tops the
# camera sees through to the legs and the floor; the body does not pass under them.
# Passed when the camera is 0.8 m beyond the tables (the body's rear past them).
name: table-legs
description: 0.9 m gap between two tables on 2.5 cm legs, rider straight at 0.8 m/s
duration: 10.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.8, omega: 0.0}
pass: {x: 3.9}
world:
  room: 6.0
  tables:
    - {centre: [2.5, 0.85], length: 1.2, width: 0.8}
    - {centre: [2.5, -0.85], length: 1.2, width: 0.8}
