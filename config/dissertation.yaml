# The dissertation's design, section 4.3, exactly: the ISCSf-ZCBF filter (4.83)-(4.85) on the
# newest range with its 1/4 term, a timer-driven assist, the full retreat at -100 % and the
# ideal chair of eq. (4.76). `zcbf-assist sim --params config/dissertation.yaml` and
# `zcbf-assist reproduce` give the sec. 4.3 figures; the shipped defaults add the guaranteed
# range bound of docs/BOUND.md on top.
assist_node:
  ros__parameters:
    # the corridor mode and its class-K gains (4.85), named so that a change of the shipped
    # defaults (issue 23 item 6: the footprint as the default) leaves this file reproducing
    # sec. 4.3
    mode: corridor
    eta1: 0.5                    # 1/s, (4.85)
    eta2: 0.0
    docking_error_weight: 0.05
    late_reading_allowance: 0.0  # s
    robust_range_bound: false
    estimate_error_weight: 0.25
    max_assist_reverse: 1.25     # m/s: 100 %, the full retreat of (4.83) at h -> 0+
    closing_speed_bound: 1.25
    step_on_input: false
whill_sim_node:
  ros__parameters:
    acceleration_limit: 0.0
    actuation_delay: 0.0
