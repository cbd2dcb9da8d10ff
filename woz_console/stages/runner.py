"""Plays stage behaviours on a robot: queue, free text, loops, timers, outcomes and emergency stop."""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections import deque
from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Sequence

from woz_console.bus import EventBus
from woz_console.events import (BehaviourFinished, BehaviourStarted, BehaviourStopped,
                                BehaviourTriggered, EmergencyStop, EmergencyStopCleared, Event,
                                LoopEnded, LoopStarted, OutcomeRecorded, RobotAck, RobotError,
                                SayText, StageEnded, StageStarted, TimerDue, TimerStarted)
from woz_console.robot.base import RobotBackend, RobotReport
from woz_console.stages.schema import Behaviour, Stage, estimate_speech_s
from woz_console.stages.progress import ActiveLoop, OwnedRLock, TimerRun
from woz_console.stages.state import QueueItem, RunnerState, TriggerResult

log = logging.getLogger(__name__)

SAY_BEHAVIOUR_ID = "say"
FREE_TEXT_STAGE_ID = ""  # free text said outside any stage


@dataclass(frozen=True)
class RunnerConfig:
    """Runner timing. The watchdog ends a behaviour the robot never reports done after
    duration_s * done_timeout_factor + done_timeout_extra_s (a hung robot must not block the queue)."""

    tick_period_s: float = 0.05
    done_timeout_factor: float = 2.0
    done_timeout_extra_s: float = 10.0


