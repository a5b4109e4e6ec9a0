# Issue 25: the chair drove forward into a 1.1 x 1.4 m lift (its front 0.06 m from the back
# wall) and reverses out through the 0.80 m door at 0.3 m/s into a lobby 2 m deep: the body
# passes the door jambs 0.12 m either side and must stop short of the lobby's far wall, which
# only a rear source sees.
name: reverse-out-of-lift
description: reverse out of a 1.1 x 1.4 m lift through its 0.80 m door into a 2 m lobby
duration: 12.0
start: {x: 2.55, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: -0.3, omega: 0.0}
world:
  room: 6.0
  doors:
    - {centre: [2.0, 0.0], width: 0.8, yaw_deg: 0, reach: 3.0}
  walls:
    - {from: [2.0, 0.55], to: [3.4, 0.55]}
    - {from: [2.0, -0.55], to: [3.4, -0.55]}
    - {from: [3.4, -0.55], to: [3.4, 0.55]}
    - {from: [0.0, -3.0], to: [0.0, 3.0]}
sources:
  - {name: rear_lidar, type: scan, x: -0.2, z: 0.2, yaw_deg: 180, fov_deg: 180, rate_hz: 15,
     bins: 181, noise: 0.01, latency: 0.02}
