"""SessionRecorder: every processed frame, static pose and session event to a crash-safe rerun .rrd (+ JSONL)."""

from __future__ import annotations

import json
import logging
import os
import queue
import re
import threading
import time
import uuid
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Mapping, Sequence

import cv2
import numpy as np
import rerun as rr

from kinect_io.body import PART_COLORS_RGB, PART_LABELS, PartLabel
from kinect_io.errors import InputError
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from woz_console.events import (EventRecord, SessionStarted, StaticPoseDetected, StaticPoseEnded)
from woz_console.perception.types import FrameResult, StaticPose
from woz_console.recording import entities as E
from woz_console.recording.blueprint import SegmentBlueprints, release_orphaned_streams
from woz_console.recording.eventlog import EventLog, events_path_for
from woz_console.recording.reader import segment_path, segment_paths

log = logging.getLogger(__name__)

# The paper's study order (Section III); stage_id -> number on the nisa/stage series.
STUDY_STAGES = ("introduction", "instruction", "memory", "repetitive")


@dataclass(frozen=True)
class RecorderConfig:
    """What is logged how often. The defaults keep a 30 fps session under 3 MB/s on disk
    (measured by scripts/bench.py --only recording; see docs/conventions.md).

    jpeg_quality: colour JPEG quality, every logged frame.
    depth_every_n: depth (16-bit PNG, millimetres) every Nth source frame, plus every frame on
        which a static pose is detected or ends (the "static-pose checks").
    labels_every_n: the part-label SegmentationImage every Nth frame (with depth).
    points_every_n / max_points: the downsampled person point cloud.
    queue_frames: frames waiting for the logging thread; when full, new frames are dropped
        (counted) — events never are.
    flush_interval_s / batch_flush_tick_s: the logging thread flushes rerun (blocking, to disk)
        once this much wall time has passed since its last flush, and rerun's batcher flushes on
        its own after the tick when frames stop coming. A kill -9 loses the frames since the last
        flush plus those still queued: <= 0.5 s + a few frames (the crash test allows 1 s). On a
        time budget rather than every N frames: each flush writes one chunk per entity, and
        rerun keeps an index record (~1.3 KB) per chunk in memory until the file is finished.
        Events and static poses are flushed one by one, before their call returns.
    segment_s: a long session is written as several files (segments) so that index is released:
        after this long — of source time or of wall time, whichever comes first — the current
        file is finished (footer written) and the next one started: X.rrd, X.part002.rrd, ...,
        one rerun recording (same recording id; reader.segment_paths). 120 s keeps the index
        under ~3 MB at 30 fps (measured: scripts/bench.py --only recording).
    png_compression: OpenCV PNG level for depth (1 = fastest; 3+ saves ~2 % for 30 % more time).
    """

    jpeg_quality: int = 80
    depth_every_n: int = 15
    labels_every_n: int = 15
    points_every_n: int = 3
    max_points: int = 1500
    queue_frames: int = 12
    flush_interval_s: float = 0.5
    batch_flush_tick_s: float = 0.5
    segment_s: float = 120.0
    png_compression: int = 1

    def __post_init__(self) -> None:
        for name in ("depth_every_n", "labels_every_n", "points_every_n", "queue_frames"):
            if int(getattr(self, name)) < 1:
                raise InputError(f"recorder config: {name} must be >= 1")
        for name in ("flush_interval_s", "batch_flush_tick_s", "segment_s"):
            if not float(getattr(self, name)) > 0:
                raise InputError(f"recorder config: {name} must be > 0 seconds")
        if not 1 <= int(self.jpeg_quality) <= 100:
            raise InputError("recorder config: jpeg_quality must be 1..100")


