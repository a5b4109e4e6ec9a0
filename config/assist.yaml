# assist_node: the ISCSf-ZCBF filter (4.74)-(4.85) in the footprint-aware scan mode (issue 23
# item 6): each hazard point's barrier (4.79) is of its signed distance to the WHILL Model CR's
# 0.985 x 0.554 m outline. config/corridor.yaml: the 1-D corridor mode as it shipped before;
# config/dissertation.yaml: the dissertation's section 4.3 design.
assist_node:
  ros__parameters:
    # alpha(h) = eta1 h of (4.85) is a speed-dependent margin: the chair closes in on a hazard
    # at most at eta1 (d - clearance), so at closing speed s it keeps s / eta1 beyond the
    # clearance (0.4 m at 0.8 m/s with 2 /s; 0.5 /s kept 1.6 m, and a door jamb 0.12 m beside
    # the body held the chair under 0.1 m/s). d >= clearance stays forward invariant for any
    # eta1 > 0 (4.74); how hard the chair can brake is the command limit's.
    eta1: 2.0                  # 1/s
    # a hazard moving toward the chair (a tracked person): the WHILL reverses at most at
    # 0.4 m/s with 0.34 m/s^2, slower than a person walks, so at 2 /s it drove on toward one
    # walking up until it could not back away (docs/TURNING.md "A hazard coming at the chair")
    approach_eta1: 1.0         # 1/s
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
    # kappa for a still obstacle: rests ~kappa/eta1 = 0.005 m beyond the margin (0.05 with
    # 0.5 /s is 0.1 m, which would close a 0.9 m door to the 0.554 m wide body)
    docking_error_weight: 0.01
    docking_still_time: 2.0       # s an obstacle must be still (|z2| < 0.05 m/s) to dock at it
    closing_speed_bound: 0.4      # m/s, at most max_assist_reverse
    range_error_bound: 0.03       # m
    actuation_delay: 0.02         # s; a real WHILL: config/whill_model_cr.yaml
    chair_acceleration_limit: 0.0 # m/s^2, 0 = eq. (4.76); a real WHILL: whill_model_cr.yaml
    max_assist_reverse: 0.4       # m/s
    allow_assist_reverse: true
    step_on_input: true
    # issue 14: scan = speed and turn filtered over the whole field of view (hazard_scan +
    # odometry: still hazards remembered, moving ones tracked; docs/TURNING.md); corridor = the
    # 1-D filter (4.83)-(4.85) on obstacle_range, the turn passed through
    mode: scan
    # the WHILL Model CR's outline in base_link (the drive axle, 0.3 m behind the body's centre:
    # WHILL's ros2_whill whill_description/urdf/whill_model_cr2.urdf), as Nav2 declares one
    footprint: "[[0.7925, 0.277], [-0.1925, 0.277], [-0.1925, -0.277], [0.7925, -0.277]]"
    footprint_clearance: 0.05     # m around the body
    # with eta1 2 /s and this kappa the command limit, not the filter, brings the chair to
    # rest: a reserve of closing_speed_bound x 0.1 s (0.04 m) so that a late frame stops it
    # where it rests instead of backing it off (docs/BOUND.md "A reserve for late readings")
    late_reading_allowance: 0.1   # s
    camera_ahead: 0.5             # m, camera ahead of the drive axle (scan mode; = depth_node's)
    turn_rate_full_scale: 0.8     # rad/s of a full turn command (scan mode)
    hazard_memory_time: 10.0      # s, hazards out of view are kept (scan mode)
