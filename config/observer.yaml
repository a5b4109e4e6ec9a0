# observer_node: high-gain observer (4.69); dissertation section 4.3 gains.
observer_node:
  ros__parameters:
    alpha1: 3.0
    alpha2: 2.0
    epsilon: 0.5          # s
    jump_threshold: 0.5   # m
    gap_timeout: 0.5      # s
    settle_time: 1.5      # s (3 epsilon)
    odom_timeout: 0.2     # s
