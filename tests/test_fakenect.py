"""fakenect dumps: the on-disk format (little-endian PGM), round trips, calibration, broken input."""

from __future__ import annotations

import json
import logging
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.ndimage import maximum_filter, minimum_filter

from kinect_io.errors import InputError, SourceError
from kinect_io.fakenect import FakenectSource, FakenectWriter
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.registration import KINECT_V1_DISPARITY, DepthCalibration, raw_to_meters

TINY = CameraIntrinsics(fx=20.0, fy=20.0, cx=7.5, cy=5.5, width=16, height=12)
# identity registration: depth pixel == colour pixel, so the reader's decoding is visible
IDENTITY = DepthCalibration(depth=TINY, color=TINY, R_color_depth=np.eye(3), t_color_depth_m=(0, 0, 0))


def hand_made_dump(path: Path, n: int = 4, t0: float = 1294185254.5, dt: float = 1 / 30,
                   accel: bool = True) -> list[np.ndarray]:
    """A dump written byte by byte as libfreenect's record.c does (not with our writer)."""
    path.mkdir()
    raws, lines = [], []
    rng = np.random.default_rng(0)
    for i in range(n):
        t = t0 + i * dt
        raw = rng.integers(400, 1000, (12, 16)).astype(np.uint16)
        raw[0, :4] = 2047
        raws.append(raw)
        d = f"d-{t:f}-{1000 + i * 2}.pgm"
        (path / d).write_bytes(b"P5 16 12 65535\n" + raw.astype("<u2").tobytes())
        r = f"r-{t + 0.004:f}-{1001 + i * 2}.ppm"
        (path / r).write_bytes(b"P6 16 12 255\n" + np.full((12, 16, 3), i * 10, np.uint8).tobytes())
        lines += [d, r]
        if accel:
            a = f"a-{t + 0.005:f}-{1001 + i * 2}.dump"
            (path / a).write_bytes(np.array([12, -800, 40], "<i2").tobytes() + bytes([0xFA, 0]) +
                                   np.array([0], "<i4").tobytes())
            lines.append(a)
    (path / "INDEX.txt").write_text("\n".join(lines) + "\n")
    (path / "calibration.json").write_text(json.dumps(IDENTITY.to_dict()))
    return raws


def test_reads_record_c_layout_little_endian(tmp_path):
    raws = hand_made_dump(tmp_path / "dump")
    src = FakenectSource(tmp_path / "dump", realtime=False)
    assert len(src) == 4 and src.intrinsics == TINY
    frames = list(src)
    for i, (f, raw) in enumerate(zip(frames, raws)):
        np.testing.assert_allclose(f.depth_m, raw_to_meters(raw), rtol=1e-6)
        assert np.all(f.depth_m[0, :4] == 0)  # 2047 = no reading
        assert np.all(f.rgb == i * 10)
        # t_s is the recorder's wall clock in seconds (the colour frame's), not the device ticks
        assert f.t_s == pytest.approx(1294185254.5 + i / 30 + 0.004, abs=1e-6)
    assert src.nominal_fps == pytest.approx(30.0, rel=1e-3)


