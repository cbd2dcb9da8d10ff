"""The four stage scripts parse, validate together and say what Section III of the paper says."""

from pathlib import Path

import pytest

from woz_console.stages import EXPRESSIONS, GESTURES, default_stage_dir, load_stage, load_stages
from woz_console.stages.schema import SPEECH_WORDS_PER_S

STAGE_DIR = Path(__file__).resolve().parents[2] / "stage_scripts"
SCRIPTS = sorted(STAGE_DIR.glob("*.toml"))


def _by_id():
    return {s.id: s for s in load_stages(STAGE_DIR)}


def test_default_dir_is_the_repo_stage_scripts():
    assert default_stage_dir() == STAGE_DIR


def test_four_stages_in_study_order():
    assert [s.id for s in load_stages(STAGE_DIR)] == ["introduction", "instruction", "memory", "repetitive"]
    assert [s.order for s in load_stages(STAGE_DIR)] == [1, 2, 3, 4]


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_each_script_parses_cites_the_paper_and_fits_its_speech(path):
    stage = load_stage(path)
    assert stage.id == path.stem
    assert "Section III" in path.read_text().split("[stage]")[0]
    for b in stage.behaviours:
        assert b.gesture in GESTURES and b.expression in EXPRESSIONS
        words = len(b.render(stage.slots).split())
        # the scripted duration leaves time to say the text at the TTS pace
        assert b.duration_s >= words / SPEECH_WORDS_PER_S, (b.id, b.duration_s, words)


def test_hotkeys_unique_across_all_stages():
    keys = [item.hotkey.lower() for s in load_stages(STAGE_DIR) for item in (*s.behaviours, *s.loops)
            if item.hotkey]
    assert len(keys) == len(set(keys)) and len(keys) > 20


def test_introduction_matches_section_iii_1():
    intro = _by_id()["introduction"]
    speech = " ".join(b.speech for b in intro.behaviours)
    assert "Do you read? What is your favorite book?" in speech
    assert "That sounds great." in speech
    assert "socially assistive robot" in speech
    gestures = {b.gesture for b in intro.behaviours}
    assert {"wave", "point"} <= gestures
    assert len({b.expression for b in intro.behaviours}) >= 3  # "various facial expressions"


def test_instruction_is_a_complete_picnic_table_assembly_with_neutral_face():
    stage = _by_id()["instruction"]
    steps = [b for b in stage.behaviours if b.id.startswith("step_")]
    assert 10 <= len(steps) <= 15
    assert all(b.expression == "neutral" for b in stage.behaviours)
    text = " ".join(b.speech for b in stage.behaviours).lower()
    assert "picnic table" in text
    for part in ("legs", "cleat", "seat support", "tabletop boards", "seat boards", "braces", "bolt"):
        assert part in text, part
    numbers = ["one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
               "eleven", "twelve", "thirteen", "fourteen"][:len(steps)]
    assert [b.speech.split(".")[0] for b in steps] == [f"Step {n}" for n in numbers]


def test_memory_matches_section_iii_3():
    mem = _by_id()["memory"]
    assert dict(mem.slots) == {"object1": "apple", "object2": "table", "object3": "penny"}
    give = mem.behaviour("give_objects")
    assert give.slots == ("object1", "object2", "object3")
    assert "apple, table, penny" in give.render(mem.slots)
    assert any(b.speech == "What is a happy memory from your childhood?" for b in mem.behaviours)
    (timer,) = mem.timers
    assert timer.start_on == "give_objects" and timer.due_after_s == 240 and timer.cue_behaviour == "ask_recall"
    correct, wrong = mem.behaviour(mem.outcomes["correct"]), mem.behaviour(mem.outcomes["wrong"])
    assert (correct.speech, correct.expression) == ("That is correct!", "smile")
    assert (wrong.speech, wrong.expression) == ("Sorry that is wrong.", "sad")


def test_repetitive_matches_section_iii_4():
    rep = _by_id()["repetitive"]
    (loop,) = rep.loops
    assert loop.duration_s == 300
    spoken = [rep.behaviour(b).speech for b in loop.behaviours]
    assert spoken == ["Please spell the word world.", "Now please spell the word world backwards."]
    assert all((b.gesture, b.expression) == ("cross_arms", "neutral") for b in rep.behaviours)
