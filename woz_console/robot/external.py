"""A robot backend for real robots: newline-delimited JSON over a local TCP socket (docs/robot_protocol.md)."""

from __future__ import annotations

import dataclasses
import json
import logging
import socket
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from kinect_io.errors import InputError
from woz_console.robot.base import RobotBackend, RobotReport, RobotState
from woz_console.stages.schema import EXPRESSIONS, GESTURES

if TYPE_CHECKING:
    from woz_console.stages.schema import Behaviour

log = logging.getLogger(__name__)

PROTOCOL_VERSION = 1
PROTOCOL_NAME = "woz-console-robot"
MAX_LINE_BYTES = 64 * 1024


@dataclass(frozen=True)
class ExternalConfig:
    """Where the console listens for the robot's middleware. 127.0.0.1 by default: exposing it
    on the network needs an explicit host. port 0 picks a free port (see ExternalRobot.address)."""

    host: str = "127.0.0.1"
    port: int = 8765
    poll_s: float = 0.1  # how often the socket threads look at the close flag


class ExternalRobot(RobotBackend):
    """The console is the TCP server; one robot client at a time. perform() sends a "perform"
    line and returns; the robot answers "ack" / "done" / "error" lines carrying the same seq."""

    name = "external robot (TCP JSON lines)"

    def __init__(self, config: ExternalConfig = ExternalConfig(), *, host: str | None = None,
                 port: int | None = None) -> None:
        super().__init__()
        config = dataclasses.replace(config, **{k: v for k, v in (("host", host), ("port", port)) if v is not None})
        self.config = config
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._closing = threading.Event()
        self._client: socket.socket | None = None
        self._peer = ""
        self._seq = 0
        self._current: tuple[int, Behaviour, str] | None = None  # (seq, behaviour, text)
        self._robot_state: dict[str, Any] = {}
        self._last_error = ""
        try:
            self._server = socket.create_server((config.host, config.port), reuse_port=False)
        except OSError as exc:
            raise InputError(f"robot adapter: cannot listen on {config.host}:{config.port} "
                             f"({exc.strerror or exc}); choose another port") from None
        self._server.settimeout(config.poll_s)
        self._threads = [threading.Thread(target=self._accept_loop, name="robot-accept", daemon=True)]
        self._threads[0].start()

    @property
    def address(self) -> tuple[str, int]:
        host, port = self._server.getsockname()[:2]
        return host, port

    # ---- RobotBackend ---------------------------------------------------------------------
    def perform(self, behaviour: Behaviour, text: str) -> None:
        with self._lock:
            connected = self._client is not None
            if connected:
                self._seq += 1
                self._current = (self._seq, behaviour, text)
                seq = self._seq
            else:
                self._last_error = f"no robot connected to {self._where()}"
        if not connected:
            self._report(RobotReport("error", behaviour.id, self._last_error))
            return
        self._send({"v": PROTOCOL_VERSION, "type": "perform", "seq": seq, "behaviour_id": behaviour.id,
                    "label": behaviour.label, "speech": text, "gesture": behaviour.gesture,
                    "expression": behaviour.expression, "duration_s": behaviour.duration_s})

    def stop(self) -> None:
        with self._lock:
            seq = self._current[0] if self._current else None
            self._current = None
            connected = self._client is not None
        if connected:
            self._send({"v": PROTOCOL_VERSION, "type": "stop", "seq": seq})

    def state(self) -> RobotState:
        with self._lock:
            cur, rs = self._current, dict(self._robot_state)
            return RobotState(
                busy=cur is not None, behaviour_id=cur[1].id if cur else None,
                gesture=str(rs.get("gesture", cur[1].gesture if cur else "none")),
                expression=str(rs.get("expression", cur[1].expression if cur else "neutral")),
                speech_text=cur[2] if cur else "", speaking=bool(rs.get("speaking", False)),
                connected=self._client is not None, last_error=self._last_error)

    def close(self) -> None:
        self.stop()
        self._closing.set()
        with self._lock:
            client, self._client = self._client, None
        if client is not None:
            _close_quietly(client)
        for t in self._threads:
            t.join(timeout=2.0)
        _close_quietly(self._server)

    # ---- sockets --------------------------------------------------------------------------
    def _where(self) -> str:
        host, port = self.address
        return f"{host}:{port}"

    def _send(self, message: dict) -> None:
        line = (json.dumps(message, separators=(",", ":")) + "\n").encode("utf-8")
        with self._lock:
            client = self._client
        if client is None:
            return
        try:
            with self._send_lock:
                client.sendall(line)
        except OSError as exc:
            self._disconnected(client, f"send failed: {exc.strerror or exc}")

    def _accept_loop(self) -> None:
        while not self._closing.is_set():
            try:
                conn, peer = self._server.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            with self._lock:
                busy = self._client is not None
                if not busy:
                    self._client, self._peer, self._robot_state, self._last_error = conn, f"{peer[0]}:{peer[1]}", {}, ""
            if busy:
                try:
                    conn.sendall(b'{"v":1,"type":"error","message":"another robot is already connected"}\n')
                finally:
                    _close_quietly(conn)
                continue
            conn.settimeout(self.config.poll_s)
            self._send({"v": PROTOCOL_VERSION, "type": "hello", "protocol": PROTOCOL_NAME,
                        "gestures": list(GESTURES), "expressions": list(EXPRESSIONS)})
            reader = threading.Thread(target=self._read_loop, args=(conn,), name="robot-reader", daemon=True)
            self._threads.append(reader)
            reader.start()

    def _read_loop(self, conn: socket.socket) -> None:
        buffer = b""
        while not self._closing.is_set():
            try:
                chunk = conn.recv(4096)
            except TimeoutError:
                continue
            except OSError as exc:
                self._disconnected(conn, f"connection error: {exc.strerror or exc}")
                return
            if not chunk:
                self._disconnected(conn, "robot disconnected")
                return
            buffer += chunk
            if len(buffer) > MAX_LINE_BYTES and b"\n" not in buffer:
                self._disconnected(conn, f"line longer than {MAX_LINE_BYTES} bytes")
                _close_quietly(conn)
                return
            while b"\n" in buffer:
                line, buffer = buffer.split(b"\n", 1)
                if line.strip():
                    self._handle_line(line)

    def _handle_line(self, line: bytes) -> None:
        try:
            msg = json.loads(line)
            if not isinstance(msg, dict):
                raise ValueError("not a JSON object")
        except (ValueError, UnicodeDecodeError) as exc:
            with self._lock:
                self._last_error = f"bad message from robot: {exc}"
            log.warning("robot sent a bad line %r: %s", line[:200], exc)
            return
        kind, seq = msg.get("type"), msg.get("seq")
        report: RobotReport | None = None
        with self._lock:
            cur = self._current
            matches = cur is not None and seq == cur[0]
            if kind == "state":
                self._robot_state = {k: msg[k] for k in ("gesture", "expression", "speaking", "busy") if k in msg}
            elif kind == "ack" and matches:
                report = RobotReport("ack", cur[1].id, str(msg.get("message", "")))
            elif kind == "done" and matches:
                self._current = None
                report = RobotReport("done", cur[1].id, str(msg.get("message", "")))
            elif kind == "error":
                self._last_error = str(msg.get("message", "robot error"))
                if matches or (seq is None and cur is not None):
                    self._current = None
                    report = RobotReport("error", cur[1].id, self._last_error)
            elif kind in ("ack", "done"):
                log.debug("ignoring %s for seq %r (current %r)", kind, seq, cur[0] if cur else None)
            else:
                self._last_error = f"unknown message type {kind!r} from robot"
        if report is not None:
            self._report(report)

    def _disconnected(self, conn: socket.socket, why: str) -> None:
        with self._lock:
            if self._client is not conn:
                return
            self._client, cur = None, self._current
            self._current, self._robot_state = None, {}
            self._last_error = why
        _close_quietly(conn)
        if cur is not None:
            self._report(RobotReport("error", cur[1].id, f"{why} during {cur[1].id!r}"))


def _close_quietly(sock: socket.socket) -> None:
    try:
        sock.close()
    except OSError:
        pass