def test_accelerometer_dumps_are_parsed(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    samples = FakenectSource(tmp_path / "dump").accel_samples
    assert len(samples) == 2
    assert samples[0].accel_counts == (12, -800, 40) and samples[0].tilt_deg == -3.0


def test_writer_layout_matches_record_c(tmp_path):
    raw = np.arange(16 * 12, dtype=np.uint16).reshape(12, 16) + 300
    with FakenectWriter(tmp_path / "dump", calibration=IDENTITY) as w:
        w.write_raw(np.zeros((12, 16, 3), np.uint8), raw, 1000.25, device_timestamp=77)
    index = (tmp_path / "dump" / "INDEX.txt").read_text().split()
    assert index == ["d-1000.250000-77.pgm", "r-1000.250000-77.ppm"]
    data = (tmp_path / "dump" / index[0]).read_bytes()
    assert data.startswith(b"P5 16 12 65535\n")
    payload = data[len(b"P5 16 12 65535\n"):]
    assert payload[:2] == bytes([300 & 0xFF, 300 >> 8])  # little-endian, unlike standard PGM
    assert (tmp_path / "dump" / index[1]).read_bytes().startswith(b"P6 16 12 255\n")


def test_raw_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(3)
    raws = [rng.integers(0, 2048, (12, 16)).astype(np.uint16) for _ in range(3)]
    rgbs = [rng.integers(0, 256, (12, 16, 3), dtype=np.uint8) for _ in range(3)]
    with FakenectWriter(tmp_path / "dump", calibration=IDENTITY) as w:
        for i in range(3):
            w.write_raw(rgbs[i], raws[i], 5.0 + i / 30)
    src = FakenectSource(tmp_path / "dump", realtime=False)
    for i in range(3):
        rgb, raw = src.read_raw(i)
        np.testing.assert_array_equal(raw, raws[i])
        np.testing.assert_array_equal(rgb, rgbs[i])


def test_registered_round_trip_with_kinect_calibration(tmp_path):
    intr = CameraIntrinsics()
    rng = np.random.default_rng(5)
    depth = np.full((480, 640), 2.8, np.float32)
    depth[120:360, 220:420] = 1.3  # a box in front of a wall
    frames = [RGBDFrame(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8), depth.copy(),
                        50.0 + i / 30, i, intr) for i in range(3)]
    with FakenectWriter(tmp_path / "dump") as w:
        for f in frames:
            w.write(f)
    src = FakenectSource(tmp_path / "dump", realtime=False)
    assert src.intrinsics == intr  # saved in the dump's calibration.json
    got = list(src)
    assert [g.index for g in got] == [0, 1, 2]
    flat = minimum_filter(depth, 5) == maximum_filter(depth, 5)  # away from the box's edges
    for a, b in zip(frames, got):
        np.testing.assert_array_equal(b.rgb, a.rgb)
        assert b.t_s == pytest.approx(a.t_s, abs=1e-6)
        both = (b.depth_m > 0) & flat
        assert both.sum() > 0.7 * flat.sum()  # the IR camera sees most of the colour view
        err = np.abs(b.depth_m - a.depth_m)[both]
        step = KINECT_V1_DISPARITY.step_m(a.depth_m[both])
        assert np.all(err <= step)  # within one disparity step
        assert err.max() > 0  # and really quantised


def test_writer_refuses_existing_dump_and_time_going_backwards(tmp_path):
    with FakenectWriter(tmp_path / "dump", calibration=IDENTITY) as w:
        w.write_raw(np.zeros((12, 16, 3), np.uint8), np.zeros((12, 16), np.uint16), 1.0)
        with pytest.raises(InputError, match="not after the previous frame"):
            w.write_raw(np.zeros((12, 16, 3), np.uint8), np.zeros((12, 16), np.uint16), 1.0)
        with pytest.raises(InputError, match="raw depth must be"):
            w.write_raw(np.zeros((12, 16, 3), np.uint8), np.zeros((10, 16), np.uint16), 2.0)
    with pytest.raises(InputError, match="already exists"):
        FakenectWriter(tmp_path / "dump")
    with FakenectWriter(tmp_path / "dump", overwrite=True, calibration=IDENTITY) as w:
        w.write_raw(np.zeros((12, 16, 3), np.uint8), np.zeros((12, 16), np.uint16), 9.0)
    assert len(list((tmp_path / "dump").glob("*.pgm"))) == 1


# --- calibration and intrinsics ----------------------------------------------------------

