"""The console's viser server: layout, per-client roles, and the per-frame push of feeds and panels."""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import viser

from woz_console.gui import feeds as feeds_mod
from woz_console.gui.accessibility_panel import AccessibilityPanel
from woz_console.gui.observer import (OBSERVER_WS_PATH, Roles, add_observer_banner, limit_send_buffer,
                                      websocket_path)
from woz_console.gui.operator_panel import Controller, OperatorConfig, OperatorPanel
from woz_console.gui.robot_scene import RobotScene
from woz_console.gui.scene3d import PersonScene, SceneConfig
from woz_console.gui.status_panel import NowPanel, StatusPanel
from woz_console.gui.view import ConsoleView, StageView
from woz_console.perception.types import StaticPose

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class GuiConfig:
    host: str = "127.0.0.1"  # viser's own default is 0.0.0.0 with no auth: sharing needs --host
    port: int = 8080
    feed: feeds_mod.FeedConfig = feeds_mod.FeedConfig()
    scene: SceneConfig = SceneConfig()
    operator: OperatorConfig = OperatorConfig()
    feed_panel_width_px: int = 520
    stamp_frames: bool = False  # paint the frame index into the colour feed (benchmark only)
    send_buffer_bytes: int = 256 * 1024  # ~3 feed frames in flight per client (0 = kernel default)
    points_every_s: float = 0.2  # the live point cloud is refreshed at 5 Hz (the model on static poses)


