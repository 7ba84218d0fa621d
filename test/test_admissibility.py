"""Geometric admissibility: the workspace box, crossing cables (straight and sagging), cables
through the platform's body (a solid and a flat one), and the cold start that goes on to
an admissible equilibrium."""

import math
import re

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial import cKDTree

from cdpr_fk_ros.admissibility import (Admissibility, BODY_SHRINK, body_faces,
                                       CURVE_TOLERANCE, segment_distance)
from cdpr_fk_ros.catenary import inverse_kinematics
from cdpr_fk_ros.equilibrium import potential_energy, relax, stability_margin
from cdpr_fk_ros.estimator import Status
from cdpr_fk_ros.kinematics import rotation_matrix
from cdpr_fk_ros.methods import make_estimator
from cdpr_fk_ros.robot import (load_robot_file, robot_from_parameters,
                               RobotDescriptionError)

from conftest import PAPER_YAML, random_robot_parameters

GRAVITY_LENGTHS = np.full(4, 3.4)
PAPER_CATENARY_YAML = PAPER_YAML.parent / 'paper_robot_catenary.yaml'


def paper_parameters(attachment_z=0.10, path=PAPER_YAML, **extra):
    """The paper robot's parameters with its attachment points at another height (m, in
    the platform frame), and any other keys."""
    params = {k: v for k, v in load_robot_file(path)[1].items()
              if k.startswith('robot.')}
    b = np.array(params['robot.attachment_points'], dtype=float).reshape(4, 3)
    b[:, 2] = attachment_z
    params['robot.attachment_points'] = b.ravel().tolist()
    params.update(extra)
    return params


def test_segment_distance_is_the_minimum_over_both_segments():
    rng = np.random.default_rng(4)
    for _ in range(200):
        p0, p1, q0, q1 = rng.normal(0.0, 1.0, (4, 3))
        if rng.uniform() < 0.3:                 # parallel, and touching end to end
            q1 = q0 + rng.uniform(-2, 2) * (p1 - p0)

        def gap(st):
            return np.linalg.norm(p0 + st[0] * (p1 - p0) - q0 - st[1] * (q1 - q0))
        best = min(minimize(gap, start, bounds=[(0, 1), (0, 1)], method='L-BFGS-B').fun
                   for start in ([0.5, 0.5], [0, 0], [1, 1], [0, 1], [1, 0]))
        distance = segment_distance(*(tuple(v) for v in (p0, p1, q0, q1)))
        assert distance == pytest.approx(best, abs=1e-6)
        assert distance <= best + 1e-12


def crossing_robot(gap):
    """Four cables; w0 and w1 cross in projection at their midpoints, with their axes
    gap / sqrt(3) apart; w2 and w3 are far from both (platform at the origin, level)."""
    b = [(-0.5, 0.0, 0.0), (0.5, -1.0, gap), (-0.4, 0.6, 0.0), (-0.6, -0.4, 0.0)]
    a = [(1.5, 0.0, 2.0), (0.5, 1.0, 2.0 + gap), (-3.0, 3.0, 3.0), (-3.0, -3.0, 3.0)]
    params, _ = random_robot_parameters(4, 1)
    params.update({'robot.cable_names': ['w0', 'w1', 'w2', 'w3'],
                   'robot.exit_points': np.ravel(a).tolist(),
                   'robot.attachment_points': np.ravel(b).tolist(),
                   'robot.cable_diameter': 0.005})
    return robot_from_parameters(params)


@pytest.mark.parametrize('factor, crossing', [(0.98, True), (1.02, False), (0.0, True),
                                              (40.0, False)])
