"""Recorder on a long synthetic session: on-disk MB/s at 30 fps input, logging cost, memory growth, drops."""

from __future__ import annotations

import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

NAME = "recording"
DESCRIPTION = ("SessionRecorder on 10 min of synthetic 30 fps input (--quick: 1 min, 10 s segments; "
               "WOZ_BENCH_RECORDING_MINUTES=N for a longer run), as fast as it writes: MB/s at 30 fps, "
               "log_frame cost on the frame thread, RSS per segment (flat?), native threads, then 10 s real time")

POOL_FRAMES = 450  # 15 s of distinct rendered frames, cycled (rendering 18,000 would dominate)
SAMPLE_EVERY_FRAMES = 150  # RSS every 5 s of input

# "Flat": RSS, sampled every 5 s of input, may rise by at most this much per minute after the
# first segment (which holds the one-off warm-up: thread arenas, codec buffers, rerun's threads).
# 0.5 MB/min is 60 MB over a 2-hour session even if the slope were real and never levelled off —
# small next to the console's few hundred MB — while the recorder with one open file grew
# 6 MB/min (0.7 GB in 2 h).
#
# The slope is fitted through each whole segment's MEAN RSS (at the segment's middle), not
# through the raw samples: within a segment RSS rises and falls back when the file is finished
# (rerun's chunk index; 10-20 MB while rerun's mimalloc still held freed pages for 1 s, 3-6 MB
# now), and a least-squares line through the raw samples of such a sawtooth is tilted by the
# sawtooth itself — by A/(k^2 P) for k whole periods of length P and a rise of A, i.e.
# ~16 MB / (16 x 2 min) = 0.5 MB/min, the whole limit, on 4 segments of a constant pattern. A segment mean is the same for every repeat of the
# pattern, so only a real trend is left: a leak of c MB/min gives a slope of c through the means
# exactly as through the samples. The verdict still also requires the raw-sample slope (the
# session-2 definition) to be within the limit: the segment means are added, never a way around it.
FLAT_MB_PER_MIN = 0.5
# a segment counts as whole when its samples span this share of segment_s (the last one may be cut)
WHOLE_SEGMENT_SHARE = 0.9


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def _anon_mb() -> float:
    """Anonymous (heap, stacks) part of RSS: file-backed pages (shared libraries paged in late,
    mapped files) are not the recorder's growth."""
    try:
        with open("/proc/self/smaps_rollup") as f:
            for line in f:
                if line.startswith("Anonymous:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _threads() -> int:
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return -1


def _pool(n: int):
    """Synthetic frames with FrameResults built from their ground truth (labels -> parts, true
    ellipsoids, a static pose 4 s into each hold), so the bench times the recorder, not the pipeline."""
    from kinect_io.body import MODEL_PARTS
    from kinect_io.source import open_source
    from woz_console.perception.pipeline import parts_from_labels
    from woz_console.perception.types import (Accessibility, EllipsoidModel, Feature, Foreground, FrameResult,
                                              NisaFeatures, StaticPose)

    src = open_source("synthetic", realtime=False)
    frames, results = [], []
    hold_start: dict[int, float] = {}
    current = None
    pose_id = 0
    for frame in src:
        gt = frame.ground_truth
        parts = parts_from_labels(gt.labels)
        mask = gt.labels > 0
        ys, xs = np.nonzero(mask[::4, ::4])
        z = frame.depth_m[::4, ::4][ys, xs]
        ok = z > 0
        pts = frame.intrinsics.backproject(xs[ok] * 4, ys[ok] * 4, z[ok]).astype(np.float32)
        new = ended = None
        if gt.held and gt.hold_id is not None:
            t0 = hold_start.setdefault(gt.hold_id, frame.t_s)
            if current is None and frame.t_s - t0 >= 4.0:
                f = Feature
                feats = NisaFeatures(f(gt.upper_trunk), f(gt.lower_trunk), f(gt.lean), f(gt.arm_left),
                                     f(gt.arm_right), f(gt.arms))
                current = StaticPose(pose_id, t0, frame.t_s, None,
                                     EllipsoidModel({p: gt.ellipsoids[p] for p in MODEL_PARTS}), feats,
                                     Accessibility(gt.level, gt.finer), frame.index)
                new = current
                pose_id += 1
        elif current is not None:
            c = current
            ended = StaticPose(c.pose_id, c.t_start, c.t_detected, frame.t_s, c.model, c.features,
                               c.accessibility, c.frame_index)
            current = None
        results.append(FrameResult(index=frame.index, t_s=frame.t_s, foreground=Foreground(mask, True),
                                   parts=parts, initialisation=None, init_state="done", held_s=0.0,
                                   static_pose=current, new_static_pose=new, ended_static_pose=ended,
                                   points_cam_m=pts, points_part=gt.labels[::4, ::4][ys, xs][ok],
                                   timings_ms={"total_ms": 10.0}))
        frames.append(frame)
        if len(frames) >= n:
            break
    return frames, results


def _retime(frame, result, k: int, period_s: float, n: int):
    """Pool item k -> the k-th frame of a long session (indices and times keep increasing)."""
    from dataclasses import replace

    from kinect_io.frames import RGBDFrame

    base = frame
    i = k
    t = k * period_s
    f = RGBDFrame(base.rgb, base.depth_m, t, i, base.intrinsics)
    r = replace(result, index=i, t_s=t)
    if k >= n:  # pose events only on the first pass (ids must stay unique)
        r = replace(r, new_static_pose=None, ended_static_pose=None, static_pose=None)
    return f, r


def steady_state_slope(samples: list[tuple[float, int, float]], segment_min: float) -> dict:
    """RSS trend after the first segment. ``samples``: (input minute, segment number, RSS MB);
    ``segment_min``: the segment length in input minutes.

    Returns ``slope`` (MB/min, least squares through the whole segments' mean RSS after the first;
    None with fewer than 3 of them), ``all_samples_slope`` (through every sample after the first
    segment: tilted by the sawtooth, see FLAT_MB_PER_MIN), each segment's ``peaks`` and ``means``."""
    by_seg: dict[int, list[tuple[float, float]]] = {}
    for t, seg, rss in samples:
        by_seg.setdefault(seg, []).append((t, rss))
    peaks = [round(max(v for _, v in by_seg[s]), 1) for s in sorted(by_seg)]
    means = [round(float(np.mean([v for _, v in by_seg[s]])), 1) for s in sorted(by_seg)]
    whole = [s for s in sorted(by_seg) if s >= 2 and len(by_seg[s]) >= 2
             and by_seg[s][-1][0] - by_seg[s][0][0] >= WHOLE_SEGMENT_SHARE * segment_min - 5.0 / 60.0]
    slope = None
    if len(whole) >= 3:
        mid = [float(np.mean([t for t, _ in by_seg[s]])) for s in whole]
        mean = [float(np.mean([v for _, v in by_seg[s]])) for s in whole]
        slope = float(np.polyfit(mid, mean, 1)[0])
    later = [(t, v) for t, seg, v in samples if seg >= 2]
    all_slope = float(np.polyfit([p[0] for p in later], [p[1] for p in later], 1)[0]) if len(later) >= 4 else None
    return {"slope": slope, "all_samples_slope": all_slope, "peaks": peaks, "means": means,
            "whole_segments_fitted": len(whole)}


def run(args) -> dict:
    from woz_console.events import CueMark, SessionStarted, stamp
    from woz_console.recording.reader import read_recording
    from woz_console.recording.recorder import RecorderConfig, SessionRecorder

    quick = getattr(args, "quick", False)
    minutes = 1.0 if quick else float(os.environ.get("WOZ_BENCH_RECORDING_MINUTES", "10"))
    # the defaults (120 s segments) in a full run; a quick run needs shorter ones to see several
    config = RecorderConfig(segment_s=10.0) if quick else RecorderConfig()
    n_total = int(minutes * 60 * 30)
    frames, results = _pool(150 if quick else POOL_FRAMES)
    n_pool = len(frames)
    period = 1.0 / 30.0
    tmp = Path(tempfile.mkdtemp(prefix="bench-rec-"))
    meta = SessionStarted(session_id="bench", participant_id="bench")
    rss0 = _rss_mb()
    rss_after_1min = None
    checkpoint = min(1800, n_total // 2)  # memory after the first minute (half a quick run)
    call_ms = np.zeros(n_total)  # preallocated: the bench's own bookkeeping must not grow
    rss_per_min: list[float] = []
    samples: list[tuple[float, int, float]] = []
    anon_samples: list[tuple[float, int, float]] = []
    anon0 = _anon_mb()
    threads0 = _threads()
    threads_seg2 = None
    rec = SessionRecorder(tmp / "long.rrd", meta=meta, intrinsics=frames[0].intrinsics, config=config)
    t_start = time.perf_counter()
    for k in range(n_total):
        f, r = _retime(frames[k % n_pool], results[k % n_pool], k, period, n_pool)
        while rec._queue.full():  # as fast as the recorder writes, without dropping
            time.sleep(0.001)
        t0 = time.perf_counter()
        rec.log_frame(f, r)
        call_ms[k] = (time.perf_counter() - t0) * 1e3
        if k % 300 == 0:
            rec.log_event(stamp(CueMark(cue=f"cue {k}"), t_source_s=f.t_s, seq=k, actor="operator"))
        if k == checkpoint:
            rss_after_1min = _rss_mb()
        if k % 1800 == 0:
            rss_per_min.append(_rss_mb())
        if k % SAMPLE_EVERY_FRAMES == SAMPLE_EVERY_FRAMES - 1:
            samples.append((k / 1800.0, len(rec.paths), _rss_mb() - rss0))
            anon_samples.append((k / 1800.0, len(rec.paths), _anon_mb() - anon0))
            if threads_seg2 is None and len(rec.paths) >= 2:
                threads_seg2 = _threads()
    rss_end = _rss_mb()
    samples.append((n_total / 1800.0, len(rec.paths), rss_end - rss0))
    anon_samples.append((n_total / 1800.0, len(rec.paths), _anon_mb() - anon0))
    threads_last = _threads()
    rec.close()
    wall = time.perf_counter() - t_start
    size = rec.size_bytes
    back = read_recording(rec.path)

    # 10 s at real-time 30 fps: does the frame thread ever have to drop?
    rt = SessionRecorder(tmp / "realtime.rrd", meta=meta, intrinsics=frames[0].intrinsics)
    t0 = time.perf_counter()
    for k in range(300):
        f, r = _retime(frames[k % n_pool], results[k % n_pool], k, period, n_pool)
        rt.log_frame(f, r)
        time.sleep(max(0.0, (k + 1) * period - (time.perf_counter() - t0)))
    rt.close()
    for p in tmp.iterdir():
        p.unlink()
    os.rmdir(tmp)
    threads_closed = _threads()
    seconds_of_input = n_total / 30.0
    trend = steady_state_slope(samples, config.segment_s / 60.0)
    anon_trend = steady_state_slope(anon_samples, config.segment_s / 60.0)
    slope = trend["slope"]
    sawtooth = max((b[2] - a[2] for a, b in zip(samples, samples[1:]) if a[1] == b[1]), default=0.0)
    if quick:  # 1 min is still warm-up: the segments show, a slope would not mean anything
        verdict = f"n/a (--quick: {len(rec.paths)} segments of {config.segment_s:.0f} s, all warm-up)"
    elif slope is None:
        verdict = f"n/a (fewer than 3 whole segments after the first: {len(rec.paths)} segments)"
    else:
        raw = trend["all_samples_slope"]
        ok = slope <= FLAT_MB_PER_MIN and raw is not None and raw <= FLAT_MB_PER_MIN
        verdict = (f"{'PASS' if ok else 'FAIL'} (RSS after the first segment rises {slope:.2f} MB/min through "
                   f"the segment means, {raw:.2f} through the raw samples; limit {FLAT_MB_PER_MIN} for both)")
    size_mb_s = size / 1e6 / seconds_of_input
    return {
        "recording_input_minutes": minutes,
        "recording_mb_per_s_at_30fps": round(size_mb_s, 2),
        "recording_budget_mb_per_s": 3.0,
        "recording_disk_budget": "PASS" if size_mb_s <= 3.0 else "FAIL",
        "recording_segments": len(rec.paths),
        "recording_segment_s": config.segment_s,
        "recording_segment_switch_max_ms": round(rec.segment_switch_max_ms, 1),
        "recording_kib_per_frame": round(size / 1024 / n_total, 1),
        "recording_frames_read_back": len(back.frame_indices),
        "recording_depth_frames": len(back.depth_indices),
        "recording_static_poses": len(back.poses()),
        "recording_writer_fps": round(n_total / wall, 1),
        "recording_log_frame_call_ms": round(float(np.median(call_ms)), 3),
        "recording_log_frame_call_p99_ms": round(float(np.percentile(call_ms, 99)), 3),
        "recording_rss_growth_after_checkpoint_mb": round(rss_end - (rss_after_1min or rss0), 1),
        "recording_rss_total_growth_mb": round(rss_end - rss0, 1),
        "recording_rss_mb_each_minute": [round(v - rss0) for v in rss_per_min],
        # a line through every 5-s sample of the second half (was the difference of two single
        # samples a few minutes apart: +-1 MB/min of jitter from where in a segment each fell)
        "recording_rss_growth_last_half_mb_per_min": _r2(_line_slope([(t, v) for t, _, v in samples
                                                                      if t >= minutes / 2])),
        "recording_rss_segment_peaks_mb": trend["peaks"],
        "recording_rss_segment_means_mb": trend["means"],
        "recording_rss_slope_after_first_segment_mb_per_min": None if slope is None else round(slope, 2),
        "recording_rss_slope_all_samples_mb_per_min": _r2(trend["all_samples_slope"]),
        "recording_anon_slope_after_first_segment_mb_per_min": _r2(anon_trend["slope"]),
        "recording_anon_segment_means_mb": anon_trend["means"],
        "recording_threads_start_segment2_last_closed": [threads0, threads_seg2, threads_last, threads_closed],
        "recording_rss_within_segment_rise_max_mb": round(sawtooth, 1),
        "recording_memory_flat": verdict,
        "recording_peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "recording_realtime_10s_dropped_frames": rt.frames_dropped,
    }


def _line_slope(points: list[tuple[float, float]]) -> float | None:
    """Least-squares slope (MB/min) of (input minute, MB) points; None with fewer than 4."""
    if len(points) < 4:
        return None
    return float(np.polyfit([p[0] for p in points], [p[1] for p in points], 1)[0])


def _r2(value: float | None) -> float | None:
    return None if value is None else round(value, 2)
