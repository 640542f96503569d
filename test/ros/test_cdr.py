"""sensor_msgs/Imu CDR: the lab's batch encoder writes exactly rclpy's bytes, and the fast
reader returns exactly what rclpy and rosbags read."""

from __future__ import annotations

import numpy as np
import pytest

from inertia_lab.bag.reader import decode
from inertia_lab.ros.cdr import ImuCdrError, decode_imu_rate, encode_imus, imu_size

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402


def _batch(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        'stamps_ns': rng.integers(0, 2 ** 31 * 10 ** 9 - 1, n),
        'orientation_xyzw': rng.normal(size=(n, 4)),
        'orientation_covariance': rng.normal(size=9),
        'angular_velocity': rng.normal(size=(n, 3)),
        'angular_velocity_covariance': rng.normal(size=(n, 9)),
        'linear_acceleration': rng.normal(size=(n, 3)) * 10,
        'linear_acceleration_covariance': rng.normal(size=9),
    }


def _rclpy_imu(frame: str, b: dict[str, np.ndarray], i: int) -> Imu:
    m = Imu()
    m.header.frame_id = frame
    ns = int(b['stamps_ns'][i])
    m.header.stamp.sec, m.header.stamp.nanosec = ns // 10 ** 9, ns % 10 ** 9
    q = b['orientation_xyzw'][i]
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = map(float, q)
    w, a = b['angular_velocity'][i], b['linear_acceleration'][i]
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = map(float, w)
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = map(float, a)
    m.orientation_covariance = b['orientation_covariance'].tolist()
    m.angular_velocity_covariance = b['angular_velocity_covariance'][i].tolist()
    m.linear_acceleration_covariance = b['linear_acceleration_covariance'].tolist()
    return m


@pytest.mark.parametrize('frame', ['', 'a', 'gx1', 'gx1_', 'gx1_link', 'gx1_link_9', 'ïmu'])
def test_the_batch_is_byte_for_byte_what_rclpy_serializes(frame: str) -> None:
    # every frame_id length modulo 8 moves the doubles' alignment padding
    # (rclpy leaves whatever its buffer held in the alignment padding before the doubles;
    # the lab writes zeros there, so bags are reproducible: compare all but those bytes)
    b = _batch(25)
    raws = encode_imus(frame, **b)
    assert len(raws) == 25
    pad = slice(16 + len(frame.encode()) + 1, imu_size(frame) - 37 * 8)
    for i, raw in enumerate(raws):
        ref = bytearray(serialize_message(_rclpy_imu(frame, b, i)))
        assert len(raw) == len(ref) == imu_size(frame)
        assert raw[pad] == bytes(pad.stop - pad.start)
        ref[pad] = raw[pad]
        assert raw == bytes(ref)


def test_rclpy_and_rosbags_read_the_batch_back() -> None:
    b = _batch(5, seed=3)
    for i, raw in enumerate(encode_imus('gx1_link', **b)):
        m = deserialize_message(raw, Imu)
        assert m.angular_velocity.z == b['angular_velocity'][i, 2]
        r = decode('sensor_msgs/msg/Imu', raw)
        assert r.header.stamp.sec * 10 ** 9 + r.header.stamp.nanosec == b['stamps_ns'][i]
        assert list(r.linear_acceleration_covariance) == \
            b['linear_acceleration_covariance'].tolist()


@pytest.mark.parametrize('frame', ['', 'gx1_link', 'a_longer_frame_name'])
def test_the_fast_reader_returns_the_stamp_and_gyro_z(frame: str) -> None:
    b = _batch(10, seed=7)
    for i in range(10):
        raw = serialize_message(_rclpy_imu(frame, b, i))
        assert decode_imu_rate(raw) == (int(b['stamps_ns'][i]),
                                        float(b['angular_velocity'][i, 2]))
        assert decode_imu_rate(memoryview(raw)) == decode_imu_rate(raw)


def test_nan_and_an_empty_batch_pass_through() -> None:
    b = _batch(3)
    b['angular_velocity'][1, 2] = np.nan
    raws = encode_imus('gx1_link', **b)
    assert np.isnan(decode_imu_rate(raws[1])[1])
    empty = {k: (v[:0] if v.shape != (9,) else v) for k, v in _batch(0).items()}
    assert encode_imus('gx1_link', **empty) == []


@pytest.mark.parametrize('raw, why', [
    (b'', 'not a little-endian'),
    (b'\x00\x00\x00\x00' + bytes(320), 'not a little-endian'),        # big-endian CDR
    (serialize_message(Imu())[:100], 'truncated'),
    (b'\x00\x01\x00\x00' + bytes(12), 'truncated'),                   # strlen 0
])
def test_the_fast_reader_refuses_what_is_not_an_imu(raw: bytes, why: str) -> None:
    with pytest.raises(ImuCdrError, match=why):
        decode_imu_rate(raw)


def test_the_encoder_names_a_bad_input() -> None:
    b = _batch(4)
    with pytest.raises(ImuCdrError, match='NUL'):
        encode_imus('gx1\x00', **b)
    with pytest.raises(ImuCdrError, match=r'angular_velocity must have shape \(4, 3\)'):
        encode_imus('gx1', **{**b, 'angular_velocity': np.zeros((4, 2))})
    with pytest.raises(ImuCdrError, match=r'orientation_covariance must have shape'):
        encode_imus('gx1', **{**b, 'orientation_covariance': np.zeros(8)})
    with pytest.raises(ImuCdrError, match='stamps_ns'):
        encode_imus('gx1', **{**b, 'stamps_ns': np.array([-1, 0, 1, 2])})
