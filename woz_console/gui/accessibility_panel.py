"""The accessibility panel: NISA level and finer scale in large type, the features behind them, static-pose strip."""

from __future__ import annotations

import html
from typing import Any, Sequence

import viser

from woz_console.gui.view import ConsoleView, StaticPoseEntry
from woz_console.perception.types import UNKNOWN, Feature, StaticPose

# Level colours: accessible (IV) green ... not accessible (I) red — a glanceable traffic light.
LEVEL_COLORS = {"IV": "#2f9e44", "III": "#94b31d", "II": "#e8590c", "I": "#e03131", UNKNOWN: "#868e96"}
CLASS_NAMES = {"T": "toward", "N": "neutral", "A": "away"}


def _fmt_feature(f: Feature, unit: str) -> str:
    if not f.known:
        return f"<b>?</b> <span style='color:#868e96'>{html.escape(f.reason or 'not measured')}</span>"
    value = html.escape(f.value)
    long = CLASS_NAMES.get(f.value, "")
    parts = [f"<b>{value}</b>" + (f" <span style='color:#868e96'>({long})</span>" if long else "")]
    if unit == "deg" and f.measure_deg is not None:
        parts.append(f"{f.measure_deg:+.1f}°")
    if unit == "m" and f.measure_m is not None:
        parts.append(f"{100 * f.measure_m:+.0f} cm")
    if f.margin is not None:
        m = f"{f.margin:.1f}°" if unit == "deg" else f"{100 * f.margin:.0f} cm"
        parts.append(f"<span style='color:#868e96'>margin {m}</span>")
    return " · ".join(parts)


def level_html(pose: StaticPose | None, *, held_s: float, static_now: bool, note: str = "") -> str:
    """The large level / finer-scale block."""
    if pose is None:
        level, finer, reason = "—", "—", note or "no static pose yet"
        color = LEVEL_COLORS[UNKNOWN]
    else:
        acc = pose.accessibility
        level = acc.level if acc.known else "?"
        finer = str(acc.finer) if acc.finer is not None else "?"
        reason = acc.reason if not acc.known else ""
        color = LEVEL_COLORS.get(acc.level, LEVEL_COLORS[UNKNOWN])
    if static_now:
        state = f"<span style='color:#2f9e44'>&#9679; STATIC</span> for {held_s:.1f} s"
    elif pose is not None:
        state = f"<span style='color:#868e96'>&#9675; moving</span> — showing the last static pose (held {held_s:.1f} s now)"
    else:
        state = f"<span style='color:#868e96'>&#9675; not static</span> (held {held_s:.1f} s, static after 4 s)"
    reason_html = f"<div style='color:#e8590c;font-size:13px'>{html.escape(reason)}</div>" if reason else ""
    return (
        "<div style='display:flex;gap:14px;align-items:stretch;padding:4px 8px' data-testid='level-block'>"
        f"<div style='flex:1;border-radius:10px;background:{color};color:white;text-align:center;padding:6px 0'>"
        "<div style='font-size:12px;letter-spacing:1px;opacity:.85'>NISA LEVEL</div>"
        f"<div style='font-size:54px;font-weight:800;line-height:1.05' data-testid='level'>{html.escape(level)}</div></div>"
        "<div style='flex:1;border-radius:10px;border:3px solid " + color + ";text-align:center;padding:6px 0'>"
        "<div style='font-size:12px;letter-spacing:1px;color:#868e96'>FINER SCALE (1–12)</div>"
        f"<div style='font-size:54px;font-weight:800;line-height:1.05' data-testid='finer'>{html.escape(finer)}</div></div>"
        "</div>"
        f"<div style='padding:2px 10px 4px;font-size:14px' data-testid='static-state'>{state}</div>{reason_html}"
    )


def features_html(pose: StaticPose | None) -> str:
    """The NISA features (paper II-A) of the shown pose, with measures and margins."""
    if pose is None:
        return "<div style='padding:0 10px;color:#868e96;font-size:13px'>Features appear when a pose is held for 4 s.</div>"
    f = pose.features
    rows = [("Upper trunk", _fmt_feature(f.upper_trunk, "deg")), ("Lower trunk", _fmt_feature(f.lower_trunk, "deg")),
            ("Lean", _fmt_feature(f.lean, "deg")), ("Left arm", _fmt_feature(f.arm_left, "m")),
            ("Right arm", _fmt_feature(f.arm_right, "m")), ("Arms (combined)", _fmt_feature(f.arms, "m"))]
    body = "".join(f"<tr><td style='color:#868e96;padding:1px 8px 1px 0;white-space:nowrap'>{k}</td><td>{v}</td></tr>"
                   for k, v in rows)
    return f"<table style='font-size:13px;margin:0 10px' data-testid='features'>{body}</table>"


def strip_html(history: Sequence[StaticPoseEntry], *, n: int = 8) -> str:
    """The last ``n`` static poses, newest first: level/finer chip, source time, stage."""
    if not history:
        return "<div style='padding:0 10px;color:#868e96;font-size:13px'>No static poses yet.</div>"
    chips = []
    for e in list(history)[-n:][::-1]:
        color = LEVEL_COLORS.get(e.level, LEVEL_COLORS[UNKNOWN])
        dur = f"{e.t_end_s - e.t_start_s:.0f} s" if e.t_end_s is not None else "held"
        chips.append(
            f"<div style='display:inline-block;margin:2px;padding:3px 6px;border-radius:6px;border-left:6px solid {color};"
            f"background:rgba(134,142,150,.12);font-size:12px;line-height:1.25'>"
            f"<b>{html.escape(e.level)}</b>/{'' if e.finer is None else e.finer} "
            f"<span style='color:#868e96'>#{e.pose_id}</span><br>"
            f"t={e.t_detected_s:.1f} s · {dur}<br><i>{html.escape(e.stage_id or 'no stage')}</i></div>")
    return f"<div style='padding:0 8px' data-testid='static-strip'>{''.join(chips)}</div>"


class AccessibilityPanel:
    """Renders the accessibility part of a ConsoleView into GUI elements (updated only on change)."""

    def __init__(self, gui: viser.GuiApi, *, order: float = 0.0) -> None:
        self._level = gui.add_html(level_html(None, held_s=0.0, static_now=False), order=order)
        self._features = gui.add_html(features_html(None), order=order + 0.1)
        gui.add_markdown("**Last static poses** (source time, stage)", order=order + 0.2)
        self._strip = gui.add_html(strip_html(()), order=order + 0.3)
        self._last: dict[str, Any] = {}

    def _set(self, key: str, handle: Any, content: str) -> None:
        if self._last.get(key) != content:
            self._last[key] = content
            handle.content = content

    def update(self, view: ConsoleView, last_pose: StaticPose | None) -> None:
        result = view.result
        if not view.pipeline_available:
            self._set("level", self._level, level_html(None, held_s=0.0, static_now=False, note=view.pipeline_note))
            return
        static_now = result is not None and result.static_pose is not None
        pose = result.static_pose if static_now else last_pose
        held = result.held_s if result is not None else 0.0
        note = result.status if result is not None else ""
        # Round the hold time so the block is re-sent a few times a second, not every frame.
        self._set("level", self._level, level_html(pose, held_s=round(held, 1), static_now=static_now, note=note))
        self._set("features", self._features, features_html(pose))
        self._set("strip", self._strip, strip_html(view.static_history))
