"""The CLI as a user runs it: record the synthetic source through the real pipeline, replay it (rrd:), review."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from woz_console.recording.reader import read_recording

REPO = Path(__file__).resolve().parents[2]


def _run(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "woz_console", *args], capture_output=True, text=True,
                          cwd=REPO, env=env, timeout=240)


def test_record_synthetic_then_replay_rrd_through_the_pipeline(tmp_path):
    out = tmp_path / "syn.rrd"
    p = _run("record", "synthetic", "--out", str(out), "--duration", "1", "--fast", "--participant", "P5")
    assert p.returncode == 0, p.stderr
    assert "stopped: duration" in p.stderr
    rec = read_recording(out)
    assert rec.clean_close and rec.participant_id == "P5" and len(rec.frame_indices) == 30
    assert rec.session["config"]["analysis"] is True  # the pipeline ran
    assert {"init", "session.started", "session.stopped"} <= {r.event.kind for r in rec.events}
    assert rec.entity_rows.get("nisa/held_s") == 30
    assert (tmp_path / "syn.events.jsonl").is_file()

    replay = tmp_path / "replay.rrd"
    p = _run("record", f"rrd:{out}", "--out", str(replay), "--fast")
    assert p.returncode == 0, p.stderr
    back = read_recording(replay)
    assert back.frame_indices == rec.depth_indices  # only frames that have depth are replayed
    assert back.session["source"] == f"rrd:{out}"


def test_review_headless_prints_loopback_commands(tmp_path, fake_session):
    out = fake_session[0]
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    p = _run("review", str(out), env=env)
    assert p.returncode == 0, p.stderr
    assert "no display" in p.stdout and "--bind 127.0.0.1" in p.stdout
    assert "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A9876%2Fproxy" in p.stdout
    bad = _run("review", str(tmp_path / "missing.rrd"), env=env)
    assert bad.returncode == 2 and "no such recording" in bad.stderr
