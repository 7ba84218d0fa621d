"""Every conversion between ROS messages and the core's arrays, in one place.

Poses are [x, y, z, roll, pitch, yaw] (m, rad, R = Rz(yaw) Ry(pitch) Rx(roll)); messages
carry unit quaternions (x, y, z, w) as geometry_msgs does. Stamps are handled as integer
nanoseconds. A pose covariance over the Euler angles becomes the ROS convention's over
rotations about the fixed (base frame) axes with :func:`euler_rate_matrix`.

The estimator nodes take their inputs serialized (rclpy's ``raw=True`` subscriptions) and
read them here: :func:`read_serialized_wrench` and :meth:`JointStateReader.read_serialized`
parse the CDR bytes of the usual layout (little endian, the robot's cable names in order)
directly, and hand anything else to rclpy's deserializer and the message readers, so the
result and the errors are the same either way. That skips building a Python message per
input, most of what an input costs the node. The IMU is read from its bytes the same way
(:func:`read_serialized_imu`; its layout has no sequence, so every little-endian message
is).

The optional sensors become a :class:`~cdpr_fk_ros.sensors.Readings`: the IMU's orientation,
its covariance, angular rate and specific force (:func:`imu_readings`), and the load cells'
and swivel encoders' values in cable order with NaN where a cable has none
(:class:`NamedReader`). A field the ROS convention marks as absent (covariance[0] = -1) is
left out; a value that is not finite, a name that is unknown or repeated, or counts that
differ raise ValueError naming the topic and the field.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
import math
import struct
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState

from ..rotation import euler_to_quaternion, quaternion_to_euler  # noqa: F401 (exported)
from ..sensors import Readings
from ..typing_ import ArrayLike, FloatArray, Vector

# CDR encapsulation header of plain little-endian data (its kind, then two option bytes);
# offsets align from after it.
_CDR_LE = b'\x00\x01'
_CDR_LE_HEADER = _CDR_LE + b'\x00\x00'
_HEADER = struct.Struct('<iII')        # stamp.sec, stamp.nanosec, frame_id length
_COUNT = struct.Struct('<I')
_WRENCH = struct.Struct('<6d')
_STAMP = struct.Struct('<iI')
_POSE = struct.Struct('<7d')
#: sensor_msgs/Imu after its header: orientation (4), its covariance (9), angular velocity
#: (3), its covariance (9), linear acceleration (3), its covariance (9).
_IMU = struct.Struct('<37d')


def stamp_ns(stamp: Any) -> int:
    """builtin_interfaces/Time -> int nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def fill_pose(target: Any, pose: Vector) -> None:
    """Write [x, y, z, roll, pitch, yaw] into a geometry_msgs/Pose (reused messages too)."""
    position, orientation = target.position, target.orientation
    position.x, position.y, position.z = float(pose[0]), float(pose[1]), float(pose[2])
    orientation.x, orientation.y, orientation.z, orientation.w = euler_to_quaternion(
        float(pose[3]), float(pose[4]), float(pose[5]))


class PoseStampedWriter:
    """geometry_msgs/PoseStamped as CDR bytes (little endian), for one ``frame_id``.

    rclpy publishes bytes as they are, skipping the conversion of a Python message: the
    estimator node's pose, on every solve, is written here.
    """

    def __init__(self, frame_id: str) -> None:
        encoded = frame_id.encode() + b'\x00'
        # The encapsulation, the stamp (8 bytes) and frame_id, then padding to the doubles'
        # alignment of 8 from the CDR origin (byte 4).
        size = 8 + 4 + len(encoded)
        self._frame = struct.pack('<I', len(encoded)) + encoded + b'\x00' * (-size % 8)

    def serialize(self, stamp: Any, pose: Vector) -> bytes:
        """builtin_interfaces/Time and [x, y, z, roll, pitch, yaw] (m, rad) -> bytes."""
        x, y, z, roll, pitch, yaw = (float(v) for v in pose[:6])
        return b''.join((_CDR_LE_HEADER, _STAMP.pack(stamp.sec, stamp.nanosec),
                         self._frame,
                         _POSE.pack(x, y, z, *euler_to_quaternion(roll, pitch, yaw))))


