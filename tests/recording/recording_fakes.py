"""Hand-built frames and FrameResults for the recorder's tests (no pipeline needed): a moving box
"person" with parts, points and a static pose every `hold_frames` frames."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from kinect_io.body import MODEL_PARTS, PART_LABELS, Ellipsoid
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from woz_console.perception.types import (Accessibility, BodyParts, Box, EllipsoidModel, Feature,
                                          Foreground, FrameResult, NisaFeatures, StaticPose)
from woz_console.events import SessionStarted

INTR = CameraIntrinsics()
LEVELS = [("IV", 11), ("II", 5), ("IV", 12), ("I", 2), ("III", 8)]


def meta(participant: str = "P01") -> SessionStarted:
    return SessionStarted(session_id=f"test-{participant}", participant_id=participant,
                          condition="A", operator="op", software_version="0.1.0",
                          source="fake", config={"k": 1}, stage_script_hashes={"introduction": "abc"})


@lru_cache(maxsize=1)
def _base() -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(0)
    h, w = INTR.height, INTR.width
    yy, xx = np.mgrid[0:h, 0:w]
    rgb_noise = [rng.integers(0, 6, (h, w, 3), dtype=np.uint8) for _ in range(4)]
    depth_noise = [rng.normal(0, 0.003, (h, w)).astype(np.float32) for _ in range(4)]
    holes = [rng.random((h, w)) < 0.02 for _ in range(4)]
    return xx, yy, rgb_noise, depth_noise, holes


def make_frame(i: int, fps: float = 30.0) -> RGBDFrame:
    """Frame i: a gradient room and a box "person" swaying sideways; noise varies per frame."""
    xx, yy, rgb_noise, depth_noise, holes = _base()
    h, w = INTR.height, INTR.width
    shift = int(20 * np.sin(i / 15.0))
    rgb = np.empty((h, w, 3), np.uint8)
    rgb[..., 0] = (xx // 4 + i) % 256
    rgb[..., 1] = (yy // 4) % 256
    rgb[..., 2] = 120
    rgb[150:450, 250 + shift:400 + shift] = (200, 150, 120)
    rgb += np.roll(rgb_noise[i % 4], i, axis=1)
    depth = (3.0 + 0.0005 * xx).astype(np.float32)
    depth[150:450, 250 + shift:400 + shift] = 1.8
    depth += np.roll(depth_noise[i % 4], i, axis=0) * depth ** 2
    depth[np.roll(holes[i % 4], i, axis=1)] = 0
    return RGBDFrame(rgb, depth, i / fps, i, INTR)


def make_pose(pose_id: int, t_start: float, t_detected: float, t_end: float | None,
              frame_index: int) -> StaticPose:
    level, finer = LEVELS[pose_id % len(LEVELS)]
    f = Feature("T", measure_deg=1.0, margin=2.0)
    feats = NisaFeatures(f, f, Feature("upright", measure_deg=2.0, margin=3.0), f, Feature("N"), f)
    parts = {n: Ellipsoid(np.array([0.1 * k, -0.2, 1.8]), np.array([0.1, 0.08, 0.05]), np.eye(3),
                          estimated=(n == "right_lower_arm"))
             for k, n in enumerate(MODEL_PARTS)}
    return StaticPose(pose_id, t_start, t_detected, t_end, EllipsoidModel(parts), feats,
                      Accessibility(level, finer), frame_index)


class FakePipeline:
    """Static pose k is held from frame k*period for `hold_frames`, detected `detect_frames` in."""

    def __init__(self, fps: float = 30.0, period: int = 240, hold_frames: int = 180,
                 detect_frames: int = 120) -> None:
        self.fps, self.period, self.hold, self.detect = fps, period, hold_frames, detect_frames
        self.current: StaticPose | None = None

    def process(self, frame: RGBDFrame) -> FrameResult:
        i, t = frame.index, frame.t_s
        k, phase = divmod(i, self.period)
        detect_at = self.detect
        new = ended = None
        if phase == detect_at and self.hold > detect_at:
            self.current = make_pose(k, t - detect_at / self.fps, t, None, i)
            new = self.current
        elif phase == self.hold and self.current is not None:
            c = self.current
            ended = StaticPose(c.pose_id, c.t_start, c.t_detected, t, c.model, c.features,
                               c.accessibility, c.frame_index)
            self.current = None
        mask = (frame.depth_m > 0) & (frame.depth_m < 2.0)
        labels = np.zeros(mask.shape, np.uint8)
        boxes: dict[str, Box | None] = {n: None for n in PART_LABELS}
        b = Box.from_mask(mask)
        if b is not None:
            hgt = b.height // 3
            for j, name in enumerate(("head", "upper_trunk", "lower_trunk")):
                boxes[name] = Box(b.x0, b.y0 + j * hgt, b.x1, b.y0 + (j + 1) * hgt)
                labels[b.y0 + j * hgt:b.y0 + (j + 1) * hgt, b.x0:b.x1] = PART_LABELS[name]
        ys, xs = np.nonzero(mask[::4, ::4])
        pts = INTR.backproject(xs * 4, ys * 4, frame.depth_m[::4, ::4][ys, xs]).astype(np.float32)
        return FrameResult(index=i, t_s=t, foreground=Foreground(mask, b is not None),
                           parts=BodyParts(labels, boxes), initialisation=None, init_state="done",
                           held_s=phase / self.fps, static_pose=self.current, new_static_pose=new,
                           ended_static_pose=ended, points_cam_m=pts,
                           points_part=labels[::4, ::4][ys, xs],
                           timings_ms={"segment": 5.0}, status="")


N_FRAMES = 150
POSE_FRAMES = dict(period=45, hold_frames=30, detect_frames=15)  # poses 0-2 detected at 15/60/105, end 30/75/120


def scripted_events(i: int, t_s: float) -> list:
    """The operator/stage/robot events of the fake session, by frame index."""
    from woz_console.events import (BehaviourFinished, BehaviourTriggered, CueMark, EmergencyStop,
                                    OperatorNote, RobotAck, RobotError, SayText, StageEnded, StageStarted)
    script = {
        2: [StageStarted("introduction")],
        10: [BehaviourTriggered("intro_wave", "introduction", label="Wave", speech="Hello, I am Brian.")],
        12: [RobotAck("intro_wave", "ok")],
        20: [BehaviourFinished("intro_wave", "introduction")],
        40: [OperatorNote("participant smiled"), CueMark("laughed")],
        50: [StageEnded("introduction"), StageStarted("instruction")],
        80: [SayText("Please take the first plank."), RobotError("say", "speech engine busy")],
        100: [EmergencyStop(reason="operator")],
        140: [StageEnded("instruction")],
    }
    return script.get(i, [])


def record_fake_session(path, *, n_frames: int = N_FRAMES, config=None):
    """Record the fake session as fast as possible; returns (recorder, logged EventRecords)."""
    from woz_console.events import SessionStopped, stamp
    from woz_console.recording.recorder import RecorderConfig, SessionRecorder

    rec = SessionRecorder(path, meta=meta(), intrinsics=INTR, config=config or RecorderConfig())
    pipe = FakePipeline(**POSE_FRAMES)
    logged = []
    seq = 0
    frame = None
    for i in range(n_frames):
        frame = make_frame(i)
        for ev in scripted_events(i, frame.t_s):
            seq += 1
            r = stamp(ev, t_source_s=frame.t_s, seq=seq, actor="operator")
            rec.log_event(r)
            logged.append(r)
        # block like a real-time source would rather than drop: tests count every frame
        while rec._queue.full():
            import time
            time.sleep(0.002)
        rec.log_frame(frame, pipe.process(frame))
    r = stamp(SessionStopped(session_id="test-P01"), t_source_s=frame.t_s, seq=seq + 1)
    rec.log_event(r)
    logged.append(r)
    rec.close()
    return rec, logged
