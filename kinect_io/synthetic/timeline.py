"""Scenario timelines: held poses, smooth transitions, walking, absence; pose state at any time."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from kinect_io.synthetic.arms import interpolate_arm
from kinect_io.synthetic.kinematics import Person, Placement, Pose
from kinect_io.synthetic.room import Camera, Room


@dataclass(frozen=True)
class SwayConfig:
    """Small natural postural sway while standing (whole body about the ankles).

    Quiet-standing sway is ~0.2-0.5 deg RMS with most power below 0.3 Hz (Winter 1995,
    "Human balance and posture control during standing and walking", Gait & Posture 3).
    We use the low end so a held pose stays well inside the pipeline's 2.5 % bounding-box
    tolerance (+-0.25 deg at 1.5 m lever = +-6.5 mm = +-3.4 px at 1 m, vs 12 px = 2.5 % of
    480). Renders re-use the body while the sway, quantised to `quantum_deg`, is unchanged.
    """

    forward_amp_deg: float = 0.25
    side_amp_deg: float = 0.18
    freqs_hz: tuple[float, float] = (0.11, 0.23)
    quantum_deg: float = 0.08


SWAY = SwayConfig()


@dataclass(frozen=True, eq=False)
class Segment:
    """One piece of an actor's timeline, [t0_s, t1_s) in scenario time.

    kind: "hold" (pose_a held, with sway), "move" (pose_a -> pose_b, place_a -> place_b,
    smooth), "walk" (moving with gait, not held) or "absent" (not in the scene).
    """

    t0_s: float
    t1_s: float
    kind: str
    pose_a: Pose | None = None
    pose_b: Pose | None = None
    place_a: Placement | None = None
    place_b: Placement | None = None
    hold_id: int | None = None
    name: str = ""
    person: Person | None = None  # overrides the actor's person (evaluation episodes)


@dataclass(frozen=True, eq=False)
class Actor:
    person: Person
    segments: tuple[Segment, ...]
    owner: int = 0
    sway_phase: tuple[float, float, float, float] = (0.0, 1.0, 2.0, 3.0)


@dataclass(frozen=True, eq=False)
class ActorState:
    """A person's state at one instant (what the renderer and the ground truth need)."""

    person: Person
    pose: Pose
    placement: Placement
    owner: int
    held: bool
    hold_id: int | None
    pose_name: str
    arm_config: str
    render_key: tuple


def smoothstep(w: float) -> float:
    w = min(max(w, 0.0), 1.0)
    return w * w * (3 - 2 * w)


def interpolate_pose(a: Pose, b: Pose, w: float, person: Person) -> Pose:
    """Blend two poses; arms go through "at sides" when both configurations are folded."""
    from kinect_io.synthetic.arms import arm_states

    s = smoothstep(w)
    pa, pb = a.with_arms(person.shape), b.with_arms(person.shape)
    lerp = lambda x, y: (1 - s) * x + s * y  # noqa: E731
    if a.arm_config != b.arm_config and "at_sides" not in (a.arm_config, b.arm_config):
        sides = arm_states("at_sides", person.shape)
        if w < 0.5:
            ww = smoothstep(2 * w)
            arms = tuple(interpolate_arm(x, y, ww) for x, y in zip(pa.arms, sides))
        else:
            ww = smoothstep(2 * w - 1)
            arms = tuple(interpolate_arm(x, y, ww) for x, y in zip(sides, pb.arms))
    else:
        arms = tuple(interpolate_arm(x, y, s) for x, y in zip(pa.arms, pb.arms))
    return Pose(lerp(a.upper_yaw_deg, b.upper_yaw_deg), lerp(a.lower_yaw_deg, b.lower_yaw_deg),
                lerp(a.lean_pitch_deg, b.lean_pitch_deg), lerp(a.lean_roll_deg, b.lean_roll_deg),
                b.arm_config if w >= 0.5 else a.arm_config, b.mirror if w >= 0.5 else a.mirror,
                lerp(a.head_turn, b.head_turn), arms)


def _lerp_place(a: Placement, b: Placement, s: float) -> Placement:
    return Placement((1 - s) * a.x_m + s * b.x_m, (1 - s) * a.y_m + s * b.y_m, a.camera_xy_m)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A named, seeded scene: camera, room, actors; `cycle_s` repeats (study) or ends.

    endless: the timeline repeats every cycle_s (hold ids keep increasing per cycle).
    """

    name: str
    seed: int
    camera: Camera
    room: Room
    actors: tuple[Actor, ...]
    duration_s: float
    endless: bool = False
    fps: float = 30.0
    sway: SwayConfig = SWAY
    meta: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int | None:
        return None if self.endless else int(math.floor(self.duration_s * self.fps + 1e-9))

    def _sway(self, actor: Actor, t: float) -> tuple[float, float]:
        sw, (f1, f2), ph = self.sway, self.sway.freqs_hz, actor.sway_phase
        fwd = sw.forward_amp_deg * (0.6 * math.sin(2 * math.pi * f1 * t + ph[0]) + 0.4 * math.sin(2 * math.pi * f2 * t + ph[1]))
        side = sw.side_amp_deg * (0.6 * math.sin(2 * math.pi * f1 * 1.13 * t + ph[2]) + 0.4 * math.sin(2 * math.pi * f2 * 0.91 * t + ph[3]))
        q = sw.quantum_deg
        return (round(fwd / q) * q, round(side / q) * q)

    def n_holds_per_cycle(self) -> int:
        ids = [s.hold_id for s in self.actors[0].segments if s.hold_id is not None] if self.actors else []
        return (max(ids) + 1) if ids else 0

    def states_at(self, t_s: float) -> list[ActorState]:
        cycle, tc = 0, t_s
        if self.endless and self.duration_s > 0:
            cycle = int(t_s // self.duration_s)
            tc = t_s - cycle * self.duration_s
        out = []
        for actor in self.actors:
            # the segment containing tc; past the end the last segment holds
            seg_i = next((i for i, s in enumerate(actor.segments) if s.t0_s <= tc < s.t1_s),
                         len(actor.segments) - 1)
            seg = actor.segments[seg_i]
            person = seg.person or actor.person
            if seg.kind == "absent":
                continue
            w = min((tc - seg.t0_s) / max(seg.t1_s - seg.t0_s, 1e-9), 1.0)
            sway = self._sway(actor, t_s)
            hold_id = None
            if seg.kind == "hold":
                pose = replace(seg.pose_a.with_arms(person.shape), sway_deg=sway)
                place = seg.place_a
                hold_id = seg.hold_id + cycle * self.n_holds_per_cycle() if seg.hold_id is not None else None
                key = ("h", actor.owner, seg_i, sway)
                name, cfg = seg.name, seg.pose_a.arm_config
            else:
                if seg.kind == "walk":
                    place = _lerp_place(seg.place_a, seg.place_b, w)
                    dist = w * math.hypot(seg.place_b.x_m - seg.place_a.x_m, seg.place_b.y_m - seg.place_a.y_m)
                    pose = replace(seg.pose_a.with_arms(person.shape), gait_phase=2 * math.pi * dist / 1.4)
                else:
                    place = _lerp_place(seg.place_a, seg.place_b, smoothstep(w))
                    pose = replace(interpolate_pose(seg.pose_a, seg.pose_b, w, person), sway_deg=sway)
                key = ("m", actor.owner, seg_i, round(tc * self.fps))
                name, cfg = seg.name or "transition", pose.arm_config
            out.append(ActorState(person, pose, place, actor.owner, seg.kind == "hold", hold_id,
                                  name, cfg, key))
        return out
