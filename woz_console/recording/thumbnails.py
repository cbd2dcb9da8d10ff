"""JPEG crops of the logged colour at each static pose's detection time (for the report and the coder sheet)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from kinect_io.body import PART_COLORS_RGB
from woz_console.recording.reader import PoseRow, Recording, colour_frames, nearest_frame, part_boxes

MARGIN_FRAC = 0.15  # context around the person's boxes (fraction of the box size)
THUMB_HEIGHT_PX = 240


def crop_box(boxes: Sequence[tuple[str, tuple[float, float, float, float]]], width: int,
             height: int) -> tuple[int, int, int, int]:
    """Union of the part boxes plus a margin, clipped to the image; the whole image if none."""
    if not boxes:
        return 0, 0, width, height
    arr = np.array([b for _, b in boxes], np.float64)
    x0, y0 = arr[:, 0].min(), arr[:, 1].min()
    x1, y1 = arr[:, 2].max(), arr[:, 3].max()
    mx, my = (x1 - x0) * MARGIN_FRAC, (y1 - y0) * MARGIN_FRAC
    return (int(max(0, x0 - mx)), int(max(0, y0 - my)), int(min(width, x1 + mx)), int(min(height, y1 + my)))


def write_pose_thumbnails(recording: Recording, poses: Sequence[PoseRow], out_dir: Path, *,
                          draw_boxes: bool) -> dict[int, Path]:
    """One JPEG per pose: ``out_dir/pose_<id>.jpg``. ``draw_boxes`` False gives the coder the
    plain image (no system output in it, so the coding stays blind)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    frame_of = {p.pose_id: nearest_frame(recording, p.t_detected) for p in poses}
    wanted = {i for i in frame_of.values() if i is not None}
    images = colour_frames(recording.path, wanted)
    boxes = part_boxes(recording.path, wanted)
    written: dict[int, Path] = {}
    for p in poses:
        i = frame_of[p.pose_id]
        if i is None or i not in images:
            continue
        rgb = images[i].copy()
        h, w = rgb.shape[:2]
        bx = boxes.get(i, [])
        if draw_boxes:
            for name, (x0, y0, x1, y1) in bx:
                color = PART_COLORS_RGB.get(name, (255, 255, 255))
                cv2.rectangle(rgb, (int(x0), int(y0)), (int(x1) - 1, int(y1) - 1), color, 2)
        x0, y0, x1, y1 = crop_box(bx, w, h)
        crop = rgb[y0:y1, x0:x1]
        scale = THUMB_HEIGHT_PX / max(1, crop.shape[0])
        crop = cv2.resize(crop, (max(1, int(crop.shape[1] * scale)), THUMB_HEIGHT_PX), interpolation=cv2.INTER_AREA)
        path = out_dir / f"pose_{p.pose_id:04d}.jpg"
        cv2.imwrite(str(path), crop[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 85])
        written[p.pose_id] = path
    return written
