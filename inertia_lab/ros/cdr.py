"""sensor_msgs/Imu in little-endian CDR (XCDR1, as rmw_fastrtps writes it), without rclpy.

The IMU stream is the lab's busiest topic (100 Hz of lab time, 9000 messages per wall second
at the pendulum's 90x). Filling an rclpy ``Imu`` and letting rclpy serialize it costs about
twice the CPU of publishing bytes that are already serialized, and a subscriber that only
needs the stamp and gyro z pays most of its time deserializing. This module writes a batch
of Imu messages at once with numpy and reads (stamp, angular_velocity.z) at fixed offsets.

Layout, after the 4-byte encapsulation header ``00 01 00 00`` (offsets below are from the
start of the buffer; CDR aligns each primitive to its size relative to the body at byte 4):

    4   int32   header.stamp.sec
    8   uint32  header.stamp.nanosec
    12  uint32  len(frame_id) + 1, then frame_id bytes and a NUL
    d0  37 float64, d0 = 4 + ceil8(12 + len + 1): orientation x y z w, orientation_covariance
        [9], angular_velocity x y z, angular_velocity_covariance [9], linear_acceleration
        x y z, linear_acceleration_covariance [9]

Reference: OMG DDS-XTypes 1.3, 7.4.3 (XCDR1 encoding); ROS 2 sensor_msgs/msg/Imu.
"""

from __future__ import annotations

import struct

import numpy as np
from numpy.typing import ArrayLike

from inertia_lab.errors import InertiaLabError

__all__ = ['ImuCdrError', 'decode_imu_rate', 'encode_imus', 'imu_size']

_CDR_LE = b'\x00\x01\x00\x00'
_DOUBLES = 37
_RATE_Z = 4 + 9 + 2                     # index of angular_velocity.z among the doubles
_NS = 1_000_000_000
_HEAD = struct.Struct('<iII')
_DOUBLE = struct.Struct('<d')


class ImuCdrError(InertiaLabError, ValueError):
    """Bytes that are not a little-endian CDR sensor_msgs/Imu, or a batch that cannot be
    encoded (the message says which input is wrong)."""


def _first_double(frame_len: int) -> int:
    """Offset (bytes, from the buffer start) of the first float64 for a frame_id of
    ``frame_len`` bytes (without its NUL)."""
    return 4 + ((12 + frame_len + 1 + 7) & ~7)


def imu_size(frame_id: str) -> int:
    """Serialized size (bytes) of a sensor_msgs/Imu with ``frame_id``."""
    return _first_double(len(frame_id.encode())) + 8 * _DOUBLES


def encode_imus(frame_id: str, stamps_ns: ArrayLike, orientation_xyzw: ArrayLike,
                orientation_covariance: ArrayLike, angular_velocity: ArrayLike,
                angular_velocity_covariance: ArrayLike, linear_acceleration: ArrayLike,
                linear_acceleration_covariance: ArrayLike) -> list[bytes]:
    """Serialize ``n`` sensor_msgs/Imu messages, one ``bytes`` each (rclpy publishes them with
    ``Publisher.publish(bytes)``).

    Args:
        frame_id: header.frame_id of every message (ASCII or UTF-8, no NUL).
        stamps_ns: (n,) header stamps, int ns >= 0 (sec = ns // 1e9, nanosec = ns % 1e9).
        orientation_xyzw: (n, 4) quaternion x, y, z, w.
        orientation_covariance, angular_velocity_covariance, linear_acceleration_covariance:
            9 values each (row-major 3x3, the same in every message) or (n, 9).
        angular_velocity: (n, 3) rad/s.
        linear_acceleration: (n, 3) m/s^2.

    Raises:
        ImuCdrError: wrong shapes, a stamp out of range or a NUL in ``frame_id``.
    """
    frame = frame_id.encode()
    if b'\x00' in frame:
        raise ImuCdrError('frame_id must not contain a NUL character')
    stamps = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
    n = stamps.size
    if n and (stamps.min() < 0 or stamps.max() // _NS > 2 ** 31 - 1):
        raise ImuCdrError('stamps_ns must be in [0, 2^31 s) as int ns')
    d0 = _first_double(len(frame))
    size = d0 + 8 * _DOUBLES
    layout = np.dtype({'names': ['head', 'sec', 'nanosec', 'strlen', 'frame', 'doubles'],
                       'formats': [('u1', (4,)), '<i4', '<u4', '<u4', f'S{len(frame) + 1}',
                                   ('<f8', (_DOUBLES,))],
                       'offsets': [0, 4, 8, 12, 16, d0], 'itemsize': size})
    out = np.zeros(n, layout)
    out['head'] = np.frombuffer(_CDR_LE, np.uint8)
    out['sec'] = stamps // _NS
    out['nanosec'] = stamps % _NS
    out['strlen'] = len(frame) + 1
    out['frame'] = frame                   # numpy pads the S field with the NUL
    d = out['doubles']
    for lo, width, name, values in ((0, 4, 'orientation_xyzw', orientation_xyzw),
                                    (4, 9, 'orientation_covariance', orientation_covariance),
                                    (13, 3, 'angular_velocity', angular_velocity),
                                    (16, 9, 'angular_velocity_covariance',
                                     angular_velocity_covariance),
                                    (25, 3, 'linear_acceleration', linear_acceleration),
                                    (28, 9, 'linear_acceleration_covariance',
                                     linear_acceleration_covariance)):
        a = np.asarray(values, dtype=np.float64)
        if a.shape not in ((n, width),) + (((width,),) if width == 9 else ()):
            raise ImuCdrError(f'{name} must have shape ({n}, {width})'
                              + (' or (9,)' if width == 9 else '') + f', not {a.shape}')
        d[:, lo:lo + width] = a
    raw = out.tobytes()
    return [raw[i:i + size] for i in range(0, n * size, size)]


def decode_imu_rate(raw: bytes | memoryview) -> tuple[int, float]:
    """(header stamp in ns, angular_velocity.z in rad/s) of a serialized sensor_msgs/Imu.

    Raises:
        ImuCdrError: not little-endian CDR, or shorter than an Imu with its frame_id.
    """
    data = raw if type(raw) is bytes else bytes(raw[:4096])
    if len(data) < 16 or data[1] != 1:
        raise ImuCdrError('not a little-endian CDR sensor_msgs/Imu message')
    sec, nanosec, strlen = _HEAD.unpack_from(data, 4)
    offset = _first_double(strlen - 1) + 8 * _RATE_Z
    if strlen < 1 or offset + 8 > len(data):
        raise ImuCdrError('truncated sensor_msgs/Imu message')
    return sec * _NS + nanosec, _DOUBLE.unpack_from(data, offset)[0]
