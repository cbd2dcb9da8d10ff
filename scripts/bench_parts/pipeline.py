"""Benchmark of the paper's pipeline on 640x480 synthetic frames, single-threaded.

segment_ms: segmentation steps 1-6 + static-pose tracking per frame (issue target <= 12 ms, i.e.
<= 0.36 of the 33 ms frame period); fit_classify_ms: ellipsoid fit + NISA classification when a
pose turns static (target <= 30 ms).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

NAME = "pipeline"
DESCRIPTION = "segmentation + static-pose tracking per frame; ellipsoid fit + classification per static pose"
FRAME_PERIOD_MS = 1000.0 / 30.0


def _frames(n: int):
    from kinect_io.synthetic import evaluation_scenarios

    ev = evaluation_scenarios(seed=5, n_poses=6, per_person=3)
    source = ev.open(realtime=False)
    frames = []
    for frame in source:
        frames.append(frame)
        if len(frames) >= n:
            break
    return frames, np.array(ev.scenario.camera.up_cam)


def run(args) -> dict:
    cv2.setNumThreads(1)
    from woz_console.perception import static_pose as sp
    from woz_console.perception.accessibility import accessibility
    from woz_console.perception.nisa_features import nisa_features
    from woz_console.perception.pipeline import Pipeline, fit_model_on_frame

    n = 90 if getattr(args, "quick", False) else 300
    frames, up = _frames(n)
    pipe = Pipeline()
    # Per frame: steps 1-6 (pipeline's segment_ms, which includes foreground and initialisation)
    # plus the static-pose tracker update, timed separately around the pure step.
    seg_ms = []
    state = sp.StaticTrackerState()
    for frame in frames:
        result = pipe.process(frame)
        t0 = time.perf_counter()
        boxes = result.parts.boxes if result.parts is not None else None
        state, _ = sp.update(state, boxes, frame.t_s, image_size=(frame.depth_m.shape[1], frame.depth_m.shape[0]))
        static_ms = (time.perf_counter() - t0) * 1000.0
        if "segment_ms" in result.timings_ms:
            seg_ms.append(result.timings_ms["segment_ms"] + static_ms)
    # Fit + classify on held-pose frames, with ground-truth labels (the cost does not depend on
    # who labelled the pixels).
    fit_ms = []
    reps = 5 if getattr(args, "quick", False) else 20
    held = [f for f in frames if f.ground_truth is not None and f.ground_truth.held][::10][:reps] or frames[:reps]
    for frame in held:
        t0 = time.perf_counter()
        model, points = fit_model_on_frame(frame, frame.ground_truth.labels, up_cam=up)
        feats = nisa_features(model, up_cam=up, upper_trunk_points_cam=points["upper_trunk"])
        accessibility(feats)
        fit_ms.append((time.perf_counter() - t0) * 1000.0)
    seg_median = float(np.median(seg_ms)) if seg_ms else float("nan")
    return {
        "segment_ms_median": round(seg_median, 2),
        "segment_ms_p90": round(float(np.percentile(seg_ms, 90)), 2) if seg_ms else float("nan"),
        "segment_frames": len(seg_ms),
        "fit_classify_ms_median": round(float(np.median(fit_ms)), 2),
        "fit_classify_ms_p90": round(float(np.percentile(fit_ms, 90)), 2),
        "ratio_to_frame_period": round(seg_median / 33.3, 3),
    }
