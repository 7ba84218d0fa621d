"""The ROS contract: held in one place, and what the nodes do with it."""

import re

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from cdpr_fk_ros.kinematics import rotation_matrix
from cdpr_fk_ros.ros import contract, conversions
from cdpr_fk_ros.ros.conversions import (euler_rate_matrix, JointStateReader, msg_to_wrench,
                                         ros_pose_covariance, stamp_ns, wrench_to_msg)
from cdpr_fk_ros.ros.runner import run_node

from conftest import ROOT

PACKAGE = ROOT / 'cdpr_fk_ros'
NODE_MODULES = ('estimator_node', 'fk_node', 'lm_node', 'lm_comparison', 'winch_sim',
                'echo_node', 'comparison', 'demo', 'managed')


def test_config_nodes_yaml_is_the_one_generated_from_the_tables():
    assert (ROOT / 'config' / 'nodes.yaml').read_text() == contract.nodes_yaml(), \
        'regenerate: python -m cdpr_fk_ros.ros.contract > config/nodes.yaml'


def test_no_module_imports_a_node_module_for_its_constants():
    # Only the executables that run nodes (and a node's own subclasses) import them.
    allowed = {'fk_node': ['estimator_node'], 'lm_node': ['estimator_node'],
               'managed': ['estimator_node'],
               'lm_comparison': ['comparison', 'lm_node'],
               'demo': ['comparison', 'fk_node', 'lm_node', 'winch_sim']}
    for path in list(PACKAGE.rglob('*.py')) + list((ROOT / 'test').glob('*.py')):
        imported = re.findall(r'(?:from|import) +(?:cdpr_fk_ros\.ros|\.ros)?\.?(\w+) import',
                              path.read_text())
        if path.parent.name == 'test':
            # Tests build the nodes themselves: they import node classes, never constants.
            for line in path.read_text().splitlines():
                match = re.match(r'from cdpr_fk_ros\.ros\.(\w+) import (.+)', line)
                if match and match.group(1) in NODE_MODULES:
                    names = {n.strip() for n in match.group(2).split(',')}
                    assert all(n[0].isupper() and not n.isupper() for n in names), line
            continue
        nodes = sorted({m for m in imported if m in NODE_MODULES})
        assert nodes == allowed.get(path.stem, []), (path, nodes)


def test_a_layout_is_decoded_by_its_label_not_by_position():
    values = list(range(len(contract.SOLVE_INFO_FIELDS)))
    msg = contract.encode(contract.SOLVE_INFO_FIELDS, values)
    msg.data = list(reversed(msg.data))
    msg.layout.dim[0].label = ','.join(reversed(contract.SOLVE_INFO_FIELDS))
    assert contract.decode(msg, contract.SOLVE_INFO_FIELDS) == dict(
        zip(contract.SOLVE_INFO_FIELDS, map(float, values)))
    msg.layout.dim[0].label = 'stamp_sec,stamp_nanosec'
    with pytest.raises(ValueError, match=f'label has 2 names for '
                       f'{len(contract.SOLVE_INFO_FIELDS)} values'):
        contract.decode(msg, contract.SOLVE_INFO_FIELDS)
    with pytest.raises(ValueError, match=f'{len(contract.SOLVE_INFO_FIELDS)} values expected'):
        contract.encode(contract.SOLVE_INFO_FIELDS, [1.0])


@pytest.mark.parametrize('seed', range(5))
def test_the_pose_covariance_is_turned_to_rotations_about_the_fixed_axes(seed):
    rng = np.random.default_rng(seed)
    pose = np.concatenate([rng.normal(size=3), rng.uniform(-1.2, 1.2, 3)])
    delta = rng.normal(size=3) * 1e-7
    # omega of R(e + de) = exp([omega]x) R(e), to first order.
    turn = rotation_matrix(*(pose[3:] + delta)) @ rotation_matrix(*pose[3:]).T
    omega = 0.5 * np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0],
                            turn[1, 0] - turn[0, 1]])
    np.testing.assert_allclose(omega, euler_rate_matrix(*pose[3:]) @ delta, rtol=1e-5,
                               atol=1e-15)
    # Samples of small Euler errors, turned one by one, have the converted covariance.
    a = rng.normal(size=(6, 6)) * 1e-3
    covariance = a @ a.T
    samples = rng.multivariate_normal(np.zeros(6), covariance, 20000)
    turned = samples.copy()
    turned[:, 3:] = samples[:, 3:] @ euler_rate_matrix(*pose[3:]).T
    np.testing.assert_allclose(np.cov(turned.T), ros_pose_covariance(pose, covariance),
                               atol=0.05 * np.abs(covariance).max())


class _Broken(Node):
    def __init__(self):
        super().__init__('broken')
        self.create_timer(0.0, self._tick)

    def _tick(self):
        raise ValueError('a bug in a callback')


