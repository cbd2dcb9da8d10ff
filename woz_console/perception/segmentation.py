"""Paper II-C/II-D, steps 1-6 composed: one frame -> BodyParts (labels, part boxes, skin regions, notes)."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.body import MODEL_PARTS, PART_LABELS, PartLabel
from kinect_io.frames import RGBDFrame
from woz_console.perception.arm_sides import assign_arm_sides
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.mask_views import as_u8
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.separation import separate_regions
from woz_console.perception.skin import detect_skin
from woz_console.perception.skin_fragments import rejoin_fragments
from woz_console.perception.skin_regions import classify_skin_regions, skin_components
from woz_console.perception.body_geometry import body_geometry
from woz_console.perception.trunks import segment_trunks
from woz_console.perception.types import BodyParts, Box, Foreground, Initialisation

PART_NAMES: tuple[str, ...] = MODEL_PARTS + ("lower_body",)

_CASE_NAMES = {"head": "Case 1", "lower_arm": "Case 2", "crossed_arms": "Case 3a",
               "two_touching": "Case 3b", "all_three": "Case 4"}


def mask_box(mask: np.ndarray) -> Box | None:
    """Box.from_mask, but through cv2.boundingRect (much faster on full frames)."""
    x, y, w, h = cv2.boundingRect(as_u8(mask))
    return Box(x, y, x + w, y + h) if w > 0 else None


_PART_INTS = tuple((name, int(PART_LABELS[name])) for name in PART_NAMES)


def _median_column(mask: np.ndarray) -> float:
    """np.median(np.nonzero(mask)[1]) from the column counts (the same number)."""
    # (the counts by cv2.reduce over the 0/1 view: ~2.5x cheaper than count_nonzero(axis=0))
    cum = np.cumsum(cv2.reduce(as_u8(mask), 0, cv2.REDUCE_SUM, dtype=cv2.CV_32S).ravel())
    n = int(cum[-1])
    lo = int(np.searchsorted(cum, (n - 1) // 2, side="right"))
    hi = int(np.searchsorted(cum, n // 2, side="right"))
    return (lo + hi) / 2.0


def boxes_from_labels(labels: np.ndarray, within: Box | None = None) -> dict[str, Box | None]:
    """One Box per part name (None where the part has no pixels); ``within`` limits the search."""
    x0, y0 = (within.x0, within.y0) if within is not None else (0, 0)
    crop = labels[within.y0:within.y1, within.x0:within.x1] if within is not None else labels
    # (one contiguous copy of the box: the part-by-part compares on it are cheaper than on the
    # frame's strided view, ~0.03 ms a frame)
    crop = np.ascontiguousarray(crop) if crop.dtype == np.uint8 else crop.astype(np.uint8)
    out: dict[str, Box | None] = {}
    for name, label in _PART_INTS:
        # (cv2.compare's 0/255 mask: cheaper than numpy's == and no bool view needed)
        x, y, w, h = cv2.boundingRect(cv2.compare(crop, label, cv2.CMP_EQ))
        out[name] = Box(x + x0, y + y0, x + w + x0, y + h + y0) if w > 0 else None
    return out


def _empty(shape: tuple[int, int], notes: tuple[str, ...], skin=None) -> BodyParts:
    return BodyParts(np.zeros(shape, np.uint8), {n: None for n in PART_NAMES}, skin, notes)


def _midline_px(fg_crop: np.ndarray, skin_crop: np.ndarray, heights: np.ndarray,
                init: Initialisation | None, x0: int) -> float:
    """Image column of the upper trunk's centre: median column of non-skin data in the trunk band."""
    if init is not None:
        # (in place; NaN heights -- no depth -- compare False, so no isfinite pass is needed)
        band = heights > init.waist_height_m
        band &= heights < init.shoulder_height_m
        band &= fg_crop
        band &= ~skin_crop
        if np.count_nonzero(band) > 20:
            return _median_column(band) + x0
    body = fg_crop & ~skin_crop
    cols = np.nonzero(body)[1]
    return float(np.median(cols)) + x0 if cols.size else float(x0 + fg_crop.shape[1] / 2)


