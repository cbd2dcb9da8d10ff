"""Synthetic scene render rate on one core: per-frame ms (held vs transition frames) and fps of the default study.

Reports wall-clock and process CPU time per frame: on a shared machine the wall clock includes
waiting for a core, the CPU time is what one core spends on a frame.
"""

from __future__ import annotations

import os

# One core: no helper threads in OpenCV / BLAS (set before they are first used).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import statistics  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

NAME = "synthetic"
DESCRIPTION = "synthetic study render, single thread, 640x480 (target >= 30 fps: <= 33 ms per frame)"


def _measure(spec: str, n_frames: int) -> dict:
    from kinect_io.synthetic import open_synthetic

    t0 = time.perf_counter()
    src = open_synthetic(spec, realtime=False)
    open_s = time.perf_counter() - t0
    wall, cpu, held = [], [], []
    for i in range(n_frames):
        w0, c0 = time.perf_counter(), time.process_time()
        f = src.read_frame(i)
        wall.append((time.perf_counter() - w0) * 1000)
        cpu.append((time.process_time() - c0) * 1000)
        held.append(bool(f.ground_truth.held))
    wall, cpu, held = np.array(wall), np.array(cpu), np.array(held)
    return {"open_s": open_s, "wall": wall, "cpu": cpu, "held": held}


def run(args) -> dict:
    cv2.setNumThreads(1)
    n = 300 if getattr(args, "quick", False) else 1800
    m = _measure("study?seed=0", n)
    near = _measure("study?seed=0&distance_m=1.0", n // 2)
    wall, cpu, held = m["wall"], m["cpu"], m["held"]
    return {
        "synthetic_frames": int(n),
        "synthetic_render_ms_median": round(float(np.median(wall)), 2),
        "synthetic_render_ms_mean": round(float(wall.mean()), 2),
        "synthetic_render_ms_p95": round(float(np.percentile(wall, 95)), 2),
        "synthetic_fps": round(1000.0 / float(wall.mean()), 1),
        "synthetic_held_ms_median": round(float(np.median(wall[held])), 2),
        "synthetic_transition_ms_median": round(float(np.median(wall[~held])), 2) if (~held).any() else None,
        "synthetic_cpu_ms_mean": round(float(cpu.mean()), 2),
        "synthetic_cpu_fps": round(1000.0 / float(cpu.mean()), 1),
        "synthetic_transition_cpu_ms_median": round(float(np.median(cpu[~held])), 2) if (~held).any() else None,
        "synthetic_held_cpu_ms_median": round(float(np.median(cpu[held])), 2),
        "synthetic_near_1m_render_ms_mean": round(float(near["wall"].mean()), 2),
        "synthetic_near_1m_cpu_ms_mean": round(float(near["cpu"].mean()), 2),
        "synthetic_near_1m_transition_cpu_ms_median": round(float(np.median(near["cpu"][~near["held"]])), 2)
        if (~near["held"]).any() else None,
        "synthetic_near_1m_fps": round(1000.0 / float(near["wall"].mean()), 1),
        "synthetic_scene_open_s": round(statistics.mean([m["open_s"], near["open_s"]]), 2),
    }
