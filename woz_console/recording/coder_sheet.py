"""The expert coder's sheet: export a session's static poses to CSV (blind), read the filled-in sheet back strictly.

Blindness: the sheet carries only what the coder needs — pose id, time, stage and a plain
thumbnail (no boxes, no level). The system's levels stay in the .rrd; `agreement` reads them
from there, so a coder cannot see (or edit) them. (The paper's coder also judged from "the 2D
colour images of the 102 static body poses", Section III-C-2.)
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

from kinect_io.errors import InputError
from woz_console.perception.table_ii import Level, Orientation, finer_scale
from woz_console.recording.reader import Recording, read_recording
from woz_console.recording.thumbnails import write_pose_thumbnails

COLUMNS = ("session_id", "pose_id", "t_detected_s", "stage", "thumbnail", "coder_level", "coder_finer", "coder_notes")
REQUIRED = ("pose_id", "coder_level", "coder_finer")
# Table II: the finer values each level allows (its arm A / N / T entries).
FINER_OF_LEVEL = {lv.value: tuple(finer_scale(lv, a) for a in (Orientation.A, Orientation.N, Orientation.T))
                  for lv in Level}


@dataclass(frozen=True)
class CoderRow:
    """One coded pose. line: the CSV line it came from (header = line 1)."""

    session_id: str
    pose_id: int
    level: str
    finer: int
    line: int


def write_coder_sheet(recording_path: str | Path, out_csv: str | Path) -> tuple[Path, int]:
    """Write the blind sheet and ``<sheet>_thumbs/pose_NNNN.jpg``; returns (path, number of poses)."""
    rec = read_recording(recording_path)
    out = Path(out_csv)
    if out.suffix.lower() != ".csv":
        raise InputError(f"--out {out}: the coder sheet must be a .csv file")
    if out.exists():
        raise InputError(f"{out}: already exists; a filled-in sheet is never overwritten — choose another name")
    out.parent.mkdir(parents=True, exist_ok=True)
    poses = rec.poses()
    thumbs = write_pose_thumbnails(rec, poses, out.with_name(out.stem + "_thumbs"), draw_boxes=False)
    t0 = _t0(rec)
    with open(out, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for p in poses:
            thumb = os.path.relpath(thumbs[p.pose_id], out.parent) if p.pose_id in thumbs else ""
            w.writerow([rec.session.get("session_id", ""), p.pose_id, f"{p.t_detected - t0:.2f}", p.stage,
                        thumb, "", "", ""])
    return out, len(poses)


def _t0(rec: Recording) -> float:
    times = [t for t in rec.frame_times_s if t == t]
    return min(times) if times else 0.0


def read_coder_sheet(path: str | Path) -> list[CoderRow]:
    """Read a filled-in sheet; any bad row is an InputError naming the file, line and column."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # spreadsheets like to add a BOM
    except OSError as exc:
        raise InputError(f"{path}: cannot read the coder sheet ({exc.strerror})") from None
    reader = csv.DictReader(text.splitlines())
    header = [h.strip() for h in (reader.fieldnames or [])]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)} "
                         f"(expected a sheet from `woz-console coder-sheet`, header {','.join(COLUMNS)})")
    rows: list[CoderRow] = []
    seen: dict[int, int] = {}
    for n, raw in enumerate(reader, start=2):
        row = {(k or "").strip(): (v or "").strip() for k, v in raw.items() if k is not None}
        if not any(row.values()):
            continue  # blank line

        def bad(column: str, problem: str) -> InputError:
            return InputError(f"{path}: line {n}, column {column}: {problem}")

        try:
            pose_id = int(row["pose_id"])
        except ValueError:
            raise bad("pose_id", f"{row['pose_id']!r} is not a pose number") from None
        if pose_id in seen:
            raise bad("pose_id", f"pose {pose_id} is already coded on line {seen[pose_id]}")
        seen[pose_id] = n
        level = row["coder_level"].upper()
        if not level:
            raise bad("coder_level", f"empty — pose {pose_id} has not been coded (I, II, III or IV)")
        if level not in FINER_OF_LEVEL:
            raise bad("coder_level", f"{row['coder_level']!r} is not a level (I, II, III or IV)")
        if not row["coder_finer"]:
            raise bad("coder_finer", f"empty — pose {pose_id} needs a finer-scale value 1-12")
        try:
            finer = int(row["coder_finer"])
        except ValueError:
            raise bad("coder_finer", f"{row['coder_finer']!r} is not a whole number 1-12") from None
        allowed = FINER_OF_LEVEL[level]
        if finer not in allowed:
            raise bad("coder_finer", f"{finer} is not possible at level {level} "
                                     f"(Table II allows {allowed[0]}-{allowed[-1]})")
        rows.append(CoderRow(row.get("session_id", ""), pose_id, level, finer, n))
    if not rows:
        raise InputError(f"{path}: no coded poses in the sheet")
    return rows


def match_sheet(recording: Recording, rows: list[CoderRow], sheet_path: Path) -> list[tuple]:
    """Pair each coded row with the system's pose: [(system level, system finer, coder level, coder finer)].

    The sheet must code exactly the recording's poses (same session id when given)."""
    sid = str(recording.session.get("session_id", ""))
    for r in rows:
        if r.session_id and sid and r.session_id != sid:
            raise InputError(f"{sheet_path}: line {r.line}, column session_id: {r.session_id!r} is not "
                             f"the session of {recording.path} ({sid!r}) — mismatched pair?")
    system = {p.pose_id: p for p in recording.poses()}
    unknown = [r for r in rows if r.pose_id not in system]
    if unknown:
        r = unknown[0]
        raise InputError(f"{sheet_path}: line {r.line}, column pose_id: pose {r.pose_id} is not in {recording.path}")
    uncoded = sorted(set(system) - {r.pose_id for r in rows})
    if uncoded:
        raise InputError(f"{sheet_path}: pose(s) {', '.join(map(str, uncoded[:10]))} of {recording.path} "
                         f"are not in the sheet (code every pose)")
    return [(system[r.pose_id].level, system[r.pose_id].finer, r.level, r.finer) for r in rows]