def test_straight_cables_closer_than_their_diameter_are_refused(factor, crossing):
    gap = factor * 0.005 * math.sqrt(3.0)
    robot = crossing_robot(gap)
    solution = np.concatenate([np.zeros(6), np.full(4, 10.0)])
    refusal = Admissibility(robot).check(solution, np.full(4, 3.0))
    if crossing:
        assert refusal.check == 'crossing' and refusal.cables == ('w0', 'w1')
        # The message names the cables and the key.
        assert all(name in refusal.message for name in ('w0', 'w1', 'robot.cable_diameter'))
    else:
        assert refusal is None or refusal.check != 'crossing'


def test_cables_sharing_an_end_point_are_not_a_crossing():
    params, _ = random_robot_parameters(4, 2)
    b = np.array(params['robot.attachment_points']).reshape(4, 3)
    b[1] = b[0]                                  # two cables tied to one point
    params['robot.attachment_points'] = b.ravel().tolist()
    robot = robot_from_parameters(params)
    checks = Admissibility(robot)
    assert all((i, j) != (0, 1) for i, j, *_ in checks._pairs)
    assert len(checks._pairs) == 5


def test_the_upside_down_crossed_pose_of_the_issue_is_refused():
    # Cables tied 0.3 m below P: the pose LM reported as converged and stable.
    robot = robot_from_parameters(paper_parameters(-0.30))
    pose = np.array([0.0, 0.0, 0.5263, math.pi, 0.0, 0.0])
    refusal = Admissibility(robot).check(np.concatenate([pose, np.full(4, 24.15)]),
                                         GRAVITY_LENGTHS)
    assert refusal.check == 'crossing' and refusal.cables in (('cable_1', 'cable_4'),
                                                              ('cable_2', 'cable_3'))
    # The paper robot at its own poses is admissible.
    robot = robot_from_parameters(paper_parameters())
    for pose in ([0, 0, 1.0, 0, 0, 0], [0.5, -0.4, 1.3, 0.2, -0.1, 0.5],
                 [-1.0, 1.0, 0.8, -0.3, 0.2, -1.0]):
        solution = np.concatenate([pose, np.full(4, 20.0)])
        assert Admissibility(robot).check(solution, GRAVITY_LENGTHS) is None


@pytest.mark.parametrize('method, path', [('lm', PAPER_YAML), ('ufknn', PAPER_YAML),
                                          ('lm', PAPER_CATENARY_YAML)])
def test_the_issue_cases_are_refused_by_the_cold_start(method, path):
    """No admissible equilibrium exists there: turning the square platform upside down
    reverses the cyclic order of its corners, so two cables cross (here they meet, by
    the mirror symmetry y -> -y), and upright it is an inverted pendulum, unstable."""
    robot = robot_from_parameters(paper_parameters(-0.30, path))
    result = make_estimator(method, robot).solve(GRAVITY_LENGTHS, robot.gravity_wrench())
    assert not result.converged
    assert result.inadmissible.check == 'crossing'
    assert Status.INADMISSIBLE in (result.status, result.cause)
    # Tied 1 m below P it hangs under the floor; with a workspace box that is refused.
    robot = robot_from_parameters(paper_parameters(
        -1.0, path, **{'robot.workspace_min': [-2.12, -1.835, 0.0],
                       'robot.workspace_max': [2.12, 1.835, 2.76]}))
    result = make_estimator(method, robot).solve(GRAVITY_LENGTHS, robot.gravity_wrench())
    assert not result.converged
    assert result.inadmissible.check == 'workspace'
    assert Status.INADMISSIBLE in (result.status, result.cause)
    # The message names the coordinate, its value (a pose under the floor: which of the
    # seeds' refused solutions is the last one named is not part of the claim) and the limit.
    found = re.search(r'P z = (-?[0-9.e+-]+) m is below robot\.workspace_min z = 0 m',
                      result.message)
    assert found and float(found.group(1)) < 0.0, result.message


