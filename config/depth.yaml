# depth_node: D435i depth image -> obstacle_range (REP 117).
depth_node:
  ros__parameters:
    min_range: 0.28
    max_range: 3.0
    percentile: 5.0
    min_points: 50
    stride: 2
    corridor_half_width: 0.4
    corridor_min_height: 0.05
    corridor_max_height: 1.6
    camera_height: 0.6
    camera_pitch: 0.0
    window_fraction: 0.4
    close_hold_time: 1.0
    close_threshold: 0.6
