# The paper's robot with its heavy rope (config/paper_robot_catenary.yaml) over swivel
# pulleys of 25 mm radius on vertical axes (as config/paper_robot_pulleys.yaml; the radius
# is guessed): sagging cables that leave their pulleys tangentially.
#   python -m cdpr_fk_ros.ros.load_bench --params config/paper_robot_catenary_pulleys.yaml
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
    # Irvine's elastic catenary (docs/method.md, "Sagging cables"), kg/m.
    robot.cable_model: catenary
    robot.cable_mass_per_length: 0.1
    # Penalty weight mu of the statics term of Eq. (10) (Table 1: 50); both solvers use it.
    solver.mu: 50.0