def session_path(sessions_dir: str | Path, participant_id: str, t_wall: float) -> Path:
    """``SESSIONS/<participant>_<UTC yyyymmddThhmmssZ>/session.rrd`` (events.jsonl beside it).

    The folder is named by participant and start time; a clash (same second) gets ``-2``,
    ``-3``... The folder is not created here (the recorder does).
    """
    safe = re.sub(r"[^A-Za-z0-9_-]+", "_", participant_id.strip()).strip("_") or "anonymous"
    stamp = datetime.fromtimestamp(t_wall, tz=timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    base = Path(sessions_dir) / f"{safe}_{stamp}"
    folder, n = base, 1
    while folder.exists():
        n += 1
        folder = base.with_name(f"{base.name}-{n}")
    return folder / "session.rrd"


class SessionRecorder:
    """Writes one session to ``path`` (.rrd; later segments beside it) and its JSONL event log.

    Frames are logged on a worker thread (``log_frame`` only enqueues); events and static
    poses are written synchronously — JSONL fsynced, then rerun flushed — before the call
    returns, so they survive a crash. Every ``config.segment_s`` the worker finishes the
    current file and continues in the next segment (``paths``), so rerun's per-file chunk
    index does not grow with the session. Thread-safe. Use as a context manager or call close().

    Args:
        path: the .rrd file, or a folder (then ``folder/session.rrd``). Neither it nor any
            segment of it may exist yet.
        meta: the session's metadata (logged as static data and as the first event).
        intrinsics: the camera's intrinsics (static Pinhole + metadata).
    """

    def __init__(self, path: str | Path, *, meta: SessionStarted, intrinsics: CameraIntrinsics,
                 config: RecorderConfig = RecorderConfig(), t_wall_s: float | None = None) -> None:
        path = Path(path)
        if path.suffix != ".rrd":
            path = path / "session.rrd"
        existing = [p for p in segment_paths(path) if p.exists()]
        if existing:
            raise InputError(f"{existing[0]}: already exists; choose another output (a recording is never overwritten)")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{path.parent}: cannot create the recording folder ({exc.strerror})") from None
        self.path = path
        self.events_path = events_path_for(path)
        self.config = config
        self.meta = meta
        self.intrinsics = intrinsics
        self.recording_id = meta.session_id or str(uuid.uuid4())
        self.frames_logged = 0
        self.frames_dropped = 0
        self.depth_logged = 0
        self.events_logged = 0
        self._t_wall_start = time.time() if t_wall_s is None else t_wall_s
        self._t_mono_start = time.monotonic()
        self._event_lock = threading.RLock()
        self._seen: set[tuple[str, object]] = set()
        self._last_frame: tuple[int, float] | None = None
        self._stage_index = 0
        self._last_status = ""
        self._timing_keys: tuple[str, ...] | None = None
        self._closed = False
        self.paths: list[Path] = [path]  # the segments written so far, in order
        self.segment_switch_max_ms = 0.0  # longest finish-and-start of a segment (the worker waits)
        self._segment_t0_wall = time.monotonic()
        self._segment_t0_source: float | None = None

        # Not LOW_LATENCY (8 ms ticks): that makes a chunk of nearly every log call, and the .rrd
        # footer's manifest keeps a record per chunk in memory — ~15 KB a frame, 0.5 GB per
        # 10 minutes (measured). Chunks of flush_interval_s of rows instead, an explicit flush
        # after every event / static pose (crash safety does not depend on the tick), and a new
        # segment file every segment_s so the manifest is released (_start_segment).
        self._rec = rr.RecordingStream(E.APPLICATION_ID, recording_id=self.recording_id,
                                       batcher_config=rr.ChunkBatcherConfig(
                                           flush_tick=config.batch_flush_tick_s,
                                           flush_num_bytes=8 * 1024 * 1024))
        # One blueprint stream for every segment: rerun's save(default_blueprint=...) leaks a
        # stream (2 threads, ~0.8 MB) per call — per segment (blueprint.SegmentBlueprints).
        self._blueprints = SegmentBlueprints(E.APPLICATION_ID)
        self._blueprints.save(self._rec, str(path))
        self._events = EventLog(self.events_path)
        self._log_static()
        self.log_event(EventRecord(meta, self._t_wall_start, None, 0, "system"))

        self._queue: queue.Queue = queue.Queue(maxsize=config.queue_frames)
        self._worker = threading.Thread(target=self._run_worker, name="rerun-recorder", daemon=True)
        self._worker.start()

    # ------------------------------------------------------------------ public API
    @property
    def size_bytes(self) -> int:
        """Bytes on disk so far, all segments."""
        total = 0
        for p in list(self.paths):
            try:
                total += os.path.getsize(p)
            except OSError:
                pass
        return total

    def log_frame(self, frame: RGBDFrame, result: FrameResult | None, *, block: bool = False) -> None:
        """Record one processed frame (``result`` None = no analysis, colour/depth only).

        Static-pose events in ``result`` are written now (never dropped); the images and
        annotations go to the logging thread, and are dropped (counted) if it is behind —
        unless ``block`` (batch work from files: wait rather than lose frames).
        """
        if self._closed:
            return
        self._last_frame = (int(frame.index), float(frame.t_s))
        pose_check = False
        if result is not None:
            if result.ended_static_pose is not None:
                self._log_pose_ended(result.ended_static_pose, frame)
                pose_check = True
            if result.new_static_pose is not None:
                self._log_pose_detected(result.new_static_pose, frame)
                pose_check = True
        item = (frame, result, pose_check, time.time())
        try:
            if block:
                self._queue.put(item)
            elif pose_check:  # the frame a pose was classified on: worth waiting for
                self._queue.put(item, timeout=1.0)
            else:
                self._queue.put_nowait(item)
        except queue.Full:
            self.frames_dropped += 1

    def log_event(self, record: EventRecord) -> None:
        """Record one session event: JSONL (fsynced) first, then rerun (flushed)."""
        with self._event_lock:
            if self._closed:
                log.warning("event %s after the recorder closed: not recorded", record.event.kind)
                return
            key = _dedupe_key(record)
            if key is not None:
                if key in self._seen:
                    return  # e.g. a pose the recorder already took from the FrameResult
                self._seen.add(key)
            self._events.append(record)
            self._log_event_rrd(record)
            self.events_logged += 1

    def log_skeleton(self, frame: RGBDFrame, joints_cam_m: Mapping[str, np.ndarray],
                     bones: Sequence[tuple[str, str]], level: str, finer: int | None, *,
                     pose_id: int | None = None, reason: str = "") -> None:
        """Log the skeleton baseline for ``frame`` (paper III-C comparison): joints (camera
        frame, metres) in 3D and projected, its level/finer (only when known), and — with
        ``pose_id`` — its level at one of our static poses. Small; logged on the caller's thread."""
        with self._event_lock:
            if self._closed:
                return
            rec = self._rec
            rec.reset_time()
            rec.set_time(E.TL_FRAME, sequence=int(frame.index))
            rec.set_time(E.TL_SOURCE, duration=float(frame.t_s))
            rec.set_time(E.TL_WALL, timestamp=time.time())
            names = [n for n, p in joints_cam_m.items() if p is not None and np.all(np.isfinite(p)) and p[2] > 0]
            if names:
                xyz = np.array([joints_cam_m[n] for n in names], np.float64).reshape(-1, 3)
                uv = frame.intrinsics.project(xyz)
                pos = {n: i for i, n in enumerate(names)}
                segs = [(pos[a], pos[b]) for a, b in bones if a in pos and b in pos]
                color = [[255, 200, 0]]
                rec.log(E.SKELETON_2D, rr.Points2D(uv.astype(np.float32), labels=names, colors=color, radii=3.0),
                        rr.LineStrips2D([uv[[i, j]].astype(np.float32) for i, j in segs], colors=color))
                rec.log(E.SKELETON_JOINTS, rr.Points3D(xyz.astype(np.float32), labels=names, colors=color, radii=0.02),
                        rr.LineStrips3D([xyz[[i, j]].astype(np.float32) for i, j in segs], colors=color))
            else:
                rec.log(E.SKELETON_2D, rr.Clear(recursive=False))
                rec.log(E.SKELETON_JOINTS, rr.Clear(recursive=False))
            if level in E.LEVEL_VALUE:
                rec.log(E.SKELETON_LEVEL, rr.Scalars(float(E.LEVEL_VALUE[level])))
                if finer is not None:
                    rec.log(E.SKELETON_FINER, rr.Scalars(float(finer)))
            elif reason:
                rec.log(E.SKELETON_STATUS, rr.TextLog(f"skeleton level {level}: {reason}", level="INFO"))
            if pose_id is not None:
                rec.log(E.SKELETON_POSES, rr.TextLog(f"skeleton at static pose {pose_id}: level {level} finer {finer}"),
                        rr.AnyValues(pose_id=int(pose_id), level=str(level), finer=-1 if finer is None else int(finer),
                                     reason=reason))
                rec.flush()

    def close(self) -> None:
        """Finish the recording: drain the frame queue, write a summary and the file footer."""
        with self._event_lock:
            if self._closed:
                return
            self._closed = True
        self._queue.put(None)
        self._worker.join(timeout=30.0)
        summary = {"frames_logged": self.frames_logged, "frames_dropped": self.frames_dropped,
                   "depth_frames": self.depth_logged, "events": self.events_logged,
                   "segments": [p.name for p in self.paths], "clean_close": True, "t_wall_end_s": time.time(),
                   "duration_monotonic_s": time.monotonic() - self._t_mono_start}
        with self._event_lock:
            self._rec.log(E.RECORDER_SUMMARY, rr.AnyValues(summary_json=json.dumps(summary)), static=True)
            self._rec.flush()
            self._rec.disconnect()
            # Drop every reference to the native streams so rerun can end their threads and free
            # them: otherwise each finished session keeps ~1 MB and 4 threads for the life of
            # the console (measured, rerun 0.41.0). Late callers get a stream that does nothing.
            self._rec = _ClosedStream()
            self._blueprints.close()
        release_orphaned_streams()
        self._events.close()

    def __enter__(self) -> "SessionRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ static data
    def _log_static(self) -> None:
        rec, intr, meta = self._rec, self.intrinsics, self.meta
        session = {
            "meta_version": E.RECORDING_FORMAT_VERSION,
            "recording_id": self.recording_id,
            "session_id": meta.session_id, "participant_id": meta.participant_id,
            "condition": meta.condition, "operator": meta.operator,
            "software_version": meta.software_version, "source": meta.source,
            "config": dict(meta.config), "stage_script_hashes": dict(meta.stage_script_hashes),
            "intrinsics": intr.to_dict(), "recorder": asdict(self.config),
            "t_wall_start_s": self._t_wall_start, "t_monotonic_start_s": self._t_mono_start,
            "timelines": {"frame": "source frame index", "source_time": "source clock t_s as a duration",
                          "wall_time": "Unix time"},
        }
        rec.log(E.SESSION, rr.AnyValues(
            session_json=json.dumps(session, default=_json_default),
            participant_id=meta.participant_id, condition=meta.condition, operator=meta.operator,
            software_version=meta.software_version, meta_version=E.RECORDING_FORMAT_VERSION),
            static=True)
        rec.log(E.WORLD, rr.ViewCoordinates.RDF, static=True)  # camera frame: x right, y down, z fwd
        rec.log(E.WORLD, rr.AnnotationContext(_annotation_context()), static=True)
        rec.log(E.CAMERA, rr.Pinhole(focal_length=[intr.fx, intr.fy], principal_point=[intr.cx, intr.cy],
                                     width=intr.width, height=intr.height, image_plane_distance=0.5),
                static=True)
        for part in (E.LEVEL, E.FINER):
            rec.log(part, rr.SeriesPoints(markers="circle", marker_sizes=4.0), static=True)
        rec.log(E.STAGE_INDEX, rr.SeriesLines(widths=1.0, colors=[[150, 150, 150]]), static=True)
        if self._timing_keys is not None:  # a later segment: its series names too
            rec.log(E.TIMINGS, rr.SeriesLines(names=list(self._timing_keys)), static=True)
        rec.flush()

    def _start_segment(self) -> None:
        """Finish the current file and continue the same recording in the next segment file.

        ``save`` to a new path swaps rerun's file sink on the same stream: the old file gets its
        footer and its chunk index is freed (measured: RSS drops back), the recording id, the
        batcher and the time state carry on. Each segment repeats the static data, so one
        segment alone still opens with the camera, colours and session metadata. Under the
        event lock: an event is in exactly one file, and flushed there before its call returns.
        """
        t0 = time.perf_counter()
        with self._event_lock:
            nxt = segment_path(self.path, len(self.paths) + 1)
            if nxt.exists():  # never overwrite: keep writing the current segment instead
                log.error("%s: already exists; the recording continues in %s", nxt, self.paths[-1])
                self._segment_t0_wall = time.monotonic()
                return
            self._rec.flush()
            self._blueprints.save(self._rec, str(nxt))
            self.paths.append(nxt)
            self._log_static()
            self._segment_t0_wall = time.monotonic()
        self.segment_switch_max_ms = max(self.segment_switch_max_ms, (time.perf_counter() - t0) * 1e3)

    def _segment_due(self, t_s: float) -> bool:
        """A frame at source time ``t_s`` starts a new segment (after segment_s of either clock)."""
        if self._segment_t0_source is None or t_s < self._segment_t0_source:  # first frame / clock reset
            self._segment_t0_source = t_s
        seg = self.config.segment_s
        if t_s - self._segment_t0_source >= seg or time.monotonic() - self._segment_t0_wall >= seg:
            self._segment_t0_source = t_s
            return True
        return False

    # ------------------------------------------------------------------ events and poses
    def _set_event_time(self, t_source_s: float | None, t_wall_s: float) -> None:
        self._rec.reset_time()
        if self._last_frame is not None:
            self._rec.set_time(E.TL_FRAME, sequence=self._last_frame[0])
        if t_source_s is not None:
            self._rec.set_time(E.TL_SOURCE, duration=float(t_source_s))
        self._rec.set_time(E.TL_WALL, timestamp=float(t_wall_s))

    def _log_event_rrd(self, record: EventRecord) -> None:
        d = record.to_dict()
        kind = record.event.kind
        self._set_event_time(record.t_source_s, record.t_wall_s)
        self._rec.log(E.event_entity(kind),
                      rr.TextLog(_event_text(d), level=_event_level(kind)),
                      rr.AnyValues(kind=kind, seq=record.seq, actor=record.actor,
                                   record_json=json.dumps(d, default=_json_default)))
        if kind in ("stage.started", "stage.ended"):
            stage = str(d["data"].get("stage_id", ""))
            new = 0 if kind == "stage.ended" else (STUDY_STAGES.index(stage) + 1 if stage in STUDY_STAGES else 5)
            # old then new value at the same instant: a step in the time series, no per-frame rows
            self._rec.log(E.STAGE_INDEX, rr.Scalars(float(self._stage_index)))
            self._rec.log(E.STAGE_INDEX, rr.Scalars(float(new)))
            self._stage_index = new
        self._rec.flush()  # on disk before we return (~0.2 ms): a crash loses no event

    def _log_pose_detected(self, pose: StaticPose, frame: RGBDFrame) -> None:
        record = EventRecord(StaticPoseDetected(pose=pose.to_json_dict()), time.time(),
                             float(frame.t_s), 0, "pipeline")
        with self._event_lock:
            self.log_event(record)
            self._log_ellipsoids(pose)
            self._rec.flush()

    def _log_pose_ended(self, pose: StaticPose, frame: RGBDFrame) -> None:
        t_end = float(pose.t_end if pose.t_end is not None else frame.t_s)
        record = EventRecord(StaticPoseEnded(pose_id=pose.pose_id, t_end=t_end), time.time(),
                             float(frame.t_s), 0, "pipeline")
        with self._event_lock:
            self.log_event(record)
            self._rec.log(E.ELLIPSOIDS, rr.Clear(recursive=False))
            self._rec.flush()

    def _log_ellipsoids(self, pose: StaticPose) -> None:
        names = list(pose.model.parts)
        if not names:
            return
        parts = [pose.model.parts[n] for n in names]
        colors = [(120, 170, 255) if e.estimated else PART_COLORS_RGB.get(n, (200, 200, 200))
                  for n, e in zip(names, parts)]
        labels = [f"{n} (estimated)" if e.estimated else n for n, e in zip(names, parts)]
        self._rec.log(E.ELLIPSOIDS, rr.Ellipsoids3D(
            centers=np.array([e.center_m for e in parts], np.float32),
            half_sizes=np.array([e.radii_m for e in parts], np.float32),
            quaternions=np.array([rotation_to_xyzw(e.R) for e in parts], np.float32),
            colors=np.array(colors, np.uint8), labels=labels, fill_mode="solid"))

    # ------------------------------------------------------------------ frames (worker thread)
    def _run_worker(self) -> None:
        last_flush = time.monotonic()
        while True:
            item = self._queue.get()
            if item is None:
                return
            try:
                if self._segment_due(float(item[0].t_s)):
                    self._start_segment()
                    last_flush = time.monotonic()
                self._log_frame_now(*item)
                self.frames_logged += 1
                now = time.monotonic()
                if now - last_flush >= self.config.flush_interval_s:
                    # Backpressure + crash safety: rerun's writer buffers without limit, so a busy
                    # CPU grows memory; a blocking flush on a time budget bounds that backlog (a
                    # slow disk then fills *our* bounded queue, which drops frames, counted) and
                    # puts those frames on disk.
                    self._rec.flush()
                    last_flush = now
            except Exception:  # noqa: BLE001 - one bad frame must not end the recording
                log.exception("recorder: could not log frame")

    def _log_frame_now(self, frame: RGBDFrame, result: FrameResult | None, pose_check: bool,
                       t_wall_s: float) -> None:
        rec, cfg = self._rec, self.config
        rec.set_time(E.TL_FRAME, sequence=int(frame.index))
        rec.set_time(E.TL_SOURCE, duration=float(frame.t_s))
        rec.set_time(E.TL_WALL, timestamp=t_wall_s)
        rec.log(E.RGB, rr.EncodedImage(contents=encode_jpeg(frame.rgb, cfg.jpeg_quality),
                                       media_type="image/jpeg"))
        if pose_check or frame.index % cfg.depth_every_n == 0:
            rec.log(E.DEPTH, rr.EncodedDepthImage(encode_depth_png(frame.depth_m, cfg.png_compression),
                                                  media_type="image/png", meter=1000.0))
            self.depth_logged += 1
        if result is None:
            return
        self._log_analysis(frame, result, pose_check)

    def _log_analysis(self, frame: RGBDFrame, result: FrameResult, pose_check: bool) -> None:
        rec, cfg = self._rec, self.config
        fg = result.foreground
        if fg.found and fg.mask is not None and fg.mask.any():
            x, y, w, h = cv2.boundingRect(fg.mask.astype(np.uint8))
            rec.log(E.FOREGROUND_BOX, rr.Boxes2D(array=[[x, y, w, h]], array_format=rr.Box2DFormat.XYWH,
                                                 labels=["person"], colors=[[255, 255, 255]]))
        else:
            rec.log(E.FOREGROUND_BOX, rr.Clear(recursive=False))
        parts = result.parts
        names = [n for n, b in (parts.boxes.items() if parts is not None else []) if b is not None]
        if names:
            boxes = np.array([parts.boxes[n].to_list() for n in names], np.float32)
            rec.log(E.PART_BOXES, rr.Boxes2D(array=boxes, array_format=rr.Box2DFormat.XYXY,
                                             class_ids=[int(PART_LABELS[n]) for n in names],
                                             labels=names, show_labels=True))
        else:
            rec.log(E.PART_BOXES, rr.Clear(recursive=False))
        skin = parts.skin if parts is not None else None
        if skin is not None and skin.regions:
            rec.log(E.SKIN, rr.Boxes2D(array=np.array([r.box.to_list() for r in skin.regions], np.float32),
                                       array_format=rr.Box2DFormat.XYXY,
                                       labels=[r.case for r in skin.regions],
                                       colors=[[255, 200, 0]] * len(skin.regions)))
        else:
            rec.log(E.SKIN, rr.Clear(recursive=False))
        if parts is not None and (pose_check or frame.index % cfg.labels_every_n == 0):
            rec.log(E.PART_LABELS, rr.SegmentationImage(parts.labels, opacity=0.5))
        if frame.index % cfg.points_every_n == 0 or pose_check:
            pts, lab = downsample_points(result.points_cam_m, result.points_part, cfg.max_points)
            rec.log(E.POINTS, rr.Points3D(pts, class_ids=lab, radii=0.006))
        rec.log(E.HELD, rr.Scalars(float(result.held_s)))
        pose = result.static_pose or result.new_static_pose
        if pose is not None and pose.accessibility.known:
            rec.log(E.LEVEL, rr.Scalars(float(E.LEVEL_VALUE[pose.accessibility.level])))
            if pose.accessibility.finer is not None:
                rec.log(E.FINER, rr.Scalars(float(pose.accessibility.finer)))
        if result.timings_ms:
            # one entity for all steps: each entity costs a chunk per flush (memory, see __init__)
            if self._timing_keys is None:
                self._timing_keys = tuple(sorted(result.timings_ms))
                rec.log(E.TIMINGS, rr.SeriesLines(names=list(self._timing_keys)), static=True)
            rec.log(E.TIMINGS, rr.Scalars([float(result.timings_ms.get(k, float("nan")))
                                           for k in self._timing_keys]))
        if result.status != self._last_status:
            self._last_status = result.status
            rec.log(E.STATUS, rr.TextLog(result.status or "(ok)", level="INFO"))


class _ClosedStream:
    """Stands in for the rerun stream after close(): a call racing with close (a frame's pose
    event, the skeleton) is dropped instead of raising, and holds no native stream alive."""

    def __getattr__(self, name: str):
        return lambda *args, **kwargs: None


# ---------------------------------------------------------------------- helpers (pure)
def encode_jpeg(rgb: np.ndarray, quality: int) -> bytes:
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:  # pragma: no cover - cv2 only fails on invalid arrays
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def encode_depth_png(depth_m: np.ndarray, compression: int = 1) -> bytes:
    """(H, W) float32 metres -> 16-bit PNG of millimetres (0 = no reading; max 65.535 m).

    Millimetres is rerun's default for integer depth, and finer than Kinect v1's
    disparity quantisation (~3 mm at 1 m), so replay loses nothing the sensor had.
    """
    mm = np.clip(np.rint(depth_m * 1000.0), 0, 65535).astype(np.uint16)
    ok, buf = cv2.imencode(".png", mm, [cv2.IMWRITE_PNG_COMPRESSION, int(compression)])
    if not ok:  # pragma: no cover
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


def decode_depth_png(data: bytes) -> np.ndarray:
    """Inverse of encode_depth_png: (H, W) float32 metres."""
    mm = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if mm is None or mm.dtype != np.uint16 or mm.ndim != 2:
        raise ValueError("not a 16-bit single-channel PNG")
    return mm.astype(np.float32) / 1000.0


def downsample_points(points_cam_m: np.ndarray, points_part: np.ndarray,
                      max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Every k-th point so at most ``max_points`` remain (deterministic, keeps the spread)."""
    n = len(points_cam_m)
    if n <= max_points:
        return np.asarray(points_cam_m, np.float32), np.asarray(points_part, np.uint16)
    step = int(np.ceil(n / max_points))
    return (np.asarray(points_cam_m[::step], np.float32), np.asarray(points_part[::step], np.uint16))


def rotation_to_xyzw(R: np.ndarray) -> np.ndarray:
    """Rotation matrix (columns = semi-axes) -> unit quaternion in rerun's xyzw order.

    An ellipsoid is symmetric, so a reflection (det -1, e.g. from an eigen-decomposition)
    is made proper by flipping its last axis.
    """
    R = np.asarray(R, np.float64).copy()
    if np.linalg.det(R) < 0:
        R[:, 2] *= -1
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_quat()  # scipy's default is scalar-last (x, y, z, w)


def _annotation_context() -> list:
    descs = [rr.AnnotationInfo(id=0, label="background", color=(0, 0, 0, 0))]
    for name, label in PART_LABELS.items():
        descs.append(rr.AnnotationInfo(id=int(label), label=name, color=PART_COLORS_RGB[name]))
    return descs


def _dedupe_key(record: EventRecord) -> tuple[str, object] | None:
    kind = record.event.kind
    data = record.event
    # the time is part of the key: a pipeline restarted mid-session may reuse pose ids
    if kind == "pose.static":
        pose = dict(data.pose)  # type: ignore[attr-defined]
        return (kind, (pose.get("pose_id"), _rounded(pose.get("t_detected"))))
    if kind == "pose.ended":
        return (kind, (data.pose_id, _rounded(data.t_end)))  # type: ignore[attr-defined]
    if kind == "session.started":
        return (kind, data.session_id)  # type: ignore[attr-defined]
    return None


def _rounded(t: object) -> object:
    return round(float(t), 6) if isinstance(t, (int, float)) else t


def _event_level(kind: str) -> str:
    if kind == "robot.error":
        return "ERROR"
    if kind in ("estop", "sensor"):
        return "WARN"
    return "INFO"


def _event_text(d: dict) -> str:
    """One readable line per event for the viewer's text log."""
    data = d.get("data", {})
    if d["kind"] == "pose.static":
        p = data.get("pose", {})
        return (f"static pose {p.get('pose_id')}: level {p.get('level')} finer {p.get('finer')} "
                f"(upper {p.get('upper_trunk')}, lower {p.get('lower_trunk')}, lean {p.get('lean')}, "
                f"arms {p.get('arms')}) held since t={p.get('t_start')}")
    if d["kind"] == "session.started":
        return f"session {data.get('session_id')} started: participant {data.get('participant_id')!r}"
    parts = [f"{k}={v!r}" for k, v in data.items() if v not in ("", None, {}, [])]
    return f"{d['kind']} " + " ".join(parts)[:300]


def _json_default(value: object) -> object:
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


__all__ = ["RecorderConfig", "SessionRecorder", "session_path", "encode_jpeg", "encode_depth_png",
           "decode_depth_png", "downsample_points", "rotation_to_xyzw", "STUDY_STAGES", "PartLabel"]
