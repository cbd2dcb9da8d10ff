"""TUM RGB-D reader/writer: round trip, the real PCL frame, intrinsics, and every broken case."""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import numpy as np
import pytest

from kinect_io.errors import InputError, SourceError
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.tum import TumSource, TumWriter, associate_nearest

REAL = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real" / "pcl_five_people"
SMALL = CameraIntrinsics(fx=60.0, fy=60.0, cx=31.5, cy=23.5, width=64, height=48)


def make_frame(i: int, t_s: float, intr: CameraIntrinsics = SMALL) -> RGBDFrame:
    rng = np.random.default_rng(i)
    rgb = rng.integers(0, 256, (intr.height, intr.width, 3), dtype=np.uint8)
    depth = rng.uniform(0.5, 8.0, (intr.height, intr.width)).astype(np.float32)
    depth[rng.random(depth.shape) < 0.2] = 0.0
    return RGBDFrame(rgb, depth, t_s, i, intr)


def write_recording(path: Path, n: int = 6, t0: float = 1000.0, dt: float = 1 / 30) -> list[RGBDFrame]:
    frames = [make_frame(i, t0 + i * dt) for i in range(n)]
    with TumWriter(path) as w:
        for f in frames:
            w.write(f)
    return frames


def test_round_trip_exact_within_depth_quantisation(tmp_path):
    frames = write_recording(tmp_path / "rec")
    src = TumSource(tmp_path / "rec", realtime=False)
    assert len(src) == 6 and src.kind == "file" and not src.is_live
    assert src.intrinsics == SMALL  # from the intrinsics.json the writer wrote
    assert src.nominal_fps == pytest.approx(30.0, rel=1e-3)
    got = list(src)
    assert len(got) == 6
    for a, b in zip(frames, got):
        assert b.index == a.index
        assert b.t_s == pytest.approx(a.t_s, abs=1e-6)
        np.testing.assert_array_equal(b.rgb, a.rgb)
        assert np.array_equal(b.depth_m > 0, a.depth_m > 0)
        assert np.abs(b.depth_m - a.depth_m).max() <= 0.5 / 5000 + 1e-6
    assert src.skipped == 0


def test_written_layout_is_tum(tmp_path):
    write_recording(tmp_path / "rec", n=2, t0=12.5)
    lines = (tmp_path / "rec" / "rgb.txt").read_text().splitlines()
    assert lines[0].startswith("#")
    assert lines[-2:] == ["12.500000 rgb/12.500000.png", "12.533333 rgb/12.533333.png"]
    d = cv2.imread(str(tmp_path / "rec" / "depth" / "12.500000.png"), cv2.IMREAD_UNCHANGED)
    assert d.dtype == np.uint16 and d.shape == (48, 64)


def test_real_pcl_frame():
    src = TumSource(REAL, realtime=False)
    frames = list(src)
    assert len(frames) == 1
    f = frames[0]
    assert f.rgb.shape == (480, 640, 3) and f.rgb.dtype == np.uint8
    assert f.depth_m.shape == (480, 640) and f.depth_m.dtype == np.float32
    valid = f.depth_m > 0
    assert int(valid.sum()) == 239_075  # README: 239,075 of 307,200 valid
    assert f.depth_m[valid].min() == pytest.approx(1.76, abs=0.005)
    assert f.depth_m.max() == pytest.approx(9.76, abs=0.005)
    assert f.intrinsics.fx == 525.0 and f.intrinsics.cx == 319.5


def test_writer_refuses_existing_recording_unless_overwrite(tmp_path):
    write_recording(tmp_path / "rec", n=3)
    with pytest.raises(InputError, match="already holds a recording"):
        TumWriter(tmp_path / "rec")
    with TumWriter(tmp_path / "rec", overwrite=True) as w:
        w.write(make_frame(9, 5.0))
    assert len(TumSource(tmp_path / "rec")) == 1
    assert len(list((tmp_path / "rec" / "rgb").glob("*.png"))) == 1


def test_writer_refuses_time_going_backwards_and_mixed_cameras(tmp_path):
    with TumWriter(tmp_path / "rec") as w:
        w.write(make_frame(0, 2.0))
        with pytest.raises(InputError, match="not after the previous frame"):
            w.write(make_frame(1, 2.0000001))  # same file name at 6 decimals
        other = CameraIntrinsics(fx=70.0, fy=70.0, cx=31.5, cy=23.5, width=64, height=48)
        with pytest.raises(InputError, match="different intrinsics"):
            w.write(make_frame(2, 3.0, other))


