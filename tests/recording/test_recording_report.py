"""Report, coder sheet and agreement end to end on a recorded session (what an analyst runs)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import cv2
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import recording_fakes as F  # noqa: E402

from woz_console.recording.coder_sheet import COLUMNS, write_coder_sheet  # noqa: E402
from woz_console.recording.reader import read_recording  # noqa: E402
from woz_console.recording.report import build_report, level_distribution, low_levels_outside  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def session(fake_session):
    return fake_session[0]


def test_report_html_plot_thumbnails(session, tmp_path):
    html_path = build_report(session, tmp_path / "report")
    html = html_path.read_text()
    plot = cv2.imread(str(tmp_path / "report" / "levels.png"))
    assert plot is not None and plot.shape[1] == 1100
    thumbs = sorted((tmp_path / "report" / "thumbs").glob("pose_*.jpg"))
    assert len(thumbs) == 3 and all(f"thumbs/{t.name}" in html for t in thumbs)
    assert "paper (all sessions)" in html and "67 %" in html
    # fake poses: IV (introduction), II and IV (instruction) -> 67 % IV, 33 % II overall
    assert "<th>this session</th><td>67 %</td><td>0 %</td><td>33 %</td><td>0 %</td>" in html
    assert "All 1 level I/II poses fell in the Instruction and Repetitive stages" in html
    assert "behaviour.triggered" in html and "estop" in html and "intro_wave" in html


def test_distribution_and_low_level_stage_check(session):
    poses = read_recording(session).poses()
    d = level_distribution(poses)
    assert d.overall == {"IV": 2, "II": 1} and d.per_stage["instruction"] == {"II": 1, "IV": 1}
    assert low_levels_outside(poses) == []
    assert [p.pose_id for p in low_levels_outside(poses, stages=("memory",))] == [1]


def test_coder_sheet_is_blind_and_agreement_reads_it(session, tmp_path):
    sheet, n = write_coder_sheet(session, tmp_path / "sheet.csv")
    rows = list(csv.DictReader(sheet.open()))
    assert n == 3 and [r["pose_id"] for r in rows] == ["0", "1", "2"]
    assert tuple(rows[0]) == COLUMNS and not any(c in COLUMNS for c in ("level", "finer", "system_level"))
    assert all(r["coder_level"] == "" and (tmp_path / r["thumbnail"]).is_file() for r in rows)
    assert [r["stage"] for r in rows] == ["introduction", "instruction", "instruction"]
    # the coder agrees on 0 and 2, disagrees on 1 (system II/5, coder III/8)
    for r, (lv, fi) in zip(rows, [("IV", 11), ("III", 8), ("IV", 12)]):
        r["coder_level"], r["coder_finer"] = lv, str(fi)
    with sheet.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    p = subprocess.run([sys.executable, "-m", "woz_console", "agreement", str(session), str(sheet),
                        str(session), str(sheet)], capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 0, p.stderr
    out = p.stdout
    assert "6 static poses, 2 session(s)" in out and "66.7%" in out
    # kappa by hand: p_o = 4/6; system IV 4, II 2; coder IV 4, III 2 -> p_e = 16/36; kappa = 0.4
    assert "0.40" in out and "fair" in out
    p2 = subprocess.run([sys.executable, "-m", "woz_console", "agreement", str(session)],
                        capture_output=True, text=True, cwd=REPO)
    assert p2.returncode == 2 and "pairs" in p2.stderr
