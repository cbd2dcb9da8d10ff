"""One fake session recorded once and shared by the recording tests (recording it is the slow part)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import recording_fakes as F  # noqa: E402


@pytest.fixture(scope="session")
def fake_session(tmp_path_factory):
    """(path, recorder, logged operator EventRecords) of the scripted 150-frame session. Read only."""
    path = tmp_path_factory.mktemp("fake_session") / "session.rrd"
    recorder, logged = F.record_fake_session(path)
    return path, recorder, logged
