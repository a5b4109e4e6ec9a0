# The scan mode protecting the WHILL Model CR's body, not one point (issue 23 items 2-3;
# docs/TURNING.md "The footprint" and "Narrow passages"). Each hazard point's barrier (4.79)
# is of its signed distance to the 0.985 x 0.554 m outline (base_link at the drive axle, 0.3 m
# behind the body's centre: WHILL's ros2_whill whill_description/urdf/whill_model_cr2.urdf),
# kept beyond footprint_clearance. docking_error_weight: kappa of (4.85) for the still points;
# its standoff (the chair rests near h = kappa / eta1 beyond the clearance) is 0.005 m here,
# 0.10 m at the defaults (0.05, 0.5), which would close a 0.9 m door to a 0.554 m wide body.
# eta1: alpha(h) = eta1 h of (4.85) is a speed-dependent margin: the chair closes in on a
# hazard at most at eta1 (d - clearance), so at closing speed s it keeps s / eta1 beyond the
# clearance (0.4 m at 0.8 m/s with 2 /s; the dissertation's 0.5 /s keeps 1.6 m, and a door
# jamb passing 0.12 m beside the body held the chair under 0.1 m/s). The set d >= clearance stays
# forward invariant for any eta1 > 0 (4.74); how hard the chair can brake is the command
# limit's (actuation_delay, chair_braking_limit), not alpha's.
# Use: zcbf-assist sim2d --scenario door-080 --params config/footprint.yaml,
# or pass it to assist_node (--ros-args --params-file).
assist_node:
  ros__parameters:
    mode: scan
    footprint: "[[0.7925, 0.277], [-0.1925, 0.277], [-0.1925, -0.277], [0.7925, -0.277]]"
    footprint_clearance: 0.05      # m around the body
    docking_error_weight: 0.01
    eta1: 2.0                      # 1/s
    # a hazard moving toward the chair (a tracked person) is met with 1 /s: the WHILL reverses
    # at most at 0.4 m/s with 0.34 m/s^2 (config/whill_model_cr.yaml), slower than a person
    # walks, so at 2 /s it drove on toward one walking up until it could not back away (body
    # contact in person-approach; docs/TURNING.md "A hazard coming at the chair")
    approach_eta1: 1.0             # 1/s
    # with eta1 2 /s and this kappa the command limit, not the filter, brings the chair to
    # rest: a reserve of closing_speed_bound x 0.1 s (0.04 m) so that a late frame stops it
    # where it rests instead of backing it off (docs/BOUND.md "A reserve for late readings")
    late_reading_allowance: 0.1    # s
