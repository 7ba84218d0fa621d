"""Training of the UFKNN network over a robot's workspace, or a log: the learned map.

    python -m cdpr_fk_ros.train --params ROBOT.yaml --out WEIGHTS.npz [--max-seconds 300]
        [--samples 1000] [--hidden H] [--rng-seed 0] [--taut-only] [--summary S.json]
        [--margin 0.15] [--heights 0.2 0.8] [--yaw 0.6] [--objective solutions|residual]
    python -m cdpr_fk_ros.train --params ROBOT.yaml --out WEIGHTS.npz --from-log LOG.csv

No ground truth enters: a measurement is only lengths and a wrench. The measurements are

- **the workspace, sampled** (default; :func:`cdpr_fk_ros.workspace.sample_workspace`):
  any cable model, any number of cables. Poses drawn with x, y in the exit points' box
  less ``margin`` of its width on each side, z within ``heights`` of the lowest exit
  point's height, yaw within +/- ``yaw``; lengths that hold them by the robot's own cable
  model; each measurement solved by the seed search (the lowest-energy stable, plausible
  equilibrium; a share of them audited, the others solved from the equilibrium they were
  drawn at). The share of tries kept is printed and in the summary. 4-cable robots are
  sampled with every cable taut (``--taut-only`` for the others too); sampling takes at
  most :data:`SAMPLING_SHARE` of the budget.
- **a log** (``--from-log``): the bench's input CSV of lengths and wrenches recorded on a
  robot; each row is solved the same way (unsolved rows are left out).

The objective (``solutions``, the default) is the network's output against the model's own
solution of each measurement, every output in its scale (position in r, orientation in
rad, tensions in m_E g / m, these weighted by :data:`TENSION_WEIGHT`), so that orientation
and tensions are learned as well as the position. The paper's loss (Eq. 10, homogenized,
``--objective residual``) weighs them little: from a good position its orientation can be
0.01-0.06 rad off and its tensions 8-20 N. The network is the paper's kind, one sigmoid
hidden layer (h = 64), inputs scaled to zero mean and unit spread over the samples. The
optimizer is Levenberg-Marquardt by variable projection: the output layer V, linear, is
the least squares for each [W B], so the steps run on [W B] alone (h (m + 7) weights).

The trainer also records where its seed search met more than one stable equilibrium
(:class:`cdpr_fk_ros.learned.LearnedSites`): near those measurements a learned cold start
also tries the seeds and reports the lowest in energy.

The weights file (``.npz``, no pickle) is the one ``ufknn`` loads (bench ``--weights-in``,
node ``weights_file``); it records the robot and cable model it was trained for, which
``ufknn`` checks, the workspace and the sites. With it, a cold solve starts from the
network's prediction (:mod:`cdpr_fk_ros.learned`), before any seed search.
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve

from .bench import model_rows
from .csvio import read_path_csv
from .methods import make_estimator
from .path import WORKSPACE_HEIGHTS, WORKSPACE_MARGIN, WORKSPACE_YAW
from .robot import RobotDescriptionError, load_robot_file
from .workspace import sample_workspace


#: The ``solutions`` objective's weight of the tension errors (in m_E g / m) against the
#: pose's (position in r, orientation in rad). The tensions vary steeply where the cables'
#: directions are nearly dependent; at full weight they take the network's capacity from
#: the pose, which the cold start needs most (it does not use the predicted tensions):
#: 0.03 gave 4.97 mm against 5.74 mm at 0.1 (800 samples), tensions 2.5 N against 2.3 N.
TENSION_WEIGHT = 0.03
#: ... and of the orientation errors (rad) against the position's (in r): with 64 hidden
#: units the fit shares them, and the position is what the acceptance asks most of (on a
#: 4-cable robot tilting up to 1 rad, 0.4 gave a median 4.3 mm and 0.023 rad against 5.3
#: mm and 0.021 rad at 1, 800 samples).
ORIENTATION_WEIGHT = 0.4
#: Sampling takes at most this share of the trainer's budget. Training stops early (its
#: held-out loss no longer improves) in 10-40 s on 500-1000 samples of a 4-cable robot,
#: so the samples, which set the accuracy, get most of the time.
SAMPLING_SHARE = 0.85
#: Early stopping: every HOLD_OUT-th training measurement is held out (when there are at
#: least 10 such), and training stops when their loss has not improved for PATIENCE steps.
HOLD_OUT = 7
PATIENCE = 400


def _residuals(problem, outputs, targets):
    return np.array([problem.residual(y, t) for y, t in zip(outputs, targets)])


def _jacobian(problem, net, xn, hidden, outputs, targets):
    """d(residuals)/d(weights [W B; V]), shape (N * n_r, n_weights)."""
    count = len(xn)
    # evaluate reuses its Jacobian array from call to call: copy each one.
    dr_dy = np.array([problem.evaluate(y, t)[1].copy() for y, t in zip(outputs, targets)])
    scaled = dr_dy * net.scale[None, None, :]                       # (N, n_r, n_out)
    d_output = np.einsum('kru,kj->kruj', scaled, hidden).reshape(count, scaled.shape[1], -1)
    through = (scaled @ net.output) * (hidden * (1.0 - hidden))[:, None, :]    # (N, n_r, h)
    d_input = np.einsum('krj,ki->krji', through, xn).reshape(count, scaled.shape[1], -1)
    return np.concatenate([d_input, d_output], axis=2).reshape(-1, d_input.shape[2]
                                                               + d_output.shape[2])


def _output_layer(hidden, goals):
    """V minimizing sum_k |V sigma_k - z_k|^2 (a hair of ridge), and the errors."""
    gram = hidden.T @ hidden
    gram.flat[::len(gram) + 1] += 1e-10 * np.trace(gram) / len(gram) + 1e-300
    output = cho_solve(cho_factor(gram), hidden.T @ goals).T
    return output, hidden @ output.T - goals


def _fit_solutions(net, xn, goals, deadline, max_steps, progress, start, check=None):
    """Fit the scaled outputs, sum_k |V sigma(W x_k) - z_k|^2, by variable projection.

    With ``check`` = (inputs, goals) held out: stop when their loss has not improved for
    :data:`PATIENCE` steps, and keep the weights where it was lowest (early stopping).

    V enters linearly: for each [W B] it is the least squares (:func:`_output_layer`), so
    Levenberg-Marquardt runs on [W B] alone (:func:`_normal_system`, :func:`_fit_step`).
    An input that does not vary over the samples (the wrench under gravity alone) only
    adds to the bias, which the bias input does already: its weights keep their values,
    and the steps run on the others' (under gravity 5 of 11 columns, a normal matrix 5
    times smaller).
    """
    varies = xn.max(axis=0) > xn.min(axis=0)
    varies[-1] = True                                   # the bias input, 1
    active = np.flatnonzero(varies)
    count = len(xn)
    hidden = net.forward(xn)[0]
    net.output[:], errors = _output_layer(hidden, goals)
    current = (hidden, errors, float((errors * errors).sum()))
    damping = 1e-3
    steps = 0
    best = (math.inf, net.copy_weights(), 0)
    # At least one step, however little of the budget sampling left.
    while steps < max_steps and (not steps or time.monotonic() < deadline) and \
            damping < 1e10:
        if check is not None:
            error = net.forward(check[0])[0] @ net.output.T - check[1]
            held = float((error * error).sum())
            if held < best[0]:
                best = (held, net.copy_weights(), steps)
            elif steps - best[2] > PATIENCE:
                break
        system = _normal_system(net, current[0], current[1], xn[:, active])
        current, damping = _fit_step(net, xn, goals, active, system, current, damping)
        steps += 1
        if progress is not None:
            progress(steps, time.monotonic() - start, current[2] / count)
    loss = current[2]
    if check is not None and best[0] < math.inf:
        error = net.forward(check[0])[0] @ net.output.T - check[1]
        if float((error * error).sum()) > best[0]:
            net.restore_weights(best[1])
            error = net.forward(xn)[0] @ net.output.T - goals
            loss = float((error * error).sum())
    return loss, steps


def _normal_system(net, hidden, errors, xn_active):
    """The Gauss-Newton normal matrix, gradient and the diagonal that damps it, of the
    output errors over [W B]'s varying columns, with the Jacobian at fixed V (Kaufman's):
    dz_u/dW(j, i) = V(u, j) sigma'_j x_i. With M_k(j, i) = sigma'_kj x_ki and G = V^T V
    the normal matrix is G_jj' (M^T M)(j, i; j', i'), built without the Jacobian."""
    count, n1 = xn_active.shape
    h = net.output.shape[1]
    slope = hidden * (1.0 - hidden)
    rows = (slope[:, :, None] * xn_active[:, None, :]).reshape(count, h * n1)
    gram = net.output.T @ net.output
    normal = ((rows.T @ rows).reshape(h, n1, h, n1)
              * gram[:, None, :, None]).reshape(h * n1, h * n1)
    gradient = (((errors @ net.output) * slope).T @ xn_active).ravel()
    diagonal = np.diag(normal) + 1e-12 * np.diag(normal).max()
    return normal, gradient, diagonal


