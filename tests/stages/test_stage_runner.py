"""StageRunner: queue order, emergency stop, loops, memory timer/outcomes, event order, threads."""

import threading
from pathlib import Path

import pytest

from woz_console.bus import EventBus
from woz_console.events import (BehaviourFinished, BehaviourStarted, BehaviourStopped, BehaviourTriggered,
                                EmergencyStop, EmergencyStopCleared, LoopEnded, LoopStarted,
                                OutcomeRecorded, RobotAck, RobotError, SayText, StageEnded,
                                StageStarted, TimerDue, TimerStarted)
from woz_console.robot import RobotBackend, RobotReport, RobotState, SimulatedBrian, Speaker
from woz_console.stages import StageRunner, load_stages

STAGE_DIR = Path(__file__).resolve().parents[2] / "stage_scripts"


class FakeClock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt


class FakeRobot(RobotBackend):
    """Records calls; the test decides when a behaviour is done."""

    name = "fake"

    def __init__(self) -> None:
        super().__init__()
        self.calls: list[tuple] = []
        self.current = None

    def perform(self, behaviour, text):
        self.calls.append(("perform", behaviour.id, text))
        self.current = behaviour

    def stop(self):
        self.calls.append(("stop",))
        self.current = None

    def state(self):
        return RobotState(busy=self.current is not None, behaviour_id=self.current.id if self.current else None)

    def finish(self, kind="done", message=""):
        b = self.current
        self.current = None
        self._report(RobotReport(kind, b.id, message))

    def performed(self):
        return [c[1] for c in self.calls if c[0] == "perform"]


@pytest.fixture
def rig():
    clock, robot, bus = FakeClock(), FakeRobot(), EventBus()
    records = []
    bus.subscribe(records.append)
    runner = StageRunner(load_stages(STAGE_DIR), robot, bus, clock=clock)
    yield runner, robot, clock, records
    runner.close()


def kinds(records, *types):
    return [type(r.event).__name__ for r in records if not types or isinstance(r.event, types)]


def test_queue_plays_in_order_and_shows_now_playing_and_next(rig):
    runner, robot, _, records = rig
    assert runner.trigger("greet") and runner.trigger("ask_read") and runner.trigger("reply_great", source="hotkey")
    snap = runner.snapshot()
    assert snap.playing.behaviour_id == "greet"
    assert [q.behaviour_id for q in snap.queue] == ["ask_read", "reply_great"]
    assert snap.next.behaviour_id == "ask_read"
    assert robot.performed() == ["greet"]
    robot.finish()
    assert robot.performed() == ["greet", "ask_read"]
    robot.finish()
    robot.finish()
    assert robot.performed() == ["greet", "ask_read", "reply_great"]
    assert runner.snapshot().playing is None and runner.snapshot().queue == ()
    started = [r.event.behaviour_id for r in records if isinstance(r.event, BehaviourStarted)]
    finished = [r.event.behaviour_id for r in records if isinstance(r.event, BehaviourFinished)]
    assert started == finished == ["greet", "ask_read", "reply_great"]
    triggered = [r.event for r in records if isinstance(r.event, BehaviourTriggered)]
    assert [t.source for t in triggered] == ["button", "button", "hotkey"]
    assert triggered[1].speech == "Do you read? What is your favorite book?"


def test_events_are_stamped_with_both_clocks_in_order(rig):
    runner, robot, _, records = rig
    runner.bus.set_source_time(12.5)
    runner.start_stage("introduction")
    runner.trigger("greet")
    robot.finish()
    assert kinds(records) == ["StageStarted", "BehaviourTriggered", "BehaviourStarted", "BehaviourFinished"]
    seqs = [r.seq for r in records]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    assert all(r.t_source_s == 12.5 and r.t_wall_s > 1e9 for r in records)
    walls = [r.t_wall_s for r in records]
    assert walls == sorted(walls)
    assert records[0].actor == "operator" and records[-1].actor == "robot"


