"""Benchmark of the paper's pipeline on 640x480 synthetic frames, single-threaded.

segment_ms: segmentation steps 1-6 + static-pose tracking per frame (issue target <= 12 ms, i.e.
<= 0.36 of the 33 ms frame period), split into foreground_ms (step 1: floor tracking + person
extraction) and body_parts_ms (steps 2-6: skin, Table I, separation, trunks); fit_classify_ms:
ellipsoid fit + NISA classification when a pose turns static (target <= 30 ms). Times are CPU time of this single-threaded process (one
core's cost, not inflated by other load on a shared machine); wall-clock medians beside them.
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


def _frames(spec: str, n: int) -> list:
    from kinect_io.source import open_source

    frames = []
    with open_source(spec, realtime=False) as source:
        for frame in source:
            frames.append(frame)
            if len(frames) >= n:
                break
    return frames


def _cpu_ms(fn, *a, **kw):
    """(result, CPU milliseconds of this process, wall milliseconds)."""
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn(*a, **kw)
    return out, (time.process_time() - c0) * 1000.0, (time.perf_counter() - w0) * 1000.0


def run(args) -> dict:
    """Times are CPU time of this single-threaded process (what one core spends, unaffected by
    other load on a shared machine); wall-clock medians are reported beside them."""
    cv2.setNumThreads(1)
    from woz_console.perception import static_pose as sp
    from woz_console.perception.accessibility import accessibility
    from woz_console.perception.floor_plane import FloorTrack, track_floor
    from woz_console.perception.foreground import extract_foreground
    from woz_console.perception.init_tracker import InitialisationTracker
    from woz_console.perception.pipeline import features_of_fit, fit_model_on_frame
    from woz_console.perception.segmentation import segment_body_parts
    from woz_console.perception.segmentation_config import SegmentationConfig

    n = 90 if getattr(args, "quick", False) else 300
    # The default synthetic scene (starts with the start pose, so the initialisation and the full
    # segmentation run), then held poses of a fresh evaluation set for the fit.
    frames = _frames("synthetic", n)
    cfg = SegmentationConfig()
    tracker = InitialisationTracker(cfg)
    init_state = tracker.initial_state()
    static_state = sp.StaticTrackerState()
    floor_track = FloorTrack()

    def per_frame(frame, init_state, static_state, floor_track):
        # as Pipeline._segment: the floor plane is carried across frames (track_floor refits it
        # once a second, or at once when it no longer explains the depth); those refits are
        # in the times below (about one frame in 30: in segment_ms_mean, not the median).
        c0 = time.process_time()
        floor_track = track_floor(floor_track, frame, config=cfg.floor)
        fg = extract_foreground(frame, config=cfg, floor=floor_track.fit)
        c1 = time.process_time()
        init_state, init = tracker.update(init_state, frame, fg, frame.t_s)
        c2 = time.process_time()
        parts = segment_body_parts(frame, initialisation=init, config=cfg, foreground=fg) if fg.found else None
        c3 = time.process_time()
        static_state, _ = sp.update(static_state, parts.boxes if parts is not None else None, frame.t_s,
                                    image_size=(frame.depth_m.shape[1], frame.depth_m.shape[0]))
        stage_cpu = ((c1 - c0) * 1000.0, (c3 - c2) * 1000.0)  # step 1 (floor + foreground); steps 2-6
        return init_state, static_state, floor_track, init, stage_cpu

    seg_cpu, seg_wall, fg_cpu, parts_cpu = [], [], [], []
    for frame in frames:
        (init_state, static_state, floor_track, init, stage_cpu), cpu, wall = _cpu_ms(
            per_frame, frame, init_state, static_state, floor_track)
        if init is not None:  # full segmentation (trunks need the initialisation)
            seg_cpu.append(cpu)
            seg_wall.append(wall)
            fg_cpu.append(stage_cpu[0])
            parts_cpu.append(stage_cpu[1])
    # Fit + classify on held-pose frames, with ground-truth labels (the cost does not depend on
    # who labelled the pixels).
    def fit_classify(frame):
        model, points = fit_model_on_frame(frame, frame.ground_truth.labels, up_cam=up)
        return accessibility(features_of_fit(model, points, up_cam=up))

    from kinect_io.synthetic import evaluation_scenarios

    reps = 5 if getattr(args, "quick", False) else 20
    ev = evaluation_scenarios(seed=5, n_poses=reps, per_person=5)
    up = np.array(ev.scenario.camera.up_cam)
    source = ev.open()
    held = [source.read_frame(int(round((h.t_start_s + h.t_end_s) / 2 * source.nominal_fps))) for h in ev.holds][:reps]
    fit_cpu, fit_wall = [], []
    for frame in held:
        _, cpu, wall = _cpu_ms(fit_classify, frame)
        fit_cpu.append(cpu)
        fit_wall.append(wall)
    if not seg_cpu:
        raise RuntimeError("no frame was fully segmented (the initialisation never completed)")
    seg_median = float(np.median(seg_cpu))
    return {
        "segment_ms_median": round(seg_median, 2),
        "segment_ms_p90": round(float(np.percentile(seg_cpu, 90)), 2),
        "segment_ms_mean": round(float(np.mean(seg_cpu)), 2),
        "segment_wall_ms_median": round(float(np.median(seg_wall)), 2),
        "segment_frames": len(seg_cpu),
        # where segment_ms goes (medians of each, so they need not add up exactly)
        "foreground_ms_median": round(float(np.median(fg_cpu)), 2),
        "body_parts_ms_median": round(float(np.median(parts_cpu)), 2),
        "floor_refits": floor_track.n_fits,
        "fit_classify_ms_median": round(float(np.median(fit_cpu)), 2),
        "fit_classify_ms_p90": round(float(np.percentile(fit_cpu, 90)), 2),
        "fit_classify_wall_ms_median": round(float(np.median(fit_wall)), 2),
        "ratio_to_frame_period": round(seg_median / 33.3, 3),
    }
