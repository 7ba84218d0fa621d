# Node settings, each at its default (written by
#   python -m cdpr_fk_ros.ros.contract > config/nodes.yaml
# from cdpr_fk_ros/ros/contract.py and cdpr_fk_ros/methods.py). Pass it after the
# robot file:
#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/paper_robot.yaml \
#       --params-file config/nodes.yaml
# Units are SI (m, N, rad, s). Read-only ones cannot change while the node runs.
fk_node:
  ros__parameters:
    # solver: lm, ufknn, ufknn_paper (read-only)
    estimator.method: "ufknn"
    # frame_id of every output: the base frame F_b (read-only)
    base_frame: "cdpr_base"
    # stamped: the wrench with the JointState stamp; latest: the newest wrench; gravity: no
    #   sensor, gravity alone
    wrench_source: "stamped"
    # the wrench input includes the platform's weight as a force at P (the paper's w_e); false:
    #   it is the external wrench other than the weight, which the model adds at
    #   robot.center_of_mass (required with a centre of mass away from P unless wrench_source
    #   is gravity) (read-only)
    wrench_includes_weight: true
    # largest |wrench stamp - JointState stamp| paired, s
    stamp_tolerance: 0.0001
    # a wrench older than this is not used; a JointState waits at most this for its wrench, s
    wrench_timeout: 0.5
    # a JointState whose stamp is more than this older than the newest one received, or that
    #   has waited more than this in the node (steady clock), is skipped as stale, not
    #   answered, s; 0: answer every one
    max_age: 0.01
    # keep-last depth of the input subscriptions (read-only)
    input_depth: 1000
    # least time between two markers messages, s; 0: none (read-only)
    marker_period: 0.1
    # ufknn: learned weights (.npz), loaded at start if present and saved at shutdown; empty:
    #   none (read-only)
    weights_file: ""
    # diagnostics WARN when the position standard deviation (largest axis) exceeds this, m
    diagnostics.max_position_stddev: 0.005
    # diagnostics WARN when the orientation standard deviation (largest axis) exceeds this, rad
    diagnostics.max_orientation_stddev: 0.02
    # how a imu message is paired with a JointState: stamped: the one whose stamp is nearest,
    #   within imu.stamp_tolerance; latest: the one received last, if it arrived within
    #   imu.stamp_tolerance of the JointState (steady clock: stamps on another clock); off: not
    #   subscribed (read-only)
    imu.pairing: "stamped"
    # largest |imu stamp - JointState stamp| paired (latest: |difference of arrival|), s; none
    #   within it: the solve goes without
    imu.stamp_tolerance: 0.001
    # how a cable_loads message is paired with a JointState: stamped: the one whose stamp is
    #   nearest, within loads.stamp_tolerance; latest: the one received last, if it arrived
    #   within loads.stamp_tolerance of the JointState (steady clock: stamps on another clock);
    #   off: not subscribed (read-only)
    loads.pairing: "stamped"
    # largest |cable_loads stamp - JointState stamp| paired (latest: |difference of arrival|),
    #   s; none within it: the solve goes without
    loads.stamp_tolerance: 0.001
    # how a swivel_encoders message is paired with a JointState: stamped: the one whose stamp
    #   is nearest, within swivels.stamp_tolerance; latest: the one received last, if it
    #   arrived within swivels.stamp_tolerance of the JointState (steady clock: stamps on
    #   another clock); off: not subscribed (read-only)
    swivels.pairing: "stamped"
    # largest |swivel_encoders stamp - JointState stamp| paired (latest: |difference of
    #   arrival|), s; none within it: the solve goes without
    swivels.stamp_tolerance: 0.001
    # calibration log: append the bench input columns (lengths as received, the wrench used,
    #   time and every sensor paired) of every log_every-th solved JointState to this CSV file;
    #   empty: no log (read-only)
    log_file: ""
    # log one solved JointState in this many (read-only)
    log_every: 1
    # penalty weight of the statics term of Eq. (10) (read-only)
    solver.mu: 50.0
    # h, hidden sigmoid units (Table 1) (read-only)
    ufknn.hidden: 64
    # learning rate of ufknn_paper (Table 1) (read-only)
    ufknn.alpha: 1e-05
    # L_hat to stop at; 0: 1e-4 (ufknn_paper) or 1e-12 (ufknn) (read-only)
    ufknn.loss_threshold: 0.0
    # weight updates per solve; 0: 100000 (ufknn_paper), 30 (ufknn) (read-only)
    ufknn.max_iterations: 0
    # ufknn: continuation predictor on warm starts (read-only)
    ufknn.predictor: true
    # ufknn: remaining position error to stop at, m (read-only)
    ufknn.position_tolerance: 1e-09
    # ufknn: remaining orientation error, rad (read-only)
    ufknn.orientation_tolerance: 1e-09
    # ufknn: remaining tension error, N (read-only)
    ufknn.tension_tolerance: 1e-06
    # seed of the initial weights (read-only)
    ufknn.seed: 0
