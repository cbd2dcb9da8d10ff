"""Read a woz-console recording (X.rrd and its segments X.partNNN.rrd) back with rerun's own reader (RrdReader)."""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import struct
import tempfile
import warnings
from bisect import bisect_right
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Mapping

import cv2
import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from kinect_io.errors import InputError
from kinect_io.frames import CameraIntrinsics
from woz_console.events import EventRecord
from woz_console.recording import entities as E

log = logging.getLogger(__name__)

_FILE_HEADER_BYTES = 12     # "RRF2" FourCC + version + options
_MESSAGE_HEADER_BYTES = 16  # kind u64 + payload length u64 (little-endian)


@dataclass(frozen=True)
class StageSpan:
    """A stage from its stage.started to its stage.ended (or the next stage / end of session)."""

    stage_id: str
    t_start_s: float
    t_end_s: float | None


@dataclass(frozen=True)
class PoseRow:
    """One static pose as recorded: the analyze-format dict plus its end time and stage."""

    pose: Mapping
    t_end: float | None
    stage: str

    @property
    def pose_id(self) -> int:
        return int(self.pose["pose_id"])

    @property
    def t_detected(self) -> float:
        return float(self.pose["t_detected"])

    @property
    def level(self) -> str:
        return str(self.pose.get("level"))

    @property
    def finer(self) -> int | None:
        f = self.pose.get("finer")
        return None if f is None else int(f)


@dataclass(frozen=True)
class Recording:
    """What a recording holds, read back from the file.

    entity_rows: rows per entity path; timelines: every timeline seen; frame_indices /
    frame_times_s: the colour frames on the frame / source_time timelines (sorted); depth_indices:
    frames that have depth. summary: the recorder's close-time summary, None when the session
    did not end cleanly (crash). truncated_bytes: bytes cut off the end of a damaged file.
    """

    path: Path
    session: Mapping
    intrinsics: CameraIntrinsics
    events: tuple[EventRecord, ...]
    entity_rows: Mapping[str, int]
    timelines: frozenset[str]
    frame_indices: tuple[int, ...]
    frame_times_s: tuple[float, ...]
    depth_indices: tuple[int, ...]
    summary: Mapping | None
    truncated_bytes: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)
    segments: tuple[Path, ...] = field(default_factory=tuple)

    @property
    def size_bytes(self) -> int:
        return sum(p.stat().st_size for p in (self.segments or (self.path,)) if p.exists())

    @property
    def clean_close(self) -> bool:
        return self.summary is not None and self.truncated_bytes == 0

    @property
    def participant_id(self) -> str:
        return str(self.session.get("participant_id", ""))

    def events_of(self, *kinds: str) -> list[EventRecord]:
        return [r for r in self.events if r.event.kind in kinds]

    def stages(self) -> list[StageSpan]:
        spans: list[StageSpan] = []
        open_: dict[str, float] = {}
        order: list[str] = []
        for r in self.events:
            t = r.t_source_s
            if t is None:
                continue
            kind = r.event.kind
            if kind == "stage.started":
                sid = r.event.stage_id  # type: ignore[attr-defined]
                for other in list(open_):  # a new stage closes any still-open one
                    spans.append(StageSpan(other, open_.pop(other), t))
                open_[sid] = t
                order.append(sid)
            elif kind == "stage.ended":
                sid = r.event.stage_id  # type: ignore[attr-defined]
                if sid in open_:
                    spans.append(StageSpan(sid, open_.pop(sid), t))
        for sid, t0 in open_.items():
            spans.append(StageSpan(sid, t0, None))
        return sorted(spans, key=lambda s: s.t_start_s)

    def stage_at(self, t_s: float) -> str:
        for s in self.stages():
            if s.t_start_s <= t_s and (s.t_end_s is None or t_s < s.t_end_s):
                return s.stage_id
        return ""

    def poses(self) -> list[PoseRow]:
        ends = {r.event.pose_id: r.event.t_end for r in self.events_of("pose.ended")}  # type: ignore[attr-defined]
        rows = []
        for r in self.events_of("pose.static"):
            pose = dict(r.event.pose)  # type: ignore[attr-defined]
            pid = int(pose["pose_id"])
            rows.append(PoseRow(pose, ends.get(pid, pose.get("t_end")), self.stage_at(float(pose["t_detected"]))))
        return sorted(rows, key=lambda p: p.t_detected)


