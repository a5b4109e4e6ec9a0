# assist_node: ISCSf-ZCBF filter (4.83)-(4.85); dissertation section 4.3 values.
assist_node:
  ros__parameters:
    eta1: 0.5                  # 1/s
    eta2: 0.0
    gamma: 0.0001
    margin: 0.3                # m
    curvature: 0.01            # 1/m^2, L of (4.79)
    simplified_barrier: false  # true: the p = 1 design of (4.80)
    input_limit: 100.0         # %
    rate: 100.0                # Hz
    joy_timeout: 0.5           # s
    sensor_timeout: 0.2        # s
    failsafe_deceleration: 1.33  # m/s^2
    axis_linear:
      x: 1
    scale_linear:
      x: 1.0
    axis_angular:
      yaw: 0
    scale_angular:
      yaw: 1.0
    enable_button: -1
    require_enable_button: false
    output: both               # joy, twist or both
    # issue 13: the guaranteed range lower bound (docs/BOUND.md); config/dissertation.yaml
    # turns it off and restores the sec. 4.3 design
    robust_range_bound: true
    filter_on_lower_bound: false  # the filter on the predicted range, r_lb in the limit only
    estimate_error_weight: 0.25   # kappa of (4.85) for a moving obstacle (the dissertation's 1/4)
    docking_error_weight: 0.05    # kappa for a still obstacle: rests ~0.1 m beyond the margin
    docking_still_time: 2.0       # s an obstacle must be still (|z2| < 0.05 m/s) to dock at it
    closing_speed_bound: 0.4      # m/s, at most max_assist_reverse
    range_error_bound: 0.03       # m
    actuation_delay: 0.02         # s; a real WHILL: config/whill_model_cr.yaml
    chair_acceleration_limit: 0.0 # m/s^2, 0 = eq. (4.76); a real WHILL: whill_model_cr.yaml
    max_assist_reverse: 0.4       # m/s
    allow_assist_reverse: true
    step_on_input: true
    # issue 14: corridor = the 1-D filter above (the default); scan = speed and turn filtered
    # over the whole field of view (hazard_scan + odometry; still hazards only, docs/TURNING.md)
    mode: corridor
    camera_ahead: 0.5             # m, camera ahead of the drive axle (scan mode; = depth_node's)
    turn_rate_full_scale: 0.8     # rad/s of a full turn command (scan mode)
    hazard_memory_time: 10.0      # s, hazards out of view are kept (scan mode)
