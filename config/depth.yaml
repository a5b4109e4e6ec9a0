# depth_node: D435i depth image -> obstacle_range, the nearest hazard ahead (REP 117).
# Every parameter with its unit, bounds and meaning: `zcbf-assist params` (README table).
depth_node:
  ros__parameters:
    min_range: 0.28
    max_range: 3.0
    range_statistic: 'objects'   # the nearest object with support of its own; 'percentile'
    object_min_rows: 4            # 12 px at row_stride 3
    object_min_columns: 2
    percentile: 5.0              # range_statistic 'percentile' only
    min_points: 50
    stride: 2
    row_stride: 3
    corridor_half_width: 0.4
    corridor_min_height: 0.05
    corridor_max_height: 1.6
    # the mounting: measured, or from `zcbf-assist calibrate` (pass its file after this one)
    camera_height: 0.6
    camera_pitch: 0.0
    camera_roll: 0.0
    camera_ahead: 0.5             # m ahead of the drive axle: the close hold follows turns about it
                                  # (odom); the same value as assist_node's camera_ahead
    dropoff_threshold: 0.08
    dropoff_min_points: 30
    dropoff_min_columns: 3
    dropoff_max_range: 2.0
    scan_bins: 64                # hazard_scan: bearings across the field of view
    scan_rate: 30.0              # Hz at most (0: no hazard_scan)
    scan_frame_id: 'camera_floor_frame'
    floor_fit: 'off'             # quoted: YAML reads a bare off as false
    floor_fit_frames: 30
    floor_fit_every: 15
    floor_fit_max_tilt: 0.15
    floor_fit_max_height: 0.1
    window_fraction: 0.4
    close_hold_time: 1.0
    close_threshold: 0.6
