# The paper's robot (Mishra & Caro, Sect. 7, Table 1) with sagging cables: a heavy rope of
# 0.1 kg/m, modelled as Irvine's elastic catenary. Everything else is config/paper_robot.yaml.
# One file for every node and tool:
#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/paper_robot.yaml
#   python -m cdpr_fk_ros.bench --params config/paper_robot.yaml --path IN.csv --method lm
# Units are SI (m, kg, N, Pa, rad, s). Base frame: origin at the centre of the floor of the
# frame, z up (REP-103); platform frame: origin P at the platform's geometric centre.
#
# The paper gives only the frame's size (4.24 m x 3.67 m x 2.76 m, l x b x h) and the
# platform's (0.28 m x 0.28 m x 0.20 m), not the coordinates: the exit points a_i are put at
# the frame's four top corners and the attachment points b_i at the platform's four top
# corners, cable i going from corner i of the frame to the same corner of the platform.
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
    # Irvine's elastic catenary (docs/method.md, "Sagging cables"), kg/m.
    robot.cable_model: catenary
    robot.cable_mass_per_length: 0.1
    # Penalty weight mu of the statics term of Eq. (10) (Table 1: 50); both solvers use it.
    solver.mu: 50.0
