"""The optional sensors without a node: messages to readings, pairing at the solve, the
calibration log's rows, the suspect's code, the quasi-static check."""

import math
import timeit

from builtin_interfaces.msg import Time
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu, JointState

from cdpr_fk_ros.csvio import log_columns
from cdpr_fk_ros.motion import second_difference_acceleration
from cdpr_fk_ros.ros import conversions
from cdpr_fk_ros.ros.contract import measurement_names, suspect_code, suspect_names
from cdpr_fk_ros.ros.conversions import (JointStateReader, msg_imu_readings, NamedReader,
                                         read_serialized_imu)
from cdpr_fk_ros.ros.pairing import SensorPairing
from cdpr_fk_ros.ros.recording import CalibrationLog
from cdpr_fk_ros.ros.scheduler import Scheduler
from cdpr_fk_ros.sensors import Readings

NAMES = ('cable_1', 'cable_2', 'cable_3', 'cable_4')


def _imu(frame_id='imu_link', rng=None):
    rng = rng or np.random.default_rng(0)
    msg = Imu()
    msg.header.stamp = Time(sec=12, nanosec=345)
    msg.header.frame_id = frame_id
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q.tolist()
    a = rng.normal(size=(3, 3))
    msg.orientation_covariance = (a @ a.T + np.eye(3)).ravel().tolist()
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = \
        rng.normal(size=3).tolist()
    msg.linear_acceleration.z = 9.81
    return msg


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'imu_link_12'])
def test_an_imu_read_from_its_bytes_is_the_message_rclpy_reads(frame_id, monkeypatch):
    msg = _imu(frame_id, np.random.default_rng(len(frame_id)))
    expected = msg_imu_readings(msg)
    with monkeypatch.context() as patch:
        patch.setattr(conversions, 'deserialize_message', None)
        stamp, readings = read_serialized_imu(serialize_message(msg))
    assert stamp == 12 * 10 ** 9 + 345
    for name in ('imu_quaternion', 'imu_covariance', 'angular_velocity', 'specific_force'):
        assert np.array_equal(getattr(readings, name), getattr(expected, name)), name
    assert readings.specific_force.tolist() == [0.0, 0.0, 9.81]


def test_imu_fields_marked_absent_are_left_out_and_a_zero_covariance_is_unknown():
    msg = _imu()
    msg.orientation_covariance[0] = -1.0            # no orientation (ROS convention)
    msg.linear_acceleration_covariance[0] = -1.0
    readings = msg_imu_readings(msg)
    assert readings.imu_quaternion is None and readings.imu_covariance is None
    assert readings.specific_force is None and readings.angular_velocity is not None
    msg = _imu()
    msg.orientation_covariance = [0.0] * 9          # unknown: noise.orientation_stddev
    readings = msg_imu_readings(msg)
    assert readings.imu_quaternion is not None and readings.imu_covariance is None


@pytest.mark.parametrize('field, value, match', [
    ('orientation', math.nan, 'imu orientation not finite'),
    ('angular_velocity', math.inf, 'imu angular_velocity not finite'),
    ('linear_acceleration', math.nan, 'imu linear_acceleration not finite'),
    ('orientation_covariance', -2.0, 'orientation_covariance must be positive definite'),
    ('orientation_covariance', math.nan, 'orientation_covariance must be finite')])
def test_bad_imu_values_are_refused_naming_the_field(field, value, match):
    msg = _imu()
    if field == 'orientation_covariance':
        msg.orientation_covariance = [value, 0, 0, 0, 1, 0, 0, 0, 1]
    else:
        getattr(msg, field).x = value
    with pytest.raises(ValueError, match=match):
        msg_imu_readings(msg)
    with pytest.raises(ValueError, match=match):
        read_serialized_imu(serialize_message(msg))


def test_load_cells_are_read_by_name_any_subset_with_errors_naming_topic_and_field():
    reader = NamedReader(NAMES, 'cable_loads', 'effort')
    values = reader.read(['cable_3', 'cable_1'], [30.0, 10.0])
    assert np.array_equal(values, [10.0, np.nan, 30.0, np.nan], equal_nan=True)
    for names, efforts, match in (
            (['cable_1'], [1.0, 2.0], 'cable_loads has 1 names but 2 effort values'),
            (['cable_9'], [1.0], "cable_loads has unknown name 'cable_9'"),
            (['cable_1', 'cable_1'], [1.0, 2.0], "names 'cable_1' more than once"),
            (['cable_2'], [math.inf], "cable_loads effort of 'cable_2' not finite")):
        with pytest.raises(ValueError, match=match):
            reader.read(names, efforts)


def test_swivel_angles_inside_joint_states_are_read_beside_the_lengths():
    swivels = [f'{n}_swivel' for n in NAMES]
    reader = JointStateReader(NAMES, swivels)
    msg = JointState(name=['cable_2_swivel', *NAMES[::-1]], position=[0.5, 4.0, 3.0, 2.0, 1.0])
    msg.header.stamp = Time(sec=3)
    stamp, lengths, angles = reader.read_serialized(serialize_message(msg))
    assert lengths.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert np.array_equal(angles, [np.nan, 0.5, np.nan, np.nan], equal_nan=True)
    plain = JointState(name=list(NAMES), position=[1.0, 2.0, 3.0, 4.0])
    assert reader.read_serialized(serialize_message(plain))[2] is None
    with pytest.raises(ValueError, match='joint_states lacks cable'):
        reader.read(JointState(name=['cable_1_swivel', 'cable_1'], position=[0.1, 1.0]))


