"""kill -9 mid-session: the .rrd reads back with <= 1 s of frames lost and no event or static pose lost;
SIGTERM / SIGINT to `woz-console record` end the file cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from woz_console.recording.eventlog import events_path_for, read_event_log
from woz_console.recording.reader import read_recording

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

CHILD = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {here!r})
    import recording_fakes as F
    from woz_console.events import CueMark, stamp
    from woz_console.recording.recorder import RecorderConfig, SessionRecorder
    rec = SessionRecorder({out!r}, meta=F.meta(), intrinsics=F.INTR, config=RecorderConfig(**{config!r}))
    pipe = F.FakePipeline(period=45, hold_frames=30, detect_frames=15)
    t0 = time.perf_counter()
    seq = 0
    for i in range(30 * 60):
        frame = F.make_frame(i)
        result = pipe.process(frame)
        rec.log_frame(frame, result)
        print("FRAME", i, flush=True)
        if result.new_static_pose is not None:
            print("POSE", result.new_static_pose.pose_id, flush=True)
        if result.ended_static_pose is not None:
            print("POSE_END", result.ended_static_pose.pose_id, flush=True)
        if i % 7 == 3:
            seq += 1
            rec.log_event(stamp(CueMark(cue=f"cue {{seq}}"), t_source_s=frame.t_s, seq=seq, actor="operator"))
            print("EVENT", seq, flush=True)
        time.sleep(max(0.0, (i + 1) / 30.0 - (time.perf_counter() - t0)))
""")


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


# default: one file; segment_s=1: the kill lands in the 4th segment file (3 finished before it)
@pytest.mark.parametrize("config", [{}, {"segment_s": 1.0}], ids=["one-file", "segmented"])
def test_kill_9_loses_at_most_1s_of_frames_and_no_events(tmp_path, config):
    out = tmp_path / "crash.rrd"
    proc = subprocess.Popen([sys.executable, "-c", CHILD.format(here=str(HERE), out=str(out), config=config)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    frames_seen = 0
    seen_lines: list[str] = []
    deadline = time.monotonic() + 60
    try:
        for line in proc.stdout:  # type: ignore[union-attr]
            seen_lines.append(line)
            if line.startswith("FRAME"):
                frames_seen = int(line.split()[1])
            if frames_seen >= 100 or time.monotonic() > deadline:  # ~3.3 s in, mid-pose
                break
    finally:
        proc.send_signal(signal.SIGKILL)
        rest, err = proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL, err
    lines = [ln.strip() for ln in seen_lines] + rest.splitlines()
    acked = {"FRAME": [], "EVENT": [], "POSE": [], "POSE_END": []}
    for line in lines:
        key, _, value = line.partition(" ")
        if key in acked:
            acked[key].append(int(value))
    last_frame = max([frames_seen] + acked["FRAME"])
    events = sorted(set(range(1, 1 + max([0] + acked["EVENT"]))))
    poses = sorted(set(range(0, 1 + max([-1] + acked["POSE"]))))
    ended = sorted(set(range(0, 1 + max([-1] + acked["POSE_END"]))))
    assert events and poses, "the child should have logged events and poses before the kill"

    rec = read_recording(out)  # rerun's own reader on the crashed file
    assert not rec.clean_close and rec.summary is None
    if config:
        assert len(rec.segments) >= 3, rec.segments
    assert rec.participant_id == "P01"
    print(f"kill -9: last frame submitted {last_frame}, last on disk {max(rec.frame_indices)}, "
          f"{len(events)} events / {len(poses)} poses acknowledged")
    assert last_frame - max(rec.frame_indices) <= 30, (last_frame, max(rec.frame_indices))
    cues = sorted(r.seq for r in rec.events_of("cue"))
    assert [s for s in events if s not in cues] == []
    assert sorted(p.pose_id for p in rec.poses()) == poses
    assert sorted(r.event.pose_id for r in rec.events_of("pose.ended")) == ended
    # the frames before the loss are all there (nothing dropped in the middle)
    assert list(rec.frame_indices) == list(range(len(rec.frame_indices)))

    jsonl = list(read_event_log(events_path_for(out)))
    assert [s for s in events if s not in [r.seq for r in jsonl if r.event.kind == "cue"]] == []
    assert sorted(r.event.pose["pose_id"] for r in jsonl if r.event.kind == "pose.static") == poses


@pytest.fixture(scope="module")
def tum_dir(tmp_path_factory):
    sys.path.insert(0, str(HERE))
    import recording_fakes as F
    from kinect_io.tum import TumWriter

    tum = tmp_path_factory.mktemp("tum") / "tum"
    with TumWriter(tum) as w:
        for i in range(60):
            w.write(F.make_frame(i))
    return tum


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_record_command_ends_cleanly_on_signal(tmp_path, tum_dir, sig):
    tum = tum_dir
    out = tmp_path / "sig.rrd"
    # --loop is not a record option; a 60-frame real-time source lasts 2 s: signal at ~1 s
    proc = subprocess.Popen([sys.executable, "-m", "woz_console", "record", f"tum:{tum}", "--out", str(out),
                             "--participant", "P9", "--no-analysis"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    try:
        deadline = time.monotonic() + 30
        while (not out.exists() or out.stat().st_size < 200_000) and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert f"stopped: signal {signal.Signals(sig).name}" in err
    rec = read_recording(out)
    assert rec.clean_close and rec.summary["clean_close"] is True
    assert 0 < len(rec.frame_indices) < 60
    kinds = [r.event.kind for r in rec.events]
    assert kinds[0] == "session.started" and kinds[-1] == "session.stopped"
    assert rec.events[-1].event.reason == f"signal {signal.Signals(sig).name}"
