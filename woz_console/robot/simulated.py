"""The default robot: a simulated Brian whose pose animates over time and who speaks via espeak-ng."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

from woz_console.robot.base import RobotBackend, RobotReport, RobotState
from woz_console.robot.brian_model import (HOLD_GESTURES, TRANSITION_S, BodyDimensions, BrianPose,
                                           Posture, build_pose, smoothstep)
from woz_console.robot.speech import Speaker, SpeechConfig, make_speaker
from woz_console.stages.schema import estimate_speech_s

if TYPE_CHECKING:
    from woz_console.stages.schema import Behaviour


@dataclass(frozen=True)
class SimulationConfig:
    """A behaviour ends after duration_s once speech has ended, but never later than
    duration_s * speech_cap_factor + speech_cap_extra_s (a stuck TTS must not hold the queue)."""

    speech_cap_factor: float = 2.0
    speech_cap_extra_s: float = 5.0


class SimulatedBrian(RobotBackend):
    """A humanoid model that waves, points, crosses its arms, ... and reports "done" on poll().

    Time comes from ``clock`` (monotonic seconds); pose_at(t) uses the same clock.
    """

    name = "simulated Brian"

    def __init__(self, *, clock: Callable[[], float] = time.monotonic, speaker: Speaker | None = None,
                 speech: bool = True, speech_config: SpeechConfig = SpeechConfig(),
                 dims: BodyDimensions = BodyDimensions(), config: SimulationConfig = SimulationConfig()) -> None:
        super().__init__()
        self.clock, self.dims, self.config = clock, dims, config
        self.speaker = speaker if speaker is not None else make_speaker(speech_config, enabled=speech)
        self._lock = threading.Lock()
        now = clock()
        self._gesture, self._expression, self._text = "none", "neutral", ""
        self._behaviour: Behaviour | None = None
        self._started_s = now
        self._changed_s = now
        self._from = Posture.of("none", "neutral", 0.0)

    # ---- RobotBackend ---------------------------------------------------------------------
    def perform(self, behaviour: Behaviour, text: str) -> None:
        with self._lock:
            now = self.clock()
            self._retarget_locked(now, behaviour.gesture, behaviour.expression)
            self._behaviour, self._text, self._started_s = behaviour, text, now
        self.speaker.say(text) if text else self.speaker.stop()

    def stop(self) -> None:
        self.speaker.stop()
        with self._lock:
            self._retarget_locked(self.clock(), "none", "neutral")
            self._behaviour, self._text = None, ""

    def state(self) -> RobotState:
        with self._lock:
            b, text, now = self._behaviour, self._text, self.clock()
            gesture, expression = self._gesture, self._expression
            speaking = self._speaking_locked(now)
        return RobotState(busy=b is not None, behaviour_id=b.id if b else None, gesture=gesture,
                          expression=expression, speech_text=text, speaking=speaking, connected=True)

    def poll(self) -> None:
        done: str | None = None
        with self._lock:
            b, now = self._behaviour, self.clock()
            if b is not None:
                elapsed = now - self._started_s
                cap = b.duration_s * self.config.speech_cap_factor + self.config.speech_cap_extra_s
                if elapsed >= b.duration_s and (not self.speaker.speaking() or elapsed >= cap):
                    done = b.id
                    self._behaviour, self._text = None, ""
                    keep = self._gesture if self._gesture in HOLD_GESTURES else "none"
                    self._retarget_locked(now, keep, self._expression)
        if done is not None:
            if self.speaker.speaking():
                self.speaker.stop()  # hit the cap
            self._report(RobotReport("done", done))

    def close(self) -> None:
        self.stop()
        self.speaker.close()

    # ---- drawing --------------------------------------------------------------------------
    def pose_at(self, t_s: float) -> BrianPose:
        """The pose at clock time t_s (use the robot's clock; pose() is "now")."""
        with self._lock:
            posture = self._posture_locked(t_s)
            gesture, expression, text = self._gesture, self._expression, self._text
            speaking = self._speaking_locked(t_s)
        return build_pose(posture, t_s=t_s, gesture=gesture, expression=expression,
                          speech_text=text, speaking=speaking, dims=self.dims)

    def pose(self) -> BrianPose:
        return self.pose_at(self.clock())

    # ---- internals ------------------------------------------------------------------------
    def _posture_locked(self, t_s: float) -> Posture:
        since = t_s - self._changed_s
        target = Posture.of(self._gesture, self._expression, since)
        return self._from.blend(target, smoothstep(since / TRANSITION_S))

    def _retarget_locked(self, now: float, gesture: str, expression: str) -> None:
        self._from = self._posture_locked(now)  # start the blend where Brian is now
        self._gesture, self._expression, self._changed_s = gesture, expression, now

    def _speaking_locked(self, now: float) -> bool:
        if self._behaviour is None or not self._text:
            return False
        spoken_s = min(self._behaviour.duration_s, estimate_speech_s(self._text))
        return self.speaker.speaking() or now - self._started_s < spoken_s
