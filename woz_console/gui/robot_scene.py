"""The simulated Brian in the 3D view, drawn from its pose (woz_console.robot.BrianPose): capsules, face, speech bubble."""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
import viser.transforms as vtf

from woz_console.gui.scene3d import ROBOT_PATH

BODY_COLOR = (196, 202, 214)
HEAD_COLOR = (232, 226, 216)
ESTOP_COLOR = (224, 49, 49)
FEATURE_COLOR = (35, 35, 45)

# Brian's frame "brian" (x forward to the participant, y his left, z up) placed in the view's world
# frame (robot at the camera, looking along +y): brian x -> world +y, brian y -> world -x.
R_WORLD_BRIAN = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
BRIAN_POSITION = (0.0, -0.35, 0.0)  # just behind the sensor, which sits on his chest


def _wxyz_z_to(direction: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (wxyz) rotating +z onto ``direction`` (viser cylinders have their height along z)."""
    d = direction / max(np.linalg.norm(direction), 1e-9)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return (1.0, 0.0, 0.0, 0.0) if d[2] > 0 else (0.0, 1.0, 0.0, 0.0)
    angle = np.arctan2(s, float(np.dot(z, d)))
    return tuple(vtf.SO3.exp(axis / s * angle).wxyz)  # type: ignore[return-value]


class RobotScene:
    """Draws a BrianPose; anything without ``segments`` (no robot) leaves the robot hidden."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self._scene = scene
        scene.add_frame(ROBOT_PATH, show_axes=False, position=BRIAN_POSITION,
                        wxyz=vtf.SO3.from_matrix(R_WORLD_BRIAN).wxyz)
        self._cyl: dict[str, Any] = {}
        self._joints: dict[str, Any] = {}
        self._head: Any = None
        self._face: dict[str, Any] = {}
        self._bubble = scene.add_label(f"{ROBOT_PATH}/bubble", " ", position=(0.0, 0.0, 1.9), font_screen_scale=1.3,
                                       visible=False)
        self._last_key: Any = None
        self._estop: bool | None = None

    def update(self, pose: Any, *, estop: bool) -> None:
        segments = getattr(pose, "segments", None)
        if not segments:
            return
        # Redraw only when the figure moved (by ~2 mm), not on every clock tick.
        key = (tuple((seg.name, tuple(np.round(np.asarray(seg.start_m, float) * 500).astype(int)),
                      tuple(np.round(np.asarray(seg.end_m, float) * 500).astype(int))) for seg in segments),
               tuple(np.round(np.asarray(pose.head_center_m, float) * 500).astype(int)),
               tuple(np.round(np.asarray(pose.R_brian_head, float).ravel() * 100).astype(int)),
               pose.face, bool(getattr(pose, "speaking", False)), getattr(pose, "speech_text", ""), estop)
        if key == self._last_key:
            return
        self._last_key = key
        color = ESTOP_COLOR if estop else BODY_COLOR
        recolor = estop != self._estop
        self._estop = estop
        for seg in segments:
            a, b = np.asarray(seg.start_m, float), np.asarray(seg.end_m, float)
            length = float(np.linalg.norm(b - a))
            mid = tuple((a + b) / 2.0)
            wxyz = _wxyz_z_to(b - a)
            h = self._cyl.get(seg.name)
            if h is None:
                self._cyl[seg.name] = self._scene.add_cylinder(
                    f"{ROBOT_PATH}/body/{seg.name}", radius=1.0, height=1.0, color=color,
                    scale=(seg.radius_m, seg.radius_m, max(length, 1e-3)), position=mid, wxyz=wxyz,
                    cast_shadow=False, receive_shadow=False)
                for end, p in (("a", a), ("b", b)):
                    self._joints[f"{seg.name}_{end}"] = self._scene.add_icosphere(
                        f"{ROBOT_PATH}/body/{seg.name}_{end}", radius=seg.radius_m, subdivisions=2, color=color,
                        position=tuple(p), cast_shadow=False, receive_shadow=False)
            else:
                h.position, h.wxyz = mid, wxyz
                h.scale = (seg.radius_m, seg.radius_m, max(length, 1e-3))
                self._joints[f"{seg.name}_a"].position = tuple(a)
                self._joints[f"{seg.name}_b"].position = tuple(b)
                if recolor:
                    h.color = color
                    self._joints[f"{seg.name}_a"].color = color
                    self._joints[f"{seg.name}_b"].color = color
        self._draw_head(pose)
        text = str(getattr(pose, "speech_text", "") or "")
        speaking = bool(getattr(pose, "speaking", False))
        bubble = f"“{text}”" if (text and speaking) else ""
        if bubble and self._bubble.text != bubble:
            self._bubble.text = bubble
        if self._bubble.visible != bool(bubble):
            self._bubble.visible = bool(bubble)

    def _draw_head(self, pose: Any) -> None:
        c = np.asarray(pose.head_center_m, float)
        r = float(pose.head_radius_m)
        R = np.asarray(pose.R_brian_head, float)  # head axes: x face normal, y left, z up
        if self._head is None:
            self._head = self._scene.add_icosphere(f"{ROBOT_PATH}/head", radius=r, subdivisions=3, color=HEAD_COLOR,
                                                   position=tuple(c), cast_shadow=False)
        else:
            self._head.position = tuple(c)
        face = pose.face

        def at(x: float, y: float, z: float) -> tuple[float, float, float]:
            return tuple(c + R @ np.array([x, y, z]))  # type: ignore[return-value]

        eye_r = 0.016 * (0.4 + 0.6 * float(face.eye_open))
        feats = {"eye_l": (at(0.93 * r, 0.04, 0.025), eye_r), "eye_r": (at(0.93 * r, -0.04, 0.025), eye_r)}
        # Mouth: five dots along a parabola, curve > 0 = smile (corners up); open widens the middle.
        for i, y in enumerate((-0.045, -0.022, 0.0, 0.022, 0.045)):
            z = -0.045 + float(face.mouth_curve) * 0.02 * (y / 0.045) ** 2 - float(face.mouth_open) * 0.012 * (i == 2)
            feats[f"mouth{i}"] = (at(0.95 * r, y, z), 0.008 + 0.01 * float(face.mouth_open) * (i == 2))
        # Brows: inner ends raised by brow_tilt (sad/worried), both by brow_raise.
        tilt = np.deg2rad(float(face.brow_tilt_deg))
        for side, sgn in (("l", 1.0), ("r", -1.0)):
            for j, y in enumerate((0.02, 0.04, 0.06)):
                z = 0.06 + 0.015 * float(face.brow_raise) + (0.06 - y) * np.tan(tilt) * 0.5
                feats[f"brow_{side}{j}"] = (at(0.9 * r, sgn * y, z), 0.006)
        for name, (p, rad) in feats.items():
            h = self._face.get(name)
            if h is None:
                self._face[name] = self._scene.add_icosphere(f"{ROBOT_PATH}/face/{name}", radius=1.0, scale=rad,
                                                             subdivisions=1, color=FEATURE_COLOR, position=p,
                                                             cast_shadow=False, receive_shadow=False)
            else:
                h.position = p
                h.scale = rad