def _fit_step(net, xn, goals, active, system, current, damping):
    """One Levenberg-Marquardt step on [W B]'s ``active`` columns, V the least squares at
    each trial, the damping raised fourfold until the loss falls (then lowered threefold).

    Returns ((hidden, errors, loss) after the step, the damping); ``current`` and the
    weights unchanged when no damping below 1e10 lowered the loss.
    """
    normal, gradient, diagonal = system
    hidden, errors, loss = current
    h, n1 = net.output.shape[1], len(active)
    saved = net.copy_weights()
    while damping < 1e10:
        lhs = normal.copy()
        lhs.flat[::len(lhs) + 1] += damping * diagonal
        try:
            step = -cho_solve(cho_factor(lhs), gradient)
        except LinAlgError:
            damping *= 4.0
            continue
        trial = saved[0].copy()
        trial[:, active] += step.reshape(h, n1)
        net.restore_weights((trial, saved[1]))
        new_hidden = net.forward(xn)[0]
        try:
            output, new_errors = _output_layer(new_hidden, goals)
        except LinAlgError:
            new_errors = None
        new_loss = math.inf if new_errors is None else float((new_errors ** 2).sum())
        if new_loss < loss:
            net.output[:] = output
            return (new_hidden, new_errors, new_loss), max(damping / 3.0, 1e-9)
        net.restore_weights(saved)
        damping *= 4.0
    return current, damping


