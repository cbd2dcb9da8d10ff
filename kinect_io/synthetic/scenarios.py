"""Named synthetic scenarios (`synthetic:NAME?key=value`), the pose sampler and the evaluation set."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable
from urllib.parse import parse_qsl

import numpy as np

from kinect_io.body import PartLabel
from kinect_io.errors import SourceError
from kinect_io.frames import CameraIntrinsics
from kinect_io.synthetic.anthropometry import BodyShape
from kinect_io.synthetic.appearance import N_SKIN_TONES, sample_appearance
from kinect_io.synthetic.arms import ARM_CONFIGS
from kinect_io.synthetic.kinematics import Person, Placement, Pose, build_body
from kinect_io.synthetic.room import Camera, make_room
from kinect_io.synthetic.timeline import Actor, Scenario, Segment


@dataclass(frozen=True)
class PoseSpace:
    """Where sampled poses sit: clear of every class boundary so ground truth is unambiguous.

    Trunk yaw bins (paper II-A: T 0-3, N 3-15, A > 15 deg): T in [0, 1.5], N in [7, 11],
    A in [25, 40]. Leans (docs/nisa_definitions.md: upright < 5, named > 8 deg): upright within
    +-1.5, forward 12-18, back 10-14, left/right 10-15. Upper vs lower trunk twist <= 30 deg.
    """

    toward_deg: tuple[float, float] = (0.0, 1.5)
    neutral_deg: tuple[float, float] = (7.0, 11.0)
    away_deg: tuple[float, float] = (25.0, 40.0)
    upright_deg: float = 1.5
    forward_deg: tuple[float, float] = (12.0, 18.0)
    back_deg: tuple[float, float] = (10.0, 14.0)
    side_deg: tuple[float, float] = (10.0, 15.0)
    max_twist_deg: float = 30.0
    #: (upper, lower) trunk class pairs and their weights
    trunk_pairs: tuple[tuple[str, str, float], ...] = (
        ("T", "T", 0.33), ("N", "T", 0.12), ("T", "N", 0.08), ("N", "N", 0.12),
        ("A", "N", 0.05), ("N", "A", 0.04), ("A", "T", 0.04), ("T", "A", 0.03), ("A", "A", 0.19))
    leans: tuple[tuple[str, float], ...] = (("upright", 0.55), ("forward", 0.15), ("back", 0.1),
                                           ("left", 0.1), ("right", 0.1))
    #: reaching towards the robot from nearer than this puts the hand inside the 0.5 m blind zone
    min_reach_distance_m: float = 1.6


POSE_SPACE = PoseSpace()


def _yaw(rng: np.random.Generator, cls: str, sign: float, sp: PoseSpace) -> float:
    lo, hi = {"T": sp.toward_deg, "N": sp.neutral_deg, "A": sp.away_deg}[cls]
    return sign * float(rng.uniform(lo, hi))


def arms_plausible(person: Person, pose: Pose) -> bool:
    """No forearm/hand (nor the distal half of an upper arm) inside the trunk (a hand may touch
    the head: that is what hand-on-head and hand-to-chin do)."""
    body = build_body(person, pose, Placement(0.0, 2.0))
    solid = [p for p in body.primitives if p.label in (PartLabel.UPPER_TRUNK, PartLabel.LOWER_TRUNK)]
    J = body.joints
    pts = []
    for s in ("left", "right"):
        e, w, sh = J[f"{s}_elbow"], J[f"{s}_wrist"], J[f"{s}_shoulder"]
        pts += [e + k / 8 * (w - e) for k in range(9)] + [J[f"{s}_hand"], J[f"{s}_hand_tip"]]
        pts += [sh + k / 8 * (e - sh) for k in range(4, 9)]
    P = np.array(pts)
    return not any(p.contains(P).any() for p in solid)


def sample_pose(rng: np.random.Generator, person: Person, arm_config: str | None = None, *,
                distance_m: float = 2.0, space: PoseSpace = POSE_SPACE) -> Pose:
    """A random held pose from the paper's space (trunk yaws, lean, arms), physically plausible."""
    for _ in range(20):
        cfg = arm_config or str(rng.choice(ARM_CONFIGS))
        if cfg == "reach_toward_robot" and distance_m < space.min_reach_distance_m and arm_config is None:
            continue
        pairs, w = [(u, l) for u, l, _ in space.trunk_pairs], np.array([p[2] for p in space.trunk_pairs])
        up_c, lo_c = pairs[int(rng.choice(len(pairs), p=w / w.sum()))]
        names, lw = [n for n, _ in space.leans], np.array([p for _, p in space.leans])
        lean = str(rng.choice(names, p=lw / lw.sum()))
        if cfg == "hands_behind_leaning_forward":
            lean = "forward"
        sign = float(rng.choice([-1.0, 1.0]))
        yu, yl = _yaw(rng, up_c, sign, space), _yaw(rng, lo_c, sign, space)
        if abs(yu - yl) > space.max_twist_deg:
            continue
        pitch = roll = 0.0
        if lean == "upright":
            pitch, roll = rng.uniform(-space.upright_deg, space.upright_deg, 2)
        elif lean == "forward":
            pitch = rng.uniform(*space.forward_deg)
        elif lean == "back":
            pitch = -rng.uniform(*space.back_deg)
        elif lean == "left":
            roll = rng.uniform(*space.side_deg)
        else:
            roll = -rng.uniform(*space.side_deg)
        pose = Pose(yu, yl, float(pitch), float(roll), cfg, bool(rng.random() < 0.5),
                    float(rng.uniform(0.4, 0.9)))
        if arms_plausible(person, pose):
            return pose
    return Pose(arm_config=arm_config or "at_sides")


