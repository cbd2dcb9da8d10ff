"""Damaged input gives one clear error (or reads what is whole): truncated/garbage .rrd, bad coder sheets, JSONL."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import recording_fakes as F  # noqa: E402

from kinect_io.errors import InputError  # noqa: E402
from woz_console.recording.coder_sheet import match_sheet, read_coder_sheet  # noqa: E402
from woz_console.recording.eventlog import read_event_log  # noqa: E402
from woz_console.recording.reader import read_recording  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def small(fake_session):
    return fake_session[0]


def test_truncated_rrd_reads_what_is_whole(small, tmp_path):
    data = small.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[: int(len(data) * 0.6)])  # mid-message, footer gone
    rec = read_recording(cut)
    assert rec.truncated_bytes > 0 and not rec.clean_close
    assert 0 < len(rec.frame_indices) < F.N_FRAMES
    assert rec.events[0].event.kind == "session.started"


@pytest.mark.parametrize("content,match", [(b"", "not a readable rerun recording"),
                                           (b"RRF2\x00", "not a readable rerun recording"),
                                           (b"hello, not a recording" * 10, "not a readable rerun recording")])
def test_garbage_rrd_is_one_clear_error(tmp_path, content, match):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(content)
    with pytest.raises(InputError, match=match) as exc:
        read_recording(bad)
    assert str(bad) in str(exc.value)


def test_missing_rrd_and_cli_error_line(tmp_path):
    with pytest.raises(InputError, match="no such recording"):
        read_recording(tmp_path / "nope.rrd")
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"junk" * 100)
    p = subprocess.run([sys.executable, "-m", "woz_console", "report", str(bad), "--out", str(tmp_path / "r")],
                       capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "bad.rrd" in p.stderr and "Traceback" not in p.stderr


HEADER = "session_id,pose_id,t_detected_s,stage,thumbnail,coder_level,coder_finer,coder_notes\n"


@pytest.mark.parametrize("body,where", [
    ("test-P01,x,0.5,,,IV,11,\n", "line 2, column pose_id"),
    ("test-P01,0,0.5,,,,11,\n", "line 2, column coder_level: empty"),
    ("test-P01,0,0.5,,,V,11,\n", "line 2, column coder_level: 'V' is not a level"),
    ("test-P01,0,0.5,,,IV,,\n", "line 2, column coder_finer: empty"),
    ("test-P01,0,0.5,,,IV,eleven,\n", "line 2, column coder_finer: 'eleven'"),
    ("test-P01,0,0.5,,,IV,5,\n", "line 2, column coder_finer: 5 is not possible at level IV (Table II allows 10-12)"),
    ("test-P01,0,0.5,,,IV,11,\ntest-P01,0,0.5,,,IV,11,\n", "line 3, column pose_id: pose 0 is already coded on line 2"),
])
def test_bad_sheet_rows_name_line_and_column(tmp_path, body, where):
    sheet = tmp_path / "sheet.csv"
    sheet.write_text(HEADER + body)
    with pytest.raises(InputError) as exc:
        read_coder_sheet(sheet)
    assert where in str(exc.value) and str(sheet) in str(exc.value)


def test_sheet_without_columns_or_mismatched_with_session(small, tmp_path):
    sheet = tmp_path / "s.csv"
    sheet.write_text("pose,level\n1,IV\n")
    with pytest.raises(InputError, match="missing column"):
        read_coder_sheet(sheet)
    rec = read_recording(small)  # poses 0, 1, 2
    sheet.write_text(HEADER + "test-P01,0,0.5,,,iv,11,\ntest-P01,7,0.5,,,II,5,\n")
    with pytest.raises(InputError, match="line 3, column pose_id: pose 7 is not in"):
        match_sheet(rec, read_coder_sheet(sheet), sheet)
    sheet.write_text(HEADER + "test-P01,0,0.5,,,IV,11,\n")
    with pytest.raises(InputError, match=r"pose\(s\) 1, 2 .* are not in the sheet"):
        match_sheet(rec, read_coder_sheet(sheet), sheet)
    sheet.write_text(HEADER + "other,0,0.5,,,IV,11,\ntest-P01,1,0.5,,,II,5,\n")
    with pytest.raises(InputError, match="line 2, column session_id"):
        match_sheet(rec, read_coder_sheet(sheet), sheet)


def test_jsonl_partial_last_line_skipped_bad_middle_line_named(small, tmp_path):
    log = small.with_name("events.jsonl")
    lines = log.read_text().splitlines()
    cut = tmp_path / "cut.jsonl"
    cut.write_text("\n".join(lines[:3]) + "\n" + lines[3][: len(lines[3]) // 2])  # crash mid-write
    assert len(list(read_event_log(cut))) == 3
    cut.write_text(lines[0] + "\n{broken\n" + lines[1] + "\n")
    with pytest.raises(InputError, match="line 2"):
        list(read_event_log(cut))
