"""Frozen thresholds of static-pose detection [II-E] and NISA classification [II-A], each with its source."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, TypeVar

from kinect_io.body import MODEL_PARTS
from kinect_io.errors import InputError

C = TypeVar("C")


@dataclass(frozen=True)
class StaticPoseConfig:
    """Paper II-E: when the segmented parts are "the same pose", and for how long it must be held."""

    # Paper II-E: "within an allowable error of 2.5 %" of normalised box centroid and size.
    tolerance: float = 0.025
    # Paper II-A: static poses "are held for at least four seconds" (source-clock seconds).
    hold_s: float = 4.0
    # Ours: a part may be missing / out of tolerance for up to this long (source seconds) and the
    # hold continues (segmentation dropouts and split flips of a few frames); longer, and the
    # hold broke at the first differing frame (so t_end is exact either way). A deliberate
    # change of posture moves a limb for several tenths of a second (arm movements between
    # postures last 0.5-1 s: Flash & Hogan 1985, J. Neurosci. 5(7)), so a change that reverts
    # within 0.2 s is noise, not a new pose.
    max_glitch_s: float = 0.2
    # Ours: a part whose box is smaller than this share of the image in both width and height,
    # or smaller in area than min_part_area_of_trunk x the upper trunk's box, counts as absent:
    # such a sliver (a hand peeking out from behind the back, an upper arm showing a few pixels
    # beside a turned trunk) flickers in and out with sway and would break real holds. A whole
    # lower arm is 11-19 % of the upper trunk's box area at any distance, a peeking hand or sliver 1-6 %.
    min_part_box: float = 0.025
    min_part_area_of_trunk: float = 0.08
    # Ours: a part within this fraction of the sliver limit either way (0.7-1.3 x) is marginal:
    # consistent with being absent (see static_pose). The peeking hand of hands-behind-the-back
    # at 1.4 m measured 8.0-8.3 % of the trunk's box from frame to frame, straddling the 8 % limit.
    marginal_band: float = 0.3
    # Ours (the paper does not say where a hold's "previous consecutive set of images" begins):
    # when a run that has not yet reached hold_s breaks, the new run may begin at an earlier
    # frame of it instead of at the current one -- the earliest of its frames, tried every
    # rebase_step_s (the glitch length: finer starts differ by less than the tracker resolves),
    # from which the same rule (every frame within tolerance of the mean of the frames before
    # it, glitches up to max_glitch_s) holds through the current frame. A run that began in the
    # last 0.1-0.2 s of the movement into the pose carries the settling limb in its mean; 4 s
    # later the limb, still, sits just outside 2.5 % of that mean and the hold broke with too
    # little of it left (tuning seed 17 hold 22, grasp_other_elbow at 3.0 m: a run from 0.13 s
    # before the hold broke after 3.9 s on the right arm's boxes at 3.4-3.6 %; from the hold's
    # start the same rule holds 6.0 s). The 2.5 % and the 4 s are unchanged: every frame of the
    # rebased run passes the rule. 0 = off. The new start is looked for within rebase_window_s
    # of the old one: the movement's tail it skips is its last 0.2-0.3 s (minimum-jerk profile,
    # Flash & Hogan 1985: in the last 0.2 s of a 1.5 s movement the hand covers < 2 % of its
    # path), so three starts 0.2 s apart cover it, and a break costs at most three replays of
    # the run (~2-7 ms each, once per broken run) instead of one per 0.2 s of it.
    # Only a run that held rebase_min_held_s before it broke is begun again: the late break of
    # a settled pose is what the tail's frames cause; runs that break sooner are the movement
    # itself (between postures runs last a few tenths of a second), and replaying them would
    # cost every frame of a movement (0.06 -> 0.32 ms a frame on a slow constructed one).
    rebase_step_s: float = 0.2
    rebase_window_s: float = 0.6
    rebase_min_held_s: float = 2.0
    # Paper, Results: "we estimate occluded body parts by utilizing ellipsoid parameters from
    # previous frames and the present location of adjoining body parts". > 0: so also for the
    # static-pose comparison (II-E) -- a part seen in the hold's reference but missing from a
    # frame is, for up to this long (source s), its reference box moved with an adjoining part
    # seen in both, instead of a change (static_pose.same_pose); missing longer, it is gone.
    # Appearing stays a change. 0: off. 1 s: an arm's movement between postures lasts 0.5-1 s (Flash & Hogan 1985, J. Neurosci. 5(7), as for max_glitch_s), so a part
    # missing longer than a movement takes has moved (behind the back), not been hidden for a
    # moment. Measured (part boxes of quick seeds 3, 5, 7, 11, 12, 23 + --poses 30 --seed 17
    # replayed, 108 holds): found 103 at 0, 105 at 0.5-2 s and unbounded, 100 and 1 phantom at
    # 3 s; evaluate at 1 s: seed 7 found 91.7 -> 100 %, seed 17 91.7 -> 94.4 % (level 93.9 ->
    # 91.2 %, 31 right either way: the hold found, 27, hand to chin at 1.1 m, reads a left lean
    # upright), the others' rows unchanged, 0 phantoms.
    estimate_occluded_s: float = 1.0
    # Ours: a frame with none of these parts found is "no person": no pose can be held.
    required_parts: tuple[str, ...] = ("upper_trunk",)
    # Paper II-E tracks the boxes of the body parts the model is built from (II-F: the seven
    # upper-body parts). The lower body (legs) is segmented only to be removed (II-D-2); its box
    # is cut by the image edge and the floor and jitters past 2.5 % while the person holds still.
    tracked_parts: tuple[str, ...] = MODEL_PARTS


@dataclass(frozen=True)
class ClassificationConfig:
    """NISA feature thresholds (paper II-A; docs/nisa_definitions.md, which is binding)."""

    # Paper II-A: trunk Toward 0-3 deg, Neutral 3-15 deg, Away > 15 deg from the robot.
    toward_max_deg: float = 3.0
    neutral_max_deg: float = 15.0
    # nisa_definitions.md "Lean": upright when both components are within about 5 deg, a lean is
    # named past about 8 deg; in between the nearer class (split at the middle) with a low margin.
    upright_max_deg: float = 5.0
    lean_named_deg: float = 8.0
    # nisa_definitions.md "Arms": T when the lower arm/hand is in front of the chest's front
    # surface "by more than a couple of centimetres"; A when the wrist/hand is behind the back.
    arm_front_margin_m: float = 0.02
    arm_back_margin_m: float = 0.0
    # Ours: "behind the back" spans the trunk's breadth: A also needs a hand point within the upper
    # trunk's half breadth plus this of its centre line -- a hand's breadth (ANSUR II hand breadth
    # ~ 0.08-0.09 m), for a hand hugging the flank behind it. Measured (GT labels, cached held frames
    # of --poses 30 tuning seeds 1-6, 8-14, visible lower arms): true-A hands lie at 0.01-1.27 x the
    # half breadth from the centre line, the one hands-on-hips arm read A at 2.03 x. < 0 = off.
    arm_back_lateral_m: float = 0.085
    # Ours: the distal share of the lower arm's axis taken as wrist + hand (forearm ~ 0.25 m and
    # hand ~ 0.19 m long, Drillis & Contini 1966 segment lengths 0.146 H / 0.108 H).
    hand_fraction: float = 0.35
    # Ours: the forward-most stretch of a lower arm's visible surface (this percentile of its
    # points' forward coordinate, robust to a few mixed pixels) minus its radius also counts as
    # a point of its axis for T: a forearm mostly hidden behind the other arm fits a short stub
    # whose axis ends lie where it disappears, not where it is.
    arm_surface_percentile: float = 95.0
    # Ours: the upper trunk frame's up is the lean axis (lower -> upper trunk centre) when it is
    # within this of the vertical (the study's leans are < 30 deg), else the vertical itself.
    trunk_axis_max_tilt_deg: float = 45.0
    # nisa_definitions.md: "an arm that is not visible and was last seen going behind the body
    # is A". Ours: "going behind" = last seen with its depth at or behind the upper trunk's
    # visible surface (+ this), within this many seconds before the pose was detected.
    behind_depth_m: float = 0.0
    # Ours: a lower arm last seen this far behind the upper trunk's visible surface is behind
    # the body whether or not it was seen moving: past the chest's half-depth (ANSUR II chest
    # depth ~ 0.25 m) plus 2.5 cm; an arm hanging at the side measures ~ 0.08-0.12 m.
    behind_body_m: float = 0.15
    last_seen_max_s: float = 10.0
    # Ours: the arm memory keeps the last second of each lower arm's *visibility*: intervals
    # between sightings longer than this (the static pose's glitch length, as sighting_blip_s)
    # do not count, so a blip after a long absence does not push the arm's own track out
    # (tuning seed 17 hold 32: the forearms gone behind the back at 232.1 s, the head labelled
    # a lower arm on single frames from 233.8 s on -- the memory then held only those, and the
    # hands read N, N). Nothing older than last_seen_max_s is kept. 0 = the last second of
    # source time.
    arm_memory_gap_s: float = 0.2
    # Ours: a lower arm not visible on a fit's frame (hidden behind the other arm, cut off by the
    # segmentation) and not gone behind the body is measured where it was last seen in the same
    # static pose (nisa_features.sighted_arm_class; the pose is held, paper II-E), from a sighting
    # of at least sighting_min_points points (of the <= sighting_points kept a frame:
    # pipeline._remember_arms; enough for the 95th percentile of their forward coordinate in
    # nisa_features.lower_arm_surface_axis, few enough to keep the per-frame memory cheap)
    # taken no earlier than sighting_before_hold_s before the hold began: a movement between
    # postures ends at rest (minimum-jerk profile, Flash & Hogan 1985): in its last 0.2 s of
    # 1.5 s the hand covers < 2 % of its path, ~1 cm of a 0.5 m reach.
    sighting_before_hold_s: float = 0.2
    sighting_min_points: int = 10
    sighting_points: int = 48
    # Ours: consecutive sightings of a lower arm whose median depths differ by more than a hand
    # moves in that time (hand_max_speed_mps: peak hand speeds of fast reaching are 1.5-3 m/s,
    # e.g. Flash & Hogan 1985's point-to-point movements ~1 m/s) plus sighting_depth_noise_m (the
    # Kinect v1 disparity step at 3 m, ~2.5 cm: kinect_noise, and a median of a few pixels) are
    # not the same arm: another region took its label (arm_memory.went_behind).
    hand_max_speed_mps: float = 3.0
    sighting_depth_noise_m: float = 0.03
    # Ours: sightings after the arm was unseen for more than sighting_blip_s that last less than
    # sighting_blip_s are not the arm (arm_memory.went_behind): the static pose's glitch
    # length (StaticPoseConfig.max_glitch_s: a change that reverts within 0.2 s is noise, arm
    # movements between postures last 0.5-1 s, Flash & Hogan 1985). 0 = off.
    sighting_blip_s: float = 0.2
    # Ours: also after a shorter gap, when the blip lasted less than the gap, lies in front of
    # the trunk's surface and the track before it ended behind it -- if the gap is longer than
    # sighting_blip_gap_s (three frames at 30 fps: one or two missing frames are a dropout of
    # the arm's own track).
    sighting_blip_gap_s: float = 0.1


def read_toml_config(path: str | Path, what: str) -> dict[str, Any]:
    """A TOML config file as a dict; InputError naming the file for unreadable or invalid TOML."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None


def config_from_mapping(cls: type[C], data: Mapping[str, Any] | None, *, origin: str) -> C:
    """Build a frozen config dataclass from a TOML table; unknown keys or bad types -> InputError."""
    if data is None:
        return cls()
    if not isinstance(data, Mapping):
        raise InputError(f"{origin}: expected a table of settings, got {type(data).__name__}")
    known = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise InputError(f"{origin}: unknown setting(s) {', '.join(unknown)}; "
                         f"expected some of {', '.join(sorted(known))}")
    defaults = cls()
    values: dict[str, Any] = {}
    for key, value in data.items():
        default = getattr(defaults, key)
        try:
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise TypeError
                values[key] = value
            elif isinstance(default, int):
                if isinstance(value, bool) or int(value) != value:
                    raise TypeError
                values[key] = int(value)
            elif isinstance(default, float):
                if isinstance(value, bool):
                    raise TypeError
                values[key] = float(value)
            elif isinstance(default, tuple):
                values[key] = tuple(value)
            else:
                values[key] = value
        except (TypeError, ValueError):
            raise InputError(f"{origin}.{key}: expected {type(default).__name__}, got {value!r}") from None
    return cls(**values)
