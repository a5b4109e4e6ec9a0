# Issue 25: the front camera and a 2-D lidar; the camera dies 2 s in (a cable, a covered
# lens) while the rider drives on at 0.6 m/s toward a box 3.5 m ahead. The lidar still sees
# ahead, so the chair is not stopped by the camera's silence alone (a WARN names it); the
# floor it has not seen free stops it (the seen-free rule), short of the box either way.
name: camera-dies-lidar-lives
description: the front camera dies at 2 s, a lidar lives; driving on toward a box
duration: 10.0
start: {x: 0.0, y: 0.0, theta_deg: 0.0}
joystick:
  - {from: 0.0, v: 0.6, omega: 0.0}
camera: {dies_at: 2.0}
world:
  room: 6.0
  boxes:
    - {centre: [4.5, 0.0], length: 0.6, width: 1.0, height: 0.6}
sources:
  - {name: lidar, type: scan, x: 0.5, z: 0.2, fov_deg: 270, rate_hz: 15, bins: 541,
     noise: 0.01, latency: 0.02}
