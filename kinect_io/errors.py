"""Error types for user-facing input problems (bad files, missing devices, bad specs)."""

from __future__ import annotations


class InputError(Exception):
    """A user mistake or unreadable input.

    The message is one line that names the file, field or device and says what to do;
    command-line entry points print it without a traceback and exit non-zero.
    """


class SourceError(InputError):
    """A frame source could not be opened or read."""


class DeviceNotAvailable(SourceError):
    """No usable Kinect (absent, busy, or no permission)."""