lm_node:
  ros__parameters:
    # solver: lm, ufknn, ufknn_paper (read-only)
    estimator.method: "lm"
    # frame_id of every output: the base frame F_b (read-only)
    base_frame: "cdpr_base"
    # stamped: the wrench with the JointState stamp; latest: the newest wrench; gravity: no
    #   sensor, gravity alone
    wrench_source: "stamped"
    # the wrench input includes the platform's weight as a force at P (the paper's w_e); false:
    #   it is the external wrench other than the weight, which the model adds at
    #   robot.center_of_mass (required with a centre of mass away from P unless wrench_source
    #   is gravity) (read-only)
    wrench_includes_weight: true
    # largest |wrench stamp - JointState stamp| paired, s
    stamp_tolerance: 0.0001
    # a wrench older than this is not used; a JointState waits at most this for its wrench, s
    wrench_timeout: 0.5
    # a JointState whose stamp is more than this older than the newest one received, or that
    #   has waited more than this in the node (steady clock), is skipped as stale, not
    #   answered, s; 0: answer every one
    max_age: 0.01
    # keep-last depth of the input subscriptions (read-only)
    input_depth: 1000
    # least time between two markers messages, s; 0: none (read-only)
    marker_period: 0.1
    # ufknn: learned weights (.npz), loaded at start if present and saved at shutdown; empty:
    #   none (read-only)
    weights_file: ""
    # diagnostics WARN when the position standard deviation (largest axis) exceeds this, m
    diagnostics.max_position_stddev: 0.005
    # diagnostics WARN when the orientation standard deviation (largest axis) exceeds this, rad
    diagnostics.max_orientation_stddev: 0.02
    # how a imu message is paired with a JointState: stamped: the one whose stamp is nearest,
    #   within imu.stamp_tolerance; latest: the one received last, if it arrived within
    #   imu.stamp_tolerance of the JointState (steady clock: stamps on another clock); off: not
    #   subscribed (read-only)
    imu.pairing: "stamped"
    # largest |imu stamp - JointState stamp| paired (latest: |difference of arrival|), s; none
    #   within it: the solve goes without
    imu.stamp_tolerance: 0.001
    # how a cable_loads message is paired with a JointState: stamped: the one whose stamp is
    #   nearest, within loads.stamp_tolerance; latest: the one received last, if it arrived
    #   within loads.stamp_tolerance of the JointState (steady clock: stamps on another clock);
    #   off: not subscribed (read-only)
    loads.pairing: "stamped"
    # largest |cable_loads stamp - JointState stamp| paired (latest: |difference of arrival|),
    #   s; none within it: the solve goes without
    loads.stamp_tolerance: 0.001
    # how a swivel_encoders message is paired with a JointState: stamped: the one whose stamp
    #   is nearest, within swivels.stamp_tolerance; latest: the one received last, if it
    #   arrived within swivels.stamp_tolerance of the JointState (steady clock: stamps on
    #   another clock); off: not subscribed (read-only)
    swivels.pairing: "stamped"
    # largest |swivel_encoders stamp - JointState stamp| paired (latest: |difference of
    #   arrival|), s; none within it: the solve goes without
    swivels.stamp_tolerance: 0.001
    # calibration log: append the bench input columns (lengths as received, the wrench used,
    #   time and every sensor paired) of every log_every-th solved JointState to this CSV file;
    #   empty: no log (read-only)
    log_file: ""
    # log one solved JointState in this many (read-only)
    log_every: 1
    # penalty weight of the statics term of Eq. (10) (read-only)
    solver.mu: 50.0
    # ftol = xtol = gtol of least_squares (Table 1) (read-only)
    lm.tolerance: 1e-08
    # max_nfev of least_squares (Table 1) (read-only)
    lm.max_evaluations: 50000
comparison:
  ros__parameters:
    # where the comparison report is written; empty: nowhere
    report_dir: "cdpr_fk_report"
    # waypoints kept for the report (the newest) (read-only)
    report_max_waypoints: 10000
winch_sim:
  ros__parameters:
    # axis x, y, m (read-only)
    spiral.center: [0.0, 0.0]
    # m (read-only)
    spiral.radius: 0.5
    # first height, m (read-only)
    spiral.z_start: 0.8
    # last height, m (read-only)
    spiral.z_end: 1.8
    # turns (read-only)
    spiral.turns: 2.0
    # waypoints (read-only)
    spiral.waypoints: 50
    # roll, pitch, yaw, rad (read-only)
    spiral.orientation: [0.0, 0.0, 0.0]
    # fixed tensions, N, one per cable; [0.0]: the paper's for 4 cables, 1.4 m_E g / m
    #   otherwise (read-only)
    spiral.tensions: [0.0]
    # bench input CSV with ground truth to play instead of the spiral (e.g. python -m
    #   cdpr_fk_ros.path --random N); empty: the spiral (read-only)
    path_file: ""
    # waypoints per second, Hz (read-only)
    rate: 50.0
    # play the path again and again (read-only)
    loop: false
    # std of Gaussian noise drawn on the lengths, m (read-only)
    length_noise: 0.0
    # start once joint_states has this many subscribers (read-only)
    wait_for_subscribers: 0
    # the published wrench (and path_file's wrench columns) include the platform's weight as a
    #   force at P; false: the external wrench other than the weight (required with
    #   robot.center_of_mass away from P) (read-only)
    wrench_includes_weight: true
    # publish imu (sensor_msgs/Imu) from path_file's imu_* columns, when it has them (read-
    #   only)
    publish_imu: true
    # publish cable_loads (JointState effort, N) from path_file's load_* columns, when it has
    #   them (read-only)
    publish_loads: true
    # publish swivel_encoders (JointState position, rad, names robot.swivel_names) from
    #   path_file's meas_swivel_* columns, when it has them (read-only)
    publish_swivels: true
    # frame_id of the imu messages: the IMU frame (read-only)
    imu_frame: "cdpr_imu"
    # frame_id of every output: the base frame F_b (read-only)
    base_frame: "cdpr_base"