def init_pose() -> Pose:
    """The paper's initialisation pose (II-C): standing facing the robot, arms hanging."""
    return Pose(0.0, 0.0, 0.0, 0.0, "at_sides", head_turn=1.0)


def sample_person(seed: int, *, skin_tone_index: int | None = None, stature_m: float | None = None) -> Person:
    rng = np.random.default_rng([seed, 3])
    H = float(stature_m) if stature_m is not None else float(rng.uniform(1.50, 1.95))
    shape = BodyShape(H, girth=float(rng.uniform(0.88, 1.22)), shoulder_hip=float(rng.uniform(0.9, 1.12)))
    return Person(shape, sample_appearance(rng, skin_tone_index), seed)


def sample_camera(rng: np.random.Generator, intrinsics: CameraIntrinsics) -> Camera:
    """The robot's Kinect: 1.1-1.3 m high, pitched up 2-6 deg, rolled by up to 1.5 deg."""
    return Camera(float(rng.uniform(1.1, 1.3)), float(rng.uniform(2.0, 6.0)),
                  float(rng.uniform(-1.5, 1.5)), intrinsics)


def fit_distance(person: Person, cam: Camera, distance_m: float, margin_m: float = 0.06) -> float:
    """The nearest distance >= distance_m at which the head top is inside the image."""
    top = math.radians(cam.top_elevation_deg() - abs(cam.roll_deg) - 1.0)
    need = (person.shape.stature_m + margin_m - cam.height_m) / math.tan(top)
    # the face is ~0.1 m nearer the camera than the hip centre
    return max(distance_m, need + 0.1)


# --------------------------------------------------------------------------------------------
# Scenario builders: (seed, params, intrinsics) -> Scenario


def _setup(seed: int, params: dict, intr: CameraIntrinsics):
    rng = np.random.default_rng([seed, 5])
    person = sample_person(seed, skin_tone_index=params.get("skin"), stature_m=params.get("stature_m"))
    cam = sample_camera(rng, intr)
    room = make_room(np.random.default_rng([seed, 6]))
    d = params.get("distance_m")
    d = float(rng.uniform(1.7, 2.8)) if d is None else float(d)
    d = fit_distance(person, cam, d)
    x = float(rng.uniform(-0.25, 0.25)) * d / 2.5
    place = Placement(x, d)
    phase = tuple(float(v) for v in rng.uniform(0, 2 * np.pi, 4))
    return rng, person, cam, room, place, phase


