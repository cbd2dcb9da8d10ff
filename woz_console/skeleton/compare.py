"""The paper's comparison (III-B-1): the skeleton classifies the same static poses, on the same frames, as our pipeline.

`SkeletonAtStaticPoses` follows one pipeline's FrameResults: on the frame a static pose is
detected it runs the baseline on that frame, with the pipeline's foreground and vertical, and
keeps the skeleton's reading under the same pose id; when our pose ends its reading ends too.
scripts/evaluate.py scores `poses` exactly like the pipeline's own.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from kinect_io.frames import RGBDFrame
from woz_console.perception.types import FrameResult, StaticPose
from woz_console.skeleton.baseline import SkeletonBaseline


class SkeletonAtStaticPoses:
    """Collects [skeleton's StaticPose, label, extra] per static pose of the followed pipeline."""

    def __init__(self, baseline: SkeletonBaseline) -> None:
        self.baseline = baseline
        self.poses: list[list[Any]] = []  # [StaticPose (skeleton's features/level), *labels]
        self.timings_ms: list[float] = []

    def step(self, frame: RGBDFrame, result: FrameResult, *labels: Any) -> StaticPose | None:
        """Call with every FrameResult of the followed pipeline; labels are stored beside the pose."""
        if result.ended_static_pose is not None:
            self.end(result.ended_static_pose)
        if result.new_static_pose is None:
            return None
        up = result.initialisation.up_cam if result.initialisation is not None else None
        pose, res = self.baseline.classify_static_pose(frame, result.foreground, result.new_static_pose, up_cam=up)
        self.poses.append([pose, *labels])
        self.timings_ms.append(res.timings_ms.get("total_ms", float("nan")))
        return pose

    def end(self, ended: StaticPose | None) -> None:
        """Our pose ended (or the recording did): the skeleton's reading keeps its level, gains t_end."""
        if ended is None:
            return
        for entry in self.poses:
            if entry[0].pose_id == ended.pose_id:
                entry[0] = dataclasses.replace(entry[0], t_end=ended.t_end)
