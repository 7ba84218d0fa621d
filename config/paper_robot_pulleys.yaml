# The paper's robot (config/paper_robot.yaml) on real winches: each cable leaves over a
# swivel pulley of 25 mm radius whose axis is vertical (the cable comes up a pillar from its
# winch). The paper's robot has fixed exit points; the radius is a typical size of the
# pulleys suspended robots use (GRAB's are 25-30 mm), guessed here. The exit points are where
# the cables meet their pulleys. Run as paper_robot.yaml is:
#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/paper_robot_pulleys.yaml
#   python -m cdpr_fk_ros.ros.load_bench --params config/paper_robot_pulleys.yaml
/**:
  ros__parameters:
    # Cable (winch joint) names, as in sensor_msgs/JointState.name. m >= 3.
    robot.cable_names: [cable_1, cable_2, cable_3, cable_4]
    # a_i, base frame, m: x, y, z of cable 1, then cable 2, ... (3 m values).
    robot.exit_points: [-2.12, -1.835, 2.76,
                        2.12, -1.835, 2.76,
                        2.12, 1.835, 2.76,
                        -2.12, 1.835, 2.76]
    # b_i, platform frame, m (3 m values).
    robot.attachment_points: [-0.14, -0.14, 0.10,
                              0.14, -0.14, 0.10,
                              0.14, 0.14, 0.10,
                              -0.14, 0.14, 0.10]
    # m_E, kg (Table 1).
    robot.platform_mass: 5.6
    # r_i, m (one value for every pulley), and the swivel axes (default 0, 0, 1 each).
    robot.pulley_radius: 0.025
    # g, m/s^2 (default 9.81).
    robot.gravity: 9.81
    # r of Eq. (5), m: Table 1's 0.396. The attachment points above are guessed (the paper
    # gives none), and they give sqrt(mean |b_i|^2) = 0.222 m; 0 would mean that value.
    robot.characteristic_length: 0.396
    # E0, Pa (Table 1: 70 GPa).
    robot.cable_young_modulus: 70.0e9
    # d0, m (Table 1: 5 mm); A0 = pi d0^2 / 4.
    robot.cable_diameter: 0.005
    # Plausible tensions of a taut cable, N (Sect. 3: the paper works within 1-86 N). A
    # solution outside them is refused (default: 0 N and 5 % strain, E0 A0 / 20).
    robot.min_tension: 1.0
    robot.max_tension: 86.0
    # Penalty weight mu of the statics term of Eq. (10) (Table 1: 50); both solvers use it.
    solver.mu: 50.0
