"""One real BlazePose inference on a synthetic frame: plausible landmarks, left/right the person's (skips without the model)."""

import importlib.util

import numpy as np
import pytest

from kinect_io.body import PartLabel

from woz_console.skeleton.model_files import model_path

pytestmark = [
    pytest.mark.skipif(importlib.util.find_spec("ai_edge_litert") is None,
                       reason="optional extra 'skeleton' (ai-edge-litert) not installed: pip install -e '.[skeleton]'"),
    pytest.mark.skipif(not model_path().is_file(),
                       reason=f"BlazePose model not fetched ({model_path()}): python scripts/fetch_blazepose.py"),
]


@pytest.fixture(scope="module")
def frame_and_result():
    from kinect_io.source import open_source
    from woz_console.perception.foreground import extract_foreground
    from woz_console.skeleton import SkeletonBaseline

    src = open_source("synthetic:hold_at_sides")
    try:
        frame = next(f for f in src if f.index >= 5)
    finally:
        src.close()
    fg = extract_foreground(frame)
    assert fg.found, fg.reason
    up = np.array(frame.ground_truth.extra["up_cam"])
    return frame, up, SkeletonBaseline().process(frame, fg, up_cam=up)


def test_landmarks_in_image_pixels_and_joints_near_the_true_body(frame_and_result):
    frame, up, res = frame_and_result
    gt = frame.ground_truth
    assert res.landmarks is not None and res.landmarks.presence > 0.5
    assert res.landmarks.xy_px.shape == (33, 2) and np.all((res.landmarks.visibility >= 0) & (res.landmarks.visibility <= 1))
    sk = res.skeleton
    for name in ("head", "shoulder_left", "shoulder_right", "elbow_left", "elbow_right", "hand_left",
                 "hand_right", "hip_left", "hip_right"):
        assert name in sk.joints, name
    # Against the true part labels: each shoulder lies where the upper trunk meets that side's
    # upper arm (within ~10 cm = 25 px at this distance of both), nearer its own arm than the other.
    labels = gt.labels
    uv_all = frame.intrinsics.project(np.stack([sk.joints[n] for n in ("shoulder_left", "shoulder_right", "head")]))
    tol_px = 0.10 * frame.intrinsics.fx / sk.joints["shoulder_left"][2]

    def dist_px(uv, label):
        vs, us = np.nonzero(labels == int(label))
        return float(np.min(np.hypot(us - uv[0], vs - uv[1])))

    for k, (side, other) in enumerate((("left", "right"), ("right", "left"))):
        own, opp = PartLabel[f"{side.upper()}_UPPER_ARM"], PartLabel[f"{other.upper()}_UPPER_ARM"]
        assert dist_px(uv_all[k], PartLabel.UPPER_TRUNK) < tol_px, side
        assert dist_px(uv_all[k], own) < tol_px, side
        assert dist_px(uv_all[k], own) < dist_px(uv_all[k], opp)  # left/right not swapped
    assert dist_px(uv_all[2], PartLabel.HEAD) < tol_px / 2
    # the person faces the camera: their left shoulder is on the image's right
    uv = frame.intrinsics.project(np.stack([sk.joints["shoulder_left"], sk.joints["shoulder_right"]]))
    assert uv[0, 0] > uv[1, 0]
    assert np.linalg.norm(sk.joints["head"] - gt.ellipsoids["head"].center_m) < 0.12
    # each hand near its own lower arm's far end (within the forearm's length)
    for side in ("left", "right"):
        e = gt.ellipsoids[f"{side}_lower_arm"]
        assert np.linalg.norm(sk.joints[f"hand_{side}"] - e.center_m) < 0.25


def test_arms_at_sides_classified_like_the_truth(frame_and_result):
    frame, _, res = frame_and_result
    gt = frame.ground_truth
    f = res.features
    assert (f.arm_left.value, f.arm_right.value) == (gt.arm_left, gt.arm_right) == ("N", "N")
    assert res.accessibility.level == gt.level
    assert set(res.timings_ms) >= {"inference_ms", "lift_ms", "features_ms", "total_ms"}