def test_run_node_reports_only_construction_errors_as_invalid_parameters(capfd):
    def refused():
        raise ValueError('robot.platform_mass must be finite and > 0, got -1.0')
    assert run_node(refused, args=[]) == 2
    assert 'invalid parameters: robot.platform_mass' in capfd.readouterr().err
    with pytest.raises(ValueError, match='a bug in a callback'):
        run_node(_Broken, args=[])
    assert not rclpy.ok()


def test_config_files_are_found_in_an_installed_package_first(tmp_path, monkeypatch):
    from cdpr_fk_ros.ros.runner import config_file
    share = tmp_path / 'share' / 'cdpr_fk_ros' / 'config'
    share.mkdir(parents=True)
    (share / 'paper_robot.yaml').write_text('/**:\n  ros__parameters: {}\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'/nonexistent:{tmp_path}')
    assert config_file('paper_robot.yaml') == str(share / 'paper_robot.yaml')
    monkeypatch.setenv('AMENT_PREFIX_PATH', '')
    assert config_file('paper_robot.yaml') == str(ROOT / 'config' / 'paper_robot.yaml')


def _joint_state(names, positions, frame_id='', velocity=()):
    msg = JointState(name=list(names), position=[float(v) for v in positions],
                     velocity=list(velocity))
    msg.header.stamp = Time(sec=1234, nanosec=567_890)
    msg.header.frame_id = frame_id
    return msg


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'base_link_12'])
def test_serialized_inputs_are_read_from_their_bytes_as_rclpy_reads_them(frame_id,
                                                                         monkeypatch):
    rng = np.random.default_rng(len(frame_id))
    names = ('cable_1', 'c2', 'third', 'x4')
    reader = JointStateReader(names)
    joints = _joint_state(names, rng.uniform(0.1, 9.0, 4), frame_id,
                          velocity=rng.normal(size=len(frame_id) % 2 * 4))
    wrench = wrench_to_msg(rng.normal(size=6), Time(sec=7, nanosec=8), frame_id)
    expected = ((stamp_ns(joints.header.stamp), reader.lengths(joints)),
                (stamp_ns(wrench.header.stamp), msg_to_wrench(wrench)))
    joints, wrench = serialize_message(joints), serialize_message(wrench)
    # The usual layout never reaches the deserializer.
    with monkeypatch.context() as patch:
        patch.setattr(conversions, 'deserialize_message', None)
        read = (reader.read_serialized(joints), conversions.read_serialized_wrench(wrench))
    (stamp, lengths, swivels), (wrench_stamp, wrench) = read
    assert swivels is None
    assert stamp_ns(stamp) == expected[0][0] and np.array_equal(lengths, expected[0][1])
    assert wrench_stamp == expected[1][0] and np.array_equal(wrench, expected[1][1])


def test_serialized_joint_states_of_another_layout_are_read_by_name_with_the_same_errors():
    names = ('cable_1', 'c2', 'third', 'x4')
    reader = JointStateReader(names)
    shuffled = _joint_state(names[::-1], [4.0, 3.0, 2.0, 1.0], 'f')
    stamp, lengths, swivels = reader.read_serialized(serialize_message(shuffled))
    assert swivels is None
    assert stamp_ns(stamp) == 1234_000_567_890 and lengths.tolist() == [1.0, 2.0, 3.0, 4.0]
    for bad in (_joint_state(names[:3], [1.0, 2.0, 3.0]),
                _joint_state(names + ('extra',), [1.0] * 5),
                _joint_state(('cable_1', 'c2', 'third', 'x5'), [1.0] * 4),
                _joint_state(names, [1.0] * 3)):
        with pytest.raises(ValueError) as direct:
            reader.lengths(bad)
        with pytest.raises(ValueError) as serialized:
            reader.read_serialized(serialize_message(bad))
        assert str(serialized.value) == str(direct.value)


def test_a_stamp_read_from_the_bytes_is_the_message_s_stamp():
    rng = np.random.default_rng(3)
    for frame_id in ('', 'cdpr_base'):
        for _ in range(20):
            stamp = Time(sec=int(rng.integers(-2 ** 31, 2 ** 31)),
                         nanosec=int(rng.integers(0, 10 ** 9)))
            msg = conversions.pose_to_msg(rng.uniform(-1, 1, 6), stamp, frame_id)
            data = serialize_message(msg)
            assert conversions.read_serialized_stamp(data, PoseStamped) == \
                conversions.stamp_ns(stamp)


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'abcde', 'cdpr_base'])
def test_the_pose_written_as_bytes_is_the_message_rclpy_would_send(frame_id):
    rng = np.random.default_rng(len(frame_id))
    writer = conversions.PoseStampedWriter(frame_id)
    for _ in range(20):
        pose = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-3, 3, 3)])
        stamp = Time(sec=int(rng.integers(0, 2 ** 31)), nanosec=int(rng.integers(0, 10 ** 9)))
        expected = conversions.pose_to_msg(pose, stamp, frame_id)
        data = writer.serialize(stamp, pose)
        # The same message and size as rclpy's own bytes (whose padding is not defined).
        assert len(data) == len(serialize_message(expected))
        assert deserialize_message(data, PoseStamped) == expected
