# Node settings, each at its default. Pass after the robot file:
#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/paper_robot.yaml \
#       --params-file config/nodes.yaml
# Units are SI (m, N, rad, s). Read-only ones cannot change while the node runs.
fk_node:
  ros__parameters:
    estimator.method: ufknn        # ufknn, ufknn_paper or lm (read-only)
    base_frame: cdpr_base          # frame_id of the published pose: the base frame F_b
    wrench_source: stamped         # stamped: wrench of the same stamp; latest; gravity
    stamp_tolerance: 1.0e-4        # s, largest |wrench stamp - joint_states stamp| paired
    wrench_timeout: 0.5            # s, a JointState waits at most this for its wrench
    input_depth: 1000              # keep-last depth of the best-effort inputs (1 s at 1 kHz)
    marker_period: 0.1             # s between markers messages; 0: no markers
    weights_file: ""               # ufknn .npz: loaded at start if present, saved at exit
    ufknn.hidden: 64               # h, hidden sigmoid units (Table 1)
    ufknn.alpha: 1.0e-5            # learning rate of ufknn_paper (Table 1)
    ufknn.loss_threshold: 0.0      # L_hat to stop at; 0: 1e-4 (ufknn_paper), 1e-12 (ufknn)
    ufknn.max_iterations: 0        # weight updates per solve; 0: 100000 (paper), 30
    ufknn.predictor: true          # ufknn: continuation predictor on warm starts
    ufknn.position_tolerance: 1.0e-9     # m, remaining error to stop at (ufknn)
    ufknn.orientation_tolerance: 1.0e-9  # rad
    ufknn.tension_tolerance: 1.0e-6      # N
    ufknn.seed: 0                  # seed of the initial weights
lm_comparison:
  ros__parameters:
    lm.tolerance: 1.0e-8           # ftol = xtol = gtol of least_squares (Table 1)
    lm.max_evaluations: 50000      # max_nfev (Table 1)
    wrench_source: stamped
    report_dir: cdpr_fk_report     # where the comparison report goes; "": nowhere
    report_max_waypoints: 10000    # newest waypoints kept for the report
winch_sim:
  ros__parameters:
    rate: 50.0                     # Hz, waypoints per second
    loop: false                    # play the path again and again
    length_noise: 0.0              # m, std of Gaussian noise on the lengths
    wait_for_subscribers: 0        # start once joint_states has this many subscribers
    spiral.center: [0.0, 0.0]      # m, axis x, y
    spiral.radius: 0.5             # m
    spiral.z_start: 0.8            # m
    spiral.z_end: 1.8              # m
    spiral.turns: 2.0
    spiral.waypoints: 50
    spiral.orientation: [0.0, 0.0, 0.0]  # rad, roll, pitch, yaw
    spiral.tensions: [0.0]         # N per cable; [0.0]: the paper's 15 18 25 20
    path_file: ""                  # bench input CSV with ground truth to play instead of
                                   # the spiral (e.g. python -m cdpr_fk_ros.path --random N)
