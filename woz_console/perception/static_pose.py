"""Paper II-E: static-pose identification from the body parts' bounding boxes, timed on the source clock.

Every part's bounding box (centroid and size, each normalised by the image width/height) is
compared with the *reference*: the mean measurement of the frames of the current hold so far
(the paper's "previous consecutive set of images"). The pose is the same while every part
stays within the tolerance (2.5 %) of it; held for 4 s of source time it is a static pose.
Comparing with the set, not with the single previous frame, is deliberate: at 30 fps a slow
transition moves far less than 2.5 % per frame and would otherwise count as a hold (a phantom
pose). Comparing with the set's mean rather than its first frame is deliberate too: a hold
often begins while the limbs are still settling (the last 1-2 % of the movement), and a first
frame from that tail would leave the settled pose near the tolerance for the whole hold.

Rules for parts that come and go (ours, but for the occluded parts of the paper's Results):
- a part missing in both the reference and the frame is consistent; a sliver of a part (box
  below ``min_part_box`` of the image in both dimensions, or below ``min_part_area_of_trunk``
  of the upper trunk's box area) counts as missing (a peeking hand or upper arm);
- a part whose size is near that limit (within ``marginal_band`` of it either way) is
  *marginal*: a hand peeking out from behind the back while the person sways is sometimes
  just over it and sometimes just under, with no change of pose. A marginal part is consistent
  with its absence and with another marginal measurement; it compares normally with a fully
  visible one (the hand coming out from behind the back is a change);
- a part seen in the reference but missing from the frame is occluded, and for up to
  ``StaticPoseConfig.estimate_occluded_s`` of source time it is estimated as the paper's
  Results estimate occluded parts, "from previous frames and the present location of
  adjoining body parts": the reference's box, moved with an adjoining part of the reverse tree
  (reverse_tree.TREE_PARENTS) seen in both. Missing longer, it is gone (an arm moved behind
  the back, not a forearm hidden for a moment): a change from its first missing frame.
  That estimate (its size kept, its centroid moved as the adjoining part's) is within the
  tolerance whenever the adjoining part is, whose own comparison decides; with no adjoining
  part seen in both, the disappearance is a change;
- otherwise a part appearing or disappearing is a change, like leaving the tolerance;
- a change must persist for more than ``max_glitch_s`` of source time to break the hold
  (segmentation dropouts of a few frames are forgiven, and do not enter the reference); the
  hold then ended at the first frame of that run (``t_end``), and a new hold starts at the
  current frame -- or, for a run that broke before it was a static pose, at an earlier frame of
  it from which the same rule holds through the current frame (``StaticPoseConfig.rebase_*``:
  a run begun in the movement's tail carries the settling limb in its mean).

The paper segmented every 10th frame to save time; here segmentation is fast enough for every
frame (scripts/bench.py), which gives t_start / t_end to one frame period instead of ten, and
timing is by timestamps so a dropped frame or another frame rate changes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping, NamedTuple

from woz_console.perception.classification_config import StaticPoseConfig
from woz_console.perception.reverse_tree import TREE_PARENTS
from woz_console.perception.types import Box

# The reverse tree's links, both ways: the parts an occluded part is estimated against.
ADJOINING: Mapping[str, tuple[str, ...]] = {
    name: tuple(sorted(set(parents) | {child for child, ps in TREE_PARENTS.items() if name in ps}))
    for name, parents in TREE_PARENTS.items()}


class PartMeasure(NamedTuple):
    """One part's normalised box: centroid x / width, centroid y / height, box width / width,
    box height / height; marginal = its size is near the sliver limit (see the module doc)."""

    cx: float
    cy: float
    w: float
    h: float
    marginal: bool = False

    def deviation(self, other: "PartMeasure") -> float:
        """The largest difference of the four normalised values."""
        return max(abs(self.cx - other.cx), abs(self.cy - other.cy), abs(self.w - other.w), abs(self.h - other.h))


@dataclass(frozen=True)
class StaticTrackerState:
    """Where the current hold stands. Frozen: `update` returns a new state."""

    reference: Mapping[str, PartMeasure | None] | None = None  # mean measurement of the hold's frames
    n_frames: int = 0  # frames in that mean
    t_start: float | None = None
    t_detected: float | None = None  # set once the hold has lasted hold_s
    glitch_frames: int = 0  # consecutive frames that differ from the reference
    glitch_t: float | None = None  # time of the first of them (source clock)
    last_t: float | None = None
    # (part, time it went missing) of the parts estimated as occluded (StaticPoseConfig.estimate_occluded_s)
    occluded_since: tuple[tuple[str, float], ...] = ()
    # (t, measurement) of the run's frames within hold_s, while it is not yet a static pose:
    # where a broken run may begin again (StaticPoseConfig.rebase_step_s)
    history: tuple[tuple[float, Mapping[str, PartMeasure] | None], ...] = ()


@dataclass(frozen=True)
class StaticUpdate:
    """What one frame changed: held time, a newly detected static pose, an ended one."""

    held_s: float
    detected: bool = False  # this frame the hold reached hold_s (t_start, t_detected set)
    ended: bool = False  # a detected static pose ended (t_start, t_detected, t_end set)
    t_start: float | None = None
    t_detected: float | None = None
    t_end: float | None = None


def measure_boxes(boxes: Mapping[str, Box | None] | None, image_size: tuple[int, int], *,
                  config: StaticPoseConfig = StaticPoseConfig()) -> dict[str, PartMeasure | None] | None:
    """Normalised centroid + size of every part's box; None when no person (required part missing)."""
    if boxes is None:
        return None
    if any(boxes.get(name) is None for name in config.required_parts):
        return None
    width, height = image_size
    trunk = boxes.get("upper_trunk")
    out: dict[str, PartMeasure | None] = {}
    for name, box in boxes.items():
        if name not in config.tracked_parts:
            continue
        if box is None:
            out[name] = None
            continue
        w_n, h_n = box.width / width, box.height / height
        size = sliver_ratio(box, trunk, image_size, config=config)
        if size < 1.0 - config.marginal_band:
            out[name] = None  # too small to track at the tolerance: counts as absent
            continue
        cx, cy = box.centroid_px
        out[name] = PartMeasure(cx / width, cy / height, w_n, h_n, marginal=size < 1.0 + config.marginal_band)
    return out


