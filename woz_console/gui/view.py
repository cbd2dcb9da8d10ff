"""What the console shows, as plain data: the composition root fills a ConsoleView, the panels render it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from kinect_io.frames import RGBDFrame
from woz_console.perception.types import FrameResult


@dataclass(frozen=True)
class BehaviourView:
    behaviour_id: str
    label: str
    speech: str = ""
    gesture: str = ""
    expression: str = ""
    hotkey: str | None = None  # a viser HotkeyKey ("A".."Z", "0".."9", ...)


@dataclass(frozen=True)
class LoopView:
    loop_id: str
    label: str
    duration_s: float
    hotkey: str | None = None


@dataclass(frozen=True)
class StageView:
    """A stage as the operator panel shows it; loops and outcomes get their own buttons."""

    stage_id: str
    label: str
    behaviours: tuple[BehaviourView, ...] = ()
    loops: tuple[LoopView, ...] = ()
    outcomes: tuple[str, ...] = ()  # e.g. ("correct", "wrong") for the memory stage
    description: str = ""


@dataclass(frozen=True)
class StaticPoseEntry:
    """One entry of the static-pose strip."""

    pose_id: int
    t_start_s: float
    t_detected_s: float
    t_end_s: float | None
    level: str
    finer: int | None
    stage_id: str
    t_wall_s: float


@dataclass(frozen=True)
class RunnerView:
    current_stage: str = ""
    playing: str = ""  # label of what the robot is doing now
    queue: tuple[str, ...] = ()  # labels of what is next
    estop: bool = False
    estop_reason: str = ""
    loop_running: bool = False
    loop_remaining_s: float | None = None
    memory_elapsed_s: float | None = None  # since the memory stage's objects were given
    memory_due_s: float | None = None  # when to ask for the objects (about 4 min)
    robot_state: str = "idle"
    available: bool = True
    note: str = ""


@dataclass(frozen=True)
class SessionView:
    active: bool = False
    session_id: str = ""
    participant_id: str = ""
    condition: str = ""
    started_wall_s: float | None = None
    recording_path: str = ""
    recording_bytes: int = 0
    recording_available: bool = True
    note: str = ""


@dataclass(frozen=True)
class ConsoleView:
    """One snapshot of everything the console displays (taken under the app's lock)."""

    frame: RGBDFrame | None = None  # the newest SOURCE frame (the feed stays live)
    result: FrameResult | None = None  # the newest analysis; result.index may be older than frame.index
    frame_wall_s: float | None = None  # when the frame left the source (time.time())
    frames_seen: int = 0  # source frames
    result_wall_s: float | None = None  # when the analysed frame left the source
    frames_analysed: int = 0
    frames_skipped: int = 0  # source frames the pipeline did not analyse (it was busy; they are still recorded)
    analysis_fps: float = 0.0
    source_kind: str = ""
    source_description: str = ""
    source_fps: float = 0.0
    source_ended: bool = False
    pipeline_available: bool = True
    pipeline_note: str = ""
    pipeline_ms: float | None = None
    sensor_state: str = "waiting"  # "waiting" | "ok" | "stale" | "ended"
    runner: RunnerView = field(default_factory=RunnerView)
    session: SessionView = field(default_factory=SessionView)
    static_history: tuple[StaticPoseEntry, ...] = ()
    stages: tuple[StageView, ...] = ()
    stage_error: str = ""
    robot_pose: Any = None  # the robot backend's pose (drawn by scene3d when it knows how)
    cues: tuple[str, ...] = ()
    skeleton: Any = None  # woz_console.skeleton.live.SkeletonView when the baseline is available


def _hotkey(key: Any) -> str | None:
    """A stage script's single-key hotkey as viser's HotkeyKey (letters upper-case)."""
    if not key:
        return None
    k = str(key).strip()
    return k.upper() if len(k) == 1 else k.lower()


def stage_views(stages: Any) -> tuple[StageView, ...]:
    """woz_console.stages.Stage objects -> what the operator panel shows (study order)."""
    out = []
    for s in sorted(stages or (), key=lambda s: getattr(s, "order", 0)):
        out.append(StageView(
            stage_id=s.id, label=getattr(s, "title", s.id),
            behaviours=tuple(BehaviourView(b.id, b.label, b.speech, b.gesture, b.expression, _hotkey(b.hotkey))
                             for b in s.behaviours),
            loops=tuple(LoopView(lp.id, lp.label, float(lp.duration_s), _hotkey(getattr(lp, "hotkey", None)))
                        for lp in getattr(s, "loops", ())),
            outcomes=tuple(getattr(s, "outcomes", {}).keys()), description=getattr(s, "description", "")))
    return tuple(out)


def runner_view(runner: Any, note: str = "") -> RunnerView:
    """A StageRunner snapshot (woz_console.stages.RunnerState) -> RunnerView."""
    if runner is None:
        return RunnerView(available=False, note=note or "no stage runner", robot_state="unavailable")
    st = runner.snapshot()
    playing = ""
    if st.playing is not None:
        playing = st.playing.label + (f" — “{st.playing.text}”" if st.playing.text else "")
    robot = st.robot
    parts = []
    if not robot.connected:
        parts.append("DISCONNECTED")
    parts.append(("busy: " + (robot.behaviour_id or "")) if robot.busy else "idle")
    if robot.gesture and robot.gesture != "none":
        parts.append(f"gesture {robot.gesture}")
    parts.append(f"face {robot.expression}")
    if robot.speaking:
        parts.append("speaking")
    if robot.last_error:
        parts.append(f"error: {robot.last_error}")
    memory_elapsed = memory_due = None
    for t in st.timers:
        if t.status in ("running", "due"):
            memory_elapsed, memory_due = t.elapsed_s, t.due_after_s
    loop = st.loop
    return RunnerView(
        current_stage=st.current_stage_id or "", playing=playing, queue=tuple(q.label for q in st.queue),
        estop=st.estop, estop_reason=st.estop_reason, loop_running=bool(loop and loop.running),
        loop_remaining_s=loop.remaining_s if loop and loop.running else None,
        memory_elapsed_s=memory_elapsed, memory_due_s=memory_due, robot_state=" · ".join(parts))