def test_writer_out_of_range_depth_is_no_reading(tmp_path):
    f = make_frame(0, 1.0)
    depth = f.depth_m.copy()
    depth[0, 0] = 20.0
    depth[0, 1] = np.nan
    with TumWriter(tmp_path / "rec") as w:
        w.write(RGBDFrame(f.rgb, depth, 1.0, 0, SMALL))
    got = next(iter(TumSource(tmp_path / "rec", realtime=False)))
    assert got.depth_m[0, 0] == 0 and got.depth_m[0, 1] == 0


# --- intrinsics --------------------------------------------------------------------------

def test_directory_intrinsics_toml_and_argument_override(tmp_path):
    write_recording(tmp_path / "rec", n=2)
    (tmp_path / "rec" / "intrinsics.json").unlink()
    (tmp_path / "rec" / "intrinsics.toml").write_text(
        "fx = 61.0\nfy = 62.0\ncx = 31.5\ncy = 23.5\nwidth = 64\nheight = 48\n")
    assert TumSource(tmp_path / "rec").intrinsics.fy == 62.0
    override = CameraIntrinsics(fx=99.0, fy=99.0, cx=30.0, cy=20.0, width=64, height=48)
    src = TumSource(tmp_path / "rec", intrinsics=override, realtime=False)
    assert src.intrinsics == override
    assert next(iter(src)).intrinsics == override


def test_bad_intrinsics_file_names_it(tmp_path):
    write_recording(tmp_path / "rec", n=2)
    (tmp_path / "rec" / "intrinsics.json").write_text('{"fx": "wide"}')
    with pytest.raises(InputError, match="intrinsics.json") as info:
        TumSource(tmp_path / "rec")
    assert "number" in str(info.value)


def test_intrinsics_of_wrong_size_name_the_image(tmp_path):
    write_recording(tmp_path / "rec", n=2)
    src = TumSource(tmp_path / "rec", intrinsics=CameraIntrinsics(), realtime=False)
    with pytest.raises(SourceError, match=r"rgb/1000\.000000\.png: colour is 64x48 but the intrinsics say 640x480"):
        list(src)


# --- broken input ------------------------------------------------------------------------

def test_missing_and_empty_directory(tmp_path):
    with pytest.raises(SourceError, match="no such directory"):
        TumSource(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SourceError, match="not a TUM recording"):
        TumSource(tmp_path / "empty")
    with pytest.raises(SourceError, match="needs a directory"):
        TumSource("")


def test_missing_index_file_is_named(tmp_path):
    write_recording(tmp_path / "rec", n=2)
    (tmp_path / "rec" / "depth.txt").unlink()
    with pytest.raises(SourceError, match=r"depth\.txt: missing"):
        TumSource(tmp_path / "rec")


def test_index_without_entries(tmp_path):
    write_recording(tmp_path / "rec", n=2)
    (tmp_path / "rec" / "rgb.txt").write_text("# color images\n\n# nothing\n")
    with pytest.raises(SourceError, match=r"rgb\.txt: no frames listed"):
        TumSource(tmp_path / "rec")


@pytest.mark.parametrize("garbage", ["hello world", "1000.5", "nan rgb/x.png", "<<<>>>"])
def test_garbage_line_names_file_and_line(tmp_path, garbage):
    write_recording(tmp_path / "rec", n=3)
    index = tmp_path / "rec" / "rgb.txt"
    lines = index.read_text().splitlines()
    lines.insert(4, garbage)  # after 3 comment lines and the first entry -> line 5
    index.write_text("\n".join(lines) + "\n")
    with pytest.raises(SourceError, match=r"rgb\.txt line 5: expected '<timestamp> <relative path>'"):
        TumSource(tmp_path / "rec")


def test_unsorted_index_is_played_in_time_order(tmp_path, caplog):
    write_recording(tmp_path / "rec", n=5)
    for name in ("rgb.txt", "depth.txt"):
        index = tmp_path / "rec" / name
        lines = index.read_text().splitlines()
        head, body = lines[:3], lines[3:]
        index.write_text("\n".join(head + body[::-1]) + "\n")
    with caplog.at_level(logging.WARNING, logger="kinect_io.tum"):
        src = TumSource(tmp_path / "rec", realtime=False)
    assert "not in order" in caplog.text
    t = [f.t_s for f in src]
    assert t == sorted(t) and len(t) == 5


def test_duplicate_timestamp_keeps_first_and_counts(tmp_path, caplog):
    frames = write_recording(tmp_path / "rec", n=4)
    index = tmp_path / "rec" / "rgb.txt"
    lines = index.read_text().splitlines()
    # a second line with frame 1's timestamp pointing at frame 2's image
    lines.insert(5, f"{frames[1].t_s:.6f} rgb/{frames[2].t_s:.6f}.png")
    index.write_text("\n".join(lines) + "\n")
    with caplog.at_level(logging.WARNING, logger="kinect_io.tum"):
        src = TumSource(tmp_path / "rec", realtime=False)
    assert src.skipped_duplicates == 1 and "duplicate timestamp" in caplog.text
    got = list(src)
    assert len(got) == 4
    np.testing.assert_array_equal(got[1].rgb, frames[1].rgb)


