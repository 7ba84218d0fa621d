# A large suspended 4-cable robot with sagging cables that leave their winches over swivel
# pulleys, and a real platform (its centre of mass away from P).
#   python -m cdpr_fk_ros.path --params config/large_frame_catenary_pulleys.yaml \
#       --z-start 4.0 --z-end 5.5 --radius 0.5 --tensions 20 20 20 20 \
#       --wrench-excludes-weight --out IN.csv
#   python -m cdpr_fk_ros.bench --params config/large_frame_catenary_pulleys.yaml \
#       --path IN.csv --method lm --wrench-excludes-weight --out OUT.csv
# Where the numbers come from: the frame (4.5 m x 13.2 m, 8.4 m high), the platform (4.4 kg,
# attachment points on a 0.42 m x 0.42 m square, centre of mass 12 cm below P and 1.5 cm to
# the side) and the pulleys (15-50 mm in radius, one per cable) are those of the
# real-platform issue (config/large_frame_com.yaml); the cable (a light fibre rope of
# 0.0106 kg/m, 4 mm, 30 GPa) is config/large_frame_catenary.yaml's, an illustrative guess.
# Each pulley is 25 mm in radius on a vertical swivel axis: the cable comes up a pillar of
# the frame from a winch below (axis [0, 0, 1]), meets the pulley at the exit point D_i,
# wraps it and hangs as a catenary to the platform. A catenary over a pulley needs a
# vertical axis ([0, 0, 1] or [0, 0, -1]).
# Units SI; base frame z up (REP-103), origin at the frame's floor centre.
/**:
  ros__parameters:
    robot.cable_names: [cable_1, cable_2, cable_3, cable_4]
    # D_i, where each cable meets its pulley, base frame, m.
    robot.exit_points: [-2.25, -6.6, 8.4,
                        2.25, -6.6, 8.4,
                        2.25, 6.6, 8.4,
                        -2.25, 6.6, 8.4]
    # b_i, platform frame, m; origin P at the platform's centre.
    robot.attachment_points: [-0.21, -0.21, -0.01,
                              0.21, -0.21, -0.01,
                              0.21, 0.21, -0.01,
                              -0.21, 0.21, -0.01]
    robot.platform_mass: 4.4
    robot.gravity: 9.81
    # c, platform frame, m: 12 cm below P, 1.5 cm to the side.
    robot.center_of_mass: [0.015, 0.0, -0.12]
    # 0: sqrt(mean |b_i|^2).
    robot.characteristic_length: 0.0
    robot.cable_young_modulus: 30.0e9
    robot.cable_diameter: 0.004
    robot.cable_model: catenary
    robot.cable_mass_per_length: 0.0106
    # r_i, m (one value for all cables), and the swivel axes a_i (unit, base frame).
    robot.pulley_radius: 0.025
    robot.pulley_axes: [0.0, 0.0, 1.0,
                        0.0, 0.0, 1.0,
                        0.0, 0.0, 1.0,
                        0.0, 0.0, 1.0]
    robot.min_tension: 0.5
    solver.mu: 50.0