def pose_to_msg(pose: Vector, stamp: Any, frame_id: str) -> PoseStamped:
    """[x, y, z, roll, pitch, yaw] -> geometry_msgs/PoseStamped."""
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    fill_pose(msg.pose, pose)
    return msg


def msg_to_pose(msg: Any) -> FloatArray:
    """geometry_msgs/PoseStamped -> ndarray [x, y, z, roll, pitch, yaw]."""
    p, o = msg.pose.position, msg.pose.orientation
    return np.array([p.x, p.y, p.z, *quaternion_to_euler(o.x, o.y, o.z, o.w)])


def wrench_to_msg(wrench: Iterable[float], stamp: Any, frame_id: str) -> WrenchStamped:
    """[fx, fy, fz, tx, ty, tz] (N, N m) -> geometry_msgs/WrenchStamped."""
    msg = WrenchStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in wrench)
    return msg


def imu_to_msg(quaternion: Iterable[float], angular_velocity: Iterable[float],
               specific_force: Iterable[float], stddevs: tuple[ArrayLike, float, float],
               stamp: Any, frame_id: str) -> Imu:
    """An IMU's readings -> sensor_msgs/Imu.

    Parameters
    ----------
    quaternion : array_like, shape (4,)
        The IMU frame in its world frame, x, y, z, w.
    angular_velocity, specific_force : array_like, shape (3,)
        rad/s and m/s^2 (a - g: +g up at rest), IMU frame.
    stddevs : (array_like, float, float)
        The orientation's (3 values, rad), the rate's (rad/s) and the specific force's
        (m/s^2) standard deviations per axis: the covariances' diagonals.
    """
    msg = Imu()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    o.x, o.y, o.z, o.w = (float(v) for v in quaternion)
    w.x, w.y, w.z = (float(v) for v in angular_velocity)
    a.x, a.y, a.z = (float(v) for v in specific_force)
    orientation, rate, force = stddevs
    msg.orientation_covariance = np.diag(np.square(np.broadcast_to(
        np.asarray(orientation, dtype=float), (3,)))).ravel().tolist()
    msg.angular_velocity_covariance = (np.eye(3) * float(rate) ** 2).ravel().tolist()
    msg.linear_acceleration_covariance = (np.eye(3) * float(force) ** 2).ravel().tolist()
    return msg


def msg_to_wrench(msg: WrenchStamped) -> FloatArray:
    """geometry_msgs/WrenchStamped -> ndarray [fx, fy, fz, tx, ty, tz]."""
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array((f.x, f.y, f.z, t.x, t.y, t.z))


def _after_header(data: bytes) -> tuple[int, int, int]:
    """(sec, nanosec, offset after header.frame_id) of serialized little-endian CDR."""
    sec, nanosec, size = _HEADER.unpack_from(data, 4)
    return sec, nanosec, 16 + size


def _align(offset: int, alignment: int) -> int:
    """Offset rounded up to a multiple of ``alignment`` from the CDR origin (byte 4)."""
    return offset + (-(offset - 4) % alignment)


def read_serialized_stamp(data: bytes, msg_type: Any) -> int:
    """header.stamp, int ns, of a serialized message of ``msg_type`` whose first field is a
    std_msgs/Header; read from the bytes when they are little-endian CDR."""
    if data[:2] == _CDR_LE and len(data) >= 16:
        sec, nanosec, _ = _after_header(data)
        return sec * 1_000_000_000 + nanosec
    return stamp_ns(deserialize_message(data, msg_type).header.stamp)


