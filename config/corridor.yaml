# The corridor mode as it was the default before issue 23 item 6 made the footprint-aware scan
# mode the default: the 1-D ISCSf-ZCBF filter (4.83)-(4.85) on obstacle_range with the range
# bound of docs/BOUND.md, the turn passed through, the dissertation's class-K gain (4.85) and
# a docking standoff of kappa/eta1 = 0.1 m. Side by side with the defaults: docs/TURNING.md
# "The footprint as the default".
# Use: zcbf-assist sim --scenario NAME --params config/corridor.yaml,
# or pass it to assist_node (--ros-args --params-file).
assist_node:
  ros__parameters:
    mode: corridor
    eta1: 0.5                      # 1/s, (4.85)
    docking_error_weight: 0.05     # kappa for a still obstacle: rests ~0.1 m beyond the margin
    late_reading_allowance: 0.0    # s
