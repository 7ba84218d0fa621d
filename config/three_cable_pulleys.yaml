# A 3-cable suspended robot over swivel pulleys, with a centre of mass away from P.
#   python -m cdpr_fk_ros.path --params config/three_cable_pulleys.yaml --random 12 \
#       --out IN.csv --wrench-excludes-weight
#   python -m cdpr_fk_ros.bench --params config/three_cable_pulleys.yaml --path IN.csv \
#       --method lm --gravity --cold --out OUT.csv
# Where the numbers come from: a triangular frame of 3 m sides, 3 m high, like the
# 3-cable suspended robots of the literature (a camera or a tool carried by 3 winches); a
# triangular 2 kg platform of 0.15 m circumradius whose centre of mass hangs 5 cm below P
# (a tool under the plate); 20 mm pulleys on vertical axes; 3 mm steel cable (E0 about
# 100 GPa for a wire rope). All guessed, none measured.
/**:
  ros__parameters:
    robot.cable_names: [winch_a, winch_b, winch_c]
    robot.exit_points: [1.732, 0.0, 3.0,
                        -0.866, 1.5, 3.0,
                        -0.866, -1.5, 3.0]
    robot.attachment_points: [0.15, 0.0, 0.0,
                              -0.075, 0.1299, 0.0,
                              -0.075, -0.1299, 0.0]
    robot.platform_mass: 2.0
    robot.center_of_mass: [0.0, 0.0, -0.05]
    robot.pulley_radius: 0.02
    robot.cable_young_modulus: 100.0e9
    robot.cable_diameter: 0.003
    robot.min_tension: 0.5
