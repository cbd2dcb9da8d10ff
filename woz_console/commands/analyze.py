"""`woz-console analyze SOURCE --out poses.jsonl`: the pipeline on a recording, one JSON line per static pose."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import IO

from kinect_io.errors import InputError
from kinect_io.frames import CameraIntrinsics
from kinect_io.source import open_source
from woz_console.perception.pipeline import Pipeline, PipelineConfig
from woz_console.perception.types import StaticPose


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="SOURCE",
                        help="tum:DIR, fakenect:DIR, synthetic[:SCENARIO], rrd:FILE or a recording directory")
    parser.add_argument("--out", required=True, metavar="FILE",
                        help="output JSON-lines file, one static pose per line (issue #3 format)")
    parser.add_argument("--intrinsics", metavar="FILE", help="camera intrinsics (JSON or TOML) overriding the source's")
    parser.add_argument("--config", metavar="FILE", help="pipeline config (TOML: [static_pose], [classification], ...)")
    parser.add_argument("--max-frames", type=int, default=None, metavar="N",
                        help="stop after N frames (for endless sources such as synthetic)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def _write(out: IO[str], pose: StaticPose) -> None:
    out.write(json.dumps(pose.to_json_dict()) + "\n")
    out.flush()  # one line per pose on disk as soon as it is known: an interrupted run keeps them


def run(args: argparse.Namespace) -> int:
    intrinsics = CameraIntrinsics.from_file(args.intrinsics) if args.intrinsics else None
    config = PipelineConfig.from_toml(args.config) if args.config else PipelineConfig()
    if args.max_frames is not None and args.max_frames <= 0:
        raise InputError(f"--max-frames must be positive, got {args.max_frames}")
    source = open_source(args.source, realtime=False, intrinsics=intrinsics)
    out_path = Path(args.out)
    try:
        out = open(out_path, "w", encoding="utf-8")
    except OSError as exc:
        source.close()
        raise InputError(f"{out_path}: cannot write output ({exc.strerror})") from None
    try:
        total = len(source)
    except TypeError:
        total = None
    if args.max_frames is not None:
        total = min(total, args.max_frames) if total is not None else args.max_frames
    pipeline = Pipeline(config)
    n_frames = n_poses = 0
    last_report = 0.0
    with out, source:
        for frame in source:
            result = pipeline.process(frame)
            n_frames += 1
            if result.ended_static_pose is not None:
                _write(out, result.ended_static_pose)
                n_poses += 1
            now = time.monotonic()
            if not args.quiet and (now - last_report > 0.2 or n_frames == total):
                last_report = now
                _progress(n_frames, total, n_poses, frame.t_s)
            if args.max_frames is not None and n_frames >= args.max_frames:
                break
        last = pipeline.finish()
        if last is not None:
            _write(out, last)
            n_poses += 1
    if not args.quiet:
        _progress(n_frames, total, n_poses, None)
        sys.stderr.write("\n")
    if n_frames == 0:
        raise InputError(f"{args.source}: no frames could be read")
    print(f"{n_poses} static pose(s) from {n_frames} frame(s) -> {out_path}", file=sys.stderr)
    return 0


def _progress(n: int, total: int | None, poses: int, t_s: float | None) -> None:
    if total:
        width = 30
        filled = int(width * min(n, total) / total)
        bar = "#" * filled + "-" * (width - filled)
        text = f"\ranalyze [{bar}] {n}/{total} frames, {poses} static pose(s)"
    else:
        text = f"\ranalyze {n} frames, {poses} static pose(s)"
    if t_s is not None:
        text += f", t={t_s:.1f} s"
    sys.stderr.write(text)
    sys.stderr.flush()
