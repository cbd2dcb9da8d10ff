"""Malformed stage scripts give one-line errors naming file, line and field."""

from pathlib import Path

import pytest

from kinect_io.errors import InputError
from woz_console.stages import StageScriptError, load_stage, load_stages

GOOD = '''\
[stage]
id = "demo"
title = "Demo"
order = 1

[slots]
object1 = "apple"

[[behaviours]]
id = "hello"
label = "Hello"
speech = "Hello, remember {object1}."
gesture = "wave"
expression = "smile"
duration_s = 3.0
hotkey = "q"

[[behaviours]]
id = "bye"
label = "Bye"
speech = "Goodbye."
duration_s = 2
'''


def _write(tmp_path: Path, text: str, name: str = "demo.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(tmp_path: Path, text: str) -> StageScriptError:
    path = _write(tmp_path, text)
    with pytest.raises(StageScriptError) as info:
        load_stage(path)
    err = info.value
    assert isinstance(err, InputError)
    assert "\n" not in str(err)
    assert str(path) in str(err)
    return err


def _line_of(text: str, needle: str, nth: int = 1) -> int:
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    return hits[nth - 1]


def test_good_script_loads(tmp_path):
    stage = load_stage(_write(tmp_path, GOOD))
    assert stage.id == "demo" and [b.id for b in stage.behaviours] == ["hello", "bye"]
    hello = stage.behaviours[0]
    assert hello.slots == ("object1",) and hello.render(stage.slots) == "Hello, remember apple."
    bye = stage.behaviours[1]
    assert (bye.gesture, bye.expression, bye.hotkey, bye.duration_s) == ("none", "neutral", None, 2.0)


def test_toml_syntax_error_names_line(tmp_path):
    text = GOOD.replace('label = "Bye"', 'label = "Bye')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'label = "Bye')
    assert "TOML syntax error" in str(err)
    assert f":{err.line}:" in str(err)


def test_missing_field_names_the_table_and_field(tmp_path):
    text = GOOD.replace('duration_s = 2\n', '')
    err = _error(tmp_path, text)
    assert err.field == 'behaviours[1] ("bye").duration_s'
    assert "missing required field" in str(err)
    assert err.line == _line_of(text, "[[behaviours]]", nth=2)


def test_wrong_type_names_the_key_line(tmp_path):
    text = GOOD.replace("duration_s = 3.0", 'duration_s = "three"')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'duration_s = "three"')
    assert err.field.endswith(".duration_s") and "must be a number" in str(err)


def test_boolean_is_not_a_number(tmp_path):
    err = _error(tmp_path, GOOD.replace("duration_s = 3.0", "duration_s = true"))
    assert "boolean" in str(err)


def test_unknown_gesture_lists_the_vocabulary(tmp_path):
    text = GOOD.replace('gesture = "wave"', 'gesture = "juggle"')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'gesture = "juggle"')
    assert err.field == 'behaviours[0] ("hello").gesture'
    assert "'juggle'" in str(err) and "cross_arms" in str(err)


def test_unknown_expression(tmp_path):
    err = _error(tmp_path, GOOD.replace('expression = "smile"', 'expression = "grin"'))
    assert err.field.endswith(".expression") and "smile" in str(err)


def test_duplicate_behaviour_id(tmp_path):
    text = GOOD.replace('id = "bye"', 'id = "hello"')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'id = "hello"', nth=2)
    assert "duplicate id 'hello'" in str(err)


def test_duplicate_hotkey_within_a_stage(tmp_path):
    text = GOOD.replace('duration_s = 2\n', 'duration_s = 2\nhotkey = "Q"\n')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'hotkey = "Q"')
    assert err.field.endswith(".hotkey") and "already used" in str(err)


def test_duplicate_hotkey_across_stages(tmp_path):
    _write(tmp_path, GOOD, "a.toml")
    other = GOOD.replace('id = "demo"', 'id = "other"').replace("order = 1", "order = 2")
    other = other.replace('id = "hello"', 'id = "hello2"').replace('id = "bye"', 'id = "bye2"')
    _write(tmp_path, other, "b.toml")
    with pytest.raises(StageScriptError) as info:
        load_stages(tmp_path)
    msg = str(info.value)
    assert "b.toml" in msg and "a.toml" in msg and "hotkey 'q'" in msg
    assert info.value.line == _line_of(other, 'hotkey = "q"')


def test_duplicate_behaviour_id_across_stages(tmp_path):
    _write(tmp_path, GOOD, "a.toml")
    other = GOOD.replace('id = "demo"', 'id = "other"').replace("order = 1", "order = 2")
    other = other.replace('hotkey = "q"', 'hotkey = "w"')
    _write(tmp_path, other, "b.toml")
    with pytest.raises(StageScriptError, match=r"b\.toml:\d+: behaviours\[0\] \(\"hello\"\)\.id: id 'hello' is also used"):
        load_stages(tmp_path)


def test_slot_without_default(tmp_path):
    text = GOOD.replace("remember {object1}", "remember {object2}")
    err = _error(tmp_path, text)
    assert "{object2}" in str(err) and err.field.endswith(".speech")


def test_malformed_slot(tmp_path):
    err = _error(tmp_path, GOOD.replace("remember {object1}", "remember {object1!r}"))
    assert "plain name" in str(err)


def test_unknown_field_is_a_typo(tmp_path):
    text = GOOD.replace('label = "Bye"', 'label = "Bye"\ndurations = 3')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, "durations = 3") and "unknown field" in str(err)


def test_hotkey_must_be_one_key(tmp_path):
    err = _error(tmp_path, GOOD.replace('hotkey = "q"', 'hotkey = "ctrl+q"'))
    assert "one printable" in str(err)


def test_missing_stage_table(tmp_path):
    err = _error(tmp_path, GOOD.replace("[stage]", "[stag]"))
    assert "unknown top-level key" in str(err) or "missing table [stage]" in str(err)


def test_timer_must_reference_a_behaviour(tmp_path):
    text = GOOD + '\n[[timers]]\nid = "recall"\nlabel = "Recall"\nstart_on = "nope"\ndue_after_s = 240\n'
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'start_on = "nope"') and "no behaviour 'nope'" in str(err)


def test_loop_must_reference_behaviours(tmp_path):
    text = GOOD + '\n[[loops]]\nid = "spin"\nlabel = "Spin"\nbehaviours = ["hello", "ghost"]\nduration_s = 10\n'
    err = _error(tmp_path, text)
    assert err.field == 'loops[0] ("spin").behaviours' and "'ghost'" in str(err)


def test_outcome_must_reference_a_behaviour(tmp_path):
    text = GOOD.replace("[slots]", '[outcomes]\ncorrect = "yay"\n\n[slots]')
    err = _error(tmp_path, text)
    assert err.line == _line_of(text, 'correct = "yay"') and err.field == "outcomes.correct"


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(StageScriptError, match="cannot read"):
        load_stage(tmp_path / "absent.toml")
    with pytest.raises(StageScriptError, match="directory not found"):
        load_stages(tmp_path / "nowhere")
    with pytest.raises(StageScriptError, match="no stage scripts"):
        load_stages(tmp_path)


def test_reserved_say_id(tmp_path):
    err = _error(tmp_path, GOOD.replace('id = "bye"', 'id = "say"'))
    assert "reserved" in str(err)