def label(estimator, inputs, max_seconds=math.inf):
    """Solve each measurement from a cold start (the seed search: the lowest-energy
    stable, plausible equilibrium); return (kept inputs, their solutions, several
    equilibria met?). Unsolved measurements are left out; so are those after the time."""
    m = estimator.robot.m
    deadline = time.monotonic() + max_seconds
    kept = []
    try:
        with estimator.learned_map_set_aside():
            for x in inputs:
                if time.monotonic() > deadline:
                    break
                estimator.reset()
                result = estimator.solve(x[:m], x[m:])
                if result.converged:
                    kept.append((x, result.solution.copy(), result.solutions > 1))
    finally:
        estimator.reset()
    if not kept:
        raise ValueError(f'none of {len(inputs)} measurements could be solved')
    inputs, solutions, multiple = (np.array(c) for c in zip(*kept))
    return inputs, solutions, multiple.astype(bool)


def train(estimator, inputs, max_seconds=300.0, max_steps=100000, progress=None,
          solutions=None, multiple=None, objective='solutions', audited=None):
    """Train ``estimator``'s network on measurements, without truth; return a summary.

    Parameters
    ----------
    estimator : UFKNNEstimator
        ``ufknn`` mode; its network is re-initialized here.
    inputs : ndarray, shape (N, m + 6)
        Measurements [lengths; wrench], m, N and N m.
    max_seconds : float
        Wall-time budget, s (labelling included).
    max_steps : int
        Levenberg-Marquardt steps at most.
    progress : callable, optional
        Called as progress(step, elapsed, loss) after each step.
    solutions : ndarray, shape (N, n_unknowns), optional
        ``objective='solutions'``: the measurements' equilibria, as the sampler found
        them (:func:`cdpr_fk_ros.workspace.sample_workspace`); else they are solved here
        (:func:`label`).
    multiple : ndarray of bool, shape (N,), optional
        With ``solutions``: where more than one stable equilibrium was met.
    audited : ndarray of bool, shape (N,), optional
        With ``solutions``: the measurements the seed search solved, which alone say
        whether there were several equilibria (``WorkspaceSamples.audited``): the sites of
        the learned map (:class:`cdpr_fk_ros.learned.LearnedSites`) are those. Default:
        all of them.
    objective : {'solutions', 'residual'}
        ``solutions`` (default): the network regresses the model's own solutions of the
        measurements, every output in its scale (position in r, orientation in rad,
        tensions in m_E g / m), so that all three are learned; ``residual``: the paper's
        loss |r(y(x_k), x_k)|^2 (Eq. 10), which weighs orientation and tensions little.

    Returns
    -------
    dict
        ``loss`` (mean per measurement at the end, of the objective), ``loss_start`` (that
        of a network that outputs the first solution everywhere), ``steps``, ``seconds``,
        ``samples`` (trained on), ``multiple`` (of them with several equilibria).
    """
    if estimator.paper:
        raise ValueError('train needs the ufknn mode, not ufknn_paper')
    if objective not in ('solutions', 'residual'):
        raise ValueError(f"objective must be 'solutions' or 'residual', got {objective!r}")
    start = time.monotonic()
    inputs = np.asarray(inputs, dtype=float)
    if objective == 'residual':
        return _train_residual(estimator, inputs, max_seconds, max_steps, progress, start)
    inputs, solutions, multiple, audited = _labels(estimator, inputs, solutions, multiple,
                                                   audited, max_seconds)
    net, summary, fit = _train_solutions(estimator, inputs, solutions, start + max_seconds,
                                         max_steps, progress, start)
    estimator.adopt_learned_map(net, inputs[audited], multiple[audited])
    summary.update({'loss': fit['loss'], 'loss_start': fit['loss_start'],
                    'steps': fit['steps'], 'seconds': time.monotonic() - start,
                    'samples': len(inputs), 'multiple': int(np.sum(multiple)),
                    'audited': int(np.sum(audited)), 'held_out': fit['held_out']})
    return summary


