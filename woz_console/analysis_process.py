"""The paper's pipeline in a child process: the console's source, feed and GUI threads never wait for its GIL, and it runs niced.

Why: in one process the analysis thread and the source/feed threads share the GIL, so a slow
analysis slows the feed too (synthetic source beside a busy pipeline, load average 13: 23 fps
as a thread, 26-28 fps beside a separate process, 30 alone). In its own process, niced, the
analysis takes the CPU that is left and skips frames (the composition root hands it only the
newest) instead of taking it from the feed. Stands in for ``Pipeline`` in the composition root:
``process(frame) -> FrameResult`` (blocking, on the caller's thread), ``request_reinitialise()``,
``close()``. The child is ``python -m woz_console.analysis_process`` (not multiprocessing's
spawn, which re-imports the parent's main script in the child: a benchmark or test script would
run again).

Transport (what it costs the console's side, scripts/bench.py --only console): a frame's colour
and depth (2.1 MB at 640x480) are copied into a shared-memory buffer (a memfd both processes map)
and only the rest of the frame goes through the socket pair; the result comes back pickled with
its full-frame masks and label images cut to their non-zero bounding box (FrameResult held four
or five 640x480 bool/uint8 images, ~1.6 MB pickled, mostly zeros). Both are lossless: the parent
gets the same arrays, bit for bit. Parent CPU per analysed frame: 2.4 ms as plain pickles.
"""

from __future__ import annotations

import dataclasses
import io
import logging
import mmap
import os
import pickle
import signal
import socket
import subprocess
import sys
import threading
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

# Shared frame buffer: room for a 1280x1024 colour + depth pair (pages are only backed once
# touched). A larger frame goes through the socket pickled, as before.
FRAME_BUFFER_BYTES = 1280 * 1024 * (3 + 4)
# Arrays of at least this many elements with many zeros are sent as their non-zero bounding box.
_CROP_MIN_ELEMENTS = 65536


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
        self._shm: _FrameBuffer | None = None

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
        self._shm = _FrameBuffer.create()
        shm_fd = self._shm.fd if self._shm is not None else -1
        self._proc = subprocess.Popen([sys.executable, "-m", "woz_console.analysis_process", str(fd),
                                       str(int(self.config.nice)), str(shm_fd)],
                                      pass_fds=(fd,) + ((shm_fd,) if shm_fd >= 0 else ()), env=env)
        child_sock.close()
        if self._shm is not None:
            self._shm.close_fd()  # the mapping stays; the child has its own descriptor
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
                self._conn.send(("frame", _frame_message(frame, self._shm), reinit))
                kind, payload = pickle.loads(self._conn.recv_bytes())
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


class _FrameBuffer:
    """A memfd mapped in both processes: the parent writes a frame's colour and depth, the child
    copies them out. One frame at a time (process() waits for the result before the next)."""

    def __init__(self, fd: int, size: int) -> None:
        self.fd = fd
        self.size = size
        self.mm = mmap.mmap(fd, size)

    @classmethod
    def create(cls, size: int = FRAME_BUFFER_BYTES) -> "_FrameBuffer | None":
        if not hasattr(os, "memfd_create"):
            return None  # not Linux: frames are pickled through the socket
        try:
            fd = os.memfd_create("woz-analysis-frames")
            os.ftruncate(fd, size)
            return cls(fd, size)
        except OSError as exc:
            log.warning("no shared frame buffer (%s): frames are pickled to the analysis process", exc)
            return None

    def close_fd(self) -> None:
        os.close(self.fd)
        self.fd = -1

    def view(self, offset: int, dtype: Any, shape: tuple[int, ...]) -> np.ndarray:
        count = int(np.prod(shape))
        return np.frombuffer(self.mm, dtype=dtype, count=count, offset=offset).reshape(shape)


def _frame_message(frame: Any, shm: "_FrameBuffer | None") -> Any:
    """The frame for the child: its arrays in the shared buffer when they fit, else the frame itself."""
    rgb, depth = frame.rgb, frame.depth_m
    if shm is None or rgb.nbytes + depth.nbytes > shm.size:
        return frame
    np.copyto(shm.view(0, rgb.dtype, rgb.shape), rgb)
    np.copyto(shm.view(rgb.nbytes, depth.dtype, depth.shape), depth)
    rest = {f.name: getattr(frame, f.name) for f in dataclasses.fields(frame) if f.name not in ("rgb", "depth_m")}
    return ("shared", type(frame), rgb.shape, rgb.dtype.str, depth.shape, depth.dtype.str, rest)


def _frame_from_message(msg: Any, shm: "_FrameBuffer | None") -> Any:
    if not (isinstance(msg, tuple) and msg and msg[0] == "shared"):
        return msg
    if shm is None:
        raise RuntimeError("frame in a shared buffer the child does not have")
    _, cls, rgb_shape, rgb_dtype, depth_shape, depth_dtype, rest = msg
    rgb = shm.view(0, np.dtype(rgb_dtype), rgb_shape).copy()  # the buffer takes the next frame
    depth = shm.view(rgb.nbytes, np.dtype(depth_dtype), depth_shape).copy()
    return cls(rgb=rgb, depth_m=depth, **rest)


def _uncrop(shape: tuple[int, ...], dtype: str, y0: int, x0: int, h: int, w: int, crop: bytes) -> np.ndarray:
    out = np.zeros(shape, np.dtype(dtype))
    out[y0:y0 + h, x0:x0 + w] = np.frombuffer(crop, np.dtype(dtype)).reshape(h, w)
    return out


class _ResultPickler(pickle.Pickler):
    """Pickles a FrameResult with each large 2-D bool/uint8 image cut to its non-zero bounding
    box (restored by _uncrop to the identical array)."""

    def reducer_override(self, obj: Any) -> Any:
        if (type(obj) is np.ndarray and obj.ndim == 2 and obj.size >= _CROP_MIN_ELEMENTS
                and obj.dtype in (np.bool_, np.uint8)):
            import cv2  # the child has it already (the pipeline's dependency)
            x, y, w, h = cv2.boundingRect(np.ascontiguousarray(obj).view(np.uint8))
            return _uncrop, (obj.shape, obj.dtype.str, y, x, h, w, np.ascontiguousarray(obj[y:y + h, x:x + w]).tobytes())
        return NotImplemented


def _dumps(obj: Any) -> bytes:
    buf = io.BytesIO()
    _ResultPickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()


def _child_main(conn: Any, nice: int, shm_fd: int = -1) -> None:
    # Ctrl+C in the terminal reaches the whole process group: the console shuts down and
    # closes this child itself (a "stop" message, or the socket closing), so it ignores SIGINT.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if nice > 0 and hasattr(os, "nice"):
        try:
            os.nice(nice)
        except OSError:
            pass
    shm = _FrameBuffer(shm_fd, FRAME_BUFFER_BYTES) if shm_fd >= 0 else None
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
            reply = _dumps(("result", pipeline.process(_frame_from_message(frame, shm))))
        except Exception as exc:  # noqa: BLE001
            reply = _dumps(("error", f"{type(exc).__name__}: {exc}"))
        conn.send_bytes(reply)


if __name__ == "__main__":
    # Run as the package module, not as __main__: the pickled results name their helpers
    # (_uncrop) by module, and the parent knows them as woz_console.analysis_process.
    from woz_console import analysis_process as _this
    _this._child_main(Connection(int(sys.argv[1])), int(sys.argv[2]), int(sys.argv[3]) if len(sys.argv) > 3 else -1)
