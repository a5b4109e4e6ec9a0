# Issue 22, finding 1: a 0.12 m step up (a pavement, a platform) 3 m ahead, the rider at 60 %.
# Level camera 0.6 m up: the step face leaves the bottom of the view at about 0.94 m and the
# raised ground's nearest visible part then stays ahead of the chair; the chair must stop
# before the face on what it saw of the floor (the seen-free rule), not speed up into it.
name: step-up-kerb
description: a 0.12 m step up 3 m ahead, rider at 60 %; the chair stops before the step face
duration: 14.0
wheelchair: {x0: 0.0}
obstacle:                       # no board: the hazard is the step face
  - {from: 0.0, x: "inf"}
scene:
  - {kind: step, x: "3.0", height: 0.12}
joystick:
  - {from: 0.0, u: "60"}
camera:
  rate_hz: 30
  width: 848
  height: 480
  noise: true
  seed: 22
  mounting: {height: 0.6, pitch_deg: 0}
expect: {safe: true, intervenes: true}
