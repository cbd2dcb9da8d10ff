"""The operator's controls (one client only): E-stop, say box, stage tabs with behaviours, session, notes and cues."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any, Callable, Protocol, Sequence

import viser

from woz_console.gui.view import ConsoleView, StageView

log = logging.getLogger(__name__)


class Controller(Protocol):
    """What the operator can ask of the composition root. ``actor`` names who asked."""

    def trigger(self, behaviour_id: str, *, source: str, actor: str) -> None: ...
    def say(self, text: str, *, actor: str) -> None: ...
    def start_stage(self, stage_id: str, *, actor: str) -> None: ...
    def emergency_stop(self, reason: str, *, actor: str) -> None: ...
    def clear_estop(self, *, actor: str) -> None: ...
    def loop_start(self, loop_id: str, *, actor: str) -> None: ...
    def loop_stop(self, *, actor: str) -> None: ...
    def loop_toggle(self, loop_id: str, *, actor: str) -> None: ...
    def record_outcome(self, outcome: str, stage_id: str, *, actor: str) -> None: ...
    def start_session(self, participant_id: str, condition: str, *, actor: str) -> None: ...
    def stop_session(self, *, actor: str) -> None: ...
    def add_note(self, text: str, *, actor: str) -> None: ...
    def add_cue(self, cue: str, *, actor: str) -> None: ...
    def reinitialise(self, *, actor: str) -> None: ...


@dataclass(frozen=True)
class OperatorConfig:
    """Operator shortcuts. Cue marks: the participant behaviours the study log needs most."""

    cues: tuple[str, ...] = ("laughed", "looked away", "confused", "spoke to robot", "touched face",
                             "left the area")
    estop_hotkey: str = "escape"
    conditions: tuple[str, ...] = ("unspecified", "A", "B", "pilot")  # "unspecified" is recorded as ""


class OperatorPanel:
    """Builds the controls into one client's GUI; every callback re-checks the client's role."""

    def __init__(self, client: viser.ClientHandle, controller: Controller, stages: Sequence[StageView],
                 *, is_operator: Callable[[int | None], bool], config: OperatorConfig = OperatorConfig(),
                 stage_error: str = "") -> None:
        self._client = client
        self._controller = controller
        self._is_operator = is_operator
        self._config = config
        self._stages = tuple(stages)
        self._stage_tabs: dict[str, Any] = {}
        self._stage_buttons: dict[str, Any] = {}
        self._current_stage = ""
        self._last_session_active: bool | None = None
        gui = client.gui
        self.actor = f"operator#{client.client_id}"

        # --- always visible, top of the panel, outside any tab ---
        self._estop = gui.add_button("EMERGENCY STOP", color="red", icon=viser.Icon.HAND_STOP, order=-100,
                                     hint="Stops speech and motion at once; bypasses the queue (Esc)")
        self._estop.on_click(self._guard(lambda e: controller.emergency_stop("operator", actor=self.actor)))
        self._clear = gui.add_button("Clear E-stop (robot may move again)", color="gray", order=-99, visible=False)
        self._clear.on_click(self._guard(lambda e: controller.clear_estop(actor=self.actor)))
        cmd = gui.add_command("Emergency stop", description="Stop speech and motion now",
                              hotkey=config.estop_hotkey, icon=viser.Icon.HAND_STOP)  # type: ignore[arg-type]
        cmd.on_trigger(self._guard(lambda e: controller.emergency_stop("operator", actor=self.actor)))

        # --- say box ---
        self._say_text = gui.add_text("Say", "", order=6, hint="Unscripted speech; Enter-free: click Say")
        say_btn = gui.add_button("Say it", icon=viser.Icon.MESSAGE, order=6.1)
        say_btn.on_click(self._guard(self._on_say))

        # --- stages in study order ---
        if stage_error:
            gui.add_html("<div style='color:#e03131;font-size:13px;padding:0 8px' data-testid='stage-error-op'>"
                         "Stage scripts not loaded — behaviours unavailable.</div>", order=9)
        tabs = gui.add_tab_group(order=10) if self._stages else None
        for stage in self._stages:
            assert tabs is not None
            tab = tabs.add_tab(stage.label)
            self._stage_tabs[stage.stage_id] = tab
            with tab:
                start = gui.add_button(f"Start stage: {stage.label}", icon=viser.Icon.PLAYER_PLAY, color="blue")
                start.on_click(self._guard(lambda e, s=stage.stage_id: controller.start_stage(s, actor=self.actor)))
                self._stage_buttons[stage.stage_id] = start
                for b in stage.behaviours:
                    label = b.label + (f"  [{b.hotkey}]" if b.hotkey else "")
                    btn = gui.add_button(label, hint=(b.speech or b.gesture or b.behaviour_id)[:200])
                    btn.on_click(self._guard(
                        lambda e, bid=b.behaviour_id: controller.trigger(bid, source="button", actor=self.actor)))
                    command = gui.add_command(f"{stage.label}: {b.label}", description=b.speech[:120] or None,
                                              hotkey=b.hotkey or None)  # type: ignore[arg-type]
                    command.on_trigger(self._guard(
                        lambda e, bid=b.behaviour_id: controller.trigger(bid, source="hotkey", actor=self.actor)))
                for outcome in stage.outcomes:
                    good = outcome in ("correct", "yes", "right")
                    ob = gui.add_button(f"Outcome: {outcome.upper()}", color="green" if good else "orange",
                                        icon=viser.Icon.CIRCLE_CHECK if good else viser.Icon.CIRCLE_X)
                    ob.on_click(self._guard(lambda e, o=outcome, s=stage.stage_id:
                                            controller.record_outcome(o, s, actor=self.actor)))
                for lp in stage.loops:
                    label = f"Start loop: {lp.label} ({lp.duration_s / 60:.0f} min, ends by itself)"
                    lo = gui.add_button(label + (f"  [{lp.hotkey}]" if lp.hotkey else ""), color="teal",
                                        icon=viser.Icon.REPEAT)
                    lo.on_click(self._guard(lambda e, lid=lp.loop_id: controller.loop_start(lid, actor=self.actor)))
                    ls = gui.add_button(f"Stop loop: {lp.label}", color="gray")
                    ls.on_click(self._guard(lambda e: controller.loop_stop(actor=self.actor)))
                    if lp.hotkey:
                        c = gui.add_command(f"Toggle loop: {lp.label}", hotkey=lp.hotkey)  # type: ignore[arg-type]
                        c.on_trigger(self._guard(lambda e, lid=lp.loop_id: controller.loop_toggle(lid, actor=self.actor)))

        # --- session ---
        with gui.add_folder("Session", order=20):
            self._participant = gui.add_text("Participant id", "")
            self._condition = gui.add_dropdown("Condition", config.conditions, initial_value=config.conditions[0])
            self._session_start = gui.add_button("Start session (starts recording)", color="green",
                                                 icon=viser.Icon.PLAYER_RECORD)
            self._session_start.on_click(self._guard(self._on_start_session))
            self._session_stop = gui.add_button("Stop session", color="gray", icon=viser.Icon.PLAYER_STOP,
                                                visible=False)
            self._session_stop.on_click(self._guard(lambda e: controller.stop_session(actor=self.actor)))
            reinit = gui.add_button("Re-initialise person", icon=viser.Icon.REFRESH,
                                    hint="Ask the participant to stand facing the robot, arms hanging")
            reinit.on_click(self._guard(lambda e: controller.reinitialise(actor=self.actor)))

        # --- notes and cue marks ---
        with gui.add_folder("Notes & cue marks", order=30):
            for cue in config.cues:
                b = gui.add_button(f"Cue: {cue}", color="violet")
                b.on_click(self._guard(lambda e, c=cue: controller.add_cue(c, actor=self.actor)))
            self._note = gui.add_text("Note", "", multiline=True)
            add_note = gui.add_button("Add note to log", icon=viser.Icon.NOTE)
            add_note.on_click(self._guard(self._on_note))

    # --- role enforcement: the server decides, not the page ---
    def _guard(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        def wrapped(event: Any) -> None:
            client_id = getattr(event, "client_id", None)
            if not self._is_operator(client_id):
                log.warning("refused an operator action from client %s (observer)", client_id)
                client = getattr(event, "client", None)
                if client is not None:
                    client.add_notification("Read-only", "This is an observer view; it cannot control the robot.",
                                            color="yellow", auto_close_seconds=4.0)
                return
            try:
                fn(event)
            except Exception as exc:  # noqa: BLE001 - show the operator, keep the console alive
                log.exception("operator action failed")
                self._client.add_notification("Action failed", str(exc)[:300], color="red", auto_close_seconds=8.0)
        return wrapped

    def _on_say(self, event: Any) -> None:
        text = self._say_text.value.strip()
        if text:
            self._controller.say(text, actor=self.actor)
            self._say_text.value = ""

    def _on_note(self, event: Any) -> None:
        text = self._note.value.strip()
        if text:
            self._controller.add_note(text, actor=self.actor)
            self._note.value = ""
            self._client.add_notification("Note logged", text[:120], auto_close_seconds=2.5)

    def _on_start_session(self, event: Any) -> None:
        participant = self._participant.value.strip()
        if not participant:
            self._client.add_notification("Participant id needed", "Type the participant id first.",
                                          color="yellow", auto_close_seconds=4.0)
            return
        condition = str(self._condition.value)
        self._controller.start_session(participant, "" if condition == "unspecified" else condition,
                                       actor=self.actor)

    def update(self, view: ConsoleView) -> None:
        r = view.runner
        if self._clear.visible != r.estop:
            self._clear.visible = r.estop
        if r.current_stage != self._current_stage:
            old = self._current_stage
            self._current_stage = r.current_stage
            for sid, tab in self._stage_tabs.items():
                want = viser.Icon.PLAYER_PLAY_FILLED if sid == r.current_stage else None
                if sid in (old, r.current_stage):
                    tab.icon = want
        active = view.session.active
        if active != self._last_session_active:
            self._last_session_active = active
            self._session_start.visible = not active
            self._session_stop.visible = active
            self._participant.disabled = active
            self._condition.disabled = active
