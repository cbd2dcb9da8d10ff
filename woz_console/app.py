"""The composition root: source thread -> (newest frame) GUI feed + pipeline thread -> recorder; bus -> recorder + GUI; runner -> robot.

The feed the operator sees never waits for the analysis: the source thread publishes every
frame for the GUI at once, and the pipeline takes the newest frame whenever it is free. Frames
it skips are counted and still go to the recorder (colour/depth, no analysis); the boxes drawn
on a frame come from the newest analysis and the feed line says how far behind that is. The
stale-feed E-stop keys on the source, not on the analysis.
"""

from __future__ import annotations

import importlib
import logging
import signal
import threading
import time
import uuid
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

from kinect_io.errors import InputError, SourceError
from kinect_io.frames import RGBDFrame
from kinect_io.source import FrameSource, open_source
from woz_console import __version__
from woz_console.bus import EventBus
from woz_console.events import (CueMark, EventRecord, InitialisationChanged, OperatorNote, SensorStatus,
                                SessionStarted, SessionStopped, StaticPoseDetected, StaticPoseEnded)
from woz_console.perception.types import FrameResult

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AppConfig:
    """Everything `woz-console console` can set. Defaults: synthetic source, loopback only."""

    source: str = "synthetic"
    host: str = "127.0.0.1"
    port: int = 8080
    fast: bool = False  # file sources as fast as possible instead of real time
    loop: bool = False
    sessions_dir: Path = Path("sessions")
    stage_scripts: Path | None = None  # None = the repository's stage_scripts/
    robot: str = "sim"  # "sim" | "external"
    robot_port: int = 8765  # the external adapter's local port
    operator: str = ""
    intrinsics: Path | None = None
    stale_estop_s: float = 1.0  # issue #4: E-stop when the video feed is stale for > 1 s
    gui_fps: float = 30.0  # feed push rate cap (the Kinect's frame rate)
    panels_hz: float = 5.0  # text panels
    history_len: int = 50  # static poses kept for the strip
    stamp_frames: bool = False  # benchmark: frame index painted into the colour feed
    speak: bool = True  # simulated robot speaks through espeak-ng when installed
    send_buffer_bytes: int = 256 * 1024  # per-client websocket send buffer (see gui.observer.limit_send_buffer)
    # Source frames waiting for the pipeline (it analyses the newest, records the rest). When a
    # slow analysis lets more pile up, the oldest go to the recorder straight from the source
    # thread: 8 frames (0.27 s, ~17 MB) bound the memory. A non-realtime source (--fast) waits
    # instead, so every file frame is analysed.
    pending_frames: int = 8
    # The paper's pipeline runs in a child process (woz_console.analysis_process: no GIL shared
    # with the source and feed threads), niced by analysis_nice so the feed gets the CPU first.
    # False = in a thread of this process (as an injected pipeline always is).
    analysis_process: bool = True
    analysis_nice: int = 5


def _optional(module: str, *names: str) -> tuple[Any, ...] | None:
    """Import names from a module another engineer may not have landed yet (None if missing)."""
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and module.startswith(exc.name):
            return None
        raise
    try:
        return tuple(getattr(mod, n) for n in names)
    except AttributeError:
        return None


@dataclass
class _Latest:
    frame: RGBDFrame | None = None  # newest source frame
    frame_wall_s: float | None = None
    frames_seen: int = 0
    times: deque = field(default_factory=lambda: deque(maxlen=60))  # source frame arrivals
    result: FrameResult | None = None  # newest analysis (of an older or the same frame)
    result_wall_s: float | None = None
    frames_analysed: int = 0
    frames_skipped: int = 0
    pipeline_ms: float | None = None
    analysis_times: deque = field(default_factory=lambda: deque(maxlen=30))


def _rate(times: Any) -> float:
    t = list(times)
    return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 0.0


