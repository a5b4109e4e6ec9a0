name: fast-approach
description: obstacle approaching at 1.5 m/s, faster than the chair can reverse (1.25 m/s); physically infeasible, the clearance is lost after about 11 s
duration: 14.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "3.0 - 1.5*t"}
joystick:
  - {from: 0.0, u: "20"}
camera: {rate_hz: 90, width: 848, height: 480, noise: true, seed: 2}
expect: {safe: false, intervenes: true}
