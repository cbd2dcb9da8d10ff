"""The pipeline's stage outputs: frozen dataclasses passed from step to step (arrays documented with shape and unit)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from kinect_io.body import Ellipsoid

UNKNOWN = "UNKNOWN"


@dataclass(frozen=True)
class Box:
    """Axis-aligned pixel bounding box, half-open: columns x0..x1-1, rows y0..y1-1."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def width(self) -> int:
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        return self.y1 - self.y0

    @property
    def centroid_px(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)

    def to_list(self) -> list[int]:
        return [self.x0, self.y0, self.x1, self.y1]

    @classmethod
    def from_mask(cls, mask: np.ndarray) -> "Box | None":
        ys, xs = np.nonzero(mask)
        if xs.size == 0:
            return None
        return cls(int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)


@dataclass(frozen=True, eq=False)
class Foreground:
    """Paper II-C: the person extracted from the depth image.

    mask: (H, W) bool, the person's pixels. ``found`` is False (with a reason) when no single
    person could be isolated, e.g. several people or nobody in range.
    """

    mask: np.ndarray
    found: bool
    reason: str = ""
    person_depth_m: float = 0.0  # median depth of the person's pixels
    n_people: int = 0  # large depth components that look like people
    # Optional (added for segmentation): the floor plane fitted in this frame as (nx, ny, nz, d)
    # with n the unit up vector in camera coordinates and height above the floor = n . p + d
    # (so d is the camera's height), or None; and one box per person-like component.
    floor_plane: tuple[float, float, float, float] | None = None
    person_boxes: tuple[Box, ...] = ()


@dataclass(frozen=True)
class Initialisation:
    """Paper II-C: the person's measurements from the start pose (standing, arms hanging).

    Heights are along the vertical (gravity), measured in the camera frame: ``up_cam`` is
    the unit vector pointing up in camera coordinates (recovered as docs/conventions.md
    describes); heights are signed distances along it from the camera centre, metres.
    """

    stature_m: float
    head_top_height_m: float
    shoulder_height_m: float
    waist_height_m: float
    hip_height_m: float
    up_cam: tuple[float, float, float]
    t_s: float
    person_depth_m: float
    vertical_source: str  # "floor" | "accelerometer" | "init_pose" | "camera_y"
    # The person's own skin chroma, measured on the face at initialisation (skin.face_skin_model):
    # (median r, median g of the normalised rg chromaticity, inverse covariance [[a, b], [b, c]]
    # as a, b, c); () = Chai & Ngan only. Then 5 more per garment of a colour near the skin's
    # (skin.with_clothes_model: skin must lie nearer the face's chroma than each garment's).
    skin_rg: tuple[float, ...] = ()
    # The upper trunk's half-breadth measured in the start pose (initialisation.py: silhouette
    # at chest height minus the hanging upper arm); None = not measured (anthropometry then).
    chest_half_breadth_m: float | None = None
    # How stature was measured (initialisation._floor_height): "floor" (fitted floor plane),
    # "floor_strip" (a far strip of floor), "feet" (lowest foot point) or "fingertips" (floor and
    # feet out of view: anthropometric estimate from the hanging hands, 0.623 H below the head top).
    stature_source: str = "floor"


@dataclass(frozen=True, eq=False)
class SkinRegion:
    """Paper Table I: one connected skin region and its parameters.

    mask: (H, W) bool pixels of this region. n_pixels = N_i, perimeter_px = P_i,
    eccentricity = e_i (of the fitted ellipse). case: "head" (Case 1), "lower_arm" (Case 2),
    "crossed_arms" (Case 3a), "two_touching" (Case 3b), "all_three" (Case 4) or "noise".
    """

    mask: np.ndarray
    n_pixels: int
    perimeter_px: float
    eccentricity: float
    depth_m: float
    box: Box
    case: str


@dataclass(frozen=True, eq=False)
class SkinRegions:
    """Paper II-D-1: the skin map (Chai & Ngan YCbCr, restricted to the foreground) and its regions."""

    mask: np.ndarray  # (H, W) bool
    regions: tuple[SkinRegion, ...]


@dataclass(frozen=True, eq=False)
class BodyParts:
    """Paper II-D: the segmented body parts.

    labels: (H, W) uint8 kinect_io.body.PartLabel per pixel. boxes: one Box per part name
    (MODEL_PARTS + "lower_body"); None when the part was not found in this frame (occluded).
    """

    labels: np.ndarray
    boxes: Mapping[str, Box | None]
    skin: SkinRegions | None = None
    notes: tuple[str, ...] = ()  # e.g. "Case 3b split head/left lower arm"


