"""The session report (HTML + PNG): level over time with stage bands, level distributions vs the paper, poses, actions."""

from __future__ import annotations

import html
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from woz_console.recording import entities as E
from woz_console.recording.reader import PoseRow, Recording, StageSpan, read_recording
from woz_console.recording.thumbnails import write_pose_thumbnails

# Paper, Section III-B ("Results"): share of static poses per level over all sessions, and
# "all level I and level II poses were classified during the Instruction and Repetitive stages".
PAPER_LEVEL_PCT = {"IV": 67.0, "III": 1.0, "II": 26.0, "I": 6.0}
PAPER_LOW_LEVEL_STAGES = ("instruction", "repetitive")

STAGE_COLORS_BGR = {"introduction": (230, 216, 173), "instruction": (180, 229, 255),
                    "memory": (200, 230, 201), "repetitive": (221, 200, 240)}
LEVEL_COLORS_BGR = {"I": (60, 60, 220), "II": (40, 160, 250), "III": (60, 200, 230), "IV": (80, 170, 60)}


@dataclass(frozen=True)
class LevelDistribution:
    """Static poses per level, overall and per stage (counts)."""

    overall: dict[str, int]
    per_stage: dict[str, dict[str, int]]
    n: int

    def pct(self, level: str, stage: str | None = None) -> float:
        counts = self.overall if stage is None else self.per_stage.get(stage, {})
        total = sum(counts.values())
        return 100.0 * counts.get(level, 0) / total if total else 0.0


def level_distribution(poses: list[PoseRow]) -> LevelDistribution:
    overall = Counter(p.level for p in poses)
    per_stage: dict[str, Counter] = {}
    for p in poses:
        per_stage.setdefault(p.stage or "(no stage)", Counter())[p.level] += 1
    return LevelDistribution(dict(overall), {k: dict(v) for k, v in per_stage.items()}, len(poses))


def low_levels_outside(poses: list[PoseRow], stages: tuple[str, ...] = PAPER_LOW_LEVEL_STAGES) -> list[PoseRow]:
    """Level I/II poses that fell outside the given stages (the paper found none)."""
    return [p for p in poses if p.level in ("I", "II") and p.stage not in stages]


