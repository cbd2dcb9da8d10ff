#!/usr/bin/env python3
"""Paired speed A/B of two source trees: the same bench frames segmented in lock step, per-frame CPU differences.

On a shared machine the pipeline bench's medians drift by more than a change's saving (±1.5 ms
between runs of the same code). Here one worker process per tree (each importing only its own
woz_console and kinect_io) renders the bench's synthetic frames, keeps those the bench times
(a single person found, the initialisation done), and segments one frame at a time on request,
the two workers in alternating order: both see the same load at the same moment, and the median
of the per-frame differences is the saving. Each frame's CPU time is the minimum over --reps.

    python scripts/bench_ab.py BASE_TREE NEW_TREE [--frames 300] [--reps 2]

Typical use: BASE_TREE a `git archive HEAD | tar -x -C DIR` snapshot, NEW_TREE the work tree.
The frames must be the same in both trees (same kinect_io/synthetic): their hashes are compared.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np

_WORKER = r'''
import hashlib, os, sys, time
os.environ["OMP_NUM_THREADS"] = "1"
root, n = sys.argv[1], int(sys.argv[2])
sys.path.insert(0, root)
import cv2
cv2.setNumThreads(1)
import woz_console.perception.segmentation as seg
import kinect_io
assert seg.__file__.startswith(root) and kinect_io.__file__.startswith(root), (seg.__file__, kinect_io.__file__)
from kinect_io.source import open_source
from woz_console.perception.foreground import extract_foreground
try:
    from woz_console.perception.floor_plane import FloorTrack, track_floor
except ImportError:  # a tree from before the floor left foreground.py (a0ee2f7)
    from woz_console.perception.foreground import FloorTrack, track_floor
from woz_console.perception.init_tracker import InitialisationTracker
from woz_console.perception.segmentation_config import SegmentationConfig
cfg = SegmentationConfig()
tracker = InitialisationTracker(cfg)
state, floor = tracker.initial_state(), FloorTrack()
work, digest = [], hashlib.sha1()
with open_source("synthetic", realtime=False) as source:
    for k, frame in enumerate(source):
        if k >= n:
            break
        digest.update(frame.depth_m.tobytes()); digest.update(frame.rgb.tobytes())
        floor = track_floor(floor, frame, config=cfg.floor)
        fg = extract_foreground(frame, config=cfg, floor=floor.fit)
        state, init = tracker.update(state, frame, fg, frame.t_s)
        if init is not None and fg.found:
            work.append((frame, init, floor.fit))
print(len(work), digest.hexdigest(), flush=True)
for line in sys.stdin:
    frame, init, plane = work[int(line)]
    c0 = time.process_time()
    fg = extract_foreground(frame, config=cfg, floor=plane)
    c1 = time.process_time()
    seg.segment_body_parts(frame, initialisation=init, config=cfg, foreground=fg)
    c2 = time.process_time()
    print("%.4f %.4f" % ((c1 - c0) * 1e3, (c2 - c1) * 1e3), flush=True)
'''


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tree_a", type=Path, help="the base tree (holds woz_console/ and kinect_io/)")
    parser.add_argument("tree_b", type=Path, help="the changed tree")
    parser.add_argument("--frames", type=int, default=300, help="synthetic frames rendered (the bench's 300)")
    parser.add_argument("--reps", type=int, default=2, help="passes over the frames; each frame's minimum is kept")
    args = parser.parse_args()
    roots = [str(t.resolve()) for t in (args.tree_a, args.tree_b)]
    for r in roots:
        if not (Path(r) / "woz_console" / "perception" / "segmentation.py").is_file():
            print(f"bench_ab: {r} holds no woz_console/perception/segmentation.py: give a source tree", file=sys.stderr)
            return 2
    workers = [subprocess.Popen([sys.executable, "-c", _WORKER, r, str(args.frames)], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, text=True) for r in roots]
    try:
        heads = [w.stdout.readline().split() for w in workers]
        if any(len(h) != 2 for h in heads):
            print("bench_ab: a worker failed to start (its error is above)", file=sys.stderr)
            return 1
        (n_a, hash_a), (n_b, hash_b) = heads
        if hash_a != hash_b or n_a != n_b:
            print(f"bench_ab: the trees render different frames ({n_a} {hash_a[:12]} vs {n_b} {hash_b[:12]}): "
                  "compare trees with the same kinect_io/synthetic", file=sys.stderr)
            return 2
        n = int(n_a)
        if n == 0:
            print("bench_ab: no frame was fully segmented (the initialisation never completed)", file=sys.stderr)
            return 1
        cpu = np.full((2, n, 2), np.inf)  # tree, frame, (foreground, body parts)
        for rep in range(args.reps):
            for i in range(n):
                for k in ((0, 1) if (i + rep) % 2 == 0 else (1, 0)):
                    workers[k].stdin.write(f"{i}\n")
                    workers[k].stdin.flush()
                    fg_ms, parts_ms = map(float, workers[k].stdout.readline().split())
                    cpu[k, i] = np.minimum(cpu[k, i], (fg_ms, parts_ms))
    finally:
        for w in workers:
            if w.stdin:
                w.stdin.close()
            w.wait()
    total = cpu.sum(axis=2)
    for k, r in enumerate(roots):
        print(f"{r}: foreground {np.median(cpu[k, :, 0]):.2f}  body parts {np.median(cpu[k, :, 1]):.2f}  "
              f"total {np.median(total[k]):.2f} ms CPU (medians over {n} frames)")
    d = total[1] - total[0]
    q1, q3 = np.percentile(d, [25, 75])
    print(f"B - A per frame: median {np.median(d):+.2f} ms (quartiles {q1:+.2f} / {q3:+.2f}; foreground "
          f"{np.median(cpu[1, :, 0] - cpu[0, :, 0]):+.2f}, body parts {np.median(cpu[1, :, 1] - cpu[0, :, 1]):+.2f}), "
          f"min of {args.reps}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