def test_a_sensor_pairs_by_nearest_stamp_within_tolerance_or_by_latest_arrival():
    stamped = SensorPairing(depth=3, pairing='stamped', tolerance=1e-6)     # 1000 ns
    for stamp in (1000, 2000, 3000, 4000):
        stamped.add(stamp, arrival=stamp, value=f'r{stamp}')
    assert stamped.match(3400, arrival=0) == 'r3000'
    assert stamped.match(3600, arrival=0) == 'r4000'
    assert stamped.match(900, arrival=0) is None            # pushed out (depth 3)
    assert stamped.match(5001, arrival=0) is None           # beyond the tolerance
    latest = SensorPairing(depth=3, pairing='latest', tolerance=1e-6)
    latest.add(10 ** 12, arrival=5000, value='other clock')
    assert latest.match(7, arrival=5500) == 'other clock'
    assert latest.match(7, arrival=7000) is None            # arrived too long before
    with pytest.raises(ValueError, match='pairing must be one of stamped, latest, off'):
        SensorPairing(3, 'nearest')


def test_the_scheduler_pairs_sensors_when_it_hands_a_measurement_out_never_waiting():
    scheduler = Scheduler(10, np.zeros(6), max_age=0.0, wrench_source='gravity',
                          sensors={'imu': ('stamped', 1e-3), 'loads': ('stamped', 1e-3)})
    assert scheduler.joint_state(1_000_000_000, None, np.ones(4), arrival=0)
    # The IMU comes after the JointState was queued, before its solve: it is paired.
    scheduler.sensor('imu', 1_000_000_100, arrival=1, value='imu')
    measurement = scheduler.next(now=2)
    assert measurement.sensors == {'imu': 'imu', 'loads': None}
    assert scheduler.counts['imu paired'] == 1 and scheduler.counts['loads missing'] == 1


def test_the_suspect_code_round_trips_the_bench_column_names():
    names = measurement_names(4)
    assert names[:11] == ('l_1', 'l_2', 'l_3', 'l_4', 'fx', 'fy', 'fz', 'tx', 'ty', 'tz',
                          'imu')
    assert names[-1] == 'other' and len(names) == 4 + 6 + 1 + 4 + 4 + 1
    assert suspect_code('', 4) == 0.0
    code = suspect_code('l_2;load_3;meas_swivel_4;imu', 4)
    assert suspect_names(code, 4) == ['l_2', 'imu', 'load_3', 'meas_swivel_4']
    assert suspect_names(suspect_code('center_of_mass', 4), 4) == ['other']
    every = ';'.join(measurement_names(15))             # 52 names: exact in a float
    assert suspect_names(suspect_code(every, 15), 15) == list(measurement_names(15))


def test_the_calibration_log_appends_under_one_header_with_empty_cells_for_absent(tmp_path):
    path = tmp_path / 'log.csv'
    log = CalibrationLog(path, 2)
    log.write([1.5, 2.5], [0, 0, -9.81, 0, 0, 0], 1.25,
              Readings(imu_quaternion=[0, 0, 0, 1.0], loads=[np.nan, 7.5]))
    log.write([1.0, 2.0], np.zeros(6), 2.5)
    log.close()
    log = CalibrationLog(path, 2)                        # the same header: appended to
    log.write([1.0, 2.0], np.zeros(6), 3.5)
    log.close()
    lines = path.read_text().splitlines()
    assert lines[0] == ','.join(log_columns(2)) and len(lines) == 4
    first = dict(zip(log_columns(2), lines[1].split(',')))
    assert first['l_1'] == '1.5' and first['fz'] == '-9.81' and first['time'] == '1.25'
    assert first['imu_qw'] == '1.0' and first['imu_wx'] == '' and first['imu_ax'] == ''
    assert first['load_1'] == '' and first['load_2'] == '7.5'
    assert first['meas_swivel_2'] == ''
    assert lines[2].split(',')[len(log_columns(2)) - 1] == '' and \
        lines[2].count(',') == len(log_columns(2)) - 1
    with pytest.raises(ValueError, match='another header'):
        CalibrationLog(path, 3)


def test_a_log_row_costs_little(tmp_path):
    log = CalibrationLog(tmp_path / 'cost.csv', 4)
    rng = np.random.default_rng(1)
    lengths, wrench = rng.uniform(1, 2, 4), rng.normal(size=6)
    readings = Readings(imu_quaternion=np.array([0, 0, 0, 1.0]),
                        angular_velocity=rng.normal(size=3),
                        specific_force=rng.normal(size=3), loads=rng.uniform(5, 20, 4))
    number = 2000
    seconds = min(timeit.repeat(lambda: log.write(lengths, wrench, 1.0, readings),
                                number=number, repeat=3)) / number
    log.close()
    assert seconds < 200e-6, f'{seconds * 1e6:.1f} us per row'


def test_the_acceleration_of_three_positions_is_their_second_difference():
    # x = t^2 / 2 * a at uneven times: the second divided difference is a, exactly.
    a = np.array([0.5, -1.0, 2.0])
    times = np.array([0.0, 0.01, 0.03])
    positions = 0.5 * times[:, None] ** 2 * a
    assert np.allclose(second_difference_acceleration(times, positions), a)
    with pytest.raises(ValueError, match='times must increase'):
        second_difference_acceleration([0.0, 0.0, 1.0], positions)