def _study_segments(rng, person, place, n_poses: int, *, init_s=(6.0, 7.0), hold_s=(5.5, 9.0),
                    trans_s=(1.0, 2.0), start_t=0.0, first_id=0, distances=None, cam=None):
    segs, t, hid = [], start_t, first_id
    d0 = init_s[0] + rng.uniform(0, init_s[1] - init_s[0])
    prev, prev_place = init_pose(), place
    segs.append(Segment(t, t + d0, "hold", prev, None, place, None, hid, "init"))
    t += d0
    hid += 1
    for k in range(n_poses):
        new_place = prev_place
        if distances is not None:
            d = fit_distance(person, cam, distances[k]) if cam is not None else distances[k]
            new_place = Placement(place.x_m * d / max(place.y_m, 1e-6), d)
        pose = sample_pose(rng, person, None, distance_m=new_place.y_m)
        tr = float(rng.uniform(*trans_s))
        segs.append(Segment(t, t + tr, "move", prev, pose, prev_place, new_place, None, "transition"))
        t += tr
        hd = float(rng.uniform(*hold_s))
        segs.append(Segment(t, t + hd, "hold", pose, None, new_place, None, hid, f"pose{k + 1}:{pose.arm_config}"))
        t += hd
        hid += 1
        prev, prev_place = pose, new_place
    return segs, t, prev, prev_place


def build_study(seed: int, params: dict, intr: CameraIntrinsics) -> Scenario:
    """The default study session: init pose >= 6 s, then `poses` held poses (5.5-9 s) joined by
    1-2 s transitions, back to the init pose; repeats (each repeat = new hold ids)."""
    rng, person, cam, room, place, phase = _setup(seed, params, intr)
    segs, t, last, _ = _study_segments(rng, person, place, int(params.get("poses", 12)))
    tr = float(rng.uniform(1.0, 2.0))
    segs.append(Segment(t, t + tr, "move", last, init_pose(), place, place, None, "transition"))
    t += tr
    return Scenario("study", seed, cam, room, (Actor(person, tuple(segs), 0, phase),), t,
                    endless=True, meta={"stop_after_s": params.get("duration_s")})


def build_init(seed: int, params: dict, intr: CameraIntrinsics) -> Scenario:
    rng, person, cam, room, place, phase = _setup(seed, params, intr)
    dur = float(params.get("duration_s", 8.0))
    seg = Segment(0.0, dur, "hold", init_pose(), None, place, None, 0, "init")
    return Scenario("init", seed, cam, room, (Actor(person, (seg,), 0, phase),), dur)


def build_hold(config: str) -> Callable:
    def build(seed: int, params: dict, intr: CameraIntrinsics) -> Scenario:
        rng, person, cam, room, place, phase = _setup(seed, params, intr)
        dur = float(params.get("duration_s", 6.0))
        # test scenarios: facing the robot (T/T) and upright unless the configuration leans
        mirror = bool(params.get("mirror", 0))
        lean = 15.0 if config == "hands_behind_leaning_forward" else 0.0
        pose = Pose(0.5, 0.5, lean, 0.0, config, mirror, 1.0)
        seg = Segment(0.0, dur, "hold", pose, None, place, None, 0, config)
        return Scenario(f"hold_{config}", seed, cam, room, (Actor(person, (seg,), 0, phase),), dur)
    build.__doc__ = (f"Hold the {config!r} arm configuration facing the robot, upright; the right arm "
                     "is the active one unless mirror=1.")
    return build


def build_empty(seed: int, params: dict, intr: CameraIntrinsics) -> Scenario:
    rng, person, cam, room, place, phase = _setup(seed, params, intr)
    dur = float(params.get("duration_s", 3.0))
    seg = Segment(0.0, dur, "absent")
    return Scenario("empty_room", seed, cam, room, (Actor(person, (seg,), 0, phase),), dur)


def build_walk_in(seed: int, params: dict, intr: CameraIntrinsics) -> Scenario:
    """Empty room, the person walks in from the side, turns, holds the init pose, then a pose."""
    rng, person, cam, room, place, phase = _setup(seed, params, intr)
    side = float(rng.choice([-1.0, 1.0]))
    start = Placement(side * (0.6 + 0.45 * place.y_m), place.y_m + 0.4)
    yaw = side * 75.0  # walking across: side-on to the camera (Away)
    walk_pose = Pose(yaw, yaw, 0.0, 0.0, "at_sides", head_turn=0.3)
    segs = [Segment(0.0, 1.5, "absent"), Segment(1.5, 4.5, "walk", walk_pose, None, start, place, None, "walk_in")]
    segs.append(Segment(4.5, 5.5, "move", walk_pose, init_pose(), place, place, None, "turn"))
    more, t, last, lp = _study_segments(rng, person, place, 1, init_s=(6.0, 6.0), hold_s=(6.0, 6.0), start_t=5.5)
    segs += more
    return Scenario("walk_in", seed, cam, room, (Actor(person, tuple(segs), 0, phase),), t)


