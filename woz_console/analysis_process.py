"""The paper's pipeline in a child process: the console's source, feed and GUI threads never wait for its GIL, and it runs niced.

Why: in one process the analysis thread and the source/feed threads share the GIL, so a slow
analysis slows the feed too (synthetic source beside a busy pipeline, load average 13: 23 fps
as a thread, 26-28 fps beside a separate process, 30 alone). In its own process, niced, the
analysis takes the CPU that is left and skips frames (the composition root hands it only the
newest) instead of taking it from the feed. Stands in for ``Pipeline`` in the composition root:
``process(frame) -> FrameResult`` (blocking, on the caller's thread), ``request_reinitialise()``,
``close()``. Frames and results are pickled through a socket pair (~2.5 MB a frame, a few ms).
The child is ``python -m woz_console.analysis_process`` (not multiprocessing's spawn, which
re-imports the parent's main script in the child: a benchmark or test script would run again).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AnalysisProcessConfig:
    # Added to the child's nice value. CFS weights: nice 5 = 1/3 of a nice-0 thread, so the feed threads
    # and the browser win when they compete; nice 10 (1/9) left the analysis at 0.3-2 fps at load 15.
    nice: int = 5
    start_timeout_s: float = 120.0  # imports + Pipeline() on a loaded machine


class AnalysisError(RuntimeError):
    """The child failed (its message names the exception) or is gone."""


class AnalysisProcess:
    """A Pipeline(PipelineConfig()) in a spawned child. Thread-safe (one frame at a time)."""

    def __init__(self, config: AnalysisProcessConfig = AnalysisProcessConfig()) -> None:
        self.config = config
        self._lock = threading.Lock()
        self._reinit = threading.Event()
        self._conn: Any = None
        self._proc: Any = None
        self._ready = False
        self._closed = False

    def start(self) -> None:
        """Spawn the child (returns at once; the first process() waits until it is ready)."""
        with self._lock:
            self._start_locked()

    def _start_locked(self) -> None:
        if self._proc is not None or self._closed:
            return
        parent_sock, child_sock = socket.socketpair()
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[1])  # the child imports this very package
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        fd = child_sock.fileno()
        self._proc = subprocess.Popen([sys.executable, "-m", "woz_console.analysis_process", str(fd),
                                       str(int(self.config.nice))], pass_fds=(fd,), env=env)
        child_sock.close()
        self._conn = Connection(parent_sock.detach())

    def _wait_ready_locked(self) -> None:
        if self._ready:
            return
        if not self._conn.poll(self.config.start_timeout_s):
            raise AnalysisError(f"analysis process did not start within {self.config.start_timeout_s:.0f} s")
        kind, payload = self._conn.recv()
        if kind != "ready":
            raise AnalysisError(f"analysis process could not start: {payload}")
        self._ready = True

    def process(self, frame: Any) -> Any:
        with self._lock:
            if self._closed:
                raise AnalysisError("analysis process closed")
            self._start_locked()
            try:
                self._wait_ready_locked()
                reinit = self._reinit.is_set()
                self._reinit.clear()
                # The child runs the paper's segmentation, which never reads ground truth (only the
                # "oracle" mode does), and a synthetic frame's truth holds unpicklable callables.
                if getattr(frame, "ground_truth", None) is not None:
                    frame = dataclasses.replace(frame, ground_truth=None)
                self._conn.send(("frame", frame, reinit))
                kind, payload = self._conn.recv()
            except (EOFError, OSError, BrokenPipeError) as exc:
                raise AnalysisError(f"analysis process ended ({exc or type(exc).__name__})") from None
        if kind != "result":
            raise AnalysisError(str(payload))
        return payload

    def request_reinitialise(self) -> None:
        """Applied with the next frame (the child's Pipeline.request_reinitialise)."""
        self._reinit.set()

    def close(self) -> None:
        self._closed = True
        conn, proc = self._conn, self._proc
        if proc is None:
            return
        # process() may be blocked in recv() holding the lock: close without it, then reap.
        try:
            conn.send(("stop", None, False))
        except Exception:  # noqa: BLE001 - a child that is already gone
            pass
        try:
            proc.wait(timeout=3.0)
        except subprocess.TimeoutExpired:
            proc.terminate()
            try:
                proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=2.0)
        try:
            conn.close()
        except Exception:  # noqa: BLE001
            pass


def _child_main(conn: Any, nice: int) -> None:
    # Ctrl+C in the terminal reaches the whole process group: the console shuts down and
    # closes this child itself (a "stop" message, or the socket closing), so it ignores SIGINT.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if nice > 0 and hasattr(os, "nice"):
        try:
            os.nice(nice)
        except OSError:
            pass
    try:
        from woz_console.perception.pipeline import Pipeline, PipelineConfig
        pipeline = Pipeline(PipelineConfig())
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which says it on screen
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ready", None))
    while True:
        try:
            kind, frame, reinit = conn.recv()
        except (EOFError, OSError):  # the console went away (even kill -9): end with it
            return
        if kind == "stop":
            return
        if reinit:
            pipeline.request_reinitialise()
        try:
            conn.send(("result", pipeline.process(frame)))
        except Exception as exc:  # noqa: BLE001
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


if __name__ == "__main__":
    _child_main(Connection(int(sys.argv[1])), int(sys.argv[2]))
