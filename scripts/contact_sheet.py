#!/usr/bin/env python3
"""Contact sheet of the synthetic scene: colour | depth (colour-mapped) | part labels, a dozen poses.

    python scripts/contact_sheet.py --out /tmp/contact_sheet.png [--seed 0] [--scale 0.5]

Each row is one held pose from a different seed (a different person, room and camera), with
its ground-truth NISA classes printed on it; labels use the paper's colours (Fig. 4 iii), the
person's right side drawn lighter so left/right can be checked (their left is on the image's
right when they face the robot).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kinect_io.body import PART_COLORS_RGB, PART_LABELS  # noqa: E402
from kinect_io.synthetic import ARM_CONFIGS, open_synthetic  # noqa: E402

DEFAULT_SPECS = (["init?seed={s}&distance_m=1.2"]
                 + [f"hold_{c}?seed={{s}}" for c in ARM_CONFIGS]
                 + ["study?seed={s}&duration_s=60"])


def label_image(labels: np.ndarray) -> np.ndarray:
    out = np.zeros(labels.shape + (3,), np.uint8)
    for name, lab in PART_LABELS.items():
        col = np.array(PART_COLORS_RGB[name], float)
        if name.startswith("right"):
            col = 0.55 * col + 0.45 * 255
        out[labels == int(lab)] = col.astype(np.uint8)
    return out


def depth_image(depth_m: np.ndarray, max_m: float = 4.0) -> np.ndarray:
    d8 = np.clip(depth_m / max_m * 255, 0, 255).astype(np.uint8)
    col = cv2.applyColorMap(d8, cv2.COLORMAP_JET)[..., ::-1].copy()
    col[depth_m <= 0] = 0
    return col


def caption(img: np.ndarray, text: str, y: int = 18) -> None:
    cv2.putText(img, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(img, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)


def row_for(spec: str, frame_index: int, scale: float) -> np.ndarray:
    src = open_synthetic(spec, realtime=False)
    f = src.read_frame(frame_index)
    gt = f.ground_truth
    tiles = [np.array(f.rgb), depth_image(f.depth_m), label_image(gt.labels)]
    tiles = [cv2.resize(t, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) for t in tiles]
    caption(tiles[0], spec.split("?")[0] + f"  t={f.t_s:.1f}s  {gt.pose_name}")
    caption(tiles[1], f"d={gt.distance_m:.2f} m  yaw U {gt.upper_trunk_yaw_deg:+.1f} L {gt.lower_trunk_yaw_deg:+.1f}")
    caption(tiles[2], f"{gt.upper_trunk}/{gt.lower_trunk} {gt.lean} arms L{gt.arm_left} R{gt.arm_right}"
                      f" -> {gt.level} / {gt.finer}")
    return np.hstack(tiles)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/contact_sheet.png")
    ap.add_argument("--seed", type=int, default=0, help="first seed (row k uses seed + k)")
    ap.add_argument("--scale", type=float, default=0.5, help="tile scale (1 = 640x480 tiles)")
    ap.add_argument("--frame", type=int, default=60, help="frame index to show (study rows: x30)")
    args = ap.parse_args()
    rows = []
    for k, spec in enumerate(DEFAULT_SPECS):
        s = spec.format(s=args.seed + k)
        idx = args.frame * (30 if s.startswith("study") else 1)
        rows.append(row_for(s, idx, args.scale))
        print(f"  {s}", flush=True)
    sheet = np.vstack(rows)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), sheet[..., ::-1])
    print(f"wrote {args.out} ({sheet.shape[1]}x{sheet.shape[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