def segment_body_parts(frame: RGBDFrame, *, initialisation: Initialisation | None,
                       config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                       foreground: Foreground | None = None,
                       background: np.ndarray | None = None) -> BodyParts:
    """Steps 1-6 for one frame.

    Without an initialisation only the head and lower arms are segmented (the trunks need the
    waist and hip heights); notes say so. When the foreground is not a single person the
    labels are empty and the notes carry the foreground's reason.
    """
    H, W = frame.depth_m.shape
    fg = foreground if foreground is not None else extract_foreground(frame, config=config, background=background)
    if not fg.found:
        return _empty((H, W), (fg.reason or "no person",))
    model = initialisation.skin_rg if initialisation is not None else ()
    # (the tracked person's model, the same frame after frame: its answers kept per colour)
    skin = detect_skin(frame, fg, config=config, model=model, remember=True)
    # One labelling of the skin serves both steps when re-joining left the mask unchanged.
    comps = skin_components(skin)
    skin, n_joined = rejoin_fragments(skin, frame.depth_m, frame.intrinsics, config=config,
                                      fallback_depth_m=fg.person_depth_m, components=comps)
    regions = classify_skin_regions(skin, frame.depth_m, frame.intrinsics, config=config,
                                    fallback_depth_m=fg.person_depth_m,
                                    components=comps if n_joined == 0 else None)
    notes = [f"{_CASE_NAMES[r.case]} ({r.case}) at {r.box.centroid_px[0]:.0f},{r.box.centroid_px[1]:.0f}"
             for r in regions.regions if r.case in _CASE_NAMES]
    if n_joined:
        notes.append(f"{n_joined} skin piece(s) re-joined to the lower arm they continue (wrist gap)")
    # (one person: extract_foreground's box of it is the mask's bounding rectangle)
    box = fg.person_boxes[0] if len(fg.person_boxes) == 1 else mask_box(fg.mask)
    up = initialisation.up_cam if initialisation is not None else (0.0, -1.0, 0.0)
    geo = body_geometry(frame, box, up)
    fg_crop = fg.mask[box.y0:box.y1, box.x0:box.x1]
    skin_crop = regions.mask[box.y0:box.y1, box.x0:box.x1]
    mid = _midline_px(fg_crop, skin_crop, geo.heights_m, initialisation, box.x0)
    # Where the head skin (face + neck, centroid ~0.09 H below the top of the head: Drillis &
    # Contini chin at 0.870 H, acromion 0.818 H) should be: below the top of the person near
    # the midline.
    stature = initialisation.stature_m if initialisation is not None else 1.70
    px_per_m = frame.intrinsics.fy / max(fg.person_depth_m, 0.3)
    # (min/max of Python floats: np.clip's value, without its ~30 us of array machinery)
    c0 = int(min(max(mid - 0.1 * px_per_m - box.x0, 0), box.width - 1))
    c1 = int(min(max(mid + 0.1 * px_per_m - box.x0, c0 + 1), box.width))
    rows = np.nonzero(fg_crop[:, c0:c1].any(axis=1))[0]
    top = (rows[0] if rows.size else 0) + box.y0
    expected_head = (mid, top + 0.09 * stature * px_per_m)
    sep = separate_regions(regions, midline_x_px=mid, depth_m=fg.person_depth_m,
                           intrinsics=frame.intrinsics, config=config, expected_head_px=expected_head,
                           depth_image_m=frame.depth_m)
    notes += list(sep.notes)
    if initialisation is None:
        labels = np.zeros((H, W), np.uint8)
        for m, part in ((sep.head, PartLabel.HEAD), (sep.left_lower_arm, PartLabel.LEFT_LOWER_ARM),
                        (sep.right_lower_arm, PartLabel.RIGHT_LOWER_ARM)):
            if m is not None:
                labels[m] = part
        notes.append("not initialised: trunks, upper arms and lower body need the waist/hip heights")
    else:
        labels, tnotes = segment_trunks(frame, fg.mask, sep, initialisation, config=config, geometry=geo,
                                        person_depth_m=fg.person_depth_m)
        notes += list(tnotes)
        # Each lower arm's side from the upper arm it joins (the skin-only answer of separation
        # ties where forearms lie stacked across the body).
        labels, snotes = assign_arm_sides(labels, frame.depth_m, box, px_per_m, config)
        notes += list(snotes)
    return BodyParts(labels, boxes_from_labels(labels, box), regions, tuple(notes))