class ConsoleApp:
    """Wires the live system. ``start()`` returns the URL; ``wait()`` blocks; ``stop()`` is idempotent."""

    def __init__(self, config: AppConfig = AppConfig(), *, source: FrameSource | None = None,
                 robot: Any = None, pipeline: Any = None) -> None:
        """``source`` / ``robot`` / ``pipeline`` replace the configured ones (tests, benchmarks)."""
        self.config = config
        self._lock = threading.RLock()  # guards _latest, session state and history
        self._stop = threading.Event()
        self._stopped = False
        self._latest = _Latest()
        self._history: deque = deque(maxlen=config.history_len)
        self._sensor_state = "waiting"
        self._source_ended = False
        self._last_init_state: str | None = None
        self._recorder: Any = None
        self._recorder_unsub: Callable[[], None] | None = None
        self._session: dict[str, Any] = {}
        self._session_note = ""
        self._source_error = ""
        self._threads: list[threading.Thread] = []
        self._pending: deque = deque()  # (frame, t_wall) for the pipeline; guarded by _lock
        self._pending_cv = threading.Condition(self._lock)
        self._source_done = False
        self._gui_wake = threading.Event()  # a new source frame, a new analysis or a page ack
        self._analyse_every_frame = False  # set from the source in start(): a non-realtime replay waits
        self.bus = EventBus()
        self.events: deque[EventRecord] = deque(maxlen=500)  # recent events (tests, diagnostics)
        self.bus.subscribe(self.events.append)

        # --- source ---
        self.source = source if source is not None else self._open_source()

        # --- pipeline (engineer P2) ---
        self.pipeline = pipeline
        self.pipeline_note = ""
        found = _optional("woz_console.perception.pipeline", "Pipeline", "PipelineConfig")
        if pipeline is not None:
            pass
        elif found is None:
            self.pipeline_note = "pipeline not available in this build: frames shown without analysis"
        elif config.analysis_process:
            from woz_console.analysis_process import AnalysisProcess, AnalysisProcessConfig
            self.pipeline = AnalysisProcess(AnalysisProcessConfig(nice=config.analysis_nice))  # spawned in start()
        else:
            Pipeline, PipelineConfig = found
            self.pipeline = Pipeline(PipelineConfig())
        self._analysis = self.pipeline  # closed in stop() even after an error dropped it

        # --- stages, robot, runner (engineer D1) ---
        self.stage_error = ""
        self.stages: list[Any] = []
        self.runner: Any = None
        self.robot_note = ""
        self.robot = robot
        self._build_runner()

        # --- recorder (engineer E) ---
        self._recording = _optional("woz_console.recording", "SessionRecorder", "session_path")
        if self._recording is None:
            self._session_note = "recorder not available in this build"

        # --- skeleton baseline beside the pipeline (issue 7), off until the operator ticks it ---
        self.skeleton: Any = None
        found_sk = _optional("woz_console.skeleton.live", "LiveSkeleton")
        if found_sk is not None:
            self.skeleton = found_sk[0](on_result=self._on_skeleton_result)

        self.gui: Any = None
        self.url = ""

    # ------------------------------------------------------------------ construction
    def _open_source(self) -> FrameSource:
        intrinsics = None
        if self.config.intrinsics is not None:
            from kinect_io.frames import CameraIntrinsics
            intrinsics = CameraIntrinsics.from_file(self.config.intrinsics)
        return open_source(self.config.source, realtime=not self.config.fast, loop=self.config.loop,
                           intrinsics=intrinsics)

    def _build_runner(self) -> None:
        found = _optional("woz_console.stages", "load_stages", "StageRunner", "StageScriptError",
                          "default_stage_dir")
        if found is None:
            self.robot_note = "stage runner not available in this build"
            return
        load_stages, StageRunner, StageScriptError, default_stage_dir = found
        stage_dir = self.config.stage_scripts or default_stage_dir()
        try:
            self.stages = list(load_stages(stage_dir))
        except StageScriptError as exc:
            self.stage_error = str(exc)
            log.error("stage scripts: %s", exc)
            self.stages = []
        if self.robot is None:
            self.robot = self._make_robot()
        if self.robot is None:
            return
        try:
            self.runner = StageRunner(self.stages, self.robot, self.bus)
        except Exception as exc:  # noqa: BLE001 - show the console without a robot rather than not at all
            log.exception("stage runner could not start")
            self.robot_note = f"stage runner could not start: {exc}"[:200]

    def _make_robot(self) -> Any:
        if self.config.robot == "external":
            found = _optional("woz_console.robot", "ExternalRobot")
            if found is None:
                raise InputError("--robot external: the external JSON adapter is not available in this build")
            return found[0](port=self.config.robot_port)
        if self.config.robot != "sim":
            raise InputError(f"--robot {self.config.robot!r}: expected 'sim' or 'external'")
        found = _optional("woz_console.robot", "SimulatedBrian")
        if found is None:
            self.robot_note = "simulated robot not available in this build"
            return None
        return found[0](speech=self.config.speak)

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> str:
        from woz_console.gui.server import ConsoleGui, GuiConfig  # the only viser importer
        from woz_console.gui.view import stage_views

        device_panel = None
        if getattr(self.source, "kind", "") == "device":
            found = _optional("woz_console.gui.device_panel", "add_device_panel")
            if found is not None:
                def device_panel(gui: Any, can_control: Callable[[Any], bool]) -> Any:
                    return found[0](gui, self.source, can_control=can_control)
        self.gui = ConsoleGui(self, stage_views(self.stages), config=GuiConfig(
            host=self.config.host, port=self.config.port, stamp_frames=self.config.stamp_frames,
            send_buffer_bytes=self.config.send_buffer_bytes),
            stage_error=self.stage_error, device_panel=device_panel, skeleton_available=self.skeleton is not None)
        self.gui.on_ack = self._gui_wake.set
        self._analyse_every_frame = not getattr(self.source, "realtime", True)
        if self.runner is not None:
            self.runner.start()
        if self.pipeline is not None and hasattr(self.pipeline, "start"):
            self.pipeline.start()  # the analysis child imports while the page loads
        for target, name in ((self._source_loop, "source"), (self._pipeline_loop, "pipeline"),
                             (self._gui_loop, "gui-push")):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)
        shown_host = "127.0.0.1" if self.config.host in ("0.0.0.0", "") else self.config.host
        self.url = f"http://{shown_host}:{self.gui.port}/"
        self.observer_url = self.gui.observer_url(shown_host)
        return self.url

    def install_signal_handlers(self) -> None:
        """SIGTERM/SIGINT stop the console cleanly (recording closed, source closed)."""
        def handler(signum: int, _frame: Any) -> None:
            log.info("signal %d: shutting down", signum)
            self._stop.set()
        signal.signal(signal.SIGTERM, handler)
        signal.signal(signal.SIGINT, handler)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until stop is requested (signal) or ``timeout``; True if stop was requested."""
        return self._stop.wait(timeout)

    def stop(self) -> None:
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
        self._stop.set()
        try:
            self.source.close()
        except Exception:  # noqa: BLE001
            log.exception("closing the source failed")
        for t in self._threads:
            t.join(timeout=3.0)
        for analysis in {id(x): x for x in (self._analysis, self.pipeline) if x is not None}.values():
            if hasattr(analysis, "close"):
                analysis.close()
        if self._recorder is not None:
            self.stop_session(actor="system", reason="shutdown")
        if self.skeleton is not None:
            self.skeleton.close()
        if self.runner is not None:
            self.runner.close()
        elif self.robot is not None and hasattr(self.robot, "close"):
            self.robot.close()
        if self.gui is not None:
            self.gui.stop()

    # ------------------------------------------------------------------ threads
    def _source_loop(self) -> None:
        """Publish every frame for the GUI at once and hand it to the pipeline (newest wins)."""
        wait_for_pipeline = self._analyse_every_frame
        try:
            for frame in self.source:
                if self._stop.is_set():
                    break
                t_wall = time.time()
                self.bus.set_source_time(frame.t_s)
                evicted = None
                with self._pending_cv:
                    if wait_for_pipeline:  # --fast file replay: analyse every frame, the file can wait
                        while len(self._pending) >= self.config.pending_frames and not self._stop.is_set():
                            self._pending_cv.wait(timeout=0.2)
                    lt = self._latest
                    lt.frame, lt.frame_wall_s = frame, t_wall
                    lt.frames_seen += 1
                    lt.times.append(t_wall)
                    self._pending.append((frame, t_wall))
                    if len(self._pending) > self.config.pending_frames:
                        evicted = self._pending.popleft()
                        if self.pipeline is not None:
                            lt.frames_skipped += 1
                    self._pending_cv.notify_all()
                self._gui_wake.set()
                if evicted is not None:
                    self._record(evicted[0], None)
        except SourceError as exc:
            log.error("source: %s", exc)
            with self._lock:
                self._source_error = str(exc)
        except Exception:  # noqa: BLE001
            log.exception("source thread failed")
        finally:
            with self._pending_cv:
                self._source_done = True
                self._pending_cv.notify_all()

    def _record(self, frame: RGBDFrame, result: FrameResult | None) -> None:
        recorder = self.recorder
        if recorder is not None:
            recorder.log_frame(frame, result)

    def _pipeline_loop(self) -> None:
        """Analyse the newest waiting frame, record it and the ones skipped, publish the result for the GUI."""
        while True:
            with self._pending_cv:
                while not self._pending and not self._source_done and not self._stop.is_set():
                    self._pending_cv.wait(timeout=0.2)
                if self._stop.is_set() or (not self._pending and self._source_done):
                    break
                if self._analyse_every_frame:  # --fast replay: in order, one by one
                    batch = [self._pending.popleft()]
                else:  # live: the newest; the older ones are only recorded
                    batch = list(self._pending)
                    self._pending.clear()
                self._pending_cv.notify_all()  # a waiting --fast source may go on
            *older, (frame, t_wall) = batch
            pipeline = self.pipeline
            for f, _ in older:  # not analysed, still recorded (colour/depth)
                self._record(f, None)
            if pipeline is not None and older:
                with self._lock:
                    self._latest.frames_skipped += len(older)
            result = None
            t0 = time.perf_counter()
            if pipeline is not None:
                try:
                    result = pipeline.process(frame)
                except Exception as exc:  # noqa: BLE001 - keep the feed alive, say why analysis stopped
                    if self._stop.is_set():
                        # Shutting down: the analysis child was closed under this frame.
                        self._record(frame, None)
                        break
                    log.exception("pipeline failed on frame %d", frame.index)
                    self.pipeline_note = f"pipeline error: {exc}"[:200]
                    self.pipeline = None
            ms = (time.perf_counter() - t0) * 1000.0
            if result is not None:
                self._publish_result_events(result)
            if self.skeleton is not None:
                self.skeleton.submit(frame, result)
            self._record(frame, result)
            if result is not None:
                with self._lock:
                    lt = self._latest
                    lt.result, lt.result_wall_s = result, t_wall
                    lt.frames_analysed += 1
                    lt.pipeline_ms = ms
                    lt.analysis_times.append(time.time())
                self._gui_wake.set()
        with self._lock:
            self._source_ended = True
            error = self._source_error
        if not self._stop.is_set():
            self.bus.publish(SensorStatus(state="lost", detail=error or "source ended"), actor="system")
            if error and self.gui is not None:
                self.gui.notify_all("Video source failed", error)

    def _publish_result_events(self, result: FrameResult) -> None:
        if result.init_state != self._last_init_state:
            self._last_init_state = result.init_state
            self.bus.publish(InitialisationChanged(state=result.init_state, detail=result.status), actor="pipeline")
        if result.ended_static_pose is not None:
            p = result.ended_static_pose
            self.bus.publish(StaticPoseEnded(pose_id=p.pose_id, t_end=float(p.t_end or result.t_s)), actor="pipeline")
            with self._lock:
                self._history = deque(
                    [_replace_end(e, p.pose_id, p.t_end) for e in self._history], maxlen=self.config.history_len)
        if result.new_static_pose is not None:
            p = result.new_static_pose
            self.bus.publish(StaticPoseDetected(pose=p.to_json_dict()), actor="pipeline")
            from woz_console.gui.view import StaticPoseEntry
            stage = self._current_stage_id()
            with self._lock:
                self._history.append(StaticPoseEntry(
                    pose_id=p.pose_id, t_start_s=p.t_start, t_detected_s=p.t_detected, t_end_s=p.t_end,
                    level=p.accessibility.level, finer=p.accessibility.finer, stage_id=stage, t_wall_s=time.time()))

    def _gui_loop(self) -> None:
        """Push each new source frame as it comes (at most ~gui_fps), the robot at gui_fps, panels
        at panels_hz; stale-feed watchdog. Woken by the source, the pipeline and page acks."""
        period = 1.0 / self.config.gui_fps
        feed_min_s = 0.75 * period  # frames arrive with jitter: do not drop one that is a little early
        panel_period = 1.0 / self.config.panels_hz
        next_robot = next_panels = 0.0
        last_feed = -1.0
        while not self._stop.is_set():
            now = time.monotonic()
            try:
                self._watchdog()
                if self._gui_wake.is_set() and now - last_feed >= feed_min_s:
                    self._gui_wake.clear()
                    if self.gui.push_frame(self.feed_view()):
                        last_feed = now
                if now >= next_robot:
                    next_robot = now + period
                    self.gui.push_robot(self._robot_view())
                if now >= next_panels:
                    next_panels = now + panel_period
                    self.gui.push_panels(self.snapshot())
            except Exception:  # noqa: BLE001 - the GUI loop must survive a bad frame or a closing client
                log.exception("GUI update failed")
            deadline = min(next_robot, next_panels)
            if self._gui_wake.is_set():  # a frame is waiting for the rate cap: sleep until it may go
                self._stop.wait(max(0.0, min(deadline, last_feed + feed_min_s) - time.monotonic()))
            else:
                self._gui_wake.wait(max(0.0, deadline - time.monotonic()))

    def _watchdog(self) -> None:
        with self._lock:
            last = self._latest.frame_wall_s
            ended = self._source_ended
            state = self._sensor_state
        now = time.time()
        if last is None and not ended:
            return
        stale = ended or (last is not None and now - last > self.config.stale_estop_s)
        if stale and state not in ("stale", "ended"):
            new_state = "ended" if ended and getattr(self.source, "kind", "") == "file" else "stale"
            with self._lock:
                self._sensor_state = new_state
            age = (now - last) if last is not None else float("inf")
            self.bus.publish(SensorStatus(state="stale", detail=f"no frame for {age:.1f} s"), actor="system")
            if self.runner is not None:
                self.runner.emergency_stop("stale_feed", f"video feed stale for {age:.1f} s")
        elif not stale and state != "ok":
            with self._lock:
                self._sensor_state = "ok"
            if state in ("stale", "ended"):
                self.bus.publish(SensorStatus(state="ok", detail="frames again"), actor="system")

    # ------------------------------------------------------------------ snapshot for the GUI
    def _current_stage_id(self) -> str:
        if self.runner is None:
            return ""
        stage = self.runner.current_stage
        return stage.id if stage is not None else ""

    def _analysis_kwargs(self) -> dict[str, Any]:
        lt = self._latest  # caller holds _lock
        return dict(frame=lt.frame, result=lt.result, frame_wall_s=lt.frame_wall_s, frames_seen=lt.frames_seen,
                    result_wall_s=lt.result_wall_s, frames_analysed=lt.frames_analysed,
                    frames_skipped=lt.frames_skipped, analysis_fps=_rate(lt.analysis_times),
                    pipeline_ms=lt.pipeline_ms)

    def feed_view(self) -> Any:
        """What the feed push needs (cheap: taken for every frame)."""
        from woz_console.gui.view import ConsoleView
        with self._lock:
            kwargs = self._analysis_kwargs()
        return ConsoleView(pipeline_available=self.pipeline is not None,
                           skeleton=self.skeleton.view() if self.skeleton is not None else None, **kwargs)

    def _robot_pose(self) -> Any:
        """The simulated robot's current pose for the 3D view (None for other backends)."""
        if self.robot is None or not hasattr(self.robot, "pose"):
            return None
        try:
            return self.robot.pose()
        except Exception:  # noqa: BLE001 - the view must not fail on a robot's pose
            log.debug("robot pose failed", exc_info=True)
            return None

    def _robot_view(self) -> Any:
        from woz_console.gui.view import ConsoleView, RunnerView
        robot_pose = self._robot_pose()
        estop = bool(self.runner.snapshot().estop) if self.runner is not None else False
        return ConsoleView(robot_pose=robot_pose, runner=RunnerView(estop=estop))

    def snapshot(self) -> Any:
        from woz_console.gui.view import ConsoleView, SessionView, runner_view
        with self._lock:
            lt = self._latest
            fps = _rate(lt.times)
            rec = self._recorder
            s = dict(self._session)
            session = SessionView(
                active=bool(s), session_id=s.get("session_id", ""), participant_id=s.get("participant_id", ""),
                condition=s.get("condition", ""), started_wall_s=s.get("t_wall"),
                recording_path=str(rec.path) if rec is not None else "",
                recording_bytes=int(rec.size_bytes) if rec is not None else 0,
                recording_available=self._recording is not None, note=self._session_note)
            view_kwargs = dict(static_history=tuple(self._history), sensor_state=self._sensor_state,
                               source_ended=self._source_ended, **self._analysis_kwargs())
        robot_pose = self._robot_pose()
        return ConsoleView(
            source_kind=getattr(self.source, "kind", ""), source_description=getattr(self.source, "description", ""),
            source_fps=fps, pipeline_available=self.pipeline is not None, pipeline_note=self.pipeline_note,
            runner=runner_view(self.runner, self.robot_note), session=session, stages=self._stage_views(),
            stage_error=self.stage_error, robot_pose=robot_pose,
            skeleton=self.skeleton.view() if self.skeleton is not None else None, **view_kwargs)

    def _stage_views(self) -> tuple:
        if not hasattr(self, "_stage_views_cache"):
            from woz_console.gui.view import stage_views
            self._stage_views_cache = stage_views(self.stages)
        return self._stage_views_cache

    # ------------------------------------------------------------------ controller (operator actions)
    def _need_runner(self) -> Any:
        if self.runner is None:
            raise RuntimeError(self.robot_note or self.stage_error or "no stage runner")
        return self.runner

    @staticmethod
    def _check(result: Any) -> None:
        if result is not None and hasattr(result, "accepted") and not result.accepted:
            raise RuntimeError(result.reason or "refused")

    def trigger(self, behaviour_id: str, *, source: str = "button", actor: str = "operator") -> None:
        self._check(self._need_runner().trigger(behaviour_id, source=source))

    def say(self, text: str, *, actor: str = "operator") -> None:
        self._check(self._need_runner().say(text))

    def start_stage(self, stage_id: str, *, actor: str = "operator") -> None:
        self._need_runner().start_stage(stage_id)

    def emergency_stop(self, reason: str = "operator", *, actor: str = "operator") -> None:
        if self.runner is not None:
            self.runner.emergency_stop(reason)
        elif self.robot is not None:
            self.robot.stop()

    def clear_estop(self, *, actor: str = "operator") -> None:
        if self.runner is not None:
            self.runner.clear_estop()

    def loop_start(self, loop_id: str, *, actor: str = "operator") -> None:
        self._check(self._need_runner().start_loop(loop_id))

    def loop_stop(self, *, actor: str = "operator") -> None:
        self._need_runner().stop_loop()

    def loop_toggle(self, loop_id: str, *, actor: str = "operator") -> None:
        snap = self._need_runner().snapshot()
        if snap.loop is not None and snap.loop.running and snap.loop.loop_id == loop_id:
            self.runner.stop_loop()
        else:
            self.loop_start(loop_id, actor=actor)

    def record_outcome(self, outcome: str, stage_id: str, *, actor: str = "operator") -> None:
        self._check(self._need_runner().record_outcome(outcome, stage_id))

    def set_skeleton(self, on: bool) -> str:
        """Switch the skeleton baseline; returns "" or why it cannot run."""
        if self.skeleton is None:
            return "the skeleton baseline is not available in this build"
        return self.skeleton.set_enabled(on)

    def _on_skeleton_result(self, frame: Any, result: Any, pose_id: int | None) -> None:
        recorder = self.recorder
        if recorder is not None and hasattr(recorder, "log_skeleton"):
            try:
                # SessionRecorder.log_skeleton takes plain joints / bones / level (no skeleton import).
                from woz_console.skeleton.overlay import BONES
                sk, acc = result.skeleton, result.accessibility
                recorder.log_skeleton(frame, dict(sk.joints) if sk is not None else {}, BONES, acc.level, acc.finer,
                                      pose_id=pose_id, reason=acc.reason)
            except Exception:  # noqa: BLE001 - the comparison must never break the session recording
                log.exception("recording the skeleton baseline failed")

    def add_note(self, text: str, *, actor: str = "operator") -> None:
        self.bus.publish(OperatorNote(text=text), actor="operator")

    def add_cue(self, cue: str, *, actor: str = "operator") -> None:
        self.bus.publish(CueMark(cue=cue), actor="operator")

    def reinitialise(self, *, actor: str = "operator") -> None:
        if self.pipeline is None:
            raise RuntimeError(self.pipeline_note or "no pipeline")
        self.pipeline.request_reinitialise()
        self.bus.publish(InitialisationChanged(state="requested", detail="operator"), actor="operator")

    def start_session(self, participant_id: str, condition: str = "", *, actor: str = "operator") -> None:
        """Start a session: recording starts with it (when the recorder is available)."""
        with self._lock:
            if self._session:
                raise RuntimeError("a session is already running; stop it first")
            t_wall = time.time()
            session_id = str(uuid.uuid4())
            meta = SessionStarted(
                session_id=session_id, participant_id=participant_id, condition=condition,
                operator=self.config.operator, software_version=__version__,
                source=getattr(self.source, "description", "") or self.config.source,
                config={k: str(v) for k, v in asdict(self.config).items()},
                stage_script_hashes=_stage_hashes(self.stages))
            recorder = None
            if self._recording is not None:
                SessionRecorder, session_path = self._recording
                path = session_path(self.config.sessions_dir, participant_id, t_wall)
                recorder = SessionRecorder(path, meta=meta, intrinsics=self.source.intrinsics)
                self._recorder = recorder
                self._recorder_unsub = self.bus.subscribe(recorder.log_event)
                self._session_note = ""
            self._session = {"session_id": session_id, "participant_id": participant_id,
                             "condition": condition, "t_wall": t_wall}
        self.bus.publish(meta, actor="operator")
        # Stage markers: the stage that is current when the session starts is marked too.
        if self.runner is not None and self.runner.current_stage is not None:
            from woz_console.events import StageStarted
            self.bus.publish(StageStarted(stage_id=self.runner.current_stage.id), actor="system")

    def stop_session(self, *, actor: str = "operator", reason: str = "operator") -> None:
        with self._lock:
            if not self._session:
                return
            session_id = self._session["session_id"]
        self.bus.publish(SessionStopped(session_id=session_id, reason=reason), actor="operator")
        with self._lock:
            recorder, unsub = self._recorder, self._recorder_unsub
            self._recorder, self._recorder_unsub = None, None
            self._session = {}
            if recorder is not None:
                self._session_note = f"last: {recorder.path}"
        if unsub is not None:
            unsub()
        if recorder is not None:
            # Frames still waiting for the analysis were seen during the session: record them
            # (colour/depth) before the file is finished; the pipeline, finding no recorder
            # now, will not record them twice.
            with self._pending_cv:
                waiting = [f for f, _ in self._pending]
            for f in waiting:
                recorder.log_frame(f, None, block=True)
            recorder.close()

    @property
    def recorder(self) -> Any:
        with self._lock:
            return self._recorder


def _replace_end(entry: Any, pose_id: int, t_end: float | None) -> Any:
    from dataclasses import replace
    return replace(entry, t_end_s=t_end) if entry.pose_id == pose_id and entry.t_end_s is None else entry


def _stage_hashes(stages: list[Any]) -> dict[str, str]:
    import hashlib
    out = {}
    for s in stages:
        path = getattr(s, "source_path", "")
        if path and Path(path).is_file():
            out[s.id] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return out