# ---------------------------------------------------------------------- opening files
@contextmanager
def open_rrd(path: str | Path) -> Iterator[tuple[RrdReader, int]]:
    """An RrdReader for ``path``; a file cut mid-message (crash) is read up to its last whole
    message from a temporary copy. Yields (reader, bytes cut off). InputError for non-recordings."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such recording (expected a .rrd file written by woz-console)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no footer" = crashed session: reported via Recording
            reader = RrdReader(path)
            reader.recordings()
        yield reader, 0
        return
    except (RuntimeError, ValueError, OSError) as exc:
        first_error = exc
    good = _last_whole_message_end(path)
    if good is None:
        raise InputError(f"{path}: not a readable rerun recording ({_short(first_error)})") from None
    dropped = path.stat().st_size - good
    tmpdir = tempfile.mkdtemp(prefix="woz-rrd-")
    try:
        tmp = Path(tmpdir) / path.name
        with open(path, "rb") as src, open(tmp, "wb") as dst:
            _copy_prefix(src, dst, good)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                reader = RrdReader(tmp)
                reader.recordings()
        except (RuntimeError, ValueError) as exc:
            raise InputError(f"{path}: damaged rerun recording, unreadable even up to its last whole "
                             f"message ({_short(exc)})") from None
        log.warning("%s: cut short (%d bytes of a partial message dropped); reading what is complete",
                    path, dropped)
        yield reader, dropped
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)


def _short(exc: BaseException) -> str:
    return str(exc).splitlines()[0][:200]


def _last_whole_message_end(path: Path) -> int | None:
    """Byte offset after the last complete RRD message, or None if the header isn't RRD."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        if size < _FILE_HEADER_BYTES + _MESSAGE_HEADER_BYTES or f.read(4) != b"RRF2":
            return None
        off = _FILE_HEADER_BYTES
        last_good = None
        while off + _MESSAGE_HEADER_BYTES <= size:
            f.seek(off)
            kind, length = struct.unpack("<QQ", f.read(_MESSAGE_HEADER_BYTES))
            end = off + _MESSAGE_HEADER_BYTES + length
            if end > size or kind > 16:
                break
            off = last_good = end
            if kind == 0:  # end-of-stream marker: what follows is the footer
                break
    return last_good


def _copy_prefix(src, dst, n: int) -> None:
    while n > 0:
        buf = src.read(min(n, 1 << 22))
        if not buf:
            break
        dst.write(buf)
        n -= len(buf)


# ---------------------------------------------------------------------- segments
# A long session is several files: X.rrd (the first segment, the name everything is given) and
# X.part002.rrd, X.part003.rrd, ... beside it, all with X.rrd's rerun recording id, so the viewer
# pools them into one recording (rerun "logical recording") and every reader here reads them in
# order. Why: rerun keeps each file's chunk index in memory until the file is finished, so the
# recorder finishes a file every RecorderConfig.segment_s (docs/conventions.md, "Entity paths").
_PART_RE = r"\.part(\d{3,})\.rrd"


def segment_path(first: str | Path, number: int) -> Path:
    """Segment ``number`` (1 = ``first`` itself) of the recording whose first file is ``first``."""
    first = Path(first)
    return first if number <= 1 else first.with_name(f"{first.stem}.part{number:03d}.rrd")


def segment_paths(path: str | Path) -> list[Path]:
    """``path`` and its later segments that exist, in segment order (``path`` first).

    Given a later segment (``X.part002.rrd``) it starts from ``X.rrd`` all the same.
    """
    path = Path(path)
    m = re.fullmatch(r"(.+)" + _PART_RE, path.name)
    if m:
        path = path.with_name(m.group(1) + ".rrd")
    pattern = re.compile(re.escape(path.stem) + _PART_RE)
    parts = []
    if path.parent.is_dir():
        for p in path.parent.iterdir():
            m = pattern.fullmatch(p.name)
            if m and int(m.group(1)) >= 2 and p.is_file():
                parts.append((int(m.group(1)), p))
    return [path] + [p for _, p in sorted(parts)]