def _labels(estimator, inputs, solutions, multiple, audited, max_seconds):
    """:func:`train`'s inputs, solutions, multiple and audited: labelled here
    (:func:`label`, in 0.8 of ``max_seconds``) without solutions; none multiple and all
    audited when not given."""
    if solutions is None:
        inputs, solutions, multiple = label(estimator, inputs, 0.8 * max_seconds)
    elif multiple is None:
        multiple = np.zeros(len(inputs), dtype=bool)
    audited = np.ones(len(inputs), dtype=bool) if audited is None else \
        np.asarray(audited, dtype=bool)
    return inputs, solutions, multiple, audited


def _train_solutions(estimator, inputs, solutions, deadline, max_steps, progress, start):
    """The ``solutions`` objective of :func:`train`: a network fitted to the solutions,
    every output in its scale, with early stopping on every HOLD_OUT-th measurement.
    Returns (the network, its :func:`prediction_errors`, the fit's ``loss``,
    ``loss_start``, ``steps`` and ``held_out``)."""
    estimator.reset()
    net = _place(estimator, inputs, solutions[0])
    xn = np.array([net.normalize(x) for x in inputs])
    weights = np.ones(net.offset.shape)
    weights[3:6] = ORIENTATION_WEIGHT
    weights[6:] = TENSION_WEIGHT
    goals = weights * (solutions - net.offset) / net.scale
    loss_start = float((goals * goals).sum())
    # Every HOLD_OUT-th measurement is held out for early stopping (with enough of them).
    held = np.arange(len(xn)) % HOLD_OUT == HOLD_OUT - 1
    if held.sum() < 10:
        held[:] = False
    loss, steps = _fit_solutions(net, xn[~held], goals[~held], deadline, max_steps, progress,
                                 start, (xn[held], goals[held]) if held.any() else None)
    net.output /= weights[:, None]              # the weighted outputs back to y's scale
    errors = (net.forward(xn)[1] - solutions) * weights / net.scale
    loss = float((errors * errors).sum())
    check = held if held.any() else np.ones(len(xn), dtype=bool)
    fit = {'loss': loss / len(inputs), 'loss_start': loss_start / len(inputs),
           'steps': steps, 'held_out': int(held.sum())}
    return net, prediction_errors(estimator, net, inputs[check], solutions[check]), fit


