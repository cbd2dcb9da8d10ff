"""The plain JSONL event log kept beside every .rrd: one EventRecord.to_dict() per line, fsynced per event."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path
from typing import Iterator

from kinect_io.errors import InputError
from woz_console.events import EventRecord


def events_path_for(rrd_path: str | Path) -> Path:
    """Where the JSONL log of a recording lives.

    ``.../session.rrd`` (the console's sessions folder) -> ``.../events.jsonl``; any other
    ``X.rrd`` -> ``X.events.jsonl`` so several recordings can share a folder.
    """
    rrd_path = Path(rrd_path)
    if rrd_path.name == "session.rrd":
        return rrd_path.with_name("events.jsonl")
    return rrd_path.with_name(rrd_path.stem + ".events.jsonl")


class EventLog:
    """Append-only JSONL writer. Every ``append`` is written, flushed and fsynced before it
    returns, so a crash (even kill -9 or power loss after the call) loses nothing logged."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # Append mode: reopening a session's log never truncates what is already recorded.
        self._file = open(self.path, "a", encoding="utf-8")
        self._lock = threading.Lock()
        self.count = 0

    def append(self, record: EventRecord | dict) -> None:
        data = record.to_dict() if isinstance(record, EventRecord) else record
        line = json.dumps(data, ensure_ascii=False, allow_nan=False, default=_default)
        with self._lock:
            if self._file.closed:
                raise RuntimeError(f"{self.path}: event log is closed")
            self._file.write(line + "\n")
            self._file.flush()
            os.fsync(self._file.fileno())
            self.count += 1

    def close(self) -> None:
        with self._lock:
            if not self._file.closed:
                self._file.close()

    def __enter__(self) -> "EventLog":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _default(value: object) -> object:
    # numpy scalars / arrays that slipped into an event payload
    if hasattr(value, "tolist"):
        return value.tolist()  # type: ignore[union-attr]
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_event_log(path: str | Path) -> Iterator[EventRecord]:
    """Yield the records of a JSONL event log.

    A last line cut short by a crash is skipped (it was never fully written); any other bad
    line is an InputError naming the file and line.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").split("\n")
    except OSError as exc:
        raise InputError(f"{path}: cannot read event log ({exc.strerror})") from None
    last = len(lines) - 1
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            yield EventRecord.from_dict(json.loads(line))
        except (json.JSONDecodeError, ValueError, KeyError, TypeError) as exc:
            if i == last:  # no trailing newline: a partial write at a crash
                return
            raise InputError(f"{path}: line {i + 1}: not a woz-console event ({exc})") from None
