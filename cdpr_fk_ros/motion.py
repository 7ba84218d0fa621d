"""How far from quasi-static a motion is, from the poses alone (no IMU).

The statics of the paper hold for a platform at rest; one that accelerates by a needs a
force m a that the model does not have (:mod:`cdpr_fk_ros.dynamics` adds it from an IMU).
Without an IMU, the acceleration is estimated from the last three estimated positions by
their second difference, and reported as a fraction of g: at 0.01 g the inertial force is
1 % of the weight.
"""

import numpy as np

from .typing_ import ArrayLike, FloatArray


def second_difference_acceleration(times: ArrayLike, positions: ArrayLike) -> FloatArray:
    """The acceleration of three positions at three times (second divided difference).

    Parameters
    ----------
    times : array_like, shape (3,)
        s, increasing.
    positions : array_like, shape (3, 3)
        One position per row, m.

    Returns
    -------
    ndarray, shape (3,)
        m/s^2: 2 ((p2 - p1) / (t2 - t1) - (p1 - p0) / (t1 - t0)) / (t2 - t0).

    Raises
    ------
    ValueError
        When the times do not increase or the shapes differ.
    """
    t = np.asarray(times, dtype=float)
    p = np.asarray(positions, dtype=float)
    if t.shape != (3,) or p.shape != (3, 3):
        raise ValueError(f'three times and three positions expected, got shapes {t.shape} '
                         f'and {p.shape}')
    if not (t[0] < t[1] < t[2]):
        raise ValueError(f'times must increase, got {t.tolist()}')
    velocity_late = (p[2] - p[1]) / (t[2] - t[1])
    velocity_early = (p[1] - p[0]) / (t[1] - t[0])
    return 2.0 * (velocity_late - velocity_early) / (t[2] - t[0])