def test_the_cold_start_goes_on_to_the_admissible_equilibrium():
    # Tied 0.15 m below P, with mirror-symmetric lengths: the lowest stable equilibrium
    # is upside down with cables 1-4 and 2-3 crossed (met: the mirror symmetry), and a
    # seed or two fall into it first; the search goes on to the admissible one.
    robot = robot_from_parameters(paper_parameters(-0.15))
    lengths = np.array([3.2, 3.6, 3.6, 3.2])
    wrench = robot.gravity_wrench()
    checks = Admissibility(robot)
    crossed, tensions, _ = relax(robot, lengths, wrench,
                                 np.array([-0.35, 0.0, 0.7, math.pi, 0.08, 0.0]))
    assert stability_margin(robot, crossed, lengths) > 1.0
    assert checks.check(np.concatenate([crossed, tensions]), lengths).check == 'crossing'
    for method in ('lm', 'ufknn'):
        result = make_estimator(method, robot).solve(lengths, wrench)
        assert result.converged, result.message
        assert checks.check(result.solution, lengths) is None
        assert result.stability_margin > 0.0
        assert potential_energy(robot, result.pose, lengths, wrench) > \
            potential_energy(robot, crossed, lengths, wrench) + 1.0
        assert np.abs(result.pose[:3] - crossed[:3]).max() > 0.1


def sagging_robot(mass_per_length):
    """Four heavy catenary cables: c0 runs low and long over the side of the platform
    where c1 leaves; c2 and c3 are far off."""
    b = [(-0.2, 0.0, 0.0), (0.0, -0.2, 0.0), (0.2, 0.0, 0.0), (0.0, 0.2, 0.0)]
    a = [(-3.0, 0.0, 1.1), (-3.2, 0.2, 1.0), (3.0, 0.0, 3.0), (0.0, 3.0, 3.0)]
    params, _ = random_robot_parameters(4, 1)
    params.update({'robot.cable_names': ['c0', 'c1', 'c2', 'c3'],
                   'robot.exit_points': np.ravel(a).tolist(),
                   'robot.attachment_points': np.ravel(b).tolist(),
                   'robot.cable_diameter': 0.005, 'robot.cable_young_modulus': 1e11,
                   'robot.cable_model': 'catenary',
                   'robot.cable_mass_per_length': mass_per_length})
    return robot_from_parameters(params)


def catenary_solution(robot, pose, tensions):
    """[pose; H; V] and L0 of cables that span the robot's ends at ``pose`` with platform
    tensions ``tensions``."""
    rotation = rotation_matrix(*pose[3:])
    d = pose[:3] + robot.attachment_points @ rotation.T - robot.exit_points
    rho = np.hypot(d[:, 0], d[:, 1])
    lengths, h, v = inverse_kinematics(rho, -d[:, 2], tensions, robot.cable_weight,
                                       robot.axial_stiffness)
    return np.concatenate([pose, h, v]), lengths


def dense_curve(robot, pose, solution, lengths, i, n=20001):
    """Cable i's curve at n points, base frame: Irvine's formulas as written (a heavy
    cable: nothing cancels), the reference for the check's bounds."""
    m = robot.m
    b = pose[:3] + rotation_matrix(*pose[3:]) @ robot.attachment_points[i]
    a = robot.exit_points[i]
    e = (b - a)[:2] / np.linalg.norm((b - a)[:2])
    h, v, w, ea = solution[6 + i], solution[6 + m + i], robot.cable_weight, \
        robot.axial_stiffness
    s = np.linspace(0.0, lengths[i], n)
    x = h * s / ea + (h / w) * (np.arcsinh((v + w * s) / h) - np.arcsinh(v / h))
    z = (v * s + 0.5 * w * s * s) / ea + (np.hypot(h, v + w * s) - np.hypot(h, v)) / w
    return np.column_stack([b[0] - x * e[0], b[1] - x * e[1], b[2] + z])


