"""colcon builds the package as ament_python; the installed fk_node starts and answers."""

import os
import shutil
import subprocess
import sys

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from cdpr_fk_ros.path import default_tensions, ground_truth_path, spiral
from cdpr_fk_ros.robot import load_robot_file
from cdpr_fk_ros.ros.conversions import msg_to_pose, wrench_to_msg

from conftest import PAPER_YAML, ROOT
from ros_helpers import ros_context, spin_until


def colcon(*args, cwd):
    colcon_bin = os.path.join(os.path.dirname(sys.executable), 'colcon')
    return subprocess.run([colcon_bin, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_colcon_build_installs_an_ament_python_package_whose_fk_node_answers(
        tmp_path, domain_id):
    source = tmp_path / 'src' / 'cdpr_fk_ros'
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', '__pycache__', '*.egg-info'))
    listed = colcon('list', cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert 'cdpr_fk_ros' in listed.stdout and '(ros.ament_python)' in listed.stdout
    built = colcon('build', cwd=tmp_path)
    assert built.returncode == 0, built.stdout + built.stderr
    install = tmp_path / 'install'
    executable = install / 'cdpr_fk_ros' / 'lib' / 'cdpr_fk_ros' / 'fk_node'
    assert executable.exists()
    assert (install / 'cdpr_fk_ros' / 'share' / 'ament_index' / 'resource_index' /
            'packages' / 'cdpr_fk_ros').exists()
    assert (install / 'cdpr_fk_ros' / 'share' / 'cdpr_fk_ros' / 'config' /
            'paper_robot.yaml').exists()
    prefix = subprocess.run(['bash', '-c', f'source {install}/setup.bash && '
                             'echo $AMENT_PREFIX_PATH'], capture_output=True, text=True)
    assert str(install / 'cdpr_fk_ros') in prefix.stdout

    robot, _ = load_robot_file(PAPER_YAML)
    path = ground_truth_path(robot, spiral(waypoints=3), default_tensions(robot))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    env.pop('PYTHONPATH', None)
    process = subprocess.Popen(
        ['bash', '-c', f'source {install}/setup.bash && exec {executable} --ros-args '
         f'--params-file {install}/cdpr_fk_ros/share/cdpr_fk_ros/config/paper_robot.yaml'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with ros_context(domain_id) as (context, executor):
            node = Node('colcon_probe', context=context)
            executor.add_node(node)
            poses = []
            node.create_subscription(PoseStamped, 'pose', lambda m: poses.append(m), 10)
            joints_pub = node.create_publisher(JointState, 'joint_states', 10)
            wrench_pub = node.create_publisher(WrenchStamped, 'wrench', 10)
            assert spin_until(executor, lambda: joints_pub.get_subscription_count() and
                              wrench_pub.get_subscription_count() and
                              node.count_publishers('pose'), timeout=30)
            joints = JointState(name=list(robot.cable_names),
                                position=[float(v) for v in path.lengths[0]])
            stamps = []
            for _ in range(3):
                # Resend: the node may match its subscriptions a little after we do, and a
                # JointState whose wrench was lost is rejected. A fresh stamp each time:
                # the node rejects a repeated one.
                stamp = node.get_clock().now().to_msg()
                stamps.append(stamp)
                joints.header.stamp = stamp
                wrench_pub.publish(wrench_to_msg(path.wrenches[0], stamp, 'cdpr_base'))
                joints_pub.publish(joints)
                if spin_until(executor, lambda: poses, timeout=5):
                    break
            assert poses
        pose = msg_to_pose(poses[0])
        assert poses[0].header.stamp in stamps
        assert np.abs(pose - path.poses[0]).max() < 1e-6
    finally:
        process.terminate()
        output = process.communicate(timeout=30)[0]
        print(output)
    assert 'ufknn estimator for 4 cables' in output
