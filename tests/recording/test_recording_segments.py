"""A session split into segment files (RecorderConfig.segment_s) reads back as one recording: same
frames, events, poses and replay as one file; each segment is finished and opens on its own."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pytest
import rerun as rr
from rerun.chunk import RrdReader

sys.path.insert(0, str(Path(__file__).resolve().parent))
import recording_fakes as F  # noqa: E402

from kinect_io.errors import InputError  # noqa: E402
from woz_console.recording import entities as E  # noqa: E402
from woz_console.recording.coder_sheet import write_coder_sheet  # noqa: E402
from woz_console.recording.reader import (colour_frames, file_size_mb, read_recording, segment_path,  # noqa: E402
                                          segment_paths)
from woz_console.recording.recorder import RecorderConfig, SessionRecorder  # noqa: E402
from woz_console.recording.report import build_report  # noqa: E402
from woz_console.recording.rrd_source import RrdSource  # noqa: E402


@pytest.fixture(scope="module")
def segmented(tmp_path_factory):
    """The scripted 150-frame (5 s) fake session with a new segment every 1 s of source time."""
    path = tmp_path_factory.mktemp("segmented") / "seg.rrd"
    recorder, logged = F.record_fake_session(path, config=RecorderConfig(segment_s=1.0))
    return path, recorder, logged


def test_segment_names_and_discovery(tmp_path):
    first = tmp_path / "x.rrd"
    assert segment_path(first, 1) == first and segment_path(first, 12).name == "x.part012.rrd"
    for name in ("x.part010.rrd", "x.part002.rrd", "x.part3.rrd", "y.part002.rrd", "x.part002.rrd.tmp"):
        (tmp_path / name).write_bytes(b"")
    got = [p.name for p in segment_paths(first)]
    assert got == ["x.rrd", "x.part002.rrd", "x.part010.rrd"]  # numeric order; others not ours
    assert segment_paths(tmp_path / "x.part010.rrd")[0] == first  # a later segment finds the first


def test_segments_read_back_as_one_recording(segmented, fake_session):
    path, recorder, logged = segmented
    rec = read_recording(path)
    one = read_recording(fake_session[0])  # the same session in one file
    assert len(recorder.paths) >= 5 and rec.segments == tuple(recorder.paths)
    assert rec.summary["segments"] == [p.name for p in recorder.paths]
    assert rec.clean_close and not rec.notes
    assert rec.frame_indices == one.frame_indices == tuple(range(F.N_FRAMES))
    assert rec.frame_times_s == one.frame_times_s
    assert rec.depth_indices == one.depth_indices
    assert [(r.event.kind, r.seq) for r in rec.events] == [(r.event.kind, r.seq) for r in one.events]
    assert [p.pose for p in rec.poses()] == [p.pose for p in one.poses()]
    assert [p.stage for p in rec.poses()] == [p.stage for p in one.poses()]
    for entity in (E.RGB, E.DEPTH, E.PART_BOXES, E.POINTS, E.HELD, E.ELLIPSOIDS):
        assert rec.entity_rows[entity] == one.entity_rows[entity], entity
    # static data (and series styles) is repeated in every segment, nothing else is
    n = len(rec.segments)
    assert rec.entity_rows[E.SESSION] == rec.entity_rows[E.CAMERA] == n
    for entity in (E.LEVEL, E.STAGE_INDEX, E.TIMINGS):
        assert rec.entity_rows[entity] - n == one.entity_rows[entity] - 1, entity
    assert rec.size_bytes == recorder.size_bytes == pytest.approx(file_size_mb(path) * 1e6)


def test_each_segment_is_finished_and_self_contained(segmented):
    path, recorder, _ = segmented
    frames_per_segment = []
    for p in recorder.paths:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a file without its footer warns
            reader = RrdReader(p)
            assert [r.recording_id for r in reader.recordings()] == [recorder.recording_id]
            entities: dict[str, int] = {}
            for c in reader.stream():
                entities[c.entity_path.lstrip("/")] = entities.get(c.entity_path.lstrip("/"), 0) + c.num_rows
        assert {E.SESSION, E.CAMERA, E.WORLD} <= set(entities), p  # opens on its own
        frames_per_segment.append(entities.get(E.RGB, 0))
    assert sum(frames_per_segment) == F.N_FRAMES
    # at most 1 s of source time each (fewer frames when 1 s of wall time came first: a slow machine)
    assert all(1 <= n <= 31 for n in frames_per_segment), frames_per_segment


def test_replay_report_and_coder_sheet_span_segments(segmented, fake_session, tmp_path):
    path, _, _ = segmented
    frames = list(RrdSource(path, realtime=False))
    one = list(RrdSource(fake_session[0], realtime=False))
    assert [f.index for f in frames] == [f.index for f in one]
    assert all((a.depth_m == b.depth_m).all() for a, b in zip(frames, one))
    last_pose = read_recording(path).poses()[-1]  # detected at frame 105, in a late segment
    assert last_pose.t_detected > 3.0
    html = build_report(path, tmp_path / "report").read_text()
    assert f"in {len(segment_paths(path))} segments" in html
    sheet, n_poses = write_coder_sheet(path, tmp_path / "sheet.csv")
    thumbs = sorted((tmp_path / "sheet_thumbs").glob("*.jpg"))
    assert sheet.exists() and n_poses == len(thumbs) == 3
    assert set(colour_frames(path, [5, 145])) == {5, 145}  # first and last segment


def test_foreign_or_empty_later_segment_is_skipped_with_a_note(segmented, tmp_path):
    path, recorder, _ = segmented
    copies = []
    for p in recorder.paths[:2]:
        dst = tmp_path / p.name
        dst.write_bytes(p.read_bytes())
        copies.append(dst)
    other = rr.RecordingStream(E.APPLICATION_ID, recording_id="someone-else")
    other.save(str(tmp_path / f"{path.stem}.part003.rrd"))
    other.log(E.SESSION, rr.AnyValues(session_json="{}"), static=True)
    other.disconnect()
    (tmp_path / f"{path.stem}.part004.rrd").write_bytes(b"RRF2")  # created an instant before a crash
    rec = read_recording(copies[0])
    assert rec.segments == tuple(copies)
    assert len(rec.notes) == 2 and "part003" in rec.notes[0] and "part004" in rec.notes[1]
    assert rec.frame_indices[0] == 0 and len(rec.frame_indices) < F.N_FRAMES


def test_recorder_refuses_when_a_segment_of_the_name_exists(tmp_path):
    (tmp_path / "s.part002.rrd").write_bytes(b"")
    with pytest.raises(InputError, match=r"s\.part002\.rrd: already exists"):
        SessionRecorder(tmp_path / "s.rrd", meta=F.meta(), intrinsics=F.INTR)
    assert not (tmp_path / "s.rrd").exists()


def test_segment_config_is_validated():
    with pytest.raises(InputError, match="segment_s"):
        RecorderConfig(segment_s=0)
    with pytest.raises(InputError, match="flush_interval_s"):
        RecorderConfig(flush_interval_s=-1)


def test_review_opens_every_segment(segmented, capsys):
    from woz_console.cli import main

    path, recorder, _ = segmented
    assert main(["review", str(path), "--print"]) == 0
    out = capsys.readouterr().out
    native = next(line for line in out.splitlines() if str(path) in line and "--serve-web" not in line
                  and line.startswith("    "))
    assert native.split()[-len(recorder.paths):] == [str(p) for p in recorder.paths]
    web = next(line for line in out.splitlines() if "--serve-web" in line)
    assert all(str(p) in web for p in recorder.paths)