def test_sagging_cables_are_checked_along_their_curves():
    # c0 passes above c1's chord; as its tension falls it sags onto c1, which its chord
    # never comes near. The check's decision must be the dense curves'.
    robot = sagging_robot(0.5)
    pose = np.zeros(6)
    checks = Admissibility(robot)
    seen = set()
    # c0 sags through c1 between about 73 N and 88 N.
    for tension in (10.0, 30.0, 60.0, 70.0, 76.0, 79.0, 82.0, 85.0, 90.0, 95.0, 150.0, 300.0):
        tensions = np.array([tension, 400.0, 50.0, 50.0])
        solution, lengths = catenary_solution(robot, pose, tensions)
        tree = cKDTree(dense_curve(robot, pose, solution, lengths, 1))
        # Nearest of 20001 points: at most their spacing (0.17 mm) above the distance.
        reference = tree.query(dense_curve(robot, pose, solution, lengths, 0))[0].min()
        chords = segment_distance(tuple(robot.attachment_points[0]),
                                  tuple(robot.exit_points[0]),
                                  tuple(robot.attachment_points[1]),
                                  tuple(robot.exit_points[1]))
        refusal = checks.check(solution, lengths)
        if abs(reference - 0.005) < CURVE_TOLERANCE + 2e-4:
            continue                            # within the tolerances: either answer
        crossing = refusal is not None and refusal.check == 'crossing'
        assert crossing == (reference < 0.005), (tension, reference)
        if crossing:
            assert refusal.cables == ('c0', 'c1')
        seen.add((crossing, chords > 0.005))
    # Both answers came up, and a crossing with the chords well apart.
    assert (True, True) in seen and (False, True) in seen


def box_robot(exit_4=None):
    """Eight cables on a 0.4 m x 0.4 m x 0.2 m box (P at its centre), each to an exit point
    above its own corner; ``exit_4`` moves the exit point of c4 (bottom corner -x, -y)."""
    corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    b = [(0.2 * x, 0.2 * y, 0.1) for x, y in corners] + \
        [(0.2 * x, 0.2 * y, -0.1) for x, y in corners]
    a = [(2.0 * x, 2.0 * y, 3.0) for x, y in corners] + \
        [(2.0 * x, 2.0 * y, 2.5) for x, y in corners]
    if exit_4 is not None:
        a[4] = exit_4
    params, _ = random_robot_parameters(8, 1)
    params.update({'robot.cable_names': [f'c{i}' for i in range(8)],
                   'robot.exit_points': np.ravel(a).tolist(),
                   'robot.attachment_points': np.ravel(b).tolist()})
    return robot_from_parameters(params)


def test_a_cable_through_the_body_is_refused():
    pose = np.array([0.0, 0.0, 1.2, 0.0, 0.0, 0.0])
    solution = np.concatenate([pose, np.full(8, 10.0)])
    assert Admissibility(box_robot()).check(solution, np.full(8, 2.0)) is None
    # c4 goes up across the box, out through its top face.
    refusal = Admissibility(box_robot((2.0, 1.0, 3.7))).check(solution, np.full(8, 2.0))
    assert refusal.check == 'body' and refusal.cables == ('c4',)
    assert 'c4' in refusal.message                          # it names the cable
    # A cable along a face of the body touches it and goes through nothing: c4 along the
    # bottom face, rising 0.1 mm over 3 m.
    robot = box_robot((3.0, 1.5, -0.1 + 1e-4))
    assert Admissibility(robot).check(np.concatenate([np.zeros(6), np.full(8, 10.0)]),
                                      np.full(8, 2.0)) is None


