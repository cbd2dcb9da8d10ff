"""Frozen data model of a stage script: behaviours, timers, loops, outcomes and their vocabularies."""

from __future__ import annotations

import string
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

# Closed vocabularies. The simulated Brian animates every gesture and expression here, and the
# external robot protocol (docs/robot_protocol.md) sends these names verbatim.
# Gestures/expressions follow what Brian 2.0 shows in Section III and Fig. 3 of the paper
# (waving, pointing, crossed arms, a hand on its head, smiling/sad/neutral face).
GESTURES: tuple[str, ...] = ("none", "wave", "point", "cross_arms", "hand_on_head", "nod",
                             "shake_head", "open_arms")
EXPRESSIONS: tuple[str, ...] = ("neutral", "smile", "sad", "surprised", "thinking")

# Speech-rate estimate for free text (no script duration): ~2.5 words/s is a calm TTS pace.
SPEECH_WORDS_PER_S = 2.5
MIN_SPEECH_S = 1.0


def estimate_speech_s(text: str) -> float:
    """Seconds a calm text-to-speech voice takes for ``text`` (used for free-text "say")."""
    return max(MIN_SPEECH_S, len(text.split()) / SPEECH_WORDS_PER_S)


def speech_slots(text: str) -> tuple[str, ...]:
    """Names of the ``{slot}`` fill-ins in ``text``, in order of first use.

    Raises ValueError for malformed braces or slots that are not plain names
    (``{0}``, ``{a.b}``, ``{x!r}``, ``{x:>3}``); use ``{{`` / ``}}`` for literal braces.
    """
    names: list[str] = []
    for _literal, name, spec, conversion in string.Formatter().parse(text):
        if name is None:
            continue
        if not name.isidentifier() or spec or conversion:
            raise ValueError(f"slot {{{name}}} must be a plain name like {{object1}}")
        if name not in names:
            names.append(name)
    return tuple(names)


@dataclass(frozen=True)
class Behaviour:
    """One scripted robot behaviour: what Brian says and shows when the operator triggers it.

    speech may contain slots like ``{object1}``, filled from the stage's ``slots`` at trigger
    time (see :meth:`render`). duration_s is how long the behaviour lasts (gesture + speech);
    repeat > 1 plays it that many times back to back. hotkey is a single key, unique across
    all stages.
    """

    id: str
    label: str
    speech: str = ""
    gesture: str = "none"
    expression: str = "neutral"
    duration_s: float = 3.0
    hotkey: str | None = None
    repeat: int = 1
    slots: tuple[str, ...] = ()  # derived from speech by the loader

    def render(self, values: Mapping[str, str]) -> str:
        """The speech with every slot filled; unknown slots stay visible as ``{name}``."""
        return string.Formatter().vformat(self.speech, (), _KeepMissing(values))


class _KeepMissing(dict):
    def __init__(self, values: Mapping[str, str]) -> None:
        super().__init__(values)

    def __missing__(self, key: str) -> str:
        return "{" + key + "}"


@dataclass(frozen=True)
class Timer:
    """A visible operator timer, e.g. the memory stage's ~4-minute recall timer (Section III.3).

    It starts (or restarts) whenever behaviour ``start_on`` starts playing and is "due" after
    ``due_after_s``; ``cue_behaviour`` is the behaviour the operator plays when it is due.
    """

    id: str
    label: str
    start_on: str
    due_after_s: float
    cue_behaviour: str | None = None


@dataclass(frozen=True)
class Loop:
    """A self-ending repetition the operator starts, e.g. the repetitive stage (Section III.4).

    Plays ``behaviours`` in order, cyclically, with ``gap_s`` between them, until
    ``duration_s`` has passed since the start (the behaviour playing then finishes) or the
    operator stops it.
    """

    id: str
    label: str
    behaviours: tuple[str, ...]
    duration_s: float
    gap_s: float = 1.0
    hotkey: str | None = None


@dataclass(frozen=True)
class Stage:
    """One interaction stage of the study (Section III), as loaded from stage_scripts/<id>.toml.

    order is the position in the study (1 = first). slots hold the default fill-in values for
    behaviour speech; outcomes map an outcome name ("correct", "wrong") to a behaviour id.
    """

    id: str
    title: str
    order: int
    description: str = ""
    behaviours: tuple[Behaviour, ...] = ()
    timers: tuple[Timer, ...] = ()
    loops: tuple[Loop, ...] = ()
    slots: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    outcomes: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    source_path: str = ""

    def behaviour(self, behaviour_id: str) -> Behaviour | None:
        for b in self.behaviours:
            if b.id == behaviour_id:
                return b
        return None

    def loop(self, loop_id: str) -> Loop | None:
        return next((lp for lp in self.loops if lp.id == loop_id), None)

    def timer(self, timer_id: str) -> Timer | None:
        return next((t for t in self.timers if t.id == timer_id), None)
