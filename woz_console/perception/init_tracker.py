"""Paper II-C, step 2 over time: confirm the start pose once held, follow the person, re-initialise for a new one."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from kinect_io.frames import RGBDFrame
from woz_console.perception import anthropometry as anth
from woz_console.perception import reidentify as reid
from woz_console.perception.initialisation import InitFailure, detect_initialisation
from woz_console.perception.segmentation_config import DEFAULT_SEGMENTATION_CONFIG, SegmentationConfig
from woz_console.perception.types import Foreground, Initialisation


@dataclass(frozen=True)
class InitTrackerState:
    """phase: "waiting" | "holding" | "done" | "lost" (FrameResult.init_state)."""

    phase: str = "waiting"
    hold_start_t_s: float | None = None
    ref: Initialisation | None = None  # first measurement of the current hold
    statures_m: tuple[float, ...] = ()
    initialisation: Initialisation | None = None
    last_depth_m: float | None = None
    last_lateral_m: float | None = None
    last_seen_t_s: float | None = None
    reason: str = "waiting for the start pose: stand facing the robot, arms hanging"
    # After a jump of the foreground reset the tracker ("a new person appeared"): the tracked
    # person's state and when it jumped, so the initialisation comes back if the foreground is
    # at the person's place again within new_person_confirm_s (a glitch, not a new person).
    previous: "InitTrackerState | None" = None
    jump_t_s: float | None = None
    last_top_m: float | None = None  # camera y of the foreground's top at its depth (_top_m)
    # The person's look in the confirmed start pose (reidentify.look_of: stature, face skin,
    # shirt, trousers), and the last person initialised before this state's (their "done"
    # state) while nobody else has been: restored when they are in view again (reidentify).
    look: "reid.PersonLook | None" = None
    known: "InitTrackerState | None" = None
    # Once initialised ("done" / "lost"): since when the foreground has not been the person
    # (nobody found, or a foreground elsewhere: away_jumped), None while it is; the person stays
    # "done" for a glitch's length of that (new_person_confirm_s), "lost" after it.
    away_t_s: float | None = None
    away_jumped: bool = False


def _lateral_m(frame: RGBDFrame, fg: Foreground) -> float:
    box = fg.person_boxes[0] if fg.person_boxes else None
    if box is None:
        return 0.0
    return (box.centroid_px[0] - frame.intrinsics.cx) * fg.person_depth_m / frame.intrinsics.fx


def _top_m(frame: RGBDFrame, fg: Foreground) -> float:
    """Camera-frame y (metres, down) of the foreground's top row at the person's depth."""
    box = fg.person_boxes[0] if fg.person_boxes else None
    if box is None:
        return 0.0
    return (box.y0 - frame.intrinsics.cy) * fg.person_depth_m / frame.intrinsics.fy


def _jumped(depth_m: float, lateral_m: float, ref_depth_m: float, ref_lateral_m: float, cfg) -> bool:
    """Is the foreground farther from the reference position than a person moves in a frame?"""
    return (abs(depth_m - ref_depth_m) > cfg.new_person_depth_m
            or abs(lateral_m - ref_lateral_m) > cfg.new_person_lateral_m)


@dataclass(frozen=True)
class InitialisationTracker:
    """Confirms the start pose once held for hold_s of source time; resets for a new person or on request.

    A person lost longer than lost_s, or replaced by someone in the start pose, is remembered
    (InitTrackerState.known) and restored when re-identified (reidentify.py: stature, face skin,
    clothes); a person coming back within lost_s who is clearly someone else is a new person. A
    foreground that jumps to something not in the start pose is not a new person (_track_person).
    """

    config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG

    def initial_state(self) -> InitTrackerState:
        return InitTrackerState()

    def request_reinitialise(self, state: InitTrackerState) -> InitTrackerState:
        return InitTrackerState(reason="re-initialisation requested: stand facing the robot, arms hanging")

    def update(self, state: InitTrackerState, frame: RGBDFrame, foreground: Foreground,
               t_s: float) -> tuple[InitTrackerState, Initialisation | None]:
        """Advance by one frame. Returns the new state and the confirmed Initialisation (None until then).

        A jump of the foreground to someone in the start pose starts their hold at once (a new
        person's start pose may begin the moment they appear), but for new_person_confirm_s the
        person's state is kept: a foreground back at the person's place within that time was a
        glitch and the person's initialisation returns. A jump to anything else keeps the person
        (_track_person). Later, the person is restored only when re-identified (_reidentified).
        """
        cfg = self.config.initialisation
        prev, jump_t = state.previous, state.jump_t_s
        if prev is not None:
            if jump_t is None or not (0.0 <= t_s - jump_t <= cfg.new_person_confirm_s):
                prev = None
            elif foreground.found and prev.last_depth_m is not None:
                depth, lateral = foreground.person_depth_m, _lateral_m(frame, foreground)
                # (and as tall: the next person may step in where the last one stood)
                top = _top_m(frame, foreground)
                same_top = prev.last_top_m is None or abs(top - prev.last_top_m) <= cfg.new_person_top_m
                if same_top and not _jumped(depth, lateral, prev.last_depth_m, prev.last_lateral_m or 0.0, cfg):
                    return replace(prev, phase="done", last_depth_m=depth, last_lateral_m=lateral,
                                   last_seen_t_s=t_s, last_top_m=top, reason=""), prev.initialisation
        back = self._reidentified(state, frame, foreground, t_s)
        if back is not None:
            return back, back.initialisation
        new, init = self._update(replace(state, previous=None, jump_t_s=None), frame, foreground, t_s)
        if prev is not None and new.previous is None and new.phase in ("waiting", "holding"):
            new = replace(new, previous=prev, jump_t_s=jump_t)
        return new, init

    def _reidentified(self, state: InitTrackerState, frame: RGBDFrame, foreground: Foreground,
                      t_s: float) -> InitTrackerState | None:
        """The known person's state, in view again (same stature and colours, a reachable place), or None."""
        known = state.known
        if (known is None or state.phase not in ("waiting", "holding") or not foreground.found
                or known.initialisation is None or known.look is None):
            return None
        cfg = self.config.initialisation
        depth, lateral = foreground.person_depth_m, _lateral_m(frame, foreground)
        seen = known.last_seen_t_s if known.last_seen_t_s is not None else t_s
        if not reid.reachable(t_s - seen, depth, lateral, known.last_depth_m, known.last_lateral_m, config=cfg):
            return None
        look = reid.look_of(frame, foreground, known.initialisation, config=cfg, skin=self.config.skin)
        if look is None or reid.compare(known.initialisation, known.look, look, config=cfg,
                                        skin=self.config.skin) != "same":
            return None
        return replace(known, phase="done", last_depth_m=depth, last_lateral_m=lateral, last_seen_t_s=t_s,
                       last_top_m=_top_m(frame, foreground), reason="")

    def _update(self, state: InitTrackerState, frame: RGBDFrame, foreground: Foreground,
                t_s: float) -> tuple[InitTrackerState, Initialisation | None]:
        cfg = self.config.initialisation
        if state.phase in ("done", "lost"):
            return self._track_person(state, frame, foreground, t_s)
        det = detect_initialisation(frame, foreground, config=self.config)
        known = state.known
        if not det:
            # One frame's dropout (a foreground or skin glitch) does not undo a hold in progress:
            # the hold survives gaps up to hold_gap_s (re-init churn otherwise, see
            # scripts/diagnose_holds.py).
            if (state.phase == "holding" and state.last_seen_t_s is not None
                    and t_s - state.last_seen_t_s <= cfg.hold_gap_s):
                return replace(state, reason=f"start pose seen: hold still ({det.reason})"), None
            return InitTrackerState(reason=det.reason, known=known), None
        if state.phase != "holding" or state.ref is None or not self._same_hold(state.ref, det):
            return InitTrackerState(phase="holding", hold_start_t_s=t_s, ref=det, statures_m=(det.stature_m,),
                                    last_seen_t_s=t_s, reason="start pose seen: hold still", known=known), None
        statures = state.statures_m + (det.stature_m,)
        start = state.hold_start_t_s if state.hold_start_t_s is not None else t_s
        if t_s - start < cfg.hold_s:
            return replace(state, statures_m=statures, last_seen_t_s=t_s, reason="start pose seen: hold still"), None
        stature = float(np.median(statures))
        floor_h = det.head_top_height_m - det.stature_m
        init = replace(det, stature_m=stature, head_top_height_m=floor_h + stature,
                       shoulder_height_m=floor_h + anth.SHOULDER_HEIGHT_RATIO * stature,
                       waist_height_m=floor_h + anth.WAIST_HEIGHT_RATIO * stature,
                       hip_height_m=floor_h + anth.HIP_HEIGHT_RATIO * stature)
        # (the person now known is this one: whoever was known before is forgotten)
        look = reid.look_of(frame, foreground, init, config=cfg, skin=self.config.skin)
        return InitTrackerState(phase="done", initialisation=init, last_depth_m=foreground.person_depth_m,
                                last_lateral_m=_lateral_m(frame, foreground), last_seen_t_s=t_s,
                                last_top_m=_top_m(frame, foreground), reason="", look=look), init

    def _track_person(self, state: InitTrackerState, frame: RGBDFrame, foreground: Foreground,
                      t_s: float) -> tuple[InitTrackerState, Initialisation | None]:
        """Initialised: is this frame's foreground the person, and if not, is it a new person?

        A foreground elsewhere (farther than a person moves in a frame) is not the person. It is
        a new person only when it shows the start pose on a second frame away from the person
        (their hold begins on that frame; the
        person's state is kept for new_person_confirm_s, see update) or after the person has
        been out of view for lost_s; otherwise it is something else the foreground picked (tuning
        seed 11: a cabinet 1.4 m to the side, for single frames and for whole holds at 2.9-3.5 m,
        "a new person appeared" 37 times while the person stood still). Those frames are not
        segmented (the Initialisation returned is None) and the person stays "done" for
        new_person_confirm_s, then "lost".
        """
        cfg = self.config.initialisation
        person = replace(state, previous=None, jump_t_s=None, known=None, away_t_s=None, away_jumped=False)
        seen = state.last_seen_t_s if state.last_seen_t_s is not None else t_s
        depth = lateral = 0.0
        jumped = False
        if foreground.found:
            depth, lateral = foreground.person_depth_m, _lateral_m(frame, foreground)
            jumped = state.last_depth_m is not None and _jumped(depth, lateral, state.last_depth_m,
                                                                 state.last_lateral_m or 0.0, cfg)
        if not foreground.found or jumped:
            if t_s - seen > cfg.lost_s:
                return InitTrackerState(reason=f"person lost for more than {cfg.lost_s:g} s: waiting for the start pose",
                                        known=person), None
            if jumped:
                # A foreground elsewhere for one frame is no evidence of a new person (tuning seed
                # 11: all 37 single-frame jumps were the cabinet): the start pose is looked for
                # once the foreground has been elsewhere before in this run.
                det = (detect_initialisation(frame, foreground, config=self.config) if state.away_jumped
                       else InitFailure("one frame"))
                if det:
                    # Someone in the start pose elsewhere: the next person (their hold begins now).
                    return InitTrackerState(phase="holding", hold_start_t_s=t_s, ref=det, statures_m=(det.stature_m,),
                                            last_seen_t_s=t_s, reason="a new person appeared: start pose seen, hold still",
                                            previous=person, jump_t_s=t_s, known=person), None
                off_m = math.hypot(depth - (state.last_depth_m or 0.0), lateral - (state.last_lateral_m or 0.0))
                why = (f"the foreground is {off_m:.1f} m from the person ({det.reason}): "
                       f"keeping their initialisation")
            else:
                why = foreground.reason or "nobody in view"
            away = state.away_t_s if state.away_t_s is not None else t_s
            phase = "done" if t_s - away <= cfg.new_person_confirm_s else "lost"
            away_state = replace(state, phase=phase, away_t_s=away, away_jumped=state.away_jumped or jumped,
                                 reason=why)
            # (a foreground that is not the person is not segmented with their initialisation)
            return away_state, (None if jumped else state.initialisation)
        if state.away_t_s is not None and not self._same_person_back(state, frame, foreground, t_s):
            # Back at the person's place, but someone else (the next person may step in where
            # this one stood): their start pose may begin on this very frame.
            new, _ = self._update(InitTrackerState(known=person), frame, foreground, t_s)
            if new.phase == "waiting":
                new = replace(new, reason=f"another person appeared: {new.reason}")
            return new, None
        return replace(person, phase="done", last_depth_m=depth, last_lateral_m=lateral, last_seen_t_s=t_s,
                       last_top_m=_top_m(frame, foreground), reason=""), state.initialisation

    def _same_person_back(self, state: InitTrackerState, frame: RGBDFrame, foreground: Foreground,
                          t_s: float) -> bool:
        """The foreground is at the person's place again after being away: is it them?

        After a jump of up to new_person_confirm_s (a glitch), the top must be the person's own
        (new_person_top_m); after a longer jump (the foreground was elsewhere: someone may have
        walked in meanwhile) they must be re-identified (reidentify.compare "same"); after a loss
        (nobody found) their look must not clearly differ (not "other": taller, other skin,
        other clothes).
        """
        cfg = self.config.initialisation
        if state.away_jumped and state.away_t_s is not None and t_s - state.away_t_s <= cfg.new_person_confirm_s:
            return state.last_top_m is None or abs(_top_m(frame, foreground) - state.last_top_m) <= cfg.new_person_top_m
        if state.initialisation is None or state.look is None:
            return not state.away_jumped
        look = reid.look_of(frame, foreground, state.initialisation, config=cfg, skin=self.config.skin)
        if look is None:
            return not state.away_jumped
        verdict = reid.compare(state.initialisation, state.look, look, config=cfg, skin=self.config.skin)
        return verdict == "same" if state.away_jumped else verdict != "other"

    def _same_hold(self, ref: Initialisation, det: Initialisation) -> bool:
        cfg = self.config.initialisation
        return (abs(det.person_depth_m - ref.person_depth_m) < cfg.hold_depth_m
                and abs(det.head_top_height_m - ref.head_top_height_m) < cfg.hold_motion_m)