def prediction_errors(estimator, net, inputs, solutions):
    """The network's errors against solutions: median and 95th percentile of the position
    (m, distance), orientation (rad, largest angle) and tension (N, largest) errors."""
    problem = estimator.problem
    outputs = np.array([net.forward(net.normalize(x))[1] for x in inputs])
    position = np.linalg.norm(outputs[:, :3] - solutions[:, :3], axis=1)
    orientation = np.abs(outputs[:, 3:6] - solutions[:, 3:6]).max(axis=1)
    tension = np.array([np.abs(problem.tensions(y, x)[0] - problem.tensions(s, x)[0]).max()
                        for y, s, x in zip(outputs, solutions, inputs)])
    summary = {}
    for name, values in (('position', position), ('orientation', orientation),
                         ('tension', tension)):
        summary[f'{name}_median'], summary[f'{name}_p95'] = (
            float(v) for v in np.percentile(values, [50, 95]))
    return summary


def _place(estimator, inputs, first):
    """A network to train (:meth:`~cdpr_fk_ros.ufknn.UFKNNEstimator.fresh_network`): input
    scaling over the samples, outputs at ``first``, random W, zero B and V."""
    net = estimator.fresh_network()
    spread = inputs.std(axis=0)
    net.x_ref[:] = inputs.mean(axis=0)
    net.x_scale[:] = np.where(spread > 1e-9 * np.abs(inputs).max(axis=0).clip(1e-300),
                              spread, net.x_scale)
    net.offset[:] = first
    net.output[:] = 0.0
    rng = np.random.default_rng(estimator.seed_value)
    net.weights[...] = rng.normal(0.0, 1.0 / math.sqrt(inputs.shape[1]), net.weights.shape)
    net.bias[:] = 0.0
    return net


