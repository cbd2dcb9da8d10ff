"""A 3D upper-body skeleton (the paper's 12 Kinect SDK joints) and the documented per-frame joints JSONL reader."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Mapping

import numpy as np

from kinect_io.errors import InputError

# Paper III-B-1: "hands, elbows, shoulders, shoulder center, head, spine, hips and hip center".
# Left/right are the person's (Kinect SDK naming is the person's too).
JOINT_NAMES: tuple[str, ...] = (
    "head", "shoulder_center", "shoulder_left", "shoulder_right", "elbow_left", "elbow_right",
    "hand_left", "hand_right", "spine", "hip_center", "hip_left", "hip_right",
)

# Kinect SDK v1 JointType names -> ours, so SDK/OpenNI exports load unchanged.
_ALIASES = {
    "Head": "head", "ShoulderCenter": "shoulder_center", "ShoulderLeft": "shoulder_left",
    "ShoulderRight": "shoulder_right", "ElbowLeft": "elbow_left", "ElbowRight": "elbow_right",
    "HandLeft": "hand_left", "HandRight": "hand_right", "Spine": "spine", "HipCenter": "hip_center",
    "HipLeft": "hip_left", "HipRight": "hip_right",
}

# Kinect SDK skeleton space: y up, z out of the sensor, x to the sensor's left (right-handed).
# Our camera frame (docs/conventions.md) is x right, y down, z forward: negate x and y.
_FRAME_TO_CAM = {"camera": np.array([1.0, 1.0, 1.0]), "kinect_sdk": np.array([-1.0, -1.0, 1.0])}

REQUIRED_JOINTS: tuple[str, ...] = ("shoulder_left", "shoulder_right", "hip_left", "hip_right")


@dataclass(frozen=True, eq=False)
class Skeleton:
    """3D joints of one frame, camera frame (x right, y down, z forward), metres.

    joints: name -> (3,) float64; a joint that was not tracked is absent. confidence: name ->
    0..1 (1 when the producer gives none).
    """

    t_s: float
    frame_index: int
    joints: Mapping[str, np.ndarray]
    confidence: Mapping[str, float] = field(default_factory=dict)
    source: str = ""

    def get(self, name: str) -> np.ndarray | None:
        return self.joints.get(name)

    def to_dict(self) -> dict:
        return {"t_s": self.t_s, "frame_index": self.frame_index, "frame": "camera", "source": self.source,
                "joints": {k: [float(c) for c in v] for k, v in self.joints.items()},
                "confidence": {k: float(v) for k, v in self.confidence.items()}}


def _parse_line(obj: object, where: str) -> Skeleton:
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected a JSON object with t_s and joints")
    try:
        t_s = float(obj["t_s"])
    except KeyError:
        raise InputError(f"{where}: missing field 't_s' (seconds on the recording's clock)") from None
    except (TypeError, ValueError):
        raise InputError(f"{where}: field 't_s' must be a number") from None
    if not math.isfinite(t_s):
        raise InputError(f"{where}: field 't_s' must be finite")
    frame = obj.get("frame", "camera")
    if frame not in _FRAME_TO_CAM:
        raise InputError(f"{where}: field 'frame' must be one of {', '.join(_FRAME_TO_CAM)}, got {frame!r}")
    raw = obj.get("joints")
    if not isinstance(raw, dict):
        raise InputError(f"{where}: field 'joints' must be an object of name -> [x, y, z] metres")
    joints: dict[str, np.ndarray] = {}
    for key, value in raw.items():
        name = _ALIASES.get(key, key)
        if name not in JOINT_NAMES:
            raise InputError(f"{where}: unknown joint {key!r}; expected one of {', '.join(JOINT_NAMES)}")
        if value is None:  # explicitly untracked
            continue
        try:
            xyz = np.array([float(c) for c in value], dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"{where}: joint {key!r} must be [x, y, z] numbers") from None
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise InputError(f"{where}: joint {key!r} must be 3 finite numbers")
        joints[name] = xyz * _FRAME_TO_CAM[frame]
    conf_raw = obj.get("confidence", {}) or {}
    if not isinstance(conf_raw, dict):
        raise InputError(f"{where}: field 'confidence' must be an object of name -> 0..1")
    confidence = {}
    for key, value in conf_raw.items():
        try:
            confidence[_ALIASES.get(key, key)] = float(value)
        except (TypeError, ValueError):
            raise InputError(f"{where}: confidence of {key!r} must be a number") from None
    index = obj.get("frame_index", -1)
    if not isinstance(index, int):
        raise InputError(f"{where}: field 'frame_index' must be an integer")
    return Skeleton(t_s, index, joints, confidence, str(obj.get("source", "")))


def iter_joints_jsonl(path: str | Path) -> Iterator[Skeleton]:
    """Read a per-frame joints file (format: docs/skeleton.md), one Skeleton per non-empty line.

    Raises InputError naming the file and line for the first bad line, and when timestamps go
    backwards (a skeleton file out of order would silently break static-pose timing).
    """
    path = Path(path)
    try:
        handle = path.open("r", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read joints file ({exc.strerror})") from None
    last_t = -math.inf
    with handle:
        for number, line in enumerate(handle, start=1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            where = f"{path}:{number}"
            try:
                obj = json.loads(line)
            except json.JSONDecodeError as exc:
                raise InputError(f"{where}: not valid JSON ({exc.msg} at column {exc.colno})") from None
            skeleton = _parse_line(obj, where)
            if skeleton.t_s < last_t:
                raise InputError(f"{where}: t_s {skeleton.t_s} is earlier than the previous line's {last_t}; sort the file by time")
            last_t = skeleton.t_s
            yield skeleton


def read_joints_jsonl(path: str | Path) -> list[Skeleton]:
    return list(iter_joints_jsonl(path))
