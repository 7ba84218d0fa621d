"""cdpr_fk_ros: forward geometrico-static estimation for suspended CDPRs (UFKNN and LM).

ROS-free core (numpy and scipy only):

- ``robot``: the robot description and its one loader (ROS 2 parameters YAML);
- ``rotation``: every SO(3) convention (Euler angles, R b, quaternions, small turns);
- ``kinematics``: cable vectors, elastic cables, inverse kinematics, wrench matrix (Eqs.
  1-7), the platform's weight away from P;
- ``catenary``: Irvine's elastic catenary, a sagging cable (span, flexibility, inverses);
- ``pulley``: swivel pulleys (the exit geometry); ``catenary_pulley``: the catenary leaving
  a vertical-axis swivel pulley (its effective span, flexibility and inverses);
- ``cable_models``: the ``CableModel`` protocol and its kernels, ``StraightCable`` and
  ``CatenaryCable``: per cable its rows, pull, derivatives, stiffness and tensions;
- ``residual``: the homogenized loss of Eq. 10 as a residual, with its analytic Jacobian,
  assembled from the robot's cable model (``make_residual``); it holds no state: the
  active set is an argument, each evaluation's cable states a value the caller keeps;
- ``equilibrium``: potential energy, stiffness and stability margin, the energy descent;
- ``admissibility``, ``branches``, ``uncertainty``, ``sensors``, ``fusion``, ``dynamics``,
  ``motion``, ``learned``, ``workspace``: a solution's geometric admissibility, the branch
  watch, the covariance, the optional sensors and their fusion, quasi-dynamic statics, how
  far from quasi-static a motion is, the learned cold start and the workspace samples;
- ``trajectory``: the reference spiral and the ground truth's types (the paths' inverse
  kinematics), the equilibrium under gravity alone; ``columns``: the CSV column names;
  ``pathfile``: reading a path file (rows and sensor columns).

Solvers:

- ``estimator``: the solve result, input checks, the active set of taut cables, the
  checks of a solution and the cold start shared by the solvers;
- ``lm``: the Levenberg-Marquardt baseline; ``ufknn``: the network (Sect. 6);
- ``methods``: the solvers by name, from parameters.

Tools (command-line programs, and what only they use): ``path`` (paths with ground truth,
the path generator), ``csvio`` (the CSV formats), ``bench``, ``report``, ``train`` (the
unsupervised trainer of the network over the workspace or a log), ``sag_bench``,
``loop_bench``, ``fusion_bench``, ``benchmarks``, ``figures``, ``doc_tables``, and the ROS
programs ``demo`` (winch_sim, fk_node, lm_node and comparison in one process) and
``lm_comparison`` (``lm_node`` and ``comparison``, or ``comparison`` alone, with the report).

ROS layer (``cdpr_fk_ros.ros``, importing the core and the solvers only, never a tool):
``contract`` (topics, QoS, parameters, message layouts), ``conversions`` (messages <->
arrays), ``pairing``, ``scheduler``, the estimator node (``fk_node``, ``lm_node``;
``managed``: as lifecycle nodes), ``comparison`` (both against the ground truth; given its
report writer by the programs), ``winch_sim``, ``recording``, ``echo_node``, ``runner`` and
``load_bench``.
"""

import os

# Every matrix here is small (10 x 10 at most per message): a threaded BLAS only costs.
# OpenBLAS's worker threads spin (sched_yield) after each call, which took a whole core
# from fk_node at 1 kHz. Set before numpy and scipy load their BLAS; a value the user set
# is kept. It has no effect when numpy was imported before this package.
for _variable in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_variable, '1')
