"""Feed flow control without a browser: the per-client window and the acknowledgement socket."""

from __future__ import annotations

import threading
import time

import pytest

from woz_console.gui.feed_flow import AGENT_JS, FeedSocket, FlowConfig, FlowWindow, agent_html

pytestmark = pytest.mark.timeout(60)


def _window(**kw) -> FlowWindow:
    return FlowWindow(FlowConfig(**kw), t_connect_s=0.0)


def test_starting_sends_one_frame_until_the_agent_connects_then_unthrottled_after_grace():
    w = _window(agent_grace_s=10.0)
    assert w.mode(1.0) == "starting" and w.can_send(1.0)
    w.sent(1.0, 2)
    # A page still loading would queue everything sent now: nothing more, however long it takes.
    assert not w.can_send(1.1) and not w.can_send(9.9)
    # An agent that never connects: fed like plain viser after the grace period.
    assert w.mode(10.5) == "unthrottled" and w.can_send(10.5)


def test_flow_window_limits_frames_in_flight_and_acks_free_them():
    w = _window(max_in_flight=2, ack_timeout_s=5.0)
    w.agent_hello()
    assert w.mode(0.1) == "flow"
    w.sent(0.1, 2)
    assert w.can_send(0.11)
    w.sent(0.13, 2)
    assert not w.can_send(0.14), "a third frame while two are unloaded"
    w.acked(1, 0.15)  # colour of the first frame loaded, depth not yet
    assert not w.can_send(0.16) and w.in_flight == 2
    w.acked(2, 0.17)
    assert w.can_send(0.17) and w.in_flight == 1 and w.frames_acked == 1
    assert w.delivery_ms_median() == pytest.approx(70.0, abs=1.0)
    w.acked(9, 0.2)  # extra loads (an expanded image loads twice) only empty the window
    assert w.in_flight == 0 and w.frames_acked == 2
    w.sent(0.21, 1)  # depth unchanged: one image to load
    w.acked(10, 0.25)
    assert w.in_flight == 0


def test_unloaded_frames_are_written_off_only_after_the_timeout():
    w = _window(max_in_flight=1, ack_timeout_s=5.0)
    w.agent_hello()
    w.sent(1.0, 2)
    assert not w.can_send(3.0)
    assert w.can_send(6.5) and w.frames_written_off == 1


def test_agent_reconnect_restarts_its_count_and_a_lost_agent_waits_then_unthrottles():
    w = _window(max_in_flight=1, agent_grace_s=10.0)
    w.agent_hello()
    w.sent(1.0, 2)
    w.acked(2, 1.05)
    w.agent_gone(2.0)
    assert w.mode(2.5) == "starting"
    w.agent_hello()  # a new page agent counts from 0 again
    w.sent(3.0, 2)
    w.acked(2, 3.1)
    assert w.in_flight == 0 and w.frames_acked == 2
    w.agent_gone(4.0)
    assert w.mode(13.9) == "starting" and w.mode(14.1) == "unthrottled"


def test_disabled_flow_control_is_plain_viser():
    w = _window(enabled=False)
    w.sent(0.0, 2)
    assert w.mode(0.0) == "unthrottled" and w.can_send(0.0) and w.in_flight == 0


def test_ack_server_reads_counts_from_a_real_websocket_client():
    from websockets.sync.client import connect

    got: list[tuple[str, int, bool]] = []
    gone: list[str] = []
    closed = threading.Event()

    def on_gone(token: str) -> None:
        gone.append(token)
        closed.set()

    server = FeedSocket("127.0.0.1", lambda t, n, hello: got.append((t, n, hello)), on_gone)
    try:
        with connect(f"ws://127.0.0.1:{server.port}/") as ws:
            ws.send("abc 0")
            ws.send("abc 3")
            ws.send("garbage")  # ignored, the connection stays
            ws.send("abc 4")
            t_end = time.monotonic() + 5.0
            while len(got) < 3 and time.monotonic() < t_end:
                time.sleep(0.02)
        assert closed.wait(5.0)
    finally:
        server.stop()
    assert got == [("abc", 0, True), ("abc", 3, False), ("abc", 4, False)]
    assert gone == ["abc"]


def test_agent_html_carries_token_port_and_the_inert_agent_source():
    html = agent_html("0123abcd", 4567)
    assert "data-token='0123abcd'" in html and "data-port='4567'" in html
    assert "type='text/plain'" in html and AGENT_JS.strip() in html
    assert "</script>" not in AGENT_JS  # would end the inert source early


def test_feed_socket_sends_frames_to_the_page_that_named_its_token():
    from websockets.sync.client import connect

    from woz_console.gui.feed_flow import FRAME_HEADER, FeedSocket, frame_message

    hellos: list[str] = []
    server = FeedSocket("127.0.0.1", lambda t, n, hello: hellos.append(t) if hello else None, lambda t: None)
    try:
        assert not server.send("abc", b"x"), "no page has announced this token"
        with connect(f"ws://127.0.0.1:{server.port}/") as ws:
            ws.send("abc 0")
            t_end = time.monotonic() + 5.0
            while not hellos and time.monotonic() < t_end:
                time.sleep(0.02)
            assert server.send("abc", frame_message(7, b"COLOUR", None))
            assert not server.send("other", b"x")
            got = ws.recv(timeout=5.0)
    finally:
        server.stop()
    index, n_colour, n_depth = FRAME_HEADER.unpack(got[:FRAME_HEADER.size])
    assert (index, n_colour, n_depth) == (7, 6, 0)
    assert got[FRAME_HEADER.size:] == b"COLOUR"
