rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    zcbf_assist.config: '{"depth": {"min_range": 0.28, "max_range": 3.0, "range_statistic":
      "objects", "object_min_rows": 4, "object_min_columns": 2, "percentile": 5.0,
      "min_points": 50, "stride": 2, "row_stride": 3, "corridor_half_width": 0.4,
      "corridor_min_height": 0.05, "corridor_max_height": 1.6, "camera_height": 0.6,
      "camera_pitch": 0.0, "camera_roll": 0.0, "dropoff_threshold": 0.08, "dropoff_min_points":
      30, "dropoff_min_columns": 3, "dropoff_max_range": 2.0, "free_min_fraction":
      0.5, "floor_fit": "off", "floor_fit_frames": 30, "floor_fit_every": 15, "floor_fit_max_tilt":
      0.15, "floor_fit_max_height": 0.1, "window_fraction": 0.4, "close_hold_time":
      1.0, "close_threshold": 0.6, "max_range_rate": 3.0, "dark_hold_fraction": 0.2,
      "camera_ahead": 0.5, "camera_to_front": 0.0, "scan_bins": 64, "scan_rate": 30.0,
      "scan_frame_id": "camera_floor_frame", "frame_id": "camera_depth_frame", "max_pixels":
      921600}, "observer": {"alpha1": 3.0, "alpha2": 2.0, "epsilon": 0.5, "jump_threshold":
      0.5, "gap_timeout": 0.5, "settle_time": 1.5, "odom_timeout": 0.2, "odom_jump_threshold":
      0.1, "odom_frame": "odom", "obstacle_frame": "obstacle", "initial_state": null},
      "assist": {"eta1": 2.0, "approach_eta1": 1.0, "eta2": 0.0, "gamma": 0.0001,
      "margin": 0.3, "curvature": 0.01, "simplified_barrier": false, "input_limit":
      100.0, "rate": 100.0, "thread_priority": 50, "joy_timeout": 0.5, "sensor_timeout":
      0.2, "failsafe_deceleration": 1.33, "camera_min_depth": 0.28, "axis_linear":
      1, "scale_linear": 1.0, "axis_angular": 0, "scale_angular": 1.0, "enable_button":
      -1, "require_enable_button": false, "base_frame": "base_link", "output": "both",
      "estimate_error_weight": 0.25, "docking_error_weight": 0.01, "docking_still_time":
      2.0, "robust_range_bound": true, "filter_on_lower_bound": false, "closing_speed_bound":
      0.4, "range_error_bound": 0.03, "actuation_delay": 0.02, "late_reading_allowance":
      0.1, "chair_acceleration_limit": 0.0, "chair_braking_limit": 0.0, "max_assist_reverse":
      0.4, "allow_assist_reverse": true, "step_on_input": true, "mode": "scan", "camera_ahead":
      0.5, "turn_rate_full_scale": 0.8, "footprint": "[[0.7925, 0.277], [-0.1925,
      0.277], [-0.1925, -0.277], [0.7925, -0.277]]", "footprint_clearance": 0.05,
      "hazard_memory_time": 10.0, "observation_sources": [], "sources": []}}'
    zcbf_assist.scenario: fast-approach
  duration:
    nanoseconds: 14000000000
  files:
  - duration:
      nanoseconds: 14000000000
    message_count: 10938
    path: bag.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 10938
  relative_file_paths:
  - bag.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /camera/camera/depth/camera_info
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/CameraInfo
      type_description_hash: RIHS01_b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275
  - message_count: 421
    topic_metadata:
      name: /sim/obstacle
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PointStamped
      type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
  - message_count: 421
    topic_metadata:
      name: /camera/camera/depth/image_rect_raw
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/Image
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
  - message_count: 421
    topic_metadata:
      name: /zcbf/obstacle_range/free
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: RIHS01_b42b62562e93cbfe9d42b82fe5994dfa3d63d7d5c90a317981703f7388adff3a
  - message_count: 421
    topic_metadata:
      name: /zcbf/obstacle_range/own_closing
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PointStamped
      type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
  - message_count: 421
    topic_metadata:
      name: /zcbf/obstacle_range
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: RIHS01_b42b62562e93cbfe9d42b82fe5994dfa3d63d7d5c90a317981703f7388adff3a
  - message_count: 421
    topic_metadata:
      name: /zcbf/obstacle_range/solid
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: RIHS01_b42b62562e93cbfe9d42b82fe5994dfa3d63d7d5c90a317981703f7388adff3a
  - message_count: 421
    topic_metadata:
      name: /zcbf/obstacle_range/dropoff
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Range
      type_description_hash: RIHS01_b42b62562e93cbfe9d42b82fe5994dfa3d63d7d5c90a317981703f7388adff3a
  - message_count: 421
    topic_metadata:
      name: /zcbf/hazard_scan
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/LaserScan
      type_description_hash: RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828
  - message_count: 421
    topic_metadata:
      name: /zcbf/obstacle_estimate
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 1682
    topic_metadata:
      name: /whill/controller/joy
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Joy
      type_description_hash: RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5
  - message_count: 1682
    topic_metadata:
      name: /whill/controller/cmd_vel
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  - message_count: 1682
    topic_metadata:
      name: /zcbf/assist/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/Float64MultiArray
      type_description_hash: RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
  - message_count: 701
    topic_metadata:
      name: /joy
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Joy
      type_description_hash: RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5
  - message_count: 1401
    topic_metadata:
      name: /whill/odom
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  version: 9
