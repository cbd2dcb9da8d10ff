"""Frozen snapshots of the stage runner's state, for the GUI (queue, loop, timers, e-stop)."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from woz_console.robot.base import RobotState
from woz_console.stages.schema import Behaviour


@dataclass(frozen=True)
class QueueItem:
    """One behaviour waiting in (or taken from) the queue; text is the slot-filled speech."""

    item_id: int
    behaviour_id: str
    stage_id: str
    label: str
    text: str
    source: str  # "button" | "hotkey" | "say" | "loop" | "outcome"
    duration_s: float
    loop_id: str | None = None
    behaviour: Behaviour | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class LoopState:
    """The running (or most recently ended) loop. iterations counts behaviours played in it."""

    loop_id: str
    stage_id: str
    label: str
    running: bool
    elapsed_s: float
    duration_s: float
    remaining_s: float
    iterations: int
    end_reason: str = ""  # "" while running; "elapsed" | "operator" | "estop" | "stage_changed"


@dataclass(frozen=True)
class TimerState:
    """An operator timer: status "idle" (not started), "running", "due" or "stopped"."""

    timer_id: str
    stage_id: str
    label: str
    status: str
    elapsed_s: float
    due_after_s: float
    cue_behaviour: str | None = None

    @property
    def due(self) -> bool:
        return self.status == "due"

    @property
    def remaining_s(self) -> float:
        return max(0.0, self.due_after_s - self.elapsed_s)


@dataclass(frozen=True)
class TriggerResult:
    """Whether a trigger was accepted; refusals (e-stop active, unknown id) carry a reason."""

    accepted: bool
    reason: str = ""
    item_ids: tuple[int, ...] = ()

    def __bool__(self) -> bool:
        return self.accepted


@dataclass(frozen=True)
class RunnerState:
    """Everything the operator panel shows about the stages, at one moment."""

    current_stage_id: str | None
    playing: QueueItem | None
    playing_elapsed_s: float
    queue: tuple[QueueItem, ...]
    loop: LoopState | None
    timers: tuple[TimerState, ...]
    estop: bool
    estop_reason: str
    robot: RobotState
    slots: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    last_outcome: str | None = None

    @property
    def next(self) -> QueueItem | None:
        return self.queue[0] if self.queue else None
