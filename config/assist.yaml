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
