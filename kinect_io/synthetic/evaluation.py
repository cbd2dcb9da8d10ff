"""The labelled evaluation set for scripts/evaluate.py: fresh people and poses, each hold's truth."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from kinect_io.frames import CameraIntrinsics
from kinect_io.synthetic.kinematics import build_body
from kinect_io.synthetic.timeline import Scenario
from kinect_io.synthetic.truth import NisaTruth, nisa_truth


@dataclass(frozen=True)
class HoldTruth(NisaTruth):
    """One held pose of a scenario and its true NISA classes (from the geometry, no sway).

    The NisaTruth fields (classes, level, finer, yaws, lean angles, margins) plus where the
    hold is: t_start_s / t_end_s, its interval on the source clock (the frames' t_s) of the
    scenario's first pass.
    """

    hold_id: int
    t_start_s: float
    t_end_s: float
    pose_name: str
    arm_config: str
    distance_m: float
    skin_tone_index: int
    person_seed: int
    stature_m: float

    def to_dict(self) -> dict:
        return asdict(self)


def hold_truths(scenario: Scenario) -> list[HoldTruth]:
    """Every hold of the subject (actor 0) in one pass of the scenario, in time order."""
    out = []
    actor = scenario.actors[0]
    cam = scenario.camera
    for seg in actor.segments:
        if seg.kind != "hold" or seg.hold_id is None:
            continue
        person = seg.person or actor.person
        body = build_body(person, seg.pose_a, seg.place_a)
        nt = nisa_truth(body, cam.position_m, person.shape.chest_half_depth_m)
        hip = body.joints["hip_centre"]
        out.append(HoldTruth(
            **asdict(nt), hold_id=seg.hold_id, t_start_s=round(seg.t0_s, 6), t_end_s=round(seg.t1_s, 6),
            pose_name=seg.name, arm_config=seg.pose_a.arm_config, distance_m=float(np.hypot(hip[0], hip[1])),
            skin_tone_index=person.appearance.skin_tone_index, person_seed=person.seed,
            stature_m=person.shape.stature_m))
    return out


@dataclass(frozen=True, eq=False)
class EvaluationSet:
    """A labelled synthetic evaluation recording: its source spec, scenario and hold truths."""

    spec: str
    scenario: Scenario
    holds: list[HoldTruth]

    def open(self, *, realtime: bool = False):
        """The frames as a FrameSource (as fast as possible by default)."""
        from kinect_io.synthetic.source import SyntheticSource
        return SyntheticSource(self.scenario, realtime=realtime, description=f"synthetic:{self.spec}")


def evaluation_scenarios(seed: int = 0, n_poses: int = 20, *, per_person: int = 4,
                         intrinsics: CameraIntrinsics | None = None, misreg_px: int = 0) -> EvaluationSet:
    """The evaluation set (also `synthetic:eval?seed=N&poses=K&per_person=P`).

    People are fresh (seeded apart from the study and test scenarios), skin tones cycle
    through all N_SKIN_TONES, hold distances are stratified over 1.0-3.5 m in 0.5 m bands
    (pushed back only where the head would leave the image), and the arm configurations
    cycle through all of ARM_CONFIGS. Each person first holds the initialisation pose
    (pose_name "init", a hold too), then `per_person` poses of 6 s joined by 1.5 s transitions.
    """
    from kinect_io.synthetic.scenarios import build_scenario

    spec = f"eval?seed={seed}&poses={n_poses}&per_person={per_person}"
    if misreg_px:  # colour-to-depth registration error (RenderConfig.colour_offset_px)
        spec += f"&misreg_px={misreg_px}"
    scenario = build_scenario(spec, intrinsics)
    return EvaluationSet(spec, scenario, hold_truths(scenario))