def sliver_ratio(box: Box, trunk: Box | None, image_size: tuple[int, int], *,
                 config: StaticPoseConfig = StaticPoseConfig()) -> float:
    """A part box's size relative to the sliver limit (below 1 on either criterion: a sliver):
    the larger of its image-normalised width and height over min_part_box, and (with an upper
    trunk box) its area over min_part_area_of_trunk x the trunk's."""
    width, height = image_size
    size = max(box.width / width, box.height / height) / config.min_part_box
    min_area_px = config.min_part_area_of_trunk * trunk.width * trunk.height if trunk is not None else 0.0
    if min_area_px > 0:
        size = min(size, box.width * box.height / min_area_px)
    return size


def same_pose(reference: Mapping[str, PartMeasure | None], current: Mapping[str, PartMeasure | None],
              tolerance: float, *, estimate_occluded: bool = False, gone: frozenset[str] = frozenset()) -> bool:
    """True when every part is within tolerance of the reference (missing in both = consistent;
    a marginal part is consistent with absence and with another marginal one; with
    estimate_occluded, a part missing from the frame -- but those in gone -- is consistent when
    an adjoining part is seen in both: its estimate moves with that part, compared in its own
    right)."""
    for name in set(reference) | set(current):
        a, b = reference.get(name), current.get(name)
        if a is None and b is None:
            continue
        if a is None or b is None:
            if (a or b).marginal:
                continue
            if b is None and estimate_occluded and name not in gone and any(
                    reference.get(k) is not None and current.get(k) is not None for k in ADJOINING.get(name, ())):
                continue
            return False
        if a.marginal and b.marginal:
            continue
        if a.deviation(b) > tolerance:
            return False
    return True