@dataclass(frozen=True)
class Feature:
    """One NISA feature with its measurement.

    value: a class ("T"/"N"/"A", or a lean name) or UNKNOWN. measure_deg: the measured angle
    (yaw or lean) or, for arms, measure_m: signed distance in front (+) of the chest surface.
    margin: distance from the nearest class threshold in the measure's unit (degrees or
    metres); small = low confidence. reason: why the value is UNKNOWN (or a note).
    """

    value: str
    measure_deg: float | None = None
    measure_m: float | None = None
    margin: float | None = None
    reason: str = ""

    @property
    def known(self) -> bool:
        return self.value != UNKNOWN

    def to_dict(self) -> dict:
        return {"value": self.value, "measure_deg": self.measure_deg, "measure_m": self.measure_m,
                "margin": self.margin, "reason": self.reason}


@dataclass(frozen=True)
class NisaFeatures:
    """Paper II-A: the features Table II is read from (docs/nisa_definitions.md)."""

    upper_trunk: Feature
    lower_trunk: Feature
    lean: Feature
    arm_left: Feature
    arm_right: Feature
    arms: Feature  # the combined pattern (table_ii.combine_arms)

    def to_dict(self) -> dict:
        return {name: getattr(self, name).to_dict()
                for name in ("upper_trunk", "lower_trunk", "lean", "arm_left", "arm_right", "arms")}


@dataclass(frozen=True)
class Accessibility:
    """Paper Table II result: level "I".."IV" and finer 1-12, or UNKNOWN with a reason."""

    level: str
    finer: int | None
    reason: str = ""

    @property
    def known(self) -> bool:
        return self.level != UNKNOWN


@dataclass(frozen=True, eq=False)
class EllipsoidModel:
    """Paper II-F: the seven-ellipsoid reverse-tree model (kinect_io.body.MODEL_PARTS)."""

    parts: Mapping[str, Ellipsoid]

    def to_dict(self) -> dict:
        return {name: e.to_dict() for name, e in self.parts.items()}


@dataclass(frozen=True, eq=False)
class StaticPose:
    """Paper II-E: a pose held >= 4 s, with its model and classification.

    t_start: when the hold began; t_detected: when it had lasted 4 s; t_end: when any part
    left the 2.5 % tolerance (None while still held). Source-clock seconds.
    """

    pose_id: int
    t_start: float
    t_detected: float
    t_end: float | None
    model: EllipsoidModel
    features: NisaFeatures
    accessibility: Accessibility
    frame_index: int

    def to_json_dict(self) -> dict:
        """The `woz-console analyze` line format (issue #3, "Offline interface")."""
        f = self.features
        return {
            "pose_id": self.pose_id,
            "t_start": self.t_start, "t_detected": self.t_detected, "t_end": self.t_end,
            "upper_trunk": f.upper_trunk.value, "lower_trunk": f.lower_trunk.value,
            "lean": f.lean.value, "arm_left": f.arm_left.value, "arm_right": f.arm_right.value,
            "arms": f.arms.value, "level": self.accessibility.level, "finer": self.accessibility.finer,
            "ellipsoids": {name: {"center_m": e.to_dict()["center_m"], "radii_m": e.to_dict()["radii_m"],
                                  "R": e.to_dict()["R"], "estimated": e.estimated}
                           for name, e in self.model.parts.items()},
            "features": f.to_dict(),
        }


@dataclass(frozen=True, eq=False)
class FrameResult:
    """Everything the pipeline concluded about one frame (what the console and recorder show).

    held_s: how long the current pose has stayed within tolerance (source seconds).
    static_pose: the current static pose while one is held (its t_end is None), else None.
    new_static_pose: set on the one frame where a static pose is first detected.
    ended_static_pose: set on the frame where the previous static pose ended (with t_end).
    points_cam_m: (N, 3) float32 downsampled person point cloud, camera frame, metres.
    points_part: (N,) uint8 PartLabel of each point.
    """

    index: int
    t_s: float
    foreground: Foreground
    parts: BodyParts | None
    initialisation: Initialisation | None
    init_state: str  # "waiting" | "holding" | "done" | "lost"
    held_s: float
    static_pose: StaticPose | None
    new_static_pose: StaticPose | None = None
    ended_static_pose: StaticPose | None = None
    points_cam_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    points_part: np.ndarray = field(default_factory=lambda: np.zeros((0,), np.uint8))
    timings_ms: Mapping[str, float] = field(default_factory=dict)
    status: str = ""  # one line for the operator, e.g. "no single person facing the robot"