def read_serialized_wrench(data: bytes) -> tuple[int, FloatArray]:
    """Serialized geometry_msgs/WrenchStamped -> (stamp, int ns; wrench, shape (6,)).

    The wrench is [fx, fy, fz, tx, ty, tz], N and N m.
    """
    if data[:2] == _CDR_LE and len(data) >= 16:
        sec, nanosec, offset = _after_header(data)
        offset = _align(offset, 8)
        if offset + 48 <= len(data):
            return (sec * 1_000_000_000 + nanosec,
                    np.array(_WRENCH.unpack_from(data, offset)))
    msg = deserialize_message(data, WrenchStamped)
    return stamp_ns(msg.header.stamp), msg_to_wrench(msg)


def imu_readings(orientation: Sequence[float], orientation_covariance: Sequence[float],
                 angular_velocity: Sequence[float],
                 angular_velocity_covariance: Sequence[float],
                 linear_acceleration: Sequence[float],
                 linear_acceleration_covariance: Sequence[float]) -> Readings:
    """The fields of a sensor_msgs/Imu (sequences of floats) -> :class:`Readings`.

    A field whose covariance starts with -1 is absent (the ROS convention) and left None;
    an all-zero orientation covariance ("unknown") leaves ``imu_covariance`` None, so the
    robot file's ``noise.orientation_stddev`` is used. ``linear_acceleration`` is the
    specific force, m/s^2, and ``angular_velocity`` rad/s, both in the IMU frame.

    Raises
    ------
    ValueError
        Naming the field, for a value that is not finite or an orientation covariance that
        is not symmetric positive definite.
    """
    def field(name: str, values: Sequence[float], covariance: Sequence[float]
              ) -> FloatArray | None:
        if covariance[0] == -1.0:
            return None
        if not all(map(math.isfinite, values)):
            raise ValueError(f'imu {name} not finite: {list(values)}')
        return np.array(values, dtype=float)

    quaternion = field('orientation', orientation, orientation_covariance)
    covariance: FloatArray | None = None
    if quaternion is not None and any(orientation_covariance):
        covariance = np.array(orientation_covariance, dtype=float).reshape(3, 3)
        if not np.isfinite(covariance).all() or \
                np.abs(covariance - covariance.T).max() > 1e-9 * np.abs(covariance).max():
            raise ValueError('imu orientation_covariance must be finite and symmetric, got '
                             f'{covariance.ravel().tolist()}')
        try:
            np.linalg.cholesky(covariance)
        except np.linalg.LinAlgError:
            raise ValueError('imu orientation_covariance must be positive definite, got '
                             f'{covariance.ravel().tolist()}') from None
    return Readings(imu_quaternion=quaternion, imu_covariance=covariance,
                    angular_velocity=field('angular_velocity', angular_velocity,
                                           angular_velocity_covariance),
                    specific_force=field('linear_acceleration', linear_acceleration,
                                         linear_acceleration_covariance))


def msg_imu_readings(msg: Imu) -> Readings:
    """sensor_msgs/Imu -> :class:`Readings` (:func:`imu_readings`)."""
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return imu_readings((o.x, o.y, o.z, o.w), tuple(msg.orientation_covariance),
                        (w.x, w.y, w.z), tuple(msg.angular_velocity_covariance),
                        (a.x, a.y, a.z), tuple(msg.linear_acceleration_covariance))


def read_serialized_imu(data: bytes) -> tuple[int, Readings]:
    """Serialized sensor_msgs/Imu -> (stamp, int ns; :class:`Readings`).

    Raises
    ------
    ValueError
        As :func:`imu_readings`.
    """
    if data[:2] == _CDR_LE and len(data) >= 16:
        sec, nanosec, offset = _after_header(data)
        offset = _align(offset, 8)
        if offset + _IMU.size <= len(data):
            v = _IMU.unpack_from(data, offset)
            return (sec * 1_000_000_000 + nanosec,
                    imu_readings(v[0:4], v[4:13], v[13:16], v[16:25], v[25:28], v[28:37]))
    msg = deserialize_message(data, Imu)
    return stamp_ns(msg.header.stamp), msg_imu_readings(msg)


