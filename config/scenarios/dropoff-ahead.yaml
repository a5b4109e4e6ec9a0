# Issue 11: the floor ends (a kerb 0.15 m down) 3 m ahead; the rider pushes full forward.
name: dropoff-ahead
description: full forward toward a kerb 3 m ahead; the chair stops before the edge
duration: 10.0
wheelchair: {x0: 0.0}
obstacle:                       # no solid obstacle: the hazard is where the floor ends
  - {from: 0.0, x: "inf"}
scene:
  - {kind: dropoff, x: "3.0", depth: 0.15}
joystick:
  - {from: 0.0, u: "100"}
observer: {z0: [2.0, 0.0]}
camera:
  rate_hz: 30
  width: 848
  height: 480
  noise: true
  seed: 11
  mounting: {height: 0.6, pitch_deg: 17}   # pitched down to see the floor up to 0.5 m ahead
expect: {safe: true, intervenes: true}
