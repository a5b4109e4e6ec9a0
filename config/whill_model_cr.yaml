# A real WHILL Model CR, for the simulator and for the assist's range bound (docs/BOUND.md).
# From WHILL's ros_whill driver (github.com/WHILL/ros_whill, MIT): the factory speed profile
# (params/initial_speedprofile.yaml) brakes forward motion at 1.25 m/s^2 but accelerates
# backward at 0.34 m/s^2 (and decelerates backward at 0.89); the bound brakes forward motion
# at 1.25 m/s^2 and reverses at 0.34 m/s^2 (with one rate, the slower, a full stick with nothing
# in view was capped at 72 %: it could not stop from 1.25 m/s at 0.34 m/s^2 within the 3 m
# the camera vouches for). The actuation delay is not specified by WHILL:
# 0.1 s is an assumption (serial link, controller) to be measured on your chair (README).
# Use: zcbf-assist sim --params config/whill_model_cr.yaml, or pass it to the nodes.
assist_node:
  ros__parameters:
    chair_acceleration_limit: 0.34   # m/s^2, into reverse
    chair_braking_limit: 1.25        # m/s^2, forward motion braked
    actuation_delay: 0.1             # s
whill_sim_node:
  ros__parameters:
    acceleration_limit: 0.34         # m/s^2 (speeding up and into reverse: the slower rate)
    braking_limit: 1.25              # m/s^2, forward motion braked
    actuation_delay: 0.1             # s
