"""`woz-console review SESSION.rrd`: open a recording in the rerun viewer (its default blueprint is in the file)."""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import quote

from kinect_io.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", type=Path, help="a session .rrd written by woz-console")
    parser.add_argument("--web", action="store_true",
                        help="serve rerun's web viewer on 127.0.0.1 instead of opening the native viewer "
                             "(runs until Ctrl-C)")
    parser.add_argument("--web-port", type=int, default=9090, help="web viewer HTTP port (default 9090)")
    parser.add_argument("--grpc-port", type=int, default=9876, help="rerun gRPC port for --web (default 9876)")
    parser.add_argument("--print", dest="print_only", action="store_true",
                        help="only print the commands that open the recording")


def rerun_cli() -> list[str]:
    exe = shutil.which("rerun")
    return [exe] if exe else [sys.executable, "-m", "rerun"]


def web_commands(path: Path | list[Path], web_port: int, grpc_port: int) -> tuple[list[str], str]:
    """The command serving the web viewer on loopback only (rerun's defaults bind 0.0.0.0), and its URL.
    ``path``: the recording's file, or all its segment files (the viewer pools them into one recording)."""
    paths = path if isinstance(path, list) else [path]
    cmd = rerun_cli() + [str(p) for p in paths] + ["--serve-web", "--bind", "127.0.0.1",
                         "--web-viewer-port", str(web_port), "--port", str(grpc_port)]
    url = (f"http://127.0.0.1:{web_port}/?url=" + quote(f"rerun+http://localhost:{grpc_port}/proxy", safe="")
           + "&renderer=webgl")
    return cmd, url


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform in ("darwin", "win32")


def run(args: argparse.Namespace) -> int:
    from woz_console.recording.reader import read_recording

    path = args.recording.resolve()
    recording = read_recording(path)  # clear error now rather than an empty viewer later
    status = "ended cleanly" if recording.clean_close else "did NOT end cleanly (crash?) — showing what was saved"
    print(f"{path}: participant {recording.participant_id!r}, {len(recording.frame_indices)} frames, "
          f"{len(recording.poses())} static poses, {len(recording.events)} events; {status}")
    files = list(recording.segments) or [path]  # a long session is several segment files
    native = rerun_cli() + [str(p) for p in files]
    web, url = web_commands(files, args.web_port, args.grpc_port)
    if args.web and not args.print_only:
        print(f"serving the web viewer: open {url}  (Ctrl-C to stop)", flush=True)
        try:
            return subprocess.call(web)
        except KeyboardInterrupt:
            return 0
    if args.print_only or not has_display():
        if not args.print_only:
            print("no display here (DISPLAY is not set), so not opening the viewer.")
        print("to review with the native viewer (on a machine with a display):")
        print("    " + " ".join(native))
        print("or in a browser, with rerun's web viewer bound to this machine only:")
        print("    " + " ".join(web))
        print(f"    then open {url}")
        print("    (the same with: woz-console review " + str(path) + " --web)")
        return 0
    try:
        subprocess.Popen(native, start_new_session=True)
    except OSError as exc:
        raise InputError(f"cannot start the rerun viewer ({exc}); try: {' '.join(web)}") from None
    print("opened the rerun viewer: " + " ".join(native))
    return 0
