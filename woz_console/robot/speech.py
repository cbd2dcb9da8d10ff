"""Text-to-speech through an espeak-ng subprocess (killable at once), or silence when absent."""

from __future__ import annotations

import glob
import logging
import os
import shutil
import subprocess
import threading
from dataclasses import dataclass
from pathlib import Path

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SpeechConfig:
    """espeak-ng settings. output: "auto" (the default audio device when one exists, else
    nowhere), "audio", "null" (synthesise to /dev/null, e.g. CI) or "wav" (to wav_path)."""

    output: str = "auto"
    voice: str = "en"
    words_per_minute: int = 150
    wav_path: str = ""
    executable: str = "espeak-ng"


def audio_output_available() -> bool:
    """True if a sound server socket or an ALSA playback device is present (no probe that can hang)."""
    if os.environ.get("PULSE_SERVER"):
        return True
    runtime = os.environ.get("XDG_RUNTIME_DIR", f"/run/user/{os.getuid()}")
    if any(Path(runtime, name).exists() for name in ("pulse/native", "pipewire-0")):
        return True
    return bool(glob.glob("/dev/snd/pcmC*D*p"))


class Speaker:
    """Silent speaker: the base behaviour when espeak-ng is not installed."""

    name = "silent"

    def say(self, text: str) -> None:
        """Start saying ``text`` (replacing anything being said); returns at once."""

    def stop(self) -> None:
        """Stop speaking now."""

    def speaking(self) -> bool:
        return False

    def close(self) -> None:
        self.stop()


class EspeakSpeaker(Speaker):
    """Runs one espeak-ng process per utterance; stop() kills it immediately (SIGKILL)."""

    name = "espeak-ng"

    def __init__(self, config: SpeechConfig = SpeechConfig()) -> None:
        self.config = config
        self.executable = shutil.which(config.executable)
        if self.executable is None:
            raise FileNotFoundError(f"{config.executable} not found on PATH")
        output = config.output
        if output == "auto":
            output = "audio" if audio_output_available() else "null"
        self.output = output
        self._lock = threading.Lock()
        self._process: subprocess.Popen | None = None

    def _command(self) -> list[str]:
        cmd = [self.executable, "-v", self.config.voice, "-s", str(self.config.words_per_minute)]
        if self.output == "null":
            cmd += ["-w", os.devnull]
        elif self.output == "wav":
            cmd += ["-w", self.config.wav_path or os.devnull]
        return cmd  # text comes on stdin: no argument parsing of the operator's words

    def say(self, text: str) -> None:
        self.stop()
        try:
            process = subprocess.Popen(self._command(), stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL, start_new_session=True)
        except OSError as exc:
            log.warning("espeak-ng could not start: %s", exc)
            return
        try:
            assert process.stdin is not None
            process.stdin.write(text.encode("utf-8"))
            process.stdin.close()
        except OSError:  # it died at once (e.g. broken audio); speaking() reports False
            pass
        with self._lock:
            self._process = process

    @property
    def process(self) -> subprocess.Popen | None:
        """The current espeak-ng process (None after stop()), for tests and diagnostics."""
        with self._lock:
            return self._process

    def stop(self) -> None:
        with self._lock:
            process, self._process = self._process, None
        if process is not None and process.poll() is None:
            process.kill()
            try:
                process.wait(timeout=1.0)
            except subprocess.TimeoutExpired:  # pragma: no cover - SIGKILL is not ignorable
                log.warning("espeak-ng pid %d did not exit after SIGKILL", process.pid)
        elif process is not None:
            process.wait()  # already exited: reap it

    def speaking(self) -> bool:
        with self._lock:
            return self._process is not None and self._process.poll() is None


def make_speaker(config: SpeechConfig = SpeechConfig(), *, enabled: bool = True) -> Speaker:
    """espeak-ng when installed and enabled, otherwise the silent speaker."""
    if enabled and shutil.which(config.executable):
        return EspeakSpeaker(config)
    return Speaker()
