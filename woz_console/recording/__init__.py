"""Recording and review: rerun logging + JSONL event log, read-back, replay, report, coder sheets, agreement.

The only package that imports rerun (tests/test_import_boundaries.py).
"""

from woz_console.recording.agreement import AgreementTable as AgreementTable
from woz_console.recording.agreement import KappaResult as KappaResult
from woz_console.recording.agreement import cohens_kappa as cohens_kappa
from woz_console.recording.agreement import landis_koch_band as landis_koch_band
from woz_console.recording.eventlog import EventLog as EventLog
from woz_console.recording.eventlog import events_path_for as events_path_for
from woz_console.recording.eventlog import read_event_log as read_event_log
from woz_console.recording.reader import Recording as Recording
from woz_console.recording.reader import read_recording as read_recording
from woz_console.recording.recorder import RecorderConfig as RecorderConfig
from woz_console.recording.recorder import SessionRecorder as SessionRecorder
from woz_console.recording.recorder import session_path as session_path
