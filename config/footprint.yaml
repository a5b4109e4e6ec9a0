# The scan mode protecting the WHILL Model CR's body, not one point (issue 23 item 2;
# docs/TURNING.md "The footprint"). Each hazard point's barrier (4.79) is of its signed
# distance to the 0.985 x 0.554 m outline (base_link at the drive axle, 0.3 m behind the body's
# centre: WHILL's ros2_whill whill_description/urdf/whill_model_cr2.urdf), kept beyond
# footprint_clearance. docking_error_weight: kappa of (4.85) for the still points; its
# standoff (the chair rests near h = kappa / eta1 beyond the clearance) is 0.02 m at 0.01,
# 0.10 m at the default 0.05, which would close a 0.9 m door to a 0.554 m wide body.
# Use: zcbf-assist sim2d --scenario doorway-turn-after --params config/footprint.yaml,
# or pass it to assist_node (--ros-args --params-file).
assist_node:
  ros__parameters:
    mode: scan
    footprint: "[[0.7925, 0.277], [-0.1925, 0.277], [-0.1925, -0.277], [0.7925, -0.277]]"
    footprint_clearance: 0.05      # m around the body
    docking_error_weight: 0.01
