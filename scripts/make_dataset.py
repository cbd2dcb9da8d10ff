#!/usr/bin/env python3
"""Write a synthetic scenario to a TUM RGB-D directory plus its ground-truth labels.

    python scripts/make_dataset.py SPEC --out DIR [--duration S | --frames N] [--overwrite]

SPEC is a synthetic spec without the scheme, e.g. ``study?seed=3``, ``hold_crossed_front``,
``eval?seed=1&poses=20``. Output (the labels format is documented in docs/conventions.md,
"Synthetic scene"):

    DIR/rgb/<t>.png, DIR/depth/<t>.png, rgb.txt, depth.txt, intrinsics.json   (kinect_io.tum)
    DIR/labels/<t>.png    uint8 PartLabel per pixel (0 background .. 8 lower body)
    DIR/labels.jsonl      one JSON object per frame: timestamp, truth scalars, ellipsoids
    DIR/holds.jsonl       one JSON object per held pose: interval and true NISA classes
    DIR/scenario.json     spec, seed, camera pose (up vector), frame count
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import cv2

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kinect_io.errors import InputError  # noqa: E402
from kinect_io.synthetic import hold_truths, open_synthetic  # noqa: E402
from kinect_io.tum import TumWriter  # noqa: E402

LABELS_FORMAT_VERSION = 1


def _num(v: float) -> float | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def frame_record(frame) -> dict:
    """The labels.jsonl line of one frame (see docs/conventions.md, "Synthetic scene")."""
    gt = frame.ground_truth
    name = f"{frame.t_s:.6f}"
    extra = dict(gt.extra)
    return {
        "timestamp": float(name), "index": frame.index, "label_png": f"labels/{name}.png",
        "held": gt.held, "hold_id": gt.hold_id, "pose_name": gt.pose_name, "arm_config": gt.arm_config,
        "distance_m": _num(gt.distance_m), "upper_trunk": gt.upper_trunk, "lower_trunk": gt.lower_trunk,
        "lean": gt.lean, "arm_left": gt.arm_left, "arm_right": gt.arm_right, "arms": gt.arms,
        "level": gt.level, "finer": gt.finer, "upper_trunk_yaw_deg": _num(gt.upper_trunk_yaw_deg),
        "lower_trunk_yaw_deg": _num(gt.lower_trunk_yaw_deg),
        "lean_pitch_deg": _num(extra.get("lean_pitch_deg")), "lean_roll_deg": _num(extra.get("lean_roll_deg")),
        "skin_tone_index": extra.get("skin_tone_index"), "n_people": extra.get("n_people"),
        "ellipsoids": {k: e.to_dict() for k, e in gt.ellipsoids.items()},
    }


def write_dataset(spec: str, out: Path, *, duration_s: float | None = None, frames: int | None = None,
                  overwrite: bool = False, progress: bool = True) -> int:
    """Render ``spec`` into ``out``; returns the number of frames written."""
    src = open_synthetic(spec, realtime=False)
    if frames is None:
        if duration_s is not None:
            frames = int(round(duration_s * src.nominal_fps))
        elif src.endless:
            raise InputError(f"synthetic:{spec} is endless (it loops); give --duration S or --frames N")
        else:
            frames = len(src)
    writer = TumWriter(out, overwrite=overwrite)
    (out / "labels").mkdir(exist_ok=True)
    if overwrite:
        for png in (out / "labels").glob("*.png"):
            png.unlink()
    n = 0
    try:
        with open(out / "labels.jsonl", "w", encoding="utf-8") as lf:
            for i in range(frames):
                frame = src.read_frame(i)
                writer.write(frame)
                rec = frame_record(frame)
                if not cv2.imwrite(str(out / rec["label_png"]), frame.ground_truth.labels):
                    raise InputError(f"{out}: cannot write {rec['label_png']}")
                lf.write(json.dumps(rec) + "\n")
                lf.flush()
                n += 1
                if progress and (i % 30 == 0 or i == frames - 1):
                    print(f"\r  {i + 1}/{frames} frames", end="", flush=True)
    finally:
        writer.close()
        if progress:
            print()
    sc = src.scenario
    cycle = sc.duration_s
    holds = []
    for h in hold_truths(sc):
        # the study repeats: list every repeat that falls inside the written frames
        reps = range(int(frames / sc.fps // cycle) + 1) if sc.endless else range(1)
        for r in reps:
            d = h.to_dict()
            d["t_start_s"] += r * cycle
            d["t_end_s"] += r * cycle
            d["hold_id"] += r * sc.n_holds_per_cycle()
            if d["t_start_s"] < frames / sc.fps:
                holds.append(d)
    holds.sort(key=lambda d: d["t_start_s"])
    with open(out / "holds.jsonl", "w", encoding="utf-8") as hf:
        for d in holds:
            hf.write(json.dumps(d) + "\n")
    cam = sc.camera
    meta = {"labels_format_version": LABELS_FORMAT_VERSION, "spec": f"synthetic:{spec}", "seed": sc.seed,
            "scenario": sc.name, "frames": n, "fps": sc.fps, "intrinsics": cam.intrinsics.to_dict(),
            "camera_height_m": cam.height_m, "camera_pitch_deg": cam.pitch_deg, "camera_roll_deg": cam.roll_deg,
            "up_cam": cam.up_cam.tolist()}
    (out / "scenario.json").write_text(json.dumps(meta, indent=2) + "\n")
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="synthetic spec, e.g. study?seed=3 (the 'synthetic:' prefix is optional)")
    ap.add_argument("--out", required=True, type=Path)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--duration", type=float, help="seconds to write (required for the looping study)")
    g.add_argument("--frames", type=int, help="frames to write")
    ap.add_argument("--overwrite", action="store_true")
    args = ap.parse_args(argv)
    spec = args.spec[len("synthetic:"):] if args.spec.startswith("synthetic:") else args.spec
    if spec == "synthetic":
        spec = ""
    try:
        n = write_dataset(spec, args.out, duration_s=args.duration, frames=args.frames, overwrite=args.overwrite)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {n} frames to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
