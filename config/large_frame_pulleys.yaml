# A large suspended 4-cable robot on real winches: swivel pulleys and a centre of mass away
# from P.
#   python -m cdpr_fk_ros.path --params config/large_frame_pulleys.yaml --random 12 \
#       --out IN.csv --wrench-excludes-weight
#   python -m cdpr_fk_ros.bench --params config/large_frame_pulleys.yaml --path IN.csv \
#       --method lm --gravity --cold --out OUT.csv
#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/large_frame_pulleys.yaml \
#       -p wrench_source:=gravity
# Where the numbers come from: the frame (4.5 m x 13.2 m, 8.4 m high), the 4.4 kg platform
# with attachment points on a 0.42 m x 0.42 m square and its centre of mass (12 cm below P,
# 1.5 cm to the side) are those of config/large_frame_com.yaml (the real-platform issue).
# Each cable rises from its winch at the foot of a pillar along the pillar (a vertical
# swivel axis, +z) to a swivel pulley at the top; the radii, 15-50 mm, span the pulleys such
# robots use (GRAB-like 25-30 mm, larger 50 mm ones for thicker ropes): one of each size is
# guessed here. The exit points are where the cables meet their pulleys, on the axes.
/**:
  ros__parameters:
    robot.cable_names: [cable_1, cable_2, cable_3, cable_4]
    robot.exit_points: [-2.25, -6.6, 8.4,
                        2.25, -6.6, 8.4,
                        2.25, 6.6, 8.4,
                        -2.25, 6.6, 8.4]
    robot.attachment_points: [-0.21, -0.21, -0.01,
                              0.21, -0.21, -0.01,
                              0.21, 0.21, -0.01,
                              -0.21, 0.21, -0.01]
    robot.platform_mass: 4.4
    robot.center_of_mass: [0.015, 0.0, -0.12]
    # r_i, m: one value for every pulley, or one per cable.
    robot.pulley_radius: [0.015, 0.025, 0.035, 0.05]
    # a_i: the direction in which each cable travels along its swivel axis as it arrives
    # at the pulley from its winch (3 m values; default 0, 0, 1 each).
    robot.pulley_axes: [0.0, 0.0, 1.0,
                        0.0, 0.0, 1.0,
                        0.0, 0.0, 1.0,
                        0.0, 0.0, 1.0]
    robot.cable_young_modulus: 30.0e9
    robot.cable_diameter: 0.004
    robot.min_tension: 0.5
