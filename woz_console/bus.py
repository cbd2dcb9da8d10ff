"""A small thread-safe publish/subscribe hub that the composition root uses to fan out frames and events."""

from __future__ import annotations

import itertools
import logging
import threading
import time
from typing import Callable

from woz_console.events import Event, EventRecord

log = logging.getLogger(__name__)


class EventBus:
    """Stamps events (both clocks, sequence number) and delivers them to every subscriber.

    Subscribers are called synchronously in the publisher's thread, in subscription order;
    one subscriber raising does not stop the others (the error is logged).
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._subscribers: list[Callable[[EventRecord], None]] = []
        self._seq = itertools.count(1)
        self._t_source_s: float | None = None

    def subscribe(self, callback: Callable[[EventRecord], None]) -> Callable[[], None]:
        with self._lock:
            self._subscribers.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._subscribers:
                    self._subscribers.remove(callback)
        return unsubscribe

    def set_source_time(self, t_s: float) -> None:
        """Record the latest frame time so events are stamped on the source clock too."""
        self._t_source_s = t_s

    def publish(self, event: Event, *, actor: str = "system") -> EventRecord:
        with self._lock:
            record = EventRecord(event, time.time(), self._t_source_s, next(self._seq), actor)
            subscribers = list(self._subscribers)
        for callback in subscribers:
            try:
                callback(record)
            except Exception:  # noqa: BLE001 - one bad subscriber must not lose the event for others
                log.exception("event subscriber %r failed on %s", callback, record.event.kind)
        return record
