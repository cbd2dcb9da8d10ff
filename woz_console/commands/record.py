"""`woz-console record SOURCE --out SESSION.rrd`: source -> pipeline -> recorder, no browser."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import logging
import signal
import sys
import threading
import time
import uuid
from pathlib import Path

import woz_console
from kinect_io.errors import InputError
from kinect_io.frames import CameraIntrinsics
from kinect_io.source import open_source
from woz_console.bus import EventBus
from woz_console.events import InitialisationChanged, SessionStarted, SessionStopped

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", help="synthetic[:SCENARIO], tum:DIR, fakenect:DIR, kinect, rrd:FILE or a directory")
    parser.add_argument("--out", required=True, type=Path, help="the recording to write (SESSION.rrd; "
                        "its JSONL event log is written beside it)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S seconds of source time (default: until the source ends or Ctrl-C)")
    parser.add_argument("--participant", default="anonymous", metavar="ID", help="participant id")
    parser.add_argument("--condition", default="", help="study condition")
    parser.add_argument("--operator", default="", help="operator name")
    parser.add_argument("--fast", action="store_true", help="read file sources as fast as possible (not real time)")
    parser.add_argument("--intrinsics", type=Path, default=None, metavar="FILE",
                        help="camera intrinsics JSON/TOML overriding the source's")
    parser.add_argument("--pipeline-config", type=Path, default=None, metavar="FILE",
                        help="pipeline settings TOML (e.g. to replay an rrd: recording with other settings)")
    parser.add_argument("--no-analysis", action="store_true", help="record frames without running the pipeline")


def load_pipeline(config_path: Path | None = None):
    """The pipeline if it is in this build, else None (frames are then logged without analysis)."""
    try:
        mod = importlib.import_module("woz_console.perception.pipeline")
    except ModuleNotFoundError as exc:
        if exc.name and "woz_console.perception.pipeline".startswith(exc.name):
            return None
        raise
    config = mod.PipelineConfig.from_toml(config_path) if config_path else mod.PipelineConfig()
    return mod.Pipeline(config)


def _config_dict(pipeline) -> dict:
    """The pipeline's full settings, for the recording's metadata (replays can then be compared)."""
    config = getattr(pipeline, "config", None)
    if config is None or not dataclasses.is_dataclass(config):
        return {}
    return json.loads(json.dumps(dataclasses.asdict(config), default=str))


class StopFlag:
    """Set by SIGINT/SIGTERM so the main loop ends and the recording gets its footer."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.reason = ""

    def __call__(self, signum, _frame) -> None:
        self.reason = signal.Signals(signum).name
        self.event.set()

    def install(self) -> dict:
        previous = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, self)
        return previous


def run(args: argparse.Namespace) -> int:
    from woz_console.recording.recorder import SessionRecorder  # rerun loads only when recording

    intrinsics = CameraIntrinsics.from_file(args.intrinsics) if args.intrinsics else None
    if args.duration is not None and args.duration <= 0:
        raise InputError(f"--duration must be > 0 seconds, got {args.duration}")
    out = Path(args.out)
    if out.suffix != ".rrd":
        raise InputError(f"--out {out}: the recording must be a .rrd file")
    if out.exists():
        raise InputError(f"--out {out}: already exists; choose another name (recordings are never overwritten)")
    source = open_source(args.source, realtime=not args.fast, intrinsics=intrinsics)
    pipeline = None if args.no_analysis else load_pipeline(args.pipeline_config)
    if pipeline is None and not args.no_analysis:
        print("woz-console record: the pipeline (woz_console.perception.pipeline) is not in this build: "
              "logging frames without analysis", file=sys.stderr)
    meta = SessionStarted(session_id=uuid.uuid4().hex, participant_id=args.participant,
                          condition=args.condition, operator=args.operator,
                          software_version=woz_console.__version__, source=args.source,
                          config={"command": "record", "fast": bool(args.fast),
                                  "analysis": pipeline is not None, "duration_s": args.duration,
                                  "pipeline_config": str(args.pipeline_config or ""),
                                  "pipeline": _config_dict(pipeline)})
    stop = StopFlag()
    previous = stop.install()
    bus = EventBus()
    frames = 0
    reason = "end of source"
    t0 = time.monotonic()
    try:
        with source, SessionRecorder(out, meta=meta, intrinsics=intrinsics or source.intrinsics) as recorder:
            bus.subscribe(recorder.log_event)
            print(f"recording {args.source} -> {out} (events: {recorder.events_path})", file=sys.stderr, flush=True)
            block = bool(args.fast) or not source.is_live
            t_first = None
            init_state = None
            for frame in source:
                if stop.event.is_set():
                    reason = f"signal {stop.reason}"
                    break
                if t_first is None:
                    t_first = frame.t_s
                if args.duration is not None and frame.t_s - t_first >= args.duration:
                    reason = "duration"
                    break
                bus.set_source_time(frame.t_s)
                result = pipeline.process(frame) if pipeline is not None else None
                if result is not None and result.init_state != init_state:
                    init_state = result.init_state
                    bus.publish(InitialisationChanged(state=init_state, detail=result.status), actor="pipeline")
                # Not live, or --fast: nobody is waiting for the next frame, so never drop one.
                recorder.log_frame(frame, result, block=block)
                frames += 1
            else:
                if stop.event.is_set():
                    reason = f"signal {stop.reason}"
            bus.publish(SessionStopped(session_id=meta.session_id, reason=reason))
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    wall = time.monotonic() - t0
    size_mb = recorder.size_bytes / 1e6
    span = max(frames / max(source.nominal_fps, 1e-6), 1e-6)
    print(f"recorded {frames} frames ({recorder.frames_dropped} dropped, {recorder.depth_logged} with depth), "
          f"{recorder.events_logged} events, {size_mb:.1f} MB = {size_mb / span:.2f} MB/s of "
          f"{source.nominal_fps:g} fps input, in {wall:.1f} s; stopped: {reason}", file=sys.stderr)
    return 0
