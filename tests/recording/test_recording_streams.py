"""Segments and sessions do not pile up rerun streams: no threads left per segment or per closed
recorder, and every segment file still carries the default blueprint (read back with rerun)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

sys.path.insert(0, str(Path(__file__).resolve().parent))
import recording_fakes as F  # noqa: E402

from woz_console.recording import entities as E  # noqa: E402
from woz_console.recording.recorder import RecorderConfig  # noqa: E402

TASKS = Path("/proc/self/task")


# the threads rerun 0.41 starts per recording stream (batcher, stream) and per file sink
STREAM_THREADS = ("ChunkBatcher", "RecordingStream", "file_writer")


def _threads() -> int:
    """Native threads of rerun streams/sinks in this process (others come and go: tokio's
    blocking pool, other tests' servers)."""
    n = 0
    for tid in os.listdir(TASKS):
        try:
            name = (TASKS / tid / "comm").read_text().strip()
        except OSError:  # the thread ended meanwhile
            continue
        n += name.startswith(STREAM_THREADS)
    return n


@pytest.mark.skipif(not TASKS.is_dir(), reason="needs Linux /proc to count native threads")
def test_no_threads_left_per_segment_or_session(tmp_path):
    F.record_fake_session(tmp_path / "warm.rrd", n_frames=10)  # rerun's runtime threads start once
    before = _threads()
    recorders = [F.record_fake_session(tmp_path / f"s{i}.rrd", n_frames=40, config=RecorderConfig(segment_s=0.2))[0]
                 for i in range(2)]
    assert all(len(r.paths) >= 4 for r in recorders), [len(r.paths) for r in recorders]
    # rerun 0.41's save(default_blueprint=...) left 2 threads per segment file and a closed
    # stream 2 more (~0.8 MB and ~0.4 MB each): here that was 2 x (2 per segment + 2)
    assert _threads() <= before, (before, _threads())


def test_every_segment_has_the_default_blueprint(tmp_path):
    recorder, _ = F.record_fake_session(tmp_path / "b.rrd", n_frames=30, config=RecorderConfig(segment_s=0.3))
    assert len(recorder.paths) >= 3
    layouts = []
    for p in recorder.paths:
        reader = RrdReader(p)
        blueprints = reader.blueprints()
        assert [b.application_id for b in blueprints] == [E.APPLICATION_ID], p
        layouts.append(sorted({c.entity_path for c in reader.stream(store=blueprints[0])}))
    assert any(e.startswith("/view/") for e in layouts[0]) and "/time_panel" in layouts[0]
    assert all(lay == layouts[0] for lay in layouts), layouts  # the same layout, not an empty sink


def test_rerun_mimalloc_purges_at_once():
    """woz_console.recording sets MIMALLOC_PURGE_DELAY=0 before rerun loads, and rerun's own
    mimalloc takes it (it prints its options with MIMALLOC_VERBOSE=1)."""
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != "MIMALLOC_PURGE_DELAY"}
    env["MIMALLOC_VERBOSE"] = "1"
    out = subprocess.run([sys.executable, "-c", "import woz_console.recording.recorder"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    options = [line for line in out.stderr.splitlines() if "option 'purge_delay'" in line]
    assert options and all(line.split(":")[-1].strip() == "0" for line in options), options