def test_calibration_argument_overrides_dump_file(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    shifted = DepthCalibration(depth=TINY, color=TINY, R_color_depth=np.eye(3), t_color_depth_m=(0.1, 0, 0))
    moved = next(iter(FakenectSource(tmp_path / "dump", realtime=False, calibration=shifted)))
    plain = next(iter(FakenectSource(tmp_path / "dump", realtime=False)))
    assert not np.array_equal(moved.depth_m, plain.depth_m)
    path = tmp_path / "cal.json"
    shifted.save(path)
    from_file = next(iter(FakenectSource(tmp_path / "dump", realtime=False, calibration=path)))
    np.testing.assert_array_equal(from_file.depth_m, moved.depth_m)


def test_default_calibration_when_dump_has_none(tmp_path):
    with FakenectWriter(tmp_path / "dump") as w:
        w.write_raw(np.zeros((480, 640, 3), np.uint8), np.full((480, 640), 800, np.uint16), 1.0)
    (tmp_path / "dump" / "calibration.json").unlink()
    src = FakenectSource(tmp_path / "dump", realtime=False)
    assert src.calibration == DepthCalibration()
    assert src.intrinsics == DepthCalibration().color


def test_bad_calibration_file_in_dump_names_it(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    (tmp_path / "dump" / "calibration.json").write_text('{"t_color_depth_m": [25, 0, 0]}')
    with pytest.raises(InputError, match=r"calibration\.json.*metres"):
        FakenectSource(tmp_path / "dump")


def test_intrinsics_override_and_dump_intrinsics_file(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    other = CameraIntrinsics(fx=25.0, fy=25.0, cx=7.5, cy=5.5, width=16, height=12)
    assert FakenectSource(tmp_path / "dump", intrinsics=other).intrinsics == other
    (tmp_path / "dump" / "intrinsics.json").write_text(json.dumps(other.to_dict()))
    src = FakenectSource(tmp_path / "dump", realtime=False)
    assert src.intrinsics == other and next(iter(src)).intrinsics == other
    (tmp_path / "dump" / "intrinsics.json").write_text('{"fx": 0}')
    with pytest.raises(InputError, match="intrinsics.json"):
        FakenectSource(tmp_path / "dump")


# --- broken input ------------------------------------------------------------------------

def _index_lines(path: Path) -> list[str]:
    return (path / "INDEX.txt").read_text().splitlines()


def _file(path: Path, prefix: str, i: int) -> Path:
    return path / [x for x in _index_lines(path) if x.startswith(prefix)][i]


def test_missing_and_empty_directory(tmp_path):
    with pytest.raises(SourceError, match="no such directory"):
        FakenectSource(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SourceError, match=r"INDEX\.txt: missing"):
        FakenectSource(tmp_path / "empty")


def test_index_without_frames(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    lines = [x for x in _index_lines(tmp_path / "dump") if x.startswith("a-")]
    (tmp_path / "dump" / "INDEX.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(SourceError, match="no colour or depth frames"):
        FakenectSource(tmp_path / "dump")


@pytest.mark.parametrize("garbage", ["d-12.5.pgm", "x-1.0-2.pgm", "d-1.0-2.ppm", "hello"])
def test_garbage_index_line_names_line(tmp_path, garbage):
    hand_made_dump(tmp_path / "dump", n=2)
    lines = _index_lines(tmp_path / "dump")
    lines.insert(2, garbage)
    (tmp_path / "dump" / "INDEX.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(SourceError, match=r"INDEX\.txt line 3: expected r-<time>-<ts>\.ppm"):
        FakenectSource(tmp_path / "dump")


def test_unsorted_index_plays_in_time_order(tmp_path, caplog):
    hand_made_dump(tmp_path / "dump", n=4)
    lines = _index_lines(tmp_path / "dump")
    (tmp_path / "dump" / "INDEX.txt").write_text("\n".join(lines[::-1]) + "\n")
    with caplog.at_level(logging.WARNING, logger="kinect_io.fakenect"):
        src = FakenectSource(tmp_path / "dump", realtime=False)
    assert "go backwards" in caplog.text
    t = [f.t_s for f in src]
    assert len(t) == 4 and t == sorted(t)


def test_duplicate_time_skipped_and_counted(tmp_path, caplog):
    hand_made_dump(tmp_path / "dump", n=3)
    lines = _index_lines(tmp_path / "dump")
    first_r = next(x for x in lines if x.startswith("r-"))
    dup = re.sub(r"-(\d+)\.ppm$", "-9999.ppm", first_r)
    (tmp_path / "dump" / dup).write_bytes((tmp_path / "dump" / first_r).read_bytes())
    lines.append(dup)
    (tmp_path / "dump" / "INDEX.txt").write_text("\n".join(lines) + "\n")
    with caplog.at_level(logging.WARNING, logger="kinect_io.fakenect"):
        src = FakenectSource(tmp_path / "dump", realtime=False)
    assert src.skipped_duplicates == 1 and "duplicate colour time" in caplog.text
    assert len(list(src)) == 3


def test_colour_without_depth_skipped_and_counted(tmp_path, caplog):
    hand_made_dump(tmp_path / "dump", n=4)
    lines = [x for x in _index_lines(tmp_path / "dump") if x != _file(tmp_path / "dump", "d-", 2).name]
    (tmp_path / "dump" / "INDEX.txt").write_text("\n".join(lines) + "\n")
    with caplog.at_level(logging.WARNING, logger="kinect_io.fakenect"):
        src = FakenectSource(tmp_path / "dump", realtime=False)
    assert src.skipped_unmatched == 1 and "no depth within 20 ms" in caplog.text
    assert len(list(src)) == 3


@pytest.mark.parametrize("prefix", ["d-", "r-"])
def test_missing_or_truncated_file_skips_frame(tmp_path, caplog, prefix):
    hand_made_dump(tmp_path / "dump", n=4)
    gone = _file(tmp_path / "dump", prefix, 1)
    gone.unlink()
    cut = _file(tmp_path / "dump", prefix, 2)
    cut.write_bytes(cut.read_bytes()[:100])
    src = FakenectSource(tmp_path / "dump", realtime=False)
    with caplog.at_level(logging.WARNING, logger="kinect_io.fakenect"):
        got = list(src)
    assert [f.index for f in got] == [0, 1]
    assert src.skipped_unreadable == 2
    assert f"{gone.name}: missing" in caplog.text and f"{cut.name}: truncated" in caplog.text


def test_8bit_depth_pgm_is_an_error(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    p = _file(tmp_path / "dump", "d-", 0)
    p.write_bytes(b"P5 16 12 255\n" + bytes(16 * 12))
    with pytest.raises(SourceError, match=p.name + r": depth must be a 16-bit PGM.*8-bit"):
        list(FakenectSource(tmp_path / "dump", realtime=False))


def test_not_a_pnm_is_an_error(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    p = _file(tmp_path / "dump", "r-", 0)
    p.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(600))
    with pytest.raises(SourceError, match=p.name + ": not a binary PGM/PPM"):
        list(FakenectSource(tmp_path / "dump", realtime=False))


def test_colour_of_wrong_size_is_an_error(tmp_path):
    hand_made_dump(tmp_path / "dump", n=2)
    p = _file(tmp_path / "dump", "r-", 1)
    p.write_bytes(b"P6 8 6 255\n" + bytes(8 * 6 * 3))
    src = iter(FakenectSource(tmp_path / "dump", realtime=False))
    next(src)
    with pytest.raises(SourceError, match=p.name + ": colour is 8x6 but the intrinsics say 16x12"):
        next(src)


def test_big_endian_depth_is_an_error(tmp_path):
    raws = hand_made_dump(tmp_path / "dump", n=2)
    p = _file(tmp_path / "dump", "d-", 0)
    p.write_bytes(b"P5 16 12 65535\n" + raws[0].astype(">u2").tobytes())
    with pytest.raises(SourceError, match="exceed 11 bits.*big-endian"):
        list(FakenectSource(tmp_path / "dump", realtime=False))


def test_isolated_over_11bit_values_are_no_reading(tmp_path):
    raws = hand_made_dump(tmp_path / "dump", n=2)
    raw = raws[0].copy()
    raw[5, 5] = 40000
    _file(tmp_path / "dump", "d-", 0).write_bytes(b"P5 16 12 65535\n" + raw.astype("<u2").tobytes())
    f = next(iter(FakenectSource(tmp_path / "dump", realtime=False)))
    assert f.depth_m[5, 5] == 0 and f.depth_m[5, 6] > 0


def test_accelerometer_dump_of_other_size_is_ignored(tmp_path, caplog):
    hand_made_dump(tmp_path / "dump", n=2)
    _file(tmp_path / "dump", "a-", 0).write_bytes(b"\x00" * 7)
    src = FakenectSource(tmp_path / "dump", realtime=False)
    with caplog.at_level(logging.WARNING, logger="kinect_io.fakenect"):
        samples = src.accel_samples
    assert len(samples) == 1 and "accelerometer dump of 7 bytes" in caplog.text
    assert len(list(src)) == 2