class StageRunner:
    """Thread-safe player of the study's stages on one robot, publishing typed events.

    Every public method may be called from any thread (GUI callbacks run on a pool). Events are
    published after the state lock is released, in the order they happened. Time comes from
    ``clock`` (monotonic seconds); call poll() periodically, or start() a ticker thread.
    """

    def __init__(self, stages: Sequence[Stage], robot: RobotBackend, bus: EventBus, *,
                 clock: Callable[[], float] = time.monotonic,
                 config: RunnerConfig = RunnerConfig()) -> None:
        self.stages: tuple[Stage, ...] = tuple(sorted(stages, key=lambda s: s.order))
        self.robot, self.bus, self.clock, self.config = robot, bus, clock, config
        self._lock = OwnedRLock()
        self._publish_lock = threading.RLock()
        self._outbox: deque[tuple[Event, str]] = deque()
        self._ids = itertools.count(1)
        self._stage_by_id = {s.id: s for s in self.stages}
        self._behaviours: dict[str, tuple[Stage, Behaviour]] = {
            b.id: (s, b) for s in self.stages for b in s.behaviours}
        self._loops: dict[str, tuple[Stage, Loop]] = {lp.id: (s, lp) for s in self.stages for lp in s.loops}
        self._hotkeys: dict[str, str] = {}
        for s in self.stages:
            self._hotkeys.update({b.hotkey.lower(): b.id for b in s.behaviours if b.hotkey})
            self._hotkeys.update({lp.hotkey.lower(): lp.id for lp in s.loops if lp.hotkey})
        self._slots = {s.id: dict(s.slots) for s in self.stages}
        self._timers = {t.id: TimerRun(t, s.id) for s in self.stages for t in s.timers}
        self._current: Stage | None = None
        self._queue: deque[QueueItem] = deque()
        self._playing: QueueItem | None = None
        self._playing_started_s = 0.0
        self._loop: ActiveLoop | None = None
        self._estop = False
        self._estop_reason = ""
        self._last_outcome: str | None = None
        self._ticker: threading.Thread | None = None
        self._ticker_stop = threading.Event()
        self._remove_listener = robot.add_listener(self._on_report)

    # ---- lookup ---------------------------------------------------------------------------
    def stage(self, stage_id: str) -> Stage:
        return self._stage_by_id[stage_id]

    @property
    def current_stage(self) -> Stage | None:
        with self._lock:
            return self._current

    @property
    def hotkeys(self) -> MappingProxyType:
        """lower-cased key -> behaviour id or loop id (loop hotkeys toggle the loop)."""
        return MappingProxyType(dict(self._hotkeys))

    # ---- stages ---------------------------------------------------------------------------
    def start_stage(self, stage_id: str) -> None:
        """Make ``stage_id`` current (StageEnded for the previous one, then StageStarted)."""
        stage = self._stage_by_id[stage_id]  # KeyError: the GUI only offers loaded stages
        with self._lock:
            if self._current is not None and self._current.id == stage_id:
                return
            self._end_stage_locked()
            self._current = stage
            self._emit(StageStarted(stage_id=stage_id), "operator")
        self._flush()

    def end_stage(self) -> None:
        with self._lock:
            self._end_stage_locked()
        self._flush()

    def _end_stage_locked(self) -> None:
        if self._current is None:
            return
        if self._loop is not None and self._loop.running and self._loop.stage_id == self._current.id:
            self._end_loop_locked("stage_changed", stop_playing=True)
        self._emit(StageEnded(stage_id=self._current.id), "operator")
        self._current = None

    # ---- triggering -----------------------------------------------------------------------
    def trigger(self, behaviour_id: str, source: str = "button") -> TriggerResult:
        """Queue a scripted behaviour (plays now if nothing is playing)."""
        with self._lock:
            result = self._trigger_locked(behaviour_id, source)
        self._flush()
        return result

    def press_hotkey(self, key: str) -> TriggerResult:
        """Dispatch a hotkey: a behaviour's key queues it, a loop's key starts/stops the loop."""
        target = self._hotkeys.get(key.lower())
        if target is None:
            return TriggerResult(False, f"no behaviour has hotkey {key!r}")
        if target in self._loops:
            with self._lock:
                running = self._loop is not None and self._loop.running and self._loop.loop.id == target
            if running:
                self.stop_loop()
                return TriggerResult(True, "loop stopped")
            return self.start_loop(target, source="hotkey")
        return self.trigger(target, source="hotkey")

    def say(self, text: str, *, expression: str = "neutral", gesture: str = "none") -> TriggerResult:
        """Queue free text for the robot to say (an unscripted moment)."""
        text = text.strip()
        if not text:
            return TriggerResult(False, "nothing to say: the text is empty")
        behaviour = Behaviour(id=SAY_BEHAVIOUR_ID, label="Say", speech=text, gesture=gesture,
                              expression=expression, duration_s=estimate_speech_s(text))
        with self._lock:
            if self._estop:
                return self._refused_estop()
            stage_id = self._current.id if self._current else FREE_TEXT_STAGE_ID
            self._emit(SayText(text=text), "operator")
            result = self._enqueue_locked(behaviour, stage_id, text, "say")
        self._flush()
        return result

    def record_outcome(self, outcome: str, stage_id: str | None = None, source: str = "button") -> TriggerResult:
        """The operator's judgement (e.g. memory recall "correct"/"wrong"): logs it, stops the
        stage's timers and plays the stage's outcome behaviour (smile + "That is correct!")."""
        with self._lock:
            stage = self._stage_by_id.get(stage_id) if stage_id else self._current
            if stage is None or outcome not in stage.outcomes:
                where = stage.id if stage else "no current stage"
                return TriggerResult(False, f"stage {where!r} has no outcome {outcome!r}")
            if self._estop:
                return self._refused_estop()
            behaviour_id = stage.outcomes[outcome]
            self._last_outcome = outcome
            now = self.clock()
            for run in self._timers.values():
                if run.stage_id == stage.id and run.started_s is not None and run.stopped_s is None:
                    run.stopped_s = now
            self._emit(OutcomeRecorded(outcome=outcome, stage_id=stage.id, behaviour_id=behaviour_id), "operator")
            result = self._trigger_locked(behaviour_id, source)
        self._flush()
        return result

    def set_slot(self, name: str, value: str, stage_id: str | None = None) -> None:
        """Change a fill-in value (e.g. object1 = "apple") for behaviours triggered from now on."""
        with self._lock:
            sid = stage_id or (self._current.id if self._current else None)
            if sid is None or sid not in self._slots:
                raise KeyError(f"no stage {sid!r} to set slot {name!r} in")
            self._slots[sid][name] = value

    def _trigger_locked(self, behaviour_id: str, source: str) -> TriggerResult:
        if self._estop:
            return self._refused_estop()
        found = self._behaviours.get(behaviour_id)
        if found is None:
            return TriggerResult(False, f"unknown behaviour {behaviour_id!r}")
        stage, behaviour = found
        text = behaviour.render(self._slots[stage.id])
        return self._enqueue_locked(behaviour, stage.id, text, source)

    def _enqueue_locked(self, behaviour: Behaviour, stage_id: str, text: str, source: str,
                        loop_id: str | None = None) -> TriggerResult:
        actor = "system" if source == "loop" else "operator"
        self._emit(BehaviourTriggered(behaviour_id=behaviour.id, stage_id=stage_id, label=behaviour.label,
                                      speech=text, gesture=behaviour.gesture,
                                      expression=behaviour.expression, source=source), actor)
        ids = []
        for _ in range(max(1, behaviour.repeat)):
            item = QueueItem(next(self._ids), behaviour.id, stage_id, behaviour.label, text, source,
                             behaviour.duration_s, loop_id, behaviour)
            self._queue.append(item)
            ids.append(item.item_id)
        self._advance_locked()
        return TriggerResult(True, "", tuple(ids))

    def _refused_estop(self) -> TriggerResult:
        return TriggerResult(False, f"emergency stop active ({self._estop_reason}); clear it first")

    @staticmethod
    def _behaviour_for(item: QueueItem) -> Behaviour:
        assert item.behaviour is not None
        return item.behaviour

    def _advance_locked(self) -> None:
        if self._playing is not None or self._estop or not self._queue:
            return
        item = self._queue.popleft()
        self._playing, self._playing_started_s = item, self.clock()
        self._emit(BehaviourStarted(behaviour_id=item.behaviour_id, stage_id=item.stage_id), "system")
        for run in self._timers.values():
            if run.timer.start_on == item.behaviour_id and run.stage_id == item.stage_id:
                run.started_s, run.stopped_s, run.due_published = self._playing_started_s, None, False
                self._emit(TimerStarted(timer_id=run.timer.id, stage_id=run.stage_id,
                                        due_after_s=run.timer.due_after_s), "system")
        if item.loop_id is not None and self._loop is not None:
            self._loop.iterations += 1
        try:
            self.robot.perform(self._behaviour_for(item), item.text)
        except Exception as exc:  # noqa: BLE001 - a failing backend must not wedge the queue
            log.exception("robot %s failed to perform %s", self.robot.name, item.behaviour_id)
            self._emit(RobotError(behaviour_id=item.behaviour_id, message=f"perform failed: {exc}"), "system")
            if self._playing is item:
                self._finish_playing_locked(stopped_reason="robot_error")
                self._advance_locked()

    # ---- queue control --------------------------------------------------------------------
    def stop_current(self, reason: str = "operator") -> None:
        """Stop what is playing now (the queue then continues)."""
        with self._lock:
            if self._playing is not None:
                self.robot.stop()
                self._finish_playing_locked(stopped_reason=reason)
                self._advance_locked()
        self._flush()

    def clear_queue(self) -> None:
        """Drop everything waiting (what is playing continues)."""
        with self._lock:
            self._queue.clear()
        self._flush()

    def _finish_playing_locked(self, *, stopped_reason: str | None) -> None:
        item = self._playing
        if item is None:
            return
        self._playing = None
        if stopped_reason is None:
            self._emit(BehaviourFinished(behaviour_id=item.behaviour_id, stage_id=item.stage_id), "robot")
        else:
            self._emit(BehaviourStopped(behaviour_id=item.behaviour_id, stage_id=item.stage_id,
                                        reason=stopped_reason), "operator" if stopped_reason == "operator" else "system")
        loop = self._loop
        if item.loop_id is not None and loop is not None and loop.running and loop.loop.id == item.loop_id:
            loop.next_due_s = self.clock() + loop.loop.gap_s

    def _on_report(self, report: RobotReport) -> None:
        with self._lock:
            playing = self._playing
            matches = playing is not None and playing.behaviour_id == report.behaviour_id
            if report.kind == "ack":
                self._emit(RobotAck(behaviour_id=report.behaviour_id, message=report.message), "robot")
            elif report.kind == "error":
                self._emit(RobotError(behaviour_id=report.behaviour_id, message=report.message), "robot")
                if matches:
                    self._finish_playing_locked(stopped_reason="robot_error")
                    self._advance_locked()
            elif report.kind == "done" and matches:
                self._finish_playing_locked(stopped_reason=None)
                self._advance_locked()
        self._flush()

    # ---- loops ----------------------------------------------------------------------------
    def start_loop(self, loop_id: str, source: str = "button") -> TriggerResult:
        """Start a self-ending loop (e.g. spell "world" / backwards for 5 minutes)."""
        with self._lock:
            if self._estop:
                return self._refused_estop()
            found = self._loops.get(loop_id)
            if found is None:
                return TriggerResult(False, f"unknown loop {loop_id!r}")
            if self._loop is not None and self._loop.running:
                return TriggerResult(False, f"loop {self._loop.loop.id!r} is already running; stop it first")
            stage, loop = found
            self._loop = ActiveLoop(loop, stage.id, self.clock())
            self._emit(LoopStarted(loop_id=loop.id, stage_id=stage.id, duration_s=loop.duration_s), "operator")
            ids = self._queue_next_loop_behaviour_locked()
        self._flush()
        return TriggerResult(True, "", ids)

    def stop_loop(self, reason: str = "operator") -> None:
        """End the running loop now, stopping its behaviour if one is playing."""
        with self._lock:
            if self._loop is not None and self._loop.running:
                self._end_loop_locked(reason, stop_playing=True)
                self._advance_locked()
        self._flush()

    def _queue_next_loop_behaviour_locked(self) -> tuple[int, ...]:
        loop = self._loop
        assert loop is not None
        behaviour_id = loop.loop.behaviours[loop.next_index % len(loop.loop.behaviours)]
        loop.next_index += 1
        loop.next_due_s = None
        stage, behaviour = self._behaviours[behaviour_id]
        result = self._enqueue_locked(behaviour, stage.id, behaviour.render(self._slots[stage.id]),
                                      "loop", loop_id=loop.loop.id)
        return result.item_ids

    def _end_loop_locked(self, reason: str, *, stop_playing: bool) -> None:
        loop = self._loop
        if loop is None or not loop.running:
            return
        loop.running, loop.end_reason, loop.ended_s = False, reason, self.clock()
        self._queue = deque(i for i in self._queue if i.loop_id != loop.loop.id)
        if stop_playing and self._playing is not None and self._playing.loop_id == loop.loop.id:
            self.robot.stop()
            self._finish_playing_locked(stopped_reason=reason)
        self._emit(LoopEnded(loop_id=loop.loop.id, stage_id=loop.stage_id, reason=reason,
                             iterations=loop.iterations), "operator" if reason == "operator" else "system")

    # ---- emergency stop -------------------------------------------------------------------
    def emergency_stop(self, reason: str = "operator", detail: str = "") -> None:
        """Stop speech and motion at once, bypassing and clearing the queue; refuse triggers
        until clear_estop(). Safe to call repeatedly (one EmergencyStop event per activation)."""
        self._stop_robot()  # first, before taking any lock: nothing may delay this
        with self._lock:
            self._stop_robot()  # again under the lock, in case a perform slipped in between
            first = not self._estop
            self._estop = True
            if first:
                self._estop_reason = reason
                self._emit(EmergencyStop(reason=reason, detail=detail),
                           "operator" if reason == "operator" else "system")
            self._queue.clear()
            if self._loop is not None and self._loop.running:
                self._end_loop_locked("estop", stop_playing=False)
            self._finish_playing_locked(stopped_reason="estop")
        self._flush()

    def _stop_robot(self) -> None:
        try:
            self.robot.stop()
        except Exception:  # noqa: BLE001 - the e-stop must still clear the queue and block triggers
            log.exception("robot %s failed to stop", self.robot.name)

    def clear_estop(self) -> None:
        with self._lock:
            if not self._estop:
                return
            self._estop, self._estop_reason = False, ""
            self._emit(EmergencyStopCleared(), "operator")
        self._flush()

    # ---- time -----------------------------------------------------------------------------
    def poll(self) -> None:
        """Advance time: robot animation/completion, loop end and next item, timers, watchdog."""
        self.robot.poll()
        with self._lock:
            now = self.clock()
            loop = self._loop
            if loop is not None and loop.running:
                if now - loop.started_s >= loop.loop.duration_s:
                    self._end_loop_locked("elapsed", stop_playing=False)
                elif loop.next_due_s is not None and now >= loop.next_due_s:
                    self._queue_next_loop_behaviour_locked()
            for run in self._timers.values():
                if (run.started_s is not None and run.stopped_s is None and not run.due_published
                        and now - run.started_s >= run.timer.due_after_s):
                    run.due_published = True
                    self._emit(TimerDue(timer_id=run.timer.id, stage_id=run.stage_id), "system")
            item = self._playing
            if item is not None:
                limit = item.duration_s * self.config.done_timeout_factor + self.config.done_timeout_extra_s
                if now - self._playing_started_s > limit:
                    self.robot.stop()
                    self._emit(RobotError(behaviour_id=item.behaviour_id,
                                          message=f"robot did not report done within {limit:.0f} s"), "system")
                    self._finish_playing_locked(stopped_reason="robot_timeout")
                    self._advance_locked()
        self._flush()

    def start(self) -> None:
        """Run poll() every tick_period_s on a daemon thread until close()."""
        if self._ticker is not None:
            return
        self._ticker_stop.clear()

        def run() -> None:
            while not self._ticker_stop.wait(self.config.tick_period_s):
                self.poll()
        self._ticker = threading.Thread(target=run, name="stage-runner-ticker", daemon=True)
        self._ticker.start()

    def close(self) -> None:
        """Stop the ticker and the robot; detach from it."""
        self._ticker_stop.set()
        if self._ticker is not None:
            self._ticker.join(timeout=2.0)
            self._ticker = None
        self.robot.stop()
        self._remove_listener()

    # ---- snapshot -------------------------------------------------------------------------
    def snapshot(self) -> RunnerState:
        with self._lock:
            now = self.clock()
            current = self._current
            slots = MappingProxyType(dict(self._slots[current.id])) if current else MappingProxyType({})
            return RunnerState(
                current_stage_id=current.id if current else None,
                playing=self._playing,
                playing_elapsed_s=now - self._playing_started_s if self._playing else 0.0,
                queue=tuple(self._queue), loop=self._loop.snapshot(now) if self._loop else None,
                timers=tuple(r.snapshot(now) for r in self._timers.values()),
                estop=self._estop, estop_reason=self._estop_reason, robot=self.robot.state(),
                slots=slots, last_outcome=self._last_outcome)

    # ---- events ---------------------------------------------------------------------------
    def _emit(self, event: Event, actor: str) -> None:
        self._outbox.append((event, actor))

    def _flush(self) -> None:
        if self._lock.owned():
            return  # called back from inside a locked section: its caller flushes on the way out
        with self._publish_lock:
            while True:
                with self._lock:
                    if not self._outbox:
                        return
                    event, actor = self._outbox.popleft()
                self.bus.publish(event, actor=actor)
