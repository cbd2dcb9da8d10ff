"""Per-frame cost of the skeleton baseline (crop + BlazePose inference + depth lift + features) vs our segmentation."""

from __future__ import annotations

import statistics
import time

NAME = "skeleton"
DESCRIPTION = ("skeleton baseline per frame (crop + 2 BlazePose-full inferences, 1 thread + lift + NISA features) "
               "vs our segmentation (segment_body_parts) on the same synthetic frames")

FRAME_PERIOD_MS = 1000.0 / 30.0


def run(args) -> dict:
    try:
        from woz_console.skeleton import SkeletonBaseline

        baseline = SkeletonBaseline()
    except Exception as exc:  # InputError: optional extra or model missing
        return {"skeleton_skipped": f"{exc}"}
    from kinect_io.source import open_source
    from woz_console.perception.foreground import extract_foreground
    from woz_console.perception.initialisation import detect_initialisation
    from woz_console.perception.segmentation import segment_body_parts
    from woz_console.perception.types import Initialisation

    n = 8 if getattr(args, "quick", False) else 40
    stride = 15
    # The study scenario: the initialisation pose first, then held poses and transitions with
    # every arm configuration; every `stride`-th frame is timed.
    frames = []
    with open_source("synthetic:study?seed=3", realtime=False) as src:
        for k, frame in enumerate(src):
            if k % stride == 0:
                frames.append(frame)
            if len(frames) >= n + 1:
                break
    first = frames[0]
    init = detect_initialisation(first, extract_foreground(first))
    init = init if isinstance(init, Initialisation) else None
    up = init.up_cam if init is not None else None
    ours: list[float] = []
    single: list[float] = []
    skel: dict[str, list[float]] = {k: [] for k in ("inference_ms", "lift_ms", "features_ms", "total_ms")}
    for frame in frames[1:]:
        t0 = time.perf_counter()
        fg = extract_foreground(frame)
        segment_body_parts(frame, initialisation=init, foreground=fg)
        ours.append((time.perf_counter() - t0) * 1000.0)  # foreground + steps 2-6, as the pipeline's segment_ms
        res = baseline.process(frame, fg, up_cam=up)
        crop = baseline.landmarker.square_crop(fg.mask) if fg.found else None
        if crop is not None:  # one inference alone (the default runs two: foreground crop + tracking ROI)
            t0 = time.perf_counter()
            baseline.landmarker.landmarks(frame.rgb, crop)
            single.append((time.perf_counter() - t0) * 1000.0)
        for key in skel:
            if key in res.timings_ms:
                skel[key].append(res.timings_ms[key])
    med = {k: statistics.median(v) for k, v in skel.items() if v}
    out = {f"skeleton_{k.removesuffix('_ms')}_ms_median": round(v, 2) for k, v in med.items()}
    # The skeleton also needs the depth foreground for its crop: count it in its cost too.
    out["skeleton_ratio_to_frame_period"] = round(med["total_ms"] / FRAME_PERIOD_MS, 2)
    seg = statistics.median(ours)
    out["our_segment_ms_median_same_frames"] = round(seg, 2)
    out["skeleton_ratio_to_our_segmentation"] = round(med["total_ms"] / seg, 2)
    out["our_segmentation_initialised"] = init is not None
    if single:
        out["skeleton_one_inference_ms_median"] = round(statistics.median(single), 2)
    out["skeleton_frames"] = len(skel["total_ms"])
    return out
