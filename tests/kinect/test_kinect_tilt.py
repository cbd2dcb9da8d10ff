"""Motor state parsing and tilt request encoding."""

import struct

import pytest

from kinect_io.kinect.tilt import (TiltStatus, clamp_tilt_deg, make_motor_state, parse_audio_motor_state,
                                   parse_motor_state, tilt_wvalue)


def test_parse_1414_state_bytes():
    buf = bytes([0, 0]) + struct.pack(">hhh", -12, 815, 40) + bytes([0xF6, 0x04])  # tilt -5 deg, moving
    s = parse_motor_state(buf)
    assert s.accel_counts == (-12, 815, 40)
    assert s.motor_tilt_deg == -5.0 and s.status is TiltStatus.MOVING
    assert s.accel_g[1] == pytest.approx(815 / 819)
    assert abs(s.pitch_deg - 2.8) < 0.1 and abs(s.roll_deg + 0.84) < 0.1


def test_unknown_tilt_and_wrong_length():
    s = parse_motor_state(make_motor_state((0, 819, 0), None, 0x7))
    assert s.motor_tilt_deg is None and s.status is TiltStatus.UNKNOWN
    with pytest.raises(ValueError):
        parse_motor_state(b"\x00" * 9)


def test_tilt_wvalue_is_twice_degrees_as_int16_and_clamped():
    assert tilt_wvalue(10) == 20
    assert tilt_wvalue(-15) == (-30) & 0xFFFF
    assert tilt_wvalue(45) == 62 and clamp_tilt_deg(-40) == -31


def test_up_vector_level_camera_points_along_minus_y():
    up = parse_motor_state(make_motor_state((0, 819, 0), 0.0)).up_cam()
    assert up == pytest.approx((0.0, -1.0, 0.0))


def test_audio_motor_state():
    reply = bytearray(0x68)
    struct.pack_into("<4i", reply, 16, 3, 800, -20, 7)
    s = parse_audio_motor_state(bytes(reply))
    assert s.accel_counts == (3, 800, -20) and s.motor_tilt_deg == 7.0
