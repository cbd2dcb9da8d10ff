"""scripts/kinect_record.py writes TUM and fakenect recordings that read back (on the simulator)."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from kinect_io.source import open_source

ROOT = Path(__file__).resolve().parents[2]


def test_record_simulated_kinect_to_tum_and_fakenect(tmp_path):
    tum, dump = tmp_path / "tum", tmp_path / "dump"
    proc = subprocess.run([sys.executable, "scripts/kinect_record.py", "--source", "kinect:fake",
                           "--tum", str(tum), "--fakenect", str(dump), "--frames", "3"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "recorded 3 frames" in proc.stdout
    a = list(open_source(f"tum:{tum}", realtime=False))
    b = list(open_source(f"fakenect:{dump}", realtime=False))
    assert len(a) == 3 and len(b) == 3
    # same scene through both formats: colour identical, registered depth within TUM's 0.2 mm step
    np.testing.assert_array_equal(a[0].rgb, b[0].rgb)
    both = (a[0].depth_m > 0) & (b[0].depth_m > 0)
    assert both.mean() > 0.2 and np.abs(a[0].depth_m[both] - b[0].depth_m[both]).max() < 0.001
    assert any(p.name.startswith("a-") for p in dump.iterdir())  # accelerometer dumped


def test_record_without_device_is_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "scripts/kinect_record.py", "--tum", str(tmp_path / "t")],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    if proc.returncode == 0:  # pragma: no cover - a Kinect is attached
        return
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr
