"""Load benchmark: a node fed at 1 kHz from another process, next to a bare echo node.

    ros2 run cdpr_fk_ros load_bench [--rate 1000] [--duration 20]
        [--targets echo fk_node lm_node] [--overload 3] [--overload-duration 10]
        [--memory-duration 600] [--params ROBOT.yaml] [--bad-stamps [STEP]]
        [--sensors imu loads]

Each target runs in its own process (``python -m``, default parameters plus the paper's
robot file) on a ROS domain id of its own; this process publishes ``wrench`` and
``joint_states`` (rclpy's sensor-data QoS) along a spiral at ``rate`` Hz, each stamped with
its sample time (start + i / rate, as ``winch_sim`` stamps), and records when each stamp's
pose comes back (``pose``, or ``lm/pose``). Reported: share of messages answered, latency
publish -> pose received (p50, p99, max, of the answered ones), the target process's CPU
time (user + system, from /proc) per message sent, the driver's own CPU time per message
(it shares the machine with the target: every message is serialized before the run starts,
and the poses are taken with a wait set, not an executor), and for the memory run the
node's resident memory after warm-up and at the end. The overload run feeds fk_node at
``overload`` times ``rate``: it must answer fresh data, not a growing backlog.
``--bad-stamps`` adds the overload run again with stamps that advance by ``STEP`` s per
message (default 1e-6: a driver that stamps with a counter, or a clock of coarse
resolution), labelled ``fk_node/bad``: the node must tell the backlog by its wait.
``--sensors`` publishes the optional sensors too, each message at its JointState's stamp:
``imu`` (the true orientation, its covariance unknown, no rate or acceleration) and
``loads`` (every cable's true exit tension on ``cable_loads``), for the estimators
(labelled ``fk_node+imu`` and so on); the echo node does not subscribe to them. Not a test:
timings are noisy, so compare the rows of one run. The default robot file is the installed
package's (``share/cdpr_fk_ros/config`` under a prefix of ``AMENT_PREFIX_PATH``), or the
source tree's.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Collection, Mapping
import math
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
import rclpy
from rclpy.context import Context
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from rclpy.time import Time
from sensor_msgs.msg import Imu, JointState

from ..rotation import rotation_matrix
from ..trajectory import default_tensions, GroundTruthPath, ground_truth_path, spiral
from ..robot import load_robot_file, Robot
from ..rotation import matrix_quaternion
from .conversions import read_serialized_stamp, stamp_ns, wrench_to_msg
from .runner import config_file

TARGETS = {
    'echo': ('cdpr_fk_ros.ros.echo_node', 'pose'),
    'fk_node': ('cdpr_fk_ros.ros.fk_node', 'pose'),
    'lm_node': ('cdpr_fk_ros.ros.lm_node', 'lm/pose'),
}


PAPER_YAML = config_file('paper_robot.yaml')


def cpu_time(pid: int) -> float:
    """User + system CPU time of a process so far, s (/proc/PID/stat, fields 14 and 15)."""
    with open(f'/proc/{pid}/stat', encoding='utf-8') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def resident_memory(pid: int) -> int:
    """VmRSS of a process, bytes."""
    with open(f'/proc/{pid}/status', encoding='utf-8') as stream:
        for line in stream:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) * 1024
    return 0


#: The optional sensors ``--sensors`` can publish.
SENSORS = ('imu', 'loads')


def _publisher(node: Node, robot: Robot, path: GroundTruthPath, sensors: Collection[str]
               ) -> Callable[[int, Any], list[tuple[Any, bytes]]]:
    """``messages(i, stamp)``: waypoint i's wrench, optional sensors and JointState (last),
    all stamped ``stamp``, as (publisher, serialized message) pairs in publishing order."""
    joints_pub = node.create_publisher(JointState, 'joint_states', qos_profile_sensor_data)
    wrench_pub = node.create_publisher(WrenchStamped, 'wrench', qos_profile_sensor_data)
    names = list(robot.cable_names)
    imu_pub = node.create_publisher(Imu, 'imu', qos_profile_sensor_data) \
        if 'imu' in sensors else None
    loads_pub = node.create_publisher(JointState, 'cable_loads', qos_profile_sensor_data) \
        if 'loads' in sensors else None
    imu_msg = Imu()
    imu_msg.angular_velocity_covariance[0] = -1.0
    imu_msg.linear_acceleration_covariance[0] = -1.0
    loads_msg = JointState(name=names)

    def messages(i: int, stamp: Any) -> list[tuple[Any, bytes]]:
        out = [(wrench_pub, wrench_to_msg(path.wrenches[i], stamp, 'cdpr_base'))]
        if imu_pub is not None:
            o = imu_msg.orientation
            o.x, o.y, o.z, o.w = matrix_quaternion(rotation_matrix(*path.poses[i][3:])).tolist()
            imu_msg.header.stamp = stamp
            out.append((imu_pub, imu_msg))
        if loads_pub is not None:
            loads_msg.effort = [float(v) for v in path.exit_tensions[i]]
            loads_msg.header.stamp = stamp
            out.append((loads_pub, loads_msg))
        msg = JointState(name=names, position=[float(v) for v in path.lengths[i]])
        msg.header.stamp = stamp
        out.append((joints_pub, msg))
        return [(pub, serialize_message(m)) for pub, m in out]
    return messages


def _publish(messages: list[tuple[Any, bytes]]) -> None:
    for pub, data in messages:
        pub.publish(data)


def _prepare(messages: Callable[[int, Any], list[tuple[Any, bytes]]], origin: int,
             rate: float, count: int, stamp_step: float | None
             ) -> list[tuple[int, list[tuple[Any, bytes]]]]:
    """Waypoints 0..count-1, each stamped ``origin`` + i / ``rate`` (or ``stamp_step`` s
    apart) and serialized: (stamp ns, [(publisher, bytes), ...]).

    They are all built before the first is sent: the driver shares the machine with the
    target, and what it spends while sending is taken from the target (building and
    serializing each in the loop cost the driver about 0.1 ms a waypoint).
    """
    # Stamped with its sample time, as winch_sim does: the waypoints are evenly spaced,
    # and a stamp that said when this process got round to publishing would tell the
    # estimator's predictor of gaps the data do not have.
    step = 1e9 / rate if stamp_step is None else stamp_step * 1e9
    prepared = []
    for i in range(count):
        stamp = Time(nanoseconds=origin + round(i * step)).to_msg()
        prepared.append((stamp_ns(stamp), messages(i, stamp)))
    return prepared


def _feed(prepared: list[tuple[int, list[tuple[Any, bytes]]]], rate: float
          ) -> dict[int, float]:
    """Publish the prepared waypoints at ``rate`` Hz from now; return stamp ns -> the
    perf_counter time each was sent."""
    sent: dict[int, float] = {}
    period = 1.0 / rate
    start = time.perf_counter()
    for i, (stamp, batch) in enumerate(prepared):
        target_time = start + i * period
        while True:
            left = target_time - time.perf_counter()
            if left <= 0:
                break
            time.sleep(left if left > 2e-4 else 0)
        sent[stamp] = time.perf_counter()
        _publish(batch)
    return sent


def _receive(subscription: Any, context: Context, received: dict[int, float],
             stop: threading.Event) -> None:
    """Until ``stop``: take every pose that comes on ``subscription`` (raw) as soon as it
    is there, and record when (``received``: stamp ns -> perf_counter time).

    A wait set of the one subscription, not an executor: rclpy's stock executor rebuilds
    its wait set and runs its Python machinery for every message, which cost the driver
    about 0.4 ms of CPU a pose on these machines, taken from the target it measures (the
    events executor, spinning in a thread of its own, deadlocked with the publishing
    thread: Jazzy's, 2026-12-20).
    """
    wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, context.handle)
    handle = subscription.handle
    while not stop.is_set():
        wait_set.clear_entities()
        wait_set.add_subscription(handle)
        wait_set.wait(100_000_000)           # ns: stop is looked at ten times a second
        while (taken := handle.take_message(PoseStamped, True)) is not None:
            received[read_serialized_stamp(taken[0], PoseStamped)] = time.perf_counter()


def _wait_for_answer(name: str, messages: Callable[[int, Any], list[tuple[Any, bytes]]],
                     node: Node,
                     received: Mapping[int, float]) -> None:
    """Publish waypoint 0 every 50 ms, stamped now, until the target answers (60 s at most);
    then half a second more."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not received:
        _publish(messages(0, node.get_clock().now().to_msg()))
        time.sleep(0.05)
    if not received:
        raise RuntimeError(f'{name} never answered')
    time.sleep(0.5)


def run_target(name: str, rate: float, duration: float, domain_id: int, params_file: str,
               stamp_step: float | None = None, sensors: Collection[str] = ()
               ) -> dict[str, Any]:
    """Feed one target for ``duration`` s at ``rate`` Hz; return a dict of results.

    Stamps are the sample times, or ``stamp_step`` s apart when given. ``sensors``: the
    optional sensors (:data:`SENSORS`) published with every JointState, at its stamp.
    """
    module, topic = TARGETS[name]
    robot, _ = load_robot_file(params_file)
    count = int(rate * duration)
    path = ground_truth_path(robot, spiral(waypoints=count + 1), default_tensions(robot))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    process = subprocess.Popen(
        [sys.executable, '-m', module, '--ros-args', '--params-file', params_file],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node('load_driver', context=context)
    received: dict[int, float] = {}
    poses = node.create_subscription(PoseStamped, topic, lambda _: None, 1000, raw=True)
    messages = _publisher(node, robot, path, sensors)
    stop = threading.Event()
    receiver = threading.Thread(target=_receive, args=(poses, context, received, stop),
                                daemon=True)
    receiver.start()
    try:
        _wait_for_answer(name, messages, node, received)
        memory_start = resident_memory(process.pid)
        received.clear()
        origin = node.get_clock().now().nanoseconds
        prepared = _prepare(messages, origin, rate, count, stamp_step)
        cpu_start, driver_start = cpu_time(process.pid), time.process_time()
        start = time.perf_counter()
        sent = _feed(prepared, rate)
        time.sleep(1.0)
        memory_end = resident_memory(process.pid)
        cpu = cpu_time(process.pid) - cpu_start
        driver_cpu = time.process_time() - driver_start
        achieved = count / (time.perf_counter() - start - 1.0)
    finally:
        # The target first: Fast DDS 2.14 can deadlock destroying a participant while it
        # processes a remote participant's departure (seen once, 2026-12-20: the driver
        # spun for minutes in DomainParticipant::set_listener).
        _stop(process)
        stop.set()
        receiver.join(timeout=5.0)
        node.destroy_node()
        context.try_shutdown()
    latencies = np.array([received[s] - t for s, t in sent.items() if s in received])
    return {'target': name, 'sent': len(sent), 'answered': len(latencies),
            'share': len(latencies) / len(sent), 'rate': achieved,
            **_percentiles(latencies), 'memory_start': memory_start,
            'memory_end': memory_end, 'cpu_per_message': cpu / len(sent),
            'latencies': latencies, 'driver_cpu_per_message': driver_cpu / len(sent)}


def _percentiles(latencies: Any) -> dict[str, float]:
    """p50, p99 and max of the latencies (s), NaN when none."""
    if not len(latencies):
        return {'p50': math.nan, 'p99': math.nan, 'max': math.nan}
    return {'p50': float(np.percentile(latencies, 50)),
            'p99': float(np.percentile(latencies, 99)), 'max': float(latencies.max())}


def _stop(process: subprocess.Popen[bytes]) -> None:
    """Stop the target as Ctrl-C would; kill it if it has not exited 10 s later."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.ros.load_bench',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=1000.0, help='Hz')
    parser.add_argument('--duration', type=float, default=20.0, help='s per target')
    parser.add_argument('--targets', nargs='+', choices=list(TARGETS),
                        default=list(TARGETS))
    parser.add_argument('--overload', type=float, default=3.0,
                        help='rate factor of the overload run of fk_node (0: none)')
    parser.add_argument('--overload-duration', type=float, default=10.0, help='s')
    parser.add_argument('--memory-duration', type=float, default=0.0,
                        help='s of an extra fk_node run for resident memory (0: none)')
    parser.add_argument('--params', default=PAPER_YAML, help='robot parameters YAML file')
    parser.add_argument('--bad-stamps', type=float, nargs='?', const=1e-6, default=None,
                        metavar='STEP', help='add the overload run with stamps STEP s apart '
                        '(default 1e-6)')
    parser.add_argument('--sensors', nargs='+', choices=SENSORS, default=[],
                        help='optional sensors published with every JointState')
    args = parser.parse_args(argv)
    sensors = tuple(args.sensors)
    base = 60 + os.getpid() % 40
    runs = [(t, args.rate, args.duration, None) for t in args.targets]
    if args.overload > 0:
        runs.append(('fk_node', args.overload * args.rate, args.overload_duration, None))
        if args.bad_stamps is not None:
            runs.append(('fk_node', args.overload * args.rate, args.overload_duration,
                         args.bad_stamps))
    if args.memory_duration > 0:
        runs.append(('fk_node', args.rate, args.memory_duration, None))
    header = (f'{"target":>18} {"Hz":>6} {"s":>5} {"sent":>7} {"answered":>9} {"share %":>8} '
              f'{"p50 ms":>7} {"p99 ms":>7} {"max ms":>7} {"CPU ms/msg":>10} '
              f'{"RSS start MB":>12} {"RSS end MB":>10} {"growth %":>8} {"driver CPU":>10}')
    lines = []
    for k, (target, rate, duration, stamp_step) in enumerate(runs):
        print(f'running {target} for {duration:g} s at {rate:g} Hz...', flush=True)
        used = () if target == 'echo' else sensors
        row = run_target(target, rate, duration, base + k, args.params, stamp_step, used)
        growth = 100.0 * (row['memory_end'] / row['memory_start'] - 1.0)
        label = target + ''.join('+' + sensor for sensor in used) + \
            ('' if stamp_step is None else '/bad')
        lines.append(f'{label:>18} {rate:6.0f} {duration:5.0f} {row["sent"]:7d} '
                     f'{row["answered"]:9d} {100 * row["share"]:8.3f} {row["p50"] * 1e3:7.3f} '
                     f'{row["p99"] * 1e3:7.3f} {row["max"] * 1e3:7.2f} '
                     f'{row["cpu_per_message"] * 1e3:10.3f} {row["memory_start"] / 1e6:12.1f} '
                     f'{row["memory_end"] / 1e6:10.1f} {growth:8.2f} '
                     f'{row["driver_cpu_per_message"] * 1e3:10.3f}')
        print(lines[-1], flush=True)          # each row as soon as it is measured
    print('\n' + header + '\n' + '\n'.join(lines), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
