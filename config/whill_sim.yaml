# whill_sim_node: simulated WHILL Model CR, eq. (4.76).
whill_sim_node:
  ros__parameters:
    rate: 100.0
    acceleration_limit: 0.0
    command_timeout: 0.0
    actuation_delay: 0.0         # s
    x0: 0.0
