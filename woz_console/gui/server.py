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
from woz_console.gui.feed_flow import (FeedSocket, FlowConfig, FlowWindow, agent_html, feed_canvas_html,
                                       frame_message, new_token, now_s)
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
    # The point cloud is redrawn with the model on each new static pose (issue 4: "updated when a
    # static pose is found"), not live: every 3D update makes the page re-render the scene, and in
    # a GPU-less browser those renders hold up the feed images (live console at load 16: a 1 Hz
    # cloud took the page from ~330 ms to ~2.3 s per frame). A number = also refresh every N s.
    points_every_s: float | None = None
    flow: FlowConfig = FlowConfig()  # per-client feed flow control (gui.feed_flow)
    # viser's default lights cast shadows: an extra shadow-map pass per 3D render, which in a
    # GPU-less browser is time the feed images wait for. Nothing here receives a shadow anyway.
    shadows: bool = False
    # viser's default image-based lighting (its "city" HDRI). In a GPU-less browser its set-up
    # held the page ~20 s and its per-pixel cost halved the feed (A/B at load 13-16: 22-25 fps,
    # p90 91-114 ms without; 9-18 fps, p90 120-407 ms with). A hemisphere light fills instead.
    environment_map: bool = False


COLOUR_LABEL = "Colour + body parts"
DEPTH_LABEL = "Depth (near = red, person outlined)"


