# Issue 22, finding 4: a kerb 4 m ahead, beyond dropoff_max_range (2 m) but within max_range 5 m;
# +Inf read as 'clear to max_range' let the WHILL-config chair reach the edge too fast to stop.
# The seen-free rule vouches for the floor only as far as drop-offs are searched.
name: kerb-beyond-search
description: a kerb 4 m ahead (beyond dropoff_max_range), full stick, WHILL chair, max_range 5
duration: 10.0
wheelchair: {x0: 0.0}
obstacle:
  - {from: 0.0, x: "inf"}
scene:
  - {kind: dropoff, x: "4.0", depth: 0.15}
joystick:
  - {from: 0.0, u: "100"}
observer: {z0: [2.0, 0.0]}
camera: {rate_hz: 30, width: 848, height: 480, noise: true, seed: 11, mounting: {height: 0.6, pitch_deg: 17}}
params:
  depth_node: {max_range: 5.0}
  assist_node: {chair_acceleration_limit: 0.34, actuation_delay: 0.1}
  whill_sim_node: {acceleration_limit: 0.34, actuation_delay: 0.1}
expect: {safe: true, intervenes: true}