def update(state: StaticTrackerState, boxes: Mapping[str, Box | None] | None, t_s: float, *,
           image_size: tuple[int, int],
           config: StaticPoseConfig = StaticPoseConfig()) -> tuple[StaticTrackerState, StaticUpdate]:
    """Advance the tracker by one frame.

    Args:
        boxes: the frame's part boxes (BodyParts.boxes), or None when no person was segmented.
        t_s: the frame's source timestamp (seconds).
        image_size: (width, height) in pixels, for the normalisation.
    """
    current = measure_boxes(boxes, image_size, config=config)
    return _advance(state, current, t_s, config, rebase=config.rebase_step_s > 0)


def _advance(state: StaticTrackerState, current: Mapping[str, PartMeasure | None] | None, t_s: float,
             config: StaticPoseConfig, *, rebase: bool) -> tuple[StaticTrackerState, StaticUpdate]:
    """update() on a frame's measurement (measure_boxes); rebase: a broken run may begin again
    at an earlier frame of it (_rebased)."""
    if state.last_t is not None and t_s < state.last_t:
        state = StaticTrackerState()  # the clock went backwards (a new source): start over
    if state.reference is None:
        if current is None:
            return replace(state, last_t=t_s), StaticUpdate(held_s=0.0)
        return _start(current, t_s), StaticUpdate(held_s=0.0)

    assert state.t_start is not None
    history = _history(state, current, t_s, config)
    since, gone = _occluded(state, current, t_s, config.estimate_occluded_s)
    if since != state.occluded_since:
        state = replace(state, occluded_since=since)
    if current is not None and same_pose(state.reference, current, config.tolerance,
                                         estimate_occluded=config.estimate_occluded_s > 0, gone=gone):
        held = t_s - state.t_start
        reference, n = _add_to_mean(state.reference, state.n_frames, current)
        if state.t_detected is None and held >= config.hold_s:
            new = replace(state, reference=reference, n_frames=n, t_detected=t_s, glitch_frames=0,
                          glitch_t=None, last_t=t_s, history=())
            return new, StaticUpdate(held_s=held, detected=True, t_start=state.t_start, t_detected=t_s)
        return (replace(state, reference=reference, n_frames=n, glitch_frames=0, glitch_t=None, last_t=t_s,
                        history=history),
                StaticUpdate(held_s=held, t_start=state.t_start, t_detected=state.t_detected))

    # This frame differs from the reference (a part gone since it went missing).
    glitch_t = state.glitch_t if state.glitch_frames else min([t_s] + [t for n, t in since if n in gone])
    glitches = state.glitch_frames + 1
    if t_s - glitch_t <= config.max_glitch_s:
        return (replace(state, glitch_frames=glitches, glitch_t=glitch_t, last_t=t_s, history=history),
                StaticUpdate(held_s=t_s - state.t_start, t_start=state.t_start, t_detected=state.t_detected))
    # The change persisted: the hold ended at the first differing frame.
    ended = state.t_detected is not None
    if rebase and not ended and current is not None and glitch_t - state.t_start >= config.rebase_min_held_s:
        again = _rebased(history, state.t_start, config)
        if again is not None:
            return again
    result = StaticUpdate(held_s=0.0, ended=ended, t_start=state.t_start if ended else None,
                          t_detected=state.t_detected, t_end=glitch_t if ended else None)
    new = _start(current, t_s) if current is not None else StaticTrackerState(last_t=t_s)
    return new, result


def finish(state: StaticTrackerState) -> tuple[StaticTrackerState, StaticUpdate]:
    """The recording ended: a detected static pose ends at the last frame's time."""
    if state.t_detected is None or state.last_t is None:
        return StaticTrackerState(), StaticUpdate(held_s=0.0)
    return StaticTrackerState(), StaticUpdate(held_s=0.0, ended=True, t_start=state.t_start,
                                              t_detected=state.t_detected, t_end=state.last_t)