def test_the_body_is_the_hull_shrunk_by_a_millimetre():
    points = np.array([(-0.2, -0.2, 0.1), (0.2, -0.2, 0.1), (0.2, 0.2, 0.1),
                       (-0.2, 0.2, 0.1), (0.0, 0.0, 0.0)])
    faces = body_faces(points)
    assert len(faces) == 5                      # a pyramid: coplanar facets merged
    inside = np.array([(0.0, 0.0, 0.1 - 1.01 * BODY_SHRINK), (0.0, 0.0, 0.05)])
    outside = np.array([(0.0, 0.0, 0.1 - 0.99 * BODY_SHRINK), (0.0, 0.0, 0.0)] +
                       points.tolist())
    for point, expected in [(p, True) for p in inside] + [(p, False) for p in outside]:
        assert all(n @ point <= h for *n, h in faces) == expected, point
    # A plate 0.5 mm thick is flat: its plane twice and its four edges.
    plate = points.copy()
    plate[:, 2] = [0.0, 0.0, 0.0, 0.0, 5e-4]
    faces = body_faces(plate)
    assert len(faces) == 6 and sum(abs(n[2]) > 0.99 for *n, _ in faces) == 2
    # On one line: no interior, nothing to pass through.
    assert body_faces(np.array([(0, 0, 0), (0.1, 0, 0), (0.3, 0, 0)])) == []


def flat_robot(exit_0):
    """A square plate (P in its plane); c0 leaves its corner (-0.2, -0.2) for ``exit_0``,
    the others for exit points above their own corners."""
    b = [(-0.2, -0.2, 0.0), (0.2, -0.2, 0.0), (0.2, 0.2, 0.0), (-0.2, 0.2, 0.0)]
    a = [exit_0, (2.0, -2.0, 3.0), (2.0, 2.0, 3.0), (-2.0, 2.0, 3.0)]
    params, _ = random_robot_parameters(4, 1)
    params.update({'robot.cable_names': ['c0', 'c1', 'c2', 'c3'],
                   'robot.exit_points': np.ravel(a).tolist(),
                   'robot.attachment_points': np.ravel(b).tolist()})
    return robot_from_parameters(params)


def test_a_flat_body_is_a_polygon_whose_interior_a_cable_may_not_cross():
    solution = np.concatenate([np.zeros(6), np.full(4, 10.0)])
    # In the plate's plane, across it: refused; leaving the plane at once: clear.
    refusal = Admissibility(flat_robot((3.0, 2.5, 0.0))).check(solution, np.full(4, 3.0))
    assert refusal.check == 'body' and refusal.cables == ('c0',)
    assert Admissibility(flat_robot((3.0, 2.5, 0.5))).check(solution, np.full(4, 3.0)) is None
    # The plate tilted, c0 in its plane: refused.
    solution[3:6] = [0.1, -0.2, 0.3]
    exit_0 = rotation_matrix(*solution[3:6]) @ np.array([3.0, 2.5, 0.0])
    refusal = Admissibility(flat_robot(tuple(exit_0))).check(solution, np.full(4, 3.0))
    assert refusal.check == 'body' and refusal.cables == ('c0',)


def test_a_sagging_cable_through_the_body_is_refused_along_its_curve():
    # A heavy cable leaves a top corner of the box for an exit point across, a little
    # above it: its chord clears the top face, its curve sags into the box at low
    # tension. The check's decision must be the dense curve's.
    b = [(-0.2, -0.2, 0.1), (0.2, -0.2, 0.1), (0.2, 0.2, 0.1), (-0.2, 0.2, 0.1),
         (-0.2, -0.2, -0.1), (0.2, -0.2, -0.1), (0.2, 0.2, -0.1), (-0.2, 0.2, -0.1)]
    a = [(1.5, 1.2, 0.25)] + [(3.0 * x / 0.2, 3.0 * y / 0.2, 3.0) for x, y, _ in b[1:]]
    params, _ = random_robot_parameters(8, 1)
    params.update({'robot.cable_names': [f'c{i}' for i in range(8)],
                   'robot.exit_points': np.ravel(a).tolist(),
                   'robot.attachment_points': np.ravel(b).tolist(),
                   'robot.cable_young_modulus': 1e11, 'robot.cable_model': 'catenary',
                   'robot.cable_mass_per_length': 0.5})
    robot = robot_from_parameters(params)
    checks = Admissibility(robot)
    faces = checks._faces
    pose = np.zeros(6)
    seen = set()
    for tension in np.geomspace(5.0, 200.0, 13):
        tensions = np.full(8, 200.0)
        tensions[0] = tension
        try:
            solution, lengths = catenary_solution(robot, pose, tensions)
        except ValueError:                      # no catenary that slack spans the ends
            continue
        curve = dense_curve(robot, pose, solution, lengths, 0)
        depth = np.min([h - curve @ np.array(n) for *n, h in faces], axis=0)
        refusal = checks.check(solution, lengths)
        if abs(depth.max()) < CURVE_TOLERANCE + 1e-5:
            continue
        through = refusal is not None and refusal.check == 'body'
        assert through == (depth.max() > 0.0), tension
        if through:
            assert refusal.cables == ('c0',)
        seen.add(through)
    assert seen == {True, False}


