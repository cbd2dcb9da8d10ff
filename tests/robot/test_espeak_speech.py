"""A real espeak-ng process speaks the behaviour's text and stop() kills it at once."""

import shutil
import signal
import time

import pytest

from woz_console.robot import EspeakSpeaker, SimulatedBrian, SpeechConfig, make_speaker
from woz_console.stages import Behaviour

pytestmark = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed")

LONG_TEXT = " ".join(["Step one. Lay out all of the parts on a flat, open surface."] * 400)


def _wait_until(predicate, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def test_espeak_synthesises_to_a_wav_file(tmp_path):
    wav = tmp_path / "hello.wav"
    speaker = EspeakSpeaker(SpeechConfig(output="wav", wav_path=str(wav)))
    speaker.say("That is correct!")
    process = speaker.process
    assert process.wait(timeout=10) == 0
    data = wav.read_bytes()
    assert data[:4] == b"RIFF" and len(data) > 5000  # real audio, not an empty file
    speaker.close()


def test_stop_kills_the_running_espeak_process():
    speaker = EspeakSpeaker(SpeechConfig(output="null"))
    speaker.say(LONG_TEXT)
    process = speaker.process
    assert process is not None and process.poll() is None and speaker.speaking()
    assert "espeak-ng" in process.args[0]
    t0 = time.monotonic()
    speaker.stop()
    assert process.returncode == -signal.SIGKILL
    assert time.monotonic() - t0 < 1.0
    assert not speaker.speaking() and speaker.process is None


def test_simulated_brian_speaks_through_espeak_and_stop_kills_it():
    brian = SimulatedBrian(speech_config=SpeechConfig(output="null"))
    assert isinstance(brian.speaker, EspeakSpeaker)
    behaviour = Behaviour(id="long", label="long", speech=LONG_TEXT, duration_s=1.0)
    brian.perform(behaviour, LONG_TEXT)
    process = brian.speaker.process
    assert process.poll() is None
    brian.stop()
    assert process.returncode == -signal.SIGKILL
    brian.close()


def test_a_new_utterance_replaces_the_old_one():
    speaker = EspeakSpeaker(SpeechConfig(output="null"))
    speaker.say(LONG_TEXT)
    first = speaker.process
    speaker.say("Okay.")
    assert first.returncode == -signal.SIGKILL
    assert _wait_until(lambda: not speaker.speaking())
    speaker.close()


def test_auto_output_does_not_hang_without_an_audio_device():
    speaker = make_speaker(SpeechConfig(output="auto"))
    speaker.say("Hello.")
    assert _wait_until(lambda: not speaker.speaking(), timeout_s=10)
    speaker.close()


def test_disabled_speech_is_silent():
    assert make_speaker(enabled=False).name == "silent"
