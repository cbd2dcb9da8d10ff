"""The robot backend interface: perform a behaviour, stop at once, report state and completion."""

from __future__ import annotations

import logging
import threading
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:  # only for annotations: keeps robot <-> stages free of import cycles
    from woz_console.stages.schema import Behaviour

log = logging.getLogger(__name__)

REPORT_KINDS = ("ack", "done", "error")


@dataclass(frozen=True)
class RobotState:
    """What the robot is doing now (for the status panel and the log)."""

    busy: bool = False
    behaviour_id: str | None = None
    gesture: str = "none"
    expression: str = "neutral"
    speech_text: str = ""
    speaking: bool = False
    connected: bool = True
    last_error: str = ""


@dataclass(frozen=True)
class RobotReport:
    """Asynchronous news from the robot about the behaviour it was asked to perform.

    kind: "ack" (accepted/started), "done" (finished normally) or "error" (could not perform or
    failed mid-way; the behaviour is over). A behaviour ended by stop() gets no report.
    """

    kind: str
    behaviour_id: str
    message: str = ""


ReportListener = Callable[[RobotReport], None]


class RobotBackend(ABC):
    """A robot that performs scripted behaviours.

    perform() returns at once; the outcome arrives as a RobotReport through the listeners
    (add_listener). Backends call listeners from their own threads and never while holding
    their own locks, so a listener may call back into the backend. poll() lets time-driven
    backends (the simulation) advance; the runner calls it from its ticker.
    """

    name: str = "robot"

    def __init__(self) -> None:
        self._listeners: list[ReportListener] = []
        self._listeners_lock = threading.Lock()

    def add_listener(self, callback: ReportListener) -> Callable[[], None]:
        with self._listeners_lock:
            self._listeners.append(callback)

        def remove() -> None:
            with self._listeners_lock:
                if callback in self._listeners:
                    self._listeners.remove(callback)
        return remove

    def _report(self, report: RobotReport) -> None:
        with self._listeners_lock:
            listeners = list(self._listeners)
        for callback in listeners:
            try:
                callback(report)
            except Exception:  # noqa: BLE001 - a failing listener must not break the robot
                log.exception("robot report listener %r failed on %s", callback, report)

    @abstractmethod
    def perform(self, behaviour: Behaviour, text: str) -> None:
        """Start ``behaviour`` with ``text`` as its (slot-filled) speech; replaces anything playing."""

    @abstractmethod
    def stop(self) -> None:
        """Stop speech and motion immediately; go to a neutral rest. No report is sent."""

    @abstractmethod
    def state(self) -> RobotState:
        """A snapshot of the robot's state."""

    def poll(self) -> None:
        """Advance time-driven state (called periodically by the runner); default: nothing."""

    def close(self) -> None:
        """Release processes and sockets. Default: stop()."""
        self.stop()
