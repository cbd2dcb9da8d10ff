"""The per-frame joints JSONL reader: the documented format, Kinect SDK names/frame, broken files."""

import json

import numpy as np
import pytest

from kinect_io.errors import InputError
from woz_console.skeleton.joints import read_joints_jsonl


def _write(path, lines):
    path.write_text("\n".join(lines) + "\n")
    return path


def test_reads_camera_frame_and_kinect_sdk_frame(tmp_path):
    p = _write(tmp_path / "j.jsonl", [
        "# exported from a test",
        json.dumps({"t_s": 1.0, "frame_index": 3, "joints": {"head": [0.1, -0.5, 2.0], "hand_left": None}}),
        json.dumps({"t_s": 1.1, "frame": "kinect_sdk", "joints": {"ShoulderLeft": [0.2, 0.3, 2.0]},
                    "confidence": {"ShoulderLeft": 0.5}}),
    ])
    a, b = read_joints_jsonl(p)
    assert a.frame_index == 3 and np.allclose(a.joints["head"], [0.1, -0.5, 2.0])
    assert "hand_left" not in a.joints
    # SDK skeleton space (x to the sensor's left, y up) -> camera frame (x right, y down)
    assert np.allclose(b.joints["shoulder_left"], [-0.2, -0.3, 2.0])
    assert b.confidence["shoulder_left"] == 0.5


@pytest.mark.parametrize("line,needle", [
    ('{"t_s": 1.0, "joints": {"head": [1, 2]}}', "3 finite numbers"),
    ('{"joints": {}}', "missing field 't_s'"),
    ('{"t_s": 1.0, "joints": {"knee": [1, 2, 3]}}', "unknown joint 'knee'"),
    ('{"t_s": 1.0, "joints": {"head": [1, 2, 3]', "not valid JSON"),
    ('{"t_s": 1.0, "frame": "world", "joints": {}}', "field 'frame'"),
    ('[1, 2, 3]', "expected a JSON object"),
])
def test_broken_lines_name_file_and_line(tmp_path, line, needle):
    p = _write(tmp_path / "bad.jsonl", ['{"t_s": 0.5, "joints": {}}', line])
    with pytest.raises(InputError) as err:
        read_joints_jsonl(p)
    msg = str(err.value)
    assert f"{p}:2" in msg and needle in msg and "\n" not in msg


def test_time_going_backwards_is_an_error(tmp_path):
    p = _write(tmp_path / "j.jsonl", ['{"t_s": 2.0, "joints": {}}', '{"t_s": 1.0, "joints": {}}'])
    with pytest.raises(InputError, match="earlier than the previous"):
        read_joints_jsonl(p)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read joints file"):
        read_joints_jsonl(tmp_path / "nope.jsonl")
