# The dissertation's section 4.3 simulation (Figs. 4.9-4.11).
name: paper-4.3
description: obstacle still at 2 m, then oscillating toward the chair; joystick 15 % forward
duration: 20.0                  # s
wheelchair: {x0: 0.0}           # m
obstacle:                       # absolute obstacle position x_o(t) in m; "inf" = nothing in view
  - {from: 0.0, x: "2.0"}
  - {from: 3.0, x: "1.25 + 0.75*cos(pi/6*(t-3))"}
joystick:                       # u_h(t) in percent of full forward
  - {from: 0.0, u: "15"}
observer: {z0: [2.0, 0.0]}      # initial observer state (position m, velocity m/s)
camera: {rate_hz: 90, width: 848, height: 480, noise: true, dropout: 0.0, seed: 0}
expect: {safe: true, intervenes: true}
