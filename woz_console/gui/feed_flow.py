"""Feed delivery: JPEG frames over the console's own feed socket into canvases, flow-controlled by the page's acknowledgements.

Why flow control: viser sends a client every update it is given, and its web client applies
them in order on the page's main thread. When that thread is slower than the feed (software
WebGL, a loaded machine), the frames queue inside the browser — the socket never fills, so no
server-side check can see it — and the displayed frame falls seconds behind (scripts/bench.py
--only console measured a median of 19.6 s at load average 10). The cure is end-to-end flow
control:

- A small page agent (AGENT_JS, run once per page from the client's own HTML element, see
  agent_html) opens the feed socket (FeedSocket, a plain WebSocket on the console's host,
  ephemeral port), names its client by a token only that client's page was given, receives
  each frame as one binary message (frame_message: colour and depth JPEGs), decodes it off
  the main thread (createImageBitmap) into the client's two canvases (feed_canvas_html), and
  sends back the running count of frames done.
- Per client, FlowWindow lets at most ``max_in_flight`` frames be sent but not yet drawn. A
  frame the page cannot take yet is not queued anywhere: the next push sends the then-newest
  frame. So a slow page shows fewer frames, never older ones.
- A frame whose drawing is never reported is written off after ``ack_timeout_s`` (a safety net).
- A page whose agent never connects (say a future viser sanitises HTML) is fed through viser's
  own image elements without flow control after ``agent_grace_s`` — viser's own behaviour —
  and the feed line says so.

Why a socket and canvases rather than viser's image elements: in headless Chromium on this
2-core machine, a 640x480 JPEG pair shown as <img> elements (viser's way: a Blob, an object
URL, an image load through the browser process per image) cost ~23 ms of Chromium CPU per
frame; the same pair decoded by createImageBitmap into canvases ~15 ms (a bare page, 30 fps,
load ~12; the console's own figures are in scripts/bench.py --only console). And viser 1.1.1
offers no client-to-server message a page can send per frame: GUI updates from the page go
through a 50 ms throttle that keeps only the newest message (client/src/WebsocketUtils.ts).
"""

from __future__ import annotations

import html
import logging
import secrets
import struct
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FlowConfig:
    """Flow-control settings (measured with scripts/bench.py --only console)."""

    enabled: bool = True
    # Two frames in flight keep 30 fps when one round trip (push, decode, draw, ack) takes up to
    # ~66 ms, while bounding what can wait in the page to two frames.
    max_in_flight: int = 2
    # Only a safety net: a frame the page never reports drawn is written off after this. A
    # closed Live tab needs none: the agent acknowledges a frame that has no canvas to go to
    # without decoding it. A short timeout is harmful: the written-off frames are not lost but
    # queued in a busy page, shown late.
    ack_timeout_s: float = 5.0
    agent_grace_s: float = 30.0  # a page loads in 20 s on a loaded 2-core machine