@dataclass
class _FeedClient:
    """One browser's feed canvases, flow window and, only while it is fed without its page agent,
    viser image elements (guarded by ConsoleGui._lock)."""

    client: Any
    canvases: tuple[Any, ...]
    color: Any
    depth: Any
    token: str
    flow: FlowWindow
    last_index: int | None = None
    last_color: bytes | None = None
    last_depth: bytes | None = None
    agent_conns: int = 0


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
        self._points_pose_id: int | None = None
        self._t_info = 0.0
        self._push_times: list[float] = []
        self._feeds: dict[int, _FeedClient] = {}
        self._feed_by_token: dict[str, _FeedClient] = {}
        self._encoded: tuple[int, int, bytes, bytes] | None = None  # (frame index, result index, colour, depth)
        self.on_ack: Callable[[], None] | None = None  # the composition root's "push now" wake-up
        self._ack_server: FeedSocket | None = None
        if config.flow.enabled:
            try:
                self._ack_server = FeedSocket(config.host, self._on_ack, self._on_agent_gone)
            except OSError as exc:  # viser's image elements without flow control rather than no console
                log.error("feed socket could not open (%s): feeds without flow control", exc)

        self.server = viser.ViserServer(host=config.host, port=config.port, verbose=False)
        self.port = self.server.get_port()
        gui = self.server.gui
        gui.configure_theme(dark_mode=True, control_width="large", show_share_button=False,
                            brand_color=(54, 79, 199))
        gui.set_panel_label("woz-console")

        # Left: the live feeds and status, in a docked panel.
        self._feed_panel = gui.add_panel()
        self._blank = feeds_mod.colorize_depth(_blank_depth(), config.feed)
        self._live_tab = self._feed_panel.add_tab("Live", viser.Icon.VIDEO)
        with self._live_tab:
            # The two feeds are per client (added on connect, orders 1 and 3): each browser gets
            # frames over the feed socket at the pace it draws them (gui.feed_flow).
            self._feed_info = gui.add_html(_feed_info_html(None, None, 0.0), order=2)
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
        self.server.scene.configure_default_lights(True, cast_shadow=config.shadows)
        if not config.environment_map:
            self.server.scene.configure_environment_map(None)
            self.server.scene.add_light_hemisphere("/lights/fill", sky_color=(255, 255, 255),
                                                  ground_color=(110, 110, 120), intensity=1.2)
        self.person = PersonScene(self.server.scene, config.scene)
        self.robot = RobotScene(self.server.scene)

        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(self._on_disconnect)

    # --- clients and roles ---
    def _on_connect(self, client: viser.ClientHandle) -> None:
        wants_observer = websocket_path(self.server, client) == OBSERVER_WS_PATH
        if self._config.send_buffer_bytes:
            limit_send_buffer(self.server, client, self._config.send_buffer_bytes)
        self._add_feeds(client)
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
            feed = self._feeds.pop(client.client_id, None)
            if feed is not None:
                self._feed_by_token.pop(feed.token, None)

    # --- per-client feeds and their flow control ---
    def _add_feeds(self, client: viser.ClientHandle) -> None:
        cfg = self._config
        token = new_token()
        canvases: tuple[Any, ...] = ()
        with self._live_tab:  # client elements inside the shared tab (viser allows that nesting)
            if self._ack_server is not None:
                canvases = (client.gui.add_html(feed_canvas_html(token, "colour", COLOUR_LABEL), order=1),
                            client.gui.add_html(feed_canvas_html(token, "depth", DEPTH_LABEL), order=3))
                client.gui.add_html(agent_html(token, self._ack_server.port), order=99)
        flow = FlowWindow(cfg.flow if self._ack_server is not None else FlowConfig(enabled=False),
                          t_connect_s=now_s())
        feed = _FeedClient(client=client, canvases=canvases, color=None, depth=None, token=token, flow=flow)
        with self._lock:
            self._feeds[client.client_id] = feed
            self._feed_by_token[token] = feed
        self._wake()

    def _viser_images(self, feed: _FeedClient, on: bool) -> None:
        """Feed a page whose agent is not there through viser's own image elements (added on
        first need, removed once its agent connects), as viser itself would."""
        if on and feed.color is None:
            q = self._config.feed.jpeg_quality
            with self._live_tab:
                feed.color = feed.client.gui.add_image(self._blank, label=COLOUR_LABEL, format="jpeg",
                                                       jpeg_quality=q, order=1.5)
                feed.depth = feed.client.gui.add_image(self._blank, label=DEPTH_LABEL, format="jpeg",
                                                       jpeg_quality=q, order=3.5)
            for h in feed.canvases:
                h.visible = False
            feed.last_color = feed.last_depth = None
        elif not on and feed.color is not None:
            feed.color.remove()
            feed.depth.remove()
            feed.color = feed.depth = None
            for h in feed.canvases:
                h.visible = True
            feed.last_color = feed.last_depth = None

    def _on_ack(self, token: str, count: int, hello: bool) -> None:
        with self._lock:
            feed = self._feed_by_token.get(token)
            if feed is None:
                return
            if hello:
                log.info("feed agent of client %d connected (count %d)", feed.client.client_id, count)
                feed.agent_conns += 1
                feed.flow.agent_hello()
            feed.flow.acked(count, now_s())
        self._wake()

    def _on_agent_gone(self, token: str) -> None:
        with self._lock:
            feed = self._feed_by_token.get(token)
            if feed is None:
                return
            feed.agent_conns -= 1
            if feed.agent_conns <= 0:
                feed.agent_conns = 0
                feed.flow.agent_gone(now_s())

    def _wake(self) -> None:
        cb = self.on_ack
        if cb is not None:
            cb()

    def feed_stats(self) -> dict[int, dict[str, Any]]:
        """Per client: flow mode, frames sent / acknowledged / written off, in flight, delivery (ms)."""
        now = now_s()
        with self._lock:
            return {cid: {"mode": f.flow.mode(now), "sent": f.flow.frames_sent, "acked": f.flow.frames_acked,
                          "written_off": f.flow.frames_written_off, "in_flight": f.flow.in_flight,
                          "delivery_ms_median": f.flow.delivery_ms_median()}
                    for cid, f in self._feeds.items()}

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
    def _encode(self, view: ConsoleView) -> tuple[int, bytes, bytes]:
        """The newest source frame with the newest analysis drawn on it, as two JPEGs (once per frame)."""
        frame, result = view.frame, view.result
        assert frame is not None
        r_index = result.index if result is not None else -1
        if self._encoded is not None and self._encoded[:2] == (frame.index, r_index):
            return self._encoded[0], self._encoded[2], self._encoded[3]
        boxes = result.parts.boxes if (result is not None and result.parts is not None) else None
        color = feeds_mod.draw_part_boxes(frame.rgb, boxes, self._config.feed)
        skeleton = view.skeleton
        if skeleton is not None and getattr(skeleton, "enabled", False) and skeleton.latest is not None:
            from woz_console.skeleton.overlay import draw_skeleton
            color = draw_skeleton(color, skeleton.latest, frame.intrinsics)
        if result is not None:
            age_ms = None
            if view.result_wall_s is not None and view.frame_wall_s is not None:
                age_ms = max(0.0, view.frame_wall_s - view.result_wall_s) * 1000.0
            color = feeds_mod.draw_analysis_age(color, result.index, frame.index - result.index, age_ms)
        if self._config.stamp_frames:
            color = feeds_mod.stamp_index(color, frame.index)
        # The person outline comes from the analysed frame; it is drawn on the newest depth only
        # when the sizes agree (they always do for one source).
        fg = result.foreground.mask if (result is not None and result.foreground.found) else None
        if fg is not None and fg.shape != frame.depth_m.shape:
            fg = None
        depth_bgr = feeds_mod.colorize_depth_bgr(frame.depth_m, self._config.feed, fg)
        q = self._config.feed.jpeg_quality
        self._encoded = (frame.index, r_index, feeds_mod.encode_jpeg(color, q), feeds_mod.encode_jpeg_bgr(depth_bgr, q))
        return self._encoded[0], self._encoded[2], self._encoded[3]

    def push_frame(self, view: ConsoleView) -> bool:
        """Send the newest frame to every client that can take it now. True if any client got it.

        A client whose page has not drawn the previous frames yet is skipped, not queued: the
        next call sends it the then-newest frame (gui.feed_flow). Frames go over the feed socket
        to the page's canvases; a page whose agent never connected gets viser image elements."""
        frame, result = view.frame, view.result
        if frame is None:
            return False
        now = now_s()
        with self._lock:
            ready = [f for f in self._feeds.values() if f.last_index != frame.index and f.flow.can_send(now)]
        if not ready:
            return False
        index, color_jpeg, depth_jpeg = self._encode(view)
        sent_any = False
        for feed in ready:
            mode = feed.flow.mode(now)
            if mode == "starting":  # its page agent has not connected yet: nowhere to draw
                continue
            try:
                self._viser_images(feed, on=mode == "unthrottled")
                new_color = color_jpeg if color_jpeg != feed.last_color else None
                new_depth = depth_jpeg if depth_jpeg != feed.last_depth else None
                if feed.color is not None:
                    with feed.client.atomic():  # colour and depth of one frame arrive together
                        if new_color is not None:
                            _set_jpeg(feed.color, new_color)
                        if new_depth is not None:
                            _set_jpeg(feed.depth, new_depth)
                    feed.client.flush()  # no 1/60 s window wait
                    n_images = int(new_color is not None) + int(new_depth is not None)
                else:
                    # One message per frame, one acknowledgement per frame drawn.
                    if not self._ack_server.send(feed.token, frame_message(index, new_color, new_depth)):  # type: ignore[union-attr]
                        continue
                    n_images = 1
            except Exception:  # noqa: BLE001 - a client that just closed
                log.debug("feed push to client %d failed", feed.client.client_id, exc_info=True)
                continue
            with self._lock:
                feed.last_index, feed.last_color, feed.last_depth = index, color_jpeg, depth_jpeg
                feed.flow.sent(now, n_images)
            sent_any = True
        if not sent_any:
            return False
        wall = time.time()
        self._push_times.append(wall)
        if len(self._push_times) > 60:
            del self._push_times[:-60]
        age_ms = (wall - view.frame_wall_s) * 1000.0 if view.frame_wall_s else None
        fps = ((len(self._push_times) - 1) / (self._push_times[-1] - self._push_times[0])
               if len(self._push_times) > 1 and self._push_times[-1] > self._push_times[0] else 0.0)
        # The frame line goes out at ~5 Hz: one message per frame more would cost the browser as much as a feed.
        if wall - self._t_info >= 0.2:
            self._t_info = wall
            self._feed_info.content = _feed_info_html(frame.index, age_ms, fps, t_s=frame.t_s,
                                                      analysis=_analysis_line(view), flow=self._flow_line(now))
        if result is not None and len(result.points_cam_m):
            pose_id = result.static_pose.pose_id if result.static_pose is not None else None
            every = self._config.points_every_s
            new_pose = pose_id is not None and pose_id != self._points_pose_id
            if new_pose or (every is not None and wall - self._t_points >= every):
                self._t_points = wall
                self._points_pose_id = pose_id if pose_id is not None else self._points_pose_id
                self.person.set_points(result.points_cam_m, result.points_part)
        return True

    def _flow_line(self, now: float) -> str:
        with self._lock:
            feeds = list(self._feeds.values())
            modes = [f.flow.mode(now) for f in feeds]
            delivery = [d for d in (f.flow.delivery_ms_median() for f in feeds) if d is not None]
        if not feeds:
            return ""
        if "unthrottled" in modes:
            return "no flow control for a page (its agent did not connect)"
        if delivery:
            return f"to the page in {max(delivery):.0f} ms"
        return ""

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
        if self._ack_server is not None:
            self._ack_server.stop()
        device = getattr(self, "_device", None)
        if device is not None and hasattr(device, "close"):
            device.close()
        self.server.stop()


