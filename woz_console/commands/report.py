"""`woz-console report SESSION.rrd --out DIR`: an HTML report of one session (level over time, distributions, poses, actions)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", type=Path, help="a session .rrd written by woz-console")
    parser.add_argument("--out", required=True, type=Path, help="folder for index.html, levels.png and thumbs/")


def run(args: argparse.Namespace) -> int:
    from woz_console.recording.report import build_report

    path = build_report(args.recording, args.out)
    print(f"wrote {path}")
    return 0
