"""scripts/evaluate.py as a user runs it: a two-hold synthetic set end to end, its report and its JSON."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "evaluate.py"


def _run(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=REPO)


def _strict(text: str):
    def refuse(name: str):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def test_two_hold_set_is_scored_and_written_as_strict_json(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    # seed 5, one person with one pose: the start pose (at_sides) and one more hold
    proc = _run("--poses", "1", "--per-person", "1", "--seed", "5", "--json", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = proc.stdout
    assert "ellipsoid (paper seg)" in report and "ellipsoid (oracle seg)" in report
    assert "segmentation IoU" in report
    data = _strict(out.read_text())
    assert data["spec"] == "eval?seed=5&poses=1&per_person=1"
    assert len(data["holds"]) == 2
    for row in ("paper", "oracle"):
        r = data["results"][row]
        assert r["all"]["n_holds"] == 2
        assert 0.0 <= r["all"]["found_pct"] <= 100.0
        assert r["phantoms"] >= 0
    # ground-truth labels give both holds (the start pose and a held pose)
    assert data["results"]["oracle"]["all"]["found_pct"] == 100.0
    iou = data["results"]["paper"]["iou"]
    assert set(iou) >= {"head", "upper_trunk", "lower_trunk", "left_lower_arm", "right_lower_arm"}
    assert all(v is None or 0.0 <= v <= 1.0 for v in iou.values())
    # the start pose at ~2.6 m is segmented well enough that the head is found where it is
    assert iou["head"] is not None and iou["head"] > 0.5


def test_unknown_method_is_one_line_and_exit_2() -> None:
    proc = _run("--methods", "ellipsoid,nonsense", timeout=120)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "nonsense" in lines[0] and "available" in lines[0]