def build_two_people(seed: int, params: dict, intr: CameraIntrinsics) -> Scenario:
    """The subject (init pose, one held pose) while a second person walks across behind."""
    rng, person, cam, room, place, phase = _setup(seed, params, intr)
    segs, t, _, _ = _study_segments(rng, person, place, 1, init_s=(6.0, 6.0), hold_s=(6.0, 6.0))
    other = sample_person(seed + 1000)
    y2 = min(place.y_m + 1.0, room.back_m - 0.6, 3.7)
    a, b = Placement(-2.0, y2), Placement(2.0, y2)
    walk = Pose(-80.0, -80.0, 0, 0, "at_sides", head_turn=0.0)
    oseg = (Segment(0.0, t, "walk", walk, None, a, b, None, "passer_by"),)
    return Scenario("two_people", seed, cam, room,
                    (Actor(person, tuple(segs), 0, phase), Actor(other, oseg, 1, (0.5, 1, 2, 3))), t)


@dataclass(frozen=True)
class EvalConfig:
    """The evaluation set: fresh people (skin tones cycled), distances stratified over 1.0-3.5 m
    in 0.5 m bands, every arm configuration cycled; per person: init hold then `per_person` holds."""

    per_person: int = 4
    hold_s: float = 6.0
    init_s: float = 5.0
    transition_s: float = 1.5
    gap_s: float = 1.0
    bands_m: tuple[float, ...] = (1.0, 1.5, 2.0, 2.5, 3.0, 3.5)


