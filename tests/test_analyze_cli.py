"""`woz-console analyze` end to end: a TUM recording in, JSON lines out; bad input -> one line, non-zero."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "perception"))
from person_render import frame, person  # noqa: E402

from woz_console.cli import main

tum = pytest.importorskip("kinect_io.tum", reason="kinect_io.tum (TumWriter) not in this build")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """8 s arms at the sides (also the start pose), then 6 s arms crossed, 5 fps, TUM layout."""
    out = tmp_path_factory.mktemp("rec") / "session"
    writer = tum.TumWriter(out)
    rng = np.random.default_rng(0)
    t, i = 1000.0, 0
    for parts, seconds in ((person(2.0, 0.0, "at_sides"), 8.0), (person(2.0, 0.0, "crossed_front"), 6.0)):
        base = frame(parts, t_s=0.0, index=0)
        for _ in range(int(seconds * 5)):
            noise = rng.normal(0, 0.0015, base.depth_m.shape) * base.depth_m ** 2
            depth = np.where(base.depth_m > 0, base.depth_m + noise, 0).astype(np.float32)
            writer.write(type(base)(base.rgb, depth, t, i, base.intrinsics, None))
            t, i = t + 0.2, i + 1
    writer.close()
    return out


def test_analyze_tum_recording(recording, tmp_path, capsys):
    out = tmp_path / "poses.jsonl"
    assert main(["analyze", f"tum:{recording}", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "frames" in err and "static pose" in err
    lines = [json.loads(s) for s in out.read_text().splitlines()]
    assert len(lines) >= 1  # (what the poses are depends on segmentation quality: scripts/evaluate.py)
    for d in lines:
        assert set(d) >= {"t_start", "t_detected", "t_end", "upper_trunk", "lower_trunk", "lean", "arm_left",
                          "arm_right", "arms", "level", "finer", "ellipsoids", "features"}
        assert 1000.0 <= d["t_start"] < d["t_detected"] <= d["t_end"] <= 1013.8 + 1e-6  # the TUM clock
        assert d["t_detected"] - d["t_start"] >= 4.0 - 1e-6


def test_analyze_bad_path_is_one_line_and_nonzero(tmp_path):
    out = tmp_path / "poses.jsonl"
    proc = subprocess.run([sys.executable, "-m", "woz_console", "analyze", str(tmp_path / "nope"), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "nope" in lines[0] and "Traceback" not in proc.stderr


def test_analyze_bad_config_is_one_line(tmp_path, recording, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[static_pose]\nhold = 4\n")
    assert main(["analyze", f"tum:{recording}", "--out", str(tmp_path / "o.jsonl"), "--config", str(cfg)]) == 2
    assert "hold" in capsys.readouterr().err