def test_estop_bypasses_queue_stops_robot_and_blocks_triggers(rig):
    runner, robot, _, records = rig
    runner.trigger("step_01_parts")
    runner.trigger("step_02_tools")
    runner.trigger("step_03_a_frame")
    runner.emergency_stop(reason="operator")
    assert robot.calls[-1] == ("stop",)
    snap = runner.snapshot()
    assert snap.estop and snap.playing is None and snap.queue == ()
    assert kinds(records, EmergencyStop, BehaviourStopped) == ["EmergencyStop", "BehaviourStopped"]
    assert records[-1].event.reason == "estop" and records[-1].event.behaviour_id == "step_01_parts"
    refused = runner.trigger("greet")
    assert not refused and "emergency stop" in refused.reason
    assert not runner.say("hello") and not runner.start_loop("spelling_loop")
    assert not runner.record_outcome("correct", stage_id="memory")
    assert robot.performed() == ["step_01_parts"]
    runner.emergency_stop()  # idempotent: no second event
    assert kinds(records, EmergencyStop) == ["EmergencyStop"]
    runner.clear_estop()
    assert isinstance(records[-1].event, EmergencyStopCleared)
    assert runner.trigger("greet") and robot.performed()[-1] == "greet"


def test_estop_stops_robot_even_while_the_runner_lock_is_held(rig):
    runner, robot, _, _ = rig
    runner.trigger("greet")
    holder_has_lock, release = threading.Event(), threading.Event()

    def hold():
        with runner._lock:
            holder_has_lock.set()
            release.wait(5)
    t = threading.Thread(target=hold)
    t.start()
    holder_has_lock.wait(5)
    stopper = threading.Thread(target=runner.emergency_stop)
    stopper.start()
    for _ in range(200):
        if ("stop",) in robot.calls:
            break
        threading.Event().wait(0.01)
    assert ("stop",) in robot.calls  # reached the robot before the lock was free
    release.set()
    t.join(5)
    stopper.join(5)
    assert runner.snapshot().estop


def test_stale_feed_estop_reason_is_kept(rig):
    runner, _, _, records = rig
    runner.emergency_stop(reason="stale_feed", detail="no frame for 1.2 s")
    assert runner.snapshot().estop_reason == "stale_feed"
    assert records[-1].event == EmergencyStop(reason="stale_feed", detail="no frame for 1.2 s")
    assert records[-1].actor == "system"


def test_say_free_text_goes_through_the_queue(rig):
    runner, robot, _, records = rig
    runner.trigger("greet")
    assert runner.say("  One moment please.  ")
    assert not runner.say("   ")
    robot.finish()
    assert robot.calls[-1] == ("perform", "say", "One moment please.")
    assert kinds(records, SayText) == ["SayText"]


def test_repetitive_loop_ends_itself_after_five_minutes(rig):
    runner, robot, clock, records = rig
    runner.start_stage("repetitive")
    assert runner.start_loop("spelling_loop")
    assert not runner.start_loop("spelling_loop")  # already running
    while True:
        snap = runner.snapshot()
        if not snap.loop.running:
            break
        if robot.current is not None:
            clock.advance(robot.current.duration_s)
            robot.finish()
        clock.advance(1.0)
        runner.poll()
        assert clock.t < 1000 + 400
    assert snap.loop.end_reason == "elapsed" and snap.loop.elapsed_s == pytest.approx(300, abs=1.5)
    played = robot.performed()
    assert played[:4] == ["spell_world", "spell_world_backwards", "spell_world", "spell_world_backwards"]
    assert len(played) >= 20  # ~10 s per request + 6 s gaps over 5 minutes
    ended = [r.event for r in records if isinstance(r.event, LoopEnded)]
    assert len(ended) == 1 and ended[0].reason == "elapsed" and ended[0].iterations == len(played)
    assert kinds(records, LoopStarted) == ["LoopStarted"]
    # nothing more is queued once it has ended
    if robot.current is not None:
        robot.finish()
    clock.advance(60)
    runner.poll()
    assert robot.performed() == played


