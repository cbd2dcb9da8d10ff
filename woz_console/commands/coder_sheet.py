"""`woz-console coder-sheet SESSION.rrd --out sheet.csv`: the session's static poses for an expert coder (blind)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", type=Path, help="a session .rrd written by woz-console")
    parser.add_argument("--out", required=True, type=Path,
                        help="the CSV to write (thumbnails go to <name>_thumbs/ beside it)")


def run(args: argparse.Namespace) -> int:
    from woz_console.recording.coder_sheet import write_coder_sheet

    path, n = write_coder_sheet(args.recording, args.out)
    print(f"wrote {path}: {n} static poses. The coder fills in coder_level (I-IV) and coder_finer "
          f"(1-12, Table II) from the thumbnails; the system's levels are not in the sheet (blind).")
    print(f"then: woz-console agreement {args.recording} {path}")
    return 0