def _occluded(state: StaticTrackerState, current: Mapping[str, PartMeasure | None] | None, t_s: float,
              window_s: float) -> tuple[tuple[tuple[str, float], ...], frozenset[str]]:
    """(part, time it went missing) of the reference's parts missing from this frame, and those
    missing longer than window_s (gone: no longer estimated). Nothing when window_s is 0."""
    if window_s <= 0 or state.reference is None:
        return (), frozenset()
    if current is None:  # (no person on this frame: a glitch or the end of the run)
        return state.occluded_since, frozenset()
    was = dict(state.occluded_since)
    since = tuple((n, was.get(n, t_s)) for n, a in state.reference.items()
                  if a is not None and not a.marginal and current.get(n) is None)
    return since, frozenset(n for n, t in since if t_s - t > window_s)


def _start(current: Mapping[str, PartMeasure | None], t_s: float) -> StaticTrackerState:
    return StaticTrackerState(reference=dict(current), n_frames=1, t_start=t_s, last_t=t_s,
                              history=((t_s, current),))


def _history(state: StaticTrackerState, current: Mapping[str, PartMeasure | None] | None, t_s: float,
             config: StaticPoseConfig) -> tuple:
    """The run's frames with this one, within hold_s of it (none once the run is a static pose)."""
    if config.rebase_step_s <= 0 or state.t_detected is not None:
        return ()
    kept = state.history
    k = 0
    while k < len(kept) and t_s - kept[k][0] > config.hold_s:
        k += 1
    return kept[k:] + ((t_s, current),)


def _rebased(history: tuple, t_old_start: float, config: StaticPoseConfig
             ) -> tuple[StaticTrackerState, StaticUpdate] | None:
    """The broken run begun again at the earliest of its frames (one every rebase_step_s, after
    its old start and within rebase_window_s of it) from which the rule holds through the last
    frame; None when none does.

    Tried from the earliest start on; the current frame must itself be within the tolerance of
    the rebased run (not a glitch of it). A start on a frame the old run forgave as a glitch
    fails where a later one may not, so every start is tried until one holds."""
    t_now = history[-1][0]
    starts, last = [], None
    for k, (t, m) in enumerate(history[:-1]):
        if t - t_old_start > config.rebase_window_s + 1e-9:
            break
        if t > t_old_start and m is not None and (last is None or t - last >= config.rebase_step_s - 1e-9):
            starts.append(k)
            last = t
    for k in starts:
        t0, m0 = history[k]
        state = _start(m0, t0)
        for t, m in history[k + 1:]:
            state, _ = _advance(state, m, t, config, rebase=False)
            if state.t_start != t0:
                break
        else:
            if state.glitch_frames == 0:
                break
    else:
        return None
    if state.t_detected is not None:  # (held hold_s by now: a static pose as of this frame)
        state = replace(state, t_detected=t_now, history=())
        return state, StaticUpdate(held_s=t_now - state.t_start, detected=True, t_start=state.t_start,
                                   t_detected=t_now)
    return state, StaticUpdate(held_s=t_now - state.t_start, t_start=state.t_start)


def _add_to_mean(reference: Mapping[str, PartMeasure | None], n: int,
                 current: Mapping[str, PartMeasure | None]) -> tuple[dict[str, PartMeasure | None], int]:
    """The running mean of the hold's measurements with one more (consistent) frame.

    Only frames judged the same pose are added, so presence per part matches the reference.
    """
    out: dict[str, PartMeasure | None] = {}
    for name in set(reference) | set(current):
        a, b = reference.get(name), current.get(name)
        if a is None or b is None:
            # A marginal part seen on one side only, or an occluded one (its estimate is the
            # reference's box, StaticPoseConfig.estimate_occluded_s): keep what the reference had.
            out[name] = a
            continue
        out[name] = PartMeasure((a.cx * n + b.cx) / (n + 1), (a.cy * n + b.cy) / (n + 1),
                                (a.w * n + b.w) / (n + 1), (a.h * n + b.h) / (n + 1),
                                marginal=a.marginal or b.marginal)
    return out, n + 1
