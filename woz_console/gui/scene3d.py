"""The 3D view: the person's point cloud and 7-ellipsoid model in the camera frame, and the robot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import viser
import viser.transforms as vtf

from kinect_io.body import MODEL_PARTS, PART_COLORS_RGB, PartLabel

# World frame of the 3D view: z up, the robot (= the camera) at the origin looking along +y.
# R_world_cam maps the camera's (x right, y down, z forward) axes into it.
R_WORLD_CAM = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

# Scene paths (documented in docs/conventions.md, "Console scene paths").
CAM_PATH = "/camera"
POINTS_PATH = "/camera/person/points"
MODEL_PATH = "/camera/person/model"
ROBOT_PATH = "/robot"

_LABEL_COLORS = np.zeros((256, 3), np.uint8)
_LABEL_COLORS[:] = (170, 170, 170)
for _name, _label in (("head", PartLabel.HEAD), ("upper_trunk", PartLabel.UPPER_TRUNK),
                      ("lower_trunk", PartLabel.LOWER_TRUNK), ("left_upper_arm", PartLabel.LEFT_UPPER_ARM),
                      ("right_upper_arm", PartLabel.RIGHT_UPPER_ARM), ("left_lower_arm", PartLabel.LEFT_LOWER_ARM),
                      ("right_lower_arm", PartLabel.RIGHT_LOWER_ARM)):
    _LABEL_COLORS[int(_label)] = PART_COLORS_RGB[_name]


@dataclass(frozen=True)
class SceneConfig:
    """Look of the 3D view. Estimated (occluded) parts: pale and see-through, as wireframes."""

    camera_height_m: float = 1.2  # the robot's sensor height (issue #2: camera ~1.1-1.3 m high)
    max_points: int = 6000  # the browser redraws the cloud every frame it changes
    point_size_m: float = 0.012
    fitted_opacity: float = 0.85
    estimated_opacity: float = 0.35
    # The floor: a 0.5 m grid of plain line segments, 8 m x 8 m in front of the robot. Not viser's
    # add_grid: that is a shader over the whole floor plane, and in a GPU-less browser every
    # re-render of the 3D view (at least viser's 1 s heartbeat) paid for each floor pixel: about a
    # third of a ~130 ms software render that holds the page's main thread (and the feed) up.
    floor_size_m: float = 8.0
    floor_cell_m: float = 0.5
    floor_centre_y_m: float = 2.0
    floor_color: tuple[int, int, int] = (150, 150, 150)
    floor_line_px: float = 1.0


def floor_grid_segments(config: SceneConfig = SceneConfig()) -> np.ndarray:
    """(N, 2, 3) world-frame segments of the floor grid (z = 0), centred floor_centre_y_m in front."""
    half = config.floor_size_m / 2.0
    ticks = np.arange(-half, half + 1e-9, config.floor_cell_m)
    y0, y1 = config.floor_centre_y_m - half, config.floor_centre_y_m + half
    along_y = [((x, y0, 0.0), (x, y1, 0.0)) for x in ticks]
    along_x = [((-half, config.floor_centre_y_m + t, 0.0), (half, config.floor_centre_y_m + t, 0.0)) for t in ticks]
    return np.array(along_y + along_x, dtype=np.float32)


def _wxyz(R: np.ndarray) -> np.ndarray:
    """Rotation matrix -> viser quaternion (w, x, y, z). rerun wants xyzw; viser wxyz."""
    return vtf.SO3.from_matrix(np.asarray(R, dtype=np.float64)).wxyz


def _pale(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    return tuple(int(0.45 * c + 0.55 * 220) for c in rgb)  # type: ignore[return-value]


class PersonScene:
    """Point cloud + ellipsoids of the person, under a frame placed at the camera."""

    def __init__(self, scene: viser.SceneApi, config: SceneConfig = SceneConfig()) -> None:
        self._scene = scene
        self._config = config
        scene.set_up_direction("+z")
        self._floor = scene.add_line_segments("/floor", floor_grid_segments(config), config.floor_color,
                                              thickness=config.floor_line_px, thickness_units="screen")
        self._cam = scene.add_frame(CAM_PATH, show_axes=False, wxyz=_wxyz(R_WORLD_CAM),
                                    position=(0.0, 0.0, config.camera_height_m))
        self._points: Any = None
        self._ellipsoids: dict[str, Any] = {}
        self._model_key: int | None = None

    def set_points(self, points_cam_m: np.ndarray, points_part: np.ndarray) -> None:
        """Replace the cloud with (N, 3) camera-frame metres, coloured by part label."""
        pts = np.asarray(points_cam_m, dtype=np.float32).reshape(-1, 3)
        labels = np.asarray(points_part, dtype=np.uint8).reshape(-1)
        if pts.shape[0] > self._config.max_points:
            keep = np.linspace(0, pts.shape[0] - 1, self._config.max_points).astype(np.int64)
            pts, labels = pts[keep], labels[keep]
        colors = _LABEL_COLORS[labels] if labels.shape[0] == pts.shape[0] else np.full((pts.shape[0], 3), 170, np.uint8)
        if self._points is None:
            self._points = self._scene.add_point_cloud(POINTS_PATH, points=pts, colors=colors,
                                                       point_size=self._config.point_size_m,
                                                       point_shape="circle")
        else:
            self._points.points = pts
            self._points.colors = colors

    def set_model(self, model_key: int, parts: Mapping[str, Any]) -> None:
        """Draw the ellipsoid model of static pose ``model_key`` (redrawn only when it changes).

        ``parts``: part name -> kinect_io.body.Ellipsoid (camera frame; ``estimated`` marks
        occluded parts, drawn pale, translucent and as wireframes).
        """
        if model_key == self._model_key:
            return
        self._model_key = model_key
        for name in MODEL_PARTS:
            ell = parts.get(name)
            handle = self._ellipsoids.pop(name, None)
            if handle is not None:
                handle.remove()
            if ell is None:
                continue
            color = PART_COLORS_RGB[name]
            self._ellipsoids[name] = self._scene.add_icosphere(
                f"{MODEL_PATH}/{name}", radius=1.0, subdivisions=2,
                scale=tuple(float(max(r, 1e-3)) for r in ell.radii_m),
                wxyz=_wxyz(ell.R), position=tuple(float(c) for c in ell.center_m),
                color=_pale(color) if ell.estimated else color,
                opacity=self._config.estimated_opacity if ell.estimated else self._config.fitted_opacity,
                wireframe=bool(ell.estimated), cast_shadow=False, receive_shadow=False)

    def clear_model(self) -> None:
        self._model_key = None
        for handle in self._ellipsoids.values():
            handle.remove()
        self._ellipsoids.clear()