def iter_segments(path: str | Path, notes: list[str] | None = None) -> Iterator[tuple[Path, RrdReader, int]]:
    """(segment path, reader, bytes cut off) for each segment of the recording, in order.

    The first file must be readable (InputError otherwise). A later segment that is unreadable
    (e.g. created an instant before a crash) or belongs to another recording id is skipped, with
    a note in ``notes`` (and the log): what the other segments hold is still good.
    """
    paths = segment_paths(path)
    first_id = None
    for k, p in enumerate(paths):
        try:
            with open_rrd(p) as (reader, dropped):
                ids = {r.recording_id for r in reader.recordings()}
                if k == 0:
                    first_id = ids
                elif ids != first_id:
                    _note(notes, f"{p}: skipped: recording id {sorted(ids)} is not {paths[0].name}'s {sorted(first_id or [])}")
                    continue
                yield p, reader, dropped
        except InputError as exc:
            if k == 0:
                raise
            _note(notes, f"skipped an unreadable segment: {exc}")


def _note(notes: list[str] | None, text: str) -> None:
    log.warning("%s", text)
    if notes is not None:
        notes.append(text)


# ---------------------------------------------------------------------- column helpers
def _column(batch: pa.RecordBatch, name: str) -> list | None:
    if name not in batch.schema.names:
        return None
    col = batch.column(name)
    if pa.types.is_duration(col.type) or pa.types.is_timestamp(col.type):
        return [None if v is None else v / 1e9 for v in col.cast(pa.int64()).to_pylist()]
    return col.to_pylist()


def _first(cell):
    if isinstance(cell, list):
        return cell[0] if cell else None
    return cell


# ---------------------------------------------------------------------- the recording
def read_recording(path: str | Path) -> Recording:
    """Read everything but the images, from every segment: metadata, events, row counts, frame times."""
    path = segment_paths(path)[0]
    session: dict = {}
    summary = None
    events: list[EventRecord] = []
    rows: dict[str, int] = {}
    timelines: set[str] = set()
    frames: dict[int, float] = {}
    depth: set[int] = set()
    notes: list[str] = []
    segments: list[Path] = []
    dropped_total = 0
    for seg, reader, dropped in iter_segments(path, notes):
        segments.append(seg)
        dropped_total += dropped
        try:
            for chunk in reader.stream():
                entity = chunk.entity_path.lstrip("/")
                rows[entity] = rows.get(entity, 0) + chunk.num_rows
                timelines.update(chunk.timeline_names)
                if entity == E.RGB or entity == E.DEPTH:
                    batch = chunk.to_record_batch()
                    idx = _column(batch, E.TL_FRAME) or []
                    ts = _column(batch, E.TL_SOURCE) or [None] * len(idx)
                    for i, t in zip(idx, ts):
                        if entity == E.RGB:
                            frames[int(i)] = float(t) if t is not None else float("nan")
                        else:
                            depth.add(int(i))
                    continue
                if not (entity == E.SESSION or entity == E.RECORDER_SUMMARY or entity.startswith(E.EVENTS + "/")):
                    continue
                batch = chunk.to_record_batch()
                if entity == E.SESSION:
                    # every segment repeats the static metadata; the first one's is the session's
                    session = session or json.loads(_first((_column(batch, "session_json") or [None])[0]) or "{}")
                elif entity == E.RECORDER_SUMMARY:
                    summary = json.loads(_first((_column(batch, "summary_json") or [None])[0]) or "{}")
                else:
                    for cell in _column(batch, "record_json") or []:
                        text = _first(cell)
                        if text is None:
                            continue
                        try:
                            events.append(EventRecord.from_dict(json.loads(text)))
                        except (ValueError, KeyError, TypeError) as exc:
                            notes.append(f"skipped an unreadable event in {entity}: {exc}")
        except RuntimeError as exc:
            notes.append(f"{seg.name}: stopped reading early: {_short(exc)}")
    if not session:
        raise InputError(f"{path}: a rerun file, but not a woz-console session recording (no /{E.SESSION} metadata)")
    version = session.get("meta_version")
    if version != E.RECORDING_FORMAT_VERSION:
        raise InputError(f"{path}: recording format version {version!r} is not supported "
                         f"(this woz-console reads version {E.RECORDING_FORMAT_VERSION})")
    intrinsics = CameraIntrinsics.from_dict(session.get("intrinsics", {}), origin=f"{path} intrinsics")
    # Events keep the order they happened in (wall clock), ties by sequence number.
    events.sort(key=lambda r: (r.t_wall_s, r.seq))
    order = sorted(frames)
    return Recording(path=path, session=session, intrinsics=intrinsics, events=tuple(events),
                     entity_rows=rows, timelines=frozenset(timelines), frame_indices=tuple(order),
                     frame_times_s=tuple(frames[i] for i in order), depth_indices=tuple(sorted(depth)),
                     summary=summary, truncated_bytes=dropped_total, notes=tuple(notes),
                     segments=tuple(segments))


