"""Typed, versioned session events (operator, stage, robot, pose, session) that round-trip to JSON dicts."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

EVENT_SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Event:
    """Base of all events. ``kind`` names the event type in logs (e.g. "behaviour.triggered")."""

    kind: ClassVar[str] = "event"


@dataclass(frozen=True)
class SessionStarted(Event):
    kind: ClassVar[str] = "session.started"
    session_id: str
    participant_id: str
    condition: str = ""
    operator: str = ""
    software_version: str = ""
    source: str = ""
    config: Mapping[str, Any] = field(default_factory=dict)
    stage_script_hashes: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class SessionStopped(Event):
    kind: ClassVar[str] = "session.stopped"
    session_id: str
    reason: str = "operator"


@dataclass(frozen=True)
class StageStarted(Event):
    kind: ClassVar[str] = "stage.started"
    stage_id: str


@dataclass(frozen=True)
class StageEnded(Event):
    kind: ClassVar[str] = "stage.ended"
    stage_id: str


@dataclass(frozen=True)
class BehaviourTriggered(Event):
    kind: ClassVar[str] = "behaviour.triggered"
    behaviour_id: str
    stage_id: str
    label: str = ""
    speech: str = ""
    gesture: str = ""
    expression: str = ""
    source: str = "button"  # "button" | "hotkey" | "queue" | "loop" | "say"


@dataclass(frozen=True)
class BehaviourStarted(Event):
    kind: ClassVar[str] = "behaviour.started"
    behaviour_id: str
    stage_id: str


@dataclass(frozen=True)
class BehaviourFinished(Event):
    kind: ClassVar[str] = "behaviour.finished"
    behaviour_id: str
    stage_id: str


@dataclass(frozen=True)
class BehaviourStopped(Event):
    kind: ClassVar[str] = "behaviour.stopped"
    behaviour_id: str
    stage_id: str
    reason: str = "operator"


@dataclass(frozen=True)
class EmergencyStop(Event):
    kind: ClassVar[str] = "estop"
    reason: str = "operator"  # "operator" | "stale_feed"
    detail: str = ""


@dataclass(frozen=True)
class EmergencyStopCleared(Event):
    kind: ClassVar[str] = "estop.cleared"


@dataclass(frozen=True)
class SayText(Event):
    kind: ClassVar[str] = "say"
    text: str


@dataclass(frozen=True)
class OperatorNote(Event):
    kind: ClassVar[str] = "note"
    text: str


@dataclass(frozen=True)
class CueMark(Event):
    kind: ClassVar[str] = "cue"
    cue: str


@dataclass(frozen=True)
class RobotAck(Event):
    kind: ClassVar[str] = "robot.ack"
    behaviour_id: str
    message: str = ""


@dataclass(frozen=True)
class RobotError(Event):
    kind: ClassVar[str] = "robot.error"
    behaviour_id: str
    message: str


@dataclass(frozen=True)
class StaticPoseDetected(Event):
    """A static pose was found; ``pose`` is StaticPose.to_json_dict()."""

    kind: ClassVar[str] = "pose.static"
    pose: Mapping[str, Any]


@dataclass(frozen=True)
class StaticPoseEnded(Event):
    kind: ClassVar[str] = "pose.ended"
    pose_id: int
    t_end: float


@dataclass(frozen=True)
class InitialisationChanged(Event):
    kind: ClassVar[str] = "init"
    state: str  # "waiting" | "holding" | "done" | "lost" | "requested"
    detail: str = ""


@dataclass(frozen=True)
class SensorStatus(Event):
    kind: ClassVar[str] = "sensor"
    state: str  # "ok" | "stale" | "lost" | "reconnected"
    detail: str = ""


@dataclass(frozen=True)
class LoopStarted(Event):
    """A self-ending stage loop began (e.g. the repetitive stage's 5-minute spelling loop)."""

    kind: ClassVar[str] = "loop.started"
    loop_id: str
    stage_id: str
    duration_s: float = 0.0


@dataclass(frozen=True)
class LoopEnded(Event):
    kind: ClassVar[str] = "loop.ended"
    loop_id: str
    stage_id: str
    reason: str = "elapsed"  # "elapsed" | "operator" | "estop" | "stage_changed"
    iterations: int = 0


@dataclass(frozen=True)
class TimerStarted(Event):
    """An operator timer started (e.g. the memory stage's recall timer)."""

    kind: ClassVar[str] = "timer.started"
    timer_id: str
    stage_id: str
    due_after_s: float = 0.0


@dataclass(frozen=True)
class TimerDue(Event):
    kind: ClassVar[str] = "timer.due"
    timer_id: str
    stage_id: str


@dataclass(frozen=True)
class OutcomeRecorded(Event):
    """The operator judged the participant's answer (e.g. memory recall correct / wrong)."""

    kind: ClassVar[str] = "outcome"
    outcome: str
    stage_id: str
    behaviour_id: str = ""


EVENT_TYPES: dict[str, type[Event]] = {
    cls.kind: cls
    for cls in [SessionStarted, SessionStopped, StageStarted, StageEnded, BehaviourTriggered,
                BehaviourStarted, BehaviourFinished, BehaviourStopped, EmergencyStop,
                EmergencyStopCleared, SayText, OperatorNote, CueMark, RobotAck, RobotError,
                StaticPoseDetected, StaticPoseEnded, InitialisationChanged, SensorStatus,
                LoopStarted, LoopEnded, TimerStarted, TimerDue, OutcomeRecorded]
}


@dataclass(frozen=True)
class EventRecord:
    """An event stamped with both clocks.

    t_wall_s: wall-clock (Unix) seconds when it happened. t_source_s: the frame source's
    clock at that moment (the latest frame's t_s), so events line up with frames; None if no
    frame has arrived yet. seq: increasing per session.
    """

    event: Event
    t_wall_s: float
    t_source_s: float | None
    seq: int = 0
    actor: str = "system"  # "operator" | "observer" | "robot" | "pipeline" | "system"

    def to_dict(self) -> dict:
        payload = {f.name: _jsonable(getattr(self.event, f.name)) for f in dataclasses.fields(self.event)}
        return {"v": EVENT_SCHEMA_VERSION, "seq": self.seq, "kind": self.event.kind,
                "t_wall_s": self.t_wall_s, "t_source_s": self.t_source_s, "actor": self.actor,
                "data": payload}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "EventRecord":
        version = d.get("v")
        if version != EVENT_SCHEMA_VERSION:
            raise ValueError(f"event schema version {version!r} not supported (expected {EVENT_SCHEMA_VERSION})")
        kind = d.get("kind")
        if kind not in EVENT_TYPES:
            raise ValueError(f"unknown event kind {kind!r}")
        event_cls = EVENT_TYPES[kind]
        names = {f.name for f in dataclasses.fields(event_cls)}
        data = {k: v for k, v in dict(d.get("data", {})).items() if k in names}
        return cls(event=event_cls(**data), t_wall_s=float(d["t_wall_s"]),
                   t_source_s=None if d.get("t_source_s") is None else float(d["t_source_s"]),
                   seq=int(d.get("seq", 0)), actor=str(d.get("actor", "system")))


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def stamp(event: Event, *, t_source_s: float | None, seq: int = 0, actor: str = "system",
          t_wall_s: float | None = None) -> EventRecord:
    """Wrap an event with the current wall clock."""
    return EventRecord(event, time.time() if t_wall_s is None else t_wall_s, t_source_s, seq, actor)
