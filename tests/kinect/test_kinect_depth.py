"""11-bit depth unpacking against an independent bit-by-bit reference packer."""

import numpy as np
import pytest

from kinect_io.kinect.depth import NO_READING_RAW, pack_11bit, unpack_11bit


def _reference_pack(values):
    # MSB-first: concatenate each value's 11 bits, cut into bytes (OpenKinect protocol notes).
    bits = "".join(format(int(v), "011b") for v in values)
    return bytes(int(bits[i:i + 8], 2) for i in range(0, len(bits), 8))


def test_known_group():
    values = [0, 1, 2047, 1024, 5, 700, 1999, 3]
    data = _reference_pack(values)
    assert len(data) == 11
    assert unpack_11bit(data, width=8, height=1).tolist() == [values]
    assert pack_11bit(np.array(values)) == data


def test_round_trip_full_frame_against_reference():
    rng = np.random.default_rng(0)
    raw = rng.integers(0, 2048, (480, 640), dtype=np.uint16)
    raw[0, :16] = NO_READING_RAW
    data = pack_11bit(raw)
    assert len(data) == 422_400
    # the vectorised packer agrees with the bit-string reference on a slice
    assert data[:11 * 40] == _reference_pack(raw.reshape(-1)[:320])
    out = unpack_11bit(data)
    assert out.dtype == np.uint16 and out.shape == (480, 640)
    np.testing.assert_array_equal(out, raw)
    assert (out[0, :16] == 2047).all()


def test_fill_bytes_unpack_to_no_reading():
    assert (unpack_11bit(b"\xff" * 11, width=8, height=1) == NO_READING_RAW).all()


def test_wrong_size_is_an_error():
    with pytest.raises(ValueError, match="422400 bytes"):
        unpack_11bit(b"\x00" * 1000)
    with pytest.raises(ValueError):
        pack_11bit(np.array([2048] * 8))
