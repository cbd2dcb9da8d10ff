"""The status panel: source and fps, initialisation, recording, robot, sensor health, connected clients."""

from __future__ import annotations

import html
import os
import time

import viser

from woz_console.gui.view import ConsoleView

INIT_TEXT = {
    "waiting": ("#e8590c", "waiting for the start pose (stand facing the robot, arms hanging)"),
    "holding": ("#f08c00", "start pose held — measuring"),
    "done": ("#2f9e44", "initialised"),
    "lost": ("#e03131", "person lost — re-initialise when they are back"),
    "requested": ("#f08c00", "re-initialisation requested"),
}


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n} B"


def _dot(color: str) -> str:
    return f"<span style='color:{color}'>&#9679;</span>"


def status_html(view: ConsoleView, *, n_clients: int, n_observers: int) -> str:
    """The status table (source, sensor, initialisation, recording, robot, clients)."""
    rows: list[tuple[str, str]] = []
    kind = html.escape(view.source_kind or "?")
    rows.append(("Source", f"<b>{kind}</b> <span style='color:#868e96'>{html.escape(view.source_description)}</span>"))
    sensor_color = {"ok": "#2f9e44", "stale": "#e03131", "ended": "#e8590c"}.get(view.sensor_state, "#868e96")
    sensor = {"ok": "live", "stale": "STALE — no frame for > 1 s", "ended": "source ended",
              "waiting": "waiting for the first frame"}.get(view.sensor_state, view.sensor_state)
    rows.append(("Feed", f"{_dot(sensor_color)} {html.escape(sensor)} · {view.source_fps:.1f} fps"
                         f" · {view.frames_seen} frames"))
    if view.pipeline_available:
        ms = f"{view.pipeline_ms:.1f} ms/frame" if view.pipeline_ms is not None else "—"
        # The feed stays live when the analysis falls behind: say how much it keeps up.
        skipped = (f" · <span data-testid='frames-skipped'>{view.frames_skipped} frames not analysed</span>"
                   if view.frames_skipped else "")
        rows.append(("Pipeline", f"{_dot('#2f9e44')} running · {ms} · {view.analysis_fps:.1f} fps{skipped}"))
    else:
        rows.append(("Pipeline", f"{_dot('#e8590c')} {html.escape(view.pipeline_note)}"))
    result = view.result
    init_state = result.init_state if result is not None else ("waiting" if view.pipeline_available else "")
    if init_state:
        color, text = INIT_TEXT.get(init_state, ("#868e96", init_state))
        extra = ""
        if result is not None and result.initialisation is not None and init_state == "done":
            extra = f" · stature {result.initialisation.stature_m:.2f} m"
        rows.append(("Initialisation", f"{_dot(color)} {html.escape(text)}{extra}"))
    s = view.session
    if s.active and s.recording_path:
        rec = (f"{_dot('#e03131')} <b>REC</b> {html.escape(os.path.basename(s.recording_path))} · "
               f"{_size(s.recording_bytes)}")
    elif s.active:
        rec = f"{_dot('#e8590c')} session running, not recording ({html.escape(s.note or 'recorder unavailable')})"
    else:
        rec = f"{_dot('#868e96')} off" + (f" <span style='color:#868e96'>({html.escape(s.note)})</span>" if s.note else "")
    rows.append(("Recording", rec))
    r = view.runner
    robot = html.escape(r.robot_state or "idle")
    if r.estop:
        robot = f"{_dot('#e03131')} <b>E-STOPPED</b> ({html.escape(r.estop_reason)}) · {robot}"
    rows.append(("Robot", robot if r.available else f"{_dot('#868e96')} {html.escape(r.note)}"))
    rows.append(("Clients", f"{n_clients} connected ({n_observers} observer{'s' if n_observers != 1 else ''})"))
    body = "".join(f"<tr><td style='color:#868e96;padding:1px 10px 1px 0;vertical-align:top;white-space:nowrap'>{k}</td>"
                   f"<td>{v}</td></tr>" for k, v in rows)
    return f"<table style='font-size:13px;margin:0 10px' data-testid='status'>{body}</table>"