def test_colour_without_near_depth_is_skipped_and_counted(tmp_path, caplog):
    write_recording(tmp_path / "rec", n=6)
    index = tmp_path / "rec" / "depth.txt"
    lines = index.read_text().splitlines()
    # frame 2's depth moved 25 ms later (8 ms before colour 3, which keeps its own exact
    # depth: one-to-one, nearest first); frame 4's depth line removed (neighbours 33 ms away)
    t, path = lines[5].split()
    lines[5] = f"{float(t) + 0.025:.6f} {path}"
    del lines[7]
    index.write_text("\n".join(lines) + "\n")
    with caplog.at_level(logging.WARNING, logger="kinect_io.tum"):
        src = TumSource(tmp_path / "rec", realtime=False)
    assert src.skipped_unmatched == 2
    assert "no depth within 20 ms" in caplog.text
    assert [f.t_s for f in src] == pytest.approx([1000 + i / 30 for i in (0, 1, 3, 5)])


def test_association_is_one_to_one_nearest_first():
    pairs = associate_nearest([0.0, 0.033, 0.066, 0.2], [0.001, 0.030, 0.031, 0.5])
    assert pairs == [(0, 0), (1, 2)]  # 0.066 is 35 ms from 0.031; 0.2 has nothing near


def test_missing_image_file_skips_frame(tmp_path, caplog):
    frames = write_recording(tmp_path / "rec", n=5)
    (tmp_path / "rec" / "rgb" / f"{frames[2].t_s:.6f}.png").unlink()
    src = TumSource(tmp_path / "rec", realtime=False)
    with caplog.at_level(logging.WARNING, logger="kinect_io.tum"):
        got = list(src)
    assert [f.index for f in got] == [0, 1, 2, 3]
    assert [f.t_s for f in got] == pytest.approx([frames[i].t_s for i in (0, 1, 3, 4)])
    assert src.skipped_unreadable == 1 and src.skipped == 1
    assert f"{frames[2].t_s:.6f}.png: missing" in caplog.text


@pytest.mark.parametrize("which", ["rgb", "depth"])
def test_truncated_png_skips_frame(tmp_path, caplog, which):
    frames = write_recording(tmp_path / "rec", n=4)
    png = tmp_path / "rec" / which / f"{frames[1].t_s:.6f}.png"
    data = png.read_bytes()
    png.write_bytes(data[: len(data) // 2])
    src = TumSource(tmp_path / "rec", realtime=False)
    with caplog.at_level(logging.WARNING, logger="kinect_io.tum"):
        got = list(src)
    assert len(got) == 3 and src.skipped_unreadable == 1
    assert "truncated" in caplog.text and png.name in caplog.text


def test_8bit_depth_png_is_an_error_naming_the_file(tmp_path):
    frames = write_recording(tmp_path / "rec", n=3)
    png = tmp_path / "rec" / "depth" / f"{frames[0].t_s:.6f}.png"
    cv2.imwrite(str(png), np.full((48, 64), 100, np.uint8))
    with pytest.raises(SourceError, match=r"depth/1000\.000000\.png: depth must be a 16-bit single-channel PNG.*8-bit"):
        list(TumSource(tmp_path / "rec", realtime=False))


def test_colour_of_wrong_size_is_an_error_naming_the_file(tmp_path):
    frames = write_recording(tmp_path / "rec", n=3)
    png = tmp_path / "rec" / "rgb" / f"{frames[1].t_s:.6f}.png"
    cv2.imwrite(str(png), np.zeros((40, 64, 3), np.uint8))
    src = TumSource(tmp_path / "rec", realtime=False)
    it = iter(src)
    next(it)  # frame 0 is fine
    with pytest.raises(SourceError, match=r"1000\.033333\.png: colour is 64x40 but the intrinsics say 64x48"):
        next(it)


def test_grey_colour_image_is_an_error(tmp_path):
    frames = write_recording(tmp_path / "rec", n=2)
    cv2.imwrite(str(tmp_path / "rec" / "rgb" / f"{frames[0].t_s:.6f}.png"), np.zeros((48, 64), np.uint8))
    with pytest.raises(SourceError, match="colour must be 8-bit RGB"):
        list(TumSource(tmp_path / "rec", realtime=False))


def test_depth_of_wrong_size_is_an_error(tmp_path):
    frames = write_recording(tmp_path / "rec", n=2)
    cv2.imwrite(str(tmp_path / "rec" / "depth" / f"{frames[0].t_s:.6f}.png"), np.zeros((24, 32), np.uint16))
    with pytest.raises(SourceError, match="depth is 32x24"):
        list(TumSource(tmp_path / "rec", realtime=False))