# ---------------------------------------------------------------------- the plot
def plot_levels(recording: Recording, poses: list[PoseRow], stages: list[StageSpan], *,
                width: int = 1100, height: int = 320) -> np.ndarray:
    """BGR image: stage bands, each static pose as a bar at its level from t_start to t_end,
    a dot at t_detected, operator actions as ticks along the bottom."""
    img = np.full((height, width, 3), 255, np.uint8)
    left, right, top, bottom = 60, 20, 20, 60
    times = [t for t in recording.frame_times_s if t == t]
    t0 = min(times) if times else 0.0
    t1 = max(times) if times else 1.0
    for p in poses:
        t0 = min(t0, float(p.pose["t_start"]))
    if t1 <= t0:
        t1 = t0 + 1.0
    pw, ph = width - left - right, height - top - bottom

    def x_of(t: float) -> int:
        return int(left + (t - t0) / (t1 - t0) * pw)

    def y_of(level_value: float) -> int:
        return int(top + ph - (level_value - 0.5) / 4.0 * ph)

    for s in stages:
        xa, xb = x_of(s.t_start_s), x_of(s.t_end_s if s.t_end_s is not None else t1)
        cv2.rectangle(img, (xa, top), (xb, top + ph), STAGE_COLORS_BGR.get(s.stage_id, (220, 220, 220)), -1)
        cv2.putText(img, s.stage_id, (xa + 4, top + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (60, 60, 60), 1, cv2.LINE_AA)
    for lv, name in enumerate(E.PAPER_LEVELS, start=1):
        y = y_of(lv)
        cv2.line(img, (left, y), (left + pw, y), (210, 210, 210), 1)
        cv2.putText(img, name, (left - 40, y + 5), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    for p in poses:
        if p.level not in E.LEVEL_VALUE:
            continue
        y = y_of(E.LEVEL_VALUE[p.level])
        xa = x_of(float(p.pose["t_start"]))
        xb = x_of(float(p.t_end) if p.t_end is not None else t1)
        color = LEVEL_COLORS_BGR[p.level]
        cv2.rectangle(img, (xa, y - 6), (max(xb, xa + 2), y + 6), color, -1)
        cv2.circle(img, (x_of(p.t_detected), y), 4, (0, 0, 0), -1)
    for r in recording.events:
        if r.t_source_s is None or E.event_family(r.event.kind) != "operator":
            continue
        x = x_of(r.t_source_s)
        cv2.line(img, (x, top + ph + 2), (x, top + ph + 12), (120, 0, 120), 1)
    cv2.rectangle(img, (left, top), (left + pw, top + ph), (0, 0, 0), 1)
    span = t1 - t0
    step = next(s for s in (1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 1800, 3600) if span / s <= 10) if span <= 36000 else 3600
    t = np.ceil(t0 / step) * step
    while t <= t1:
        x = x_of(t)
        cv2.line(img, (x, top + ph), (x, top + ph + 5), (0, 0, 0), 1)
        label = f"{t - t0:.0f} s" if step < 60 else f"{(t - t0) / 60:.0f} min"
        cv2.putText(img, label, (x - 15, top + ph + 28), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        t += step
    cv2.putText(img, "source time since first frame; bars = static poses (dot = detected), "
                     "ticks = operator actions", (left, height - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.42,
                (80, 80, 80), 1, cv2.LINE_AA)
    return img


# ---------------------------------------------------------------------- HTML
def _esc(x: object) -> str:
    return html.escape(str(x))


def _fmt_t(t: float | None, t0: float) -> str:
    return "" if t is None else f"{t - t0:.1f}"


def build_report(recording_path: str | Path, out_dir: str | Path) -> Path:
    """Write ``out_dir/index.html`` (+ levels.png, thumbs/) and return the HTML path."""
    rec = read_recording(recording_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    poses, stages = rec.poses(), rec.stages()
    t0 = min([t for t in rec.frame_times_s if t == t] + [float(p.pose["t_start"]) for p in poses] or [0.0])
    cv2.imwrite(str(out / "levels.png"), plot_levels(rec, poses, stages))
    thumbs = write_pose_thumbnails(rec, poses, out / "thumbs", draw_boxes=True)
    dist = level_distribution(poses)
    outside = low_levels_outside(poses)
    s = rec.session
    h: list[str] = []
    h.append("<!doctype html><html><head><meta charset='utf-8'><title>woz-console session report</title>"
             "<style>body{font-family:sans-serif;margin:24px;max-width:1200px}table{border-collapse:collapse;"
             "margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f0f0f0}"
             "td.l{text-align:left}.warn{color:#b00}.small{color:#666;font-size:90%}img.t{height:160px}</style>"
             "</head><body>")
    h.append(f"<h1>Session {_esc(s.get('session_id', ''))}</h1>")
    meta_rows = [("participant", s.get("participant_id")), ("condition", s.get("condition")),
                 ("operator", s.get("operator")), ("source", s.get("source")),
                 ("software", s.get("software_version")),
                 ("started", time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(s.get("t_wall_start_s", 0)))),
                 ("frames", f"{len(rec.frame_indices)} ({len(rec.depth_indices)} with depth)"),
                 ("file", f"{rec.path} ({rec.size_bytes / 1e6:.1f} MB"
                          + (f" in {len(rec.segments)} segments" if len(rec.segments) > 1 else "") + ")")]
    h.append("<table>" + "".join(f"<tr><th>{_esc(k)}</th><td class='l'>{_esc(v)}</td></tr>" for k, v in meta_rows) + "</table>")
    if not rec.clean_close:
        h.append("<p class='warn'>This recording did not end cleanly (the program was killed or crashed): "
                 "everything up to the last saved frame is shown.</p>")
    h.append("<h2>Accessibility level over time</h2><img src='levels.png' alt='level over time'>")

    h.append(f"<h2>Distribution of levels ({dist.n} static poses)</h2>")
    cols = list(E.PAPER_LEVELS)[::-1]
    h.append("<table><tr><th></th>" + "".join(f"<th>{c}</th>" for c in cols) + "<th>n</th></tr>")
    h.append("<tr><th>this session</th>" + "".join(f"<td>{dist.pct(c):.0f} %</td>" for c in cols) + f"<td>{dist.n}</td></tr>")
    h.append("<tr><th>paper (all sessions)</th>" + "".join(f"<td>{PAPER_LEVEL_PCT[c]:.0f} %</td>" for c in cols) + "<td>102</td></tr>")
    order = [st for st in ("introduction", "instruction", "memory", "repetitive") if st in dist.per_stage]
    order += [st for st in dist.per_stage if st not in order]
    for st in order:
        n = sum(dist.per_stage[st].values())
        h.append(f"<tr><th>{_esc(st)}</th>" + "".join(f"<td>{dist.pct(c, st):.0f} %</td>" for c in cols) + f"<td>{n}</td></tr>")
    h.append("</table>")
    low = [p for p in poses if p.level in ("I", "II")]
    if not stages:
        h.append("<p>No stage events were recorded in this session, so the paper's stage check (all level "
                 "I/II poses in Instruction and Repetitive) does not apply.</p>")
    elif not low:
        h.append("<p>No level I/II poses in this session.</p>")
    elif not outside:
        h.append(f"<p>All {len(low)} level I/II poses fell in the Instruction and Repetitive stages, as in the paper.</p>")
    else:
        h.append(f"<p class='warn'>{len(outside)} of {len(low)} level I/II poses fell outside the Instruction and "
                 f"Repetitive stages (the paper found none): " +
                 ", ".join(f"pose {p.pose_id} ({_esc(p.stage or 'no stage')})" for p in outside) + "</p>")

    h.append("<h2>Static poses</h2><table><tr><th>pose</th><th>thumbnail</th><th>t_start</th><th>t_detected</th>"
             "<th>t_end</th><th>stage</th><th>upper / lower trunk</th><th>lean</th><th>arms (L, R)</th>"
             "<th>level</th><th>finer</th></tr>")
    for p in poses:
        d = p.pose
        img = (f"<img class='t' src='thumbs/{thumbs[p.pose_id].name}'>" if p.pose_id in thumbs else "")
        h.append(f"<tr><td>{p.pose_id}</td><td>{img}</td><td>{_fmt_t(d.get('t_start'), t0)}</td>"
                 f"<td>{_fmt_t(p.t_detected, t0)}</td><td>{_fmt_t(p.t_end, t0)}</td><td class='l'>{_esc(p.stage)}</td>"
                 f"<td>{_esc(d.get('upper_trunk'))} / {_esc(d.get('lower_trunk'))}</td><td>{_esc(d.get('lean'))}</td>"
                 f"<td>{_esc(d.get('arms'))} ({_esc(d.get('arm_left'))}, {_esc(d.get('arm_right'))})</td>"
                 f"<td><b>{_esc(p.level)}</b></td><td>{_esc(p.finer)}</td></tr>")
    h.append("</table><p class='small'>Times in seconds of source time since the first frame.</p>")

    h.append("<h2>Operator and session timeline</h2><table><tr><th>t (s)</th><th>wall clock</th><th>actor</th>"
             "<th>event</th><th>details</th></tr>")
    for r in rec.events:
        if r.event.kind.startswith("pose."):
            continue
        d = r.to_dict()["data"]
        details = ", ".join(f"{k}={v}" for k, v in d.items() if v not in ("", None, {}, []) and k != "config")
        h.append(f"<tr><td>{_fmt_t(r.t_source_s, t0)}</td><td>{time.strftime('%H:%M:%S', time.gmtime(r.t_wall_s))}</td>"
                 f"<td class='l'>{_esc(r.actor)}</td><td class='l'>{_esc(r.event.kind)}</td>"
                 f"<td class='l'>{_esc(details[:200])}</td></tr>")
    h.append("</table></body></html>")
    path = out / "index.html"
    path.write_text("\n".join(h), encoding="utf-8")
    return path