def _train_residual(estimator, inputs, max_seconds, max_steps, progress, start):
    """The paper's loss (Eq. 10, homogenized), by Levenberg-Marquardt on the weights."""
    problem = estimator.problem
    m = estimator.robot.m
    # A first solution, by the model alone, places the outputs: no label is involved.
    first = None
    for x in inputs:
        estimator.reset()
        result = estimator.solve(x[:m], x[m:])
        if result.converged:
            first = result.solution
            break
    if first is None:
        raise ValueError('no measurement could be solved to place the outputs')
    estimator.reset()
    net = _place(estimator, inputs, first)
    xn = np.array([net.normalize(x) for x in inputs])
    targets = np.array([problem.target(x) for x in inputs])
    hidden, outputs = net.forward(xn)
    residuals = _residuals(problem, outputs, targets)
    loss = float((residuals * residuals).sum())
    loss_start = loss
    damping = 1e-2
    steps = 0
    while steps < max_steps and time.monotonic() - start < max_seconds and damping < 1e10:
        jac = _jacobian(problem, net, xn, hidden, outputs, targets)
        gradient = jac.T @ residuals.ravel()
        normal = jac.T @ jac
        saved = net.copy_weights()
        flat = np.concatenate([saved[0].ravel(), saved[1].ravel()])
        while damping < 1e10:
            lhs = normal + damping * np.diag(np.diag(normal) + 1e-12)
            try:
                step = -cho_solve(cho_factor(lhs), gradient)
            except LinAlgError:
                damping *= 4.0
                continue
            trial = flat + step
            k = saved[0].size
            net.restore_weights((trial[:k].reshape(saved[0].shape),
                                 trial[k:].reshape(saved[1].shape)))
            new_hidden, new_outputs = net.forward(xn)
            new_residuals = _residuals(problem, new_outputs, targets)
            new_loss = float((new_residuals * new_residuals).sum())
            if new_loss < loss:
                hidden, outputs, residuals, loss = (new_hidden, new_outputs, new_residuals,
                                                    new_loss)
                damping = max(damping / 3.0, 1e-9)
                break
            net.restore_weights(saved)
            damping *= 4.0
        steps += 1
        if progress is not None:
            progress(steps, time.monotonic() - start, loss / len(inputs))
    estimator.adopt_learned_map(net, inputs, np.zeros(len(inputs), dtype=bool))
    return {'loss': loss / len(inputs), 'loss_start': loss_start / len(inputs),
            'steps': steps, 'seconds': time.monotonic() - start, 'samples': len(inputs),
            'multiple': 0}


def _progress_bar(budget):
    def show(step, elapsed, loss):
        done = min(1.0, elapsed / budget)
        bar = '#' * int(30 * done)
        print(f'\r[{bar:<30}] {elapsed:5.0f}/{budget:.0f} s  step {step:5d}  '
              f'loss {loss:.3e}', end='', file=sys.stderr, flush=True)
    return show


