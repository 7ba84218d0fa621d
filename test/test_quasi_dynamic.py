"""A moving platform: with imu.use_acceleration the fused estimate's uncertainty holds; without,
the quasi-static estimate is off by many of its standard deviations (issue 22)."""

import numpy as np

from cdpr_fk_ros.fusion_bench import moving
from cdpr_fk_ros.robot import load_robot_file

from conftest import PAPER_YAML


def test_the_inertial_wrench_keeps_the_moving_estimate_calibrated():
    robot, params = load_robot_file(PAPER_YAML)
    params = dict(params, **{'noise.length_stddev': 2e-4, 'noise.load_stddev': 0.5,
                             'noise.orientation_stddev': np.radians(0.5)})
    out = moving(robot, params, np.random.default_rng(11), waypoints=120)
    static, dynamic = out[False], out[True]
    assert dynamic[5] == dynamic[6] == static[5] == 120         # every row converged
    # Quasi-static: the 1 m/s^2 tilts the apparent gravity by 6 degrees, far beyond the sd.
    assert static[0][3:5].max() > 10.0
    # Quasi-dynamic: calibrated (120 rows: the RMS of a true z has a spread of about 7 %).
    assert 0.75 < dynamic[0].min() and dynamic[0].max() < 1.3, dynamic[0]
    assert dynamic[1] < static[1] and dynamic[3] < static[3]    # median errors shrink