class NamedReader:
    """One field of a sensor_msgs/JointState read by name, any subset of ``names``, in
    their order, NaN for a name the message lacks (the load cells' ``effort``, the swivel
    encoders' ``position``).

    Parameters
    ----------
    names : sequence of str
        The names in robot (cable) order.
    topic, field : str
        For the error messages (``cable_loads``, ``effort``).
    """

    def __init__(self, names: Iterable[str], topic: str, field: str) -> None:
        self.names = tuple(names)
        self.topic = topic
        self.field = field
        self._index = {name: i for i, name in enumerate(self.names)}

    def read(self, names: Iterable[str], values: Iterable[float]) -> FloatArray:
        """Names and values of one message -> ndarray shape (len(self.names),), NaN absent.

        Raises
        ------
        ValueError
            Naming the topic and field: counts that differ, unknown or repeated names,
            values that are not finite.
        """
        names, values = list(names), list(values)
        if len(names) != len(values):
            raise ValueError(f'{self.topic} has {len(names)} names but {len(values)} '
                             f'{self.field} values')
        out = np.full(len(self.names), np.nan)
        for name, value in zip(names, values):
            i = self._index.get(name)
            if i is None:
                raise ValueError(f'{self.topic} has unknown name {name!r}; expected some of '
                                 f'{list(self.names)}')
            if not math.isnan(out[i]):
                raise ValueError(f'{self.topic} names {name!r} more than once')
            if not math.isfinite(value):
                raise ValueError(f'{self.topic} {self.field} of {name!r} not finite: {value}')
            out[i] = value
        return out

    def read_msg(self, msg: JointState) -> FloatArray:
        """A sensor_msgs/JointState -> its ``field`` by name (:meth:`read`)."""
        return self.read(msg.name, getattr(msg, self.field))


def euler_rate_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """E with omega = E d(roll, pitch, yaw): small Euler changes as a rotation about the
    fixed axes, ndarray shape (3, 3).

    For R = Rz(yaw) Ry(pitch) Rx(roll), dR R^T = [omega]x with
    omega = Rz Ry e_x droll + Rz e_y dpitch + e_z dyaw (base frame, rad).
    """
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def ros_pose_covariance(pose: Vector, covariance: FloatArray) -> FloatArray:
    """Covariance over [x, y, z, roll, pitch, yaw] -> the ROS convention's, shape (6, 6).

    The ROS convention (geometry_msgs/PoseWithCovariance) is over (x, y, z, rotation about
    the fixed X, Y and Z axes); here the fixed axes are the base frame's. To first order
    the rotation is E d(roll, pitch, yaw) (:func:`euler_rate_matrix`), so the covariance
    is J C J^T with J = diag(I, E).
    """
    jac = np.eye(6)
    jac[3:, 3:] = euler_rate_matrix(*pose[3:6])
    return jac @ covariance @ jac.T


