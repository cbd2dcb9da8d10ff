"""Recording and review: rerun logging + JSONL event log, read-back, replay, report, coder sheets, agreement.

The only package that imports rerun (tests/test_import_boundaries.py).
"""

import os as _os

# Before rerun is first imported (only this package imports it): rerun's native library
# allocates with its own mimalloc, which by default keeps freed pages committed for 1 s
# (purge_delay = 1000 ms) before it returns them. With images passing through the batcher and
# file-writer threads that parked 10-25 MB of freed pages, rising through each segment and
# jumping between segments — the "growth" the memory bench saw. Purging at once keeps RSS at
# what is live (measured 10-17 MB instead of 24-40 MB of anonymous memory on the same 4-minute
# loop, for ~2 % more CPU; docs/conventions.md, "Memory"). setdefault: a value the user set wins.
_os.environ.setdefault("MIMALLOC_PURGE_DELAY", "0")

from woz_console.recording.agreement import AgreementTable as AgreementTable  # noqa: E402
from woz_console.recording.agreement import KappaResult as KappaResult  # noqa: E402
from woz_console.recording.agreement import cohens_kappa as cohens_kappa  # noqa: E402
from woz_console.recording.agreement import landis_koch_band as landis_koch_band  # noqa: E402
from woz_console.recording.eventlog import EventLog as EventLog  # noqa: E402
from woz_console.recording.eventlog import events_path_for as events_path_for  # noqa: E402
from woz_console.recording.eventlog import read_event_log as read_event_log  # noqa: E402
from woz_console.recording.reader import Recording as Recording  # noqa: E402
from woz_console.recording.reader import read_recording as read_recording  # noqa: E402
from woz_console.recording.recorder import RecorderConfig as RecorderConfig  # noqa: E402
from woz_console.recording.recorder import SessionRecorder as SessionRecorder  # noqa: E402
from woz_console.recording.recorder import session_path as session_path  # noqa: E402
