"""scripts/make_dataset.py: a synthetic scenario written to TUM + labels reads back frame for frame."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np

from kinect_io.source import open_source
from kinect_io.synthetic import open_synthetic

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("make_dataset", ROOT / "scripts" / "make_dataset.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def test_dataset_round_trip(tmp_path, capsys):
    tool = _tool()
    out = tmp_path / "ds"
    assert tool.main(["synthetic:hold_grasp_other_elbow?seed=2", "--out", str(out), "--frames", "4"]) == 0
    src = open_source(str(out), realtime=False)
    frames = list(src)
    assert len(frames) == 4
    lines = [json.loads(s) for s in (out / "labels.jsonl").read_text().splitlines()]
    assert [r["index"] for r in lines] == [0, 1, 2, 3]
    ref = open_synthetic("hold_grasp_other_elbow?seed=2", realtime=False)
    for f, rec in zip(frames, lines):
        want = ref.read_frame(rec["index"])
        assert abs(f.t_s - rec["timestamp"]) < 1e-6
        assert np.array_equal(f.rgb, want.rgb)
        assert np.abs(f.depth_m - want.depth_m).max() <= 1.0 / 5000  # TUM stores mm/5
        lab = cv2.imread(str(out / rec["label_png"]), cv2.IMREAD_UNCHANGED)
        assert lab.dtype == np.uint8 and np.array_equal(lab, want.ground_truth.labels)
        assert rec["arm_config"] == "grasp_other_elbow" and rec["held"] and rec["level"] == "IV"
        assert set(rec["ellipsoids"]) >= {"head", "upper_trunk", "left_lower_arm"}
    holds = [json.loads(s) for s in (out / "holds.jsonl").read_text().splitlines()]
    assert len(holds) == 1 and holds[0]["finer"] == lines[0]["finer"]
    meta = json.loads((out / "scenario.json").read_text())
    assert meta["frames"] == 4 and meta["labels_format_version"] == 1


def test_dataset_errors_are_one_line(tmp_path, capsys):
    tool = _tool()
    assert tool.main(["study", "--out", str(tmp_path / "a")]) == 2  # endless without --duration
    assert tool.main(["nope", "--out", str(tmp_path / "b"), "--frames", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "endless" in err[0] and "unknown scenario" in err[1]