def build_eval(seed: int, params: dict, intr: CameraIntrinsics, cfg: EvalConfig = EvalConfig()) -> Scenario:
    """`evaluation_scenarios`: people seeded from 10**6 + seed*1000 + episode (never the study's)."""
    n_poses = int(params.get("poses", 20))
    per = int(params.get("per_person", cfg.per_person))
    rng = np.random.default_rng([seed, 99])
    cam = Camera(float(rng.uniform(1.1, 1.3)), float(rng.uniform(5.0, 7.0)), float(rng.uniform(-1.5, 1.5)), intr)
    room = make_room(np.random.default_rng([seed, 98]))
    n_ep = max(1, math.ceil(n_poses / per))
    tones = np.concatenate([rng.permutation(N_SKIN_TONES) for _ in range(n_ep // N_SKIN_TONES + 1)])
    configs = np.concatenate([rng.permutation(len(ARM_CONFIGS)) for _ in range(n_poses // len(ARM_CONFIGS) + 1)])
    nb = len(cfg.bands_m) - 1
    bands = np.concatenate([rng.permutation(nb) for _ in range(n_poses // nb + 2)])
    segs, t, hid, k = [], 0.0, 0, 0
    for ep in range(n_ep):
        person = sample_person(10**6 + seed * 1000 + ep, skin_tone_index=int(tones[ep]))
        segs.append(Segment(t, t + cfg.gap_s, "absent"))
        t += cfg.gap_s
        prng = np.random.default_rng([seed, 97, ep])
        d_init = fit_distance(person, cam, float(prng.uniform(1.8, 2.6)))
        place0 = Placement(float(prng.uniform(-0.2, 0.2)), d_init)
        segs.append(Segment(t, t + cfg.init_s, "hold", init_pose(), None, place0, None, hid, "init", person))
        t += cfg.init_s
        hid += 1
        prev, prev_place = init_pose(), place0
        for _ in range(per):
            if k >= n_poses:
                break
            band = int(bands[k])
            d = fit_distance(person, cam, float(prng.uniform(cfg.bands_m[band], cfg.bands_m[band + 1])))
            cfg_name = ARM_CONFIGS[int(configs[k])]
            pose = sample_pose(prng, person, cfg_name, distance_m=d)
            place = Placement(prev_place.x_m, d)
            segs.append(Segment(t, t + cfg.transition_s, "move", prev, pose, prev_place, place, None,
                                "transition", person))
            t += cfg.transition_s
            segs.append(Segment(t, t + cfg.hold_s, "hold", pose, None, place, None, hid,
                                f"eval:{cfg_name}", person))
            t += cfg.hold_s
            hid += 1
            k += 1
            prev, prev_place = pose, place
    base = sample_person(10**6 + seed * 1000)
    return Scenario("eval", seed, cam, room, (Actor(base, tuple(segs), 0, (0.0, 1.0, 2.0, 3.0)),), t)


SCENARIOS: dict[str, Callable] = {
    "study": build_study,
    "init": build_init,
    "walk_in": build_walk_in,
    "two_people": build_two_people,
    "empty_room": build_empty,
    "eval": build_eval,
    **{f"hold_{c}": build_hold(c) for c in ARM_CONFIGS},
}

# key -> (type, scenarios it applies to (None = all), help)
KEYS: dict[str, tuple[type, tuple[str, ...] | None, str]] = {
    "seed": (int, None, "person, room and pose seed (default 0)"),
    "distance_m": (float, None, "subject distance 1.0-3.5 m"),
    "duration_s": (float, None, "length (study: stop after this instead of looping)"),
    "skin": (int, None, f"skin tone index 0 (light) .. {N_SKIN_TONES - 1} (dark)"),
    "stature_m": (float, None, "stature 1.50-1.95 m"),
    "poses": (int, ("study", "eval"), "number of held poses"),
    "per_person": (int, ("eval",), "held poses per evaluation person"),
    "mirror": (int, tuple(f"hold_{c}" for c in ARM_CONFIGS), "1 = the left arm does the asymmetric action"),
    "misreg_px": (int, None, "colour shifted this many px right and down against depth (registration error, 0-4)"),
}

_RANGES = {"distance_m": (1.0, 3.5), "skin": (0, N_SKIN_TONES - 1), "stature_m": (1.5, 1.95),
           "poses": (1, 10000), "per_person": (1, 100), "duration_s": (1.0 / 30, 1e7), "mirror": (0, 1),
           "misreg_px": (0, 4)}


def parse_spec(arg: str | None) -> tuple[str, dict]:
    """'SCENARIO[?key=value&...]' -> (scenario, params); SourceError naming what is wrong."""
    arg = (arg or "").strip()
    name, _, query = arg.partition("?")
    name = name.strip() or "study"
    if name not in SCENARIOS:
        raise SourceError(f"synthetic: unknown scenario {name!r}; valid: {', '.join(sorted(SCENARIOS))}")
    params: dict = {}
    for key, value in parse_qsl(query, keep_blank_values=True, strict_parsing=False) if query else []:
        if key not in KEYS:
            raise SourceError(f"synthetic:{name}: unknown key {key!r}; valid: {', '.join(KEYS)}")
        typ, only, _ = KEYS[key]
        if only is not None and name not in only:
            raise SourceError(f"synthetic:{name}: key {key!r} only applies to {', '.join(only)}")
        try:
            val = typ(value)
        except ValueError:
            raise SourceError(f"synthetic:{name}: {key}={value!r} is not a {typ.__name__}") from None
        if key in _RANGES and not (_RANGES[key][0] <= val <= _RANGES[key][1]):
            lo, hi = _RANGES[key]
            raise SourceError(f"synthetic:{name}: {key}={value} is outside {lo}..{hi}")
        params[key] = val
    if query and not params and "=" not in query:
        raise SourceError(f"synthetic:{name}: cannot parse {query!r}; use ?key=value&key=value")
    return name, params


def build_scenario(arg: str | None, intrinsics: CameraIntrinsics | None = None) -> Scenario:
    name, params = parse_spec(arg)
    seed = int(params.pop("seed", 0))
    misreg = int(params.pop("misreg_px", 0))
    scenario = SCENARIOS[name](seed, params, intrinsics or CameraIntrinsics())
    if misreg:
        scenario.meta["misreg_px"] = misreg  # read by SyntheticSource's renderer (RenderConfig)
    return scenario
