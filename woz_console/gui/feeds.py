"""The live colour/depth feeds: part boxes drawn in the paper's colours, colour-mapped depth, JPEG push."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import cv2
import numpy as np

from kinect_io.body import PART_COLORS_RGB
from woz_console.perception.mask_views import as_u8
from woz_console.perception.types import Box

# Short on-image tags so the operator can tell left from right at a glance (the person's sides).
PART_TAGS: Mapping[str, str] = {
    "head": "head", "upper_trunk": "upper trunk", "lower_trunk": "lower trunk",
    "left_upper_arm": "L upper arm", "right_upper_arm": "R upper arm",
    "left_lower_arm": "L lower arm", "right_lower_arm": "R lower arm", "lower_body": "lower body",
}


@dataclass(frozen=True)
class FeedConfig:
    """How the feeds are rendered. Depth range = the Kinect v1's working range (0.5-4 m)."""

    jpeg_quality: int = 75  # docs/libraries.md: q75 = 0.8 ms / 42 KiB at 640x480
    depth_near_m: float = 0.5
    depth_far_m: float = 4.0
    box_thickness_px: int = 2
    draw_lower_body: bool = False  # the paper's Fig. 4 draws only the seven model parts


def draw_part_boxes(rgb: np.ndarray, boxes: Mapping[str, Box | None] | None,
                    config: FeedConfig = FeedConfig()) -> np.ndarray:
    """Copy of ``rgb`` (H, W, 3 uint8) with one labelled rectangle per found part."""
    out = np.array(rgb, copy=True)
    if not boxes:
        return out
    for name, box in boxes.items():
        if box is None or (name == "lower_body" and not config.draw_lower_body):
            continue
        color = PART_COLORS_RGB.get(name, (255, 255, 255))
        cv2.rectangle(out, (box.x0, box.y0), (box.x1 - 1, box.y1 - 1), color, config.box_thickness_px)
        tag = PART_TAGS.get(name, name)
        (tw, th), _ = cv2.getTextSize(tag, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
        y_text = box.y0 - 3 if box.y0 - th - 4 >= 0 else box.y0 + th + 3
        cv2.rectangle(out, (box.x0, y_text - th - 2), (box.x0 + tw + 2, y_text + 2), color, -1)
        cv2.putText(out, tag, (box.x0 + 1, y_text), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                    cv2.LINE_AA)
    return out


def colorize_depth(depth_m: np.ndarray, config: FeedConfig = FeedConfig(),
                   foreground: np.ndarray | None = None) -> np.ndarray:
    """(H, W) float32 metres -> (H, W, 3) uint8 RGB (TURBO, near = red); no reading = black.

    ``foreground`` (H, W bool), when given, is outlined in white so the operator sees what the
    pipeline took to be the person.
    """
    return cv2.cvtColor(colorize_depth_bgr(depth_m, config, foreground), cv2.COLOR_BGR2RGB)


def colorize_depth_bgr(depth_m: np.ndarray, config: FeedConfig = FeedConfig(),
                       foreground: np.ndarray | None = None) -> np.ndarray:
    """colorize_depth in OpenCV's BGR order, what the JPEG encoder takes (no conversion there and back)."""
    z = np.asarray(depth_m, dtype=np.float32)
    span = config.depth_far_m - config.depth_near_m
    # clip((far - z) / span, 0, 1) * 255, truncated: near -> 255 -> the red end of TURBO. The
    # same float32 operations as the plain expression, in one buffer.
    scaled = np.subtract(config.depth_far_m, z)
    np.divide(scaled, span, out=scaled)
    np.clip(scaled, 0.0, 1.0, out=scaled)
    np.multiply(scaled, 255.0, out=scaled)
    bgr = cv2.applyColorMap(scaled.astype(np.uint8), cv2.COLORMAP_TURBO)
    # No reading -> black. A masked AND, not bgr[z <= 0] = 0: the boolean fancy index took
    # ~4.4 ms a frame (about half the pixels of a room have no reading), this ~0.3 ms.
    keep = np.logical_not(z <= 0).view(np.uint8)
    bgr = cv2.bitwise_and(bgr, bgr, mask=keep)
    if foreground is not None and foreground.any():
        contours, _ = cv2.findContours(as_u8(np.ascontiguousarray(foreground)), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(bgr, contours, -1, (255, 255, 255), 1)
    return bgr


def draw_analysis_age(rgb: np.ndarray, result_index: int, behind_frames: int, age_ms: float | None) -> np.ndarray:
    """Tag (in place) the bottom-left corner with the analysed frame when the boxes are older than
    the picture: exact for this very image (the feed line under it is refreshed at 5 Hz only)."""
    if behind_frames <= 0:
        return rgb
    tag = f"boxes: #{result_index} (-{behind_frames} fr" + (f", {age_ms:.0f} ms)" if age_ms is not None else ")")
    (tw, th), _ = cv2.getTextSize(tag, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)
    h = rgb.shape[0]
    cv2.rectangle(rgb, (0, h - th - 8), (tw + 8, h), (0, 0, 0), -1)
    cv2.putText(rgb, tag, (4, h - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 210, 80), 1, cv2.LINE_AA)
    return rgb


def encode_jpeg(rgb: np.ndarray, quality: int) -> bytes:
    """(H, W, 3) uint8 RGB -> JPEG bytes (what viser's image element would make of it)."""
    return encode_jpeg_bgr(cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR), quality)


def encode_jpeg_bgr(bgr: np.ndarray, quality: int) -> bytes:
    """(H, W, 3) uint8 BGR -> JPEG bytes."""
    ok, buf = cv2.imencode(".jpg", bgr, [int(cv2.IMWRITE_JPEG_QUALITY), int(quality)])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


# --- frame stamp: the benchmark reads the frame index back out of the displayed JPEG ---
STAMP_BITS = 20
STAMP_CELL_PX = 8  # one bit = an 8x8 block, robust to JPEG at q75


def stamp_index(rgb: np.ndarray, index: int) -> np.ndarray:
    """Paint ``index`` as a row of black/white 8x8 blocks (LSB first) into the top-left corner."""
    out = np.array(rgb, copy=True)
    c = STAMP_CELL_PX
    out[0:c + 4, 0:(STAMP_BITS + 2) * c] = (0, 0, 0)
    for bit in range(STAMP_BITS):
        if (index >> bit) & 1:
            out[2:2 + c, (bit + 1) * c:(bit + 2) * c] = (255, 255, 255)
    # A white start cell makes a missing stamp distinguishable from index 0.
    out[2:2 + c, 0:c] = (255, 255, 255)
    return out


def read_stamp(rgb: np.ndarray) -> int | None:
    """Inverse of stamp_index (for tests; the benchmark does the same in the page)."""
    c = STAMP_CELL_PX
    if rgb[2 + c // 2, c // 2].mean() < 128:
        return None
    value = 0
    for bit in range(STAMP_BITS):
        if rgb[2 + c // 2, (bit + 1) * c + c // 2].mean() >= 128:
            value |= 1 << bit
    return value