def test_the_workspace_box_is_validated_and_refuses_poses_outside():
    box = {'robot.workspace_min': [-1.0, -1.0, 0.0], 'robot.workspace_max': [1.0, 1.0, 2.0]}
    robot = robot_from_parameters(paper_parameters(**box))
    assert robot.workspace_min == (-1.0, -1.0, 0.0) and robot.workspace_max == (1, 1, 2)
    checks = Admissibility(robot)
    tensions = np.full(4, 20.0)
    assert checks.check(np.concatenate([[0.0, 0.0, 1.0, 0, 0, 0], tensions]),
                        GRAVITY_LENGTHS) is None
    for pose, names in (([1.5, 0.0, 1.0], ('P x', '1.5 m', 'robot.workspace_max x', '1')),
                        ([0.0, -1.2, 1.0], ('P y', '-1.2 m', 'robot.workspace_min y')),
                        ([0.0, 0.0, -0.1], ('P z', '-0.1 m', 'robot.workspace_min z'))):
        refusal = checks.check(np.concatenate([pose, [0, 0, 0], tensions]), GRAVITY_LENGTHS)
        assert refusal.check == 'workspace'
        assert all(name in refusal.message for name in names), refusal.message
    # One corner alone bounds one side; absent, there is no box.
    floor = robot_from_parameters(paper_parameters(**{
        'robot.workspace_min': [-math.inf, -math.inf, 0.0]}))
    assert floor.workspace_max == (math.inf,) * 3
    assert Admissibility(floor).check(np.concatenate([[9.0, 0.0, 1.0, 0, 0, 0], tensions]),
                                      GRAVITY_LENGTHS) is None
    assert robot_from_parameters(paper_parameters()).workspace_min == (-math.inf,) * 3


@pytest.mark.parametrize('key, value, message', [
    ('robot.workspace_min', [0.0, 0.0], 'robot.workspace_min must be 3 numbers x, y, z (m), '
                                        'got [0.0, 0.0]'),
    ('robot.workspace_max', [1.0, 'a', 2.0], "robot.workspace_max must be 3 numbers x, y, "
                                             "z (m), got [1.0, 'a', 2.0]"),
    ('robot.workspace_max', [1.0, math.nan, 2.0], 'robot.workspace_max must be 3 numbers'),
    ('robot.workspace_max', 2.0, 'robot.workspace_max must be 3 numbers x, y, z (m), got 2.0'),
    ('robot.workspace_max', [1.0, 1.0, -1.0], 'robot.workspace_max z must be > '
                                              'robot.workspace_min z = 0.0 m, got -1.0'),
])
def test_bad_workspace_boxes_are_refused_naming_key_and_value(key, value, message):
    params = paper_parameters(**{'robot.workspace_min': [-1.0, -1.0, 0.0]})
    params[key] = value
    with pytest.raises(RobotDescriptionError) as error:
        robot_from_parameters(params)
    assert message in str(error.value)
