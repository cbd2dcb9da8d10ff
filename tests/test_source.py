"""open_source dispatch, real-time pacing, --fast and looping of file sources."""

from __future__ import annotations

import itertools
import time
from pathlib import Path

import numpy as np
import pytest

from kinect_io.errors import SourceError
from kinect_io.fakenect import FakenectSource, FakenectWriter
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.registration import DepthCalibration
from kinect_io.source import FrameSource, detect_directory_format, open_source
from kinect_io.tum import TumSource, TumWriter

SMALL = CameraIntrinsics(fx=20.0, fy=20.0, cx=7.5, cy=5.5, width=16, height=12)


def tum_dir(path: Path, n: int = 5, t0: float = 100.0, dt: float = 0.05) -> Path:
    with TumWriter(path) as w:
        for i in range(n):
            depth = np.full((12, 16), 1.0 + i * 0.1, np.float32)
            w.write(RGBDFrame(np.full((12, 16, 3), i, np.uint8), depth, t0 + i * dt, i, SMALL))
    return path


def fakenect_dir(path: Path, n: int = 3) -> Path:
    cal = DepthCalibration(depth=SMALL, color=SMALL, R_color_depth=np.eye(3), t_color_depth_m=(0, 0, 0))
    with FakenectWriter(path, calibration=cal) as w:
        for i in range(n):
            w.write_raw(np.zeros((12, 16, 3), np.uint8), np.full((12, 16), 700, np.uint16), 10.0 + i / 30)
    return path


# --- dispatch ----------------------------------------------------------------------------

def test_tum_and_fakenect_schemes(tmp_path):
    t = tum_dir(tmp_path / "t")
    f = fakenect_dir(tmp_path / "f")
    with open_source(f"tum:{t}") as src:
        assert isinstance(src, TumSource) and len(src) == 5 and src.description == f"tum:{t}"
    with open_source(f"fakenect:{f}") as src:
        assert isinstance(src, FakenectSource) and len(src) == 3


def test_plain_directory_is_detected(tmp_path):
    t = tum_dir(tmp_path / "t")
    f = fakenect_dir(tmp_path / "f")
    assert detect_directory_format(t) == "tum" and detect_directory_format(f) == "fakenect"
    assert isinstance(open_source(str(t)), TumSource)
    assert isinstance(open_source(f"  {f}  "), FakenectSource)


def test_options_reach_the_source(tmp_path):
    t = tum_dir(tmp_path / "t")
    other = CameraIntrinsics(fx=30.0, fy=30.0, cx=7.5, cy=5.5, width=16, height=12)
    src = open_source(f"tum:{t}", realtime=False, loop=True, intrinsics=other)
    assert src.intrinsics == other and src.loop and not src.realtime


def test_empty_and_unknown_specs(tmp_path):
    with pytest.raises(SourceError, match="empty source spec"):
        open_source("   ")
    with pytest.raises(SourceError, match="unknown source 'bogus:'"):
        open_source("bogus:thing")
    with pytest.raises(SourceError, match="needs a directory"):
        open_source("tum:")


def test_missing_or_non_recording_directory(tmp_path):
    with pytest.raises(SourceError, match="no such directory"):
        open_source(str(tmp_path / "nope"))
    with pytest.raises(SourceError, match="no such directory"):
        open_source(f"tum:{tmp_path / 'nope'}")
    with pytest.raises(SourceError, match="no such directory"):
        open_source(f"fakenect:{tmp_path / 'nope'}")
    (tmp_path / "plain").mkdir()
    with pytest.raises(SourceError, match="not a recording"):
        open_source(str(tmp_path / "plain"))
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(SourceError, match="not a directory"):
        open_source(str(tmp_path / "file.txt"))


# --- pacing and looping ------------------------------------------------------------------

def test_realtime_paces_by_timestamps(tmp_path):
    src = TumSource(tum_dir(tmp_path / "t", n=5, dt=0.05), realtime=True)
    t0 = None
    for frame in src:
        if t0 is None:
            t0 = time.monotonic()
    elapsed = time.monotonic() - t0
    assert elapsed >= 0.8 * (4 * 0.05)  # span of the timestamps; sleeping never undershoots


def test_realtime_after_a_stall_resumes_its_pace_instead_of_bursting(tmp_path):
    # The consumer stalls 0.6 s on frame 2: the frames after it keep the recording's 0.05 s
    # spacing (a burst through the backlog would deliver frames 3..9 at once); none is skipped.
    src = TumSource(tum_dir(tmp_path / "t", n=10, dt=0.05), realtime=True)
    seen, t_after = [], {}
    for frame in src:
        seen.append(frame.index)
        t_after[len(seen) - 1] = time.monotonic()
        if len(seen) == 3:
            time.sleep(0.6)
    assert seen == list(range(10))
    assert t_after[9] - t_after[3] >= 0.8 * 6 * 0.05


def test_fast_ignores_timestamps(tmp_path):
    # 5 frames 10 s apart: real time would take 40 s
    src = TumSource(tum_dir(tmp_path / "t", n=5, dt=10.0), realtime=False)
    start = time.monotonic()
    assert len(list(src)) == 5
    assert time.monotonic() - start < 10.0


def test_loop_keeps_time_and_indices_increasing(tmp_path):
    src = TumSource(tum_dir(tmp_path / "t", n=4, dt=0.05), realtime=False, loop=True)
    frames = list(itertools.islice(src, 12))
    assert [f.index for f in frames] == list(range(12))
    t = np.array([f.t_s for f in frames])
    np.testing.assert_allclose(np.diff(t), 0.05, atol=1e-5)  # the pass boundary is one period too
    assert [int(f.rgb[0, 0, 0]) for f in frames] == [0, 1, 2, 3] * 3  # really replayed
    src.close()


def test_loop_is_paced_across_the_pass_boundary(tmp_path):
    src = TumSource(tum_dir(tmp_path / "t", n=3, dt=0.05), realtime=True, loop=True)
    it = iter(src)
    next(it)
    start = time.monotonic()
    for _ in range(5):
        next(it)
    assert time.monotonic() - start >= 0.8 * (5 * 0.05)
    src.close()


def test_close_stops_iteration(tmp_path):
    src = TumSource(tum_dir(tmp_path / "t", n=4), realtime=False, loop=True)
    got = []
    with src:
        for f in src:
            got.append(f)
            if len(got) == 2:
                src.close()
    assert len(got) == 2


def test_sources_are_frame_sources(tmp_path):
    src = open_source(str(tum_dir(tmp_path / "t", dt=0.1)))
    assert isinstance(src, FrameSource) and src.kind == "file" and not src.is_live
    assert src.nominal_fps == pytest.approx(10.0, rel=1e-3)
