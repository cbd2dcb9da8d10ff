"""Paper II-A (an arm not visible, last seen going behind the body, is A): the memory of where each lower arm was seen.

Per side, the recent sightings of the lower arm (its depth relative to the upper trunk, a sample
of its points): `went_behind` reads from them whether a vanished arm went behind the body, and
`last_sighting_in_hold` finds where a hidden arm was seen in the static pose's hold (paper II-E)
for nisa_features.sighted_arm_class. The pipeline updates the memory every frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from woz_console.perception.classification_config import ClassificationConfig

_NO_POINTS = np.zeros((0, 3))
_NO_POINTS.flags.writeable = False


@dataclass(frozen=True, eq=False)
class ArmSighting:
    t_s: float
    rel_depth_m: float  # lower arm median depth minus upper trunk median depth (+ = behind)
    # (N, 3) a sample of the lower arm's visible points (camera frame, metres; read-only): where
    # it was, to be measured in a later fit's upper trunk frame (nisa_features.sighted_arm_class)
    points_cam_m: np.ndarray = field(default_factory=lambda: _NO_POINTS)


@dataclass(frozen=True)
class ArmMemory:
    """Recent sightings of each lower arm (the last second of visibility), per side."""

    left: tuple[ArmSighting, ...] = ()
    right: tuple[ArmSighting, ...] = ()


def update_arm_memory(memory: ArmMemory, side: str, rel_depth_m: float | None, t_s: float,
                      window_s: float = 1.0, points_cam_m: np.ndarray | None = None,
                      gap_s: float = 0.0, max_age_s: float = 10.0) -> ArmMemory:
    """Add a sighting (rel_depth_m None = not visible this frame: the memory is kept as it was).

    points_cam_m: (N, 3) a sample of that lower arm's visible points, kept with the sighting.
    window_s: how much of the past is kept -- of visibility when gap_s > 0 (intervals between
    sightings longer than gap_s do not count, and nothing older than max_age_s is kept: a blip
    after the arm was long unseen leaves its last second of visibility in the memory), else of
    source time.
    """
    if rel_depth_m is None:
        return memory
    old = getattr(memory, side)
    pts = _NO_POINTS if points_cam_m is None else np.array(points_cam_m, float).reshape(-1, 3)
    pts.flags.writeable = False
    new = ArmSighting(t_s, float(rel_depth_m), pts)
    if gap_s <= 0:
        kept = tuple(s for s in old if t_s - s.t_s <= window_s) + (new,)
    else:
        seen, i, later = 0.0, len(old), t_s
        while i > 0 and t_s - old[i - 1].t_s <= max_age_s:
            dt = later - old[i - 1].t_s
            seen += dt if dt <= gap_s else 0.0
            if seen > window_s:
                break
            i -= 1
            later = old[i].t_s
        kept = old[i:] + (new,)
    return ArmMemory(**{**{"left": memory.left, "right": memory.right}, side: kept})


def went_behind(sightings: tuple[ArmSighting, ...], t_now: float,
                config: ClassificationConfig = ClassificationConfig(), min_rise_m: float = 0.03) -> bool:
    """True when the arm was last seen moving back past the trunk's visible surface, recently.

    Or last seen already behind the body (behind_body_m past the trunk's visible surface): a
    hand held behind the back that peeks out now and then keeps refreshing the sightings
    without moving, so the rise alone misses it.
    """
    if not sightings or t_now - sightings[-1].t_s > config.last_seen_max_s:
        return False
    if _going_behind(sightings, config, min_rise_m):
        return True
    # A blip after the arm vanished (ClassificationConfig.sighting_blip_s): seen again for less
    # than that after more than that unseen is another region taking the label for a frame or
    # two (tuning seed 5 hold 29: the left forearm 0.06 -> 0.15 m behind the trunk's surface,
    # gone for 0.3 s, then 2 frames of the rising right forearm's piece labelled left at
    # -0.05 m). The arm's own track is the one before the gap.
    # A shorter gap than that also makes a blip when the blip is shorter than the gap and lies
    # in front of the trunk's surface while the track before it ended behind it: the hand did
    # not pass round the body unseen (tuning seeds 12 hold 20 and 17 hold 26, hand on head and
    # the other behind: the left forearm 0.09 -> 0.16 m and 0.02 -> 0.13 m behind, unseen 0.13 /
    # 0.17 s, then 1-2 frames at -0.04 / -0.08 m and never again in the 4 s hold).
    # Blips are stripped from the end one by one: a hand behind the back whose label another
    # region takes for a frame now and then (tuning seed 17 hold 32, hands behind the back
    # leaning forward: the head labelled a lower arm on single frames 0.2-0.6 s apart).
    end = len(sightings)
    while config.sighting_blip_s > 0 and (k := _blip_start(sightings[:end], t_now, config)) is not None:
        if _going_behind(sightings[:k], config, min_rise_m):
            return True
        end = k
    # The label taken over by another region as the arm vanished (tuning seed 11 hold 10: the
    # left forearm going behind the back, its true depth 0.10 -> 0.27 m behind the trunk's
    # surface while shrinking to a few pixels; then 4 frames of 750-1340 px at -0.02 m, the other
    # arm rising to the head): a jump between consecutive sightings faster than a hand moves is
    # not the arm. Its own track is the one before the last such jump, if that was longer.
    # A region that took the label in pieces (two or more runs, none lasting sighting_blip_s) is
    # not the arm either, however many sightings it has: the jumps before it are looked at in
    # turn (tuning seed 11 hold 8, hand on head and the other behind, 1.5 m: the right forearm
    # 0.17 -> 0.26 m behind, then the raised left forearm labelled right in 5 runs of 0-0.17 s
    # over 1.4 s, the first 0.28 m in front of it 0.07 s later).
    for k in range(len(sightings) - 1, 0, -1):
        a, b = sightings[k - 1], sightings[k]
        if abs(b.rel_depth_m - a.rel_depth_m) > config.hand_max_speed_mps * (b.t_s - a.t_s) + config.sighting_depth_noise_m:
            before, after = sightings[:k], sightings[k:]
            pieces = _runs_s(after, config)
            in_pieces = len(pieces) > 1 and max(pieces) < config.sighting_blip_s
            if (len(before) > len(after) or in_pieces) and _going_behind(before, config, min_rise_m):
                return True
            if not in_pieces:
                return False
    return False


def _runs_s(sightings: tuple[ArmSighting, ...], config: ClassificationConfig) -> list[float]:
    """How long each run of sightings lasted (runs split where a gap exceeds sighting_blip_gap_s)."""
    runs, start = [], sightings[0].t_s
    for a, b in zip(sightings, sightings[1:]):
        if b.t_s - a.t_s > config.sighting_blip_gap_s:
            runs.append(a.t_s - start)
            start = b.t_s
    return runs + [sightings[-1].t_s - start]


def _blip_start(sightings: tuple[ArmSighting, ...], t_now: float, config: ClassificationConfig) -> int | None:
    """Index of the first sighting of a trailing blip (went_behind), None when the track ends in none."""
    blip = config.sighting_blip_s
    for k in range(len(sightings) - 1, 0, -1):
        run_s = sightings[-1].t_s - sightings[k].t_s
        if run_s >= blip:
            return None
        gap_s = sightings[k].t_s - sightings[k - 1].t_s
        if gap_s > blip:
            return k
        if (gap_s > max(run_s, config.sighting_blip_gap_s) and t_now - sightings[-1].t_s > run_s
                and all(s.rel_depth_m < config.behind_depth_m for s in sightings[k:])):
            return k
    return None


def _going_behind(sightings: tuple[ArmSighting, ...], config: ClassificationConfig, min_rise_m: float) -> bool:
    last = sightings[-1].rel_depth_m
    rise = last - min(s.rel_depth_m for s in sightings)
    return last >= config.behind_depth_m and (rise >= min_rise_m or last >= config.behind_body_m)


def last_sighting_in_hold(sightings: tuple[ArmSighting, ...], hold_start_t_s: float | None,
                          config: ClassificationConfig = ClassificationConfig()) -> ArmSighting | None:
    """The last sighting with points taken while this static pose was held (or just before it began)."""
    if hold_start_t_s is None:
        return None
    since = hold_start_t_s - config.sighting_before_hold_s
    for s in reversed(sightings):
        if s.t_s < since:
            return None
        if len(s.points_cam_m) >= config.sighting_min_points:
            return s
    return None
