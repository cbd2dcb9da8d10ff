"""Body-part vocabulary shared by ground truth and the pipeline: label ids, ellipsoids, truth."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import Mapping

import numpy as np


class PartLabel(IntEnum):
    """Per-pixel body-part label ids (uint8 images). Left/right are the person's."""

    BACKGROUND = 0
    HEAD = 1
    UPPER_TRUNK = 2
    LOWER_TRUNK = 3
    LEFT_UPPER_ARM = 4
    RIGHT_UPPER_ARM = 5
    LEFT_LOWER_ARM = 6
    RIGHT_LOWER_ARM = 7
    LOWER_BODY = 8


# The seven parts of the paper's ellipsoid model (Section II-F), in a fixed order.
MODEL_PARTS: tuple[str, ...] = (
    "head",
    "upper_trunk",
    "lower_trunk",
    "left_upper_arm",
    "right_upper_arm",
    "left_lower_arm",
    "right_lower_arm",
)

PART_LABELS: Mapping[str, PartLabel] = {
    "head": PartLabel.HEAD,
    "upper_trunk": PartLabel.UPPER_TRUNK,
    "lower_trunk": PartLabel.LOWER_TRUNK,
    "left_upper_arm": PartLabel.LEFT_UPPER_ARM,
    "right_upper_arm": PartLabel.RIGHT_UPPER_ARM,
    "left_lower_arm": PartLabel.LEFT_LOWER_ARM,
    "right_lower_arm": PartLabel.RIGHT_LOWER_ARM,
    "lower_body": PartLabel.LOWER_BODY,
}

# Paper, Section III-A / Fig. 4 (iii): red head, green lower arms, blue trunks, magenta upper arms.
# RGB 0-255. The lower body is not drawn in the paper; grey here.
PART_COLORS_RGB: Mapping[str, tuple[int, int, int]] = {
    "head": (255, 0, 0),
    "left_lower_arm": (0, 200, 0),
    "right_lower_arm": (0, 200, 0),
    "upper_trunk": (0, 90, 255),
    "lower_trunk": (0, 90, 255),
    "left_upper_arm": (255, 0, 255),
    "right_upper_arm": (255, 0, 255),
    "lower_body": (160, 160, 160),
}


@dataclass(frozen=True, eq=False)
class Ellipsoid:
    """A body-part ellipsoid in the camera frame.

    Attributes:
        center_m: (3,) centre, camera frame, metres.
        radii_m: (3,) semi-axis lengths, metres, in the order of R's columns.
        R: (3, 3) rotation whose columns are the semi-axis directions in the camera frame
            (R maps part-frame vectors to camera-frame vectors, i.e. R_cam_part).
        estimated: True when the part was occluded and the ellipsoid was estimated
            (paper, Results: from previous frames and adjoining parts), not fitted.
    """

    center_m: np.ndarray
    radii_m: np.ndarray
    R: np.ndarray
    estimated: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", np.asarray(self.center_m, dtype=np.float64).reshape(3))
        object.__setattr__(self, "radii_m", np.asarray(self.radii_m, dtype=np.float64).reshape(3))
        object.__setattr__(self, "R", np.asarray(self.R, dtype=np.float64).reshape(3, 3))

    def to_dict(self) -> dict:
        return {
            "center_m": [float(v) for v in self.center_m],
            "radii_m": [float(v) for v in self.radii_m],
            "R": [[float(v) for v in row] for row in self.R],
            "estimated": bool(self.estimated),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> "Ellipsoid":
        return cls(np.array(d["center_m"]), np.array(d["radii_m"]), np.array(d["R"]),
                   bool(d.get("estimated", False)))


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """What a synthetic frame really shows (only synthetic sources provide it).

    NISA classes use the project's vocabulary (docs/nisa_definitions.md): orientations
    "T" | "N" | "A", lean "upright" | "forward" | "back" | "left" | "right", level
    "I" | "II" | "III" | "IV", finer 1-12 (paper Table II).

    Attributes:
        labels: (H, W) uint8 PartLabel per pixel (BACKGROUND where no person is visible).
        ellipsoids: the true ellipsoid of each of the seven MODEL_PARTS, camera frame.
        upper_trunk_yaw_deg / lower_trunk_yaw_deg: signed yaw w.r.t. the line of sight.
        held: True while the person holds a pose (not in a transition).
        hold_id: index of the current held pose within the scenario (None in transitions).
        pose_name / arm_config: scenario names of the pose and its arm configuration.
        distance_m: horizontal distance from the camera to the person's pelvis.
    """

    labels: np.ndarray
    ellipsoids: Mapping[str, Ellipsoid]
    upper_trunk: str
    lower_trunk: str
    lean: str
    arm_left: str
    arm_right: str
    arms: str
    level: str
    finer: int
    upper_trunk_yaw_deg: float
    lower_trunk_yaw_deg: float
    held: bool
    hold_id: int | None
    pose_name: str
    arm_config: str
    distance_m: float
    extra: Mapping[str, object] = field(default_factory=dict)