class FlowWindow:
    """One client's unacknowledged frames. Not thread-safe: the caller holds a lock.

    ``sent(now, n_images)`` records a frame the page will count ``n_images`` times when done
    (the feed socket: 1 per frame message); ``acked(count, now)`` takes the page's running
    count. Extra counts only empty the window.
    """

    def __init__(self, config: FlowConfig = FlowConfig(), *, t_connect_s: float) -> None:
        self.config = config
        self.t_connect_s = t_connect_s
        self.agent_connected = False
        self.agent_ever = False
        self._t_waiting_since_s = t_connect_s
        self._outstanding: deque[list[float]] = deque()  # [t_sent_s, images still to load]
        self._last_count = 0
        self.frames_sent = 0
        self.frames_acked = 0
        self.frames_written_off = 0
        self.t_last_ack_s: float | None = None
        self.delivery_s: deque[float] = deque(maxlen=60)  # push -> page loaded, per frame

    @property
    def in_flight(self) -> int:
        return len(self._outstanding)

    def mode(self, now_s: float) -> str:
        """"flow" (acknowledged), "starting" (agent not connected yet, or reconnecting) or "unthrottled"."""
        if not self.config.enabled:
            return "unthrottled"
        if self.agent_connected:
            return "flow"
        # Not (yet, or no longer) connected: wait for it a while, then feed like viser would.
        if now_s - self._t_waiting_since_s < self.config.agent_grace_s:
            return "starting"
        return "unthrottled"

    def _expire(self, now_s: float) -> None:
        while self._outstanding and now_s - self._outstanding[0][0] > self.config.ack_timeout_s:
            self._outstanding.popleft()
            self.frames_written_off += 1

    def can_send(self, now_s: float) -> bool:
        mode = self.mode(now_s)
        if mode == "unthrottled":
            return True
        if mode == "starting":
            # One frame until the agent connects: a page that is still loading (20 s on a loaded
            # machine) would otherwise collect every frame sent meanwhile and show them late.
            return not self._outstanding
        self._expire(now_s)
        return len(self._outstanding) < self.config.max_in_flight

    def sent(self, now_s: float, n_images: int) -> None:
        self.frames_sent += 1
        if n_images > 0 and self.mode(now_s) != "unthrottled":
            self._outstanding.append([now_s, float(n_images)])

    def acked(self, count: int, now_s: float) -> None:
        delta = count - self._last_count
        self._last_count = count
        if delta <= 0:
            return
        self.t_last_ack_s = now_s
        while delta > 0 and self._outstanding:
            head = self._outstanding[0]
            take = min(delta, head[1])
            head[1] -= take
            delta -= take
            if head[1] <= 0:
                self._outstanding.popleft()
                self.frames_acked += 1
                self.delivery_s.append(now_s - head[0])

    def agent_hello(self) -> None:
        """The page agent (re)connected; its count starts again at 0."""
        self.agent_connected = True
        self.agent_ever = True
        self._last_count = 0
        self._outstanding.clear()

    def agent_gone(self, now_s: float) -> None:
        self.agent_connected = False
        self._t_waiting_since_s = now_s
        self._outstanding.clear()

    def delivery_ms_median(self) -> float | None:
        if not self.delivery_s:
            return None
        values = sorted(self.delivery_s)
        return 1000.0 * values[len(values) // 2]


class FeedSocket:
    """The feed socket: a WebSocket server on ``host`` (ephemeral port). Page agents send
    "<token> <count>" lines (``on_ack(token, count, hello)`` runs on the connection's thread;
    ``on_gone(token)`` when the page's socket closes); ``send(token, data)`` sends a binary
    message to the page that announced ``token`` (one sending thread at a time)."""

    def __init__(self, host: str, on_ack: Callable[[str, int, bool], None],
                 on_gone: Callable[[str], None]) -> None:
        from websockets.sync.server import serve  # viser's own dependency

        self._on_ack, self._on_gone = on_ack, on_gone
        self._conns: dict[str, object] = {}  # token -> the page's connection
        self._lock = threading.Lock()
        self._server = serve(self._handle, host, 0, compression=None, max_size=256)
        self.port = int(self._server.socket.getsockname()[1])
        self._thread = threading.Thread(target=self._server.serve_forever, name="feed-socket", daemon=True)
        self._thread.start()

    def _handle(self, ws) -> None:  # noqa: ANN001 - websockets.sync.server.ServerConnection
        tokens: set[str] = set()
        try:
            for message in ws:
                token, _, count = str(message).partition(" ")
                try:
                    n = int(count)
                except ValueError:
                    continue
                hello = token not in tokens
                if hello:
                    tokens.add(token)
                    with self._lock:
                        self._conns[token] = ws
                self._on_ack(token, n, hello)
        except Exception:  # noqa: BLE001 - a page closing mid-message is normal
            log.debug("feed socket connection ended", exc_info=True)
        finally:
            with self._lock:
                for token in tokens:
                    if self._conns.get(token) is ws:
                        del self._conns[token]
            for token in tokens:
                self._on_gone(token)

    def send(self, token: str, data: bytes) -> bool:
        """Send ``data`` to the page of ``token``; False if it has no open connection."""
        with self._lock:
            ws = self._conns.get(token)
        if ws is None:
            return False
        try:
            ws.send(data)  # type: ignore[attr-defined]
        except Exception:  # noqa: BLE001 - the page just closed; on_gone follows
            log.debug("feed send failed", exc_info=True)
            return False
        return True

    def stop(self) -> None:
        self._server.shutdown()
        self._thread.join(timeout=3.0)


# One frame on the feed socket: a little-endian header (frame index, colour bytes, depth bytes)
# and the two JPEGs; an image that did not change since the last frame sent is left out (0 bytes).
FRAME_HEADER = struct.Struct("<III")


def frame_message(index: int, colour_jpeg: bytes | None, depth_jpeg: bytes | None) -> bytes:
    c, d = colour_jpeg or b"", depth_jpeg or b""
    return b"".join((FRAME_HEADER.pack(index & 0xFFFFFFFF, len(c), len(d)), c, d))


def new_token() -> str:
    return secrets.token_hex(8)


# The page agent. Runs in the page (from agent_html's <img onerror>) with `el` = that <img>.
# Idempotent: a viser reconnect re-creates the element with a new token; the agent restarts
# its count and opens a new feed socket. Each frame message is decoded off the main thread
# (createImageBitmap) and drawn into this client's canvases (looked up per frame: a hidden Live
# tab unmounts them, and a frame for no canvas is acknowledged without decoding). Frames that
# finish decoding out of order are not drawn over newer ones. After drawing, a 'woz-feed-drawn'
# event (detail: frame index, colour canvas) lets a test or benchmark read what is on screen.
AGENT_JS = r"""
const a = window.__wozFeedAgent || (window.__wozFeedAgent = {count: 0, ws: null, drawn: {colour: 0, depth: 0}});
a.token = el.dataset.token; a.port = el.dataset.port; a.count = 0; a.last = {colour: -1, depth: -1};
const send = () => { if (a.ws && a.ws.readyState === 1) a.ws.send(a.token + ' ' + a.count); };
const canvasOf = (kind) => document.querySelector('canvas[data-woz-feed="' + kind + '"][data-token="' + a.token + '"]');
const draw = async (kind, index, bytes) => {
  const cv = canvasOf(kind);
  if (!cv || !bytes.byteLength) return null;
  const bm = await createImageBitmap(new Blob([bytes], {type: 'image/jpeg'}));
  try {
    if (index < a.last[kind]) return null;
    a.last[kind] = index;
    if (cv.width !== bm.width || cv.height !== bm.height) { cv.width = bm.width; cv.height = bm.height; }
    cv.getContext('2d').drawImage(bm, 0, 0);
    a.drawn[kind]++;
    return cv;
  } finally { bm.close(); }
};
const onFrame = async (buf) => {
  const h = new DataView(buf, 0, 12);
  const index = h.getUint32(0, true), nc = h.getUint32(4, true), nd = h.getUint32(8, true);
  try {
    const [colour] = await Promise.all([draw('colour', index, new Uint8Array(buf, 12, nc)),
                                        draw('depth', index, new Uint8Array(buf, 12 + nc, nd))]);
    if (colour) document.dispatchEvent(new CustomEvent('woz-feed-drawn', {detail: {index: index, canvas: colour}}));
  } catch (err) { console.warn('woz feed frame not drawn', err); }
  a.count++;
  send();
};
const open = () => {
  if (a.ws) { a.ws.onclose = null; try { a.ws.close(); } catch (e) {} }
  const host = location.hostname.includes(':') ? '[' + location.hostname + ']' : location.hostname;
  const ws = new WebSocket('ws://' + host + ':' + a.port + '/');
  ws.binaryType = 'arraybuffer';
  a.ws = ws;
  ws.onopen = send;
  ws.onmessage = (ev) => { if (a.ws === ws && ev.data instanceof ArrayBuffer) onFrame(ev.data); };
  ws.onclose = () => { if (a.ws === ws) setTimeout(open, 1000); };
};
open();
"""


def agent_html(token: str, port: int) -> str:
    """The per-client HTML element that starts the agent. viser 1.1.1 renders add_html content
    as innerHTML (client/src/components/Html.tsx): a <script> there would not run, an inline
    handler does; the agent's source sits in an inert <script type="text/plain"> beside it."""
    src_id = f"woz-feed-agent-{token}"
    return (f"<script type='text/plain' id='{src_id}'>{AGENT_JS}</script>"
            f"<img src='data:,' alt='' style='display:none' data-testid='feed-agent' data-token='{html.escape(token)}'"
            f" data-port='{int(port)}' onerror=\"new Function('el', document.getElementById('{src_id}')"
            f".textContent)(this)\">")


def feed_canvas_html(token: str, kind: str, label: str, *, width: int = 640, height: int = 480) -> str:
    """A feed's label and canvas (laid out like viser's own image element), drawn by the agent."""
    return (f"<div style='padding:0 10px 0.5em'><div style='font-size:14px'>{html.escape(label)}</div>"
            f"<canvas data-woz-feed='{html.escape(kind)}' data-token='{html.escape(token)}' width='{int(width)}'"
            f" height='{int(height)}' style='display:block;width:100%;height:auto;background:#000'></canvas></div>")


def now_s() -> float:
    return time.monotonic()