class ConsoleGui:
    """Owns the ViserServer. ``push(view)`` is called by the composition root's GUI thread."""

    def __init__(self, controller: Controller, stages: Sequence[StageView], *, config: GuiConfig = GuiConfig(),
                 stage_error: str = "", device_panel: Callable[..., Any] | None = None,
                 skeleton_available: bool = False) -> None:
        self._config = config
        self._controller = controller
        self._stages = tuple(stages)
        self._stage_error = stage_error
        self._roles = Roles()
        self._lock = threading.Lock()
        self._operator_panels: dict[int, OperatorPanel] = {}
        self._last_pose: StaticPose | None = None
        self._last_frame_index: int | None = None
        self._t_points = 0.0
        self._t_info = 0.0
        self._push_times: list[float] = []

        self.server = viser.ViserServer(host=config.host, port=config.port, verbose=False)
        self.port = self.server.get_port()
        gui = self.server.gui
        gui.configure_theme(dark_mode=True, control_width="large", show_share_button=False,
                            brand_color=(54, 79, 199))
        gui.set_panel_label("woz-console")

        # Left: the live feeds and status, in a docked panel.
        self._feed_panel = gui.add_panel()
        with self._feed_panel.add_tab("Live", viser.Icon.VIDEO):
            blank = feeds_mod.colorize_depth(_blank_depth(), config.feed)
            self._color = gui.add_image(blank, label="Colour + body parts", format="jpeg",
                                        jpeg_quality=config.feed.jpeg_quality, order=1)
            self._feed_info = gui.add_html(_feed_info_html(None, None, 0.0), order=2)
            self._depth = gui.add_image(blank, label="Depth (near = red, person outlined)", format="jpeg",
                                        jpeg_quality=config.feed.jpeg_quality, order=3)
            self._status = StatusPanel(gui, order=4)
            self._skeleton_box = None
            if skeleton_available:
                # Shared element; only the operator's ticks count (checked server-side, reverted otherwise).
                self._skeleton_box = gui.add_checkbox("Skeleton baseline (BlazePose)", False, order=2.5,
                                                      hint="Runs the skeleton comparison beside the paper's "
                                                           "pipeline (costs CPU)")
                self._skeleton_box.on_update(self._on_skeleton_toggle)
                self._skeleton_line = gui.add_html("", order=2.6)
        if device_panel is not None:
            with self._feed_panel.add_tab("Kinect", viser.Icon.DEVICE_COMPUTER_CAMERA):
                try:
                    self._device = device_panel(
                        gui, lambda client: client is not None and self._roles.is_operator(client.client_id))
                except Exception:  # noqa: BLE001 - the device panel is optional
                    log.exception("device panel failed")
        self._feed_panel.dock_left()
        self._feed_panel.set_width(config.feed_panel_width_px)

        # Right (main panel): shared "now" block and accessibility; operator controls per client.
        self._now = NowPanel(gui, order=-50)
        self._access = AccessibilityPanel(gui, order=-40)
        gui.main_panel.dock_right()

        # Initial view: from the side, the robot's face and the participant both in sight.
        self.server.initial_camera.position = (2.6, -1.6, 2.0)
        self.server.initial_camera.look_at = (0.0, 1.0, 1.0)
        self.person = PersonScene(self.server.scene, config.scene)
        self.robot = RobotScene(self.server.scene)

        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(self._on_disconnect)

    # --- clients and roles ---
    def _on_connect(self, client: viser.ClientHandle) -> None:
        wants_observer = websocket_path(self.server, client) == OBSERVER_WS_PATH
        if self._config.send_buffer_bytes:
            limit_send_buffer(self.server, client, self._config.send_buffer_bytes)
        role = self._roles.assign(client.client_id, wants_observer=wants_observer)
        log.info("client %d connected as %s", client.client_id, role)
        client.gui.set_panel_label("woz-console — operator" if role == "operator"
                                   else "woz-console — observer (read only)")
        if role == "operator":
            panel = OperatorPanel(client, self._controller, self._stages, is_operator=self._roles.is_operator,
                                  config=self._config.operator, stage_error=self._stage_error)
            with self._lock:
                self._operator_panels[client.client_id] = panel
        else:
            add_observer_banner(client)
        if self._stage_error:
            client.add_notification("Stage scripts could not be loaded", self._stage_error[:500], color="red",
                                    with_close_button=True)

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        self._roles.release(client.client_id)
        with self._lock:
            self._operator_panels.pop(client.client_id, None)

    def _set_box(self, value: bool) -> None:
        # A server-side set may fire on_update again: don't treat our own correction as a click.
        self._sk_setting = True
        try:
            self._skeleton_box.value = value
        finally:
            self._sk_setting = False

    def _on_skeleton_toggle(self, event: Any) -> None:
        if getattr(self, "_sk_setting", False) or event.client_id is None:
            return
        box = self._skeleton_box
        want = bool(box.value)
        if not self._roles.is_operator(event.client_id):
            if event.client is not None:
                event.client.add_notification("Read-only", "Only the operator switches the skeleton baseline.",
                                              color="yellow", auto_close_seconds=4.0)
            self._set_box(not want)
            return
        reason = self._controller.set_skeleton(want)  # type: ignore[attr-defined]
        if reason:
            self._set_box(False)
            if event.client is not None:
                event.client.add_notification("Skeleton baseline unavailable", reason[:300], color="orange",
                                              auto_close_seconds=8.0)

    def client_counts(self) -> tuple[int, int]:
        return self._roles.counts()

    def observer_url(self, host: str) -> str:
        return f"http://{host}:{self.port}/?websocket=ws://{host}:{self.port}{OBSERVER_WS_PATH}"

    def notify_all(self, title: str, body: str, *, color: str = "red") -> None:
        for client in self.server.get_clients().values():
            client.add_notification(title, body, color=color, auto_close_seconds=10.0)  # type: ignore[arg-type]

    # --- per-frame push ---
    def push_frame(self, view: ConsoleView) -> bool:
        """Push the newest frame's feeds (if new). Returns True if a frame was sent."""
        frame, result = view.frame, view.result
        if frame is None or frame.index == self._last_frame_index:
            return False
        self._last_frame_index = frame.index
        boxes = result.parts.boxes if (result is not None and result.parts is not None) else None
        color = feeds_mod.draw_part_boxes(frame.rgb, boxes, self._config.feed)
        skeleton = view.skeleton
        if skeleton is not None and getattr(skeleton, "enabled", False) and skeleton.latest is not None:
            from woz_console.skeleton.overlay import draw_skeleton
            color = draw_skeleton(color, skeleton.latest, frame.intrinsics)
        if self._config.stamp_frames:
            color = feeds_mod.stamp_index(color, frame.index)
        fg = result.foreground.mask if (result is not None and result.foreground.found) else None
        depth = feeds_mod.colorize_depth(frame.depth_m, self._config.feed, fg)
        # One atomic batch so colour and depth of the same frame arrive together.
        with self.server.atomic():
            self._color.image = color
            self._depth.image = depth
        now = time.time()
        self._push_times.append(now)
        if len(self._push_times) > 60:
            del self._push_times[:-60]
        age_ms = (now - view.frame_wall_s) * 1000.0 if view.frame_wall_s else None
        fps = ((len(self._push_times) - 1) / (self._push_times[-1] - self._push_times[0])
               if len(self._push_times) > 1 and self._push_times[-1] > self._push_times[0] else 0.0)
        # The frame line goes out at ~5 Hz: one message per frame more would cost the browser as much as a feed.
        if now - self._t_info >= 0.2:
            self._t_info = now
            self._feed_info.content = _feed_info_html(frame.index, age_ms, fps, t_s=frame.t_s)
        if result is not None and now - self._t_points >= self._config.points_every_s and len(result.points_cam_m):
            self._t_points = now
            self.person.set_points(result.points_cam_m, result.points_part)
        return True

    def push_robot(self, view: ConsoleView) -> None:
        """Animate the robot (called every GUI tick; redraws only when its pose time moved)."""
        self.robot.update(view.robot_pose, estop=view.runner.estop)

    def push_panels(self, view: ConsoleView) -> None:
        """Refresh the text panels (a few times a second)."""
        result = view.result
        if result is not None and result.static_pose is not None:
            self._last_pose = result.static_pose
        if self._last_pose is not None:
            self.person.set_model(self._last_pose.pose_id, self._last_pose.model.parts)
        n_clients, n_obs = self._roles.counts()
        if self._skeleton_box is not None:
            from woz_console.skeleton.overlay import skeleton_html
            line = skeleton_html(view.skeleton, self._last_pose)
            if line != getattr(self, "_skeleton_last", None):
                self._skeleton_last = line
                self._skeleton_line.content = f"<div style='padding:0 10px'>{line}</div>"
        self._now.update(view)
        self._access.update(view, self._last_pose)
        self._status.update(view, n_clients=n_clients, n_observers=n_obs)
        with self._lock:
            panels = list(self._operator_panels.values())
        for panel in panels:
            panel.update(view)

    def stop(self) -> None:
        device = getattr(self, "_device", None)
        if device is not None and hasattr(device, "close"):
            device.close()
        self.server.stop()


def _blank_depth():
    import numpy as np
    return np.zeros((480, 640), np.float32)


def _feed_info_html(index: int | None, age_ms: float | None, fps: float, *, t_s: float | None = None) -> str:
    if index is None:
        return "<div style='font-size:12px;color:#868e96;padding:0 10px' data-testid='feed-info'>waiting for frames…</div>"
    age = f"{age_ms:.0f} ms" if age_ms is not None else "?"
    color = "#e03131" if (age_ms or 0) > 1000 else "#868e96"
    return (f"<div style='font-size:12px;color:{color};padding:0 10px' data-testid='feed-info'>frame #{index}"
            f" · t = {t_s:.2f} s · age {age} · display {fps:.1f} fps</div>")
