# A large suspended 4-cable robot with a real platform: its centre of mass is away from P.
#   python -m cdpr_fk_ros.path --params config/large_frame_com.yaml --random 12 --out IN.csv
#   python -m cdpr_fk_ros.bench --params config/large_frame_com.yaml --path IN.csv \
#       --method lm --gravity --cold --out OUT.csv
#   ros2 run cdpr_fk_ros fk_node --ros-args --params-file config/large_frame_com.yaml \
#       -p wrench_source:=gravity
# Where the numbers come from: the frame (4.5 m x 13.2 m, 8.4 m high) and the platform
# (4.4 kg, attachment points on a 0.42 m x 0.42 m square) are those of the real-platform
# issue, a SCAMPI-sized frame; the centre of mass 12 cm below P, 11 cm below the attachment
# plane and 1.5 cm to the side, as such platforms are built (a motor or a tool hangs under
# the attachment plate). The cable (Dyneema-like fibre rope, 4 mm, 30 GPa) is a guess.
# Units SI; base frame z up (REP-103), origin at the frame's floor centre.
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
    # c, platform frame, m: 12 cm below P, 1.5 cm to the side.
    robot.center_of_mass: [0.015, 0.0, -0.12]
    robot.cable_young_modulus: 30.0e9
    robot.cable_diameter: 0.004
    robot.min_tension: 0.5
