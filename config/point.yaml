# The scan mode protecting one point, as it shipped before issue 23 item 6 made the footprint
# the default: each hazard point's barrier (4.79) is of its distance to the look-ahead point
# (the camera, camera_ahead ahead of the axle), kept beyond margin, with the corridor mode's
# class-K gain (4.85) and docking standoff (config/corridor.yaml). It keeps the camera's point
# out of the margin, not the body: docs/TURNING.md "The footprint".
# Use: zcbf-assist sim2d --scenario NAME --params config/point.yaml
assist_node:
  ros__parameters:
    mode: scan
    footprint: point
    eta1: 0.5                      # 1/s, (4.85)
    approach_eta1: 0.0             # 1/s: eta1 for every hazard
    docking_error_weight: 0.05     # kappa for a still obstacle: rests ~0.1 m beyond the margin
    late_reading_allowance: 0.0    # s
