"""Loads and validates stage scripts (TOML), reporting errors with file, line and field."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable

from kinect_io.errors import InputError
from woz_console.stages.schema import (EXPRESSIONS, GESTURES, Behaviour, Loop, Stage, Timer,
                                       speech_slots)

_ID_RE = re.compile(r"^[a-z][a-z0-9_]*$")
_RESERVED_IDS = ("say",)  # runner.SAY_BEHAVIOUR_ID
_TOP_KEYS = ("stage", "slots", "outcomes", "behaviours", "timers", "loops")


class StageScriptError(InputError):
    """A stage script is malformed. str() is one line: ``file:line: field: problem``."""

    def __init__(self, path: str | Path, line: int | None, field: str, problem: str) -> None:
        self.path, self.line, self.field, self.problem = str(path), line, field, problem
        where = f"{self.path}:{line}" if line else self.path
        super().__init__(f"{where}: {field}: {problem}" if field else f"{where}: {problem}")


class _Lines:
    """Finds the TOML line of a key so schema errors can point at it (tomllib keeps no positions)."""

    def __init__(self, text: str) -> None:
        self.lines = text.splitlines()

    def _header_lines(self, table: str, array: bool) -> list[int]:
        pattern = re.compile(r"^\s*\[\[\s*%s\s*\]\]" % re.escape(table) if array
                             else r"^\s*\[\s*%s\s*\]" % re.escape(table))
        return [i for i, line in enumerate(self.lines) if pattern.match(line)]

    def find(self, table: str | None, key: str | None = None, *, index: int | None = None) -> int | None:
        """1-based line of ``key`` inside ``[table]`` (or ``[[table]]`` number ``index``)."""
        if table is None:
            start, end = 0, self._next_header(0)
        else:
            headers = self._header_lines(table, array=index is not None)
            pick = index if index is not None else 0
            if pick >= len(headers):
                return self._key_line(0, len(self.lines), table)  # e.g. inline `table = [...]`
            start, end = headers[pick], self._next_header(headers[pick] + 1)
            if key is None:
                return start + 1
        if key is None:
            return None
        found = self._key_line(start, end, key)
        return found if found is not None else (start + 1 if table is not None else None)

    def _next_header(self, start: int) -> int:
        for i in range(start, len(self.lines)):
            if re.match(r"^\s*\[", self.lines[i]):
                return i
        return len(self.lines)

    def _key_line(self, start: int, end: int, key: str) -> int | None:
        pattern = re.compile(r'^\s*"?%s"?\s*=' % re.escape(key))
        for i in range(start, end):
            if pattern.match(self.lines[i]):
                return i + 1
        return None


class _Checker:
    def __init__(self, path: Path, text: str) -> None:
        self.path, self.where = path, _Lines(text)

    def fail(self, table: str | None, key: str | None, field: str, problem: str, index: int | None = None):
        raise StageScriptError(self.path, self.where.find(table, key, index=index), field, problem)

    def table(self, data: dict, name: str, required: bool) -> dict:
        value = data.get(name, None)
        if value is None:
            if required:
                self.fail(None, None, f"[{name}]", f"missing table [{name}]")
            return {}
        if not isinstance(value, dict):
            self.fail(None, name, name, f"must be a table [{name}], not {_type(value)}")
        return value

    def array(self, data: dict, name: str) -> list[dict]:
        value = data.get(name, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            self.fail(None, name, name, f"must be an array of tables [[{name}]]")
        return value

    def fields(self, entry: dict, spec: dict[str, tuple[type | tuple, bool]], table: str,
               index: int | None, label: str) -> dict[str, Any]:
        """Checks the keys of one table against {key: (types, required)}; returns the values."""
        for key in entry:
            if key not in spec:
                self.fail(table, key, f"{label}.{key}",
                          f"unknown field; allowed: {', '.join(spec)}", index)
        out: dict[str, Any] = {}
        for key, (types, required) in spec.items():
            if key not in entry:
                if required:
                    self.fail(table, None, f"{label}.{key}", "missing required field", index)
                continue
            value = entry[key]
            if isinstance(value, bool) and bool not in _as_tuple(types):
                self.fail(table, key, f"{label}.{key}", f"must be {_names(types)}, not a boolean", index)
            if not isinstance(value, types):
                self.fail(table, key, f"{label}.{key}", f"must be {_names(types)}, not {_type(value)}", index)
            out[key] = value
        return out


def _as_tuple(types: type | tuple) -> tuple:
    return types if isinstance(types, tuple) else (types,)


def _names(types: type | tuple) -> str:
    if _as_tuple(types) == _NUM:
        return "a number"
    names = {str: "a string", int: "an integer", float: "a number", list: "a list", bool: "true/false"}
    return " or ".join(dict.fromkeys(names.get(t, t.__name__) for t in _as_tuple(types)))


def _type(value: Any) -> str:
    return {str: "a string", int: "an integer", float: "a number", list: "a list", dict: "a table",
            bool: "a boolean"}.get(type(value), type(value).__name__)


_NUM = (int, float)
_BEHAVIOUR_SPEC = {"id": (str, True), "label": (str, True), "speech": (str, False),
                   "gesture": (str, False), "expression": (str, False), "duration_s": (_NUM, True),
                   "hotkey": (str, False), "repeat": (int, False)}
_TIMER_SPEC = {"id": (str, True), "label": (str, True), "start_on": (str, True),
               "due_after_s": (_NUM, True), "cue_behaviour": (str, False)}
_LOOP_SPEC = {"id": (str, True), "label": (str, True), "behaviours": (list, True),
              "duration_s": (_NUM, True), "gap_s": (_NUM, False), "hotkey": (str, False)}
_STAGE_SPEC = {"id": (str, True), "title": (str, True), "order": (int, True), "description": (str, False)}


def load_stage(path: str | Path) -> Stage:
    """Parse and validate one stage script; raises StageScriptError naming file, line and field."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise StageScriptError(path, None, "", f"cannot read the stage script ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise StageScriptError(path, None, "", "is not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        line = int(match.group(1)) if match else None
        problem = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
        col = f" (column {match.group(2)})" if match else ""
        raise StageScriptError(path, line, "", f"TOML syntax error: {problem}{col}") from None
    return _build(_Checker(path, text), data)


def _build(c: _Checker, data: dict) -> Stage:
    for key in data:
        if key not in _TOP_KEYS:
            c.fail(None, key, key, f"unknown top-level key; allowed: {', '.join(_TOP_KEYS)}")
    head = c.fields(c.table(data, "stage", True), _STAGE_SPEC, "stage", None, "stage")
    _check_id(c, head["id"], "stage", None, "stage.id")
    if head["order"] < 1:
        c.fail("stage", "order", "stage.order", "must be 1 or more (position in the study)")
    slots = c.table(data, "slots", False)
    for name, value in slots.items():
        if not isinstance(value, str):
            c.fail("slots", name, f"slots.{name}", f"must be a string, not {_type(value)}")

    behaviours: list[Behaviour] = []
    seen: dict[str, str] = {}
    for i, entry in enumerate(c.array(data, "behaviours")):
        behaviours.append(_behaviour(c, entry, i, slots, seen))
    timers = [_timer(c, e, i, seen) for i, e in enumerate(c.array(data, "timers"))]
    loops = [_loop(c, e, i, seen) for i, e in enumerate(c.array(data, "loops"))]
    kinds = {b.id: "behaviour" for b in behaviours}
    for t in timers:
        for key, ref in (("start_on", t.start_on), ("cue_behaviour", t.cue_behaviour)):
            if ref is not None and kinds.get(ref) != "behaviour":
                c.fail("timers", key, f'timers[{timers.index(t)}] ("{t.id}").{key}',
                       f"no behaviour {ref!r} in this stage", timers.index(t))
    for i, lp in enumerate(loops):
        for ref in lp.behaviours:
            if kinds.get(ref) != "behaviour":
                c.fail("loops", "behaviours", f'loops[{i}] ("{lp.id}").behaviours', f"no behaviour {ref!r} in this stage", i)
    outcomes = c.table(data, "outcomes", False)
    for name, ref in outcomes.items():
        if not isinstance(ref, str) or kinds.get(ref) != "behaviour":
            c.fail("outcomes", name, f"outcomes.{name}", f"must name a behaviour of this stage, not {ref!r}")
    _check_hotkeys(c, behaviours, loops)
    return Stage(id=head["id"], title=head["title"], order=head["order"],
                 description=head.get("description", ""), behaviours=tuple(behaviours),
                 timers=tuple(timers), loops=tuple(loops), slots=MappingProxyType(dict(slots)),
                 outcomes=MappingProxyType(dict(outcomes)), source_path=str(c.path))


def _check_id(c: _Checker, value: str, table: str, index: int | None, field: str) -> None:
    if not _ID_RE.match(value):
        c.fail(table, "id", field, f"{value!r} is not a valid id (lower-case letters, digits, _; starts with a letter)", index)


def _unique(c: _Checker, value: str, seen: dict[str, str], table: str, index: int, field: str) -> None:
    if value in seen:
        c.fail(table, "id", field, f"duplicate id {value!r} (already used by {seen[value]})", index)
    seen[value] = f"{table}[{index}]"


def _behaviour(c: _Checker, entry: dict, i: int, slots: dict, seen: dict[str, str]) -> Behaviour:
    label = _label("behaviours", i, entry)
    v = c.fields(entry, _BEHAVIOUR_SPEC, "behaviours", i, label)
    _check_id(c, v["id"], "behaviours", i, f"{label}.id")
    if v["id"] in _RESERVED_IDS:
        c.fail("behaviours", "id", f"{label}.id", f"{v['id']!r} is reserved for the console's free-text say", i)
    _unique(c, v["id"], seen, "behaviours", i, f"{label}.id")
    gesture, expression = v.get("gesture", "none"), v.get("expression", "neutral")
    if gesture not in GESTURES:
        c.fail("behaviours", "gesture", f"{label}.gesture", f"unknown gesture {gesture!r}; use one of {', '.join(GESTURES)}", i)
    if expression not in EXPRESSIONS:
        c.fail("behaviours", "expression", f"{label}.expression",
               f"unknown expression {expression!r}; use one of {', '.join(EXPRESSIONS)}", i)
    if v["duration_s"] <= 0:
        c.fail("behaviours", "duration_s", f"{label}.duration_s", "must be greater than 0", i)
    if v.get("repeat", 1) < 1:
        c.fail("behaviours", "repeat", f"{label}.repeat", "must be 1 or more", i)
    speech = v.get("speech", "")
    try:
        names = speech_slots(speech)
    except ValueError as exc:
        c.fail("behaviours", "speech", f"{label}.speech", str(exc), i)
    for name in names:
        if name not in slots:
            c.fail("behaviours", "speech", f"{label}.speech",
                   f"slot {{{name}}} has no default; add {name} = \"...\" under [slots]", i)
    hotkey = v.get("hotkey")
    _check_hotkey(c, hotkey, "behaviours", i, f"{label}.hotkey")
    return Behaviour(id=v["id"], label=v["label"], speech=speech, gesture=gesture,
                     expression=expression, duration_s=float(v["duration_s"]), hotkey=hotkey,
                     repeat=v.get("repeat", 1), slots=names)


def _label(table: str, i: int, entry: dict) -> str:
    """Field prefix like behaviours[3] ("ask_recall"), so the operator can find the entry."""
    item_id = entry.get("id")
    return f'{table}[{i}] ("{item_id}")' if isinstance(item_id, str) else f"{table}[{i}]"


def _check_hotkey(c: _Checker, hotkey: str | None, table: str, i: int, field: str) -> None:
    if hotkey is not None and (len(hotkey) != 1 or not hotkey.isprintable() or hotkey.isspace()):
        c.fail(table, "hotkey", field, f"{hotkey!r} must be one printable, non-space key", i)


def _timer(c: _Checker, entry: dict, i: int, seen: dict[str, str]) -> Timer:
    label = _label("timers", i, entry)
    v = c.fields(entry, _TIMER_SPEC, "timers", i, label)
    _check_id(c, v["id"], "timers", i, f"{label}.id")
    _unique(c, v["id"], seen, "timers", i, f"{label}.id")
    if v["due_after_s"] <= 0:
        c.fail("timers", "due_after_s", f"{label}.due_after_s", "must be greater than 0", i)
    return Timer(id=v["id"], label=v["label"], start_on=v["start_on"], due_after_s=float(v["due_after_s"]),
                 cue_behaviour=v.get("cue_behaviour"))


def _loop(c: _Checker, entry: dict, i: int, seen: dict[str, str]) -> Loop:
    label = _label("loops", i, entry)
    v = c.fields(entry, _LOOP_SPEC, "loops", i, label)
    _check_id(c, v["id"], "loops", i, f"{label}.id")
    _unique(c, v["id"], seen, "loops", i, f"{label}.id")
    if not v["behaviours"] or not all(isinstance(b, str) for b in v["behaviours"]):
        c.fail("loops", "behaviours", f"{label}.behaviours", "must be a non-empty list of behaviour ids", i)
    if v["duration_s"] <= 0:
        c.fail("loops", "duration_s", f"{label}.duration_s", "must be greater than 0", i)
    if v.get("gap_s", 1.0) < 0:
        c.fail("loops", "gap_s", f"{label}.gap_s", "must be 0 or more", i)
    _check_hotkey(c, v.get("hotkey"), "loops", i, f"{label}.hotkey")
    return Loop(id=v["id"], label=v["label"], behaviours=tuple(v["behaviours"]),
                duration_s=float(v["duration_s"]), gap_s=float(v.get("gap_s", 1.0)), hotkey=v.get("hotkey"))


def _check_hotkeys(c: _Checker, behaviours: list[Behaviour], loops: list[Loop]) -> None:
    used: dict[str, str] = {}
    entries = [("behaviours", i, b.id, b.hotkey) for i, b in enumerate(behaviours)]
    entries += [("loops", i, lp.id, lp.hotkey) for i, lp in enumerate(loops)]
    for table, i, item_id, key in entries:
        if key is None:
            continue
        if key.lower() in used:
            c.fail(table, "hotkey", f"{table}[{i}] (\"{item_id}\").hotkey",
                   f"hotkey {key!r} is already used by {used[key.lower()]}", i)
        used[key.lower()] = repr(item_id)


def _hotkey_line(stage: Stage, item_id: str) -> int | None:
    text = Path(stage.source_path).read_text(encoding="utf-8")
    lines = _Lines(text)
    for table, items in (("behaviours", stage.behaviours), ("loops", stage.loops)):
        for i, item in enumerate(items):
            if item.id == item_id:
                return lines.find(table, "hotkey", index=i)
    return None


def default_stage_dir() -> Path:
    """The repository's stage_scripts/ (the four stages of Section III)."""
    return Path(__file__).resolve().parents[2] / "stage_scripts"


def load_stages(directory: str | Path) -> list[Stage]:
    """Load every ``*.toml`` in ``directory``, validated together, in study order.

    Across files: stage ids and orders are unique, behaviour/loop ids are unique (events name
    them without the stage) and hotkeys are unique (case-insensitive).
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise StageScriptError(directory, None, "", "stage script directory not found; pass --stages DIR")
    paths = sorted(directory.glob("*.toml"))
    if not paths:
        raise StageScriptError(directory, None, "", "no stage scripts (*.toml) in this directory")
    stages = sorted((load_stage(p) for p in paths), key=lambda s: s.order)
    _check_across(stages)
    return stages


def _check_across(stages: Iterable[Stage]) -> None:
    ids: dict[str, Stage] = {}
    orders: dict[int, Stage] = {}
    items: dict[str, Stage] = {}
    keys: dict[str, tuple[Stage, str]] = {}
    for s in stages:
        where = _Lines(Path(s.source_path).read_text(encoding="utf-8"))
        if s.id in ids:
            raise StageScriptError(s.source_path, where.find("stage", "id"), "stage.id",
                                   f"duplicate stage id {s.id!r} (also in {ids[s.id].source_path})")
        if s.order in orders:
            raise StageScriptError(s.source_path, where.find("stage", "order"), "stage.order",
                                   f"order {s.order} is also used by {orders[s.order].source_path}")
        ids[s.id], orders[s.order] = s, s
        for table, entries in (("behaviours", s.behaviours), ("loops", s.loops)):
            for i, item in enumerate(entries):
                if item.id in items:
                    raise StageScriptError(s.source_path, where.find(table, "id", index=i), f'{table}[{i}] ("{item.id}").id',
                                           f"id {item.id!r} is also used in {items[item.id].source_path}")
                items[item.id] = s
                if item.hotkey is not None:
                    k = item.hotkey.lower()
                    if k in keys:
                        other, other_id = keys[k]
                        raise StageScriptError(
                            s.source_path, where.find(table, "hotkey", index=i), f"{table}[{i}] (\"{item.id}\").hotkey",
                            f"hotkey {item.hotkey!r} is also used by {other_id!r} in "
                            f"{other.source_path}:{_hotkey_line(other, other_id)}")
                    keys[k] = (s, item.id)
