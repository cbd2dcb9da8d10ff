"""`woz-console console` (the default command): start the operator console and print its URL."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from kinect_io.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--source", default="synthetic",
                        help="synthetic[:SCENARIO] (default), tum:DIR, fakenect:DIR, kinect, rrd:FILE or a recording dir")
    parser.add_argument("--host", default="127.0.0.1",
                        help="interface to listen on (default 127.0.0.1 = this machine only; "
                             "use 0.0.0.0 to share on the network — viser has no authentication)")
    parser.add_argument("--port", type=int, default=8080, help="port (the next free one is used if busy)")
    parser.add_argument("--fast", action="store_true", help="play recordings as fast as possible")
    parser.add_argument("--loop", action="store_true", help="restart recordings at their end")
    parser.add_argument("--sessions-dir", type=Path, default=Path("sessions"),
                        help="where session recordings go (default ./sessions)")
    parser.add_argument("--stage-scripts", type=Path, default=None,
                        help="folder of stage scripts (default: the repository's stage_scripts/)")
    parser.add_argument("--robot", choices=("sim", "external"), default="sim",
                        help="sim = simulated Brian in the 3D view; external = JSON messages on a local socket")
    parser.add_argument("--robot-port", type=int, default=8765, help="port of the external robot adapter")
    parser.add_argument("--operator", default="", help="operator name (recorded in the session metadata)")
    parser.add_argument("--intrinsics", type=Path, default=None, help="camera intrinsics JSON/TOML override")
    parser.add_argument("--feed-fps", type=float, default=30.0,
                        help="cap on the feed rate sent to browsers (lower it for a slow operator PC: viser's "
                             "client queues what it cannot draw)")
    parser.add_argument("--no-speech", action="store_true", help="simulated robot stays silent (no espeak-ng)")
    parser.add_argument("--stamp-frames", action="store_true", help=argparse.SUPPRESS)  # benchmark only


def run(args: argparse.Namespace) -> int:
    import logging

    from woz_console.app import AppConfig, ConsoleApp

    logging.getLogger("websockets").setLevel(logging.WARNING)  # one line per connection is noise here

    if not 1.0 <= args.feed_fps <= 60.0:
        raise InputError(f"--feed-fps {args.feed_fps}: expected 1-60")
    if not 0 < args.port < 65536:
        raise InputError(f"--port {args.port}: expected 1-65535")
    config = AppConfig(source=args.source, host=args.host, port=args.port, fast=args.fast, loop=args.loop,
                       sessions_dir=args.sessions_dir, stage_scripts=args.stage_scripts, robot=args.robot,
                       robot_port=args.robot_port, operator=args.operator, intrinsics=args.intrinsics,
                       stamp_frames=args.stamp_frames, speak=not args.no_speech, gui_fps=args.feed_fps)
    app = ConsoleApp(config)
    app.install_signal_handlers()
    try:
        url = app.start()
        print(f"woz-console: operator console at {url}", flush=True)
        print(f"woz-console: observer (read-only) view at {app.observer_url}", flush=True)
        address = getattr(app.robot, "address", None)
        if address is not None:
            print(f"woz-console: external robot adapter listening on {address[0]}:{address[1]} "
                  "(JSON lines, docs/robot_protocol.md)", flush=True)
        if args.host not in ("127.0.0.1", "localhost", "::1"):
            print(f"woz-console: warning: listening on {args.host} — anyone who can reach it can operate the "
                  "robot (no authentication)", file=sys.stderr, flush=True)
        if app.stage_error:
            print(f"woz-console: stage scripts not loaded: {app.stage_error}", file=sys.stderr, flush=True)
        if app.pipeline_note:
            print(f"woz-console: {app.pipeline_note}", file=sys.stderr, flush=True)
        print("woz-console: Ctrl+C (or SIGTERM) stops the console and closes any recording", flush=True)
        app.wait()
    finally:
        app.stop()
    return 0
