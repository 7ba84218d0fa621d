"""The estimators by name, built from the parameters of a ROS 2 parameters file.

One factory for the bench, the report and the nodes. Settings are read from the flat
parameters (``solver.mu``, ``lm.*``, ``ufknn.*``); :data:`SETTINGS` holds each one's
default, type and meaning (``config/nodes.yaml`` lists them at their defaults).
"""

from .lm import LMEstimator
from .residual import DEFAULT_MU
from .ufknn import UFKNNEstimator

METHODS = ('lm', 'ufknn', 'ufknn_paper')

#: Settings read from parameters: name -> (default, type, meaning with its unit).
SETTINGS = {
    'solver.mu': (DEFAULT_MU, float, 'penalty weight of the statics term of Eq. (10)'),
    'lm.tolerance': (1e-8, float, 'ftol = xtol = gtol of least_squares (Table 1)'),
    'lm.max_evaluations': (50000, int, 'max_nfev of least_squares (Table 1)'),
    'ufknn.hidden': (64, int, 'h, hidden sigmoid units (Table 1)'),
    'ufknn.alpha': (1e-5, float, 'learning rate of ufknn_paper (Table 1)'),
    'ufknn.loss_threshold': (0.0, float, 'L_hat to stop at; 0: 1e-4 (ufknn_paper) or '
                             '1e-12 (ufknn)'),
    'ufknn.max_iterations': (0, int, 'weight updates per solve; 0: 100000 (ufknn_paper), '
                             '30 (ufknn)'),
    'ufknn.predictor': (True, bool, 'ufknn: continuation predictor on warm starts'),
    'ufknn.position_tolerance': (1e-9, float, 'ufknn: remaining position error to stop at, '
                                 'm'),
    'ufknn.orientation_tolerance': (1e-9, float, 'ufknn: remaining orientation error, rad'),
    'ufknn.tension_tolerance': (1e-6, float, 'ufknn: remaining tension error, N'),
    'ufknn.seed': (0, int, 'seed of the initial weights'),
}


def settings_from_parameters(params):
    """The :data:`SETTINGS` values found in ``params``, defaults elsewhere, type-checked.

    Raises
    ------
    ValueError
        Naming the parameter and the value.
    """
    values = {}
    for name, (default, kind, _) in SETTINGS.items():
        value = params.get(name, default)
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        else:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not ok:
            raise ValueError(f'{name} must be of type {kind.__name__}, got {value!r}')
        values[name] = kind(value)
    return values


def make_estimator(method, robot, params=None):
    """Build the estimator called ``method`` for ``robot``.

    Parameters
    ----------
    method : {'lm', 'ufknn', 'ufknn_paper'}
    robot : Robot
    params : mapping, optional
        Flat parameters (see the module docstring).

    Returns
    -------
    Estimator
    """
    s = settings_from_parameters(params or {})
    if method == 'lm':
        return LMEstimator(robot, mu=s['solver.mu'], tolerance=s['lm.tolerance'],
                           max_evaluations=s['lm.max_evaluations'])
    if method in ('ufknn', 'ufknn_paper'):
        return UFKNNEstimator(
            robot, mode=method, mu=s['solver.mu'], hidden=s['ufknn.hidden'],
            alpha=s['ufknn.alpha'], loss_threshold=s['ufknn.loss_threshold'] or None,
            max_iterations=s['ufknn.max_iterations'] or None, seed=s['ufknn.seed'],
            predictor=s['ufknn.predictor'],
            position_tolerance=s['ufknn.position_tolerance'],
            orientation_tolerance=s['ufknn.orientation_tolerance'],
            tension_tolerance=s['ufknn.tension_tolerance'])
    raise ValueError(f'method must be one of {", ".join(METHODS)}, got {method!r}')