class JointStateReader:
    """Reads the cable lengths of a sensor_msgs/JointState by name, in robot order, and the
    swivel encoders' angles when the driver's message carries them too.

    Parameters
    ----------
    cable_names : sequence of str
        ``robot.cable_names``.
    swivel_names : sequence of str, optional
        ``robot.swivel_names`` (:mod:`cdpr_fk_ros.sensors`): entries of these names are
        swivel angles, rad, not lengths; any subset may be present.
    """

    def __init__(self, cable_names: Iterable[str], swivel_names: Sequence[str] = ()) -> None:
        self.swivels = NamedReader(swivel_names, 'joint_states', 'position') \
            if swivel_names else None
        self.names = tuple(cable_names)
        self._names = list(self.names)
        self._index = {name: i for i, name in enumerate(self.names)}
        # Each name as CDR writes it: its length with the terminating NUL, then the bytes.
        self._encoded = [(len(name.encode()) + 1, name.encode() + b'\x00')
                         for name in self.names]
        self._positions = struct.Struct(f'<{len(self.names)}d')

    def read_serialized(self, data: bytes) -> tuple[Any, FloatArray, FloatArray | None]:
        """Serialized sensor_msgs/JointState -> (builtin_interfaces/Time, lengths (m,),
        swivel angles (m,) or None).

        The usual layout (little endian, the robot's names in robot order, one position
        each) is read from the bytes; anything else is deserialized and read by name with
        :meth:`read`, so the result and the errors are the same.

        Raises
        ------
        ValueError
            As :meth:`read`.
        """
        lengths = None
        if data[:2] == _CDR_LE and len(data) >= 16:
            sec, nanosec, offset = _after_header(data)
            lengths = self._read_positions(data, _align(offset, 4))
        if lengths is None:
            msg = deserialize_message(data, JointState)
            return (msg.header.stamp, *self.read(msg))
        return Time(sec=sec, nanosec=nanosec), lengths, None

    def read(self, msg: JointState) -> tuple[FloatArray, FloatArray | None]:
        """Lengths (m,) and swivel angles ((m,) with NaN where absent, or None when the
        message has none) of a JointState.

        Raises
        ------
        ValueError
            As :meth:`lengths`, and :meth:`NamedReader.read` for the swivel entries.
        """
        swivels = self.swivels
        if swivels is None or not any(name in swivels._index for name in msg.name):
            return self.lengths(msg), None
        names, positions = list(msg.name), list(msg.position)
        if len(names) != len(positions):
            raise ValueError(f'joint_states has {len(names)} names but {len(positions)} '
                             'positions')
        cables = [i for i, name in enumerate(names) if name not in swivels._index]
        others = [i for i in range(len(names)) if i not in cables]
        return (self._by_name([names[i] for i in cables], [positions[i] for i in cables],
                              'positions'),
                swivels.read([names[i] for i in others], [positions[i] for i in others]))

    def _read_positions(self, data: bytes, offset: int) -> FloatArray | None:
        """The positions after the names at ``offset``, or None if they are not the usual."""
        end = len(data)
        if offset + 4 > end or _COUNT.unpack_from(data, offset)[0] != len(self.names):
            return None
        offset += 4
        for size, encoded in self._encoded:
            offset = _align(offset, 4)
            if offset + 4 + size > end or _COUNT.unpack_from(data, offset)[0] != size or \
                    data[offset + 4:offset + 4 + size] != encoded:
                return None
            offset += 4 + size
        offset = _align(offset, 4)
        if offset + 4 > end or _COUNT.unpack_from(data, offset)[0] != len(self.names):
            return None
        offset = _align(offset + 4, 8)
        if offset + self._positions.size > end:
            return None
        return np.array(self._positions.unpack_from(data, offset))

    def lengths(self, msg: JointState) -> FloatArray:
        """Actuated lengths (``position``) in robot order, ndarray shape (m,).

        Raises
        ------
        ValueError
            Naming the problem: count, unknown, missing or duplicated names.
        """
        return self.values(msg, msg.position, 'positions')

    def values(self, msg: JointState, values: Sequence[float], what: str = 'efforts'
               ) -> FloatArray:
        """A JointState field (``msg.position``, ``msg.effort``) in robot order, shape (m,).

        Raises
        ------
        ValueError
            Naming the problem: count, unknown, missing or duplicated names.
        """
        return self._by_name(msg.name, values, what)

    def _by_name(self, names: Sequence[str], values: Sequence[float], what: str
                 ) -> FloatArray:
        if names == self._names and len(values) == len(names):
            return np.array(values, dtype=float)       # the usual case: robot order
        names, values = list(names), list(values)
        if len(names) != len(values):
            raise ValueError(f'joint_states has {len(names)} names but {len(values)} '
                             f'{what}')
        if len(set(names)) != len(names):
            duplicated = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f'joint_states names {duplicated} more than once')
        unknown = [n for n in names if n not in self._index]
        if unknown:
            raise ValueError(f'joint_states has unknown cable name(s) {unknown}; '
                             f'expected {list(self.names)}')
        missing = [n for n in self.names if n not in names]
        if missing:
            raise ValueError(f'joint_states lacks cable(s) {missing}')
        out = np.empty(len(self.names))
        for name, value in zip(names, values):
            out[self._index[name]] = value
        return out