class StatusPanel:
    """Shared status display; updated a few times a second."""

    def __init__(self, gui: viser.GuiApi, *, order: float = 0.0) -> None:
        self._html = gui.add_html(status_html(ConsoleView(), n_clients=0, n_observers=0), order=order)
        self._last = ""
        self._t_last = 0.0

    def update(self, view: ConsoleView, *, n_clients: int, n_observers: int) -> None:
        content = status_html(view, n_clients=n_clients, n_observers=n_observers)
        now = time.monotonic()
        if content != self._last and now - self._t_last > 0.25:
            self._last, self._t_last = content, now
            self._html.content = content


def _mmss(t_s: float) -> str:
    t = max(0, int(t_s))
    return f"{t // 60}:{t % 60:02d}"


def now_html(view: ConsoleView) -> str:
    """E-stop banner, current stage, what plays / what is next, timers — seen by every client."""
    r = view.runner
    out = []
    if r.estop:
        out.append("<div style='background:#e03131;color:white;font-weight:800;font-size:18px;text-align:center;"
                   f"border-radius:8px;padding:6px;margin:0 8px 6px' data-testid='estop-banner'>E-STOPPED — "
                   f"{html.escape(r.estop_reason)}</div>")
    if view.sensor_state == "stale":
        out.append("<div style='background:#fff3bf;color:#5c3c00;font-weight:700;text-align:center;border-radius:8px;"
                   "padding:4px;margin:0 8px 6px'>VIDEO FEED STALE (&gt; 1 s) — robot stopped</div>")
    if view.stage_error:
        out.append("<div style='border:2px solid #e03131;border-radius:8px;padding:6px;margin:0 8px 6px;font-size:13px'"
                   " data-testid='stage-error'><b style='color:#e03131'>Stage script error</b><br>"
                   f"<code style='white-space:pre-wrap'>{html.escape(view.stage_error)}</code></div>")
    stage = next((s.label for s in view.stages if s.stage_id == r.current_stage), r.current_stage)
    rows = [("Stage", f"<b>{html.escape(stage or '— (none started)')}</b>"),
            ("Playing", f"<b data-testid='playing'>{html.escape(r.playing or '—')}</b>"),
            ("Next", html.escape(" → ".join(r.queue) if r.queue else "—"))]
    if r.loop_running:
        left = f" · {_mmss(r.loop_remaining_s)} left" if r.loop_remaining_s is not None else ""
        rows.append(("Loop", f"<b>running</b>{left}"))
    if r.memory_elapsed_s is not None:
        due = r.memory_due_s or 240.0
        color = "#e03131" if r.memory_elapsed_s >= due else "inherit"
        msg = "ASK FOR THE THREE OBJECTS NOW" if r.memory_elapsed_s >= due else f"ask at {_mmss(due)}"
        rows.append(("Memory", f"<span style='color:{color};font-weight:700'>{_mmss(r.memory_elapsed_s)}</span> · {msg}"))
    s = view.session
    if s.active:
        rows.append(("Session", f"{html.escape(s.participant_id)}" + (f" / {html.escape(s.condition)}" if s.condition else "")))
    if not r.available and r.note:
        rows.append(("Robot", f"<span style='color:#e8590c'>{html.escape(r.note)}</span>"))
    body = "".join(f"<tr><td style='color:#868e96;padding:1px 10px 1px 0;white-space:nowrap'>{k}</td><td>{v}</td></tr>"
                   for k, v in rows)
    out.append(f"<table style='font-size:14px;margin:0 10px' data-testid='now'>{body}</table>")
    return "".join(out)


class NowPanel:
    """Shared "what is happening" block under the E-stop."""

    def __init__(self, gui: viser.GuiApi, *, order: float = 0.0) -> None:
        self._html = gui.add_html(now_html(ConsoleView()), order=order)
        self._last = ""

    def update(self, view: ConsoleView) -> None:
        content = now_html(view)
        if content != self._last:
            self._last = content
            self._html.content = content
