"""Who is operator and who observes: the role rule, and the observer's read-only banner."""

from __future__ import annotations

import threading

import viser

OBSERVER_WS_PATH = "/observer"


class Roles:
    """The first client to connect while no operator is connected is the operator; every other
    client is an observer. A client whose websocket URL path is /observer (the observer link,
    ``http://HOST:PORT/?websocket=ws://HOST:PORT/observer``) is always an observer.

    Thread-safe: connect/disconnect callbacks and GUI callbacks run on different threads.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._operator: int | None = None
        self._clients: dict[int, str] = {}

    def assign(self, client_id: int, *, wants_observer: bool) -> str:
        with self._lock:
            if not wants_observer and self._operator is None:
                self._operator = client_id
                role = "operator"
            else:
                role = "observer"
            self._clients[client_id] = role
            return role

    def release(self, client_id: int) -> None:
        with self._lock:
            self._clients.pop(client_id, None)
            if self._operator == client_id:
                self._operator = None

    def is_operator(self, client_id: int | None) -> bool:
        with self._lock:
            return client_id is not None and client_id == self._operator

    def counts(self) -> tuple[int, int]:
        """(connected clients, of which observers)."""
        with self._lock:
            return len(self._clients), sum(1 for r in self._clients.values() if r == "observer")


def websocket_path(server: viser.ViserServer, client: viser.ClientHandle) -> str:
    """The path of the client's websocket request ("/" normally, "/observer" for the observer link).

    viser 1.1.1 exposes no request information on ClientHandle; this reads the connection's
    handshake request from the websocket server (pinned version). Returns "/" if unavailable.
    """
    try:
        conn = server._websock_server._live_connections[client.client_id]  # noqa: SLF001
        return str(conn.request.path).split("?")[0] or "/"
    except Exception:  # noqa: BLE001 - private internals: degrade to the first-come rule
        return "/"


def limit_send_buffer(server: viser.ViserServer, client: viser.ClientHandle, nbytes: int) -> bool:
    """Cap the kernel send buffer of the client's websocket (pinned viser internals, like websocket_path).

    Loopback TCP autotunes to megabytes: a browser that falls behind then has seconds of feed
    queued in the socket. With a small buffer the backlog stays in viser's per-client buffer,
    which keeps only the newest image per element. Returns False if it could not be set.
    """
    import socket

    try:
        conn = server._websock_server._live_connections[client.client_id]  # noqa: SLF001
        sock = conn.transport.get_extra_info("socket")
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, int(nbytes))
        return True
    except Exception:  # noqa: BLE001
        return False


def add_observer_banner(client: viser.ClientHandle) -> None:
    client.gui.add_html(
        "<div style='background:#364fc7;color:white;border-radius:8px;padding:8px;margin:0 8px;text-align:center'"
        " data-testid='observer-banner'><b>OBSERVER VIEW — read only</b><br><span style='font-size:12px'>"
        "You see everything the operator sees; behaviours, E-stop and the session are the operator's.</span></div>",
        order=-100)