def _blank_depth():
    import numpy as np
    return np.zeros((480, 640), np.float32)


def _set_jpeg(handle: Any, data: bytes) -> None:
    """Give a viser image element already-encoded JPEG bytes (its ``_data`` prop, viser 1.1.1):
    one encode per frame however many clients watch."""
    handle._data = data  # noqa: SLF001 - pinned viser prop (GuiImageProps._data)


def _analysis_line(view: ConsoleView) -> str:
    """Which frame the boxes come from: the analysis may be behind the shown frame."""
    if not view.pipeline_available:
        return ""
    if view.result is None or view.frame is None:
        return "analysis: waiting"
    behind = view.frame.index - view.result.index
    age = ""
    if view.result_wall_s is not None and view.frame_wall_s is not None:
        age = f", {max(0.0, view.frame_wall_s - view.result_wall_s) * 1000.0:.0f} ms"
    skipped = f" · skipped {view.frames_skipped}" if view.frames_skipped else ""
    return (f"boxes from #{view.result.index} ({behind} frame{'s' if behind != 1 else ''} behind{age})"
            f" · analysis {view.analysis_fps:.1f} fps{skipped}")


def _feed_info_html(index: int | None, age_ms: float | None, fps: float, *, t_s: float | None = None,
                    analysis: str = "", flow: str = "") -> str:
    if index is None:
        return "<div style='font-size:12px;color:#868e96;padding:0 10px' data-testid='feed-info'>waiting for frames…</div>"
    age = f"{age_ms:.0f} ms" if age_ms is not None else "?"
    color = "#e03131" if (age_ms or 0) > 1000 else "#868e96"
    second = " · ".join(x for x in (analysis, flow) if x)
    second_html = f"<br><span data-testid='analysis-info'>{second}</span>" if second else ""
    return (f"<div style='font-size:12px;color:{color};padding:0 10px' data-testid='feed-info'>frame #{index}"
            f" · t = {t_s:.2f} s · age {age} · display {fps:.1f} fps{second_html}</div>")
