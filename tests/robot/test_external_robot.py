"""The external adapter with a REAL TCP client playing the robot's middleware."""

import json
import socket
import time
from pathlib import Path

import pytest

from kinect_io.errors import InputError
from woz_console.bus import EventBus
from woz_console.events import BehaviourFinished, BehaviourStopped, RobotAck, RobotError
from woz_console.robot import ExternalConfig, ExternalRobot
from woz_console.stages import StageRunner, load_stages

STAGE_DIR = Path(__file__).resolve().parents[2] / "stage_scripts"
TIMEOUT_S = 5.0


class Client:
    """A minimal robot middleware: newline-delimited JSON over TCP."""

    def __init__(self, address):
        self.sock = socket.create_connection(address, timeout=TIMEOUT_S)
        self.buffer = b""

    def recv(self) -> dict:
        while b"\n" not in self.buffer:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("console closed the connection")
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return json.loads(line)

    def send(self, message: dict) -> None:
        self.sock.sendall((json.dumps(message) + "\n").encode())

    def close(self):
        self.sock.close()


def _wait_until(predicate, timeout_s=TIMEOUT_S):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


@pytest.fixture
def rig():
    robot = ExternalRobot(ExternalConfig(port=0, poll_s=0.05))
    bus = EventBus()
    records = []
    bus.subscribe(records.append)
    runner = StageRunner(load_stages(STAGE_DIR), robot, bus)
    yield robot, runner, records
    runner.close()
    robot.close()


def _events(records, cls):
    return [r.event for r in records if isinstance(r.event, cls)]


def test_listens_on_localhost_by_default():
    assert ExternalConfig().host == "127.0.0.1"


def test_perform_ack_done_round_trip(rig):
    robot, runner, records = rig
    client = Client(robot.address)
    hello = client.recv()
    assert hello["type"] == "hello" and hello["v"] == 1 and "cross_arms" in hello["gestures"]
    assert _wait_until(lambda: robot.state().connected)
    runner.start_stage("memory")
    runner.trigger("give_objects")
    runner.trigger("childhood_happy")
    msg = client.recv()
    assert msg["type"] == "perform" and msg["behaviour_id"] == "give_objects"
    assert "apple, table, penny" in msg["speech"]
    assert (msg["gesture"], msg["expression"], msg["duration_s"]) == ("point", "neutral", 11.0)
    client.send({"v": 1, "type": "ack", "seq": msg["seq"]})
    assert _wait_until(lambda: _events(records, RobotAck))
    assert _events(records, RobotAck)[0].behaviour_id == "give_objects"
    assert robot.state().busy and robot.state().behaviour_id == "give_objects"
    client.send({"v": 1, "type": "state", "gesture": "point", "expression": "neutral", "speaking": True})
    assert _wait_until(lambda: robot.state().speaking)
    client.send({"v": 1, "type": "done", "seq": msg["seq"]})
    assert _wait_until(lambda: _events(records, BehaviourFinished))
    assert _events(records, BehaviourFinished)[0].behaviour_id == "give_objects"
    nxt = client.recv()  # the queue moved on to the next behaviour
    assert nxt["behaviour_id"] == "childhood_happy" and nxt["seq"] == msg["seq"] + 1
    client.close()


def test_stop_arrives_quickly(rig):
    robot, runner, _ = rig
    client = Client(robot.address)
    client.recv()
    assert _wait_until(lambda: robot.state().connected)
    runner.trigger("step_01_parts")
    perform = client.recv()
    t0 = time.monotonic()
    runner.emergency_stop()
    stop = client.recv()
    assert time.monotonic() - t0 < 0.5
    assert stop == {"v": 1, "type": "stop", "seq": perform["seq"]}
    # a late "done" for the stopped behaviour is ignored
    client.send({"v": 1, "type": "done", "seq": perform["seq"]})
    time.sleep(0.1)
    assert not robot.state().busy
    client.close()


def test_robot_error_message_becomes_robot_error_event(rig):
    robot, runner, records = rig
    client = Client(robot.address)
    client.recv()
    assert _wait_until(lambda: robot.state().connected)
    runner.trigger("wave_only")
    msg = client.recv()
    client.send({"v": 1, "type": "error", "seq": msg["seq"], "message": "arm servo overheated"})
    assert _wait_until(lambda: _events(records, BehaviourStopped))
    assert _events(records, RobotError)[0].message == "arm servo overheated"
    assert robot.state().last_error == "arm servo overheated"
    client.close()


def test_disconnect_is_noticed_and_perform_then_errors(rig):
    robot, runner, records = rig
    client = Client(robot.address)
    client.recv()
    assert _wait_until(lambda: robot.state().connected)
    runner.trigger("greet")
    client.recv()
    client.close()
    assert _wait_until(lambda: not robot.state().connected)
    assert _wait_until(lambda: _events(records, RobotError))
    assert "disconnected" in _events(records, RobotError)[0].message
    assert runner.snapshot().playing is None
    runner.trigger("ask_read")
    errors = _events(records, RobotError)
    assert len(errors) == 2 and "no robot connected" in errors[1].message
    assert robot.state().last_error.startswith("no robot connected")
    # and it reconnects
    client2 = Client(robot.address)
    assert client2.recv()["type"] == "hello"
    assert _wait_until(lambda: robot.state().connected)
    client2.close()


def test_second_client_is_refused_and_bad_lines_do_not_break_it(rig):
    robot, runner, _ = rig
    first = Client(robot.address)
    first.recv()
    assert _wait_until(lambda: robot.state().connected)
    second = Client(robot.address)
    refusal = second.recv()
    assert refusal["type"] == "error" and "already connected" in refusal["message"]
    second.close()
    first.sock.sendall(b"this is not json\n")
    assert _wait_until(lambda: "bad message" in robot.state().last_error)
    runner.trigger("nod_only")
    assert first.recv()["behaviour_id"] == "nod_only"
    first.close()


def test_port_in_use_is_a_readable_input_error(rig):
    robot, _, _ = rig
    host, port = robot.address
    with pytest.raises(InputError, match=rf"cannot listen on 127.0.0.1:{port}"):
        ExternalRobot(ExternalConfig(port=port))


def test_host_and_port_keywords_override_the_config():
    robot = ExternalRobot(port=0)
    try:
        assert robot.address[0] == "127.0.0.1" and robot.address[1] > 0
    finally:
        robot.close()
