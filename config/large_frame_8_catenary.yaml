# A large suspended CDPR with sagging cables: a 4.7 m x 13.2 m x 8.4 m frame (l x b x h),
# a 4.4 kg platform (0.30 m x 0.30 m x 0.20 m) and a light fibre cable of 0.0106 kg/m,
# 8 cables, modelled as Irvine's elastic catenary; cables span up to 13 m. The exit points
# are at the frame's top, the attachment points at the platform's top, cable i going from
# corner i of the frame to corner i of the platform, then cables 5-8 from the middle of each
# top edge to the middle of the same edge of the platform. Illustrative cable: E0 = 30 GPa,
# d0 = 4 mm.
/**:
  ros__parameters:
    robot.cable_names: [cable_1, cable_2, cable_3, cable_4, cable_5, cable_6, cable_7, cable_8]
    # a_i, base frame, m; origin at the centre of the floor, z up.
    robot.exit_points: [-2.35, -6.6, 8.4,
                        2.35, -6.6, 8.4,
                        2.35, 6.6, 8.4,
                        -2.35, 6.6, 8.4,
                        0, -6.6, 8.4,
                        2.35, 0, 8.4,
                        0, 6.6, 8.4,
                        -2.35, 0, 8.4]
    # b_i, platform frame, m; origin P at the platform's centre.
    robot.attachment_points: [-0.15, -0.15, 0.1,
                              0.15, -0.15, 0.1,
                              0.15, 0.15, 0.1,
                              -0.15, 0.15, 0.1,
                              0, -0.15, 0.1,
                              0.15, 0, 0.1,
                              0, 0.15, 0.1,
                              -0.15, 0, 0.1]
    robot.platform_mass: 4.4
    robot.gravity: 9.81
    # 0: sqrt(mean |b_i|^2).
    robot.characteristic_length: 0.0
    robot.cable_young_modulus: 30.0e9
    robot.cable_diameter: 0.004
    robot.cable_model: catenary
    robot.cable_mass_per_length: 0.0106
    solver.mu: 50.0