def test_loop_stops_on_operator_stop_and_on_hotkey(rig):
    runner, robot, clock, records = rig
    runner.start_loop("spelling_loop")
    assert robot.performed() == ["spell_world"]
    runner.stop_loop()
    assert robot.calls[-1] == ("stop",)
    snap = runner.snapshot()
    assert not snap.loop.running and snap.loop.end_reason == "operator" and snap.playing is None
    assert records[-1].event.reason == "operator"
    assert runner.press_hotkey("z").accepted and runner.snapshot().loop.running
    assert runner.press_hotkey("z").reason == "loop stopped" and not runner.snapshot().loop.running
    clock.advance(20)
    runner.poll()
    assert robot.performed() == ["spell_world", "spell_world"]


def test_memory_timer_becomes_due_after_four_minutes(rig):
    runner, robot, clock, records = rig
    runner.start_stage("memory")
    (timer,) = runner.snapshot().timers
    assert timer.status == "idle"
    runner.trigger("give_objects")
    assert "apple, table, penny" in robot.calls[-1][2]
    assert kinds(records, TimerStarted) == ["TimerStarted"]
    clock.advance(100)
    runner.poll()
    (timer,) = runner.snapshot().timers
    assert timer.status == "running" and timer.elapsed_s == 100 and timer.remaining_s == 140
    clock.advance(140)
    runner.poll()
    runner.poll()
    (timer,) = runner.snapshot().timers
    assert timer.due and timer.cue_behaviour == "ask_recall"
    assert kinds(records, TimerDue) == ["TimerDue"]  # once


@pytest.mark.parametrize("outcome,speech,expression", [("correct", "That is correct!", "smile"),
                                                       ("wrong", "Sorry that is wrong.", "sad")])
def test_memory_outcomes(rig, outcome, speech, expression):
    runner, robot, clock, records = rig
    runner.start_stage("memory")
    runner.trigger("give_objects")
    robot.finish()
    clock.advance(250)
    runner.poll()
    assert runner.record_outcome(outcome)
    assert robot.calls[-1][2] == speech and robot.current.expression == expression
    snap = runner.snapshot()
    assert snap.last_outcome == outcome and snap.timers[0].status == "stopped"
    assert [r.event for r in records if isinstance(r.event, OutcomeRecorded)][0].outcome == outcome
    assert not runner.record_outcome("maybe")


def test_slots_can_be_changed_by_the_operator(rig):
    runner, robot, _, _ = rig
    runner.start_stage("memory")
    runner.set_slot("object2", "pencil")
    runner.trigger("give_objects")
    assert "apple, pencil, penny" in robot.calls[-1][2]
    assert runner.snapshot().slots["object2"] == "pencil"


def test_stage_switch_publishes_end_then_start_and_stops_its_loop(rig):
    runner, robot, _, records = rig
    runner.start_stage("repetitive")
    runner.start_loop("spelling_loop")
    runner.start_stage("introduction")
    assert kinds(records, StageStarted, StageEnded, LoopEnded) == [
        "StageStarted", "LoopEnded", "StageEnded", "StageStarted"]
    assert runner.current_stage.id == "introduction"
    assert [r.event.stage_id for r in records if isinstance(r.event, (StageStarted, StageEnded))] == [
        "repetitive", "repetitive", "introduction"]


def test_robot_ack_and_error_become_events(rig):
    runner, robot, _, records = rig
    runner.trigger("greet")
    runner.trigger("ask_read")
    robot._report(RobotReport("ack", "greet", "ok"))
    robot.finish("error", "servo fault")
    assert kinds(records, RobotAck, RobotError, BehaviourStopped) == ["RobotAck", "RobotError", "BehaviourStopped"]
    assert [r.event.message for r in records if isinstance(r.event, RobotError)] == ["servo fault"]
    assert [r.event.reason for r in records if isinstance(r.event, BehaviourStopped)] == ["robot_error"]
    assert robot.performed() == ["greet", "ask_read"]  # the queue moved on