def _parser():
    """The command line's arguments."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.train',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', required=True, help='robot parameters YAML file')
    parser.add_argument('--out', required=True, help='weights file (.npz)')
    parser.add_argument('--max-seconds', type=float, default=300.0, help='s')
    parser.add_argument('--from-log', help='bench input CSV of lengths and wrenches')
    parser.add_argument('--gravity', action='store_true',
                        help="--from-log: no external wrench beyond the platform's weight "
                             '(the wrench columns are ignored)')
    parser.add_argument('--wrench-excludes-weight', action='store_true',
                        help="--from-log: the wrench columns are the external wrench other "
                             "than the platform's weight (as bench's)")
    parser.add_argument('--samples', type=int, default=1000,
                        help='workspace measurements to train on')
    parser.add_argument('--hidden', type=int, default=None,
                        help="h, sigmoid units (default: the file's ufknn.hidden, or 64)")
    parser.add_argument('--rng-seed', type=int, default=0)
    parser.add_argument('--margin', type=float, default=WORKSPACE_MARGIN,
                        help="share of the exit points' box width left out on each side")
    parser.add_argument('--heights', type=float, nargs=2, default=WORKSPACE_HEIGHTS,
                        help="z range, shares of the lowest exit point's height")
    parser.add_argument('--yaw', type=float, default=WORKSPACE_YAW, help='|yaw| at most, rad')
    parser.add_argument('--taut-only', action='store_true',
                        help='sample only equilibria with every cable taut')
    parser.add_argument('--objective', choices=('solutions', 'residual'), default='solutions',
                        help="regress the model's solutions (default) or the paper's loss")
    parser.add_argument('--summary', help='also write the summary as JSON to this file')
    return parser


def main(argv=None):
    """Command line; see the module docstring."""
    args = _parser().parse_args(argv)
    try:
        robot, params = load_robot_file(args.params)
    except RobotDescriptionError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    settings = dict(params)
    if args.hidden is not None:
        settings['ufknn.hidden'] = args.hidden
    estimator = make_estimator('ufknn', robot, settings)
    began = time.monotonic()
    try:
        inputs, labels, sampling, workspace = _measurements(args, robot, estimator)
        budget = args.max_seconds - (time.monotonic() - began)
        summary = train(estimator, inputs, budget, progress=_progress_bar(budget),
                        objective=args.objective, **labels)
    except ValueError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    print(file=sys.stderr)
    summary.update(sampling, objective=args.objective)
    summary['total_seconds'] = time.monotonic() - began
    estimator.save(args.out, workspace=json.dumps(workspace))
    if args.summary:
        with open(args.summary, 'w', encoding='utf-8') as stream:
            json.dump(summary, stream, indent=1)
    _print_summary(summary, args.out)
    return 0


def _measurements(args, robot, estimator):
    """The measurements to train on: the log's (``--from-log``), else sampled in the
    workspace (:func:`cdpr_fk_ros.workspace.sample_workspace`), with their solutions.

    Returns
    -------
    (inputs, labels, sampling, workspace)
        ``labels``: the sampler's ``solutions``, ``multiple`` and ``audited`` for
        :func:`train` (None each: not known); ``sampling``: the sampler's counts for the
        summary; ``workspace``: the description saved with the weights.

    Raises
    ------
    ValueError
        A log that cannot be read, or a workspace without equilibria.
    """
    labels = dict.fromkeys(('solutions', 'multiple', 'audited'))
    if args.from_log:
        rows = model_rows(robot, read_path_csv(args.from_log, robot.m), args.gravity,
                          not args.wrench_excludes_weight)
        inputs = np.array([np.concatenate([r.lengths, r.wrench]) for r in rows
                           if not r.error])
        return inputs, labels, {}, {'log': args.from_log, 'rows': len(inputs)}
    # Sampling takes at most SAMPLING_SHARE of the budget; the rest trains. A 4-cable
    # robot is worked with every cable taut.
    found = sample_workspace(estimator, args.samples,
                             rng=np.random.default_rng(args.rng_seed),
                             margin=args.margin, heights=tuple(args.heights),
                             yaw=args.yaw, max_seconds=SAMPLING_SHARE * args.max_seconds,
                             taut_only=args.taut_only or robot.m == 4)
    sampling = {'tried': found.tried, 'kept': len(found),
                'audited': int(found.audited.sum()),
                'kept_share': found.kept_share, 'sampling_seconds': found.seconds}
    print(f'sampled {len(found)} equilibria from {found.tried} tries '
          f'({100 * found.kept_share:.0f} % kept; {found.audited.sum()} audited by the '
          f'seed search) in {found.seconds:.1f} s', file=sys.stderr)
    if len(found) < args.samples:
        print(f'warning: found {len(found)} of {args.samples} stable equilibria in the '
              f'workspace in {found.seconds:.0f} s: training on those', file=sys.stderr)
    if args.objective == 'solutions':
        labels = {'solutions': found.solutions, 'multiple': found.multiple,
                  'audited': found.audited}
    workspace = {'margin': args.margin, 'heights': list(args.heights), 'yaw': args.yaw,
                 'samples': args.samples, 'rng_seed': args.rng_seed,
                 'taut_only': args.taut_only or robot.m == 4}
    return found.inputs, labels, sampling, workspace


def _print_summary(summary, out):
    """The summary in words, on stdout."""
    print(f'trained on {summary["samples"]} measurements, {summary["steps"]} steps in '
          f'{summary["seconds"]:.0f} s: mean loss {summary["loss_start"]:.3e} -> '
          f'{summary["loss"]:.3e}; several equilibria met at {summary["multiple"]}; '
          f'weights written to {out}')
    if 'position_median' in summary:
        print(f'prediction errors on {summary["held_out"] or summary["samples"]} held-out '
              f'measurements (median / p95): position {1e3 * summary["position_median"]:.2f}'
              f' / {1e3 * summary["position_p95"]:.2f} mm, orientation '
              f'{summary["orientation_median"]:.4f} / {summary["orientation_p95"]:.4f} rad, '
              f'tension {summary["tension_median"]:.3f} / {summary["tension_p95"]:.3f} N')


if __name__ == '__main__':
    sys.exit(main())
