"""Paper II-A / docs/nisa_definitions.md: trunk orientations, lean and arm positions measured from geometry.

The measuring functions take geometric primitives (a trunk's facing normal and centre, shoulder
and hip centres, points in the upper trunk's frame), not ellipsoids, so that the skeleton
baseline (12 joints) can reuse them; `nisa_features` wires them to the ellipsoid model.
Vertical = ``up_cam`` (gravity, from Initialisation), never the camera's y axis.

What the trunk features are computed from (docs/nisa_definitions.md: a trunk's yaw is "the
normal of its frontal plane, e.g. from the ellipsoid's thin axis or the shoulder / hip line"; the
lean is the hip centre -> shoulder centre axis):
- yaw of each trunk: the thin horizontal axis of its fitted ellipsoid (paper II-F, ellipsoids.py),
  which the fit has turned about the vertical to the mean of the moments' own yaw and the
  trunk's front-profile yaw (trunk_facing.py, slices bounded by the trunk's own contour; within
  20 deg only). Where arms hide the upper trunk's contour, the profile is its shoulders' band
  above them, bisected at the trunk's midline (EllipsoidConfig.shoulder_band_parts); the lower
  trunk may take its pelvis band's yaw, the hips' row band below it (lower_trunk_yaw.py,
  EllipsoidConfig.pelvis_*). The lower trunk's depth extent is anthropometric (its section's depth/breadth
  ratio, turned as its measured depth slope says); the pixels of arms in front of a trunk are
  filled or clipped symmetric (part_points.py) before the moments, and every pixel counts (beyond
  max_points_per_part as the means of pixel blocks, ellipsoids.block_points). A lower trunk whose
  flanks are mostly hidden by arms in front is fitted as a section of its widest measured rows,
  centred behind each visible point by that section's front surface (ellipsoids,
  EllipsoidConfig.hidden_flank_share): its visible middle alone read it narrow and too near.
- lean: the line through the two trunk ellipsoids' centres.
- arms not visible on a frame: from the memory of where they were seen (arm_memory.py).
- per static pose: the median of these over several frames of the hold (combine_fits;
  PipelineSettings.pose_fits in pipeline.py), the arms by a vote.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from kinect_io.body import Ellipsoid
from woz_console.perception import anthropometry as anth
# the arm memory moved to arm_memory.py; its public names stay importable from here
from woz_console.perception.arm_memory import ArmMemory as ArmMemory
from woz_console.perception.arm_memory import ArmSighting as ArmSighting
from woz_console.perception.arm_memory import last_sighting_in_hold as last_sighting_in_hold
from woz_console.perception.arm_memory import update_arm_memory as update_arm_memory
from woz_console.perception.arm_memory import went_behind as went_behind
from woz_console.perception.classification_config import ClassificationConfig
from woz_console.perception.reverse_tree import shoulder_point
from woz_console.perception.table_ii import Lean, Orientation, combine_arms
from woz_console.perception.trunk_facing import facing_normal, toward_robot_dir, trunk_yaw_deg, vertical_axis
from woz_console.perception.types import UNKNOWN, EllipsoidModel, Feature, NisaFeatures


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _horizontal(v: np.ndarray, up: np.ndarray) -> np.ndarray:
    return v - (v @ up) * up


# --- trunk orientation -------------------------------------------------------------------------
# The yaw geometry (toward_robot_dir, trunk_yaw_deg, vertical_axis, facing_normal) lives in
# trunk_facing, where the fit also uses it to re-orient the trunks from their front profile.

def orientation_from_yaw(yaw_deg: float, config: ClassificationConfig = ClassificationConfig()) -> Feature:
    """Paper II-A: T 0-3 deg, N 3-15 deg, A > 15 deg; margin = distance to the nearer threshold."""
    a = abs(yaw_deg)
    value = (Orientation.T if a <= config.toward_max_deg else
             Orientation.N if a <= config.neutral_max_deg else Orientation.A)
    margin = min(abs(a - config.toward_max_deg), abs(a - config.neutral_max_deg))
    return Feature(str(value), measure_deg=float(yaw_deg), margin=float(margin))


def trunk_orientation(e: Ellipsoid | None, up_cam: np.ndarray, *, name: str,
                      config: ClassificationConfig = ClassificationConfig(),
                      max_round_ratio: float = 0.93) -> Feature:
    """Orientation feature of one trunk ellipsoid; UNKNOWN when not fitted or round in section."""
    if e is None:
        return Feature(UNKNOWN, reason=f"{name} not segmented")
    if e.estimated:
        return Feature(UNKNOWN, reason=f"{name} occluded (ellipsoid estimated, not measured)")
    n, ratio = facing_normal(e, up_cam)
    if ratio > max_round_ratio:
        # Ours: a near-circular cross-section has no measurable frontal plane.
        return Feature(UNKNOWN, reason=f"{name} cross-section nearly round (depth/breadth {ratio:.2f}): "
                                       "facing direction not measurable")
    f = orientation_from_yaw(trunk_yaw_deg(n, e.center_m, up_cam), config)
    note = getattr(e, "note", "")  # how the fit measured it, when not from the trunk's own pixels
    return dataclasses.replace(f, reason=note) if note else f


# --- lean --------------------------------------------------------------------------------------

def lean_from_centres(shoulder_center: np.ndarray, hip_center: np.ndarray, up_cam: np.ndarray,
                      toward_robot: np.ndarray | None = None,
                      config: ClassificationConfig = ClassificationConfig()) -> Feature:
    """Lean of the hip-centre -> shoulder-centre axis (nisa_definitions.md "Lean").

    pitch: component along the line of sight (+ = shoulders closer to the robot = forward);
    roll: sideways (+ = toward the person's left). upright when both are within upright_max_deg,
    named by the larger past lean_named_deg; in between, the nearer class (split at the middle)
    with a low margin. measure_deg is the larger component, signed.
    """
    up = _unit(np.asarray(up_cam, float))
    axis = np.asarray(shoulder_center, float) - np.asarray(hip_center, float)
    if np.linalg.norm(axis) < 1e-6:
        return Feature(UNKNOWN, reason="shoulder and hip centres coincide")
    toward = (toward_robot_dir(hip_center, up) if toward_robot is None
              else _unit(_horizontal(np.asarray(toward_robot, float), up)))
    left = np.cross(up, toward)
    vertical = float(axis @ up)
    if vertical <= 0:
        return Feature(UNKNOWN, reason="shoulders not above the hips")
    pitch = float(np.degrees(np.arctan2(axis @ toward, vertical)))
    roll = float(np.degrees(np.arctan2(axis @ left, vertical)))
    big = max(abs(pitch), abs(roll))
    split = 0.5 * (config.upright_max_deg + config.lean_named_deg)
    signed = pitch if abs(pitch) >= abs(roll) else roll
    if big < split:
        margin = split - big
        note = "" if big <= config.upright_max_deg else "between upright and lean thresholds: nearer class"
        return Feature(str(Lean.UPRIGHT), measure_deg=signed, margin=margin, reason=note)
    if abs(pitch) >= abs(roll):
        value = Lean.FORWARD if pitch > 0 else Lean.BACK
    else:
        value = Lean.LEFT if roll > 0 else Lean.RIGHT
    margin = min(big - split, abs(abs(pitch) - abs(roll)))
    note = "" if big >= config.lean_named_deg else "between upright and lean thresholds: nearer class"
    return Feature(str(value), measure_deg=signed, margin=margin, reason=note)


# --- arms --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TrunkFrame:
    """The upper trunk's own frame: origin at its centre, columns (left, up, forward) in the camera frame."""

    origin_cam: np.ndarray
    R_cam_trunk: np.ndarray
    chest_front_m: float  # front surface, metres in front of the origin along "forward"
    back_m: float  # back surface, metres behind the origin

    def to_trunk(self, points_cam_m: np.ndarray) -> np.ndarray:
        return (np.asarray(points_cam_m, float).reshape(-1, 3) - self.origin_cam) @ self.R_cam_trunk


def trunk_frame(upper_trunk: Ellipsoid, up_cam: np.ndarray, trunk_axis_cam: np.ndarray | None = None) -> TrunkFrame:
    """The upper trunk frame: forward = facing normal (toward the camera side), up = the trunk's axis.

    trunk_axis_cam: the trunk's up direction (hip centre -> shoulder centre, e.g. lower -> upper
    trunk centre); without it the ellipsoid's axis nearest the vertical. (A squat upper trunk,
    ~0.45 m tall and ~0.35 m broad, has a nearly round section in its frontal plane: that axis
    may be tilted tens of degrees, and "forward" with it.)
    """
    if trunk_axis_cam is not None and np.linalg.norm(trunk_axis_cam) > 1e-6:
        up_axis = _unit(np.asarray(trunk_axis_cam, float))
    else:
        up_axis, _, _ = vertical_axis(upper_trunk, np.asarray(up_cam, float))
    n, _ = facing_normal(upper_trunk, np.asarray(up_cam, float))
    forward = _unit(n - (n @ up_axis) * up_axis)
    left = np.cross(up_axis, forward)
    Q = upper_trunk.R @ np.diag(upper_trunk.radii_m ** 2) @ upper_trunk.R.T
    half_depth = float(np.sqrt(forward @ Q @ forward))
    return TrunkFrame(upper_trunk.center_m, np.stack([left, up_axis, forward], axis=1), half_depth, half_depth)


def arm_class(points_in_trunk_frame: np.ndarray, chest_front_m: float, back_m: float, *,
              hand_points_in_trunk_frame: np.ndarray | None = None, half_breadth_m: float | None = None,
              config: ClassificationConfig = ClassificationConfig()) -> Feature:
    """One arm's class from points along its lower arm and hand, in the upper trunk frame (column 2 = forward).

    The points are the forearm's axis (elbow -> wrist -> hand; from the lower-arm ellipsoid, or
    a skeleton's joints), hand points its distal part. T: any of them more than
    arm_front_margin_m in front of the chest's front surface; A: all hand points behind the back
    surface; N otherwise. measure_m = signed distance of the most forward point in front of the
    front surface (of the hand behind the back for A); margin = metres to the nearer threshold.
    half_breadth_m: the upper trunk's half breadth; with it, A also needs a hand point within
    half_breadth_m + arm_back_lateral_m of the trunk's centre line (column 0): the back surface
    spans the trunk's breadth, and a hand beside the hip (on the hips, elbow back) is not behind it.
    """
    pts = np.asarray(points_in_trunk_frame, float).reshape(-1, 3)
    if len(pts) == 0:
        return Feature(UNKNOWN, reason="no lower-arm points")
    hand = pts if hand_points_in_trunk_frame is None else np.asarray(hand_points_in_trunk_frame, float).reshape(-1, 3)
    front = float(pts[:, 2].max()) - chest_front_m  # + = in front of the chest
    hand_behind = -float(hand[:, 2].max()) - back_m  # + = the whole hand behind the back surface
    t_excess = front - config.arm_front_margin_m
    a_excess = hand_behind - config.arm_back_margin_m
    beside = -1.0  # + = metres the hand lies beside the back surface's span
    if half_breadth_m is not None:
        beside = float(np.abs(hand[:, 0]).min()) - (half_breadth_m + config.arm_back_lateral_m)
    if t_excess > 0:
        return Feature(str(Orientation.T), measure_m=front, margin=t_excess)
    if a_excess > 0 and beside <= 0:
        return Feature(str(Orientation.A), measure_m=-hand_behind, margin=min(a_excess, -beside))
    return Feature(str(Orientation.N), measure_m=front, margin=min(-t_excess, max(-a_excess, beside)))


def forearm_axis_points(lower_arm: Ellipsoid, shoulder_cam: np.ndarray, *, n: int = 9,
                        hand_fraction: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """(n points along the lower arm's long axis, elbow end -> hand end; the distal hand_fraction of them)."""
    a = lower_arm.R[:, 0] * lower_arm.radii_m[0]
    p1, p2 = lower_arm.center_m + a, lower_arm.center_m - a
    elbow, hand = (p1, p2) if np.linalg.norm(p1 - shoulder_cam) <= np.linalg.norm(p2 - shoulder_cam) else (p2, p1)
    t = np.linspace(0.0, 1.0, n)
    pts = elbow + t[:, None] * (hand - elbow)
    return pts, pts[t >= 1.0 - hand_fraction]


def chest_front_from_points(points_in_trunk_frame: np.ndarray, half_breadth_m: float,
                            half_height_m: float, min_points: int = 20) -> float | None:
    """The chest's front surface measured directly: median forward coordinate of its central visible points.

    Only the band around the trunk's centre line (where the front surface is furthest forward
    and flattest) is used; None when too little of it is visible.
    """
    pts = np.asarray(points_in_trunk_frame, float).reshape(-1, 3)
    central = (np.abs(pts[:, 0]) < 0.35 * half_breadth_m) & (np.abs(pts[:, 1]) < 0.6 * half_height_m)
    if central.sum() < min_points:
        return None
    return float(np.median(pts[central, 2]))


# --- an arm hidden on this frame, measured where the memory saw it (arm_memory.py) -------------


def sighted_arm_class(sighting: ArmSighting, frame: "TrunkFrame", chest_front_m: float,
                      config: ClassificationConfig = ClassificationConfig(),
                      half_breadth_m: float | None = None) -> Feature:
    """An arm not visible on this frame, measured where it was seen earlier in the same hold.

    A static pose is held (paper II-E): a lower arm seen on an earlier frame of the hold is
    where it is now, hidden (behind the other arm, cut off by the segmentation). Its points go
    into this frame's upper trunk frame; its axis's most forward stretch is the surface's
    (lower_arm_surface_axis) less a forearm's radius (anthropometry.FOREARM_RADIUS_M), and
    arm_class decides with its points up to that percentile as the hand's.
    """
    pts = frame.to_trunk(np.asarray(sighting.points_cam_m, float))
    axis = lower_arm_surface_axis(pts, anth.FOREARM_RADIUS_M, config.arm_surface_percentile)
    if axis is None:
        return Feature(UNKNOWN, reason="too few points in its last sighting")
    # the hand's axis lies behind its visible surface; "all of it behind the back" is judged
    # on its points up to the same percentile as the front test, for the same reason: a few
    # mixed pixels in the sample (tuning seed 19 hold 1, both hands behind the back at 1.5 m:
    # the 95th percentile 4-6 cm behind the back surface, the most forward of 37-39 points
    # 12 cm in front of it, read N)
    fwd = pts[:, 2]
    behind = pts[fwd <= np.percentile(fwd, config.arm_surface_percentile)].copy()
    behind[:, 2] -= anth.FOREARM_RADIUS_M
    f = arm_class(axis, chest_front_m, frame.back_m, hand_points_in_trunk_frame=behind,
                  half_breadth_m=half_breadth_m, config=config)
    return dataclasses.replace(f, reason=f"not visible on this frame; measured where last seen in this hold "
                                         f"(t={sighting.t_s:.2f} s)")


# --- all features from the model ---------------------------------------------------------------

def lower_arm_surface_axis(points_in_trunk_frame: np.ndarray, radius_m: float,
                           percentile: float) -> np.ndarray | None:
    """The forearm's axis at its most forward visible stretch: (1, 3) point, from its surface points.

    The visible surface lies one forearm radius in front of the axis (toward the camera; in
    the trunk frame ~ along "forward" when the trunk faces the robot). A high percentile of the
    surface's forward coordinate minus the radius is the axis's forward-most stretch, also
    when most of the forearm is hidden behind the other arm (its fitted ellipsoid is then a
    short stub and its axis ends say little).
    """
    pts = np.asarray(points_in_trunk_frame, float).reshape(-1, 3)
    if len(pts) < 10:
        return None
    fwd = pts[:, 2]
    k = int(np.argmin(np.abs(fwd - np.percentile(fwd, percentile))))
    p = pts[k].copy()
    p[2] -= radius_m
    return p[None, :]


def nisa_features(model: EllipsoidModel, *, up_cam: np.ndarray,
                  upper_trunk_points_cam: np.ndarray | None = None,
                  arm_memory: ArmMemory = ArmMemory(), t_s: float = 0.0,
                  config: ClassificationConfig = ClassificationConfig(),
                  lower_arm_points_cam: dict[str, np.ndarray] | None = None,
                  hold_start_t_s: float | None = None) -> NisaFeatures:
    """The six NISA features of one static pose (docs/nisa_definitions.md).

    Args:
        model: the ellipsoid model (estimated parts are never measured).
        upper_trunk_points_cam: (N, 3) the upper trunk's visible points (its front surface is
            measured from them; else the ellipsoid's half depth).
        arm_memory: recent sightings, for arms that are not visible (last seen going behind -> A).
        lower_arm_points_cam: side ("left"/"right") -> (N, 3) that lower arm's visible points;
            their most forward stretch joins the ellipsoid's axis points for T (see
            lower_arm_surface_axis).
        hold_start_t_s: when the static pose's hold began: a lower arm not visible on this
            frame (and not gone behind the body) is measured where the memory last saw it in
            this hold (sighted_arm_class); None = not used.
    """
    up = _unit(np.asarray(up_cam, float))
    ut, lt = model.parts.get("upper_trunk"), model.parts.get("lower_trunk")
    upper = trunk_orientation(ut, up, name="upper trunk", config=config)
    lower = trunk_orientation(lt, up, name="lower trunk", config=config)

    if ut is None or lt is None or ut.estimated or lt.estimated:
        lean = Feature(UNKNOWN, reason="a trunk is not measured (occluded or not segmented)")
    else:
        # The trunk axis through the two trunks' centres: both lie on it (each trunk is a band of
        # the tilted torso) and centres are the most robust moments, unlike the ends of short,
        # wide, partly occluded ellipsoids' axes.
        lean = lean_from_centres(ut.center_m, lt.center_m, up, config=config)

    arms: dict[str, Feature] = {}
    # The trunk's own up: along the lean axis when both trunks are measured (the lean's centres
    # are the model's most robust moments), else the vertical.
    axis = up
    if ut is not None and lt is not None and not ut.estimated and not lt.estimated:
        a = ut.center_m - lt.center_m
        if np.linalg.norm(a) > 1e-6 and float(_unit(a) @ up) >= np.cos(np.radians(config.trunk_axis_max_tilt_deg)):
            axis = _unit(a)
    frame = trunk_frame(ut, up, axis) if ut is not None and not ut.estimated else None
    chest_front = frame.chest_front_m if frame is not None else 0.0
    half_breadth = None
    if frame is not None:
        _, r_vert, k_up = vertical_axis(ut, up)
        half_breadth = float(max(r for k, r in enumerate(ut.radii_m) if k != k_up))
    if frame is not None and upper_trunk_points_cam is not None and len(upper_trunk_points_cam):
        measured = chest_front_from_points(frame.to_trunk(upper_trunk_points_cam), half_breadth, r_vert)
        if measured is not None:
            chest_front = measured
    for side in ("left", "right"):
        if frame is None:
            arms[side] = Feature(UNKNOWN, reason="upper trunk not measured: no frame for the arms")
            continue
        lower_arm = model.parts.get(f"{side}_lower_arm")
        if lower_arm is not None and not lower_arm.estimated:
            axis_pts, hand = forearm_axis_points(lower_arm, shoulder_point(ut, side, up),
                                                 hand_fraction=config.hand_fraction)
            along = frame.to_trunk(axis_pts)
            surf = (lower_arm_points_cam or {}).get(side)
            if surf is not None and len(surf):
                extra = lower_arm_surface_axis(frame.to_trunk(surf), float(np.min(lower_arm.radii_m[1:])),
                                               config.arm_surface_percentile)
                if extra is not None:
                    along = np.vstack([along, extra])
            arms[side] = arm_class(along, chest_front, frame.back_m, hand_points_in_trunk_frame=frame.to_trunk(hand),
                                   half_breadth_m=half_breadth if config.arm_back_lateral_m >= 0 else None,
                                   config=config)
        elif went_behind(getattr(arm_memory, side), t_s, config):
            last = getattr(arm_memory, side)[-1]
            arms[side] = Feature(str(Orientation.A), reason=f"not visible; last seen going behind the body "
                                                             f"at t={last.t_s:.2f} s")
        elif (seen := last_sighting_in_hold(getattr(arm_memory, side), hold_start_t_s, config)) is not None:
            arms[side] = sighted_arm_class(seen, frame, chest_front, config,
                                           half_breadth if config.arm_back_lateral_m >= 0 else None)
        else:
            arms[side] = Feature(UNKNOWN, reason=f"{side} lower arm not visible")
    left, right = arms["left"], arms["right"]
    return NisaFeatures(upper_trunk=upper, lower_trunk=lower, lean=lean, arm_left=left, arm_right=right,
                        arms=combined_arms(left, right))


def combined_arms(left: Feature, right: Feature) -> Feature:
    """The arms' combined pattern (table_ii.combine_arms); with one arm unknown, T if the other is T."""
    if left.known and right.known:
        return Feature(str(combine_arms(left.value, right.value)), margin=_combined_margin(left, right))
    if Orientation.T in (left.value, right.value):
        return Feature(str(Orientation.T), reason="one arm unknown; the other is T")
    return Feature(UNKNOWN, reason="; ".join(f.reason for f in (left, right) if not f.known))


# --- one static pose measured on several frames ------------------------------------------------

def combine_fits(fits: Sequence[tuple[NisaFeatures, EllipsoidModel]], *, up_cam: np.ndarray,
                 config: ClassificationConfig = ClassificationConfig()) -> NisaFeatures:
    """The features of one static pose from several frames' fits (the last = the detection frame's).

    A static pose is held (paper II-E), so its frames measure the same pose: what differs between
    their fits is measurement noise (sensor noise, a few mixed pixels, sway). Trunk yaws: the
    median of the fits' yaws, classified (orientation_from_yaw); lean: the median hip centre and
    hip -> shoulder axis (lean_from_centres); each arm: the most frequent class (a tie: the
    detection frame's). A feature known on fewer than half of the fits is the detection frame's.
    """
    if not fits:
        raise ValueError("combine_fits needs at least one fit")
    last = fits[-1][0]
    if len(fits) == 1:
        return last
    up = _unit(np.asarray(up_cam, float))
    need = 0.5 * len(fits)

    def yaw(name: str) -> Feature:
        used = [getattr(f, name) for f, _ in fits if getattr(f, name).known and getattr(f, name).measure_deg is not None]
        if len(used) < need:
            return getattr(last, name)
        combined = orientation_from_yaw(float(np.median([f.measure_deg for f in used])), config)
        # how the fits measured it (trunk_orientation's note, e.g. the pelvis band's): the
        # detection frame's note, else the latest fit's, with how many of the fits it holds for
        noted = [f.reason for f in used if f.reason]
        if not noted:
            return combined
        mine = getattr(last, name).reason
        note = mine if mine and mine in noted else noted[-1]
        return dataclasses.replace(combined, reason=f"{noted.count(note)} of {len(used)} fits: {note}")

    axes, hips = [], []
    for _, model in fits:
        ut, lt = model.parts.get("upper_trunk"), model.parts.get("lower_trunk")
        if ut is not None and lt is not None and not ut.estimated and not lt.estimated:
            axes.append(ut.center_m - lt.center_m)
            hips.append(lt.center_m)
    lean = last.lean
    if len(axes) >= need:
        hip = np.median(np.asarray(hips), axis=0)
        lean = lean_from_centres(hip + np.median(np.asarray(axes), axis=0), hip, up, config=config)

    def vote(name: str) -> Feature:
        known = [getattr(f, name) for f, _ in fits if getattr(f, name).known]
        if len(known) < need:
            return getattr(last, name)
        counts = Counter(f.value for f in known)
        (value, top), = counts.most_common(1)
        mine = getattr(last, name)
        if mine.known and counts[mine.value] == top:  # the detection frame's class wins a tie
            return mine
        return next(f for f in reversed(known) if f.value == value)

    left, right = vote("arm_left"), vote("arm_right")
    return NisaFeatures(upper_trunk=yaw("upper_trunk"), lower_trunk=yaw("lower_trunk"), lean=lean,
                        arm_left=left, arm_right=right, arms=combined_arms(left, right))


def _combined_margin(left: Feature, right: Feature) -> float | None:
    margins = [f.margin for f in (left, right) if f.margin is not None]
    return min(margins) if margins else None