def test_watchdog_ends_a_behaviour_the_robot_never_finishes(rig):
    runner, robot, clock, records = rig
    runner.trigger("reply_great")  # 2.5 s
    clock.advance(2.5 * 2 + 10 + 0.1)
    runner.poll()
    assert runner.snapshot().playing is None
    assert "did not report done" in [r.event for r in records if isinstance(r.event, RobotError)][0].message


def test_unknown_ids_are_refused_not_raised(rig):
    runner, _, _, _ = rig
    assert runner.trigger("nope").reason == "unknown behaviour 'nope'"
    assert not runner.start_loop("nope")
    assert not runner.press_hotkey("#")


def test_concurrent_triggers_from_many_threads(rig):
    runner, robot, _, records = rig
    barrier = threading.Barrier(8)

    def worker():
        barrier.wait()
        for _ in range(10):
            runner.trigger("nod_only")
            runner.snapshot()
    threads = [threading.Thread(target=worker) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    assert len(runner.snapshot().queue) == 79
    while robot.current is not None:
        robot.finish()
    assert len(robot.performed()) == 80
    seqs = [r.seq for r in records]
    assert seqs == sorted(seqs)  # published in order despite the threads


def test_with_simulated_brian_and_ticker():
    clock, bus = FakeClock(), EventBus()
    records = []
    bus.subscribe(records.append)
    brian = SimulatedBrian(clock=clock, speaker=Speaker())
    runner = StageRunner(load_stages(STAGE_DIR), brian, bus, clock=clock)
    runner.trigger("greet")
    assert brian.state().gesture == "wave" and brian.state().speaking
    clock.advance(5.6)
    runner.poll()
    assert kinds(records) == ["BehaviourTriggered", "BehaviourStarted", "BehaviourFinished"]
    assert not brian.state().busy
    runner.start()  # the ticker thread polls; close() ends it
    runner.close()
    assert runner._ticker is None


class BrokenRobot(FakeRobot):
    def perform(self, behaviour, text):
        super().perform(behaviour, text)
        if behaviour.id == "greet":
            raise RuntimeError("driver crashed")

    def stop(self):
        super().stop()
        raise RuntimeError("stop crashed")


def test_a_crashing_backend_does_not_wedge_the_queue_or_the_estop():
    robot, bus = BrokenRobot(), EventBus()
    records = []
    bus.subscribe(records.append)
    runner = StageRunner(load_stages(STAGE_DIR), robot, bus, clock=FakeClock())
    runner.trigger("greet")
    runner.trigger("ask_read")
    assert robot.performed() == ["greet", "ask_read"]
    assert "driver crashed" in [r.event for r in records if isinstance(r.event, RobotError)][0].message
    runner.emergency_stop()
    assert runner.snapshot().estop and runner.snapshot().playing is None


def test_hotkeys_are_case_insensitive(rig):
    runner, robot, _, _ = rig
    assert runner.press_hotkey("Q") and robot.performed() == ["greet"]


def test_runner_events_round_trip_through_json(rig):
    import json

    from woz_console.events import EventRecord
    runner, robot, clock, records = rig
    runner.start_stage("memory")
    runner.trigger("give_objects")
    clock.advance(241)
    runner.poll()
    runner.record_outcome("wrong")
    runner.start_loop("spelling_loop")
    runner.stop_loop()
    runner.emergency_stop()
    kinds_seen = {r.event.kind for r in records}
    assert {"timer.started", "timer.due", "outcome", "loop.started", "loop.ended", "estop"} <= kinds_seen
    for r in records:
        back = EventRecord.from_dict(json.loads(json.dumps(r.to_dict())))
        assert back.event == r.event and back.seq == r.seq and back.actor == r.actor