def iter_blobs(path: str | Path, entity: str, *, column: str) -> Iterator[tuple[int, float, bytes]]:
    """(frame index, source time s, encoded bytes) of every row of an image entity, file order."""
    for seg, reader, _ in iter_segments(path):
        try:
            for chunk in reader.stream().filter(content=f"/{entity}"):
                if chunk.entity_path.lstrip("/") != entity:
                    continue
                batch = chunk.to_record_batch()
                idx = _column(batch, E.TL_FRAME)
                ts = _column(batch, E.TL_SOURCE)
                if idx is None or ts is None or column not in batch.schema.names:
                    continue
                blobs = batch.column(column)
                for r, (i, t) in enumerate(zip(idx, ts)):
                    cell = blobs[r].as_py()
                    if not cell:
                        continue
                    yield int(i), float(t), bytes(cell[0])
        except RuntimeError as exc:  # a damaged tail: what came before is still good
            log.warning("%s: stopped reading %s early (%s)", seg, entity, _short(exc))


def decode_jpeg(data: bytes) -> np.ndarray:
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError("not a JPEG image")
    return np.ascontiguousarray(bgr[..., ::-1])


def colour_frames(path: str | Path, wanted: Iterable[int]) -> dict[int, np.ndarray]:
    """Decoded RGB (H, W, 3) uint8 of the given frame indices (those that exist)."""
    want = set(int(i) for i in wanted)
    out: dict[int, np.ndarray] = {}
    for i, _t, blob in iter_blobs(path, E.RGB, column="EncodedImage:blob"):
        if i in want and i not in out:
            out[i] = decode_jpeg(blob)
    return out


def nearest_frame(recording: Recording, t_s: float) -> int | None:
    """The colour frame index at or just before source time ``t_s`` (first frame if before all)."""
    if not recording.frame_indices:
        return None
    k = bisect_right(list(recording.frame_times_s), t_s + 1e-6) - 1
    return recording.frame_indices[max(k, 0)]


def part_boxes(path: str | Path, wanted: Iterable[int]) -> dict[int, list[tuple[str, tuple[float, float, float, float]]]]:
    """Logged part boxes (label, (x0, y0, x1, y1) px) at the given frame indices."""
    want = set(int(i) for i in wanted)
    out: dict[int, list] = {}
    for _seg, reader, _ in iter_segments(path):
        for chunk in reader.stream().filter(content=f"/{E.PART_BOXES}"):
            batch = chunk.to_record_batch()
            idx = _column(batch, E.TL_FRAME)
            centers = _column(batch, "Boxes2D:centers")
            halves = _column(batch, "Boxes2D:half_sizes")
            labels = _column(batch, "Boxes2D:labels")
            if idx is None or centers is None or halves is None:
                continue
            for r, i in enumerate(idx):
                if int(i) not in want or centers[r] is None:
                    continue
                names = (labels[r] if labels else None) or [""] * len(centers[r])
                out[int(i)] = [(n, (c[0] - h[0], c[1] - h[1], c[0] + h[0], c[1] + h[1]))
                               for n, c, h in zip(names, centers[r], halves[r])]
    return out


def file_size_mb(path: str | Path) -> float:
    """Size of the recording on disk, all segments."""
    return sum(os.path.getsize(p) for p in segment_paths(path)) / 1e6
